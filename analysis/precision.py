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

When ``DIR/reference.json`` (written by ``aerotether precision``) is present, the
plot also shades each quantity's *reference floor* (100 x the disagreement of the
DOP853 reference with the Richardson cross-check; errors there are reported as
the floor, an upper bound) and marks the *chaotic spread* of the quantity under
1 um / 1 mm perturbations of the initial periapse, and ``precision.md`` gains a
section with both.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import polars as pl
from matplotlib.ticker import FuncFormatter, NullFormatter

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


def read_reference(directory) -> dict | None:
    """``DIR/reference.json`` as a dict, or None when absent or unreadable."""
    path = Path(directory) / "reference.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def reference_floor(reference: dict | None, quantity: str, kind: str) -> float:
    """The claim floor of ``quantity`` (``kind`` rel/abs) from reference.json, NaN if none."""
    if not reference:
        return math.nan
    a = (reference.get("agreement") or {}).get(quantity) or {}
    v = a.get("floor_rel" if kind == "rel" else "floor_abs")
    return float(v) if isinstance(v, (int, float)) else math.nan


def chaotic_spreads(reference: dict | None, quantity: str, kind: str) -> dict[float, float]:
    """``{perturbation magnitude [m]: spread}`` of ``quantity`` from reference.json."""
    if not reference or not reference.get("chaos"):
        return {}
    q = (reference["chaos"].get("quantities") or {}).get(quantity) or {}
    spreads = q.get("spread_rel" if kind == "rel" else "spread_abs") or {}
    out = {}
    for m, v in spreads.items():
        if isinstance(v, (int, float)) and v > 0:
            out[float(m)] = float(v)
    return dict(sorted(out.items()))


_FAMILY_COLORS = {
    "one-pass": ("#08519c", "#3182bd", "#6baed6", "#9ecae1"),
    "converged": ("#006d2c", "#31a354", "#74c476", "#a1d99b"),
    "implicit": ("#54278f", "#756bb1", "#9e9ac8", "#bcbddc"),
}
_RHO_MARKERS = {"0": "o", "0.5": "s", "0.9": "D", "1": "^"}


