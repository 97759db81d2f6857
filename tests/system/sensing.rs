//! Sensing and estimation (issue 19): the Kalman filter's consistency in the closed loop, and
//! the variance the sensor noise leaves in the hover against the Lyapunov equation of the
//! linearized loop.

use airship_scenario::spec::ReferenceSpec;
use airship_sim::SensorSpec;
use airship_sim::sensing::{GnssSpec, ImuSpec};
use airship_system_tests::{raw, valid};
use nalgebra::{SMatrix, SVector};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The paper vehicle and Santos–Cunha gains holding (0, 0, 5) m for `t_final_s`, with `sensors`.
fn hover(sensors: Option<SensorSpec>, t_final_s: f64, output_interval_s: f64) -> airship_scenario::Scenario {
    let mut s = raw("paper_nominal");
    s.reference = Some(ReferenceSpec::Point { position_m: [0.0, 0.0, 5.0], heading_rad: 0.0 });
    s.simulation.t_final_s = t_final_s;
    s.simulation.output_interval_s = output_interval_s;
    s.sensors = sensors;
    s.requirements.clear();
    s
}

fn gnss_imu(seed: u64, position_std: f64, velocity_std: Option<f64>, accel_std: f64) -> SensorSpec {
    SensorSpec {
        seed,
        gnss: Some(GnssSpec {
            rate_hz: 10.0,
            position_noise_m: [position_std; 3],
            velocity_noise_m_s: velocity_std.map(|v| [v; 3]),
            bias_m: [0.0; 3],
            latency_s: 0.0,
        }),
        imu: Some(ImuSpec {
            rate_hz: None,
            gyro_noise_rad_s: 0.0,
            gyro_bias_rad_s: [0.0; 3],
            gyro_bias_walk_rad_s_sqrt_s: 0.0,
            accel_noise_m_s2: accel_std,
        }),
        attitude: None,
    }
}

/// A `sensors` block whose every sensor is perfect passes the true state through the lanes'
/// estimator plumbing: the flight has the bits of the flight without one.
#[test]
fn perfect_sensors_fly_the_true_state_to_the_bit() {
    let plain = valid(raw("paper_nominal")).fly().expect("flies");
    let mut s = raw("paper_nominal");
    s.sensors = Some(SensorSpec::default());
    let sensed = valid(s).fly().expect("flies");
    assert_eq!(plain.samples, sensed.samples);
    assert_eq!(sensed.estimates.len(), sensed.samples.len());
    assert!(sensed.estimates.iter().all(|e| e.position_error_g.norm() == 0.0 && e.attitude_error_b.norm() == 0.0));
}

/// The Kalman filter is consistent in the closed loop: its normalized estimation error squared
/// (position and velocity, 6 degrees of freedom) over a long hover, sampled 10 s apart (beyond
/// the filter's correlation time) in 24 flights with their own noise, averages within the 95%
/// interval of `chi2(6 N) / N`.
#[test]
fn kalman_nees_in_a_long_hover_is_chi_square() {
    let (flights, t_final, spacing, skip) = (24, 250.0, 10.0, 20.0);
    let mut nees = Vec::new();
    let results: Vec<Vec<f64>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..flights)
            .map(|k| {
                sc.spawn(move || {
                    let f = valid(hover(Some(gnss_imu(100 + k, 0.3, Some(0.1), 0.1)), t_final, 0.1)).fly().expect("flies");
                    assert!(f.report.outcome == airship_sim::RunOutcome::Completed);
                    f.estimates
                        .iter()
                        .filter(|e| e.t_s >= skip && ((e.t_s - skip) / spacing - ((e.t_s - skip) / spacing).round()).abs() < 1e-6)
                        .map(|e| e.nees)
                        .collect::<Vec<f64>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("flight thread")).collect()
    });
    results.into_iter().for_each(|r| nees.extend(r));
    let n = nees.len() as f64;
    let mean = nees.iter().sum::<f64>() / n;
    let chi = ChiSquared::new(6.0 * n).expect("dof");
    let (lo, hi) = (chi.inverse_cdf(0.025) / n, chi.inverse_cdf(0.975) / n);
    eprintln!("NEES: mean {mean:.3} over {n} samples, 95% interval [{lo:.3}, {hi:.3}]");
    assert!(nees.len() >= 500);
    assert!((lo..=hi).contains(&mean), "mean NEES {mean} outside [{lo}, {hi}]");
}

