//! Time integration.
//!
//! - [`params`]: generalized-α parameters from ρ_b (Eq. 3, 5; NUMERICS §1) and the stability
//!   limits of NUMERICS §2;
//! - [`genalpha`]: the shared predictor–corrector (Eq. 1–8) used by every scene, its
//!   allocation-free [`genalpha::Workspace`];
//! - [`implicit`]: the implicit Newton mode (Chung–Hulbert parameters, block-tridiagonal
//!   tangent solved in O(N));
//! - [`spectrum`]: the exact highest axial frequency of the chain (Sturm bisection), against
//!   which `integrator.dt_limit_multiple` sets the step;
//! - [`ode`]: the same lumped-mass model as a first-order ODE, for the reference integrators;
//! - [`reference`]: classical baselines (fixed-step RK4, adaptive DOP853) for validation and the
//!   work-precision report.

pub mod genalpha;
pub mod implicit;
pub mod ode;
pub mod params;
pub mod reference;
pub mod spectrum;

use crate::V3;
use crate::forces::drag::Aero;
use crate::forces::gravity::Gravity;
use genalpha::{GenAlpha, StepFailure, StepInfo, Workspace};
use implicit::Implicit;

/// What the run driver needs of a stepper: both generalized-α variants implement it.
pub trait Stepper {
    /// Loads the initial state into the workspace (consistent accelerations).
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]);
    /// Advances one step.
    fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure>;
    /// Advances one step of the given size (sub-steps of the step-halving retry).
    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure>;
    /// Mechanical energy [J].
    fn energy(&self, ws: &Workspace) -> f64;
    /// The energy the scheme does not increase (equals [`Stepper::energy`] when there is none).
    fn algorithmic_energy(&self, ws: &Workspace) -> f64;
    /// Energy relative to the centre of mass plus strain energy [J].
    fn internal_energy(&self, ws: &Workspace) -> f64;
    /// Angular momentum about the planet's centre [kg m²/s].
    fn angular_momentum(&self, ws: &Workspace) -> V3;
}

impl<G: Gravity, A: Aero> Stepper for GenAlpha<'_, G, A> {
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        GenAlpha::init(self, ws, x0, v0)
    }
    fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure> {
        GenAlpha::step(self, ws)
    }
    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        GenAlpha::step_dt(self, ws, dt)
    }
    fn energy(&self, ws: &Workspace) -> f64 {
        GenAlpha::energy(self, ws)
    }
    fn algorithmic_energy(&self, ws: &Workspace) -> f64 {
        GenAlpha::algorithmic_energy(self, ws)
    }
    fn internal_energy(&self, ws: &Workspace) -> f64 {
        GenAlpha::internal_energy(self, ws)
    }
    fn angular_momentum(&self, ws: &Workspace) -> V3 {
        GenAlpha::angular_momentum(self, ws)
    }
}

impl<G: Gravity, A: Aero> Stepper for Implicit<'_, G, A> {
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        Implicit::init(self, ws, x0, v0)
    }
    fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure> {
        Implicit::step(self, ws)
    }
    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        Implicit::step_dt(self, ws, dt)
    }
    fn energy(&self, ws: &Workspace) -> f64 {
        self.base.energy(ws)
    }
    fn algorithmic_energy(&self, ws: &Workspace) -> f64 {
        self.base.energy(ws)
    }
    fn internal_energy(&self, ws: &Workspace) -> f64 {
        self.base.internal_energy(ws)
    }
    fn angular_momentum(&self, ws: &Workspace) -> V3 {
        self.base.angular_momentum(ws)
    }
}
