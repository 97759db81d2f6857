//! The paper-nominal flight end to end, from the scenario file (issue 3 acceptance).

use airship_scenario::DriverSpec;
use airship_sim::{RunOutcome, run, summarize};
use airship_system_tests::{raw, scenario, valid};

#[test]
fn paper_nominal_from_file_meets_the_papers_claims() {
    let s = scenario("paper_nominal");
    let (samples, sum) = fly(&s, s.atmosphere);
    assert_eq!(samples.len(), 6001);
    let DriverSpec::SantosCunha { gains } = &s.driver else { panic!("controller") };
    // hover thrust = m g - V g rho_air with Table 1's constants, computed here from scratch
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

fn fly(s: &airship_scenario::ValidatedScenario, atm: airship_plant::Atmosphere) -> (Vec<airship_sim::Sample>, airship_sim::FlightSummary) {
    let cfg = s.sim_config();
    let plant = s.plant_at(atm).unwrap();
    let mut driver = s.driver();
    let reference = s.reference();
    let x0 = s.initial_state(&driver);
    let mut samples = Vec::new();
    let rep = run(&plant, &mut driver, reference, &cfg, x0, |x| samples.push(*x));
    assert_eq!(rep.outcome, RunOutcome::Completed);
    let sum = summarize(&samples, reference, &rep);
    (samples, sum)
}

/// Issue 5: the Hua position law flies the paper waypoints with zero steady-state error on the
/// flat parts, the inclination below phi_max and the torques inside T_max.
#[test]
fn hua_law_flies_the_paper_waypoints() {
    // the last flat part held for 90 s instead of 30, so that the slow integrator mode
    // (lambda_0 = 0.35 1/s) reaches its steady state
    let mut s = raw("paper_nominal_hua");
    s.simulation.t_final_s = 120.0;
    let s = valid(s);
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
    let mut hua = raw("paper_nominal_hua");
    hua.simulation.t_final_s = 120.0;
    let hua = valid(hua);
    let (s2, _) = fly(&hua, atm);
    let e = (s2.last().unwrap().reference_g.unwrap() - s2.last().unwrap().position_g).norm();
    assert!(e < 1e-3, "Hua residual {e} m");
}

/// Flies a scenario (its own atmosphere) and returns its samples.
fn fly_samples(s: &airship_scenario::ValidatedScenario) -> Vec<airship_sim::Sample> {
    let plant = s.plant().unwrap();
    let mut driver = s.driver();
    let reference = s.reference();
    let cfg = s.sim_config();
    let mut samples = Vec::new();
    let x0 = s.initial_state(&driver);
    let rep = run(&plant, &mut driver, reference, &cfg, x0, |x| samples.push(*x));
    assert_eq!(rep.outcome, RunOutcome::Completed, "{}", s.name);
    samples
}

/// Hua et al.'s Props. 1-3 behind the airship's controller interface, each reaching its own
/// objective (issue 22): Prop. 2 the reference velocity (0.3 m/s along x) to 1e-4 m/s; Prop. 3
/// the reference velocity (0.3, 0, 0.2) m/s in spite of a 3% lift error and the oblique hull's
/// pitch moment, which leave Prop. 2 flown on the same scenario 0.165 m/s short in climb; Prop. 1
/// the thrust direction, z_B within 1 deg of the commanded 5 deg tilt from 2 s to 8 s.
#[test]
fn hua_props_1_to_3_reach_their_objectives_on_the_airship() {
    let velocity_at_end = |samples: &[airship_sim::Sample]| samples[samples.len() - 1].velocity_g;
    let v = velocity_at_end(&fly_samples(&scenario("paper_velocity_hua")));
    assert!((v - airship_math::Vec3::new(0.3, 0.0, 0.0)).norm() < 1e-4, "Prop. 2: {v}");

    let s = scenario("paper_velocity_integral_hua");
    let target = airship_math::Vec3::new(0.3, 0.0, 0.2);
    let with_integral = (velocity_at_end(&fly_samples(&s)) - target).norm();
    let mut plain = s.clone().into_scenario();
    let DriverSpec::Hua { config } = &mut plain.driver else { panic!("a Hua driver") };
    config.law = airship_control::hua_airship::HuaAirshipLaw::Velocity;
    let plain = valid(plain);
    let without = (velocity_at_end(&fly_samples(&plain)) - target).norm();
    assert!(with_integral < 1e-3, "Prop. 3: velocity error {with_integral}");
    assert!(without > 0.1, "Prop. 2 on the same scenario keeps an error: {without}");

    let s = scenario("paper_thrust_direction_hua");
    let samples = fly_samples(&s);
    let want = airship_math::Vec3::new(5f64.to_radians().sin(), 0.0, 5f64.to_radians().cos());
    for x in samples.iter().filter(|x| x.t_s >= 2.0) {
        // z_B in G is the third row of D (eq. 42), from the logged Euler angles
        let d = airship_math::attitude_from_euler123(x.attitude.roll_rad, x.attitude.pitch_rad, x.attitude.yaw_rad);
        let z_b = d.row(2).transpose();
        let angle = z_b.dot(&want).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle < 1.0, "Prop. 1: z_B {angle} deg off the commanded direction at t = {}", x.t_s);
        assert!(x.control.unwrap().thrust_n == 38.3);
    }
}

