"""Campaign report: figures of what a campaign varied, plus ``index.md``.

Usage::

    python -m analysis.report DIR [--out PLOTS] [--quiet]

``DIR`` is a campaign directory (``DIR/runs/*.parquet`` + ``DIR/campaign.json``);
``PLOTS`` defaults to ``DIR/plots``.

campaign.json keys used (all optional):
    ``varied``        list of parameter columns the campaign varied (else inferred:
                      every known parameter column with more than one distinct value)
    ``strain_limit``  strain limit drawn on strain plots (default 0.03)
    ``kind``          ``"monte_carlo"`` switches on the Monte-Carlo figures, as does
    ``samples``       ``> 1``
    ``name``          title of the index page

Run columns used (each figure is drawn only when its columns exist):
    ``status`` (utf8; physics figures use only ``status == "ok"`` rows),
    the varied parameter columns,
    ``peak_strain``, ``peak_strain_pass``, ``delta_apoapse_m``,
    ``slack_events``, ``slack_events_pass``, ``min_probe_altitude_m``,
    ``strain_limit_exceeded`` (bool; derived from ``peak_strain > strain_limit``
    when absent), ``strength_exceeded`` (bool).

Figures (file names):
    ``status_counts.png``                 runs by status
    ``peak_strain_vs_<param>.png``        peak_strain & peak_strain_pass vs each varied parameter
    ``delta_apoapse_vs_<param>.png``      Δapoapse [km] vs each varied parameter
    ``slack_events_vs_<param>.png``       slack_events & slack_events_pass vs each varied parameter
    ``peak_strain_heatmap.png``           max peak strain over tether length × diameter,
                                          one panel per periapse altitude
    ``mc_histograms.png``                 (Monte Carlo) peak_strain_pass, Δapoapse, min probe altitude
    ``mc_exceedance.png``                 (Monte Carlo) P(strain limit exceeded), P(strength exceeded)
                                          with 95 % Wilson intervals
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
from ._plotting import plt, save
from .stats import exceedance_probability
from .units import axis_label, display_scale, format_value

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

STRAIN_COLUMNS = ("peak_strain", "peak_strain_pass")
SLACK_COLUMNS = ("slack_events", "slack_events_pass")
HISTOGRAM_COLUMNS = ("peak_strain_pass", "delta_apoapse_m", "min_probe_altitude_m")
EXCEEDANCE_COLUMNS = ("strain_limit_exceeded", "strength_exceeded")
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


def exceedance_table(runs: pl.DataFrame, meta: dict, confidence: float = 0.95) -> pl.DataFrame:
    """Exceedance probabilities over ``ok`` runs with Wilson intervals.

    Rows for ``strain_limit_exceeded`` (from the column, else from
    ``peak_strain > strain_limit``) and ``strength_exceeded`` when present.
    """
    ok = ok_runs(runs)
    limit = strain_limit(meta)
    rows = []
    for name in EXCEEDANCE_COLUMNS:
        source = name
        if name in ok.columns:
            values = ok.get_column(name).drop_nulls().cast(pl.Boolean)
        elif name == "strain_limit_exceeded" and "peak_strain" in ok.columns:
            values = ok.get_column("peak_strain").drop_nulls().drop_nans() > limit
            source = f"peak_strain > {limit:g}"
        else:
            continue
        n = values.len()
        k = int(values.sum() or 0)
        p, lo, hi = exceedance_probability(k, n, confidence)
        rows.append(
            {"quantity": name, "source": source, "exceeded": k, "runs": n, "p_hat": p, "lo": lo, "hi": hi}
        )
    schema = {
        "quantity": pl.Utf8, "source": pl.Utf8, "exceeded": pl.Int64, "runs": pl.Int64,
        "p_hat": pl.Float64, "lo": pl.Float64, "hi": pl.Float64,
    }
    return pl.DataFrame(rows, schema=schema)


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


def plan_report(runs: pl.DataFrame, meta: dict, units: dict | None = None) -> list[PlotSpec]:
    """Which figures a campaign gets, in order; ``make_report`` draws them.

    The list depends only on the columns and values present, so tests can
    compare it with the files actually written.
    """
    units = units or {}
    ok = ok_runs(runs)
    limit = strain_limit(meta)
    varied = varied_parameters(runs, meta)
    specs: list[PlotSpec] = [
        PlotSpec(
            "status_counts.png",
            "Number of runs by status (all runs).",
            lambda p: draw_status_counts(runs, p),
        )
    ]
    for param in varied:
        if not _has_values(ok, param):
            continue
        sname = _safe_name(param)
        strain_cols = [c for c in STRAIN_COLUMNS if _has_values(ok, c)]
        if strain_cols:
            specs.append(
                PlotSpec(
                    f"peak_strain_vs_{sname}.png",
                    f"Peak strain ({', '.join(strain_cols)}) against {axis_label(param, units)}, "
                    f"ok runs, strain limit {limit:g} dashed.",
                    lambda p, param=param, cols=strain_cols: draw_against(
                        ok, param, cols, p, units, hline=limit, title="peak strain"
                    ),
                )
            )
        if _has_values(ok, "delta_apoapse_m"):
            specs.append(
                PlotSpec(
                    f"delta_apoapse_vs_{sname}.png",
                    f"Δ apoapse [km] against {axis_label(param, units)}, ok runs.",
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
                    f"Slack events ({', '.join(slack_cols)}) against {axis_label(param, units)}, ok runs.",
                    lambda p, param=param, cols=slack_cols: draw_against(
                        ok, param, cols, p, units, title="slack events"
                    ),
                )
            )
    if (
        "tether_length_m" in varied
        and "tether_diameter_m" in varied
        and _has_values(ok, "peak_strain")
        and ok.get_column("tether_length_m").n_unique() <= HEATMAP_MAX_CELLS_PER_AXIS
        and ok.get_column("tether_diameter_m").n_unique() <= HEATMAP_MAX_CELLS_PER_AXIS
    ):
        by_periapse = "periapse_altitude_m" in varied and _has_values(ok, "periapse_altitude_m")
        specs.append(
            PlotSpec(
                "peak_strain_heatmap.png",
                "Maximum peak strain over tether length × diameter"
                + (", one panel per periapse altitude" if by_periapse else "")
                + f", strain-limit ({limit:g}) contour in red, cells over the limit outlined red.",
                lambda p: draw_strain_heatmap(ok, p, units, limit, by_periapse),
            )
        )
    if is_monte_carlo(meta):
        hist_cols = [c for c in HISTOGRAM_COLUMNS if _has_values(ok, c)]
        if hist_cols:
            specs.append(
                PlotSpec(
                    "mc_histograms.png",
                    f"Monte-Carlo histograms of {', '.join(hist_cols)} (ok runs).",
                    lambda p, cols=hist_cols: draw_histograms(ok, cols, p, units, limit),
                )
            )
        table = exceedance_table(runs, meta)
        if table.height:
            specs.append(
                PlotSpec(
                    "mc_exceedance.png",
                    "Probability of exceeding the strain limit / strength, with 95 % Wilson intervals.",
                    lambda p, table=table: draw_exceedance(table, p),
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


def draw_status_counts(runs: pl.DataFrame, path: Path) -> None:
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


def draw_against(
    df: pl.DataFrame,
    x: str,
    ycols: list[str],
    path: Path,
    units: dict,
    hline: float | None = None,
    title: str = "",
) -> None:
    """``ycols`` against parameter ``x``.

    One value per x: line with markers.  Several runs per x (other parameters
    vary too): median line with a min–max band and the individual runs faint.
    Many distinct x values (sampled parameter): scatter.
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
        part = sub.filter(pl.col(ycol).is_not_null()).with_columns(
            (pl.col(ycol).cast(pl.Float64) * yf).alias("__y")
        ).filter(pl.col("__y").is_not_nan())
        if part.height == 0:
            continue
        xs = part.get_column("__x").to_numpy()
        ys = part.get_column("__y").to_numpy()
        label = axis_label(ycol, units).split(" [")[0].split(" (")[0]
        if n_distinct > GROUPED_MAX_DISTINCT:
            ax.scatter(xs, ys, s=10, alpha=0.5, color=color, label=label)
            continue
        grouped = (
            part.group_by("__x")
            .agg(
                pl.col("__y").median().alias("med"),
                pl.col("__y").min().alias("lo"),
                pl.col("__y").max().alias("hi"),
                pl.len().alias("n"),
            )
            .sort("__x")
        )
        gx = grouped.get_column("__x").to_numpy()
        if grouped.get_column("n").max() > 1:
            ax.fill_between(
                gx, grouped.get_column("lo").to_numpy(), grouped.get_column("hi").to_numpy(),
                color=color, alpha=0.18, label=f"{label} min–max",
            )
            ax.scatter(xs, ys, s=8, alpha=0.35, color=color)
            ax.plot(gx, grouped.get_column("med").to_numpy(), "o-", color=color, label=f"{label} median")
        else:
            ax.plot(gx, grouped.get_column("med").to_numpy(), "o-", color=color, label=label)
    if hline is not None:
        ax.axhline(hline, color="tab:red", linestyle="--", linewidth=1.2, label=f"strain limit {hline:g}")
    ax.set_xlabel(axis_label(x, units))
    ax.set_ylabel(axis_label(ycols[0], units) if len(ycols) == 1 else _common_ylabel(ycols, units))
    if title:
        ax.set_title(f"{title} vs {axis_label(x, units).split(' [')[0]}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    save(fig, path)


def _common_ylabel(cols: list[str], units: dict) -> str:
    label = axis_label(cols[0], units)
    if cols[0] in STRAIN_COLUMNS:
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


def draw_strain_heatmap(
    ok: pl.DataFrame, path: Path, units: dict, limit: float, by_periapse: bool
) -> None:
    """Max peak strain on the (length, diameter) grid; cells are the grid
    points (equal-width, labelled with their values), red contour = strain limit."""
    data = ok.filter(
        pl.col("peak_strain").is_not_null()
        & pl.col("peak_strain").is_not_nan()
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
    grids = [(title, *_grid(part, "peak_strain")) for title, part in panels]
    finite = np.concatenate([g[3][np.isfinite(g[3])] for g in grids] + [np.array([limit])])
    vmin, vmax = float(finite.min()), float(finite.max())
    ncols = min(3, len(grids))
    nrows = math.ceil(len(grids) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols + 1.0, 3.9 * nrows), squeeze=False, layout="constrained"
    )
    mesh = None
    for ax, (title, lengths, diameters, z) in zip(axes.flat, grids):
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
            if np.isfinite(v) and v > limit:  # outline cells over the limit (coarse grids)
                ax.add_patch(
                    plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red",
                                  linewidth=1.5, linestyle="--")
                )
        if z.size <= 100:
            for (i, j), v in np.ndenumerate(z):
                if np.isfinite(v):
                    ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=8,
                            color="white" if v < (vmin + vmax) / 2 else "black")
                else:
                    ax.text(j, i, "no ok run", ha="center", va="center", fontsize=7, color="grey")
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
        cbar.set_label("max peak strain [-]")
        cbar.ax.axhline(limit, color="red", linewidth=2)
    fig.suptitle(f"Peak strain over tether length × diameter (red: strain limit {limit:g})")
    save(fig, path)


