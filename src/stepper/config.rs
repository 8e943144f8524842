//! The integrator's own settings: which scheme, its spectral radius, how the step is chosen and
//! how the corrector iterates. A scene's `[integrator]` table deserialises into
//! [`IntegratorSpec`]; the schemes take the parts they need ([`StepperMode`], [`Convergence`]).

use serde::{Deserialize, Serialize};

use super::params::GenAlphaParams;
use crate::error::{SpecError, check};

/// Which scheme and corrector the generalized-α stepper runs (NUMERICS §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepperMode {
    /// Mid-point scheme, elastic and gravity forces once per step, only drag iterated
    /// (Hulbert–Chung explicit).
    OnePass,
    /// Mid-point scheme, every force iterated to the tolerance (the paper's multi-corrector).
    Converged,
    /// Implicit generalized-α (Chung–Hulbert α_f = ρ_b/(1 + ρ_b)) solved by Newton's method:
    /// no stability limit.
    Implicit,
}

impl StepperMode {
    /// The name used in files and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            StepperMode::OnePass => "one-pass",
            StepperMode::Converged => "converged",
            StepperMode::Implicit => "implicit",
        }
    }

    /// The scheme parameters of this mode at spectral radius ρ_b: the mid-point scheme's
    /// (NUMERICS §1) for the one-pass and converged modes, Chung–Hulbert's for the implicit one.
    pub fn params(self, rho_b: f64) -> GenAlphaParams {
        match self {
            StepperMode::Implicit => GenAlphaParams::chung_hulbert(rho_b),
            StepperMode::OnePass | StepperMode::Converged => GenAlphaParams::midpoint(rho_b),
        }
    }

    /// Ω_lim of NUMERICS §2 that `integrator.dt_limit_multiple` counts in: Ω_iter for the
    /// converged corrector, Ω_s for one-pass; the implicit mode has no limit, so there `q`
    /// counts one-pass limits Ω_s.
    pub(crate) fn stability_limit(self, rho_b: f64) -> f64 {
        let explicit = GenAlphaParams::midpoint(rho_b);
        match self {
            StepperMode::Converged => explicit.fixed_point_limit(),
            StepperMode::OnePass | StepperMode::Implicit => explicit.one_pass_stability_limit(),
        }
    }
}

/// How the converged mode solves its corrector equations (issue 17). Both reach the same
/// fixed point of Eq. 6–8 (the equations do not change, only how they are solved), to the
/// same stopping test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CorrectorSolver {
    /// The paper's fixed-point iteration (Eq. 6–7 with the drag iteration mass of NUMERICS
    /// §3), the default: converges at the rate (Ω/Ω_iter)² per pass, only for Ω < Ω_iter.
    #[default]
    FixedPoint,
    /// Modified Newton on the block-tridiagonal tangent of the elastic and drag forces
    /// ([`super::midpoint`], `Midpoint::newton`): 2–4 passes per step whatever Ω; a step
    /// first tries the tangent's block diagonal, which is the fixed-point update, and keeps it
    /// where that converges in two passes (then the step is the fixed-point step); otherwise
    /// each pass adds a block-tridiagonal solve (`docs/stepper.md`, "Newton corrector").
    Newton,
}

impl CorrectorSolver {
    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            CorrectorSolver::Newton => "newton",
            CorrectorSolver::FixedPoint => "fixed-point",
        }
    }
}

/// How a corrector iterates: the relative tolerance of Eq. 8 (as a norm), the iteration cap and
/// the floor of the convergence test's scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// Relative tolerance on the change of the position increment.
    pub tolerance: f64,
    /// Most passes (or Newton iterations) in one step.
    pub max_iterations: u32,
    /// Floor of the scale of the test [m].
    pub position_floor: f64,
    /// How the converged mode's corrector is solved (ignored by the one-pass and implicit
    /// modes).
    pub solver: CorrectorSolver,
}

