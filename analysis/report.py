"""Campaign report: figures of what a campaign varied, plus ``index.md``.

Usage::

    python -m analysis.report DIR [--out PLOTS] [--quiet]

``DIR`` is a campaign directory (``DIR/runs/*.parquet`` + ``DIR/campaign.json``);
``PLOTS`` defaults to ``DIR/plots``.

campaign.json keys used (all optional):
    ``varied``        list of parameter columns the campaign varied (else inferred:
                      every known parameter column with more than one distinct value)
    ``strain_limit``  strain limit drawn on strain plots and judged on (default 0.03)
    ``kind``          ``"monte_carlo"`` switches on the Monte-Carlo figures, as does
    ``samples``       ``> 1``
    ``name``          title of the index page

Survival peak (``analysis.quantities``): the heat map and the strain exceedance are judged
on the longest snap-load window peak ``peak_strain_exit_{W}s`` (largest W), masked to
missing where ``exit_{W}s_complete`` is false (the run ended before exit + W s: the value
is of a shorter window); the number of masked ok runs is reported.  Tables without window
columns fall back to the in-pass peak ``peak_strain_pass`` and ``index.md`` says so.  The
whole-run ``peak_strain`` is chaotic after the pass (a micrometre of periapse moves it)
and grows with the segment count: it is only drawn in the strain-vs-parameter plots,
labelled "whole run (chaotic after the pass)", never used for the heat map or an
exceedance.  A table with neither window nor in-pass peak gets no heat map and no
strain exceedance.

Run columns used (each figure is drawn only when its columns exist):
    ``status`` (utf8; physics figures use only ``status == "ok"`` rows),
    the varied parameter columns,
    ``peak_strain_exit_{W}s`` and ``exit_{W}s_complete`` (bool) of the longest window W,
    ``peak_strain_pass``, ``peak_strain`` (whole run, plots only), ``delta_apoapse_m``,
    ``slack_events``, ``slack_events_pass``, ``min_probe_altitude_m``,
    ``strength_exceeded`` (bool flag of the whole run, reported as such).
    The table's ``strain_limit_exceeded`` flag (whole run) is not used: the strain
    exceedance is ``survival peak > strain_limit``.

Figures (file names):
    ``status_counts.png``                 runs by status
    ``peak_strain_vs_<param>.png``        survival (window) peak, peak_strain_pass and the
                                          whole-run peak_strain (labelled chaotic) vs each
                                          varied parameter
    ``delta_apoapse_vs_<param>.png``      Δapoapse [km] vs each varied parameter
    ``slack_events_vs_<param>.png``       slack_events & slack_events_pass vs each varied parameter
    ``peak_strain_heatmap.png``           max survival peak over tether length × diameter,
                                          one panel per periapse altitude
    ``peak_strain_pass_heatmap.png``      the same for peak_strain_pass (tables with windows)
    ``peak_temperature_map.png``          (tables with ``peak_tether_temperature_k``) max peak
                                          tether temperature over the first two varied of
                                          ``TEMPERATURE_MAP_AXES`` (periapse, diameter, probe
                                          area, length, …), one panel per ``tether_material``,
                                          that material's service limit as the red contour
    ``mc_histograms.png``                 (Monte Carlo) survival peak, peak_strain_pass,
                                          Δapoapse, min probe altitude
    ``mc_exceedance.png``                 (Monte Carlo) P(survival peak > strain limit),
                                          P(peak_strain_pass > strain limit),
                                          P(strength exceeded, whole run) with 95 % Wilson
                                          intervals, labelled pooled over the designs when
                                          the table has several grid points
    ``mc_design_failure.png``             (Monte-Carlo table, ``analysis.montecarlo``) failure
                                          probability per grid point with its Clopper–Pearson
                                          interval, one-sided bound and the risk limit

Error estimates (issue 15): where a plotted column ``y`` has ``{y}_error_est``, the
strain / Δ apoapse / slack plots draw black error bars (the run's estimate; for grouped x
the median estimate at that x on the median; the legend gives the median estimate / |y|;
with ``{y}_mesh_error_est`` too the bar is the row's total, step + mesh, issue 34),
and where it has ``{y}_spread`` a hatched band of ± half the spread over the periapse
replicas.  The heat map's cells add ± the estimate of their max run and are outlined
orange dotted when only the error bar reaches the limit (undecided).  Figures against a
numerical setting (``segments``, ``rho_b``, …) say that they show discretisation.

``index.md``: run counts by status, the survival column and masked count, the
exceedance table (quantity, rule, exceeded, runs, masked, p̂, 95 % CI), the survival
verdicts, the accuracy of the rows and every figure with its caption.

- *Survival verdicts*: every run judged by the one survival rule (``analysis.survival``:
  the survival peak ± ``{peak}_error_est`` against the allowable strain
  min(``strain_limit``, strength / (SF E)), and ``peak_tether_temperature_k`` against the
  maximum service temperature where the table has it; pass / undecided / fail /
  run_failed / no_value; ``analysis.pareto`` applies the same rule), every physical design (``quantities.design_keys``, never
  segments / ρ_b / dt) by ``quantities.design_verdict`` over all its numerical settings;
  counts of both (also printed, unless ``--quiet``), the
  lightest passing design and the lightest tether passing at every periapse, with its
  largest peak, largest estimate, discretisation spread (max − min over the settings) and
  the settings it was checked at, and how many lighter designs are undecided;
- *Monte Carlo per design* (a table with ``grid_index`` and several samples per grid point,
  ``analysis.montecarlo``): per grid point the design, samples, failures by kind, p̂ with its
  two-sided Clopper–Pearson interval, the one-sided upper bound and the verdict against
  ``max_failure_probability`` (``--max-failure-probability``, ``--confidence``); then the
  exceedances per grid point.  The survival verdicts' designs are then these designs (the
  dispersed columns and ``sample`` are not design parameters) and the pooled exceedance
  table is labelled pooled;
- *Accuracy of the rows*: rows with ``accuracy_met`` true / false / null, rows with
  ``refinements`` > 0, and per key output (``KEY_OUTPUTS`` and the window peaks) the
  median over ok runs of estimate / |q|, spread / |q| and, per design, (max − min over
  its numerical settings) / median |q|; "chaotic" where spread > 10 × estimate.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl

from . import io as aio
from . import montecarlo as mc
from . import quantities as qn
from . import survival as sv
from ._plotting import Figure, plt, save
from .stats import exceedance_probability
from .units import axis_label, display_scale, format_value, pretty_name

DEFAULT_STRAIN_LIMIT = 0.03

#: Parameter columns a campaign may vary (used when campaign.json has no "varied").
KNOWN_PARAMETERS: tuple[str, ...] = (
    "periapse_altitude_m",
    "apoapse_altitude_m",
    "tether_length_m",
    "tether_diameter_m",
    "segments",
    "rho_b",
    "dt_s",
    "omega_dt",
    "omega_dt_exact",
    "integrator_dt_limit_multiple",
    "probe_mass_kg",
    "orbiter_mass_kg",
    "density_scale",
    "entry_speed_m_per_s",
    "entry_velocity_m_per_s",
    "youngs_modulus_pa",
    "tensile_strength_pa",
    "tether_density_kg_per_m3",
    "drag_coefficient",
    "probe_drag_area_m2",
    "damping_ratio",
)

SLACK_COLUMNS = ("slack_events", "slack_events_pass")
HISTOGRAM_COLUMNS = ("peak_strain_pass", "delta_apoapse_m", "min_probe_altitude_m")
HEATMAP_MAX_PANELS = 12
HEATMAP_MAX_CELLS_PER_AXIS = 60
GROUPED_MAX_DISTINCT = 30

_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")


# --------------------------------------------------------------------------- inputs


def strain_limit(meta: dict) -> float:
    value = meta.get("strain_limit", DEFAULT_STRAIN_LIMIT)
    try:
        return float(value)
    except (TypeError, ValueError):
        return DEFAULT_STRAIN_LIMIT


def is_monte_carlo(meta: dict) -> bool:
    if str(meta.get("kind", "")).lower().replace("-", "_") in ("monte_carlo", "montecarlo", "mc"):
        return True
    try:
        return int(meta.get("samples", 1) or 1) > 1
    except (TypeError, ValueError):
        return False


def varied_parameters(runs: pl.DataFrame, meta: dict) -> list[str]:
    """Columns the campaign varied: campaign.json ``varied`` (a list, or a dict
    whose keys are column names) restricted to existing columns; inferred from
    the data when the key is missing."""
    listed = meta.get("varied")
    if listed is not None:
        names = list(listed.keys()) if isinstance(listed, dict) else list(listed)
        missing = [c for c in names if c not in runs.columns]
        if missing:
            warnings.warn(f"varied columns not in runs, ignored: {missing}", stacklevel=2)
        return [c for c in names if c in runs.columns]
    return [
        c
        for c in KNOWN_PARAMETERS
        if c in runs.columns and runs.get_column(c).drop_nulls().n_unique() > 1
    ]


def status_counts(runs: pl.DataFrame) -> pl.DataFrame:
    """``status``/``runs`` table, ``ok`` first, then by decreasing count."""
    if "status" not in runs.columns:
        return pl.DataFrame({"status": ["ok"], "runs": [runs.height]})
    counts = (
        runs.select(pl.col("status").cast(pl.Utf8).fill_null("unknown"))
        .group_by("status")
        .agg(pl.len().alias("runs"))
        .with_columns((pl.col("status") != "ok").alias("_not_ok"))
        .sort(["_not_ok", "runs", "status"], descending=[False, True, False])
        .drop("_not_ok")
    )
    return counts.with_columns(pl.col("runs").cast(pl.Int64))


def ok_runs(runs: pl.DataFrame) -> pl.DataFrame:
    if "status" not in runs.columns:
        return runs
    return runs.filter(pl.col("status").cast(pl.Utf8) == "ok")


WHOLE_RUN_NOTE = "whole run (chaotic after the pass)"


@dataclass(frozen=True)
class Survival:
    """The strain the report judges survival on (``quantities.survival_peak_column``).

    ``column`` is the longest snap-load window peak ``peak_strain_exit_{W}s`` when the
    table has windows, else the in-pass peak ``peak_strain_pass`` (``fallback``), else
    None.  ``masked`` counts the ok runs whose window W is incomplete (the run ended
    before exit + W): their value is of a shorter window, so it is treated as missing;
    ``masked_over_limit`` of them already exceed the strain limit with that shorter
    window (a lower bound).
    """

    column: str | None
    window: int | None
    masked: int
    masked_over_limit: int

    @property
    def fallback(self) -> bool:
        return self.column == qn.PASS_PEAK

    def describe(self) -> str:
        """One sentence for captions and ``index.md``."""
        if self.column is None:
            return (
                "no survival peak: the table has neither snap-load window columns "
                "(`peak_strain_exit_<W>s`) nor `peak_strain_pass`, and the whole-run "
                "`peak_strain` is never used as one"
            )
        if self.fallback:
            return (
                "survival peak `peak_strain_pass` (in-pass peak): the table has no snap-load "
                "window columns (`peak_strain_exit_<W>s`), so the in-pass peak stands in"
            )
        text = f"survival peak `{self.column}` ({pretty_name(self.column)}, the longest window)"
        if self.masked:
            text += (
                f"; {self.masked} ok run(s) ended before exit + {self.window} s "
                f"(`{qn.window_complete(self.window)}` false) and are masked as missing"
            )
            if self.masked_over_limit:
                text += f", {self.masked_over_limit} of them already over the strain limit in the shorter window"
        else:
            text += "; no incomplete windows"
        return text


def ok_values(runs: pl.DataFrame) -> pl.DataFrame:
    """The ok runs with NaN as null and incomplete snap-load windows masked as null."""
    return qn.window_masked(qn.nan_to_null(ok_runs(runs)))


def survival(runs: pl.DataFrame, meta: dict) -> Survival:
    """Which column the heat map and the strain exceedance use, and what was masked."""
    column = qn.survival_peak_column(runs.columns)
    window = qn.window_of(column) if column else None
    masked = over = 0
    if window is not None:
        ok = qn.nan_to_null(ok_runs(runs))
        flag = qn.window_complete(window)
        if flag in ok.columns:
            incomplete = ok.filter(pl.col(flag).cast(pl.Boolean).eq(False).fill_null(False))
            masked = incomplete.height
            over = int((incomplete.get_column(column).drop_nulls() > strain_limit(meta)).sum() or 0)
    return Survival(column, window, masked, over)


def exceedance_table(runs: pl.DataFrame, meta: dict, confidence: float = 0.95) -> pl.DataFrame:
    """Exceedance probabilities over ``ok`` runs with Wilson intervals.

    Rows:

    - ``strain_limit_exceeded``: survival peak > ``strain_limit`` (``survival``: the
      longest complete snap-load window, else the in-pass peak), over the ok runs that
      have a value; runs with an incomplete window are left out and counted in
      ``masked``.  The table's own ``strain_limit_exceeded`` flag is not used: it is
      the whole-run peak's;
    - ``strain_limit_exceeded_in_pass``: ``peak_strain_pass > strain_limit``, when the
      survival peak is a window;
    - ``strength_exceeded``: the table's flag (whole run, chaotic after the pass) when
      present.

    ``column`` names the column each row was computed from, ``source`` the rule.
    """
    ok = ok_values(runs)
    limit = strain_limit(meta)
    surv = survival(runs, meta)
    rows = []

    def add(name, column, source, values, masked=0):
        n = values.len()
        k = int(values.sum() or 0)
        p, lo, hi = exceedance_probability(k, n, confidence)
        rows.append({
            "quantity": name, "column": column, "source": source, "exceeded": k, "runs": n,
            "masked": masked, "p_hat": p, "lo": lo, "hi": hi,
        })

    strain_rows = []
    if surv.column is not None and surv.column in ok.columns:
        strain_rows.append(("strain_limit_exceeded", surv.column, surv.masked))
        if not surv.fallback and qn.PASS_PEAK in ok.columns:
            strain_rows.append(("strain_limit_exceeded_in_pass", qn.PASS_PEAK, 0))
    for name, col, masked in strain_rows:
        values = ok.get_column(col).drop_nulls().cast(pl.Float64) > limit
        add(name, col, f"{col} > {limit:g}", values, masked)
    if "strength_exceeded" in ok.columns:
        add(
            "strength_exceeded", "strength_exceeded", f"strength_exceeded flag, {WHOLE_RUN_NOTE}",
            ok.get_column("strength_exceeded").drop_nulls().cast(pl.Boolean),
        )
    schema = {
        "quantity": pl.Utf8, "column": pl.Utf8, "source": pl.Utf8, "exceeded": pl.Int64,
        "runs": pl.Int64, "masked": pl.Int64, "p_hat": pl.Float64, "lo": pl.Float64, "hi": pl.Float64,
    }
    return pl.DataFrame(rows, schema=schema)


# --------------------------------------------------------------------------- verdicts

#: Key outputs of issue 15 whose ``{q}_error_est`` / ``{q}_spread`` the report summarises
#: (the window peaks are added from the table's columns).
KEY_OUTPUTS: tuple[str, ...] = (
    "delta_apoapse_m", "peak_strain_pass", "peak_strain", "min_probe_altitude_m",
    "slack_events_pass", "slack_events",
)


def key_outputs(columns) -> list[str]:
    cols = list(columns)
    windows = [qn.window_peak(w) for w in qn.snap_windows(cols)]
    out = ["delta_apoapse_m", qn.PASS_PEAK, *windows, *KEY_OUTPUTS[2:]]
    return [q for q in out if q in cols]


def run_verdicts(runs: pl.DataFrame, meta: dict) -> pl.DataFrame:
    """All runs with ``verdict``: the one survival rule (``survival.run_verdicts``: the
    survival peak ± its ``{peak}_error_est`` against the allowable strain
    min(``strain_limit``, strength / (SF E)) through ``quantities.survival_verdicts``, and
    the peak tether temperature against the maximum service temperature where the table
    has one; an incomplete window is a lower bound, a run not ok is ``run_failed``), or
    ``no_value`` for every run when the table has no survival peak."""
    runs = qn.nan_to_null(runs)
    verdict = sv.run_verdicts(runs, meta)
    return runs.with_columns(pl.Series("verdict", verdict.astype(str), dtype=pl.Utf8))


def design_table(runs: pl.DataFrame, meta: dict, every: tuple[str, ...] = ()) -> pl.DataFrame:
    """One row per physical design (``quantities.design_keys`` minus ``every``; never the
    numerical settings): ``verdict`` (``quantities.design_verdict`` over all its runs:
    every numerical setting and every value of ``every``), ``tether_mass_kg``, the
    survival peak's largest value ``max_peak`` and estimate ``max_error_est``, its
    ``discretisation_spread`` (largest max − min over the numerical settings at one value
    of ``every``, ok runs), ``settings`` (its runs) and the values of each varied
    numerical setting (``<setting>_values``).  Sorted by tether mass.

    A Monte-Carlo table (``montecarlo.is_monte_carlo_table``) is grouped by grid point: the
    design is ``montecarlo.design_columns`` (the dispersed columns and ``sample`` are not
    part of it), its ``verdict`` is ``design_verdict`` over its grid points' Monte-Carlo
    verdicts (failure probability against ``montecarlo.risk_from(meta)``), and it adds
    ``grid_points``, ``failures`` (samples not passing) and ``max_failure_upper`` (largest
    one-sided upper bound over its grid points)."""
    judged = run_verdicts(runs, meta)
    varied = varied_parameters(runs, meta)
    over = [c for c in every if c in judged.columns]
    monte_carlo = mc.is_monte_carlo_table(judged)
    if monte_carlo:
        # a design is a grid point's physical parameters, judged on its samples' failure
        # probability (analysis.montecarlo), never one sample
        risk = mc.risk_from(meta)
        keys = [c for c in mc.design_columns(judged, varied) if c not in over]
        grid = mc.grid_point_table(judged, judged.get_column("verdict").to_numpy(), risk, varied)
        judged = judged.with_columns(
            pl.Series("sample_verdict", judged.get_column("verdict")),
            pl.Series("verdict", mc.run_grid_verdicts(judged, judged.get_column("verdict").to_numpy(), risk,
                                                      varied).astype(str), dtype=pl.Utf8),
        ).join(grid.select(mc.GRID_COLUMN, pl.col("upper").alias("__upper")), on=mc.GRID_COLUMN, how="left")
    else:
        keys = [c for c in qn.design_keys(judged, varied) if c not in over]
    if not keys:
        return pl.DataFrame()
    column = qn.survival_peak_column(judged.columns)
    ok = pl.col("status").cast(pl.Utf8) == "ok" if "status" in judged.columns else pl.lit(True)
    if column is not None:
        peak = pl.when(ok).then(pl.col(column).cast(pl.Float64))
        err_col = qn.error_column(column)
        err = (pl.when(ok).then(pl.col(err_col).cast(pl.Float64).abs())
               if err_col in judged.columns else pl.lit(None, pl.Float64))
    else:
        peak = err = pl.lit(None, pl.Float64)
    judged = judged.with_columns(peak.alias("__peak"), err.alias("__err"))
    spread = (
        judged.group_by([*keys, *over])
        .agg((pl.col("__peak").max() - pl.col("__peak").min()).alias("__s"))
        .group_by(keys)
        .agg(pl.col("__s").max().alias("discretisation_spread"))
    )
    settings = qn.varied_settings(judged)
    mass = pl.col("tether_mass_kg").cast(pl.Float64).max() if "tether_mass_kg" in judged.columns else pl.lit(None, pl.Float64)
    designs = (
        judged.group_by(keys, maintain_order=True)
        .agg(
            pl.col("verdict"),
            mass.alias("tether_mass_kg"),
            pl.col("__peak").max().alias("max_peak"),
            pl.col("__err").max().alias("max_error_est"),
            pl.len().cast(pl.Int64).alias("settings"),
            *[pl.col(c).unique().sort().alias(f"{c}_values") for c in settings],
            *([pl.col(mc.GRID_COLUMN).n_unique().cast(pl.Int64).alias("grid_points"),
               (pl.col("sample_verdict") != "pass").sum().cast(pl.Int64).alias("failures"),
               pl.col("__upper").max().alias("max_failure_upper")] if monte_carlo else []),
        )
        .join(spread, on=keys, how="left", nulls_equal=True)
    )
    if monte_carlo:  # samples at different settings are different draws: no discretisation spread
        designs = designs.with_columns(pl.lit(None, pl.Float64).alias("discretisation_spread"))
    verdicts = [qn.design_verdict(v) for v in designs.get_column("verdict").to_list()]
    return designs.with_columns(pl.Series("verdict", verdicts, dtype=pl.Utf8)).sort(
        ["tether_mass_kg", *keys], nulls_last=True
    )


def verdict_summary(runs: pl.DataFrame, meta: dict) -> str:
    """One line for the console: the rule of the survival verdicts (survival peak ± its
    estimate against the strain limit) and the design counts of ``design_table``."""
    column = qn.survival_peak_column(runs.columns)
    if column is None:
        return "survival verdicts: none (no survival peak in this table)"
    err_col = qn.error_column(column)
    err = f" ± {err_col}" if err_col in runs.columns else " (no error estimate: err = 0)"
    designs = design_table(runs, meta)
    counts = verdict_counts(designs.get_column("verdict").to_list()) if designs.height else {}
    text = ", ".join(f"{v} {counts.get(v, 0)}" for v in qn.DESIGN_VERDICTS)
    rule = (f"; Monte Carlo per grid point: {mc.risk_from(meta).describe()}"
            if mc.is_monte_carlo_table(runs) else "")
    return (f"survival verdicts, {column}{err} against {sv.describe(runs, meta)}"
            f"{rule}: designs {designs.height}: {text}")


def verdict_counts(values) -> dict[str, int]:
    """``{verdict: count}`` for every verdict name that occurs or is standard."""
    vs = list(values)
    names = list(dict.fromkeys([*qn.RUN_VERDICTS, *vs]))
    return {v: vs.count(v) for v in names}


def accuracy_summary(runs: pl.DataFrame, meta: dict) -> dict:
    """Issue 15's bookkeeping: ``accuracy_met`` counts (true / false / missing, all rows),
    rows with ``refinements`` > 0, and per key output over the ok runs the median
    relative error estimate (estimate / |q|), the median relative chaotic spread and the
    median relative discretisation spread (max − min over the numerical settings within
    one physical design, over its median |q|).  Keys with no column are None."""
    runs = qn.nan_to_null(runs)
    out: dict = {"rows": runs.height, "accuracy_met": None, "refinements": None, "outputs": []}
    if "accuracy_met" in runs.columns:
        met = runs.get_column("accuracy_met").cast(pl.Boolean)
        out["accuracy_met"] = {
            "true": int(met.eq(True).sum() or 0), "false": int(met.eq(False).sum() or 0),
            "missing": int(met.null_count()),
        }
    if "refinements" in runs.columns:
        ref = runs.get_column("refinements").cast(pl.Float64)
        out["refinements"] = {
            "refined": int((ref > 0).sum() or 0), "none": int((ref == 0).sum() or 0),
            "missing": int(ref.null_count()), "max": None if ref.drop_nulls().len() == 0 else int(ref.max()),
        }
    ok = ok_values(runs)
    keys = qn.design_keys(ok, varied_parameters(runs, meta))
    settings = qn.varied_settings(ok)
    for q in key_outputs(ok.columns):
        ecol, scol = qn.error_column(q), qn.spread_column(q)
        if ecol not in ok.columns and scol not in ok.columns:
            continue
        row = {"quantity": q, "estimates": 0, "rel_error": None, "rel_spread": None, "rel_discretisation": None,
               "rel_mesh_error": None}
        absq = pl.col(q).cast(pl.Float64).abs()
        mcol = qn.mesh_error_column(q)
        if mcol in ok.columns:
            rel = ok.select((pl.col(mcol).cast(pl.Float64).abs() / absq).alias("r")).get_column("r")
            rel = rel.filter(rel.is_finite())
            row["rel_mesh_error"] = float(rel.median()) if rel.len() else None
        if ecol in ok.columns:
            rel = ok.select((pl.col(ecol).cast(pl.Float64).abs() / absq).alias("r")).get_column("r")
            rel = rel.filter(rel.is_finite())
            row["estimates"] = int(rel.len())
            row["rel_error"] = float(rel.median()) if rel.len() else None
        if scol in ok.columns:
            rel = ok.select((pl.col(scol).cast(pl.Float64).abs() / absq).alias("r")).get_column("r")
            rel = rel.filter(rel.is_finite())
            row["rel_spread"] = float(rel.median()) if rel.len() else None
        if not settings:
            row["rel_discretisation"] = "not varied"
        elif keys:
            disc = ok.group_by(keys).agg(
                ((pl.col(q).cast(pl.Float64).max() - pl.col(q).cast(pl.Float64).min()) / absq.median()).alias("r")
            ).get_column("r")
            disc = disc.filter(disc.is_finite())
            row["rel_discretisation"] = float(disc.median()) if disc.len() else None
        out["outputs"].append(row)
    return out


# --------------------------------------------------------------------------- plan


@dataclass
class PlotSpec:
    filename: str
    caption: str
    draw: Callable[[Path], None]


def _has_values(df: pl.DataFrame, col: str) -> bool:
    if col not in df.columns:
        return False
    s = df.get_column(col).drop_nulls()
    if s.dtype.is_float():
        s = s.drop_nans()
    return s.len() > 0


def _safe_name(col: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in col)


def strain_columns(columns) -> list[str]:
    """Strains of the strain-vs-parameter plots: the survival peak (longest window),
    the in-pass peak, then the whole-run peak (labelled chaotic)."""
    cols = list(columns)
    surv = qn.survival_peak_column(cols)
    out = [surv] if surv is not None and surv != qn.PASS_PEAK else []
    out += [c for c in (qn.PASS_PEAK, qn.WHOLE_PEAK) if c in cols]
    return out


def histogram_columns(columns) -> list[str]:
    """Monte-Carlo histograms: survival peak, in-pass peak, Δ apoapse, min probe altitude."""
    cols = list(columns)
    surv = qn.survival_peak_column(cols)
    out = [surv] if surv is not None and surv != qn.PASS_PEAK else []
    return out + [c for c in HISTOGRAM_COLUMNS if c in cols]


def _column_note(col: str) -> str:
    return f"{col}: {WHOLE_RUN_NOTE}" if col == qn.WHOLE_PEAK else col


def series_label(col: str, units: dict) -> str:
    """Legend label of a plotted column; the whole-run peak says it is chaotic."""
    if col == qn.WHOLE_PEAK:
        return f"peak strain, {WHOLE_RUN_NOTE}"
    return axis_label(col, units).split(" [")[0].split(" (")[0]


def _error_note(ok: pl.DataFrame, cols: list[str]) -> str:
    """Caption clause naming the error-estimate and spread columns a figure draws."""
    err = [qn.error_column(c) for c in cols if _has_values(ok, qn.error_column(c))]
    spread = [qn.spread_column(c) for c in cols if _has_values(ok, qn.spread_column(c))]
    out = ""
    if err:
        out += f"; black bars: error estimate ({', '.join(f'`{c}`' for c in err)}; median over the runs at an x)"
    if spread:
        out += f"; hatched band (wide faint bars for a scatter): ± ½ spread over periapse replicas ({', '.join(f'`{c}`' for c in spread)})"
    return out


def plan_report(runs: pl.DataFrame, meta: dict, units: dict | None = None) -> list[PlotSpec]:
    """Which figures a campaign gets, in order; ``make_report`` draws them.

    The list depends only on the columns and values present, so tests can
    compare it with the files actually written.
    """
    units = units or {}
    ok = ok_values(runs)
    limit = strain_limit(meta)
    surv = survival(runs, meta)
    varied = varied_parameters(runs, meta)
    specs: list[PlotSpec] = [
        PlotSpec(
            "status_counts.png",
            "Number of runs by status (all runs).",
            lambda p: draw_status_counts(runs, p),
        )
    ]
    strain_cols = [c for c in strain_columns(ok.columns) if _has_values(ok, c)]
    for param in varied:
        if not _has_values(ok, param):
            continue
        sname = _safe_name(param)
        numerics = (
            f" `{param}` is a numerical setting: the change along it is discretisation "
            "uncertainty, not a design trend." if param in qn.NON_DESIGN else ""
        )
        if strain_cols:
            specs.append(
                PlotSpec(
                    f"peak_strain_vs_{sname}.png",
                    f"Peak strain ({', '.join(_column_note(c) for c in strain_cols)}) against "
                    f"{axis_label(param, units)}, ok runs, strain limit {limit:g} dashed"
                    + _error_note(ok, strain_cols) + "." + numerics,
                    lambda p, param=param, cols=strain_cols: draw_against(
                        ok, param, cols, p, units, hline=limit, title="peak strain"
                    ),
                )
            )
        if _has_values(ok, "delta_apoapse_m"):
            specs.append(
                PlotSpec(
                    f"delta_apoapse_vs_{sname}.png",
                    f"Δ apoapse [km] against {axis_label(param, units)}, ok runs"
                    + _error_note(ok, ["delta_apoapse_m"]) + "." + numerics,
                    lambda p, param=param: draw_against(
                        ok, param, ["delta_apoapse_m"], p, units, title="apoapse change"
                    ),
                )
            )
        slack_cols = [c for c in SLACK_COLUMNS if _has_values(ok, c)]
        if slack_cols:
            specs.append(
                PlotSpec(
                    f"slack_events_vs_{sname}.png",
                    f"Slack events ({', '.join(slack_cols)}) against {axis_label(param, units)}, ok runs"
                    + _error_note(ok, slack_cols) + "." + numerics,
                    lambda p, param=param, cols=slack_cols: draw_against(
                        ok, param, cols, p, units, title="slack events"
                    ),
                )
            )
    heatmaps = [] if surv.column is None else [("peak_strain_heatmap.png", surv.column)]
    if surv.column is not None and not surv.fallback:
        heatmaps.append(("peak_strain_pass_heatmap.png", qn.PASS_PEAK))
    for filename, column in heatmaps:
        if not (
            "tether_length_m" in varied
            and "tether_diameter_m" in varied
            and _has_values(ok, column)
            and ok.get_column("tether_length_m").n_unique() <= HEATMAP_MAX_CELLS_PER_AXIS
            and ok.get_column("tether_diameter_m").n_unique() <= HEATMAP_MAX_CELLS_PER_AXIS
        ):
            continue
        by_periapse = "periapse_altitude_m" in varied and _has_values(ok, "periapse_altitude_m")
        what = surv.describe() if column == surv.column else "in-pass peak `peak_strain_pass`"
        specs.append(
            PlotSpec(
                filename,
                f"Maximum `{column}` over tether length × diameter"
                + (", one panel per periapse altitude" if by_periapse else "")
                + f", strain-limit ({limit:g}) contour in red, cells over the limit outlined red; "
                + what + ".",
                lambda p, column=column: draw_strain_heatmap(
                    ok, p, units, limit, by_periapse, column=column,
                    masked=surv.masked if column == surv.column else 0,
                ),
            )
        )
    axes_t = temperature_map_axes(ok, varied) if _has_values(ok, sv.TEMPERATURE) else None
    if axes_t is not None:
        x, y = axes_t
        panels = temperature_panels(ok, meta)
        specs.append(
            PlotSpec(
                "peak_temperature_map.png",
                f"Maximum `{sv.TEMPERATURE}` over {axis_label(x, units)} × {axis_label(y, units)} "
                "(max over every other parameter), ok runs, "
                + ("one panel per material, " if len(panels) > 1 else "")
                + "the material's maximum service temperature ("
                + ", ".join(f"{name} {limit:.0f} K" for name, _, limit in panels)
                + ") as the red contour, cells above it outlined red.",
                lambda p, x=x, y=y: draw_temperature_map(ok, meta, x, y, p, units),
            )
        )
    if _has_values(ok, DENSITY_SEEN) and _has_values(ok, "min_probe_altitude_m"):
        profile = exponential_profile(meta)
        specs.append(
            PlotSpec(
                "atmosphere_density.png",
                "The density the runs saw: each ok run's atmosphere density at its probe's lowest "
                f"point (`{DENSITY_SEEN}`: the run's own profile, shift, scale and perturbation) "
                "against that altitude"
                + ("; the base scene's exponential (Eq. 14) as the line." if profile else "."),
                lambda p, profile=profile: draw_density_seen(ok, p, profile),
            )
        )
    if is_monte_carlo(meta):
        grid_points = runs.get_column(mc.GRID_COLUMN).n_unique() if mc.is_monte_carlo_table(runs) else 1
        hist_cols = [c for c in histogram_columns(ok.columns) if _has_values(ok, c)]
        if hist_cols:
            specs.append(
                PlotSpec(
                    "mc_histograms.png",
                    f"Monte-Carlo histograms of {', '.join(hist_cols)} (ok runs"
                    + (f", pooled over all {grid_points} designs" if grid_points > 1 else "") + ").",
                    lambda p, cols=hist_cols: draw_histograms(ok, cols, p, units, limit, grid_points),
                )
            )
        table = exceedance_table(runs, meta)
        pooled = f"pooled over all {grid_points} designs (grid points), " if grid_points > 1 else ""
        if table.height:
            specs.append(
                PlotSpec(
                    "mc_exceedance.png",
                    f"Probability of exceeding the strain limit (survival peak `{surv.column}`, in-pass "
                    f"peak) / strength, {pooled}with 95 % Wilson intervals.",
                    lambda p, table=table, pooled=pooled: draw_exceedance(table, p, pooled=bool(pooled)),
                )
            )
        if mc.is_monte_carlo_table(runs) and surv.column is not None:
            risk = mc.risk_from(meta)
            specs.append(
                PlotSpec(
                    "mc_design_failure.png",
                    "Failure probability per design (grid point): failing samples / samples (a sample fails "
                    f"unless its survival verdict on `{surv.column}` is pass), two-sided "
                    f"{100 * risk.confidence:g} % Clopper–Pearson interval, risk limit "
                    f"{risk.max_failure_probability:g} dashed; bar colour = the design's Monte-Carlo verdict.",
                    lambda p: draw_mc_design_failure(monte_carlo_tables(runs, meta)[0], p, risk, units),
                )
            )
    return specs


def expected_plots(runs: pl.DataFrame, meta: dict) -> list[str]:
    """File names ``make_report`` writes for this campaign."""
    return [s.filename for s in plan_report(runs, meta)]


# --------------------------------------------------------------------------- drawing


def _values(df: pl.DataFrame, col: str, units: dict) -> np.ndarray:
    factor, _ = display_scale(col, units)
    return df.get_column(col).cast(pl.Float64).to_numpy() * factor


def draw_status_counts(runs: pl.DataFrame, path: Path) -> Figure:
    """Bars of ``status_counts`` (ok green, others red); writes ``path``, returns the Figure."""
    counts = status_counts(runs)
    names = counts.get_column("status").to_list()
    values = counts.get_column("runs").to_list()
    fig, ax = plt.subplots(figsize=(max(4.0, 1.1 * len(names) + 2), 3.6))
    colors = ["tab:green" if n == "ok" else "tab:red" for n in names]
    bars = ax.bar(range(len(names)), values, color=colors)
    ax.bar_label(bars, labels=[str(v) for v in values], padding=2)
    ax.set_xticks(range(len(names)), names, rotation=20 if len(names) > 4 else 0)
    ax.set_xlabel("status")
    ax.set_ylabel("runs (count)")
    ax.set_ylim(0, max(values + [1]) * 1.15)
    ax.set_title(f"Runs by status (total {runs.height})")
    save(fig, path)
    return fig


def draw_against(
    df: pl.DataFrame,
    x: str,
    ycols: list[str],
    path: Path,
    units: dict,
    hline: float | None = None,
    title: str = "",
) -> Figure:
    """``ycols`` against parameter ``x``.

    One value per x: line with markers.  Several runs per x (other parameters
    vary too): median line with a min–max band and the individual runs faint.
    Many distinct x values (sampled parameter): scatter.

    Where the table has ``{y}_error_est`` (Richardson estimate of the error of y at the
    reported step), black error bars: the run's estimate for one value per x, the median
    estimate over the runs at that x on the median for grouped x (scatter: one bar per
    run).  Where it has ``{y}_spread`` (max − min over the periapse replicas), a hatched
    band of ± half the spread (the median spread for grouped x; scatter: a wide faint bar
    per run).  The legend gives the
    median of estimate / |y| over the runs, so that bars too small to see still say how
    small they are.  NaN / null estimates draw nothing (never a zero bar).
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    sub = df.filter(pl.col(x).is_not_null())
    categorical = not sub.schema[x].is_numeric()
    if categorical:
        cats = sorted(sub.get_column(x).cast(pl.Utf8).unique().to_list())
        sub = sub.with_columns(
            pl.col(x).cast(pl.Utf8).replace_strict(cats, list(range(len(cats))), return_dtype=pl.Float64).alias("__x")
        )
        ax.set_xticks(range(len(cats)), cats)
    else:
        factor, _ = display_scale(x, units)
        sub = sub.with_columns((pl.col(x).cast(pl.Float64) * factor).alias("__x"))
    n_distinct = sub.get_column("__x").n_unique()
    for i, ycol in enumerate(ycols):
        color = _COLORS[i % len(_COLORS)]
        yf, _ = display_scale(ycol, units)
        ecol, scol = qn.error_column(ycol), qn.spread_column(ycol)
        has_mesh = _has_values(sub, qn.mesh_error_column(ycol))
        has_err, has_spread = _has_values(sub, ecol) or has_mesh, _has_values(sub, scol)
        # the row's total error bar: step estimate + mesh estimate where the table has both
        total = qn.total_error(sub.columns, ycol) if has_err else None
        what_err = "error estimate (step + mesh)" if has_mesh else "error estimate"
        part = sub.filter(pl.col(ycol).is_not_null()).with_columns(
            ((total * yf) if total is not None else pl.lit(None, pl.Float64)).alias("__e"),
            (pl.col(ycol).cast(pl.Float64) * yf).alias("__y"),
            ((pl.col(scol).cast(pl.Float64) * yf).abs() if has_spread else pl.lit(None, pl.Float64)).alias("__s"),
        ).filter(pl.col("__y").is_not_nan()).with_columns(pl.col("__e", "__s").fill_nan(None))
        if part.height == 0:
            continue
        xs = part.get_column("__x").to_numpy()
        ys = part.get_column("__y").to_numpy()
        label = series_label(ycol, units)
        err_note = _relative_note(part, "__e") if has_err else ""
        spread_note = _relative_note(part, "__s") if has_spread else ""
        if n_distinct > GROUPED_MAX_DISTINCT:
            ax.scatter(xs, ys, s=10, alpha=0.5, color=color, label=label)
            if has_spread:
                ss = part.get_column("__s").fill_null(np.nan).to_numpy()
                m = np.isfinite(ss)
                ax.errorbar(xs[m], ys[m], yerr=ss[m] / 2.0, fmt="none", ecolor=color, alpha=0.15, elinewidth=4,
                            label=f"{label}: ± ½ spread (periapse replicas){spread_note}")
            if has_err:
                es = part.get_column("__e").fill_null(np.nan).to_numpy()
                m = np.isfinite(es)
                ax.errorbar(xs[m], ys[m], yerr=es[m], fmt="none", ecolor=color, alpha=0.5, elinewidth=0.8,
                            label=f"{label}: ± {what_err}{err_note}")
            continue
        grouped = (
            part.group_by("__x")
            .agg(
                pl.col("__y").median().alias("med"),
                pl.col("__y").min().alias("lo"),
                pl.col("__y").max().alias("hi"),
                pl.col("__e").median().alias("err"),
                pl.col("__s").median().alias("spread"),
                pl.len().alias("n"),
            )
            .sort("__x")
        )
        gx = grouped.get_column("__x").to_numpy()
        med = grouped.get_column("med").to_numpy()
        gerr = grouped.get_column("err").fill_null(np.nan).to_numpy()
        gspread = grouped.get_column("spread").fill_null(np.nan).to_numpy()
        several = grouped.get_column("n").max() > 1
        if several:
            ax.fill_between(
                gx, grouped.get_column("lo").to_numpy(), grouped.get_column("hi").to_numpy(),
                color=color, alpha=0.12, label=f"{label} min–max over runs",
            )
            ax.scatter(xs, ys, s=8, alpha=0.35, color=color)
        ax.plot(gx, med, "o-", color=color, label=f"{label} median" if several else label)
        if has_spread and np.isfinite(gspread).any():
            half = np.where(np.isfinite(gspread), gspread / 2.0, 0.0)
            what = "median ± ½ median spread" if several else "± ½ spread"
            ax.fill_between(gx, med - half, med + half, facecolor="none", edgecolor=color, hatch="///",
                            linewidth=0.0, alpha=0.6, label=f"{label}: {what} (periapse replicas){spread_note}")
        if has_err and np.isfinite(gerr).any():
            m = np.isfinite(gerr)
            what = f"median ± median {what_err}" if several else f"± {what_err}"
            ax.errorbar(gx[m], med[m], yerr=gerr[m], fmt="none", ecolor="black", elinewidth=1.2, capsize=4,
                        label=f"{label}: {what}{err_note}")
    if hline is not None:
        ax.axhline(hline, color="tab:red", linestyle="--", linewidth=1.2, label=f"strain limit {hline:g}")
    ax.set_xlabel(axis_label(x, units))
    ax.set_ylabel(axis_label(ycols[0], units) if len(ycols) == 1 else _common_ylabel(ycols, units))
    if title:
        ax.set_title(f"{title} vs {axis_label(x, units).split(' [')[0]}")
    ax.grid(True, alpha=0.3)
    # beside the axes: with error bars and bands the legend is long and would hide the data
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    save(fig, path)
    return fig


