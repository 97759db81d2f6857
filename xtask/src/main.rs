//! `cargo xtask` — the project's tasks, as a plain binary (clap its one dependency; no
//! workspace crate).
//!
//! - `cargo xtask uq [ARGS...]`: builds the CLI (in release, or the profile named by
//!   `AIRSHIP_CLI_PROFILE`) and runs the paper's study
//!   (built-in `paper_uq`, or `--scenario NAME|FILE`), outputs under `target/uq/<name>/`.
//! - `cargo xtask converge [--max N] [--scenario S]`: runs the study with N realizations
//!   (default 400) and reports the n from which delta_p and delta_a stay within 1% of
//!   their final value; fails if either only settles in the last quarter.
//! - `cargo xtask bench [--quick]`: runs the criterion benchmarks and writes `target/bench.json`.
//! - `cargo xtask compare OLD.csv NEW.csv [--rel R] [--abs A]`: column-scaled comparison.
//!
//! Paths under `target/` are under cargo's target directory (`CARGO_TARGET_DIR`, or what
//! `cargo metadata` reports), wherever that is.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

/// Cargo's target directory: `CARGO_TARGET_DIR` if set, else the one `cargo metadata` reports
/// (a `build.target-dir` in a config file), else `<workspace>/target`.
fn target_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CARGO_TARGET_DIR").filter(|d| !d.is_empty()) {
        let d = PathBuf::from(d);
        return if d.is_absolute() { d } else { root().join(d) };
    }
    let meta = Command::new(cargo()).current_dir(root()).args(["metadata", "--format-version", "1", "--no-deps"]).output();
    meta.ok()
        .filter(|o| o.status.success())
        .and_then(|o| json_string_field(&String::from_utf8_lossy(&o.stdout), "target_directory"))
        .map_or_else(|| root().join("target"), PathBuf::from)
}

/// The string value of `"key": "..."` in a JSON text (with the escapes cargo emits in paths).
fn json_string_field(text: &str, key: &str) -> Option<String> {
    let pat = format!("\"{key}\":\"");
    let start = text.find(&pat)? + pat.len();
    let mut out = String::new();
    let mut chars = text[start..].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(out),
            '\\' => out.push(chars.next()?),
            c => out.push(c),
        }
    }
    None
}

/// The number value of `"key": <number>` in a JSON text (summary.json is pretty-printed).
fn json_number_field(text: &str, key: &str) -> Option<f64> {
    let pat = format!("\"{key}\":");
    let start = text.find(&pat)? + pat.len();
    let rest = text[start..].trim_start();
    let end = rest.find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c))).unwrap_or(rest.len());
    rest[..end].parse().ok()
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let status = cmd.status().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{cmd:?} failed with {status}")) }
}

/// The cargo profile the CLI is built in: `AIRSHIP_CLI_PROFILE` if set (CI sets `dev`, the
/// profile `cargo test` builds, to reuse that build), else `release`, the binary users run.
fn cli_profile() -> Result<String, String> {
    match std::env::var("AIRSHIP_CLI_PROFILE") {
        Err(std::env::VarError::NotPresent) => Ok("release".into()),
        Ok(p) if !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') => Ok(p),
        Ok(p) => Err(format!("AIRSHIP_CLI_PROFILE={p:?}: not a cargo profile name (letters, digits, - and _; e.g. release, dev)")),
        Err(e) => Err(format!("AIRSHIP_CLI_PROFILE: {e}")),
    }
}

/// Builds the `airship` binary in [`cli_profile`] and returns its path, as cargo reports it (the
/// `executable` of the binary's artifact message), so no mapping of profiles to directories and
/// no guess at the target directory is needed.
fn build_cli() -> Result<PathBuf, String> {
    let profile = cli_profile()?;
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root()).stderr(std::process::Stdio::inherit());
    cmd.args(["build", "--quiet", "--message-format=json-render-diagnostics", "--profile", &profile]);
    cmd.args(["-p", "airship-cli", "--bin", "airship"]);
    let out = cmd.output().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{cmd:?} failed with {}", out.status));
    }
    let messages = String::from_utf8_lossy(&out.stdout);
    let bin = messages.lines().filter_map(|line| json_string_field(line, "executable")).next_back();
    let bin = bin.map(PathBuf::from).ok_or_else(|| format!("{cmd:?} reported no executable"))?;
    if bin.exists() { Ok(bin) } else { Err(format!("cargo built the CLI but {} does not exist", bin.display())) }
}

fn out_dir(scenario: &str) -> PathBuf {
    let stem = Path::new(scenario).file_stem().map_or("study".into(), |s| s.to_string_lossy().to_string());
    target_dir().join("uq").join(stem)
}

fn uq(a: &UqArgs) -> Result<(), String> {
    let bin = build_cli()?;
    let out = a.out.clone().unwrap_or_else(|| out_dir(&a.scenario));
    let mut cmd = Command::new(bin);
    cmd.arg("uq").arg(&a.scenario).arg("--out").arg(&out);
    if a.quiet {
        cmd.arg("--quiet");
    }
    run(cmd.args(&a.rest))?;
    if !a.quiet {
        println!("report: {}", out.join("report.html").display());
    }
    Ok(())
}

/// The 1-based `n` from which every value of `d` is within `tol` (relative) of the last one. A
/// NaN, or a last value of zero or not finite, is outside the band: such a series settles only
/// at its end (n = its length), never vacuously. `d` must not be empty.
fn settled_at(d: &[f64], tol: f64) -> usize {
    let last = *d.last().expect("non-empty");
    let mut n = d.len();
    for (i, v) in d.iter().enumerate().rev() {
        let inside = ((v - last) / last).abs() <= tol;
        if !inside {
            break;
        }
        n = i + 1;
    }
    n
}

