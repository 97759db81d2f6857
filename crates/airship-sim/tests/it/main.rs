//! Closed-loop tests of the Santos–Cunha hierarchy on the true plant, against
//! closed-form truths of the law (issue 3 acceptance).

use airship_control::SantosCunhaGains;
use airship_math::Vec3;
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};
use airship_sim::{Reference, Sample, SimConfig, Waypoint, WaypointPath, initial_state, nominal_model, run, summarize};

use airship_sim::Driver;
use airship_sim::fixtures::{paper_driver as driver, paper_nominal, paper_reference};

fn fly(reference: &Reference, cfg: &SimConfig) -> (Vec<Sample>, airship_sim::RunReport) {
    let plant = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let mut d = driver();
    let x0 = initial_state(&d, Vec3::zeros());
    let mut samples = Vec::new();
    let rep = run(&plant, &mut d, reference, cfg, x0, |s| samples.push(*s));
    // every test here measures a whole flight: one that stopped early would leave fewer (and
    // only finite) samples, and a bound on their largest value would hold vacuously
    assert_eq!(rep.outcome, airship_sim::RunOutcome::Completed);
    assert_eq!(samples.len(), cfg.n_samples());
    (samples, rep)
}

/// On a ramp at constant speed v the unsaturated law (eq. 33) reaches
/// `m K1 (rbar - r) = m K2 v` (zero net force, zero acceleration): `e = v K2 / K1`.
#[test]
fn long_ramp_steady_state_error_is_v_k2_over_k1() {
    let g = SantosCunhaGains::paper();
    let cfg = SimConfig::try_new(60.0, 0.001, 1, 0.01).unwrap();
    for axis in 0..3 {
        let mut end = [0.0; 3];
        end[axis] = 30.0;
        let r = Reference::Waypoints(WaypointPath::try_new(Vec3::zeros(), &[Waypoint { position_m: end, hold_s: 0.0 }], 0.5, 0.0).unwrap());
        let (s, rep) = fly(&r, &cfg);
        assert_eq!(rep.outcome, airship_sim::RunOutcome::Completed);
        let last = s.last().unwrap();
        let err = last.reference_g.unwrap()[axis] - last.position_g[axis];
        let expected = 0.5 * g.k2_per_s[axis] / g.k1_per_s2[axis];
        assert!(((err - expected) / expected).abs() < 0.01, "axis {axis}: error {err}, closed form {expected}");
    }
}

#[test]
fn hover_at_origin_does_not_drift() {
    let r = Reference::Point { position_g: Vec3::zeros(), heading_rad: 0.0 };
    let (s, _) = fly(&r, &SimConfig::paper());
    let drift = s.iter().map(|x| x.position_g.norm()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "drift {drift:e} m");
}

/// A ramp the flight does not reach the end of is not summarized (its end error, overshoot and
/// settling were reported from samples that do not exist: "settled in 0.00 s" for ramps that
/// had not begun), but counted. The paper's legs are 5 m at 0.5 m/s: 0-10, 10-20, 20-30 s.
#[test]
fn ramps_that_end_after_the_flight_are_counted_not_summarized() {
    let r = paper_reference();
    for (t_f, flown, after) in [(15.0, 1, 2), (5.0, 0, 3), (30.0, 3, 0)] {
        let (s, rep) = fly(&r, &SimConfig::try_new(t_f, 0.001, 1, 0.01).unwrap());
        let sum = summarize(&s, &r, &rep);
        assert_eq!((sum.ramps.len(), sum.ramps_after_flight), (flown, after), "t_f = {t_f} s");
        assert!(sum.ramps.iter().all(|m| m.t_end_s <= t_f), "{:?}", sum.ramps);
    }
}

