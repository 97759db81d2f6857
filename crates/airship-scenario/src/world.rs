//! The world of one realization: the scenario with the drawn values written at their JSON
//! Pointers (RFC 6901), rebuilt through the same types and checks as a file.
//!
//! The values are written into the scenario's `serde_json::Value` (a double stays the same
//! double: no text in between) and the touched parts are deserialized again, so a field that
//! can be uncertain is any number the file format has, with nothing to keep in step.

use crate::spec::{DriverSpec, Perturbs, UncertainInput};
use crate::validated::ValidatedDriver;
use crate::{Scenario, ScenarioError};
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};
use airship_sim::wind::WindSpec;
use serde_json::Value;

/// The parts of a scenario a realization may change.
const ROOTS: [&str; 7] = ["plant", "atmosphere", "nominal_atmosphere", "wind", "driver", "faults", "sensors"];

/// A scenario as a JSON value, ready to take realized values.
#[derive(Clone, Debug)]
pub(crate) struct Base<'a> {
    scenario: &'a Scenario,
    value: std::borrow::Cow<'a, Value>,
}

/// What one realization flies in: the true vehicle, the true wind, and, if some input perturbs
/// the controller's belief, the drivers built on that belief.
#[derive(Clone, Debug)]
pub struct World {
    /// The true atmosphere.
    pub atmosphere: Atmosphere,
    /// The true vehicle at that atmosphere.
    pub plant: AirshipModel,
    /// The true vehicle's parameters.
    pub params: AirshipParams,
    /// The wind, if the scenario has one.
    pub wind: Option<WindSpec>,
    /// The primary and comparison drivers on the realized belief (`None`: the validated ones).
    pub drivers: Option<Vec<ValidatedDriver>>,
    /// The sensors of a realization whose inputs touch the truth (`None`: the validated plan).
    pub sensors: Option<airship_sim::SensorPlan>,
}

fn root_of(pointer: &str) -> &str {
    pointer.split('/').nth(1).unwrap_or("")
}

impl<'a> Base<'a> {
    pub(crate) fn of(scenario: &'a Scenario) -> Self {
        let value = serde_json::to_value(scenario).unwrap_or(Value::Null);
        Base { scenario, value: std::borrow::Cow::Owned(value) }
    }

    /// Spreads a shared rotor parameter into its six values when `pointer` addresses one rotor
    /// of it (`/plant/thrust_coeff_n_per_rad2_s2/2` with the file's single number): the plant
    /// reads six equal values exactly as it reads the one.
    pub(crate) fn spread_rotor_value(&mut self, pointer: &str) {
        const PER_ROTOR: [&str; 3] = ["thrust_coeff_n_per_rad2_s2", "torque_coeff_nm_per_rad2_s2", "rotor_time_constant_s"];
        let parts: Vec<&str> = pointer.split('/').collect();
        let ["", "plant", field, index] = parts.as_slice() else { return };
        if !(PER_ROTOR.contains(field) && index.parse::<usize>().is_ok_and(|i| i < 6)) {
            return;
        }
        if let Some(slot) = self.value.to_mut().pointer_mut(&format!("/plant/{field}")).filter(|s| s.is_number()) {
            *slot = Value::Array(vec![slot.clone(); 6]);
        }
    }

    /// The base of a validated scenario, whose value is kept.
    pub(crate) fn borrowed(scenario: &'a Scenario, value: &'a Value) -> Self {
        Base { scenario, value: std::borrow::Cow::Borrowed(value) }
    }

    /// The scenario's value.
    pub(crate) fn into_value(self) -> Value {
        self.value.into_owned()
    }

