"""analysis.agreement: row-by-row agreement of two runs of one campaign (issue 17), on two
synthetic tables whose differences are set by hand, so every count is known."""

from __future__ import annotations

import pytest

from analysis import agreement
from analysis import io as aio

from . import synthetic


def _rows(perturb: bool) -> list[dict]:
    # run: (Δapoapse, its error estimate, relative change in B, in-pass slack A, B, status B)
    spec = [
        (-1.0e6, 10.0, 1e-9, 3, 3, "ok"),  # within 1e-8 and within the estimate
        (-2.0e6, 10.0, 2e-6, 5, 5, "ok"),  # 4 m: beyond 1e-8, within the 10 m estimate
        (-4.0e6, 2.0, 5e-6, 7, 8, "ok"),  # 20 m = 10 estimates; slack count moved
        (-3.0e6, 1.0, 0.0, 0, 0, "surface_impact"),  # status changed: left out of the columns
    ]
    rows = []
    for i, (dap, est, rel, s_a, s_b, status_b) in enumerate(spec):
        rows.append(
            {
                "run_id": i,
                "status": status_b if perturb else "ok",
                "delta_apoapse_m": dap * (1.0 + rel) if perturb else dap,
                "delta_apoapse_m_error_est": est,
                "peak_strain_pass": 0.01,
                "slack_events_pass": s_b if perturb else s_a,
            }
        )
    return rows


@pytest.fixture
def pair(tmp_path):
    a = synthetic.write_campaign(tmp_path / "a", _rows(False), {"kind": "grid"})
    b = synthetic.write_campaign(tmp_path / "b", _rows(True), {"kind": "grid"})
    return a, b


def test_counts_relative_differences_and_differences_beyond_the_error_estimate(pair):
    a, b = pair
    r = agreement.compare(aio.read_runs(a), aio.read_runs(b))
    assert (r["rows"], r["status_identical"], r["ok_rows"]) == (4, 3, 3)
    assert r["status_changes"] == {("ok", "surface_impact"): 1}
    d = r["columns"]["delta_apoapse_m"]
    assert d["n"] == 3 and d["within_rtol"] == 1
    assert d["max"] == pytest.approx(5e-6 / (1 + 5e-6), rel=1e-6)
    assert d["median"] == pytest.approx(2e-6 / (1 + 2e-6), rel=1e-6)
    assert (d["estimated"], d["beyond_error_est"]) == (3, 1)
    assert d["max_over_error_est"] == pytest.approx(10.0, rel=1e-6)
    p = r["columns"]["peak_strain_pass"]
    assert (p["max"], p["within_rtol"], "estimated" in p) == (0.0, 3, False)
    assert r["columns"]["slack_events_pass"] == {"kind": "integer", "n": 3, "identical": 2}
    # Columns neither table has are skipped, not errors.
    assert "peak_strain_exit_1000s" not in r["columns"]
    # A looser tolerance counts the 2e-6 row as agreeing.
    assert agreement.compare(aio.read_runs(a), aio.read_runs(b), rtol=3e-6)["columns"][
        "delta_apoapse_m"
    ]["within_rtol"] == 2


def test_the_cli_prints_the_table_and_refuses_tables_of_different_runs(pair, tmp_path, capsys):
    a, b = pair
    assert agreement.main([str(a), str(b), "--columns", "delta_apoapse_m,slack_events_pass"]) == 0
    out = capsys.readouterr().out
    assert "status ok -> surface_impact: 1" in out
    assert "| delta_apoapse_m | 3 |" in out and "| 1 of 3 |" in out
    assert "| slack_events_pass | 3 | identical in 2 |" in out
    other = synthetic.write_campaign(tmp_path / "c", _rows(False)[:3], {"kind": "grid"})
    assert agreement.main([str(a), str(other)]) == 2
    assert "1 run ids only in A, 0 only in B" in capsys.readouterr().err
    assert agreement.main([str(a), str(tmp_path / "missing")]) == 2
    with pytest.raises(ValueError, match="rtol"):
        agreement.compare(aio.read_runs(a), aio.read_runs(b), rtol=float("nan"))