#[test]
fn paper_nominal_summary() {
    let r = paper_reference();
    let (s, rep) = fly(&r, &SimConfig::paper());
    let sum = summarize(&s, &r, &rep);
    let g = SantosCunhaGains::paper();
    // hover thrust command: m g - V g rho_air at t = 0
    let nominal = nominal_model(&AirshipParams::paper(), Atmosphere::NOMINAL);
    let t0 = s[0].control.unwrap().thrust_n;
    assert!(((t0 - nominal.hover_thrust_n()) / nominal.hover_thrust_n()).abs() < 1e-6);
    assert!((nominal.hover_thrust_n() - 38.1494).abs() < 1e-3);
    assert!(sum.max_inclination_deg < g.max_inclination_deg, "{}", sum.max_inclination_deg);
    let tmax = sum.torque_cmd_max_abs_nm.unwrap();
    for i in 0..3 {
        assert!(tmax[i] < g.torque_max_nm[i], "torque axis {i}: {}", tmax[i]);
    }
    // the paper's qualitative claims: no overshoot, settling within the flight
    for ramp in &sum.ramps {
        assert!(ramp.overshoot_m < 0.05, "{ramp:?}");
        assert!(ramp.settling_time_5cm_s.is_some(), "{ramp:?}");
    }
    // "a steady-state error of about 2 m" on the ramps (sec. 4.2); ours are 10 s ramps,
    // which end before the error settles to v K2/K1 = 2.0 / 2.5 / 2.1 m
    for ramp in &sum.ramps {
        assert!((1.5..2.6).contains(&ramp.ramp_error_m), "{ramp:?}");
    }
    assert!(sum.final_position_error_m.unwrap() < 0.05);
}

/// With the control rate fixed at 1 kHz (commands held over the period), 1, 2, 4 RK4
/// substeps converge to the sampled-data solution at 4th order.
#[test]
fn substeps_converge_at_fourth_order() {
    let r = paper_reference();
    let end = |n: usize| {
        let cfg = SimConfig::try_new(12.0, 0.001, n, 0.01).unwrap();
        let (s, _) = fly(&r, &cfg);
        s.last().unwrap().position_g
    };
    let (p1, p2, p4, p16) = (end(1), end(2), end(4), end(16));
    let (e1, e2, e4) = ((p1 - p16).norm(), (p2 - p16).norm(), (p4 - p16).norm());
    let (r1, r2) = (e1 / e2, e2 / e4);
    assert!((12.0..20.0).contains(&r1) && (12.0..20.0).contains(&r2), "ratios {r1} {r2}: {e1:e} {e2:e} {e4:e}");
}

/// A controller that hides its type: the loop cannot inline it and calls `update` each sample.
struct Opaque(airship_control::SantosCunha);

