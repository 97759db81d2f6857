//! Design under uncertainty on the whole system: the search flies every candidate on the same
//! realizations, is deterministic for any thread count, replays its journal, and refuses what
//! it cannot tune with the field named.

use airship_scenario::Scenario;
use airship_scenario::tune::{TuneOptions, Tuning};
use airship_system_tests::{raw, valid};

/// The worked example cut down: two decisions, 6 realizations per candidate, 16 candidates.
fn small() -> Scenario {
    let mut s = raw("tune_santos_cunha");
    let t = s.tune.as_mut().expect("a tune block");
    t.decisions.truncate(3);
    t.decisions.remove(0);
    t.samples = 6;
    t.budget_flights = 6 * 16;
    t.particles = 4;
    t.validation_samples = 8;
    s
}

fn tuning(s: &Scenario, threads: usize) -> Tuning {
    Tuning::new(&valid(s.clone()), &TuneOptions { threads, ..TuneOptions::default() }).expect("a valid tuning problem")
}

#[test]
fn same_seed_same_design_for_any_thread_count_and_a_journal_replays() {
    let s = small();
    let one = tuning(&s, 1).run(&[], |_| {}).unwrap();
    let two = tuning(&s, 2).run(&[], |_| {}).unwrap();
    assert_eq!(one.trials, two.trials, "the same candidates and evaluations, bit for bit");
    assert_eq!(one.best, two.best);
    assert_eq!(one.trials.len(), 16, "the budget pays for 16 candidates");
    // the start design (the scenario's own gains) is the first candidate
    assert_eq!(one.trials[0].x, vec![0.2, 0.7]);
    // an interrupted search's first 7 trials replay, and it ends where the whole one ended
    let resumed = tuning(&s, 2).run(&one.trials[..7], |_| {}).unwrap();
    assert_eq!(resumed.trials, one.trials);
    // another seed's journal is refused
    let mut other = s.clone();
    other.tune.as_mut().unwrap().seed = 99;
    let foreign = tuning(&other, 2).run(&[], |_| {}).unwrap();
    assert!(tuning(&s, 2).run(&foreign.trials[..8], |_| {}).is_err());
}

#[test]
fn candidates_fly_common_random_numbers() {
    let s = small();
    let t = tuning(&s, 2);
    let start = t.start();
    // the search's view of a design is its report on the same realizations: recomputed, equal
    let e = t.evaluate(&start, None);
    let r = t.report_in_sample(&start);
    assert_eq!(e.objective, r.objective.estimate);
    // two designs differ only by their design: the realized conditions are the same for both,
    // so the losses of a design flown twice are identical, and another design's differ
    let a = t.fly(&start, 6, 20190310).unwrap();
    let b = t.fly(&start, 6, 20190310).unwrap();
    assert_eq!(a, b);
    let c = t.fly(&[1.0, 1.5], 6, 20190310).unwrap();
    assert_ne!(a.losses, c.losses);
    // the objective is the CVaR of the losses: by hand, n = 6, p = 0.9: VaR = x_(6), CVaR = x_(6)
    let mut l = a.losses.clone();
    l.sort_by(f64::total_cmp);
    assert_eq!(e.objective, l[5]);
    // the validation sample is another one
    let v = t.fly(&start, 6, t.validation_seed()).unwrap();
    assert_ne!(v.losses, a.losses);
}

