//! The Monte Carlo study (issue 4 acceptance): reproducibility, replay, the closed-form
//! lift mean, variance reduction of LHS and Sobol' over plain MC.

use airship_scenario::ValidatedScenario;
use airship_scenario::study::{StatVar, Study, StudyOptions, StudyResult};
use airship_system_tests::{raw, valid};
use airship_uq::SamplerKind;

fn short(name: &str, t_final_s: f64) -> ValidatedScenario {
    let mut s = raw(name);
    s.simulation.t_final_s = t_final_s;
    valid(s)
}

fn run(s: &ValidatedScenario, opts: &StudyOptions) -> StudyResult {
    Study::new(s, opts).unwrap().run(None, |_, _| {}, || false)
}

fn bits(r: &StudyResult) -> Vec<u64> {
    let c = &r.controllers[0];
    let mut v = Vec::new();
    for t in 0..r.times.len() {
        for k in 0..StatVar::COUNT {
            let m = c.stats.moments(t, k);
            v.extend([m.mean(), m.std(), m.min, m.max].map(f64::to_bits));
            v.extend(c.stats.quantiles(t, k, &[0.025, 0.975]).into_iter().map(f64::to_bits));
        }
    }
    v
}

#[test]
fn stats_are_bit_identical_for_one_and_two_threads() {
    let s = short("paper_uq", 12.0);
    let one = run(&s, &StudyOptions { samples: Some(9), threads: 1, ..Default::default() });
    let two = run(&s, &StudyOptions { samples: Some(9), threads: 2, ..Default::default() });
    assert_eq!(one.completed, 9);
    assert_eq!(bits(&one), bits(&two));
    // nor on how many realizations share a SIMD batch (1 = the scalar path)
    for lanes in [1, 3, 4, 8] {
        let l = run(&s, &StudyOptions { samples: Some(9), threads: 2, lanes: Some(lanes), ..Default::default() });
        assert_eq!(bits(&one), bits(&l), "lanes = {lanes}");
    }
}

#[test]
fn replaying_the_realized_inputs_reproduces_the_stats() {
    let s = short("paper_uq", 12.0);
    let opts = StudyOptions { samples: Some(6), threads: 2, ..Default::default() };
    let study = Study::new(&s, &opts).unwrap();
    let list: Vec<airship_scenario::study::SampleRow> = study.inputs().iter().map(|i| row(i.values[0], i.values[1], None)).collect();
    let first = study.run(None, |_, _| {}, || false);
    let replay = run(&s, &StudyOptions { samples_from: Some(list), threads: 1, ..Default::default() });
    assert_eq!(bits(&first), bits(&replay));
}

/// `E[F^b] = V g E[P] E[1/T] / R_air` for independent uniforms, `E[1/T] = ln(T2/T1)/(T2 - T1)`.
fn lift_mean_closed_form() -> f64 {
    let (t1, t2) = (273.15f64, 313.15f64);
    let (p1, p2) = (0.7739 * 101325.0, 101325.0);
    5.3 * 9.81 * 0.5 * (p1 + p2) * ((t2 / t1).ln() / (t2 - t1)) / 286.9
}

fn lift_t0(r: &StudyResult) -> Vec<f64> {
    let v = StatVar::Lift.index();
    r.controllers[0].stats.values(0, v).unwrap()
}

#[test]
fn lift_mean_matches_closed_form_within_three_standard_errors() {
    let s = short("paper_uq", 0.01);
    let r = run(&s, &StudyOptions { samples: Some(1000), threads: 2, ..Default::default() });
    let lift = lift_t0(&r);
    assert_eq!(lift.len(), 1000);
    let exact = lift_mean_closed_form();
    let ci = airship_uq::mean_interval(&lift, 0.95);
    let se = (ci.hi - ci.lo) / (2.0 * 1.959963984540054);
    assert!((ci.estimate - exact).abs() < 3.0 * se, "mean {} vs {exact}, se {se}", ci.estimate);
    assert!(ci.contains(exact), "{ci:?} vs {exact}");
}

