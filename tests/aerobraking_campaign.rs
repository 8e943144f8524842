//! Multi-pass campaigns (issue 31, item 3): every run's passes land in `passes/`, once each,
//! also after a kill and a resume; `passes` on the run row counts them; the new keys are
//! campaign paths like any other (a nested corridor key as an axis, the per-pass density sigma
//! dispersed).

mod campaign_common;

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use campaign_common::*;

const SPEC: &str = r#"
name = "multi_pass"
seed = 5
base = "multi_base.toml"
[set]
"integrator.dt_s" = 2.0
[[axes]]
path = "aerobraking.corridor.high"
values = [0.005, 0.01]
[[axes]]
path = "tether.length_m"
values = [150e3, 180e3]
[monte_carlo]
samples = 3
[[monte_carlo.dispersions]]
path = "aerobraking.pass_density_sigma"
distribution = "uniform"
apply = "absolute"
low = 0.0
high = 0.3
[execution]
batch_rows = 2
flush_seconds = 60.0
"#;

/// Checks that every run of `dir` has its passes once: as many pass rows as its `passes`
/// column, numbered 1..=passes; returns the number of runs.
fn passes_once(dir: &std::path::Path) -> usize {
    let runs = read_rows(dir);
    let passes = read_rows_in(dir, "passes");
    let count = runs.col("passes");
    let pass_col = passes.col("pass");
    assert_eq!(passes.columns[0].0, "run_id");
    for (id, rows) in &runs.rows {
        assert_eq!(rows.len(), 1, "run {id} once");
        let want = match rows[0][count] {
            Cell::U(n) => n,
            ref c => panic!("passes is {c:?}"),
        };
        let got = passes.rows.get(id).map_or(&[][..], |v| v.as_slice());
        let numbers: BTreeSet<u64> = got
            .iter()
            .map(|r| match r[pass_col] {
                Cell::U(k) => k,
                ref c => panic!("pass is {c:?}"),
            })
            .collect();
        assert_eq!(got.len() as u64, want, "run {id}: pass rows vs passes");
        assert_eq!(numbers, (1..=want).collect::<BTreeSet<u64>>(), "run {id}");
    }
    assert_eq!(
        passes.rows.len(),
        runs.rows.len(),
        "no pass rows of unknown runs"
    );
    runs.rows.len()
}

#[test]
fn every_pass_once_after_a_kill_a_lost_runs_file_and_a_resume() {
    let tmp = tempfile::tempdir().unwrap();
    // The base scene has the section, so that an axis may vary one of its keys.
    let base = format!(
        "{BASE}\n[aerobraking]\ntarget_apoapse_altitude_m = 1.0e6\nmax_passes = 3\n\
         [aerobraking.corridor]\nquantity = \"peak_strain_pass\"\nlow = 0.001\nhigh = 0.01\n\
         predictor = \"periapse\"\n"
    );
    std::fs::write(tmp.path().join("multi_base.toml"), base).unwrap();
    let spec = write_spec(tmp.path(), "multi_pass", SPEC);
    let out = tmp.path().join("killed");
    let mut child = bin()
        .args(["campaign", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--threads", "1", "--quiet"])
        .spawn()
        .unwrap();
    let start = Instant::now();
    while part_files(&out).is_empty() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("campaign ended ({status}) before it wrote a part file");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no part file after 120 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = read_rows(&out).len();
    assert!(partial < 12, "the kill came too late ({partial} rows)");
    // A kill between a batch's two files: its passes file written, its runs file not.
    let runs = part_files(&out);
    let last = runs.last().unwrap().clone();
    let name = last.file_name().unwrap().to_owned();
    assert!(
        out.join("passes").join(&name).exists(),
        "passes beside {name:?}"
    );
    std::fs::remove_file(&last).unwrap();

    let o = campaign(&spec, &out, &["--resume", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !out.join("passes").join(&name).exists(),
        "the orphan passes file is removed"
    );
    assert_eq!(passes_once(&out), 12);

    // The same rows as an uninterrupted run (both tables).
    let fresh = tmp.path().join("fresh");
    let o = campaign(&spec, &fresh, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(passes_once(&fresh), 12);
    assert_eq!(read_rows(&fresh).comparable(), read_rows(&out).comparable());
    let (a, b) = (read_rows_in(&fresh, "passes"), read_rows_in(&out, "passes"));
    assert_eq!(a.rows, b.rows);
    // The axis and the dispersion reached the runs: two corridor highs, and each run's own
    // density sigma (a per-pass factor that differs from 1 where the sigma is not 0).
    let r = read_rows(&fresh);
    let highs: BTreeSet<u64> = r
        .floats("aerobraking_corridor_high")
        .iter()
        .map(|h| h.to_bits())
        .collect();
    assert_eq!(highs.len(), 2);
    let sigmas = r.floats("aerobraking_pass_density_sigma");
    assert_eq!(sigmas.iter().filter(|s| **s > 0.0).count(), 12);
    let factors = a.floats("density_factor");
    assert!(factors.iter().all(|f| *f > 0.0) && factors.iter().any(|f| (f - 1.0).abs() > 1e-3));
    // Each run its own sequence of pass densities (a seed from its own stream): the first
    // passes' factors of the 12 runs all differ.
    let (pass_col, f_col) = (a.col("pass"), a.col("density_factor"));
    let firsts: BTreeSet<u64> = a
        .rows
        .values()
        .flatten()
        .filter(|r| r[pass_col] == Cell::U(1))
        .map(|r| match r[f_col] {
            Cell::F(bits) => bits,
            ref c => panic!("density_factor is {c:?}"),
        })
        .collect();
    assert_eq!(firsts.len(), 12);
}

#[test]
fn a_zipped_corridor_band_is_checked_step_by_step_not_value_by_value() {
    // The base band is 0.001-0.01; the zipped steps (0.02, 0.03) and (0.0005, 0.0008) are
    // each valid together, though 0.02 alone is no valid low and 0.0008 alone no valid high.
    let tmp = tempfile::tempdir().unwrap();
    let base = format!(
        "{BASE}\n[aerobraking]\ntarget_apoapse_altitude_m = 1.0e6\nmax_passes = 2\n\
         [aerobraking.corridor]\nquantity = \"peak_strain_pass\"\nlow = 0.001\nhigh = 0.01\n"
    );
    std::fs::write(tmp.path().join("zip_base.toml"), base).unwrap();
    let axes = |zip: &str| {
        format!(
            "name = \"zip\"\nseed = 1\nbase = \"zip_base.toml\"\n\
             [[axes]]\npath = \"aerobraking.corridor.low\"\nvalues = [0.02, 0.0005]\n{zip}\
             [[axes]]\npath = \"aerobraking.corridor.high\"\nvalues = [0.03, 0.0008]\n{zip}"
        )
    };
    let zipped = write_spec(tmp.path(), "zipped", &axes("zip = \"band\"\n"));
    let o = run(&["check", zipped.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("2 runs") || stdout(&o).contains("runs         2"),
        "{}",
        stdout(&o)
    );
    let crossed = write_spec(tmp.path(), "crossed", &axes(""));
    let o = run(&["check", crossed.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("axes[0].values[0] → aerobraking.corridor"),
        "{}",
        stderr(&o)
    );
}
