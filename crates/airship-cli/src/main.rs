//! `airship` — simulate, study and certify the hexa-rotor airship from JSON scenarios.
//!
//! Exit status: 0 success, 1 run failure, 2 bad input (scenario, CSV, arguments), 130 interrupted.

/// Appends a line to what the command prints on stdout (written once, at the end, by [`flush_stdout`]).
macro_rules! outln {
    ($($t:tt)*) => { $crate::stdout_push(format!($($t)*) + "\n") };
}
/// A line on stderr (errors, warnings, progress). A stderr that cannot be written (a closed
/// pipe) loses the line instead of panicking, so the exit status still tells what happened.
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}
/// Appends text to what the command prints on stdout.
macro_rules! out {
    ($($t:tt)*) => { $crate::stdout_push(format!($($t)*)) };
}

mod atomic;
mod figures;
mod intervals;
mod output;
mod plot;
mod progress;
mod reliability_cmd;
mod report;
mod sensitivity_cmd;
mod shard_io;
mod study_cmd;
mod summary;
mod tune_cmd;
mod vtol_cmd;

use airship_scenario::{AnyScenario, AnyValidated, ScenarioError, ValidatedScenario, builtin};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const LONG_VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (git ", env!("AIRSHIP_GIT_REV"), ")");

/// Simulate, control and certify multi-rotor airships under uncertainty.
#[derive(Parser)]
#[command(name = "airship", version = LONG_VERSION, about, long_about = None,
    after_help = "Exit status: 0 success, 1 run failure, 2 bad input, 3 a requirement failed (simulate --check), 130 interrupted.\n\nExamples:\n  airship simulate paper_nominal --out out/nominal\n  airship uq --out out/paper_uq\n  airship list")]
