//! Shard files: a part of a study (a contiguous range of realizations) that can be
//! merged with the others into exactly the outputs of a single run.
//!
//! Layout: the magic line `AIRSHIP-SHARD-1\n`, a little-endian u64 header length, the
//! header (JSON: the manifest, including the whole scenario), then per controller the
//! per-realization summaries and the mergeable statistics (binary, bit-exact).

use airship_scenario::Scenario;
use airship_scenario::study::{ControllerResult, RealizationSummary, StudyResult};
use airship_uq::TimeSeriesStats;
use airship_uq::codec::{Reader, Writer};
use serde_json::{Value, json};
use std::path::Path;

const MAGIC: &[u8] = b"AIRSHIP-SHARD-1\n";

/// What identifies a study: two shards merge only if their manifests agree.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// Tool version and git revision.
    pub version: String,
    /// Scenario (canonical JSON, after defaults and overrides).
    pub scenario: Value,
    /// SHA-256 of the scenario.
    pub scenario_sha256: String,
    /// Seed.
    pub seed: u64,
    /// Design.
    pub sampler: String,
    /// Random-stream algorithm.
    pub rng: String,
    /// SHA-256 of the `--samples-from` file's realizations, if any.
    pub samples_from_sha256: Option<String>,
    /// Realizations in the whole study.
    pub n_total: usize,
    /// Quantile mode.
    pub quantile_mode: String,
    /// Controllers, primary first.
    pub controllers: Vec<String>,
}

impl Manifest {
    fn to_json(&self) -> Value {
        json!({
            "format": "airship-shard/1", "version": self.version, "scenario": self.scenario, "scenario_sha256": self.scenario_sha256,
            "seed": self.seed, "sampler": self.sampler, "rng": self.rng, "samples_from_sha256": self.samples_from_sha256,
            "n_total": self.n_total, "quantile_mode": self.quantile_mode, "controllers": self.controllers,
        })
    }
    fn from_json(v: &Value) -> Option<Manifest> {
        Some(Manifest {
            version: v["version"].as_str()?.to_string(),
            scenario: v["scenario"].clone(),
            scenario_sha256: v["scenario_sha256"].as_str()?.to_string(),
            seed: v["seed"].as_u64()?,
            sampler: v["sampler"].as_str()?.to_string(),
            rng: v["rng"].as_str()?.to_string(),
            samples_from_sha256: v["samples_from_sha256"].as_str().map(str::to_string),
            n_total: v["n_total"].as_u64()? as usize,
            quantile_mode: v["quantile_mode"].as_str()?.to_string(),
            controllers: v["controllers"].as_array()?.iter().map(|c| c.as_str().map(str::to_string)).collect::<Option<_>>()?,
        })
    }
    /// The differences from `other`, field by field.
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let (a, b) = (self.to_json(), other.to_json());
        let mut d = Vec::new();
        for k in ["version", "scenario_sha256", "seed", "sampler", "rng", "samples_from_sha256", "n_total", "quantile_mode", "controllers"]
        {
            if a[k] != b[k] {
                d.push(format!("{k}: {} vs {}", a[k], b[k]));
            }
        }
        d
    }
    /// The scenario it describes.
    pub fn scenario(&self) -> Result<Scenario, String> {
        Scenario::from_json("<shard manifest>", &self.scenario.to_string()).map_err(|e| e.to_string())
    }
}

fn encode_summary(w: &mut Writer, s: &RealizationSummary) {
    w.u64(s.index as u64);
    for x in [s.temperature_k, s.pressure_pa, s.rho_air, s.rho_he, s.wind_speed_m_s, s.wind_direction_deg] {
        w.f64(x);
    }
    w.u64(s.status.len() as u64);
    w.bytes(s.status.as_bytes());
    for x in s.final_position_m {
        w.f64(x);
    }
    let metrics =
        [s.int_position_sq, s.int_attitude_sq, s.rms_tracking_error_m, s.max_tracking_error_m, s.max_inclination_deg, s.max_thrust_cmd_n];
    for x in metrics.into_iter().chain([s.max_error_last_quarter_m]).chain(s.saturation_fraction) {
        w.f64(x);
    }
}

