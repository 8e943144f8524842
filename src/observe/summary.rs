//! The parts of a run's summary row that are no observer's: how it ended ([`Status`],
//! [`Outcome`]), the layout of the row ([`SummaryLayout`]), what a part of the row is
//! ([`Part`]) and the run's assessment ([`Assessment`]); the row itself, [`super::RunSummary`],
//! is composed in the module's root.

use crate::column::{Column, Columns};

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

/// How a run ended, and the size of its scene: the row's first columns. The status and its
/// detail come from the guard that stopped the run ([`super::guards`]); the node count and the
/// tether mass from the run driver.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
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
}

impl Outcome {
    /// Nothing known yet: ok, NaN times and mass, no nodes.
    pub fn empty() -> Self {
        Outcome {
            status: Status::Ok,
            status_detail: String::new(),
            end_time: f64::NAN,
            nodes: 0,
            tether_mass: f64::NAN,
        }
    }

    /// Its columns.
    pub(crate) const COLUMNS: &[Column<Outcome>] = &[
        crate::col!(
            Outcome,
            "status",
            Utf8,
            "",
            "ok, diverged, corrector_failed, surface_impact, energy_growth or slack_chatter; in a campaign also invalid_parameters (the row's parameters make no valid scene) or panic",
            |s| s.status.as_str().to_string()
        ),
        crate::col!(
            Outcome,
            "status_detail",
            Utf8,
            "",
            "what happened, where and when, for a run that did not end ok",
            |s| s.status_detail.clone()
        ),
        crate::col!(
            Outcome,
            "end_time_s",
            F64,
            "s",
            "simulated time at which the run ended",
            |s| s.end_time
        ),
        crate::col!(
            Outcome,
            "nodes",
            U64,
            "1",
            "lumped nodes (segments + 1)",
            |s| s.nodes
        ),
        crate::col!(
            Outcome,
            "tether_mass_kg",
            F64,
            "kg",
            "tether mass (0 for a massless tether)",
            |s| s.tether_mass
        ),
    ];
}

/// What shapes a run table's summary columns: the snap-load windows (after the pass columns)
/// and, at the end, the assessment columns the scene asks for (issue 15,
/// [`crate::run::assess`]). One layout for a whole campaign; `crate::table::schema` builds it
/// from a scene spec.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SummaryLayout {
    /// `run.snap_windows_s` [s].
    pub windows_s: Vec<f64>,
    /// `q_error_est` columns (`integrator.error_estimate` or `integrator.accuracy`).
    pub estimates: bool,
    /// `accuracy_met` and `refinements` (`integrator.accuracy`).
    pub accuracy: bool,
    /// `q_spread` columns (`run.sensitivity_replicas` > 0).
    pub spread: bool,
    /// `q_mesh_error_est` columns (`integrator.mesh_error_estimate` not `none`).
    pub mesh: bool,
    /// The heating columns (an atmosphere and `[heating] model = "passive"`).
    pub heating: bool,
    /// The campaign totals of a multi-pass run (`[aerobraking]`, issue 31).
    pub aerobraking: bool,
}

impl SummaryLayout {
    /// The plain layout with snap-load windows `windows_s` and no assessment.
    pub fn windows(windows_s: &[f64]) -> Self {
        SummaryLayout {
            windows_s: windows_s.to_vec(),
            ..Default::default()
        }
    }

    /// Whether the row has assessment columns.
    pub fn assessed(&self) -> bool {
        self.estimates || self.accuracy || self.spread || self.mesh
    }
}

/// A part of the row: its columns, and its value before anything is measured.
pub trait Part: Columns<Layout = SummaryLayout> {
    /// Nothing measured yet (NaN floats, zero counts, element indices −1).
    fn blank() -> Self;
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
    /// Whether the step estimates met the target and whether the mesh estimates did, when an
    /// accuracy target applies to both (`accuracy_met` is then both).
    pub step_mesh_met: Option<(bool, bool)>,
    /// Segment-count doublings of the reported run relative to the scene's `tether.segments`.
    pub mesh_refinements: u32,
    /// The reported run's segment count.
    pub segments_run: u32,
    /// max − min of each output over the run and its replicas, when replicas were run.
    pub spread: Option<Vec<f64>>,
    /// Mesh error estimate of each output (NaN where it does not converge in the segment
    /// count or the partner failed), when asked for.
    pub mesh_error_est: Option<Vec<f64>>,
    /// Runs the row took.
    pub runs: u64,
}
