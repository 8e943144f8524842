//! Execution: the run ids still to do, run in parallel on the [`WorkerPool`] (an explicit
//! rayon pool, one [`Workspace`] per worker job reused across runs, nothing parallel inside a
//! run); rows go through a bounded channel to a single writer thread that batches them into
//! part files and reports progress. Ctrl-C (through [`install_ctrl_c`]) sets the stop flag: no new run starts,
//! the runs in progress finish, their rows are written, and [`Outcome::interrupted`] is set.
//!
//! Memory stays bounded whatever the campaign size (up to [`super::spec::MAX_RUNS`]): the ids
//! to do are never listed — the workers pull them one at a time from a [`Todo`], which skips
//! the ids finished before (an [`IdSet`], compact for runs of consecutive ids) — and besides
//! that only the channel (a few rows per worker) and one batch of rows are held.
//!
//! Failures are data: a run that fails physically keeps its status from [`run_scene`]; a run
//! whose parameters do not make a valid scene is a row with status `invalid_parameters`; a run
//! that panics (it should not) is caught and becomes a row with status `panic`. Campaign runs
//! never record time series.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::panic::catch_unwind;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::expand::{RunParams, expand};
use super::idset::{IdSet, Todo};
use super::pool::{WorkerPool, thread_count};
use super::shard::Shard;
use super::sink::{PASSES_DIR, PartWriter, RUNS_DIR, RowSink, RunRows, part_metadata};
use super::spec::Campaign;
use super::{meta, resume};
use crate::error::Error;
use crate::run::run_scene;
use crate::scene::Scene;
use crate::stepper::Workspace;
use crate::table::params;
use crate::table::schema::{SummaryLayout, summary_values};
use crate::table::{DType, Table, Value};

/// Status of a run whose parameters do not make a valid scene.
pub const STATUS_INVALID: &str = "invalid_parameters";
/// Status of a run that panicked.
pub const STATUS_PANIC: &str = "panic";

/// Where rows go.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// A campaign directory: `DIR/campaign.json` and `DIR/runs/part-*.parquet`.
    Dir(PathBuf),
    /// An in-memory table returned in [`Outcome::table`].
    Memory,
    /// Nowhere (throughput measurements).
    Discard,
}

/// How progress is shown on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar when stderr is a terminal, plain lines every few seconds otherwise.
    Auto,
    /// Plain lines every [`ExecOptions::plain_interval`].
    Plain,
    /// Nothing.
    Quiet,
}