def _relative_note(part: pl.DataFrame, col: str) -> str:
    """``" (median 0.12 % of |y|)"`` for an error or spread column of a plotted series."""
    rel = part.select((pl.col(col) / pl.col("__y").abs()).alias("r")).get_column("r")
    rel = rel.filter(rel.is_finite()).drop_nulls()
    return f" (median {100 * float(rel.median()):.2g} % of |y|)" if rel.len() else ""


def _common_ylabel(cols: list[str], units: dict) -> str:
    label = axis_label(cols[0], units)
    if cols[0].startswith("peak_strain"):
        return "peak strain [-]"
    if cols[0] in SLACK_COLUMNS:
        return "slack events (count)"
    return label


def _grid(df: pl.DataFrame, value: str):
    lengths = np.array(sorted(df.get_column("tether_length_m").unique().to_list()), dtype=float)
    diameters = np.array(sorted(df.get_column("tether_diameter_m").unique().to_list()), dtype=float)
    agg = df.group_by(["tether_length_m", "tether_diameter_m"]).agg(pl.col(value).max().alias("v"))
    z = np.full((len(diameters), len(lengths)), np.nan)
    li = {v: i for i, v in enumerate(lengths)}
    di = {v: i for i, v in enumerate(diameters)}
    for row in agg.iter_rows(named=True):
        if row["v"] is not None:
            z[di[row["tether_diameter_m"]], li[row["tether_length_m"]]] = row["v"]
    return lengths, diameters, z


