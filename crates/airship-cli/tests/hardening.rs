//! Nothing lost, nothing silent (part 2): a damaged file never becomes a result, outputs appear
//! complete or not at all, signals and crashes lose at most one checkpoint interval, and no
//! input makes the command panic. Each test names the defect it guards against.

mod common;

use common::*;
use sha2::Digest;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Magic line of the shard format, and the SHA-256 trailer's length.
const MAGIC_LEN: usize = 16;
const DIGEST: usize = 32;

/// Shards 0/2 and 1/2 of an 8-realization, 4 s study, in `dir/parts`.
fn two_shards(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let scen = study_file(dir, 8, 4.0);
    let parts = dir.join("parts");
    for i in 0..2 {
        ok(bin().arg("uq").arg(&scen).args(["--quiet", "--shard", &format!("{i}/2"), "--out"]).arg(&parts).output().unwrap());
    }
    (scen, parts.join("shard-0-of-2.shard"), parts.join("shard-1-of-2.shard"))
}

fn merge(a: &Path, b: &Path, out: &Path) -> std::process::Output {
    bin().arg("merge").arg(a).arg(b).args(["--quiet", "--out"]).arg(out).output().unwrap()
}

/// The header JSON of a shard and where its body starts.
fn header_of(bytes: &[u8]) -> (serde_json::Value, usize) {
    let n = u64::from_le_bytes(bytes[MAGIC_LEN..MAGIC_LEN + 8].try_into().unwrap()) as usize;
    let h = &bytes[MAGIC_LEN + 8..MAGIC_LEN + 8 + n];
    (serde_json::from_slice(h).unwrap(), MAGIC_LEN + 8 + n)
}

/// The shard with its header replaced and the checksum recomputed: what an editor who knows
/// the format would produce.
fn with_header(bytes: &[u8], header: &serde_json::Value) -> Vec<u8> {
    let (_, body_at) = header_of(bytes);
    let h = serde_json::to_vec(header).unwrap();
    let mut out = bytes[..MAGIC_LEN].to_vec();
    out.extend_from_slice(&(h.len() as u64).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&bytes[body_at..bytes.len() - DIGEST]);
    let d = sha2::Sha256::digest(&out);
    out.extend_from_slice(&d);
    out
}

/// Issue: one byte flipped in a shard merged into a 1.9e25 mean; a shard with an edited range
/// merged twice. Every byte class (magic, header, body, trailer), a truncation, an appended byte
/// and a re-checksummed range edit are refused with exit 2, naming the file.
#[test]
fn a_damaged_or_edited_shard_is_refused() {
    let dir = tmp("damaged_shard");
    let (_, s0, s1) = two_shards(&dir);
    ok(merge(&s0, &s1, &dir.join("good")));
    let good = read(&s0);
    let (header, body_at) = header_of(&good);
    let n = good.len();
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    for (name, at) in [
        ("magic", 3),
        ("header length", MAGIC_LEN + 1),
        ("header", MAGIC_LEN + 8 + 40),
        ("body", (body_at + n - DIGEST) / 2),
        ("trailer", n - 1),
    ] {
        let mut b = good.clone();
        b[at] ^= 0x10;
        cases.push((name, b));
    }
    cases.push(("truncated", good[..n - 100].to_vec()));
    let mut longer = good.clone();
    longer.push(0);
    cases.push(("appended byte", longer));
    // realizations 0..4 relabelled 4..8, checksum recomputed: the summaries' indices give it away
    let mut edited = header.clone();
    edited["start"] = 4.into();
    edited["end"] = 8.into();
    cases.push(("range edited, checksum recomputed", with_header(&good, &edited)));
    for (name, bytes) in cases {
        let bad = dir.join("bad.shard");
        std::fs::write(&bad, bytes).unwrap();
        let err = fails(merge(&bad, &s1, &dir.join("merged")), 2);
        assert!(err.contains("bad.shard"), "{name}: {err}");
        assert!(!dir.join("merged/stats.csv").exists(), "{name}: a result was written");
    }
    // the re-checksummed range edit with the real shard 1 would otherwise tile 0..8 twice over
    let unedited = with_header(&good, &header);
    assert_eq!(unedited, good, "the test's re-encoding is the writer's");
}

