//! What a multi-pass run reports (issue 31, item 3; the driver is [`crate::run::aerobraking`]): one [`PassRow`] per pass (the passes
//! table), the campaign's totals on the run row ([`CampaignRecord`], columns when the layout has
//! `[aerobraking]`), and how the run row's existing columns are folded from its passes
//! ([`fold_pass`]: the run's worst pass is the run's value).

use super::summary::{Part, SummaryLayout};
use super::{RunSummary, Status};
use crate::column::{Column, ColumnSpec, Columns, Value, specs_of, values_of};

/// One pass of a multi-pass run: a row of `passes.parquet` (with the campaign's `run_id`).
#[derive(Debug, Clone, PartialEq)]
pub struct PassRow {
    /// Pass number, from 1.
    pub pass: u64,
    /// Start of the pass's segment (the apoapse before it, or the run's start) [s].
    pub start_time: f64,
    /// End of the segment (the apoapse after it, or where the run stopped) [s].
    pub end_time: f64,
    /// The centre of mass's osculating periapse altitude at the segment's start, after the
    /// manoeuvre before it [m].
    pub periapse_altitude: f64,
    /// Osculating apoapse altitude at the start [m].
    pub apoapse_before: f64,
    /// Osculating apoapse altitude at the end [m].
    pub apoapse_after: f64,
    /// Osculating periapse altitude at the end, before the next manoeuvre [m].
    pub periapse_after: f64,
    /// The pass's drag Δv: the periapse burn giving its apoapse change [m/s].
    pub drag_delta_v: f64,
    /// Signed Δv of the manoeuvre at the apoapse before the pass (along the velocity; 0 for
    /// the first pass) [m/s].
    pub manoeuvre_delta_v: f64,
    /// The pass's atmospheric density factor (1 without dispersion).
    pub density_factor: f64,
    /// Peak strain in the pass window.
    pub peak_strain_pass: f64,
    /// Peak strain over the whole segment (apoapse to apoapse).
    pub peak_strain: f64,
    /// Peak strain in the longest snap-load window (NaN without one).
    pub peak_strain_window: f64,
    /// Slack events over the segment, and in the pass window.
    pub slack_events: u64,
    /// Slack events in the pass window.
    pub slack_events_pass: u64,
    /// Time the tether had a slack element over the segment [s] (mostly between passes).
    pub slack_time: f64,
    /// Peak tether temperature [K] (NaN without heating).
    pub peak_tether_temperature: f64,
    /// Probe peak stagnation heat flux [W/m²] (NaN without heating or nose).
    pub probe_peak_heat_rate: f64,
    /// Probe heat load [J/m²].
    pub probe_heat_load: f64,
    /// Peak dynamic pressure at the probe [Pa].
    pub peak_dynamic_pressure: f64,
    /// Lowest probe altitude [m].
    pub min_probe_altitude: f64,
    /// Lowest altitude of any node while one was in the atmosphere [m] (NaN: none was).
    pub min_tether_altitude: f64,
    /// The corridor quantity's value (NaN without a corridor).
    pub corridor_value: f64,
    /// Whether it lay inside the band (false without a corridor).
    pub corridor_inside: bool,
    /// The segment's status (`ok` or how it failed).
    pub status: Status,
}

