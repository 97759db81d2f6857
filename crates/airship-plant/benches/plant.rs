//! Plant benchmarks: the state derivative and one RK4 step at hover trim and in a tumble.

use airship_math::{F64x4, Vec3, attitude_from_euler123};
use airship_plant::{AirshipModel, AirshipParams, AirshipState, Atmosphere, PlantKernel, RotorVector, rk4_step};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn state() -> (AirshipModel, AirshipState, RotorVector) {
    let model = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
    let w = RotorVector::from_column_slice(&[700.0, 710.0, 695.0, 705.0, 690.0, 712.0]);
    let x = AirshipState {
        position_g: Vec3::new(1.0, 2.0, 3.0),
        velocity_g: Vec3::new(0.3, -0.2, 0.1),
        attitude: attitude_from_euler123(0.05, -0.04, 0.3),
        angular_velocity_b: Vec3::new(0.1, -0.05, 0.02),
        rotor_speeds_rad_s: w,
    };
    (model, x, w * 1.01)
}

fn benches(c: &mut Criterion) {
    let (model, x, cmd) = state();
    c.bench_function("plant/derivative", |b| b.iter(|| model.derivative(black_box(&x), black_box(&cmd))));
    c.bench_function("plant/rk4_step_steps1", |b| b.iter(|| rk4_step(black_box(&x), 0.0, 1e-3, |_, s| model.derivative(s, &cmd))));
    // four realizations (four air densities) in SIMD lanes: compare with 4x the scalar figures
    let models: Vec<AirshipModel> = [1.0, 0.9, 0.8, 0.95]
        .iter()
        .map(|f| AirshipModel::new(&AirshipParams::paper(), Atmosphere { pressure_pa: 101325.0 * f, ..Atmosphere::NOMINAL }).unwrap())
        .collect();
    let refs: Vec<&AirshipModel> = models.iter().collect();
    let k4 = PlantKernel::<F64x4>::gather(&refs).unwrap();
    let x4 = AirshipState::<F64x4>::try_gather(&[x; 4]).unwrap();
    let cmd4 = AirshipState::<F64x4>::try_gather(&[AirshipState { rotor_speeds_rad_s: cmd, ..x }; 4]).unwrap().rotor_speeds_rad_s;
    c.bench_function("plant/derivative_lanes4", |b| b.iter(|| k4.derivative_clamped(black_box(&x4), black_box(&cmd4))));
    c.bench_function("plant/rk4_step_lanes4_steps4", |b| {
        b.iter(|| rk4_step(black_box(&x4), 0.0, 1e-3, |_, s| k4.derivative_clamped(s, &cmd4)))
    });
    c.bench_function("plant/model_new", |b| b.iter(|| AirshipModel::new(black_box(&AirshipParams::paper()), Atmosphere::NOMINAL)));
}

criterion_group!(plant, benches);
criterion_main!(plant);
