//! # airship-py — the Python front (`import airship`)
//!
//! PyO3 bindings of the library crates, built by maturin into an abi3 wheel (CPython >= 3.9)
//! as the extension module `airship._airship`; the pure-Python package `airship` around it
//! (`python/airship/__init__.py`) gives the documented functions. This crate holds no physics
//! and no second implementation of anything: scenarios load and validate in `airship-scenario`
//! (the CLI's messages), a flight is [`ValidatedScenario::fly`], a study is
//! [`airship_scenario::study::Study`], and the arrays are the numbers those return.
//!
//! Arrays are built once in Rust as `Vec<f64>` and handed to NumPy with their memory
//! ([`numpy::PyArray::from_owned_array`]: NumPy owns the Rust allocation, nothing is copied);
//! the getters return the same array object each time.
//!
//! Long runs release the GIL ([`Python::detach`]) and fly on the library's rayon pool; between
//! chunks of realizations the calling thread takes the GIL back briefly to report progress
//! and to check for a signal, so Ctrl-C stops a study with `KeyboardInterrupt`.

use airship_scenario::study::{ControllerResult, RealizationSummary, StatVar, Study, StudyOptions, StudyResult};
use airship_scenario::{AnyScenario, AnyValidated, ScenarioError as CoreError, ValidatedScenario};
use airship_uq::SamplerKind;
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyKeyboardInterrupt, PyNotImplementedError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pyo3::create_exception!(
    _airship,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be used. The message is the CLI's (file, field or JSON Pointer, the \
     offending value and the allowed range); the attributes `file`, `field`, `value`, `allowed`, \
     `line` and `column` hold its parts where they apply (None otherwise)."
);

/// The Python exception of a scenario error, its parts as attributes.
fn scenario_error(py: Python<'_>, e: &CoreError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let v = err.value(py);
    let none = py.None();
    let set = |k: &str, x: Py<PyAny>| {
        let _ = v.setattr(k, x);
    };
    for k in ["file", "field", "value", "allowed", "line", "column"] {
        set(k, none.clone_ref(py));
    }
    let s = |t: &str| t.into_pyobject(py).map(|o| o.into_any().unbind()).unwrap_or_else(|_| py.None());
    match e {
        CoreError::Io { file, .. } | CoreError::TooLarge { file, .. } | CoreError::Unbuildable { file, .. } => set("file", s(file)),
        CoreError::Parse { file, line, column, field, .. } => {
            set("file", s(file));
            set("field", s(field));
            set("line", line.into_pyobject(py).map(|o| o.into_any().unbind()).unwrap_or_else(|_| py.None()));
            set("column", column.into_pyobject(py).map(|o| o.into_any().unbind()).unwrap_or_else(|_| py.None()));
        }
        CoreError::Invalid { file, field, value, allowed } => {
            set("file", s(file));
            set("field", s(field));
            set("value", s(value));
            set("allowed", s(allowed));
        }
        CoreError::BadOption { option, value, allowed } => {
            set("field", s(option));
            set("value", s(value));
            set("allowed", s(allowed));
        }
        CoreError::UnknownBuiltin(name) => set("value", s(name)),
    }
    err
}

/// Parses `{pointer: JSON text}` overrides.
fn parse_overrides(py: Python<'_>, file: &str, overrides: Vec<(String, String)>) -> PyResult<Vec<(String, serde_json::Value)>> {
    overrides
        .into_iter()
        .map(|(p, text)| match serde_json::from_str(&text) {
            Ok(v) => Ok((p, v)),
            Err(e) => Err(scenario_error(py, &CoreError::invalid(file, p, text, format!("a JSON value ({e})")))),
        })
        .collect()
}

