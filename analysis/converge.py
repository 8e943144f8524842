"""Convergence study in the segment count N and the time step (``aerotether converge``).

Usage::

    python -m analysis.converge DIR [--rtol 0.01] [--atol 0] [--count-tol 0] [--quiet]

Reads ``DIR/convergence.parquet`` (``aerotether converge SCENE.toml --segments 6,12,24,48,96
[--dt-factors 1,0.5,0.25] --out DIR``) and writes

    ``DIR/convergence.png``  one row per key output: its value and its successive
                             differences against N (at the finest dt factor) and
                             against dt (at the finest N); outputs that do not
                             converge have a red title and background
    ``DIR/convergence.md``   the same as tables: values, successive differences,
                             observed orders, Richardson value, verdict

Columns used: ``segments`` (uint64), ``dt_factor`` (float: the step is dt_factor × the
scene's own step choice at that N), ``dt_s`` (plot axis of the dt study when present),
``status`` (only ``ok`` rows are used; the others are listed as excluded), optionally
``status_detail``, and the key outputs present (absent ones are skipped):
``delta_apoapse_m``, ``peak_strain_pass``, ``peak_strain_exit_{W}s`` (each window W
found by the regex ``^peak_strain_exit_(\\d+)s$``), ``slack_events_pass``,
``slack_events_exit_{W}s``, ``min_probe_altitude_m``; ``{q}_error_est`` of an output,
when present, is shown beside it for the finest run.  Window values of runs whose
``exit_{W}s_complete`` is false, and null or NaN values, are missing (that level is
dropped for that output).  Key-value metadata ``aerotether_version`` and ``scene`` head
the Markdown.

Sequences.  N study: the rows at the finest dt factor, by increasing N; its step size
is h = 1/N, so doubling N halves h.  dt study: the rows at the finest N, by decreasing
dt factor; h = dt.  The refinement ratio of a step is r = h_coarse / h_fine (2 for
N = 6, 12, 24, 48, 96 or dt factors 1, 0.5, 0.25).

For a sequence q_0 … q_{n−1} (coarse → fine):

- successive differences d_i = q_{i+1} − q_i;
- observed order of each triple (constant ratio r):
  p = log_r(|q_h − q_{h/r}| / |q_{h/r} − q_{h/r²}|) = log2(|d_i| / |d_{i+1}|) for doubling;
  reported NaN where a difference is 0 or the ratio changes within the triple;
- Richardson value q∞ = q_fine + (q_fine − q_prev) / (r^p − 1) with p of the last triple,
  only where the last three are monotone (the last two differences have one sign and
  the last is smaller);
- verdict (floats), with tolerance tol = max(rtol·|q_fine|, atol), rtol = 1 % by default:
    ``converged``      every successive difference, from the second one on, is at most
                       1/r of the one before (≥ 2× smaller per doubling) and
                       |d_last| ≤ tol.  With four or more differences the first ratio
                       (d_1/d_0, the coarsest level) is exempt as pre-asymptotic;
    ``chaotic/noisy``  not converged and the differences change sign two or more times;
    ``converging``     not the above, but the checked differences shrink (each smaller
                       than the one before, or 0);
    ``not converged``  the checked differences do not shrink;
    ``too few levels`` fewer than three levels.
    ``converged (noise floor)``  not the above and not shrinking, but every difference
                       (the coarsest included) is below tol/10: the output no longer
                       changes at this tolerance, its differences are round-off or noise
                       (floats only);
  Counts (slack events) are compared by plain differences: no order or Richardson value;
  ``converged`` when the checked differences shrink (or are 0) and |d_last| ≤ count_tol
  (default 0: the count no longer changes), the other verdicts as for floats.
  Every verdict other than ``converged`` is flagged (⚠) in the table and on the plot.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import polars as pl
import pyarrow.parquet as pq

from . import quantities as qn
from ._plotting import plt, save
from .units import axis_label, display_scale, is_count, pretty_name, unit_from_suffix

TABLE = "convergence.parquet"
DEFAULT_RTOL = 1e-2
DEFAULT_ATOL = 0.0
DEFAULT_COUNT_TOL = 0.0
_RATIO_TOL = 1e-9  # relative: refinement ratios equal within this are one ratio
_ROUND = 12

CONVERGED = "converged"
CONVERGING = "converging"
NOT_CONVERGED = "not converged"
CHAOTIC = "chaotic/noisy"
TOO_FEW = "too few levels"
NOISE_FLOOR = "converged (noise floor)"
_NOISE_FRACTION = 0.1  # every difference within this fraction of the tolerance


# --------------------------------------------------------------------------- numbers


def successive_differences(values) -> np.ndarray:
    """d_i = q_{i+1} − q_i, coarse to fine."""
    return np.diff(np.asarray(values, dtype=float))


def _same_ratio(a: float, b: float) -> bool:
    return abs(a - b) <= _RATIO_TOL * max(abs(a), abs(b))


def observed_orders(values, ratios) -> np.ndarray:
    """Observed order of each triple (q_i, q_{i+1}, q_{i+2}); ``ratios[i]`` is the
    refinement ratio h_i / h_{i+1} (> 1).  NaN where a difference is 0 or the
    triple's two ratios differ."""
    d = successive_differences(values)
    r = np.asarray(ratios, dtype=float)
    out = np.full(max(0, d.size - 1), np.nan)
    for i in range(d.size - 1):
        if d[i] != 0 and d[i + 1] != 0 and _same_ratio(r[i], r[i + 1]) and r[i] > 1:
            out[i] = math.log(abs(d[i]) / abs(d[i + 1])) / math.log(r[i])
    return out


