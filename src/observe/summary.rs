//! The summary row of a run: how it ended ([`Status`]) and everything the observers measured
//! ([`RunSummary`]). One row of `summary.parquet` or of a campaign table; the columns, with
//! their units, are declared in [`crate::table::schema`].

use super::peak::WindowPeak;
use crate::forces::drag::Counters;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// Reached the end time.
    Ok,
    /// The state became non-finite.
    Diverged,
    /// The corrector did not converge within the iteration cap.
    CorrectorFailed,
    /// A node went below the planet's surface.
    SurfaceImpact,
    /// Mechanical energy grew beyond the guard in a phase without drag.
    EnergyGrowth,
    /// An element flipped slack ↔ taut at every step for longer than the guard allows: an
    /// unstable axial mode saturated by the tension-only law (`run.slack_chatter_steps`).
    SlackChatter,
}

impl Status {
    /// Every status a run can end with, in declaration order.
    pub const ALL: [Status; 6] = [
        Status::Ok,
        Status::Diverged,
        Status::CorrectorFailed,
        Status::SurfaceImpact,
        Status::EnergyGrowth,
        Status::SlackChatter,
    ];

    /// Name used in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::CorrectorFailed => "corrector_failed",
            Status::SurfaceImpact => "surface_impact",
            Status::EnergyGrowth => "energy_growth",
            Status::SlackChatter => "slack_chatter",
        }
    }
}

/// Everything a run reports; one row of `summary.parquet` or of a campaign table.
/// Units are SI; see [`crate::table::schema`] for the column list with units.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// How the run ended.
    pub status: Status,
    /// Human-readable detail of a failure (empty when ok).
    pub status_detail: String,
    /// Time at which the run ended [s].
    pub end_time: f64,
    /// Nodes (segments + 1).
    pub nodes: u64,
    /// Tether mass [kg].
    pub tether_mass: f64,
    /// Whole-run peak strain.
    pub peak_strain: f64,
    /// Element of the whole-run peak (0 at the orbiter).
    pub peak_strain_element: i64,
    /// Time of the whole-run peak [s].
    pub peak_strain_time: f64,
    /// Whole-run peak strain of the element attached to the orbiter.
    pub peak_strain_orbiter_link: f64,
    /// Whole-run peak strain of the element attached to the probe.
    pub peak_strain_probe_link: f64,
    /// E·peak strain [Pa].
    pub peak_stress: f64,
    /// Peak strain during the atmospheric pass (NaN without a pass).
    pub peak_strain_pass: f64,
    /// Element of the in-pass peak.
    pub peak_strain_pass_element: i64,
    /// Time of the in-pass peak [s].
    pub peak_strain_pass_time: f64,
    /// Peaks and slack events of the snap-load windows (`run.snap_windows_s`).
    pub snap_windows: Vec<WindowPeak>,
    /// Whether the whole-run peak strain exceeded the material's strain limit.
    pub strain_limit_exceeded: bool,
    /// Whether the whole-run peak stress exceeded the tensile strength.
    pub strength_exceeded: bool,
    /// Slack events over the run.
    pub slack_events: u64,
    /// Slack events in the pass window.
    pub slack_events_pass: u64,
    /// Time with at least one slack element [s].
    pub slack_time: f64,
    /// Longest run of consecutive steps in which one element flipped slack ↔ taut every step.
    pub slack_flip_run_max: u64,
    /// Start of the pass window (NaN without a pass) [s].
    pub pass_start: f64,
    /// End of the pass window [s].
    pub pass_end: f64,
    /// Osculating apoapse altitude of the centre of mass at t = 0 [m].
    pub apoapse_start: f64,
    /// … at the end [m].
    pub apoapse_end: f64,
    /// Osculating periapse altitude at t = 0 [m].
    pub periapse_start: f64,
    /// … at the end [m].
    pub periapse_end: f64,
    /// Impulsive periapse burn giving the same apoapse change [m/s] ([`crate::mission`]; NaN
    /// when the run did not end ok).
    pub delta_v_equivalent: f64,
    /// Propellant of that burn by the rocket equation for the whole system [kg].
    pub propellant_mass_equivalent: f64,
    /// `propellant_mass_equivalent − tether_mass` [kg].
    pub mass_benefit: f64,
    /// Lowest altitude of the probe above the ellipsoid [m].
    pub min_probe_altitude: f64,
    /// Mechanical energy at t = 0 [J].
    pub energy_start: f64,
    /// Mechanical energy at the end [J].
    pub energy_end: f64,
    /// Largest |E − E₀ − W_drag|/|E₀| over the energy samples (the energy drift of a
    /// conservative scene, the energy-balance residual of one with drag); NaN when not observed.
    pub energy_drift_rel: f64,
    /// Largest rise of the algorithmic energy (see [`crate::stepper::Stepper::algorithmic_energy`]) between
    /// two energy samples [J]; ≤ round-off when it never increases.
    pub algorithmic_energy_max_rise: f64,
    /// Largest rise of the mechanical energy in a drag-free phase over the energy guard's scale
    /// (internal energy at the phase start, at least the strain energy at the strain limit):
    /// the quantity the `energy_growth` guard compares with `run.energy_growth_limit`; NaN when
    /// energy is not observed.
    pub energy_growth_max: f64,
    /// Largest |L − L₀|/|L₀| over the samples.
    pub angular_momentum_drift_rel: f64,
    /// Largest |L_z − L_z0|/|L₀| over the samples.
    pub angular_momentum_z_drift_rel: f64,
    /// Work of all drag forces [J] (≤ 0).
    pub drag_work: f64,
    /// Work of the tether's material damping [J] (≤ 0; 0 for an undamped tether).
    pub internal_damping_work: f64,
    /// `(E_end − E_start − W)/|W|` with `W` the drag and damping work, NaN when there was
    /// neither.
    pub energy_balance_rel: f64,
    /// Inertial angular rate of the orbiter–probe line at t = 0 [rad/s].
    pub tether_rate_start: f64,
    /// … at the end [rad/s].
    pub tether_rate_end: f64,
    /// Steps taken.
    pub steps: u64,
    /// Step [s].
    pub dt: f64,
    /// Ω = ω_max·dt with the scene's stiffness bound.
    pub omega_dt: f64,
    /// Ω = ω_exact·dt with the true highest axial frequency of the taut chain at the design
    /// strain ([`crate::stepper::spectrum`]); the Ω of the limits of NUMERICS §2.
    pub omega_dt_exact: f64,
    /// Failed steps restored and retaken with halved sub-steps (one per restoration; 0 when
    /// `integrator.max_step_halvings = 0`).
    pub step_retries: u64,
    /// Mean corrector passes per step.
    pub corrector_iterations_mean: f64,
    /// Most corrector passes in one step.
    pub corrector_iterations_max: u64,
    /// Mean work per step in force evaluations ([`crate::stepper::StepInfo::evaluations`]).
    pub force_evaluations_per_step: f64,
    /// Force-evaluation counters.
    pub counters: Counters,
    /// Wall-clock time of the run [s] (of all runs of the row when it was assessed).
    pub wall_time: f64,
    /// The run's own error estimate, accuracy target and chaotic spread, when the scene asked
    /// for them ([`crate::run::assess`]).
    pub assessment: Option<Assessment>,
}

