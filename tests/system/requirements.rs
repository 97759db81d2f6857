//! Requirements over a study (issue 17 acceptance): the violation probability a study estimates
//! against one computed independently from a closed form, and the controller's belief.

use airship_scenario::study::{Study, StudyOptions};
use airship_scenario::{Perturbs, UncertainSpec};
use airship_sim::{Metric, Requirement};
use airship_system_tests::{raw, valid};
use airship_uq::Knowledge;

/// The Santos–Cunha law's steady altitude offset `dF / (m K1_z)` at conditions `(T, P)` (the
/// closed form `tests/system/closed_loop.rs` checks on single flights): `dF` is the true hover
/// force minus the nominal one, `m` the nominal mass, K1_z = 0.7 (Table 2).
fn offset_m(t: f64, p: f64) -> f64 {
    let need = |t: f64, p: f64| (9.392 + p / (2077.0 * t) * 5.3) * 9.81 - 5.3 * 9.81 * p / (286.9 * t);
    let m_nom = 9.392 + 5.3 * 101325.0 / (2077.0 * 293.15);
    (need(t, p) - need(293.15, 101325.0)) / (m_nom * 0.7)
}

fn final_error_requirement(threshold_m: f64) -> Requirement {
    Requirement {
        name: "final_altitude".into(),
        metric: Metric::FinalPositionErrorM,
        window_s: None,
        channel: None,
        segment: None,
        tolerance_m: None,
        below: Some(threshold_m),
        above: None,
    }
}

/// P(final error > 1 m) of 2 000 flights under the paper's uniform T and P agrees, within the
/// study's Clopper–Pearson interval, with the probability of `offset > 1 m` over the priors by
/// midpoint quadrature (a 1 000 x 1 000 grid).
#[test]
fn the_study_s_violation_probability_agrees_with_the_closed_form_by_quadrature() {
    let mut s = raw("paper_uq");
    s.requirements = vec![final_error_requirement(1.0)];
    let s = valid(s);
    let study = Study::new(&s, &StudyOptions { samples: Some(2000), threads: 2, ..Default::default() }).unwrap();
    let r = study.run(None, |_, _| {}, || false);
    let c = &r.controllers[0];
    let flown = c.summaries.len() as u64;
    let k = c.summaries.iter().filter(|x| !x.requirements[0].met()).count() as u64;
    let ci = airship_uq::ci::clopper_pearson(k, flown, 0.95);
    let (t0, t1, p0, p1) = (273.15, 313.15, 0.7739 * 101325.0, 101325.0);
    let m = 1000;
    let mut hits = 0usize;
    for i in 0..m {
        for j in 0..m {
            let t = t0 + (t1 - t0) * (i as f64 + 0.5) / m as f64;
            let p = p0 + (p1 - p0) * (j as f64 + 0.5) / m as f64;
            hits += (offset_m(t, p).abs() > 1.0) as usize;
        }
    }
    let exact = hits as f64 / (m * m) as f64;
    assert!(exact > 0.05 && exact < 0.95, "the threshold must cut the priors: {exact}");
    assert!(ci.lo <= exact && exact <= ci.hi, "study {k}/{flown} = {} [{}, {}] vs quadrature {exact}", ci.estimate, ci.lo, ci.hi);
}

