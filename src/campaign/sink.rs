//! The row sink: rows buffered into a [`Table`] and written as Parquet part files
//! `DIR/runs/part-s{K:03}of{N:03}-{seq:06}.parquet`.
//!
//! Each part file is written to a temporary name and renamed when complete
//! ([`crate::table::write_parquet`]), so a file under its final name is always whole. The shard
//! tag keeps shards from colliding in one directory; `seq` continues after the highest sequence
//! number that shard already has (temporary leftovers included), so a resume never reuses a
//! name. Every file carries the campaign's spec hash, name and the binary's version as Parquet
//! key-value metadata, and every column its unit in the field metadata.

use std::path::{Path, PathBuf};

use super::shard::Shard;
use crate::table::{ColumnSpec, Table, Value, write_parquet};

/// Sub-directory of the output directory that holds the part files.
pub(crate) const RUNS_DIR: &str = "runs";

/// Sub-directory of a multi-pass campaign's pass rows (`[aerobraking]`): one part file per runs
/// part file, of the same name, written just before it, so that a runs part file under its
/// final name always has its passes beside it; a passes file without its runs file (a kill
/// between the two writes) is removed on resume ([`super::resume::remove_orphan_passes`]).
pub(crate) const PASSES_DIR: &str = "passes";

/// Name of part file `seq` of a shard.
pub(crate) fn part_file_name(shard: Shard, seq: u64) -> String {
    format!("part-{}-{seq:06}.parquet", shard.tag())
}

/// Parses a part-file name (also with a `.tmp` suffix) into (shard, seq).
pub(crate) fn parse_part_name(name: &str) -> Option<(Shard, u64)> {
    let stem = name
        .strip_suffix(".parquet.tmp")
        .or_else(|| name.strip_suffix(".parquet"))?;
    let rest = stem.strip_prefix("part-s")?;
    let (k, rest) = rest.split_once("of")?;
    let (n, seq) = rest.split_once('-')?;
    let shard = Shard {
        index: k.parse().ok()?,
        count: n.parse().ok()?,
    };
    Some((shard, seq.parse().ok()?))
}

/// Highest part-file sequence number accepted in a directory (a campaign writes one number
/// per batch: far fewer).
pub(crate) const MAX_PART_SEQ: u64 = 999_999_999_999;

/// Checks a file name found in a runs directory (untrusted, issue 16 class 1): `Ok(None)` for a
/// name that is not a part-file name at all (not `part-….parquet[.tmp]`), `Ok(Some((shard,
/// seq)))` for a well-formed one, and `Err(why)` for a name that looks like a part file but
/// whose shard `K/N` (0 ≤ K < N ≤ [`super::shard::MAX_SHARDS`]) or number (at most
/// [`MAX_PART_SEQ`]) is unreadable or out of range.
pub(crate) fn check_part_name(name: &str) -> Result<Option<(Shard, u64)>, String> {
    let is_part =
        name.starts_with("part-") && (name.ends_with(".parquet") || name.ends_with(".parquet.tmp"));
    if !is_part {
        return Ok(None);
    }
    let expected = format!(
        "a part-file name part-sKKKofNNN-SSSSSS.parquet with 0 <= K < N <= {} and SSSSSS <= {MAX_PART_SEQ}",
        super::shard::MAX_SHARDS
    );
    let (shard, seq) = parse_part_name(name).ok_or_else(|| expected.clone())?;
    if Shard::new(shard.index, shard.count).is_err() || seq > MAX_PART_SEQ {
        return Err(expected);
    }
    Ok(Some((shard, seq)))
}

/// The key-value metadata of every part file of a campaign.
pub(crate) fn part_metadata(spec_hash: &str, name: &str, shard: Shard) -> Vec<(String, String)> {
    vec![
        ("spec_hash".to_string(), spec_hash.to_string()),
        ("aerotether_version".to_string(), crate::VERSION.to_string()),
        ("campaign".to_string(), name.to_string()),
        ("shard".to_string(), shard.to_string()),
    ]
}

/// What one run gives the writer: its row in the campaign's column order, and the rows of its
/// passes for `passes/` (a multi-pass run's, `[aerobraking]`; none otherwise).
pub(crate) struct RunRows {
    /// The run table's row.
    pub row: Vec<Value>,
    /// The passes table's rows ([`crate::observe::passes::PassRow::values`]).
    pub passes: Vec<Vec<Value>>,
}

impl From<Vec<Value>> for RunRows {
    fn from(row: Vec<Value>) -> Self {
        RunRows {
            row,
            passes: Vec::new(),
        }
    }
}

