//! CSV writers for the output files (docs/model.md, docs/user-guide.md). Numbers are written with Rust's shortest
//! round-trip representation, so reading them back gives the same bits.

use airship_scenario::study::{ControllerResult, RealizationSummary, StatVar};
use airship_sim::Sample;
use std::fmt::Write as _;
use std::path::Path;

/// Shortest round-trip text of `x`, as Rust's `{:?}` writes it (`1.0`, `0.25`, `1e-7`), appended
/// to `s`. Written by ryu (four times as fast) wherever its text was found equal to `{:?}`'s (on
/// 5e7 random values: zero, magnitudes below 1e-5, subnormals included, and from 1e-4 to 1e10);
/// elsewhere by `{:?}` itself: from 1e-5 to 1e-4 ryu writes no exponent, from about 1e10 the two
/// sometimes pick different last digits of equally short round-trip forms, and non-finite values.
pub fn push_num(s: &mut String, x: f64) {
    let a = x.abs();
    if a < 1e-5 || (1e-4..1e10).contains(&a) {
        s.push_str(ryu::Buffer::new().format_finite(x));
    } else {
        let _ = write!(s, "{x:?}");
    }
}

/// `x` rounded to `digits` significant digits, in [`num`]'s shortest text: for people (a tuned
/// gain of 5.793750000000001 reads 5.79375), never for a file that is read back.
pub fn sig(x: f64, digits: u32) -> String {
    if x == 0.0 || !x.is_finite() {
        return num(x);
    }
    let decimals = (digits as i32 - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    num(format!("{x:.decimals$}").parse().unwrap_or(x))
}

/// [`push_num`] as a new string.
pub fn num(x: f64) -> String {
    let mut s = String::new();
    push_num(&mut s, x);
    s
}

/// A text made of pieces kept in order and never joined: a table of megabytes is written to its
/// file piece by piece, instead of being copied once more into a single string (the copy's fresh
/// pages cost a page fault each, several microseconds on a VM, more than the copy itself).
pub struct Pieces(Vec<String>);

impl Pieces {
    /// The pieces, in order.
    pub fn into_parts(self) -> Vec<String> {
        self.0
    }
    /// The whole text as one string (for the rare reader that needs it whole).
    #[cfg(test)]
    pub fn joined(&self) -> String {
        self.0.concat()
    }
}

/// Rows per block of a table written in blocks.
const ROWS: usize = 256;

/// Rows `0..n` written by `row(i, &mut text)` into one string, sized from its first row so it
/// is not grown (and copied) row by row.
fn block_text(n: usize, mut row: impl FnMut(usize, &mut String)) -> String {
    let mut s = String::new();
    for i in 0..n {
        row(i, &mut s);
        if i == 0 {
            // numbers differ in length: a quarter more than the first row's, then as needed
            s.reserve(s.len() * (n - 1) * 5 / 4);
        }
    }
    s
}

/// `header`, a newline, then rows `0..n_rows` written by `row(i, &mut text)` in blocks of
/// [`ROWS`] rows in parallel (on the caller's rayon pool), in order.
fn csv_in_parallel(header: &str, n_rows: usize, row: impl Fn(usize, &mut String) + Sync) -> Pieces {
    use rayon::prelude::*;
    let blocks = (0..n_rows.div_ceil(ROWS)).into_par_iter().map(|b| {
        let first = b * ROWS;
        block_text(ROWS.min(n_rows - first), |i, s| row(first + i, s))
    });
    let mut pieces = vec![format!("{header}\n")];
    pieces.par_extend(blocks);
    Pieces(pieces)
}

/// Where a [`RowStream`] puts its text, piece by piece in order.
pub trait TextSink: Send + 'static {
    /// Appends `text`.
    fn put(&mut self, text: &str);
    /// After the last text (on the formatting thread).
    fn end(&mut self) {}
}

/// Flushed to disk and hashed on the formatting thread as soon as the last row is in.
impl TextSink for crate::atomic::StreamedFile {
    fn put(&mut self, text: &str) {
        self.write(text.as_bytes());
    }
    fn end(&mut self) {
        self.finish();
    }
}

/// The pieces kept in memory (what the tests read back).
impl TextSink for Vec<String> {
    fn put(&mut self, text: &str) {
        self.push(text.to_string());
    }
}

