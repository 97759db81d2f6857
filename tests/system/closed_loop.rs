//! The paper-nominal flight end to end, from the scenario file (issue 3 acceptance).

use airship_scenario::DriverSpec;
use airship_sim::{RunOutcome, run, summarize};
use airship_system_tests::scenario;

#[test]
fn paper_nominal_from_file_meets_the_papers_claims() {
    let s = scenario("paper_nominal");
    let (samples, sum) = fly(&s, s.atmosphere);
    assert_eq!(samples.len(), 6001);
    let DriverSpec::SantosCunha { gains } = &s.driver else { panic!("controller") };
    // hover thrust = m g - V g rho_air with the spec's constants, computed here from scratch
    let rho_air = 101325.0 / (286.9 * 293.15);
    let rho_he = 101325.0 / (2077.0 * 293.15);
    let hover = (9.392 + rho_he * 5.3) * 9.81 - 5.3 * 9.81 * rho_air;
    let t0 = samples[0].control.unwrap().thrust_n;
    assert!(((t0 - hover) / hover).abs() < 1e-6, "{t0} vs {hover}");
    assert!(sum.max_inclination_deg < gains.max_inclination_deg);
    let tmax = sum.torque_cmd_max_abs_nm.unwrap();
    for i in 0..3 {
        assert!(tmax[i] < gains.torque_max_nm[i]);
    }
    assert_eq!(sum.ramps.len(), 3);
    for r in &sum.ramps {
        assert!(r.overshoot_m < 0.05, "{r:?}");
        let settle = r.settling_time_5cm_s.expect("settles");
        assert!((8.0..16.0).contains(&settle), "{r:?}");
    }
    assert!(sum.final_position_error_m.unwrap() < 0.01);
}

fn fly(s: &airship_scenario::Scenario, atm: airship_plant::Atmosphere) -> (Vec<airship_sim::Sample>, airship_sim::FlightSummary) {
    let cfg = s.sim_config().unwrap();
    let plant = s.plant_at(atm).unwrap();
    let mut driver = s.build_driver(&s.driver);
    let reference = s.build_reference();
    let x0 = s.initial_state(&driver);
    let mut samples = Vec::new();
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |x| samples.push(*x));
    assert_eq!(rep.outcome, RunOutcome::Completed);
    let sum = summarize(&samples, &reference, &rep);
    (samples, sum)
}

/// Issue 5: the Hua position law flies the paper waypoints with zero steady-state error on the
/// flat parts, the inclination below phi_max and the torques inside T_max.
#[test]
fn hua_law_flies_the_paper_waypoints() {
    // the last flat part held for 90 s instead of 30, so that the slow integrator mode
    // (lambda_0 = 0.35 1/s) reaches its steady state
    let mut s = scenario("paper_nominal_hua");
    s.simulation.t_final_s = 120.0;
    let (samples, sum) = fly(&s, s.atmosphere);
    let DriverSpec::Hua { config } = &s.driver else { panic!("hua") };
    assert!(sum.max_inclination_deg < 12.0, "{}", sum.max_inclination_deg);
    let tmax = sum.torque_cmd_max_abs_nm.unwrap();
    for i in 0..3 {
        assert!(tmax[i] < config.torque_max_nm[i]);
    }
    let err = |t0: f64| samples.iter().filter(|x| x.t_s >= t0).map(|x| (x.reference_g.unwrap() - x.position_g).norm()).fold(0.0, f64::max);
    assert!(err(50.0) < 0.05, "error after 50 s: {}", err(50.0));
    assert!(err(110.0) < 1e-4, "steady-state error: {}", err(110.0));
}

/// At the study's lightest-air corner (40 degC, 0.7739 atm) the Santos–Cunha law, with its
/// nominal feed-forward, hangs below the waypoint by the closed-form `dF / (m K1_z)`, with
/// `dF = (m_true g - F^b_true) - (m_nom g - F^b_nom)`; the Hua law with its integrator and
/// observer removes the offset.
#[test]
fn lift_error_offset_closed_form_and_its_removal_by_the_integrator() {
    let atm = airship_plant::Atmosphere { temperature_k: 313.15, pressure_pa: 0.7739 * 101325.0 };
    let need = |a: airship_plant::Atmosphere| {
        let (rho_air, rho_he) = (a.pressure_pa / (286.9 * a.temperature_k), a.pressure_pa / (2077.0 * a.temperature_k));
        (9.392 + rho_he * 5.3) * 9.81 - 5.3 * 9.81 * rho_air
    };
    let m_nom = 9.392 + 5.3 * 101325.0 / (2077.0 * 293.15);
    let offset = (need(atm) - need(airship_plant::Atmosphere::NOMINAL)) / (m_nom * 0.7);
    let sc = scenario("paper_nominal");
    let (s1, _) = fly(&sc, atm);
    let ez = s1.last().unwrap().reference_g.unwrap().z - s1.last().unwrap().position_g.z;
    assert!(((ez - offset) / offset).abs() < 0.01, "Santos–Cunha offset {ez} m vs closed form {offset} m");
    let mut hua = scenario("paper_nominal_hua");
    hua.simulation.t_final_s = 120.0;
    let (s2, _) = fly(&hua, atm);
    let e = (s2.last().unwrap().reference_g.unwrap() - s2.last().unwrap().position_g).norm();
    assert!(e < 1e-3, "Hua residual {e} m");
}