/// The vertical channel of the hover, linearized, as a discrete system over one control
/// period `T` (state after the controller's sample at instant k):
/// `s = [z, w, dT, zhat, what]` (altitude error, vertical speed, plant thrust deviation from hover,
/// the Kalman filter's estimates). Plant: `z' = w`, `w' = dT / M` (`M` the vertical mass, rigid
/// and added), `dT' = (dT_c - dT) / tau` (six rotors with lag `tau`; the allocation reproduces the
/// thrust command to first order), `dT_c = -m (K1 zhat + K2 what)` held over the period (eq. 33,
/// the nominal mass `m`). Filter: the accelerometer `a = (w_{k+1} - w_k) / T + n_a`, prediction
/// `zhat += what T + a T^2 / 2`, `what += a T`, and at a fix `zhat, what += K (z + n_p - zhat)`
/// with the filter's own gain `K` (from its covariance recursion, computed here independently).
/// Returns the periodic steady-state variance of `z`, averaged over the output instants.
fn lyapunov_altitude_variance(
    m_nominal: f64,
    m_vertical: f64,
    tau: f64,
    (k1, k2): (f64, f64),
    (t, fix_every): (f64, usize),
    (sigma_a, sigma_p): (f64, f64),
    output_every: usize,
) -> f64 {
    type M5 = SMatrix<f64, 5, 5>;
    type M3 = SMatrix<f64, 3, 3>;
    // the plant's continuous model and its exact discretization with the held command
    let mut ac = M3::zeros();
    ac[(0, 1)] = 1.0;
    ac[(1, 2)] = 1.0 / m_vertical;
    ac[(2, 2)] = -1.0 / tau;
    let bc = SVector::<f64, 3>::new(0.0, 0.0, 1.0 / tau);
    // exp([[A, B], [0, 0]] T) by its series (|A T| = 0.1: 20 terms are exact to rounding)
    let mut aug = SMatrix::<f64, 4, 4>::zeros();
    aug.fixed_view_mut::<3, 3>(0, 0).copy_from(&(ac * t));
    aug.fixed_view_mut::<3, 1>(0, 3).copy_from(&(bc * t));
    let (mut e, mut term) = (SMatrix::<f64, 4, 4>::identity(), SMatrix::<f64, 4, 4>::identity());
    for j in 1..20 {
        term = term * aug / j as f64;
        e += term;
    }
    let ad: M3 = e.fixed_view::<3, 3>(0, 0).into_owned();
    let bd: SVector<f64, 3> = e.fixed_view::<3, 1>(0, 3).into_owned();
    // the filter's covariance along z, as the filter computes it (independent code)
    let mut p = SMatrix::<f64, 2, 2>::new(sigma_p * sigma_p, 0.0, 0.0, 0.05 * 0.05);
    let f = SMatrix::<f64, 2, 2>::new(1.0, t, 0.0, 1.0);
    let g = SVector::<f64, 2>::new(0.5 * t * t, t);
    let mut sigma = M5::zeros();
    let (mut sum, mut count) = (0.0, 0);
    let steps = 400_000;
    for k in 0..steps {
        // instant k -> k + 1
        let kk = k + 1;
        p = f * p * f.transpose() + g * g.transpose() * (sigma_a * sigma_a);
        let fix = kk % fix_every == 0;
        let gain = if fix { p.column(0) / (p[(0, 0)] + sigma_p * sigma_p) } else { SVector::<f64, 2>::zeros() };
        if fix {
            let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
            p = (SMatrix::<f64, 2, 2>::identity() - gain * h) * p;
        }
        // plant rows: x_{k+1} = Ad x + Bd u, u = -m (k1 zhat + k2 what)
        let mut a = M5::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&ad);
        for r in 0..3 {
            a[(r, 3)] = -bd[r] * m_nominal * k1;
            a[(r, 4)] = -bd[r] * m_nominal * k2;
        }
        // the accelerometer reading as a row over (s_k, noises): (w_{k+1} - w_k) / T
        let mut acc = SVector::<f64, 5>::zeros();
        for c in 0..5 {
            acc[c] = (a[(1, c)] - if c == 1 { 1.0 } else { 0.0 }) / t;
        }
        // prediction rows
        let mut zp = SVector::<f64, 5>::zeros();
        let mut wp = SVector::<f64, 5>::zeros();
        zp[3] = 1.0;
        zp[4] = t;
        wp[4] = 1.0;
        zp += acc * (0.5 * t * t);
        wp += acc * t;
        // noise columns: n_a (accelerometer), n_p (position fix)
        let mut b = SMatrix::<f64, 5, 2>::zeros();
        b[(3, 0)] = 0.5 * t * t;
        b[(4, 0)] = t;
        // update rows: zhat = zp + K0 (z_{k+1} + n_p - zp)
        let z_next = a.row(0).transpose();
        let mut zn = zp;
        let mut wn = wp;
        if fix {
            zn = zp + (z_next - zp) * gain[0];
            wn = wp + (z_next - zp) * gain[1];
            let (b30, b40) = (b[(3, 0)], b[(4, 0)]);
            b[(3, 0)] = b30 * (1.0 - gain[0]);
            b[(4, 0)] = b40 - gain[1] * b30;
            b[(3, 1)] = gain[0];
            b[(4, 1)] = gain[1];
        }
        for c in 0..5 {
            a[(3, c)] = zn[c];
            a[(4, c)] = wn[c];
        }
        let w = SMatrix::<f64, 2, 2>::new(sigma_a * sigma_a, 0.0, 0.0, sigma_p * sigma_p);
        sigma = a * sigma * a.transpose() + b * w * b.transpose();
        // the output sample at instant kk holds z_kk (averaged over the last 100 s)
        if kk % output_every == 0 && kk > steps - 100_000 {
            sum += sigma[(0, 0)];
            count += 1;
        }
    }
    sum / count as f64
}