/// How to execute a campaign.
#[derive(Debug, Clone)]
pub struct ExecOptions {
    /// Worker threads (0: the available cores).
    pub threads: usize,
    /// Where rows go.
    pub output: Output,
    /// Run only the ids missing from the directory (otherwise a directory that already holds
    /// rows of this shard is refused).
    pub resume: bool,
    /// Which shard of the run ids.
    pub shard: Shard,
    /// Progress display.
    pub progress: ProgressMode,
    /// Interval of the plain progress lines.
    pub plain_interval: Duration,
    /// Set it to stop starting runs (Ctrl-C).
    pub stop: Arc<AtomicBool>,
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions {
            threads: 0,
            output: Output::Memory,
            resume: false,
            shard: Shard::WHOLE,
            progress: ProgressMode::Quiet,
            plain_interval: Duration::from_secs(5),
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// What an execution did.
#[derive(Default)]
pub struct Outcome {
    /// Run ids in the shard.
    pub shard_runs: u64,
    /// Of those, already in the directory before this execution.
    pub already_done: u64,
    /// Of those, planned for this execution.
    pub to_do: u64,
    /// Runs finished (and written) by this execution.
    pub ran: u64,
    /// Runs finished by this execution, by status.
    pub by_status: BTreeMap<String, u64>,
    /// Whether the stop flag ended it early.
    pub interrupted: bool,
    /// Wall-clock time of the parallel part [s].
    pub wall_time_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Part files written.
    pub parts: Vec<PathBuf>,
    /// Stale temporary part files of this shard removed before starting.
    pub removed_tmp: usize,
    /// The rows, with [`Output::Memory`] (in completion order).
    pub table: Option<Table>,
}

impl Outcome {
    /// Finished runs whose status is not `ok`.
    pub fn failures(&self) -> u64 {
        self.by_status
            .iter()
            .filter(|(s, _)| s.as_str() != "ok")
            .map(|(_, n)| n)
            .sum()
    }
}

/// A row for a run that produced no summary: the parameters, `status`, `status_detail`, and
/// every other summary cell empty (NaN, 0, false or "").
pub(crate) fn status_row(c: &Campaign, p: &RunParams, status: &str, detail: &str) -> Vec<Value> {
    let mut row = Vec::with_capacity(c.columns().len());
    row.extend([
        Value::U64(p.run_id),
        Value::U64(p.grid_index),
        Value::U64(p.sample),
    ]);
    row.extend(p.cells.iter().cloned());
    let first_summary = 3 + p.cells.len();
    for col in &c.columns()[first_summary..] {
        row.push(match col.name.as_str() {
            "status" => Value::Str(status.to_string()),
            "status_detail" => Value::Str(detail.to_string()),
            _ => match col.dtype {
                DType::F64 => Value::F64(f64::NAN),
                DType::U64 => Value::U64(0),
                DType::I64 => Value::I64(-1),
                DType::Bool => Value::Bool(false),
                DType::Utf8 => Value::Str(String::new()),
            },
        });
    }
    row
}

/// Test hook: the run whose id is in `AEROTETHER_TEST_PANIC_RUN` panics (read once), to
/// exercise the `panic` rows end to end.
fn injected_panic(run_id: u64) {
    static ID: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    let id = ID.get_or_init(|| {
        std::env::var("AEROTETHER_TEST_PANIC_RUN")
            .ok()
            .and_then(|v| v.parse().ok())
    });
    if *id == Some(run_id) {
        panic!("injected panic in run {run_id} (AEROTETHER_TEST_PANIC_RUN)");
    }
}

/// Expands, builds and runs one run; the row in the campaign's column order.
pub(crate) fn run_one(c: &Campaign, run_id: u64, ws: &mut Workspace) -> RunRows {
    let p = expand(c, run_id);
    let scene = match &p.spec {
        Ok(spec) => Scene::build(spec),
        Err(e) => Err(e.clone()),
    };
    match scene {
        Err(e) => status_row(c, &p, STATUS_INVALID, &e.to_string()).into(),
        Ok(_)
            if p.spec
                .as_ref()
                .is_ok_and(|s| SummaryLayout::of(s) != *c.layout()) =>
        {
            // A dispersion of an assessment setting would change the row's columns.
            let detail = "the run's integrator.error_estimate / integrator.accuracy / \
                          run.sensitivity_replicas differ from the base scene's, which shape \
                          the table's columns";
            status_row(c, &p, STATUS_INVALID, detail).into()
        }
        Ok(mut scene) => {
            injected_panic(run_id);
            scene.source.output.timeseries_every = 0;
            let out = run_scene(&scene, ws);
            let mut row = Vec::with_capacity(c.columns().len());
            row.extend([
                Value::U64(p.run_id),
                Value::U64(p.grid_index),
                Value::U64(p.sample),
            ]);
            row.extend(p.cells);
            row.extend(summary_values(&out.summary, c.layout()));
            let passes = out
                .passes
                .iter()
                .flatten()
                .map(|r| r.values(p.run_id))
                .collect();
            RunRows { row, passes }
        }
    }
}

/// The row of a run that panicked with `message` (its workspace is replaced by the pool): the
/// run's parameters when it still expands, else the base scene's.
pub(crate) fn panic_row(c: &Campaign, run_id: u64, message: &str) -> RunRows {
    let detail = format!("run panicked: {message}");
    match catch_unwind(|| expand(c, run_id)) {
        Ok(p) => status_row(c, &p, STATUS_PANIC, &detail).into(),
        Err(_) => {
            let p = RunParams {
                run_id,
                grid_index: run_id / c.samples(),
                sample: run_id % c.samples(),
                tree: c.base_tree().clone(),
                cells: c
                    .params()
                    .iter()
                    .map(|p| params::cell(c.base_tree(), &p.path, p.dtype))
                    .collect(),
                spec: Ok(c.base_spec().clone()),
            };
            status_row(c, &p, STATUS_PANIC, &detail).into()
        }
    }
}

/// Installs the Ctrl-C handler: the first press sets `stop` (runs in progress finish and are
/// written), a second press exits at once with code 130 (finished part files stay valid).
pub(crate) fn install_ctrl_c(stop: Arc<AtomicBool>, quiet: bool) -> Result<(), Error> {
    let presses = AtomicUsize::new(0);
    ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) == 0 {
            stop.store(true, Ordering::SeqCst);
            if !quiet {
                eprintln!(
                    "\ninterrupt: no new runs start; finishing the runs in progress (Ctrl-C again to quit at once)"
                );
            }
        } else {
            std::process::exit(130);
        }
    })
    .map_err(|e| Error::Io(format!("cannot install the Ctrl-C handler: {e}")))
}

enum Reporter {
    Bar(ProgressBar),
    Plain {
        name: String,
        start: Instant,
        last: Instant,
        every: Duration,
    },
    Quiet,
}