fn converge(a: &ConvergeArgs) -> Result<(), String> {
    let max = a.max;
    let bin = build_cli()?;
    let out = a.out.clone().unwrap_or_else(|| out_dir(&a.scenario).join("converge"));
    run(Command::new(bin).args(["uq", &a.scenario, "--quiet", "--samples", &max.to_string(), "--out"]).arg(&out).args(&a.rest))?;
    let text = std::fs::read_to_string(out.join("convergence.csv")).map_err(|e| format!("convergence.csv: {e}"))?;
    let (mut dp, mut da) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        // a cell missing or not a number is NaN, which never counts as settled
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
        dp.push(f.get(1).copied().unwrap_or(f64::NAN));
        da.push(f.get(2).copied().unwrap_or(f64::NAN));
    }
    if dp.is_empty() {
        return Err("no successful realization".into());
    }
    let n = dp.len();
    println!("{:>8} {:>14} {:>14}", "n", "delta_p", "delta_a");
    let mut k = 1;
    while k <= n {
        println!("{k:>8} {:>14.6} {:>14.8}", dp[k - 1], da[k - 1]);
        k *= 2;
    }
    if (k / 2) != n {
        println!("{n:>8} {:>14.6} {:>14.8}", dp[n - 1], da[n - 1]);
    }
    let (np, na) = (settled_at(&dp, 0.01), settled_at(&da, 0.01));
    println!("delta_p stays within 1% of its final value from n = {np}; delta_a from n = {na} (of {n})");
    println!("paper (Fig. 10): both converge after about 50 realizations");
    if np > 3 * n / 4 || na > 3 * n / 4 {
        return Err(format!("not converged: a metric settles only in the last quarter of {n} realizations; rerun with a larger --max"));
    }
    Ok(())
}

