"""Column conventions shared by the report, the Pareto front and the convergence study.

No command of its own; used as::

    from analysis.quantities import snap_windows, survival_peak_column, design_keys, survival_verdicts

Columns it knows about:

- snap-load windows, discovered from the names (regex ``^peak_strain_exit_(\\d+)s$``):
  ``peak_strain_exit_{W}s``, ``slack_events_exit_{W}s``, ``exit_{W}s_complete`` (bool);
- ``peak_strain_pass`` (in-pass peak) and ``peak_strain`` (whole run: chaotic, as the
  snap loads after the pass depend on the initial state to within a micrometre);
- ``{q}_error_est`` (Richardson estimate of the error of q) and ``{q}_spread``
  (max − min over re-runs with the initial periapse moved by ± 1 mm);
- numerical settings (``segments``, ``rho_b``, ...) against physical design parameters.

Rules:

- missing values: null and NaN both mean "not applicable" (``nan_to_null``);
- a window value counts only where its window is complete: where
  ``exit_{W}s_complete`` is false the run ended before exit + W, the window peak is a
  lower bound and ``window_masked`` makes it null (a null flag is taken as complete);
- the *survival peak* of a table is its longest window peak when it has one, else the
  in-pass peak; the whole-run peak is never a survival number;
- a *design* is the set of physical parameter values (plus ``sample``); the numerical
  settings and their derived step (``dt_s``, ``omega_dt``) are never part of it;
- ``classify_runs``: a run passes when ``peak + err < limit``, fails when
  ``peak − err >= limit`` and is undecided in between (``err`` = ``{peak}_error_est``,
  0 where that column is missing or null); a run with status other than ``ok`` is
  ``run_failed``; a run without a survival value is ``no_value``; a run whose window
  is incomplete fails when its lower bound already reaches the limit, else it is
  undecided;
- ``design_verdict``: a design passes only if every run of it (every numerical
  setting) passes; otherwise, in this order, ``fail`` (some run fails),
  ``run_failed`` (some run is not ok), ``undecided`` (some run undecided or without a
  value);
- ``survival_verdicts``: ``classify_runs`` of a run table's survival peak ± its
  ``{peak}_error_est`` against a strain limit: the strain part of the one survival rule
  (``analysis.survival``, whose allowable strain both ``analysis.report`` and
  ``analysis.pareto`` pass).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np
import polars as pl

WINDOW_PEAK_RE = re.compile(r"^peak_strain_exit_(\d+)s$")
PASS_PEAK = "peak_strain_pass"
WHOLE_PEAK = "peak_strain"
PASS_SLACK = "slack_events_pass"
WHOLE_SLACK = "slack_events"
ERROR_SUFFIX = "_error_est"
MESH_ERROR_SUFFIX = "_mesh_error_est"
SPREAD_SUFFIX = "_spread"

#: Numerical settings: a design is the same design at any of their values.  When a
#: campaign varies them, their effect is discretisation uncertainty, not a design trend.
NUMERICAL_SETTINGS: tuple[str, ...] = (
    "segments",
    "rho_b",
    "mode",
    "integrator_dt_limit_multiple",
    "dt_factor",
)
#: Step quantities that follow from the numerical settings (the scene picks dt from N).
DERIVED_NUMERICS: tuple[str, ...] = ("dt_s", "omega_dt", "omega_dt_exact")
NON_DESIGN: frozenset[str] = frozenset(NUMERICAL_SETTINGS + DERIVED_NUMERICS)

#: Physical parameters that identify a design whenever they are columns of the table.
PHYSICAL_PARAMETERS: tuple[str, ...] = (
    "periapse_altitude_m",
    "apoapse_altitude_m",
    "eccentricity",
    "tether_length_m",
    "tether_diameter_m",
    "orbiter_mass_kg",
    "probe_mass_kg",
    "density_scale",
    "entry_speed_m_per_s",
    "entry_velocity_m_per_s",
    "youngs_modulus_pa",
    "tensile_strength_pa",
    "tether_density_kg_per_m3",
    "drag_coefficient",
    "drag_coefficient_normal",
    "drag_coefficient_tangential",
    "probe_drag_area_m2",
    "damping_ratio",
    "viscosity_pa_s",
)
#: Identifies a Monte-Carlo draw, so that two draws are never merged into one design.
SAMPLE_COLUMN = "sample"

RUN_VERDICTS = ("pass", "undecided", "fail", "run_failed", "no_value")
DESIGN_VERDICTS = ("pass", "undecided", "fail", "run_failed")


# --------------------------------------------------------------------------- names


def snap_windows(columns: Iterable[str]) -> list[int]:
    """Window lengths W [s] with a ``peak_strain_exit_{W}s`` column, increasing."""
    return sorted(int(m.group(1)) for c in columns if (m := WINDOW_PEAK_RE.match(c)))


def window_peak(w: int) -> str:
    return f"peak_strain_exit_{w}s"


def window_slack(w: int) -> str:
    return f"slack_events_exit_{w}s"


def window_complete(w: int) -> str:
    return f"exit_{w}s_complete"


def window_of(column: str) -> int | None:
    """W of a window column (peak or slack), else None."""
    m = re.match(r"^(?:peak_strain|slack_events)_exit_(\d+)s$", column)
    return int(m.group(1)) if m else None


def error_column(q: str) -> str:
    return f"{q}{ERROR_SUFFIX}"


def spread_column(q: str) -> str:
    return f"{q}{SPREAD_SUFFIX}"


def mesh_error_column(q: str) -> str:
    """The mesh (segment-count) error estimate of q (issue 34; null where q does not
    converge in N)."""
    return f"{q}{MESH_ERROR_SUFFIX}"


def total_error(frame_columns, q: str) -> pl.Expr | None:
    """|step estimate| + |mesh estimate| of q, each counted where present (the row's total
    error bar, docs/accuracy.md); null where the row has neither; None when the table has
    no estimate column of q."""
    parts = [c for c in (error_column(q), mesh_error_column(q)) if c in frame_columns]
    if not parts:
        return None
    cols = [pl.col(c).cast(pl.Float64).fill_nan(None).abs() for c in parts]
    none = pl.all_horizontal([c.is_null() for c in cols])
    return pl.when(none).then(None).otherwise(pl.sum_horizontal([c.fill_null(0.0) for c in cols]))


def survival_strain_columns(columns: Iterable[str]) -> list[str]:
    """The survival strains present: in-pass peak, then the window peaks by W."""
    cols = list(columns)
    return ([PASS_PEAK] if PASS_PEAK in cols else []) + [window_peak(w) for w in snap_windows(cols)]


def survival_peak_column(columns: Iterable[str]) -> str | None:
    """Longest window peak when the table has windows, else the in-pass peak, else None."""
    cols = list(columns)
    windows = snap_windows(cols)
    if windows:
        return window_peak(windows[-1])
    return PASS_PEAK if PASS_PEAK in cols else None


def slack_columns(columns: Iterable[str]) -> list[str]:
    """Slack counts present: in pass, per window by W, then the whole run."""
    cols = list(columns)
    out = [PASS_SLACK] if PASS_SLACK in cols else []
    out += [window_slack(w) for w in snap_windows(cols) if window_slack(w) in cols]
    return out + ([WHOLE_SLACK] if WHOLE_SLACK in cols else [])


# --------------------------------------------------------------------------- values


def nan_to_null(df: pl.DataFrame) -> pl.DataFrame:
    """Float NaN → null, so that null and NaN are one kind of missing value."""
    floats = [n for n, t in df.schema.items() if t.is_float()]
    return df.with_columns(pl.col(floats).fill_nan(None)) if floats else df


def window_masked(df: pl.DataFrame) -> pl.DataFrame:
    """Window peaks and slack counts set to null where ``exit_{W}s_complete`` is false."""
    exprs = []
    for w in snap_windows(df.columns):
        flag = window_complete(w)
        if flag not in df.columns:
            continue
        incomplete = pl.col(flag).cast(pl.Boolean).eq(False).fill_null(False)
        for col in (window_peak(w), window_slack(w)):
            if col in df.columns:
                exprs.append(pl.when(incomplete).then(None).otherwise(pl.col(col)).alias(col))
    return df.with_columns(exprs) if exprs else df


def incomplete_counts(df: pl.DataFrame) -> dict[int, int]:
    """Runs per window W whose window is incomplete (``exit_{W}s_complete`` false)."""
    out = {}
    for w in snap_windows(df.columns):
        flag = window_complete(w)
        if flag in df.columns:
            out[w] = int(df.get_column(flag).cast(pl.Boolean).eq(False).fill_null(False).sum())
    return out


# --------------------------------------------------------------------------- designs


def varied_settings(df: pl.DataFrame, varied: Iterable[str] | None = None) -> list[str]:
    """Numerical settings with more than one value (restricted to ``varied`` when given)."""
    names = NUMERICAL_SETTINGS if varied is None else [c for c in varied if c in NUMERICAL_SETTINGS]
    return [c for c in names if c in df.columns and df.get_column(c).drop_nulls().n_unique() > 1]


def design_keys(df: pl.DataFrame, varied: Iterable[str] | None = None) -> list[str]:
    """Columns that identify a physical design: the physical parameters present, the
    varied columns that are not numerical, and ``sample``."""
    keys = [c for c in PHYSICAL_PARAMETERS if c in df.columns]
    keys += [c for c in (varied or ()) if c in df.columns and c not in NON_DESIGN and c not in keys]
    if SAMPLE_COLUMN in df.columns and SAMPLE_COLUMN not in keys:
        keys.append(SAMPLE_COLUMN)
    return keys


def classify_runs(
    value: np.ndarray,
    limit: np.ndarray | float,
    err: np.ndarray | None = None,
    ok: np.ndarray | None = None,
    incomplete: np.ndarray | None = None,
) -> np.ndarray:
    """Per-run verdict (``RUN_VERDICTS``) of a survival value against ``limit`` (see the
    module docstring).  ``value`` may hold NaN (missing); ``err`` NaN counts as 0;
    ``incomplete`` marks window values that are lower bounds."""
    v = np.asarray(value, dtype=float)
    n = v.size
    lim = np.broadcast_to(np.asarray(limit, dtype=float), v.shape)
    e = np.zeros(n) if err is None else np.nan_to_num(np.asarray(err, dtype=float), nan=0.0)
    e = np.abs(e)
    okm = np.ones(n, bool) if ok is None else np.asarray(ok, bool)
    inc = np.zeros(n, bool) if incomplete is None else np.asarray(incomplete, bool)
    out = np.full(n, "undecided", dtype=object)
    finite = np.isfinite(v)
    out[finite & (v + e < lim)] = "pass"
    out[finite & (v - e >= lim)] = "fail"
    out[finite & inc & ~(v - e >= lim)] = "undecided"  # a lower bound below the limit decides nothing
    out[~finite] = "no_value"
    out[~okm] = "run_failed"
    return out


def survival_verdicts(runs: pl.DataFrame, limit, column: str | None = None) -> np.ndarray:
    """Per-run verdict (``RUN_VERDICTS``) of a run table's survival peak against a strain
    limit: the strain part of the one survival rule (``analysis.survival.run_verdicts``,
    behind the verdicts of ``analysis.report`` and ``analysis.pareto``, which pass it the
    allowable strain min(strain limit, strength / (SF E)) per run).

    ``column`` is the value judged (default ``survival_peak_column``: the longest window
    peak, else the in-pass peak), ``limit`` a strain, one number or one per run.  With
    err = |``{column}_error_est``|:

    - pass when value + err < limit, fail when value − err ≥ limit, **undecided** in
      between: value ± err straddles the limit (or touches it from below);
    - a null or NaN estimate, or no ``{column}_error_est`` column, is err = 0: the run is
      judged on its value alone;
    - a null or NaN value is ``no_value`` (its design is undecided);
    - a window the run did not reach (``exit_{W}s_complete`` false; a null flag counts as
      complete) holds a lower bound: fail when value − err ≥ limit, else undecided;
    - a run whose ``status`` is not ``ok`` (null included) is ``run_failed`` whatever its
      value; without a ``status`` column every run is ok;
    - ``{column}_spread`` (chaotic spread over the periapse replicas) and ``accuracy_met``
      (accuracy target met, or capped) are not used: the estimate is the error bar
      whether the target was met or not.

    A design's verdict is ``design_verdict`` over the verdicts of its runs.  Every run is
    ``no_value`` when the table has no such column.
    """
    runs = nan_to_null(runs)
    n = runs.height
    column = column or survival_peak_column(runs.columns)
    if column is None or column not in runs.columns:
        return np.full(n, "no_value", dtype=object)
    value = runs.get_column(column).cast(pl.Float64).fill_null(np.nan).to_numpy()
    err_col = error_column(column)
    err = (runs.get_column(err_col).cast(pl.Float64).fill_null(0.0).to_numpy()
           if err_col in runs.columns else None)
    ok = ((runs.get_column("status").cast(pl.Utf8) == "ok").fill_null(False).to_numpy()
          if "status" in runs.columns else None)
    w = window_of(column)
    flag = window_complete(w) if w is not None else None
    incomplete = (runs.get_column(flag).cast(pl.Boolean).eq(False).fill_null(False).to_numpy()
                  if flag is not None and flag in runs.columns else None)
    return classify_runs(value, limit, err=err, ok=ok, incomplete=incomplete)


def design_verdict(verdicts: Iterable[str]) -> str:
    """One design's verdict from its runs' verdicts (one per numerical setting)."""
    vs = set(verdicts)
    if not vs:
        return "undecided"
    if vs == {"pass"}:
        return "pass"
    if "fail" in vs:
        return "fail"
    if "run_failed" in vs:
        return "run_failed"
    return "undecided"


__all__ = [
    "DESIGN_VERDICTS",
    "NON_DESIGN",
    "NUMERICAL_SETTINGS",
    "PASS_PEAK",
    "PHYSICAL_PARAMETERS",
    "RUN_VERDICTS",
    "WHOLE_PEAK",
    "classify_runs",
    "design_keys",
    "design_verdict",
    "error_column",
    "incomplete_counts",
    "nan_to_null",
    "slack_columns",
    "snap_windows",
    "spread_column",
    "survival_peak_column",
    "survival_strain_columns",
    "survival_verdicts",
    "varied_settings",
    "window_complete",
    "window_masked",
    "window_of",
    "window_peak",
    "window_slack",
]
