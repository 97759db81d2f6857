//! Appendix A.10: the gains from one pole, and the linearised loop's characteristic polynomials.

/// Gains of appendix A.10 for a pole `-lambda_0` of multiplicity four in `P_3` (eqs. 64-65).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TunedGains {
    /// `k1 = 3 lambda_0 / g`.
    pub k1: f64,
    /// `k2 = 3 lambda_0 k3 / (4 g^2)` (= `k1 k3 / (4 g)`, eq. 64).
    pub k2: f64,
    /// `k_z = lambda_0`.
    pub kz: f64,
    /// `h_z(0) = lambda_0`.
    pub hz0: f64,
    /// `h(0) = 2 g k1 k_z - 4 k_z^2 = 2 lambda_0^2`.
    pub h0: f64,
}

/// Appendix A.10 gain tuning from `lambda_0 > 0`, `k3 >> 4 lambda_0` and the hover
/// acceleration `g` (`|gamma|` at the equilibrium).
pub fn tune_a10(lambda0: f64, k3: f64, g: f64) -> TunedGains {
    let k1 = 3.0 * lambda0 / g;
    let kz = lambda0;
    TunedGains { k1, k2: k1 * k3 / (4.0 * g), kz, hz0: lambda0, h0: 2.0 * g * k1 * kz - 4.0 * kz * kz }
}

/// Coefficients (highest degree first) of `P_3(lambda)` and `P_i(lambda)` of appendix A.10
/// for given gains: the linearised closed loop's vertical and horizontal characteristic polynomials.
pub fn a10_polynomials(k1: f64, k2: f64, k3: f64, kz: f64, hz0: f64, h0: f64, g: f64) -> ([f64; 5], [f64; 6]) {
    let p3 = [1.0, 2.0 * kz + g * k1, h0 + 2.0 * g * kz * k1 + kz * hz0, 2.0 * kz * h0 + g * kz * hz0 * k1, kz * hz0 * h0];
    let pi = [
        1.0,
        2.0 * kz + k3 / 4.0,
        g * g * k2 + kz * k3 / 2.0,
        2.0 * g * g * kz * k2 + h0 * k3 / 4.0 + kz * hz0 * k3 / 4.0,
        g * g * kz * hz0 * k2 + kz * h0 * k3 / 2.0,
        kz * hz0 * h0 * k3 / 4.0,
    ];
    (p3, pi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roots(coeffs: &[f64]) -> Vec<nalgebra::Complex<f64>> {
        // companion matrix eigenvalues
        let n = coeffs.len() - 1;
        let mut c = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            c[(0, i)] = -coeffs[i + 1] / coeffs[0];
            if i + 1 < n {
                c[(i + 1, i)] = 1.0;
            }
        }
        c.complex_eigenvalues().iter().copied().collect()
    }

    /// Characteristic polynomial coefficients of a square matrix (Faddeev–LeVerrier).
    fn charpoly(a: &nalgebra::DMatrix<f64>) -> Vec<f64> {
        let n = a.nrows();
        let mut c = vec![1.0];
        let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
        for k in 1..=n {
            m = a * &m + nalgebra::DMatrix::identity(n, n) * c[k - 1];
            c.push(-(a * &m).trace() / k as f64);
        }
        c
    }

    /// Appendix A.10: the tuned gains are the paper's, the printed polynomials are those of the
    /// linearised systems (Sigma_3), (Sigma_i) (checked against their matrices), and the roots are
    /// where the tuning puts them. Erratum found here: with eqs. (64)-(65), `P_3` factors as
    /// `(lambda + 2 k_z)(lambda + lambda_0)^3 = (lambda + 2 lambda_0)(lambda + lambda_0)^3`, not
    /// `(lambda + lambda_0)^4` as printed (the paper's own factorisation shows the `lambda + 2 k_z` factor).
    #[test]
    fn a10_tuning_reproduces_the_papers_gains_and_poles() {
        let (l0, k3, g) = (0.8, 12.8, 9.8);
        let t = tune_a10(l0, k3, g);
        assert!((t.k1 - 0.24).abs() < 0.005, "{t:?}");
        assert!((t.k2 - 0.08).abs() < 0.0005);
        assert!((t.h0 - 1.28).abs() < 1e-12 && t.kz == 0.8 && t.hz0 == 0.8);
        let (p3, pi) = a10_polynomials(t.k1, t.k2, k3, t.kz, t.hz0, t.h0, g);
        // (Sigma_3) state (z3, w3, xt3, vt3)
        let (kz, hz0, h0, k1, k2) = (t.kz, t.hz0, t.h0, t.k1, t.k2);
        #[rustfmt::skip]
        let a3 = nalgebra::DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0,                   0.0,                 0.0,
            0.0, -2.0 * kz,             kz * hz0,            0.0,
            0.0, 0.0,                   0.0,                 1.0,
            -h0, -(g * k1 - 2.0 * kz),  -(h0 + kz * hz0),    -g * k1,
        ]);
        for (a, b) in charpoly(&a3).iter().zip(p3) {
            assert!((a - b).abs() < 1e-9, "P3 {p3:?} vs matrix");
        }
        // (Sigma_i) state (z, w, xt, vt, theta)
        #[rustfmt::skip]
        let ai = nalgebra::DMatrix::from_row_slice(5, 5, &[
            0.0,                 1.0,                              0.0,                               0.0,      0.0,
            0.0,                 -2.0 * kz,                        kz * hz0,                          0.0,      0.0,
            0.0,                 0.0,                              0.0,                               1.0,      0.0,
            0.0,                 0.0,                              0.0,                               0.0,      g,
            -k3 * h0 / (4.0 * g), -(g * k2 - k3 * kz / (2.0 * g)), -k3 / (4.0 * g) * (h0 + kz * hz0), -g * k2,  -k3 / 4.0,
        ]);
        for (a, b) in charpoly(&ai).iter().zip(pi) {
            assert!((a - b).abs() < 1e-9, "P_i {pi:?} vs matrix");
        }
        // roots of P3: -2 lambda_0 once, -lambda_0 three times (numerically, from the polynomial)
        let mut r3: Vec<f64> = roots(&p3).iter().map(|r| r.re).collect();
        r3.sort_by(f64::total_cmp);
        assert!((r3[0] + 2.0 * l0).abs() < 1e-6, "{r3:?}");
        for r in &r3[1..] {
            assert!((r + l0).abs() < 1e-3, "{r3:?}"); // a triple root: numerically split ~ eps^(1/3)
        }
        assert!(roots(&p3).iter().all(|r| r.im.abs() < 1e-3));
        // P_i = (lambda + lambda_0)(lambda^4 + k3/4 (lambda + lambda_0)^3) up to the same 2 k_z factor:
        // all roots stable, and near those of (lambda + lambda_0)^3 (lambda + k3/4) for k3 >> 4 lambda_0
        let ri = roots(&pi);
        assert!(ri.iter().all(|r| r.re < 0.0), "{ri:?}");
        assert!(ri.iter().any(|r| (r.re + 2.0 * l0).abs() < 1e-6 && r.im.abs() < 1e-6), "{ri:?}");
    }
}