/// Stepper settings of a scene (the `[integrator]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// `"one-pass"`, `"converged"` or `"implicit"`.
    #[serde(default = "default_mode")]
    pub mode: StepperMode,
    /// Spectral radius ρ_b ∈ [0, 1] (NUMERICS §1).
    #[serde(default = "default_rho_b")]
    pub rho_b: f64,
    /// Fixed step [s]; when absent the step is automatic (Eq. 9 with `dt_safety`).
    /// Exclusive with `dt_limit_multiple`.
    pub dt_s: Option<f64>,
    /// Step as a multiple q of the theoretical stability limit of NUMERICS §2 for the run's
    /// mode and ρ_b ([`StepperMode::stability_limit`]): `dt = q·Ω_lim/ω_exact`, with `ω_exact`
    /// the true highest axial frequency of the taut chain at `dt_design_strain`
    /// ([`super::spectrum`]), not the Gershgorin bound. Exclusive with `dt_s`.
    pub dt_limit_multiple: Option<f64>,
    /// Safety factor c of the automatic step `dt = c·√2/ω_max`, 0 < c. When absent it is
    /// [`IntegratorSpec::default_dt_safety`] of the mode and ρ_b.
    #[serde(default)]
    pub dt_safety: Option<f64>,
    /// Strain assumed in the stiffness bound `k ≈ (E A/l)(1 + 3ε)` of the automatic step.
    #[serde(default = "default_design_strain")]
    pub dt_design_strain: f64,
    /// Relative convergence tolerance of the corrector (Eq. 8 as a norm).
    #[serde(default = "default_tol")]
    pub tolerance: f64,
    /// Corrector iteration cap; a step that needs more ends the run (`corrector_failed`).
    #[serde(default = "default_max_iter")]
    pub max_iterations: u32,
    /// Floor of the convergence test's scale [m].
    #[serde(default = "default_floor")]
    pub position_floor_m: f64,
    /// How the converged mode solves its corrector: `"fixed-point"` (the default, the paper's
    /// iteration) or `"newton"` (same equations and stopping test, fewer passes).
    #[serde(default)]
    pub solver: CorrectorSolver,
    /// Step-halving retry: a step that fails (non-finite state or corrector not converged) is
    /// restored and retaken as 2, then 4, … up to `2^max_step_halvings` equal sub-steps before
    /// the run ends with the failure; 0 (the default) turns the retry off. The converged
    /// corrector's fixed point converges only for Ω < Ω_iter (NUMERICS §2, rate (Ω/Ω_iter)²),
    /// so a halved step is what rescues it; the one-pass scheme never fails a step when
    /// Ω > Ω_s, it grows, and is left to the energy guard.
    #[serde(default)]
    pub max_step_halvings: u32,
    /// Per-run error estimate (issue 15): run the scene a second time at twice the step and
    /// write a Richardson estimate `q_error_est` of each key output's error ([`crate::run::assess`]).
    #[serde(default)]
    pub error_estimate: bool,
    /// Accuracy target ε: halve the step (at most `max_refinements` times) until every estimate
    /// of `accuracy_on` is ≤ ε·|q|; implies `error_estimate`. 0 (the default): no target (a
    /// campaign whose base scene sets one turns it off with `"integrator.accuracy" = 0.0`).
    #[serde(default)]
    pub accuracy: f64,
    /// The outputs the accuracy target applies to (summary column names: `delta_apoapse_m`,
    /// `peak_strain_pass`, `peak_strain_exit_{W}s` or `snap_windows` for every window, `peak_strain`,
    /// `min_probe_altitude_m`,
    /// `slack_events_pass`, `slack_events`). Default: Δapoapse and the in-pass peak strain.
    #[serde(default = "default_accuracy_on")]
    pub accuracy_on: Vec<String>,
    /// Most step halvings the accuracy target may ask for (0 to [`MAX_REFINEMENTS`]).
    #[serde(default = "default_max_refinements")]
    pub max_refinements: u32,
    /// Per-run estimate of the mesh (segment-count) error (issue 34): a partner run with half
    /// or twice the segments and Richardson in the segment length ([`crate::run::assess`]).
    #[serde(default)]
    pub mesh_error_estimate: MeshEstimate,
    /// Most segment-count doublings the accuracy target may ask for (issue 34; 0, the default:
    /// the target refines the step only). With an accuracy target and a mesh estimate, the
    /// target also applies to the mesh estimates of the `accuracy_on` outputs that converge in
    /// N; when one is above ε·|q| the row is run again with 2N segments (its own step ladder),
    /// and the run at N becomes the coarse partner of the estimate at 2N
    /// ([`crate::run::assess`]). At most [`MAX_MESH_REFINEMENTS`].
    #[serde(default)]
    pub max_mesh_refinements: u32,
}

