"""Work-precision diagrams and the "fastest method to reach an error level" table.

Usage::

    python -m analysis.precision DIR [--levels 1e-2 1e-4 1e-6] [--no-interpolate] [--quiet]

Reads ``DIR/precision.parquet`` and writes ``DIR/precision.png`` (error against
CPU time, log-log, one line per method; one subplot per error quantity and one
row per scene) and ``DIR/precision.md`` (fastest method per scene, quantity and
error level).

Columns of precision.parquet:
    ``scene`` (utf8), ``method`` (utf8, e.g. ``genalpha-one-pass-rho0.5``, ``rk4``),
    ``setting`` (float64: dt_s or rtol), ``setting_kind`` (utf8 ``dt_s`` | ``rtol``),
    ``cpu_time_s`` (float64, median), ``steps``, ``force_evaluations`` (int64),
    ``err_<quantity>_abs`` / ``err_<quantity>_rel`` (float64, may be NaN).

The relative error is used when it has any finite positive value for a
quantity, else the absolute error (the axis label says which).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np
import polars as pl
from matplotlib.ticker import FuncFormatter

from ._plotting import plt, save

DEFAULT_LEVELS = (1e-2, 1e-4, 1e-6)
_ERR_RE = re.compile(r"^err_(?P<q>.+)_(?P<kind>abs|rel)$")


def _minor_label(x: float, _pos=None) -> str:
    if x <= 0:
        return ""
    mantissa = x / 10 ** math.floor(math.log10(x))
    return f"{x:g}" if abs(mantissa - round(mantissa)) < 1e-6 and round(mantissa) in (2, 5) else ""


def read_precision(directory) -> pl.DataFrame:
    return pl.read_parquet(Path(directory) / "precision.parquet")


def _usable(df: pl.DataFrame, col: str) -> bool:
    if col not in df.columns:
        return False
    s = df.get_column(col).cast(pl.Float64).drop_nulls().drop_nans()
    return bool((s > 0).any())


def error_quantities(df: pl.DataFrame) -> list[str]:
    """Quantities with an ``err_<q>_rel`` or ``err_<q>_abs`` column holding at
    least one finite positive value, in column order."""
    seen: list[str] = []
    for c in df.columns:
        m = _ERR_RE.match(c)
        if m and m.group("q") not in seen:
            q = m.group("q")
            if _usable(df, f"err_{q}_rel") or _usable(df, f"err_{q}_abs"):
                seen.append(q)
    return seen


def error_column(df: pl.DataFrame, quantity: str, kind: str = "auto") -> tuple[str, str]:
    """``(column, "rel"|"abs")`` for ``quantity``; ``kind="auto"`` prefers rel."""
    if kind in ("rel", "abs"):
        return f"err_{quantity}_{kind}", kind
    if _usable(df, f"err_{quantity}_rel"):
        return f"err_{quantity}_rel", "rel"
    return f"err_{quantity}_abs", "abs"


def ladder(df: pl.DataFrame, scene: str, method: str, err_col: str) -> pl.DataFrame:
    """One method's points from coarse to fine (decreasing ``setting``: larger dt
    or rtol first; by CPU time when there is no setting), without NaN errors."""
    part = df.filter((pl.col("scene") == scene) & (pl.col("method") == method))
    sort_col, desc = ("setting", True) if "setting" in part.columns else ("cpu_time_s", False)
    part = part.sort(sort_col, descending=desc)
    return part.filter(
        pl.col(err_col).is_not_null() & pl.col(err_col).is_not_nan() & pl.col("cpu_time_s").is_not_null()
    )


def time_to_reach(cpu: np.ndarray, err: np.ndarray, level: float, interpolate: bool = True) -> float:
    """CPU time at which a ladder (coarse → fine) first reaches ``err <= level``.

    With ``interpolate`` the time is interpolated linearly in log(error) ×
    log(CPU time) between the last point above the level and the first at or
    below it; the first ladder point is taken as is (no extrapolation).
    Returns NaN when the level is never reached.
    """
    cpu = np.asarray(cpu, dtype=float)
    err = np.asarray(err, dtype=float)
    for i, (t, e) in enumerate(zip(cpu, err)):
        if e <= level:
            if not interpolate or i == 0:
                return float(t)
            t0, e0 = cpu[i - 1], err[i - 1]
            if e <= 0 or e0 <= 0 or t <= 0 or t0 <= 0 or e0 == e:
                return float(t)
            frac = (math.log(level) - math.log(e0)) / (math.log(e) - math.log(e0))
            return float(math.exp(math.log(t0) + frac * (math.log(t) - math.log(t0))))
    return math.nan


def fastest_methods(
    df: pl.DataFrame,
    levels=DEFAULT_LEVELS,
    interpolate: bool = True,
    kind: str = "auto",
) -> pl.DataFrame:
    """Per scene, error quantity and level: the method reaching the level in the
    least CPU time.

    Columns: ``scene``, ``quantity``, ``error_kind`` (rel/abs), ``level``,
    ``method`` (null when no method reaches the level), ``cpu_time_s``
    (interpolated, see ``time_to_reach``), ``setting`` and ``setting_kind`` of the
    first ladder point at or below the level, and ``others`` (the other methods'
    times, fastest first, as text).
    """
    rows = []
    scenes = sorted(df.get_column("scene").unique().to_list())
    methods = sorted(df.get_column("method").unique().to_list())
    for scene in scenes:
        for q in error_quantities(df.filter(pl.col("scene") == scene)):
            col, ekind = error_column(df.filter(pl.col("scene") == scene), q, kind)
            for level in levels:
                reached = []
                for m in methods:
                    lad = ladder(df, scene, m, col)
                    if lad.height == 0:
                        continue
                    err = lad.get_column(col).to_numpy()
                    t = time_to_reach(lad.get_column("cpu_time_s").to_numpy(), err, level, interpolate)
                    if not math.isnan(t):
                        first = int(np.argmax(err <= level))
                        setting = lad.get_column("setting")[first] if "setting" in lad.columns else None
                        skind = lad.get_column("setting_kind")[first] if "setting_kind" in lad.columns else None
                        reached.append((t, m, setting, skind))
                reached.sort(key=lambda r: (r[0], r[1]))
                best = reached[0] if reached else (None, None, None, None)
                rows.append(
                    {
                        "scene": scene,
                        "quantity": q,
                        "error_kind": ekind,
                        "level": float(level),
                        "method": best[1],
                        "cpu_time_s": best[0],
                        "setting": None if best[2] is None else float(best[2]),
                        "setting_kind": best[3],
                        "others": "; ".join(f"{m} {t:.3g} s" for t, m, _, _ in reached[1:]),
                    }
                )
    schema = {
        "scene": pl.Utf8, "quantity": pl.Utf8, "error_kind": pl.Utf8, "level": pl.Float64,
        "method": pl.Utf8, "cpu_time_s": pl.Float64, "setting": pl.Float64,
        "setting_kind": pl.Utf8, "others": pl.Utf8,
    }
    return pl.DataFrame(rows, schema=schema)


def fastest_markdown(table: pl.DataFrame, interpolate: bool = True) -> str:
    lines = [
        "# Fastest method per error level",
        "",
        "CPU time at which each method first reaches the error level"
        + (", interpolated log-log between ladder points" if interpolate else ", first ladder point at or below it")
        + "; — where no method reaches it.",
        "",
        "| scene | quantity | error | level | fastest method | CPU time [s] | at setting | others |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in table.iter_rows(named=True):
        if r["method"] is None:
            method, t, setting = "—", "—", "—"
        else:
            method, t = f"`{r['method']}`", f"{r['cpu_time_s']:.4g}"
            setting = "—" if r["setting"] is None else f"{r['setting_kind'] or 'setting'} = {r['setting']:g}"
        lines.append(
            f"| {r['scene']} | {r['quantity']} | {r['error_kind']} | {r['level']:g} | {method} | {t} | "
            f"{setting} | {r['others'] or '—'} |"
        )
    lines.append("")
    return "\n".join(lines)


def write_fastest_markdown(table: pl.DataFrame, path, interpolate: bool = True) -> Path:
    path = Path(path)
    path.write_text(fastest_markdown(table, interpolate), encoding="utf-8")
    return path


def plot_work_precision(df: pl.DataFrame, path, levels=DEFAULT_LEVELS) -> Path:
    """Error against CPU time (log-log), one line per method; columns of
    subplots = error quantities, rows = scenes."""
    path = Path(path)
    scenes = sorted(df.get_column("scene").unique().to_list())
    quantities = error_quantities(df)
    if not quantities:
        raise ValueError("precision table has no usable err_<quantity>_rel/abs column")
    methods = sorted(df.get_column("method").unique().to_list())
    cmap = plt.get_cmap("tab10")
    markers = "osD^vP*Xh<>"
    style = {m: (cmap(i % 10), markers[i % len(markers)]) for i, m in enumerate(methods)}
    nrows, ncols = len(scenes), len(quantities)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.8 * ncols, 3.9 * nrows + 0.6), squeeze=False, layout="constrained"
    )
    for r, scene in enumerate(scenes):
        sdf = df.filter(pl.col("scene") == scene)
        for c, q in enumerate(quantities):
            ax = axes[r][c]
            col, ekind = error_column(df, q)
            drawn = False
            for m in methods:
                lad = ladder(sdf, scene, m, col) if col in sdf.columns else sdf.clear()
                lad = lad.filter((pl.col(col) > 0) & (pl.col("cpu_time_s") > 0)) if lad.height else lad
                if lad.height == 0:
                    continue
                color, marker = style[m]
                ax.loglog(lad.get_column("cpu_time_s").to_numpy(), lad.get_column(col).to_numpy(),
                          marker=marker, color=color, label=m, linewidth=1.4, markersize=5)
                drawn = True
            for level in levels:
                ax.axhline(level, color="0.6", linestyle=":", linewidth=0.8)
            ax.set_xlabel("CPU time [s]")
            word = "relative" if ekind == "rel" else "absolute"
            ax.set_ylabel(f"{word} error in {q}")
            ax.set_title(f"{scene}: {q}", fontsize="medium")
            ax.grid(True, which="both", alpha=0.25)
            ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:g}"))
            ax.xaxis.set_minor_formatter(FuncFormatter(_minor_label))  # 2 and 5 only: no collisions
            if drawn:
                ax.legend(fontsize="x-small")
            else:
                ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
    fig.suptitle("Work-precision (dotted: error levels " + ", ".join(f"{lv:g}" for lv in levels) + ")")
    save(fig, path)
    return path


def run(directory, levels=DEFAULT_LEVELS, interpolate: bool = True, quiet: bool = True) -> tuple[Path, Path]:
    directory = Path(directory)
    df = read_precision(directory)
    png = plot_work_precision(df, directory / "precision.png", levels)
    md = write_fastest_markdown(fastest_methods(df, levels, interpolate), directory / "precision.md", interpolate)
    if not quiet:
        print(png)
        print(md)
    return png, md


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.precision",
                                     description="Work-precision plot and fastest-method table.")
    parser.add_argument("dir", type=Path, help="directory holding precision.parquet")
    parser.add_argument("--levels", type=float, nargs="+", default=list(DEFAULT_LEVELS))
    parser.add_argument("--no-interpolate", action="store_true",
                        help="take the first ladder point at/below each level instead of interpolating")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    run(args.dir, tuple(args.levels), not args.no_interpolate, args.quiet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
