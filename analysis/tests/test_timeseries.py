import subprocess
import sys

import numpy as np
import pytest

from analysis import io as aio
from analysis import timeseries as ts

from . import synthetic
from .conftest import REPO_ROOT

EXPECTED = {"trajectory_3d.png", "trajectory_plane.png", "tether_relative.png",
            "strain_history.png", "strain_map.png"}


@pytest.fixture
def series(tmp_path):
    return synthetic.make_timeseries(tmp_path / "run-0007" / "timeseries.parquet", elements=5, steps=300)


def test_schema_helpers(series):
    df = aio.read_timeseries(series)
    assert ts.element_columns(df) == [f"strain_e{j:03d}" for j in range(5)]
    assert ts.node_indices(df) == list(range(6))
    r = ts.node_positions(df, 0)
    assert r.shape == (300, 3)
    assert ts.node_velocities(df, 5).shape == (300, 3)


def test_orbit_plane_basis_recovers_inclination(series):
    df = aio.read_timeseries(series)
    r, v = ts.node_positions(df, 0), ts.node_velocities(df, 0)
    for vel in (v, None):  # angular momentum and SVD paths
        e1, e2, n = ts.orbit_plane_basis(r, vel)
        assert np.allclose([e1 @ e1, e2 @ e2, n @ n], 1.0)
        assert abs(e1 @ e2) < 1e-12 and abs(e1 @ n) < 1e-12
        # synthetic orbit is inclined 30 degrees about x
        assert np.allclose(n, [0.0, -np.sin(np.radians(30)), np.cos(np.radians(30))], atol=1e-9)
        # positions lie in the plane
        assert np.max(np.abs(r @ n)) < 1e-3 * np.max(np.linalg.norm(r, axis=1))


def test_cli_writes_all_figures(series):
    subprocess.run(
        [sys.executable, "-m", "analysis.timeseries", str(series), "--planet-radius-m", "3389.5e3", "--quiet"],
        cwd=REPO_ROOT, check=True, capture_output=True, text=True,
    )
    out = series.parent / "plots"
    assert {p.name for p in out.glob("*.png")} == EXPECTED
    for name in EXPECTED:
        assert (out / name).stat().st_size > 1000


def test_out_option_and_single_element(tmp_path):
    path = synthetic.make_timeseries(tmp_path / "one.parquet", elements=1, steps=50)
    written = ts.make_timeseries_plots(path, tmp_path / "figs", strain_limit=0.03)
    assert {p.name for p in written} == EXPECTED
    assert all(p.stat().st_size > 1000 for p in written)