/// Temperature and pressure uncertain for the truth *and* the controller (`perturbs: both`):
/// the controller's feed-forward then matches the true lift, `dF = 0`, and no realization keeps
/// an offset; for the truth only, the worst one keeps the closed-form offset of its conditions.
#[test]
fn a_controller_that_knows_the_true_atmosphere_keeps_no_offset() {
    let fly = |perturbs: Perturbs| {
        let mut s = raw("paper_uq");
        let uq = s.uq.as_mut().unwrap();
        uq.inputs = Default::default();
        uq.uncertain = vec![
            UncertainSpec {
                pointer: "/atmosphere/temperature_k".into(),
                name: None,
                prior: Knowledge { support: Some([273.15, 313.15]), ..Default::default() },
                perturbs: Some(perturbs),
            },
            UncertainSpec {
                pointer: "/atmosphere/pressure_pa".into(),
                name: None,
                prior: Knowledge { support: Some([0.7739 * 101325.0, 101325.0]), ..Default::default() },
                perturbs: Some(perturbs),
            },
        ];
        s.requirements = vec![final_error_requirement(0.05)];
        let s = valid(s);
        let study = Study::new(&s, &StudyOptions { samples: Some(12), threads: 2, ..Default::default() }).unwrap();
        let inputs = study.inputs();
        let r = study.run(None, |_, _| {}, || false);
        let errs: Vec<f64> = r.controllers[0].summaries.iter().map(|x| x.requirements[0].value).collect();
        let offsets: Vec<f64> = inputs.iter().map(|i| offset_m(i.values[0], i.values[1]).abs()).collect();
        (errs, offsets)
    };
    let (errs, _) = fly(Perturbs::Both);
    assert!(errs.iter().all(|&e| e < 0.01), "a controller that knows the atmosphere holds the waypoint: {errs:?}");
    let (errs, offsets) = fly(Perturbs::Plant);
    for (e, o) in errs.iter().zip(&offsets) {
        assert!((e - o).abs() < 0.02 * o.max(0.05), "final error {e} m vs closed-form offset {o} m");
    }
}

/// Subset simulation on the airship (issue 18 acceptance): normal priors on the temperature
/// (293.15 K, 5 K) and the pressure (101 325 Pa, 1 000 Pa) and a final-altitude requirement of
/// 0.65 m make the violation a rare event, about 1e-5 by quadrature of the closed-form offset
/// over the priors (a 1 601 x 1 601 midpoint grid on +-8 standard deviations). The subset
/// simulation's 95% interval covers it, with at most 5 000 flights.
#[test]
fn subset_simulation_finds_the_rare_altitude_offset_of_the_closed_form() {
    let (t_mean, t_std, p_mean, p_std, threshold) = (293.15, 5.0, 101325.0, 1000.0, 0.65);
    let mut s = raw("paper_uq");
    let uq = s.uq.as_mut().unwrap();
    uq.inputs = Default::default();
    let normal = |pointer: &str, mean: f64, std: f64| UncertainSpec {
        pointer: pointer.into(),
        name: None,
        prior: Knowledge { mean: Some(mean), std: Some(std), ..Default::default() },
        perturbs: None,
    };
    uq.uncertain = vec![normal("/atmosphere/temperature_k", t_mean, t_std), normal("/atmosphere/pressure_pa", p_mean, p_std)];
    s.requirements = vec![final_error_requirement(threshold)];
    let s = valid(s);
    let m = 1601;
    let h = 16.0 / m as f64;
    let mut exact = 0.0;
    for i in 0..m {
        let a = -8.0 + (i as f64 + 0.5) * h;
        for j in 0..m {
            let b = -8.0 + (j as f64 + 0.5) * h;
            if offset_m(t_mean + t_std * a, p_mean + p_std * b).abs() > threshold {
                exact += (-(a * a + b * b) / 2.0).exp() / (2.0 * std::f64::consts::PI) * h * h;
            }
        }
    }
    assert!(exact > 3e-6 && exact < 3e-5, "the threshold makes a rare event: {exact}");
    let study = Study::new(&s, &StudyOptions { threads: 2, ..Default::default() }).unwrap();
    let opts = airship_uq::SubsetOptions { per_level: 1000, p0: 0.1, seed: 4, ..Default::default() };
    let r = study.reliability(0, &opts, 1000, |_| {}).unwrap();
    let p = r.result.probability;
    eprintln!(
        "subset simulation {:.3e} [{:.3e}, {:.3e}], c.o.v. {:.2}, {} flights; quadrature {exact:.3e}",
        p.estimate, p.lo, p.hi, r.result.cov, r.result.evaluations
    );
    assert_eq!(r.result.end, airship_uq::SubsetEnd::Converged);
    assert!(r.result.evaluations <= 5000, "{} flights", r.result.evaluations);
    assert!(p.contains(exact), "subset simulation {} [{}, {}] vs quadrature {exact}", p.estimate, p.lo, p.hi);
    // importance sampling around the last level's nearest violations (1 000 more flights): the
    // failure region has two branches (cold days at high pressure, hot days at low), so the
    // estimate is only required to be positive and its interval finite; it is reported beside
    let is = r.importance.as_ref().unwrap();
    eprintln!(
        "importance sampling {:.3e} [{:.3e}, {:.3e}], c.o.v. {:.2}, {} flights",
        is.probability.estimate, is.probability.lo, is.probability.hi, is.cov, is.evaluations
    );
    assert!(is.probability.estimate > 0.0 && is.probability.hi.is_finite() && is.evaluations == 1000);
}

