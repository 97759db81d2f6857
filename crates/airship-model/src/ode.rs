//! Fixed-step classic fourth-order Runge–Kutta.

use std::ops::{Add, Mul};

/// A state that an ODE integrator can advance: `x + h k` for a derivative `k`, and a
/// projection back onto the state manifold (for the airship: re-orthonormalising D).
pub trait OdeState: Copy {
    /// The time derivative of the state, a vector space.
    type Deriv: Copy + Add<Output = Self::Deriv> + Mul<f64, Output = Self::Deriv>;
    /// `self + h k`.
    fn add_scaled(&self, k: &Self::Deriv, h: f64) -> Self;
    /// Projects the state back onto its manifold after a full step (identity by default).
    fn project(&mut self) {}
}

/// One classic RK4 step of `xdot = f(t, x)` from `(t, x)` with step `h`:
/// `x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, then [`OdeState::project`].
/// The right-hand side's inputs (commands) are whatever `f` closes over: a zero-order hold.
#[inline(always)]
pub fn rk4_step<S: OdeState>(x: &S, t: f64, h: f64, mut f: impl FnMut(f64, &S) -> S::Deriv) -> S {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &x.add_scaled(&k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &x.add_scaled(&k2, 0.5 * h));
    let k4 = f(t + h, &x.add_scaled(&k3, h));
    let mut next = x.add_scaled(&(k1 + (k2 + k3) * 2.0 + k4), h / 6.0);
    next.project();
    next
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy)]
    struct Osc(f64, f64);
    impl OdeState for Osc {
        type Deriv = nalgebra::Vector2<f64>;
        fn add_scaled(&self, k: &Self::Deriv, h: f64) -> Self {
            Osc(self.0 + h * k.x, self.1 + h * k.y)
        }
    }

    /// Harmonic oscillator x'' = -x: global error of RK4 scales as h^4.
    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        let err = |n: usize| {
            let h = 10.0 / n as f64;
            let mut x = Osc(1.0, 0.0);
            for i in 0..n {
                x = rk4_step(&x, i as f64 * h, h, |_, s| nalgebra::Vector2::new(s.1, -s.0));
            }
            (x.0 - 10f64.cos()).abs()
        };
        let ratio = err(500) / err(1000);
        assert!((ratio - 16.0).abs() < 0.5, "ratio {ratio}");
    }
}
