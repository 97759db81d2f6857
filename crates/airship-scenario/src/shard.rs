//! Shard files: a part of a study (a contiguous range of realizations) that can be
//! merged with the others into exactly the outputs of a single run.
//!
//! Layout: the magic line `AIRSHIP-SHARD-3\n`, a little-endian u64 header length, the
//! header (JSON: the manifest, including the whole scenario, and the realization range
//! `start..end` it holds), then per controller the per-realization summaries and the
//! mergeable statistics (binary, bit-exact), then a 32-byte trailer: the SHA-256 of every
//! byte before it. A file whose checksum does not match, whose summaries do not carry exactly
//! the indices `start..end` (in order, once per controller), or which has bytes after the
//! trailer is refused: a damaged or edited shard never becomes a result.

use crate::study::{ControllerResult, RealizationStatus, RealizationSummary, RequirementValue, StudyResult};
use crate::{Scenario, ValidatedScenario};
use airship_sim::DivergenceReason;
use airship_uq::TimeSeriesStats;
use airship_uq::codec::{Reader, Writer};
use serde_json::{Value, json};
use sha2::Digest as _;

const MAGIC: &[u8] = b"AIRSHIP-SHARD-4\n";
/// The magic of format 3 (realization summaries without uncertain inputs and requirements).
const MAGIC_V3: &[u8] = b"AIRSHIP-SHARD-3\n";
/// The magic of format 2 (statistics format `TSS1`, whose sketch was not shard-independent).
const MAGIC_V2: &[u8] = b"AIRSHIP-SHARD-2\n";
/// The magic of the format before checksums (refused with a message saying so).
const MAGIC_V1: &[u8] = b"AIRSHIP-SHARD-1\n";
/// Bytes of the SHA-256 trailer.
const DIGEST_BYTES: usize = 32;

fn sha256(bytes: &[u8]) -> [u8; DIGEST_BYTES] {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).into()
}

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
            "format": "airship-shard/3", "version": self.version, "scenario": self.scenario, "scenario_sha256": self.scenario_sha256,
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
    pub fn scenario(&self) -> Result<ValidatedScenario, String> {
        Scenario::from_json("<shard manifest>", &self.scenario.to_string()).map_err(|e| e.to_string())
    }
}

fn encode_summary(w: &mut Writer, s: &RealizationSummary) {
    w.u64(s.index as u64);
    for x in [s.temperature_k, s.pressure_pa, s.rho_air_kg_m3, s.rho_he_kg_m3, s.wind_speed_m_s, s.wind_direction_deg] {
        w.f64(x);
    }
    encode_status(w, &s.status);
    for x in s.final_position_m {
        w.f64(x);
    }
    let metrics = [
        s.int_position_sq_m2_s,
        s.int_attitude_sq_rad2_s,
        s.rms_tracking_error_m,
        s.max_tracking_error_m,
        s.max_inclination_deg,
        s.max_thrust_cmd_n,
    ];
    for x in metrics.into_iter().chain([s.max_error_last_quarter_m]).chain(s.saturation_fraction) {
        w.f64(x);
    }
    w.u64(s.inputs.len() as u64);
    s.inputs.iter().for_each(|&x| w.f64(x));
    w.u64(s.requirements.len() as u64);
    for r in &s.requirements {
        w.f64(r.value);
        w.f64(r.margin);
    }
}

/// A realization's status: a tag (0 ok, 1 diverged, 2 rejected, 3 plant refused), then its fields.
fn encode_status(w: &mut Writer, s: &RealizationStatus) {
    match s {
        RealizationStatus::Ok => w.u64(0),
        RealizationStatus::Diverged { t_s, reason } => {
            w.u64(1);
            w.f64(*t_s);
            match reason {
                DivergenceReason::NonFiniteState => w.u64(0),
                DivergenceReason::AttitudeLeftSo3 { deviation } => {
                    w.u64(1);
                    w.f64(*deviation);
                }
                DivergenceReason::LeftEnvelope => w.u64(2),
                DivergenceReason::NonFiniteControl => w.u64(3),
            }
        }
        RealizationStatus::Rejected => w.u64(2),
        RealizationStatus::InputsRefused(why) => {
            w.u64(3);
            w.u64(why.len() as u64);
            w.bytes(why.as_bytes());
        }
    }
}