impl Reporter {
    fn new(mode: ProgressMode, name: &str, total: u64, every: Duration) -> Reporter {
        let now = Instant::now();
        let plain = || Reporter::Plain {
            name: name.to_string(),
            start: now,
            last: now,
            every,
        };
        match mode {
            ProgressMode::Quiet => Reporter::Quiet,
            ProgressMode::Plain => plain(),
            ProgressMode::Auto if !std::io::stderr().is_terminal() => plain(),
            ProgressMode::Auto => {
                let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
                let style = ProgressStyle::with_template(
                    "{spinner} {elapsed_precise} [{wide_bar}] {pos}/{len} runs, {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> ");
                bar.set_style(style);
                bar.set_message("0.0 runs/s, ETA ?, failures 0");
                bar.enable_steady_tick(Duration::from_millis(200));
                Reporter::Bar(bar)
            }
        }
    }

    fn next_wakeup(&self) -> Option<Instant> {
        match self {
            Reporter::Plain { last, every, .. } => Some(*last + *every),
            _ => None,
        }
    }

    fn update(&mut self, done: u64, total: u64, failures: u64, finished: bool) {
        match self {
            Reporter::Bar(bar) => {
                bar.set_position(done);
                let rate = done as f64 / bar.elapsed().as_secs_f64().max(1e-9);
                let eta = if done > 0 {
                    format!("{:.0} s", (total - done.min(total)) as f64 / rate)
                } else {
                    "?".into()
                };
                bar.set_message(format!("{rate:.1} runs/s, ETA {eta}, failures {failures}"));
                if finished {
                    bar.finish_and_clear();
                }
            }
            Reporter::Plain {
                name,
                start,
                last,
                every,
            } => {
                let now = Instant::now();
                if finished || now.duration_since(*last) >= *every {
                    *last = now;
                    if finished && done == 0 {
                        return;
                    }
                    let t = now.duration_since(*start).as_secs_f64();
                    let rate = done as f64 / t.max(1e-9);
                    let eta = if done > 0 {
                        format!("{:.0} s", (total - done.min(total)) as f64 / rate)
                    } else {
                        "?".into()
                    };
                    eprintln!(
                        "[{name}] {done}/{total} runs ({:.1} %), {rate:.1} runs/s, ETA {eta}, failures {failures}",
                        100.0 * done as f64 / (total.max(1)) as f64
                    );
                }
            }
            Reporter::Quiet => {}
        }
    }
}

/// Executes a campaign (or one shard of it): prepares the directory, works out which run ids
/// are still to do, runs them and writes their rows.
///
/// Errors: a directory holding another campaign, or rows of this shard without
/// `resume` ([`Error::Refused`]); I/O failures ([`Error::Io`]).
pub fn run_campaign(c: &Campaign, opts: &ExecOptions) -> Result<Outcome, Error> {
    let shard = opts.shard;
    let mut outcome = Outcome {
        shard_runs: shard.len(c.run_count()),
        threads: thread_count(opts.threads),
        ..Default::default()
    };

    let sink = match &opts.output {
        Output::Memory => RowSink::Memory(Table::new(c.columns().to_vec())),
        Output::Discard => RowSink::Discard,
        Output::Dir(dir) => {
            // Everything the directory holds is checked before anything is written to it
            // (issue 16, class 6): its campaign.json, its part files and their names.
            if meta::meta_path(dir).exists() {
                let theirs = meta::read(dir)?;
                meta::check_same(dir, &theirs, c)?;
            }
            let runs = dir.join(RUNS_DIR);
            let scan = resume::scan(&runs, c.run_count(), Some(c.spec_hash()), false)?;
            let present = scan.ids.seen().count_in_shard(shard, c.run_count());
            if present > 0 && !opts.resume {
                return Err(Error::Refused(format!(
                    "{} already holds {present} of the {} runs of {}; use --resume to run only the missing ones, or another --out",
                    dir.display(),
                    outcome.shard_runs,
                    if shard == Shard::WHOLE {
                        "this campaign".to_string()
                    } else {
                        format!("shard {shard}")
                    }
                )));
            }
            outcome.already_done = present;
            // Numbering continues after every name this shard ever used, leftovers included.
            let mut first_seq = resume::next_seq(&runs, shard)?;
            if c.layout().aerobraking {
                // Nor a name a passes file ever had (an orphan's, removed below).
                first_seq = first_seq.max(resume::next_seq(&dir.join(PASSES_DIR), shard)?);
            }
            meta::prepare_dir(dir, c)?;
            outcome.removed_tmp = resume::remove_stale_tmp(&runs, shard)?;
            let todo = Todo::new(shard, c.run_count(), scan.ids.into_seen());
            let mut writer = PartWriter::new(
                &runs,
                shard,
                first_seq,
                c.batch_rows(),
                c.columns().to_vec(),
                part_metadata(c.spec_hash(), c.name(), shard),
            );
            if c.layout().aerobraking {
                let passes = dir.join(PASSES_DIR);
                outcome.removed_tmp += resume::remove_orphan_passes(&passes, &runs, shard)?;
                writer = writer.with_passes(&passes);
            }
            return execute(c, opts, todo, RowSink::Parts(writer), outcome);
        }
    };
    let todo = Todo::new(shard, c.run_count(), IdSet::new());
    execute(c, opts, todo, sink, outcome)
}