/// Sensor noise in the hover (Santos–Cunha law, GNSS position at 10 Hz and the accelerometer in
/// a Kalman filter, attitude and rate perfect): the stationary variance of the altitude error
/// from the Lyapunov recursion of the linearized vertical channel matches the Monte Carlo
/// variance of the full nonlinear loop within 10%.
#[test]
fn hover_altitude_variance_matches_the_lyapunov_equation() {
    let (sigma_p, sigma_a) = (0.05, 0.05);
    let (t_final, skip, flights) = (600.0, 60.0, 16);
    let scenario = valid(hover(Some(gnss_imu(0, sigma_p, None, sigma_a)), t_final, 0.1));
    let plant = scenario.plant().expect("plant");
    let m_vertical = plant.rigid_body_mass()[(2, 2)] + plant.added_mass()[(2, 2)];
    let gains = match scenario.driver() {
        airship_sim::Driver::SantosCunha(c) => c.gains().clone(),
        _ => unreachable!("paper_nominal flies Santos-Cunha"),
    };
    let m_nominal = match scenario.driver() {
        airship_sim::Driver::SantosCunha(c) => c.model().mass_kg,
        _ => unreachable!("paper_nominal flies Santos-Cunha"),
    };
    let tau = scenario.plant.rotor_time_constant_s.get(0);
    let cfg = scenario.sim_config();
    let lyap = lyapunov_altitude_variance(
        m_nominal,
        m_vertical,
        tau,
        (gains.k1_per_s2[2], gains.k2_per_s[2]),
        (cfg.control_period_s(), 100),
        (sigma_a, sigma_p),
        100,
    );
    // Monte Carlo: flights with their own noise, the altitude error after the first minute
    let per_flight: Vec<(f64, usize)> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..flights)
            .map(|k| {
                sc.spawn(move || {
                    let f = valid(hover(Some(gnss_imu(1000 + k, sigma_p, None, sigma_a)), t_final, 0.1)).fly().expect("flies");
                    let e: Vec<f64> = f.samples.iter().filter(|s| s.t_s >= skip).map(|s| s.position_g.z - 5.0).collect();
                    (e.iter().map(|x| x * x).sum::<f64>(), e.len())
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("flight")).collect()
    });
    let per: Vec<f64> = per_flight.iter().map(|(s, n)| s / *n as f64).collect();
    let mc = per.iter().sum::<f64>() / per.len() as f64;
    let se = (per.iter().map(|v| (v - mc).powi(2)).sum::<f64>() / (per.len() as f64 - 1.0)).sqrt() / (per.len() as f64).sqrt();
    eprintln!("altitude error variance: Lyapunov {lyap:.4e} m^2, Monte Carlo {mc:.4e} +- {se:.1e} m^2 (ratio {:.3})", mc / lyap);
    assert!((mc / lyap - 1.0).abs() <= 0.10, "Monte Carlo {mc} vs Lyapunov {lyap}");
}

