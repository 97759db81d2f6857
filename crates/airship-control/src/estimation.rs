//! State estimation: the state a controller flies on when its sensing is not perfect
//! (docs/sensing.md). Two filters, both run at the control rate, one realization each (`f64`):
//!
//! - [`PositionKalman`]: a linear Kalman filter per axis of G on `[position, velocity]`,
//!   propagated with the navigation-frame acceleration (the IMU's, resolved in G) and corrected
//!   with GNSS-like position (and, if measured, velocity) fixes;
//! - [`AttitudeFilter`]: an explicit complementary filter on SO(3) (Mahony, Hamel & Pflimlin
//!   2008, in its discrete form): the gyro rates integrated, corrected toward an attitude
//!   reference by a fraction of the error at each reference sample, with the gyro bias estimated
//!   by an integral of the same error.
//!
//! Both are tuned from the sensors' noise levels ([`AttitudeFilter::steady_gain`], and the
//! Kalman filter's `Q`, `R` are the sensors' variances).

use airship_math::{Mat3, Vec3, body_rotation_between, orthonormalize, rotate_body};
use nalgebra::{Matrix2, Vector2};

/// A Kalman filter on `[p, v]` along one axis (m, m/s), with acceleration input.
///
/// Model over a step `T` with the measured acceleration `a_m = a + n_a`, `n_a ~ N(0, s_a^2)`
/// independent from step to step (the acceleration held over the step):
/// `x_{k+1} = F x_k + G a_m - G n_a`, `F = [[1, T], [0, 1]]`, `G = [T^2/2, T]`, so
/// `Q = s_a^2 G G^T` (the discrete white-noise-acceleration model). A position fix
/// `y = p + n_p` has `H = [1, 0]`, `R = s_p^2`; a velocity fix `H = [0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisKalman {
    /// Estimate `[p, v]`, m and m/s.
    pub x: Vector2<f64>,
    /// Its covariance, m^2, m^2/s, m^2/s^2.
    pub p: Matrix2<f64>,
}

impl AxisKalman {
    /// A filter at `x0` with covariance `diag(var_p, var_v)`.
    pub fn new(position: f64, velocity: f64, var_p: f64, var_v: f64) -> Self {
        AxisKalman { x: Vector2::new(position, velocity), p: Matrix2::new(var_p, 0.0, 0.0, var_v) }
    }

    /// Time update over `dt_s` with the measured acceleration `accel` (m/s^2) of standard
    /// deviation `accel_std` (m/s^2): `x <- F x + G a`, `P <- F P F^T + s_a^2 G G^T`.
    pub fn predict(&mut self, dt_s: f64, accel: f64, accel_std: f64) {
        let f = Matrix2::new(1.0, dt_s, 0.0, 1.0);
        let g = Vector2::new(0.5 * dt_s * dt_s, dt_s);
        self.x = f * self.x + g * accel;
        self.p = f * self.p * f.transpose() + g * g.transpose() * (accel_std * accel_std);
    }

    /// Measurement update with `y = H x + n`, `H = e_k` (`k = 0` position, `1` velocity),
    /// `n ~ N(0, std^2)`; Joseph form `P <- (I - K H) P (I - K H)^T + K R K^T`, which keeps `P`
    /// symmetric positive semi-definite. Returns the innovation (a fix that can teach nothing, `P_kk + R = 0`,
    /// is skipped).
    pub fn update(&mut self, component: usize, y: f64, std: f64) -> f64 {
        let r = std * std;
        let innovation = y - self.x[component];
        let s = self.p[(component, component)] + r;
        if s.is_nan() || s <= 0.0 {
            // a perfectly known component measured without noise: nothing to learn
            return innovation;
        }
        let k = self.p.column(component) / s;
        self.x += k * innovation;
        let mut h = Matrix2::zeros();
        h[(0, component)] = 1.0;
        let i_kh = Matrix2::identity() - k * h.row(0);
        self.p = i_kh * self.p * i_kh.transpose() + k * k.transpose() * r;
        innovation
    }
}

/// Three [`AxisKalman`]s, one per axis of G (the axes are independent: the acceleration
/// is measured in G and the noises are independent per axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionKalman {
    /// The filters along x, y, z of G.
    pub axes: [AxisKalman; 3],
}