/// What the row writer did: the sink (holding the written part files or the table), rows
/// received, rows by status, and the first write error.
struct Written {
    sink: RowSink,
    done: u64,
    by_status: BTreeMap<String, u64>,
    error: Option<std::io::Error>,
}

/// The row writer: receives rows until every sender is gone, writes a part file when a batch
/// is full or its first row is `flush_every` old, and reports progress. A write error sets
/// `stop` (no new run starts) and the remaining rows are drained unwritten.
fn write_rows(
    rx: Receiver<RunRows>,
    mut sink: RowSink,
    status_col: usize,
    flush_every: Duration,
    stop: &AtomicBool,
    mut reporter: Reporter,
    total: u64,
) -> Written {
    let mut done = 0u64;
    let mut failures = 0u64;
    let mut by_status: BTreeMap<String, u64> = BTreeMap::new();
    let mut error: Option<std::io::Error> = None;
    let mut oldest: Option<Instant> = None;
    let flush = |sink: &mut RowSink, error: &mut Option<std::io::Error>| {
        if let Err(e) = sink.flush() {
            *error = Some(e);
            stop.store(true, Ordering::SeqCst);
        }
    };
    loop {
        let now = Instant::now();
        let mut wake = now + Duration::from_millis(500);
        if let Some(t) = oldest {
            wake = wake.min(t + flush_every);
        }
        if let Some(t) = reporter.next_wakeup() {
            wake = wake.min(t);
        }
        match rx.recv_timeout(wake.saturating_duration_since(now)) {
            Ok(row) => {
                let status = match &row.row[status_col] {
                    Value::Str(s) => s.clone(),
                    _ => String::new(),
                };
                if error.is_some() {
                    continue; // draining after a write error
                }
                if status != "ok" {
                    failures += 1;
                }
                *by_status.entry(status).or_insert(0) += 1;
                done += 1;
                oldest.get_or_insert_with(Instant::now);
                if sink.push(row) {
                    flush(&mut sink, &mut error);
                    oldest = None;
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if error.is_none()
            && let Some(t) = oldest
            && t.elapsed() >= flush_every
        {
            flush(&mut sink, &mut error);
            oldest = None;
        }
        reporter.update(done, total, failures, false);
    }
    if error.is_none()
        && sink.pending() > 0
        && let Err(e) = sink.flush()
    {
        error = Some(e);
    }
    reporter.update(done, total, failures, true);
    Written {
        sink,
        done,
        by_status,
        error,
    }
}

fn execute(
    c: &Campaign,
    opts: &ExecOptions,
    todo: Todo,
    sink: RowSink,
    mut outcome: Outcome,
) -> Result<Outcome, Error> {
    outcome.to_do = todo.remaining();
    let pool = WorkerPool::new(outcome.threads, "aerotether-run")?;
    let stop = opts.stop.clone();
    let status_col = c
        .column_index("status")
        .expect("the summary has a status column");
    let flush_every = Duration::from_secs_f64(c.flush_seconds());
    let total = outcome.to_do;
    let start = Instant::now();
    let (tx, rx) = sync_channel::<RunRows>(4 * pool.threads() + 16);

    let written = std::thread::scope(|scope| {
        let (mode, name, every) = (opts.progress, c.name(), opts.plain_interval);
        let stop_w = &*stop;
        let writer = scope.spawn(move || {
            let reporter = Reporter::new(mode, name, total, every);
            write_rows(rx, sink, status_col, flush_every, stop_w, reporter, total)
        });
        pool.run_stream(
            todo,
            &stop,
            |id, ws| run_one(c, id, ws),
            |id, message| panic_row(c, id, &message),
            |row| tx.send(row).is_ok(),
        );
        drop(tx);
        writer.join()
    });
    outcome.wall_time_s = start.elapsed().as_secs_f64();
    let Ok(written) = written else {
        return Err(Error::Io("the row writer thread panicked".into()));
    };
    outcome.ran = written.done;
    outcome.by_status = written.by_status;
    match written.sink {
        RowSink::Parts(w) => outcome.parts = w.written().to_vec(),
        RowSink::Memory(t) => outcome.table = Some(t),
        RowSink::Discard => {}
    }
    if let Some(e) = written.error {
        return Err(Error::Io(format!(
            "writing part files failed after {} runs: {e}",
            written.done
        )));
    }
    outcome.interrupted = written.done < outcome.to_do && stop.load(Ordering::SeqCst);
    Ok(outcome)
}
