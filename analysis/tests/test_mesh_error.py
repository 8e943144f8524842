"""The row's total error bar, step + mesh estimate (issue 34), as the report draws and
summarises it: each part counted where present, null where the row has neither."""

import polars as pl
import pytest

from analysis import quantities as qn
from analysis import report


def test_total_error_adds_the_parts_it_has():
    df = pl.DataFrame({
        "delta_apoapse_m": [-1000.0, -2000.0, -3000.0, -4000.0],
        "delta_apoapse_m_error_est": [1.0, None, 3.0, None],
        "delta_apoapse_m_mesh_error_est": [10.0, 20.0, float("nan"), None],
    })
    got = df.select(qn.total_error(df.columns, "delta_apoapse_m").alias("t"))["t"].to_list()
    assert got == [11.0, 20.0, 3.0, None]
    # only a step estimate: the total is that estimate; no estimate column at all: None
    step_only = df.drop("delta_apoapse_m_mesh_error_est")
    assert step_only.select(qn.total_error(step_only.columns, "delta_apoapse_m"))\
        .to_series().to_list() == [1.0, None, 3.0, None]
    assert qn.total_error(["delta_apoapse_m"], "delta_apoapse_m") is None


def test_accuracy_summary_reports_the_median_mesh_estimate():
    runs = pl.DataFrame({
        "run_id": [0, 1, 2],
        "status": ["ok", "ok", "ok"],
        "segments": [32, 32, 32],
        "periapse_altitude_m": [180e3, 200e3, 220e3],
        "delta_apoapse_m": [-1000.0, -2000.0, -4000.0],
        "delta_apoapse_m_error_est": [0.001, 0.002, 0.004],
        "delta_apoapse_m_mesh_error_est": [10.0, 10.0, 80.0],
        "peak_strain_pass": [0.01, 0.02, 0.03],
        "peak_strain_pass_error_est": [1e-4, 2e-4, 3e-4],
        "peak_strain_pass_mesh_error_est": [None, None, None],
    }, schema_overrides={"peak_strain_pass_mesh_error_est": pl.Float64})
    acc = report.accuracy_summary(runs, {"varied": ["periapse_altitude_m"]})
    rows = {o["quantity"]: o for o in acc["outputs"]}
    # per-run ratios 0.01, 0.005, 0.02: the median is 0.01
    assert rows["delta_apoapse_m"]["rel_mesh_error"] == pytest.approx(0.01)
    assert rows["delta_apoapse_m"]["rel_error"] == pytest.approx(1e-6)
    # a quantity that does not converge in N has only nulls: no figure, not a small one
    assert rows["peak_strain_pass"]["rel_mesh_error"] is None