/// Issue: two bytes flipped in a checkpoint, then `--resume`, gave a cell of 2.1e19.
#[test]
fn a_damaged_checkpoint_is_refused_on_resume() {
    let dir = tmp("damaged_checkpoint");
    let scen = study_file(&dir, 64, 3.0);
    let part = dir.join("part");
    fails(bin().arg("uq").arg(&scen).args(["--quiet", "--stop-after", "32", "--out"]).arg(&part).output().unwrap(), 130);
    let ck = part.join("checkpoint.shard");
    let mut b = read(&ck);
    let k = b.len() / 2;
    b[k] ^= 0x01;
    b[k + 1] ^= 0x80;
    std::fs::write(&ck, b).unwrap();
    let err = fails(bin().arg("uq").arg(&scen).args(["--quiet", "--resume", "--out"]).arg(&part).output().unwrap(), 2);
    assert!(err.contains("checkpoint.shard") && err.contains("checksum"), "{err}");
    assert!(!part.join("stats.csv").exists());
}

/// Issue: a full disk left a stats.csv cut mid-row beside the previous run's summary.json. On a
/// tmpfs with room for one result but not two, the second run (another seed) fails with exit 1
/// and the first run's outputs are untouched and still match their checksum listing; in a fresh
/// directory a run that cannot fit leaves no output at all.
#[test]
fn a_full_disk_leaves_the_previous_result_or_nothing() {
    let probe = Command::new("unshare").args(["-m", "true"]).status();
    if !probe.is_ok_and(|s| s.success()) {
        eprintln!("skipped: needs root and unshare -m (a private mount namespace for a tiny tmpfs)");
        return;
    }
    let dir = tmp("full_disk");
    let scen = study_file(&dir, 8, 8.0);
    let fs = dir.join("fs");
    std::fs::create_dir_all(&fs).unwrap();
    let b = env!("CARGO_BIN_EXE_airship");
    // one result of this study is about 2.3 MB; the tmpfs holds one and a half
    let script = format!(
        r#"set -u
mount -t tmpfs -o size=3500k tmpfs {fs}
{b} uq {scen} --quiet --out {fs}/o || {{ echo "first run failed"; exit 9; }}
before=$(sha256sum {fs}/o/stats.csv {fs}/o/summary.json {fs}/o/samples.csv {fs}/o/report.html)
{b} uq {scen} --quiet --seed 2 --samples 16 --force --out {fs}/o 2> {fs}/err; echo "second=$?"
grep -q 'No space left' {fs}/err && echo "named=yes"
after=$(sha256sum {fs}/o/stats.csv {fs}/o/summary.json {fs}/o/samples.csv {fs}/o/report.html)
[ "$before" = "$after" ] && echo "untouched=yes"
(cd {fs}/o && sha256sum -c --quiet outputs.sha256) && echo "listing=yes"
ls -A {fs}/o | grep -q staging || echo "staging=gone"
head -c 2500000 /dev/zero > {fs}/filler
{b} uq {scen} --quiet --out {fs}/fresh 2>/dev/null; echo "fresh=$?"
echo "fresh_files=$(ls -A {fs}/fresh | wc -l)"
"#,
        fs = fs.display(),
        scen = scen.display()
    );
    let o = Command::new("unshare").args(["-m", "bash", "-c", &script]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    for want in ["second=1", "named=yes", "untouched=yes", "listing=yes", "staging=gone", "fresh=1", "fresh_files=0"] {
        assert!(text.lines().any(|l| l == want), "{want} missing in:\n{text}\nstderr: {err}");
    }
}

/// Issue: every realization failed (pressure 1e308 Pa) and the study exited 0 with an all-NaN
/// stats.csv. Now exit 1, nothing written; a partial failure is counted on stderr.
#[test]
fn a_study_with_no_completed_realization_fails() {
    let dir = tmp("all_failed");
    let scen = study_file(&dir, 8, 2.0);
    let csv = dir.join("draws.csv");
    std::fs::write(&csv, "temperature_K,pressure_Pa\n293.15,1e308\n293.15,1e308\n1e-300,101325\n293.15,1e308\n").unwrap();
    let out = dir.join("out");
    let err = fails(bin().arg("uq").arg(&scen).arg("--samples-from").arg(&csv).arg("--out").arg(&out).output().unwrap(), 1);
    assert!(err.contains("no realization completed") && err.contains("4 of 4") && err.contains("and 1 more"), "{err}");
    // nothing is written, so the message does not send the reader to samples.csv (it did)
    assert!(!err.contains("samples.csv"), "{err}");
    assert!(!out.join("stats.csv").exists());
    let o = ok(bin().arg("uq").arg(&scen).args(["--inject-fault", "3", "--out"]).arg(dir.join("one")).output().unwrap());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 8 realizations failed"));
    // a shard whose realizations all failed is still a part of the study (written, warned);
    // the merge judges the whole: 4 of 8 failed, the statistics hold the other four
    let parts = dir.join("parts");
    let o = ok(bin().arg("uq").arg(&scen).args(["--inject-fault", "0,1,2,3", "--shard", "0/2", "--out"]).arg(&parts).output().unwrap());
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 of 4 realizations failed"));
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--shard", "1/2", "--out"]).arg(&parts).output().unwrap());
    let o = ok(bin().arg("merge").arg(&parts).arg("--out").arg(dir.join("merged")).output().unwrap());
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 of 8 realizations failed"));
}

/// Sends `signal` to a study of 96 x 60 s flights on one thread (about 1.5 s) after `ms`, then
/// resumes it; returns false if the study ended before the signal.
fn interrupt_and_resume(dir: &Path, signal: &str, ms: u64, extra: &[&str]) -> bool {
    let scen = study_file(dir, 96, 60.0);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("whole")).output().unwrap());
    let part = dir.join("part");
    let mut child = bin().arg("uq").arg(&scen).args(["--quiet", "--threads", "1"]).args(extra).arg("--out").arg(&part).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(ms));
    if signal == "-KILL" {
        // SIGKILL cannot be caught: wait (on a loaded machine) for the first periodic checkpoint
        let ck = part.join("checkpoint.shard");
        let t0 = std::time::Instant::now();
        while !ck.exists() && t0.elapsed().as_secs() < 30 && child.try_wait().unwrap().is_none() {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
    assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    if status.code() == Some(0) {
        eprintln!("the study finished before {signal}; nothing to resume");
        return false;
    }
    assert!(part.join("checkpoint.shard").exists(), "{signal}: no checkpoint ({status})");
    assert!(!part.join("stats.csv").exists());
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--resume", "--out"]).arg(&part).output().unwrap());
    assert!(read(&dir.join("whole/stats.csv")) == read(&part.join("stats.csv")), "{signal}: stats differ");
    assert!(read(&dir.join("whole/samples.csv")) == read(&part.join("samples.csv")), "{signal}: samples differ");
    assert!(!part.join("checkpoint.shard").exists());
    true
}

/// Issue: SIGTERM (what Slurm and Kubernetes send) lost all progress with exit 143.
#[test]
fn sigterm_saves_a_checkpoint_and_resume_gives_the_same_bits() {
    let dir = tmp("sigterm");
    interrupt_and_resume(&dir, "-TERM", 400, &[]);
}

/// SIGHUP (a closed terminal or ssh session) is treated the same way.
#[test]
fn sighup_saves_a_checkpoint_too() {
    let dir = tmp("sighup");
    interrupt_and_resume(&dir, "-HUP", 400, &[]);
}

/// Issue: checkpoints were written only on a signal, so SIGKILL lost the whole run. With
/// periodic checkpoints, a real SIGKILL loses at most one interval, and resume is exact.
#[test]
fn sigkill_loses_at_most_one_checkpoint_interval() {
    let dir = tmp("sigkill");
    interrupt_and_resume(&dir, "-KILL", 300, &["--checkpoint-every", "0.1"]);
}

/// Issue: `airship list > /dev/full` and a closed pipe panicked ("failed printing to stdout").
#[test]
fn stdout_that_cannot_be_written_is_a_clean_error() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let err = fails(bin().arg("list").stdout(full).output().unwrap(), 1);
    assert!(err.contains("cannot write to stdout"), "{err}");
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    fails(bin().arg("--help").stdout(full).output().unwrap(), 1);
    // a reader that has gone away: quiet, with SIGPIPE's status
    let dir = tmp("closed_pipe");
    let mut child = bin()
        .args(["simulate", "paper_nominal", "--json", "--out"])
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = fails(o, 141);
    assert!(err.is_empty(), "{err}");
}

