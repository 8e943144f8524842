//! Issue 16, class 9: a campaign of 10⁹ runs (the most allowed) starts, is stopped, resumes
//! one shard, is stopped again, and `status` reports it — without ever listing its ids. Each
//! execution is stopped (the Ctrl-C flag) as soon as it has written a part file; the rows are
//! then checked: every run once, a resume runs only missing ids of its shard. Peak memory and
//! wall time are measured by `scripts/memory_campaign.sh --huge`, not asserted here.

mod campaign_common;

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use aerotether::campaign::spec::MAX_RUNS;
use aerotether::campaign::status::status;
use aerotether::campaign::{Campaign, ExecOptions, Outcome, Output, Shard, run_campaign};
use campaign_common::*;

fn spec_text(samples: u64) -> String {
    format!(
        r#"
name = "huge"
seed = 5
base = "base.toml"
[set]
"run.duration_s" = 2.0
[monte_carlo]
samples = {samples}
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 500.0
[execution]
batch_rows = 1000000
flush_seconds = 0.2
"#
    )
}

/// Runs the campaign and sets its stop flag once the directory holds more part files than
/// before (polling; the flag is what Ctrl-C sets).
fn run_until_a_part_file(c: &Campaign, out: &Path, resume: bool, shard: Shard) -> Outcome {
    let before = part_files(out).len();
    let opts = ExecOptions {
        threads: 2,
        output: Output::Dir(out.to_path_buf()),
        resume,
        shard,
        ..Default::default()
    };
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            while !finished.load(Ordering::SeqCst) {
                if part_files(out).len() > before {
                    opts.stop.store(true, Ordering::SeqCst);
                    return;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        });
        let o = run_campaign(c, &opts);
        finished.store(true, Ordering::SeqCst);
        o.unwrap()
    })
}

#[test]
fn a_billion_runs_start_stop_resume_a_shard_and_report() {
    assert_eq!(MAX_RUNS, 1_000_000_000);
    let tmp = tempfile::tempdir().unwrap();
    let c = Campaign::from_file(&write_spec(tmp.path(), "huge", &spec_text(MAX_RUNS))).unwrap();
    assert_eq!(c.run_count(), MAX_RUNS);
    let out = tmp.path().join("out");

    let first = run_until_a_part_file(&c, &out, false, Shard::WHOLE);
    assert!(first.interrupted);
    assert_eq!((first.shard_runs, first.to_do), (MAX_RUNS, MAX_RUNS));
    assert!(first.ran > 0 && first.ran < MAX_RUNS);
    let rows = read_rows(&out);
    assert_eq!(
        rows.unique().len() as u64,
        first.ran,
        "every finished run once"
    );
    let done_first: Vec<u64> = rows.rows.keys().copied().collect();

    let s = status(&out).unwrap();
    assert_eq!((s.done, s.missing), (first.ran, MAX_RUNS - first.ran));
    assert_eq!((s.duplicates, s.out_of_range), (0, 0));
    assert!(!s.complete());
    assert_eq!(s.missing_ranges.last().map(|r| r.1), Some(MAX_RUNS - 1));

    // One shard resumed: it skips the ids the first execution finished.
    let shard = Shard::new(2, 3).unwrap();
    let in_shard = done_first.iter().filter(|&&id| shard.contains(id)).count() as u64;
    let second = run_until_a_part_file(&c, &out, true, shard);
    assert!(second.interrupted);
    assert_eq!(second.shard_runs, shard.len(MAX_RUNS));
    assert_eq!(second.already_done, in_shard);
    assert_eq!(second.to_do, shard.len(MAX_RUNS) - in_shard);
    let rows = read_rows(&out);
    assert_eq!(
        rows.unique().len() as u64,
        first.ran + second.ran,
        "the resumed shard ran only missing ids"
    );
    let new: Vec<u64> = rows
        .rows
        .keys()
        .copied()
        .filter(|id| done_first.binary_search(id).is_err())
        .collect();
    assert_eq!(new.len() as u64, second.ran);
    assert!(new.iter().all(|&id| shard.contains(id)));

    let s = status(&out).unwrap();
    assert_eq!(s.done, first.ran + second.ran);
    assert_eq!(s.duplicates, 0);
    assert_eq!(s.incomplete_shards, vec![(3, vec![0, 1, 2])]);
}

#[test]
fn more_than_a_billion_runs_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "huge", &spec_text(MAX_RUNS + 1));
    let e = Campaign::from_file(&spec).unwrap_err().to_string();
    assert!(e.contains("1000000000"), "{e}");
    let o = run(&["check", spec.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
