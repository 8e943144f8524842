//! The work-precision report of one scene: error against cost for every stepper mode and two
//! classical baselines on the identical lumped-mass model (`aerotether precision SCENE.toml`).
//!
//! # What runs
//!
//! - the generalized-α in every [`StepperMode`](crate::stepper::StepperMode) the enum offers
//!   ([`stepper_modes`] reads them from its serde derive, so a new mode joins the report
//!   without a change here), for each ρ_b of [`PrecisionOptions::rho_values`], over a ladder of
//!   fixed steps: the coarsest rung is the smallest number of steps with `Ω = ω_max·dt ≤ 1.8`
//!   (near the one-pass stability limit Ω_s of NUMERICS §2, ω_max the scene's stiffness bound),
//!   each further rung halves the step ([`PrecisionOptions::rungs`]);
//!   [`PrecisionOptions::extra_coarse_rungs`] adds rungs above it (Ω ≈ 3.6, 7.2, …) where only
//!   unconditionally stable schemes survive. Runs that fail are rows with their status and NaN
//!   errors;
//! - fixed-step RK4 over the same steps and DOP853 over [`PrecisionOptions::rtols`], both on
//!   [`crate::stepper::ode::LumpedOde`] and observed as described in [`super::baselines`];
//! - the reference: DOP853 at the first of [`PrecisionOptions::reference_rtols`] that
//!   succeeds (tried in the order given), with `atol = rtol × 1` in SI units; cross-checked by
//!   Richardson extrapolation `(4 q(h/2) − q(h))/3` of the generalized-α in converged mode at
//!   ρ_b = 1 (time-symmetric, so the extrapolation is fourth order on smooth solutions) on the
//!   two finest rungs, with the corrector tolerance tightened to
//!   [`PrecisionOptions::richardson_tolerance`].
//!
//! # Quantities
//!
//! Each is reported as an absolute and a relative error ([`Quantity`]):
//! final positions of orbiter and probe (scenes without air; the larger |Δx| of the two,
//! relative to the tether length), Δapoapse, in-pass peak strain and slack-event count (scenes
//! with air), whole-run peak strain and slack events, and the energy error: the drift
//! `|E_end − E_start|/|E_start|` of a conservative scene, the balance
//! `|E_end − E_start − W_drag|/|W_drag|` of one with drag (the baselines integrate W with the
//! solution, see [`super::baselines`]). The energy errors need no reference (the exact
//! solution conserves or balances exactly); all others are differences from the reference.
//!
//! # What may be claimed
//!
//! For each reference-based quantity the disagreement `|q_DOP853 − q_Richardson|` is reported,
//! and errors below [`PrecisionOptions::floor_factor`] (100) times that disagreement are not
//! claimed: they are NaN in the table and their quantities are listed in the row's
//! `below_reference_floor`. The whole-run peak strain and slack count of a scene with a pass
//! are chaotic after the pass; [`PrecisionOptions::perturbations_m`] reruns the scene as given
//! (its own mode, ρ_b and step) with the initial periapse moved by ±1 µm and ±1 mm, and the
//! spread of every quantity is reported beside the errors (`reference.json`, key `chaos`).
//!
//! # Cost
//!
//! CPU time of the integration and its observation (the median of
//! [`PrecisionOptions::repeats`] runs; thread CPU time where the platform offers it, see
//! [`super::cpu::CpuTimer`]), accepted steps, and force evaluations: whole-system
//! elastic + gravity evaluations (corrector passes of the converged mode, one per step of the
//! one-pass mode, right-hand sides of the baselines); the one-pass mode's drag-only
//! re-evaluations are in `aero_evaluations`.
//!
//! # Output
//!
//! [`write_precision_report`] writes `DIR/precision.parquet` (one row per method × setting,
//! the columns `analysis/precision.py` reads, units in the field metadata) and
//! `DIR/reference.json` (reference values, their agreement, floors, chaotic spreads, observed
//! orders).
//!
//! # Layout
//!
//! The data types live in `model.rs` (quantities, observations, methods, options, rows
//! and the report), the stages above in `run.rs` ([`precision_report`]), and the files in
//! `output.rs` ([`write_precision_report`], [`PrecisionReport::table`],
//! [`PrecisionReport::reference_json`], [`PrecisionReport::summary_text`]).

mod model;
mod output;
mod run;

pub use model::{
    Agreement, ChaosStudy, Method, Observation, PrecisionOptions, PrecisionReport, PrecisionRow,
    Quantity, Reference, Richardson, observed_order, stepper_modes,
};
pub use output::write_precision_report;
pub use run::{MAX_RUNG_STEPS, check_ladder, precision_report};
