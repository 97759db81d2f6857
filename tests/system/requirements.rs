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
