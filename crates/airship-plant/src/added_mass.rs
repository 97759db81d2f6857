//! Added mass of the oblate-spheroid balloon (Santos–Cunha eqs. 18-30).
//!
//! The coefficients are those of an ellipsoid in ideal (potential) flow, per Tuckerman
//! (1925), computed about the centre of buoyancy H in a frame parallel to B, and moved
//! to the CM by the rigid-body transformation of eqs. (29)-(30).
//!
//! **Rotational term.** The paper's eq. (25), `Jcheck = (4 pi/15) a^2 b rho (a^2 + b^2) (beta0 - alpha0)/2`,
//! is the default. It is not Lamb's classical added moment of inertia for rotation
//! about an equatorial axis (Lamb, *Hydrodynamics*, sec. 373),
//! `Jcheck_Lamb = (1/5) rho V (a^2 - b^2)^2 (beta0 - alpha0) / (2 (a^2 - b^2) + (a^2 + b^2)(alpha0 - beta0))`.
//! For Table 1 (a = 1.25 m, b = 0.8 m) eq. (25) gives 0.5175 kg m^2 and Lamb 0.390 kg m^2;
//! both vanish for a sphere. [`AddedMassModel::Lamb`] selects Lamb's formula.

use crate::Mat6;
use airship_math::{Mat3, skew};
use serde::{Deserialize, Serialize};

/// Which formula gives the rotational added inertia `Jcheck`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum AddedMassModel {
    /// Santos–Cunha eq. (25), as printed (the default; docs/model.md, "Rotational added inertia").
    #[default]
    PaperEq25,
    /// Lamb's classical added moment of inertia of a spheroid about an equatorial axis.
    Lamb,
    /// No added mass at all (for comparisons; not physical for a balloon).
    None,
}

/// Eccentricity of the oblate spheroid, eq. (28): `e = sqrt((a^2 - b^2)/a^2)`, requires `b <= a`.
#[inline]
pub fn eccentricity(a_m: f64, b_m: f64) -> f64 {
    ((a_m * a_m - b_m * b_m) / (a_m * a_m)).max(0.0).sqrt()
}

/// Below this eccentricity the shape factors are evaluated by their Maclaurin series
/// (the closed forms lose `eps/e^3` to cancellation and are 0/0 at the sphere).
const SERIES_BELOW_E: f64 = 0.1;

/// The shape factors `(alpha0, beta0)` of eqs. (26)-(27). Both tend to 2/3 at the sphere (e -> 0).
///
/// For small `e` the series `asin e - e sqrt(1-e^2) = sum_n 2 c_n e^(2n+3)/(2n+3)` and
/// `e/sqrt(1-e^2) - asin e = sum_n (2n+1) c_n e^(2n+3)/(2n+3)`, with `c_n = binom(2n, n)/4^n`,
/// are used; they follow from differentiating each side (`2e^2/sqrt(1-e^2)` and `e^2 (1-e^2)^(-3/2)`).
pub fn shape_factors(e: f64) -> (f64, f64) {
    let q = (1.0 - e * e).sqrt();
    if e < SERIES_BELOW_E {
        let e2 = e * e;
        let (mut sa, mut sb) = (0.0, 0.0);
        let (mut c, mut p) = (1.0, 1.0); // c_n, e^(2n)
        for n in 0..14 {
            let nf = n as f64;
            sa += 2.0 * c * p / (2.0 * nf + 3.0);
            sb += (2.0 * nf + 1.0) * c * p / (2.0 * nf + 3.0);
            c *= (2.0 * nf + 1.0) / (2.0 * nf + 2.0);
            p *= e2;
        }
        (q * sa, 2.0 * q * sb)
    } else {
        let e3 = e * e * e;
        let s = e.asin();
        let alpha0 = q / e3 * (s - e * q);
        let beta0 = 2.0 * q / e3 * (e / q - s);
        (alpha0, beta0)
    }
}

/// Added-mass coefficients about the centre of buoyancy, eq. (22): `Mcheck_11 = diag(m, m, m3)`,
/// `Mcheck_22 = diag(J, J, 0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpheroidAddedMass {
    /// `mcheck`, kg (eq. 23): along x_B and y_B.
    pub m_check_kg: f64,
    /// `mcheck_3`, kg (eq. 24): along z_B.
    pub m3_check_kg: f64,
    /// `Jcheck`, kg m^2 (eq. 25 or Lamb): about x_B and y_B through H.
    pub j_check_kg_m2: f64,
}

impl SpheroidAddedMass {
    /// Eqs. (23)-(28) for semi-axes `a >= b` in air of density `rho_air`; the volume used
    /// is the spheroid's own `(4 pi / 3) a^2 b`, as the paper writes these formulas.
    pub fn new(a_m: f64, b_m: f64, rho_air_kg_m3: f64, model: AddedMassModel) -> Self {
        if model == AddedMassModel::None {
            return SpheroidAddedMass { m_check_kg: 0.0, m3_check_kg: 0.0, j_check_kg_m2: 0.0 };
        }
        let e = eccentricity(a_m, b_m);
        let (alpha0, beta0) = shape_factors(e);
        let fluid_mass = 4.0 * std::f64::consts::PI / 3.0 * a_m * a_m * b_m * rho_air_kg_m3;
        let (a2, b2) = (a_m * a_m, b_m * b_m);
        let j = match model {
            AddedMassModel::PaperEq25 => fluid_mass / 5.0 * (a2 + b2) * (beta0 - alpha0) / 2.0,
            AddedMassModel::Lamb => {
                let den = 2.0 * (a2 - b2) + (a2 + b2) * (alpha0 - beta0);
                if a2 == b2 || den == 0.0 { 0.0 } else { fluid_mass / 5.0 * (a2 - b2).powi(2) * (beta0 - alpha0) / den }
            }
            AddedMassModel::None => 0.0,
        };
        SpheroidAddedMass {
            m_check_kg: fluid_mass * alpha0 / (2.0 - alpha0),
            m3_check_kg: fluid_mass * beta0 / (2.0 - beta0),
            j_check_kg_m2: j,
        }
    }

