"""Issue 15 in the analysis: verdicts with error bars, designs over numerical settings,
accuracy bookkeeping in index.md, error bars in the plots (synthetic.make_accuracy_campaign)."""

from __future__ import annotations

import pytest
import polars as pl
from matplotlib.container import ErrorbarContainer

from analysis import io as aio
from analysis import quantities as qn
from analysis import report
from analysis.examples import lightest_design_pandas, lightest_design_polars

from . import synthetic
from .test_report import assert_pngs

EXP = synthetic.ACCURACY_EXPECTED


@pytest.fixture
def acc_campaign(tmp_path):
    return synthetic.make_accuracy_campaign(tmp_path / "acc")


@pytest.fixture
def plain_campaign(tmp_path):
    return synthetic.make_accuracy_campaign(tmp_path / "plain", with_error=False)


def _design(name):
    length, diam, *_ = synthetic.ACCURACY_DESIGNS[name]
    return {"tether_length_m": length, "tether_diameter_m": diam}


def _counts(values, names):
    return {v: list(values).count(v) for v in names}


def test_report_counts_runs_and_designs_exactly(acc_campaign):
    runs, meta = aio.read_runs(acc_campaign), aio.read_campaign_meta(acc_campaign)
    judged = report.run_verdicts(runs, meta)
    assert _counts(judged.get_column("verdict"), qn.RUN_VERDICTS) == EXP["runs"]
    designs = report.design_table(runs, meta)
    assert "segments" not in designs.columns and "rho_b" not in designs.columns
    assert _counts(designs.get_column("verdict"), qn.DESIGN_VERDICTS) == EXP["designs"]
    every = report.design_table(runs, meta, every=("periapse_altitude_m",))
    assert _counts(every.get_column("verdict"), qn.DESIGN_VERDICTS) == EXP["designs_every_periapse"]

    report.make_report(acc_campaign)
    index = (acc_campaign / "plots" / "index.md").read_text()
    for v in ("pass", "undecided", "fail", "run_failed"):
        assert f"| {v} | {EXP['runs'][v]} | {EXP['designs'][v]} |" in index
    assert "| total | 40 | 10 |" in index


def test_straddling_segment_count_is_undecided_and_never_recommended(acc_campaign):
    runs, meta = aio.read_runs(acc_campaign), aio.read_campaign_meta(acc_campaign)
    name, alt, segments, rho = synthetic.ACCURACY_STRADDLE
    designs = report.design_table(runs, meta)
    s = designs.filter(
        (pl.col("tether_length_m") == _design(name)["tether_length_m"])
        & (pl.col("tether_diameter_m") == _design(name)["tether_diameter_m"])
    )
    by_alt = dict(zip(s.get_column("periapse_altitude_m"), s.get_column("verdict")))
    assert by_alt == {190e3: "pass", alt: "undecided"}  # 7 of its 8 runs pass; one straddles
    assert s.get_column("segments_values").to_list()[0] == [6, 12]
    for res in (lightest_design_polars(acc_campaign, 0.03), lightest_design_pandas(acc_campaign, 0.03)):
        assert {k: res[k] for k in _design(EXP["lightest"])} == _design(EXP["lightest"])
    index = (report.make_report(acc_campaign) and (acc_campaign / "plots" / "index.md").read_text())
    line = next(ln for ln in index.splitlines() if ln.startswith("- Lightest tether passing at every periapse"))
    assert "tether length 100 km, tether diameter 1.5 mm" in line  # P, not S (lighter, undecided)
    assert "1 lighter design(s) are undecided" in index
    bold = line.split("**")[1]
    assert "segment" not in bold and "ρ_b" not in bold and "rho_b" not in bold


def test_lightest_design_has_no_numerical_keys_and_passes_every_setting(acc_campaign, plain_campaign):
    pol = lightest_design_polars(acc_campaign, 0.03)
    pan = lightest_design_pandas(acc_campaign, 0.03)
    assert pol == pan
    for key in qn.NON_DESIGN:
        assert key not in pol
    assert {k: pol[k] for k in _design("P")} == _design("P")
    assert pol["tether_mass_kg"] == pytest.approx(synthetic.tether_mass(100e3, 1.5e-3))
    assert pol["peak_column"] == "peak_strain_exit_1000s"
    assert pol["max_peak_strain"] == pytest.approx(0.014)
    assert pol["max_error_est"] == pytest.approx(5e-4)
    assert pol["discretisation_spread"] == pytest.approx(EXP["P_spread"])
    assert pol["numerical_settings"] == {"segments": [6, 12], "rho_b": [0.8, 0.95]}
    assert pol["runs"] == 8
    # without the error estimates S's 0.029 passes, and S (the lightest) is the answer:
    # the estimate is what keeps it out
    plain = lightest_design_polars(plain_campaign, 0.03)
    assert plain == lightest_design_pandas(plain_campaign, 0.03)
    assert {k: plain[k] for k in _design(EXP["lightest_without_errors"])} == _design(EXP["lightest_without_errors"])
    # F passes at 6 segments (0.025) but fails at 12: never the answer at any limit it fails
    assert lightest_design_polars(acc_campaign, 0.0145)["tether_length_m"] == 150e3  # Q: 0.011 + 5e-4