/// The scenario named by `source` (a path or a built-in's name) or given as JSON `text`
/// (reported as `file`), with `overrides` written in, validated.
fn resolve(
    py: Python<'_>,
    source: Option<&str>,
    text: Option<&str>,
    file: &str,
    overrides: Vec<(String, String)>,
) -> PyResult<AnyValidated> {
    let (any, file) = match (source, text) {
        (Some(src), _) => AnyScenario::load(src).map_err(|e| scenario_error(py, &e))?,
        (None, Some(t)) => (AnyScenario::from_json(file, t).map_err(|e| scenario_error(py, &e))?, file.to_string()),
        (None, None) => return Err(PyValueError::new_err("a scenario is needed: a built-in's name, a path or a dict")),
    };
    if overrides.is_empty() {
        return Ok(any);
    }
    let ov = parse_overrides(py, &file, overrides)?;
    AnyScenario::with_overrides(&any, &file, &ov).map_err(|e| scenario_error(py, &e))
}

/// An airship scenario, or a clear refusal of a VTOL one for `what`.
fn airship_only(any: AnyValidated, what: &str) -> PyResult<ValidatedScenario> {
    match any {
        AnyValidated::Airship(s) => Ok(*s),
        AnyValidated::Vtol(v) => Err(PyNotImplementedError::new_err(format!(
            "{}: a VTOL scenario: {what} from Python takes airship scenarios; fly it with the CLI (`airship simulate`)",
            v.name
        ))),
    }
}

/// `json.loads(text)`.
fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// JSON text of a serializable value (the library's plain structs always serialize).
fn to_json<T: serde::Serialize>(x: &T) -> PyResult<String> {
    serde_json::to_string(x).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `rows x cols` values, row-major, handed to NumPy without a copy.
fn matrix<'py>(py: Python<'py>, rows: usize, cols: usize, v: Vec<f64>) -> Py<PyArray2<f64>> {
    // the length is rows * cols by construction in every caller
    let a = Array2::from_shape_vec((rows, cols), v).unwrap_or_else(|_| Array2::zeros((rows, cols)));
    PyArray2::from_owned_array(py, a).unbind()
}

/// A vector handed to NumPy without a copy.
fn vector<'py>(py: Python<'py>, v: Vec<f64>) -> Py<PyArray1<f64>> {
    PyArray1::from_owned_array(py, Array1::from_vec(v)).unbind()
}

/// `load(source, overrides)`: the canonical JSON text (every field, defaults filled in) of a
/// scenario file or built-in, and the name its errors use.
#[pyfunction]
#[pyo3(signature = (source, overrides = Vec::new()))]
fn load(py: Python<'_>, source: &str, overrides: Vec<(String, String)>) -> PyResult<(String, String)> {
    let any = resolve(py, Some(source), None, "", overrides)?;
    let file = AnyScenario::load(source).map(|(_, f)| f).unwrap_or_else(|_| source.to_string());
    Ok((any.canonical_json().to_string(), file))
}

/// `validate(text, file, overrides)`: the canonical JSON text of the scenario `text`, or
/// `ScenarioError`.
#[pyfunction]
#[pyo3(signature = (text, file = "<dict>", overrides = Vec::new()))]
fn validate(py: Python<'_>, text: &str, file: &str, overrides: Vec<(String, String)>) -> PyResult<String> {
    Ok(resolve(py, None, Some(text), file, overrides)?.canonical_json().to_string())
}

/// `list_builtins()`: the built-in scenarios' names.
#[pyfunction]
fn list_builtins() -> Vec<&'static str> {
    airship_scenario::builtin::BUILTINS.iter().map(|(n, _)| *n).collect()
}

