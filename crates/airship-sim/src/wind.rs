//! Wind fields for the airship: a mean, steps, ramps, sums of sinusoids and Dryden turbulence
//! (MIL-F-8785C / MIL-HDBK-1797 continuous forms), all deterministic given a seed.
//!
//! The field is a function of time only: the airship hovers or moves at 0.5 m/s, far below
//! the turbulence's advection speed, so a frozen field (Taylor's hypothesis) seen by a slowly
//! moving vehicle is a function of time; position dependence would matter only for the hull's
//! 2.5 m span against turbulence scales of tens of metres (docs/wind.md).
//!
//! Dryden, one-sided PSDs in rad/s with airspeed `V` (the mean wind speed, or `airspeed_m_s`):
//! `Phi_u(w) = sigma_u^2 (2 L_u/(pi V)) / (1 + (L_u w/V)^2)`,
//! `Phi_v(w) = sigma_v^2 (L_v/(pi V)) (1 + 3 (L_v w/V)^2) / (1 + (L_v w/V)^2)^2`, and `w` like `v`.
//! Shaping filters driven by unit-intensity white noise: `H_u = sigma_u sqrt(2 L_u/V) / (1 + T_u s)`,
//! `H_v = sigma_v sqrt(L_v/V) (1 + sqrt(3) T_v s) / (1 + T_v s)^2`, `T = L/V`. `u` is discretised
//! exactly (an AR(1) with the exact variance), `v` and `w` by Euler–Maruyama at the control period
//! (error of order dt/T, below 1e-3 for the defaults). `u` is along the mean wind, `v` across it
//! (horizontal), `w` vertical (up).

use airship_math::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// A change of the wind at `t_s` by `delta_m_s` (in G), held afterwards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct WindStep {
    /// Time, s.
    pub t_s: f64,
    /// Change, m/s, G.
    pub delta_m_s: [f64; 3],
}

/// A linear change by `delta_m_s` between `t0_s` and `t1_s`, held afterwards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct WindRamp {
    /// Start, s.
    pub t0_s: f64,
    /// End, s (> start).
    pub t1_s: f64,
    /// Change, m/s, G.
    pub delta_m_s: [f64; 3],
}

/// `amplitude sin(2 pi t / period + phase)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct WindSinusoid {
    /// Amplitude, m/s, G.
    pub amplitude_m_s: [f64; 3],
    /// Period, s (> 0).
    pub period_s: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase_rad: f64,
}

/// Dryden turbulence parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DrydenSpec {
    /// sigma_u, sigma_v, sigma_w (along, across, vertical), m/s.
    pub sigma_m_s: [f64; 3],
    /// L_u, L_v, L_w, m.
    pub length_m: [f64; 3],
    /// Airspeed V used by the filters, m/s (default: the mean wind speed, at least 0.5 m/s).
    #[serde(default)]
    pub airspeed_m_s: Option<f64>,
    /// Seed of the noise (a study mixes in the realization index).
    pub seed: u64,
}

/// The wind of a scenario: the sum of every component. Directions: `direction_deg` is where the
/// wind blows *towards*, from +x towards +y in the horizontal plane of G.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean horizontal speed, m/s.
    #[serde(default)]
    pub mean_speed_m_s: f64,
    /// Direction of the mean wind, deg.
    #[serde(default)]
    pub direction_deg: f64,
    /// Steps.
    #[serde(default)]
    pub steps: Vec<WindStep>,
    /// Ramps.
    #[serde(default)]
    pub ramps: Vec<WindRamp>,
    /// Sinusoids.
    #[serde(default)]
    pub sinusoids: Vec<WindSinusoid>,
    /// Dryden turbulence.
    #[serde(default)]
    pub dryden: Option<DrydenSpec>,
}

impl WindSpec {
    /// The mean wind vector in G.
    pub fn mean_g(&self) -> Vec3 {
        let a = self.direction_deg.to_radians();
        Vec3::new(a.cos(), a.sin(), 0.0) * self.mean_speed_m_s
    }
}

/// The Dryden filter states.
#[derive(Clone, Debug)]
pub struct Dryden {
    spec: DrydenSpec,
    rng: Pcg64Mcg,
    u: f64,
    v: [f64; 2],
    w: [f64; 2],
    airspeed: f64,
}