    /// `M^a = U^T blkdiag(Mcheck_11, Mcheck_22) U`, eqs. (29)-(30), in body frame about the CM,
    /// order `[v_b; Omega_b]`, with `U = [[I, -d [e3 x]], [0, I]]` (H is `d` above the CM on z_B).
    pub fn matrix_at_cm(&self, cb_offset_m: f64) -> Mat6 {
        let m11 = Mat3::from_diagonal(&airship_math::Vec3::new(self.m_check_kg, self.m_check_kg, self.m3_check_kg));
        let m22 = Mat3::from_diagonal(&airship_math::Vec3::new(self.j_check_kg_m2, self.j_check_kg_m2, 0.0));
        let mut check = Mat6::zeros();
        check.fixed_view_mut::<3, 3>(0, 0).copy_from(&m11);
        check.fixed_view_mut::<3, 3>(3, 3).copy_from(&m22);
        let mut u = Mat6::identity();
        u.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cb_offset_m * skew(&airship_math::Vec3::z())));
        u.transpose() * check * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    const RHO: f64 = 1.2047478658603468;

    /// Eqs. (23)-(28) typed in independently, with the closed forms only.
    #[test]
    fn matches_paper_equations() {
        let (a, b) = (1.25f64, 0.8f64);
        let e = ((a * a - b * b) / (a * a)).sqrt();
        let al = (1.0 - e * e).sqrt() / e.powi(3) * (e.asin() - e * (1.0 - e * e).sqrt());
        let be = 2.0 * (1.0 - e * e).sqrt() / e.powi(3) * (e / (1.0 - e * e).sqrt() - e.asin());
        let vol = 4.0 * PI / 3.0 * a * a * b;
        let m = SpheroidAddedMass::new(a, b, RHO, AddedMassModel::PaperEq25);
        assert_relative_eq!(m.m_check_kg, vol * RHO * al / (2.0 - al), max_relative = 1e-14);
        assert_relative_eq!(m.m3_check_kg, vol * RHO * be / (2.0 - be), max_relative = 1e-14);
        assert_relative_eq!(m.j_check_kg_m2, 4.0 * PI / 15.0 * a * a * b * RHO * (a * a + b * b) * (be - al) / 2.0, max_relative = 1e-14);
        // the figures of docs/model.md ("Rotational added inertia")
        assert!((m.j_check_kg_m2 - 0.5175).abs() < 1e-4);
        let lamb = SpheroidAddedMass::new(a, b, RHO, AddedMassModel::Lamb);
        assert!((lamb.j_check_kg_m2 - 0.390).abs() < 1e-3);
    }

    #[test]
    fn series_and_closed_form_agree_at_the_switch() {
        for &e in &[0.099999, 0.1, 0.100001, 0.12] {
            let q = (1.0f64 - e * e).sqrt();
            let al = q / e.powi(3) * (e.asin() - e * q);
            let be = 2.0 * q / e.powi(3) * (e / q - e.asin());
            let (sa, sb) = shape_factors(e);
            assert_relative_eq!(sa, al, max_relative = 1e-12);
            assert_relative_eq!(sb, be, max_relative = 1e-12);
        }
    }

    #[test]
    fn sphere_limit() {
        for &b in &[1.0, 1.0 - 1e-9, 1.0 - 1e-4] {
            let m = SpheroidAddedMass::new(1.0, b, RHO, AddedMassModel::PaperEq25);
            let half = 0.5 * RHO * 4.0 * PI / 3.0 * b;
            assert!(m.m_check_kg.is_finite() && m.j_check_kg_m2.is_finite());
            assert_relative_eq!(m.m_check_kg, half, max_relative = 1e-3);
            assert_relative_eq!(m.m3_check_kg, half, max_relative = 1e-3);
            assert!(m.j_check_kg_m2.abs() < 1e-4);
            let l = SpheroidAddedMass::new(1.0, b, RHO, AddedMassModel::Lamb);
            assert!(l.j_check_kg_m2.is_finite() && l.j_check_kg_m2.abs() < 1e-4);
        }
        let m = SpheroidAddedMass::new(1.0, 1.0, RHO, AddedMassModel::PaperEq25);
        let half = 0.5 * RHO * 4.0 * PI / 3.0;
        assert_relative_eq!(m.m_check_kg, half, max_relative = 1e-15);
        assert_relative_eq!(m.m3_check_kg, half, max_relative = 1e-15);
        assert_eq!(m.j_check_kg_m2, 0.0);
    }

    #[test]
    fn matrix_is_symmetric_positive_semidefinite() {
        let m = SpheroidAddedMass::new(1.25, 0.8, RHO, AddedMassModel::PaperEq25).matrix_at_cm(0.85);
        assert_relative_eq!(m, m.transpose(), epsilon = 1e-14);
        let eig = m.symmetric_eigenvalues();
        assert!(eig.iter().all(|&l| l > -1e-12), "{eig}");
        // Off-diagonal coupling: a pitch rate moves H forward (v_H = v + Omega x d e3).
        let mc = SpheroidAddedMass::new(1.25, 0.8, RHO, AddedMassModel::PaperEq25);
        assert_relative_eq!(m[(0, 4)], 0.85 * mc.m_check_kg, epsilon = 1e-14);
        assert_relative_eq!(m[(3, 3)], mc.j_check_kg_m2 + 0.85f64.powi(2) * mc.m_check_kg, epsilon = 1e-14);
    }
}