/// Issue: an error or warning on a stderr that could not be written (a closed pipe, a full
/// disk) panicked in `eprintln!`, so the exit status was 101 instead of the failure's own.
#[test]
fn stderr_that_cannot_be_written_keeps_the_exit_status() {
    let dir = tmp("stderr_full");
    let cases: [(&[&str], i32); 2] = [(&["validate", "/nonexistent/x.json"], 2), (&["uq", "paper_uq", "--samples", "0"], 2)];
    for (args, code) in cases {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = bin().args(args).arg("--out").arg(dir.join("o")).stderr(full).output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{args:?}");
    }
    // a diverging flight (mean wind 1e6 m/s; the turbulence's filters scaled at 2 m/s, which
    // at 1e6 m/s would be unstable at the control period and are refused): its outputs, its
    // warning line and exit 1
    let wind = std::fs::read_to_string(root().join("scenarios/paper_nominal_wind.json")).unwrap();
    let p = dir.join("gale.json");
    let (from, seed) = ("\"mean_speed_m_s\": 2.0", "\"seed\": 42");
    assert!(wind.contains(from) && wind.contains(seed));
    std::fs::write(&p, wind.replace(from, "\"mean_speed_m_s\": 1e6").replace(seed, "\"seed\": 42, \"airspeed_m_s\": 2.0")).unwrap();
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().arg("simulate").arg(&p).arg("--out").arg(dir.join("gale")).stderr(full).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("diverged"));
}