def richardson(values, ratios) -> tuple[float, float]:
    """``(p, q∞)`` from the last triple when it is monotone (last two differences of one
    sign, the last smaller) and has one refinement ratio; ``(nan, nan)`` otherwise."""
    q = np.asarray(values, dtype=float)
    d = successive_differences(q)
    if d.size < 2:
        return math.nan, math.nan
    d1, d2 = d[-2], d[-1]
    r1, r2 = float(ratios[-2]), float(ratios[-1])
    if d1 == 0 or d2 == 0 or np.sign(d1) != np.sign(d2) or abs(d2) >= abs(d1):
        return math.nan, math.nan
    if not (_same_ratio(r1, r2) and r2 > 1):
        return math.nan, math.nan
    p = math.log(abs(d1) / abs(d2)) / math.log(r2)
    return p, float(q[-1] + d2 / (r2**p - 1.0))


def sign_changes(d) -> int:
    """Sign changes between consecutive non-zero differences."""
    s = np.sign(np.asarray(d, dtype=float))
    s = s[s != 0]
    return int(np.count_nonzero(s[1:] != s[:-1]))


def _checked_pairs(m: int) -> range:
    """Indices i of the difference pairs (d_i, d_{i+1}) the verdict checks: all of them,
    except the first when there are four or more differences."""
    return range(1, m - 1) if m >= 4 else range(0, m - 1)


def verdict(
    values,
    ratios,
    count: bool = False,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    count_tol: float = DEFAULT_COUNT_TOL,
) -> tuple[str, float]:
    """``(verdict, tolerance)`` of a sequence (rules in the module docstring)."""
    q = np.asarray(values, dtype=float)
    tol = float(count_tol) if count else max(rtol * abs(float(q[-1])) if q.size else 0.0, atol)
    if q.size < 3:
        return TOO_FEW, tol
    d = np.abs(successive_differences(q))
    r = np.asarray(ratios, dtype=float)
    pairs = _checked_pairs(d.size)
    shrinking = all(d[i + 1] < d[i] or d[i + 1] == 0 for i in pairs)
    if count:
        fast = shrinking
    else:
        fast = all(d[i + 1] <= d[i] / r[i + 1] * (1 + _RATIO_TOL) for i in pairs)
    if fast and d[-1] <= tol:
        return CONVERGED, tol
    if not count and not shrinking and bool(np.all(d <= _NOISE_FRACTION * tol)):
        return NOISE_FLOOR, tol
    if sign_changes(successive_differences(q)) >= 2:
        return CHAOTIC, tol
    if shrinking:
        return CONVERGING, tol
    return NOT_CONVERGED, tol


# --------------------------------------------------------------------------- table