def _grid_error(df: pl.DataFrame, value: str, err: str | None):
    """On the grid of ``_grid``: the error estimate of the run that holds each cell's max
    (NaN where none), and the cell's max of value − err and of value + err (err = 0 where
    missing): a cell fails when the first reaches the limit and is undecided when only the
    second does, as ``quantities.classify_runs`` judges the runs in it."""
    lengths = sorted(df.get_column("tether_length_m").unique().to_list())
    diameters = sorted(df.get_column("tether_diameter_m").unique().to_list())
    shape = (len(diameters), len(lengths))
    e_at_max, lo, hi = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    e = pl.col(err).cast(pl.Float64).abs() if err and err in df.columns else pl.lit(None, pl.Float64)
    v = pl.col(value).cast(pl.Float64)
    agg = df.with_columns(e.fill_nan(None).alias("__e")).group_by(["tether_length_m", "tether_diameter_m"]).agg(
        pl.col("__e").sort_by(v, descending=True).first().alias("e"),
        (v - pl.col("__e").fill_null(0.0)).max().alias("lo"),
        (v + pl.col("__e").fill_null(0.0)).max().alias("hi"),
    )
    li = {x: i for i, x in enumerate(lengths)}
    di = {x: i for i, x in enumerate(diameters)}
    for row in agg.iter_rows(named=True):
        ij = (di[row["tether_diameter_m"]], li[row["tether_length_m"]])
        for arr, key in ((e_at_max, "e"), (lo, "lo"), (hi, "hi")):
            if row[key] is not None:
                arr[ij] = row[key]
    return e_at_max, lo, hi