impl PositionKalman {
    /// A filter at `position_g` (m) and `velocity_g` (m/s) with per-axis standard deviations.
    pub fn new(position_g: &Vec3, velocity_g: &Vec3, std_p: &Vec3, std_v: &Vec3) -> Self {
        PositionKalman {
            axes: std::array::from_fn(|a| AxisKalman::new(position_g[a], velocity_g[a], std_p[a] * std_p[a], std_v[a] * std_v[a])),
        }
    }
    /// [`AxisKalman::predict`] on each axis with the acceleration in G, m/s^2.
    pub fn predict(&mut self, dt_s: f64, accel_g: &Vec3, accel_std: &Vec3) {
        for a in 0..3 {
            self.axes[a].predict(dt_s, accel_g[a], accel_std[a]);
        }
    }
    /// A position fix in G, m, with per-axis standard deviations.
    pub fn update_position(&mut self, y_g: &Vec3, std: &Vec3) {
        for a in 0..3 {
            self.axes[a].update(0, y_g[a], std[a]);
        }
    }
    /// A velocity fix in G, m/s, with per-axis standard deviations.
    pub fn update_velocity(&mut self, y_g: &Vec3, std: &Vec3) {
        for a in 0..3 {
            self.axes[a].update(1, y_g[a], std[a]);
        }
    }
    /// Estimated position in G, m.
    pub fn position_g(&self) -> Vec3 {
        Vec3::from_fn(|a, _| self.axes[a].x[0])
    }
    /// Estimated velocity in G, m/s.
    pub fn velocity_g(&self) -> Vec3 {
        Vec3::from_fn(|a, _| self.axes[a].x[1])
    }
    /// Standard deviations of the position estimate, m, per axis of G.
    pub fn position_std_g(&self) -> Vec3 {
        Vec3::from_fn(|a, _| self.axes[a].p[(0, 0)].sqrt())
    }
    /// Standard deviations of the velocity estimate, m/s, per axis of G.
    pub fn velocity_std_g(&self) -> Vec3 {
        Vec3::from_fn(|a, _| self.axes[a].p[(1, 1)].sqrt())
    }
    /// The normalized estimation error squared `e^T P^-1 e` of the six states, with
    /// `e = [p_true - p_hat, v_true - v_hat]` per axis: chi-square with 6 degrees of freedom for a
    /// consistent filter.
    pub fn nees(&self, position_g: &Vec3, velocity_g: &Vec3) -> f64 {
        (0..3)
            .map(|a| {
                let e = Vector2::new(position_g[a], velocity_g[a]) - self.axes[a].x;
                self.axes[a].p.try_inverse().map_or(f64::INFINITY, |pi| (e.transpose() * pi * e)[0])
            })
            .sum()
    }
}

/// The explicit complementary filter on SO(3), discrete form, with gyro-bias estimation.
///
/// Between attitude references, `Dhat <- exp(-[(w_m - bhat) T x]) Dhat` (the kinematics of
/// Santos–Cunha eq. 14 with the bias-corrected gyro). At a reference `D_m`, with
/// `e = log` of the rotation from `Dhat` to `D_m` (in B, [`body_rotation_between`]):
/// `Dhat <- exp(-[kappa e x]) Dhat`, `bhat <- bhat - k_b e`. The gain `kappa` in `[0, 1]` is the
/// fraction of the error removed per reference sample; `k_b = kappa^2 / (4 T_ref)` (1/s) makes the
/// error's continuous analogue `e'' + k_p e' + k_i e = 0` critically damped (`k_p = kappa / T_ref`,
/// `k_i = k_p^2 / 4`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeFilter {
    /// Attitude estimate `Dhat = Dhat^{B/G}`.
    pub attitude: Mat3,
    /// Gyro bias estimate, rad/s, B.
    pub gyro_bias_b: Vec3,
    /// Correction gain `kappa` per reference sample, in `[0, 1]`.
    pub gain: f64,
    /// Bias gain `k_b`, 1/s.
    pub bias_gain_per_s: f64,
}

impl AttitudeFilter {
    /// A filter at `attitude` with zero bias estimate, correcting by `gain` per reference
    /// sample taken every `reference_period_s`.
    pub fn new(attitude: Mat3, gain: f64, reference_period_s: f64) -> Self {
        AttitudeFilter { attitude, gyro_bias_b: Vec3::zeros(), gain, bias_gain_per_s: gain * gain / (4.0 * reference_period_s) }
    }

    /// The steady-state Kalman gain of the scalar model the filter approximates per axis: the
    /// attitude error a random walk of variance `q = s_g^2 T_imu T_ref` per reference period
    /// (gyro noise of standard deviation `s_g` rad/s per IMU sample every `T_imu`), a reference of
    /// variance `r = s_ref^2`: `P- = (q + sqrt(q^2 + 4 q r)) / 2`, `kappa = P- / (P- + r)` (1 for
    /// a perfect reference, 0 for a perfect gyro).
    pub fn steady_gain(gyro_std_rad_s: f64, imu_period_s: f64, reference_std_rad: f64, reference_period_s: f64) -> f64 {
        let q = gyro_std_rad_s * gyro_std_rad_s * imu_period_s * reference_period_s;
        let r = reference_std_rad * reference_std_rad;
        if r == 0.0 {
            return 1.0;
        }
        let p = 0.5 * (q + (q * q + 4.0 * q * r).sqrt());
        p / (p + r)
    }