/// Issue: `--samples 18446744073709551615` panicked with "capacity overflow", `--threads 100000`
/// started 100 000 threads; `--samples-from` took duplicated columns and silently ignored
/// `--samples`; draws outside the priors flew without a word.
#[test]
fn absurd_arguments_are_refused_and_doubtful_ones_warned() {
    let dir = tmp("absurd");
    let scen = study_file(&dir, 8, 2.0);
    // every run replaces the last one's outputs (another study each time: --force)
    let uq = |args: &[&str]| bin().arg("uq").arg(&scen).args(args).args(["--force", "--out"]).arg(dir.join("o")).output().unwrap();
    assert!(fails(uq(&["--samples", "18446744073709551615"]), 2).contains("--samples"));
    assert!(fails(uq(&["--threads", "100000"]), 2).contains("--threads"));
    // the same bound for every command with --threads (tune, reliability and sensitivity used to
    // accept any number), before any flight
    let (envelope, tune) = (root().join("scenarios/design_envelope.json"), root().join("scenarios/tune_santos_cunha.json"));
    for (cmd, scenario, extra) in
        [("tune", &tune, &[][..]), ("reliability", &envelope, &["--requirement", "hold"][..]), ("sensitivity", &envelope, &[][..])]
    {
        let o = bin().arg(cmd).arg(scenario).args(extra).args(["--threads", "100000", "--out"]).arg(dir.join("t")).output().unwrap();
        let err = fails(o, 2);
        assert!(err.contains("--threads = 100000") && err.contains("1..=1024"), "{cmd}: {err}");
        // an option of the run, not a field of the scenario's file: no file is named
        assert!(!err.contains(".json"), "{cmd}: {err}");
        // and --help says the bound the run holds
        let help = String::from_utf8(bin().args([cmd, "--help"]).output().unwrap().stdout).unwrap();
        let bound = format!("at most {}", airship_scenario::study::MAX_THREADS);
        let threads = help.split("--threads <THREADS>").nth(1).and_then(|rest| rest.split("\n  -").next()).unwrap_or_default();
        assert!(threads.contains(&bound), "{cmd} --help: {help}");
    }
    // sensitivity's --help states the level of its intervals and the fewest resamples it takes
    let help = String::from_utf8(bin().args(["sensitivity", "--help"]).output().unwrap().stdout).unwrap();
    let bootstrap = help.split("--bootstrap <BOOTSTRAP>").nth(1).and_then(|rest| rest.split("\n  -").next()).unwrap_or_default();
    let level = airship_scenario::study::sensitivity::LEVEL;
    let floor = format!("at least {}", airship_uq::sensitivity::least_resamples(level));
    assert!(bootstrap.contains(&floor) && bootstrap.contains(&format!("{:.0}% intervals", 100.0 * level)), "{help}");
    assert!(fails(uq(&["--checkpoint-every=-1"]), 2).contains("--checkpoint-every"));
    ok(uq(&["--quiet", "--checkpoint-every", "1e300"]));
    // more threads than batches of work: clamped (8 realizations in lanes of 4 are 2 batches)
    ok(uq(&["--quiet", "--threads", "64"]));
    let s: serde_json::Value = serde_json::from_slice(&read(&dir.join("o/summary.json"))).unwrap();
    assert_eq!(s["threads"], "2");
    let csv = dir.join("dup.csv");
    std::fs::write(&csv, "temperature_K,pressure_Pa,temperature_K\n293.15,101325,300\n").unwrap();
    let err = fails(uq(&["--samples-from", csv.to_str().unwrap()]), 2);
    assert!(err.contains("dup.csv") && err.contains("twice"), "{err}");
    let csv = dir.join("draws.csv");
    std::fs::write(&csv, "temperature_K,pressure_Pa\n293.15,101325\n350,60000\n").unwrap();
    for flag in [["--samples", "4"], ["--sampler", "lhs"]] {
        let err = fails(uq(&[flag[0], flag[1], "--samples-from", csv.to_str().unwrap()]), 2);
        assert!(err.contains(flag[0]) && err.contains("--samples-from"), "{err}");
    }
    let o = ok(uq(&["--samples-from", csv.to_str().unwrap()]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("row 3") && err.contains("temperature_k = 350") && err.contains("outside"), "{err}");
    let s: serde_json::Value = serde_json::from_slice(&read(&dir.join("o/summary.json"))).unwrap();
    assert_eq!(s["warnings"].as_array().unwrap().len(), 2, "{}", s["warnings"]);
    let o = ok(uq(&["--sampler", "sobol", "--samples", "40"]));
    assert!(String::from_utf8_lossy(&o.stderr).contains("powers of two"));
}

/// Issue: a flight too long for memory aborted ("memory allocation of 376000000376 bytes
/// failed", exit 134) and a vanishing control period hung (6e301 steps); both are refused.
#[test]
fn a_run_too_long_to_hold_or_fly_is_refused() {
    let dir = tmp("too_long");
    let nominal = std::fs::read_to_string(root().join("scenarios/paper_nominal.json")).unwrap();
    for (name, from, to, field) in [
        ("long.json", "\"t_final_s\": 60.0", "\"t_final_s\": 1e7", "simulation.t_final_s"),
        ("fine.json", "\"control_period_s\": 0.001", "\"control_period_s\": 1e-300", "simulation.output_interval_s"),
    ] {
        assert!(nominal.contains(from));
        let p = dir.join(name);
        std::fs::write(&p, nominal.replace(from, to)).unwrap();
        let err = fails(bin().arg("simulate").arg(&p).arg("--out").arg(dir.join("o")).output().unwrap(), 2);
        assert!(err.contains(name) && err.contains(field) && err.contains("at most"), "{err}");
        assert!(!dir.join("o").exists());
    }
}

/// Issue: `--out` naming a file failed with "File exists (os error 17)", and `reliability` and
/// `sensitivity` flew their whole design first (a minute and more) before failing. It is bad
/// input, exit 2 (it was exit 1, a run failure, until stop 44).
#[test]
fn an_out_that_is_a_file_is_refused_before_any_flight() {
    let dir = tmp("out_file");
    let file = dir.join("taken");
    std::fs::write(&file, "mine").unwrap();
    let (envelope, tune) = (root().join("scenarios/design_envelope.json"), root().join("scenarios/tune_santos_cunha.json"));
    let (envelope, tune) = (envelope.to_str().unwrap(), tune.to_str().unwrap());
    let commands: [&[&str]; 6] = [
        &["simulate", "paper_nominal"],
        &["simulate", "hua_sim1_observer"],
        &["uq", "paper_uq"],
        &["reliability", envelope, "--requirement", "hold"],
        &["sensitivity", envelope],
        &["tune", tune],
    ];
    for args in commands {
        let start = std::time::Instant::now();
        let err = fails(bin().args(args).arg("--out").arg(&file).output().unwrap(), 2);
        assert!(err.contains("--out ") && err.contains("taken") && err.contains("is not a directory"), "{args:?}: {err}");
        // refused before the first flight of a study (each of these flies for seconds or more)
        assert!(start.elapsed() < std::time::Duration::from_secs(5), "{args:?} took {:?}", start.elapsed());
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    }
}

/// Issue (stop 44): two `--group`s of one name, or a group named after an input it does not
/// hold, were accepted, and the indices were reported under a name that meant two things.
#[test]
fn sensitivity_group_names_mean_one_thing() {
    let envelope = root().join("scenarios/design_envelope.json");
    let dir = tmp("groups");
    for (groups, want) in [
        (&["a=empty_mass_kg", "a=volume_m3"][..], "two groups have this name"),
        (&["volume_m3=empty_mass_kg"], "the name of an input"),
        (&["a b=empty_mass_kg"], "group \"a b\": a name of 1..=64 letters, digits, '_', '-' or '.'"),
    ] {
        let mut c = bin();
        c.arg("sensitivity").arg(&envelope).args(["--samples", "2"]);
        for g in groups {
            c.args(["--group", g]);
        }
        let err = fails(c.arg("--out").arg(dir.join("o")).output().unwrap(), 2);
        assert!(err.contains(want), "{groups:?}: {err}");
        // refused before the run says it starts (it printed "flying the Saltelli design...")
        assert!(!err.contains("flying"), "{groups:?}: {err}");
    }
}

/// Issue: the design of the whole study was allocated up front (4 GB for 10^8 realizations),
/// so a shard of 100 aborted under a 2 GiB limit.
#[test]
fn a_shards_memory_does_not_follow_the_study_size() {
    let dir = tmp("big_study");
    let scen = study_file(&dir, 8, 2.0);
    let script = format!(
        "ulimit -v 2097152; {} uq {} --quiet --samples 100000000 --shard 0/1000000 --out {}",
        env!("CARGO_BIN_EXE_airship"),
        scen.display(),
        dir.join("o").display()
    );
    ok(Command::new("bash").args(["-c", &script]).output().unwrap());
    assert!(dir.join("o/shard-0-of-1000000.shard").exists());
}

/// Issue: `airship merge DIR...` failed with "Is a directory".
#[test]
fn merge_takes_the_shard_directories() {
    let dir = tmp("merge_dirs");
    let (scen, _, _) = two_shards(&dir);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("single")).output().unwrap());
    ok(bin().arg("merge").arg(dir.join("parts")).args(["--quiet", "--out"]).arg(dir.join("merged")).output().unwrap());
    assert!(read(&dir.join("single/stats.csv")) == read(&dir.join("merged/stats.csv")));
    let err = fails(bin().arg("merge").arg(dir.join("single")).arg("--out").arg(dir.join("m2")).output().unwrap(), 2);
    assert!(err.contains("no shard-"), "{err}");
}