def draw_strain_heatmap(
    ok: pl.DataFrame, path: Path, units: dict, limit: float, by_periapse: bool,
    column: str = qn.PASS_PEAK, masked: int = 0,
) -> Figure:
    """Max of the strain ``column`` (the survival peak, or the in-pass peak) on the
    (length, diameter) grid, written to ``path``; returns the Figure.  Cells are the grid
    points (equal-width, labelled with their values), red contour = strain limit.  ``ok``
    holds the ok runs with incomplete windows already masked (``ok_values``); ``masked`` of
    them were.

    With ``{column}_error_est``: each cell's text adds ± the estimate of its max run, a
    cell some run of which fails (value − err ≥ limit) is outlined red, one that only
    straddles the limit (value + err ≥ limit) orange dotted: undecided.  Without it the
    estimate is 0 and only the red outline remains."""
    err_col = qn.error_column(column) if _has_values(ok, qn.error_column(column)) else None
    data = ok.filter(
        pl.col(column).is_not_null()
        & pl.col(column).is_not_nan()
        & pl.col("tether_length_m").is_not_null()
        & pl.col("tether_diameter_m").is_not_null()
    )
    panels: list[tuple[str, pl.DataFrame]] = []
    if by_periapse:
        alts = sorted(data.get_column("periapse_altitude_m").drop_nulls().unique().to_list())
        if len(alts) > HEATMAP_MAX_PANELS:
            # Too many altitudes for one panel each: bin into quantile groups.
            edges = np.quantile(alts, np.linspace(0, 1, HEATMAP_MAX_PANELS + 1))
            for i in range(HEATMAP_MAX_PANELS):
                a, b = edges[i], edges[i + 1]
                closed = "both" if i == HEATMAP_MAX_PANELS - 1 else "left"  # each run in one panel
                part = data.filter(pl.col("periapse_altitude_m").is_between(a, b, closed=closed))
                if part.height:
                    label = (
                        f"periapse {format_value('periapse_altitude_m', a, units)}–"
                        f"{format_value('periapse_altitude_m', b, units)}"
                    )
                    panels.append((label, part))
        else:
            for a in alts:
                panels.append(
                    (
                        f"periapse altitude {format_value('periapse_altitude_m', a, units)}",
                        data.filter(pl.col("periapse_altitude_m") == a),
                    )
                )
    if not panels:
        panels = [("all runs", data)]
    grids = [(title, *_grid(part, column)) for title, part in panels]
    errors = [_grid_error(part, column, err_col) for _, part in panels]
    finite = np.concatenate([g[3][np.isfinite(g[3])] for g in grids] + [np.array([limit])])
    vmin, vmax = float(finite.min()), float(finite.max())
    ncols = min(3, len(grids))
    nrows = math.ceil(len(grids) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols + 1.0, 3.9 * nrows), squeeze=False, layout="constrained"
    )
    mesh = None
    for ax, (title, lengths, diameters, z), (ez, zlo, zhi) in zip(axes.flat, grids, errors):
        zm = np.ma.masked_invalid(z)
        mesh = ax.pcolormesh(
            np.arange(len(lengths) + 1) - 0.5, np.arange(len(diameters) + 1) - 0.5, zm,
            cmap="viridis", vmin=vmin, vmax=vmax, shading="flat",
        )
        if z.shape[0] >= 2 and z.shape[1] >= 2 and np.nanmin(z) < limit < np.nanmax(z):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ax.contour(
                    np.arange(len(lengths)), np.arange(len(diameters)), zm,
                    levels=[limit], colors="red", linewidths=2,
                )
        for (i, j), v in np.ndenumerate(z):
            if not np.isfinite(v):
                continue
            if zlo[i, j] >= limit:  # some run of the cell fails (coarse grids)
                ax.add_patch(
                    plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red",
                                  linewidth=1.5, linestyle="--")
                )
            elif zhi[i, j] >= limit:  # an error bar straddles the limit: undecided
                ax.add_patch(
                    plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False, edgecolor="orange",
                                  linewidth=1.8, linestyle=":")
                )
        if z.size <= 100:
            for (i, j), v in np.ndenumerate(z):
                if np.isfinite(v):
                    text = f"{v:.3g}" + (f"\n±{ez[i, j]:.1g}" if np.isfinite(ez[i, j]) else "")
                    ax.text(j, i, text, ha="center", va="center", fontsize=7 if "\n" in text else 8,
                            color="white" if v < (vmin + vmax) / 2 else "black")
                else:
                    ax.text(j, i, "no value", ha="center", va="center", fontsize=7, color="grey")
        step_l = max(1, len(lengths) // 8)
        step_d = max(1, len(diameters) // 8)
        ax.set_xticks(
            range(0, len(lengths), step_l),
            [format_value("tether_length_m", v, units).split(" ")[0] for v in lengths[::step_l]],
        )
        ax.set_yticks(
            range(0, len(diameters), step_d),
            [format_value("tether_diameter_m", v, units).split(" ")[0] for v in diameters[::step_d]],
        )
        ax.set_xlabel(axis_label("tether_length_m", units))
        ax.set_ylabel(axis_label("tether_diameter_m", units))
        ax.set_title(title, fontsize="medium")
    for ax in list(axes.flat)[len(grids):]:
        ax.set_visible(False)
    if mesh is not None:
        cbar = fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.9)
        cbar.set_label(f"max {pretty_name(column)} [-]")
        cbar.ax.axhline(limit, color="red", linewidth=2)
    no_windows = column == qn.PASS_PEAK and not qn.snap_windows(ok.columns)
    note = " (no window columns: in-pass peak)" if no_windows else ""
    if masked:
        note += f", {masked} run(s) with an incomplete window masked"
    legend = f"red: strain limit {limit:g}"
    if err_col:
        legend += ";\ncell text: max ± its error estimate; orange dotted: undecided (error bar straddles the limit)"
    fig.suptitle(
        f"{pretty_name(column)[0].upper()}{pretty_name(column)[1:]}{note}\n"
        f"over tether length × diameter ({legend})"
    )
    save(fig, path)
    return fig


# --------------------------------------------------------------------------- temperature map

#: Axes of the peak-temperature map, most important first: the first two the campaign varied
#: (with more than one value among the ok runs) are x and y; other varied numeric columns follow.
TEMPERATURE_MAP_AXES: tuple[str, ...] = (
    "periapse_altitude_m",
    "tether_diameter_m",
    "probe_frontal_area_m2",
    "tether_length_m",
    "atmosphere_density_scale",
    "density_scale",
    "probe_mass_kg",
)
MATERIAL_COLUMN = "tether_material"


def temperature_map_axes(ok: pl.DataFrame, varied: list[str]) -> tuple[str, str] | None:
    """(x, y) of the peak-temperature map: the first two of ``TEMPERATURE_MAP_AXES``, then
    of the other varied numeric columns, that were varied and take more than one value
    among ``ok``; None when fewer than two do."""
    def usable(c: str) -> bool:
        return (c in varied and c in ok.columns and c != MATERIAL_COLUMN
                and ok.schema[c].is_numeric() and ok.get_column(c).drop_nulls().n_unique() > 1
                and ok.get_column(c).drop_nulls().n_unique() <= HEATMAP_MAX_CELLS_PER_AXIS)
    order = [c for c in TEMPERATURE_MAP_AXES if usable(c)]
    order += [c for c in varied if c not in order and usable(c)]
    return (order[0], order[1]) if len(order) >= 2 else None


def temperature_panels(ok: pl.DataFrame, meta: dict) -> list[tuple[str, pl.DataFrame, float]]:
    """The map's panels: one per material (``tether_material`` column) or one, each with its
    temperature limit (``analysis.survival``'s maximum service temperature of its runs; the
    lowest when they differ)."""
    data = ok.filter(pl.col(sv.TEMPERATURE).is_not_null() & pl.col(sv.TEMPERATURE).is_not_nan())
    groups: list[tuple[str, pl.DataFrame]] = []
    if MATERIAL_COLUMN in data.columns and data.get_column(MATERIAL_COLUMN).drop_nulls().n_unique() >= 1:
        for name in sorted(data.get_column(MATERIAL_COLUMN).drop_nulls().unique().to_list()):
            groups.append((str(name), data.filter(pl.col(MATERIAL_COLUMN) == name)))
    else:
        groups.append((str((meta or {}).get("material", sv.DEFAULT_MATERIAL)), data))
    return [(name, part, float(np.min(sv.constant(part, meta, "max_temperature_k"))))
            for name, part in groups if part.height]


def _temperature_grid(df: pl.DataFrame, x: str, y: str):
    """Max peak tether temperature on the (x, y) grid of ``df`` (rows y, columns x; NaN where
    no run), over every other parameter."""
    xs = np.array(sorted(df.get_column(x).drop_nulls().unique().to_list()), dtype=float)
    ys = np.array(sorted(df.get_column(y).drop_nulls().unique().to_list()), dtype=float)
    z = np.full((len(ys), len(xs)), np.nan)
    xi = {v: i for i, v in enumerate(xs)}
    yi = {v: i for i, v in enumerate(ys)}
    agg = df.group_by([x, y]).agg(pl.col(sv.TEMPERATURE).cast(pl.Float64).max().alias("v"))
    for row in agg.iter_rows(named=True):
        if row["v"] is not None and row[x] is not None and row[y] is not None:
            z[yi[float(row[y])], xi[float(row[x])]] = row["v"]
    return xs, ys, z


def draw_temperature_map(ok: pl.DataFrame, meta: dict, x: str, y: str, path: Path, units: dict) -> Figure:
    """Max ``peak_tether_temperature_k`` over the (x, y) grid (over every other parameter),
    one panel per material with that material's service limit as a red contour and the cells
    above it outlined red; cells are the grid points, labelled with their values.  ``ok``
    holds the ok runs.  Writes ``path`` and returns the Figure."""
    panels = temperature_panels(ok, meta)
    grids = [(name, limit, *_temperature_grid(part, x, y)) for name, part, limit in panels]
    finite = np.concatenate([g[4][np.isfinite(g[4])] for g in grids] + [np.array([g[1] for g in grids])])
    vmin, vmax = float(finite.min()), float(finite.max())
    ncols = min(3, len(grids))
    nrows = math.ceil(len(grids) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols + 1.0, 3.9 * nrows), squeeze=False,
                             layout="constrained")
    mesh = None
    for ax, (name, limit, xs, ys, z) in zip(axes.flat, grids):
        zm = np.ma.masked_invalid(z)
        mesh = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5, zm,
                             cmap="inferno", vmin=vmin, vmax=vmax, shading="flat")
        if z.shape[0] >= 2 and z.shape[1] >= 2 and np.nanmin(z) < limit < np.nanmax(z):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ax.contour(np.arange(len(xs)), np.arange(len(ys)), zm, levels=[limit],
                           colors="red", linewidths=2)
        for (i, j), v in np.ndenumerate(z):
            if np.isfinite(v) and v > limit:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red",
                                           linewidth=1.2, linestyle="--"))
            if len(xs) <= 12 and len(ys) <= 12:
                ax.text(j, i, f"{v:.0f}" if np.isfinite(v) else "no value", ha="center", va="center",
                        fontsize=7, color="grey" if not np.isfinite(v)
                        else ("white" if v < (vmin + vmax) / 2 else "black"))
        step_x, step_y = max(1, len(xs) // 8), max(1, len(ys) // 8)
        ax.set_xticks(range(0, len(xs), step_x),
                      [format_value(x, v, units).split(" ")[0] for v in xs[::step_x]])
        ax.set_yticks(range(0, len(ys), step_y),
                      [format_value(y, v, units).split(" ")[0] for v in ys[::step_y]])
        ax.set_xlabel(axis_label(x, units))
        ax.set_ylabel(axis_label(y, units))
        ax.set_title(f"{name}: limit {limit:.0f} K", fontsize="medium")
    for ax in list(axes.flat)[len(grids):]:
        ax.set_visible(False)
    if mesh is not None:
        cbar = fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.9)
        cbar.set_label("max peak tether temperature [K]")
        for _, limit, *_ in grids:
            cbar.ax.axhline(limit, color="red", linewidth=1.5)
    fig.suptitle(f"Peak tether temperature over {pretty_name(x)} × {pretty_name(y)}\n"
                 "(max over the other parameters; red: the material's service limit, cells above it outlined)")
    save(fig, path)
    return fig