fn bench(quick: bool, scale: bool, processes_only: bool) -> Result<(), String> {
    // only what this run measured: target/criterion keeps the results of benchmarks since renamed
    // or removed
    let started = std::time::SystemTime::now();
    let mut rows = Vec::new();
    if !processes_only {
        rows = criterion_benches(quick, started)?;
    }
    let processes = process_timings(quick, scale)?;
    if !processes_only && !quick {
        // the benchmarks the binary is compared with, measured again right after it: this VM's
        // speed drifts over the ten minutes of the full run (the binary timed just after it
        // read 20-30% slower than 2 minutes later), so the comparison takes neighbours in time
        // (`--workspace`, as the run above: the same features, so nothing is compiled again)
        for (_, bench, target) in COMPARED {
            let mut cmd = Command::new(cargo());
            cmd.current_dir(root()).args(["bench", "--workspace", "--bench", target, "--", &format!("^{bench}$")]);
            run(&mut cmd)?;
        }
        rows = criterion_estimates(started);
    }
    let mut json = String::from("{\n  \"benchmarks\": [\n");
    println!("{:<48} {:>14} {:>16} {:>22}", "benchmark", "median", "steps/s", "realization-steps/s/core");
    for (name, median_ns) in rows.iter() {
        let steps = steps_of(name);
        let rate = steps.map(|s| s as f64 / (median_ns * 1e-9));
        let per_core = rate.map(|r| if name.contains("threads2") { r / 2.0 } else { r });
        println!(
            "{name:<48} {:>14} {:>16} {:>22}",
            human(*median_ns),
            rate.map_or("-".into(), |r| format!("{r:.3e}")),
            per_core.map_or("-".into(), |r| format!("{r:.3e}"))
        );
        json.push_str(&format!(
            "    {{\"name\": \"{name}\", \"median_ns\": {median_ns}, \"steps\": {}, \"steps_per_s\": {}, \"steps_per_s_per_core\": {}}},\n",
            steps.map_or("null".into(), |s| s.to_string()),
            rate.map_or("null".into(), |r| format!("{r}")),
            per_core.map_or("null".into(), |r| format!("{r}")),
        ));
    }
    println!(
        "\n{:<48} {:>10} {:>6} {:>14} {:>18} {:>12} {:>10}",
        format!("whole process ({} binary)", cli_profile()?),
        "median",
        "runs",
        "in-process",
        "per realization",
        "peak RSS",
        "user CPU"
    );
    for p in &processes {
        println!(
            "{:<48} {:>10} {:>6} {:>14} {:>18} {:>12} {:>10}",
            p.name,
            human(p.median_s * 1e9),
            p.runs,
            p.in_process_s.map_or("-".into(), |t| human(t * 1e9)),
            p.per_realization_s.map_or("-".into(), |t| human(t * 1e9)),
            p.peak_rss_kb.map_or("-".into(), |k| format!("{:.0} MB", k as f64 / 1024.0)),
            p.user_cpu_s.map_or("-".into(), |t| human(t * 1e9)),
        );
        json.push_str(&format!(
            "    {{\"name\": \"{}\", \"median_ns\": {}, \"runs\": {}, \"in_process_s\": {}, \"per_realization_s\": {}, \"peak_rss_kb\": {}, \"user_cpu_s\": {}}},\n",
            p.name,
            p.median_s * 1e9,
            p.runs,
            p.in_process_s.map_or("null".into(), |t| t.to_string()),
            p.per_realization_s.map_or("null".into(), |t| t.to_string()),
            p.peak_rss_kb.map_or("null".into(), |k| k.to_string()),
            p.user_cpu_s.map_or("null".into(), |t| t.to_string()),
        ));
    }
    for line in scale_verdicts(&processes) {
        println!("{line}");
    }
    // the shipped binary against the benchmarks of the same work (issue 22: within 5%)
    for (process, bench, _) in COMPARED {
        let inside = processes.iter().find(|p| p.name == process).and_then(|p| p.in_process_s);
        let bench_ns = rows.iter().find(|(name, _)| name == bench).map(|(_, ns)| *ns);
        if let (Some(t), Some(ns)) = (inside, bench_ns) {
            println!(
                "{process}: in-process {} against {bench} {}{}: {:+.1}%",
                human(t * 1e9),
                human(ns),
                if processes_only || quick { "" } else { " (measured again just after the binary)" },
                (t * 1e9 / ns - 1.0) * 100.0
            );
        }
    }
    if json.ends_with(",\n") {
        json.truncate(json.len() - 2);
        json.push('\n');
    }
    json.push_str("  ]\n}\n");
    let path = target_dir().join("bench.json");
    std::fs::write(&path, json).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The shipped binary's runs and the benchmarks of the same work they are compared with (issue
/// 22 item 5): process, benchmark, and the bench target holding the benchmark (closed_loop in
/// airship-sim, study in airship-scenario).
const COMPARED: [(&str, &str, &str); 2] = [
    ("process/simulate_paper_nominal", "sim/paper_flight_60s_steps60000", "closed_loop"),
    ("process/uq_paper_n100_threads2", "study/paper_uq_n100_threads2_steps6000000", "study"),
];

/// One whole-process benchmark: the median wall time of `runs` runs of the CLI ([`build_cli`]), the
/// study's own time (`wall_time_s` of summary.json) and per realization, the peak RSS.
struct ProcessTiming {
    name: String,
    runs: usize,
    median_s: f64,
    in_process_s: Option<f64>,
    per_realization_s: Option<f64>,
    peak_rss_kb: Option<u64>,
    /// Median user CPU time of the runs (GNU time's `%U`).
    user_cpu_s: Option<f64>,
}

/// Issue 15's two ratios at scale, from `--scale`'s runs: the cost per realization at 10^4
/// against that at 100 (target: at most 15% above), and the 1 -> 2 thread speed-up at 10^4 (target:
/// at least 1.8) with the user CPU of the two runs beside it, which tells a host that gave less
/// than the whole second vCPU (the same CPU, a speed-up below 2) from work the second thread
/// added (more CPU).
fn scale_verdicts(processes: &[ProcessTiming]) -> Vec<String> {
    let find = |name: &str| processes.iter().find(|p| p.name == name);
    let mut lines = Vec::new();
    if let (Some(small), Some(large)) = (find("process/uq_paper_n100_threads2"), find("process/uq_paper_n10000_threads2"))
        && let (Some(a), Some(b)) = (small.per_realization_s, large.per_realization_s)
    {
        lines.push(format!(
            "cost per realization at 10^4 against 100 (2 threads, in-process): {:+.1}% (issue 15: at most +15%)",
            (b / a - 1.0) * 100.0
        ));
    }
    if let (Some(one), Some(two)) = (find("process/uq_paper_n10000_threads1"), find("process/uq_paper_n10000_threads2"))
        && let (Some(t1), Some(t2)) = (one.in_process_s, two.in_process_s)
    {
        let cpu = one.user_cpu_s.zip(two.user_cpu_s).map_or(String::new(), |(c1, c2)| {
            format!("; user CPU 2 threads / 1 thread {:.3} (near 1: the same work, and a speed-up below 2 is the host's share of the second vCPU)", c2 / c1)
        });
        lines.push(format!("1 -> 2 threads at 10^4: speed-up {:.2} in-process (issue 15: >= 1.8){cpu}", t1 / t2));
    }
    lines
}

/// Times the shipped binary as a user runs it, all default outputs written: `airship simulate
/// paper_nominal`, `airship uq` (the paper's 100 realizations, 2 threads), and with `scale` the
/// studies of 1 000 and 10 000 realizations. Peak RSS and user CPU from GNU time (`/usr/bin/time`) if present.
fn process_timings(quick: bool, scale: bool) -> Result<Vec<ProcessTiming>, String> {
    let bin = build_cli()?;
    let out = target_dir().join("bench-processes");
    let gnu_time = Path::new("/usr/bin/time").exists();
    let mut cases: Vec<(String, Vec<String>, usize, Option<usize>)> = vec![
        ("process/simulate_paper_nominal".into(), vec!["simulate".into(), "paper_nominal".into()], if quick { 3 } else { 21 }, None),
        ("process/uq_paper_n100_threads2".into(), vec!["uq".into(), "--threads".into(), "2".into()], if quick { 2 } else { 11 }, Some(100)),
    ];
    if scale {
        for (n, threads, runs) in [(1000usize, 2usize, 3usize), (10_000, 2, 1), (10_000, 1, 1)] {
            cases.push((
                format!("process/uq_paper_n{n}_threads{threads}"),
                ["uq", "--samples", &n.to_string(), "--threads", &threads.to_string()].iter().map(|s| s.to_string()).collect(),
                runs,
                Some(n),
            ));
        }
    }
    let mut timings = Vec::new();
    for (name, args, runs, n) in cases {
        let dir = out.join(name.replace('/', "_"));
        let (mut walls, mut inside, mut rss, mut user) = (Vec::new(), Vec::new(), None::<u64>, Vec::new());
        for _ in 0..runs {
            let _ = std::fs::remove_dir_all(&dir);
            let mut cmd = if gnu_time {
                let mut c = Command::new("/usr/bin/time");
                c.args(["-f", "%M %U"]).arg(&bin);
                c
            } else {
                Command::new(&bin)
            };
            cmd.args(&args).args(["--quiet", "--out"]).arg(&dir);
            let t0 = std::time::Instant::now();
            let o = cmd.output().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
            walls.push(t0.elapsed().as_secs_f64());
            if !o.status.success() {
                return Err(format!("{cmd:?} failed: {}", String::from_utf8_lossy(&o.stderr)));
            }
            if gnu_time {
                // GNU time's line, the last of stderr: peak RSS in KiB, user CPU in seconds
                let stderr = String::from_utf8_lossy(&o.stderr);
                let mut fields = stderr.lines().last().unwrap_or("").split_whitespace();
                rss = rss.max(fields.next().and_then(|f| f.parse::<u64>().ok()));
                user.extend(fields.next().and_then(|f| f.parse::<f64>().ok()));
            }
            if let Some(t) = std::fs::read_to_string(dir.join("summary.json")).ok().and_then(|text| json_number_field(&text, "wall_time_s"))
            {
                inside.push(t);
            }
        }
        let in_process_s = (!inside.is_empty()).then(|| median(&mut inside));
        timings.push(ProcessTiming {
            name,
            runs,
            median_s: median(&mut walls),
            in_process_s,
            per_realization_s: n.zip(in_process_s).map(|(n, t)| t / n as f64),
            peak_rss_kb: rss,
            user_cpu_s: (!user.is_empty()).then(|| median(&mut user)),
        });
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(timings)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Runs the criterion benchmarks and returns their medians, by name.
fn criterion_benches(quick: bool, started: std::time::SystemTime) -> Result<Vec<(String, f64)>, String> {
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root()).arg("bench");
    if quick {
        // the test profile: the dependencies `cargo test` built, no fat-LTO link per benchmark
        cmd.args(["--profile", "test"]);
    }
    cmd.args([
        "--workspace",
        "--bench",
        "plant",
        "--bench",
        "control",
        "--bench",
        "closed_loop",
        "--bench",
        "study",
        "--bench",
        "stats",
        "--",
    ]);
    if quick {
        cmd.env("AIRSHIP_BENCH_QUICK", "1");
        cmd.args(["--warm-up-time", "0.1", "--measurement-time", "0.3", "--sample-size", "10"]);
    }
    run(&mut cmd)?;
    Ok(criterion_estimates(started))
}

/// The median of every benchmark under `target/criterion` measured at or after `since`, by name.
fn criterion_estimates(since: std::time::SystemTime) -> Vec<(String, f64)> {
    let crit = target_dir().join("criterion");
    let mut rows = Vec::new();
    collect_estimates(&crit, &crit, since, &mut rows);
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    rows
}

/// RK4 steps done by one iteration of a benchmark, from its name (`..._steps<N>...`).
fn steps_of(name: &str) -> Option<u64> {
    let i = name.find("steps")?;
    let digits: String = name[i + 5..].chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}

fn human(ns: f64) -> String {
    if ns < 1e3 {
        format!("{ns:.1} ns")
    } else if ns < 1e6 {
        format!("{:.2} µs", ns / 1e3)
    } else if ns < 1e9 {
        format!("{:.2} ms", ns / 1e6)
    } else {
        format!("{:.3} s", ns / 1e9)
    }
}

fn collect_estimates(base: &Path, dir: &Path, since: std::time::SystemTime, rows: &mut Vec<(String, f64)>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            let est = p.join("new/estimates.json");
            if est.exists() {
                let fresh = std::fs::metadata(&est).and_then(|m| m.modified()).is_ok_and(|t| t >= since);
                if fresh
                    && let Ok(text) = std::fs::read_to_string(&est)
                    && let Some(m) = median_of(&text)
                {
                    let name = p.strip_prefix(base).map_or(p.display().to_string(), |r| r.display().to_string());
                    rows.push((name, m));
                }
            } else if p.file_name().is_some_and(|n| n != "report") {
                collect_estimates(base, &p, since, rows);
            }
        }
    }
}