struct Cli {
    /// Print nothing on success (errors still go to stderr).
    #[arg(long, global = true)]
    quiet: bool,
    /// Print a machine-readable summary (JSON) on stdout.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly one scenario and write timeseries.csv, summary.json and figures.
    #[command(
        after_help = "Example:\n  airship simulate scenarios/paper_nominal.json --out out/nominal\n  airship simulate open_loop_rotor_step --out out/open_loop"
    )]
    Simulate {
        /// Scenario file, or the name of a built-in (see `airship list`).
        scenario: String,
        /// Output directory (created if needed).
        #[arg(long, default_value = "out/simulate")]
        out: PathBuf,
        /// Exit with status 3 if any requirement fails (the outputs are still written), so a
        /// pipeline can gate on the scenario's requirements.
        #[arg(long)]
        check: bool,
    },
    /// Run the Monte Carlo study of a scenario: stats.csv, convergence.csv, samples.csv, summary.json, figures, report.html.
    #[command(
        after_help = "With no scenario, runs the paper's study (built-in paper_uq).\n\nExamples:\n  airship uq --out out/paper_uq\n  airship uq scenarios/paper_uq.json --samples 1000 --sampler sobol --threads 2 --out out/sobol\n  airship uq paper_uq --samples-from out/paper_uq/samples.csv --out out/replay"
    )]
    Uq {
        /// Scenario file or built-in name (default: paper_uq).
        scenario: Option<String>,
        /// Output directory (created if needed).
        #[arg(long, default_value = "out/uq")]
        out: PathBuf,
        /// Number of realizations (overrides uq.samples).
        #[arg(long)]
        samples: Option<usize>,
        /// Seed (overrides uq.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (0: all cores; at most 1024; never more than the batches of work).
        /// Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Realizations flown together in SIMD lanes, 1-8 (default 4, the fastest; 1 flies each
        /// on its own; 5-8 fly a slower loop shared by every controller). Results do not
        /// depend on it.
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
        lanes: Option<u8>,
        /// Design: mc (plain Monte Carlo, the paper's), lhs, sobol (overrides uq.sampler).
        #[arg(long, value_parser = ["mc", "lhs", "sobol"])]
        sampler: Option<String>,
        /// Run exactly the realizations of this CSV (columns temperature_K, pressure_Pa), in file order.
        #[arg(long)]
        samples_from: Option<PathBuf>,
        /// Run only block I of N (contiguous realizations) and write DIR/shard-I-of-N.shard for `airship merge`.
        /// I or N may be `env` (SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT, JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Continue an interrupted run from DIR/checkpoint*.shard (same arguments as the first run).
        #[arg(long)]
        resume: bool,
        /// Write a checkpoint every this many seconds of wall time (0: only on SIGINT/SIGTERM/SIGHUP),
        /// so a killed run (SIGKILL, a node crash) loses at most that much; `--resume` continues it.
        #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
        checkpoint_every: f64,
        /// Per-time quantiles: exact (every value kept) or sketch (bounded memory, 99% rank error
        /// 0.5% of n at 1 000 realizations, 0.9% at 10 000, 1.5% at 100 000; the same bits for any
        /// threads and shards). Default: exact within uq.quantile_budget_mib, else sketch.
        #[arg(long, value_parser = ["exact", "sketch"])]
        quantiles: Option<String>,
        /// Replace the outputs of a different study (another scenario, seed, sampler or sample
        /// count) found in --out; without it such a directory is refused. A rerun of the same
        /// study replaces its own outputs either way.
        #[arg(long)]
        force: bool,
        /// Refuse what is otherwise only warned about: a Sobol' design whose size is not a
        /// power of two (its points are balanced only in powers of two).
        #[arg(long)]
        strict: bool,
        /// Test hook: behave as if interrupted once this many realizations are done.
        #[arg(long, hide = true)]
        stop_after: Option<usize>,
        /// Test hook: make these realization indices diverge (NaN initial velocity).
        #[arg(long, hide = true, value_delimiter = ',')]
        inject_fault: Vec<usize>,
    },
    /// Tune a scenario's gains (any fields) for the whole envelope: minimise a risk measure of a
    /// requirement's metric over the uncertain inputs under chance constraints (the scenario's
    /// `tune` block). Writes tuned.json, tune.json, trials.csv, fig_tune_convergence.svg, report.html.
    #[command(
        after_help = "Every candidate flies the same realizations (the study's first tune.samples at uq.seed); the search is a particle swarm then Nelder-Mead on the candidates' risk measure plus a penalty on the chance constraints' shortfall; the start design (the scenario's own values) and the chosen one then fly an independent validation sample (tune.validation_samples at tune.validation_seed). Every candidate is saved in DIR/tune_journal.json as it is flown; --resume replays it. docs/tuning.md.\n\nExamples:\n  airship tune scenarios/tune_santos_cunha.json --out out/tune\n  airship tune my.json --budget 4000 --samples 50 --validation-samples 500 --threads 2"
    )]
    Tune {
        /// Scenario file or built-in name (it needs uq and tune blocks).
        scenario: String,
        /// Output directory (created if needed).
        #[arg(long, default_value = "out/tune")]
        out: PathBuf,
        /// Flights the search may spend (overrides tune.budget_flights).
        #[arg(long)]
        budget: Option<usize>,
        /// Realizations per candidate (overrides tune.samples).
        #[arg(long)]
        samples: Option<usize>,
        /// Realizations of the validation sample (overrides tune.validation_samples).
        #[arg(long)]
        validation_samples: Option<usize>,
        /// Worker threads (0: all cores; at most 1024). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Realizations flown together in SIMD lanes, 1-8 (default 4, the fastest). Results do
        /// not depend on it.
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
        lanes: Option<u8>,
        /// Continue an interrupted search from DIR/tune_journal.json (same scenario and options).
        #[arg(long)]
        resume: bool,
        /// Replace another search's journal found in DIR (without it, such a directory is refused).
        #[arg(long)]
        force: bool,
    },
    /// P(a requirement is violated) by subset simulation: rare events (1e-3 to 1e-7) in a few
    /// thousand flights, with an interval. Writes reliability.json, levels.csv,
    /// fig_reliability_levels.svg and report.html.
    #[command(
        after_help = "The limit state is the requirement's margin (violated when <= 0) on the flight of the scenario's driver, as a function of the scenario's uncertain inputs (uq.uncertain, uq.inputs) mapped from standard-normal coordinates through their priors and copula. A wind's turbulence is realization 0's for every flight. Levels: N flights each; the p0 N lowest margins seed N p0 Markov chains of 1/p0 states (adaptive conditional sampling) for the next level, until a level's threshold reaches 0.\n\nExamples:\n  airship reliability scenarios/design_envelope.json --requirement hold\n  airship reliability my.json --requirement final_altitude --per-level 2000 --p0 0.1 --seed 7"
    )]
    Reliability {
        /// Scenario file or built-in name (it needs a uq block with uncertain inputs).
        scenario: String,
        /// The requirement (default: the first stated in the scenario).
        #[arg(long)]
        requirement: Option<String>,
        /// Flights per level, N (N p0 must be a whole number dividing N).
        #[arg(long, default_value_t = 1000)]
        per_level: usize,
        /// Level probability p0, in (0, 0.5].
        #[arg(long, default_value_t = 0.1)]
        p0: f64,
        /// Largest number of levels (the estimate is an upper bound if reached): P >= p0^levels is reachable.
        #[arg(long, default_value_t = 12)]
        max_levels: usize,
        /// Seed of the chains (default: the scenario's uq.seed). Results do not depend on --threads.
        #[arg(long)]
        seed: Option<u64>,
        /// Flights of importance sampling after the subset levels, around the last level's
        /// violations nearest the prior's centre: a second estimate beside the first (0: none).
        #[arg(long, default_value_t = 1000)]
        importance: usize,
        /// Worker threads (0: all cores; at most 1024). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output directory (created if needed).
        #[arg(long, default_value = "out/reliability")]
        out: PathBuf,
    },
    /// What drives each requirement: Sobol' indices (first order and total, with bootstrap
    /// intervals) of every requirement's margin and violation and of three flight metrics, per
    /// uncertain input or group of inputs. Writes sensitivity.json, sensitivity.csv, a bar
    /// chart per requirement and report.html.
    #[command(
        after_help = "Costs N (groups + 2) flights (N base points of a Saltelli design: scrambled Sobol' for up to 8 inputs or groups' inputs, plain Monte Carlo beyond). With a copula, the indices are those of the independent normal scores it correlates.\n\nExamples:\n  airship sensitivity scenarios/design_envelope.json --samples 128 --group air_density=temperature_k,pressure_pa\n  airship sensitivity my.json --samples 256 --group rotors=thrust_coeff_rotor1,thrust_coeff_rotor2"
    )]
    Sensitivity {
        /// Scenario file or built-in name (it needs a uq block with uncertain inputs).
        scenario: String,
        /// Base points N of the Saltelli design.
        #[arg(long, default_value_t = 128)]
        samples: usize,
        /// A group of inputs whose joint indices are wanted, NAME=INPUT,INPUT,... (repeatable;
        /// inputs in no group count on their own).
        #[arg(long)]
        group: Vec<String>,
        /// Bootstrap resamples for the 95% intervals: at least 40 (a resample beyond each end).
        #[arg(long, default_value_t = 200)]
        bootstrap: usize,
        /// Seed of the design (default: the scenario's uq.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (0: all cores; at most 1024). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output directory (created if needed).
        #[arg(long, default_value = "out/sensitivity")]
        out: PathBuf,
    },
    /// Merge shard files into the outputs of a single run (checks they tile the study exactly once).
    #[command(
        after_help = "Examples:\n  airship merge out/shards/shard-*-of-8.shard --out out/merged\n  airship merge out/shards --out out/merged"
    )]
    Merge {
        /// Shard files written by `airship uq --shard`, or directories holding them (their
        /// `shard-*.shard` files are taken; checkpoints are not).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/merged")]
        out: PathBuf,
        /// Replace the outputs of a different study found in --out.
        #[arg(long)]
        force: bool,
    },
    /// List the built-in scenarios.
    #[command(after_help = "Example:\n  airship list")]
    List,
    /// Print a built-in scenario's JSON (a starting point for your own).
    #[command(after_help = "Example:\n  airship show paper_nominal > my_flight.json")]
    Show {
        /// Built-in name.
        name: String,
    },
    /// Check scenario files without running them.
    #[command(after_help = "Example:\n  airship validate scenarios/*.json")]
    Validate {
        /// Files (or built-in names).
        #[arg(required = true)]
        files: Vec<String>,
    },
    /// Hover margins after the loss of each rotor: can the vehicle still hover, and how much
    /// torque about each body axis is left beside the hover thrust (the true plant at the
    /// scenario's atmosphere; constrained allocation within each rotor's speed range).
    #[command(
        name = "hover-margins",
        after_help = "Prints a Markdown table (or JSON with --json): a row for the healthy vehicle and one per lost rotor;