def draw_histograms(ok: pl.DataFrame, cols: list[str], path: Path, units: dict, limit: float) -> None:
    fig, axes = plt.subplots(1, len(cols), figsize=(4.4 * len(cols), 3.6), squeeze=False)
    for ax, col in zip(axes.flat, cols):
        v = _values(ok.filter(pl.col(col).is_not_null()), col, units)
        v = v[np.isfinite(v)]
        bins = min(50, max(5, int(np.sqrt(v.size)) + 1))
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.8)
        med = float(np.median(v))
        ax.axvline(med, color="black", linestyle=":", label=f"median {med:.4g}")
        if col in STRAIN_COLUMNS:
            ax.axvline(limit, color="tab:red", linestyle="--", label=f"strain limit {limit:g}")
        ax.set_xlabel(axis_label(col, units))
        ax.set_ylabel("runs (count)")
        ax.set_title(f"{axis_label(col, units).split(' [')[0]} (n={v.size})", fontsize="medium")
        ax.legend(fontsize="small")
    fig.suptitle("Monte-Carlo distributions (ok runs)")
    save(fig, path)


def draw_exceedance(table: pl.DataFrame, path: Path) -> None:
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
    ax.set_xticks(range(len(names)), [n.replace("_", " ") for n in names])
    ax.set_ylabel("probability [-]")
    ax.set_ylim(0, min(1.05, max(float(np.max(hi)) * 1.35, 0.05)))
    ax.set_title("Exceedance probability, 95 % Wilson interval (ok runs)")
    save(fig, path)


