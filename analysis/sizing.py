"""Plot of a tether-mass sizing (``aerotether size SPEC --out DIR``).

``python -m analysis.sizing DIR`` reads ``DIR/sizing.parquet`` and writes ``DIR/sizing.png``:
the minimum tether mass [kg] against the tether length [km], one line per periapse altitude
[km]. Infeasible points (no diameter up to ``diameter_max_m`` passes) are marked with a cross
at the bottom of the axes; ``at_min_bound`` points (the smallest diameter searched already
passes, so the true minimum may be lower) with an open triangle.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl

from . import io as aio
from ._plotting import plt, save

LENGTH = "tether_length_m"
PERIAPSE = "periapse_altitude_m"
MASS = "tether_mass_kg"


def read_sizing(directory: aio.PathLike) -> pl.DataFrame:
    """``DIR/sizing.parquet`` as a polars DataFrame (status as plain strings)."""
    df = pl.read_parquet(Path(directory) / "sizing.parquet")
    return df.with_columns(pl.col("status").cast(pl.Utf8))


def sizing_title(df: pl.DataFrame) -> str:
    """The plot's title: the stress limit, or for a probability sizing (``aerotether size``
    with ``criterion = "probability"``: columns ``failure_probability_limit``, ``confidence``)
    the failure-probability limit and its confidence."""
    if "failure_probability_limit" in df.columns and df.height:
        limit = df["failure_probability_limit"][0]
        conf = df["confidence"][0] if "confidence" in df.columns else float("nan")
        return (f"Chance-constrained sizing: lightest tether with failure probability "
                f"< {limit:g} at {conf:.0%} confidence")
    return "Tether-mass sizing: lightest tether below the stress limit"


def plot_sizing(directory: aio.PathLike, out: aio.PathLike | None = None) -> Path:
    """Draws the minimum tether mass against the tether length, one line per periapse
    altitude; returns the PNG path (``DIR/sizing.png`` by default)."""
    d = Path(directory)
    df = read_sizing(d)
    if LENGTH not in df.columns:
        raise ValueError(f"{d / 'sizing.parquet'} has no {LENGTH} column (not an outer axis)")
    fig = sizing_figure(df)
    path = Path(out) if out is not None else d / "sizing.png"
    save(fig, path)
    return path


def sizing_figure(df: pl.DataFrame):
    """The figure of ``plot_sizing`` from the sizing table: one line of minimum tether mass
    against length [km] per periapse (feasible points), triangles at the min-diameter bound,
    crosses at the lowest mass for infeasible points.  Returns the Figure."""
    groups = (
        sorted(df[PERIAPSE].unique().to_list()) if PERIAPSE in df.columns else [None]
    )
    fig, ax = plt.subplots(figsize=(7, 4.5))
    feasible = df.filter(pl.col("status") != "infeasible")
    ymin = feasible[MASS].min() if feasible.height else 1.0
    marked_infeasible = marked_bound = False
    for i, h in enumerate(groups):
        g = df if h is None else df.filter(pl.col(PERIAPSE) == h)
        g = g.sort(LENGTH)
        color = f"C{i}"
        label = "all" if h is None else f"periapse {h / 1e3:g} km"
        ok = g.filter(pl.col("status") != "infeasible")
        ax.plot(ok[LENGTH] / 1e3, ok[MASS], "o-", color=color, label=label)
        bound = g.filter(pl.col("status") == "at_min_bound")
        if bound.height:
            ax.plot(bound[LENGTH] / 1e3, bound[MASS], "^", color=color, mfc="none", ms=11,
                    label=None if marked_bound else "at min diameter bound")
            marked_bound = True
        bad = g.filter(pl.col("status") == "infeasible")
        if bad.height:
            ax.plot(bad[LENGTH] / 1e3, [ymin] * bad.height, "x", color=color, ms=10, mew=2,
                    label=None if marked_infeasible else "infeasible (max diameter fails)")
            marked_infeasible = True
    ax.set_xlabel("tether length [km]")
    ax.set_ylabel("minimum tether mass [kg]")
    ax.set_title(sizing_title(df))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.sizing", description=__doc__.splitlines()[0])
    p.add_argument("dir", help="output directory of `aerotether size` (holds sizing.parquet)")
    p.add_argument("--out", help="PNG path [default: DIR/sizing.png]")
    a = p.parse_args(argv)
    try:
        path = plot_sizing(a.dir, a.out)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
