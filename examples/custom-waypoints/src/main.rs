//! Fly the airship through your own waypoints from Rust: a square at 3 m altitude with a
//! 5 s hold at each corner, at 0.4 m/s, heading 30 deg, with the paper's plant and controller.

use airship_control::{SantosCunha, SantosCunhaGains};
use airship_math::Vec3;
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};
use airship_sim::{Driver, Reference, SimConfig, Waypoint, WaypointPath, initial_state, nominal_model, run, summarize};

fn main() {
    let params = AirshipParams::paper();
    let plant = AirshipModel::new(&params, Atmosphere::NOMINAL).expect("Table 1 is valid");
    let controller =
        SantosCunha::try_new(nominal_model(&params, Atmosphere::NOMINAL), SantosCunhaGains::paper()).expect("Table 2 is valid");
    let mut driver = Driver::Controller(Box::new(controller));
    let corners = [[0.0, 0.0, 3.0], [4.0, 0.0, 3.0], [4.0, 4.0, 3.0], [0.0, 4.0, 3.0], [0.0, 0.0, 3.0]];
    let waypoints: Vec<Waypoint> = corners.iter().map(|p| Waypoint { position_m: *p, hold_s: 5.0 }).collect();
    let reference = Reference::Waypoints(WaypointPath::try_new(Vec3::zeros(), &waypoints, 0.4, 30f64.to_radians()).expect("a valid path"));
    let cfg = SimConfig::try_new(100.0, 0.001, 1, 0.01).expect("valid timing");
    let x0 = initial_state(&driver, Vec3::zeros());
    let mut samples = Vec::new();
    let report = run(&plant, &mut driver, &reference, &cfg, x0, |s| samples.push(*s));
    let summary = summarize(&samples, &reference, &report);
    println!("custom square: {} in {} steps", summary.outcome, summary.steps);
    for r in &summary.ramps {
        println!(
            "  {} ramp {:5.1}-{:5.1} s: error at its end {:.3} m, overshoot {:.3} m",
            r.axis, r.t_start_s, r.t_end_s, r.ramp_error_m, r.overshoot_m
        );
    }
    let last = samples.last().expect("samples");
    println!(
        "  final position {:.3?} m, yaw {:.2} deg, max inclination {:.2} deg",
        last.position_g.as_slice(),
        last.attitude.yaw_rad.to_degrees(),
        summary.max_inclination_deg
    );
    assert!(summary.final_position_error_m.unwrap() < 0.05, "the airship did not reach the last waypoint");
}