    /// Checks that `pointer` reaches a number of a perturbable part, and resolves whose value it
    /// is (the stated `perturbs`, or the default of its part); the error says what is allowed.
    pub(crate) fn check_pointer(&self, pointer: &str, perturbs: Option<Perturbs>) -> Result<Perturbs, String> {
        if !pointer.starts_with('/') {
            return Err("a JSON Pointer (RFC 6901) starting with '/', e.g. /plant/empty_mass_kg".into());
        }
        let root = root_of(pointer);
        if !ROOTS.contains(&root) {
            return Err(format!("a field under /{}: /{root} cannot be uncertain", ROOTS.join(", /")));
        }
        if root == "wind" && self.scenario.wind.is_none() {
            return Err("a wind field needs a top-level wind block".into());
        }
        if root == "sensors" && self.scenario.sensors.is_none() {
            return Err("a sensor field needs a top-level sensors block".into());
        }
        match self.value.pointer(pointer) {
            Some(Value::Number(_)) => {}
            Some(other) => {
                let kind = match other {
                    Value::Null => "null",
                    Value::Bool(_) => "a boolean",
                    Value::String(_) => "a string",
                    Value::Array(_) => "an array",
                    Value::Object(_) => "an object",
                    Value::Number(_) => "a number",
                };
                return Err(format!("a pointer to a number: this field is {kind}"));
            }
            None => {
                // name the deepest part that exists
                let mut have = String::new();
                for tok in pointer.split('/').skip(1) {
                    let next = format!("{have}/{tok}");
                    if self.value.pointer(&next).is_none() {
                        return Err(format!(
                            "a pointer to a field of the scenario (after defaults): {} has no '{tok}'",
                            if have.is_empty() { "the scenario".to_string() } else { have }
                        ));
                    }
                    have = next;
                }
                return Err("a pointer to a field of the scenario".into());
            }
        }
        let controller_only = matches!(root, "driver" | "nominal_atmosphere");
        match (perturbs, controller_only, root) {
            (None, true, _) => Ok(Perturbs::Controller),
            (None, false, _) => Ok(Perturbs::Plant),
            (Some(Perturbs::Controller), true, _) => Ok(Perturbs::Controller),
            (Some(p), true, _) => Err(format!("perturbs '{}': a field under /{root} is the controller's: perturbs controller", name_of(p))),
            (Some(p @ (Perturbs::Controller | Perturbs::Both)), false, "wind") => {
                Err(format!("perturbs '{}': the controllers have no wind model: perturbs plant", name_of(p)))
            }
            (Some(p @ (Perturbs::Controller | Perturbs::Both)), false, "faults" | "sensors") => Err(format!(
                "perturbs '{}': /{root} is the true vehicle's (the controller learns of a fault by detection; the estimator is tuned from the sensors it has): perturbs plant",
                name_of(p)
            )),
            (Some(p), false, _) => Ok(p),
        }
    }

