//! The paths studies fly allocate nothing per step: a counting global allocator sees zero
//! allocations during whole 60 s paper flights (60 000 steps) whose observers store nothing —
//! the scalar Santos–Cunha loop, the same law in SIMD lanes (four realizations at other
//! temperatures and pressures, as a study batch flies them), the Hua law alone and one per lane,
//! and a flight in Dryden turbulence. Everything a run needs is built before counting starts.

// The only unsafe code in the workspace: a counting allocator must implement the unsafe
// `GlobalAlloc` trait; it forwards every call to the system allocator unchanged.
#![allow(unsafe_code)]

use airship_math::F64x4;
use airship_plant::{AirshipModel, AirshipState, Atmosphere, PlantKernel};
use airship_sim::fixtures::paper_nominal;
use airship_sim::{LaneDriver, initial_state, run, run_in_wind};
use airship_system_tests::scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // const-initialised, no destructor: safe to touch from inside the allocator.
    // Only the test's own thread counts (the harness allocates on other threads meanwhile).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.with(|n| n.set(n.get() + 1));
    }
}

// Forwards to the system allocator (so its safety contract is the system allocator's) and counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations_during<R>(f: impl FnOnce() -> R) -> (usize, R) {
    ALLOCS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (ALLOCS.with(|n| n.get()), r)
}

#[test]
fn the_counter_sees_an_allocation() {
    let (n, v) = allocations_during(|| std::hint::black_box(vec![1u8; 64]));
    assert_eq!(v.len(), 64);
    assert_eq!(n, 1);
}

#[test]
fn a_scalar_santos_cunha_flight_allocates_nothing() {
    let (plant, mut driver, reference, cfg) = paper_nominal();
    let x0 = initial_state(&driver, airship_math::Vec3::zeros());
    let mut last_z = 0.0;
    let (n, rep) = allocations_during(|| run(&plant, &mut driver, &reference, &cfg, x0, |s| last_z = s.position_g.z));
    assert_eq!(rep.steps, 60_000);
    assert!(last_z > 4.9);
    assert_eq!(n, 0, "the scalar loop allocated {n} times");
}

#[test]
fn a_lane_flight_allocates_nothing() {
    let s = scenario("paper_uq");
    let (_, driver, reference, cfg) = paper_nominal();
    let models: Vec<AirshipModel> = [(273.15, 78_400.0), (290.0, 90_000.0), (300.0, 95_000.0), (313.15, 101_325.0)]
        .iter()
        .map(|&(t, p)| s.plant_at(Atmosphere { temperature_k: t, pressure_pa: p }).unwrap())
        .collect();
    let refs: Vec<&AirshipModel> = models.iter().collect();
    let kernel = PlantKernel::<F64x4>::gather(&refs).unwrap();
    let law = match &s.driver {
        airship_scenario::DriverSpec::SantosCunha { gains } => {
            airship_control::SantosCunha::try_new(airship_sim::nominal_model(&s.plant, s.nominal_atmosphere), gains.clone()).unwrap()
        }
        _ => unreachable!("paper_uq flies Santos-Cunha"),
    };
    // the lane driver a study builds for this law (the law in lanes, inlined into the loop)
    let mut lanes = LaneDriver::SantosCunha(Box::new(law.in_lanes::<F64x4>()));
    let x0 = AirshipState::try_gather(&[initial_state(&driver, airship_math::Vec3::zeros()); 4]).unwrap();
    let mut seen = 0usize;
    let (n, reps) = allocations_during(|| lanes.fly(&kernel, &reference, &cfg, x0, None, |_, alive| seen += alive as usize));
    assert!(reps.iter().all(|r| r.steps == 60_000), "{:?}", reps.iter().map(|r| &r.outcome).collect::<Vec<_>>());
    assert!(seen > 0);
    assert_eq!(n, 0, "the lane loop allocated {n} times");
}

#[test]
fn a_hua_flight_allocates_nothing() {
    let s = scenario("paper_nominal_hua");
    let plant = s.plant().unwrap();
    let mut driver = s.driver();
    let reference = s.reference().clone();
    let cfg = s.sim_config();
    let x0 = s.initial_state(&driver);
    let mut last_z = 0.0;
    let (n, rep) = allocations_during(|| run_in_wind(&plant, &mut driver, &reference, &cfg, x0, None, |x| last_z = x.position_g.z));
    assert_eq!(rep.steps, 60_000);
    assert!(last_z > 4.5);
    assert_eq!(n, 0, "the Hua law allocated {n} times");
}

#[test]
fn a_hua_lane_flight_allocates_nothing() {
    let s = scenario("paper_nominal_hua");
    let models: Vec<AirshipModel> = [(273.15, 78_400.0), (290.0, 90_000.0), (300.0, 95_000.0), (313.15, 101_325.0)]
        .iter()
        .map(|&(t, p)| s.plant_at(Atmosphere { temperature_k: t, pressure_pa: p }).unwrap())
        .collect();
    let refs: Vec<&AirshipModel> = models.iter().collect();
    let kernel = PlantKernel::<F64x4>::gather(&refs).unwrap();
    let reference = s.reference().clone();
    let cfg = s.sim_config();
    let mut lanes = airship_sim::LaneDriver::<F64x4>::new(|| s.driver());
    assert!(matches!(lanes, airship_sim::LaneDriver::Hua(_)));
    let x0 = AirshipState::try_gather(&[s.initial_state(&s.driver()); 4]).unwrap();
    let mut seen = 0usize;
    let (n, reps) = allocations_during(|| {
        lanes.fly(&kernel, &reference, &cfg, x0, None::<&mut airship_sim::LaneWinds>, |_, alive| seen += alive as usize)
    });
    assert!(reps.iter().all(|r| r.steps == 60_000), "{:?}", reps.iter().map(|r| &r.outcome).collect::<Vec<_>>());
    assert!(seen > 0);
    assert_eq!(n, 0, "the Hua lane loop allocated {n} times");
}

#[test]
fn a_flight_in_turbulence_allocates_nothing() {
    let s = scenario("paper_nominal_wind");
    let plant = s.plant().unwrap();
    let mut driver = s.driver();
    let reference = s.reference().clone();
    let cfg = s.sim_config();
    let x0 = s.initial_state(&driver);
    let mut wind = airship_sim::wind::WindField::try_new(s.wind.as_ref().unwrap(), 0, cfg.control_period_s()).unwrap();
    let (n, rep) = allocations_during(|| run_in_wind(&plant, &mut driver, &reference, &cfg, x0, Some(&mut wind), |_| {}));
    assert_eq!(rep.steps, 60_000);
    assert_eq!(n, 0, "the wind path allocated {n} times");
}