/// One flight: every column of `timeseries.csv` as NumPy arrays, its summary and its
/// requirements' verdicts.
#[pyclass(module = "airship._airship", frozen)]
struct Flight {
    /// Output times, s, shape (n,).
    #[pyo3(get)]
    t_s: Py<PyArray1<f64>>,
    /// Position in G (the inertial frame, z up), m, shape (n, 3).
    #[pyo3(get)]
    position_m: Py<PyArray2<f64>>,
    /// Velocity in G, m/s, shape (n, 3).
    #[pyo3(get)]
    velocity_m_s: Py<PyArray2<f64>>,
    /// Reference position in G, m, shape (n, 3) (NaN in open loop).
    #[pyo3(get)]
    reference_m: Py<PyArray2<f64>>,
    /// Euler 1-2-3 angles (roll, pitch, yaw) of D, rad, shape (n, 3).
    #[pyo3(get)]
    attitude_rad: Py<PyArray2<f64>>,
    /// The controller's attitude error, rad, shape (n, 3) (NaN in open loop).
    #[pyo3(get)]
    attitude_error_rad: Py<PyArray2<f64>>,
    /// Thrust command, N, shape (n,) (NaN in open loop).
    #[pyo3(get)]
    thrust_cmd_n: Py<PyArray1<f64>>,
    /// Torque command in body axes, N m, shape (n, 3) (NaN in open loop).
    #[pyo3(get)]
    torque_cmd_nm: Py<PyArray2<f64>>,
    /// Buoyancy, N, shape (n,).
    #[pyo3(get)]
    lift_n: Py<PyArray1<f64>>,
    /// Rotor speeds, rad/s, rotor 1 first, shape (n, 6).
    #[pyo3(get)]
    rotor_speeds_rad_s: Py<PyArray2<f64>>,
    /// Wind held over each control period in G, m/s, shape (n, 3).
    #[pyo3(get)]
    wind_m_s: Py<PyArray2<f64>>,
    /// The columns of `timeseries.csv`, in order.
    #[pyo3(get)]
    columns: Vec<&'static str>,
    rows: Vec<[f64; 24]>,
    summary_json: String,
    requirements_json: String,
    failed: Vec<String>,
    outcome: String,
}

#[pymethods]
impl Flight {
    /// The flight's summary: the `summary.json` of `airship simulate` (outcome, steps, ramps,
    /// saturation counts, requirements, the scenario's name and hash).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.summary_json)
    }

    /// Every requirement judged on this flight: a list of dicts (name, metric, value, bound,
    /// threshold, margin, verdict).
    #[getter]
    fn requirements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.requirements_json)
    }

    /// True when every requirement passed.
    #[getter]
    fn passed(&self) -> bool {
        self.failed.is_empty()
    }

    /// The names of the requirements that failed.
    #[getter]
    fn failed(&self) -> Vec<String> {
        self.failed.clone()
    }

    /// How the run ended: `completed`, or the divergence with its time and reason.
    #[getter]
    fn outcome(&self) -> &str {
        &self.outcome
    }

    /// The columns of `timeseries.csv` as a dict of 1-D arrays (NaN where the CSV has an empty field).
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, name) in self.columns.iter().enumerate() {
            d.set_item(name, vector(py, self.rows.iter().map(|r| r[k]).collect()))?;
        }
        Ok(d)
    }

    /// The flight as a pandas DataFrame with the columns of `timeseries.csv` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = import_optional(py, "pandas", "Flight.to_pandas()")?;
        pd.call_method1("DataFrame", (self.table(py)?,))
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<airship.Flight: {} samples, {}, requirements {}>",
            self.rows.len(),
            self.outcome,
            if self.passed() { "passed" } else { "FAILED" }
        )
    }
}

/// `py.import(name)`, or an ImportError that names the package and what needs it.
fn import_optional<'py>(py: Python<'py>, name: &str, what: &str) -> PyResult<Bound<'py, PyModule>> {
    py.import(name)
        .map_err(|_| pyo3::exceptions::PyImportError::new_err(format!("{what} needs {name}, which is not installed: pip install {name}")))
}

