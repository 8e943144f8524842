//! Resume: after a SIGKILL the missing run ids (and only those) are run, stale temporary part
//! files are removed and never counted, and the rows equal an uninterrupted run. A different
//! spec is refused by hash; a directory with rows is refused without --resume; --resume on a
//! fresh or parts-less directory is a first start.

mod campaign_common;

use std::time::{Duration, Instant};

use campaign_common::*;

fn spec_text(duration_s: f64) -> String {
    format!(
        r#"
name = "resume"
seed = 11
base = "base.toml"
[set]
"run.duration_s" = {duration_s:?}
[[axes]]
path = "tether.length_m"
linspace = {{ start = 150e3, stop = 190e3, num = 10 }}
[[axes]]
path = "tether.diameter_m"
values = [0.0015, 0.002, 0.0025, 0.003]
[monte_carlo]
samples = 6
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 500.0
[execution]
batch_rows = 5
flush_seconds = 60.0
"#
    )
}

#[test]
fn resume_after_sigkill_runs_exactly_the_missing_ids() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "resume", &spec_text(500.0));
    let out = tmp.path().join("killed");

    let mut child = bin()
        .args(["campaign", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--threads", "1", "--quiet"])
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if !part_files(&out).is_empty() {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("campaign ended ({status}) before it wrote a part file");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no part file after 60 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    let partial = read_rows(&out);
    assert!(
        partial.len() < 240,
        "the kill came too late to test anything ({} rows)",
        partial.len()
    );
    assert_eq!(partial.len() % 5, 0, "only whole batches are visible");
    let s = run(&["status", out.to_str().unwrap()]);
    assert_eq!(s.status.code(), Some(1), "{}", stdout(&s));

    // Leftovers a kill can leave: our shard's temporary file (removed), another shard's
    // (left alone: it may be being written right now).
    let runs = out.join("runs");
    std::fs::write(
        runs.join("part-s000of001-000500.parquet.tmp"),
        b"half a file",
    )
    .unwrap();
    std::fs::write(
        runs.join("part-s001of002-000000.parquet.tmp"),
        b"someone else's",
    )
    .unwrap();

    // Without --resume: refused, with a hint.
    let o = campaign(&spec, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));

    let o = campaign(&spec, &out, &["--resume", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!runs.join("part-s000of001-000500.parquet.tmp").exists());
    assert!(runs.join("part-s001of002-000000.parquet.tmp").exists());
    std::fs::remove_file(runs.join("part-s001of002-000000.parquet.tmp")).unwrap();
    // New files continue after the highest sequence number, temporary ones included.
    assert!(runs.join("part-s000of001-000501.parquet").exists());

    let resumed = read_rows(&out);
    assert_eq!(resumed.len(), 240);
    assert_eq!(resumed.rows.len(), 240, "every run_id exactly once");
    let s = run(&["status", out.to_str().unwrap()]);
    assert_eq!(s.status.code(), Some(0), "{}", stdout(&s));

    // The rows equal an uninterrupted run's.
    let fresh = tmp.path().join("fresh");
    let o = campaign(&spec, &fresh, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_rows(&fresh).comparable(), resumed.comparable());

    // The partial rows were kept as they were (not rerun).
    for (id, rows) in &partial.rows {
        assert_eq!(&resumed.rows[id], rows);
    }
}

#[test]
fn a_different_spec_is_refused_by_hash() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "resume", &spec_text(10.0));
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    let old_hash = meta["spec_hash"].as_str().unwrap().to_string();

    let other = write_spec(tmp.path(), "other", &spec_text(20.0));
    for extra in [&["--resume"][..], &[][..]] {
        let o = campaign(&other, &out, extra);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(&old_hash), "{err}");
        assert!(err.contains("use another --out or delete"), "{err}");
    }
    // The base scene is part of the hash too.
    std::fs::write(
        tmp.path().join("base.toml"),
        BASE.replace("mass_kg = 500.0", "mass_kg = 501.0"),
    )
    .unwrap();
    let o = campaign(&spec, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&old_hash));
}

#[test]
fn resume_starts_fresh_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "resume", &spec_text(5.0));
    // No directory at all.
    let out = tmp.path().join("new");
    let o = campaign(&spec, &out, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_rows(&out).rows.len(), 240);
    // campaign.json (written by `slurm`) but no parts yet.
    let out2 = tmp.path().join("slurm_dir");
    run_ok(&[
        "slurm",
        spec.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--shards",
        "3",
    ]);
    assert!(out2.join("campaign.json").exists());
    assert!(part_files(&out2).is_empty());
    let o = campaign(&spec, &out2, &["--resume", "--shard", "1/3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_rows(&out2).rows.len(), 80);
}

#[test]
fn ctrl_c_keeps_finished_runs_and_exits_130() {
    // 6000 runs (seconds of work even in release), part files every 0.2 s: interrupt once
    // the first one shows that runs are being done.
    let tmp = tempfile::tempdir().unwrap();
    let text = spec_text(3000.0)
        .replace("num = 10", "num = 100")
        .replace("samples = 6", "samples = 15")
        .replace("batch_rows = 5", "batch_rows = 100000")
        .replace("flush_seconds = 60.0", "flush_seconds = 0.2");
    let spec = write_spec(tmp.path(), "resume", &text);
    let out = tmp.path().join("int");
    let mut child = bin()
        .args(["campaign", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--threads", "2", "--quiet"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while part_files(&out).is_empty() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("campaign ended ({status}) before it wrote a part file");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no part file after 60 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    let k = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let partial = read_rows(&out);
    assert!(
        partial.len() > 0 && partial.len() < 6000,
        "{} rows",
        partial.len()
    );
    assert_eq!(
        partial.unique().len(),
        partial.len(),
        "no run written twice"
    );
    let s = run(&["status", out.to_str().unwrap()]);
    assert_eq!(s.status.code(), Some(1), "{}", stdout(&s));
    assert!(
        !runs_tmp_left(&out),
        "temporary part file left after a clean stop"
    );
}

fn runs_tmp_left(dir: &std::path::Path) -> bool {
    std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
}