    /// The world with `sets` written (each input's value at its pointer, for the truth and/or
    /// the belief), or why it cannot be built.
    pub(crate) fn world(&self, sets: &[(&UncertainInput, f64)]) -> Result<World, String> {
        let s = self.scenario;
        let truth: Vec<(&str, f64)> = sets.iter().filter(|(i, _)| i.perturbs.truth()).map(|(i, x)| (i.pointer.as_str(), *x)).collect();
        let belief: Vec<(String, f64)> = sets
            .iter()
            .filter(|(i, _)| i.perturbs.belief())
            .map(|(i, x)| {
                // the controller's belief about the atmosphere is its nominal_atmosphere
                let p = match i.pointer.strip_prefix("/atmosphere/") {
                    Some(rest) => format!("/nominal_atmosphere/{rest}"),
                    None => i.pointer.clone(),
                };
                (p, *x)
            })
            .collect();
        let t = if truth.is_empty() { None } else { Some(self.patched(truth.iter().map(|(p, x)| (*p, *x)))?) };
        let truth_s = t.as_ref().unwrap_or(s);
        truth_s.plant.validate().map_err(|e| e.to_string())?;
        let atm = truth_s.atmosphere;
        for (f, v) in [("atmosphere.temperature_k", atm.temperature_k), ("atmosphere.pressure_pa", atm.pressure_pa)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{f} = {v}: out of range: a finite number > 0"));
            }
        }
        crate::spec::validate_faults("<realization>", &truth_s.faults).map_err(|e| e.to_string())?;
        let plant = AirshipModel::new(&truth_s.plant, atm).map_err(|e| e.to_string())?.with_faults(truth_s.rotor_faults());
        let sensors = match (&truth_s.sensors, t.is_some()) {
            (Some(spec), true) => Some(spec.plan(s.simulation.control_period_s).map_err(|e| e.to_string())?),
            _ => None,
        };
        if let Some(w) = &truth_s.wind {
            w.check_at(s.simulation.control_period_s)
                .map_err(|e| format!("wind.{} = {}: out of range: {}", e.field, e.value, e.allowed))?;
        }
        let drivers = if belief.is_empty() {
            None
        } else {
            let b = self.patched(belief.iter().map(|(p, x)| (p.as_str(), *x)))?;
            Some(b.drivers_on_belief().map_err(|e| e.to_string())?)
        };
        Ok(World { atmosphere: atm, plant, params: truth_s.plant.clone(), wind: truth_s.wind.clone(), drivers, sensors })
    }

    /// The scenario with each `(pointer, value)` written: only the parts touched are
    /// deserialized again.
    fn patched<'p>(&self, sets: impl Iterator<Item = (&'p str, f64)>) -> Result<Scenario, String> {
        let mut out = self.scenario.clone();
        let mut parts: Vec<(&str, Value)> = Vec::new();
        for (p, x) in sets {
            let root = root_of(p);
            let k = match parts.iter().position(|(r, _)| *r == root) {
                Some(k) => k,
                None => {
                    parts.push((root, self.value.get(root).cloned().ok_or_else(|| format!("{p}: no such field"))?));
                    parts.len() - 1
                }
            };
            let slot = parts[k].1.pointer_mut(&p[root.len() + 1..]).ok_or_else(|| format!("{p}: no such field"))?;
            // a whole number is written as an integer, so integer fields (a fault's rotor) take it;
            // read back as a double it is the same double
            let number = if x.fract() == 0.0 && x.abs() < 9.0e15 {
                Some(serde_json::Number::from(x as i64))
            } else {
                serde_json::Number::from_f64(x)
            };
            *slot = number.map(Value::Number).ok_or_else(|| format!("{p} = {x}: not a finite number"))?;
        }
        let err = |root: &str, e: serde_json::Error| format!("/{root}: {e}");
        for (root, v) in parts {
            match root {
                "plant" => out.plant = serde_json::from_value(v).map_err(|e| err(root, e))?,
                "atmosphere" => out.atmosphere = serde_json::from_value(v).map_err(|e| err(root, e))?,
                "nominal_atmosphere" => out.nominal_atmosphere = serde_json::from_value(v).map_err(|e| err(root, e))?,
                "wind" => out.wind = Some(serde_json::from_value(v).map_err(|e| err(root, e))?),
                "driver" => out.driver = serde_json::from_value(v).map_err(|e| err(root, e))?,
                "faults" => out.faults = serde_json::from_value(v).map_err(|e| err(root, e))?,
                "sensors" => out.sensors = Some(serde_json::from_value(v).map_err(|e| err(root, e))?),
                other => return Err(format!("/{other} cannot be uncertain")),
            }
        }
        Ok(out)
    }
}

fn name_of(p: Perturbs) -> &'static str {
    match p {
        Perturbs::Plant => "plant",
        Perturbs::Controller => "controller",
        Perturbs::Both => "both",
    }
}

impl Scenario {
    /// The primary and comparison drivers built on this scenario's plant, nominal atmosphere
    /// and driver specification (for a realized belief).
    fn drivers_on_belief(&self) -> Result<Vec<ValidatedDriver>, ScenarioError> {
        let file = "<realization>";
        let atm = self.nominal_atmosphere;
        if !(atm.temperature_k.is_finite() && atm.temperature_k > 0.0 && atm.pressure_pa.is_finite() && atm.pressure_pa > 0.0) {
            return Err(ScenarioError::invalid(file, "nominal_atmosphere", format!("{atm:?}"), "a finite temperature and pressure > 0"));
        }
        self.plant.validate()?;
        let mut out = vec![self.build_driver(file, "driver.", &self.driver)?];
        if let Some(uq) = &self.uq {
            for (i, d) in uq.compare.iter().enumerate() {
                if !matches!(d, DriverSpec::OpenLoop { .. }) {
                    out.push(self.build_driver(file, &format!("uq.compare[{i}]."), d)?);
                }
            }
        }
        Ok(out)
    }
}