/// What a [`RowStream`] gives back at its end.
pub enum Streamed<S> {
    /// The header and every row are in the sink, and it has been ended.
    Written(S),
    /// The formatting thread could not be started: nothing is in the sink.
    NotStarted(S),
    /// The formatting thread died, and the sink with it.
    Lost,
}

/// A table formatted on a thread of its own while its rows still arrive (a flight's samples as
/// it flies them), in blocks of [`ROWS`] rows, each block's text put into the sink as soon as it
/// is formatted (one text buffer, reused: the table itself is never held whole). The text is
/// the one [`csv_in_parallel`] gives for the same header and rows.
pub struct RowStream<T: Send + 'static, S: TextSink> {
    block: Vec<T>,
    tx: Option<std::sync::mpsc::Sender<Vec<T>>>,
    /// The sink, while no thread has it.
    sink: Option<S>,
    worker: Option<std::thread::JoinHandle<Option<S>>>,
}

impl<T: Copy + Send + 'static, S: TextSink> RowStream<T, S> {
    /// Starts the formatting thread, which puts `header` and a newline first.
    pub fn start(header: &str, row: fn(&T, &mut String), sink: S) -> Self {
        let (tx, rx) = std::sync::mpsc::channel::<Vec<T>>();
        let header = format!("{header}\n");
        let work = move |mut sink: S| {
            sink.put(&header);
            let mut text = String::new();
            for rows in rx.iter() {
                text.clear();
                rows.iter().for_each(|r| row(r, &mut text));
                sink.put(&text);
            }
            sink.end();
            sink
        };
        match crate::atomic::spawn_with("csv", sink, work) {
            Ok(w) => RowStream { block: Vec::with_capacity(ROWS), tx: Some(tx), sink: None, worker: Some(w) },
            Err(sink) => RowStream { block: Vec::new(), tx: None, sink: Some(sink), worker: None },
        }
    }

    /// The next row.
    pub fn push(&mut self, x: &T) {
        if self.tx.is_none() {
            return;
        }
        self.block.push(*x);
        if self.block.len() == ROWS {
            self.send();
        }
    }

    fn send(&mut self) {
        let rows = std::mem::replace(&mut self.block, Vec::with_capacity(ROWS));
        if let Some(tx) = &self.tx
            && tx.send(rows).is_err()
        {
            self.tx = None;
        }
    }

    /// The sink once the thread has put the last rows into it.
    pub fn finish(mut self) -> Streamed<S> {
        if let Some(sink) = self.sink.take() {
            return Streamed::NotStarted(sink);
        }
        if !self.block.is_empty() {
            self.send();
        }
        let sent = self.tx.take().is_some();
        match self.worker.take().map(|w| w.join()) {
            Some(Ok(Some(sink))) if sent => Streamed::Written(sink),
            _ => Streamed::Lost,
        }
    }
}

/// A number a person reads (a requirement's threshold as the scenario gives it): as Rust writes
/// it (`12`, `0.5`) within 1e-4..1e15, else as [`num`] does, with an exponent (Rust writes 1e300
/// out in 301 digits); either form reads back to `x`.
pub fn readable(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) { format!("{x}") } else { num(x) }
}

/// `x` with `n` decimals, in scientific notation (`n` of them) from 1e15 on.
pub fn decimals(x: f64, n: usize) -> String {
    if !x.is_finite() || x.abs() < 1e15 { format!("{x:.n$}") } else { format!("{x:.n$e}") }
}

/// `timeseries.csv` text of a run.
pub fn timeseries_csv(samples: &[Sample]) -> Pieces {
    csv_in_parallel(&Sample::COLUMNS.join(","), samples.len(), |i, s| timeseries_row(&samples[i], s))
}

/// `timeseries.csv` formatted into `sink` while the flight is flown: [`RowStream::push`] each sample.
pub fn timeseries_stream<S: TextSink>(sink: S) -> RowStream<Sample, S> {
    RowStream::start(&Sample::COLUMNS.join(","), timeseries_row, sink)
}

