import json
import subprocess
import sys

import polars as pl

from analysis import io as aio
from analysis import report

from .conftest import REPO_ROOT

GRID_EXPECTED = {
    "status_counts.png",
    "peak_strain_heatmap.png",
    *(
        f"{kind}_vs_{p}.png"
        for kind in ("peak_strain", "delta_apoapse", "slack_events")
        for p in ("periapse_altitude_m", "tether_length_m", "tether_diameter_m")
    ),
}


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "analysis.report", *map(str, args)],
        cwd=REPO_ROOT, capture_output=True, text=True, check=True,
    )


def assert_pngs(out, names):
    for name in names:
        path = out / name
        assert path.is_file(), f"missing {name}"
        assert path.stat().st_size > 1000, f"{name} is (nearly) empty"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_grid_report_cli(grid_campaign):
    run_cli(grid_campaign, "--quiet")
    out = grid_campaign / "plots"
    expected = report.expected_plots(aio.read_runs(grid_campaign), aio.read_campaign_meta(grid_campaign))
    assert set(expected) == GRID_EXPECTED
    assert_pngs(out, expected)
    assert {p.name for p in out.glob("*.png")} == GRID_EXPECTED
    index = (out / "index.md").read_text()
    for name in expected:
        assert f"[{name}]({name})" in index
    # status table and exceedance table
    assert "| ok | 6 |" in index
    assert "| diverged | 1 |" in index
    assert "| corrector_failed | 1 |" in index
    assert "strain_limit_exceeded" in index and "Wilson" in index


def test_grid_report_out_option(grid_campaign, tmp_path):
    out = tmp_path / "elsewhere"
    run_cli(grid_campaign, "--out", out)
    assert (out / "index.md").is_file()
    assert_pngs(out, GRID_EXPECTED)


def test_varied_inferred_when_missing(tmp_path):
    from . import synthetic

    d = synthetic.make_grid_campaign(tmp_path / "g", with_varied=False)
    runs, meta = aio.read_runs(d), aio.read_campaign_meta(d)
    assert "varied" not in meta
    assert report.varied_parameters(runs, meta) == [
        "periapse_altitude_m", "tether_length_m", "tether_diameter_m",
    ]
    paths = report.make_report(d)
    assert {p.name for p in paths} == GRID_EXPECTED


def test_mc_report(mc_campaign):
    paths = report.make_report(mc_campaign)
    names = {p.name for p in paths}
    assert {"mc_histograms.png", "mc_exceedance.png", "status_counts.png"} <= names
    assert "peak_strain_vs_density_scale.png" in names
    assert "peak_strain_heatmap.png" not in names  # length and diameter are fixed
    assert_pngs(mc_campaign / "plots", names)
    index = (mc_campaign / "plots" / "index.md").read_text()
    assert "mc_exceedance.png" in index and "strength_exceeded" in index


def test_exceedance_table_uses_ok_runs_only(mc_campaign):
    runs = aio.read_runs(mc_campaign)
    table = report.exceedance_table(runs, aio.read_campaign_meta(mc_campaign))
    ok = runs.filter(pl.col("status") == "ok")
    row = table.filter(pl.col("quantity") == "strain_limit_exceeded").row(0, named=True)
    assert row["runs"] == ok.height
    assert row["exceeded"] == int(ok.get_column("strain_limit_exceeded").sum())
    assert row["lo"] <= row["p_hat"] <= row["hi"]


def test_exceedance_derived_from_peak_strain(grid_campaign):
    runs = aio.read_runs(grid_campaign).drop("strain_limit_exceeded")
    table = report.exceedance_table(runs, {"strain_limit": 0.02})
    row = table.filter(pl.col("quantity") == "strain_limit_exceeded").row(0, named=True)
    assert (row["exceeded"], row["runs"]) == (2, 6)  # 0.035 and 0.022 exceed 0.02


def test_monte_carlo_detection():
    assert report.is_monte_carlo({"kind": "monte_carlo"})
    assert report.is_monte_carlo({"samples": 64})
    assert not report.is_monte_carlo({"kind": "grid", "samples": 1})
    assert not report.is_monte_carlo({})


def test_status_counts_order(grid_campaign):
    counts = report.status_counts(aio.read_runs(grid_campaign))
    assert counts.get_column("status").to_list()[0] == "ok"
    assert counts.get_column("runs").sum() == 8


def test_all_failed_campaign_still_reports(tmp_path):
    d = tmp_path / "bad"
    (d / "runs").mkdir(parents=True)
    pl.DataFrame(
        {"status": ["diverged", "surface_impact"], "tether_length_m": [1e4, 2e4], "peak_strain": [None, None]},
        schema={"status": pl.Utf8, "tether_length_m": pl.Float64, "peak_strain": pl.Float64},
    ).write_parquet(d / "runs" / "part-00000.parquet")
    (d / "campaign.json").write_text(json.dumps({"varied": ["tether_length_m"]}))
    paths = report.make_report(d)
    assert [p.name for p in paths] == ["status_counts.png"]
    assert "| diverged | 1 |" in (d / "plots" / "index.md").read_text()


def test_many_periapses_and_categorical_parameter(tmp_path):
    """Heat map bins >12 periapse altitudes into panels; a string parameter gets a categorical axis."""
    import itertools

    rows = [
        {
            "status": "ok",
            "periapse_altitude_m": 100e3 + 1e3 * k,
            "tether_length_m": length,
            "tether_diameter_m": diam,
            "atmosphere": atm,
            "peak_strain": 0.01 * (length / 1e4) / (diam / 1e-3) * (1 + 0.02 * k),
            "delta_apoapse_m": -1e5 * (1 + k),
        }
        for k, length, diam, atm in itertools.product(range(20), (1e4, 2e4, 3e4), (1e-3, 2e-3), ("cold", "warm"))
    ]
    d = tmp_path / "many"
    (d / "runs").mkdir(parents=True)
    pl.DataFrame(rows).write_parquet(d / "runs" / "part-00000.parquet")
    (d / "campaign.json").write_text(
        json.dumps({"varied": ["periapse_altitude_m", "tether_length_m", "tether_diameter_m", "atmosphere"]})
    )
    names = {p.name for p in report.make_report(d)}
    assert {"peak_strain_heatmap.png", "peak_strain_vs_atmosphere.png", "delta_apoapse_vs_atmosphere.png"} <= names
    assert "slack_events_vs_atmosphere.png" not in names  # no slack columns in this campaign
    for name in names:
        assert (d / "plots" / name).stat().st_size > 1000
