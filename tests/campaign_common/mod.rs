//! Helpers shared by the campaign tests: a cheap base scene, spec files in a temp dir, the
//! binary, and reading a campaign's part files back into comparable rows.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray, UInt64Array};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// A short version of the paper scene: 4 segments, 300 s from true anomaly −40°, one-pass.
pub const BASE: &str = r#"
name = "test_base"
[gravity]
model = "j2"
[atmosphere]
model = "exponential"
reference_density_kg_per_m3 = 0.020
scale_height_m = 11_100.0
limit_altitude_m = 300_000.0
[orbiter]
mass_kg = 1000.0
drag_coefficient = 2.0
frontal_area_m2 = 1.0
[probe]
mass_kg = 500.0
drag_coefficient = 1.0
frontal_area_m2 = 1.0
[tether]
length_m = 180_000.0
diameter_m = 0.002
segments = 4
drag_coefficient = 2.0
[orbit]
altitude_reference_radius_m = 3_397_000.0
periapse_altitude_m = 200_000.0
eccentricity = 0.5
inclination_deg = 45.0
start = "true-anomaly"
true_anomaly_deg = -40.0
[integrator]
mode = "one-pass"
rho_b = 0.9
[run]
duration_s = 300.0
"#;

/// The aerotether binary.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_aerotether"));
    c.env_remove("RUST_BACKTRACE");
    c
}

/// Writes `base.toml` and `NAME.toml` (with `base = "base.toml"` unless the text sets one)
/// into `dir`; returns the spec path.
pub fn write_spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the binary with `args`.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

/// Runs and requires exit 0.
pub fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?} failed ({}):\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// `campaign SPEC --out DIR --quiet` plus `extra`.
pub fn campaign(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "campaign",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// A cell, comparable (floats by bit pattern, so NaN equals NaN).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Cell {
    /// f64 bits.
    F(u64),
    /// u64.
    U(u64),
    /// i64.
    I(i64),
    /// bool.
    B(bool),
    /// string.
    S(String),
    /// null (a missing value; floats only).
    Null,
}

/// A campaign's rows: column names with their types, and rows by run_id (a run_id occurring
/// more than once is collected in the Vec).
#[derive(Debug, Default)]
pub struct Rows {
    /// (name, type) per column, from the first part file.
    pub columns: Vec<(String, DataType)>,
    /// run_id → rows.
    pub rows: BTreeMap<u64, Vec<Vec<Cell>>>,
    /// Part files read.
    pub files: Vec<PathBuf>,
}

impl Rows {
    /// Index of a column.
    pub fn col(&self, name: &str) -> usize {
        self.columns
            .iter()
            .position(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Every row once, sorted by run_id (panics on duplicates).
    pub fn unique(&self) -> Vec<&Vec<Cell>> {
        self.rows
            .iter()
            .map(|(id, r)| {
                assert_eq!(r.len(), 1, "run_id {id} occurs {} times", r.len());
                &r[0]
            })
            .collect()
    }

    /// The rows without `wall_time_s`, sorted by run_id.
    pub fn comparable(&self) -> Vec<Vec<Cell>> {
        let skip = self.col("wall_time_s");
        self.unique()
            .into_iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .filter(|(i, _)| *i != skip)
                    .map(|(_, c)| c.clone())
                    .collect()
            })
            .collect()
    }

    /// Values of a string column, by run_id order.
    pub fn strings(&self, name: &str) -> Vec<String> {
        let i = self.col(name);
        self.unique()
            .into_iter()
            .map(|r| match &r[i] {
                Cell::S(s) => s.clone(),
                other => panic!("{name} is not a string: {other:?}"),
            })
            .collect()
    }

    /// Values of a float column, by run_id order.
    pub fn floats(&self, name: &str) -> Vec<f64> {
        let i = self.col(name);
        self.unique()
            .into_iter()
            .map(|r| match &r[i] {
                Cell::F(b) => f64::from_bits(*b),
                Cell::Null => f64::NAN,
                other => panic!("{name} is not a float: {other:?}"),
            })
            .collect()
    }

    /// Values of a bool column, by run_id order.
    pub fn bools(&self, name: &str) -> Vec<bool> {
        let i = self.col(name);
        self.unique()
            .into_iter()
            .map(|r| match &r[i] {
                Cell::B(v) => *v,
                other => panic!("{name} is not a bool: {other:?}"),
            })
            .collect()
    }