/// Issue: no progress at all when stderr is not a terminal (Slurm logs).
#[test]
fn progress_lines_when_stderr_is_not_a_terminal() {
    let dir = tmp("progress");
    let scen = study_file(&dir, 96, 20.0);
    let o = ok(bin()
        .arg("uq")
        .arg(&scen)
        .args(["--threads", "1", "--out"])
        .arg(dir.join("o"))
        .env("AIRSHIP_PROGRESS_EVERY_S", "0.05")
        .output()
        .unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().find(|l| l.starts_with("progress: ")).unwrap_or_else(|| panic!("no progress line in {err}"));
    assert!(line.contains("/96 realizations (") && line.contains("/s, elapsed ") && line.contains("ETA"), "{line}");
}

/// Subset simulation stops at the level that reaches the threshold, mostly before its last:
/// its progress counted "realizations" against the most it could fly and so ended below
/// 100%; it counts flights against that bound in words, with the time left as a bound.
#[test]
fn reliability_progress_counts_flights_against_a_bound() {
    let o = ok(bin()
        .args(["reliability", "--per-level", "40", "--p0", "0.1", "--max-levels", "3", "--importance", "30", "--threads", "1"])
        .arg(root().join("scenarios/rare_altitude_offset.json"))
        .arg("--out")
        .arg(tmp("reliability_progress"))
        .env("AIRSHIP_PROGRESS_EVERY_S", "0")
        .output()
        .unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    // at most 40 + 2 x 36 flights in the levels, and 30 importance draws
    let line = err.lines().find(|l| l.starts_with("progress: ")).unwrap_or_else(|| panic!("no progress line in {err}"));
    assert!(line.contains(" of at most 142 flights (") && line.contains("ETA at most "), "{line}");
}

/// A uq block without uncertain inputs: reliability and sensitivity refuse it in one
/// sentence naming the file (it read "the scenario has no ..." in two wordings).
#[test]
fn a_study_without_uncertain_inputs_is_refused_naming_the_file() {
    let dir = tmp("no_inputs");
    let mut v: serde_json::Value = serde_json::from_slice(&read(&root().join("scenarios/design_envelope.json"))).unwrap();
    let uq = v["uq"].as_object_mut().unwrap();
    uq.insert("uncertain".into(), serde_json::json!([]));
    uq.insert("inputs".into(), serde_json::json!({}));
    uq.remove("correlation");
    let file = dir.join("no_inputs.json");
    std::fs::write(&file, v.to_string()).unwrap();
    for (cmd, reason) in [("reliability", "nothing to be rare in"), ("sensitivity", "nothing to apportion")] {
        let err = fails(bin().arg(cmd).arg(&file).arg("--out").arg(dir.join(cmd)).output().unwrap(), 2);
        let said = format!("{}: no uncertain inputs (uq.uncertain or uq.inputs): {reason}", file.display());
        assert!(err.contains(&said), "{cmd}: {err}");
        assert!(!dir.join(cmd).exists(), "{cmd}: nothing is written");
    }
}

/// Issue: `list --json` and `validate --json` printed text; `validate scenarios/*.json` failed
/// on the schema sitting among the scenarios; a `"$schema"` key was refused.
#[test]
fn list_and_validate_speak_json_and_accept_the_schema_key() {
    let o = ok(bin().args(["list", "--json"]).output().unwrap());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.as_array().unwrap().iter().any(|x| x["name"] == "paper_uq" && x["kind"] == "study"));
    let files: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    let o = ok(bin().args(["validate", "--json"]).args(&files).output().unwrap());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), files.len());
    assert!(v.as_array().unwrap().iter().all(|x| x["ok"] == true), "{v:#}");
    let dir = tmp("zero_torque");
    let mut s: serde_json::Value = serde_json::from_slice(&read(&root().join("scenarios/paper_nominal.json"))).unwrap();
    s["plant"]["torque_coeff_nm_per_rad2_s2"] = 0.into();
    std::fs::write(dir.join("s.json"), s.to_string()).unwrap();
    let err = fails(bin().arg("validate").arg(dir.join("s.json")).output().unwrap(), 2);
    assert!(err.contains("plant.torque_coeff_nm_per_rad2_s2 = 0"), "{err}");
}