#[test]
fn refuses_what_it_cannot_tune_naming_the_field() {
    type Edit = Box<dyn Fn(&mut Scenario)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("tune.decisions[0].pointer", Box::new(|s| s.tune.as_mut().unwrap().decisions[0].pointer = "/driver/gains/nope".into())),
        ("tune.decisions[0].pointer", Box::new(|s| s.tune.as_mut().unwrap().decisions[0].pointer = "/atmosphere/temperature_k".into())),
        ("tune.decisions[0].pointer", Box::new(|s| s.tune.as_mut().unwrap().decisions[0].pointer = "/uq/samples".into())),
        ("tune.decisions[0].pointer", Box::new(|s| s.tune.as_mut().unwrap().decisions[0].pointer = "/reference/type".into())),
        ("tune.decisions[1].max", Box::new(|s| s.tune.as_mut().unwrap().decisions[1].max = 0.0)),
        ("tune.objective.requirement", Box::new(|s| s.tune.as_mut().unwrap().objective.requirement = "nope".into())),
        ("tune.constraints[1].max_probability", Box::new(|s| s.tune.as_mut().unwrap().constraints[1].max_probability = 1.0)),
        ("tune.budget_flights", Box::new(|s| s.tune.as_mut().unwrap().budget_flights = 7)),
        ("tune.particles", Box::new(|s| s.tune.as_mut().unwrap().particles = 1)),
        ("tune.samples", Box::new(|s| s.tune.as_mut().unwrap().samples = 0)),
        ("tune.confidence", Box::new(|s| s.tune.as_mut().unwrap().confidence = 1.0)),
        ("uq", Box::new(|s| s.uq = None)),
    ];
    for (field, edit) in cases {
        let mut s = small();
        edit(&mut s);
        let err = s.validate("t.json").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(err.starts_with(&format!("t.json: {field} = ")), "{field}: {err}");
    }
    // the same sizes given as options are refused as the options, not as fields of the file
    for (opts, option) in [
        (TuneOptions { budget_flights: Some(7), ..TuneOptions::default() }, "--budget"),
        (TuneOptions { samples: Some(0), ..TuneOptions::default() }, "--samples"),
        (TuneOptions { validation_samples: Some(0), ..TuneOptions::default() }, "--validation-samples"),
    ] {
        let err = Tuning::new(&valid(small()), &opts).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(err.starts_with(&format!("{option} = ")), "{option}: {err}");
    }
    // an `above` requirement is no loss to minimise
    let mut s = small();
    s.requirements.push(airship_sim::Requirement { above: Some(-1.0), below: None, name: "floor".into(), ..s.requirements[1].clone() });
    s.requirements.last_mut().unwrap().metric = airship_sim::Metric::MinAltitudeM;
    s.tune.as_mut().unwrap().objective.requirement = "floor".into();
    let err = s.validate("t.json").unwrap_err().to_string();
    assert!(err.contains("tune.objective.requirement") && err.contains("below"), "{err}");
}

#[test]
fn pareto_searches_minimise_the_weighted_sum_of_both_objectives() {
    let mut s = small();
    s.tune.as_mut().unwrap().pareto = Some(airship_scenario::tune::ParetoSpec {
        objective: airship_scenario::tune::ObjectiveSpec {
            requirement: "inclination".into(),
            risk: airship_uq::RiskMeasure::Quantile { level: 0.5 },
        },
        points: 3,
    });
    let t = tuning(&s, 2);
    assert_eq!(t.sweep_weight(1), Some(0.5));
    let scales = t.sweep_scales();
    let o = t.fly(&t.start(), 6, 20190310).unwrap();
    // by hand: J1 = CVaR_0.9 of 6 losses = the largest; J2 = the median (rank ceil(3) = 3)
    let mut l1 = o.losses.clone();
    l1.sort_by(f64::total_cmp);
    let mut l2 = o.second_losses.clone();
    l2.sort_by(f64::total_cmp);
    let (j1, j2) = (l1[5], l2[2]);
    assert_eq!(scales, [j1.abs(), j2.abs()]);
    let e = t.evaluation(&o, Some((0.25, scales)));
    assert_eq!(e.objective, 0.75 * j1 / scales[0] + 0.25 * j2 / scales[1]);
    assert_eq!(&e.extra[2..], &[j1, j2]);
    // each search spends its share of the budget (16 candidates / 3 searches)
    let out = t.run_sweep(2, scales, &[], |_| {}).unwrap();
    assert_eq!(out.trials.len(), 5);
    // the last search (w = 1) minimises the second objective alone: its answer is no worse in J2
    // than the start's
    assert!(out.best().evaluation.extra[3] <= j2);
}
