"""Stable/unstable map of the stepper over Ω = ω_max·Δt × ρ_b.

Usage::

    python -m analysis.stability DIR [--quiet]

Reads the campaign runs ``DIR/runs/*.parquet`` (see ``analysis.io.read_runs``)
with columns

    ``omega_dt_exact`` (float64, Ω = ω_exact·dt with the true highest axial
    frequency of the taut chain; older tables without it fall back to
    ``omega_dt``, the Gershgorin bound), ``rho_b`` (float64),
    ``mode`` (utf8: ``one-pass`` | ``converged`` | ``implicit``), ``status`` (utf8)

and, when present, ``energy_growth_max`` and ``step_retries`` (reported per
cell as ``energy_growth_max`` over the ok runs and ``step_retries`` summed).
The map's Ω is always written to the column ``omega_dt`` of the output, with
``omega_source`` naming the input column it came from.

and writes

    ``DIR/stability.parquet``  one row per (mode, omega_dt, rho_b): ``runs``,
                               ``ok_runs``, ``stable_fraction``, ``stable``
                               (every run ok), and the theoretical limits
                               ``omega_s``, ``omega_b``, ``omega_iter`` at that ρ_b
    ``DIR/stability.png``      one panel per mode: stable (status ok) / unstable
                               points with the curves Ω_s(ρ), Ω_b(ρ), Ω_iter(ρ)
                               from ``analysis.theory``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import polars as pl

from . import io as aio
from . import theory
from ._plotting import plt, save

MODE_ORDER = ("one-pass", "converged", "implicit")
REQUIRED = ("rho_b", "mode", "status")
OMEGA_COLUMNS = ("omega_dt_exact", "omega_dt")
_ROUND = 12  # decimals used to merge grid coordinates that differ by float noise


def aggregate_stability(runs: pl.DataFrame) -> pl.DataFrame:
    """Aggregate runs to one row per (mode, omega_dt, rho_b)."""
    omega_col = next((c for c in OMEGA_COLUMNS if c in runs.columns), None)
    missing = [c for c in REQUIRED if c not in runs.columns] + ([] if omega_col else ["omega_dt_exact"])
    if missing:
        raise KeyError(f"stability map needs columns {missing}")
    ok = (pl.col("status").cast(pl.Utf8) == "ok").fill_null(False)
    growth = (pl.col("energy_growth_max").cast(pl.Float64) if "energy_growth_max" in runs.columns
              else pl.lit(float("nan")))
    retries = (pl.col("step_retries").cast(pl.Int64) if "step_retries" in runs.columns else pl.lit(0))
    df = runs.select(
        pl.col("mode").cast(pl.Utf8),
        pl.col(omega_col).cast(pl.Float64).round(_ROUND).alias("omega_dt"),
        pl.col("rho_b").cast(pl.Float64).round(_ROUND),
        ok.alias("_ok"),
        pl.when(ok).then(growth).otherwise(None).alias("_growth"),
        retries.alias("_retries"),
    ).filter(pl.col("omega_dt").is_not_null() & pl.col("rho_b").is_not_null())
    agg = (
        df.group_by(["mode", "omega_dt", "rho_b"])
        .agg(pl.len().cast(pl.Int64).alias("runs"), pl.col("_ok").sum().cast(pl.Int64).alias("ok_runs"),
             pl.col("_growth").max().alias("energy_growth_max"),
             pl.col("_retries").sum().cast(pl.Int64).alias("step_retries"))
        .with_columns((pl.col("ok_runs") / pl.col("runs")).alias("stable_fraction"))
        .with_columns((pl.col("ok_runs") == pl.col("runs")).alias("stable"))
        .sort(["mode", "rho_b", "omega_dt"])
    )
    rho = agg.get_column("rho_b").to_numpy()
    return agg.with_columns(
        pl.lit(omega_col).alias("omega_source"),
        pl.Series("omega_s", np.atleast_1d(theory.omega_one_pass(rho)).astype(float)),
        pl.Series("omega_b", np.atleast_1d(theory.omega_b(rho)).astype(float)),
        pl.Series("omega_iter", np.atleast_1d(theory.omega_iter(rho)).astype(float)),
    )


def _modes(agg: pl.DataFrame) -> list[str]:
    present = agg.get_column("mode").unique().to_list()
    return [m for m in MODE_ORDER if m in present] + sorted(m for m in present if m not in MODE_ORDER)


def plot_stability(agg: pl.DataFrame, path) -> Path:
    """Write ``stability_figure`` to ``path`` (PNG); returns the path."""
    path = Path(path)
    save(stability_figure(agg), path)
    return path


def stability_figure(agg: pl.DataFrame):
    """One panel per mode: the cells at (Ω, ρ_b) marked stable / unstable / mixed (spread
    ±0.04 in ρ_b where several share a ρ_b) over the theoretical limit curves.  Returns the
    Figure."""
    modes = _modes(agg)
    fig, axes = plt.subplots(1, len(modes), figsize=(5.0 * len(modes), 4.6), squeeze=False, sharey=True)
    rho_lo = min(0.0, float(agg.get_column("rho_b").min()))
    rho_hi = max(1.0, float(agg.get_column("rho_b").max()))
    rho = np.linspace(rho_lo, min(rho_hi, 1.0), 201)
    curves = [
        (theory.omega_one_pass(rho), "tab:blue", "--", "Ω_s(ρ) one-pass limit"),
        (theory.omega_b(rho), "tab:purple", ":", "Ω_b(ρ) = (1+ρ)√(2−ρ)"),
        (theory.omega_iter(rho), "black", "-.", "Ω_iter(ρ) converged fixed-point limit"),
    ]
    om_max = float(agg.get_column("omega_dt").max())
    for ax, mode in zip(axes[0], modes):
        part = agg.filter(pl.col("mode") == mode)
        frac = part.get_column("stable_fraction").to_numpy()
        x = part.get_column("omega_dt").to_numpy()
        y = part.get_column("rho_b").to_numpy().copy()
        # Cells at one ρ_b overlap (several scenes at nearly the same Ω): spread them
        # vertically by ±0.04 in order of Ω so that every cell stays visible.
        for r in np.unique(y):
            idx = np.flatnonzero(y == r)
            idx = idx[np.argsort(x[idx], kind="stable")]
            y[idx] = r + 0.02 * ((np.arange(idx.size) % 5) - 2)
        stable, unstable = frac == 1.0, frac == 0.0
        mixed = ~(stable | unstable)
        ax.scatter(x[stable], y[stable], marker="o", s=36, color="tab:green", label="stable (all ok)")
        ax.scatter(x[unstable], y[unstable], marker="x", s=40, color="tab:red", label="unstable")
        if mixed.any():
            ax.scatter(x[mixed], y[mixed], marker="s", s=36, color="tab:orange", label="mixed")
        for omega, color, ls, label in curves:
            ax.plot(omega, rho, color=color, linestyle=ls, linewidth=1.6, label=label)
        src = part.get_column("omega_source")[0] if "omega_source" in part.columns else "omega_dt"
        ax.set_xlabel("Ω = ω(exact)·Δt [-]" if src == "omega_dt_exact" else "Ω = ω(max bound)·Δt [-]")
        ax.set_title(f"mode: {mode} ({part.height} cells)")
        ax.set_xlim(0, min(max(om_max, 2.0), 3.5) * 1.05)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("ρ_b (high-frequency spectral radius) [-]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    for ax in axes[0][1:]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize="small", bbox_to_anchor=(0.5, -0.08))
    fig.suptitle("Stability map (stable = status ok) with theoretical limits; cells spread ±0.04 in ρ_b")
    return fig


def run(directory, quiet: bool = True) -> tuple[Path, Path]:
    directory = Path(directory)
    agg = aggregate_stability(aio.read_runs(directory))
    pq_path = directory / "stability.parquet"
    agg.write_parquet(pq_path)
    png = plot_stability(agg, directory / "stability.png")
    if not quiet:
        print(png)
        print(pq_path)
    return png, pq_path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.stability",
                                     description="Stable/unstable map over Ω × ρ_b, one panel per mode.")
    parser.add_argument("dir", type=Path, help="campaign directory (runs/*.parquet)")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    run(args.dir, args.quiet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