/// Fault and sensor fields as uncertain inputs (`scenarios/sensor_noise_uq.json`: the failed
/// rotor on a discrete prior, its time, two GNSS noise levels): the rotor is drawn as a whole
/// number in 1..=6; realization 0 is the scenario with its drawn values written in, flown alone;
/// realizations flown in a batch equal those flown alone; and the statistics have the same bits
/// for one and two threads.
#[test]
fn fault_and_sensor_fields_are_uncertain_inputs() {
    use airship_scenario::study::{Study, StudyOptions};
    let mut s = raw("sensor_noise_uq");
    s.simulation.t_final_s = 20.0;
    s.requirements.retain(|r| r.name != "hold");
    s.uq.as_mut().expect("a study").uncertain[1].prior = airship_uq::Knowledge { support: Some([5.0, 15.0]), ..Default::default() };
    let v = valid(s.clone());
    let study = Study::new(&v, &StudyOptions { samples: Some(8), threads: 2, ..Default::default() }).expect("study");
    let drawn = |i: &airship_scenario::study::RealizationInput, p: &str| study.input_value(i, p).expect("an uncertain input");
    let rotors: Vec<f64> = study.inputs().iter().map(|i| drawn(i, "/faults/0/rotor")).collect();
    assert!(rotors.iter().all(|r| r.fract() == 0.0 && (1.0..=6.0).contains(r)), "{rotors:?}");
    assert!(rotors.iter().any(|r| *r != rotors[0]), "{rotors:?}");
    let first = &study.inputs()[0];
    let mut alone = s.clone();
    alone.atmosphere.temperature_k = drawn(first, "/atmosphere/temperature_k");
    alone.atmosphere.pressure_pa = drawn(first, "/atmosphere/pressure_pa");
    alone.faults[0].rotor = rotors[0] as usize;
    alone.faults[0].at_s = drawn(first, "/faults/0/at_s");
    let g = alone.sensors.as_mut().and_then(|s| s.gnss.as_mut()).expect("gnss");
    g.position_noise_m[0] = drawn(first, "/sensors/gnss/position_noise_m/0");
    g.position_noise_m[2] = drawn(first, "/sensors/gnss/position_noise_m/2");
    let flight = valid(alone).fly().expect("flies");
    let realized = study.realize(first);
    let final_g: [f64; 3] = flight.report.final_state.position_g.into();
    assert_eq!(realized[0].0.final_position_m.map(f64::to_bits), final_g.map(f64::to_bits));
    let batched = study.realize_batch(&study.inputs());
    for (input, b) in study.inputs().iter().zip(&batched) {
        let a = study.realize(input);
        assert_eq!(format!("{:?}", a[0].0), format!("{:?}", b[0].0), "realization {}", input.index);
        assert_eq!(a[0].1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), b[0].1.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    }
    let stats = |threads| {
        let r = Study::new(&v, &StudyOptions { samples: Some(8), threads, ..Default::default() }).expect("study").run(
            None,
            |_, _| {},
            || false,
        );
        let c = &r.controllers[0];
        (0..r.times.len())
            .flat_map(|t| (0..airship_scenario::study::StatVar::COUNT).map(move |k| (t, k)))
            .map(|(t, k)| c.stats.moments(t, k).mean().to_bits())
            .collect::<Vec<u64>>()
    };
    assert_eq!(stats(1), stats(2));
}

