//! The Hua–Hamel–Morin–Samson controller on the paper's ducted-fan VTOL (sec. 5), with the
//! reproduction's plant and wind (docs/reproduction.md); issue 5 acceptance.

use airship_control::hua::{GammaEstimate, HuaGains, HuaMode, Integrator, ThrustSign, gamma_estimate, gamma_terms};
use airship_math::{Mat3, Vec3};
use airship_plant::vtol::{VtolModel, VtolParams, VtolState};
use airship_sim::SimConfig;
use airship_sim::vtol::{HuaVtolController, VtolReference, VtolSample, VtolWind, hua_state, propagate, run_vtol};

fn sim1(integrator: Integrator, eta: f64, delta: f64, est: GammaEstimate) -> Vec<VtolSample> {
    let plant = VtolModel::new(&VtolParams::paper_true()).unwrap();
    let wind = VtolWind::Steps { steps: vec![(30.0, [4.0, 0.0, 0.0]), (70.0, [8.0, 0.0, 0.0])] };
    let cfg = SimConfig::try_new(120.0, 0.001, 1, 0.01).unwrap();
    let x0 =
        VtolState { position_i: Vec3::new(8.0, 5.0, -8.0), velocity_i: Vec3::zeros(), rotation: Mat3::identity(), omega_b: Vec3::zeros() };
    let gains = HuaGains { h_eta_m_s2: eta, delta_m: delta, ..HuaGains::paper() };
    let ctl = HuaVtolController {
        gains,
        mode: HuaMode::Position { integrator },
        estimate: est,
        thrust: ThrustSign::Unidirectional,
        omega_d3_rad_s: 0.0,
        nominal: VtolParams::paper_nominal(),
    };
    let mut out = Vec::new();
    let rep = run_vtol(&plant, &ctl, &VtolReference::Point { position_m: [0.0; 3] }, &wind, &cfg, x0, |s| out.push(*s));
    // the whole flight, so that a bound on the largest error over a window cannot hold vacuously
    assert_eq!(rep.outcome, airship_sim::RunOutcome::Completed);
    assert_eq!(out.len(), cfg.n_samples());
    out
}

fn gravity() -> GammaEstimate {
    GammaEstimate::Constant { value: [0.0, 0.0, 9.8] }
}

fn err_at(s: &[VtolSample], t: f64) -> f64 {
    s.iter().find(|x| (x.t_s - t).abs() < 1e-6).unwrap().position_i.norm()
}

/// Largest error over `[t0, t1]`.
fn max_err(s: &[VtolSample], t0: f64, t1: f64) -> f64 {
    s.iter().filter(|x| x.t_s >= t0 && x.t_s <= t1).map(|x| x.position_i.norm()).fold(0.0, f64::max)
}

#[test]
fn sim1_without_integral_settles_with_an_offset_in_each_wind_phase() {
    let s = sim1(Integrator::Off, 12.0, 8.0, gravity());
    for (t_settled, t_end) in [(25.0, 29.99), (65.0, 69.99), (115.0, 119.99)] {
        let (a, b) = (err_at(&s, t_settled), err_at(&s, t_end));
        assert!(b > 0.3, "no offset at {t_end}: {b}");
        assert!((a - b).abs() < 0.01, "not settled by {t_settled}: {a} vs {b}");
    }
}

#[test]
fn sim1_with_integral_returns_to_the_point_after_each_wind_step() {
    // eta = 12, Delta = 8: back within 5 cm 30 s after each of the first two steps...
    let s = sim1(Integrator::Bounded, 12.0, 8.0, gravity());
    assert!(max_err(&s, 25.0, 30.0) < 0.05);
    assert!(max_err(&s, 60.0, 70.0) < 0.05);
    // ...but in the 8 m/s phase the apparent-acceleration error |c| (about 6.6 m/s^2 plus the
    // mass error seen through u = T/m) needs |z*| above Delta = 8: a residual offset remains
    let residual = max_err(&s, 100.0, 120.0);
    assert!(residual > 0.1, "{residual}");
    // Delta = 9 removes it
    let s9 = sim1(Integrator::Bounded, 12.0, 9.0, gravity());
    assert!(max_err(&s9, 100.0, 120.0) < 0.05);
    // with the on-line estimate (eta = 6, Delta = 1) every phase returns within 5 cm in 30 s
    let so = sim1(Integrator::Bounded, 6.0, 1.0, GammaEstimate::Observer { bandwidth_rad_s: 5.0 });
    for (t0, t1) in [(25.0, 30.0), (60.0, 70.0), (100.0, 120.0)] {
        assert!(max_err(&so, t0, t1) < 0.05, "observer, [{t0}, {t1}]: {}", max_err(&so, t0, t1));
    }
}

