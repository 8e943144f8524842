"""Monte-Carlo answers per design: samples are grouped by grid point, never treated as designs.

No command of its own; ``analysis.report``, ``analysis.examples`` and ``analysis.pareto`` use
it so that the three apply one rule.

A Monte-Carlo table (``is_monte_carlo_table``) has a ``grid_index`` and a ``sample`` column and
at least one grid point with more than one sample, as ``aerotether campaign`` writes a spec
with ``[monte_carlo]``.  Then:

- a **grid point** is one ``grid_index``: its design parameters are the columns of
  ``quantities.design_keys`` that are constant over the grid point's samples
  (``design_columns``); a column that varies within a grid point is *dispersed*
  (``dispersed_columns``: periapse offset, density scale, probe mass, …) and is never a
  design parameter, nor is ``sample``.  Numerical settings (``segments``, ``rho_b``, …)
  constant within a grid point stay settings, as in a grid table;
- a **sample fails** when its run verdict (``quantities.survival_verdicts`` against the
  caller's limit) is anything but ``pass``: ``fail``, ``undecided`` (its error bar
  straddles the limit: survival not shown), ``run_failed`` (status not ok: surface
  impact, divergence, …) or ``no_value``.  This counts a numerical failure as a failure,
  the conservative reading, as ``aerotether size`` does;
- with k failures of n samples the grid point's failure probability is p̂ = k/n with its
  two-sided Clopper–Pearson interval at ``confidence`` (``stats.clopper_pearson_interval``)
  and its one-sided Clopper–Pearson upper bound p_u at ``confidence``
  (``stats.clopper_pearson_upper``).  **Rule**: the grid point *passes* when
  p_u < ``max_failure_probability``, *fails* when the one-sided lower bound p_l at
  ``confidence`` is ≥ ``max_failure_probability`` (the risk is shown to be too high), and is
  *undecided* in between (more samples would decide).  Defaults: 0.05 at 95 %, the rule of
  ``aerotether size``'s chance constraint (docs/sizing.md); zero failures then need
  n ≥ 59 samples to pass;
- a **design** (physical parameters, no settings) passes only if every one of its grid points
  passes (``quantities.design_verdict`` over the grid points' verdicts), so a single passing
  sample never makes a design pass.

Caveat: the interval covers the sampling error of the Monte Carlo only, under the modelled
dispersions; not the discretisation error of each run (that is in the run verdicts' error bars)
nor dispersions that were not modelled.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import polars as pl

from . import quantities as qn
from .stats import clopper_pearson_interval, clopper_pearson_lower, clopper_pearson_upper

GRID_COLUMN = "grid_index"
DEFAULT_MAX_FAILURE_PROBABILITY = 0.05
DEFAULT_CONFIDENCE = 0.95


@dataclass(frozen=True)
class Risk:
    """The pass rule of a Monte-Carlo grid point: one-sided Clopper–Pearson upper bound of the
    failure probability at ``confidence`` below ``max_failure_probability``."""

    max_failure_probability: float = DEFAULT_MAX_FAILURE_PROBABILITY
    confidence: float = DEFAULT_CONFIDENCE

    def __post_init__(self):
        for name in ("max_failure_probability", "confidence"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < float(v) < 1.0):
                raise ValueError(f"{name} must be a number in (0, 1), got {v!r}")

    def describe(self) -> str:
        """The rule in one sentence, for ``index.md`` and the console."""
        return (
            f"a grid point passes when the one-sided {100 * self.confidence:g} % Clopper–Pearson upper "
            f"bound of its failure probability is below {self.max_failure_probability:g}, fails when the "
            f"one-sided lower bound is at or above it, else is undecided; zero failures pass from "
            f"n ≥ {self.samples_needed()} samples"
        )

    def samples_needed(self) -> int:
        """Smallest n at which zero failures pass: 1 − (1 − c)^(1/n) < risk."""
        n = math.ceil(math.log(1.0 - self.confidence) / math.log(1.0 - self.max_failure_probability))
        while clopper_pearson_upper(0, n, self.confidence) >= self.max_failure_probability:
            n += 1
        while n > 1 and clopper_pearson_upper(0, n - 1, self.confidence) < self.max_failure_probability:
            n -= 1
        return n


def risk_from(meta: dict | None = None, max_failure_probability=None, confidence=None) -> Risk:
    """The ``Risk`` of a campaign: the arguments when given, else campaign.json
    ``max_failure_probability`` / ``confidence`` when present, else the defaults (0.05, 0.95).
    Raises ValueError naming the key for a value outside (0, 1)."""
    meta = meta or {}
    p = max_failure_probability if max_failure_probability is not None else meta.get(
        "max_failure_probability", DEFAULT_MAX_FAILURE_PROBABILITY)
    c = confidence if confidence is not None else meta.get("confidence", DEFAULT_CONFIDENCE)
    try:
        p, c = float(p), float(c)
    except (TypeError, ValueError) as e:
        raise ValueError(f"max_failure_probability and confidence must be numbers, got {p!r}, {c!r}") from e
    return Risk(p, c)


def is_monte_carlo_table(df) -> bool:
    """True when the table has ``grid_index`` and ``sample`` and some grid point has more than
    one sample (works on polars and pandas frames)."""
    cols = list(df.columns)
    if GRID_COLUMN not in cols or qn.SAMPLE_COLUMN not in cols:
        return False
    if isinstance(df, pl.DataFrame):
        if df.height == 0:
            return False
        return int(df.group_by(GRID_COLUMN).agg(pl.len().alias("n")).get_column("n").max()) > 1
    return bool(len(df)) and int(df.groupby(GRID_COLUMN, dropna=False).size().max()) > 1


def _constant_within_grid_points(df, candidates: Iterable[str]) -> list[str]:
    cands = [c for c in candidates if c in df.columns and c != GRID_COLUMN]
    if not cands:
        return []
    if isinstance(df, pl.DataFrame):
        counts = df.group_by(GRID_COLUMN).agg([pl.col(c).n_unique().alias(c) for c in cands])
        return [c for c in cands if int(counts.get_column(c).max()) <= 1]
    counts = df.groupby(GRID_COLUMN, dropna=False)[cands].nunique(dropna=False)
    return [c for c in cands if int(counts[c].max()) <= 1]


def design_columns(df, varied: Iterable[str] | None = None) -> list[str]:
    """Design parameters of the grid points: ``quantities.design_keys`` without ``sample``,
    restricted to the columns constant within every grid point (the dispersed ones vary)."""
    keys = [c for c in qn.design_keys(df, varied) if c != qn.SAMPLE_COLUMN]
    return _constant_within_grid_points(df, keys)


def dispersed_columns(df, varied: Iterable[str] | None = None) -> list[str]:
    """Columns of ``design_keys`` (and ``varied``) that vary within some grid point."""
    keys = [c for c in qn.design_keys(df, varied) if c != qn.SAMPLE_COLUMN]
    keys += [c for c in (varied or ()) if c in df.columns and c not in keys and c != qn.SAMPLE_COLUMN]
    constant = set(_constant_within_grid_points(df, keys))
    return [c for c in keys if c not in constant]


def setting_columns(df) -> list[str]:
    """Numerical settings that vary over the table and are constant within each grid point."""
    return _constant_within_grid_points(df, qn.varied_settings(df) if isinstance(df, pl.DataFrame)
                                        else [c for c in qn.NUMERICAL_SETTINGS
                                              if c in df.columns and df[c].nunique() > 1])


def grid_point_verdict(failures: int, samples: int, risk: Risk) -> dict:
    """The failure probability of one grid point (module docstring): ``failures``, ``samples``,
    ``p_hat`` (None when n = 0), ``lo``/``hi`` (two-sided Clopper–Pearson at
    ``risk.confidence``), ``upper``/``lower`` (one-sided bounds at ``risk.confidence``) and
    ``verdict`` (pass / undecided / fail)."""
    k, n = int(failures), int(samples)
    lo, hi = clopper_pearson_interval(k, n, risk.confidence)
    upper = clopper_pearson_upper(k, n, risk.confidence)
    lower = clopper_pearson_lower(k, n, risk.confidence)
    if upper < risk.max_failure_probability:
        verdict = "pass"
    elif lower >= risk.max_failure_probability:
        verdict = "fail"
    else:
        verdict = "undecided"
    return {"failures": k, "samples": n, "p_hat": k / n if n else None, "lo": lo, "hi": hi,
            "upper": upper, "lower": lower, "verdict": verdict}


def grid_point_table(runs: pl.DataFrame, verdicts, risk: Risk, varied: Iterable[str] | None = None) -> pl.DataFrame:
    """One row per grid point of a Monte-Carlo table: ``grid_index``, its design columns and
    settings (``design_columns``, ``setting_columns``), the sample counts by run verdict
    (``pass``, ``fail``, ``undecided``, ``run_failed``, ``no_value``), and the columns of
    ``grid_point_verdict``.  ``verdicts`` holds one run verdict per row of ``runs``."""
    keys = design_columns(runs, varied)
    settings = [c for c in setting_columns(runs) if c not in keys]
    df = runs.select([GRID_COLUMN, *keys, *settings]).with_columns(
        pl.Series("__v", np.asarray(verdicts).astype(str), dtype=pl.Utf8))
    agg = df.group_by(GRID_COLUMN, maintain_order=True).agg(
        *[pl.col(c).first() for c in (*keys, *settings)],
        pl.len().cast(pl.Int64).alias("runs"),
        *[(pl.col("__v") == v).sum().cast(pl.Int64).alias(v) for v in qn.RUN_VERDICTS],
    ).sort(GRID_COLUMN)
    rows = [grid_point_verdict(r["runs"] - r["pass"], r["runs"], risk) for r in agg.iter_rows(named=True)]
    stats = pl.DataFrame(rows, schema={
        "failures": pl.Int64, "samples": pl.Int64, "p_hat": pl.Float64, "lo": pl.Float64, "hi": pl.Float64,
        "upper": pl.Float64, "lower": pl.Float64, "verdict": pl.Utf8})
    return pl.concat([agg, stats.drop("samples")], how="horizontal")


def run_grid_verdicts(runs: pl.DataFrame, verdicts, risk: Risk, varied=None) -> np.ndarray:
    """For every run of a Monte-Carlo table, the verdict of its grid point
    (``grid_point_table``): what a design's verdict is aggregated from instead of its samples'."""
    table = grid_point_table(runs, verdicts, risk, varied).select(GRID_COLUMN, pl.col("verdict").alias("__g"))
    joined = runs.select(GRID_COLUMN).with_row_index("__i").join(table, on=GRID_COLUMN, how="left")
    return joined.sort("__i").get_column("__g").to_numpy().astype(object)


def exceedance_by_grid_point(runs: pl.DataFrame, flags: dict[str, pl.Expr], confidence: float = DEFAULT_CONFIDENCE,
                             varied=None) -> pl.DataFrame:
    """Per grid point and per quantity: ``exceeded`` of ``runs`` (rows where the boolean
    expression is not null), ``p_hat`` and the two-sided Clopper–Pearson interval ``lo``,
    ``hi`` at ``confidence``.  ``flags`` maps a quantity name to a boolean expression (null:
    not counted, e.g. a run not ok or a masked window)."""
    keys = design_columns(runs, varied)
    settings = [c for c in setting_columns(runs) if c not in keys]
    out = []
    for name, expr in flags.items():
        agg = (runs.with_columns(expr.alias("__f"))
               .group_by(GRID_COLUMN, maintain_order=True)
               .agg(*[pl.col(c).first() for c in (*keys, *settings)],
                    pl.col("__f").drop_nulls().sum().cast(pl.Int64).alias("exceeded"),
                    pl.col("__f").drop_nulls().len().cast(pl.Int64).alias("runs"))
               .sort(GRID_COLUMN))
        for r in agg.iter_rows(named=True):
            lo, hi = clopper_pearson_interval(r["exceeded"], r["runs"], confidence)
            out.append({**r, "quantity": name, "p_hat": r["exceeded"] / r["runs"] if r["runs"] else None,
                        "lo": lo, "hi": hi})
    schema = {GRID_COLUMN: runs.schema[GRID_COLUMN], **{c: runs.schema[c] for c in (*keys, *settings)},
              "exceeded": pl.Int64, "runs": pl.Int64, "quantity": pl.Utf8, "p_hat": pl.Float64,
              "lo": pl.Float64, "hi": pl.Float64}
    return pl.DataFrame(out, schema=schema)


__all__ = [
    "DEFAULT_CONFIDENCE",
    "DEFAULT_MAX_FAILURE_PROBABILITY",
    "GRID_COLUMN",
    "Risk",
    "design_columns",
    "dispersed_columns",
    "exceedance_by_grid_point",
    "grid_point_table",
    "grid_point_verdict",
    "is_monte_carlo_table",
    "risk_from",
    "run_grid_verdicts",
    "setting_columns",
]
