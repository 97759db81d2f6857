//! Where a study's realizations come from: drawn from the design and the priors, or given
//! as rows (the `--samples-from` CSV).

use super::RealizationInput;
use crate::spec::UncertainInput;
use airship_uq::Design;

/// One realization given by hand: `(temperature_k, pressure_pa, Some((wind speed m/s, wind direction deg)))`.
pub type SampleRow = (f64, f64, Option<(f64, f64)>);

/// Parses realizations (the `--samples-from` file, named `file` in errors) from CSV with columns
/// `temperature_K` and `pressure_Pa` (and, if both present, `wind_speed_m_s` and
/// `wind_direction_deg`); other columns are ignored, a column named twice is refused, every value
/// must be a finite number (temperature and pressure > 0), and at least one row is needed. A
/// `samples.csv` of any version of this tool qualifies.
pub fn parse_samples_csv(file: &str, bytes: &[u8]) -> Result<Vec<SampleRow>, String> {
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
        out.push((get(ti, "temperature_K", true)?, get(pi, "pressure_Pa", true)?, w));
    }
    if out.is_empty() {
        return Err(format!("{file}: no rows: at least one realization is needed"));
    }
    Ok(out)
}

/// Where the realizations' inputs come from.
pub(crate) enum InputSource {
    /// Drawn from the design and the priors; the rest from `base` (temperature K, pressure Pa,
    /// (wind speed m/s, wind direction deg)).
    Design { design: Design, priors: crate::Priors, base: (f64, f64, (f64, f64)) },
    /// Given rows; the wind, when a row has none, from `wind_nominal`.
    List { rows: Vec<SampleRow>, wind_nominal: (f64, f64) },
}

impl InputSource {
    pub(crate) fn len(&self) -> usize {
        match self {
            InputSource::Design { design, .. } => design.len(),
            InputSource::List { rows, .. } => rows.len(),
        }
    }
    pub(crate) fn input(&self, index: usize) -> RealizationInput {
        match self {
            InputSource::List { rows, wind_nominal } => {
                let (t, p, w) = rows[index];
                let (wind_speed_m_s, wind_direction_deg) = w.unwrap_or(*wind_nominal);
                RealizationInput { index, temperature_k: t, pressure_pa: p, wind_speed_m_s, wind_direction_deg }
            }
            InputSource::Design { design, priors, base } => {
                let mut u = [0.0; 4];
                let u = &mut u[..priors.len()];
                design.point(index, u);
                let (mut t, mut p, (mut ws, mut wd)) = *base;
                for ((input, prior), &ui) in priors.iter().zip(u.iter()) {
                    let x = prior.inverse_cdf(ui);
                    match input {
                        UncertainInput::TemperatureK => t = x,
                        UncertainInput::PressurePa => p = x,
                        UncertainInput::WindSpeedMS => ws = x,
                        UncertainInput::WindDirectionDeg => wd = x,
                    }
                }
                RealizationInput { index, temperature_k: t, pressure_pa: p, wind_speed_m_s: ws, wind_direction_deg: wd }
            }
        }
    }
}
