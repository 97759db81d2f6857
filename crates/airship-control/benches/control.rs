//! Controller benchmarks: one Santos–Cunha sample.

use airship_control::{Controller, Measurement, NominalAirship, ReferenceSample, SantosCunha, SantosCunhaGains};
use airship_math::{Mat3, Vec3, attitude_from_euler123};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn nominal() -> NominalAirship {
    let (l, k) = (1.0, 3.0811e-7 / 1.2838e-5);
    NominalAirship {
        gravity_m_s2: 9.81,
        mass_kg: 10.273994926524441,
        buoyancy_n: 62.63845578967701,
        cb_offset_m: 0.85,
        inertia_kg_m2: Mat3::from_diagonal(&Vec3::new(2.0633, 2.0651, 1.9556)),
        rotor_inertia_kg_m2: 0.001,
        thrust_coeff_n_per_rad2_s2: [1.2838e-5; 6],
        rotor_speed_max_rad_s: 906.66,
        allocation: airship_model::allocation_matrix(l, k),
    }
}

fn benches(c: &mut Criterion) {
    let mut sc = SantosCunha::try_new(nominal(), SantosCunhaGains::paper()).unwrap();
    let m = Measurement {
        position_g: Vec3::new(1.0, 0.5, 3.0),
        velocity_g: Vec3::new(0.4, 0.1, 0.2),
        attitude: attitude_from_euler123(0.02, -0.03, 0.001),
        angular_velocity_b: Vec3::new(0.01, 0.02, 0.0),
    };
    let r = ReferenceSample {
        position_g: Vec3::new(2.5, 0.0, 5.0),
        velocity_g: Vec3::new(0.5, 0.0, 0.0),
        acceleration_g: Vec3::zeros(),
        jerk_g: Vec3::zeros(),
        heading_rad: 0.0,
    };
    c.bench_function("control/santos_cunha_update", |b| b.iter(|| sc.update(0.0, black_box(&m), black_box(&r))));
    // the Hua law of scenarios/paper_nominal_hua.json, on the same measurement
    let scen: serde_json::Value = serde_json::from_str(include_str!("../../../scenarios/paper_nominal_hua.json")).unwrap();
    let cfg: airship_control::hua_airship::HuaAirshipConfig = serde_json::from_value(scen["driver"]["config"].clone()).unwrap();
    let mut hua = airship_control::hua_airship::HuaAirship::try_new(nominal(), cfg, 0.001).unwrap();
    c.bench_function("control/hua_airship_update", |b| b.iter(|| hua.update(0.0, black_box(&m), black_box(&r))));
}

criterion_group!(control, benches);
criterion_main!(control);