#[test]
fn lhs_and_sobol_beat_plain_monte_carlo_on_the_lift_mean() {
    let s = short("paper_uq", 0.01);
    let exact = lift_mean_closed_form();
    let rmse = |kind: SamplerKind| {
        let se: f64 = (0..20u64)
            .map(|rep| {
                let r = run(
                    &s,
                    &StudyOptions { samples: Some(256), seed: Some(1000 + rep), sampler: Some(kind), threads: 2, ..Default::default() },
                );
                let l = lift_t0(&r);
                (l.iter().sum::<f64>() / l.len() as f64 - exact).powi(2)
            })
            .sum();
        (se / 20.0).sqrt()
    };
    let (mc, lhs, sobol) = (rmse(SamplerKind::Mc), rmse(SamplerKind::Lhs), rmse(SamplerKind::Sobol));
    eprintln!(
        "lift-mean RMSE over 20 replicates, n = 256: MC {mc:.4e}, LHS {lhs:.4e} (ratio {:.3}), Sobol {sobol:.4e} (ratio {:.3})",
        lhs / mc,
        sobol / mc
    );
    assert!(lhs < mc && sobol < mc);
}

/// The wind inputs of `paper_uq_wind` are realized from their priors: U[0, 4] m/s and U[0, 360) deg
/// have means 2 m/s and 180 deg (checked within 3 standard errors over 400 realizations of a
/// 10 ms flight), and every realization flies in its own wind.
#[test]
fn wind_inputs_follow_their_priors() {
    let s = short("paper_uq_wind", 0.01);
    let study = Study::new(&s, &StudyOptions { samples: Some(400), threads: 2, ..Default::default() }).unwrap();
    let speeds: Vec<f64> = study.inputs().iter().map(|i| study.input_value(i, "/wind/mean_speed_m_s").unwrap()).collect();
    let dirs: Vec<f64> = study.inputs().iter().map(|i| study.input_value(i, "/wind/direction_deg").unwrap()).collect();
    for (v, mean, half) in [(&speeds, 2.0, 2.0), (&dirs, 180.0, 180.0)] {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let se = half / 3f64.sqrt() / (v.len() as f64).sqrt();
        assert!((m - mean).abs() < 3.0 * se, "mean {m} vs {mean}");
        assert!(v.iter().all(|x| (mean - half..=mean + half).contains(x)));
    }
    let r = study.run(None, |_, _| {}, || false);
    let c = &r.controllers[0];
    assert!(c.summaries.iter().zip(study.inputs()).all(|(s, i)| Some(s.wind_speed_m_s) == study.input_value(&i, "/wind/mean_speed_m_s")));
}

/// Realizations flown in SIMD lanes (eight or four) give every realization's record and summary
/// bit for bit as flown alone (the scalar path), with one lane diverging (an injected NaN): that lane
/// is reported as diverged, at the same time, and the other three are untouched by it. Runs
/// the Santos–Cunha and the Hua laws (both lane-generic) and, on the wind scenario, whose turbulence
/// is per realization, both again.
#[test]
fn realizations_in_lanes_equal_realizations_flown_alone() {
    for name in ["paper_uq", "paper_uq_compare", "paper_uq_wind"] {
        let s = short(name, 8.0);
        let study = Study::new(&s, &StudyOptions { samples: Some(8), inject_faults: vec![5], ..Default::default() }).unwrap();
        // eight lanes, four lanes, and partial batches of both (padding lanes repeat the last)
        for range in [0..8, 0..4, 4..8, 2..5, 1..7] {
            let inputs = &study.inputs()[range];
            let batched = study.realize_batch(inputs);
            for (input, in_lanes) in inputs.iter().zip(&batched) {
                let alone = study.realize(input);
                assert_eq!(alone.len(), in_lanes.len());
                for ((sa, ra), (sb, rb)) in alone.iter().zip(in_lanes) {
                    assert_eq!(format!("{sa:?}"), format!("{sb:?}"), "{name}: summary of realization {}", input.index);
                    assert_eq!(ra.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), rb.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
                }
                assert_eq!(in_lanes[0].0.ok(), input.index != 5, "{name}: {}", in_lanes[0].0.status);
            }
        }
    }
}

