//! Wind and hull drag (issue 9): Dryden statistics against the analytic spectra; the hull drag
//! against its closed form; the steady-state force balance in a steady wind.

use airship_math::{Vec3, attitude_from_euler123};
use airship_plant::{AirshipModel, AirshipParams, AirshipState, Atmosphere, HullDrag};
use airship_sim::wind::{DrydenSpec, WindField, WindSpec};

fn dryden_field(sigma: [f64; 3], length: [f64; 3], v: f64, seed: u64) -> WindField {
    let spec = WindSpec {
        mean_speed_m_s: 0.0,
        direction_deg: 0.0,
        steps: vec![],
        ramps: vec![],
        sinusoids: vec![],
        dryden: Some(DrydenSpec { sigma_m_s: sigma, length_m: length, airspeed_m_s: Some(v), seed }),
    };
    WindField::try_new(&spec, 0, 0.05).unwrap()
}

/// Averaged periodogram (Bartlett) of `x` sampled at `dt`: one-sided PSD in (m/s)^2 per rad/s at
/// angular frequencies `2 pi k / (m dt)`, up to `w_max`.
fn psd(x: &[f64], dt: f64, m: usize, w_max: f64) -> Vec<(f64, f64)> {
    let segs = x.len() / m;
    let kmax = ((w_max * m as f64 * dt / (2.0 * std::f64::consts::PI)).ceil() as usize + 1).min(m / 2);
    let mut acc = vec![0.0; kmax];
    for s in 0..segs {
        let seg = &x[s * m..(s + 1) * m];
        let mean = seg.iter().sum::<f64>() / m as f64;
        for (k, a) in acc.iter_mut().enumerate().skip(1) {
            let (mut re, mut im) = (0.0, 0.0);
            for (n, v) in seg.iter().enumerate() {
                let ph = -2.0 * std::f64::consts::PI * (k * n) as f64 / m as f64;
                re += (v - mean) * ph.cos();
                im += (v - mean) * ph.sin();
            }
            // one-sided PSD per rad/s: 2 |X|^2 dt / (2 pi m)
            *a += 2.0 * (re * re + im * im) * dt / (2.0 * std::f64::consts::PI * m as f64);
        }
    }
    acc.iter().enumerate().skip(1).map(|(k, a)| (2.0 * std::f64::consts::PI * k as f64 / (m as f64 * dt), a / segs as f64)).collect()
}

/// Dryden (MIL-F-8785C) with sigma = (0.5, 0.4, 0.3) m/s, L = (20, 20, 5) m, V = 2 m/s, sampled for
/// 4e5 steps of 50 ms (5.5 h): the variances are within 6% of sigma^2 (about 250 correlation times:
/// a standard error near 4%), and the spectra within 25% of the analytic ones over a decade and a
/// half around the corner frequency V/L (averaged periodogram of 150 segments: about 8% scatter).
#[test]
fn dryden_has_the_specified_variance_and_spectrum() {
    let (sig, len, v, dt) = ([0.5, 0.4, 0.3], [20.0, 20.0, 5.0], 2.0, 0.05);
    let mut f = dryden_field(sig, len, v, 7);
    let n = 400_000;
    let mut comps = [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)];
    for k in 0..n {
        let w = f.sample(k as f64 * dt, dt);
        for i in 0..3 {
            comps[i].push(w[i]);
        }
    }
    for i in 0..3 {
        let x = &comps[i];
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((var / (sig[i] * sig[i]) - 1.0).abs() < 0.06, "component {i}: variance {var} vs {}", sig[i] * sig[i]);
    }
    let analytic = |i: usize, w: f64| {
        let (s, l) = (sig[i], len[i]);
        let a = l * w / v;
        if i == 0 {
            s * s * 2.0 * l / (std::f64::consts::PI * v) / (1.0 + a * a)
        } else {
            s * s * l / (std::f64::consts::PI * v) * (1.0 + 3.0 * a * a) / (1.0 + a * a).powi(2)
        }
    };
    for i in 0..3 {
        let corner = v / len[i];
        let est = psd(&comps[i], dt, 2048, 6.0 * corner);
        let mut checked = 0;
        for (w, p) in est.iter().filter(|(w, _)| *w > 0.2 * corner && *w < 6.0 * corner) {
            let a = analytic(i, *w);
            assert!((p / a - 1.0).abs() < 0.25, "component {i} at {w:.4} rad/s: {p:.4e} vs {a:.4e}");
            checked += 1;
        }
        assert!(checked >= 5, "component {i}: {checked} bins");
    }
}

/// Hull drag: `F = -1/2 rho |v_r| (Cd_lat pi a b v_x, Cd_lat pi a b v_y, Cd_ax pi a^2 v_z)` in body
/// axes, typed in here independently; level and tilted.
#[test]
fn hull_drag_is_the_closed_form() {
    let p = AirshipParams { hull_drag: Some(HullDrag::HOERNER), ..AirshipParams::paper() };
    let m = AirshipModel::new(&p, Atmosphere::NOMINAL).unwrap();
    let rho = 101325.0 / (286.9 * 293.15);
    let (a, b) = (1.25, 0.8);
    for v_r in [Vec3::new(-2.0, 0.0, 0.0), Vec3::new(0.5, -1.0, 0.3)] {
        let f = m.hull_drag_b(&HullDrag::HOERNER, &v_r, &Vec3::zeros());
        let s = v_r.norm();
        let expect = Vec3::new(
            0.45 * std::f64::consts::PI * a * b * v_r.x,
            0.45 * std::f64::consts::PI * a * b * v_r.y,
            0.7 * std::f64::consts::PI * a * a * v_r.z,
        ) * (-0.5 * rho * s);
        assert!((f - expect).norm() < 1e-12 * expect.norm().max(1.0), "{f:?} vs {expect:?}");
    }
    // a 2 m/s wind on a vehicle at rest, level: 1/2 rho Cd A |w| w downwind = 3.406 N
    let x = AirshipState::at_rest(Vec3::zeros(), airship_plant::RotorVector::zeros());
    let w = Vec3::new(2.0, 0.0, 0.0);
    let f = m.hull_drag_b(&HullDrag::HOERNER, &(x.attitude * (x.velocity_g - w)), &x.angular_velocity_b);
    assert!((f.x - 0.5 * rho * 0.45 * std::f64::consts::PI * a * b * 4.0).abs() < 1e-12 && (f.x - 3.4063).abs() < 1e-3);
    // tilted: the force follows the body-axis coefficients
    let d = attitude_from_euler123(0.0, 0.2, 0.0);
    let f = m.hull_drag_b(&HullDrag::HOERNER, &(d * (-w)), &Vec3::zeros());
    let fg = d.transpose() * f;
    assert!(fg.x > 3.4063 && fg.z.abs() > 0.0);
}