/// The median point estimate (ns) in a criterion `estimates.json`.
fn median_of(text: &str) -> Option<f64> {
    let i = text.find("\"median\"")?;
    let rest = &text[i..];
    let j = rest.find("\"point_estimate\":")? + "\"point_estimate\":".len();
    let num: String =
        rest[j..].chars().skip_while(|c| c.is_whitespace()).take_while(|c| c.is_ascii_digit() || ".eE+-".contains(*c)).collect();
    num.parse().ok()
}

/// One column of [`column_differences`]: its name (from `b`'s header), its scale (the largest
/// finite |value| of `a`) and the largest |a - b| over its rows.
struct ColumnDifference {
    name: String,
    scale: f64,
    max_diff: f64,
}

impl ColumnDifference {
    /// The difference relative to the column's scale (the difference itself for a zero scale).
    fn relative(&self) -> f64 {
        if self.scale > 0.0 { self.max_diff / self.scale } else { self.max_diff }
    }
}

/// Column by column, position by position, the largest difference between two tables of the
/// same shape (header row first). Numbers compare by value: NaN against NaN is no difference,
/// NaN against anything else an infinite one (`f64::max` would drop it), equal infinities none;
/// other cells must be equal text, else the error names the column and the row.
fn column_differences(a: &[Vec<String>], b: &[Vec<String>]) -> Result<Vec<ColumnDifference>, String> {
    let header = b.first().ok_or("the table is empty")?;
    let mut out = Vec::with_capacity(header.len());
    for (j, name) in header.iter().enumerate() {
        let (mut scale, mut max_diff) = (0.0f64, 0.0f64);
        for (r, (ra, rb)) in a.iter().zip(b).enumerate().skip(1) {
            let (x, y) = (ra.get(j).map_or("", String::as_str), rb.get(j).map_or("", String::as_str));
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => {
                    if x.is_finite() {
                        scale = scale.max(x.abs());
                    }
                    let d = if x == y || (x.is_nan() && y.is_nan()) { 0.0 } else { (x - y).abs() };
                    max_diff = max_diff.max(if d.is_nan() { f64::INFINITY } else { d });
                }
                _ if x == y => {}
                _ => return Err(format!("{name}, row {r}: {x:?} vs {y:?}")),
            }
        }
        out.push(ColumnDifference { name: name.clone(), scale, max_diff });
    }
    Ok(out)
}

