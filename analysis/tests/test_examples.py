import pytest

from analysis.examples import lightest_design_pandas, lightest_design_polars

from . import synthetic


def test_lightest_design_known_answer(grid_campaign):
    pol = lightest_design_polars(grid_campaign, 0.02)
    pan = lightest_design_pandas(grid_campaign, 0.02)
    # judged on the in-pass peak (0.9 x the whole-run peak; no windows in this table):
    # 20 km x 1 mm reaches 0.0315; 50 km x 1 mm is lighter but had a diverged run;
    # 20 km x 2 mm is the answer.
    for res in (pol, pan):
        assert {k: res[k] for k in synthetic.GRID_ANSWER_002} == synthetic.GRID_ANSWER_002
        assert "segments" not in res and "rho_b" not in res
        assert res["peak_column"] == "peak_strain_pass"
        assert res["tether_mass_kg"] == pytest.approx(synthetic.tether_mass(20e3, 2e-3))
        assert res["max_peak_strain"] == pytest.approx(0.9 * 0.012)
        assert res["numerical_settings"] == {}  # nothing numerical varied
    assert pol == pan


@pytest.mark.parametrize("limit", [0.001, 0.0125, 0.03, 0.05])
def test_polars_and_pandas_agree(grid_campaign, limit):
    assert lightest_design_polars(grid_campaign, limit) == lightest_design_pandas(grid_campaign, limit)


def test_no_design_qualifies(grid_campaign):
    assert lightest_design_polars(grid_campaign, 0.001) is None
    assert lightest_design_pandas(grid_campaign, 0.001) is None