/// One row of `timeseries.csv`: [`Sample::row`], an empty field where it has no value.
fn timeseries_row(x: &Sample, s: &mut String) {
    for (k, v) in x.row().into_iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        if let Some(v) = v {
            push_num(s, v);
        }
    }
    s.push('\n');
}

/// The columns of `estimation.csv`: estimate minus truth in G (position, velocity) and as a
/// body rotation vector (attitude), the Kalman filter's standard deviations, and its NEES.
pub const ESTIMATION_COLUMNS: [&str; 17] = [
    "t_s",
    "x_err_m",
    "y_err_m",
    "z_err_m",
    "vx_err_m_s",
    "vy_err_m_s",
    "vz_err_m_s",
    "att_err_x_rad",
    "att_err_y_rad",
    "att_err_z_rad",
    "x_std_m",
    "y_std_m",
    "z_std_m",
    "vx_std_m_s",
    "vy_std_m_s",
    "vz_std_m_s",
    "nees",
];

/// `estimation.csv`: one row per output sample of a flight with sensors (an empty NEES without GNSS).
pub fn estimation_csv(records: &[airship_sim::sensing::EstimateRecord]) -> Pieces {
    csv_in_parallel(&ESTIMATION_COLUMNS.join(","), records.len(), |i, s| {
        let r = &records[i];
        let v = [r.t_s]
            .into_iter()
            .chain(r.position_error_g.iter().copied())
            .chain(r.velocity_error_g.iter().copied())
            .chain(r.attitude_error_b.iter().copied())
            .chain(r.position_std_g.iter().copied())
            .chain(r.velocity_std_g.iter().copied());
        for (k, x) in v.enumerate() {
            if k > 0 {
                s.push(',');
            }
            push_num(s, x);
        }
        s.push(',');
        if r.nees.is_finite() {
            push_num(s, r.nees);
        }
        s.push('\n');
    })
}

/// The quantile levels of `stats.csv`.
pub const QUANTILES: [f64; 2] = [0.025, 0.975];

/// One controller's [`QUANTILES`] of every cell (output time, variable), computed once for
/// all the files that show them (in parallel, on the caller's rayon pool).
pub struct Bands {
    table: Vec<f64>,
    n_vars: usize,
}

impl Bands {
    /// The quantiles of `c`'s statistics.
    pub fn of(c: &ControllerResult) -> Self {
        Bands { table: c.stats.quantile_table(&QUANTILES), n_vars: c.stats.shape().1 }
    }
    /// `(q025, q975)` of cell `(t, v)`.
    pub fn at(&self, t: usize, v: usize) -> (f64, f64) {
        let i = (t * self.n_vars + v) * QUANTILES.len();
        (self.table[i], self.table[i + 1])
    }
}

/// `stats.csv` text: per time, mean, std (n-1), q025, q975, min, max of each variable.
pub fn stats_csv(times: &[f64], c: &ControllerResult, bands: &Bands) -> Pieces {
    let mut header = String::from("t_s");
    for v in StatVar::ALL {
        for k in ["mean", "std", "q025", "q975", "min", "max"] {
            let _ = write!(header, ",{}_{k}", v.name());
        }
    }
    csv_in_parallel(&header, times.len(), |ti, s| {
        push_num(s, times[ti]);
        for vi in 0..StatVar::COUNT {
            let m = c.stats.moments(ti, vi);
            let (q025, q975) = bands.at(ti, vi);
            for x in [m.mean(), m.std(), q025, q975, m.min, m.max] {
                s.push(',');
                push_num(s, x);
            }
        }
        s.push('\n');
    })
}

/// `convergence.csv` text: n, delta_p, delta_a (eqs. 61-62) over the successful realizations in index order.
pub fn convergence_csv(dp: &[f64], da: &[f64]) -> String {
    let mut s = String::from("n,delta_p_m_sqrt_s,delta_a_rad_sqrt_s\n");
    for (i, (p, a)) in dp.iter().zip(da).enumerate() {
        let _ = writeln!(s, "{},{},{}", i + 1, num(*p), num(*a));
    }
    s
}

/// The columns `samples.csv` adds after the paper's and this tool's fixed ones.
#[derive(Clone, Debug, Default)]
pub struct ExtraColumns {
    /// One per `uq.uncertain` input: its name.
    pub inputs: Vec<String>,
    /// One pair per requirement: the metric's column and the margin's.
    pub requirement_names: Vec<(String, String)>,
    /// Whether the requirements' columns are written.
    pub requirements: bool,
}

