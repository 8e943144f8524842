//! Time integration of the lumped-mass model. Nothing here knows scenes or campaigns: a scheme
//! is built from a [`Model`], its parameters and a step, and advances a [`State`].
//!
//! - [`config`]: the integrator's settings (mode, ρ_b, step choice, corrector tolerances);
//! - [`params`]: generalized-α parameters from ρ_b (Eq. 3, 5; NUMERICS §1) and the stability
//!   limits of NUMERICS §2;
//! - [`model`]: masses, tether, gravity and aero: what a force evaluation needs;
//! - [`state`]: the integrated [`State`] and the reusable, allocation-free [`Workspace`];
//! - [`chain`]: block-tridiagonal tangents of the chain and their block-Thomas factors;
//! - `scratch`: the buffers each scheme works in, owned by the workspace;
//! - [`newton_stop`]: when the converged mode's Newton corrector rebuilds its factors, relaxes
//!   and stops (the predicted stop), with what it keeps across steps;
//! - [`midpoint`]: the paper's α_f = 1/2 scheme with its one-pass and converged correctors
//!   (Eq. 1–8), the one every scene shares;
//! - [`implicit`]: Chung–Hulbert's implicit scheme solved by Newton's method on the
//!   block-tridiagonal tangent (O(N) per iteration);
//! - [`spectrum`]: the exact highest axial frequency of the chain (Sturm bisection), against
//!   which `integrator.dt_limit_multiple` sets the step;
//! - [`ode`]: the same model as a first-order ODE, for the reference integrators;
//! - [`reference`]: classical baselines (fixed-step RK4, adaptive DOP853) for validation and the
//!   work-precision report.

pub mod chain;
pub mod config;
pub mod implicit;
pub mod midpoint;
pub mod model;
pub mod newton_stop;
pub mod ode;
pub mod params;
pub mod reference;
mod scratch;
pub mod spectrum;
pub mod state;

pub use config::{Convergence, CorrectorSolver, IntegratorSpec, StepperMode};
pub use implicit::Implicit;
pub use midpoint::{Corrector, DragMass, Midpoint};
pub use model::Model;
pub use params::GenAlphaParams;
pub use state::{State, Workspace};

use crate::V3;

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Corrector passes (force evaluations of the iterated part) or Newton iterations.
    pub iterations: u32,
    /// Newton tangents assembled and factorised in the step (the implicit mode and the
    /// converged mode's Newton corrector; 0 otherwise).
    pub tangents: u32,
    /// Work of the step in force evaluations (the `force_evaluations_per_step` column): every
    /// pass that evaluates the force set counts one (one-pass mode: the conservative forces
    /// at the predictor, then each drag-only pass with nodes in the atmosphere), every tangent
    /// assembled and factorised counts one more.
    pub evaluations: u32,
    /// Nodes inside the atmosphere at the step's force-evaluation point.
    pub inside: usize,
    /// Work of the drag forces over the step, `Σ F_aero·Δx` [J].
    pub drag_work: f64,
    /// Work of the tether's material damping over the step [J] (≤ 0; 0 for an undamped
    /// tether).
    pub damping_work: f64,
}

/// Why a step failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepFailure {
    /// The state became NaN or infinite.
    NonFinite,
    /// The corrector did not reach the tolerance within the iteration cap.
    NotConverged {
        /// Last relative change ‖ΔΔx‖/‖Δx‖.
        residual: f64,
    },
}

/// The algorithmic energy of a state, in parts: `Ẽ(dt) = E + ½dt²·c·Σ m_i|a_i|²`. A step of
/// size `dt` of the mid-point scheme never increases `Ẽ(dt)` ([`Midpoint`]); it is kept in
/// parts so that two states can be compared with the same `dt` (after the step-halving retry
/// the accelerations are a sub-step's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlgorithmicEnergy {
    /// Mechanical energy E [J].
    pub energy: f64,
    /// `c = β − γ/2` of the scheme (0 where E itself is the monotone quantity).
    pub coefficient: f64,
    /// `Σ m_i |a_i|²` [kg m²/s⁴].
    pub mass_acceleration2: f64,
}

impl AlgorithmicEnergy {
    /// `Ẽ(dt)` [J].
    pub fn at(&self, dt: f64) -> f64 {
        self.energy + 0.5 * dt * dt * self.coefficient * self.mass_acceleration2
    }
}

/// A scheme that advances the [`State`] of a [`Workspace`]: what the run driver and the
/// observers need of it.
pub trait Stepper {
    /// Loads the initial state into the workspace (consistent accelerations) and sizes the
    /// scheme's scratch.
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]);
    /// The scheme's step [s].
    fn dt(&self) -> f64;
    /// Advances one step of the given size (the run driver's step-halving retry takes
    /// sub-steps; the schemes are one-step, so nothing else changes).
    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure>;
    /// Advances one step of [`Stepper::dt`].
    fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure> {
        self.step_dt(ws, self.dt())
    }
    /// Mechanical energy [J].
    fn energy(&self, state: &State) -> f64;
    /// The parts of the energy the scheme does not increase, `Ẽ = E + ½dt²·c·Σm|a|²`
    /// ([`AlgorithmicEnergy`]; `c = 0`, `Ẽ = E`, for a scheme without one).
    fn algorithmic_energy(&self, state: &State) -> AlgorithmicEnergy {
        AlgorithmicEnergy {
            energy: self.energy(state),
            coefficient: 0.0,
            mass_acceleration2: 0.0,
        }
    }
    /// Energy relative to the centre of mass plus strain energy [J].
    fn internal_energy(&self, state: &State) -> f64;
    /// Angular momentum about the planet's centre [kg m²/s].
    fn angular_momentum(&self, state: &State) -> V3;
}