/// The Hua law flown in lanes (`HuaAirship<F64x4>`, one source with the `f64` law) gives each lane
/// the bits of the same law flown per lane as a scalar `Controller` (`PerLane`, which calls
/// `Controller::update` of `HuaAirship<f64>`), at four different atmospheres: the lane-generic
/// law carries out in each lane exactly the operations of the scalar one.
#[test]
fn the_hua_law_in_lanes_has_the_bits_of_the_scalar_law() {
    use airship_math::F64x4;
    use airship_plant::{AirshipModel, AirshipState, Atmosphere, PlantKernel};
    use airship_sim::{Driver, LaneDriver, LaneWinds};
    let mut raw_s = raw("paper_nominal_hua");
    raw_s.simulation.t_final_s = 20.0;
    let s = valid(raw_s);
    let models: Vec<AirshipModel> = [(273.15, 78_400.0), (290.0, 90_000.0), (300.0, 95_000.0), (313.15, 101_325.0)]
        .iter()
        .map(|&(t, p)| s.plant_at(Atmosphere { temperature_k: t, pressure_pa: p }).unwrap())
        .collect();
    let refs: Vec<&AirshipModel> = models.iter().collect();
    let kernel = PlantKernel::<F64x4>::gather(&refs).unwrap();
    let cfg = s.sim_config();
    let x0 = AirshipState::try_gather(&[s.initial_state(&s.driver()); 4]).unwrap();
    let fly = |mut d: LaneDriver<F64x4>| {
        let mut bits: Vec<u64> = Vec::new();
        let reps = d.fly(&kernel, s.reference(), &cfg, x0, None::<&mut LaneWinds>, |x, _| {
            for l in 0..4 {
                let x = x.lane(l);
                let c = x.control.unwrap();
                bits.extend([x.position_g.x, x.position_g.z, x.attitude.pitch_rad, c.thrust_n, c.torque_b_nm.y].map(f64::to_bits));
            }
        });
        assert!(reps.iter().all(|r| r.outcome == RunOutcome::Completed));
        bits
    };
    let generic = LaneDriver::<F64x4>::new(|| s.driver());
    assert!(matches!(generic, LaneDriver::Hua(_)));
    let scalar_per_lane = LaneDriver::<F64x4>::new(|| match s.driver() {
        Driver::Hua(h) => Driver::Controller(h),
        other => other,
    });
    assert!(matches!(scalar_per_lane, LaneDriver::PerLane(_)));
    let (a, b) = (fly(generic), fly(scalar_per_lane));
    assert_eq!(a.len(), 2001 * 4 * 5);
    assert!(a == b, "the lane-generic Hua law differs from the scalar law");
    // and the four atmospheres did fly differently (the last sample's lanes 0 and 1)
    let n = a.len();
    assert_ne!(a[n - 20..n - 15], a[n - 15..n - 10]);
}