/// `cargo xtask compare OLD.csv NEW.csv [--rel R] [--abs A]`: column by column, the largest
/// difference against the column's scale (its largest finite |value| in OLD). A column passes if
/// `max |new - old| <= R scale + A` (defaults R = 1e-12, A = 0); NaN equals only NaN; text
/// columns must be equal. Made to check that an optimisation leaves `timeseries.csv` or
/// `stats.csv` unchanged.
fn compare(c: &CompareArgs) -> Result<(), String> {
    let (old, new, rel, abs) = (&c.old, &c.new, c.rel, c.abs);
    for (name, v) in [("--rel", rel), ("--abs", abs)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} {v}: expected a finite number >= 0"));
        }
    }
    let read = |f: &str| -> Result<Vec<Vec<String>>, String> {
        let text = std::fs::read_to_string(f).map_err(|e| format!("{f}: {e}"))?;
        Ok(text.lines().map(|l| l.split(',').map(str::to_string).collect()).collect())
    };
    let (a, b) = (read(old)?, read(new)?);
    let same_header = a.first() == b.first() || (c.positional && a.first().map(Vec::len) == b.first().map(Vec::len));
    if !same_header || a.len() != b.len() {
        return Err(format!("{old} and {new} differ in their header or row count ({} vs {} rows)", a.len(), b.len()));
    }
    let mut columns = column_differences(&a, &b).map_err(|e| format!("{new}: {e}"))?;
    let failed: Vec<&str> = columns.iter().filter(|c| c.max_diff > rel * c.scale + abs).map(|c| c.name.as_str()).collect();
    let failed = failed.join(", ");
    columns.sort_by(|x, y| y.relative().total_cmp(&x.relative()));
    println!("{:<28} {:>12} {:>12} {:>12}", "column", "scale", "max |diff|", "diff/scale");
    for c in columns.iter().take(12) {
        println!("{:<28} {:>12.4e} {:>12.3e} {:>12.3e}", c.name, c.scale, c.max_diff, c.relative());
    }
    let identical = columns.iter().all(|c| c.max_diff == 0.0);
    if failed.is_empty() {
        println!(
            "{}: within {rel:e} x scale + {abs:e} in every column ({} columns, {} rows){}",
            new,
            columns.len(),
            a.len() - 1,
            if identical { ", identical values" } else { "" }
        );
        Ok(())
    } else {
        Err(format!("beyond {rel:e} x scale + {abs:e} in {failed}"))
    }
}

/// The project's tasks.
#[derive(clap::Parser)]
#[command(
    name = "cargo xtask",
    bin_name = "cargo xtask",
    about = "The airship project's tasks: the paper study, convergence, benchmarks, comparisons",
    after_help = "Environment:\n  AIRSHIP_CLI_PROFILE  the cargo profile uq, converge and bench build the CLI in (default release;\n                       CI sets dev, which after `cargo test --workspace` needs no build)\n  CARGO_TARGET_DIR     where cargo builds and where the outputs under target/ go"
)]
struct Xtask {
    #[command(subcommand)]
    task: Task,
}

#[derive(clap::Subcommand)]
enum Task {
    /// Build the CLI (in release; see AIRSHIP_CLI_PROFILE below) and run a study (default: the paper's, built-in paper_uq);
    /// outputs in TARGET_DIR/uq/SCENARIO/ unless --out is given.
    #[command(
        after_help = "Examples:\n  cargo xtask uq\n  cargo xtask uq --scenario paper_uq_compare\n  cargo xtask uq --out /tmp/study -- --samples 400 --threads 2"
    )]
    Uq(UqArgs),
    /// Run a study with --max realizations and report the n from which delta_p and delta_a
    /// (eqs. 61-62) stay within 1% of their final value; fails if one settles only in the last quarter.
    #[command(after_help = "Example:\n  cargo xtask converge --max 400")]
    Converge(ConvergeArgs),
    /// Run the criterion benchmarks and write TARGET_DIR/bench.json with the medians.
    #[command(after_help = "Examples:\n  cargo xtask bench\n  cargo xtask bench --quick\n  cargo xtask bench --processes-only --scale")]
    Bench {
        /// A short run that catches breakage (does not judge speed): the benchmarks are built
        /// with the `test` profile (no LTO; shares the build of `cargo test`), run briefly.
        #[arg(long)]
        quick: bool,
        /// Also time the studies at scale as whole processes: 1 000 realizations on 2 threads
        /// and 10 000 on 1 and 2 threads, with peak memory (about 3 minutes on 2 cores).
        #[arg(long)]
        scale: bool,
        /// Only the whole-process timings (no criterion benchmarks).
        #[arg(long)]
        processes_only: bool,
    },
    /// Run the coverage-guided fuzz targets (libFuzzer, built with cargo fuzz's instrumentation
    /// on the stable toolchain, no sanitizer; cargo fuzz itself is not needed) for --minutes
    /// each; seeds from the shipped scenarios and a small study's shards; a crash, hang (> 10 s) or allocation over 512 MB
    /// fails the task with the input saved under fuzz/artifacts/.
    #[command(after_help = "Examples:\n  cargo xtask fuzz --minutes 10\n  cargo xtask fuzz --minutes 0.5 --target shard_decode")]
    Fuzz(FuzzArgs),
    /// Compare two CSV outputs column by column against each column's scale (its largest finite
    /// |value| in OLD): a column passes if max |new - old| <= REL x scale + ABS; NaN equals only NaN
    /// (a NaN on one side fails the column); text columns must be equal.
    #[command(after_help = "Example:\n  cargo xtask compare old/stats.csv new/stats.csv --rel 1e-12")]
    Compare(CompareArgs),
}

