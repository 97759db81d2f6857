//! The two-way choices of the Hua laws, as enums: the `sigma` shape of Prop. 5, the bounded
//! integrator of eq. (17) on or off, and unidirectional (Prop. 5) or bidirectional (eq. 22)
//! thrust. Written by name in JSON; files written before they had names gave them as booleans
//! (`sigma_tanh`, `integral`, `unidirectional`), and those keys and values still load.

use airship_math::SigmaKind;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Whether the position law runs the bounded nonlinear integrator of eq. (17).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Eq. (17): `z` driven by the position error, `y = x~ + z` in the law.
    Bounded,
    /// No integrator: `z = zdot = zddot = 0`.
    Off,
}

/// The sign the thrust may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ThrustSign {
    /// Prop. 5 (eq. 23): the thrust stays positive (`u = |gamma| (1 + k1 sigma(nu_3))`).
    Unidirectional,
    /// Eqs. (11)/(22): `u = gammabar_3 + |gamma| k1 nu_3`, of either sign.
    Bidirectional,
}

/// A name, or the boolean of the older key (`true` is the first of `values`).
fn name_or_bool<'de, D: Deserializer<'de>, T: Copy>(d: D, names: &'static [&'static str; 2], values: [T; 2]) -> Result<T, D::Error> {
    struct V<T> {
        names: &'static [&'static str; 2],
        values: [T; 2],
    }
    impl<T: Copy> serde::de::Visitor<'_> for V<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "\"{}\" or \"{}\" (or, as older files have it, a boolean)", self.names[0], self.names[1])
        }
        fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<T, E> {
            Ok(self.values[usize::from(!b)])
        }
        fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<T, E> {
            match self.names.iter().position(|n| *n == s) {
                Some(i) => Ok(self.values[i]),
                None => Err(E::unknown_variant(s, self.names)),
            }
        }
    }
    d.deserialize_any(V { names, values })
}

impl<'de> Deserialize<'de> for Integrator {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        name_or_bool(d, &["bounded", "off"], [Integrator::Bounded, Integrator::Off])
    }
}

impl<'de> Deserialize<'de> for ThrustSign {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        name_or_bool(d, &["unidirectional", "bidirectional"], [ThrustSign::Unidirectional, ThrustSign::Bidirectional])
    }
}

/// Serde for [`SigmaKind`] (`"tanh"` or `"algebraic"`; older files: `sigma_tanh` true/false).
pub(crate) mod sigma_kind {
    use super::*;

    pub fn serialize<S: Serializer>(k: &SigmaKind, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match k {
            SigmaKind::Tanh => "tanh",
            SigmaKind::Algebraic => "algebraic",
        })
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<SigmaKind, D::Error> {
        name_or_bool(d, &["tanh", "algebraic"], [SigmaKind::Tanh, SigmaKind::Algebraic])
    }

    /// The schema's view of it.
    #[cfg(feature = "schema")]
    #[derive(schemars::JsonSchema)]
    #[serde(rename_all = "snake_case")]
    #[allow(dead_code)]
    pub enum SigmaName {
        /// `sigma(s) = (alpha/k1) tanh(k1 s / alpha)`.
        Tanh,
        /// `sigma(s) = s / sqrt(1 + k1^2 s^2 / alpha^2)`.
        Algebraic,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_the_older_booleans_load_and_others_are_refused() {
        let i = |t: &str| serde_json::from_str::<Integrator>(t);
        assert_eq!(i("\"bounded\"").unwrap(), Integrator::Bounded);
        assert_eq!(i("\"off\"").unwrap(), Integrator::Off);
        assert_eq!(i("true").unwrap(), Integrator::Bounded);
        assert_eq!(i("false").unwrap(), Integrator::Off);
        let e = i("\"yes\"").unwrap_err().to_string();
        assert!(e.contains("bounded") && e.contains("off"), "{e}");
        assert!(i("1").is_err());
        let t = |t: &str| serde_json::from_str::<ThrustSign>(t).unwrap();
        assert_eq!((t("true"), t("false")), (ThrustSign::Unidirectional, ThrustSign::Bidirectional));
        assert_eq!(t("\"bidirectional\""), ThrustSign::Bidirectional);
        assert_eq!(serde_json::to_string(&Integrator::Off).unwrap(), "\"off\"");
        assert_eq!(serde_json::to_string(&ThrustSign::Unidirectional).unwrap(), "\"unidirectional\"");
    }
}