a margin of 0 means that sense of torque is out of reach while hovering.

Example:
  airship hover-margins paper_nominal"
    )]
    HoverMargins {
        /// Scenario file, or the name of a built-in (default: paper_nominal).
        #[arg(default_value = "paper_nominal")]
        scenario: String,
    },
    /// Print the JSON Schema of the scenario format.
    #[command(after_help = "Example:\n  airship schema > schemas/scenario.schema.json")]
    Schema,
}

static STDOUT: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// Queues `text` for stdout.
pub fn stdout_push(text: String) {
    STDOUT.lock().unwrap_or_else(|e| e.into_inner()).push_str(&text);
}

/// Writes what was queued for stdout. A reader that went away (`| head`) ends the command
/// quietly with the status of a SIGPIPE (141), as `ls | head` does; any other failure (a full
/// device) is an error (exit 1).
fn flush_stdout() -> Result<(), ExitCode> {
    use std::io::Write as _;
    let text = std::mem::take(&mut *STDOUT.lock().unwrap_or_else(|e| e.into_inner()));
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode::from(141)),
        Err(e) => {
            errln!("error: cannot write to stdout: {e}");
            Err(ExitCode::from(1))
        }
    }
}

/// A failure with its exit status.
pub enum Failure {
    /// Bad input: exit 2.
    Input(String),
    /// The run failed: exit 1.
    Run(String),
    /// Interrupted (progress saved): exit 130.
    Interrupted(String),
    /// A requirement failed under `--check`: exit 3.
    Requirements(String),
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Input(e.to_string())
    }
}
impl From<atomic::WriteError> for Failure {
    fn from(e: atomic::WriteError) -> Self {
        Failure::Run(e.to_string())
    }
}
impl From<atomic::OutDirError> for Failure {
    fn from(e: atomic::OutDirError) -> Self {
        Failure::Input(e.to_string())
    }
}
impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Run(format!("{e:#}"))
    }
}

