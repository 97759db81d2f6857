//! Progress of a long run on stderr: a bar on a terminal; elsewhere (Slurm logs, a
//! subprocess, a notebook's `!airship ...`) a plain line every few seconds, so a log shows the
//! run is alive and when it will end.

use std::io::IsTerminal as _;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a plain progress line is printed when stderr is not a terminal (the environment
/// variable `AIRSHIP_PROGRESS_EVERY_S` overrides it).
pub const LINE_EVERY: Duration = Duration::from_secs(5);

fn line_every() -> Duration {
    std::env::var("AIRSHIP_PROGRESS_EVERY_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .unwrap_or(LINE_EVERY)
}

/// What joins the count to the total, and what comes before the time left: "12/96", or for a
/// bound "12 of at most 96" and an ETA "at most".
fn count_words(at_most: bool) -> (&'static str, &'static str) {
    if at_most { (" of at most ", "at most ") } else { ("/", "") }
}

enum Kind {
    Hidden,
    Bar(indicatif::ProgressBar),
    Lines { last: Mutex<Instant>, every: Duration },
}

/// Progress over `total` items (realizations).
pub struct Progress {
    kind: Kind,
    unit: &'static str,
    /// `total` is a bound the run may stop short of (subset simulation's last level).
    at_most: bool,
    total: u64,
    first: u64,
    start: Instant,
}

/// `12 s`, `3 min 05 s`, `2 h 03 min`.
pub fn human_duration(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

impl Progress {
    /// Progress over `total` realizations, `done` of them already done (a resumed run);
    /// hidden when `hidden` (`--quiet`, `--json`).
    pub fn new(total: u64, done: u64, hidden: bool) -> Progress {
        Progress::of(total, done, hidden, "realizations")
    }

    /// [`Progress::new`] over items named `unit` (e.g. `candidates`).
    pub fn of(total: u64, done: u64, hidden: bool, unit: &'static str) -> Progress {
        Progress::counting(total, done, hidden, unit, false)
    }

    /// Progress over at most `total` items named `unit`, for a run that may end sooner: the
    /// count reads "of at most" and the time left is an upper bound.
    pub fn at_most(total: u64, hidden: bool, unit: &'static str) -> Progress {
        Progress::counting(total, 0, hidden, unit, true)
    }

    fn counting(total: u64, done: u64, hidden: bool, unit: &'static str, at_most: bool) -> Progress {
        let (of, eta) = count_words(at_most);
        let kind = if hidden {
            Kind::Hidden
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}{of}{{len}} {unit} ({{percent}}%)  {{msg}}  elapsed {{elapsed}}  ETA {eta}{{eta}}"
                ))
                .expect("a valid template"),
            );
            bar.set_position(done);
            Kind::Bar(bar)
        } else {
            Kind::Lines { last: Mutex::new(Instant::now()), every: line_every() }
        };
        Progress { kind, unit, at_most, total, first: done, start: Instant::now() }
    }

    /// `done` realizations are done.
    pub fn set(&self, done: u64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = (done.saturating_sub(self.first)) as f64 / elapsed.max(1e-9);
        match &self.kind {
            Kind::Hidden => {}
            Kind::Bar(bar) => {
                bar.set_position(done);
                bar.set_message(format!("{rate:.0}/s"));
            }
            Kind::Lines { last, every } => {
                let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
                if last.elapsed() >= *every && done < self.total {
                    *last = Instant::now();
                    let eta = if rate > 0.0 { human_duration((self.total - done) as f64 / rate) } else { "unknown".into() };
                    let (of, bound) = count_words(self.at_most);
                    errln!(
                        "progress: {done}{of}{} {} ({:.0}%), {rate:.1}/s, elapsed {}, ETA {bound}{eta}",
                        self.total,
                        self.unit,
                        100.0 * done as f64 / self.total.max(1) as f64,
                        human_duration(elapsed)
                    );
                }
            }
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Kind::Bar(bar) = &self.kind {
            bar.finish_and_clear();
        }
    }
}
