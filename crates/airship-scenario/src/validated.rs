//! A scenario that passed validation, with what a run needs already built: the only thing the
//! rest of the workspace flies or studies. [`crate::Scenario::validate`] is the only way to get
//! one, so nothing downstream re-checks or assumes.

use crate::Scenario;
use crate::spec::{DriverSpec, ReferenceSpec, UncertainInput};
use airship_control::SantosCunha;
use airship_control::hua_airship::HuaAirship;
use airship_math::Vec3;
use airship_plant::{AirshipModel, AirshipState, Atmosphere, PlantError};
use airship_sim::Requirement;
use airship_sim::{Driver, Reference, RotorSchedule, SensorPlan, SensorSuite, SimConfig};
use airship_uq::{JointPrior, Prior};

/// A study's uncertain inputs and their joint prior, in design order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Priors {
    /// The inputs.
    pub inputs: Vec<UncertainInput>,
    /// Their marginals (one per input) and copula.
    pub joint: JointPrior,
}

impl Priors {
    /// Number of inputs.
    pub fn len(&self) -> usize {
        self.inputs.len()
    }
    /// True without inputs.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }
    /// `(input, marginal prior)` in design order.
    pub fn iter(&self) -> impl Iterator<Item = (&UncertainInput, &Prior)> {
        self.inputs.iter().zip(&self.joint.marginals)
    }
    /// The input at `pointer`, if it is uncertain, with its marginal.
    pub fn at(&self, pointer: &str) -> Option<(&UncertainInput, &Prior)> {
        self.iter().find(|(i, _)| i.pointer == pointer)
    }
}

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
    requirements: Vec<Requirement>,
    value: serde_json::Value,
    sensors: Option<SensorPlan>,
}