/// `samples.csv` text: the paper's columns, then this tool's per-realization inputs and metrics,
/// then `extra`: the values of the `uq.uncertain` inputs and each stated requirement's metric and margin.
pub fn samples_csv(c: &ControllerResult, extra: &ExtraColumns) -> String {
    let mut s =
        format!("realization,{},status,{}", RealizationSummary::CONDITION_COLUMNS.join(","), RealizationSummary::METRIC_COLUMNS.join(","));
    for n in &extra.inputs {
        let _ = write!(s, ",{}", csv_field(n));
    }
    if extra.requirements {
        for (v, m) in &extra.requirement_names {
            let _ = write!(s, ",{},{}", csv_field(v), csv_field(m));
        }
    }
    s.push('\n');
    for r in &c.summaries {
        let status = r.status.to_string();
        let status = if status.contains(',') { format!("\"{}\"", status.replace('"', "'")) } else { status };
        let _ = write!(s, "{},{},{},{}", r.index, r.conditions().map(num).join(","), status, r.metrics().map(num).join(","));
        for x in r.inputs.iter().take(extra.inputs.len()) {
            let _ = write!(s, ",{}", num(*x));
        }
        if extra.requirements {
            for v in &r.requirements {
                let _ = write!(s, ",{},{}", num(v.value), num(v.margin));
            }
        }
        s.push('\n');
    }
    s
}

/// A CSV field, quoted when it holds a comma or a quote.
fn csv_field(t: &str) -> String {
    if t.contains(',') || t.contains('"') { format!("\"{}\"", t.replace('"', "\"\"")) } else { t.to_string() }
}

/// The most read from an input that is not a regular file (a pipe, a device), bytes.
pub const MAX_STREAM_BYTES: u64 = 1 << 30;

/// The bytes of an input file the user names (a `--samples-from` table, a shard to merge): a
/// regular file whole; anything else (a pipe such as `<(...)`, a device) up to
/// [`MAX_STREAM_BYTES`], beyond which it is refused (`/dev/zero` would never end).
pub fn read_input(path: &Path) -> Result<Vec<u8>, String> {
    read_input_within(path, MAX_STREAM_BYTES)
}