#[test]
fn sim1_eta_6_without_estimate_diverges_in_the_8_m_s_wind() {
    let s = sim1(Integrator::Bounded, 6.0, 1.0, gravity());
    let (e100, e120) = (err_at(&s, 100.0), err_at(&s, 119.99));
    assert!(e120 > 10.0 && e120 > e100 + 5.0, "{e100} -> {e120}");
}

fn sim2_controller() -> HuaVtolController {
    HuaVtolController {
        gains: HuaGains { h_eta_m_s2: 6.0, delta_m: 1.0, ..HuaGains::paper() },
        mode: HuaMode::Position { integrator: Integrator::Bounded },
        estimate: GammaEstimate::Observer { bandwidth_rad_s: 5.0 },
        thrust: ThrustSign::Unidirectional,
        omega_d3_rad_s: 0.0,
        nominal: VtolParams::paper_nominal(),
    }
}

fn sim2() -> (VtolModel, VtolReference, Vec<VtolSample>, airship_sim::vtol::VtolReport) {
    let plant = VtolModel::new(&VtolParams { thrust_max_n: Some(56.5), torque_ratio_max: Some(0.3), ..VtolParams::paper_true() }).unwrap();
    let r = VtolReference::Helix { center_m: [0.0; 3], radius_m: 10.0, rate_rad_s: std::f64::consts::PI / 10.0, vertical_speed_m_s: -1.0 };
    let x0 = VtolState {
        position_i: Vec3::new(45.0, 50.0, -10.0),
        velocity_i: Vec3::zeros(),
        rotation: Mat3::identity(),
        omega_b: Vec3::zeros(),
    };
    let cfg = SimConfig::try_new(100.0, 0.001, 1, 0.01).unwrap();
    let mut out = Vec::new();
    let rep = run_vtol(&plant, &sim2_controller(), &r, &VtolWind::Sim2 { t0_s: 10.0 }, &cfg, x0, |s| out.push(*s));
    // the whole flight, as in sim1
    assert_eq!(rep.outcome, airship_sim::RunOutcome::Completed);
    assert_eq!(out.len(), cfg.n_samples());
    (plant, r, out, rep)
}

#[test]
fn sim2_spiral_error_decreases_from_61_8_m_and_stays_small() {
    let (_, _, s, rep) = sim2();
    let e = |x: &VtolSample| (x.position_i - x.reference_i).norm();
    assert!((e(&s[0]) - 61.85).abs() < 0.01, "{}", e(&s[0]));
    // decreasing over the approach (10 s windows)
    for k in 0..4 {
        assert!(e(&s[(k + 1) * 1000]) < e(&s[k * 1000]) - 5.0);
    }
    let late = s.iter().filter(|x| x.t_s >= 50.0).map(e).fold(0.0, f64::max);
    assert!(late < 1.0, "max error over the last 50 s: {late}");
    assert!(rep.thrust_saturated as f64 / (rep.control_samples as f64) < 0.05);
}

/// The analytic gammadot (eqs. 17-21 differentiated, zdddot and d/dt h(|y|^2) y included, the
/// observer's gammahat dynamics, the reference jerk) equals a central finite difference of gamma
/// along the closed-loop solution (the joint plant + controller ODE advanced by +-h with the held inputs).
#[test]
fn analytic_gammadot_matches_finite_difference() {
    let (plant, r, s, _) = sim2();
    let ctl = sim2_controller();
    let h = 1e-4;
    let mut checked = 0;
    for x in s.iter().filter(|x| x.t_s > 0.5).step_by(397) {
        let g_at = |dt: f64| {
            let (st, c) = propagate(&plant, &ctl, &r, x.t_s, &x.state, &x.internal, x.thrust_n, &x.torque_b, &x.wind_i, dt);
            let hs = hua_state(&st);
            let (gh, ghd) = gamma_estimate(&ctl.estimate, &hs, &c);
            gamma_terms(&ctl.gains, &ctl.mode, &hs, &r.at(x.t_s + dt), &c, &gh, &ghd).gamma
        };
        let fd = (g_at(h) - g_at(-h)) / (2.0 * h);
        let an = x.command.terms.gamma_dot;
        let rel = (fd - an).norm() / an.norm().max(1e-3);
        assert!(rel < 1e-6, "t = {}: analytic {an:?} vs finite difference {fd:?} (rel {rel:e})", x.t_s);
        checked += 1;
    }
    assert!(checked >= 20);
}