def method_style(methods: list[str]) -> dict[str, tuple]:
    """``{method: (color, marker, linestyle)}``: generalized-alpha modes by colour family
    (darker for smaller rho_b), rho_b by marker; rk4 red, dop853 black; others tab10."""
    cmap = plt.get_cmap("tab10")
    style, other = {}, 0
    for m in methods:
        g = re.match(r"^genalpha-(?P<mode>.+)-rho(?P<rho>[0-9.]+)$", m)
        if g and g.group("mode") in _FAMILY_COLORS:
            shades = _FAMILY_COLORS[g.group("mode")]
            rhos = list(_RHO_MARKERS)
            i = rhos.index(g.group("rho")) if g.group("rho") in rhos else len(shades) - 1
            style[m] = (shades[min(i, len(shades) - 1)], _RHO_MARKERS.get(g.group("rho"), "v"), "-")
        elif m == "rk4":
            style[m] = ("#d62728", "P", "--")
        elif m == "dop853":
            style[m] = ("black", "*", "--")
        else:
            style[m] = (cmap(other % 10), "osD^vP*Xh<>"[other % 11], "-.")
            other += 1
    return style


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
    """CPU time at which a ladder (coarse → fine) reaches ``err <= level`` *and stays there*:
    the first point from which every finer point is at or below the level (a ladder whose
    error crosses the level by luck and rises again has not reached it yet).

    With ``interpolate`` the time is interpolated linearly in log(error) ×
    log(CPU time) between the last point above the level and that point; the first
    ladder point is taken as is (no extrapolation).
    Returns NaN when the level is never reached.
    """
    cpu = np.asarray(cpu, dtype=float)
    err = np.asarray(err, dtype=float)
    below = err <= level
    i = None
    for k in range(len(err) - 1, -1, -1):
        if not below[k]:
            break
        i = k
    if i is None:
        return math.nan
    t, e = cpu[i], err[i]
    if not interpolate or i == 0:
        return float(t)
    t0, e0 = cpu[i - 1], err[i - 1]
    if e <= 0 or e0 <= 0 or t <= 0 or t0 <= 0 or e0 == e:
        return float(t)
    frac = (math.log(level) - math.log(e0)) / (math.log(e) - math.log(e0))
    return float(math.exp(math.log(t0) + frac * (math.log(t) - math.log(t0))))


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
    first ladder point from which the error stays at or below the level, and ``others`` (the other methods'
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
                        above = np.nonzero(err > level)[0]
                        first = int(above[-1] + 1) if len(above) else 0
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
        "CPU time at which each method reaches the error level and stays at or below it on every finer setting"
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


def plot_work_precision(df: pl.DataFrame, path, levels=DEFAULT_LEVELS, reference: dict | None = None) -> Path:
    """Write ``work_precision_figure`` to ``path`` (PNG); returns the path."""
    path = Path(path)
    save(work_precision_figure(df, levels, reference), path)
    return path


def work_precision_figure(df: pl.DataFrame, levels=DEFAULT_LEVELS, reference: dict | None = None):
    """Error against CPU time (log-log), one line per method. With several scenes:
    rows = scenes, columns = error quantities; with one scene the quantities wrap
    into rows of three. ``reference`` (reference.json) adds the claim floor
    (grey band) and the chaotic spreads (orange lines).  Returns the Figure."""
    scenes = sorted(df.get_column("scene").unique().to_list())
    quantities = error_quantities(df)
    if not quantities:
        raise ValueError("precision table has no usable err_<quantity>_rel/abs column")
    methods = sorted(df.get_column("method").unique().to_list())
    style = method_style(methods)
    if len(scenes) == 1:
        ncols = min(3, len(quantities))
        nrows = math.ceil(len(quantities) / ncols)
        cells = [(scenes[0], q, divmod(k, ncols)) for k, q in enumerate(quantities)]
    else:
        nrows, ncols = len(scenes), len(quantities)
        cells = [(sc, q, (r, c)) for r, sc in enumerate(scenes) for c, q in enumerate(quantities)]
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(5.0 * ncols, 4.0 * nrows + 1.2), squeeze=False, layout="constrained"
    )
    used = set()
    handles = {}
    for scene, q, (r, c) in cells:
        used.add((r, c))
        ax = axes[r][c]
        sdf = df.filter(pl.col("scene") == scene)
        col, ekind = error_column(df, q)
        drawn = False
        for m in methods:
            lad = ladder(sdf, scene, m, col) if col in sdf.columns else sdf.clear()
            lad = lad.filter((pl.col(col) > 0) & (pl.col("cpu_time_s") > 0)) if lad.height else lad
            if lad.height == 0:
                continue
            color, marker, ls = style[m]
            (line,) = ax.loglog(lad.get_column("cpu_time_s").to_numpy(), lad.get_column(col).to_numpy(),
                                marker=marker, color=color, linestyle=ls, label=m, linewidth=1.3,
                                markersize=4.5)
            handles.setdefault(m, line)
            drawn = True
        for level in levels:
            ax.axhline(level, color="0.6", linestyle=":", linewidth=0.8)
        if len(scenes) == 1:
            for mag, spread in chaotic_spreads(reference, q, ekind).items():
                ls = "-" if mag < 1e-4 else "--"
                h = ax.axhline(spread, color="#ff7f0e", linestyle=ls, linewidth=1.1)
                handles.setdefault(f"chaotic spread, periapse \u00b1{mag:g} m", h)
        floor = reference_floor(reference, q, ekind) if len(scenes) == 1 else math.nan
        if math.isfinite(floor) and floor > 0:
            y0, y1 = ax.get_ylim()
            lo = min(y0, 0.3 * floor)
            ax.axhspan(lo * 1e-3, floor, color="0.85", zorder=0)
            ax.axhline(floor, color="0.45", linewidth=0.9)
            ax.set_ylim(lo, max(y1, 3.0 * floor))
            handles.setdefault("below the reference floor (errors there reported at it)",
                               plt.Rectangle((0, 0), 1, 1, color="0.85"))
        if q.startswith("slack_events"):
            ax.text(0.98, 0.02, "exact counts (error 0) not shown", transform=ax.transAxes,
                    ha="right", va="bottom", fontsize="x-small", color="0.4")
        ok = sdf.filter(pl.col("status") == "ok") if "status" in sdf.columns else sdf
        cpu = ok.filter(pl.col("cpu_time_s") > 0).get_column("cpu_time_s")
        decades = math.inf
        if cpu.len() > 0:  # the same time axis on every panel of a scene
            lo, hi = float(cpu.min()) / 1.3, float(cpu.max()) * 1.3
            ax.set_xlim(lo, hi)
            decades = math.log10(hi / lo)
        ax.set_xlabel("CPU time [s]")
        word = "relative" if ekind == "rel" else "absolute"
        ax.set_ylabel(f"{word} error in {q}")
        ax.set_title(f"{scene}: {q}", fontsize="medium")
        ax.grid(True, which="both", alpha=0.25)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:g}"))
        # Minor labels (2 and 5) only on axes spanning at most 3 decades: wider ones crowd.
        ax.xaxis.set_minor_formatter(FuncFormatter(_minor_label) if decades <= 3 else NullFormatter())
        if not drawn:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
    for r in range(nrows):
        for c in range(ncols):
            if (r, c) not in used:
                axes[r][c].set_visible(False)
    if handles:
        fig.legend(list(handles.values()), list(handles.keys()), loc="outside lower center",
                   ncol=min(6, len(handles)), fontsize="small")
    fig.suptitle("Work-precision (dotted: error levels " + ", ".join(f"{lv:g}" for lv in levels) + ")")
    return fig


