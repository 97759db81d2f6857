//! Sensing: what stands between the plant's true state and the controller (docs/sensing.md).
//!
//! A [`SensorSpec`] describes GNSS-like position and velocity fixes (rate, white noise,
//! constant bias, latency), an IMU (rate; gyro white noise and a bias random walk;
//! navigation-frame accelerometer noise) and an attitude reference (rate, noise). Each sensor is
//! sampled every `n` control periods and held in between (zero-order hold); latency is a delay
//! line of control periods. A [`SensorSuite`] turns the true state at each control instant into
//! the estimate the controller flies on: [`airship_control::estimation`]'s Kalman filter for
//! position and velocity, its complementary filter for attitude and rate. No `sensors` block is
//! perfect sensing: the loop then passes the true state, as in both papers.
//!
//! The IMU gives increments, as real ones do: the gyro the rotation since its last sample over
//! its period (`log` of the rotation, in B) and the accelerometer the velocity change over its
//! period, in G (its strapdown resolution is taken as exact). So a noise-free IMU dead-reckons
//! exactly and the Kalman filter's model (acceleration held over a step, white noise per sample)
//! is the truth's.

use crate::wind::normal;
use airship_control::estimation::{AttitudeFilter, PositionKalman};
use airship_control::{ControlOutput, LoopDriver, Measurement, ReferenceSample};
use airship_math::{Mat3, Real, Vec3, body_rotation_between, lane, lanes_from_fn, rotate_body};
use nalgebra::{Matrix3, Vector3, Vector6};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// GNSS-like fixes of position (and optionally velocity), in G.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GnssSpec {
    /// Fix rate, Hz (its period a whole number of control periods).
    #[serde(default = "default_gnss_rate")]
    pub rate_hz: f64,
    /// Standard deviation of each fix's position noise along x, y, z of G, m (white).
    pub position_noise_m: [f64; 3],
    /// Standard deviation of each fix's velocity noise along x, y, z of G, m/s (absent: no
    /// velocity fixes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_noise_m_s: Option<[f64; 3]>,
    /// Constant position bias, m, G (the filter does not know it).
    #[serde(default)]
    pub bias_m: [f64; 3],
    /// Latency: a fix holds the state this long before it arrives, s (a whole number of
    /// control periods, <= 10 s; the filter fuses it on arrival).
    #[serde(default)]
    pub latency_s: f64,
}

fn default_gnss_rate() -> f64 {
    10.0
}

/// An IMU: gyro and navigation-frame accelerometer, sampled together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ImuSpec {
    /// Sample rate, Hz (absent: every control period; else its period a whole number of them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Standard deviation of each gyro sample's white noise per axis, rad/s.
    #[serde(default)]
    pub gyro_noise_rad_s: f64,
    /// The gyro bias at t = 0, rad/s, B.
    #[serde(default)]
    pub gyro_bias_rad_s: [f64; 3],
    /// Intensity of the gyro bias random walk, rad/s per sqrt(s) (the bias changes by
    /// `N(0, (walk)^2 T)` per sample period `T`).
    #[serde(default)]
    pub gyro_bias_walk_rad_s_sqrt_s: f64,
    /// Standard deviation of each accelerometer sample's white noise per axis of G, m/s^2
    /// (> 0 when there are GNSS fixes: it is the Kalman filter's process noise).
    #[serde(default)]
    pub accel_noise_m_s2: f64,
}

/// An attitude reference (the tilt from gravity and the heading from a magnetometer, as an
/// AHRS gives them), as a noisy attitude: the true one turned by a random rotation vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AttitudeReferenceSpec {
    /// Sample rate, Hz (its period a whole number of control periods).
    #[serde(default = "default_attitude_rate")]
    pub rate_hz: f64,
    /// Standard deviation of the rotation-vector noise per body axis, rad.
    pub noise_rad: f64,
    /// The complementary filter's correction per sample, in [0, 1] (absent: the steady Kalman
    /// gain of the sensors' noise, [`AttitudeFilter::steady_gain`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter_gain: Option<f64>,
}

fn default_attitude_rate() -> f64 {
    50.0
}