#[derive(clap::Args)]
struct UqArgs {
    /// Scenario file or built-in name.
    #[arg(long, default_value = "paper_uq")]
    scenario: String,
    /// Output directory (default TARGET_DIR/uq/SCENARIO).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print nothing on success.
    #[arg(long)]
    quiet: bool,
    /// Further arguments for `airship uq` (after `--`), e.g. -- --samples 400 --threads 2.
    #[arg(last = true)]
    rest: Vec<String>,
}

#[derive(clap::Args)]
struct ConvergeArgs {
    /// Scenario file or built-in name.
    #[arg(long, default_value = "paper_uq")]
    scenario: String,
    /// Realizations of the study.
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u64).range(2..))]
    max: u64,
    /// Output directory (default TARGET_DIR/uq/SCENARIO/converge).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Further arguments for `airship uq` (after `--`).
    #[arg(last = true)]
    rest: Vec<String>,
}

#[derive(clap::Args)]
struct FuzzArgs {
    /// Minutes per target.
    #[arg(long, default_value_t = 1.0)]
    minutes: f64,
    /// Only this target (default: all).
    #[arg(long, value_parser = FUZZ_TARGETS)]
    target: Option<String>,
    /// Build the targets at opt-level 1 in 16 codegen units instead of opt-level 3 in one (cargo
    /// fuzz's choice): a much shorter build for somewhat fewer executions per second (what CI's
    /// short campaign uses; 8 s of scenario_json: 95 300 executions against 97 900).
    #[arg(long)]
    fast_build: bool,
}

/// The fuzz targets of `fuzz/fuzz_targets/`.
const FUZZ_TARGETS: [&str; 4] = ["scenario_json", "samples_csv", "shard_decode", "shard_merge"];

/// Seeds for each target: the shipped scenarios, a samples.csv and a small study's shards (and
/// their concatenations for the merge target), written under `TARGET_DIR/fuzz-seeds/`.
fn fuzz_seeds() -> Result<PathBuf, String> {
    let seeds = target_dir().join("fuzz-seeds");
    let _ = std::fs::remove_dir_all(&seeds);
    let dir = |t: &str| -> Result<PathBuf, String> {
        let d = seeds.join(t);
        std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
        Ok(d)
    };
    let w = |p: PathBuf, b: &[u8]| std::fs::write(&p, b).map_err(|e| format!("{}: {e}", p.display()));
    for e in std::fs::read_dir(root().join("scenarios")).map_err(|e| e.to_string())?.flatten() {
        w(dir("scenario_json")?.join(e.file_name()), &std::fs::read(e.path()).map_err(|e| e.to_string())?)?;
    }
    let bin = build_cli()?;
    let work = target_dir().join("fuzz-work");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).map_err(|e| e.to_string())?;
    // a small study: 4 realizations of 0.3 s, in two shards and whole
    let text = std::fs::read_to_string(root().join("scenarios/paper_uq.json")).map_err(|e| e.to_string())?;
    let small = text.replacen("\"t_final_s\": 60.0", "\"t_final_s\": 0.3", 1).replacen("\"samples\": 100", "\"samples\": 4", 1);
    let scen = work.join("small.json");
    w(scen.clone(), small.as_bytes())?;
    for shard in ["0/2", "1/2"] {
        run(Command::new(&bin).arg("uq").arg(&scen).args(["--quiet", "--shard", shard, "--out"]).arg(&work))?;
    }
    run(Command::new(&bin).arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(work.join("whole")))?;
    w(dir("samples_csv")?.join("samples.csv"), &std::fs::read(work.join("whole/samples.csv")).map_err(|e| e.to_string())?)?;
    w(dir("samples_csv")?.join("draws.csv"), b"temperature_K,pressure_Pa,wind_speed_m_s,wind_direction_deg\n293.15,101325,2,90\n")?;
    let a = std::fs::read(work.join("shard-0-of-2.shard")).map_err(|e| e.to_string())?;
    let b = std::fs::read(work.join("shard-1-of-2.shard")).map_err(|e| e.to_string())?;
    // whole files, and without their 32-byte trailer (the targets append a valid one)
    let (a0, b0) = (&a[..a.len() - 32], &b[..b.len() - 32]);
    for (name, bytes) in [("shard0", &a[..]), ("shard1", &b[..]), ("shard0_body", a0), ("shard1_body", b0)] {
        w(dir("shard_decode")?.join(name), bytes)?;
    }
    // the merge target splits its input at byte 0's share of the rest
    let cut = ((a0.len() * 255).div_ceil(a0.len() + b0.len())).min(255) as u8;
    let mut ab = vec![cut];
    ab.extend_from_slice(a0);
    ab.extend_from_slice(b0);
    w(dir("shard_merge")?.join("pair"), &ab)?;
    Ok(seeds)
}

/// The rustc flags of a libFuzzer build without sanitizer: the coverage instrumentation
/// cargo fuzz (0.12-0.13) passes by default (inline 8-bit counters, PC table, traced
/// comparisons, stack depth, branch folding off) and `--cfg fuzzing`. All are stable `-C`
/// options, so the targets build with a plain `cargo build` on the stable toolchain and nothing
/// has to be installed.
const FUZZ_RUSTFLAGS: [&str; 9] = [
    "-Cpasses=sancov-module",
    "-Cllvm-args=-sanitizer-coverage-level=4",
    "-Cllvm-args=-sanitizer-coverage-inline-8bit-counters",
    "-Cllvm-args=-sanitizer-coverage-pc-table",
    "-Cllvm-args=-sanitizer-coverage-trace-compares",
    "-Cllvm-args=-simplifycfg-branch-fold-threshold=0",
    "-Cllvm-args=-sanitizer-coverage-stack-depth",
    "--cfg",
    "fuzzing",
];

