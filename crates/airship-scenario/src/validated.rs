//! A scenario that passed validation, with what a run needs already built: the only thing the
//! rest of the workspace flies or studies. [`crate::Scenario::validate`] is the only way to get
//! one, so nothing downstream re-checks or assumes.

use crate::Scenario;
use crate::spec::{DriverSpec, ReferenceSpec, UncertainInput};
use airship_control::SantosCunha;
use airship_control::hua_airship::HuaAirship;
use airship_math::Vec3;
use airship_plant::{AirshipModel, AirshipState, Atmosphere, PlantError};
use airship_sim::{Driver, Reference, RotorSchedule, SimConfig};
use airship_uq::Prior;

/// The realized priors of a study: `(input, prior)` in design order.
pub type Priors = Vec<(UncertainInput, Prior)>;

/// A driver as built at validation (cloned for every flight).
#[derive(Clone, Debug)]
pub(crate) enum BuiltDriver {
    SantosCunha(Box<SantosCunha>),
    Hua(Box<HuaAirship>),
    OpenLoop(RotorSchedule),
}

/// One of a scenario's drivers (the primary, or one of `uq.compare`), checked and built.
#[derive(Clone, Debug)]
pub struct ValidatedDriver {
    pub(crate) name: String,
    spec: DriverSpec,
    built: BuiltDriver,
}

impl ValidatedDriver {
    pub(crate) fn new(name: String, spec: DriverSpec, built: BuiltDriver) -> Self {
        ValidatedDriver { name, spec, built }
    }
    /// Its name in a study (`santos_cunha`, `hua`, `hua#2` for a second one of a kind).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// What the file says.
    pub fn spec(&self) -> &DriverSpec {
        &self.spec
    }
    /// A fresh driver at t = 0, for one flight.
    pub fn build(&self) -> Driver {
        match &self.built {
            BuiltDriver::SantosCunha(c) => Driver::SantosCunha(c.clone()),
            BuiltDriver::Hua(c) => Driver::Hua(c.clone()),
            BuiltDriver::OpenLoop(s) => Driver::OpenLoop(s.clone()),
        }
    }
}

/// A validated scenario. Reads as the [`Scenario`] it came from (`Deref`); to change a field,
/// take the scenario out ([`ValidatedScenario::into_scenario`]) and validate it again.
#[derive(Clone, Debug)]
pub struct ValidatedScenario {
    scenario: Scenario,
    file: String,
    config: SimConfig,
    reference: Reference,
    drivers: Vec<ValidatedDriver>,
    priors: Priors,
}

impl ValidatedScenario {
    pub(crate) fn new(
        scenario: Scenario,
        file: &str,
        config: SimConfig,
        reference: Reference,
        drivers: Vec<ValidatedDriver>,
        priors: Priors,
    ) -> Self {
        ValidatedScenario { scenario, file: file.to_string(), config, reference, drivers, priors }
    }
    /// The scenario as written (after defaults).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The scenario back, to edit and validate again.
    pub fn into_scenario(self) -> Scenario {
        self.scenario
    }
    /// The file it was read from (or the name given to `validate`), for messages.
    pub fn file(&self) -> &str {
        &self.file
    }
    /// The timing.
    pub fn sim_config(&self) -> SimConfig {
        self.config
    }
    /// The reference trajectory (a point at the origin if the file gives none).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }
    /// The primary driver and the comparison drivers of `uq.compare`, in that order.
    pub fn drivers(&self) -> &[ValidatedDriver] {
        &self.drivers
    }
    /// A fresh primary driver for one flight.
    pub fn driver(&self) -> Driver {
        self.drivers[0].build()
    }
    /// The study's priors in design order (empty without a `uq` block).
    pub fn priors(&self) -> &Priors {
        &self.priors
    }
    /// The true plant at conditions `atm` (fallible: a sampled atmosphere may give an
    /// impossible plant, e.g. a balloon lighter than its gas).
    pub fn plant_at(&self, atm: Atmosphere) -> Result<AirshipModel, PlantError> {
        AirshipModel::new(&self.scenario.plant, atm)
    }
    /// The true plant at the scenario's `atmosphere`.
    pub fn plant(&self) -> Result<AirshipModel, PlantError> {
        self.plant_at(self.scenario.atmosphere)
    }
    /// Initial state: at rest at the reference's start, level, rotors at the driver's trim.
    pub fn initial_state(&self, driver: &Driver) -> AirshipState {
        let p = match &self.scenario.reference {
            Some(ReferenceSpec::Point { position_m, .. }) => Vec3::from(*position_m),
            Some(ReferenceSpec::Waypoints { start_m, .. } | ReferenceSpec::Velocity { start_m, .. }) => Vec3::from(*start_m),
            None => Vec3::zeros(),
        };
        airship_sim::initial_state(driver, p)
    }
}

impl std::ops::Deref for ValidatedScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.scenario
    }
}
