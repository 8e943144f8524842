"""Query examples shown in the README, in polars and in pandas.

"Lightest design whose peak strain stays under ``limit`` at every periapse":
group the runs by the design columns (``tether_length_m``,
``tether_diameter_m``, ``segments``), keep designs whose largest
``peak_strain`` over all runs (all periapse altitudes and whatever else
varied) is below ``limit`` and whose runs all have ``status == "ok"``, sort by
``tether_mass_kg`` and take the first.

Both functions return a dict ``{tether_length_m, tether_diameter_m, segments,
tether_mass_kg, max_peak_strain, runs}`` (design columns missing from the
campaign are left out), or ``None`` when no design qualifies.
"""

from __future__ import annotations

from pathlib import Path

DESIGN_COLUMNS = ("tether_length_m", "tether_diameter_m", "segments")


def _design_columns(columns) -> list[str]:
    cols = [c for c in DESIGN_COLUMNS if c in columns]
    if not cols:
        raise KeyError(f"runs have none of the design columns {DESIGN_COLUMNS}")
    for needed in ("peak_strain", "tether_mass_kg", "status"):
        if needed not in columns:
            raise KeyError(f"runs have no {needed} column")
    return cols


def lightest_design_polars(directory, limit: float = 0.02) -> dict | None:
    import polars as pl

    from .io import read_runs

    runs = read_runs(directory)
    design = _design_columns(runs.columns)
    best = (
        runs.group_by(design)
        .agg(
            pl.col("peak_strain").max().alias("max_peak_strain"),
            (pl.col("status") == "ok").all().alias("all_ok"),
            pl.col("tether_mass_kg").max().alias("tether_mass_kg"),
            pl.len().alias("runs"),
        )
        .filter(pl.col("all_ok") & (pl.col("max_peak_strain") < limit))
        .sort(["tether_mass_kg", *design])
        .head(1)
    )
    if best.height == 0:
        return None
    row = best.row(0, named=True)
    return {k: row[k] for k in [*design, "tether_mass_kg", "max_peak_strain", "runs"]}


def lightest_design_pandas(directory, limit: float = 0.02) -> dict | None:
    import pandas as pd

    files = sorted((Path(directory) / "runs").glob("*.parquet"))
    runs = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    design = _design_columns(runs.columns)
    runs["ok"] = runs["status"].astype(str) == "ok"
    per_design = runs.groupby(design, as_index=False, dropna=False).agg(
        max_peak_strain=("peak_strain", "max"),
        all_ok=("ok", "all"),
        tether_mass_kg=("tether_mass_kg", "max"),
        runs=("status", "size"),
    )
    keep = per_design[per_design["all_ok"] & (per_design["max_peak_strain"] < limit)]
    if keep.empty:
        return None
    row = keep.sort_values(["tether_mass_kg", *design]).iloc[0]
    out = {k: row[k] for k in [*design, "tether_mass_kg", "max_peak_strain", "runs"]}
    # numpy scalars -> plain Python numbers, so results compare equal to the polars ones
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in out.items()}


__all__ = ["DESIGN_COLUMNS", "lightest_design_pandas", "lightest_design_polars"]