/// The sensors of a flight (`sensors` in a scenario); a block left out is a perfect sensor.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Seed of the sensors' noise (a study mixes in the realization index).
    #[serde(default)]
    pub seed: u64,
    /// Position and velocity fixes (absent: the true position and velocity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gnss: Option<GnssSpec>,
    /// Gyro and accelerometer (absent: noise-free increments).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imu: Option<ImuSpec>,
    /// Attitude reference (absent: the true attitude and rate, unless the IMU is noisy: then
    /// the attitude is dead-reckoned from the gyro alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude: Option<AttitudeReferenceSpec>,
}

/// A sensor field outside its range (`field` relative to `sensors`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("sensors.{field} = {value} is out of range: {allowed}")]
pub struct SensorError {
    /// The field, e.g. `gnss.rate_hz`.
    pub field: String,
    /// Offending value.
    pub value: f64,
    /// Allowed range in words.
    pub allowed: &'static str,
}

/// Control periods per sensor sample: `1 / (rate T)` when that is a whole number >= 1.
fn periods_of(field: &str, rate_hz: f64, control_period_s: f64) -> Result<usize, SensorError> {
    let n = 1.0 / (rate_hz * control_period_s);
    let k = n.round();
    if rate_hz.is_finite() && rate_hz > 0.0 && k >= 1.0 && (n - k).abs() <= 1e-9 * n && k <= 1e9 {
        Ok(k as usize)
    } else {
        Err(SensorError {
            field: field.into(),
            value: rate_hz,
            allowed: "a rate > 0 whose period is a whole number of control periods (at most the control rate)",
        })
    }
}

fn non_negative(field: String, v: f64) -> Result<f64, SensorError> {
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(SensorError { field, value: v, allowed: "a finite number >= 0" }) }
}

fn finite(field: String, v: f64) -> Result<f64, SensorError> {
    if v.is_finite() { Ok(v) } else { Err(SensorError { field, value: v, allowed: "a finite number" }) }
}

/// A [`SensorSpec`] checked against a control period: sample periods in control periods.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorPlan {
    spec: SensorSpec,
    control_period_s: f64,
    gnss_every: usize,
    gnss_delay: usize,
    imu_every: usize,
    attitude_every: usize,
    attitude_gain: f64,
}

impl SensorSpec {
    /// Checks every field against the loop's control period; the plan the suites run.
    pub fn plan(&self, control_period_s: f64) -> Result<SensorPlan, SensorError> {
        let (mut gnss_every, mut gnss_delay, mut imu_every, mut attitude_every) = (1, 0, 1, 1);
        if let Some(g) = &self.gnss {
            gnss_every = periods_of("gnss.rate_hz", g.rate_hz, control_period_s)?;
            for a in 0..3 {
                non_negative(format!("gnss.position_noise_m[{a}]"), g.position_noise_m[a])?;
                finite(format!("gnss.bias_m[{a}]"), g.bias_m[a])?;
                if let Some(v) = g.velocity_noise_m_s {
                    non_negative(format!("gnss.velocity_noise_m_s[{a}]"), v[a])?;
                }
            }
            let d = g.latency_s / control_period_s;
            if !(g.latency_s.is_finite() && (0.0..=10.0).contains(&g.latency_s) && (d - d.round()).abs() <= 1e-9 * d.max(1.0)) {
                return Err(SensorError {
                    field: "gnss.latency_s".into(),
                    value: g.latency_s,
                    allowed: "a whole number of control periods in [0, 10] s",
                });
            }
            gnss_delay = d.round() as usize;
            let accel = self.imu.as_ref().map_or(0.0, |i| i.accel_noise_m_s2);
            if accel.is_nan() || accel <= 0.0 {
                return Err(SensorError {
                    field: "imu.accel_noise_m_s2".into(),
                    value: accel,
                    allowed: "> 0 when there are GNSS fixes (the Kalman filter's process noise): add an imu block",
                });
            }
        }
        if let Some(i) = &self.imu {
            if let Some(r) = i.rate_hz {
                imu_every = periods_of("imu.rate_hz", r, control_period_s)?;
            }
            non_negative("imu.gyro_noise_rad_s".into(), i.gyro_noise_rad_s)?;
            non_negative("imu.gyro_bias_walk_rad_s_sqrt_s".into(), i.gyro_bias_walk_rad_s_sqrt_s)?;
            non_negative("imu.accel_noise_m_s2".into(), i.accel_noise_m_s2)?;
            for a in 0..3 {
                finite(format!("imu.gyro_bias_rad_s[{a}]"), i.gyro_bias_rad_s[a])?;
            }
        }
        let mut attitude_gain = 0.0;
        if let Some(a) = &self.attitude {
            attitude_every = periods_of("attitude.rate_hz", a.rate_hz, control_period_s)?;
            non_negative("attitude.noise_rad".into(), a.noise_rad)?;
            attitude_gain = match a.filter_gain {
                Some(k) if k.is_finite() && (0.0..=1.0).contains(&k) => k,
                Some(k) => return Err(SensorError { field: "attitude.filter_gain".into(), value: k, allowed: "a number in [0, 1]" }),
                None => {
                    let gyro = self.imu.as_ref().map_or(0.0, |i| i.gyro_noise_rad_s);
                    let t_imu = imu_every as f64 * control_period_s;
                    AttitudeFilter::steady_gain(gyro, t_imu, a.noise_rad, attitude_every as f64 * control_period_s)
                }
            };
        }
        Ok(SensorPlan { spec: self.clone(), control_period_s, gnss_every, gnss_delay, imu_every, attitude_every, attitude_gain })
    }
}