fn decode_status(r: &mut Reader) -> Result<RealizationStatus, String> {
    let e = |e: airship_uq::UqError| e.to_string();
    Ok(match r.u64().map_err(e)? {
        0 => RealizationStatus::Ok,
        1 => {
            let t_s = r.f64().map_err(e)?;
            let reason = match r.u64().map_err(e)? {
                0 => DivergenceReason::NonFiniteState,
                1 => DivergenceReason::AttitudeLeftSo3 { deviation: r.f64().map_err(e)? },
                2 => DivergenceReason::LeftEnvelope,
                3 => DivergenceReason::NonFiniteControl,
                t => return Err(format!("unknown divergence reason {t}")),
            };
            RealizationStatus::Diverged { t_s, reason }
        }
        2 => RealizationStatus::Rejected,
        3 => {
            let n = r.len(1).map_err(e)?;
            RealizationStatus::InputsRefused(
                String::from_utf8(r.bytes(n).map_err(e)?.to_vec()).map_err(|_| "status is not UTF-8".to_string())?,
            )
        }
        t => return Err(format!("unknown realization status {t}")),
    })
}

fn decode_summary(r: &mut Reader) -> Result<RealizationSummary, String> {
    let e = |e: airship_uq::UqError| e.to_string();
    let index = r.u64().map_err(e)? as usize;
    let mut f = [0.0; 6];
    for x in f.iter_mut() {
        *x = r.f64().map_err(e)?;
    }
    let status = decode_status(r)?;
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
        rho_air_kg_m3: f[2],
        rho_he_kg_m3: f[3],
        wind_speed_m_s: f[4],
        wind_direction_deg: f[5],
        status,
        final_position_m: p,
        int_position_sq_m2_s: m[0],
        int_attitude_sq_rad2_s: m[1],
        rms_tracking_error_m: m[2],
        max_tracking_error_m: m[3],
        max_inclination_deg: m[4],
        max_thrust_cmd_n: m[5],
        max_error_last_quarter_m: m[6],
        saturation_fraction: [m[7], m[8], m[9]],
        inputs: {
            let n = r.len(8).map_err(e)?;
            (0..n).map(|_| r.f64()).collect::<Result<_, _>>().map_err(e)?
        },
        requirements: {
            let n = r.len(16).map_err(e)?;
            (0..n)
                .map(|_| Ok(RequirementValue { value: r.f64()?, margin: r.f64()? }))
                .collect::<Result<_, airship_uq::UqError>>()
                .map_err(e)?
        },
    })
}

