//! Where a study's realizations come from: drawn from the design and the joint prior, or given
//! as rows (the `--samples-from` CSV).

use super::RealizationInput;
use crate::spec::{LEGACY_POINTERS, Perturbs, UncertainInput};
use crate::validated::Priors;
use airship_uq::Design;

/// One realization given by hand: the paper's columns and the values of the scenario's other
/// uncertain inputs (`uq.uncertain`, in order).
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// Ambient temperature, K.
    pub temperature_k: f64,
    /// Ambient pressure, Pa.
    pub pressure_pa: f64,
    /// Mean wind speed m/s and direction deg, if the file has both columns.
    pub wind: Option<(f64, f64)>,
    /// The values of the named inputs, in the order of the names given to [`parse_samples_csv`].
    pub values: Vec<f64>,
}

/// Parses realizations (the `--samples-from` file, named `file` in errors) from CSV with columns
/// `temperature_K` and `pressure_Pa` (and, if both present, `wind_speed_m_s` and
/// `wind_direction_deg`), and one column for each of `names` (the scenario's `uq.uncertain`
/// inputs, which `samples.csv` writes under these names); other columns are ignored, a column
/// named twice is refused, every value must be a finite number (temperature and pressure > 0),
/// and at least one row is needed. A `samples.csv` of any version of this tool qualifies.
pub fn parse_samples_csv(file: &str, bytes: &[u8], names: &[String]) -> Result<Vec<SampleRow>, String> {
    let mut rdr = csv::Reader::from_reader(bytes);
    let headers = rdr.headers().map_err(|e| format!("{file}: {e}"))?.clone();
    for (i, h) in headers.iter().enumerate() {
        if let Some(j) = headers.iter().take(i).position(|g| g.trim() == h.trim()) {
            return Err(format!(
                "{file}: column '{}' appears twice (columns {} and {}): each column must be named once",
                h.trim(),
                j + 1,
                i + 1
            ));
        }
    }
    let find = |name: &str| headers.iter().position(|h| h.trim() == name);
    let col =
        |name: &str| find(name).ok_or_else(|| format!("{file}: no column '{name}' (the header must name temperature_K and pressure_Pa)"));
    let (ti, pi) = (col("temperature_K")?, col("pressure_Pa")?);
    let wind = find("wind_speed_m_s").zip(find("wind_direction_deg"));
    let named: Vec<usize> = names
        .iter()
        .map(|n| {
            find(n).ok_or_else(|| format!("{file}: no column '{n}': the scenario makes it uncertain, so each row must give its value"))
        })
        .collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("{file}: {e}"))?;
        let line = row + 2;
        let get = |i: usize, name: &str, positive: bool| -> Result<f64, String> {
            let txt = rec.get(i).unwrap_or("").trim();
            let v: f64 = txt.parse().map_err(|_| format!("{file}:{line}: {name} = '{txt}' is not a number"))?;
            if !(v.is_finite() && (!positive || v > 0.0)) {
                return Err(format!("{file}:{line}: {name} = {v}: out of range: a finite number{}", if positive { " > 0" } else { "" }));
            }
            Ok(v)
        };
        let w = match wind {
            Some((si, di)) => Some((get(si, "wind_speed_m_s", false)?, get(di, "wind_direction_deg", false)?)),
            None => None,
        };
        let values = named.iter().zip(names).map(|(&i, n)| get(i, n, false)).collect::<Result<_, _>>()?;
        out.push(SampleRow { temperature_k: get(ti, "temperature_K", true)?, pressure_pa: get(pi, "pressure_Pa", true)?, wind: w, values });
    }
    if out.is_empty() {
        return Err(format!("{file}: no rows: at least one realization is needed"));
    }
    Ok(out)
}

/// Where the realizations' inputs come from.
pub(crate) enum InputSource {
    /// Drawn from the design and the joint prior.
    Design { design: Design, priors: Priors },
    /// Given rows, for the inputs `table` (temperature, pressure, the wind if the scenario has
    /// one, then the scenario's `uq.uncertain` inputs); a row without wind flies the scenario's
    /// `wind_nominal` (mean speed m/s, direction deg).
    List { rows: Vec<SampleRow>, table: Vec<UncertainInput>, wind_nominal: Option<(f64, f64)> },
}

/// The inputs a row of a `--samples-from` file sets: temperature and pressure always, the wind
/// when the scenario has one, then the scenario's `uq.uncertain` inputs.
pub(crate) fn list_table(priors: &Priors, wind: bool) -> Vec<UncertainInput> {
    let legacy = |k: usize| UncertainInput {
        pointer: LEGACY_POINTERS[k].1.to_string(),
        name: LEGACY_POINTERS[k].0.to_string(),
        perturbs: Perturbs::Plant,
        field: format!("uq.inputs.{}", LEGACY_POINTERS[k].0),
    };
    let mut t: Vec<UncertainInput> = (0..if wind { 4 } else { 2 }).map(legacy).collect();
    t.extend(priors.inputs.iter().filter(|i| !i.field.starts_with("uq.inputs")).cloned());
    t
}

impl InputSource {
    pub(crate) fn len(&self) -> usize {
        match self {
            InputSource::Design { design, .. } => design.len(),
            InputSource::List { rows, .. } => rows.len(),
        }
    }
    /// The inputs the values of a realization are for.
    pub(crate) fn table(&self) -> &[UncertainInput] {
        match self {
            InputSource::Design { priors, .. } => &priors.inputs,
            InputSource::List { table, .. } => table,
        }
    }
    pub(crate) fn input(&self, index: usize) -> RealizationInput {
        match self {
            InputSource::List { rows, wind_nominal, .. } => {
                let r = &rows[index];
                let mut values = vec![r.temperature_k, r.pressure_pa];
                if let Some((s, d)) = r.wind.or(*wind_nominal) {
                    values.extend([s, d]);
                }
                values.extend(&r.values);
                RealizationInput { index, values }
            }
            InputSource::Design { design, priors } => {
                let mut u = vec![0.0; priors.len()];
                design.point(index, &mut u);
                priors.joint.values_at(&mut u);
                RealizationInput { index, values: u }
            }
        }
    }
}
