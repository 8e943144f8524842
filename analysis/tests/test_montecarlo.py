"""Monte-Carlo answers per design (issue 34, item 3): samples are grouped by grid point, each
design gets its failure and exceedance counts with Clopper–Pearson intervals, and the lightest
passing design is a design judged on its samples, in the report, the examples and the Pareto
front alike.  The table is ``synthetic.make_mc_design_campaign``: known counts per design."""

from __future__ import annotations

import math
import subprocess
import sys

import polars as pl
import pytest

from analysis import io as aio
from analysis import montecarlo as mc
from analysis import pareto, report
from analysis import quantities as qn
from analysis.examples import lightest_design_pandas, lightest_design_polars
from analysis.stats import clopper_pearson_interval, clopper_pearson_lower, clopper_pearson_upper

from . import synthetic
from .conftest import REPO_ROOT


def binomial_cdf(k, n, p):
    """P(X <= k) for X ~ Bin(n, p), summed term by term."""
    return sum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(k + 1))


@pytest.fixture
def campaign(tmp_path):
    return synthetic.make_mc_design_campaign(tmp_path / "mc")


# --------------------------------------------------------------------------- statistics


def test_clopper_pearson_zero_failures_closed_form():
    # two-sided 95 %: the upper end is the one-sided 97.5 % bound, 1 - 0.025^(1/10)
    lo, hi = clopper_pearson_interval(0, 10, 0.95)
    assert lo == 0.0
    assert hi == pytest.approx(1 - 0.025 ** (1 / 10), abs=1e-12)
    assert hi == pytest.approx(0.30850, abs=5e-6)
    assert clopper_pearson_upper(0, 10, 0.975) == pytest.approx(hi, abs=1e-12)
    for n in (1, 7, 59, 100):
        assert clopper_pearson_upper(0, n, 0.95) == pytest.approx(1 - 0.05 ** (1 / n), abs=1e-12)
        assert clopper_pearson_lower(n, n, 0.95) == pytest.approx(0.05 ** (1 / n), abs=1e-12)


@pytest.mark.parametrize("k,n", [(0, 10), (1, 10), (3, 10), (1, 100), (40, 100), (59, 60), (60, 60)])
def test_clopper_pearson_symmetric_in_k_and_n_minus_k(k, n):
    lo, hi = clopper_pearson_interval(k, n)
    lo2, hi2 = clopper_pearson_interval(n - k, n)
    assert lo == pytest.approx(1 - hi2, abs=1e-11)
    assert hi == pytest.approx(1 - lo2, abs=1e-11)
    assert clopper_pearson_lower(k, n) == pytest.approx(1 - clopper_pearson_upper(n - k, n), abs=1e-11)


@pytest.mark.parametrize("k,n,c", [(1, 10, 0.95), (1, 100, 0.95), (2, 100, 0.95), (3, 100, 0.9), (40, 100, 0.99)])
def test_one_sided_bounds_back_substituted_into_the_binomial(k, n, c):
    # upper: P(X <= k | p_u) = 1 - c ; lower: P(X >= k | p_l) = 1 - c
    assert binomial_cdf(k, n, clopper_pearson_upper(k, n, c)) == pytest.approx(1 - c, abs=1e-9)
    assert 1 - binomial_cdf(k - 1, n, clopper_pearson_lower(k, n, c)) == pytest.approx(1 - c, abs=1e-9)


def test_one_sided_bounds_known_values_and_edges():
    # docs/sizing.md and src/stats.rs: 1 of 100 -> 0.0466, 2 of 100 -> 0.0616, 1 of 10 -> 0.3942
    assert clopper_pearson_upper(1, 100) == pytest.approx(0.0466, abs=5e-5)
    assert clopper_pearson_upper(2, 100) == pytest.approx(0.0616, abs=5e-5)
    assert clopper_pearson_upper(1, 10) == pytest.approx(0.3942, abs=5e-5)
    assert clopper_pearson_upper(5, 5) == 1.0 and clopper_pearson_lower(0, 5) == 0.0
    with pytest.raises(ValueError):
        clopper_pearson_upper(3, 2)
    with pytest.raises(ValueError):
        clopper_pearson_upper(1, 10, confidence=1.0)