    /// Values of a u64 column, by run_id order.
    pub fn uints(&self, name: &str) -> Vec<u64> {
        let i = self.col(name);
        self.unique()
            .into_iter()
            .map(|r| match &r[i] {
                Cell::U(v) => *v,
                other => panic!("{name} is not a u64: {other:?}"),
            })
            .collect()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.values().map(|r| r.len()).sum()
    }
}

/// Complete part files of a campaign directory.
pub fn part_files(dir: &Path) -> Vec<PathBuf> {
    part_files_in(dir, "runs")
}

/// The part files of `dir/sub` (`runs`, or a multi-pass campaign's `passes`), sorted.
pub fn part_files_in(dir: &Path, sub: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir.join(sub)) {
        Ok(e) => e
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// Reads every part file of `dir`.
pub fn read_rows(dir: &Path) -> Rows {
    read_rows_in(dir, "runs")
}

/// Reads every part file of `dir/sub` (rows grouped by their first column, the run id).
pub fn read_rows_in(dir: &Path, sub: &str) -> Rows {
    let mut out = Rows::default();
    for f in part_files_in(dir, sub) {
        let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(&f).unwrap()).unwrap();
        let cols: Vec<(String, DataType)> = builder
            .schema()
            .fields()
            .iter()
            .map(|f| (f.name().clone(), f.data_type().clone()))
            .collect();
        if out.columns.is_empty() {
            out.columns = cols.clone();
        } else {
            assert_eq!(out.columns, cols, "part files with different schemas");
        }
        for batch in builder.build().unwrap() {
            let batch = batch.unwrap();
            for r in 0..batch.num_rows() {
                let mut row = Vec::with_capacity(batch.num_columns());
                for c in batch.columns() {
                    let a = c.as_any();
                    let cell = match c.data_type() {
                        _ if c.is_null(r) => Cell::Null,
                        DataType::Float64 => {
                            Cell::F(a.downcast_ref::<Float64Array>().unwrap().value(r).to_bits())
                        }
                        DataType::UInt64 => {
                            Cell::U(a.downcast_ref::<UInt64Array>().unwrap().value(r))
                        }
                        DataType::Int64 => {
                            Cell::I(a.downcast_ref::<Int64Array>().unwrap().value(r))
                        }
                        DataType::Boolean => {
                            Cell::B(a.downcast_ref::<BooleanArray>().unwrap().value(r))
                        }
                        DataType::Utf8 => Cell::S(
                            a.downcast_ref::<StringArray>()
                                .unwrap()
                                .value(r)
                                .to_string(),
                        ),
                        other => panic!("unexpected column type {other}"),
                    };
                    row.push(cell);
                }
                let id = match row[0] {
                    Cell::U(id) => id,
                    _ => panic!("first column is not run_id"),
                };
                out.rows.entry(id).or_default().push(row);
            }
        }
        out.files.push(f);
    }
    out
}

/// Key-value metadata of a part file.
pub fn kv_metadata(file: &Path) -> BTreeMap<String, String> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(file).unwrap()).unwrap();
    builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The hardening tests' acceptance form on one case's output: records a failure unless it
/// exited 2 with every needle in stderr and no panic or backtrace.
pub fn refused(what: &str, o: &Output, needles: &[&str], failures: &mut Vec<String>) {
    let err = String::from_utf8_lossy(&o.stderr);
    let mut bad = Vec::new();
    if o.status.code() != Some(2) {
        bad.push(format!("exit {:?}", o.status.code()));
    }
    for n in needles {
        if !err.contains(n) {
            bad.push(format!("stderr lacks {n:?}"));
        }
    }
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        bad.push("panic".into());
    }
    if !bad.is_empty() {
        failures.push(format!("{what}: {}\n  stderr: {err}", bad.join(", ")));
    }
}

/// Fails with every recorded failure, if any.
pub fn finish(failures: Vec<String>) {
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every file under `dir`, relative, sorted (to show that nothing was written).
pub fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        if let Ok(entries) = std::fs::read_dir(&d) {
            for e in entries.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p.clone());
                }
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}
