"""How far two runs of one campaign agree, row by row: a change of solver, tolerance or build
against its baseline (issue 17, ``docs/stepper.md`` "Which solver runs where").

``python -m analysis.agreement A B [--columns q1,q2,...] [--rtol 1e-8]`` reads two campaign
directories that hold the same run ids (the same spec, run twice with one setting changed) and
prints, for every output column, over the rows that are ``ok`` in both:

- a float column: the median, 90th percentile and largest relative difference
  ``|b − a| / max(|a|, |b|)`` and how many rows agree within ``rtol``; where A carries the
  row's error estimate ``{q}_error_est`` (``integrator.error_estimate``), how many rows differ
  by more than that estimate and the largest ``|b − a| / estimate``;
- an integer column (slack counts): how many rows are identical.

Statuses are compared over every row (how many are identical, and each change ``old → new``).

Why a ratio to the error estimate: on a chaotic row (a slack-heavy pass) any perturbation at the
solver tolerance grows to the size of the quantity's spread, and the dt/2 partner behind
``{q}_error_est`` is one more sample of it, not a bound. A difference many times the estimate
says the row is chaotic, not that one of the two runs is wrong (``docs/accuracy.md``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl

from . import io as aio

DEFAULT_COLUMNS = (
    "delta_apoapse_m",
    "min_probe_altitude_m",
    "peak_strain_pass",
    "peak_strain_exit_300s",
    "peak_strain_exit_1000s",
    "peak_strain",
    "slack_events_pass",
    "slack_events",
)



def _joined(a: pl.DataFrame, b: pl.DataFrame) -> pl.DataFrame:
    for name, df in (("A", a), ("B", b)):
        if "run_id" not in df.columns:
            raise ValueError(f"table {name} has no run_id column")
        if df["run_id"].n_unique() != df.height:
            raise ValueError(f"table {name} holds a run_id more than once")
    ids_a, ids_b = set(a["run_id"].to_list()), set(b["run_id"].to_list())
    if ids_a != ids_b:
        raise ValueError(
            f"the tables hold different runs: {len(ids_a - ids_b)} run ids only in A, "
            f"{len(ids_b - ids_a)} only in B (compare two runs of the same spec)"
        )
    return a.join(b, on="run_id", how="inner", suffix="__b").sort("run_id")


def compare(a: pl.DataFrame, b: pl.DataFrame, columns=None, rtol: float = 1e-8) -> dict:
    """The agreement of two run tables with the same run ids (see the module doc).

    Returns ``{"rows", "status_identical", "status_changes": {(old, new): n}, "ok_rows",
    "columns": {name: {...}}}``; a float column's entry has ``kind = "float"``, ``n``,
    ``median``, ``p90``, ``max``, ``within_rtol`` and, with an estimate, ``estimated`` (rows with
    an estimate > 0), ``beyond_error_est`` and ``max_over_error_est``; an integer column's has
    ``kind = "integer"``, ``n`` and ``identical``. Columns missing from either table are
    skipped (``columns`` names them, default :data:`DEFAULT_COLUMNS`).
    """
    if not rtol >= 0.0:
        raise ValueError(f"rtol must be >= 0, got {rtol}")
    j = _joined(a, b)
    changes: dict[tuple[str, str], int] = {}
    for old, new in zip(j["status"].to_list(), j["status__b"].to_list()):
        if old != new:
            changes[(old, new)] = changes.get((old, new), 0) + 1
    ok = j.filter((pl.col("status") == "ok") & (pl.col("status__b") == "ok"))
    out = {
        "rows": j.height,
        "status_identical": j.height - sum(changes.values()),
        "status_changes": changes,
        "ok_rows": ok.height,
        "columns": {},
    }
    for name in columns or DEFAULT_COLUMNS:
        if name not in a.columns or name not in b.columns:
            continue
        both = ok.filter(pl.col(name).is_not_null() & pl.col(name + "__b").is_not_null())
        if a.schema[name].is_integer():
            out["columns"][name] = {
                "kind": "integer",
                "n": both.height,
                "identical": int((both[name] == both[name + "__b"]).sum()),
            }
            continue
        x, y = pl.col(name), pl.col(name + "__b")
        scale = pl.max_horizontal(x.abs(), y.abs())
        rel = both.select(
            pl.when(scale == 0.0).then(0.0).otherwise((y - x).abs() / scale).alias("r")
        )["r"]
        entry = {"kind": "float", "n": rel.len()}
        if rel.len():
            entry.update(
                median=rel.quantile(0.5, interpolation="linear"),
                p90=rel.quantile(0.9, interpolation="linear"),
                max=rel.max(),
                within_rtol=int((rel <= rtol).sum()),
            )
        est = name + "_error_est"
        if est in a.columns:
            ratios = both.filter(pl.col(est) > 0.0).select(
                ((y - x).abs() / pl.col(est)).alias("q")
            )["q"]
            entry["estimated"] = ratios.len()
            entry["beyond_error_est"] = int((ratios > 1.0).sum())
            entry["max_over_error_est"] = ratios.max() if ratios.len() else None
        out["columns"][name] = entry
    return out


def _fmt(x) -> str:
    return "–" if x is None else f"{x:.2e}"


def report(result: dict, rtol: float) -> str:
    """The result of :func:`compare` as markdown."""
    lines = [
        f"rows {result['rows']}, status identical {result['status_identical']}, "
        f"ok in both {result['ok_rows']}"
    ]
    for (old, new), n in sorted(result["status_changes"].items()):
        lines.append(f"status {old} -> {new}: {n}")
    lines += [
        "",
        f"| column | rows | relative difference: median | p90 | max | within {rtol:g} "
        "| beyond the row's error estimate | largest difference / estimate |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, e in result["columns"].items():
        if e["kind"] == "integer":
            lines.append(f"| {name} | {e['n']} | identical in {e['identical']} | | | | | |")
            continue
        if e["n"] == 0:
            lines.append(f"| {name} | 0 | | | | | | |")
            continue
        beyond = (
            f"{e['beyond_error_est']} of {e['estimated']}" if "estimated" in e else "no estimate"
        )
        lines.append(
            f"| {name} | {e['n']} | {_fmt(e['median'])} | {_fmt(e['p90'])} | {_fmt(e['max'])} "
            f"| {e['within_rtol']} | {beyond} | {_fmt(e.get('max_over_error_est'))} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m analysis.agreement",
        description="Row-by-row agreement of two runs of one campaign (same run ids).",
    )
    p.add_argument("a", type=Path, help="baseline campaign directory (runs/*.parquet)")
    p.add_argument("b", type=Path, help="campaign directory to compare with it")
    p.add_argument("--columns", help=f"comma-separated output columns (default {','.join(DEFAULT_COLUMNS)})")
    p.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance counted as agreement (default 1e-8)")
    a = p.parse_args(argv)
    cols = [c for c in a.columns.split(",") if c] if a.columns else None
    try:
        result = compare(aio.read_runs(a.a), aio.read_runs(a.b), cols, a.rtol)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(report(result, a.rtol))
    return 0


if __name__ == "__main__":
    sys.exit(main())