def test_risk_rule_and_samples_needed():
    risk = mc.Risk()
    n = risk.samples_needed()
    assert n == math.ceil(math.log(0.05) / math.log(0.95)) == 59
    assert mc.grid_point_verdict(0, n, risk)["verdict"] == "pass"
    assert mc.grid_point_verdict(0, n - 1, risk)["verdict"] == "undecided"
    assert mc.grid_point_verdict(1, 100, risk)["verdict"] == "pass"  # 0.0466 < 0.05
    assert mc.grid_point_verdict(2, 100, risk)["verdict"] == "undecided"  # 0.0616
    assert mc.grid_point_verdict(40, 100, risk)["verdict"] == "fail"  # lower bound 0.32 >= 0.05
    for bad in (0.0, 1.0, -0.1, 2, "x"):
        with pytest.raises(ValueError):
            mc.risk_from({}, max_failure_probability=bad)
    with pytest.raises(ValueError, match="confidence"):
        mc.risk_from({"confidence": 1.5})
    assert mc.risk_from({"max_failure_probability": 0.1}).max_failure_probability == 0.1


# --------------------------------------------------------------------------- grouping


def test_monte_carlo_table_detection(campaign, grid_campaign, tmp_path):
    runs = aio.read_runs(campaign)
    assert mc.is_monte_carlo_table(runs) and mc.is_monte_carlo_table(runs.to_pandas())
    assert not mc.is_monte_carlo_table(aio.read_runs(grid_campaign))  # no grid_index
    acc = aio.read_runs(synthetic.make_accuracy_campaign(tmp_path / "a"))
    assert not mc.is_monte_carlo_table(acc)  # one sample per grid point


def test_design_columns_exclude_samples_and_dispersions(campaign):
    runs = aio.read_runs(campaign)
    varied = aio.read_campaign_meta(campaign)["varied"]
    cols = mc.design_columns(runs, varied)
    assert "tether_diameter_m" in cols
    assert "sample" not in cols and not set(synthetic.MC_DISPERSED) & set(cols)
    assert set(mc.dispersed_columns(runs, varied)) == set(synthetic.MC_DISPERSED)
    # pandas sees the same
    assert mc.design_columns(runs.to_pandas(), varied) == cols


# --------------------------------------------------------------------------- report


def _expected(diameter):
    counts = synthetic.MC_DESIGNS[diameter]
    k, n = synthetic.mc_design_failures(diameter), synthetic.MC_SAMPLES
    lo, hi = clopper_pearson_interval(k, n)
    return counts, k, n, lo, hi


def test_report_failure_and_exceedance_per_design(campaign):
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    failure, exceed = report.monte_carlo_tables(runs, meta)
    assert failure.height == len(synthetic.MC_DESIGNS)
    for row in failure.iter_rows(named=True):
        counts, k, n, lo, hi = _expected(row["tether_diameter_m"])
        assert (row["runs"], row["failures"]) == (n, k)
        for kind in ("fail", "undecided", "run_failed"):
            assert row[kind] == counts.get(kind, 0)
        assert row["pass"] == n - k and row["no_value"] == 0
        assert row["p_hat"] == k / n
        assert (row["lo"], row["hi"]) == pytest.approx((lo, hi), abs=1e-12)
        assert row["upper"] == pytest.approx(clopper_pearson_upper(k, n), abs=1e-12)
        assert row["verdict"] == synthetic.MC_VERDICTS[row["tether_diameter_m"]]
    # exceedance of the strain limit: the failing samples (0.04), not the undecided ones
    # (0.029 < 0.03), over the ok samples
    surv = exceed.filter(pl.col("quantity") == "strain_limit_exceeded")
    for row in surv.iter_rows(named=True):
        counts = synthetic.MC_DESIGNS[row["tether_diameter_m"]]
        k, n = counts.get("fail", 0), synthetic.MC_SAMPLES - counts.get("run_failed", 0)
        assert (row["exceeded"], row["runs"]) == (k, n)
        assert (row["lo"], row["hi"]) == pytest.approx(clopper_pearson_interval(k, n), abs=1e-12)