/// Loads any scenario (airship or VTOL) from a path, or a built-in by name.
pub fn load_any(arg: &str) -> Result<(AnyValidated, String), Failure> {
    Ok(AnyScenario::load(arg)?)
}

/// `airship hover-margins`: the table of `ValidatedScenario::hover_margins`.
fn hover_margins(cli: &Cli, scenario: &str) -> Result<(), Failure> {
    let (s, file) = load_scenario(scenario)?;
    let rows = s.hover_margins().map_err(|e| Failure::Input(format!("{file}: the plant at the scenario's atmosphere: {e}")))?;
    if cli.json {
        let v: Vec<serde_json::Value> = rows
                .iter()
                .map(|(lost, m)| serde_json::json!({"lost_rotor": lost, "hover_attainable": m.hover_attainable, "torque_margin_nm": {"+x": m.torque_nm[0], "-x": m.torque_nm[1], "+y": m.torque_nm[2], "-y": m.torque_nm[3], "+z": m.torque_nm[4], "-z": m.torque_nm[5]}}))
                .collect();
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        outln!("| rotor lost | hover | +x | -x | +y | -y | +z | -z | hover with yaw control both ways |");
        outln!("|---|---|---|---|---|---|---|---|---|");
        for (lost, m) in &rows {
            let t = m.torque_nm.map(|x| if x < 1e-4 { "0".to_string() } else { format!("{x:.3}") });
            outln!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                lost.map_or("none".to_string(), |r| r.to_string()),
                if m.hover_attainable { "yes" } else { "no" },
                t[0],
                t[1],
                t[2],
                t[3],
                t[4],
                t[5],
                if m.hover_attainable && m.torque_nm[4] > 1e-6 && m.torque_nm[5] > 1e-6 { "yes" } else { "no" }
            );
        }
        outln!("Torque margins in N m beside the hover thrust, body axes, per sense (the true plant of {file}).");
    }
    Ok(())
}