/// `simulate(source, text, file, overrides)`: flies the scenario once, as `airship simulate`.
#[pyfunction]
#[pyo3(signature = (source = None, text = None, file = "<dict>", overrides = Vec::new()))]
fn simulate(py: Python<'_>, source: Option<&str>, text: Option<&str>, file: &str, overrides: Vec<(String, String)>) -> PyResult<Flight> {
    let scenario = airship_only(resolve(py, source, text, file, overrides)?, "simulate")?;
    let flight = py.detach(|| scenario.fly()).map_err(|e| scenario_error(py, &e))?;
    let rows: Vec<[f64; 24]> = flight.samples.iter().map(|s| s.row().map(|x| x.unwrap_or(f64::NAN))).collect();
    let n = rows.len();
    let cols = |range: std::ops::Range<usize>| -> Py<PyArray2<f64>> {
        let w = range.len();
        matrix(py, n, w, rows.iter().flat_map(|r| r[range.clone()].iter().copied()).collect())
    };
    let col = |k: usize| vector(py, rows.iter().map(|r| r[k]).collect());
    let velocity: Vec<f64> = flight.samples.iter().flat_map(|s| [s.velocity_g.x, s.velocity_g.y, s.velocity_g.z]).collect();
    let wind: Vec<f64> = flight.samples.iter().flat_map(|s| [s.wind_g.x, s.wind_g.y, s.wind_g.z]).collect();
    let mut doc = serde_json::to_value(&flight.summary).map_err(|e| PyValueError::new_err(e.to_string()))?;
    doc["scenario"] = scenario.name.clone().into();
    doc["scenario_sha256"] = scenario.hash().into();
    doc["requirements"] = serde_json::to_value(&flight.requirements).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let outcome = match flight.report.outcome {
        airship_sim::RunOutcome::Completed => "completed".to_string(),
        airship_sim::RunOutcome::Diverged { t_s, reason } => format!("diverged at t = {t_s} s ({reason})"),
    };
    Ok(Flight {
        t_s: col(0),
        position_m: cols(1..4),
        velocity_m_s: matrix(py, n, 3, velocity),
        reference_m: cols(4..7),
        attitude_rad: cols(7..10),
        attitude_error_rad: cols(10..13),
        thrust_cmd_n: col(13),
        torque_cmd_nm: cols(14..17),
        lift_n: col(17),
        rotor_speeds_rad_s: cols(18..24),
        wind_m_s: matrix(py, n, 3, wind),
        columns: airship_sim::Sample::COLUMNS.to_vec(),
        failed: flight.failed().map(|v| v.name.clone()).collect(),
        summary_json: doc.to_string(),
        requirements_json: to_json(&flight.requirements)?,
        rows,
        outcome,
    })
}

/// One controller's per-time statistics, computed once.
struct Stats {
    mean: Py<PyArray2<f64>>,
    std: Py<PyArray2<f64>>,
    min: Py<PyArray2<f64>>,
    max: Py<PyArray2<f64>>,
}

impl Stats {
    fn of(py: Python<'_>, c: &ControllerResult) -> Self {
        let (nt, nv) = c.stats.shape();
        let grid = |f: &dyn Fn(usize, usize) -> f64| -> Py<PyArray2<f64>> {
            matrix(py, nt, nv, (0..nt).flat_map(|t| (0..nv).map(move |v| (t, v))).map(|(t, v)| f(t, v)).collect())
        };
        Stats {
            mean: grid(&|t, v| c.stats.moments(t, v).mean()),
            std: grid(&|t, v| c.stats.moments(t, v).std()),
            min: grid(&|t, v| c.stats.moments(t, v).min),
            max: grid(&|t, v| c.stats.moments(t, v).max),
        }
    }
}

/// A study's results: per-time statistics as arrays (time x variable), per-realization samples
/// as columns, and the trajectories of the realizations asked for.
#[pyclass(module = "airship._airship", frozen)]
struct StudyResults {
    /// Output times, s, shape (n_t,).
    #[pyo3(get)]
    times_s: Py<PyArray1<f64>>,
    /// The statistics' variables (the columns of each array), in order.
    #[pyo3(get)]
    variables: Vec<&'static str>,
    /// The controllers compared (the first is the scenario's driver).
    #[pyo3(get)]
    controllers: Vec<String>,
    /// The seed used.
    #[pyo3(get)]
    seed: u64,
    /// The design: `mc`, `lhs`, `sobol` or `file`.
    #[pyo3(get)]
    sampler: String,
    /// Realizations in the study.
    #[pyo3(get)]
    n: usize,
    /// The uq.uncertain inputs' names (the samples' input columns).
    #[pyo3(get)]
    input_names: Vec<String>,
    /// Requirement names (each has a value and a margin column in the samples).
    #[pyo3(get)]
    requirement_names: Vec<String>,
    requirement_columns: Vec<(String, String)>,
    /// Seconds the realizations took to fly and fold (the span `summary.json`'s `wall_time_s`
    /// measures in the CLI).
    #[pyo3(get)]
    wall_time_s: f64,
    result: StudyResult,
    stats: Vec<Stats>,
    kept: Vec<(usize, Vec<Py<PyArray2<f64>>>)>,
}

