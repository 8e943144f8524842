#!/usr/bin/env python3
"""Compare two aerotether tables: campaign directories or single Parquet files.

Usage:
  compare_tables.py A B [--ignore COL]... [--rtol R --columns C1,C2,...] [--common] [--nan-is-null]

A and B are each either a campaign directory (its ``runs/*.parquet`` are read and
concatenated) or one Parquet file (``sizing.parquet``, ``summary.parquet``, ...).
Rows are sorted by ``run_id`` when the table has one (by ``run_id`` and ``pass`` in a
passes table), else by ``grid_index``, else kept in file order. ``wall_time_s`` is always ignored (timing differs
between runs); ``--ignore`` drops more columns.

Without ``--rtol`` every remaining cell must be exactly equal (NaN equals NaN,
nulls must match) and the schemas (names, order, Arrow types) must be the same.
With ``--rtol R --columns ...`` only the listed columns are compared, floats to
a relative tolerance R (``|a - b| <= R * max(|a|, |b|)``), everything else
exactly: the check of a change that is meant to reproduce answers to a solver
tolerance rather than bit for bit.

With ``--nan-is-null`` a NaN cell equals a null one: the check against tables written
before not-applicable floats became null (issue 16 item 8).

With ``--common`` only the columns both tables have are compared (in A's order; the
columns only one side has are listed): the check of a change that adds columns and
must keep every existing one identical.

Prints a one-line summary; exits 0 when equal, 1 on a mismatch and 2 on a
usage/environment error (missing pyarrow, no parquet files, ...).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

IGNORED_COLUMNS = ("wall_time_s",)
SORT_KEYS = ("run_id", "grid_index")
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


def read_files(path: Path) -> tuple[list[Path], str]:
    if path.is_file():
        return [path], str(path)
    runs = path / "runs"
    files = sorted(runs.glob("*.parquet"))
    if not files:
        raise UsageError(f"no parquet files in {runs} (and {path} is not a file)")
    return files, str(path)


def load_table(path: Path, ignore: list[str]) -> tuple[pa.Table, int, str | None]:
    """The concatenated table of a directory or file, sorted by its key, and the file count."""
    files, name = read_files(path)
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
    drop = [c for c in list(IGNORED_COLUMNS) + ignore if c in table.column_names]
    if drop:
        table = table.drop_columns(drop)
    if "run_id" in table.column_names and "pass" in table.column_names:
        # A passes table (issue 31): one row per (run_id, pass).
        pairs = list(zip(table.column("run_id").to_pylist(), table.column("pass").to_pylist()))
        if None in {x for p in pairs for x in p} or len(set(pairs)) != len(pairs):
            raise UsageError(f"{name}: (run_id, pass) is not unique and non-null")
        return table.sort_by([("run_id", "ascending"), ("pass", "ascending")]), len(files), "run_id"
    key = next((k for k in SORT_KEYS if k in table.column_names), None)
    if key is None:
        return table, len(files), None
    col = table.column(key)
    if col.null_count:
        raise UsageError(f"{name}: {col.null_count} rows with a null {key}")
    n_unique = len(pc.unique(col))
    if n_unique != table.num_rows:
        raise UsageError(
            f"{name}: {key} is not unique "
            f"({table.num_rows} rows, {n_unique} distinct); the comparison would be ambiguous"
        )
    return table.sort_by(key), len(files), key


def values_equal(a, b, rtol: float = 0.0, nan_null: bool = False) -> bool:
    """Equality with NaN == NaN (floats within `rtol`), recursing into lists/structs/maps;
    with `nan_null` a NaN equals a null (tables written before NaN became null)."""
    if nan_null:
        a = None if isinstance(a, float) and math.isnan(a) else a
        b = None if isinstance(b, float) and math.isnan(b) else b
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        if rtol > 0.0 and math.isfinite(a) and math.isfinite(b):
            return abs(a - b) <= rtol * max(abs(a), abs(b))
        return a == b
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y, rtol, nan_null) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(values_equal(a[k], b[k], rtol, nan_null) for k in a)
    return type(a) is type(b) and a == b


def compare(ta: pa.Table, tb: pa.Table, key: str | None, columns: list[str] | None,
            rtol: float, name_a: str, name_b: str, nan_null: bool = False) -> int:
    if columns is None:
        schema_a = [(f.name, f.type) for f in ta.schema]
        schema_b = [(f.name, f.type) for f in tb.schema]
        if schema_a != schema_b:
            print("compare_tables.py: MISMATCH: schemas differ", file=sys.stderr)
            names_a, names_b = [n for n, _ in schema_a], [n for n, _ in schema_b]
            only_a = [n for n in names_a if n not in names_b]
            only_b = [n for n in names_b if n not in names_a]
            if only_a:
                print(f"  only in {name_a}: {only_a}", file=sys.stderr)
            if only_b:
                print(f"  only in {name_b}: {only_b}", file=sys.stderr)
            types_b = dict(schema_b)
            for n, typ in schema_a:
                if n in types_b and types_b[n] != typ:
                    print(f"  column {n!r}: {typ} vs {types_b[n]}", file=sys.stderr)
            if not only_a and not only_b and names_a != names_b:
                print(f"  column order: {names_a} vs {names_b}", file=sys.stderr)
            return 1
        columns = ta.column_names
    else:
        for c in columns:
            for t, n in ((ta, name_a), (tb, name_b)):
                if c not in t.column_names:
                    raise UsageError(f"{n}: no column {c!r}")

    if ta.num_rows != tb.num_rows:
        print(
            f"compare_tables.py: MISMATCH: row counts differ: {ta.num_rows} ({name_a}) "
            f"vs {tb.num_rows} ({name_b})",
            file=sys.stderr,
        )
        return 1
    ids = ta.column(key).to_pylist() if key else list(range(ta.num_rows))
    if key and ids != tb.column(key).to_pylist():
        ids_b = tb.column(key).to_pylist()
        print(
            f"compare_tables.py: MISMATCH: different {key} sets: "
            f"only in A: {sorted(set(ids) - set(ids_b))[:MAX_REPORTED]}, "
            f"only in B: {sorted(set(ids_b) - set(ids))[:MAX_REPORTED]}",
            file=sys.stderr,
        )
        return 1

    diffs = []
    n_diff_cells = 0
    worst = 0.0
    for name in columns:
        col_a = ta.column(name).to_pylist()
        col_b = tb.column(name).to_pylist()
        for i, (a, b) in enumerate(zip(col_a, col_b)):
            if isinstance(a, float) and isinstance(b, float) and math.isfinite(a) and math.isfinite(b):
                scale = max(abs(a), abs(b))
                if scale > 0:
                    worst = max(worst, abs(a - b) / scale)
            if not values_equal(a, b, rtol, nan_null):
                n_diff_cells += 1
                if len(diffs) < MAX_REPORTED:
                    diffs.append((name, ids[i], a, b))
    label = key or "row"
    if n_diff_cells:
        cols = sorted({d[0] for d in diffs})
        print(
            f"compare_tables.py: MISMATCH: {n_diff_cells} differing cells "
            f"(first in columns {cols}; largest relative difference {worst:.3e}):",
            file=sys.stderr,
        )
        for name, rid, a, b in diffs:
            print(f"  {label}={rid!r} {name}: {a!r} != {b!r}", file=sys.stderr)
        return 1
    how = "identical" if rtol == 0.0 else f"equal to rtol {rtol:g} (largest {worst:.3e})"
    print(f"compare_tables.py: OK: {ta.num_rows} rows x {len(columns)} columns {how}")
    return 0


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--ignore", action="append", default=[], help="drop this column too")
    ap.add_argument("--rtol", type=float, default=0.0)
    ap.add_argument("--columns", default=None, help="comma-separated columns (with --rtol)")
    ap.add_argument("--common", action="store_true", help="compare the shared columns only")
    ap.add_argument("--nan-is-null", action="store_true", help="a NaN cell equals a null one")
    args = ap.parse_args(argv[1:])
    if (args.rtol > 0.0) != (args.columns is not None):
        print("compare_tables.py: --rtol and --columns go together", file=sys.stderr)
        return 2
    try:
        ta, files_a, key_a = load_table(args.a, args.ignore)
        tb, files_b, key_b = load_table(args.b, args.ignore)
        if key_a != key_b:
            raise UsageError(f"sort keys differ: {key_a} vs {key_b}")
        columns = args.columns.split(",") if args.columns else None
        if args.common:
            shared = [c for c in ta.column_names if c in tb.column_names]
            only_a = [c for c in ta.column_names if c not in shared]
            only_b = [c for c in tb.column_names if c not in shared]
            if only_a or only_b:
                print(f"(common columns: {len(shared)}; only in A: {only_a or 'none'}; "
                      f"only in B: {len(only_b)} {only_b[:6]}{' ...' if len(only_b) > 6 else ''})")
            ta, tb = ta.select(shared), tb.select(shared)
        return compare(ta, tb, key_a, columns, args.rtol, str(args.a), str(args.b),
                       args.nan_is_null)
    except UsageError as exc:
        print(f"compare_tables.py: ERROR: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