/// A scenario edited in Rust reaches a study only through `validate` again (a study takes a
/// `ValidatedScenario`; it reached `expect("validated")` before): an error naming the file and
/// the field, not a panic.
#[test]
fn an_edited_scenario_is_checked_before_it_can_be_studied() {
    let mut s = raw("paper_uq");
    s.simulation.t_final_s = -1.0;
    let e = s.validate("edited.json").expect_err("refused");
    assert!(e.to_string().contains("edited.json") && e.to_string().contains("simulation.t_final_s"), "{e}");
    let mut s = raw("paper_uq");
    s.plant.torque_coeff_nm_per_rad2_s2 = 0.0.into();
    let e = s.validate("edited.json").expect_err("refused");
    assert!(e.to_string().contains("plant.torque_coeff_nm_per_rad2_s2"), "{e}");
}

/// A realization's record holds each [`StatVar`] where its index says: flown alone at the
/// study's nominal input, the record equals the flight's own samples read field by field
/// (the mapping written out here, independently of the study's tally).
#[test]
fn the_record_holds_each_stat_var_at_its_index() {
    let s = short("paper_uq", 2.0);
    let study = Study::new(&s, &StudyOptions { samples: Some(1), ..Default::default() }).unwrap();
    let input = &study.inputs()[0];
    let (_, record) = study.realize(input).pop().unwrap();
    let atm = airship_plant::Atmosphere {
        temperature_k: study.input_value(input, "/atmosphere/temperature_k").unwrap(),
        pressure_pa: study.input_value(input, "/atmosphere/pressure_pa").unwrap(),
    };
    let plant = s.plant_at(atm).unwrap();
    let mut driver = s.driver();
    let x0 = s.initial_state(&driver);
    let mut samples = Vec::new();
    airship_sim::run(&plant, &mut driver, s.reference(), &s.sim_config(), x0, |x| samples.push(*x));
    assert_eq!(record.len(), samples.len() * StatVar::COUNT);
    let names: std::collections::HashSet<&str> = StatVar::ALL.iter().map(|v| v.name()).collect();
    assert_eq!(names.len(), StatVar::COUNT);
    for (t, x) in samples.iter().enumerate() {
        let c = x.control.unwrap();
        for (i, v) in StatVar::ALL.into_iter().enumerate() {
            assert_eq!(v.index(), i);
            let expected = match v {
                StatVar::X => x.position_g.x,
                StatVar::Y => x.position_g.y,
                StatVar::Z => x.position_g.z,
                StatVar::Roll => x.attitude.roll_rad,
                StatVar::Pitch => x.attitude.pitch_rad,
                StatVar::Yaw => x.attitude.yaw_rad,
                StatVar::RollErr => c.attitude_error_rad.x,
                StatVar::PitchErr => c.attitude_error_rad.y,
                StatVar::YawErr => c.attitude_error_rad.z,
                StatVar::ThrustCmd => c.thrust_n,
                StatVar::TorqueCmdX => c.torque_b_nm.x,
                StatVar::TorqueCmdY => c.torque_b_nm.y,
                StatVar::TorqueCmdZ => c.torque_b_nm.z,
                StatVar::Lift => x.lift_n,
            };
            assert_eq!(record[t * StatVar::COUNT + v.index()].to_bits(), expected.to_bits(), "{} at sample {t}", v.name());
        }
    }
}

/// A realization whose given wind cannot be built (a negative mean speed in a replayed list)
/// is reported as refused, naming the wind, and the others fly (it reached
/// `expect("validated")` before).
#[test]
fn a_realization_with_an_impossible_wind_is_refused_not_a_panic() {
    let s = short("paper_uq_wind", 0.05);
    let rows = vec![row(293.15, 101_325.0, Some((2.0, 0.0))), row(293.15, 101_325.0, Some((-1.0, 0.0))), row(293.15, 101_325.0, None)];
    let r = run(&s, &StudyOptions { samples_from: Some(rows), threads: 1, ..Default::default() });
    let st: Vec<String> = r.controllers[0].summaries.iter().map(|x| x.status.to_string()).collect();
    assert_eq!(st[0], "ok");
    assert!(st[1].starts_with("rejected: wind") && st[1].contains("mean_speed_m_s"), "{}", st[1]);
    assert_eq!(st[2], "ok");
}

/// A `--samples-from` row of the paper's columns.
fn row(temperature_k: f64, pressure_pa: f64, wind: Option<(f64, f64)>) -> airship_scenario::study::SampleRow {
    airship_scenario::study::SampleRow { temperature_k, pressure_pa, wind, values: Vec::new() }
}