/// [`read_input`] with the limit `max_bytes` on what is not a regular file.
fn read_input_within(path: &Path, max_bytes: u64) -> Result<Vec<u8>, String> {
    use std::io::Read as _;
    let file = path.display().to_string();
    let cannot = |e: std::io::Error| format!("{file}: cannot read: {e}");
    let f = std::fs::File::open(path).map_err(cannot)?;
    if f.metadata().map_err(cannot)?.is_file() {
        return std::fs::read(path).map_err(cannot);
    }
    let mut bytes = Vec::new();
    f.take(max_bytes + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > max_bytes {
        return Err(format!("{file}: not a regular file, and longer than {max_bytes} bytes: refused"));
    }
    Ok(bytes)
}

/// Reads realizations from a CSV file, with a column for each of `names` (the scenario's
/// `uq.uncertain` inputs; see [`airship_scenario::study::parse_samples_csv`]).
pub fn read_samples_from(path: &Path, names: &[String]) -> Result<Vec<airship_scenario::study::SampleRow>, String> {
    let bytes = read_input(path)?;
    airship_scenario::study::parse_samples_csv(&path.display().to_string(), &bytes, names)
}

/// `name` as part of a file name: letters, digits, `_`, `-` and `.` kept, anything else `_`
/// (the identity on a requirement's name, `airship_scenario::is_safe_name`, so distinct
/// requirements give distinct files).
pub fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_alphanumeric() || matches!(c, '_' | '-' | '.') { c } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Thresholds and margins as a person reads them: as typed in the usual range, with an
    /// exponent far outside it (1e300 was printed in 301 digits), the same value either way.
    #[test]
    fn numbers_for_people_are_short_at_any_magnitude() {
        for (x, text) in
            [(12.0, "12"), (0.5, "0.5"), (0.0, "0"), (1e300, "1e300"), (-1e300, "-1e300"), (2.5e-7, "2.5e-7"), (1e14, "100000000000000")]
        {
            assert_eq!(readable(x), text);
            assert_eq!(readable(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(decimals(1.23456, 4), "1.2346");
        assert_eq!(decimals(-1e300, 4), "-1.0000e300");
        assert_eq!(decimals(f64::NAN, 4), "NaN");
    }

    #[test]
    fn significant_digits_for_people() {
        assert_eq!(sig(5.793750000000001, 6), "5.79375");
        assert_eq!(sig(1.8784380253113195, 6), "1.87844");
        assert_eq!(sig(85622.99726576966, 6), "85623.0");
        assert_eq!(sig(-2.899782026919227, 4), "-2.9");
        // small magnitudes keep their digits
        assert_eq!(sig(1.2838412e-5, 6), "1.28384e-5");
        assert_eq!((sig(0.0, 6), sig(f64::NAN, 6)), ("0.0".into(), "NaN".into()));
    }

    /// A regular file is read whole; a pipe is read to its end; a device that never ends is
    /// refused after the limit.
    #[test]
    fn inputs_are_read_whole_or_refused_when_endless() {
        let path = std::env::temp_dir().join(format!("airship-input-{}", std::process::id()));
        std::fs::write(&path, "a,b\n1,2\n").unwrap();
        assert_eq!(read_input(&path).unwrap(), b"a,b\n1,2\n");
        let _ = std::fs::remove_file(&path);
        let mut child = std::process::Command::new("sh").args(["-c", "printf 'x,y'"]).stdout(std::process::Stdio::piped()).spawn().unwrap();
        let pipe = format!("/proc/self/fd/{}", std::os::fd::AsRawFd::as_raw_fd(child.stdout.as_ref().unwrap()));
        assert_eq!(read_input_within(Path::new(&pipe), 3).unwrap(), b"x,y");
        child.wait().unwrap();
        let e = read_input_within(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.contains("/dev/zero") && e.contains("not a regular file"), "{e}");
        assert!(read_input(Path::new("/nonexistent/x.csv")).unwrap_err().contains("cannot read"));
    }

    /// The fast path writes exactly what Rust's `{:?}` writes, on values of every magnitude and
    /// sign (the reference is the standard library's shortest round-trip formatting).
    #[test]
    fn numbers_are_written_as_the_standard_library_writes_them() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let mut specials = vec![0.0, -0.0, 1.0, -1.0, 0.1, 1e-4, -1e-4, 9.999e-5, 1e-5, 1e15, 1e16, 1e17, 123456789012345680.0];
        specials.extend([f64::MIN_POSITIVE, f64::MAX, 5e-324, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        for v in specials {
            assert_eq!(num(v), format!("{v:?}"));
        }
        for i in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            // every other value has a magnitude of 1e-30 to 1e12, where the fast path and its edges are
            let v = if i % 2 == 0 { ((x >> 11) as f64 / (1u64 << 53) as f64) * 10f64.powi((i % 42) - 30) } else { v };
            assert_eq!(num(v), format!("{v:?}"), "bits {:#x}", v.to_bits());
        }
    }

    /// The table in blocks is the table written row after row (rows of every length, block
    /// edges included), and its pieces are what the file gets; streamed row by row to the
    /// formatting thread, the same text.
    #[test]
    fn a_table_in_blocks_is_the_table_written_row_by_row() {
        fn row(i: usize, s: &mut String) {
            let _ = writeln!(s, "{i},{}", "x".repeat(i % 37));
        }
        for n in [0, 1, 255, 256, 257, 1000] {
            let mut plain = String::from("a,b\n");
            (0..n).for_each(|i| row(i, &mut plain));
            let table = csv_in_parallel("a,b", n, row);
            assert_eq!(table.joined(), plain, "{n} rows");
            assert_eq!(table.into_parts().len(), 1 + n.div_ceil(256));
            let mut stream = RowStream::start("a,b", |i: &usize, s: &mut String| row(*i, s), Vec::new());
            (0..n).for_each(|i| stream.push(&i));
            let Streamed::Written(pieces) = stream.finish() else { panic!("{n} rows: not formatted") };
            assert_eq!(pieces.concat(), plain, "{n} rows streamed");
        }
    }
}