/// Issue: a gyro bias walk of 1e300 rad/s/sqrt(s) made the controller's attitude estimate NaN;
/// the saturations turned its NaN torques into finite rotor commands, and the flight
/// "completed" with NaN attitude errors. Now it diverges with its own reason, and in a study
/// flown in lanes only the realizations that drew the absurd gyro do: the others have the bits
/// they have when flown alone.
#[test]
fn a_controller_that_breaks_down_diverges_alone_and_in_lanes() {
    use airship_scenario::study::{RealizationStatus, Study, StudyOptions};
    use airship_sim::{DivergenceReason, RunOutcome};
    let mut s = raw("sensor_noise_uq");
    s.simulation.t_final_s = 2.0;
    s.requirements.retain(|r| r.name != "hold");
    let mut broken = s.clone();
    broken.sensors.as_mut().and_then(|x| x.imu.as_mut()).expect("an imu").gyro_bias_walk_rad_s_sqrt_s = 1e300;
    let flight = valid(broken).fly().expect("flies");
    assert!(
        matches!(flight.report.outcome, RunOutcome::Diverged { reason: DivergenceReason::NonFiniteControl, .. }),
        "{:?}",
        flight.report.outcome
    );
    // the state itself is still finite: only the controller broke down
    assert!(flight.report.final_state.is_finite());
    let uq = s.uq.as_mut().expect("a study");
    uq.uncertain.push(airship_scenario::UncertainSpec {
        pointer: "/sensors/imu/gyro_bias_walk_rad_s_sqrt_s".into(),
        name: Some("gyro_walk".into()),
        prior: airship_uq::Knowledge {
            distribution: Some(airship_uq::prior::Named::Discrete),
            values: Some(vec![2e-5, 1e300]),
            ..Default::default()
        },
        perturbs: None,
    });
    let v = valid(s);
    let study = Study::new(&v, &StudyOptions { samples: Some(12), threads: 2, lanes: Some(4), ..Default::default() }).expect("study");
    let batched = study.realize_batch(&study.inputs());
    let mut broke = 0;
    for (input, b) in study.inputs().iter().zip(&batched) {
        let walk = study.input_value(input, "/sensors/imu/gyro_bias_walk_rad_s_sqrt_s").expect("drawn");
        let status = &b[0].0.status;
        if walk > 1.0 {
            broke += 1;
            assert!(
                matches!(status, RealizationStatus::Diverged { reason: DivergenceReason::NonFiniteControl, .. }),
                "realization {}: {status:?}",
                input.index
            );
        } else {
            assert!(matches!(status, RealizationStatus::Ok), "realization {}: {status:?}", input.index);
            let alone = study.realize(input);
            assert_eq!(format!("{:?}", alone[0].0), format!("{:?}", b[0].0), "realization {}", input.index);
        }
    }
    assert!(broke > 0 && broke < 12, "{broke} of 12 drew the absurd gyro");
}