/// Sobol' indices from a scenario (issue 18 acceptance): on design_envelope, with the air
/// density's two inputs grouped and the six rotors' thrust coefficients grouped, the
/// first-order indices of each requirement's margin sum to at most 1 within their intervals,
/// and the air density (which sets the lift error the Santos–Cunha feed-forward ignores: the
/// altitude offset `dF / (m K1_z)`) has the largest total index of the altitude requirement's
/// margin (`floor`, the lowest altitude). (The hold requirement, a tracking error, is the wind's:
/// its total index there is about 0.65 against the air density's 0.12.)
#[test]
fn the_air_density_drives_the_altitude_requirement_of_the_design_envelope() {
    let s = airship_scenario::builtin::load("design_envelope").unwrap_or_else(|_| {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/design_envelope.json")).unwrap();
        airship_scenario::Scenario::from_json("design_envelope.json", &text).unwrap()
    });
    let study = Study::new(&s, &StudyOptions { threads: 2, ..Default::default() }).unwrap();
    let names: Vec<String> = study.input_table().iter().map(|i| i.name.clone()).collect();
    let find = |pre: &str| names.iter().filter(|n| n.starts_with(pre)).cloned().collect::<Vec<_>>();
    let groups = vec![
        ("air_density".to_string(), [find("temperature"), find("pressure")].concat()),
        ("thrust_coeffs".to_string(), find("thrust_coeff_rotor")),
    ];
    assert_eq!(groups[0].1.len(), 2, "{names:?}");
    assert_eq!(groups[1].1.len(), 6, "{names:?}");
    let r = study.sensitivity(&groups, 64, 200, 11).unwrap();
    assert_eq!(r.flights, 64 * (r.groups.len() + 2));
    for (o, ix) in r.outputs.iter().zip(&r.indices) {
        let Some(ix) = ix.indices() else { continue };
        let line: Vec<String> = r.groups.iter().zip(&ix.total).map(|((g, _), t)| format!("{g} {:.2}", t.estimate)).collect();
        eprintln!("{o}: total {}", line.join(", "));
        if o.ends_with("margin") {
            let lo: f64 = ix.first.iter().map(|i| i.lo).sum();
            assert!(lo <= 1.0, "{o}: first-order indices sum to {lo} at their lower ends");
        }
    }
    let floor = r.outputs.iter().position(|o| o == "floor margin").unwrap();
    let ix = r.indices[floor].indices().unwrap();
    let top = (0..r.groups.len()).max_by(|&a, &b| ix.total[a].estimate.total_cmp(&ix.total[b].estimate)).unwrap();
    assert_eq!(r.groups[top].0, "air_density", "{:?}", ix.total);
    // and clearly: its interval lies above every other group's estimate
    assert!((0..r.groups.len()).filter(|&g| g != top).all(|g| ix.total[g].estimate < ix.total[top].lo), "{:?}", ix.total);
}
