import json

import polars as pl
import pytest

from analysis import io as aio
from analysis.units import axis_label, display_scale, unit_from_suffix


def test_read_runs_concatenates_parts(grid_campaign):
    runs = aio.read_runs(grid_campaign)
    assert runs.height == 8
    assert len(aio.run_part_files(grid_campaign)) == 2
    assert runs.schema["status"] == pl.Utf8
    assert set(runs.get_column("status")) == {"ok", "diverged", "corrector_failed"}


def test_read_campaign_meta(grid_campaign, tmp_path):
    meta = aio.read_campaign_meta(grid_campaign)
    assert meta["varied"] == ["periapse_altitude_m", "tether_length_m", "tether_diameter_m"]
    assert aio.read_campaign_meta(tmp_path) == {}
    with pytest.raises(FileNotFoundError):
        aio.read_campaign_meta(tmp_path, missing_ok=False)


def test_column_units(grid_campaign):
    part = aio.run_part_files(grid_campaign)[0]
    units = aio.column_units(part)
    assert units["tether_length_m"] == "m"
    assert units["probe_mass_kg"] == "kg"
    assert "status" not in units
    assert aio.column_units(grid_campaign) == units  # campaign directory works too


def test_missing_runs(tmp_path):
    with pytest.raises(FileNotFoundError):
        aio.read_runs(tmp_path)
    (tmp_path / "runs").mkdir()
    with pytest.raises(FileNotFoundError):
        aio.read_runs(tmp_path)


def test_categorical_status_becomes_string(tmp_path):
    (tmp_path / "runs").mkdir()
    df = pl.DataFrame({"status": ["ok", "diverged"], "peak_strain": [0.01, None]}).with_columns(
        pl.col("status").cast(pl.Categorical)
    )
    df.write_parquet(tmp_path / "runs" / "part-00000.parquet")
    (tmp_path / "campaign.json").write_text(json.dumps({}))
    assert aio.read_runs(tmp_path).schema["status"] == pl.Utf8


@pytest.mark.parametrize(
    "col,unit,label",
    [
        ("tether_length_m", "m", "tether length [km]"),
        ("tether_diameter_m", "m", "tether diameter [mm]"),
        ("periapse_altitude_m", "m", "periapse altitude [km]"),
        ("delta_apoapse_m", "m", "Δ apoapse [km]"),
        ("probe_mass_kg", "kg", "probe mass [kg]"),
        ("dt_s", "s", "time step [s]"),
        ("dynamic_pressure_pa", "Pa", "dynamic pressure [Pa]"),
        ("entry_speed_m_per_s", "m/s", "entry speed [m/s]"),
        ("peak_strain", "-", "peak strain [-]"),
        ("segments", "-", "segments (count)"),
    ],
)
def test_units_from_suffix(col, unit, label):
    assert unit_from_suffix(col) == unit
    assert axis_label(col) == label


def test_display_scale():
    assert display_scale("tether_length_m") == (1e-3, "km")
    assert display_scale("tether_diameter_m") == (1e3, "mm")
    assert display_scale("rho_b") == (1.0, "-")
    assert display_scale("mystery", {"mystery": "m"}) == (1.0, "m")


@pytest.mark.parametrize(
    "col,unit,label",
    [
        ("internal_damping_work_j", "J", "internal (material) damping work [J]"),
        ("peak_strain_exit_300s", "-", "peak strain to exit + 300 s [-]"),
        ("peak_strain_exit_1000s_element", "-", "element of peak strain to exit + 1000 s [-]"),
        ("peak_strain_exit_1000s_time_s", "s", "time of peak strain to exit + 1000 s [s]"),
        ("slack_events_exit_300s", "-", "slack events to exit + 300 s (count)"),
        ("exit_1000s_complete", "", "run reached exit + 1000 s"),
        ("delta_v_equivalent_m_per_s", "m/s", "equivalent Δv [m/s]"),
        ("propellant_mass_equivalent_kg", "kg", "equivalent propellant mass [kg]"),
        ("mass_benefit_kg", "kg", "mass benefit (propellant without tether − tether − deployer) [kg]"),
        ("delta_apoapse_m_error_est", "m", "Δ apoapse error estimate [km]"),
        ("peak_strain_exit_300s_spread", "-", "peak strain to exit + 300 s spread (±1 mm periapse) [-]"),
        ("min_probe_altitude_m_spread", "m", "min probe altitude spread (±1 mm periapse) [km]"),
        ("slack_events_pass_error_est", "-", "slack events in pass error estimate (count)"),
        ("accuracy_met", "", "accuracy met"),
        ("refinements", "-", "step halvings for the accuracy target (count)"),
        ("assessment_runs", "-", "runs per row (estimate, refinements, replicas) (count)"),
        ("dt_factor", "-", "time-step factor [-]"),
        ("failure_probability_upper", "-", "failure probability (upper confidence bound) [-]"),
        ("failure_probability_limit", "-", "failure probability limit [-]"),
        ("failures", "-", "failing samples (count)"),
        ("samples", "-", "samples (count)"),
    ],
)
def test_units_of_new_columns(col, unit, label):
    assert unit_from_suffix(col) == unit
    assert axis_label(col) == label


def test_derived_columns_share_the_scale_of_their_quantity():
    assert display_scale("delta_apoapse_m_error_est") == display_scale("delta_apoapse_m") == (1e-3, "km")
    assert display_scale("peak_strain_pass_spread") == (1.0, "-")
