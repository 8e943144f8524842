"""Units and axis labels derived from column names.

Column names carry their SI unit as a suffix (``tether_length_m``,
``probe_mass_kg``, ``entry_speed_m_per_s``, ...).  This module turns a column
name into a human label and a display scale: lengths such as altitudes and
tether lengths are shown in km, diameters in mm, stresses in MPa, and the label
states the displayed unit.

Derived columns are labelled from the quantity they refer to:

- snap-load windows ``peak_strain_exit_{W}s`` ("peak strain to exit + W s"),
  ``peak_strain_exit_{W}s_element``, ``peak_strain_exit_{W}s_time_s``,
  ``slack_events_exit_{W}s`` (count), ``exit_{W}s_complete`` (bool);
- per-run error estimates ``{q}_error_est`` and chaotic spreads ``{q}_spread``
  carry the unit and display scale of ``q`` ("Δ apoapse error estimate [km]");
- the accuracy bookkeeping: ``accuracy_met`` (flag), ``refinements`` (count of step
  halvings) and ``assessment_runs`` (count of runs behind one row).
"""

from __future__ import annotations

import re
from collections.abc import Mapping

# Longest suffixes first so that ``_m_per_s`` wins over ``_s`` and ``_m``.
SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_kg_per_m3", "kg/m³"),
    ("_m_per_s2", "m/s²"),
    ("_m_per_s", "m/s"),
    ("_rad_per_s", "rad/s"),
    ("_kg", "kg"),
    ("_pa", "Pa"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_n", "N"),
    ("_j", "J"),
    ("_w", "W"),
    ("_s", "s"),
    ("_m", "m"),
)

#: Columns that are dimensionless although their names carry no unit suffix.
DIMENSIONLESS = frozenset(
    {
        "peak_strain",
        "peak_strain_pass",
        "rho_b",
        "density_scale",
        "omega_dt",
        "omega_dt_exact",
        "energy_growth_max",
        "integrator_dt_limit_multiple",
        "strain_limit",
        "dt_factor",
        "energy_balance_rel",
        "energy_drift_rel",
        # Probability sizing (`aerotether size`, criterion = "probability").
        "failure_probability_upper",
        "failing_failure_probability_upper",
        "failure_probability_limit",
        "confidence",
    }
)

#: Columns that are counts.
COUNTS = frozenset(
    {
        "segments",
        "slack_events",
        "slack_events_pass",
        "slack_flip_run_max",
        "steps",
        "step_retries",
        "force_evaluations",
        "failures",
        "failing_failures",
        "samples",
        "refinements",
        "assessment_runs",
    }
)

#: Boolean flags (no unit).
FLAGS = frozenset({"accuracy_met", "strain_limit_exceeded", "strength_exceeded"})

#: Wrappers of a base quantity: ``{q}_error_est`` and ``{q}_spread`` share q's unit.
DERIVED_SUFFIXES: Mapping[str, str] = {
    "_error_est": "error estimate",
    "_spread": "spread (±1 mm periapse)",
}

_WINDOW_RE = re.compile(r"^(?P<head>peak_strain|slack_events)_exit_(?P<w>\d+)s(?P<tail>_element|_time_s)?$")
_COMPLETE_RE = re.compile(r"^exit_(?P<w>\d+)s_complete$")

#: Readable names for columns whose plain underscore-to-space form reads badly.
PRETTY_NAMES: Mapping[str, str] = {
    "delta_apoapse_m": "Δ apoapse",
    "rho_b": "ρ_b (high-frequency spectral radius)",
    "omega_dt": "Ω = ω_max·Δt",
    "omega_dt_exact": "Ω = ω_exact·Δt",
    "integrator_dt_limit_multiple": "Δt / stability limit",
    "energy_growth_max": "energy rise / internal energy",
    "slack_flip_run_max": "longest slack/taut flip run",
    "peak_strain": "peak strain",
    "peak_strain_pass": "peak strain in pass",
    "slack_events_pass": "slack events in pass",
    "min_probe_altitude_m": "min probe altitude",
    "dt_s": "time step",
    "dt_factor": "time-step factor",
    "internal_damping_work_j": "internal (material) damping work",
    "delta_v_equivalent_m_per_s": "equivalent Δv",
    "propellant_mass_equivalent_kg": "equivalent propellant mass",
    "mass_benefit_kg": "mass benefit (propellant without tether − tether − deployer)",
    "tether_mass_kg": "tether mass",
    "accuracy_met": "accuracy met",
    "failure_probability_upper": "failure probability (upper confidence bound)",
    "failing_failure_probability_upper": "failure probability bound at the failing diameter",
    "failure_probability_limit": "failure probability limit",
    "failing_failures": "failing samples at the failing diameter",
    "failures": "failing samples",
    "refinements": "step halvings for the accuracy target",
    "assessment_runs": "runs per row (estimate, refinements, replicas)",
}

_KM_HINTS = ("altitude", "apoapse", "periapse", "length", "radius", "distance", "range")
_MM_HINTS = ("diameter", "thickness")
_MPA_HINTS = ("stress", "strength", "modulus")