impl ValidatedScenario {
    pub(crate) fn new(
        scenario: Scenario,
        file: &str,
        config: SimConfig,
        reference: Reference,
        drivers: Vec<ValidatedDriver>,
        priors: Priors,
        requirements: Vec<Requirement>,
        value: serde_json::Value,
    ) -> Self {
        ValidatedScenario { scenario, file: file.to_string(), config, reference, drivers, priors, requirements, value, sensors: None }
    }
    pub(crate) fn with_sensors(mut self, sensors: Option<SensorPlan>) -> Self {
        self.sensors = sensors;
        self
    }
    /// The sensors and estimator, checked against the timing (None: perfect sensing).
    pub fn sensor_plan(&self) -> Option<&SensorPlan> {
        self.sensors.as_ref()
    }
    /// The sensor suite of realization `stream` (0 for a single flight), if the scenario has sensors.
    pub fn sensor_suite(&self, stream: u64) -> Option<SensorSuite> {
        self.sensors.as_ref().map(|p| p.suite(stream))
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
    /// The requirements every flight is judged by: the file's, or the physical defaults.
    pub fn requirements(&self) -> &[Requirement] {
        &self.requirements
    }
    /// The world of a realization: each input's value written at its pointer (for the truth,
    /// the controller's belief, or both), or why that world cannot be built.
    pub fn world(&self, sets: &[(&UncertainInput, f64)]) -> Result<crate::world::World, String> {
        let mut w = crate::world::Base::borrowed(&self.scenario, &self.value).world(sets)?;
        // the drivers of a realized belief keep their study names
        if let Some(d) = w.drivers.as_mut() {
            for (built, named) in d.iter_mut().zip(&self.drivers) {
                built.name = named.name.clone();
            }
        }
        Ok(w)
    }
    /// The hover margins of the true plant at the scenario's atmosphere
    /// ([`airship_model::hover_margins`]): healthy (`None`), then with each rotor lost in turn
    /// (`Some(1..=6)`): whether hover (`m g - F^b`, zero torque) is attainable and, per body axis
    /// and sense, the largest torque attainable beside it.
    pub fn hover_margins(&self) -> Result<Vec<(Option<usize>, airship_model::HoverMargins)>, PlantError> {
        let plant = self.plant()?;
        let p = plant.params();
        let w2 = p.rotor_speed_max_rad_s * p.rotor_speed_max_rad_s;
        let umax = p.thrust_coeff_n_per_rad2_s2.each().map(|k| k * w2);
        let hover = plant.mass_kg() * p.gravity_m_s2 - plant.buoyancy_n();
        let mut out = Vec::new();
        for lost in std::iter::once(None).chain((0..6).map(Some)) {
            let mut e = [1.0; 6];
            if let Some(i) = lost {
                e[i] = 0.0;
            }
            // a rank-deficient remainder cannot hover with four controlled components
            let m = match airship_model::FaultTolerantAllocator::with_effectiveness(plant.allocation(), umax, e) {
                Ok(a) => airship_model::hover_margins(&a, hover),
                Err(_) => airship_model::HoverMargins { hover_attainable: false, torque_nm: [0.0; 6] },
            };
            out.push((lost.map(|i| i + 1), m));
        }
        Ok(out)
    }

    /// Why hover may be impossible, one warning each: at the nominal conditions, and (for a
    /// study) with each uncertain input alone at its lowest and highest draw. Hover needs the
    /// thrust `m g - F^b` (m = empty mass + helium, F^b the buoyancy, eqs. 7 and 10) to be >= 0,
    /// at most what the rotors give at full speed (`sum_i Gamma_1i k_f omega_max^2`) and, for
    /// the Santos–Cunha law, within its vertical force box.
    pub fn hover_feasibility(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(why) = self.world(&[]).ok().and_then(|w| self.hover_problem(&w)) {
            out.push(format!("at the nominal conditions: {why}"));
        }
        for (input, prior) in self.priors.iter() {
            let (lo, hi) = prior.extremes();
            for (end, x) in [("lowest", lo), ("highest", hi)] {
                if let Some(why) = self.world(&[(input, x)]).ok().and_then(|w| self.hover_problem(&w)) {
                    out.push(format!("with {} at its {end} value {} ({}): {why}", input.name, sig6(x), input.field));
                }
            }
        }
        out
    }

    fn hover_problem(&self, w: &crate::world::World) -> Option<String> {
        let p = &w.params;
        let atm = w.atmosphere;
        let mass = airship_model::translational_mass_kg(p.empty_mass_kg, atm.rho_helium_kg_m3(), p.volume_m3);
        let need = mass * p.gravity_m_s2 - airship_model::buoyancy_n(p.volume_m3, p.gravity_m_s2, atm.rho_air_kg_m3());
        let gamma = w.plant.allocation();
        let full = (0..6).map(|i| gamma[(0, i)] * p.thrust_coeff_n_per_rad2_s2.get(i)).sum::<f64>() * p.rotor_speed_max_rad_s.powi(2);
        if need < 0.0 {
            return Some(format!("the balloon lifts {} N more than the vehicle weighs, and the rotors cannot push down", newtons(-need)));
        }
        if need > full {
            return Some(format!("hover needs {} N of thrust, more than the rotors' {} N at full speed", newtons(need), newtons(full)));
        }
        if let DriverSpec::SantosCunha { gains } = &self.scenario.driver {
            let (lo, hi) = (gains.force_min_n[2], gains.force_max_n[2]);
            if need < lo || need > hi {
                return Some(format!(
                    "hover needs a vertical force of {} N, outside the controller's box [{}, {}] N (driver.gains.force_min_n[2], force_max_n[2]): it will saturate",
                    newtons(need),
                    newtons(lo),
                    newtons(hi)
                ));
            }
        }
        None
    }

    /// The true plant at conditions `atm` (fallible: a sampled atmosphere may give an
    /// impossible plant, e.g. a balloon lighter than its gas).
    pub fn plant_at(&self, atm: Atmosphere) -> Result<AirshipModel, PlantError> {
        Ok(AirshipModel::new(&self.scenario.plant, atm)?.with_faults(self.scenario.rotor_faults()))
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

/// A force in a warning: three decimals (the thrusts of a vehicle that can fly), in scientific
/// notation outside 1e-3..1e6 (a mass typed as 1e300 kg needs 1e301 N, not 300 digits).
fn newtons(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) { format!("{x:.3}") } else { format!("{x:.4e}") }
}

/// `x` rounded to six decimals within 1e-3..1e6, else in scientific notation to six significant
/// digits.
fn sig6(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) { format!("{}", (x * 1e6).round() / 1e6) } else { format!("{x:.5e}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_in_warnings_are_short_at_any_magnitude() {
        assert_eq!(newtons(63.31984), "63.320");
        assert_eq!(newtons(0.0), "0.000");
        assert_eq!(newtons(-2.5), "-2.500");
        assert_eq!(newtons(9.81e300), "9.8100e300");
        assert_eq!(newtons(2e-7), "2.0000e-7");
    }

    /// A mass typed three hundred orders too large is warned of in a line a person can read
    /// (it was the thrust written out to 301 digits).
    #[test]
    fn an_absurd_mass_gives_a_short_hover_warning() {
        let mut s = crate::builtin::load("paper_nominal").unwrap().into_scenario();
        s.plant.empty_mass_kg = 1e300;
        let w = s.validate("heavy.json").unwrap().hover_feasibility();
        assert_eq!(w.len(), 1, "{w:?}");
        // m g = 1e300 kg x 9.81 m/s^2; buoyancy and helium are nothing beside it
        assert!(w[0].contains("hover needs 9.8100e300 N of thrust"), "{}", w[0]);
        assert!(w[0].len() < 160, "{}", w[0]);
    }

    /// The controller's box as the user typed it, however large, in the same short form.
    #[test]
    fn an_absurd_force_box_is_named_in_a_short_warning() {
        let mut s = crate::builtin::load("paper_nominal").unwrap().into_scenario();
        let DriverSpec::SantosCunha { gains } = &mut s.driver else { panic!("paper_nominal flies the Santos–Cunha law") };
        (gains.force_min_n[2], gains.force_max_n[2]) = (1e299, 1e300);
        let w = s.validate("box.json").unwrap().hover_feasibility();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("outside the controller's box [1.0000e299, 1.0000e300] N"), "{}", w[0]);
        assert!(w[0].len() < 240, "{}", w[0]);
    }
}