def test_report_index_per_design_table_and_pooled_label(campaign):
    report.make_report(campaign)
    index = (campaign / "plots" / "index.md").read_text()
    assert "## Monte Carlo per design" in index
    for g, diameter in enumerate(synthetic.MC_DESIGNS):
        counts, k, n, lo, hi = _expected(diameter)
        breakdown = f"{k} ({counts.get('fail', 0)} / {counts.get('undecided', 0)} / {counts.get('run_failed', 0)} / 0)"
        row = (f"| tether diameter {diameter * 1e3:g} mm | {g} | {n} | {breakdown} | {k / n:.4g} | "
               f"[{lo:.4g}, {hi:.4g}] | {clopper_pearson_upper(k, n):.4g} | {synthetic.MC_VERDICTS[diameter]} |")
        assert row in index, row
    assert "## Exceedance probabilities (pooled over all designs)" in index
    assert "**Pooled**" in index
    n = len(synthetic.MC_DESIGNS)
    assert f"(ok runs, pooled over all {n} designs)." in index  # the histograms' caption
    # the lightest passing design is the 2 mm design, with its samples counted
    line = next(ln for ln in index.splitlines() if ln.startswith("- Lightest passing design"))
    assert "**tether diameter 2 mm**" in line and "1 of its 100 samples fail" in line
    assert "sample" not in line.split("**")[1]


def test_report_design_table_is_per_design(campaign):
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    designs = report.design_table(runs, meta)
    assert designs.height == len(synthetic.MC_DESIGNS)
    assert "sample" not in designs.columns and not set(synthetic.MC_DISPERSED) & set(designs.columns)
    got = {r["tether_diameter_m"]: (r["verdict"], r["failures"], r["settings"]) for r in designs.iter_rows(named=True)}
    assert got == {d: (synthetic.MC_VERDICTS[d], synthetic.mc_design_failures(d), synthetic.MC_SAMPLES)
                   for d in synthetic.MC_DESIGNS}
    assert designs.get_column("discretisation_spread").null_count() == designs.height  # not applicable


def test_grid_tables_get_no_monte_carlo_section(grid_campaign, tmp_path):
    for d in (grid_campaign, synthetic.make_accuracy_campaign(tmp_path / "a")):
        report.make_report(d)
        index = (d / "plots" / "index.md").read_text()
        assert "Monte Carlo per design" not in index and "pooled" not in index.lower()
        assert "mc_design_failure.png" not in index


def test_design_failure_figure_draws_the_counts(campaign, tmp_path):
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    failure, _ = report.monte_carlo_tables(runs, meta)
    fig = report.draw_mc_design_failure(failure, tmp_path / "f.png", mc.risk_from(meta), {})
    assert (tmp_path / "f.png").is_file()
    ax = fig.axes[0]
    heights = [b.get_height() for b in ax.patches]
    want = [synthetic.mc_design_failures(d) / synthetic.MC_SAMPLES for d in synthetic.MC_DESIGNS]
    assert heights == pytest.approx(want, abs=1e-15)
    risk_lines = [ln for ln in ax.get_lines() if list(ln.get_ydata()) == [0.05, 0.05]]
    assert len(risk_lines) == 1
    bounds = next(ln for ln in ax.get_lines() if ln.get_marker() == "v").get_ydata()
    assert list(bounds) == pytest.approx(failure.get_column("upper").to_list())


