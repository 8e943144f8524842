#!/usr/bin/env python3
"""Compare the run tables of two aerotether campaign output directories.

Usage: compare_tables.py DIR_A DIR_B

Reads DIR/runs/*.parquet of each directory, drops the column ``wall_time_s``
(timing differs between runs), sorts by ``run_id`` and requires

  * the same schema (column names, in order, and Arrow types),
  * the same number of rows,
  * exactly equal values (NaN equals NaN; nulls must match).

Prints a one-line summary; exits 0 when equal, 1 on a mismatch and 2 on a
usage/environment error (missing pyarrow, no parquet files, ...).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

IGNORED_COLUMNS = ("wall_time_s",)
SORT_KEY = "run_id"
MAX_REPORTED = 10

try:
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq
except ImportError as exc:  # pragma: no cover - depends on the environment
    print(
        f"compare_tables.py: pyarrow is not installed ({exc}); "
        "install it with `pip install pyarrow`",
        file=sys.stderr,
    )
    sys.exit(2)


class UsageError(Exception):
    pass


def load_table(directory: Path) -> tuple[pa.Table, int]:
    """Concatenated, sorted run table of DIR/runs/*.parquet and the file count."""
    runs = directory / "runs"
    files = sorted(runs.glob("*.parquet"))
    if not files:
        raise UsageError(f"no parquet files in {runs}")
    tables = []
    for f in files:
        try:
            tables.append(pq.read_table(f))
        except Exception as exc:  # noqa: BLE001 - report any reader error
            raise UsageError(f"cannot read {f}: {exc}") from exc
    first = tables[0].schema
    for f, t in zip(files, tables):
        if not t.schema.equals(first, check_metadata=False):
            raise UsageError(
                f"{f} has a different schema than {files[0]}:\n"
                f"  {t.schema}\n  vs\n  {first}"
            )
    table = pa.concat_tables(tables)
    drop = [c for c in IGNORED_COLUMNS if c in table.column_names]
    if drop:
        table = table.drop_columns(drop)
    if SORT_KEY not in table.column_names:
        raise UsageError(f"{directory}: no column {SORT_KEY!r} (columns: {table.column_names})")
    key = table.column(SORT_KEY)
    if key.null_count:
        raise UsageError(f"{directory}: {key.null_count} rows with a null {SORT_KEY}")
    n_unique = len(pc.unique(key))
    if n_unique != table.num_rows:
        raise UsageError(
            f"{directory}: {SORT_KEY} is not unique "
            f"({table.num_rows} rows, {n_unique} distinct); the comparison would be ambiguous"
        )
    return table.sort_by(SORT_KEY), len(files)


def values_equal(a, b) -> bool:
    """Exact equality with NaN == NaN, recursing into lists/structs/maps."""
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(values_equal(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: compare_tables.py DIR_A DIR_B", file=sys.stderr)
        return 2
    dir_a, dir_b = Path(argv[1]), Path(argv[2])
    try:
        ta, files_a = load_table(dir_a)
        tb, files_b = load_table(dir_b)
    except UsageError as exc:
        print(f"compare_tables.py: ERROR: {exc}", file=sys.stderr)
        return 2

    schema_a = [(f.name, f.type) for f in ta.schema]
    schema_b = [(f.name, f.type) for f in tb.schema]
    if schema_a != schema_b:
        print("compare_tables.py: MISMATCH: schemas differ", file=sys.stderr)
        names_a, names_b = [n for n, _ in schema_a], [n for n, _ in schema_b]
        only_a = [n for n in names_a if n not in names_b]
        only_b = [n for n in names_b if n not in names_a]
        if only_a:
            print(f"  only in {dir_a}: {only_a}", file=sys.stderr)
        if only_b:
            print(f"  only in {dir_b}: {only_b}", file=sys.stderr)
        types_b = dict(schema_b)
        for name, typ in schema_a:
            if name in types_b and types_b[name] != typ:
                print(f"  column {name!r}: {typ} vs {types_b[name]}", file=sys.stderr)
        if not only_a and not only_b and names_a != names_b:
            print(f"  column order: {names_a} vs {names_b}", file=sys.stderr)
        return 1

    if ta.num_rows != tb.num_rows:
        ids_a = set(ta.column(SORT_KEY).to_pylist())
        ids_b = set(tb.column(SORT_KEY).to_pylist())
        print(
            f"compare_tables.py: MISMATCH: row counts differ: {ta.num_rows} ({dir_a}) "
            f"vs {tb.num_rows} ({dir_b}); "
            f"{SORT_KEY}s only in A: {sorted(ids_a - ids_b)[:MAX_REPORTED]}, "
            f"only in B: {sorted(ids_b - ids_a)[:MAX_REPORTED]}",
            file=sys.stderr,
        )
        return 1

    ids = ta.column(SORT_KEY).to_pylist()
    if ids != tb.column(SORT_KEY).to_pylist():
        ids_b = tb.column(SORT_KEY).to_pylist()
        print(
            f"compare_tables.py: MISMATCH: different {SORT_KEY} sets: "
            f"only in A: {sorted(set(ids) - set(ids_b))[:MAX_REPORTED]}, "
            f"only in B: {sorted(set(ids_b) - set(ids))[:MAX_REPORTED]}",
            file=sys.stderr,
        )
        return 1

    diffs = []  # (column, run_id, a, b)
    n_diff_cells = 0
    for name in ta.column_names:
        col_a = ta.column(name).to_pylist()
        col_b = tb.column(name).to_pylist()
        for i, (a, b) in enumerate(zip(col_a, col_b)):
            if not values_equal(a, b):
                n_diff_cells += 1
                if len(diffs) < MAX_REPORTED:
                    diffs.append((name, ids[i], a, b))
    if n_diff_cells:
        cols = sorted({d[0] for d in diffs})
        print(
            f"compare_tables.py: MISMATCH: {n_diff_cells} differing cells "
            f"(first in columns {cols}):",
            file=sys.stderr,
        )
        for name, rid, a, b in diffs:
            print(f"  {SORT_KEY}={rid!r} {name}: {a!r} != {b!r}", file=sys.stderr)
        return 1

    ignored = ", ".join(c for c in IGNORED_COLUMNS)
    print(
        f"compare_tables.py: OK: {ta.num_rows} rows x {ta.num_columns} columns identical "
        f"({files_a} vs {files_b} parquet files; ignored {ignored})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