/// What a run measured of its own accuracy ([`crate::run::assess`]); vectors are in the order
/// of [`super::estimated::Estimated::all`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Error estimate of each output (NaN where not available), when estimated.
    pub error_est: Option<Vec<f64>>,
    /// Whether every targeted estimate met the accuracy, when a target was set.
    pub accuracy_met: Option<bool>,
    /// Step halvings of the reported run relative to the scene's step.
    pub refinements: u32,
    /// max − min of each output over the run and its replicas, when replicas were run.
    pub spread: Option<Vec<f64>>,
    /// Mesh error estimate of each output (NaN where it does not converge in the segment
    /// count or the partner failed), when asked for.
    pub mesh_error_est: Option<Vec<f64>>,
    /// Runs the row took.
    pub runs: u64,
}

impl RunSummary {
    /// A summary with nothing measured yet: status ok, no detail, NaN measurements, zero
    /// counts, element indices −1. The observers and the run driver fill it in.
    pub fn empty() -> Self {
        RunSummary {
            status: Status::Ok,
            status_detail: String::new(),
            end_time: f64::NAN,
            nodes: 0,
            tether_mass: f64::NAN,
            peak_strain: f64::NAN,
            peak_strain_element: -1,
            peak_strain_time: f64::NAN,
            peak_strain_orbiter_link: f64::NAN,
            peak_strain_probe_link: f64::NAN,
            peak_stress: f64::NAN,
            peak_strain_pass: f64::NAN,
            peak_strain_pass_element: -1,
            peak_strain_pass_time: f64::NAN,
            snap_windows: Vec::new(),
            strain_limit_exceeded: false,
            strength_exceeded: false,
            slack_events: 0,
            slack_events_pass: 0,
            slack_time: 0.0,
            slack_flip_run_max: 0,
            pass_start: f64::NAN,
            pass_end: f64::NAN,
            apoapse_start: f64::NAN,
            apoapse_end: f64::NAN,
            periapse_start: f64::NAN,
            periapse_end: f64::NAN,
            delta_v_equivalent: f64::NAN,
            propellant_mass_equivalent: f64::NAN,
            mass_benefit: f64::NAN,
            min_probe_altitude: f64::NAN,
            energy_start: f64::NAN,
            energy_end: f64::NAN,
            energy_drift_rel: f64::NAN,
            algorithmic_energy_max_rise: f64::NAN,
            energy_growth_max: f64::NAN,
            angular_momentum_drift_rel: f64::NAN,
            angular_momentum_z_drift_rel: f64::NAN,
            drag_work: 0.0,
            internal_damping_work: 0.0,
            energy_balance_rel: f64::NAN,
            tether_rate_start: f64::NAN,
            tether_rate_end: f64::NAN,
            steps: 0,
            dt: f64::NAN,
            omega_dt: f64::NAN,
            omega_dt_exact: f64::NAN,
            step_retries: 0,
            corrector_iterations_mean: 0.0,
            corrector_iterations_max: 0,
            force_evaluations_per_step: 0.0,
            counters: Counters::default(),
            wall_time: 0.0,
            assessment: None,
        }
    }
}