DENSITY_SEEN = "probe_density_at_min_altitude_kg_per_m3"


def exponential_profile(meta: dict) -> tuple[float, float, float] | None:
    """The base scene's exponential atmosphere as ``(rho_ref * scale, H_r + shift, H)`` (Eq. 14,
    ``[atmosphere]`` of ``campaign.json``'s ``base_scene_text`` with the campaign's ``[set]``
    of ``atmosphere.*`` applied), or None for another model, a perturbed one or no base scene."""
    import tomllib

    try:
        base = tomllib.loads(meta.get("base_scene_text") or "")
        sets = tomllib.loads(meta.get("spec_text") or "").get("set", {})
    except tomllib.TOMLDecodeError:
        return None
    atm = dict(base.get("atmosphere", {}))
    flat = {}
    for k, v in sets.items():
        if isinstance(v, dict):
            flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            flat[k] = v
    for k, v in flat.items():
        if k.startswith("atmosphere.") and k.count(".") == 1:
            atm[k.split(".", 1)[1]] = v
    if atm.get("model") != "exponential" or atm.get("perturbation", {}).get("sigma", 0) or \
            flat.get("atmosphere.perturbation.sigma", 0):
        return None
    rho = float(atm.get("reference_density_kg_per_m3", 0.020)) * float(atm.get("density_scale", 1.0))
    href = float(atm.get("reference_height_m", 0.0)) + float(atm.get("altitude_shift_m", 0.0))
    return rho, href, float(atm.get("scale_height_m", 11_100.0))


