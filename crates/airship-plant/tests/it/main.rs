//! Whole-plant tests against independent truth: trim equilibrium, Kirchhoff's
//! conservation laws, the rotor's closed-form response, RK4's order.

use airship_math::{Mat3, Vec3, attitude_from_euler123};
use airship_plant::rotor::rotor_step_response;
use airship_plant::{AirshipModel, AirshipParams, AirshipState, Atmosphere, RotorVector, rk4_step};

/// The shared hover trim (`airship-model`, the controllers' too) at the true plant's mass and
/// buoyancy: the tests below check that it is an equilibrium of the plant's own dynamics.
fn hover_trim(model: &AirshipModel) -> RotorVector {
    let p = model.params();
    let hover_thrust = model.mass_kg() * p.gravity_m_s2 - model.buoyancy_n();
    airship_model::hover_trim(model.allocation(), hover_thrust, &p.thrust_coeff_n_per_rad2_s2.each(), p.rotor_speed_max_rad_s).unwrap()
}

#[test]
fn hover_trim_is_an_equilibrium() {
    let model = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let w = hover_trim(&model);
    let x = AirshipState::at_rest(Vec3::zeros(), w);
    let xd = model.derivative(&x, &w);
    let all = xd
        .velocity_g
        .iter()
        .chain(xd.acceleration_g.iter())
        .chain(xd.attitude_rate.iter())
        .chain(xd.angular_acceleration_b.iter())
        .chain(xd.rotor_accelerations.iter());
    for v in all {
        assert!(v.abs() < 1e-9, "derivative component {v}");
    }
    // and the trim thrust is m g - V g rho_air = 38.149 N of docs/model.md (erratum 5)
    assert!((model.control_wrench(&w)[0] - 38.14943).abs() < 1e-4);
}

/// Kirchhoff's equations for a rigid body in ideal fluid conserve the total energy
/// `E = 1/2 nu^T (M_rb + M^a) nu + U` when the only external effort is conservative:
/// with buoyancy equal to weight the net force vanishes and the restoring torque
/// derives from `U = -d F^b (z_B . e3)`. The net force being zero, the body-plus-fluid
/// linear impulse `D^T (M_rb + M^a)_{1:3} nu` is constant in G.
#[test]
fn kirchhoff_energy_and_impulse_are_conserved() {
    let mut p = AirshipParams::paper();
    let atm = Atmosphere::NOMINAL;
    p.empty_mass_kg = p.volume_m3 * (atm.rho_air_kg_m3() - atm.rho_helium_kg_m3());
    let model = AirshipModel::new(&p, atm).unwrap();
    assert!((model.mass_kg() * p.gravity_m_s2 - model.buoyancy_n()).abs() < 1e-12);
    let stopped = RotorVector::zeros();
    let mut x = AirshipState {
        position_g: Vec3::zeros(),
        velocity_g: Vec3::new(0.8, -0.5, 0.3),
        attitude: attitude_from_euler123(0.4, -0.3, 0.2),
        angular_velocity_b: Vec3::new(0.7, -0.9, 1.3),
        rotor_speeds_rad_s: stopped,
    };
    let energy = |x: &AirshipState| model.kinetic_energy_j(x) + model.restoring_potential_j(x);
    let (e0, p0) = (energy(&x), model.linear_impulse_g(&x));
    let h = 1e-3;
    let mut max_de: f64 = 0.0;
    let mut max_dp: f64 = 0.0;
    for k in 0..10_000 {
        x = rk4_step(&x, k as f64 * h, h, |_, s| model.derivative(s, &stopped));
        max_de = max_de.max(((energy(&x) - e0) / e0).abs());
        max_dp = max_dp.max((model.linear_impulse_g(&x) - p0).norm() / p0.norm());
    }
    // the body really tumbled and drifted
    assert!(x.position_g.norm() > 1.0);
    assert!((x.attitude - attitude_from_euler123(0.4, -0.3, 0.2)).norm() > 0.5);
    assert!(max_de < 1e-8, "energy drift {max_de:e}");
    assert!(max_dp < 1e-8, "impulse drift {max_dp:e}");
}