/// Loads an airship scenario from a path, or a built-in by name.
pub fn load_scenario(arg: &str) -> Result<(ValidatedScenario, String), Failure> {
    match load_any(arg)? {
        (AnyValidated::Airship(s), f) => Ok((*s, f)),
        (AnyValidated::Vtol(_), f) => {
            Err(Failure::Input(format!("{f}: a VTOL scenario: `airship simulate` runs it; `airship uq` needs an airship scenario")))
        }
    }
}

/// Tells glibc's allocator to keep the memory a run frees for the run's later allocations: by
/// default it maps every block of over 128 KiB on its own and unmaps it when freed (and trims
/// each thread's heap), so each realization's record and series (0.5-0.7 MB) landed on fresh
/// pages, a page fault per 4 KiB. Now blocks up to 32 MiB come from the heap and a heap is
/// trimmed only beyond 64 MiB free: the paper study's minor faults 52 700 -> about 33 000, at
/// about 30 MB more peak memory (`docs/performance.md`, session 16).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    #[allow(unsafe_code)]
    // SAFETY: `mallopt` only sets two of the allocator's parameters; it is called at the start
    // of `main`, before any other thread exists, and a value it refuses leaves the default.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
}
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let _ = e.print();
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help, --version: to stdout, with the same care as any output
            stdout_push(e.render().to_string());
            return flush_stdout().err().unwrap_or(ExitCode::SUCCESS);
        }
    };
    let result = match &cli.command {
        Command::Simulate { scenario, out, check } => simulate(&cli, scenario, out, *check),
        Command::Uq {
            scenario,
            out,
            samples,
            seed,
            threads,
            lanes,
            sampler,
            samples_from,
            shard,
            resume,
            checkpoint_every,
            quantiles,
            force,
            strict,
            stop_after,
            inject_fault,
        } => study_cmd::uq(
            &cli,
            scenario.as_deref().unwrap_or(builtin::DEFAULT_UQ),
            out,
            study_cmd::Overrides {
                samples: *samples,
                seed: *seed,
                threads: *threads,
                lanes: lanes.map(usize::from),
                sampler: sampler.clone(),
                samples_from: samples_from.clone(),
                shard: shard.clone(),
                resume: *resume,
                stop_after: *stop_after,
                inject_faults: inject_fault.clone(),
                checkpoint_every_s: *checkpoint_every,
                force: *force,
                strict: *strict,
                quantiles: quantiles.as_deref().map(|q| match q {
                    "exact" => airship_scenario::study::QuantileChoice::Exact,
                    _ => airship_scenario::study::QuantileChoice::Sketch,
                }),
            },
        ),
        Command::Merge { shards, out, force } => study_cmd::merge(&cli, shards, out, *force),
        Command::Sensitivity { scenario, samples, group, bootstrap, seed, threads, out } => {
            sensitivity_cmd::sensitivity(&cli, scenario, group, *samples, *bootstrap, *seed, *threads, out)
        }
        Command::Tune { scenario, out, budget, samples, validation_samples, threads, lanes, resume, force } => tune_cmd::tune(
            &cli,
            tune_cmd::TuneArgs {
                scenario,
                opts: airship_scenario::tune::TuneOptions {
                    budget_flights: *budget,
                    samples: *samples,
                    validation_samples: *validation_samples,
                    threads: *threads,
                    lanes: lanes.map(usize::from),
                },
                resume: *resume,
                force: *force,
                out,
            },
        ),
        Command::Reliability { scenario, requirement, per_level, p0, max_levels, seed, importance, threads, out } => {
            reliability_cmd::reliability(
                &cli,
                reliability_cmd::ReliabilityArgs {
                    scenario,
                    requirement: requirement.as_deref(),
                    opts: airship_uq::SubsetOptions { per_level: *per_level, p0: *p0, max_levels: *max_levels, ..Default::default() },
                    seed: *seed,
                    importance: *importance,
                    threads: *threads,
                    out,
                },
            )
        }
        Command::List => {
            let mut rows = Vec::new();
            for (name, text) in builtin::BUILTINS {
                let (kind, desc) = match AnyScenario::from_json(name, text) {
                    Ok(AnyValidated::Airship(s)) => (if s.uq.is_some() { "study" } else { "flight" }, s.description.clone()),
                    Ok(AnyValidated::Vtol(s)) => ("vtol flight", s.description.clone()),
                    Err(e) => ("invalid", e.to_string()),
                };
                rows.push((name, kind, desc));
            }
            if cli.json {
                let v: Vec<serde_json::Value> =
                    rows.iter().map(|(n, k, d)| serde_json::json!({"name": n, "kind": k, "description": d})).collect();
                outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            } else {
                for (name, kind, desc) in rows {
                    outln!("{name:<22} {kind:<12} {desc}");
                }
            }
            Ok(())
        }
        Command::HoverMargins { scenario } => hover_margins(&cli, scenario),
        Command::Show { name } => builtin::text(name).map(|t| out!("{t}")).map_err(Failure::from),
        Command::Validate { files } => {
            let mut bad = Vec::new();
            let mut report = Vec::new();
            for f in files {
                match load_any(f) {
                    Ok((any, _)) => {
                        let warnings = match &any {
                            AnyValidated::Airship(s) => s.hover_feasibility(),
                            AnyValidated::Vtol(_) => Vec::new(),
                        };
                        if !cli.quiet && !cli.json {
                            outln!("{f}: ok");
                        }
                        for w in &warnings {
                            errln!("warning: {f}: {w}");
                        }
                        report.push(serde_json::json!({"file": f, "ok": true, "warnings": warnings}));
                    }
                    Err(Failure::Input(m) | Failure::Run(m) | Failure::Interrupted(m) | Failure::Requirements(m)) => {
                        report.push(serde_json::json!({"file": f, "ok": false, "error": m}));
                        bad.push(m);
                    }
                }
            }
            if cli.json {
                outln!("{}", serde_json::to_string_pretty(&report).unwrap_or_default());
            }
            if bad.is_empty() { Ok(()) } else { Err(Failure::Input(bad.join("\n"))) }
        }
        Command::Schema => {
            out!("{}", airship_scenario::schema_json());
            Ok(())
        }
    };
    let flushed = flush_stdout();
    match result {
        Ok(()) => flushed.err().unwrap_or(ExitCode::SUCCESS),
        Err(Failure::Input(m)) => {
            errln!("error: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Run(m)) => {
            errln!("error: {m}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted(m)) => {
            errln!("{m}");
            ExitCode::from(130)
        }
        Err(Failure::Requirements(m)) => {
            errln!("{m}");
            ExitCode::from(3)
        }
    }
}

fn simulate(cli: &Cli, arg: &str, out: &Path, check: bool) -> Result<(), Failure> {
    let scenario = match load_any(arg)? {
        (AnyValidated::Vtol(v), _) => return vtol_cmd::simulate(cli, &v, out),
        (AnyValidated::Airship(s), _) => *s,
    };
    if !cli.quiet {
        for w in scenario.hover_feasibility() {
            errln!("warning: {}: {w}", scenario.file());
        }
    }
    // timeseries.csv formatted, written and hashed on the second core while the first flies
    let _out_dir = atomic::ensure_out_dir(out)?;
    let mut set = atomic::OutputSet::new(out)?;
    let mut csv = output::timeseries_stream(set.stream("timeseries.csv")?);
    let flight = match scenario.fly_observed(|s| csv.push(s)) {
        Ok(f) => f,
        Err(e) => {
            // nothing is written: the staging goes with the set (then the directory, if it was
            // made for the run, with `_out_dir`)
            drop((csv, set));
            return Err(Failure::Input(e.to_string()));
        }
    };
    let (samples, report, summary, verdicts) = (&flight.samples, &flight.report, &flight.summary, &flight.requirements);
    match csv.finish() {
        output::Streamed::Written(_) => {}
        output::Streamed::NotStarted(mut file) => {
            output::timeseries_csv(samples).into_parts().iter().for_each(|p| file.write(p.as_bytes()));
            file.finish();
        }
        // the set's commit fails, naming the file
        output::Streamed::Lost => {}
    }
    let wall = summary.wall_time_s;
    let tmax = match &scenario.driver {
        airship_scenario::DriverSpec::SantosCunha { gains } => Some(gains.torque_max_nm),
        airship_scenario::DriverSpec::Hua { config } => Some(config.torque_max_nm),
        _ => None,
    };
    let mut doc = serde_json::to_value(summary).map_err(|e| Failure::Run(e.to_string()))?;
    doc["scenario"] = scenario.name.clone().into();
    doc["scenario_sha256"] = scenario.hash().into();
    doc["version"] = LONG_VERSION.into();
    doc["requirements"] = serde_json::to_value(verdicts).map_err(|e| Failure::Run(e.to_string()))?;
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    set.add("summary.json", text.as_bytes())?;
    for f in figures::flight_figures(samples, tmax, &scenario.rotor_faults())? {
        set.add(&f.file, f.svg.as_bytes())?;
    }
    if !flight.estimates.is_empty() {
        set.add_pieces("estimation.csv", output::estimation_csv(&flight.estimates).into_parts())?;
        if let Some(f) = figures::estimation_figure(&flight.estimates).map_err(|e| Failure::Run(e.to_string()))? {
            set.add(&f.file, f.svg.as_bytes())?;
        }
    }
    set.commit()?;
    if cli.json {
        out!("{text}");
    } else if !cli.quiet {
        outln!("{}: {} ({} steps in {:.3} s)", scenario.name, summary.outcome, summary.steps, wall);
        for r in &summary.ramps {
            let settle = r.settling_time_5cm_s.map_or("not settled".to_string(), |t| format!("{t:.2} s"));
            outln!(
                "  ramp {}: {:>5.1}-{:>5.1} s  error at ramp end {:.3} m  overshoot {:.3} m  5 cm settling {settle}",
                r.axis,
                r.t_start_s,
                r.t_end_s,
                r.ramp_error_m,
                r.overshoot_m
            );
        }
        if summary.ramps_after_flight > 0 {
            outln!(
                "  {} ramp(s) of the reference end after the flight's last sample (t = {} s): not summarized",
                summary.ramps_after_flight,
                samples.last().map_or(0.0, |s| s.t_s)
            );
        }
        if let (Some(lo), Some(hi)) = (summary.thrust_cmd_min_n, summary.thrust_cmd_max_n) {
            outln!("  thrust command {lo:.3}..{hi:.3} N, max inclination {:.3} deg", summary.max_inclination_deg);
        }
        for v in verdicts {
            outln!(
                "  {} {}: {} = {} {}, {} {} (margin {})",
                v.verdict,
                v.name,
                v.metric.name(),
                output::decimals(v.value, 4),
                v.metric.unit(),
                v.bound,
                output::readable(v.threshold),
                output::decimals(v.margin, 4)
            );
        }
        outln!("  outputs in {}", out.display());
    }
    match report.outcome {
        airship_sim::RunOutcome::Completed => {}
        airship_sim::RunOutcome::Diverged { t_s, reason } => {
            return Err(Failure::Run(format!("the run diverged at t = {t_s} s ({reason}); outputs up to then are in {}", out.display())));
        }
    }
    let failed: Vec<&str> = flight.failed().map(|v| v.name.as_str()).collect();
    if check && !failed.is_empty() {
        return Err(Failure::Requirements(format!("requirements failed: {} (outputs in {})", failed.join(", "), out.display())));
    }
    Ok(())
}