impl SensorPlan {
    /// The sensor suite of realization `stream` (its noise seeded from the spec's seed and the
    /// stream, so each realization has its own sequence whatever the order it is flown in).
    pub fn suite(&self, stream: u64) -> SensorSuite {
        let seed = self.spec.seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03).rotate_left(29) ^ 0x5EA5_0125;
        SensorSuite { plan: self.clone(), seed, state: None, log_every: None, log: Vec::new() }
    }
    /// The complementary filter's gain per attitude-reference sample.
    pub fn attitude_gain(&self) -> f64 {
        self.attitude_gain
    }
    /// The spec the plan was made from.
    pub fn spec(&self) -> &SensorSpec {
        &self.spec
    }
}

/// The estimate against the truth at one control instant (for the estimation-error figure).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateRecord {
    /// Time, s.
    pub t_s: f64,
    /// Estimate minus truth, position, m, G.
    pub position_error_g: Vec3,
    /// Estimate minus truth, velocity, m/s, G.
    pub velocity_error_g: Vec3,
    /// Rotation vector from the true attitude to the estimate, rad, B.
    pub attitude_error_b: Vec3,
    /// The Kalman filter's standard deviations of position, m (zero without GNSS).
    pub position_std_g: Vec3,
    /// ... of velocity, m/s (zero without GNSS).
    pub velocity_std_g: Vec3,
    /// The filter's normalized estimation error squared of position and velocity (6 d.o.f.;
    /// NaN without GNSS).
    pub nees: f64,
}

/// The running state of one realization's sensors and estimator.
#[derive(Clone, Debug)]
struct SuiteState {
    rng: Pcg64Mcg,
    k: usize,
    gyro_bias_b: Vec3,
    /// The truth at the last IMU sample: velocity (G) and attitude.
    imu_velocity_g: Vec3,
    imu_attitude: Mat3,
    gyro_b: Vec3,
    accel_g: Vec3,
    /// True (position, velocity) of the last control instants, newest last (the GNSS delay line).
    delay: VecDeque<(Vec3, Vec3)>,
    kf: Option<PositionKalman>,
    cf: AttitudeFilter,
}

/// One realization's sensors and estimator: [`SensorSuite::estimate`] at each control instant.
#[derive(Clone, Debug)]
pub struct SensorSuite {
    plan: SensorPlan,
    seed: u64,
    state: Option<SuiteState>,
    log_every: Option<usize>,
    log: Vec<EstimateRecord>,
}

impl SensorSuite {
    /// Records the estimate against the truth every `every` control instants (from t = 0).
    pub fn with_log(mut self, every: usize) -> Self {
        self.log_every = Some(every.max(1));
        self
    }
    /// The records so far ([`SensorSuite::with_log`]).
    pub fn log(&self) -> &[EstimateRecord] {
        &self.log
    }
    /// Back to t = 0: the same noise sequence again.
    pub fn reset(&mut self) {
        self.state = None;
        self.log.clear();
    }

    fn gauss3(rng: &mut Pcg64Mcg, std: &[f64; 3]) -> Vec3 {
        Vec3::new(std[0] * normal(rng), std[1] * normal(rng), std[2] * normal(rng))
    }

