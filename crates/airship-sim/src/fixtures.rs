//! The paper-nominal flight built in code (docs/model.md),
//! shared by the tests and the benchmarks of this crate. The JSON twin is
//! `scenarios/paper_nominal.json` (checked equal in `airship-system-tests`).

use crate::{Driver, Reference, SimConfig, Waypoint, WaypointPath, nominal_model};
use airship_control::{SantosCunha, SantosCunhaGains};
use airship_math::Vec3;
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};

/// The paper's waypoints (docs/reproduction.md): up 5 m, then +x 5 m, then +y 5 m, at 0.5 m/s, heading 0.
pub fn paper_reference() -> Reference {
    let wps: Vec<Waypoint> =
        [[0.0, 0.0, 5.0], [5.0, 0.0, 5.0], [5.0, 5.0, 5.0]].iter().map(|p| Waypoint { position_m: *p, hold_s: 0.0 }).collect();
    Reference::Waypoints(WaypointPath::try_new(Vec3::zeros(), &wps, 0.5, 0.0).expect("the paper path is valid"))
}

/// The Santos–Cunha controller with Table 2 gains and the nominal model (20 degC, 101 325 Pa).
pub fn paper_driver() -> Driver {
    let nominal = nominal_model(&AirshipParams::paper(), Atmosphere::NOMINAL);
    Driver::SantosCunha(Box::new(SantosCunha::try_new(nominal, SantosCunhaGains::paper()).expect("Table 2 is valid")))
}

/// The true plant (Table 1) at `atm`.
pub fn paper_plant(atm: Atmosphere) -> AirshipModel {
    AirshipModel::new(&AirshipParams::paper(), atm).expect("Table 1 is valid")
}

/// Everything for the paper-nominal flight: plant, driver, reference, timing (60 s, 1 ms).
pub fn paper_nominal() -> (AirshipModel, Driver, Reference, SimConfig) {
    (paper_plant(Atmosphere::NOMINAL), paper_driver(), paper_reference(), SimConfig::paper())
}
