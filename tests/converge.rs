//! `aerotether converge` (issue 14, item 5): one row per segment count × step factor in
//! (N, factor) order, the step exactly `factor ×` the scene's own step at that N, rows
//! bit-identical whatever the thread count, and bad lists refused before any run.

mod campaign_common;

use std::fs::File;
use std::path::Path;

use arrow_array::{Array, Float64Array, StringArray, UInt64Array};
use campaign_common::*;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// Columns of `DIR/convergence.parquet`: (name, cells as comparable strings; floats by bits).
fn read(dir: &Path) -> Vec<(String, Vec<String>)> {
    let f = File::open(dir.join("convergence.parquet")).expect("convergence.parquet");
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let mut cols: Vec<(String, Vec<String>)> = names.into_iter().map(|n| (n, vec![])).collect();
    for batch in b.build().unwrap() {
        let batch = batch.unwrap();
        for (c, col) in batch.columns().iter().enumerate() {
            for r in 0..batch.num_rows() {
                let a = col.as_any();
                let cell = if col.is_null(r) {
                    "null".to_string()
                } else if let Some(x) = a.downcast_ref::<Float64Array>() {
                    format!("f{:x}", x.value(r).to_bits())
                } else if let Some(x) = a.downcast_ref::<UInt64Array>() {
                    x.value(r).to_string()
                } else if let Some(x) = a.downcast_ref::<StringArray>() {
                    x.value(r).to_string()
                } else {
                    format!("{:?}", col.slice(r, 1))
                };
                cols[c].1.push(cell);
            }
        }
    }
    cols
}

fn column<'a>(cols: &'a [(String, Vec<String>)], name: &str) -> &'a [String] {
    &cols
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

fn float(cell: &str) -> f64 {
    f64::from_bits(u64::from_str_radix(cell.trim_start_matches('f'), 16).unwrap())
}

fn converge(scene: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "converge",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn rows_in_n_then_factor_order_with_exact_steps_and_thread_independent() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, BASE).unwrap();
    let lists = ["--segments", "4,2", "--dt-factors", "0.5,1"];
    let one = tmp.path().join("one");
    let o = converge(&scene, &one, &[&lists[..], &["--threads", "1"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let two = tmp.path().join("two");
    let o = converge(&scene, &two, &[&lists[..], &["--threads", "2"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));

    let a = read(&one);
    assert_eq!(column(&a, "segments"), ["2", "2", "4", "4"]);
    let factors: Vec<f64> = column(&a, "dt_factor").iter().map(|c| float(c)).collect();
    assert_eq!(factors, [1.0, 0.5, 1.0, 0.5]);
    assert!(column(&a, "status").iter().all(|s| s == "ok"));
    let dt: Vec<f64> = column(&a, "dt_s").iter().map(|c| float(c)).collect();
    let steps: Vec<u64> = column(&a, "steps")
        .iter()
        .map(|c| c.parse().unwrap())
        .collect();
    for k in [0, 2] {
        assert_eq!(steps[k + 1], 2 * steps[k], "half the step, twice the steps");
        assert!((dt[k + 1] - dt[k] / 2.0).abs() <= 1e-15 * dt[k]);
        assert!(
            (dt[k] * steps[k] as f64 - 300.0).abs() < 1e-9,
            "same duration"
        );
    }
    assert!(dt[2] < dt[0], "more segments, a smaller stable step");
    for w in [
        "peak_strain_exit_300s",
        "peak_strain_exit_1000s",
        "delta_apoapse_m",
    ] {
        column(&a, w);
    }

    let b = read(&two);
    assert_eq!(a.len(), b.len());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        if name != "wall_time_s" {
            assert_eq!(x, y, "column {name} differs between 1 and 2 threads");
        }
    }
}

#[test]
fn bad_lists_exit_2_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, BASE).unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--segments", "2,2"], "--segments"),
        (&["--dt-factors", "1,0"], "--dt-factors"),
        (&["--dt-factors", "1.5"], "(0, 1]"),
        (&["--set", "tether.segments=3"], "tether.segments"),
        // The option, not the scene key it becomes (issue 16 class 7).
        (&["--segments", "0"], "`--segments`: 0"),
    ];
    for (k, (extra, needle)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("out{k}"));
        let o = converge(&scene, &out, extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle),
            "{extra:?}: stderr lacks {needle:?}: {}",
            stderr(&o)
        );
        assert!(!out.exists(), "{extra:?}: no output before validation");
    }
}
