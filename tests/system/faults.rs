//! Rotor faults (issue 19): the plant's fault models against closed forms, and the closed loop
//! with and without detection of a rotor lost in the paper flight.

use airship_scenario::{FaultSpec, FaultType};
use airship_system_tests::{raw, valid};

fn fault(rotor: usize, at_s: f64, kind: FaultType, detected: bool) -> FaultSpec {
    let effectiveness = (kind == FaultType::LossOfEffectiveness).then_some(0.5);
    FaultSpec { rotor, at_s, kind, effectiveness, detected, detection_delay_s: 0.2 }
}

fn fly(name: &str, faults: Vec<FaultSpec>) -> airship_scenario::flight::Flight {
    let mut s = raw(name);
    s.faults = faults;
    valid(s).fly().expect("flies")
}

/// A rotor switched off spins down as eq. (4) with a zero command says:
/// `omega(t) = omega(t_f) exp(-(t - t_f) / tau)`; a stuck rotor keeps its speed while the
/// others follow their commands (the open-loop step raises rotors 1 and 2 by 5% from 1 to 3 s).
#[test]
fn an_off_rotor_spins_down_with_its_time_constant_and_a_stuck_one_holds_its_speed() {
    let f = fly("open_loop_rotor_step", vec![fault(3, 1.0, FaultType::Off, false), fault(1, 0.5, FaultType::Stuck, false)]);
    let tau = 0.01;
    let at = |t: f64| f.samples.iter().find(|s| (s.t_s - t).abs() < 1e-9).expect("an output sample at t");
    let w_f = at(1.0).rotor_speeds_rad_s[2];
    assert!(w_f > 600.0, "spinning before the fault: {w_f}");
    for s in f.samples.iter().filter(|s| s.t_s >= 1.0 && s.t_s <= 1.1) {
        let want = w_f * (-(s.t_s - 1.0) / tau).exp();
        // RK4 at h = tau / 10: relative error below 1e-6 of the initial speed
        assert!((s.rotor_speeds_rad_s[2] - want).abs() <= 1e-6 * w_f, "t {}: {} vs {want}", s.t_s, s.rotor_speeds_rad_s[2]);
    }
    let stuck = at(0.5).rotor_speeds_rad_s[0];
    for s in f.samples.iter().filter(|s| s.t_s >= 0.5) {
        assert!((s.rotor_speeds_rad_s[0] - stuck).abs() <= 1e-9 * stuck, "rotor 1 at t {}", s.t_s);
    }
    // rotor 2 (healthy) did follow the 5% step
    assert!(at(2.9).rotor_speeds_rad_s[1] > 1.04 * at(0.9).rotor_speeds_rad_s[1]);
}

/// No fault: the flight is the same, bit for bit, as with a fault that never happens before
/// the end (the fault machinery changes nothing until a fault's time comes).
#[test]
fn a_fault_after_the_end_changes_no_bit() {
    let a = fly("paper_nominal", vec![]);
    let b = fly("paper_nominal", vec![fault(2, 1e9, FaultType::Off, true)]);
    assert_eq!(a.samples.len(), b.samples.len());
    assert!(a.samples.iter().zip(&b.samples).all(|(x, y)| x == y));
}

/// Rotor 1 off at 25 s of the paper flight. Told after 0.2 s, both controllers re-allocate
/// without it and keep flying (Santos–Cunha: peak inclination ~25 deg, position held to within
/// 0.1 m at 50 s; Hua: within 0.7 m throughout) while the yaw drifts: with rotor 1 lost, rotor 4
/// must idle to hover, and one sense of yaw torque is lost (`airship_model::fault_tolerant`).
/// Never told, the Santos–Cunha law keeps allocating to the dead rotor and the airship turns over.
#[test]
fn losing_rotor_1_is_survived_with_detection_and_not_without() {
    let err = |s: &airship_sim::Sample| s.reference_g.map_or(0.0, |r| (r - s.position_g).norm());
    let after = |f: &airship_scenario::flight::Flight| f.samples.iter().filter(|s| s.t_s >= 25.0).cloned().collect::<Vec<_>>();
    for name in ["paper_nominal", "paper_nominal_hua"] {
        let told = fly(name, vec![fault(1, 25.0, FaultType::Off, true)]);
        assert!(matches!(told.report.outcome, airship_sim::RunOutcome::Completed), "{name}: {:?}", told.report.outcome);
        let s = after(&told);
        let peak_inclination = told.summary.max_inclination_deg;
        assert!(peak_inclination < 30.0, "{name}: inclination {peak_inclination}");
        let at50 = s.iter().find(|x| (x.t_s - 50.0).abs() < 1e-9).unwrap();
        assert!(err(at50) < 0.2, "{name}: error at 50 s {}", err(at50));
        // rotor 4 mostly idles once the allocation knows rotor 1 is gone (it hovers at 704 rad/s
        // healthy; it turns only when the torque asked for needs it)
        let w4: Vec<f64> = s.iter().filter(|x| x.t_s > 30.0 && x.t_s < 45.0).map(|x| x.rotor_speeds_rad_s[3]).collect();
        let idle = w4.iter().filter(|w| **w < 1.0).count() as f64 / w4.len() as f64;
        assert!(idle > 0.5, "{name}: rotor 4 idle {:.0}% of 30-45 s", 100.0 * idle);
    }
    let blind = fly("paper_nominal", vec![fault(1, 25.0, FaultType::Off, false)]);
    let worst = after(&blind).iter().map(|x| x.attitude.as_vector()[0].abs().to_degrees()).fold(0.0, f64::max);
    assert!(worst > 90.0, "undetected, the Santos–Cunha flight turns over (roll reached {worst} deg)");
}