impl airship_control::Controller for Opaque {
    fn name(&self) -> &str {
        "opaque"
    }
    fn update(
        &mut self,
        t_s: f64,
        m: &airship_control::Measurement,
        r: &airship_control::ReferenceSample,
    ) -> airship_control::ControlOutput {
        self.0.update(t_s, m, r)
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn initial_rotor_commands(&self) -> nalgebra::Vector6<f64> {
        self.0.initial_rotor_commands()
    }
}

/// The Santos–Cunha law inlined into the loop gives the bits of the same law called through
/// `Controller::update` (the dynamic path every other controller takes), sample for sample.
#[test]
fn inlined_santos_cunha_equals_the_dynamic_call() {
    let (plant, mut driver, reference, _) = paper_nominal();
    let cfg = SimConfig::try_new(12.0, 0.001, 1, 0.01).unwrap();
    let Driver::SantosCunha(sc) = &driver else { panic!("the paper driver is the Santos–Cunha law") };
    let sc = sc.as_ref().clone();
    let mut opaque = Driver::Controller(Box::new(Opaque(sc)));
    let x0 = initial_state(&driver, nalgebra::Vector3::zeros());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let ra = run(&plant, &mut driver, &reference, &cfg, x0, |s| a.push(*s));
    let rb = run(&plant, &mut opaque, &reference, &cfg, x0, |s| b.push(*s));
    assert_eq!(a.len(), 1201);
    assert_eq!(a, b);
    assert_eq!(ra.final_state, rb.final_state);
    assert_eq!(ra.saturation_counts, rb.saturation_counts);
}

/// A rotation rate the integration step cannot follow drives the attitude matrix off SO(3):
/// at 900 rad/s (inside the rate envelope of 1000 rad/s) one 10 ms step turns the body by 9 rad,
/// the RK4 update of `Ddot = -[Omega x] D` is then far from a rotation, and one polar correction
/// per step cannot bring it back. The loop reports that as its own reason, not as a non-finite
/// state or an envelope exit (already at 1 ms steps, 0.9 rad per step, the deviation is 3e-5); at
/// 0.1 ms steps (0.09 rad per step) the same spin stays on SO(3) to rounding.
#[test]
fn an_attitude_off_so3_is_its_own_divergence_reason() {
    use airship_sim::{DivergenceReason, RunOutcome};
    let plant = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let spin = |dt: f64| {
        let mut d = driver();
        let mut x0 = initial_state(&d, Vec3::zeros());
        x0.angular_velocity_b = Vec3::new(900.0, 0.0, 0.0);
        let cfg = SimConfig::try_new(0.2, dt, 1, dt.max(0.01)).unwrap();
        run(&plant, &mut d, &paper_reference(), &cfg, x0, |_| {})
    };
    let rep = spin(0.01);
    match rep.outcome {
        RunOutcome::Diverged { reason: DivergenceReason::AttitudeLeftSo3 { deviation }, .. } => {
            assert!(deviation > airship_sim::SO3_TOLERANCE && deviation.is_finite(), "{deviation}");
        }
        other => panic!("expected the SO(3) reason, got {other:?}"),
    }
    assert!(matches!(spin(0.001).outcome, RunOutcome::Diverged { reason: DivergenceReason::AttitudeLeftSo3 { .. }, .. }));
    let fine = spin(0.0001);
    let d = fine.final_state.attitude;
    assert!((d.transpose() * d - airship_math::Mat3::identity()).amax() < 1e-12, "{:?}", fine.outcome);
    // and the reason's text names what happened
    let text = DivergenceReason::AttitudeLeftSo3 { deviation: 0.25 }.to_string();
    assert!(text.contains("SO(3)") && text.contains("2.500e-1"), "{text}");
}

/// The saturation counts against the samples: with an output at every control instant, the
/// loop's per-channel count is the number of applied samples whose flags have *some* axis set
/// (counted from the samples here), no more (a sample with two axes clamped counts once), and
/// the per-axis counts are each axis's own. A 30 m step of the reference saturates the force on
/// several axes at once, so the sum over the axes exceeds the channel count.
#[test]
fn saturation_counts_count_samples_not_axes() {
    let plant = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let mut d = driver();
    let cfg = SimConfig::try_new(6.0, 0.001, 1, 0.001).unwrap();
    let r = Reference::Point { position_g: Vec3::new(30.0, -30.0, 20.0), heading_rad: 0.0 };
    let x0 = initial_state(&d, Vec3::zeros());
    let mut flags = Vec::new();
    let rep = run(&plant, &mut d, &r, &cfg, x0, |s| flags.push(s.control.unwrap().saturation));
    flags.pop(); // the last sample's command is never applied
    assert_eq!(flags.len(), rep.control_samples);
    let c = rep.saturation_counts;
    let any = |f: &dyn Fn(&airship_control::SaturationFlags) -> bool| flags.iter().filter(|s| f(s)).count();
    assert_eq!(c.force, any(&|s| s.force.iter().any(|&b| b)));
    assert_eq!(c.torque, any(&|s| s.torque.iter().any(|&b| b)));
    assert_eq!(c.rotor, any(&|s| s.rotor));
    for a in 0..3 {
        assert_eq!(c.force_axis[a], any(&|s| s.force[a]));
        assert_eq!(c.torque_axis[a], any(&|s| s.torque[a]));
    }
    assert!(c.force_axis.iter().sum::<usize>() > c.force, "{c:?}: the step should clamp several axes at once");
    let fr = c.channel_fractions(rep.control_samples);
    assert!(fr.iter().all(|x| (0.0..=1.0).contains(x)), "{fr:?}");
}