    fn start(&self, truth: &Measurement) -> SuiteState {
        let p = &self.plan;
        let s = &p.spec;
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed);
        let kf = s.gnss.as_ref().map(|g| {
            // the filter starts at the truth plus a draw from its own initial covariance
            let std_p = Vec3::from(g.position_noise_m);
            let std_v = Vec3::from(g.velocity_noise_m_s.unwrap_or([INITIAL_VELOCITY_STD_M_S; 3]));
            let p0 = truth.position_g + Self::gauss3(&mut rng, &g.position_noise_m);
            let v0 = truth.velocity_g + Self::gauss3(&mut rng, &std_v.into());
            PositionKalman::new(&p0, &v0, &std_p, &std_v)
        });
        let noise = s.attitude.as_ref().map_or(0.0, |a| a.noise_rad);
        let d0 = rotate_body(&truth.attitude, &Self::gauss3(&mut rng, &[noise; 3]));
        let cf = AttitudeFilter::new(d0, p.attitude_gain, p.attitude_every as f64 * p.control_period_s);
        SuiteState {
            rng,
            k: 0,
            gyro_bias_b: Vec3::from(s.imu.as_ref().map_or([0.0; 3], |i| i.gyro_bias_rad_s)),
            imu_velocity_g: truth.velocity_g,
            imu_attitude: truth.attitude,
            gyro_b: truth.angular_velocity_b,
            accel_g: Vec3::zeros(),
            delay: VecDeque::with_capacity(p.gnss_delay + 1),
            kf,
            cf,
        }
    }

    /// The estimate at this control instant from the true state `truth` (position and velocity
    /// in G, attitude `D`, body rate in B): the sensors sampled (those whose instant it is),
    /// the filters propagated over the last control period and corrected.
    pub fn estimate(&mut self, truth: &Measurement) -> Measurement {
        let mut st = match self.state.take() {
            Some(st) => st,
            None => self.start(truth),
        };
        let p = &self.plan;
        let s = &p.spec;
        let dt = p.control_period_s;
        // IMU: increments since its last sample, plus noise; the bias walks
        if st.k > 0 && st.k % p.imu_every == 0 {
            let t_imu = p.imu_every as f64 * dt;
            let imu = s.imu.as_ref();
            let (gyro_std, walk, accel_std) =
                imu.map_or((0.0, 0.0, 0.0), |i| (i.gyro_noise_rad_s, i.gyro_bias_walk_rad_s_sqrt_s, i.accel_noise_m_s2));
            st.gyro_bias_b += Self::gauss3(&mut st.rng, &[walk * t_imu.sqrt(); 3]);
            let turned = body_rotation_between(&st.imu_attitude, &truth.attitude) / t_imu;
            st.gyro_b = turned + st.gyro_bias_b + Self::gauss3(&mut st.rng, &[gyro_std; 3]);
            st.accel_g = (truth.velocity_g - st.imu_velocity_g) / t_imu + Self::gauss3(&mut st.rng, &[accel_std; 3]);
            st.imu_velocity_g = truth.velocity_g;
            st.imu_attitude = truth.attitude;
        }
        if st.k > 0 {
            st.cf.predict(dt, &st.gyro_b);
            if let (Some(kf), Some(i)) = (st.kf.as_mut(), s.imu.as_ref()) {
                kf.predict(dt, &st.accel_g, &Vec3::repeat(i.accel_noise_m_s2));
            }
        }
        // GNSS: the delay line, and a fix when its instant comes and its state is old enough
        if let (Some(g), Some(kf)) = (s.gnss.as_ref(), st.kf.as_mut()) {
            st.delay.push_back((truth.position_g, truth.velocity_g));
            if st.delay.len() > p.gnss_delay + 1 {
                st.delay.pop_front();
            }
            if st.k % p.gnss_every == 0 && st.k >= p.gnss_delay {
                let (p_old, v_old) = st.delay[0];
                let y = p_old + Vector3::from(g.bias_m) + Self::gauss3(&mut st.rng, &g.position_noise_m);
                kf.update_position(&y, &Vec3::from(g.position_noise_m));
                if let Some(vn) = g.velocity_noise_m_s {
                    let yv = v_old + Self::gauss3(&mut st.rng, &vn);
                    kf.update_velocity(&yv, &Vec3::from(vn));
                }
            }
        }
        // attitude reference
        if let Some(a) = s.attitude.as_ref()
            && st.k > 0
            && st.k % p.attitude_every == 0
        {
            let measured = rotate_body(&truth.attitude, &Self::gauss3(&mut st.rng, &[a.noise_rad; 3]));
            st.cf.correct(&measured);
        }
        let (position_g, velocity_g) = st.kf.as_ref().map_or((truth.position_g, truth.velocity_g), |kf| (kf.position_g(), kf.velocity_g()));
        let attitude_sensed = s.attitude.is_some() || s.imu.is_some();
        let out = Measurement {
            position_g,
            velocity_g,
            attitude: if attitude_sensed { st.cf.attitude } else { truth.attitude },
            angular_velocity_b: if attitude_sensed { st.cf.rate_b(&st.gyro_b) } else { truth.angular_velocity_b },
        };
        if let Some(every) = self.log_every
            && st.k % every == 0
        {
            let kf = st.kf.as_ref();
            self.log.push(EstimateRecord {
                t_s: st.k as f64 * dt,
                position_error_g: out.position_g - truth.position_g,
                velocity_error_g: out.velocity_g - truth.velocity_g,
                attitude_error_b: body_rotation_between(&truth.attitude, &out.attitude),
                position_std_g: kf.map_or(Vec3::zeros(), |k| k.position_std_g()),
                velocity_std_g: kf.map_or(Vec3::zeros(), |k| k.velocity_std_g()),
                nees: kf.map_or(f64::NAN, |k| k.nees(&truth.position_g, &truth.velocity_g)),
            });
        }
        st.k += 1;
        self.state = Some(st);
        out
    }

    /// The Kalman filter's state, once the suite has started (None without GNSS).
    pub fn kalman(&self) -> Option<&PositionKalman> {
        self.state.as_ref().and_then(|s| s.kf.as_ref())
    }
}