def draw_density_seen(ok: pl.DataFrame, path: Path, profile: tuple[float, float, float] | None) -> Figure:
    """Each ok run's density at its probe's lowest point against that altitude (log density),
    with the exponential ``profile`` (``exponential_profile``) as a line when given.  Writes
    ``path`` and returns the Figure."""
    df = ok.filter(pl.col(DENSITY_SEEN).is_not_null() & pl.col("min_probe_altitude_m").is_not_null())
    h = df.get_column("min_probe_altitude_m").to_numpy() / 1e3
    rho = df.get_column(DENSITY_SEEN).to_numpy()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    ax.scatter(rho, h, s=10, alpha=0.6, label=f"runs ({len(h)})")
    if profile is not None and len(h):
        r0, href, H = profile
        hh = np.linspace(h.min() - 2.0, h.max() + 2.0, 100)
        ax.plot(r0 * np.exp((href - hh * 1e3) / H), hh, color="black", label="base scene's exponential")
    ax.set_xscale("log")
    ax.set_xlabel("density at the probe's lowest point [kg/m³]")
    ax.set_ylabel("lowest probe altitude [km]")
    ax.set_title("The density the runs saw")
    ax.legend(fontsize="small")
    save(fig, path)
    return fig


def draw_histograms(ok: pl.DataFrame, cols: list[str], path: Path, units: dict, limit: float,
                    designs: int = 1) -> Figure:
    """One histogram per column of the ok runs (display units), the median dotted and, for
    strains, the limit dashed; with ``designs`` > 1 the title says the samples of that many
    designs are pooled.  Writes ``path`` and returns the Figure."""
    fig, axes = plt.subplots(1, len(cols), figsize=(4.4 * len(cols), 3.6), squeeze=False)
    for ax, col in zip(axes.flat, cols):
        v = _values(ok.filter(pl.col(col).is_not_null()), col, units)
        v = v[np.isfinite(v)]
        bins = min(50, max(5, int(np.sqrt(v.size)) + 1))
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.8)
        med = float(np.median(v))
        ax.axvline(med, color="black", linestyle=":", label=f"median {med:.4g}")
        if col.startswith("peak_strain"):
            ax.axvline(limit, color="tab:red", linestyle="--", label=f"strain limit {limit:g}")
        ax.set_xlabel(axis_label(col, units))
        ax.set_ylabel("runs (count)")
        ax.set_title(f"{axis_label(col, units).split(' [')[0]} (n={v.size})", fontsize="medium")
        ax.legend(fontsize="small")
    fig.suptitle("Monte-Carlo distributions (ok runs" + (f", pooled over all {designs} designs)" if designs > 1 else ")"))
    save(fig, path)
    return fig


VERDICT_COLORS = {"pass": "tab:green", "undecided": "tab:orange", "fail": "tab:red", "run_failed": "tab:gray"}


def draw_mc_design_failure(failure: pl.DataFrame, path: Path, risk: mc.Risk, units: dict) -> Figure:
    """Bars of p̂ = failures / samples per grid point (``montecarlo.grid_point_table``) with the
    two-sided Clopper–Pearson interval as error bars and the risk limit as a dashed line;
    returns the Figure."""
    keys = failure.columns[1:failure.columns.index("runs")]
    shown = [c for c in keys if failure.get_column(c).n_unique() > 1] or list(keys)
    p = failure.get_column("p_hat").fill_null(0.0).to_numpy()
    lo, hi = failure.get_column("lo").to_numpy(), failure.get_column("hi").to_numpy()
    verdicts = failure.get_column("verdict").to_list()
    fig, ax = plt.subplots(figsize=(max(4.5, 1.8 * len(p) + 2.0), 4.2))
    bars = ax.bar(range(len(p)), p, yerr=np.vstack([p - lo, hi - p]), capsize=6,
                  color=[VERDICT_COLORS.get(v, "tab:blue") for v in verdicts], alpha=0.85)
    ax.bar_label(bars, labels=[f"{k}/{n}\n{v}" for k, n, v in zip(
        failure.get_column("failures"), failure.get_column("runs"), verdicts)], padding=3, fontsize=8)
    ax.plot(range(len(p)), failure.get_column("upper").to_numpy(), "v", color="black", ms=6,
            label=f"one-sided {100 * risk.confidence:g} % upper bound (judged)")
    ax.axhline(risk.max_failure_probability, color="black", linestyle="--", linewidth=1.0,
               label=f"risk limit {risk.max_failure_probability:g}")
    labels = [_design_text(r, shown, units).replace(", ", "\n") or str(r[mc.GRID_COLUMN])
              for r in failure.iter_rows(named=True)]
    ax.set_xticks(range(len(p)), labels, fontsize=8)
    ax.set_ylabel("failure probability [-]")
    ax.set_ylim(0, min(1.05, max(float(np.max(hi)) * 1.3, 2 * risk.max_failure_probability)))
    ax.set_title(f"Failure probability per design, {100 * risk.confidence:g} % Clopper–Pearson interval",
                 fontsize="medium")
    ax.legend(fontsize="small")
    save(fig, path)
    return fig