/// Builds the fuzz targets (release, line tables; opt-level 3 in one codegen unit as cargo fuzz
/// does, or opt-level 1 in 16 with `fast_build`) into TARGET_DIR/fuzz-build and returns the directory of the binaries.
fn build_fuzz_targets(a: &FuzzArgs, targets: &[&str]) -> Result<PathBuf, String> {
    let triple = host_triple()?;
    let dir = target_dir().join("fuzz-build");
    let mut flags = FUZZ_RUSTFLAGS.join(" ");
    if let Ok(more) = std::env::var("RUSTFLAGS") {
        flags.push(' ');
        flags.push_str(&more);
    }
    let (opt_level, units) = if a.fast_build { (1, 16) } else { (3, 1) };
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root().join("fuzz"))
        .env("RUSTFLAGS", flags)
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .args(["build", "--quiet", "--release", "--config", "profile.release.debug=\"line-tables-only\"", "--target", &triple])
        .arg("--config")
        .arg(format!("profile.release.opt-level={opt_level}"))
        .arg("--config")
        .arg(format!("profile.release.codegen-units={units}"))
        .arg("--target-dir")
        .arg(&dir);
    for t in targets {
        cmd.args(["--bin", t]);
    }
    run(&mut cmd).map_err(|e| format!("the fuzz targets do not build: {e}"))?;
    Ok(dir.join(triple).join("release"))
}

/// The host's target triple, from `rustc -vV` (the targets are built with `--target`, so that
/// the instrumentation flags reach neither build scripts nor proc macros).
fn host_triple() -> Result<String, String> {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(&rustc).arg("-vV").output().map_err(|e| format!("cannot start {rustc} -vV: {e}"))?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .ok_or_else(|| format!("{rustc} -vV did not name the host triple"))
}

fn fuzz(a: &FuzzArgs) -> Result<(), String> {
    if !(a.minutes.is_finite() && a.minutes > 0.0) {
        return Err(format!("--minutes {}: expected a number of minutes > 0", a.minutes));
    }
    let targets: Vec<&str> = match &a.target {
        Some(t) => vec![t.as_str()],
        None => FUZZ_TARGETS.to_vec(),
    };
    let bins = build_fuzz_targets(a, &targets)?;
    let seeds = fuzz_seeds()?;
    let fuzz_dir = root().join("fuzz");
    let seconds = (a.minutes * 60.0).round().max(1.0) as u64;
    let mut rows = Vec::new();
    for t in targets {
        let corpus = target_dir().join("fuzz-corpus").join(t);
        std::fs::create_dir_all(&corpus).map_err(|e| e.to_string())?;
        let artifacts = fuzz_dir.join("artifacts").join(t);
        std::fs::create_dir_all(&artifacts).map_err(|e| format!("{}: {e}", artifacts.display()))?;
        eprintln!("xtask fuzz: {t} for {seconds} s");
        let out = Command::new(bins.join(t))
            .arg(format!("-artifact_prefix={}/", artifacts.display()))
            .args([format!("-max_total_time={seconds}"), "-timeout=10".into(), "-rss_limit_mb=2048".into(), "-malloc_limit_mb=512".into()])
            .arg(&corpus)
            .arg(seeds.join(t))
            .output()
            .map_err(|e| format!("cannot start the fuzz target {t}: {e}"))?;
        let err = String::from_utf8_lossy(&out.stderr);
        let runs = err.lines().rev().find_map(|l| l.strip_prefix("Done ").and_then(|r| r.split_whitespace().next()).map(str::to_string));
        if !out.status.success() {
            // the panic and libFuzzer's summary, not the input's bytes
            let tail: Vec<String> = err
                .lines()
                .filter(|l| {
                    l.contains("panicked")
                        || l.contains("ERROR")
                        || l.contains("SUMMARY")
                        || l.contains("artifact")
                        || l.starts_with("thread")
                })
                .map(|l| l.chars().take(300).collect())
                .collect();
            return Err(format!("{t}: the fuzzer found a failure (input under fuzz/artifacts/{t}/):\n{}", tail.join("\n")));
        }
        let corpus_len = std::fs::read_dir(&corpus).map_or(0, |d| d.count());
        let runs = runs.unwrap_or_else(|| "?".into());
        // said as soon as known: a failure in a later target does not lose it
        eprintln!("xtask fuzz: {t}: {runs} executions in {seconds} s, corpus {corpus_len} inputs, no failure");
        rows.push((t.to_string(), runs, corpus_len));
    }
    println!("{:<16} {:>14} {:>8}  ({seconds} s each, no failure)", "target", "executions", "corpus");
    let mut json = String::from("{\n  \"seconds_per_target\": ");
    json.push_str(&format!("{seconds},\n  \"targets\": [\n"));
    for (i, (t, runs, n)) in rows.iter().enumerate() {
        println!("{t:<16} {runs:>14} {n:>8}");
        json.push_str(&format!(
            "    {{\"target\": \"{t}\", \"executions\": {runs}, \"corpus\": {n}}}{}\n",
            if i + 1 < rows.len() { "," } else { "" }
        ));
    }
    json.push_str("  ]\n}\n");
    let path = target_dir().join("fuzz.json");
    std::fs::write(&path, json).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The reference CSV.
    old: String,
    /// The CSV to check.
    new: String,
    /// Allowed difference relative to the column's scale.
    #[arg(long, default_value_t = 1e-12)]
    rel: f64,
    /// Allowed absolute difference.
    #[arg(long, default_value_t = 0.0)]
    abs: f64,
    /// Match columns by position even where the header names differ (the same number of columns
    /// is still required), e.g. against a build from before a column rename; NEW's names are shown.
    #[arg(long)]
    positional: bool,
}

