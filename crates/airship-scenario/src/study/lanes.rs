//! Flying a batch of realizations in SIMD lanes.

use super::record::Tally;
use airship_math::{F64x4, F64x8};
use airship_plant::{AirshipState, PlantKernel};
use airship_sim::wind::WindField;
use airship_sim::{LaneDriver, LaneLoop, LaneWinds, RunReport, SensorSuite};

/// The plants of a lane batch.
pub(super) enum LaneKernel {
    Eight(Box<PlantKernel<F64x8>>),
    Four(Box<PlantKernel<F64x4>>),
}

/// Flies the realizations `x0s` (with their plants in `kernel`'s lanes, their winds and sensors, if any)
/// in SIMD lanes under `driver` (a [`LaneDriver`] of `T`'s lanes): one tally and report per
/// realization.
pub(super) fn fly_in_lanes<T: LaneLoop>(
    kernel: &PlantKernel<T>,
    mut driver: LaneDriver<T>,
    reference: &airship_sim::Reference,
    cfg: &airship_sim::SimConfig,
    x0s: &[AirshipState],
    winds: &mut [WindField],
    sensors: Option<&mut [SensorSuite]>,
) -> Vec<(Tally, RunReport)> {
    let mut t: Vec<Tally> = x0s.iter().map(|_| Tally::new(cfg)).collect();
    let mut wind = LaneWinds::try_new(winds);
    let x0 = AirshipState::try_gather(x0s).expect("a lane batch holds 1..=MAX_LANES realizations");
    let reps = driver.fly_sensed(kernel, reference, cfg, x0, wind.as_mut(), sensors, |s, alive| {
        for (l, tally) in t.iter_mut().enumerate() {
            if alive & (1 << l) != 0 {
                tally.observe(&s.lane(l));
            }
        }
    });
    t.into_iter().zip(reps).collect()
}