def draw_exceedance(table: pl.DataFrame, path: Path, pooled: bool = False) -> Figure:
    """Bars of ``exceedance_table``'s p̂ with its Wilson interval, labelled k/n; ``pooled``:
    the title says all designs' samples are pooled.  Writes ``path``, returns the Figure."""
    names = table.get_column("quantity").to_list()
    p = table.get_column("p_hat").fill_nan(0.0).to_numpy()
    lo = table.get_column("lo").to_numpy()
    hi = table.get_column("hi").to_numpy()
    fig, ax = plt.subplots(figsize=(max(4.0, 2.2 * len(names) + 1.5), 3.8))
    yerr = np.vstack([np.clip(p - lo, 0, None), np.clip(hi - p, 0, None)])
    bars = ax.bar(range(len(names)), p, yerr=yerr, capsize=8, color="tab:orange", alpha=0.85)
    labels = [
        f"{k}/{n}\n{pp:.3g} [{a:.3g}, {b:.3g}]"
        for k, n, pp, a, b in zip(
            table.get_column("exceeded"), table.get_column("runs"), p, lo, hi
        )
    ]
    ax.bar_label(bars, labels=labels, padding=3, fontsize=8)
    columns = table.get_column("column").to_list()
    ax.set_xticks(
        range(len(names)),
        [f"{n.replace('_', ' ')}\n({c if c != 'strength_exceeded' else 'whole run, chaotic'})"
         for n, c in zip(names, columns)],
        fontsize=8,
    )
    ax.set_ylabel("probability [-]")
    ax.set_ylim(0, min(1.05, max(float(np.max(hi)) * 1.35, 0.05)))
    ax.set_title("Exceedance probability, 95 % Wilson interval (ok runs"
                 + (", pooled over all designs)" if pooled else ")"))
    save(fig, path)
    return fig


# --------------------------------------------------------------------------- index


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _pct(x) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.3g} %"


def _design_text(row: dict, keys: list[str], units: dict) -> str:
    return ", ".join(f"{pretty_name(k)} {format_value(k, row[k], units)}" for k in keys if k != qn.SAMPLE_COLUMN)


def _lightest_lines(designs: pl.DataFrame, keys: list[str], column: str, units: dict, what: str) -> list[str]:
    passing = designs.filter(pl.col("verdict") == "pass")
    if passing.height == 0:
        return [f"- {what}: none passes."]
    row = passing.row(0, named=True)
    lighter = designs.filter(
        (pl.col("verdict") == "undecided") & (pl.col("tether_mass_kg") < row["tether_mass_kg"])
    ).height
    text = f"- {what}: **{_design_text(row, keys, units)}**"
    if row["tether_mass_kg"] is not None:
        text += f", tether mass {format_value('tether_mass_kg', row['tether_mass_kg'], units)}"
    if row["max_peak"] is not None:
        text += f"; largest `{column}` {row['max_peak']:.4g}"
        if row["max_error_est"] is not None:
            text += f", largest error estimate {row['max_error_est']:.2g}"
        if row["discretisation_spread"] is not None and any(c.endswith("_values") for c in designs.columns):
            text += f", discretisation spread (max − min over the settings) {row['discretisation_spread']:.2g}"
    checked = [f"`{c[:-7]}` ∈ {{{', '.join(f'{v:g}' for v in row[c])}}}" for c in designs.columns if c.endswith("_values")]
    if "grid_points" in designs.columns:
        text += (f"; {row['failures']} of its {row['settings']} samples fail, largest one-sided upper bound "
                 f"of the failure probability {row['max_failure_upper']:.4g} over its {row['grid_points']} "
                 "grid point(s)")
    else:
        text += f"; passes at all {row['settings']} of its runs"
    if checked:
        text += " (" + ", ".join(checked) + ": numerical settings, not part of the design)"
    lines = [text + "."]
    if lighter and "grid_points" in designs.columns:
        lines.append(f"  {lighter} lighter design(s) are undecided: the interval of their failure "
                     "probability straddles the risk limit; more samples would decide them.")
    elif lighter:
        lines.append(f"  {lighter} lighter design(s) are undecided: their error bars straddle the limit "
                     "at some setting; a finer step or mesh would decide them.")
    return lines


def verdict_section(runs: pl.DataFrame, meta: dict, units: dict) -> list[str]:
    """``index.md``: runs and designs by pass / undecided / fail and the lightest passing design."""
    column = qn.survival_peak_column(runs.columns)
    lines = ["## Survival verdicts", ""]
    if column is None:
        return lines + ["No survival peak in this table: no verdicts."]
    err_col = qn.error_column(column)
    has_err = err_col in runs.columns
    judged = run_verdicts(runs, meta)
    designs = design_table(runs, meta)
    monte_carlo = mc.is_monte_carlo_table(judged)
    varied = varied_parameters(runs, meta)
    all_keys = mc.design_columns(judged, varied) if monte_carlo else qn.design_keys(judged, varied)
    # the design text names what varies; constant parameters are the same for every design
    keys = [c for c in all_keys if judged.get_column(c).drop_nulls().n_unique() > 1] or all_keys
    settings = qn.varied_settings(judged)
    lines.append(
        f"Each run is judged on `{column}` against {sv.describe(runs, meta)} (`analysis.survival`, "
        "the engine's `material::survival`)"
        + (f" with its error estimate `{err_col}`" if has_err else " (no error estimate in this table: err = 0)")
        + ": pass when peak + err < limit, fail when peak − err ≥ limit, **undecided** in between "
        "(the error bar straddles the limit, or the window is incomplete and its lower bound is "
        "below the limit); `run_failed`: status not ok. A design is the set of physical parameters "
        f"({', '.join(f'`{k}`' for k in all_keys) or 'none'}), never the numerical settings"
        + (f" ({', '.join(f'`{c}`' for c in settings)} vary here: discretisation uncertainty)" if settings else "")
        + ("; it passes only if every one of its runs passes, fails if any fails, else it is undecided "
           "(or `run_failed`)." if not monte_carlo else
           f". **Monte Carlo**: the samples of a grid point (`{mc.GRID_COLUMN}`) are one design's draws, "
           f"never designs (dispersed, not design parameters: "
           f"{', '.join(f'`{c}`' for c in mc.dispersed_columns(judged, varied)) or 'none'}); a sample fails "
           f"unless it passes, and {mc.risk_from(meta).describe()} (section \"Monte Carlo per design\"); "
           "a design passes only if every one of its grid points passes. The runs column counts the "
           "samples' own verdicts, the designs column the designs' Monte-Carlo verdicts.")
        + " `analysis.pareto` applies the same rule (`analysis.survival`), so at the same "
        "safety factor its verdicts are these."
    )
    lines.append("")
    by_run = verdict_counts(judged.get_column("verdict").to_list())
    by_design = verdict_counts(designs.get_column("verdict").to_list()) if designs.height else {}
    names = [v for v in by_run if by_run[v] or by_design.get(v)]
    lines.append(_md_table(
        ["verdict", "runs", "designs"],
        [[v, str(by_run.get(v, 0)), str(by_design.get(v, 0)) if v in qn.DESIGN_VERDICTS else "–"] for v in names]
        + [["total", str(judged.height), str(designs.height)]],
    ))
    lines.append("")
    if designs.height and _has_values(runs, "tether_mass_kg"):
        lines += _lightest_lines(designs, keys, column, units, "Lightest passing design")
        if "periapse_altitude_m" in keys and judged.get_column("periapse_altitude_m").n_unique() > 1:
            every = design_table(runs, meta, every=("periapse_altitude_m",))
            lines += _lightest_lines(
                every, [k for k in keys if k != "periapse_altitude_m"], column, units,
                "Lightest tether passing at every periapse",
            )
    return lines


def exceedance_flags(runs: pl.DataFrame, meta: dict) -> dict[str, pl.Expr]:
    """The exceedances of ``exceedance_table`` as per-run boolean expressions, null where the
    run does not count (not ok, no value, incomplete window): for grouping by grid point."""
    cols = runs.columns
    ok = pl.col("status").cast(pl.Utf8) == "ok" if "status" in cols else pl.lit(True)
    limit = strain_limit(meta)
    surv = qn.survival_peak_column(cols)
    flags: dict[str, pl.Expr] = {}
    if surv is not None:
        flags["strain_limit_exceeded"] = pl.when(ok).then(pl.col(surv).cast(pl.Float64) > limit)
        if surv != qn.PASS_PEAK and qn.PASS_PEAK in cols:
            flags["strain_limit_exceeded_in_pass"] = pl.when(ok).then(pl.col(qn.PASS_PEAK).cast(pl.Float64) > limit)
    if "strength_exceeded" in cols:
        flags["strength_exceeded"] = pl.when(ok).then(pl.col("strength_exceeded").cast(pl.Boolean))
    return flags


def monte_carlo_tables(runs: pl.DataFrame, meta: dict) -> tuple[pl.DataFrame, pl.DataFrame]:
    """``(failure, exceedance)`` per grid point of a Monte-Carlo table: the failure
    probability of ``montecarlo.grid_point_table`` on the report's run verdicts (survival peak
    ± estimate against ``strain_limit``) and the exceedances of ``exceedance_flags`` with
    their two-sided Clopper–Pearson intervals (``montecarlo.exceedance_by_grid_point``, over
    the ok samples with a value; incomplete windows masked)."""
    judged = run_verdicts(runs, meta)
    varied = varied_parameters(runs, meta)
    risk = mc.risk_from(meta)
    failure = mc.grid_point_table(judged, judged.get_column("verdict").to_numpy(), risk, varied)
    values = qn.window_masked(qn.nan_to_null(runs))
    exceed = mc.exceedance_by_grid_point(values, exceedance_flags(values, meta), risk.confidence, varied)
    return failure, exceed