/// The partner mesh of the mesh error estimate (`integrator.mesh_error_estimate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshEstimate {
    /// No mesh estimate (the default; the paper scenes reproduce the paper at 6 segments).
    #[default]
    None,
    /// A partner with ⌊N/2⌋ segments: about a quarter of a run's cost; in the asymptotic range
    /// from about 12 segments up.
    Coarse,
    /// A partner with 2N segments: about four runs' cost; the estimate of a coarse mesh.
    Fine,
}

impl MeshEstimate {
    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            MeshEstimate::None => "none",
            MeshEstimate::Coarse => "coarse",
            MeshEstimate::Fine => "fine",
        }
    }
}

/// The largest `integrator.max_refinements`: each halving doubles the cost of the row.
pub(crate) const MAX_REFINEMENTS: u32 = 10;

/// The largest `integrator.max_mesh_refinements`: each doubling of the segments costs about
/// four runs (twice the nodes at half the automatic step).
pub(crate) const MAX_MESH_REFINEMENTS: u32 = 4;

fn default_accuracy_on() -> Vec<String> {
    vec!["delta_apoapse_m".into(), "peak_strain_pass".into()]
}
fn default_max_refinements() -> u32 {
    4
}

fn default_mode() -> StepperMode {
    StepperMode::OnePass
}
fn default_rho_b() -> f64 {
    0.9
}
fn default_design_strain() -> f64 {
    0.03
}
fn default_tol() -> f64 {
    1e-10
}
fn default_max_iter() -> u32 {
    50
}
fn default_floor() -> f64 {
    1e-9
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        IntegratorSpec {
            mode: default_mode(),
            rho_b: default_rho_b(),
            dt_s: None,
            dt_limit_multiple: None,
            dt_safety: None,
            dt_design_strain: default_design_strain(),
            tolerance: default_tol(),
            max_iterations: default_max_iter(),
            position_floor_m: default_floor(),
            solver: CorrectorSolver::default(),
            max_step_halvings: 0,
            error_estimate: false,
            accuracy: 0.0,
            accuracy_on: default_accuracy_on(),
            max_refinements: default_max_refinements(),
            mesh_error_estimate: MeshEstimate::None,
            max_mesh_refinements: 0,
        }
    }
}

impl IntegratorSpec {
    /// The safety factor c of the automatic step when `dt_safety` is not given: 0.9
    /// (Ω = ω_max·dt ≤ 0.9·√2 = 1.27 on the Gershgorin bound, below Ω_b(0) of NUMERICS §2 at
    /// every ρ_b), except in the one-pass mode at weak numerical damping: 0.9 up to ρ_b = 0.6,
    /// falling geometrically to 0.1 at ρ_b = 0.7, and 0.1 above.
    ///
    /// Caveat: the one-pass force (elastic and gravity at the predictor) is not
    /// energy-consistent through slack/taut transitions; above ρ_b ≈ 0.6 the scheme's own
    /// dissipation no longer hides the resulting energy growth on slack-heavy scenes, and only a
    /// smaller step keeps it bounded (measurements in `docs/stability.md`, "Automatic step").
    pub fn default_dt_safety(mode: StepperMode, rho_b: f64) -> f64 {
        match mode {
            StepperMode::OnePass => {
                let w = ((rho_b - 0.6) / 0.1).clamp(0.0, 1.0);
                0.9 * (0.1f64 / 0.9).powf(w)
            }
            StepperMode::Converged | StepperMode::Implicit => 0.9,
        }
    }

    /// The safety factor c of the automatic step: `dt_safety` when given, else
    /// [`IntegratorSpec::default_dt_safety`].
    pub(crate) fn effective_dt_safety(&self) -> f64 {
        self.dt_safety
            .unwrap_or_else(|| Self::default_dt_safety(self.mode, self.rho_b))
    }

    /// The scheme parameters of the mode at this ρ_b ([`StepperMode::params`]).
    pub fn params(&self) -> GenAlphaParams {
        self.mode.params(self.rho_b)
    }

    /// The corrector's iteration settings.
    pub fn convergence(&self) -> Convergence {
        Convergence {
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            position_floor: self.position_floor_m,
            solver: self.solver,
        }
    }