# --------------------------------------------------------------------------- the answer


def test_lightest_passing_design_is_a_design_everywhere(campaign):
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    answer = synthetic.MC_LIGHTEST_DIAMETER
    for res in (lightest_design_polars(campaign, synthetic.MC_LIMIT),
                lightest_design_pandas(campaign, synthetic.MC_LIMIT)):
        assert res["tether_diameter_m"] == answer
        assert "sample" not in res and not set(synthetic.MC_DISPERSED) & set(res)
        assert (res["runs"], res["failures"], res["grid_points"]) == (synthetic.MC_SAMPLES, 1, 1)
        assert res["max_failure_upper"] == pytest.approx(clopper_pearson_upper(1, synthetic.MC_SAMPLES))
        assert res["discretisation_spread"] is None
    assert lightest_design_polars(campaign, synthetic.MC_LIMIT) == lightest_design_pandas(campaign, synthetic.MC_LIMIT)
    designs, _, keys = pareto.pareto(runs, meta)
    assert "sample" not in keys
    verdicts = {r["tether_diameter_m"]: r["verdict"] for r in designs.iter_rows(named=True)}
    assert verdicts == synthetic.MC_VERDICTS  # strength / E = the same 0.03 in this table
    front = designs.filter(pl.col("on_mass_front")).get_column("tether_diameter_m").to_list()
    assert min(front) == answer
    lightest = designs.filter(pl.col("verdict") == "pass").sort("tether_mass_kg").row(0, named=True)
    assert lightest["tether_diameter_m"] == answer and lightest["failures"] == 1


def test_a_passing_sample_does_not_make_its_failing_design_pass(campaign):
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    light = min(synthetic.MC_DESIGNS)
    # the lightest design has samples that pass on their own: grouped per sample (the old
    # rule, `sample` in the design keys) one of them would be the lightest passing "design"
    verdict = qn.survival_verdicts(runs, synthetic.MC_LIMIT)
    own = runs.with_columns(pl.Series("v", verdict.astype(str))).filter(pl.col("tether_diameter_m") == light)
    assert (own.get_column("v") == "pass").sum() == synthetic.MC_SAMPLES - synthetic.mc_design_failures(light)
    assert "sample" in qn.design_keys(runs)
    # grouped by grid point, it fails everywhere
    assert report.design_table(runs, meta).filter(pl.col("tether_diameter_m") == light).get_column("verdict").item() == "fail"
    designs, _, _ = pareto.pareto(runs, meta)
    assert designs.filter(pl.col("tether_diameter_m") == light).get_column("verdict").item() == "fail"
    assert lightest_design_polars(campaign, synthetic.MC_LIMIT)["tether_diameter_m"] != light


def test_one_passing_sample_alone_passes_nothing(tmp_path):
    """A single design whose sample 0 passes and the 99 others fail: no passing design."""
    src = synthetic.make_mc_design_campaign(tmp_path / "src")
    runs = aio.read_runs(src).filter(pl.col("grid_index") == 0)
    rows = [{**r, "status": "ok", "peak_strain_exit_1000s": 0.015 if r["sample"] == 0 else 0.04,
             "exit_1000s_complete": True} for r in runs.iter_rows(named=True)]
    d = synthetic.write_campaign(tmp_path / "one", rows, aio.read_campaign_meta(src))
    assert lightest_design_polars(d, synthetic.MC_LIMIT) is None
    assert lightest_design_pandas(d, synthetic.MC_LIMIT) is None
    designs, _, _ = pareto.pareto(aio.read_runs(d), aio.read_campaign_meta(d))
    assert designs.height == 1 and designs.get_column("verdict").item() == "fail"
    assert not designs.get_column("on_mass_front").any()
    report.make_report(d)
    assert "- Lightest passing design: none passes." in (d / "plots" / "index.md").read_text()