impl StudyResults {
    fn controller(&self, name: Option<&str>) -> PyResult<usize> {
        match name {
            None => Ok(0),
            Some(n) => self
                .controllers
                .iter()
                .position(|c| c == n)
                .ok_or_else(|| PyValueError::new_err(format!("no controller '{n}' in this study: {}", self.controllers.join(", ")))),
        }
    }
}

#[pymethods]
impl StudyResults {
    /// Per-time mean of every variable, shape (n_t, n_vars), for `controller` (default: the first).
    #[pyo3(signature = (controller = None))]
    fn mean(&self, py: Python<'_>, controller: Option<&str>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.stats[self.controller(controller)?].mean.clone_ref(py))
    }

    /// Per-time standard deviation (n - 1), shape (n_t, n_vars).
    #[pyo3(signature = (controller = None))]
    fn std(&self, py: Python<'_>, controller: Option<&str>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.stats[self.controller(controller)?].std.clone_ref(py))
    }

    /// Per-time minimum, shape (n_t, n_vars).
    #[pyo3(signature = (controller = None))]
    fn min(&self, py: Python<'_>, controller: Option<&str>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.stats[self.controller(controller)?].min.clone_ref(py))
    }

    /// Per-time maximum, shape (n_t, n_vars).
    #[pyo3(signature = (controller = None))]
    fn max(&self, py: Python<'_>, controller: Option<&str>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.stats[self.controller(controller)?].max.clone_ref(py))
    }

    /// Per-time quantiles at `levels` (each in [0, 1]), shape (len(levels), n_t, n_vars): the
    /// study's quantile method (exact, or the sketch past its memory budget, as in `stats.csv`).
    #[pyo3(signature = (levels, controller = None))]
    fn quantiles(&self, py: Python<'_>, levels: Vec<f64>, controller: Option<&str>) -> PyResult<Py<PyAny>> {
        if let Some(q) = levels.iter().find(|q| !(0.0..=1.0).contains(*q)) {
            return Err(PyValueError::new_err(format!("quantile level {q}: out of range: 0..=1")));
        }
        let c = &self.result.controllers[self.controller(controller)?];
        let (nt, nv) = c.stats.shape();
        let table = py.detach(|| c.stats.quantile_table(&levels));
        // table[(t * nv + v) * nq + k] -> [k][t][v]
        let nq = levels.len();
        let mut out = vec![0.0; nq * nt * nv];
        for t in 0..nt {
            for v in 0..nv {
                for k in 0..nq {
                    out[(k * nt + t) * nv + v] = table[(t * nv + v) * nq + k];
                }
            }
        }
        let a = numpy::ndarray::Array3::from_shape_vec((nq, nt, nv), out).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(numpy::PyArray3::from_owned_array(py, a).into_any().unbind())
    }