#[test]
fn rotor_step_matches_closed_form() {
    // each rotor its own time constant: each follows its own closed form
    let taus = [0.01, 0.02, 0.005, 0.01, 0.03, 0.015];
    let p = AirshipParams { rotor_time_constant_s: airship_plant::RotorValues::Each(taus), ..AirshipParams::paper() };
    let model = AirshipModel::new(&p, Atmosphere::NOMINAL).unwrap();
    // hold the body fixed by looking only at rotor speeds: they are decoupled in eq. (4)
    let w0 = RotorVector::repeat(300.0);
    let cmd = RotorVector::from_column_slice(&[500.0, 450.0, 300.0, 100.0, 0.0, 906.0]);
    let mut x = AirshipState::at_rest(Vec3::zeros(), w0);
    let h = 1e-3;
    for k in 1..=50 {
        x = rk4_step(&x, (k - 1) as f64 * h, h, |_, s| model.derivative(s, &cmd));
        // RK4 on the linear eq. (4) multiplies the deviation by R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, z = -h/tau
        for i in 0..6 {
            let z = -h / taus[i];
            let r = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
            let target = p.rotor_speed_gain * cmd[i];
            let exact = rotor_step_response(300.0, cmd[i], p.rotor_speed_gain, taus[i], k as f64 * h);
            let discrete = target + (300.0 - target) * r.powi(k);
            assert!((x.rotor_speeds_rad_s[i] - discrete).abs() < 1e-10, "rotor {i} at step {k}");
            // and the discrete solution tracks the continuous closed form to RK4 accuracy
            assert!((x.rotor_speeds_rad_s[i] - exact).abs() < 1e-4 * (300.0 - target).abs().max(1.0), "rotor {i} at step {k}");
        }
    }
}

/// A smooth open-loop case (rotors 1 and 2 spun up from trim, no discontinuity):
/// halving dt divides the global error by ~16.
#[test]
fn rk4_is_fourth_order_on_the_airship() {
    let model = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let trim = hover_trim(&model);
    let mut cmd = trim;
    cmd[0] *= 1.05;
    cmd[1] *= 1.05;
    let run = |h: f64, n: usize| {
        let mut x = AirshipState::at_rest(Vec3::zeros(), trim);
        x.angular_velocity_b = Vec3::new(0.2, -0.1, 0.3);
        for k in 0..n {
            x = rk4_step(&x, k as f64 * h, h, |_, s| model.derivative(s, &cmd));
        }
        x
    };
    let t_end = 1.0;
    let reference = run(t_end / 8000.0, 8000);
    let err = |n: usize| {
        let x = run(t_end / n as f64, n);
        (x.position_g - reference.position_g).norm()
            + (x.attitude - reference.attitude).norm()
            + (x.angular_velocity_b - reference.angular_velocity_b).norm()
    };
    let (e1, e2, e3) = (err(250), err(500), err(1000));
    let (r1, r2) = (e1 / e2, e2 / e3);
    // observed order log2(ratio): 4 for RK4 (3 would give ratio 8, 5 would give 32);
    // the coarsest step is still slightly pre-asymptotic (h / tau_omega = 0.4)
    let (p1, p2) = (r1.log2(), r2.log2());
    assert!((3.8..4.3).contains(&p1) && (3.8..4.2).contains(&p2), "ratios {r1} {r2} (errors {e1:e} {e2:e} {e3:e})");
}

#[test]
fn attitude_stays_on_so3() {
    let model = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let cmd = RotorVector::from_column_slice(&[700.0, 650.0, 720.0, 690.0, 640.0, 710.0]);
    let mut x = AirshipState::at_rest(Vec3::zeros(), cmd);
    x.angular_velocity_b = Vec3::new(1.0, 2.0, -1.5);
    for k in 0..20_000 {
        x = rk4_step(&x, k as f64 * 1e-3, 1e-3, |_, s| model.derivative(s, &cmd));
    }
    assert!((x.attitude.transpose() * x.attitude - Mat3::identity()).norm() < 1e-13);
}