/// The bytes of a shard file holding `res` (written by the caller, atomically).
pub fn encode(manifest: &Manifest, res: &StudyResult, wall_time_s: f64) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    encode_to(manifest, res, wall_time_s, &mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// [`encode`] streamed into `out` a megabyte at a time (the SHA-256 trailer computed as the
/// bytes go), so that a shard of several hundred megabytes is never held twice in memory.
pub fn encode_to(manifest: &Manifest, res: &StudyResult, wall_time_s: f64, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut header = manifest.to_json();
    header["start"] = res.start.into();
    header["end"] = (res.start + res.completed).into();
    header["times"] = res.times.clone().into();
    header["wall_time_s"] = wall_time_s.into();
    let h = serde_json::to_vec(&header).map_err(std::io::Error::other)?;
    let mut hasher = sha2::Sha256::new();
    {
        let mut w = Writer::streaming(|b: &[u8]| {
            hasher.update(b);
            out.write_all(b)
        });
        w.bytes(MAGIC);
        w.u64(h.len() as u64);
        w.bytes(&h);
        for c in &res.controllers {
            w.u64(c.summaries.len() as u64);
            c.summaries.iter().for_each(|s| encode_summary(&mut w, s));
            c.stats.encode(&mut w);
        }
        w.finish()?;
    }
    out.write_all(&hasher.finalize())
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

/// Decodes the bytes of a shard file, checking the magic, the checksum and the indices.
pub fn decode(bytes: &[u8]) -> Result<Shard, String> {
    let bad = |m: String| m;
    if bytes.starts_with(MAGIC_V1) {
        return Err("format airship-shard/1 (written before shards carried checksums): rerun the shard".into());
    }
    if bytes.starts_with(MAGIC_V2) {
        return Err("format airship-shard/2 (written before the statistics recorded their realization range and the sketch became shard-independent): rerun the shard with this version".into());
    }
    if bytes.starts_with(MAGIC_V3) {
        return Err("format airship-shard/3 (written before realizations recorded their uncertain inputs and requirements): rerun the shard with this version".into());
    }
    if !bytes.starts_with(MAGIC) {
        return Err(format!("bad magic, expected {:?}", String::from_utf8_lossy(MAGIC)));
    }
    if bytes.len() < MAGIC.len() + DIGEST_BYTES {
        return Err(format!("truncated: {} bytes", bytes.len()));
    }
    let (body, trailer) = bytes.split_at(bytes.len() - DIGEST_BYTES);
    if sha256(body)[..] != trailer[..] {
        return Err("checksum mismatch: the file is damaged or was edited (SHA-256 of its contents differs from its trailer)".into());
    }
    let mut r = Reader::new(body);
    r.expect(MAGIC).map_err(|e| bad(e.to_string()))?;
    let hl = r.len(1).map_err(|e| bad(e.to_string()))?;
    let hb = r.bytes(hl).map_err(|e| bad(e.to_string()))?;
    let header: Value = serde_json::from_slice(hb).map_err(|e| bad(e.to_string()))?;
    let manifest = Manifest::from_json(&header).ok_or_else(|| bad("incomplete manifest".into()))?;
    let (start, end) = (
        header["start"].as_u64().ok_or_else(|| bad("no start".into()))? as usize,
        header["end"].as_u64().ok_or_else(|| bad("no end".into()))? as usize,
    );
    if start > end || end > manifest.n_total {
        return Err(format!("realization range {start}..{end} is not within 0..{} (n_total)", manifest.n_total));
    }
    let times: Vec<f64> = header["times"]
        .as_array()
        .ok_or_else(|| bad("no times".into()))?
        .iter()
        .map(|t| t.as_f64().ok_or_else(|| "a time is not a number".to_string()))
        .collect::<Result<_, _>>()?;
    let mut controllers = Vec::new();
    for name in &manifest.controllers {
        let n = r.len(8).map_err(|e| bad(e.to_string()))?;
        let summaries = (0..n).map(|_| decode_summary(&mut r)).collect::<Result<Vec<_>, _>>().map_err(bad)?;
        if summaries.len() != end - start {
            return Err(format!("controller {name}: {} realization summaries for the range {start}..{end}", summaries.len()));
        }
        if let Some((k, s)) = summaries.iter().enumerate().find(|(k, s)| s.index != start + k) {
            return Err(format!("controller {name}: realization {} where the range {start}..{end} has {}", s.index, start + k));
        }
        let stats = TimeSeriesStats::decode(&mut r).map_err(|e| bad(e.to_string()))?;
        if stats.shape().0 != times.len() {
            return Err(format!("controller {name}: statistics over {} times, header has {}", stats.shape().0, times.len()));
        }
        controllers.push(ControllerResult { name: name.clone(), stats, summaries });
    }
    if !r.at_end() {
        return Err(bad("trailing bytes".into()));
    }
    let sampler = manifest.sampler.clone();
    let seed = manifest.seed;
    let n_total = manifest.n_total;
    // a scenario written before `uq.replicates` existed had one design
    let asked = manifest.scenario["uq"]["replicates"].as_u64().map_or(1, |r| r.min(u32::MAX as u64) as usize);
    let replicates = crate::study::design_replicates(&sampler, asked, n_total);
    Ok(Shard {
        manifest,
        result: StudyResult {
            times,
            controllers,
            sampler,
            replicates,
            seed,
            start,
            completed: end - start,
            requested: end - start,
            n_total,
        },
        wall_time_s: header["wall_time_s"].as_f64().unwrap_or(0.0),
    })
}

/// Checks that `shards` (each with the name to report it by) come from one study and tile its
/// realizations `[0, n)` exactly once, and merges them (exactly: see `airship_uq::stats`) into
/// the result of a single run. Returns it with the first shard's manifest and the summed wall time.
pub fn merge(mut shards: Vec<(String, Shard)>) -> Result<(StudyResult, Manifest, f64), String> {
    let Some((first_name, first)) = shards.first().map(|(n, s)| (n.clone(), s.manifest.clone())) else {
        return Err("no shard to merge".into());
    };
    for (name, s) in &shards[1..] {
        let d = first.differences(&s.manifest);
        if !d.is_empty() {
            return Err(format!("{name} and {first_name} are shards of different studies: {}", d.join("; ")));
        }
    }
    shards.sort_by_key(|(_, s)| (s.result.start, s.result.start + s.result.completed));
    let mut expect = 0usize;
    let mut prev = String::new();
    for (name, s) in &shards {
        let (a, b) = (s.result.start, s.result.start + s.result.completed);
        if a > expect {
            return Err(format!("realizations {expect}..{a} are missing (gap before {name})"));
        }
        if a < expect {
            return Err(format!("realizations {a}..{} appear twice: in {prev} and in {name}", expect.min(b)));
        }
        expect = b;
        prev = name.clone();
    }
    if expect != first.n_total {
        return Err(format!("realizations {expect}..{} are missing (after {prev})", first.n_total));
    }
    let wall: f64 = shards.iter().map(|(_, s)| s.wall_time_s).sum();
    let mut it = shards.into_iter();
    let (_, head) = it.next().ok_or("no shard to merge")?;
    let mut res = head.result;
    for (name, s) in it {
        res.append(s.result).map_err(|e| format!("{name}: {e}"))?;
    }
    Ok((res, first, wall))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every realization status survives a shard bit for bit, and reads as the text it had as a string.
    #[test]
    fn statuses_round_trip() {
        let all = [
            (RealizationStatus::Ok, "ok"),
            (
                RealizationStatus::Diverged { t_s: 12.34, reason: DivergenceReason::NonFiniteState },
                "diverged at t = 12.34 s: non-finite state",
            ),
            (
                RealizationStatus::Diverged { t_s: 0.5, reason: DivergenceReason::AttitudeLeftSo3 { deviation: 2.5e-3 } },
                "diverged at t = 0.5 s: attitude matrix left SO(3): max |D^T D - I| = 2.500e-3 > 1e-6",
            ),
            (
                RealizationStatus::Diverged { t_s: 3.0, reason: DivergenceReason::LeftEnvelope },
                "diverged at t = 3 s: state left the plausible envelope",
            ),
            (
                RealizationStatus::Diverged { t_s: 7.25, reason: DivergenceReason::NonFiniteControl },
                "diverged at t = 7.25 s: non-finite controller output",
            ),
            (RealizationStatus::Rejected, "rejected: non-finite or out-of-range output"),
            (RealizationStatus::InputsRefused("helium heavier than air".into()), "rejected: helium heavier than air"),
        ];
        for (s, text) in all {
            let mut w = Writer::default();
            encode_status(&mut w, &s);
            let mut r = Reader::new(&w.buf);
            assert_eq!(decode_status(&mut r).unwrap(), s);
            assert!(r.at_end());
            assert_eq!(s.to_string(), text);
        }
        let mut w = Writer::default();
        w.u64(9);
        assert!(decode_status(&mut Reader::new(&w.buf)).unwrap_err().contains("unknown realization status 9"));
    }

    /// Files of the earlier formats are refused with the reason, not read as damaged data.
    #[test]
    fn earlier_formats_are_named() {
        for (magic, says) in [(MAGIC_V1, "airship-shard/1"), (MAGIC_V2, "airship-shard/2"), (MAGIC_V3, "airship-shard/3")] {
            let mut bytes = magic.to_vec();
            bytes.extend_from_slice(&[0u8; 64]);
            let e = decode(&bytes).err().expect("refused");
            assert!(e.contains(says) && e.contains("rerun"), "{e}");
        }
    }
}