    /// The per-realization samples of `controller` as a dict of columns (those of `samples.csv`):
    /// `realization`, the atmosphere, `status` (text), the flight's metrics, each uq.uncertain
    /// input, then each requirement's metric and margin (`NAME_METRIC`, `NAME_margin_UNIT`; for
    /// the default requirements too, which `samples.csv` leaves out).
    #[pyo3(signature = (controller = None))]
    fn samples<'py>(&self, py: Python<'py>, controller: Option<&str>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.result.controllers[self.controller(controller)?];
        let s = &c.summaries;
        let d = PyDict::new(py);
        let column = |f: &dyn Fn(&RealizationSummary) -> f64| vector(py, s.iter().map(f).collect());
        d.set_item("realization", numpy::PyArray1::from_vec(py, s.iter().map(|r| r.index as u64).collect()))?;
        for (k, name) in RealizationSummary::CONDITION_COLUMNS.iter().enumerate() {
            d.set_item(name, column(&|r| r.conditions()[k]))?;
        }
        d.set_item("status", PyList::new(py, s.iter().map(|r| r.status.to_string()))?)?;
        for (k, name) in RealizationSummary::METRIC_COLUMNS.iter().enumerate() {
            d.set_item(name, column(&|r| r.metrics()[k]))?;
        }
        for (k, name) in self.input_names.iter().enumerate() {
            d.set_item(name, column(&|r| r.inputs.get(k).copied().unwrap_or(f64::NAN)))?;
        }
        for (k, (value, margin)) in self.requirement_columns.iter().enumerate() {
            d.set_item(value, column(&|r| r.requirements.get(k).map_or(f64::NAN, |v| v.value)))?;
            d.set_item(margin, column(&|r| r.requirements.get(k).map_or(f64::NAN, |v| v.margin)))?;
        }
        Ok(d)
    }

    /// The recorded variables (`variables`) of realization `index` over time, shape (n_t, n_vars),
    /// for `controller`: only for the realizations given to `uq(keep=...)`.
    #[pyo3(signature = (index, controller = None))]
    fn trajectory(&self, py: Python<'_>, index: usize, controller: Option<&str>) -> PyResult<Py<PyArray2<f64>>> {
        let c = self.controller(controller)?;
        let kept: Vec<String> = self.kept.iter().map(|(i, _)| i.to_string()).collect();
        self.kept.iter().find(|(i, _)| *i == index).map(|(_, a)| a[c].clone_ref(py)).ok_or_else(|| {
            PyValueError::new_err(format!(
                "realization {index} was not kept: pass keep=[{index}] to airship.uq (kept: [{}])",
                kept.join(", ")
            ))
        })
    }

    /// The realizations whose trajectories were kept.
    #[getter]
    fn kept(&self) -> Vec<usize> {
        self.kept.iter().map(|(i, _)| *i).collect()
    }

    /// Realizations completed (all of them unless the study was stopped).
    #[getter]
    fn completed(&self) -> usize {
        self.result.completed
    }

    /// Realizations of `controller` in the statistics (not failed).
    #[pyo3(signature = (controller = None))]
    fn ok_count(&self, controller: Option<&str>) -> PyResult<usize> {
        Ok(self.result.controllers[self.controller(controller)?].summaries.iter().filter(|r| r.ok()).count())
    }

    fn __repr__(&self) -> String {
        format!(
            "<airship.Study: {} realizations ({}), seed {}, controllers {}>",
            self.n,
            self.sampler,
            self.seed,
            self.controllers.join(", ")
        )
    }
}

/// `uq(source, text, file, overrides, samples, seed, sampler, threads, lanes, keep, progress)`:
/// the scenario's Monte Carlo (or LHS, Sobol') study. `progress(done, total)`, if given, is
/// called after each chunk of realizations; Ctrl-C (a signal) stops the study between chunks
/// and raises KeyboardInterrupt.
/// Most bytes of kept trajectories one study holds (`uq(keep=...)`).
const MAX_KEPT_BYTES: usize = 4 << 30;

