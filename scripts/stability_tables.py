#!/usr/bin/env python3
"""Markdown tables of docs/stability.md from campaign outputs.

Usage: python3 scripts/stability_tables.py OUT_DIR [OUT_DIR ...]

Each OUT_DIR is a campaign output (``aerotether campaign SPEC --out OUT_DIR``). One table per
directory: runs counted by status per (mode, extra varied columns, dt_limit_multiple), with the
range of Ω_exact, the largest slack count, slack/taut flip run and peak strain over all runs of
the row, and the largest energy rise (over the guard's scale) of the ok runs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import polars as pl

Q = "integrator_dt_limit_multiple"
EXTRA = ("atmosphere_density_scale", "tether_length_m")


def table(out: Path) -> str:
    d = pl.read_parquet(str(out / "runs" / "*.parquet"))
    keys = ["mode"] + [c for c in EXTRA if c in d.columns and d[c].n_unique() > 1] + [Q]
    statuses = sorted(s for s in d["status"].unique().to_list() if s != "ok")
    head = keys + ["ok"] + statuses + ["Ω_exact range", "max slack events", "max flip run",
                                       "max peak strain", "max energy rise (ok runs)"]
    lines = ["| " + " | ".join(k.replace(Q, "q") for k in head) + " |",
             "|" + "---|" * len(head)]
    for key, part in sorted(d.group_by(keys), key=lambda kv: kv[0]):
        counts = dict(part.group_by("status").agg(pl.len()).rows())
        ok = part.filter(pl.col("status") == "ok")
        rise = ok["energy_growth_max"].max() if len(ok) else None
        cells = [f"{k:g}" if isinstance(k, float) else str(k) for k in key]
        cells += [str(counts.get("ok", "")) ] + [str(counts.get(s, "")) for s in statuses]
        cells += [f"{part['omega_dt_exact'].min():.3f}–{part['omega_dt_exact'].max():.3f}",
                  str(part["slack_events"].max()), str(part["slack_flip_run_max"].max()),
                  f"{part['peak_strain'].max():.3g}",
                  "—" if rise is None else f"{rise:.2g}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    for a in argv:
        print(f"**{Path(a).name}**\n\n{table(Path(a))}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