def reference_markdown(reference: dict | None) -> str:
    """The reference agreement and chaotic-spread sections of precision.md."""
    if not reference:
        return ""
    lines = ["## Reference", ""]
    ref = reference.get("reference") or {}
    rich = reference.get("richardson") or {}
    lines.append(
        f"DOP853 at rtol {ref.get('rtol', math.nan):g} (atol {ref.get('atol', math.nan):g}), "
        f"cross-checked by Richardson extrapolation of `{rich.get('method', '?')}` "
        f"at dt = {', '.join(f'{d:.4g}' for d in rich.get('dt_s') or [])} s. "
        "Errors below the floor (100 x the disagreement) are reported as the floor."
    )
    lines += ["", "| quantity | disagreement (abs) | disagreement (rel) | floor (rel) | claimed |",
              "|---|---|---|---|---|"]
    for q, a in (reference.get("agreement") or {}).items():
        def f(v):
            return "—" if v is None else f"{v:.3g}"
        lines.append(f"| {q} | {f(a.get('abs'))} {a.get('unit', '')} | {f(a.get('rel'))} | "
                     f"{f(a.get('floor_rel'))} | {'yes' if a.get('claimed') else 'no'} |")
    chaos = reference.get("chaos")
    if chaos:
        mags = sorted({float(m) for q in chaos["quantities"].values() for m in q.get("spread_rel", {})})
        lines += ["", "## Chaotic spread", "",
                  f"Relative spread of each quantity over `{chaos.get('method')}` runs (dt = "
                  f"{chaos.get('dt_s', math.nan):.4g} s) with the initial periapse moved by the amounts below.",
                  "", "| quantity | " + " | ".join(f"\u00b1{m:g} m" for m in mags) + " |",
                  "|---|" + "---|" * len(mags)]
        for q, d in chaos["quantities"].items():
            cells = []
            for m in mags:
                v = next((v for k, v in d.get("spread_rel", {}).items() if float(k) == m), None)
                cells.append("—" if v is None else f"{v:.3g}")
            lines.append(f"| {q} | " + " | ".join(cells) + " |")
    lines.append("")
    return "\n".join(lines)


def run(directory, levels=DEFAULT_LEVELS, interpolate: bool = True, quiet: bool = True) -> tuple[Path, Path]:
    directory = Path(directory)
    df = read_precision(directory)
    reference = read_reference(directory)
    png = plot_work_precision(df, directory / "precision.png", levels, reference)
    md = write_fastest_markdown(fastest_methods(df, levels, interpolate), directory / "precision.md", interpolate)
    extra = reference_markdown(reference)
    if extra:
        md.write_text(md.read_text(encoding="utf-8") + "\n" + extra, encoding="utf-8")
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