fn main() -> ExitCode {
    let cli = <Xtask as clap::Parser>::parse();
    let (name, result) = match &cli.task {
        Task::Uq(a) => ("uq", uq(a)),
        Task::Converge(a) => ("converge", converge(a)),
        Task::Bench { quick, scale, processes_only } => ("bench", bench(*quick, *scale, *processes_only)),
        Task::Compare(c) => ("compare", compare(c)),
        Task::Fuzz(a) => ("fuzz", fuzz(a)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {name}: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(name: &str, n: usize, in_process_s: f64, user_cpu_s: Option<f64>) -> ProcessTiming {
        ProcessTiming {
            name: name.into(),
            runs: 1,
            median_s: in_process_s + 0.5,
            in_process_s: Some(in_process_s),
            per_realization_s: Some(in_process_s / n as f64),
            peak_rss_kb: None,
            user_cpu_s,
        }
    }

    #[test]
    fn the_scale_verdicts_are_the_ratios_of_the_runs() {
        let runs = [
            timing("process/uq_paper_n100_threads2", 100, 0.3, Some(0.6)),
            timing("process/uq_paper_n10000_threads2", 10_000, 33.0, Some(66.0)),
            timing("process/uq_paper_n10000_threads1", 10_000, 60.0, Some(64.0)),
        ];
        let lines = scale_verdicts(&runs);
        assert_eq!(lines.len(), 2, "{lines:?}");
        // 3.3 ms against 3.0 ms a realization; 60 s / 33 s; 66 s / 64 s of CPU
        assert!(lines[0].contains("+10.0%"), "{}", lines[0]);
        assert!(lines[1].contains("speed-up 1.82") && lines[1].contains("1 thread 1.031"), "{}", lines[1]);
        // without the 1-thread run (no --scale) nothing is said of the speed-up
        assert_eq!(scale_verdicts(&runs[..1]), Vec::<String>::new());
        let without_cpu = [
            timing("process/uq_paper_n10000_threads2", 10_000, 33.0, None),
            timing("process/uq_paper_n10000_threads1", 10_000, 60.0, None),
        ];
        assert!(!scale_verdicts(&without_cpu)[0].contains("CPU"));
    }

    fn table(rows: &[&str]) -> Vec<Vec<String>> {
        rows.iter().map(|r| r.split(',').map(str::to_string).collect()).collect()
    }

    fn diffs(a: &[&str], b: &[&str]) -> Vec<(String, f64, f64)> {
        column_differences(&table(a), &table(b)).unwrap().into_iter().map(|c| (c.name, c.scale, c.max_diff)).collect()
    }

    #[test]
    fn equal_tables_differ_nowhere_and_the_scale_is_the_largest_finite_value() {
        let t = ["t_s,x_m", "0,-3.5", "1,inf", "2,2"];
        assert_eq!(diffs(&t, &t), vec![("t_s".into(), 2.0, 0.0), ("x_m".into(), 3.5, 0.0)]);
    }

    #[test]
    fn a_nan_on_one_side_only_is_an_infinite_difference() {
        // f64::max(d, NaN) is d: a NaN that appeared (or vanished) must not pass as no change
        let old = ["a,b,c", "1,NaN,NaN", "2,5,inf"];
        let new = ["a,b,c", "NaN,NaN,1", "2,5,inf"];
        let d = diffs(&old, &new);
        assert_eq!(d[0].2, f64::INFINITY);
        assert_eq!(d[1].2, 0.0, "NaN in both is no change");
        assert_eq!(d[2].2, f64::INFINITY);
    }

    #[test]
    fn the_largest_difference_of_each_column() {
        let d = diffs(&["x,y", "1,10", "2,20"], &["x,y", "1.5,10", "1.75,20.125"]);
        assert_eq!(d, vec![("x".into(), 2.0, 0.5), ("y".into(), 20.0, 0.125)]);
    }

    #[test]
    fn text_cells_must_be_equal() {
        assert!(column_differences(&table(&["k,v", "a,1"]), &table(&["k,v", "a,1"])).is_ok());
        let e = column_differences(&table(&["k,v", "a,1"]), &table(&["k,v", "b,1"])).err().unwrap();
        assert!(e.contains("k, row 1"), "{e}");
    }

    #[test]
    fn the_executable_of_a_cargo_artifact_message() {
        let bin = r#"{"reason":"compiler-artifact","target":{"kind":["bin"],"name":"airship"},"filenames":["/a b/t\\x/release/airship"],"executable":"/a b/t\\x/release/airship","fresh":true}"#;
        let lib = r#"{"reason":"compiler-artifact","target":{"kind":["lib"]},"executable":null,"fresh":true}"#;
        assert_eq!(json_string_field(bin, "executable").as_deref(), Some(r"/a b/t\x/release/airship"));
        assert_eq!(json_string_field(lib, "executable"), None);
    }

    #[test]
    fn medians_and_step_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(steps_of("sim/paper_flight_60s_steps60000"), Some(60_000));
        assert_eq!(steps_of("stats/fold_exact_64records"), None);
        let est = r#"{"mean":{"point_estimate":9.0},"median":{"confidence_interval":{"lower_bound":1.0},"point_estimate":36150000.5,"standard_error":2.0}}"#;
        assert_eq!(median_of(est), Some(36_150_000.5));
    }

    #[test]
    fn a_series_settles_where_it_last_enters_the_band() {
        // within 1% of the last value (100) from the fourth value on (98 is outside): n = 4
        assert_eq!(settled_at(&[50.0, 99.5, 98.0, 100.5, 99.2, 100.0], 0.01), 4);
        assert_eq!(settled_at(&[1.0], 0.01), 1);
        // a NaN is outside the band (before, NaN > tol was false and it counted as settled)
        assert_eq!(settled_at(&[100.0, f64::NAN, 100.0, 100.0], 0.01), 3);
        assert_eq!(settled_at(&[f64::NAN, f64::NAN, f64::NAN], 0.01), 3);
        assert_eq!(settled_at(&[0.0, 0.0], 0.01), 2);
    }
}