    /// The steady-state standard deviation per axis after a reference, rad: `sqrt(kappa r)`
    /// (the scalar model's `P+ = kappa r`).
    pub fn steady_std_rad(gain: f64, reference_std_rad: f64) -> f64 {
        (gain * reference_std_rad * reference_std_rad).sqrt()
    }

    /// Propagates over `dt_s` with the measured body rate `gyro_b` (rad/s).
    pub fn predict(&mut self, dt_s: f64, gyro_b: &Vec3) {
        self.attitude = orthonormalize(&rotate_body(&self.attitude, &((gyro_b - self.gyro_bias_b) * dt_s)));
    }

    /// Corrects toward the reference attitude `measured`.
    pub fn correct(&mut self, measured: &Mat3) {
        let e = body_rotation_between(&self.attitude, measured);
        self.attitude = orthonormalize(&rotate_body(&self.attitude, &(e * self.gain)));
        self.gyro_bias_b -= e * self.bias_gain_per_s;
    }

    /// The body rate the controller flies on: the gyro's, less the bias estimate, rad/s, B.
    pub fn rate_b(&self, gyro_b: &Vec3) -> Vec3 {
        gyro_b - self.gyro_bias_b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Without acceleration noise the filter's covariance after a fix is the Bayes update of two
    /// Gaussians: `1/P+ = 1/P- + 1/R` on the measured component.
    #[test]
    fn position_fix_is_the_bayes_update() {
        let mut k = AxisKalman::new(1.0, 0.0, 4.0, 1.0);
        let innov = k.update(0, 2.0, 1.0);
        assert_relative_eq!(innov, 1.0);
        assert_relative_eq!(k.p[(0, 0)], 1.0 / (1.0 / 4.0 + 1.0), epsilon = 1e-14);
        assert_relative_eq!(k.x[0], 1.0 + 4.0 / 5.0, epsilon = 1e-14);
        // uncorrelated velocity untouched
        assert_relative_eq!(k.p[(1, 1)], 1.0, epsilon = 1e-14);
        assert_relative_eq!(k.x[1], 0.0);
    }

    /// Propagation without fixes: `P(t) = F P0 F^T + sum Q` matches the closed form of a
    /// constant-velocity model driven by white acceleration samples: `var_v = var_v0 + n s^2 T^2`.
    #[test]
    fn prediction_grows_the_variance_as_a_random_walk() {
        let mut k = AxisKalman::new(0.0, 0.0, 0.0, 0.0);
        let (t, s, n) = (0.01, 0.3, 500);
        for _ in 0..n {
            k.predict(t, 0.0, s);
        }
        assert_relative_eq!(k.p[(1, 1)], n as f64 * s * s * t * t, max_relative = 1e-12);
        // position variance: sum_k (s T)^2 ((n-k-1/2) T)^2 summed = s^2 T^4 sum (j + 1/2)^2
        let closed: f64 = (0..n).map(|j| (j as f64 + 0.5).powi(2)).sum::<f64>() * s * s * t.powi(4);
        assert_relative_eq!(k.p[(0, 0)], closed, max_relative = 1e-12);
    }

    #[test]
    fn steady_gain_limits_and_fixed_point() {
        assert_relative_eq!(AttitudeFilter::steady_gain(0.01, 0.001, 0.0, 0.02), 1.0);
        assert_relative_eq!(AttitudeFilter::steady_gain(0.0, 0.001, 0.01, 0.02), 0.0);
        let (sg, ti, sr, tr) = (0.005, 0.001, 0.01, 0.02);
        let kappa = AttitudeFilter::steady_gain(sg, ti, sr, tr);
        // fixed point of the scalar Riccati recursion P- = (1 - kappa) P- + q ... iterated
        let (q, r) = (sg * sg * ti * tr, sr * sr);
        let mut p = r;
        for _ in 0..100_000 {
            let post = p * r / (p + r);
            p = post + q;
        }
        assert_relative_eq!(kappa, p / (p + r), max_relative = 1e-9);
    }

    /// A constant gyro bias is learned: the filter with a perfect reference and a biased gyro
    /// converges to the bias, and its attitude to the truth.
    #[test]
    fn complementary_filter_learns_a_constant_gyro_bias() {
        let bias = Vec3::new(0.02, -0.01, 0.015);
        let omega = Vec3::new(0.1, 0.05, -0.2);
        let (dt, every) = (0.001, 20);
        let mut truth = Mat3::identity();
        let mut f = AttitudeFilter::new(truth, 0.2, dt * every as f64);
        for k in 1..=60_000 {
            truth = rotate_body(&truth, &(omega * dt));
            f.predict(dt, &(omega + bias));
            if k % every == 0 {
                f.correct(&truth);
            }
        }
        assert_relative_eq!(f.gyro_bias_b, bias, epsilon = 1e-6);
        assert!(body_rotation_between(&f.attitude, &truth).norm() < 1e-6);
    }
}