def _ci(lo, hi) -> str:
    return f"[{lo:.4g}, {hi:.4g}]"


def _p(x) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.4g}"


def monte_carlo_section(runs: pl.DataFrame, meta: dict, units: dict) -> list[str]:
    """``index.md`` for a Monte-Carlo table: per grid point (a design at its numerical
    settings) the samples, failures by kind, failure probability with its Clopper–Pearson
    interval and one-sided bound, the Monte-Carlo verdict; then the exceedances per grid
    point.  Empty for a table that is not Monte Carlo."""
    if not mc.is_monte_carlo_table(runs):
        return []
    risk = mc.risk_from(meta)
    failure, exceed = monte_carlo_tables(runs, meta)
    keys = [c for c in failure.columns[1:failure.columns.index("runs")]]
    shown = [c for c in keys if failure.get_column(c).n_unique() > 1] or keys
    conf = f"{100 * risk.confidence:g} %"

    def design(r):
        return _design_text(r, shown, units) or "the one design"

    lines = [
        "## Monte Carlo per design", "",
        f"{failure.height} grid point(s) (`{mc.GRID_COLUMN}`), each one design at its numerical settings "
        "with its samples; dispersed (not design parameters): "
        f"{', '.join(f'`{c}`' for c in mc.dispersed_columns(runs, varied_parameters(runs, meta))) or 'none'}. "
        "A sample fails unless its verdict (section \"Survival verdicts\") is pass: fail, undecided, "
        f"run_failed and no_value all count. p̂ = failures / samples, CI: two-sided {conf} Clopper–Pearson "
        f"(exact binomial); verdict: {risk.describe()}.", "",
    ]
    rows = [[design(r), str(r[mc.GRID_COLUMN]), str(r["runs"]),
             f"{r['failures']} ({r['fail']} / {r['undecided']} / {r['run_failed']} / {r['no_value']})",
             _p(r["p_hat"]), _ci(r["lo"], r["hi"]), f"{r['upper']:.4g}", r["verdict"]]
            for r in failure.iter_rows(named=True)]
    lines.append(_md_table(
        ["design", "grid point", "samples", "failures (fail / undecided / run_failed / no value)", "p̂ failure",
         f"{conf} CI", f"one-sided {conf} upper bound", "verdict"], rows))
    if exceed.height:
        lines += ["", f"Exceedances per design, over its ok samples with a value ({conf} Clopper–Pearson; "
                  "rules as in \"Exceedance probabilities\"):", ""]
        rows = [[design(r), str(r[mc.GRID_COLUMN]), r["quantity"], str(r["exceeded"]), str(r["runs"]),
                 _p(r["p_hat"]), _ci(r["lo"], r["hi"])] for r in exceed.iter_rows(named=True)]
        lines.append(_md_table(["design", "grid point", "quantity", "exceeded", "runs", "p̂", f"{conf} CI"], rows))
    return lines


def accuracy_section(runs: pl.DataFrame, meta: dict) -> list[str]:
    """``index.md``: accuracy targets met, refinements, median relative error estimates."""
    acc = accuracy_summary(runs, meta)
    lines = ["## Accuracy of the rows", ""]
    if acc["accuracy_met"] is None and acc["refinements"] is None and not acc["outputs"]:
        return lines + ["No error estimates in this table (`integrator.error_estimate` and "
                        "`integrator.accuracy` off)."]
    if acc["accuracy_met"] is not None:
        m = acc["accuracy_met"]
        lines.append(f"- accuracy target met (`accuracy_met`): {m['true']} of {acc['rows']} rows "
                     f"(not met: {m['false']}, no value: {m['missing']})")
    if acc["refinements"] is not None:
        r = acc["refinements"]
        lines.append(f"- needed refinements (`refinements` > 0): {r['refined']} of {acc['rows']} rows "
                     f"(none: {r['none']}, no value: {r['missing']}, most step halvings: {r['max']})")
    if acc["outputs"]:
        lines += [
            *([""] if len(lines) > 2 else []),
            "Medians over the ok runs of the per-run ratios: error estimate / |q| (`q_error_est`, "
            "Richardson in the step), mesh error estimate / |q| (`q_mesh_error_est`, Richardson in "
            "the segment length; – where q does not converge in N or the table has none), chaotic "
            "spread / |q| (`q_spread`, periapse replicas) and, per physical "
            "design, (max − min over its numerical settings) / median |q| (discretisation). Where "
            "the spread is much larger than the estimate the quantity is chaotic, not inaccurate.",
            "",
        ]
        rows = []
        for o in acc["outputs"]:
            note = ""
            if o["rel_spread"] is not None and o["rel_error"] is not None and o["rel_spread"] > 10 * o["rel_error"]:
                note = "chaotic (spread ≫ estimate)"
            rows.append([f"`{o['quantity']}`", str(o["estimates"]), _pct(o["rel_error"]),
                         _pct(o["rel_mesh_error"]) if o["rel_mesh_error"] is not None else "–",
                         _pct(o["rel_spread"]),
                         o["rel_discretisation"] if isinstance(o["rel_discretisation"], str)
                         else _pct(o["rel_discretisation"]), note])
        lines.append(_md_table(
            ["quantity", "rows with a value and an estimate", "median error est. / abs(q)",
             "median mesh error est. / abs(q)", "median spread / abs(q)",
             "median discretisation spread / abs(q)", "note"], rows,
        ))
    return lines


def write_index(
    out: Path, directory: Path, runs: pl.DataFrame, meta: dict, written: list[PlotSpec],
    units: dict | None = None,
) -> Path:
    counts = status_counts(runs)
    table = exceedance_table(runs, meta)
    surv = survival(runs, meta)
    varied = varied_parameters(runs, meta)
    title = meta.get("name") or directory.name
    pooled = mc.is_monte_carlo_table(runs) and runs.get_column(mc.GRID_COLUMN).n_unique() > 1
    parts = [
        f"# Campaign report: {title}",
        "",
        f"- campaign directory: `{directory}`",
        f"- runs: {runs.height} (ok: {ok_runs(runs).height})",
        f"- kind: {'Monte Carlo' if is_monte_carlo(meta) else meta.get('kind', 'grid')}",
        f"- varied: {', '.join(f'`{v}`' for v in varied) if varied else 'nothing'}"
        + ("" if "varied" in meta else " (inferred from the data)"),
        f"- strain limit: {strain_limit(meta):g}",
        f"- {surv.describe()}",
        f"- `peak_strain` is the peak over the {WHOLE_RUN_NOTE}: shown in the strain plots, never judged on",
        "",
        "## Runs by status",
        "",
        _md_table(["status", "runs"], [[s, str(n)] for s, n in counts.iter_rows()]),
        "",
        "## Exceedance probabilities" + (" (pooled over all designs)" if pooled else ""),
        "",
        ("**Pooled**: all samples of all grid points together, not a design's probability (per "
         "design: \"Monte Carlo per design\"). " if pooled else "")
        + "Over ok runs with a value; 95 % Wilson score interval. The strain limit is judged on "
        "the survival peak (the longest complete snap-load window, else the in-pass peak); "
        "runs whose window is incomplete are masked and counted under \"masked\".",
        "",
    ]
    if table.height:
        parts.append(
            _md_table(
                ["quantity", "from", "exceeded", "runs", "masked", "p̂", "95 % CI"],
                [
                    [
                        r["quantity"], r["source"].replace(r["column"], f"`{r['column']}`", 1), str(r["exceeded"]), str(r["runs"]), str(r["masked"]),
                        "n/a" if r["p_hat"] is None or math.isnan(r["p_hat"]) else f"{r['p_hat']:.4g}",
                        f"[{r['lo']:.4g}, {r['hi']:.4g}]",
                    ]
                    for r in table.iter_rows(named=True)
                ],
            )
        )
    else:
        parts.append("No exceedance columns in this campaign.")
    parts += ["", *verdict_section(runs, meta, units or {})]
    mc_lines = monte_carlo_section(runs, meta, units or {})
    parts += ["", *mc_lines] if mc_lines else []
    parts += ["", *accuracy_section(runs, meta)]
    parts += ["", "## Figures", ""]
    parts += [f"- [{s.filename}]({s.filename}): {s.caption}" for s in written]
    parts.append("")
    path = out / "index.md"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- driver


def make_report(directory, out=None, quiet: bool = True, max_failure_probability: float | None = None,
                confidence: float | None = None) -> list[Path]:
    """Draw every figure of ``plan_report`` into ``out`` (default ``DIR/plots``)
    and write ``out/index.md``.  Returns the written PNG paths.  ``max_failure_probability``
    and ``confidence`` set the Monte-Carlo rule (``montecarlo.risk_from``: default
    campaign.json's keys, else 0.05 at 95 %)."""
    directory = Path(directory)
    runs = aio.read_runs(directory)
    meta = aio.read_campaign_meta(directory)
    risk = mc.risk_from(meta, max_failure_probability, confidence)  # raises on bad input, before writing
    meta = {**meta, "max_failure_probability": risk.max_failure_probability, "confidence": risk.confidence}
    out = Path(out) if out is not None else directory / "plots"
    out.mkdir(parents=True, exist_ok=True)
    try:
        units = aio.column_units(directory)
    except Exception:  # units are only a fallback for labels
        units = {}
    written: list[PlotSpec] = []
    paths: list[Path] = []
    for spec in plan_report(runs, meta, units):
        path = out / spec.filename
        spec.draw(path)
        written.append(spec)
        paths.append(path)
        if not quiet:
            print(path)
    index = write_index(out, directory, runs, meta, written, units)
    if not quiet:
        print(index)
        print(verdict_summary(runs, meta))
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analysis.report", description="Figures and index.md for an aerotether campaign."
    )
    parser.add_argument("dir", type=Path, help="campaign directory (runs/*.parquet, campaign.json)")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default DIR/plots)")
    parser.add_argument("--quiet", action="store_true", help="do not list the written files")
    parser.add_argument("--max-failure-probability", type=float, default=None,
                        help="Monte Carlo: a design's largest failure probability (default 0.05)")
    parser.add_argument("--confidence", type=float, default=None,
                        help="Monte Carlo: confidence of the one-sided Clopper-Pearson bound (default 0.95)")
    args = parser.parse_args(argv)
    try:
        make_report(args.dir, args.out, quiet=args.quiet,
                    max_failure_probability=args.max_failure_probability, confidence=args.confidence)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