/// Flights with different fault schedules share a batch of SIMD lanes (a faulty realization
/// beside a healthy one, each lane with its own faults, detections and re-allocation), and each
/// lane carries the bits of its flight alone: every output sample up to its own end, and how it
/// ended. For both laws in lanes, the Santos–Cunha law also as one scalar law per lane
/// (`PerLane`), in four and in eight lanes. An undetected loss tilts its own lane, not the
/// healthy ones.
#[test]
fn lanes_with_different_faults_have_the_bits_of_flights_alone() {
    use FaultType::*;
    use airship_math::{F64x4, F64x8};
    use airship_plant::{AirshipModel, AirshipState, PlantKernel};
    use airship_scenario::ValidatedScenario;
    use airship_sim::{Driver, LaneDriver, LaneLoop, LaneWinds, RunOutcome, Sample};
    let schedules: Vec<Vec<FaultSpec>> = vec![
        vec![],
        vec![fault(1, 5.0, Off, true)],
        vec![fault(3, 3.0, Stuck, false)],
        vec![fault(5, 4.0, LossOfEffectiveness, true)],
        vec![fault(2, 2.0, Off, false)],
        vec![fault(6, 2.0, LossOfEffectiveness, true), fault(4, 7.0, Off, true)],
        vec![fault(1, 1.0, Stuck, true)],
        vec![],
    ];
    /// Each lane's outcome and peak |roll|, |pitch| (deg).
    fn check<T: LaneLoop>(name: &str, per_lane: bool, schedules: &[Vec<FaultSpec>]) -> Vec<(RunOutcome, f64)> {
        let scenarios: Vec<ValidatedScenario> = schedules[..T::LANES]
            .iter()
            .map(|f| {
                let mut s = raw(name);
                s.simulation.t_final_s = 12.0;
                s.faults = f.clone();
                valid(s)
            })
            .collect();
        let alone: Vec<airship_scenario::flight::Flight> = scenarios.iter().map(|s| s.fly().expect("flies")).collect();
        let models: Vec<AirshipModel> = scenarios.iter().map(|s| s.plant().unwrap()).collect();
        let kernel = PlantKernel::<T>::gather(&models.iter().collect::<Vec<_>>()).expect("lanes with different faults gather");
        assert!(kernel.any_fault());
        let s = &scenarios[0];
        let x0 = AirshipState::try_gather(&vec![s.initial_state(&s.driver()); T::LANES]).unwrap();
        let mut driver = if per_lane {
            LaneDriver::<T>::per_lane(|_| match s.driver() {
                Driver::SantosCunha(c) => Driver::Controller(c),
                d => d,
            })
        } else {
            LaneDriver::<T>::new(|| s.driver())
        };
        assert_eq!(matches!(driver, LaneDriver::PerLane(_)), per_lane);
        let mut lanes: Vec<Vec<Sample>> = vec![Vec::new(); T::LANES];
        let reports = driver.fly(&kernel, s.reference(), &s.sim_config(), x0, None::<&mut LaneWinds>, |x, alive| {
            for (l, v) in lanes.iter_mut().enumerate().filter(|(l, _)| alive & (1 << l) != 0) {
                v.push(x.lane(l));
            }
        });
        for l in 0..T::LANES {
            assert_eq!(reports[l].outcome, alone[l].report.outcome, "{name} lane {l} of {}: outcome", T::LANES);
            assert_eq!(lanes[l].len(), alone[l].samples.len(), "{name} lane {l}: samples");
            assert!(lanes[l] == alone[l].samples, "{name} lane {l} of {} (per lane {per_lane}): samples differ", T::LANES);
        }
        let peak =
            |v: &[Sample]| v.iter().map(|x| x.attitude.roll_rad.abs().max(x.attitude.pitch_rad.abs()).to_degrees()).fold(0.0, f64::max);
        (0..T::LANES).map(|l| (reports[l].outcome.clone(), peak(&lanes[l]))).collect()
    }
    for name in ["paper_nominal", "paper_nominal_hua"] {
        check::<F64x4>(name, false, &schedules);
        let outcomes = check::<F64x8>(name, false, &schedules);
        if name == "paper_nominal" {
            check::<F64x8>(name, true, &schedules);
            // rotor 2 lost unseen at 2 s: that lane tilts (7.3 deg by 12 s), the two healthy lanes
            // beside it fly the healthy flight (2.5 deg)
            assert!(outcomes[4].1 > 2.0 * outcomes[0].1 && outcomes[0].1 == outcomes[7].1 && outcomes[0].1 < 3.0, "{outcomes:?}");
            assert!(outcomes.iter().all(|o| matches!(o.0, RunOutcome::Completed)), "{outcomes:?}");
        }
    }
}
