import subprocess
import sys

import polars as pl

from analysis import stability, theory

from . import synthetic
from .conftest import REPO_ROOT


def test_stability_cli(tmp_path):
    d = synthetic.make_stability(tmp_path / "stab")
    subprocess.run([sys.executable, "-m", "analysis.stability", str(d), "--quiet"],
                   cwd=REPO_ROOT, check=True, capture_output=True, text=True)
    assert (d / "stability.png").stat().st_size > 5000
    agg = pl.read_parquet(d / "stability.parquet")
    assert set(agg.get_column("mode")) == {"one-pass", "converged", "implicit"}
    assert agg.height == 3 * 14 * 6  # Omega 0.2..2.8 step 0.2, six rho values
    assert (agg.get_column("runs") == 2).all()
    for col in ("ok_runs", "stable_fraction", "stable", "omega_s", "omega_b", "omega_iter"):
        assert col in agg.columns
    # the synthetic statuses follow the theoretical limits
    one = agg.filter(pl.col("mode") == "one-pass")
    assert (one.get_column("stable") == (one.get_column("omega_dt") < one.get_column("omega_s"))).all()
    conv = agg.filter(pl.col("mode") == "converged")
    assert (conv.get_column("stable") == (conv.get_column("omega_dt") < conv.get_column("omega_iter"))).all()
    assert agg.filter(pl.col("mode") == "implicit").get_column("stable").all()
    row = agg.filter(pl.col("rho_b") == 0.0).row(0, named=True)
    assert abs(row["omega_iter"] - theory.omega_iter(0.0)) < 1e-12


def test_aggregate_mixed_cell():
    runs = pl.DataFrame(
        {
            "omega_dt": [1.0, 1.0 + 1e-15, 1.0, 2.0],
            "rho_b": [0.5, 0.5, 0.5, 0.5],
            "mode": ["one-pass"] * 4,
            "status": ["ok", "diverged", "ok", "energy_growth"],
        }
    )
    agg = stability.aggregate_stability(runs).sort("omega_dt")
    assert agg.height == 2
    first = agg.row(0, named=True)
    assert (first["runs"], first["ok_runs"], first["stable"]) == (3, 2, False)
    assert abs(first["stable_fraction"] - 2 / 3) < 1e-12


def test_exact_omega_column_is_preferred():
    runs = pl.DataFrame(
        {
            "omega_dt": [2.0, 2.0],
            "omega_dt_exact": [1.5, 1.7],
            "rho_b": [0.0, 0.0],
            "mode": ["one-pass"] * 2,
            "status": ["ok", "energy_growth"],
            "energy_growth_max": [1e-6, 2.0],
            "step_retries": [0, 3],
        }
    )
    agg = stability.aggregate_stability(runs).sort("omega_dt")
    assert agg.get_column("omega_dt").to_list() == [1.5, 1.7]
    assert (agg.get_column("omega_source") == "omega_dt_exact").all()
    first, second = agg.row(0, named=True), agg.row(1, named=True)
    assert first["stable"] and not second["stable"]
    # the energy bound is over the ok runs only; retries are summed
    assert first["energy_growth_max"] == 1e-6 and second["energy_growth_max"] is None
    assert (first["step_retries"], second["step_retries"]) == (0, 3)
    assert first["omega_dt"] < first["omega_s"] < second["omega_dt"]