def key_outputs(columns) -> list[str]:
    """The key outputs present, in report order."""
    cols = list(columns)
    windows = qn.snap_windows(cols)
    wanted = ["delta_apoapse_m", qn.PASS_PEAK, *(qn.window_peak(w) for w in windows)]
    wanted += [qn.PASS_SLACK, *(qn.window_slack(w) for w in windows), "min_probe_altitude_m"]
    return [c for c in wanted if c in cols]


def read_convergence(directory) -> tuple[pl.DataFrame, dict[str, str]]:
    """``DIR/convergence.parquet`` (status as strings) and its key-value metadata."""
    path = Path(directory) / TABLE
    df = pl.read_parquet(path)
    if "status" in df.columns:
        df = df.with_columns(pl.col("status").cast(pl.Utf8))
    raw = pq.read_metadata(path).metadata or {}
    meta = {
        (k.decode() if isinstance(k, bytes) else str(k)): (v.decode() if isinstance(v, bytes) else str(v))
        for k, v in raw.items()
        if not (k.decode() if isinstance(k, bytes) else str(k)).startswith(("ARROW", "pandas"))
    }
    return df, meta


@dataclass
class Sequence:
    """One refinement sequence: ``kind`` ``"N"`` (at ``fixed`` = dt factor) or ``"dt"``
    (at ``fixed`` = N); ``rows`` coarse → fine."""

    kind: str
    fixed: float
    rows: pl.DataFrame

    @property
    def levels(self) -> np.ndarray:
        col = "segments" if self.kind == "N" else "dt_factor"
        return self.rows.get_column(col).cast(pl.Float64).to_numpy()

    @property
    def x(self) -> np.ndarray:
        """Plot abscissa: N, or dt_s (dt factor when dt_s is missing)."""
        if self.kind == "dt" and "dt_s" in self.rows.columns and self.rows.get_column("dt_s").null_count() == 0:
            return self.rows.get_column("dt_s").cast(pl.Float64).to_numpy()
        return self.levels


@dataclass
class Study:
    output: str
    kind: str
    levels: np.ndarray
    x: np.ndarray
    values: np.ndarray
    ratios: np.ndarray
    count: bool
    verdict: str
    tol: float
    diffs: np.ndarray = field(default_factory=lambda: np.array([]))
    orders: np.ndarray = field(default_factory=lambda: np.array([]))
    p: float = math.nan
    q_inf: float = math.nan
    error_est: float = math.nan
    dropped: list[float] = field(default_factory=list)

    @property
    def flagged(self) -> bool:
        return self.verdict not in (CONVERGED, NOISE_FLOOR)


def split_rows(df: pl.DataFrame) -> tuple[pl.DataFrame, pl.DataFrame]:
    """``(ok rows, excluded rows)``; rows without segments or dt_factor are excluded too."""
    for needed in ("segments", "dt_factor"):
        if needed not in df.columns:
            raise KeyError(f"{TABLE} has no {needed} column")
    df = df.with_columns(pl.col("dt_factor").cast(pl.Float64).round(_ROUND))
    good = pl.col("segments").is_not_null() & pl.col("dt_factor").is_not_null()
    if "status" in df.columns:
        good = good & (pl.col("status") == "ok").fill_null(False)
    return df.filter(good), df.filter(~good)


def sequences(ok: pl.DataFrame) -> list[Sequence]:
    """The N study at the finest dt factor and the dt study at the finest N (ok rows)."""
    if ok.height == 0:
        return []
    f_min = float(ok.get_column("dt_factor").min())
    n_max = float(ok.get_column("segments").max())
    by_n = ok.filter(pl.col("dt_factor") == f_min).sort("segments").unique("segments", keep="first", maintain_order=True)
    by_dt = (
        ok.filter(pl.col("segments").cast(pl.Float64) == n_max)
        .sort("dt_factor", descending=True)
        .unique("dt_factor", keep="first", maintain_order=True)
    )
    return [Sequence("N", f_min, by_n), Sequence("dt", n_max, by_dt)]


