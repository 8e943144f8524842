"""Query examples shown in the README, in polars and in pandas.

"Lightest design whose survival peak strain stays under ``limit`` at every periapse, at
every numerical setting":

1. the strain judged is the survival peak (``quantities.survival_peak_column``: the
   longest snap-load window ``peak_strain_exit_{W}s``, else ``peak_strain_pass``; never
   the whole-run ``peak_strain``, which is chaotic after the pass), with its error
   estimate ``{peak}_error_est`` when the table has one;
2. each run gets a verdict from ``quantities.classify_runs``: pass when
   ``peak + err < limit``, fail when ``peak − err >= limit``, undecided in between (the
   error bar straddles the limit), ``run_failed`` when its status is not ``ok``;
3. a design is a set of physical parameter values: ``quantities.design_keys`` (periapse,
   length, diameter, masses, …, the varied non-numerical columns, ``sample``) minus the
   columns of ``every`` (default the periapse altitude: the tether must survive every
   periapse of the campaign).  The numerical settings (``segments``, ``rho_b``, ``mode``,
   the step) are never part of it: its runs at different settings are the same design;
4. ``quantities.design_verdict`` over all of a design's runs: it passes only if every run
   (every numerical setting, every value of ``every``) passes; an undecided run makes it
   undecided, so it is never recommended;
5. the passing designs sorted by ``tether_mass_kg``, the first is the answer.

A Monte-Carlo table (``montecarlo.is_monte_carlo_table``) is grouped by grid point instead:
the design is ``montecarlo.design_columns`` (no ``sample``, no dispersed column), a sample
fails unless its verdict is pass, and a grid point passes when the one-sided Clopper–Pearson
upper bound of its failure probability is below ``max_failure_probability`` (default 0.05 at
95 %; ``montecarlo.grid_point_verdict``); a design passes when all its grid points do.  The
answer then adds ``grid_points``, ``failures`` (failing samples) and ``max_failure_upper``, and
its ``discretisation_spread`` is None (samples at different settings are different draws).

Both functions return a dict with the design columns, ``tether_mass_kg``,
``peak_column`` (the survival peak used), ``max_peak_strain`` and ``max_error_est``
(largest over the design's runs; the error estimate is 0.0 when the table has none),
``discretisation_spread`` (largest max − min of the peak over the numerical settings at
one value of ``every``: the discretisation uncertainty, 0.0 when one setting was run),
``numerical_settings`` (``{setting: [values it passed at]}`` for the settings the
campaign varied: what the design was checked at, not part of the answer) and ``runs``;
or ``None`` when no design passes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import montecarlo as mc
from . import quantities as qn

DEFAULT_EVERY = ("periapse_altitude_m",)


def _meta(directory) -> dict:
    path = Path(directory) / "campaign.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _varied(directory) -> list[str] | None:
    listed = _meta(directory).get("varied")
    if listed is None:
        return None
    return list(listed.keys()) if isinstance(listed, dict) else list(listed)


def _plan(columns, varied, every, runs=None) -> tuple[str, list[str], list[str], list[str]]:
    """(peak column, design columns, ``every`` columns present, varied numerical settings);
    for a Monte-Carlo table (``runs`` given) the design columns are
    ``montecarlo.design_columns``: no ``sample``, no dispersed column."""
    cols = list(columns)
    peak = qn.survival_peak_column(cols)
    if peak is None:
        raise KeyError("runs have no survival peak (peak_strain_exit_<W>s or peak_strain_pass)")
    if "tether_mass_kg" not in cols:
        raise KeyError("runs have no tether_mass_kg column")

    class _Cols:  # design_keys only looks at .columns
        columns = cols

    over = [c for c in every if c in cols]
    if runs is not None and mc.is_monte_carlo_table(runs):
        design = [c for c in mc.design_columns(runs, varied) if c not in over]
    else:
        design = [c for c in qn.design_keys(_Cols, varied) if c not in over]
    if not design:
        raise KeyError("runs have no physical design columns")
    settings = [c for c in qn.NUMERICAL_SETTINGS if c in cols]
    return peak, design, over, settings


def _verdicts(value, err, ok, incomplete, limit) -> np.ndarray:
    return qn.classify_runs(value, limit, err=err, ok=ok, incomplete=incomplete).astype(str)


def _plain(v):
    return v.item() if hasattr(v, "item") else v


def lightest_design_polars(directory, limit: float = 0.02, every=DEFAULT_EVERY,
                           max_failure_probability=None, confidence=None) -> dict | None:
    """The lightest passing design of a campaign directory, in polars (module docstring);
    ``max_failure_probability`` / ``confidence`` set the Monte-Carlo rule (default
    campaign.json's keys, else 0.05 at 95 %)."""
    import polars as pl

    from .io import read_runs

    runs = qn.nan_to_null(read_runs(directory))
    risk = mc.risk_from(_meta(directory), max_failure_probability, confidence)
    varied = _varied(directory)
    peak, design, over, settings = _plan(runs.columns, varied, every, runs)
    err_col = qn.error_column(peak)
    w = qn.window_of(peak)
    flag = qn.window_complete(w) if w is not None else None
    n = runs.height
    value = runs.get_column(peak).cast(pl.Float64).fill_null(np.nan).to_numpy()
    err = (runs.get_column(err_col).cast(pl.Float64).fill_null(0.0).to_numpy()
           if err_col in runs.columns else np.zeros(n))
    ok = ((runs.get_column("status").cast(pl.Utf8) == "ok").fill_null(False).to_numpy()
          if "status" in runs.columns else np.ones(n, bool))
    incomplete = (runs.get_column(flag).cast(pl.Boolean).eq(False).fill_null(False).to_numpy()
                  if flag in runs.columns else np.zeros(n, bool))
    runs = runs.with_columns(
        pl.Series("_verdict", _verdicts(value, err, ok, incomplete, limit)),
        pl.Series("_peak", value).fill_nan(None),
        pl.Series("_err", np.abs(err)),
    )
    monte_carlo = mc.is_monte_carlo_table(runs)
    if monte_carlo:  # a design is judged on its grid points' failure probability, never a sample
        samples = runs.get_column("_verdict").to_numpy()
        grid = mc.grid_point_table(runs, samples, risk, varied).select(mc.GRID_COLUMN, "upper")
        runs = runs.with_columns(
            pl.Series("_sample_verdict", samples),
            pl.Series("_verdict", mc.run_grid_verdicts(runs, samples, risk, varied).astype(str)),
        ).join(grid.rename({"upper": "_upper"}), on=mc.GRID_COLUMN, how="left")
    varied_settings = [s for s in settings if runs.get_column(s).drop_nulls().n_unique() > 1]
    # discretisation spread: max - min over the numerical settings at one value of `every`
    spread = (
        runs.group_by([*design, *over])
        .agg((pl.col("_peak").max() - pl.col("_peak").min()).alias("_s"))
        .group_by(design)
        .agg(pl.col("_s").max().fill_null(0.0).alias("discretisation_spread"))
    )
    per_design = (
        runs.group_by(design)
        .agg(
            pl.col("_verdict"),
            pl.col("tether_mass_kg").max(),
            pl.col("_peak").max().alias("max_peak_strain"),
            pl.col("_err").max().alias("max_error_est"),
            *[pl.col(s).unique().sort().alias(f"_{s}") for s in varied_settings],
            pl.len().alias("runs"),
            *([pl.col(mc.GRID_COLUMN).n_unique().alias("grid_points"),
               (pl.col("_sample_verdict") != "pass").sum().alias("failures"),
               pl.col("_upper").max().alias("max_failure_upper")] if monte_carlo else []),
        )
        .join(spread, on=design, nulls_equal=True)
    )
    if monte_carlo:  # samples at different settings are different draws: no discretisation spread
        per_design = per_design.with_columns(pl.lit(None, pl.Float64).alias("discretisation_spread"))
    verdicts = [qn.design_verdict(v) for v in per_design.get_column("_verdict").to_list()]
    best = (
        per_design.with_columns(pl.Series("_design_verdict", verdicts))
        .filter(pl.col("_design_verdict") == "pass")
        .sort(["tether_mass_kg", *design])
        .head(1)
    )
    if best.height == 0:
        return None
    row = best.row(0, named=True)
    out = {k: row[k] for k in [*design, "tether_mass_kg"]}
    out["peak_column"] = peak
    for k in ("max_peak_strain", "max_error_est", "discretisation_spread"):
        out[k] = row[k]
    out["numerical_settings"] = {s: list(row[f"_{s}"]) for s in varied_settings}
    out["runs"] = row["runs"]
    if monte_carlo:
        for k in ("grid_points", "failures", "max_failure_upper"):
            out[k] = row[k]
    return out


def lightest_design_pandas(directory, limit: float = 0.02, every=DEFAULT_EVERY,
                           max_failure_probability=None, confidence=None) -> dict | None:
    """``lightest_design_polars`` in pandas: the same rule and the same answer."""
    import pandas as pd

    files = sorted((Path(directory) / "runs").glob("*.parquet"))
    runs = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    risk = mc.risk_from(_meta(directory), max_failure_probability, confidence)
    peak, design, over, settings = _plan(runs.columns, _varied(directory), every, runs)
    err_col = qn.error_column(peak)
    w = qn.window_of(peak)
    flag = qn.window_complete(w) if w is not None else None
    n = len(runs)
    value = pd.to_numeric(runs[peak], errors="coerce").to_numpy(dtype=float, na_value=np.nan)
    err = (pd.to_numeric(runs[err_col], errors="coerce").fillna(0.0).to_numpy(dtype=float)
           if err_col in runs.columns else np.zeros(n))
    ok = (runs["status"].astype(str) == "ok").to_numpy() if "status" in runs.columns else np.ones(n, bool)
    incomplete = ((runs[flag] == False).fillna(False).to_numpy(dtype=bool)  # noqa: E712
                  if flag in runs.columns else np.zeros(n, bool))
    runs["_verdict"] = _verdicts(value, err, ok, incomplete, limit)
    runs["_peak"] = value
    runs["_err"] = np.abs(err)
    monte_carlo = mc.is_monte_carlo_table(runs)
    if monte_carlo:  # per grid point: failing samples of samples, then the Monte-Carlo verdict
        counts = runs.groupby(mc.GRID_COLUMN)["_verdict"].agg(
            failures=lambda v: int((v != "pass").sum()), samples="size")
        by_grid = {g: mc.grid_point_verdict(r.failures, r.samples, risk) for g, r in counts.iterrows()}
        runs["_sample_failed"] = (runs["_verdict"] != "pass").astype(int)
        runs["_verdict"] = runs[mc.GRID_COLUMN].map(lambda g: by_grid[g]["verdict"])
        runs["_upper"] = runs[mc.GRID_COLUMN].map(lambda g: by_grid[g]["upper"])
    varied_settings = [s for s in settings if runs[s].dropna().nunique() > 1]
    spread = (
        runs.groupby([*design, *over], dropna=False)["_peak"].agg(lambda s: s.max() - s.min())
        .groupby(level=list(range(len(design))), dropna=False).max().fillna(0.0)
        .rename("discretisation_spread")
    )
    per_design = runs.groupby(design, dropna=False).agg(
        verdict=("_verdict", lambda v: qn.design_verdict(list(v))),
        tether_mass_kg=("tether_mass_kg", "max"),
        max_peak_strain=("_peak", "max"),
        max_error_est=("_err", "max"),
        runs=("_verdict", "size"),
        **{f"_{s}": (s, lambda v: sorted(_plain(x) for x in v.dropna().unique())) for s in varied_settings},
        **({"grid_points": (mc.GRID_COLUMN, "nunique"), "failures": ("_sample_failed", "sum"),
            "max_failure_upper": ("_upper", "max")} if monte_carlo else {}),
    )
    per_design = per_design.join(spread)
    if monte_carlo:  # as in the polars version: not applicable
        per_design["discretisation_spread"] = None
    keep = per_design[per_design["verdict"] == "pass"].reset_index()
    if keep.empty:
        return None
    row = keep.sort_values(["tether_mass_kg", *design]).iloc[0]
    out = {k: _plain(row[k]) for k in [*design, "tether_mass_kg"]}
    out["peak_column"] = peak
    for k in ("max_peak_strain", "max_error_est", "discretisation_spread"):
        out[k] = _plain(row[k])
    out["numerical_settings"] = {s: list(row[f"_{s}"]) for s in varied_settings}
    out["runs"] = _plain(row["runs"])
    if monte_carlo:
        for k in ("grid_points", "failures", "max_failure_upper"):
            out[k] = _plain(row[k])
    return out


__all__ = ["DEFAULT_EVERY", "lightest_design_pandas", "lightest_design_polars"]
