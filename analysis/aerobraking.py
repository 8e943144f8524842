"""Multi-pass aerobraking campaigns (issue 31): the passes of every run and what the campaign
is worth.

Usage::

    python -m analysis.aerobraking DIR [--quiet]

Reads a campaign of ``[aerobraking]`` runs (``DIR/runs/*.parquet``, one row per run with the
campaign's totals, and ``DIR/passes/*.parquet``, one row per pass; a directory of
``aerotether run`` with ``summary.parquet`` and ``passes.parquet`` works too) and writes

    ``DIR/plots/aerobraking_apsides.png``   apoapse and periapse altitude of the centre of mass
                                            against pass number, one line per run
    ``DIR/plots/aerobraking_corridor.png``  each pass's corridor value against pass number,
                                            with the band (``aerobraking_corridor_low`` /
                                            ``_high`` of the runs table, when present); where
                                            the runs have different bands (a material zip),
                                            each pass's position in its own run's band,
                                            (q - low)/(high - low), the band being 0..1
    ``DIR/plots/aerobraking_benefit.png``   the campaign mass benefit against the tether mass,
                                            coloured by the campaign's days, marked by how it
                                            ended
    ``DIR/aerobraking.parquet``            one row per run: its parameters, ``passes``,
                                            ``aerobraking_end``, days, drag and manoeuvre
                                            delta-v, propellant saved, campaign mass benefit,
                                            corridor hit rate and the spread of the lowest
                                            altitude, and ``pass_rows`` (its rows in passes/,
                                            which equals ``passes``)

Columns used: those named above, ``pass``, ``apoapse_after_m``, ``periapse_after_m``,
``corridor_value``, ``tether_mass_kg``.  Null and NaN are both missing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl

from . import io as aio
from ._plotting import plt, save

RUN_COLUMNS = [
    "passes",
    "aerobraking_end",
    "aerobraking_end_detail",
    "aerobraking_days",
    "drag_delta_v_m_per_s",
    "manoeuvre_delta_v_m_per_s",
    "final_raise_delta_v_m_per_s",
    "propellant_saved_kg",
    "campaign_mass_benefit_kg",
    "tether_mass_kg",
    "peak_strain_pass",
    "peak_tether_temperature_k",
    "corridor_hit_rate",
    "walk_in_passes",
    "min_probe_altitude_spread_m",
]

END_MARKERS = {"target_reached": "o", "max_passes": "s", "max_days": "D", "tether_failed": "x",
               "overshot": "v", "failed": "+"}


def read_passes(directory) -> pl.DataFrame:
    """The passes of a campaign directory (``passes/*.parquet``) or of one run
    (``passes.parquet``, run_id 0)."""
    d = Path(directory)
    files = sorted((d / "passes").glob("*.parquet")) or sorted(d.glob("passes.parquet"))
    if not files:
        raise FileNotFoundError(f"{d}: no passes/*.parquet nor passes.parquet (not a multi-pass run)")
    return pl.concat([pl.read_parquet(f) for f in files], how="vertical")


def read_runs(directory) -> pl.DataFrame:
    """The run rows: ``runs/*.parquet`` (``analysis.io.read_runs``), or one run's
    ``summary.parquet`` with run_id 0."""
    d = Path(directory)
    if (d / "runs").is_dir():
        return aio.read_runs(d)
    return pl.read_parquet(d / "summary.parquet").with_columns(pl.lit(0, pl.UInt64).alias("run_id"))


def per_run(runs: pl.DataFrame, passes: pl.DataFrame) -> pl.DataFrame:
    """One row per run: the parameter columns the table has before ``status``, the campaign
    totals and ``pass_rows``, the run's rows in the passes table."""
    if "passes" not in runs.columns:
        raise ValueError("the runs table has no `passes` column: not an [aerobraking] campaign")
    status = runs.columns.index("status") if "status" in runs.columns else 1
    params = ["run_id"] + [c for c in runs.columns[:status] if c not in ("run_id", "grid_index", "sample")]
    keep = params + [c for c in RUN_COLUMNS if c in runs.columns and c not in params]
    counts = passes.group_by("run_id").agg(pl.len().cast(pl.UInt64).alias("pass_rows"))
    out = runs.select(keep).join(counts, on="run_id", how="left")
    return out.with_columns(pl.col("pass_rows").fill_null(0)).sort("run_id")


def draw_apsides(passes: pl.DataFrame):
    """Apoapse and periapse altitude [km] after each pass against pass number."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for (run_id,), p in passes.sort("pass").group_by(["run_id"], maintain_order=True):
        k = p.get_column("pass").to_numpy()
        top.plot(k, p.get_column("apoapse_after_m").to_numpy() / 1e3, lw=1, label=f"run {run_id}")
        bottom.plot(k, p.get_column("periapse_after_m").to_numpy() / 1e3, lw=1)
    top.set_ylabel("apoapse altitude after the pass [km]")
    bottom.set_ylabel("periapse altitude after the pass [km]")
    bottom.set_xlabel("pass")
    top.set_title("centre of mass's osculating apsides, pass by pass")
    if passes.get_column("run_id").n_unique() <= 12:
        top.legend(fontsize=7, ncol=2)
    return fig


def draw_corridor(passes: pl.DataFrame, low: float | None, high: float | None):
    """Each pass's corridor value against pass number, the band shaded."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for (run_id,), p in passes.sort("pass").group_by(["run_id"], maintain_order=True):
        ax.plot(p.get_column("pass").to_numpy(), p.get_column("corridor_value").to_numpy(),
                marker=".", lw=0.8, label=f"run {run_id}")
    if low is not None and high is not None:
        ax.axhspan(low, high, color="tab:green", alpha=0.15, label="corridor")
        ax.axhline(low, color="tab:green", lw=0.8)
        ax.axhline(high, color="tab:green", lw=0.8)
    ax.set_xlabel("pass")
    ax.set_ylabel("corridor quantity of the pass")
    ax.set_title("per-pass corridor quantity against its band")
    return fig


def band_position(runs: pl.DataFrame, passes: pl.DataFrame) -> pl.DataFrame:
    """The passes with ``band_position``: the corridor value's place in its own run's band,
    ``(q - low) / (high - low)`` (0 at the low end, 1 at the high end)."""
    bands = runs.select(["run_id", "aerobraking_corridor_low", "aerobraking_corridor_high"])
    low, high = pl.col("aerobraking_corridor_low"), pl.col("aerobraking_corridor_high")
    return passes.join(bands, on="run_id", how="left").with_columns(
        ((pl.col("corridor_value") - low) / (high - low)).alias("band_position"))


def draw_corridor_relative(passes: pl.DataFrame):
    """Each pass's position in its own run's band against pass number, the band 0..1 shaded."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for (run_id,), p in passes.sort("pass").group_by(["run_id"], maintain_order=True):
        ax.plot(p.get_column("pass").to_numpy(), p.get_column("band_position").to_numpy(),
                marker=".", lw=0.8, label=f"run {run_id}")
    ax.axhspan(0.0, 1.0, color="tab:green", alpha=0.15, label="corridor")
    ax.axhline(0.0, color="tab:green", lw=0.8)
    ax.axhline(1.0, color="tab:green", lw=0.8)
    ax.set_xlabel("pass")
    ax.set_ylabel("(q - low) / (high - low) of its run's band")
    ax.set_title("per-pass corridor quantity in its band (runs with different bands)")
    return fig


def draw_benefit(summary: pl.DataFrame):
    """Campaign mass benefit [kg] against tether mass [kg], colour = days, marker = end."""
    fig, ax = plt.subplots(figsize=(7, 4.8))
    s = summary.filter(pl.col("campaign_mass_benefit_kg").is_not_null()
                       & pl.col("campaign_mass_benefit_kg").is_not_nan())
    vmax = max(s.get_column("aerobraking_days").max() or 1.0, 1e-9) if len(s) else 1.0
    mappable = None
    for end, marker in END_MARKERS.items():
        e = s.filter(pl.col("aerobraking_end") == end)
        if len(e):
            mappable = ax.scatter(e.get_column("tether_mass_kg").to_numpy(),
                                  e.get_column("campaign_mass_benefit_kg").to_numpy(),
                                  c=e.get_column("aerobraking_days").to_numpy(), cmap="viridis",
                                  vmin=0.0, vmax=vmax, marker=marker, label=end)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("tether mass [kg]")
    ax.set_ylabel("campaign mass benefit [kg]")
    ax.set_title("propellant saved over the campaign less the tether (and deployer)")
    if mappable is not None:
        fig.colorbar(mappable, ax=ax, label="campaign [days]")
        ax.legend(fontsize=8)
    return fig


def _band(runs: pl.DataFrame) -> tuple[float | None, float | None]:
    """The corridor band when the runs table has one value of each end."""
    out = []
    for c in ("aerobraking_corridor_low", "aerobraking_corridor_high"):
        vals = runs.get_column(c).unique().to_list() if c in runs.columns else []
        out.append(float(vals[0]) if len(vals) == 1 else None)
    return out[0], out[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.aerobraking", description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    d = Path(a.dir)
    try:
        runs, passes = read_runs(d), read_passes(d)
        summary = per_run(runs, passes)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    plots = d / "plots"
    plots.mkdir(exist_ok=True)
    save(draw_apsides(passes), plots / "aerobraking_apsides.png")
    low, high = _band(runs)
    banded = all(c in runs.columns for c in ("aerobraking_corridor_low", "aerobraking_corridor_high"))
    if low is None and high is None and banded:
        corridor = draw_corridor_relative(band_position(runs, passes))
    else:
        corridor = draw_corridor(passes, low, high)
    save(corridor, plots / "aerobraking_corridor.png")
    save(draw_benefit(summary), plots / "aerobraking_benefit.png")
    summary.write_parquet(d / "aerobraking.parquet")
    if not a.quiet:
        with pl.Config(tbl_rows=40, tbl_cols=12, tbl_width_chars=160):
            print(summary.select([c for c in ["run_id", "passes", "aerobraking_end", "aerobraking_days",
                                              "propellant_saved_kg", "campaign_mass_benefit_kg",
                                              "corridor_hit_rate"] if c in summary.columns]))
        print(f"wrote {plots}/aerobraking_{{apsides,corridor,benefit}}.png and {d / 'aerobraking.parquet'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