/// The initial velocity uncertainty of the Kalman filter when GNSS gives no velocity, m/s
/// (the airship starts at rest, so its true initial error is smaller).
pub const INITIAL_VELOCITY_STD_M_S: f64 = 0.05;

/// A driver flown on estimates: each lane's true state goes through its own [`SensorSuite`],
/// and `inner` (any driver, in lanes) gets the estimates.
pub struct Sensed<'a, T: Real> {
    /// What drives the rotors.
    pub inner: &'a mut dyn LoopDriver<T>,
    /// One suite per lane in use (lanes past its length copy the last).
    pub suites: &'a mut [SensorSuite],
}

impl<T: Real> LoopDriver<T> for Sensed<'_, T> {
    fn reset(&mut self) {
        self.inner.reset();
        self.suites.iter_mut().for_each(SensorSuite::reset);
    }
    fn initial_commands(&self) -> Vector6<T> {
        self.inner.initial_commands()
    }
    fn sample(&mut self, t_s: f64, m: &Measurement<T>, r: &ReferenceSample, out: &mut Option<ControlOutput<T>>) -> Vector6<T> {
        let n = self.suites.len();
        let mut est = [Measurement::<f64> {
            position_g: Vec3::zeros(),
            velocity_g: Vec3::zeros(),
            attitude: Mat3::identity(),
            angular_velocity_b: Vec3::zeros(),
        }; airship_math::MAX_LANES];
        for (i, suite) in self.suites.iter_mut().enumerate().take(T::LANES) {
            let truth = Measurement {
                position_g: m.position_g.map(|a| lane(a, i)),
                velocity_g: m.velocity_g.map(|a| lane(a, i)),
                attitude: m.attitude.map(|a| lane(a, i)),
                angular_velocity_b: m.angular_velocity_b.map(|a| lane(a, i)),
            };
            est[i] = suite.estimate(&truth);
        }
        let pick = |i: usize| &est[i.min(n.max(1) - 1)];
        let gathered = Measurement {
            position_g: Vector3::from_fn(|r, _| lanes_from_fn(|i| pick(i).position_g[r])),
            velocity_g: Vector3::from_fn(|r, _| lanes_from_fn(|i| pick(i).velocity_g[r])),
            attitude: Matrix3::from_fn(|r, c| lanes_from_fn(|i| pick(i).attitude[(r, c)])),
            angular_velocity_b: Vector3::from_fn(|r, _| lanes_from_fn(|i| pick(i).angular_velocity_b[r])),
        };
        self.inner.sample(t_s, &gathered, r, out)
    }
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        self.inner.rotor_fault_detected(lanes, rotor, effectiveness);
    }
}