/// Issue: quantiles switched silently to a sketch; now chosen with `--quantiles` and named,
/// with their error, in summary.json and the report.
#[test]
fn the_quantile_method_is_chosen_and_stated() {
    let dir = tmp("quantiles");
    let scen = study_file(&dir, 8, 2.0);
    for (mode, says) in [("exact", "exact"), ("sketch", "index-aligned sketch")] {
        let out = dir.join(mode);
        ok(bin().arg("uq").arg(&scen).args(["--quiet", "--quantiles", mode, "--out"]).arg(&out).output().unwrap());
        let s: serde_json::Value = serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
        assert!(s["quantiles"].as_str().unwrap().starts_with(says), "{}", s["quantiles"]);
        let html = String::from_utf8(read(&out.join("report.html"))).unwrap();
        assert!(html.contains(says));
    }
}

/// Issue 22 (promises kept): `airship uq --out DIR` over another study's outputs replaced them
/// without a word. Now refused (exit 2, nothing changed) unless `--force`; a rerun of the same
/// study may replace its own outputs.
#[test]
fn another_studys_outputs_are_not_replaced_without_force() {
    let dir = tmp("overwrite");
    let scen = study_file(&dir, 8, 2.0);
    let out = dir.join("o");
    let run = |args: &[&str]| bin().arg("uq").arg(&scen).args(["--quiet"]).args(args).arg("--out").arg(&out).output().unwrap();
    ok(run(&[]));
    let before = read(&out.join("stats.csv"));
    ok(run(&[]));
    for other in [&["--seed", "2"][..], &["--samples", "4"], &["--sampler", "lhs"]] {
        let err = fails(run(other), 2);
        assert!(err.contains("another study") && err.contains("--force"), "{err}");
        assert!(read(&out.join("stats.csv")) == before);
    }
    ok(run(&["--seed", "2", "--force"]));
    assert!(read(&out.join("stats.csv")) != before);
    // a flight's outputs are not a study's either
    let flight = dir.join("flight");
    ok(bin().args(["simulate", "open_loop_rotor_step", "--quiet", "--out"]).arg(&flight).output().unwrap());
    let err = fails(bin().arg("uq").arg(&scen).arg("--out").arg(&flight).output().unwrap(), 2);
    assert!(err.contains("not a study"), "{err}");
}
