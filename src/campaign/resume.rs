//! Scanning a campaign directory's part files: which run ids are there (and how often), which
//! statuses, and where a shard's next part file number starts.
//!
//! Only complete files count: a part file exists under its `.parquet` name only after it was
//! written in full and renamed, so the `.parquet.tmp` a killed process leaves behind is never
//! mistaken for finished rows; [`remove_stale_tmp`] deletes a shard's own leftovers (never
//! another shard's, which may be writing right now). Every part file's `spec_hash` must be the
//! campaign's.

use std::collections::BTreeMap;
use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};

use arrow_array::{Array, StringArray, UInt64Array};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use super::idset::IdSet;
use super::shard::Shard;
use super::sink::check_part_name;
use crate::error::Error;

/// How often each run id occurs, as two compact sets (seen once, seen again): memory grows
/// with the finished runs' layout, not with the run count (see [`IdSet`]).
#[derive(Debug, Clone, Default)]
pub struct IdCounts {
    run_count: u64,
    seen: IdSet,
    again: IdSet,
    /// Rows whose run id is ≥ the run count.
    pub out_of_range: u64,
    /// Rows read.
    pub rows: u64,
}

impl IdCounts {
    /// Empty counts for ids `0..run_count` (allocates nothing).
    pub fn new(run_count: u64) -> Self {
        IdCounts {
            run_count,
            ..IdCounts::default()
        }
    }

    /// Counts one row.
    pub fn add(&mut self, id: u64) {
        self.rows += 1;
        if id >= self.run_count {
            self.out_of_range += 1;
            return;
        }
        if !self.seen.insert(id) {
            self.again.insert(id);
        }
    }

    /// Whether `id` is present.
    pub fn contains(&self, id: u64) -> bool {
        self.seen.contains(id)
    }

    /// Whether `id` occurs more than once.
    pub fn duplicated(&self, id: u64) -> bool {
        self.again.contains(id)
    }

    /// Distinct ids present.
    pub(crate) fn distinct(&self) -> u64 {
        self.seen.len()
    }

    /// Distinct ids present more than once.
    pub(crate) fn duplicate_count(&self) -> u64 {
        self.again.len()
    }

    /// Ids present more than once, as maximal runs, ascending.
    pub fn duplicates(&self) -> impl Iterator<Item = Range<u64>> + '_ {
        self.again.ranges()
    }

    /// Ids of `0..run_count` missing, as maximal runs, ascending.
    pub fn missing(&self) -> impl Iterator<Item = Range<u64>> + '_ {
        self.seen.gaps(self.run_count)
    }

    /// The distinct ids present.
    pub fn seen(&self) -> &IdSet {
        &self.seen
    }

    /// The distinct ids present, without the counts.
    pub(crate) fn into_seen(self) -> IdSet {
        self.seen
    }
}

/// What a directory's part files hold.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Complete part files, sorted by name.
    pub files: Vec<PathBuf>,
    /// Run-id occurrences.
    pub ids: IdCounts,
    /// Rows by status (when asked for).
    pub statuses: BTreeMap<String, u64>,
}

