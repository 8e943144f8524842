import math
import subprocess
import sys

import polars as pl
import pytest

from analysis import precision

from . import synthetic
from .conftest import REPO_ROOT


def test_time_to_reach_interpolates_log_log():
    cpu, err = [1.0, 2.0, 4.0], [1e-1, 1e-3, 1e-5]
    assert precision.time_to_reach(cpu, err, 1e-1) == 1.0  # first point: taken as is
    assert precision.time_to_reach(cpu, err, 1e-2) == pytest.approx(math.sqrt(2.0))
    assert precision.time_to_reach(cpu, err, 1e-4) == pytest.approx(2.0 * math.sqrt(2.0))
    assert precision.time_to_reach(cpu, err, 1e-2, interpolate=False) == 2.0
    assert math.isnan(precision.time_to_reach(cpu, err, 1e-6))


def test_time_to_reach_requires_staying_below():
    # A lucky crossing at the second point does not count: the error rises again.
    cpu, err = [1.0, 2.0, 4.0, 8.0], [1e-1, 1e-3, 1e-1, 1e-5]
    assert precision.time_to_reach(cpu, err, 1e-2) == pytest.approx(4.0 * 2.0**0.25)
    assert precision.time_to_reach(cpu, err, 1e-2, interpolate=False) == 8.0
    assert math.isnan(precision.time_to_reach(cpu, [1e-1, 1e-3, 1e-1], 1e-2))


def hand_table():
    """Two methods on one scene; answers worked out by hand:

    level 1e-2: A reaches at sqrt(2)=1.414 s (interp.), B at its first point 0.5 s -> B
    level 1e-4: A at 2*sqrt(2)=2.83 s, B at 8**0.25=1.68 s                         -> B
                without interpolation: A at 4 s, B at 8 s                           -> A
    level 1e-6: A never, B at 8**0.75=4.76 s                                        -> B
    level 1e-8: nobody                                                              -> none
    """
    rows = [
        ("s", "A", 0.1, 1.0, 1e-1), ("s", "A", 0.05, 2.0, 1e-3), ("s", "A", 0.025, 4.0, 1e-5),
        ("s", "B", 0.1, 0.5, 1e-2), ("s", "B", 0.05, 1.0, 1e-3), ("s", "B", 0.025, 8.0, 1e-7),
    ]
    # rows shuffled so that ladder ordering by setting matters
    rows = rows[::-1]
    return pl.DataFrame(
        {
            "scene": [r[0] for r in rows],
            "method": [r[1] for r in rows],
            "setting": [r[2] for r in rows],
            "setting_kind": ["dt_s"] * len(rows),
            "cpu_time_s": [r[3] for r in rows],
            "steps": [int(1 / r[2]) for r in rows],
            "force_evaluations": [int(4 / r[2]) for r in rows],
            "err_delta_apoapse_rel": [r[4] for r in rows],
            "err_delta_apoapse_abs": [r[4] * 1e5 for r in rows],
            "err_energy_rel": [math.nan] * len(rows),  # all NaN: quantity skipped
            "err_energy_abs": [math.nan] * len(rows),
        }
    )


def test_fastest_methods_hand_built():
    table = precision.fastest_methods(hand_table(), levels=(1e-2, 1e-4, 1e-6, 1e-8))
    assert table.get_column("quantity").unique().to_list() == ["delta_apoapse"]
    got = {r["level"]: (r["method"], r["cpu_time_s"]) for r in table.iter_rows(named=True)}
    assert got[1e-2] == ("B", pytest.approx(0.5))
    assert got[1e-4] == ("B", pytest.approx(8**0.25))
    assert got[1e-6] == ("B", pytest.approx(8**0.75))
    assert got[1e-8] == (None, None)
    row = table.filter(pl.col("level") == 1e-4).row(0, named=True)
    assert row["setting"] == 0.025 and row["setting_kind"] == "dt_s"
    assert row["others"].startswith("A ")

    plain = precision.fastest_methods(hand_table(), levels=(1e-4,), interpolate=False)
    assert plain.row(0, named=True)["method"] == "A"
    assert plain.row(0, named=True)["cpu_time_s"] == 4.0


def test_abs_error_used_when_rel_missing():
    df = hand_table().with_columns(pl.lit(math.nan).alias("err_delta_apoapse_rel"))
    assert precision.error_column(df, "delta_apoapse") == ("err_delta_apoapse_abs", "abs")
    table = precision.fastest_methods(df, levels=(1e3,))
    assert table.row(0, named=True)["error_kind"] == "abs"


def test_markdown_table():
    text = precision.fastest_markdown(precision.fastest_methods(hand_table(), levels=(1e-2, 1e-8)))
    assert "| s | delta_apoapse | rel | 0.01 | `B` | 0.5 |" in text
    assert "| s | delta_apoapse | rel | 1e-08 | — | — |" in text


def test_cli_on_synthetic_table(tmp_path):
    d = synthetic.make_precision(tmp_path / "prec")
    subprocess.run([sys.executable, "-m", "analysis.precision", str(d), "--quiet"],
                   cwd=REPO_ROOT, check=True, capture_output=True, text=True)
    assert (d / "precision.png").stat().st_size > 5000
    md = (d / "precision.md").read_text()
    # 2 scenes x 3 quantities x 3 levels
    assert md.count("\n| pass-") == 18
    # nominal scene, delta_apoapse: rk4 reaches 1e-2 at its first point (0.5 s)
    assert "| pass-nominal | delta_apoapse | rel | 0.01 | `rk4` | 0.5 |" in md
    # ... and dop853 reaches 1e-6 exactly on its second ladder point (3.5 s)
    assert "| pass-nominal | delta_apoapse | rel | 1e-06 | `dop853` | 3.5 |" in md