impl PassRow {
    /// The passes table's columns after `run_id`.
    pub(crate) const COLUMNS: &[Column<PassRow>] = &[
        crate::col!(PassRow, "pass", U64, "1", "pass number, from 1", |r| r.pass),
        crate::col!(
            PassRow,
            "start_time_s",
            F64,
            "s",
            "start of the pass's segment: the apoapse before it (the run's start for pass 1)",
            |r| r.start_time
        ),
        crate::col!(
            PassRow,
            "end_time_s",
            F64,
            "s",
            "end of the segment: the first step at or past the apoapse after the pass",
            |r| r.end_time
        ),
        crate::col!(
            PassRow,
            "periapse_altitude_m",
            F64,
            "m",
            "osculating periapse altitude of the centre of mass at the segment's start, after the manoeuvre before it",
            |r| r.periapse_altitude
        ),
        crate::col!(
            PassRow,
            "apoapse_before_m",
            F64,
            "m",
            "osculating apoapse altitude at the segment's start",
            |r| r.apoapse_before
        ),
        crate::col!(
            PassRow,
            "apoapse_after_m",
            F64,
            "m",
            "osculating apoapse altitude at the segment's end",
            |r| r.apoapse_after
        ),
        crate::col!(
            PassRow,
            "periapse_after_m",
            F64,
            "m",
            "osculating periapse altitude at the segment's end, before the next manoeuvre",
            |r| r.periapse_after
        ),
        crate::col!(
            PassRow,
            "drag_delta_v_m_per_s",
            F64,
            "m/s",
            "the periapse burn that gives the pass's apoapse change (delta_v_equivalent_m_per_s of the pass); null when the segment did not end ok",
            |r| r.drag_delta_v
        ),
        crate::col!(
            PassRow,
            "manoeuvre_delta_v_m_per_s",
            F64,
            "m/s",
            "signed delta-v of the manoeuvre at the apoapse before the pass, along the centre of mass's velocity (negative lowers the periapse; 0 for pass 1)",
            |r| r.manoeuvre_delta_v
        ),
        crate::col!(
            PassRow,
            "density_factor",
            F64,
            "1",
            "the pass's atmospheric density factor (aerobraking.pass_density_sigma; 1 without dispersion)",
            |r| r.density_factor
        ),
        crate::col!(
            PassRow,
            "peak_strain_pass",
            F64,
            "1",
            "peak Green strain in the pass window",
            |r| r.peak_strain_pass
        ),
        crate::col!(
            PassRow,
            "peak_strain",
            F64,
            "1",
            "peak Green strain over the segment, apoapse to apoapse",
            |r| r.peak_strain
        ),
        crate::col!(
            PassRow,
            "peak_strain_window",
            F64,
            "1",
            "peak Green strain in the longest snap-load window (run.snap_windows_s) of the pass; null without one",
            |r| r.peak_strain_window
        ),
        crate::col!(
            PassRow,
            "slack_events",
            U64,
            "1",
            "taut-to-slack transitions over the segment",
            |r| r.slack_events
        ),
        crate::col!(
            PassRow,
            "slack_events_pass",
            U64,
            "1",
            "taut-to-slack transitions in the pass window",
            |r| r.slack_events_pass
        ),
        crate::col!(
            PassRow,
            "slack_time_s",
            F64,
            "s",
            "time with a slack element over the segment (mostly the coast between passes)",
            |r| r.slack_time
        ),
        crate::col!(
            PassRow,
            "peak_tether_temperature_k",
            F64,
            "K",
            "peak tether temperature of the pass (every pass starts at tether.initial_temperature_k: docs/aerobraking.md); null without heating",
            |r| r.peak_tether_temperature
        ),
        crate::col!(
            PassRow,
            "probe_peak_heat_rate_w_per_m2",
            F64,
            "W/m^2",
            "peak stagnation heat flux of the probe; null without heating or nose",
            |r| r.probe_peak_heat_rate
        ),
        crate::col!(
            PassRow,
            "probe_heat_load_j_per_m2",
            F64,
            "J/m^2",
            "the probe's stagnation heat load of the pass",
            |r| r.probe_heat_load
        ),
        crate::col!(
            PassRow,
            "peak_dynamic_pressure_pa",
            F64,
            "Pa",
            "peak dynamic pressure at the probe; null without heating",
            |r| r.peak_dynamic_pressure
        ),
        crate::col!(
            PassRow,
            "min_probe_altitude_m",
            F64,
            "m",
            "lowest probe altitude of the pass",
            |r| r.min_probe_altitude
        ),
        crate::col!(
            PassRow,
            "min_tether_altitude_m",
            F64,
            "m",
            "lowest altitude of any node while one was in the atmosphere (the orbiter end when the tether is upside down); null when none was",
            |r| r.min_tether_altitude
        ),
        crate::col!(
            PassRow,
            "corridor_value",
            F64,
            "",
            "the pass's value of aerobraking.corridor.quantity (in its unit); null without a corridor",
            |r| r.corridor_value
        ),
        crate::col!(
            PassRow,
            "corridor_inside",
            Bool,
            "",
            "corridor_value within [aerobraking.corridor.low, high]; false without a corridor",
            |r| r.corridor_inside
        ),
        crate::col!(
            PassRow,
            "pass_status",
            Utf8,
            "",
            "ok, or how the segment failed (the run's status names the same)",
            |r| r.status.as_str().to_string()
        ),
    ];

    /// The passes table's columns: `run_id`, then [`PassRow::COLUMNS`].
    pub fn specs() -> Vec<ColumnSpec> {
        let mut out = vec![ColumnSpec::new(
            "run_id",
            crate::column::DType::U64,
            "1",
            "the run the pass belongs to (the run table's run_id; 0 for aerotether run)",
        )];
        out.extend(specs_of(Self::COLUMNS));
        out
    }

