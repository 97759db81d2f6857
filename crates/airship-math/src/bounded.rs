//! Smooth bounded functions of Hua, Hamel, Morin & Samson (2009): `h` (eqs. 14-15),
//! `mu_tau` (eq. 24) and `sigma` (Prop. 5). Each type carries its parameters and
//! gives the value and the derivative, as the analytic `gammadot` needs both. The values the
//! laws evaluate take any [`Real`] (one realization or one per lane, with the bits of `f64`).

use crate::Real;

/// `h(s) = beta / sqrt(1 + beta^2 s / eta^2)` for `s >= 0`, Hua et al. sec. 3.3 / 5.
/// Satisfies `h(0) = beta`, `sqrt(s) h(s) < eta` (bound eq. 14), and `h' < 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedH {
    /// Value at zero, `beta > 0`.
    pub beta: f64,
    /// Bound `eta > 0` on `sqrt(s) h(s)`.
    pub eta: f64,
}

impl BoundedH {
    /// `h(s)`.
    #[inline(always)]
    pub fn value<T: Real>(&self, s: T) -> T {
        T::splat(self.beta) / (T::one() + T::splat(self.beta * self.beta) * s / T::splat(self.eta * self.eta)).simd_sqrt()
    }
    /// `dh/ds (s) = -(beta^3 / (2 eta^2)) (1 + beta^2 s/eta^2)^(-3/2)`.
    #[inline(always)]
    pub fn derivative<T: Real>(&self, s: T) -> T {
        let k = self.beta * self.beta / (self.eta * self.eta);
        let q = T::one() + T::splat(k) * s;
        T::splat(-0.5 * self.beta * k) / (q * q.simd_sqrt())
    }
}

/// `mu_tau(s) = sin(pi s^2 / (2 tau^2))` for `s <= tau`, `1` otherwise (Hua et al. eq. 24).
/// C^1 on `[0, inf)`, `mu_tau(0) = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuTau {
    /// Transition width `tau > 0`.
    pub tau: f64,
}

impl MuTau {
    /// `mu_tau(s)` (1 where `s > tau` or `s` is NaN).
    #[inline(always)]
    pub fn value<T: Real>(&self, s: T) -> T {
        let rising = (T::splat(std::f64::consts::PI) * s * s / T::splat(2.0 * self.tau * self.tau)).simd_sin();
        rising.select(s.simd_le(T::splat(self.tau)), T::one())
    }
    /// `d mu_tau / ds`.
    #[inline(always)]
    pub fn derivative(&self, s: f64) -> f64 {
        if s <= self.tau {
            let a = std::f64::consts::PI / (2.0 * self.tau * self.tau);
            2.0 * a * s * (a * s * s).cos()
        } else {
            0.0
        }
    }
}

/// Which of the two `sigma` forms of Hua et al. Prop. 5 is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SigmaKind {
    /// `sigma(s) = (alpha/k1) tanh(k1 s / alpha)`.
    Tanh,
    /// `sigma(s) = s / sqrt(1 + k1^2 s^2 / alpha^2)`.
    Algebraic,
}

/// The strictly increasing bounded `sigma` of Hua et al. Prop. 5 (eq. 23), with
/// `sigma(0) = 0`, `sigma'(0) = 1` and `|sigma| < alpha / k1` (`alpha < 1` keeps `u > 0`);
/// in floating point the tanh form reaches the bound (to an ulp) once `tanh` rounds to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothSigma {
    /// Shape.
    pub kind: SigmaKind,
    /// `alpha in (0, 1)`.
    pub alpha: f64,
    /// Gain `k1 > 0` of the law.
    pub k1: f64,
}

impl SmoothSigma {
    /// `sigma(s)`.
    #[inline(always)]
    pub fn value<T: Real>(&self, s: T) -> T {
        let r = self.k1 / self.alpha;
        match self.kind {
            SigmaKind::Tanh => (T::splat(r) * s).simd_tanh() / T::splat(r),
            SigmaKind::Algebraic => s / (T::one() + T::splat(r * r) * s * s).simd_sqrt(),
        }
    }
    /// `d sigma / ds`.
    #[inline(always)]
    pub fn derivative(&self, s: f64) -> f64 {
        let r = self.k1 / self.alpha;
        match self.kind {
            SigmaKind::Tanh => {
                let t = (r * s).tanh();
                1.0 - t * t
            }
            SigmaKind::Algebraic => {
                let q = 1.0 + r * r * s * s;
                1.0 / (q * q.sqrt())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn central(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6;
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn h_properties_and_derivative() {
        let h = BoundedH { beta: 1.28, eta: 12.0 };
        assert_eq!(h.value(0.0), 1.28);
        for &s in &[0.0f64, 0.3, 5.0, 400.0, 1e6] {
            assert!(s.sqrt() * h.value(s) < 12.0);
            if s > 0.0 {
                assert!((central(|x| h.value(x), s) - h.derivative(s)).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn mu_tau_is_c1_and_bounded() {
        let m = MuTau { tau: 1.0 };
        assert_eq!(m.value(0.0f64), 0.0);
        assert!((m.value(1.0f64) - 1.0).abs() < 1e-15);
        assert!(m.derivative(1.0).abs() < 1e-12); // C^1 at s = tau
        for &s in &[0.1, 0.5, 0.9] {
            assert!((central(|x| m.value(x), s) - m.derivative(s)).abs() < 1e-7);
        }
    }

    #[test]
    fn sigma_forms() {
        for kind in [SigmaKind::Tanh, SigmaKind::Algebraic] {
            let s = SmoothSigma { kind, alpha: 0.9, k1: 0.24 };
            assert_eq!(s.value(0.0), 0.0);
            assert!((s.derivative(0.0) - 1.0).abs() < 1e-15);
            assert!(s.value(1e9) < 0.9 / 0.24 + 1e-9);
            assert!(s.value(-1e9) > -1.0 / 0.24);
            for &x in &[-3.0, 0.2, 7.0] {
                assert!((central(|y| s.value(y), x) - s.derivative(x)).abs() < 1e-7);
            }
        }
    }
}