def study(seq: Sequence, output: str, rtol: float, atol: float, count_tol: float) -> Study:
    rows = qn.window_masked(qn.nan_to_null(seq.rows))
    values = rows.get_column(output).cast(pl.Float64).to_numpy() if output in rows.columns else np.array([])
    levels, x = seq.levels, seq.x
    keep = np.isfinite(values)
    dropped = [float(v) for v in levels[~keep]]
    values, levels, x = values[keep], levels[keep], x[keep]
    # refinement ratio of each step: h_i / h_{i+1}, with h = 1/N or h = dt
    ratios = levels[1:] / levels[:-1] if seq.kind == "N" else levels[:-1] / levels[1:]
    count = is_count(output)
    v, tol = verdict(values, ratios, count=count, rtol=rtol, atol=atol, count_tol=count_tol)
    s = Study(output, seq.kind, levels, x, values, ratios, count, v, tol, dropped=dropped)
    s.diffs = successive_differences(values)
    if not count:
        s.orders = observed_orders(values, ratios)
        s.p, s.q_inf = richardson(values, ratios)
    err_col = qn.error_column(output)
    if err_col in rows.columns and keep.any():
        e = rows.get_column(err_col).cast(pl.Float64).to_numpy()[keep]
        s.error_est = float(e[-1]) if e.size and np.isfinite(e[-1]) else math.nan
    return s


def analyse(
    df: pl.DataFrame, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, count_tol: float = DEFAULT_COUNT_TOL
) -> tuple[list[Study], list[Sequence], pl.DataFrame]:
    """``(studies, sequences, excluded rows)``: one study per key output and sequence."""
    ok, excluded = split_rows(df)
    seqs = sequences(ok)
    outs = key_outputs(df.columns)
    studies = [study(seq, o, rtol, atol, count_tol) for seq in seqs for o in outs]
    return studies, seqs, excluded


# --------------------------------------------------------------------------- output


def _fmt(v: float, signed: bool = False) -> str:
    if v is None or not np.isfinite(v):
        return "–"
    return f"{v:+.4g}" if signed else f"{v:.6g}"


def _level_text(kind: str, v: float) -> str:
    return f"{int(v)}" if kind == "N" else f"{v:g}"


def _seq_title(seq: Sequence) -> str:
    if seq.kind == "N":
        return f"Segment count N (h = 1/N) at the finest dt factor {seq.fixed:g}"
    return f"Time step (h = dt) at the finest N = {int(seq.fixed)}"