    /// The row's cells in [`PassRow::specs`] order.
    pub fn values(&self, run_id: u64) -> Vec<Value> {
        let mut out = vec![Value::U64(run_id)];
        values_of(Self::COLUMNS, self, &mut out);
        out
    }
}

/// How a multi-pass run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CampaignEnd {
    /// Not a multi-pass run.
    None,
    /// The apoapse reached the target (and the periapse was raised).
    TargetReached,
    /// `aerobraking.max_passes` flown first.
    MaxPasses,
    /// `aerobraking.max_days` passed first.
    MaxDays,
    /// A pass failed (the run's status says how).
    Failed,
    /// The tether did not survive a pass (strain, strength or temperature).
    TetherFailed,
    /// The target apoapse was passed to one below the final periapse altitude.
    Overshot,
}

impl CampaignEnd {
    /// Name used in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            CampaignEnd::None => "",
            CampaignEnd::TargetReached => "target_reached",
            CampaignEnd::MaxPasses => "max_passes",
            CampaignEnd::MaxDays => "max_days",
            CampaignEnd::Failed => "failed",
            CampaignEnd::TetherFailed => "tether_failed",
            CampaignEnd::Overshot => "overshot",
        }
    }
}

/// The campaign totals of a multi-pass run: the run row's `[aerobraking]` columns.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignRecord {
    /// Passes flown (the run's rows in the passes table).
    pub passes: u64,
    /// How the campaign ended.
    pub end: CampaignEnd,
    /// Which pass ended it and why (empty when it reached its target or a limit).
    pub end_detail: String,
    /// Simulated time of the campaign [days].
    pub days: f64,
    /// Σ of the passes' drag Δv [m/s].
    pub drag_delta_v: f64,
    /// Σ |Δv| of every manoeuvre, the final raise included [m/s].
    pub manoeuvre_delta_v: f64,
    /// The final periapse raise's Δv [m/s] (0 when the target was not reached).
    pub final_raise_delta_v: f64,
    /// Propellant the spacecraft without tether would burn for the same Δv, less the
    /// manoeuvres' propellant [kg].
    pub propellant_saved: f64,
    /// `propellant_saved` − tether − deployer [kg].
    pub mass_benefit: f64,
    /// Passes outside the corridor after the walk-in (the first pass inside it).
    pub corridor_violations: u64,
    /// Fraction of the passes after the walk-in inside the corridor (NaN: none).
    pub corridor_hit_rate: f64,
    /// Passes before the first inside the corridor (the walk-in).
    pub walk_in_passes: u64,
    /// Standard deviation of the passes' lowest probe altitude after the walk-in [m].
    pub min_probe_altitude_spread: f64,
}

impl CampaignRecord {
    /// Nothing flown: NaN totals.
    pub fn empty() -> Self {
        CampaignRecord {
            passes: 0,
            end: CampaignEnd::None,
            end_detail: String::new(),
            days: f64::NAN,
            drag_delta_v: f64::NAN,
            manoeuvre_delta_v: f64::NAN,
            final_raise_delta_v: f64::NAN,
            propellant_saved: f64::NAN,
            mass_benefit: f64::NAN,
            corridor_violations: 0,
            corridor_hit_rate: f64::NAN,
            walk_in_passes: 0,
            min_probe_altitude_spread: f64::NAN,
        }
    }