fn calm_run(mode: HuaMode, thrust: ThrustSign, reference: VtolReference, t_f: f64) -> Vec<VtolSample> {
    calm_run_on(VtolParams::paper_true(), mode, thrust, reference, t_f)
}

fn calm_run_on(params: VtolParams, mode: HuaMode, thrust: ThrustSign, reference: VtolReference, t_f: f64) -> Vec<VtolSample> {
    let plant = VtolModel::new(&params).unwrap();
    let ctl = HuaVtolController {
        gains: HuaGains::paper(),
        mode,
        estimate: gravity(),
        thrust,
        omega_d3_rad_s: 0.0,
        nominal: VtolParams::paper_nominal(),
    };
    let x0 =
        VtolState { position_i: Vec3::new(3.0, -2.0, -5.0), velocity_i: Vec3::zeros(), rotation: Mat3::identity(), omega_b: Vec3::zeros() };
    let mut out = Vec::new();
    let rep = run_vtol(&plant, &ctl, &reference, &VtolWind::Calm, &SimConfig::try_new(t_f, 0.001, 1, 0.01).unwrap(), x0, |s| out.push(*s));
    assert_eq!(rep.outcome, airship_sim::RunOutcome::Completed);
    out
}

/// Every law of the paper stabilises its own objective on the VTOL (calm air, the model errors
/// of docs/reproduction.md, gammahat_e = g e3): Prop. 1 the thrust direction, Prop. 2 the velocity up to the
/// bias the model error causes, Prop. 3 the velocity exactly (its integral absorbs the bias),
/// Prop. 4 (bidirectional thrust) and Prop. 5 (unidirectional) the position.
#[test]
fn every_law_reaches_its_objective() {
    // Prop. 1: align the thrust axis (R e3, body z down) with a direction 10 deg off the vertical;
    // the law is kinematic (it commands omega only), so the aerodynamic moment that builds up
    // as the vehicle accelerates sideways is switched off here
    let dir = Vec3::new(10f64.to_radians().sin(), 0.0, 10f64.to_radians().cos());
    let no_aero = VtolParams { aero_k: [0.0; 4], momentum_drag: 0.0, ..VtolParams::paper_true() };
    let s = calm_run_on(
        no_aero,
        HuaMode::ThrustDirection { direction: dir.into(), k: 4.0, thrust_accel_m_s2: 9.8 },
        ThrustSign::Unidirectional,
        VtolReference::Point { position_m: [0.0; 3] },
        10.0,
    );
    let last = s.last().unwrap();
    let angle = (last.state.rotation.column(2).into_owned().dot(&dir)).clamp(-1.0, 1.0).acos().to_degrees();
    assert!(angle < 0.1, "thrust direction off by {angle} deg");
    // Props. 2 and 3: climb at 1 m/s (a helix of zero radius)
    let climb = VtolReference::Helix { center_m: [0.0; 3], radius_m: 0.0, rate_rad_s: 0.0, vertical_speed_m_s: -1.0 };
    let verr = |s: &[VtolSample]| {
        let x = s.last().unwrap();
        (x.state.velocity_i - Vec3::new(0.0, 0.0, -1.0)).norm()
    };
    let p2 = calm_run(HuaMode::Velocity, ThrustSign::Unidirectional, climb.clone(), 40.0);
    let p3 = calm_run(HuaMode::VelocityIntegral, ThrustSign::Unidirectional, climb, 40.0);
    assert!(verr(&p2) > 0.05, "Prop. 2 should keep the bias of the mass error: {}", verr(&p2));
    assert!(verr(&p3) < 1e-3, "Prop. 3 velocity error {}", verr(&p3));
    // Prop. 4 (u may be negative) and Prop. 5 (u >= 0), with the integrator: back to the point
    for thrust in [ThrustSign::Bidirectional, ThrustSign::Unidirectional] {
        let s =
            calm_run(HuaMode::Position { integrator: Integrator::Bounded }, thrust, VtolReference::Point { position_m: [0.0; 3] }, 60.0);
        let e = s.last().unwrap().position_i.norm();
        assert!(e < 1e-3, "position law ({thrust:?}): {e}");
        if thrust == ThrustSign::Unidirectional {
            assert!(s.iter().all(|x| x.command.u >= 0.0));
        }
    }
}