# --------------------------------------------------------------------------- index


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def write_index(
    out: Path, directory: Path, runs: pl.DataFrame, meta: dict, written: list[PlotSpec]
) -> Path:
    counts = status_counts(runs)
    table = exceedance_table(runs, meta)
    varied = varied_parameters(runs, meta)
    title = meta.get("name") or directory.name
    parts = [
        f"# Campaign report: {title}",
        "",
        f"- campaign directory: `{directory}`",
        f"- runs: {runs.height} (ok: {ok_runs(runs).height})",
        f"- kind: {'Monte Carlo' if is_monte_carlo(meta) else meta.get('kind', 'grid')}",
        f"- varied: {', '.join(f'`{v}`' for v in varied) if varied else 'nothing'}"
        + ("" if "varied" in meta else " (inferred from the data)"),
        f"- strain limit: {strain_limit(meta):g}",
        "",
        "## Runs by status",
        "",
        _md_table(["status", "runs"], [[s, str(n)] for s, n in counts.iter_rows()]),
        "",
        "## Exceedance probabilities",
        "",
        "Over ok runs; 95 % Wilson score interval.",
        "",
    ]
    if table.height:
        parts.append(
            _md_table(
                ["quantity", "from", "exceeded", "runs", "p̂", "95 % CI"],
                [
                    [
                        r["quantity"], f"`{r['source']}`", str(r["exceeded"]), str(r["runs"]),
                        "n/a" if r["p_hat"] is None or math.isnan(r["p_hat"]) else f"{r['p_hat']:.4g}",
                        f"[{r['lo']:.4g}, {r['hi']:.4g}]",
                    ]
                    for r in table.iter_rows(named=True)
                ],
            )
        )
    else:
        parts.append("No exceedance columns in this campaign.")
    parts += ["", "## Figures", ""]
    parts += [f"- [{s.filename}]({s.filename}): {s.caption}" for s in written]
    parts.append("")
    path = out / "index.md"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- driver


def make_report(directory, out=None, quiet: bool = True) -> list[Path]:
    """Draw every figure of ``plan_report`` into ``out`` (default ``DIR/plots``)
    and write ``out/index.md``.  Returns the written PNG paths."""
    directory = Path(directory)
    out = Path(out) if out is not None else directory / "plots"
    out.mkdir(parents=True, exist_ok=True)
    runs = aio.read_runs(directory)
    meta = aio.read_campaign_meta(directory)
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
    index = write_index(out, directory, runs, meta, written)
    if not quiet:
        print(index)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analysis.report", description="Figures and index.md for an aerotether campaign."
    )
    parser.add_argument("dir", type=Path, help="campaign directory (runs/*.parquet, campaign.json)")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default DIR/plots)")
    parser.add_argument("--quiet", action="store_true", help="do not list the written files")
    args = parser.parse_args(argv)
    make_report(args.dir, args.out, quiet=args.quiet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
