//! The paper-nominal flight end to end, from the scenario file (issue 3 acceptance).

use airship_scenario::DriverSpec;
use airship_sim::{RunOutcome, run, summarize};
use airship_system_tests::scenario;

#[test]
fn paper_nominal_from_file_meets_the_papers_claims() {
    let s = scenario("paper_nominal");
    let cfg = s.sim_config().unwrap();
    let plant = s.plant_at(s.atmosphere).unwrap();
    let mut driver = s.build_driver(&s.driver);
    let reference = s.build_reference();
    let x0 = s.initial_state(&driver);
    let mut samples = Vec::new();
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |x| samples.push(*x));
    assert_eq!(rep.outcome, RunOutcome::Completed);
    assert_eq!(samples.len(), 6001);
    let sum = summarize(&samples, &reference, &rep);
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
