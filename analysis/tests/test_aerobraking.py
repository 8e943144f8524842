"""analysis.aerobraking on a real multi-pass campaign of the binary (never skipped: the binary
as in ``test_real_campaign``): the per-run table counts each run's passes, its totals are the
passes' sums, the figures are drawn with the campaign's band, and a table without passes is an
error naming what is missing."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import polars as pl
import pytest

from analysis import aerobraking

from .conftest import REPO_ROOT
from .test_real_campaign import _built_binary, _given_binary

SPEC = f"""
name = "aerobraking_test"
seed = 3
base = "{REPO_ROOT}/campaigns/paper_aerobraking.toml"
[set]
"integrator.accuracy" = 0.0
"tether.material" = "zylon-pbo"
"orbit.periapse_altitude_m" = 250e3
"run.duration_s" = 18000.0
"aerobraking.target_apoapse_altitude_m" = 1.0e6
"aerobraking.max_passes" = 3
"aerobraking.corridor.quantity" = "peak_tether_temperature_k"
"aerobraking.corridor.low" = 400.0
"aerobraking.corridor.high" = 520.0
[[axes]]
path = "tether.diameter_m"
values = [0.002, 0.003]
"""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    value = os.environ.get("AEROTETHER_BIN")
    binary = _given_binary(value) if value else _built_binary()
    d = tmp_path_factory.mktemp("ab")
    spec = d / "spec.toml"
    spec.write_text(SPEC)
    out = d / "out"
    subprocess.run([str(binary), "campaign", str(spec), "--out", str(out), "--threads", "2", "--quiet"],
                   check=True, timeout=900)
    return out


def test_summary_counts_and_sums_the_passes(campaign):
    runs, passes = aerobraking.read_runs(campaign), aerobraking.read_passes(campaign)
    s = aerobraking.per_run(runs, passes)
    assert s.height == 2
    assert (s.get_column("pass_rows") == s.get_column("passes")).all()
    for run_id, drag in runs.select("run_id", "drag_delta_v_m_per_s").iter_rows():
        p = passes.filter(pl.col("run_id") == run_id)
        assert p.get_column("pass").to_list() == list(range(1, p.height + 1))
        ok = p.get_column("drag_delta_v_m_per_s").drop_nulls()
        assert drag == pytest.approx(ok.sum(), rel=1e-12)


def test_cli_writes_the_figures_with_the_band(campaign):
    res = subprocess.run([sys.executable, "-m", "analysis.aerobraking", str(campaign), "--quiet"],
                         cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    for name in ("apsides", "corridor", "benefit"):
        assert (campaign / "plots" / f"aerobraking_{name}.png").stat().st_size > 1000
    t = pl.read_parquet(campaign / "aerobraking.parquet")
    assert t.height == 2 and "campaign_mass_benefit_kg" in t.columns
    runs, passes = aerobraking.read_runs(campaign), aerobraking.read_passes(campaign)
    assert aerobraking._band(runs) == (400.0, 520.0)
    fig = aerobraking.draw_corridor(passes, 400.0, 520.0)
    levels = sorted({round(float(np.asarray(l.get_ydata())[0]), 6) for l in fig.axes[0].lines
                     if len(set(np.asarray(l.get_ydata()).tolist())) == 1})
    assert levels == [400.0, 520.0]


def test_runs_with_different_bands_are_drawn_in_their_own_band():
    runs = pl.DataFrame({"run_id": [0, 1], "aerobraking_corridor_low": [300.0, 400.0],
                         "aerobraking_corridor_high": [360.0, 520.0]})
    passes = pl.DataFrame({"run_id": [0, 0, 1, 1], "pass": [1, 2, 1, 2],
                           "corridor_value": [330.0, 390.0, 400.0, 640.0]})
    p = aerobraking.band_position(runs, passes).sort(["run_id", "pass"])
    assert p.get_column("band_position").to_list() == pytest.approx([0.5, 1.5, 0.0, 2.0])
    fig = aerobraking.draw_corridor_relative(p)
    data = [np.asarray(l.get_ydata()).tolist() for l in fig.axes[0].lines]
    assert [0.5, 1.5] in data and [0.0, 2.0] in data


def test_a_single_pass_table_is_refused(tmp_path):
    (tmp_path / "runs").mkdir()
    pl.DataFrame({"run_id": [0], "status": ["ok"]}).write_parquet(tmp_path / "runs" / "part-s000of001-000000.parquet")
    res = subprocess.run([sys.executable, "-m", "analysis.aerobraking", str(tmp_path)],
                         cwd=REPO_ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "passes" in res.stderr
