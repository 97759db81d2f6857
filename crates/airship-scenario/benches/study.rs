//! Study benchmarks on the built-in paper_uq scenario: 100 realizations with statistics on
//! 1 and 2 threads, 50 realizations (cost linear in n), and 100 realizations of a 30 s flight
//! (cost linear in t_f).

use airship_scenario::builtin;
use airship_scenario::study::{Study, StudyOptions};
use criterion::{Criterion, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    // `cargo xtask bench --quick` (CI) sets this: a tenth of the realizations, to catch breakage fast.
    let quick = std::env::var_os("AIRSHIP_BENCH_QUICK").is_some();
    let s = builtin::load("paper_uq").unwrap();
    let mut half_t = s.clone().into_scenario();
    half_t.simulation.t_final_s = 30.0;
    let half_t = half_t.validate("<paper_uq, t_f = 30 s>").unwrap();
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    for (name, scen, n, threads) in [
        ("paper_uq_n100_threads1_steps6000000", &s, 100, 1),
        ("paper_uq_n100_threads2_steps6000000", &s, 100, 2),
        ("paper_uq_n50_threads2_steps3000000", &s, 50, 2),
        ("paper_uq_n100_tf30_threads2_steps3000000", &half_t, 100, 2),
    ] {
        let (name, n) = if quick {
            (format!("quick_{}", name.replace(&format!("n{n}_"), &format!("n{}_", n / 10)).replace("000000", "00000")), n / 10)
        } else {
            (name.to_string(), n)
        };
        let study = Study::new(scen, &StudyOptions { samples: Some(n), threads, ..Default::default() }).unwrap();
        g.bench_function(&name, |b| b.iter(|| study.run(None, |_, _| {}, || false)));
    }
    g.finish();
}

criterion_group!(study, benches);
criterion_main!(study);
