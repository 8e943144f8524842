"""analysis.sizing on a synthetic sizing.parquet."""

from __future__ import annotations

import subprocess
import sys

import pyarrow as pa
import pyarrow.parquet as pq

from analysis import sizing

from .conftest import REPO_ROOT


def make_sizing(directory):
    directory.mkdir(parents=True, exist_ok=True)
    lengths, periapses = [120e3, 150e3, 180e3, 210e3], [190e3, 200e3, 210e3]
    rows = {k: [] for k in ["grid_index", "tether_length_m", "periapse_altitude_m",
                            "min_diameter_m", "tether_mass_kg", "status"]}
    g = 0
    for L in lengths:
        for h in periapses:
            status = "at_min_bound" if L == 120e3 else "ok"
            if L == 210e3 and h == 190e3:
                status = "infeasible"
            d = float("nan") if status == "infeasible" else 1e-3 * (L / 120e3) ** 2 * (220e3 - h) / 20e3
            rows["grid_index"].append(g)
            rows["tether_length_m"].append(L)
            rows["periapse_altitude_m"].append(h)
            rows["min_diameter_m"].append(d)
            rows["tether_mass_kg"].append(970.0 * 3.14159 / 4 * d * d * L)
            rows["status"].append(status)
            g += 1
    units = {"tether_length_m": "m", "periapse_altitude_m": "m", "min_diameter_m": "m",
             "tether_mass_kg": "kg", "grid_index": "1", "status": ""}
    fields = [pa.field(k, pa.uint64() if k == "grid_index" else pa.string() if k == "status"
                       else pa.float64(), metadata={"unit": units[k]}) for k in rows]
    table = pa.table({k: v for k, v in rows.items()}, schema=pa.schema(fields))
    pq.write_table(table, directory / "sizing.parquet")
    return directory


def test_plot_written(tmp_path):
    d = make_sizing(tmp_path / "sz")
    png = sizing.plot_sizing(d)
    assert png == d / "sizing.png"
    assert png.is_file() and png.stat().st_size > 1000


def test_cli(tmp_path):
    d = make_sizing(tmp_path / "sz2")
    r = subprocess.run([sys.executable, "-m", "analysis.sizing", str(d)], cwd=REPO_ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (d / "sizing.png").stat().st_size > 0
    r = subprocess.run([sys.executable, "-m", "analysis.sizing", str(tmp_path / "missing")],
                       cwd=REPO_ROOT, capture_output=True, text=True)
    assert r.returncode == 2


def test_probability_sizing_title(tmp_path):
    import polars as pl

    df = pl.DataFrame({"failure_probability_limit": [0.05], "confidence": [0.95]})
    assert sizing.sizing_title(df).endswith("failure probability < 0.05 at 95% confidence")
    assert "stress limit" in sizing.sizing_title(pl.DataFrame({"min_diameter_m": [1e-3]}))
