//! Wind on the airship end to end (issue 9 acceptance).

use airship_math::Vec3;
use airship_scenario::ValidatedScenario;
use airship_sim::wind::{WindField, WindSpec};
use airship_sim::{RunOutcome, Sample, run, run_in_wind};
use airship_system_tests::{raw, scenario, valid};

fn fly(s: &ValidatedScenario) -> (Vec<Sample>, airship_plant::AirshipState) {
    let cfg = s.sim_config();
    let plant = s.plant().unwrap();
    let mut driver = s.driver();
    let reference = s.reference();
    let x0 = s.initial_state(&driver);
    let mut wind = s.wind.as_ref().map(|w| WindField::try_new(w, 0, cfg.control_period_s()).unwrap());
    let mut out = Vec::new();
    let rep = run_in_wind(&plant, &mut driver, reference, &cfg, x0, wind.as_mut(), |x| out.push(*x));
    assert_eq!(rep.outcome, RunOutcome::Completed);
    (out, rep.final_state)
}

fn bits(s: &[Sample]) -> Vec<u64> {
    s.iter()
        .flat_map(|x| {
            let c = x.control.unwrap();
            [
                x.position_g.x,
                x.position_g.y,
                x.position_g.z,
                x.attitude.roll_rad,
                x.attitude.pitch_rad,
                x.attitude.yaw_rad,
                c.thrust_n,
                c.torque_b_nm.x,
                c.torque_b_nm.y,
                c.torque_b_nm.z,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

/// A wind block that is all zeros (and no hull drag) changes nothing, to the last bit.
#[test]
fn zero_wind_is_the_windless_model_to_the_last_bit() {
    let still = scenario("paper_nominal");
    let mut calm = still.clone().into_scenario();
    calm.wind = Some(WindSpec { mean_speed_m_s: 0.0, direction_deg: 30.0, steps: vec![], ramps: vec![], sinusoids: vec![], dryden: None });
    let calm = valid(calm);
    let (a, _) = fly(&still);
    let (b, _) = fly(&calm);
    // and the windless path of the closed loop itself
    let cfg = still.sim_config();
    let plant = still.plant().unwrap();
    let mut d = still.driver();
    let x0 = still.initial_state(&d);
    let mut c = Vec::new();
    run(&plant, &mut d, still.reference(), &cfg, x0, |x| c.push(*x));
    assert!(bits(&a) == bits(&b), "a zero wind changed the flight");
    assert!(bits(&a) == bits(&c));
}

fn steady_hold(name: &str, t_f: f64) -> ValidatedScenario {
    let mut s = raw(name);
    s.wind.as_mut().unwrap().dryden = None;
    s.reference = Some(airship_scenario::ReferenceSpec::Point { position_m: [0.0, 0.0, 5.0], heading_rad: 0.0 });
    s.simulation.t_final_s = t_f;
    valid(s)
}

/// Holding a point in a steady 2 m/s wind: at the steady state the horizontal thrust balances
/// the closed-form hull drag at the vehicle's attitude; the Santos–Cunha law (no integral) is
/// blown downwind, the Hua law with its integrator and observer comes back.
#[test]
fn steady_wind_drag_balance_and_integral_action() {
    let s = steady_hold("paper_nominal_wind", 120.0);
    let (samples, x) = fly(&s);
    let plant = s.plant().unwrap();
    let w = Vec3::new(2.0, 0.0, 0.0);
    // closed-form drag at the final attitude (typed in, not the plant's function)
    let rho = 101325.0 / (286.9 * 293.15);
    let v_r = x.attitude * (x.velocity_g - w) + x.angular_velocity_b.cross(&Vec3::z()) * 0.85;
    let (kl, ka) = (0.45 * std::f64::consts::PI * 1.25 * 0.8, 0.7 * std::f64::consts::PI * 1.25 * 1.25);
    let drag_g = x.attitude.transpose() * (Vec3::new(kl * v_r.x, kl * v_r.y, ka * v_r.z) * (-0.5 * rho * v_r.norm()));
    let thrust_g = x.attitude.transpose() * Vec3::z() * plant.control_wrench(&x.rotor_speeds_rad_s)[0];
    assert!(x.velocity_g.norm() < 1e-6, "not steady: {:?}", x.velocity_g);
    assert!(
        (thrust_g.x + drag_g.x).abs() < 1e-4 * drag_g.x.abs() && (thrust_g.y + drag_g.y).abs() < 1e-6,
        "thrust {thrust_g:?} vs drag {drag_g:?}"
    );
    assert!((drag_g.x - 3.406).abs() < 0.1, "{drag_g:?}");
    let sc_offset = samples.last().unwrap().position_g.x - 0.0;
    assert!(sc_offset > 0.5, "Santos–Cunha offset {sc_offset}");
    let h = steady_hold("paper_nominal_wind_hua", 300.0);
    let (hs, _) = fly(&h);
    let e = |t: f64| hs.iter().find(|x| (x.t_s - t).abs() < 1e-6).map(|x| (x.position_g - Vec3::new(0.0, 0.0, 5.0)).norm()).unwrap();
    assert!(e(300.0) < 0.03 * sc_offset && e(300.0) < e(150.0), "Hua residual {} (SC {sc_offset})", e(300.0));
    eprintln!("steady 2 m/s wind: Santos–Cunha offset {sc_offset:.4} m; Hua error {:.4} m at 150 s, {:.4} m at 300 s", e(150.0), e(300.0));
}