def split_derived(column: str) -> tuple[str, str | None]:
    """``(base, suffix)`` for ``{q}_error_est`` / ``{q}_spread`` columns
    (``("delta_apoapse_m", "_error_est")``), else ``(column, None)``."""
    for suffix in DERIVED_SUFFIXES:
        if column.endswith(suffix) and len(column) > len(suffix):
            return column[: -len(suffix)], suffix
    return column, None


def is_count(column: str) -> bool:
    """Counts: the ``COUNTS`` set, ``slack_events_exit_{W}s`` and the error
    estimate / spread of a count."""
    base, _ = split_derived(column)
    if base in COUNTS:
        return True
    m = _WINDOW_RE.match(base)
    return bool(m and m["head"] == "slack_events" and not m["tail"])


def _is_dimensionless(column: str) -> bool:
    base, _ = split_derived(column)
    if base in DIMENSIONLESS:
        return True
    m = _WINDOW_RE.match(base)
    return bool(m and (m["tail"] == "_element" or (m["head"] == "peak_strain" and not m["tail"])))


def unit_from_suffix(column: str) -> str | None:
    """SI unit encoded in the column-name suffix; ``"-"`` for known
    dimensionless columns and counts; ``""`` for boolean flags; ``None`` when
    nothing is recognised.  ``{q}_error_est`` and ``{q}_spread`` have q's unit."""
    base, suffix = split_derived(column)
    if suffix is not None:
        return unit_from_suffix(base)
    if column in FLAGS or _COMPLETE_RE.match(column):
        return ""
    if _is_dimensionless(column) or is_count(column):
        return "-"
    lower = column.lower()
    for suffix, unit in SUFFIX_UNITS:
        if lower.endswith(suffix):
            return unit
    return None


def strip_unit_suffix(column: str) -> str:
    lower = column.lower()
    if _is_dimensionless(column) or is_count(column) or column in FLAGS:
        return column
    for suffix, _ in SUFFIX_UNITS:
        if lower.endswith(suffix):
            return column[: -len(suffix)]
    return column


def display_scale(column: str, units: Mapping[str, str] | None = None) -> tuple[float, str | None]:
    """``(factor, unit)`` so that ``value * factor`` is expressed in ``unit``.

    Lengths describing altitudes, orbits and tether lengths are shown in km,
    diameters in mm, stresses in MPa; everything else in its SI unit.  When the
    suffix says nothing, the Arrow field metadata unit (``units[column]``) is used.
    """
    base, suffix = split_derived(column)
    if suffix is not None:
        return display_scale(base, units)
    unit = unit_from_suffix(column)
    if unit is None and units is not None:
        unit = units.get(column)
    lower = column.lower()
    if unit == "m":
        if any(h in lower for h in _MM_HINTS):
            return 1e3, "mm"
        if any(h in lower for h in _KM_HINTS) or lower.startswith("pos_"):
            return 1e-3, "km"
        return 1.0, "m"
    if unit == "Pa" and any(h in lower for h in _MPA_HINTS):
        return 1e-6, "MPa"
    return 1.0, unit


def pretty_name(column: str) -> str:
    base, suffix = split_derived(column)
    if suffix is not None:
        return f"{pretty_name(base)} {DERIVED_SUFFIXES[suffix]}"
    if column in PRETTY_NAMES:
        return PRETTY_NAMES[column]
    m = _WINDOW_RE.match(column)
    if m:
        what = "peak strain" if m["head"] == "peak_strain" else "slack events"
        name = f"{what} to exit + {m['w']} s"
        if m["tail"] == "_element":
            return f"element of {name}"
        if m["tail"] == "_time_s":
            return f"time of {name}"
        return name
    m = _COMPLETE_RE.match(column)
    if m:
        return f"run reached exit + {m['w']} s"
    return strip_unit_suffix(column).replace("_", " ")


def axis_label(column: str, units: Mapping[str, str] | None = None) -> str:
    """Axis label with the displayed unit, e.g. ``"tether length [km]"``,
    ``"tether diameter [mm]"``, ``"peak strain [-]"``, ``"segments (count)"``."""
    name = pretty_name(column)
    if is_count(column):
        return f"{name} (count)"
    _, unit = display_scale(column, units)
    if unit is None or unit == "":
        return name
    if unit in ("-", "1"):
        return f"{name} [-]"
    return f"{name} [{unit}]"


def format_value(column: str, value, units: Mapping[str, str] | None = None) -> str:
    """Short text for a parameter value in its display unit (``"110 km"``)."""
    factor, unit = display_scale(column, units)
    try:
        v = float(value) * factor
    except (TypeError, ValueError):
        return str(value)
    text = f"{v:.4g}"
    if unit and unit not in ("-", "1"):
        text += f" {unit}"
    return text


__all__ = [
    "COUNTS",
    "DERIVED_SUFFIXES",
    "DIMENSIONLESS",
    "FLAGS",
    "SUFFIX_UNITS",
    "axis_label",
    "display_scale",
    "format_value",
    "is_count",
    "pretty_name",
    "split_derived",
    "strip_unit_suffix",
    "unit_from_suffix",
]