def test_risk_setting_moves_the_answer_the_same_way(campaign):
    """At a 20 % risk the 1.5 mm design (3/100, upper bound 0.0757) passes in all three."""
    runs, meta = aio.read_runs(campaign), aio.read_campaign_meta(campaign)
    assert lightest_design_polars(campaign, 0.03, max_failure_probability=0.2)["tether_diameter_m"] == 1.5e-3
    assert lightest_design_pandas(campaign, 0.03, max_failure_probability=0.2)["tether_diameter_m"] == 1.5e-3
    designs = report.design_table(runs, {**meta, "max_failure_probability": 0.2})
    assert designs.filter(pl.col("verdict") == "pass").row(0, named=True)["tether_diameter_m"] == 1.5e-3
    pdesigns, _, _ = pareto.pareto(runs, meta, risk=mc.Risk(0.2))
    assert pdesigns.filter(pl.col("verdict") == "pass").sort("tether_mass_kg").row(0, named=True)[
        "tether_diameter_m"] == 1.5e-3


@pytest.mark.parametrize("module", ["analysis.report", "analysis.pareto"])
def test_bad_risk_is_a_clear_error(campaign, module):
    res = subprocess.run([sys.executable, "-m", module, str(campaign), "--confidence", "1.5", "--quiet"],
                         cwd=REPO_ROOT, capture_output=True, text=True)
    assert res.returncode == 2
    assert "confidence must be a number in (0, 1)" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("other_grid_point,verdict", [(3, "pass"), (1, "undecided"), (0, "fail")])
def test_a_design_at_two_settings_passes_only_if_both_grid_points_pass(tmp_path, other_grid_point, verdict):
    """The 2 mm design at 24 segments (grid point 2: 1/100, passes) and at 48 segments, where
    its samples are those of another grid point relabelled (3: 0/100 passes, 1: 3/100
    undecided, 0: 40/100 fails): the design's verdict is the worse of the two."""
    src = synthetic.make_mc_design_campaign(tmp_path / "src")
    runs = aio.read_runs(src)
    mass = synthetic.tether_mass(180e3, 2e-3)
    rows = [r for r in runs.iter_rows(named=True) if r["grid_index"] == 2]
    rows += [{**r, "grid_index": 9, "segments": 48, "tether_diameter_m": 2e-3, "tether_mass_kg": mass}
             for r in runs.iter_rows(named=True) if r["grid_index"] == other_grid_point]
    meta = {**aio.read_campaign_meta(src), "varied": ["tether_diameter_m", "segments", *synthetic.MC_DISPERSED]}
    d = synthetic.write_campaign(tmp_path / "two", rows, meta)
    runs, meta = aio.read_runs(d), aio.read_campaign_meta(d)
    failures = 1 + synthetic.mc_design_failures(list(synthetic.MC_DESIGNS)[other_grid_point])
    designs = report.design_table(runs, meta)
    assert designs.height == 1
    row = designs.row(0, named=True)
    assert (row["verdict"], row["grid_points"], row["failures"]) == (verdict, 2, failures)
    assert list(row["segments_values"]) == [24, 48]
    pdesigns, _, keys = pareto.pareto(runs, meta)
    assert "segments" not in keys and pdesigns.height == 1
    assert (pdesigns.get_column("verdict").item(), pdesigns.get_column("failures").item()) == (verdict, failures)
    for res in (lightest_design_polars(d, synthetic.MC_LIMIT), lightest_design_pandas(d, synthetic.MC_LIMIT)):
        if verdict == "pass":
            assert (res["tether_diameter_m"], res["grid_points"], res["failures"]) == (2e-3, 2, failures)
            assert res["numerical_settings"] == {"segments": [24, 48]}
        else:
            assert res is None
    failure, _ = report.monte_carlo_tables(runs, meta)
    assert failure.get_column("segments").to_list() == [24, 48]  # one row per grid point
