//! Time integration.
//!
//! - [`params`]: generalized-α parameters from ρ_b (Eq. 3, 5; NUMERICS §1) and the stability
//!   limits of NUMERICS §2;
//! - [`genalpha`]: the shared predictor–corrector (Eq. 1–8) used by every scene, its
//!   allocation-free [`genalpha::Workspace`];
//! - [`ode`]: the same lumped-mass model as a first-order ODE, for the reference integrators;
//! - [`reference`]: classical baselines (fixed-step RK4, adaptive DOP853) for validation and the
//!   work-precision report.

pub mod genalpha;
pub mod ode;
pub mod params;
pub mod reference;