    /// Its columns (present when the layout has `[aerobraking]`).
    pub(crate) const COLUMNS: &[Column<CampaignRecord>] = &[
        crate::col!(
            CampaignRecord,
            "passes",
            U64,
            "1",
            "passes flown: the run's rows in passes/",
            |r| r.passes
        ),
        crate::col!(
            CampaignRecord,
            "aerobraking_end",
            Utf8,
            "",
            "target_reached, max_passes, max_days, tether_failed (a pass beyond the material's strain, strength or temperature limit), overshot (an apoapse below aerobraking.final_periapse_altitude_m) or failed (the status says how)",
            |r| r.end.as_str().to_string()
        ),
        crate::col!(
            CampaignRecord,
            "aerobraking_end_detail",
            Utf8,
            "",
            "which pass ended the campaign and why (empty for target_reached, max_passes, max_days)",
            |r| r.end_detail.clone()
        ),
        crate::col!(
            CampaignRecord,
            "aerobraking_days",
            F64,
            "d",
            "simulated time of the campaign",
            |r| r.days
        ),
        crate::col!(
            CampaignRecord,
            "drag_delta_v_m_per_s",
            F64,
            "m/s",
            "sum of the passes' drag delta-v (each the periapse burn giving the pass's apoapse change)",
            |r| r.drag_delta_v
        ),
        crate::col!(
            CampaignRecord,
            "manoeuvre_delta_v_m_per_s",
            F64,
            "m/s",
            "sum of |delta-v| of every manoeuvre, the final periapse raise included",
            |r| r.manoeuvre_delta_v
        ),
        crate::col!(
            CampaignRecord,
            "final_raise_delta_v_m_per_s",
            F64,
            "m/s",
            "delta-v of the final periapse raise (0 when the target apoapse was not reached)",
            |r| r.final_raise_delta_v
        ),
        crate::col!(
            CampaignRecord,
            "propellant_saved_kg",
            F64,
            "kg",
            "propellant the spacecraft without tether (orbiter + probe) burns for drag_delta_v_m_per_s, less the propellant of the manoeuvres (orbiter + probe + tether + deployer), rocket equation with mission.isp_s",
            |r| r.propellant_saved
        ),
        crate::col!(
            CampaignRecord,
            "campaign_mass_benefit_kg",
            F64,
            "kg",
            "propellant_saved_kg - tether mass - mission.deployer_mass_kg",
            |r| r.mass_benefit
        ),
        crate::col!(
            CampaignRecord,
            "corridor_violations",
            U64,
            "1",
            "passes outside the corridor after the walk-in (0 without a corridor)",
            |r| r.corridor_violations
        ),
        crate::col!(
            CampaignRecord,
            "corridor_hit_rate",
            F64,
            "1",
            "fraction of the passes from the first inside the corridor on that were inside; null without a corridor or when no pass was inside",
            |r| r.corridor_hit_rate
        ),
        crate::col!(
            CampaignRecord,
            "walk_in_passes",
            U64,
            "1",
            "passes before the first inside the corridor",
            |r| r.walk_in_passes
        ),
        crate::col!(
            CampaignRecord,
            "min_probe_altitude_spread_m",
            F64,
            "m",
            "standard deviation of the passes' lowest probe altitude from the first inside the corridor on (all passes without a corridor); null with fewer than two",
            |r| r.min_probe_altitude_spread
        ),
    ];
}

impl Columns for CampaignRecord {
    type Layout = SummaryLayout;

    fn specs(layout: &SummaryLayout) -> Vec<ColumnSpec> {
        if layout.aerobraking {
            specs_of(Self::COLUMNS)
        } else {
            Vec::new()
        }
    }

    fn values(&self, layout: &SummaryLayout, out: &mut Vec<Value>) {
        if layout.aerobraking {
            values_of(Self::COLUMNS, self, out);
        }
    }
}

impl Part for CampaignRecord {
    fn blank() -> Self {
        CampaignRecord::empty()
    }
}

/// The larger of two measurements, NaN counting as not measured.
fn max_of(a: f64, b: f64) -> f64 {
    if a.is_nan() { b } else { a.max(b) }
}