def test_accuracy_section_of_index(acc_campaign):
    runs, meta = aio.read_runs(acc_campaign), aio.read_campaign_meta(acc_campaign)
    acc = report.accuracy_summary(runs, meta)
    assert acc["accuracy_met"] == EXP["accuracy_met"]
    assert acc["refinements"]["refined"] == EXP["refined"]
    rows = {o["quantity"]: o for o in acc["outputs"]}
    assert rows["delta_apoapse_m"]["rel_error"] == pytest.approx(EXP["delta_apoapse_rel_error"])
    assert rows["delta_apoapse_m"]["rel_spread"] == pytest.approx(2 * EXP["delta_apoapse_rel_error"])
    assert rows["delta_apoapse_m"]["estimates"] == 39
    assert "slack_events_pass" not in rows  # no estimate, no spread
    report.make_report(acc_campaign)
    index = (acc_campaign / "plots" / "index.md").read_text()
    assert "accuracy target met (`accuracy_met`): 38 of 40 rows (not met: 1, no value: 1)" in index
    assert "needed refinements (`refinements` > 0): 20 of 40 rows" in index
    assert "| `delta_apoapse_m` | 39 | 0.1 % | – | 0.2 % |" in index


def _capture_axes(monkeypatch):
    axes = []
    real_save = report.save

    def capture(fig, path):
        axes.extend(fig.axes)
        real_save(fig, path)

    monkeypatch.setattr(report, "save", capture)
    return axes


@pytest.mark.parametrize("with_error", [True, False])
def test_plots_with_and_without_error_columns(tmp_path, monkeypatch, with_error):
    d = synthetic.make_accuracy_campaign(tmp_path / "c", with_error=with_error)
    runs, meta = aio.read_runs(d), aio.read_campaign_meta(d)
    names = set(report.expected_plots(runs, meta))
    assert {"peak_strain_heatmap.png", "peak_strain_vs_segments.png", "delta_apoapse_vs_rho_b.png"} <= names
    paths = report.make_report(d)
    assert {p.name for p in paths} == names
    assert_pngs(d / "plots", names)
    index = (d / "plots" / "index.md").read_text()
    if not with_error:
        assert "No error estimates in this table" in index

    ok = report.ok_values(runs)
    axes = _capture_axes(monkeypatch)
    report.draw_against(ok, "tether_length_m", ["delta_apoapse_m"], tmp_path / "a.png", {})
    bars = [c for c in axes[0].containers if isinstance(c, ErrorbarContainer)]
    labels = axes[0].get_legend_handles_labels()[1]
    assert len(bars) == (1 if with_error else 0)
    assert any("error estimate" in lb for lb in labels) == with_error
    assert any("spread" in lb for lb in labels) == with_error
    # one value per x: every run's own estimate
    one = ok.filter((pl.col("segments") == 6) & (pl.col("rho_b") == 0.8) & (pl.col("periapse_altitude_m") == 190e3)
                    & (pl.col("tether_diameter_m") == 1.5e-3))
    axes.clear()
    report.draw_against(one, "tether_length_m", ["delta_apoapse_m"], tmp_path / "b.png", {})
    assert sum(isinstance(c, ErrorbarContainer) for c in axes[0].containers) == (1 if with_error else 0)


def test_heatmap_marks_the_straddling_cell_undecided(acc_campaign):
    runs, meta = aio.read_runs(acc_campaign), aio.read_campaign_meta(acc_campaign)
    ok = report.ok_values(runs).filter(pl.col("periapse_altitude_m") == 200e3)
    e, lo, hi = report._grid_error(ok, "peak_strain_exit_1000s", "peak_strain_exit_1000s_error_est")
    # rows: diameter 1, 1.2, 1.5 mm; columns: length 100, 120, 150 km
    assert hi[0, 0] == pytest.approx(0.031) and lo[0, 0] == pytest.approx(0.027)  # S: undecided
    assert e[0, 0] == pytest.approx(0.002)  # the estimate of the cell's max run
    assert lo[0, 1] == pytest.approx(0.031)  # F: fails
    assert hi[2, 0] == pytest.approx(0.0145)  # P: passes
    e0, lo0, hi0 = report._grid_error(ok, "peak_strain_exit_1000s", None)
    assert (lo0[0, 0], hi0[0, 0]) == (pytest.approx(0.029), pytest.approx(0.029))


@pytest.mark.parametrize("with_error", [True, False])
def test_scatter_draws_per_run_bars_only_where_estimates_exist(tmp_path, monkeypatch, with_error):
    import numpy as np

    n = 60  # more distinct x than GROUPED_MAX_DISTINCT: a scatter
    x = np.linspace(0.5, 1.5, n)
    cols = {"density_scale": x, "peak_strain_pass": 0.01 + 0.01 * x}
    if with_error:
        cols["peak_strain_pass_error_est"] = np.where(np.arange(n) % 5 == 0, np.nan, 1e-3)
        cols["peak_strain_pass_spread"] = np.full(n, 2e-3)
    axes = _capture_axes(monkeypatch)
    report.draw_against(pl.DataFrame(cols), "density_scale", ["peak_strain_pass"], tmp_path / "s.png", {}, hline=0.03)
    assert (tmp_path / "s.png").stat().st_size > 1000
    bars = [c for c in axes[0].containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == (2 if with_error else 0)
    if with_error:  # NaN estimates draw no bar (never a zero bar): 48 of 60 runs have one
        err_bars = next(c for c in bars if "error estimate" in c.get_label())
        assert len(err_bars.lines[2][0].get_segments()) == n - n // 5
