//! Determinism: identical rows (all columns but wall_time_s) for 1 and 2 threads and for a
//! campaign run as two shards into one directory; `status` exit codes (complete 0,
//! incomplete 1, error 2) and duplicate detection.

mod campaign_common;

use campaign_common::*;

const SPEC: &str = r#"
name = "det"
seed = 777
base = "base.toml"
[set]
"run.duration_s" = 120.0
[[axes]]
path = "tether.length_m"
values = [150e3, 170e3, 190e3]
[[axes]]
path = "tether.diameter_m"
values = [0.0015, 0.0025]
[monte_carlo]
samples = 4
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "truncated-normal"
apply = "offset"
mean = 0.0
sigma = 2000.0
low = -3000.0
high = 3000.0
[[monte_carlo.dispersions]]
path = "probe.mass_kg"
distribution = "uniform"
apply = "factor"
low = 0.9
high = 1.1
[execution]
batch_rows = 3
"#;

fn status(dir: &std::path::Path) -> std::process::Output {
    run(&["status", dir.to_str().unwrap()])
}

#[test]
fn threads_and_shards_give_identical_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "det", SPEC);
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    let sharded = tmp.path().join("sharded");

    let o = campaign(&spec, &one, &["--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = campaign(&spec, &two, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = read_rows(&one);
    let b = read_rows(&two);
    assert_eq!(a.len(), 24);
    assert_eq!(a.columns, b.columns);
    assert_eq!(a.comparable(), b.comparable(), "1 vs 2 threads");
    assert!(a.strings("status").iter().all(|s| s == "ok"));

    // Shard 0 of 2: incomplete, the odd ids missing.
    let o = campaign(&spec, &sharded, &["--shard", "0/2", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = status(&sharded);
    assert_eq!(s.status.code(), Some(1), "{}", stdout(&s));
    let text = stdout(&s);
    assert!(text.contains("missing    12: 1, 3, 5"), "{text}");
    assert!(text.contains("incomplete"), "{text}");
    assert!(text.contains("shards     of 2: incomplete 1\n"), "{text}");

    // Shard 1 of 2 into the same directory (no --resume needed: none of its ids are there).
    let o = campaign(&spec, &sharded, &["--shard", "1/2", "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = status(&sharded);
    assert_eq!(s.status.code(), Some(0), "{}", stdout(&s));
    assert!(stdout(&s).contains("complete"));
    let c = read_rows(&sharded);
    assert!(
        c.files
            .iter()
            .any(|f| f.to_string_lossy().contains("part-s000of002-"))
    );
    assert!(
        c.files
            .iter()
            .any(|f| f.to_string_lossy().contains("part-s001of002-"))
    );
    assert_eq!(a.comparable(), c.comparable(), "unsharded vs two shards");

    // Running a shard again without --resume is refused; with it, nothing is left to do.
    let o = campaign(&spec, &sharded, &["--shard", "1/2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let o = campaign(&spec, &sharded, &["--shard", "1/2", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_rows(&sharded).len(), 24);

    // status of a complete directory is 0; a copied part file makes duplicates (exit 1).
    assert_eq!(status(&one).status.code(), Some(0));
    let first = &a.files[0];
    std::fs::copy(
        first,
        one.join("runs").join("part-s000of001-000999.parquet"),
    )
    .unwrap();
    let s = status(&one);
    assert_eq!(s.status.code(), Some(1));
    assert!(stdout(&s).contains("duplicates 3: "), "{}", stdout(&s));

    // Not a campaign directory: exit 2.
    let s = status(&tmp.path().join("nothing-here"));
    assert_eq!(s.status.code(), Some(2));
    assert!(stderr(&s).contains("campaign.json"), "{}", stderr(&s));
}

#[test]
fn library_expansion_matches_the_files() {
    // The same run expanded in-process (the documented order and streams) gives the
    // parameters written by the binary.
    use aerotether::campaign::{Campaign, expand::expand};
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "det", SPEC);
    let c = Campaign::from_file(&spec).unwrap();
    assert_eq!(c.run_count(), 24);
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &["--shard", "2/5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    let ids: Vec<u64> = rows.rows.keys().copied().collect();
    assert_eq!(ids, vec![2, 7, 12, 17, 22]);
    let peri = rows.floats("periapse_altitude_m");
    for (k, id) in ids.iter().enumerate() {
        let p = expand(&c, *id);
        assert_eq!(p.grid_index, id / 4);
        assert_eq!(p.sample, id % 4);
        let v = aerotether::scene::paths::get(&p.tree, "orbit.periapse_altitude_m")
            .and_then(|v| v.as_float())
            .unwrap();
        assert_eq!(v, peri[k]);
    }
}

/// Issue 15: with error estimates, an accuracy target and replicas on, the rows (estimates,
/// spreads, `accuracy_met`, `refinements` included) are the same for 1 and 2 threads and for
/// two shards.
#[test]
fn issue15_estimates_and_replicas_are_deterministic_across_threads_and_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let text = SPEC.replace(
        "[set]\n",
        "[set]\n\"integrator.accuracy\" = 1e-6\n\"integrator.accuracy_on\" = [\"delta_apoapse_m\", \"peak_strain\"]\n\"integrator.max_refinements\" = 2\n\"run.sensitivity_replicas\" = 2\n",
    );
    let spec = write_spec(tmp.path(), "det", &text);
    let (one, two, sharded) = (
        tmp.path().join("one"),
        tmp.path().join("two"),
        tmp.path().join("sharded"),
    );
    for (dir, args) in [
        (&one, vec!["--threads", "1"]),
        (&two, vec!["--threads", "2"]),
        (&sharded, vec!["--shard", "0/2", "--threads", "2"]),
        (&sharded, vec!["--shard", "1/2", "--threads", "1"]),
    ] {
        let o = campaign(&spec, dir, &args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = read_rows(&one);
    assert_eq!(a.len(), 24);
    for col in [
        "delta_apoapse_m_error_est",
        "peak_strain_error_est",
        "slack_events_error_est",
        "accuracy_met",
        "refinements",
        "assessment_runs",
        "delta_apoapse_m_spread",
        "peak_strain_spread",
    ] {
        assert!(
            a.columns.iter().any(|(c, _)| c == col),
            "missing column {col}"
        );
    }
    // The target (1e-6) is met by some rows and not by others within the cap of 2 halvings:
    // both branches of the refinement run.
    let met = a.bools("accuracy_met");
    assert!(met.iter().any(|m| *m) && met.iter().any(|m| !*m), "{met:?}");
    assert_eq!(
        a.comparable(),
        read_rows(&two).comparable(),
        "1 vs 2 threads"
    );
    assert_eq!(
        a.comparable(),
        read_rows(&sharded).comparable(),
        "unsharded vs shards"
    );
}

/// Issue 15: whether runs estimate their error shapes the table, so an axis may not turn it
/// on and off; the campaign is refused before any run, naming the axis value.
#[test]
fn issue15_an_axis_over_the_estimate_switch_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let text =
        format!("{SPEC}\n[[axes]]\npath = \"integrator.error_estimate\"\nvalues = [false, true]\n");
    let spec = write_spec(tmp.path(), "det", &text);
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("axes[2].values[1]"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("one setting for the whole campaign"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}