fn decode_summary(r: &mut Reader) -> Result<RealizationSummary, String> {
    let e = |e: airship_uq::UqError| e.to_string();
    let index = r.u64().map_err(e)? as usize;
    let mut f = [0.0; 6];
    for x in f.iter_mut() {
        *x = r.f64().map_err(e)?;
    }
    let n = r.len(1).map_err(e)?;
    let status = String::from_utf8(r.bytes(n).map_err(e)?.to_vec()).map_err(|_| "status is not UTF-8".to_string())?;
    let mut p = [0.0; 3];
    for x in p.iter_mut() {
        *x = r.f64().map_err(e)?;
    }
    let mut m = [0.0; 10];
    for x in m.iter_mut() {
        *x = r.f64().map_err(e)?;
    }
    Ok(RealizationSummary {
        index,
        temperature_k: f[0],
        pressure_pa: f[1],
        rho_air: f[2],
        rho_he: f[3],
        wind_speed_m_s: f[4],
        wind_direction_deg: f[5],
        status,
        final_position_m: p,
        int_position_sq: m[0],
        int_attitude_sq: m[1],
        rms_tracking_error_m: m[2],
        max_tracking_error_m: m[3],
        max_inclination_deg: m[4],
        max_thrust_cmd_n: m[5],
        max_error_last_quarter_m: m[6],
        saturation_fraction: [m[7], m[8], m[9]],
    })
}

/// Writes a shard file.
pub fn write(path: &Path, manifest: &Manifest, res: &StudyResult, wall_time_s: f64) -> Result<(), String> {
    let mut header = manifest.to_json();
    header["start"] = res.start.into();
    header["end"] = (res.start + res.completed).into();
    header["times"] = res.times.clone().into();
    header["wall_time_s"] = wall_time_s.into();
    let h = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
    let mut w = Writer::default();
    w.bytes(MAGIC);
    w.u64(h.len() as u64);
    w.bytes(&h);
    for c in &res.controllers {
        w.u64(c.summaries.len() as u64);
        c.summaries.iter().for_each(|s| encode_summary(&mut w, s));
        c.stats.encode(&mut w);
    }
    let tmp = path.with_extension("shard.partial");
    std::fs::write(&tmp, &w.buf).map_err(|e| format!("{}: cannot write: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// A shard read back: its manifest, its results, its wall time.
pub struct Shard {
    /// Manifest.
    pub manifest: Manifest,
    /// Results (realizations `start..start + completed`).
    pub result: StudyResult,
    /// Wall time of the run that wrote it, s.
    pub wall_time_s: f64,
}

/// Reads a shard file.
pub fn read(path: &Path) -> Result<Shard, String> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    let bad = |m: String| format!("{file}: not a valid shard file: {m}");
    let mut r = Reader::new(&bytes);
    r.expect(MAGIC).map_err(|e| bad(e.to_string()))?;
    let hl = r.len(1).map_err(|e| bad(e.to_string()))?;
    let hb = r.bytes(hl).map_err(|e| bad(e.to_string()))?;
    let header: Value = serde_json::from_slice(hb).map_err(|e| bad(e.to_string()))?;
    let manifest = Manifest::from_json(&header).ok_or_else(|| bad("incomplete manifest".into()))?;
    let (start, end) = (
        header["start"].as_u64().ok_or_else(|| bad("no start".into()))? as usize,
        header["end"].as_u64().ok_or_else(|| bad("no end".into()))? as usize,
    );
    let times: Vec<f64> =
        header["times"].as_array().ok_or_else(|| bad("no times".into()))?.iter().map(|t| t.as_f64().unwrap_or(f64::NAN)).collect();
    let mut controllers = Vec::new();
    for name in &manifest.controllers {
        let n = r.len(8).map_err(|e| bad(e.to_string()))?;
        let summaries = (0..n).map(|_| decode_summary(&mut r)).collect::<Result<Vec<_>, _>>().map_err(bad)?;
        let stats = TimeSeriesStats::decode(&mut r).map_err(|e| bad(e.to_string()))?;
        controllers.push(ControllerResult { name: name.clone(), stats, summaries });
    }
    if !r.at_end() {
        return Err(bad("trailing bytes".into()));
    }
    let sampler = manifest.sampler.clone();
    let seed = manifest.seed;
    let n_total = manifest.n_total;
    Ok(Shard {
        manifest,
        result: StudyResult { times, controllers, sampler, seed, start, completed: end - start, requested: end - start, n_total },
        wall_time_s: header["wall_time_s"].as_f64().unwrap_or(0.0),
    })
}
