"""Figures of one run's time series: trajectories and element strain history.

Usage::

    python -m analysis.timeseries TIMESERIES.parquet [--out PLOTS]
           [--strain-limit 0.03] [--planet-radius-m R] [--quiet]

``PLOTS`` defaults to a ``plots`` directory beside the Parquet file.

Expected (wide) columns, planet-centred inertial frame, SI units:
    ``step`` (int64), ``time_s`` (float64),
    ``strain_e000`` … ``strain_e{N-1}``   Green strain of element j
                                          (element 0 at the orbiter, N-1 at the probe),
    ``pos_x_n000_m``, ``pos_y_n000_m``, ``pos_z_n000_m`` … for nodes 0…N
                                          (node 0 = orbiter, node N = probe),
    ``vel_x_n000_m_per_s`` …              optional; used for the orbit plane.

The planet radius (for drawing the planet) comes from ``--planet-radius-m`` or
the Parquet schema metadata key ``planet_radius_m``; without it no planet is drawn.

Figures:
    ``trajectory_3d.png``       orbiter and probe paths in 3-D [km], tether snapshots
    ``trajectory_plane.png``    the same projected on the orbiter's orbit plane [km]
    ``tether_relative.png``     tether nodes relative to the orbiter in the local
                                radial / along-track frame [km] at several instants
    ``strain_history.png``      strain of every element, orbiter- and probe-end
                                elements highlighted, strain limit dashed
    ``strain_map.png``          strain over time × element index
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pyarrow.parquet as pq

from . import io as aio
from ._plotting import Figure, plt, save

DEFAULT_STRAIN_LIMIT = 0.03
_STRAIN_RE = re.compile(r"^strain_e(\d+)$")
_POS_RE = re.compile(r"^pos_([xyz])_n(\d+)_m$")
_VEL_RE = re.compile(r"^vel_([xyz])_n(\d+)_m_per_s$")
SNAPSHOTS = 6
MAP_MAX_COLUMNS = 2000


def element_columns(df: pl.DataFrame) -> list[str]:
    """``strain_eNNN`` columns ordered by element index."""
    found = [(int(m.group(1)), c) for c in df.columns if (m := _STRAIN_RE.match(c))]
    return [c for _, c in sorted(found)]


def node_indices(df: pl.DataFrame) -> list[int]:
    """Indices of nodes with all three position columns."""
    comps: dict[int, set[str]] = {}
    for c in df.columns:
        if m := _POS_RE.match(c):
            comps.setdefault(int(m.group(2)), set()).add(m.group(1))
    return sorted(i for i, s in comps.items() if s == {"x", "y", "z"})


def _node_columns(df: pl.DataFrame, node: int, regex: re.Pattern) -> list[str] | None:
    cols = {}
    for c in df.columns:
        if (m := regex.match(c)) and int(m.group(2)) == node:
            cols[m.group(1)] = c
    if set(cols) != {"x", "y", "z"}:
        return None
    return [cols["x"], cols["y"], cols["z"]]


def node_positions(df: pl.DataFrame, node: int) -> np.ndarray:
    """(T, 3) positions of ``node`` in metres."""
    cols = _node_columns(df, node, _POS_RE)
    if cols is None:
        raise KeyError(f"no pos_x/y/z columns for node {node}")
    return df.select(cols).cast(pl.Float64).to_numpy()


def node_velocities(df: pl.DataFrame, node: int) -> np.ndarray | None:
    """(T, 3) velocities of ``node`` in m/s, or None when not recorded."""
    cols = _node_columns(df, node, _VEL_RE)
    return None if cols is None else df.select(cols).cast(pl.Float64).to_numpy()


def orbit_plane_basis(r: np.ndarray, v: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal ``(e1, e2, normal)`` of the orbit plane.

    The normal is the mean specific angular momentum direction when velocities
    are given, else the best-fit plane through the planet centre (SVD of the
    positions).  ``e1`` points at the position of closest approach; ``e2``
    completes the right-handed, prograde basis.
    """
    r = np.asarray(r, dtype=float)
    normal = None
    if v is not None:
        h = np.cross(r, v).mean(axis=0)
        if np.linalg.norm(h) > 0:
            normal = h / np.linalg.norm(h)
    if normal is None:
        _, _, vt = np.linalg.svd(r, full_matrices=False)
        normal = vt[-1]
        # orient prograde with the motion from the first to the last sample
        if len(r) > 1 and np.dot(np.cross(r[0], r[-1]), normal) < 0:
            normal = -normal
    p = r[np.argmin(np.linalg.norm(r, axis=1))]
    e1 = p - np.dot(p, normal) * normal
    if np.linalg.norm(e1) == 0:
        e1 = np.cross(normal, [1.0, 0.0, 0.0])
        if np.linalg.norm(e1) < 1e-12:
            e1 = np.cross(normal, [0.0, 1.0, 0.0])
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    return e1, e2, normal