def write_markdown(
    path: Path, directory: Path, df: pl.DataFrame, meta: dict, studies: list[Study],
    seqs: list[Sequence], excluded: pl.DataFrame, rtol: float, atol: float, count_tol: float,
) -> Path:
    scene = meta.get("scene", directory.name)
    parts = [
        f"# Convergence study: {scene}",
        "",
        f"- table: `{directory / TABLE}`"
        + (f" (aerotether {meta['aerotether_version']})" if "aerotether_version" in meta else ""),
        f"- rows: {df.height} (ok: {df.height - excluded.height}, excluded: {excluded.height})",
    ]
    for seq in seqs:
        lv = ", ".join(_level_text(seq.kind, v) for v in seq.levels)
        parts.append(f"- {_seq_title(seq)}: {'N' if seq.kind == 'N' else 'dt factor'} = {lv}")
    parts += [
        "",
        "h is the step size of the sequence: h = 1/N for the segment count (doubling N halves h), "
        "h = dt for the time step. Observed order of a triple: p = log_r(|q_h − q_{h/r}| / "
        "|q_{h/r} − q_{h/r²}|) with r = h_coarse/h_fine (log2 for doubling). Richardson "
        "q∞ = q_fine + (q_fine − q_prev)/(r^p − 1), only where the last three values are monotone.",
        "",
        f"Verdicts: **converged** = every successive difference from the second on is ≤ 1/r of the "
        f"previous one (≥ 2× smaller per doubling; with ≥ 4 differences the coarsest ratio is exempt) "
        f"and the last difference is within tolerance max({rtol:g}·|q_fine|, {atol:g}); "
        f"**converged (noise floor)** = not shrinking, but every difference is below a tenth of that tolerance (the "
        f"output no longer changes; its differences are round-off or noise); "
        f"**chaotic/noisy** = not converged and the differences change sign ≥ 2 times; "
        f"**converging** = shrinking but not (yet) converged; **not converged** = the differences do "
        f"not shrink. Counts use plain differences with tolerance {count_tol:g} (no order, no q∞). "
        "⚠ marks every output that is not converged; * marks an order whose two differences have "
        "opposite signs (not an asymptotic order). Values in SI units.",
        "",
    ]
    for seq in seqs:
        mine = [s for s in studies if s.kind == seq.kind]
        parts += [f"## {_seq_title(seq)}", ""]
        if not mine:
            parts += ["No key outputs in the table.", ""]
            continue
        show_err = any(np.isfinite(s.error_est) for s in mine)
        header = ["output", "unit", "levels", "values", "successive differences", "observed order p",
                  "q∞ (Richardson)", "tolerance", "verdict"] + (["error est. (finest)"] if show_err else [])
        rows = []
        for s in mine:
            orders = "n/a (count)" if s.count else ", ".join(
                _fmt(p) + ("*" if s.diffs[i] * s.diffs[i + 1] < 0 else "") for i, p in enumerate(s.orders)
            ) or "–"
            row = [
                f"`{s.output}`",
                unit_from_suffix(s.output) or "",
                ", ".join(_level_text(s.kind, v) for v in s.levels)
                + (f" (missing at {', '.join(_level_text(s.kind, v) for v in s.dropped)})" if s.dropped else ""),
                ", ".join(_fmt(v) for v in s.values),
                ", ".join(_fmt(v, signed=True) for v in s.diffs) or "–",
                orders,
                "n/a (count)" if s.count else _fmt(s.q_inf),
                _fmt(s.tol),
                ("⚠ " if s.flagged else "") + s.verdict,
            ]
            if show_err:
                row.append(_fmt(s.error_est))
            rows.append(row)
        parts += [_md_table(header, rows), ""]
    flagged = [s for s in studies if s.flagged]
    parts += ["## Flagged outputs", ""]
    if flagged:
        parts += [f"- ⚠ `{s.output}` ({'N' if s.kind == 'N' else 'dt'} study): {s.verdict}" for s in flagged]
    else:
        parts.append("None: every key output converged in both studies.")
    parts += ["", "## Excluded rows (status not ok)", ""]
    if excluded.height:
        cols = [c for c in ("segments", "dt_factor", "dt_s", "status", "status_detail") if c in excluded.columns]
        parts.append(
            _md_table(cols, [["" if v is None else f"{v:g}" if isinstance(v, float) else str(v) for v in r]
                             for r in excluded.select(cols).iter_rows()])
        )
    else:
        parts.append("None.")
    parts.append("")
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _level_ticks(ax, x: np.ndarray, kind: str) -> None:
    """Log2 axis with a tick at every level."""
    ax.set_xscale("log", base=2)
    ax.set_xticks(x, [f"{int(v)}" if kind == "N" else f"{v:.3g}" for v in x])
    ax.minorticks_off()


def plot_convergence(studies: list[Study], seqs: list[Sequence], path: Path) -> Path:
    """Write ``convergence_figure`` to ``path`` (PNG); returns the path."""
    save(convergence_figure(studies, seqs), path)
    return path