#[pyfunction]
#[pyo3(signature = (source = None, text = None, file = "<dict>", overrides = Vec::new(), samples = None, seed = None, sampler = None, threads = 0, lanes = None, keep = Vec::new(), progress = None))]
fn uq(
    py: Python<'_>,
    source: Option<&str>,
    text: Option<&str>,
    file: &str,
    overrides: Vec<(String, String)>,
    samples: Option<usize>,
    seed: Option<u64>,
    sampler: Option<&str>,
    threads: usize,
    lanes: Option<usize>,
    keep: Vec<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<StudyResults> {
    let scenario = airship_only(resolve(py, source, text, file, overrides)?, "uq")?;
    let sampler = match sampler {
        None => None,
        Some("mc") => Some(SamplerKind::Mc),
        Some("lhs") => Some(SamplerKind::Lhs),
        Some("sobol") => Some(SamplerKind::Sobol),
        Some(other) => return Err(PyValueError::new_err(format!("sampler '{other}': one of 'mc', 'lhs', 'sobol'"))),
    };
    let opts = StudyOptions { samples, seed, sampler, threads, lanes, ..StudyOptions::default() };
    let study = Study::new(&scenario, &opts).map_err(|e| scenario_error(py, &e))?;
    if let Some(&i) = keep.iter().find(|&&i| i >= study.len()) {
        return Err(PyValueError::new_err(format!("keep: realization {i}: out of range: 0..{} (the study's realizations)", study.len())));
    }
    // every kept trajectory is flown again and held: (times x variables) doubles per controller
    let per_trajectory = scenario.sim_config().n_samples() * StatVar::COUNT * 8 * study.controller_names().len();
    if keep.len().saturating_mul(per_trajectory) > MAX_KEPT_BYTES {
        return Err(PyValueError::new_err(format!(
            "keep: {} trajectories of {per_trajectory} bytes each are more than the {} GiB one study may hold: keep at most {}",
            keep.len(),
            MAX_KEPT_BYTES >> 30,
            MAX_KEPT_BYTES / per_trajectory
        )));
    }
    let mut seen = std::collections::HashSet::with_capacity(keep.len());
    if let Some((k, &i)) = keep.iter().enumerate().find(|(_, i)| !seen.insert(**i)) {
        return Err(PyValueError::new_err(format!("keep[{k}]: realization {i} is listed twice")));
    }
    let interrupted = std::sync::Mutex::new(None::<PyErr>);
    let start = std::time::Instant::now();
    let result = py.detach(|| {
        study.run_with_checkpoints(
            None,
            |done, total| {
                if let Some(cb) = &progress {
                    Python::attach(|py| {
                        if let Err(e) = cb.call1(py, (done, total)) {
                            // a failing callback stops the study with its error
                            interrupted.lock().map(|mut g| *g = Some(e)).ok();
                        }
                    });
                }
            },
            || {
                if interrupted.lock().map(|g| g.is_some()).unwrap_or(true) {
                    return true;
                }
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => false,
                    Err(e) => {
                        interrupted.lock().map(|mut g| *g = Some(e)).ok();
                        true
                    }
                })
            },
            |_| {},
        )
    });
    let wall_time_s = start.elapsed().as_secs_f64();
    if let Some(e) = interrupted.into_inner().ok().flatten() {
        return Err(e);
    }
    if result.completed < result.requested {
        return Err(PyKeyboardInterrupt::new_err(format!(
            "the study stopped after {} of {} realizations",
            result.completed, result.requested
        )));
    }
    let nv = StatVar::COUNT;
    let nt = result.times.len();
    let kept_runs: Vec<(usize, Vec<Vec<f64>>)> =
        py.detach(|| keep.iter().map(|&i| (i, study.realize(&study.input(i)).into_iter().map(|(_, rec)| rec).collect())).collect());
    let kept = kept_runs
        .into_iter()
        .map(|(i, recs)| {
            let arrays = recs
                .into_iter()
                .map(|rec| if rec.len() == nt * nv { matrix(py, nt, nv, rec) } else { matrix(py, 0, nv, Vec::new()) })
                .collect();
            (i, arrays)
        })
        .collect();
    let stats = result.controllers.iter().map(|c| Stats::of(py, c)).collect();
    let table = study.input_table();
    Ok(StudyResults {
        times_s: vector(py, result.times.clone()),
        variables: StatVar::ALL.iter().map(|v| v.name()).collect(),
        controllers: result.controllers.iter().map(|c| c.name.clone()).collect(),
        seed: study.seed(),
        sampler: study.sampler().to_string(),
        n: study.len(),
        input_names: table.iter().filter(|i| i.field.starts_with("uq.uncertain")).map(|i| i.name.clone()).collect(),
        requirement_names: scenario.requirements().iter().map(|r| r.name.clone()).collect(),
        requirement_columns: scenario.requirements().iter().map(|r| (r.value_column(), r.margin_column())).collect(),
        wall_time_s,
        result,
        stats,
        kept,
    })
}

/// The extension module `airship._airship`.
#[pymodule]
fn _airship(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(list_builtins, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(uq, m)?)?;
    m.add_class::<Flight>()?;
    m.add_class::<StudyResults>()?;
    Ok(())
}