/// Where finished rows go.
pub(crate) enum RowSink {
    /// Part files in a campaign directory.
    Parts(PartWriter),
    /// One in-memory table (tests, benches).
    Memory(Table),
    /// Nowhere (benches).
    Discard,
}

impl RowSink {
    /// Adds a run's rows; returns whether the buffer reached its batch size.
    pub(crate) fn push(&mut self, rows: RunRows) -> bool {
        let RunRows { row, passes } = rows;
        match self {
            RowSink::Parts(w) => {
                if let Some((_, t)) = &mut w.passes {
                    for p in passes {
                        t.push_row(p);
                    }
                }
                w.push(row)
            }
            RowSink::Memory(t) => {
                t.push_row(row);
                false
            }
            RowSink::Discard => false,
        }
    }

    /// Rows buffered and not yet written.
    pub(crate) fn pending(&self) -> usize {
        match self {
            RowSink::Parts(w) => w.table.len(),
            _ => 0,
        }
    }

    /// Writes the buffered rows (a part file), if any.
    pub(crate) fn flush(&mut self) -> std::io::Result<()> {
        match self {
            RowSink::Parts(w) => w.flush().map(|_| ()),
            _ => Ok(()),
        }
    }
}

/// Buffers rows and writes them as numbered part files.
pub(crate) struct PartWriter {
    runs_dir: PathBuf,
    shard: Shard,
    next_seq: u64,
    batch_rows: usize,
    table: Table,
    metadata: Vec<(String, String)>,
    written: Vec<PathBuf>,
    /// The passes directory and its buffered rows (a multi-pass campaign).
    passes: Option<(PathBuf, Table)>,
}

impl PartWriter {
    /// A writer into `runs_dir` whose first file is number `first_seq`.
    pub fn new(
        runs_dir: &Path,
        shard: Shard,
        first_seq: u64,
        batch_rows: usize,
        columns: Vec<ColumnSpec>,
        metadata: Vec<(String, String)>,
    ) -> Self {
        PartWriter {
            runs_dir: runs_dir.to_path_buf(),
            shard,
            next_seq: first_seq,
            batch_rows: batch_rows.max(1),
            table: Table::new(columns),
            metadata,
            written: Vec::new(),
            passes: None,
        }
    }

    /// Also writes the passes table ([`PASSES_DIR`]) into `passes_dir`.
    pub(crate) fn with_passes(mut self, passes_dir: &Path) -> Self {
        let table = Table::new(crate::observe::passes::PassRow::specs());
        self.passes = Some((passes_dir.to_path_buf(), table));
        self
    }

    /// Adds a row; returns whether a batch is full.
    pub fn push(&mut self, row: Vec<Value>) -> bool {
        self.table.push_row(row);
        self.table.len() >= self.batch_rows
    }

    /// Writes the buffer as the next part file (nothing when empty).
    pub(crate) fn flush(&mut self) -> std::io::Result<Option<PathBuf>> {
        if self.table.is_empty() {
            return Ok(None);
        }
        let name = part_file_name(self.shard, self.next_seq);
        if let Some((dir, passes)) = &mut self.passes {
            // Before the runs file: a runs file under its final name has its passes.
            std::fs::create_dir_all(&*dir)?;
            write_parquet(&dir.join(&name), passes, &self.metadata)?;
            passes.clear();
        }
        let path = self.runs_dir.join(name);
        write_parquet(&path, &self.table, &self.metadata)?;
        self.next_seq += 1;
        self.table.clear();
        self.written.push(path.clone());
        Ok(Some(path))
    }

    /// Files written so far.
    pub fn written(&self) -> &[PathBuf] {
        &self.written
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        let s = Shard {
            index: 3,
            count: 16,
        };
        let n = part_file_name(s, 42);
        assert_eq!(n, "part-s003of016-000042.parquet");
        assert_eq!(parse_part_name(&n), Some((s, 42)));
        assert_eq!(parse_part_name(&format!("{n}.tmp")), Some((s, 42)));
        assert_eq!(parse_part_name("part-00001.parquet"), None);
        assert_eq!(check_part_name(&n), Ok(Some((s, 42))));
        assert_eq!(check_part_name("notes.parquet"), Ok(None));
        for bad in [
            "part-00001.parquet",
            "part-s000of000-000001.parquet",
            "part-s005of004-000001.parquet",
            "part-s000of99999999999999-000001.parquet",
            "part-s000of001-99999999999999999999.parquet",
            "part-s000of001-18446744073709551615.parquet.tmp",
        ] {
            assert!(check_part_name(bad).is_err(), "{bad}");
        }
    }
}