def convergence_figure(studies: list[Study], seqs: list[Sequence]):
    """Value and |successive difference| against N and dt, one row per output (columns: value
    and difference per direction); the value panel draws the Richardson q∞ as a dashed line
    and the finest value ± tolerance as a band.  Returns the Figure."""
    outputs = list(dict.fromkeys(s.output for s in studies))
    kinds = [seq.kind for seq in seqs if seq.rows.height >= 2] or [seqs[0].kind if seqs else "N"]
    ncols = 2 * len(kinds)
    nrows = max(1, len(outputs))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.0 * nrows), squeeze=False, layout="constrained")
    by_key = {(s.output, s.kind): s for s in studies}
    for row, out in enumerate(outputs):
        factor, _ = display_scale(out)
        for k, kind in enumerate(kinds):
            ax_v, ax_d = axes[row][2 * k], axes[row][2 * k + 1]
            s = by_key.get((out, kind))
            if s is None or s.values.size == 0:
                ax_v.set_visible(False)
                ax_d.set_visible(False)
                continue
            xlabel = "segments N (count)" if kind == "N" else (
                "time step [s]" if not np.array_equal(s.x, s.levels) else "time-step factor [-]")
            ax_v.plot(s.x, s.values * factor, "o-", color="tab:blue", label="value")
            if np.isfinite(s.q_inf):
                ax_v.axhline(s.q_inf * factor, color="tab:green", linestyle="--", linewidth=1.2,
                             label=f"q∞ = {s.q_inf * factor:.5g} (p = {s.p:.2f})")
            shown = np.append(s.values, s.q_inf if np.isfinite(s.q_inf) else s.values[-1]) * factor
            lo, hi = float(shown.min()), float(shown.max())
            q_f = s.values[-1] * factor
            if s.tol > 0:
                ax_v.axhspan(q_f - s.tol * factor, q_f + s.tol * factor, color="tab:blue", alpha=0.1,
                             label="finest ± tolerance")
            pad = 0.08 * (hi - lo) if hi > lo else max(s.tol * factor, 1e-3 * abs(hi), 1e-12)
            ax_v.set_ylim(lo - pad, hi + pad)  # the data decide the range, not the tolerance band
            _level_ticks(ax_v, s.x, kind)
            ax_v.set_xlabel(xlabel)
            ax_v.set_ylabel(axis_label(out))
            ax_v.legend(fontsize="x-small")
            flag = s.flagged
            fixed = next(seq.fixed for seq in seqs if seq.kind == kind)
            where = f"dt factor {fixed:g}" if kind == "N" else f"N = {int(fixed)}"
            ax_v.set_title(f"{'⚠ ' if flag else ''}{pretty_name(out)} ({where}): {s.verdict}",
                           fontsize="small", color="tab:red" if flag else "black")
            # |successive differences| at the finer level of each pair
            if s.diffs.size:
                xd = s.x[1:]
                yd = np.abs(s.diffs) * factor
                ax_d.plot(xd, yd, "s-", color="tab:orange", label="|q_i+1 − q_i|")
                ax_d.axhline(s.tol * factor, color="grey", linestyle=":", label="tolerance")
                _level_ticks(ax_d, s.x, kind)
                if s.count:
                    ax_d.set_yscale("symlog", linthresh=1)
                elif np.all(yd > 0):
                    ax_d.set_yscale("log")
                    # reference slopes through the first difference, h = 1/N or dt
                    h = 1.0 / xd if kind == "N" else xd
                    for p, ls in ((1, "--"), (2, "-.")):
                        ax_d.plot(xd, yd[0] * (h / h[0]) ** p, color="0.5", linestyle=ls, linewidth=0.9,
                                  label=f"order {p}")
                ax_d.set_xlabel(xlabel)
                ax_d.set_ylabel("|successive difference|")
                ax_d.legend(fontsize="x-small")
            else:
                ax_d.set_visible(False)
            for ax in (ax_v, ax_d):
                ax.grid(True, alpha=0.3, which="both")
                if flag:
                    ax.set_facecolor("#fff0f0")
    fig.suptitle("Convergence in N (h = 1/N) and dt; ⚠ red = not converged")
    return fig


def run(
    directory, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, count_tol: float = DEFAULT_COUNT_TOL,
    quiet: bool = True,
) -> tuple[Path, Path]:
    directory = Path(directory)
    df, meta = read_convergence(directory)
    studies, seqs, excluded = analyse(df, rtol, atol, count_tol)
    png = plot_convergence(studies, seqs, directory / "convergence.png")
    md = write_markdown(directory / "convergence.md", directory, df, meta, studies, seqs, excluded,
                        rtol, atol, count_tol)
    if not quiet:
        print(png)
        print(md)
        for s in studies:
            if s.flagged:
                print(f"flagged: {s.output} ({s.kind}): {s.verdict}")
    return png, md


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.converge",
                                description="Convergence in N and dt of an `aerotether converge` table.")
    p.add_argument("dir", type=Path, help="output directory of `aerotether converge` (holds convergence.parquet)")
    p.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help="relative tolerance of the last difference")
    p.add_argument("--atol", type=float, default=DEFAULT_ATOL, help="absolute tolerance floor (SI units)")
    p.add_argument("--count-tol", type=float, default=DEFAULT_COUNT_TOL, help="tolerance of counts (events)")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        run(a.dir, a.rtol, a.atol, a.count_tol, quiet=a.quiet)
    except (OSError, KeyError, pl.exceptions.PolarsError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
