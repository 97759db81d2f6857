//! Closed-loop benchmarks on the paper-nominal flight (the test fixture): one control
//! step, the full 60 s flight, and t_f scaling (30 s vs 60 s).

use airship_sim::fixtures::paper_nominal;
use airship_sim::{SimConfig, initial_state, run};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (plant, mut driver, reference, cfg) = paper_nominal();
    let x0 = initial_state(&driver, nalgebra::Vector3::zeros());
    let one = SimConfig::try_new(0.001, 0.001, 1, 0.001).unwrap();
    // one step = one controller sample + one RK4 step (+ the final evaluation and two samples)
    c.bench_function("sim/closed_loop_step_steps1", |b| b.iter(|| run(&plant, &mut driver, &reference, &one, black_box(x0), |_| {})));
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    g.bench_function("paper_flight_60s_steps60000", |b| {
        b.iter(|| {
            run(&plant, &mut driver, &reference, &cfg, black_box(x0), |s| {
                black_box(s);
            })
        })
    });
    let half = SimConfig::try_new(30.0, 0.001, 1, 0.01).unwrap();
    g.bench_function("paper_flight_30s_steps30000", |b| {
        b.iter(|| {
            run(&plant, &mut driver, &reference, &half, black_box(x0), |s| {
                black_box(s);
            })
        })
    });
    // the Hua law of scenarios/paper_nominal_hua.json on the same flight (issue 6: within 2x)
    let scen: serde_json::Value = serde_json::from_str(include_str!("../../../scenarios/paper_nominal_hua.json")).unwrap();
    let hcfg: airship_control::hua_airship::HuaAirshipConfig = serde_json::from_value(scen["driver"]["config"].clone()).unwrap();
    let nominal = airship_sim::nominal_model(&airship_plant::AirshipParams::paper(), airship_plant::Atmosphere::NOMINAL);
    let mut hua =
        airship_sim::Driver::Controller(Box::new(airship_control::hua_airship::HuaAirship::try_new(nominal, hcfg, 0.001).unwrap()));
    g.bench_function("paper_flight_hua_60s_steps60000", |b| {
        b.iter(|| {
            run(&plant, &mut hua, &reference, &cfg, black_box(x0), |s| {
                black_box(s);
            })
        })
    });
    g.finish();
}

criterion_group!(closed_loop, benches);
criterion_main!(closed_loop);
