"""analysis.quantities: column discovery, missing values, design keys and run verdicts."""

from __future__ import annotations

import numpy as np
import polars as pl

from analysis import quantities as qn


def test_windows_and_survival_peak_from_column_names():
    cols = ["peak_strain", "peak_strain_pass", "peak_strain_exit_1000s", "peak_strain_exit_300s",
            "peak_strain_exit_300s_element", "peak_strain_exit_300s_time_s", "slack_events_exit_300s",
            "exit_300s_complete", "slack_events_pass", "slack_events"]
    assert qn.snap_windows(cols) == [300, 1000]
    assert qn.survival_peak_column(cols) == "peak_strain_exit_1000s"
    assert qn.survival_strain_columns(cols) == ["peak_strain_pass", "peak_strain_exit_300s", "peak_strain_exit_1000s"]
    assert qn.slack_columns(cols) == ["slack_events_pass", "slack_events_exit_300s", "slack_events"]
    assert qn.survival_peak_column(["peak_strain", "peak_strain_pass"]) == "peak_strain_pass"
    assert qn.survival_peak_column(["peak_strain"]) is None  # the whole-run peak is never a survival number
    assert qn.window_of("slack_events_exit_300s") == 300 and qn.window_of("peak_strain_pass") is None


def test_nan_and_incomplete_windows_are_missing():
    df = pl.DataFrame(
        {
            "peak_strain_exit_300s": [0.01, float("nan"), 0.03, None],
            "slack_events_exit_300s": [1, 2, 3, 4],
            "exit_300s_complete": [True, True, False, None],
        }
    )
    out = qn.window_masked(qn.nan_to_null(df))
    assert out.get_column("peak_strain_exit_300s").to_list() == [0.01, None, None, None]
    assert out.get_column("slack_events_exit_300s").to_list() == [1, 2, None, 4]  # null flag: complete
    assert qn.incomplete_counts(df) == {300: 1}


def test_design_keys_leave_out_numerical_settings():
    df = pl.DataFrame(
        {
            "run_id": [0, 1], "grid_index": [0, 1], "sample": [0, 0],
            "periapse_altitude_m": [2e5, 2e5], "tether_length_m": [1e5, 1e5], "segments": [6, 12],
            "rho_b": [0.8, 0.8], "dt_s": [1.2, 0.6], "atmosphere": ["cold", "cold"],
        }
    )
    keys = qn.design_keys(df, varied=["tether_length_m", "segments", "atmosphere"])
    assert keys == ["periapse_altitude_m", "tether_length_m", "atmosphere", "sample"]
    assert qn.varied_settings(df) == ["segments"]
    assert qn.varied_settings(df, ["tether_length_m", "rho_b"]) == []


def test_classify_runs():
    value = np.array([0.010, 0.029, 0.031, 0.040, np.nan, 0.020, 0.020, 0.035])
    err = np.array([0.001, 0.002, 0.002, 0.001, 0.0, np.nan, 0.0, 0.0])
    ok = np.array([True] * 7 + [False])
    incomplete = np.array([False] * 6 + [True, False])
    v = qn.classify_runs(value, 0.03, err=err, ok=ok, incomplete=incomplete)
    assert list(v) == ["pass", "undecided", "undecided", "fail", "no_value", "pass", "undecided", "run_failed"]
    # an incomplete window whose lower bound already reaches the limit fails
    assert qn.classify_runs([0.05], 0.03, incomplete=[True])[0] == "fail"
    # exactly at the limit fails (pass needs peak + err < limit)
    assert qn.classify_runs([0.03], 0.03)[0] == "fail"


def test_design_verdict():
    assert qn.design_verdict(["pass", "pass"]) == "pass"
    assert qn.design_verdict(["pass", "fail", "undecided"]) == "fail"
    assert qn.design_verdict(["pass", "run_failed", "undecided"]) == "run_failed"
    assert qn.design_verdict(["pass", "undecided"]) == "undecided"
    assert qn.design_verdict(["pass", "no_value"]) == "undecided"


def test_survival_verdicts_of_a_table():
    df = pl.DataFrame({
        "status": ["ok", "ok", "ok", "ok", "ok", "diverged", None, "ok"],
        "peak_strain_exit_300s": [0.010, 0.029, 0.029, float("nan"), 0.020, 0.010, 0.010, 0.035],
        "peak_strain_exit_300s_error_est": [0.001, 0.002, None, 0.0, 0.0, 0.0, 0.0, 0.001],
        "exit_300s_complete": [True, True, True, True, False, True, True, None],
        "peak_strain_exit_300s_spread": [1.0] * 8,  # not used
        "accuracy_met": [False] * 8,  # not used
    })
    v = qn.survival_verdicts(df, 0.03)
    # straddles; null estimate = 0; NaN value; incomplete window below the limit; not ok; null status
    assert list(v) == ["pass", "undecided", "pass", "no_value", "undecided", "run_failed", "run_failed", "fail"]
    # one limit per run, and an explicit column
    assert list(qn.survival_verdicts(df, [0.02] * 8)[:3]) == ["pass", "fail", "fail"]
    assert list(qn.survival_verdicts(df.drop("peak_strain_exit_300s_error_est"), 0.03)[:2]) == ["pass", "pass"]
    assert list(qn.survival_verdicts(df.drop("peak_strain_exit_300s"), 0.03)) == ["no_value"] * 8