def _planet_radius(path: Path | None, given: float | None) -> float | None:
    if given is not None:
        return given
    if path is None or Path(path).is_dir():
        return None
    md = pq.read_schema(path).metadata or {}
    raw = md.get(b"planet_radius_m")
    try:
        return float(raw) if raw is not None else None
    except ValueError:
        return None


def _snapshot_rows(n_rows: int, count: int = SNAPSHOTS) -> np.ndarray:
    return np.unique(np.linspace(0, n_rows - 1, min(count, n_rows)).round().astype(int))


def _all_nodes(df: pl.DataFrame) -> np.ndarray:
    """(T, nodes, 3) positions in metres."""
    return np.stack([node_positions(df, i) for i in node_indices(df)], axis=1)


def plot_trajectory_3d(df: pl.DataFrame, path: Path, planet_radius_m: float | None = None) -> Figure:
    """Orbiter and probe paths [km] in 3-D with tether snapshots (and the planet as a wire
    sphere when its radius is known); writes ``path`` and returns the Figure."""
    nodes = node_indices(df)
    orb = node_positions(df, nodes[0]) / 1e3
    probe = node_positions(df, nodes[-1]) / 1e3
    fig = plt.figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    if planet_radius_m:
        u, w = np.mgrid[0 : 2 * np.pi : 36j, 0 : np.pi : 18j]
        rk = planet_radius_m / 1e3
        ax.plot_wireframe(rk * np.cos(u) * np.sin(w), rk * np.sin(u) * np.sin(w), rk * np.cos(w),
                          color="tab:brown", alpha=0.2, linewidth=0.5)
    ax.plot(*orb.T, color="tab:blue", label=f"orbiter (node {nodes[0]})")
    ax.plot(*probe.T, color="tab:red", label=f"probe (node {nodes[-1]})")
    allpos = _all_nodes(df) / 1e3
    for k, row in enumerate(_snapshot_rows(df.height)):
        ax.plot(*allpos[row].T, color="black", linewidth=1.0, alpha=0.7,
                label="tether snapshots" if k == 0 else None)
    pts = np.vstack([orb, probe])
    if planet_radius_m and not np.any(np.linalg.norm(pts, axis=1) > 20 * planet_radius_m / 1e3):
        pts = np.vstack([pts, [[planet_radius_m / 1e3] * 3, [-planet_radius_m / 1e3] * 3]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-9 * max(1.0, float(np.abs(pts).max())))
    ax.set_box_aspect(span)
    ax.set_xlabel("x [km]")
    ax.set_ylabel("y [km]")
    ax.set_zlabel("z [km]")
    ax.set_title("Trajectory (planet-centred inertial frame)")
    ax.legend(loc="upper left", fontsize="small")
    save(fig, path)
    return fig


def plot_trajectory_plane(df: pl.DataFrame, path: Path, planet_radius_m: float | None = None) -> Figure:
    """Orbiter and probe paths projected on the orbit plane (``orbit_plane_basis``: r·e1, r·e2
    in km) with tether snapshots; writes ``path`` and returns the Figure."""
    nodes = node_indices(df)
    r_orb = node_positions(df, nodes[0])
    e1, e2, _ = orbit_plane_basis(r_orb, node_velocities(df, nodes[0]))
    fig, ax = plt.subplots(figsize=(6.8, 6.0))
    if planet_radius_m:
        th = np.linspace(0, 2 * np.pi, 361)
        rk = planet_radius_m / 1e3
        ax.fill(rk * np.cos(th), rk * np.sin(th), color="tab:brown", alpha=0.15, label="planet")
    for node, color, label in ((nodes[0], "tab:blue", "orbiter"), (nodes[-1], "tab:red", "probe")):
        r = node_positions(df, node)
        ax.plot(r @ e1 / 1e3, r @ e2 / 1e3, color=color, label=f"{label} (node {node})")
    allpos = _all_nodes(df)
    for k, row in enumerate(_snapshot_rows(df.height)):
        ax.plot(allpos[row] @ e1 / 1e3, allpos[row] @ e2 / 1e3, "k-", linewidth=1.0,
                label="tether snapshots" if k == 0 else None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("in-plane x (towards closest approach) [km]")
    ax.set_ylabel("in-plane y [km]")
    ax.set_title("Orbit-plane projection")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    save(fig, path)
    return fig


def plot_tether_relative(df: pl.DataFrame, path: Path) -> Figure:
    """Tether shape relative to the orbiter in its local frame (radial up,
    along-track in the direction of motion); writes ``path`` and returns the Figure."""
    nodes = node_indices(df)
    r_orb = node_positions(df, nodes[0])
    v_orb = node_velocities(df, nodes[0])
    if v_orb is None:
        v_orb = np.gradient(r_orb, df.get_column("time_s").to_numpy(), axis=0)
    allpos = _all_nodes(df)
    times = df.get_column("time_s").to_numpy()
    fig, ax = plt.subplots(figsize=(6.6, 5.2))
    cmap = plt.get_cmap("viridis")
    rows = _snapshot_rows(df.height)
    for k, row in enumerate(rows):
        radial = r_orb[row] / np.linalg.norm(r_orb[row])
        h = np.cross(r_orb[row], v_orb[row])
        along = np.cross(h / np.linalg.norm(h), radial)
        rel = allpos[row] - r_orb[row]
        ax.plot(rel @ along / 1e3, rel @ radial / 1e3, "o-", markersize=3,
                color=cmap(k / max(1, len(rows) - 1)), label=f"t = {times[row]:.4g} s")
    ax.plot([0], [0], "s", color="tab:blue", markersize=8, label="orbiter")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("along-track offset from orbiter [km]")
    ax.set_ylabel("radial offset from orbiter [km]")
    ax.set_title("Tether shape relative to the orbiter")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    save(fig, path)
    return fig


def plot_strain_history(df: pl.DataFrame, path: Path, strain_limit: float = DEFAULT_STRAIN_LIMIT) -> Figure:
    """Green strain of every element against time (end elements coloured, the limit dashed,
    the peak annotated); writes ``path`` and returns the Figure."""
    cols = element_columns(df)
    t = df.get_column("time_s").to_numpy()
    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    inner = cols[1:-1]
    for k, c in enumerate(inner):
        ax.plot(t, df.get_column(c).to_numpy(), color="0.6", linewidth=0.7, alpha=0.8,
                label="other elements" if k == 0 else None)
    first, last = cols[0], cols[-1]
    if first == last:
        ax.plot(t, df.get_column(first).to_numpy(), color="tab:purple", linewidth=1.8,
                label=f"{first} (orbiter & probe)")
    else:
        ax.plot(t, df.get_column(first).to_numpy(), color="tab:blue", linewidth=1.8,
                label=f"{first} (at orbiter)")
        ax.plot(t, df.get_column(last).to_numpy(), color="tab:red", linewidth=1.8,
                label=f"{last} (at probe)")
    ax.axhline(strain_limit, color="black", linestyle="--", linewidth=1.2,
               label=f"strain limit {strain_limit:g}")
    ax.axhline(0.0, color="0.3", linewidth=0.6)
    peak = df.select(pl.max_horizontal(cols)).to_series().to_numpy()
    i = int(np.nanargmax(peak))
    ax.annotate(f"peak {peak[i]:.4g}", (t[i], peak[i]), textcoords="offset points", xytext=(8, 6),
                fontsize="small")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("Green strain [-]")
    ax.set_title(f"Strain history of {len(cols)} element(s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="upper left")
    save(fig, path)
    return fig


def plot_strain_map(df: pl.DataFrame, path: Path, strain_limit: float = DEFAULT_STRAIN_LIMIT) -> Figure:
    """Strain over time × element as a colour map (beyond ``MAP_MAX_COLUMNS`` steps each column
    is the maximum of its bin) with the limit contour; writes ``path`` and returns the Figure."""
    cols = element_columns(df)
    t = df.get_column("time_s").to_numpy()
    z = df.select(cols).cast(pl.Float64).to_numpy().T  # (elements, T)
    if z.shape[1] > MAP_MAX_COLUMNS:
        # Long runs: one column per bin of steps holding the bin's maximum, so peaks survive.
        edges = np.linspace(0, z.shape[1], MAP_MAX_COLUMNS + 1).astype(int)
        z = np.maximum.reduceat(z, edges[:-1], axis=1)
        t = t[edges[:-1]]
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    mesh = ax.pcolormesh(t, np.arange(len(cols)), z, shading="nearest", cmap="magma")
    if len(cols) > 1 and np.nanmin(z) < strain_limit < np.nanmax(z):
        ax.contour(t, np.arange(len(cols)), z, levels=[strain_limit], colors="cyan", linewidths=1.2)
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label("Green strain [-]")
    cbar.ax.axhline(strain_limit, color="cyan", linewidth=2)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("element (0 = orbiter end)")
    ax.set_title(f"Strain over time and element (cyan: strain limit {strain_limit:g})")
    save(fig, path)
    return fig


def make_timeseries_plots(
    path, out=None, strain_limit: float = DEFAULT_STRAIN_LIMIT, planet_radius_m: float | None = None,
    quiet: bool = True,
) -> list[Path]:
    """Write every figure this time series supports into ``out``; returns the PNG paths."""
    path = Path(path)
    out = Path(out) if out is not None else path.parent / "plots"
    out.mkdir(parents=True, exist_ok=True)
    df = aio.read_timeseries(path)
    if "time_s" not in df.columns:
        raise KeyError(f"{path}: no time_s column")
    radius = _planet_radius(path, planet_radius_m)
    jobs = []
    if len(node_indices(df)) >= 1:
        jobs += [
            ("trajectory_3d.png", lambda p: plot_trajectory_3d(df, p, radius)),
            ("trajectory_plane.png", lambda p: plot_trajectory_plane(df, p, radius)),
        ]
    if len(node_indices(df)) >= 2:
        jobs.append(("tether_relative.png", lambda p: plot_tether_relative(df, p)))
    if element_columns(df):
        jobs += [
            ("strain_history.png", lambda p: plot_strain_history(df, p, strain_limit)),
            ("strain_map.png", lambda p: plot_strain_map(df, p, strain_limit)),
        ]
    written = []
    for name, draw in jobs:
        target = out / name
        draw(target)
        written.append(target)
        if not quiet:
            print(target)
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analysis.timeseries", description="Trajectory and strain figures of one run."
    )
    parser.add_argument("timeseries", type=Path, help="time-series Parquet file")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: plots/ beside the file)")
    parser.add_argument("--strain-limit", type=float, default=DEFAULT_STRAIN_LIMIT)
    parser.add_argument("--planet-radius-m", type=float, default=None,
                        help="draw the planet with this radius (default: schema metadata planet_radius_m)")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    make_timeseries_plots(args.timeseries, args.out, args.strain_limit, args.planet_radius_m, args.quiet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