/// Complete part files (`*.parquet`) in `runs_dir`, sorted by name.
pub fn part_files(runs_dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    let entries = match std::fs::read_dir(runs_dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(files),
        Err(e) => {
            return Err(Error::Io(format!(
                "cannot list {}: {e}",
                runs_dir.display()
            )));
        }
    };
    for entry in entries {
        let entry = entry.map_err(|e| Error::Io(e.to_string()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".parquet") && !name.starts_with(['.', '_']) {
            check_part_name(&name).map_err(|why| bad_name(&entry.path(), &why))?;
            files.push(entry.path());
        }
    }
    files.sort();
    Ok(files)
}

/// The refusal of a file in the runs directory whose name is not one a campaign writes.
fn bad_name(path: &Path, why: &str) -> Error {
    Error::Refused(format!(
        "{}: not a part file of a campaign (allowed: {why}); move it out of the directory to continue",
        path.display()
    ))
}

/// Reads `run_id` (and `status`) of every complete part file. With `spec_hash`, a file written
/// for another campaign is an error.
pub fn scan(
    runs_dir: &Path,
    run_count: u64,
    spec_hash: Option<&str>,
    with_status: bool,
) -> Result<Scan, Error> {
    let files = part_files(runs_dir)?;
    let mut ids = IdCounts::new(run_count);
    let mut statuses = BTreeMap::new();
    for f in &files {
        // A file that cannot be read as a part file (truncated, not Parquet, no run_id) is
        // bad input like any other, exit code 2 (issue 16, class 6).
        read_part(f, spec_hash, with_status, &mut ids, &mut statuses).map_err(|e| match e {
            Error::Io(m) => Error::Refused(format!(
                "{}: not a readable part file ({m}); move it out of the directory to continue",
                f.display()
            )),
            other => other,
        })?;
    }
    Ok(Scan {
        files,
        ids,
        statuses,
    })
}

fn read_part(
    path: &Path,
    spec_hash: Option<&str>,
    with_status: bool,
    ids: &mut IdCounts,
    statuses: &mut BTreeMap<String, u64>,
) -> Result<(), Error> {
    let io = |e: &dyn std::fmt::Display| Error::Io(e.to_string());
    let file = File::open(path).map_err(|e| io(&e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| io(&e))?;
    if let Some(want) = spec_hash {
        let kv = builder.metadata().file_metadata().key_value_metadata();
        let got = kv
            .and_then(|kv| kv.iter().find(|k| k.key == "spec_hash"))
            .and_then(|k| k.value.clone())
            .unwrap_or_default();
        if got != want {
            return Err(Error::Refused(format!(
                "part file {} belongs to campaign {}, not {want}",
                path.display(),
                if got.is_empty() { "(none)" } else { &got }
            )));
        }
    }
    let schema = builder.schema().clone();
    let id_col = schema
        .index_of("run_id")
        .map_err(|_| io(&"no run_id column"))?;
    let status_col = if with_status {
        schema.index_of("status").ok()
    } else {
        None
    };
    let mut roots = vec![id_col];
    roots.extend(status_col);
    let mask = ProjectionMask::roots(builder.parquet_schema(), roots);
    let reader = builder.with_projection(mask).build().map_err(|e| io(&e))?;
    for batch in reader {
        let batch = batch.map_err(|e| io(&e))?;
        let id = batch
            .column_by_name("run_id")
            .and_then(|c| c.as_any().downcast_ref::<UInt64Array>())
            .ok_or_else(|| io(&"run_id is not a uint64 column"))?;
        for v in id.values() {
            ids.add(*v);
        }
        if status_col.is_some()
            && let Some(s) = batch
                .column_by_name("status")
                .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        {
            for i in 0..s.len() {
                *statuses.entry(s.value(i).to_string()).or_insert(0) += 1;
            }
        }
    }
    Ok(())
}

/// Next free part-file number of `shard` in `runs_dir`: one past the highest, counting
/// temporary files too. A name that looks like a part file but is out of range is refused.
pub(crate) fn next_seq(runs_dir: &Path, shard: Shard) -> Result<u64, Error> {
    let mut next = 0;
    if let Ok(entries) = std::fs::read_dir(runs_dir) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some((s, seq)) =
                check_part_name(&name).map_err(|why| bad_name(&entry.path(), &why))?
                && s == shard
            {
                next = next.max(seq + 1);
            }
        }
    }
    Ok(next)
}

/// Deletes `shard`'s leftover `.parquet.tmp` files (a killed writer's); returns how many.
pub(crate) fn remove_stale_tmp(runs_dir: &Path, shard: Shard) -> Result<usize, Error> {
    let mut removed = 0;
    if let Ok(entries) = std::fs::read_dir(runs_dir) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.ends_with(".tmp")
                && let Ok(Some((s, _))) = check_part_name(&name)
                && s == shard
            {
                std::fs::remove_file(entry.path()).map_err(|e| {
                    Error::Io(format!("cannot remove {}: {e}", entry.path().display()))
                })?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// Removes this shard's files in a multi-pass campaign's `passes_dir` that have no runs part
/// file of the same name in `runs_dir` (a kill between the two writes of a batch, whose runs
/// are then run again) and its temporary leftovers; returns how many.
pub(crate) fn remove_orphan_passes(
    passes_dir: &Path,
    runs_dir: &Path,
    shard: Shard,
) -> Result<usize, Error> {
    let mut removed = 0;
    if let Ok(entries) = std::fs::read_dir(passes_dir) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Ok(Some((s, _))) = check_part_name(&name)
                && s == shard
                && (name.ends_with(".tmp") || !runs_dir.join(&name).exists())
            {
                std::fs::remove_file(entry.path()).map_err(|e| {
                    Error::Io(format!("cannot remove {}: {e}", entry.path().display()))
                })?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        let mut c = IdCounts::new(130);
        for id in [0, 5, 5, 129, 200] {
            c.add(id);
        }
        assert_eq!(c.distinct(), 3);
        assert!(c.duplicated(5));
        assert_eq!(c.out_of_range, 1);
        assert_eq!(c.duplicates().collect::<Vec<_>>(), vec![5..6]);
        assert_eq!(c.duplicate_count(), 1);
        assert_eq!(
            c.missing().collect::<Vec<_>>(),
            vec![1..5, 6..129],
            "127 ids missing"
        );
    }
}
