//! Change the vehicle — a 30% larger balloon (a = 1.45 m, b = 0.95 m, V = 8.2 m^3) on a 1.2 m
//! airframe — and re-tune: the hover feed-forward and trim follow from the new nominal model;
//! the position gains are scaled so that the closed-loop poles keep the paper's values relative
//! to the larger effective mass (rigid + added), and the force box keeps phi_max = 12 deg.

use airship_control::{SantosCunha, SantosCunhaGains};
use airship_math::Vec3;
use airship_plant::added_mass::SpheroidAddedMass;
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};
use airship_sim::{Driver, Reference, SimConfig, Waypoint, WaypointPath, initial_state, nominal_model, run, summarize};

fn main() {
    let paper = AirshipParams::paper();
    let big = AirshipParams {
        semi_major_axis_m: 1.45,
        semi_minor_axis_m: 0.95,
        volume_m3: 8.2,
        arm_length_m: 1.2,
        empty_mass_kg: 12.5,
        ..paper.clone()
    };
    let atm = Atmosphere::NOMINAL;
    let (m0, m1) = (nominal_model(&paper, atm), nominal_model(&big, atm));
    let added = |p: &AirshipParams| {
        SpheroidAddedMass::new(p.semi_major_axis_m, p.semi_minor_axis_m, atm.rho_air_kg_m3(), p.added_mass_rotational).m_check_kg
    };
    // the law multiplies K1, K2 by the rigid mass m; the plant responds with m + mcheck.
    // Keep K/(m + mcheck) * m constant: K_new = K_paper * (m1 + a1)/m1 * m0/(m0 + a0).
    let scale = (m1.mass_kg + added(&big)) / m1.mass_kg * m0.mass_kg / (m0.mass_kg + added(&paper));
    let mut gains = SantosCunhaGains::paper();
    for i in 0..3 {
        gains.k1_per_s2[i] *= scale;
        gains.k2_per_s[i] *= scale;
    }
    // force box: lateral bound from phi_max and the new hover thrust
    let hover = m1.hover_thrust_n();
    let lateral = hover * gains.max_inclination_deg.to_radians().tan();
    gains.force_min_n = [-lateral, -lateral, 0.25 * hover];
    gains.force_max_n = [lateral, lateral, 2.0 * hover.max(1.0)];
    println!(
        "bigger balloon: m = {:.3} kg, hover thrust {:.3} N, gain scale {:.3}, lateral force bound {:.3} N",
        m1.mass_kg, hover, scale, lateral
    );
    let plant = AirshipModel::new(&big, atm).expect("valid vehicle");
    let mut driver = Driver::SantosCunha(Box::new(SantosCunha::try_new(m1, gains).expect("valid gains")));
    let wps: Vec<Waypoint> = [[0.0, 0.0, 5.0], [5.0, 0.0, 5.0]].iter().map(|p| Waypoint { position_m: *p, hold_s: 0.0 }).collect();
    let reference = Reference::Waypoints(WaypointPath::try_new(Vec3::zeros(), &wps, 0.5, 0.0).expect("a valid path"));
    let cfg = SimConfig::try_new(60.0, 0.001, 1, 0.01).expect("valid");
    let x0 = initial_state(&driver, Vec3::zeros());
    let mut samples = Vec::new();
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |s| samples.push(*s));
    let sum = summarize(&samples, &reference, &rep);
    println!(
        "  {}; final error {:.4} m; max inclination {:.2} deg",
        sum.outcome,
        sum.final_position_error_m.unwrap(),
        sum.max_inclination_deg
    );
    assert!(sum.final_position_error_m.unwrap() < 0.05 && sum.max_inclination_deg < 12.0);
}