/// A standard normal draw (Box–Muller), shared by the turbulence and the sensors' noise.
pub(crate) fn normal(rng: &mut Pcg64Mcg) -> f64 {
    // Box–Muller on two open-interval uniforms
    let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0;
    let u2 = ((rng.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Dryden {
    /// Filters at rest (zero output), noise seeded with `seed`.
    pub fn new(spec: &DrydenSpec, mean_speed_m_s: f64, seed: u64) -> Self {
        let airspeed = spec.airspeed_at_m_s(mean_speed_m_s);
        Dryden { spec: spec.clone(), rng: Pcg64Mcg::seed_from_u64(seed), u: 0.0, v: [0.0; 2], w: [0.0; 2], airspeed }
    }

    /// Draws the initial state from the stationary distribution (u exactly; v, w approximately
    /// by running the filters for 5 correlation times).
    pub fn warm_up(&mut self, dt: f64) {
        let [su, _, _] = self.spec.sigma_m_s;
        self.u = su * normal(&mut self.rng);
        let t = self.spec.length_m[1].max(self.spec.length_m[2]) / self.airspeed;
        for _ in 0..((5.0 * t / dt).ceil() as usize) {
            self.step_vw(dt);
        }
    }

    fn second_order(x: &mut [f64; 2], sigma: f64, l: f64, v: f64, dt: f64, n: f64) -> f64 {
        // state space of K (1 + sqrt(3) T s)/(1 + T s)^2 driven by unit-intensity white noise
        let t = l / v;
        let k = sigma * (l / v).sqrt();
        let (x1, x2) = (x[0], x[1]);
        x[0] = x1 + dt * x2;
        x[1] = x2 + dt * (-x1 / (t * t) - 2.0 * x2 / t) + dt.sqrt() * n;
        k / (t * t) * x[0] + k * 3f64.sqrt() / t * x[1]
    }

    fn step_vw(&mut self, dt: f64) -> (f64, f64) {
        let [_, sv, sw] = self.spec.sigma_m_s;
        let [_, lv, lw] = self.spec.length_m;
        let (nv, nw) = (normal(&mut self.rng), normal(&mut self.rng));
        (Self::second_order(&mut self.v, sv, lv, self.airspeed, dt, nv), Self::second_order(&mut self.w, sw, lw, self.airspeed, dt, nw))
    }

    /// Advances by `dt` and returns `(u, v, w)` (along, across, vertical), m/s.
    pub fn step(&mut self, dt: f64) -> Vec3 {
        let [su, _, _] = self.spec.sigma_m_s;
        let a = (-dt * self.airspeed / self.spec.length_m[0]).exp();
        self.u = a * self.u + su * (1.0 - a * a).sqrt() * normal(&mut self.rng);
        let (v, w) = self.step_vw(dt);
        Vec3::new(self.u, v, w)
    }
}

/// A wind specification (or a sampling step) outside its range: the field, relative to the
/// specification (e.g. `ramps[0].t1_s`), its value and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range: {allowed}")]
pub struct WindError {
    /// The field, relative to the wind specification.
    pub field: String,
    /// The offending value.
    pub value: f64,
    /// The allowed range, in words (with the numbers it depends on).
    pub allowed: String,
}

/// The turbulence's airspeed `V` is at least this, m/s (the filters' time constants are `L / V`).
pub const MIN_TURBULENCE_AIRSPEED_M_S: f64 = 0.5;

/// The most control periods the turbulence is warmed up over (5 `L / V` of them, see
/// [`WindSpec::check_step`]): about two seconds of one core.
pub const MAX_WARM_UP_STEPS: f64 = 1e8;

impl DrydenSpec {
    /// The airspeed the filters are scaled with, for a mean wind of `mean_speed_m_s`:
    /// `airspeed_m_s`, else the mean wind speed, at least [`MIN_TURBULENCE_AIRSPEED_M_S`], m/s.
    pub fn airspeed_at_m_s(&self, mean_speed_m_s: f64) -> f64 {
        self.airspeed_m_s.unwrap_or(mean_speed_m_s).max(MIN_TURBULENCE_AIRSPEED_M_S)
    }

    /// The time constant `L / V` of the filter of component `i` (0 along, 1 across, 2 vertical), s.
    pub fn time_constant_s(&self, i: usize, airspeed_m_s: f64) -> f64 {
        self.length_m[i] / airspeed_m_s
    }
}

impl WindSpec {
    /// Checks a wind to be played every `dt_s` s (the control period): every field's range
    /// ([`WindSpec::check`]), the step (a finite number > 0, field `dt_s`: a zero step would warm
    /// the filter up forever) and the turbulence against it ([`WindSpec::check_step`]). What
    /// validation, each realization's world and [`WindField::try_new`] call.
    pub fn check_at(&self, dt_s: f64) -> Result<(), WindError> {
        self.check()?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(WindError { field: "dt_s".into(), value: dt_s, allowed: "a finite number > 0".into() });
        }
        self.check_step(dt_s)
    }

    /// Checks the turbulence against the control period `dt_s` it is stepped at (after
    /// [`WindSpec::check`]). The across and vertical filters take explicit Euler steps of a
    /// critically damped second-order system of time constant `T = L / V`, whose step matrix
    /// has the double eigenvalue `1 - dt / T`: stable only for `dt < 2 T`. Their warm-up runs
    /// `5 T / dt` steps, at most [`MAX_WARM_UP_STEPS`] (a length of 1e300 m warmed up forever).
    pub fn check_step(&self, dt_s: f64) -> Result<(), WindError> {
        let Some(d) = &self.dryden else { return Ok(()) };
        let v = d.airspeed_at_m_s(self.mean_speed_m_s);
        for i in 1..3 {
            let t = d.time_constant_s(i, v);
            let field = format!("dryden.length_m[{i}]");
            if dt_s >= 2.0 * t {
                let allowed = format!(
                    "more than {} m: L / V = {t:e} s at V = {v} m/s must exceed half the control period {dt_s} s, or the turbulence filter (one step a period) is unstable",
                    dt_s / 2.0 * v
                );
                return Err(WindError { field, value: d.length_m[i], allowed });
            }
            if 5.0 * t / dt_s > MAX_WARM_UP_STEPS {
                let allowed = format!(
                    "at most {:e} m: L / V = {t:e} s at V = {v} m/s, and the filter is warmed up over 5 L / V, at most {MAX_WARM_UP_STEPS:e} control periods of {dt_s} s",
                    MAX_WARM_UP_STEPS * dt_s / 5.0 * v
                );
                return Err(WindError { field, value: d.length_m[i], allowed });
            }
        }
        Ok(())
    }

    /// Checks every field's range (a field that would make the wind NaN is refused; the
    /// turbulence against the control period: [`WindSpec::check_step`]).
    pub fn check(&self) -> Result<(), WindError> {
        let bad = |field: String, value: f64, allowed: &str| Err(WindError { field, value, allowed: allowed.to_string() });
        let finite3 = |field: String, v: &[f64; 3]| match v.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(WindError { field, value: *x, allowed: "finite numbers".into() }),
            None => Ok(()),
        };
        if !(self.mean_speed_m_s.is_finite() && self.mean_speed_m_s >= 0.0) {
            return bad("mean_speed_m_s".into(), self.mean_speed_m_s, "a finite number >= 0");
        }
        if !self.direction_deg.is_finite() {
            return bad("direction_deg".into(), self.direction_deg, "a finite number");
        }
        for (i, st) in self.steps.iter().enumerate() {
            if !st.t_s.is_finite() {
                return bad(format!("steps[{i}].t_s"), st.t_s, "a finite number");
            }
            finite3(format!("steps[{i}].delta_m_s"), &st.delta_m_s)?;
        }
        for (i, r) in self.ramps.iter().enumerate() {
            if !r.t0_s.is_finite() {
                return bad(format!("ramps[{i}].t0_s"), r.t0_s, "a finite number");
            }
            if !(r.t1_s.is_finite() && r.t1_s > r.t0_s) {
                return bad(format!("ramps[{i}].t1_s"), r.t1_s, "> t0_s");
            }
            finite3(format!("ramps[{i}].delta_m_s"), &r.delta_m_s)?;
        }
        for (i, w) in self.sinusoids.iter().enumerate() {
            if !(w.period_s.is_finite() && w.period_s > 0.0) {
                return bad(format!("sinusoids[{i}].period_s"), w.period_s, "a finite number > 0");
            }
            if !w.phase_rad.is_finite() {
                return bad(format!("sinusoids[{i}].phase_rad"), w.phase_rad, "a finite number");
            }
            finite3(format!("sinusoids[{i}].amplitude_m_s"), &w.amplitude_m_s)?;
        }
        if let Some(d) = &self.dryden {
            for i in 0..3 {
                if !(d.sigma_m_s[i].is_finite() && d.sigma_m_s[i] >= 0.0) {
                    return bad(format!("dryden.sigma_m_s[{i}]"), d.sigma_m_s[i], "a finite number >= 0");
                }
                if !(d.length_m[i].is_finite() && d.length_m[i] > 0.0) {
                    return bad(format!("dryden.length_m[{i}]"), d.length_m[i], "a finite number > 0");
                }
            }
            if let Some(v) = d.airspeed_m_s
                && !(v.is_finite() && v > 0.0)
            {
                return bad("dryden.airspeed_m_s".into(), v, "a finite number > 0");
            }
        }
        Ok(())
    }
}

/// A wind field being played: deterministic components plus the turbulence state.
#[derive(Clone, Debug)]
pub struct WindField {
    spec: WindSpec,
    mean: Vec3,
    along: Vec3,
    across: Vec3,
    dryden: Option<Dryden>,
    gust: Vec3,
}

impl WindField {
    /// A field from its spec, sampled every `dt` s; the turbulence (if any) is seeded with
    /// `dryden.seed` mixed with `stream` (a realization index), and starts from its stationary
    /// distribution. Refuses what [`WindSpec::check_at`] refuses.
    pub fn try_new(spec: &WindSpec, stream: u64, dt: f64) -> Result<Self, WindError> {
        spec.check_at(dt)?;
        Ok(Self::checked(spec, stream, dt))
    }

    fn checked(spec: &WindSpec, stream: u64, dt: f64) -> Self {
        let mean = spec.mean_g();
        let a = spec.direction_deg.to_radians();
        let along = Vec3::new(a.cos(), a.sin(), 0.0);
        let across = Vec3::new(-a.sin(), a.cos(), 0.0);
        let dryden = spec.dryden.as_ref().map(|d| {
            let seed = d.seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
            let mut dr = Dryden::new(d, spec.mean_speed_m_s, seed);
            dr.warm_up(dt);
            dr
        });
        WindField { spec: spec.clone(), mean, along, across, dryden, gust: Vec3::zeros() }
    }

    /// The wind at `t` after advancing the turbulence by `dt` (call once per control period, in order).
    pub fn sample(&mut self, t: f64, dt: f64) -> Vec3 {
        let mut w = self.mean + self.deterministic(t);
        if let Some(d) = &mut self.dryden {
            let g = d.step(dt);
            self.gust = self.along * g.x + self.across * g.y + Vec3::z() * g.z;
            w += self.gust;
        }
        w
    }

    /// Steps, ramps and sinusoids at `t` (no mean, no turbulence), m/s, G.
    pub fn deterministic(&self, t: f64) -> Vec3 {
        let mut w = Vec3::zeros();
        for s in &self.spec.steps {
            if t >= s.t_s {
                w += Vec3::from(s.delta_m_s);
            }
        }
        for r in &self.spec.ramps {
            let f = ((t - r.t0_s) / (r.t1_s - r.t0_s)).clamp(0.0, 1.0);
            w += Vec3::from(r.delta_m_s) * f;
        }
        for s in &self.spec.sinusoids {
            w += Vec3::from(s.amplitude_m_s) * (2.0 * std::f64::consts::PI * t / s.period_s + s.phase_rad).sin();
        }
        w
    }
}

#[cfg(test)]
mod tests {

    /// A zero sampling step (which would warm the turbulence filter up forever) and fields that
    /// would make the wind NaN are refused, the field named.
    #[test]
    fn a_wind_that_cannot_be_played_is_refused() {
        let spec: WindSpec = serde_json::from_str(
            r#"{"mean_speed_m_s": 3.0, "direction_deg": 10.0, "dryden": {"sigma_m_s": [1.0, 1.0, 0.5], "length_m": [50.0, 50.0, 20.0], "seed": 1}}"#,
        )
        .unwrap();
        assert!(WindField::try_new(&spec, 0, 0.01).is_ok());
        let field = |spec: &WindSpec, dt: f64| WindField::try_new(spec, 0, dt).err().map(|e| e.field);
        assert_eq!(field(&spec, 0.0).as_deref(), Some("dt_s"));
        assert_eq!(field(&spec, f64::NAN).as_deref(), Some("dt_s"));
        let mut s = spec.clone();
        s.dryden.as_mut().unwrap().length_m[2] = 0.0;
        assert_eq!(field(&s, 0.01).as_deref(), Some("dryden.length_m[2]"));
        let mut s = spec.clone();
        s.ramps.push(WindRamp { t0_s: 5.0, t1_s: 5.0, delta_m_s: [1.0, 0.0, 0.0] });
        assert_eq!(field(&s, 0.01).as_deref(), Some("ramps[0].t1_s"));
        let mut s = spec;
        s.sinusoids.push(WindSinusoid { amplitude_m_s: [f64::INFINITY, 0.0, 0.0], period_s: 7.0, phase_rad: 0.0 });
        assert_eq!(field(&s, 0.01).as_deref(), Some("sinusoids[0].amplitude_m_s"));
    }

    /// A turbulence length whose warm-up would never end (1e300 m: 5 L / V / dt steps) or whose
    /// filter would be unstable at the control period is refused, naming the length and the
    /// bound: at V = 3 m/s and dt = 0.01 s, L at most 1e8 x 0.01 / 5 x 3 = 6e5 m, more than
    /// dt / 2 x V = 0.015 m.
    #[test]
    fn a_turbulence_length_the_filter_cannot_step_is_refused() {
        let spec: WindSpec = serde_json::from_str(
            r#"{"mean_speed_m_s": 3.0, "direction_deg": 10.0, "dryden": {"sigma_m_s": [1.0, 1.0, 0.5], "length_m": [50.0, 50.0, 20.0], "seed": 1}}"#,
        )
        .unwrap();
        let with = |i: usize, l: f64| {
            let mut s = spec.clone();
            s.dryden.as_mut().unwrap().length_m[i] = l;
            WindField::try_new(&s, 0, 0.01)
        };
        for (l, bound) in
            [(1e300, "at most 6e5 m"), (6.0001e5, "at most 6e5 m"), (0.015, "more than 0.015 m"), (1e-300, "more than 0.015 m")]
        {
            let e = with(1, l).err().unwrap_or_else(|| panic!("L = {l} accepted"));
            assert_eq!(e.field, "dryden.length_m[1]");
            assert!(e.allowed.starts_with(bound), "{l}: {}", e.allowed);
        }
        assert_eq!(with(2, 1e300).err().map(|e| e.field).as_deref(), Some("dryden.length_m[2]"));
        // just inside the bounds (the long one checked without its warm-up: 10^8 steps)
        let mut long = spec.clone();
        long.dryden.as_mut().unwrap().length_m[1] = 5.9999e5;
        assert!(long.check_step(0.01).is_ok() && with(1, 0.0151).is_ok());
        // the along-wind filter is the exact discretisation: any length steps
        assert!(with(0, 1e300).is_ok() && with(0, 1e-300).is_ok());
    }

    /// The bound `dt < 2 T` is the filter's: without noise, the step's double eigenvalue
    /// `1 - dt / T` makes the state decay for dt / T = 1.9 and grow for 2.1.
    #[test]
    fn the_second_order_filter_is_stable_below_twice_its_time_constant() {
        let run = |h: f64| {
            let (l, v) = (1.0, 1.0);
            let mut x = [1.0, 0.0];
            (0..2000).for_each(|_| {
                Dryden::second_order(&mut x, 1.0, l, v, h * l / v, 0.0);
            });
            x[0].abs().max(x[1].abs())
        };
        assert!(run(1.9) < 1e-10, "{}", run(1.9));
        assert!(run(2.1) > 1e10, "{}", run(2.1));
    }
    use super::*;

    /// Library input the CLI never gives: no field, or more fields than lanes, is refused.
    #[test]
    fn lane_winds_hold_one_to_max_lanes_fields() {
        let spec = WindSpec { mean_speed_m_s: 1.0, direction_deg: 0.0, steps: vec![], ramps: vec![], sinusoids: vec![], dryden: None };
        let mut fields: Vec<WindField> = (0..9).map(|i| WindField::try_new(&spec, i, 0.01).unwrap()).collect();
        assert!(crate::LaneWinds::try_new(&mut fields[..0]).is_none());
        assert!(crate::LaneWinds::try_new(&mut fields[..]).is_none());
        assert!(crate::LaneWinds::try_new(&mut fields[..8]).is_some());
    }

    #[test]
    fn deterministic_components_add_up() {
        let spec = WindSpec {
            mean_speed_m_s: 2.0,
            direction_deg: 90.0,
            steps: vec![WindStep { t_s: 10.0, delta_m_s: [1.0, 0.0, 0.0] }],
            ramps: vec![WindRamp { t0_s: 0.0, t1_s: 4.0, delta_m_s: [0.0, 0.0, 2.0] }],
            sinusoids: vec![WindSinusoid { amplitude_m_s: [0.0, 0.5, 0.0], period_s: 8.0, phase_rad: 0.0 }],
            dryden: None,
        };
        let mut f = WindField::try_new(&spec, 0, 0.01).unwrap();
        let w = f.sample(12.0, 0.01);
        let expect = Vec3::new(1.0, 2.0 + 0.5 * (2.0 * std::f64::consts::PI * 12.0 / 8.0).sin(), 2.0);
        assert!((w - expect).norm() < 1e-12, "{w:?}");
        assert!((f.sample(2.0, 0.01).z - 1.0).abs() < 1e-12);
    }
}