    /// The step wanted before it is fitted to the duration: `dt_s`, else
    /// `dt_limit_multiple·Ω_lim/ω_exact`, else `c·√2/ω_max` (NUMERICS §2, Eq. 9).
    pub fn step(&self, omega_max: f64, omega_exact: f64) -> f64 {
        match (self.dt_s, self.dt_limit_multiple) {
            (Some(dt), _) => dt,
            (None, Some(q)) => q * self.mode.stability_limit(self.rho_b) / omega_exact,
            (None, None) => self.effective_dt_safety() * std::f64::consts::SQRT_2 / omega_max,
        }
    }

    /// Checks every range; errors name the key path under `integrator.`.
    pub fn validate(&self) -> Result<(), SpecError> {
        if !(0.0..=1.0).contains(&self.rho_b) {
            return Err(SpecError::new(
                "integrator.rho_b",
                self.rho_b,
                "a number in [0, 1]",
            ));
        }
        check::opt_positive("integrator.dt_s", self.dt_s)?;
        check::opt_positive("integrator.dt_limit_multiple", self.dt_limit_multiple)?;
        if let (Some(_), Some(q)) = (self.dt_s, self.dt_limit_multiple) {
            return Err(SpecError::new(
                "integrator.dt_limit_multiple",
                q,
                "absent when integrator.dt_s is given (integrator.dt_s and \
                 integrator.dt_limit_multiple are exclusive: give at most one)",
            ));
        }
        if self.max_step_halvings > 20 {
            return Err(SpecError::new(
                "integrator.max_step_halvings",
                self.max_step_halvings,
                "an integer from 0 to 20",
            ));
        }
        if let Some(c) = self.dt_safety {
            check::positive("integrator.dt_safety", c)?;
        }
        check::non_negative("integrator.dt_design_strain", self.dt_design_strain)?;
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(SpecError::new(
                "integrator.tolerance",
                self.tolerance,
                "0 < tol < 1",
            ));
        }
        if self.max_iterations == 0 {
            return Err(SpecError::new(
                "integrator.max_iterations",
                0,
                "an integer >= 1",
            ));
        }
        check::positive("integrator.position_floor_m", self.position_floor_m)?;
        if !(self.accuracy >= 0.0 && self.accuracy < 1.0) {
            return Err(SpecError::new(
                "integrator.accuracy",
                self.accuracy,
                "a relative accuracy 0 < accuracy < 1 (e.g. 0.01 for 1 %), or 0 for no target",
            ));
        }
        if self.max_refinements > MAX_REFINEMENTS {
            return Err(SpecError::new(
                "integrator.max_refinements",
                self.max_refinements,
                format!("an integer from 0 to {MAX_REFINEMENTS} (each halving doubles the cost)"),
            ));
        }
        if self.max_mesh_refinements > MAX_MESH_REFINEMENTS {
            return Err(SpecError::new(
                "integrator.max_mesh_refinements",
                self.max_mesh_refinements,
                format!(
                    "an integer from 0 to {MAX_MESH_REFINEMENTS} (each doubling of the segments costs ~4x)"
                ),
            ));
        }
        if self.max_mesh_refinements > 0
            && (self.accuracy == 0.0 || self.mesh_error_estimate == MeshEstimate::None)
        {
            return Err(SpecError::new(
                "integrator.max_mesh_refinements",
                self.max_mesh_refinements,
                "0 unless integrator.accuracy > 0 and integrator.mesh_error_estimate is \"coarse\" or \"fine\" (the mesh target needs both)",
            ));
        }
        if self.accuracy > 0.0 && self.accuracy_on.is_empty() {
            return Err(SpecError::new(
                "integrator.accuracy_on",
                "[]",
                "at least one output when integrator.accuracy is given",
            ));
        }
        Ok(())
    }

    /// Whether the run estimates its error (`error_estimate`, or an accuracy target).
    pub(crate) fn estimates_error(&self) -> bool {
        self.error_estimate || self.accuracy > 0.0
    }

    /// The accuracy target, when one is set (`accuracy > 0`).
    pub(crate) fn accuracy_target(&self) -> Option<f64> {
        (self.accuracy > 0.0).then_some(self.accuracy)
    }
}