/// Folds pass `p` (its segment's summary) into the run's row `run`, the first pass when
/// `first`: the run's worst pass is the run's value (peaks, lowest altitudes, first failure),
/// counts and works add up, the orbit and attitude start at the first pass and end at the
/// last, and the energy diagnostics are each pass's own (the manoeuvres between passes are
/// not drag or damping work) at their worst. The orbit's equivalence is the campaign's and is
/// set by the driver.
pub(crate) fn fold_pass(run: &mut RunSummary, p: &RunSummary, first: bool) {
    if first {
        *run = p.clone();
        return;
    }
    let o = &mut run.outcome;
    if o.status == Status::Ok && p.outcome.status != Status::Ok {
        o.status = p.outcome.status;
        o.status_detail = p.outcome.status_detail.clone();
    }
    o.end_time = p.outcome.end_time;

    let (s, q) = (&mut run.strain, &p.strain);
    if q.peak_strain > s.peak_strain || s.peak_strain.is_nan() {
        (s.peak_strain, s.peak_strain_element, s.peak_strain_time) =
            (q.peak_strain, q.peak_strain_element, q.peak_strain_time);
    }
    if q.peak_strain_pass > s.peak_strain_pass || s.peak_strain_pass.is_nan() {
        (
            s.peak_strain_pass,
            s.peak_strain_pass_element,
            s.peak_strain_pass_time,
        ) = (
            q.peak_strain_pass,
            q.peak_strain_pass_element,
            q.peak_strain_pass_time,
        );
    }
    s.peak_strain_orbiter_link = max_of(s.peak_strain_orbiter_link, q.peak_strain_orbiter_link);
    s.peak_strain_probe_link = max_of(s.peak_strain_probe_link, q.peak_strain_probe_link);
    s.peak_stress = max_of(s.peak_stress, q.peak_stress);
    s.strain_limit_exceeded |= q.strain_limit_exceeded;
    s.strength_exceeded |= q.strength_exceeded;
    s.slack_events += q.slack_events;
    s.slack_events_pass += q.slack_events_pass;
    s.slack_time += q.slack_time;
    s.slack_flip_run_max = s.slack_flip_run_max.max(q.slack_flip_run_max);

    if run.pass.pass_start.is_nan() {
        run.pass.pass_start = p.pass.pass_start;
    }
    if !p.pass.pass_end.is_nan() {
        run.pass.pass_end = p.pass.pass_end;
    }
    for (w, v) in run.windows.0.iter_mut().zip(&p.windows.0) {
        if v.peak.value > w.peak.value || w.peak.value.is_nan() {
            w.peak = v.peak;
        }
        w.slack_events += v.slack_events;
        w.complete &= v.complete;
    }

    run.orbit.apoapse_end = p.orbit.apoapse_end;
    run.orbit.periapse_end = p.orbit.periapse_end;
    run.attitude.tether_rate_end = p.attitude.tether_rate_end;
    if p.probe.min_probe_altitude < run.probe.min_probe_altitude
        || run.probe.min_probe_altitude.is_nan()
    {
        run.probe = p.probe.clone();
    }

    let (h, g) = (&mut run.heating, &p.heating);
    if g.peak_tether_temperature > h.peak_tether_temperature || h.peak_tether_temperature.is_nan() {
        (
            h.peak_tether_temperature,
            h.peak_tether_temperature_position,
            h.peak_tether_temperature_time,
        ) = (
            g.peak_tether_temperature,
            g.peak_tether_temperature_position,
            g.peak_tether_temperature_time,
        );
    }
    h.tether_temperature_limit_exceeded |= g.tether_temperature_limit_exceeded;
    h.tether_time_over_temperature_limit = max_of(
        h.tether_time_over_temperature_limit,
        g.tether_time_over_temperature_limit,
    );
    h.tether_hot_length = max_of(h.tether_hot_length, g.tether_hot_length);
    h.probe_peak_heat_rate = max_of(h.probe_peak_heat_rate, g.probe_peak_heat_rate);
    h.probe_heat_load += g.probe_heat_load;
    h.peak_dynamic_pressure = max_of(h.peak_dynamic_pressure, g.peak_dynamic_pressure);

    let (e, f) = (&mut run.energy, &p.energy);
    e.energy_end = f.energy_end;
    e.energy_drift_rel = max_of(e.energy_drift_rel, f.energy_drift_rel);
    e.energy_balance_rel = if e.energy_balance_rel.abs() >= f.energy_balance_rel.abs() {
        e.energy_balance_rel
    } else {
        f.energy_balance_rel
    };
    e.algorithmic_energy_max_rise =
        max_of(e.algorithmic_energy_max_rise, f.algorithmic_energy_max_rise);
    e.energy_growth_max = max_of(e.energy_growth_max, f.energy_growth_max);
    e.angular_momentum_drift_rel =
        max_of(e.angular_momentum_drift_rel, f.angular_momentum_drift_rel);
    e.angular_momentum_z_drift_rel = max_of(
        e.angular_momentum_z_drift_rel,
        f.angular_momentum_z_drift_rel,
    );
    e.drag_work += f.drag_work;
    e.internal_damping_work += f.internal_damping_work;

    let (w, u) = (&mut run.work, &p.work);
    let (n0, n1) = (w.steps as f64, u.steps as f64);
    let mean = |a: f64, b: f64| (a * n0 + b * n1) / (n0 + n1).max(1.0);
    w.corrector_iterations_mean = mean(w.corrector_iterations_mean, u.corrector_iterations_mean);
    w.force_evaluations_per_step = mean(w.force_evaluations_per_step, u.force_evaluations_per_step);
    w.corrector_iterations_max = w.corrector_iterations_max.max(u.corrector_iterations_max);
    w.steps += u.steps;
    w.step_retries += u.step_retries;
    w.counters.elastic += u.counters.elastic;
    w.counters.gravity += u.counters.gravity;
    w.counters.aero += u.counters.aero;
    w.counters.density += u.counters.density;
}
