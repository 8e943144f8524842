//! The integrator's work over a run, as the row reports it: corrector passes and force
//! evaluations per step (counted here, from every step's [`Sample`]), and the step, the
//! stability numbers, the retries, the force-evaluation counters and the wall time, which the
//! run driver knows and writes into the [`WorkRecord`].

use super::{Observer, RunSummary, Sample, Stop};
use crate::column::Column;
use crate::forces::drag::Counters;

/// Counts the corrector passes and force evaluations of every step taken.
#[derive(Debug, Clone, Default)]
pub(crate) struct WorkObserver {
    iterations_sum: u64,
    iterations_max: u64,
    evaluations_sum: u64,
    /// The step count at the start (0 for a run; a pass of a multi-pass run starts later).
    first_step: u64,
}

impl Observer for WorkObserver {
    fn start(&mut self, s: &Sample<'_>) -> Result<(), Stop> {
        self.first_step = s.step;
        Ok(())
    }

    /// Counts the work of one step (never stops the run; called first, so that a step a
    /// guard stops after is counted).
    fn after_step(&mut self, s: &Sample<'_>) -> Result<(), Stop> {
        self.iterations_sum += s.iterations as u64;
        self.evaluations_sum += s.evaluations as u64;
        self.iterations_max = self.iterations_max.max(s.iterations as u64);
        Ok(())
    }

    fn finish(&self, last: &Sample<'_>, out: &mut RunSummary) {
        let steps = last.step - self.first_step;
        let per_step = |sum: u64| {
            if steps > 0 {
                sum as f64 / steps as f64
            } else {
                0.0
            }
        };
        let w = &mut out.work;
        w.steps = steps;
        w.corrector_iterations_mean = per_step(self.iterations_sum);
        w.corrector_iterations_max = self.iterations_max;
        w.force_evaluations_per_step = per_step(self.evaluations_sum);
    }
}

/// The integrator's work over a run: steps, step, stability numbers, retries, corrector passes
/// and force evaluations, wall time; the row's last columns before the assessment. The
/// corrector and evaluation counts are the [`WorkObserver`]'s; the step, Ω, retries,
/// counters and wall time the run driver's.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkRecord {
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
}

impl WorkRecord {
    /// Nothing measured yet.
    pub fn empty() -> Self {
        WorkRecord {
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
        }
    }

    /// Its columns, in table order.
    pub(crate) const COLUMNS: &[Column<WorkRecord>] = &[
        crate::col!(WorkRecord, "steps", U64, "1", "steps taken", |s| s.steps),
        crate::col!(WorkRecord, "dt_s", F64, "s", "step size", |s| s.dt),
        crate::col!(
            WorkRecord,
            "omega_dt",
            F64,
            "1",
            "omega_max * dt, omega_max the stiffness bound of NUMERICS section 2",
            |s| s.omega_dt
        ),
        crate::col!(
            WorkRecord,
            "omega_dt_exact",
            F64,
            "1",
            "omega_exact * dt, omega_exact the true highest axial frequency of the taut chain at the design strain (Sturm bisection; the Omega of the limits of NUMERICS section 2)",
            |s| s.omega_dt_exact
        ),
        crate::col!(
            WorkRecord,
            "step_retries",
            U64,
            "1",
            "failed steps restored and retaken as halved sub-steps (integrator.max_step_halvings)",
            |s| s.step_retries
        ),
        crate::col!(
            WorkRecord,
            "corrector_iterations_mean",
            F64,
            "1",
            "mean corrector passes per step",
            |s| s.corrector_iterations_mean
        ),
        crate::col!(
            WorkRecord,
            "corrector_iterations_max",
            U64,
            "1",
            "most corrector passes in one step",
            |s| s.corrector_iterations_max
        ),
        crate::col!(
            WorkRecord,
            "force_evaluations_per_step",
            F64,
            "1",
            "mean work per step in force evaluations: each pass over the force set counts 1 (one-pass: the conservative forces once, then each drag pass in the atmosphere), each Newton tangent assembled and factorised 1 more",
            |s| s.force_evaluations_per_step
        ),
        crate::col!(
            WorkRecord,
            "elastic_evaluations",
            U64,
            "1",
            "whole-tether elastic force evaluations",
            |s| s.counters.elastic
        ),
        crate::col!(
            WorkRecord,
            "aero_evaluations",
            U64,
            "1",
            "whole-system drag evaluations",
            |s| s.counters.aero
        ),
        crate::col!(
            WorkRecord,
            "density_evaluations",
            U64,
            "1",
            "node density evaluations (0 without atmosphere)",
            |s| s.counters.density
        ),
        crate::col!(
            WorkRecord,
            "wall_time_s",
            F64,
            "s",
            "wall-clock time of the run (the only non-deterministic column)",
            |s| s.wall_time
        ),
    ];
}
