//! The paper's generalized-α scheme with α_f = 1/2 and its two correctors (paper Eq. 1–8,
//! NUMERICS §2–3): the scheme every scene shares.
//!
//! One step from `(x_n, v_n, a_n)`:
//!
//! ```text
//! predictor   Δx* = dt·v_n,  v* = v_n,  a⁽⁰⁾ = a_n                         (Eq. 1–2)
//! corrector   x_m = x_n + Δx⁽ᵏ⁾/2,  v_m = (v_n + v⁽ᵏ⁾)/2
//!             F = −F_int(x_n, x⁽ᵏ⁾) + F_grav(x_n, x⁽ᵏ⁾) + F_aero(x_m, v_m)
//!             R = F − M[(1 − α_m)a⁽ᵏ⁾ + α_m a_n]
//!             a⁽ᵏ⁺¹⁾ = a⁽ᵏ⁾ + [(1 − α_m) M_corr]⁻¹ R                         (Eq. 6–7, residual form)
//!             Δx⁽ᵏ⁺¹⁾ = dt·v_n + dt²[(1/2 − β)a_n + β a⁽ᵏ⁺¹⁾]                   (Eq. 4b)
//!             v⁽ᵏ⁺¹⁾ = v_n + dt[(1 − γ)a_n + γ a⁽ᵏ⁺¹⁾]                          (Eq. 4a)
//!             stop when ‖Δx⁽ᵏ⁺¹⁾ − Δx⁽ᵏ⁾‖ ≤ tol·max(‖Δx⁽ᵏ⁺¹⁾‖, floor)            (Eq. 8 as a norm)
//! ```
//!
//! The corrector works on the increment `Δx = x_{n+1} − x_n` (the paper's "u_n set to zero by
//! updating the reference axes"): element vectors are `d_n + (Δx_j − Δx_i)`, so neither the
//! strain nor the convergence test loses digits to the ~10⁶ m size of the positions.
//!
//! Correctors (NUMERICS §2): [`Corrector::OnePass`] evaluates the elastic and gravity forces
//! once, at the predictor, and iterates only drag (Hulbert–Chung explicit);
//! [`Corrector::Converged`] iterates every force to the tolerance, by the fixed-point update
//! above (`integrator.solver = "fixed-point"`, the default) or by modified Newton on the
//! block-tridiagonal tangent (`"newton"`, `Midpoint::newton`; same equations and test).
//! `M_corr` is the 3×3 per-node block `m_i I + c_v k_i|V_i|(I + ê êᵀ)` of NUMERICS §3,
//! inverted in closed form.

use nalgebra::Matrix3;

use super::chain::BlockChain;
use super::config::{Convergence, CorrectorSolver};
use super::model::Model;
use super::params::GenAlphaParams;
use super::state::{State, Workspace};
use super::{AlgorithmicEnergy, StepFailure, StepInfo, Stepper};
use crate::V3;
use crate::forces::drag::{Aero, DragSample};
use crate::forces::gravity::Gravity;

/// The buffers of one mid-point step, owned by the [`Workspace`].
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    /// Position increment of the step being computed [m].
    dx: Vec<V3>,
    v1: Vec<V3>,
    a1: Vec<V3>,
    f: Vec<V3>,
    f_cons: Vec<V3>,
    xm: Vec<V3>,
    vm: Vec<V3>,
    drag: Vec<DragSample>,
    /// Whether `drag` may hold a non-zero sample (cleared when a pass skips the model).
    drag_live: bool,
    d0: Vec<V3>,
    eps1: Vec<f64>,
    /// Viscous stress of each element at the last force evaluation (damped tether only).
    visc: Vec<f64>,
    /// One-pass, damped tether: increments `dt·v_n + ½dt²a_n` (the predicted mid-step
    /// velocity) over which the viscous strain rate is taken.
    dx_rate: Vec<V3>,
    /// Newton corrector: the tangent and its factors (kept across steps), the residual and the
    /// acceleration update.
    tangent: BlockChain,
    rhs: Vec<V3>,
    delta: Vec<V3>,
    /// The step size the kept factors were assembled for (0: none kept).
    tangent_dt: f64,
    /// The last step needed more than two passes on kept factors.
    slow_last: bool,
    /// Steps the Newton corrector runs on the full tangent before it tries the block-diagonal
    /// one again (0: try it at the next step).
    full_steps_left: u32,
    /// Steps between two tries of the block-diagonal start: doubled after each failed try, up
    /// to [`DIAGONAL_PROBE_MAX`], back to [`DIAGONAL_PROBE_MIN`] after a success.
    probe_interval: u32,
    /// `State::step` of the step whose pass built the kept factors.
    factor_step: u64,
    /// Each element's branch of the step stress when the kept factors were built
    /// ([`branch`]); the contraction measured on them holds while no element leaves it.
    factor_branch: Vec<u8>,
    /// Whether drag acted when the kept factors were built.
    factor_drag: bool,
    /// The last two measurements of the contraction per step of age of kept factors (on the
    /// current factors or earlier ones; ∞: none yet): kept factors `a` steps old are taken
    /// to contract by `a` times the larger of the two.
    contraction_per_step: [f64; 2],
    /// The current factors' age [steps] at their last measurement (0: none): it is
    /// extrapolated to twice that at most.
    measured_age: u64,
}

impl Scratch {
    fn resize(&mut self, nodes: usize) {
        let z = V3::zeros();
        for b in [
            &mut self.dx,
            &mut self.v1,
            &mut self.a1,
            &mut self.f,
            &mut self.f_cons,
            &mut self.xm,
            &mut self.vm,
            &mut self.dx_rate,
            &mut self.rhs,
            &mut self.delta,
        ] {
            b.clear();
            b.resize(nodes, z);
        }
        self.drag.clear();
        self.drag.resize(nodes, DragSample::default());
        let elements = nodes.saturating_sub(1);
        self.d0.clear();
        self.d0.resize(elements, z);
        self.eps1.clear();
        self.eps1.resize(elements, 0.0);
        self.visc.clear();
        self.visc.resize(elements, 0.0);
        self.factor_branch.clear();
        self.factor_branch.resize(elements, 0);
        self.contraction_per_step = [f64::INFINITY; 2];
        self.measured_age = 0;
        self.tangent.resize(nodes);
        self.tangent_dt = 0.0;
        self.slow_last = false;
        self.full_steps_left = 0;
        self.probe_interval = DIAGONAL_PROBE_MIN;
    }

    /// Marks the drag samples for clearing and drops the kept Newton factors (after the run
    /// driver restored a saved state).
    pub(crate) fn invalidate(&mut self) {
        self.drag_live = true;
        self.tangent_dt = 0.0;
        self.slow_last = false;
        self.full_steps_left = 0;
        self.probe_interval = DIAGONAL_PROBE_MIN;
        self.contraction_per_step = [f64::INFINITY; 2];
        self.measured_age = 0;
    }
}

/// The iteration mass used for drag in the corrector (NUMERICS §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DragMass {
    /// `m I + c_v k|V|(I + ê êᵀ)`, the 3×3 block inverted by Sherman–Morrison (the default).
    #[default]
    Block,
    /// The paper's scalar `m + 2 c_v |F|/|V|` (Eq. 7 as printed): same answer, more passes.
    Scalar,
    /// No drag correction, `m` alone (diverges at drag numbers above 1).
    Uncorrected,
}

/// Which corrector the mid-point scheme runs (NUMERICS §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corrector {
    /// Elastic and gravity forces once per step at the predictor, only drag iterated.
    OnePass,
    /// Every force iterated to the tolerance.
    Converged,
}

/// Constants of one step's corrector update.
#[derive(Clone, Copy)]
struct Update {
    dt: f64,
    am: f64,
    one_am: f64,
    /// `dt²(1/2 − β)`, `dt²β`, `dt(1 − γ)`, `dt·γ`.
    c1: f64,
    c2: f64,
    c3: f64,
    c4: f64,
    /// Drag damping factor `c_v` (NUMERICS §3).
    cv: f64,
    drag_mass: DragMass,
}

impl Update {
    /// The increment and velocity of an iterate with acceleration `a1` (Eq. 1–2):
    /// `Δx = dt·v_n + dt²(½ − β)a_n + dt²β·a1`, `v = v_n + dt(1 − γ)a_n + dt·γ·a1`. The one
    /// formula of the fixed-point update, the Newton update and Newton's consistent start.
    #[inline(always)]
    fn increments(&self, v: V3, a: V3, a1: V3) -> (V3, V3) {
        (
            self.dt * v + self.c1 * a + self.c2 * a1,
            v + self.c3 * a + self.c4 * a1,
        )
    }
}

/// One corrector update on every node (residual form, NUMERICS §2–3): new accelerations,
/// increments and velocities from the forces in `f`; returns `(‖ΔΔx‖², ‖Δx‖²)`.
/// `DRAG` selects the loop that reads the drag damping blocks, so that a pass without drag in
/// play runs the plain loop. All slices are cut to the node count up front: the loop has no
/// bounds checks, and each division is one scalar reciprocal per node.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn correct<const DRAG: bool>(
    u: &Update,
    masses: &[f64],
    v: &[V3],
    a: &[V3],
    f: &[V3],
    drag: &[DragSample],
    a1: &mut [V3],
    dx: &mut [V3],
    v1: &mut [V3],
) -> (f64, f64) {
    // Distinct slice arguments: the compiler knows the stores to a1, dx, v1 alias nothing read.
    let n = masses.len();
    let (v, a, f, drag) = (&v[..n], &a[..n], &f[..n], &drag[..n]);
    let (a1, dx, v1) = (&mut a1[..n], &mut dx[..n], &mut v1[..n]);
    let (am, one_am) = (u.am, u.one_am);
    let mut diff2 = 0.0;
    let mut norm2 = 0.0;
    for i in 0..n {
        let m = masses[i];
        let r = f[i] - m * (one_am * a1[i] + am * a[i]);
        let c = if DRAG { drag[i].damping } else { 0.0 };
        let da = if DRAG && c > 0.0 {
            match u.drag_mass {
                DragMass::Block => {
                    // [(1−α_m)(a I + b ê êᵀ)]⁻¹ r by Sherman–Morrison, a = m + c_v c,
                    // b = c_v c: ((a + b) r − b (ê·r) ê) / ((1−α_m) a (a + b)).
                    let b = u.cv * c;
                    let aa = m + b;
                    let e = &drag[i].direction;
                    let w = 1.0 / (one_am * aa * (aa + b));
                    ((aa + b) * w) * r - (b * w * e.dot(&r)) * e
                }
                DragMass::Scalar => r * (1.0 / (one_am * (m + 2.0 * u.cv * c))),
                DragMass::Uncorrected => r * (1.0 / (one_am * m)),
            }
        } else {
            r * (1.0 / (one_am * m))
        };
        a1[i] += da;
        let (dx_new, v1_new) = u.increments(v[i], a[i], a1[i]);
        diff2 += (dx_new - dx[i]).norm_squared();
        norm2 += dx_new.norm_squared();
        dx[i] = dx_new;
        v1[i] = v1_new;
    }
    (diff2, norm2)
}

/// One fixed-point update (Eq. 6–7 with the block drag mass, [`correct`]) from the forces of
/// the pass in `sc.f`: the change of `Δx` and the scale of the convergence test
/// `change ≤ tol·scale` (Eq. 8 as a norm). Shared by the fixed-point loop and the Newton
/// corrector's block-diagonal passes, so that those are the fixed-point step bit for bit.
#[inline(always)]
fn fixed_point_update<A: Aero>(
    u: &Update,
    masses: &[f64],
    st: &State,
    sc: &mut Scratch,
    inside: usize,
    floor: f64,
) -> Result<(f64, f64), StepFailure> {
    let (v, a, f, dr) = (&st.v, &st.a, &sc.f, &sc.drag);
    let (a1, dx, v1) = (&mut sc.a1, &mut sc.dx, &mut sc.v1);
    let (diff2, norm2) = if A::ACTIVE && inside > 0 {
        correct::<true>(u, masses, v, a, f, dr, a1, dx, v1)
    } else {
        correct::<false>(u, masses, v, a, f, dr, a1, dx, v1)
    };
    if !(diff2.is_finite() && norm2.is_finite()) {
        return Err(StepFailure::NonFinite);
    }
    Ok((diff2.sqrt(), norm2.sqrt().max(floor)))
}

/// The Newton residual `R = F − M[(1 − α_m)a⁽ᵏ⁾ + α_m a_n]` of the iterate (Eq. 6) into
/// `rhs`.
#[inline(always)]
fn residual(u: &Update, masses: &[f64], a: &[V3], f: &[V3], a1: &[V3], rhs: &mut [V3]) {
    let n = masses.len();
    let (a, f, a1, rhs) = (&a[..n], &f[..n], &a1[..n], &mut rhs[..n]);
    for i in 0..n {
        rhs[i] = f[i] - masses[i] * (u.one_am * a1[i] + u.am * a[i]);
    }
}

/// One Newton update `a ← a + δ` and the increments and velocities of the new iterate
/// (Eq. 1–2); returns `(‖β dt² δ‖², ‖Δx‖²)`, the change and scale of the stopping test.
#[inline(always)]
fn newton_update(
    u: &Update,
    v: &[V3],
    a: &[V3],
    delta: &[V3],
    a1: &mut [V3],
    dx: &mut [V3],
    v1: &mut [V3],
) -> (f64, f64) {
    let n = delta.len();
    let (v, a) = (&v[..n], &a[..n]);
    let (a1, dx, v1) = (&mut a1[..n], &mut dx[..n], &mut v1[..n]);
    let mut change2 = 0.0;
    let mut norm2 = 0.0;
    for i in 0..n {
        let d = delta[i];
        a1[i] += d;
        change2 += (u.c2 * d).norm_squared();
        (dx[i], v1[i]) = u.increments(v[i], a[i], a1[i]);
        norm2 += dx[i].norm_squared();
    }
    (change2, norm2)
}

/// The mid-point generalized-α scheme for one scene.
#[derive(Debug, Clone, Copy)]
pub struct Midpoint<'s, G: Gravity, A: Aero> {
    /// Masses, tether and force models.
    pub model: Model<'s, G, A>,
    /// Scheme parameters ([`GenAlphaParams::midpoint`]).
    pub params: GenAlphaParams,
    /// Step [s].
    pub dt: f64,
    /// One-pass or converged corrector.
    pub corrector: Corrector,
    /// Tolerance, iteration cap and floor of the corrector.
    pub convergence: Convergence,
    /// Drag iteration mass.
    pub drag_mass: DragMass,
}

impl<G: Gravity, A: Aero> Midpoint<'_, G, A> {
    /// The predictor of a step (Eq. 1–2): start-of-step element vectors, `Δx* = dt·v_n`,
    /// `v* = v_n`, `a⁽⁰⁾ = a_n`. [`Stepper::step`] calls it first; it is public so that a bench
    /// can set up the state on which [`Midpoint::evaluate_forces`] is timed.
    pub fn predict(&self, ws: &mut Workspace) {
        predict(&ws.state, &mut ws.midpoint, self.dt)
    }

    /// The force evaluation of one converged corrector pass on the iterate in `ws` (after
    /// [`Midpoint::predict`] or a step): elastic + gravity over the step and, when the model
    /// is active, drag at the mid-point state, summed into the scratch's force buffer.
    /// Returns the number of nodes inside the atmosphere. The state itself is not advanced.
    pub fn evaluate_forces(&self, ws: &mut Workspace) -> usize {
        self.pass_forces(&mut ws.state, &mut ws.midpoint, 1.0 / self.dt, false)
    }

    /// Forces of one corrector pass into `sc.f`; with `one_pass` the conservative part is
    /// copied from `sc.f_cons` (evaluated once per step at the predictor).
    #[inline(always)]
    fn pass_forces(&self, st: &mut State, sc: &mut Scratch, inv_dt: f64, one_pass: bool) -> usize {
        let n = self.model.masses.len();
        if one_pass {
            sc.f.copy_from_slice(&sc.f_cons);
        } else {
            self.model.step_forces(
                &st.x,
                &sc.d0,
                &st.strain,
                &sc.dx,
                &sc.dx,
                inv_dt,
                &mut sc.eps1,
                &mut sc.visc,
                &mut sc.f,
                &mut st.counters,
            );
        }
        let aero = self.model.aero;
        let mut inside = 0;
        if A::ACTIVE && !aero.may_act(&st.x[..n], &sc.dx[..n]) {
            // Out of reach: no evaluation; the samples only need clearing once after a pass
            // that had drag, so that they read zero force.
            if sc.drag_live {
                sc.drag.fill(DragSample::default());
                sc.drag_live = false;
            }
        } else if A::ACTIVE {
            let (x, dx) = (&st.x[..n], &sc.dx[..n]);
            for ((xm, x), dx) in sc.xm[..n].iter_mut().zip(x).zip(dx) {
                *xm = x + 0.5 * dx;
            }
            let (v, v1) = (&st.v[..n], &sc.v1[..n]);
            for ((vm, v), v1) in sc.vm[..n].iter_mut().zip(v).zip(v1) {
                *vm = 0.5 * (v + v1);
            }
            inside = aero.evaluate(&sc.xm, &sc.vm, &mut sc.drag, &mut st.counters);
            sc.drag_live = inside > 0;
            if inside > 0 {
                for (f, d) in sc.f[..n].iter_mut().zip(&sc.drag[..n]) {
                    *f += d.force;
                }
            }
        }
        inside
    }
}

impl<G: Gravity, A: Aero> Midpoint<'_, G, A> {
    /// The converged corrector solved by modified Newton (issue 17): the same equations
    /// `R(a) = F(Δx(a), v_m(a)) − M[(1 − α_m)a + α_m a_n] = 0` as the fixed-point iteration
    /// (Eq. 6–7), the same stopping test on the change of `Δx` (Eq. 8 as a norm), so the same
    /// fixed point to the tolerance. Each pass evaluates every force once at the iterate and
    /// updates `a ← a + S⁻¹R` with the block-tridiagonal tangent
    /// `S = (1 − α_m)M + β dt²·K_el + ½γ dt·C_drag` ([`Midpoint::assemble_tangent`]).
    ///
    /// A step first tries the tangent's block diagonal `(1 − α_m)M + ½γ dt·C_drag`, whose
    /// update is exactly the fixed-point iteration's (same predictor, same loop, same test):
    /// where that converges in [`DIAGONAL_PASSES`] passes (a tether whose elastic coupling is
    /// weak at this step) no solve is worth its cost and the step is the fixed-point step, bit
    /// for bit. If it has not converged by then, the rest of the step and the next
    /// [`DIAGONAL_PROBE_MIN`] steps (doubling after each further failure, up to
    /// [`DIAGONAL_PROBE_MAX`]) run on the full tangent.
    ///
    /// Full-tangent factors are kept across passes and steps (modified Newton) and rebuilt at
    /// the current iterate when a pass contracts the change by less than [`REFACTOR_RATIO`], at
    /// the start of a step when the last one needed more than two full passes on kept factors,
    /// when the step size changed, or after a restored state. A full-tangent step starts from
    /// `a⁽⁰⁾ = a_n` with the consistent increment `Δx(a_n) = dt·v_n + ½dt²a_n` (the
    /// fixed-point predictor is `dt·v_n`).
    ///
    /// Predicted stop (issue 17): where no drag acts, a full-tangent pass on factors built in
    /// an earlier step also ends the step when the change the next pass would make, the kept
    /// factors' contraction times this pass's change, is under half the tolerance
    /// ([`PREDICTION_SAFETY`]), so that the accepted iterate lies within the tolerance of the
    /// fixed point (the a-posteriori bound `θ/(1 − θ)·change` at θ ≤ ½). The contraction of
    /// factors `a` steps old is taken as `a` times the larger of the last two measured per
    /// step of age (each measured as the ratio of two successive changes on kept factors; in
    /// a step that has two such passes, the larger of that ratio and the extrapolation), and
    /// is extrapolated to at most twice the age of the factors' own last measurement. It is
    /// not used with drag (the contraction read in one pass underestimates the slow error
    /// components there: steps landed 4e-10 from the fixed point), on a damped tether, on
    /// factors built in this step, or when an element's branch of the step stress differs
    /// from the factors' or could change within the update ([`Midpoint::branches_hold`]).
    /// A calm tether in vacuum thus takes one pass per step and a second at factor ages
    /// 1, 3, 7, 15, … steps.
    ///
    /// Relaxation: when factors built at one pass contract the next change by less than
    /// [`CYCLE_RATIO`], the rest of the step adds [`RELAXATION`] times Newton's update (same
    /// fixed point): full Newton can cycle between two iterates when an element switches between
    /// taut and slack from one to the next (the stability grid above Ω_iter). Returns (passes,
    /// tangents built, nodes in the atmosphere at the last pass).
    // Node loops index several buffers in step; indices read clearer than zips.
    #[allow(clippy::needless_range_loop)]
    fn newton(
        &self,
        st: &mut State,
        sc: &mut Scratch,
        u: &Update,
        inv_dt: f64,
    ) -> Result<(u32, u32, usize), StepFailure> {
        let masses = self.model.masses;
        let n = masses.len();
        let conv = &self.convergence;
        // Block-diagonal passes (the fixed-point iteration, from its predictor) while they
        // converge in two; else the full tangent from the consistent start.
        let mut diagonal = sc.full_steps_left == 0;
        sc.full_steps_left = sc.full_steps_left.saturating_sub(1);
        if !diagonal {
            let (v, a, a1) = (&st.v[..n], &st.a[..n], &sc.a1[..n]);
            let (dx, v1) = (&mut sc.dx[..n], &mut sc.v1[..n]);
            for i in 0..n {
                (dx[i], v1[i]) = u.increments(v[i], a[i], a1[i]);
            }
        }
        let mut passes = 0u32;
        let mut tangents = 0u32;
        let mut last_change = f64::INFINITY;
        let mut refactor = sc.tangent_dt != u.dt || sc.slow_last;
        let mut diagonal_passes = 0u32;
        let undamped = self.model.tether.viscosity <= 0.0;
        // Newton's update is halved for the rest of the step once fresh factors fail to
        // contract (an element switching between taut and slack from one iterate to the next
        // makes full Newton cycle between two iterates: issue 17, the stability grid).
        let mut relax = 1.0;
        let mut last_fresh = false;
        loop {
            passes += 1;
            let inside = self.pass_forces(st, sc, inv_dt, false);
            if diagonal {
                let (change, scale) =
                    fixed_point_update::<A>(u, masses, st, sc, inside, conv.position_floor)?;
                if change <= conv.tolerance * scale {
                    sc.probe_interval = DIAGONAL_PROBE_MIN;
                    return Ok((passes, tangents, inside));
                }
                if passes >= conv.max_iterations {
                    return Err(StepFailure::NotConverged {
                        residual: change / scale,
                    });
                }
                if passes >= DIAGONAL_PASSES {
                    // Too slow: the rest of this step and the next ones on the full tangent.
                    diagonal = false;
                    diagonal_passes = passes;
                    sc.full_steps_left = sc.probe_interval;
                    sc.probe_interval = (2 * sc.probe_interval).min(DIAGONAL_PROBE_MAX);
                }
                continue;
            }
            residual(u, masses, &st.a, &sc.f, &sc.a1, &mut sc.rhs);
            // Factors built at this pass: the change they give measures the old ones.
            let fresh = refactor;
            if refactor {
                self.assemble_tangent(st, sc, u, inv_dt);
                sc.factor_step = st.step;
                sc.factor_drag = inside > 0;
                sc.measured_age = 0;
                tangents += 1;
                if !sc.tangent.factor() {
                    sc.tangent_dt = 0.0;
                    return Err(StepFailure::NonFinite);
                }
                sc.tangent_dt = u.dt;
                refactor = false;
            }
            sc.tangent.solve(&mut sc.rhs, &mut sc.delta);
            if relax < 1.0 {
                for d in &mut sc.delta[..n] {
                    *d *= relax;
                }
            }
            let (change2, norm2) = newton_update(
                u, &st.v, &st.a, &sc.delta, &mut sc.a1, &mut sc.dx, &mut sc.v1,
            );
            if !(change2.is_finite() && norm2.is_finite()) {
                sc.tangent_dt = 0.0;
                return Err(StepFailure::NonFinite);
            }
            let scale = norm2.sqrt().max(conv.position_floor);
            let change = change2.sqrt();
            let full_passes = passes - diagonal_passes;
            if last_fresh && change > CYCLE_RATIO * last_change {
                relax = RELAXATION;
            }
            last_fresh = fresh;
            // The kept factors' contraction: measured from the previous pass on them in this
            // step, else extrapolated from the last step that measured it (predicted stop).
            let age = st.step - sc.factor_step;
            let measured = !fresh && last_change.is_finite();
            let drag_free = inside == 0 && !sc.factor_drag;
            if measured && age > 0 && drag_free {
                let c = &mut sc.contraction_per_step;
                *c = [c[1], change / last_change / age as f64];
                sc.measured_age = age;
            }
            let per_step = sc.contraction_per_step[0].max(sc.contraction_per_step[1]);
            if change <= conv.tolerance * scale {
                sc.slow_last = full_passes > 2 && tangents == 0;
                return Ok((passes, tangents, inside));
            }
            let contraction = if !drag_free || age == 0 || relax < 1.0 {
                f64::INFINITY
            } else if measured {
                (change / last_change).max(per_step * age as f64)
            } else if age <= 2 * sc.measured_age {
                per_step * age as f64
            } else {
                f64::INFINITY
            };
            if undamped
                && contraction <= MAX_PREDICTED_CONTRACTION
                && PREDICTION_SAFETY * contraction * change <= conv.tolerance * scale
                && self.branches_hold(st, sc, change)
            {
                sc.slow_last = full_passes > 2 && tangents == 0;
                return Ok((passes, tangents, inside));
            }
            if passes >= conv.max_iterations {
                sc.tangent_dt = 0.0;
                return Err(StepFailure::NotConverged {
                    residual: change / scale,
                });
            }
            // A kept tangent that no longer contracts well (slack changed, the drag grew) is
            // rebuilt at the current iterate: full Newton from there. The first change after a
            // rebuild is the error the old factors left, not a measure of the new ones, so it
            // does not trigger another (issue 17: that second build was wasted, and cost up
            // to 0.8 tangents per step on a slack tether in air).
            if !fresh && change > REFACTOR_RATIO * last_change {
                refactor = true;
            }
            last_change = change;
        }
    }

    /// Whether every element is on the branch of the step stress the kept factors were built
    /// on, with its end strain further from zero than an update of `change` and the distance
    /// left to the fixed point can move it (each at most `change` in `Δx`, so at most
    /// `4·change/l₀` in strain).
    fn branches_hold(&self, st: &State, sc: &Scratch, change: f64) -> bool {
        let e = sc.factor_branch.len();
        let margin = 4.0 * change / self.model.tether.element_length;
        let (eps0, eps1, kept) = (&st.strain[..e], &sc.eps1[..e], &sc.factor_branch[..e]);
        (0..e).all(|i| branch(eps0[i], eps1[i]) == kept[i] && eps1[i].abs() > margin)
    }

    /// The converged corrector's tangent `S = −∂R/∂a` at the current iterate into
    /// `sc.tangent` (module doc of [`crate::stepper::implicit`] for the same blocks at a
    /// general α_f): per element `i → j` the block
    /// `β dt²·(A₀/l₀)[S·½ I + (∂S/∂ε₁) d_m d₁ᵀ/l₀²]` of the slack-safe step stress `S`
    /// (NUMERICS §4, with the Kelvin–Voigt slope `η/dt` on a taut damped element), `d_m` the
    /// mid-step element vector; per node `(1 − α_m)m I` plus the drag damping block
    /// `½γ dt·c(I + ê êᵀ)` of NUMERICS §3. The gravity Hessian (a relative
    /// `β dt² μ/r³ ≈ 10⁻⁶` of the mass block) and the drag's position derivative are left
    /// out: they slow the contraction by about their size and leave the fixed point as it is.
    #[allow(clippy::needless_range_loop)]
    fn assemble_tangent(&self, st: &State, sc: &mut Scratch, u: &Update, inv_dt: f64) {
        let masses = self.model.masses;
        let n = masses.len();
        let tether = &self.model.tether;
        let a_l = tether.area_over_length();
        let l2 = tether.element_length * tether.element_length;
        let t = &mut sc.tangent;
        let kv = 0.5 * u.c4;
        // Cut to length up front: the loops run without bounds checks.
        let (drag, diag) = (&sc.drag[..n], &mut t.diag[..n]);
        let (eps0, eps1, d0, dx) = (
            &st.strain[..n - 1],
            &sc.eps1[..n - 1],
            &sc.d0[..n - 1],
            &sc.dx[..n],
        );
        for i in 0..n {
            let mut d = (u.one_am * masses[i]) * Matrix3::identity();
            if A::ACTIVE && sc.drag_live {
                let s = &drag[i];
                if s.damping > 0.0 {
                    d += (kv * s.damping)
                        * (Matrix3::identity() + s.direction * s.direction.transpose());
                }
            }
            diag[i] = d;
        }
        for e in 0..n - 1 {
            sc.factor_branch[e] = branch(eps0[e], eps1[e]);
            // θ = 0: the converged mode's energy-conserving step stress (with Kelvin–Voigt).
            let (stress, slope, _) =
                tether.damped_dissipative_step_stress(eps0[e], eps1[e], 0.0, inv_dt);
            if stress == 0.0 && slope == 0.0 {
                t.set_element(e, None);
                continue;
            }
            let dd = dx[e + 1] - dx[e];
            let d1 = d0[e] + dd;
            let dm = d0[e] + 0.5 * dd;
            let k = (u.c2 * a_l)
                * ((0.5 * stress) * Matrix3::identity() + (slope / l2) * dm * d1.transpose());
            t.set_element(e, Some(k));
        }
    }
}

/// Passes the Newton corrector gives the block-diagonal (fixed-point) update before it turns
/// to the full tangent for the rest of the step: two is the least any converged step takes.
pub const DIAGONAL_PASSES: u32 = 2;

/// Steps on the full tangent after the first block-diagonal start that was too slow, before
/// the next one is tried; each further failure doubles the wait (with a fixed 32-step wait
/// the tries cost 2–3 % on a taut tether; doubling leaves one try per 512 steps there).
pub const DIAGONAL_PROBE_MIN: u32 = 32;

/// The longest wait between two tries of the block-diagonal start [steps].
pub const DIAGONAL_PROBE_MAX: u32 = 512;

/// A kept Newton tangent is rebuilt when a pass shrinks the change of `Δx` by less than this
/// factor (the contraction a fresh tangent gives on a smooth step is far below it).
pub const REFACTOR_RATIO: f64 = 0.01;

/// Fresh factors whose first measured contraction (the change after the pass that built them
/// over the change of that pass) exceeds this are not converging: the rest of the step takes
/// relaxed updates.
pub const CYCLE_RATIO: f64 = 0.5;

/// The factor on Newton's update once fresh factors failed to contract ([`CYCLE_RATIO`]): the
/// same fixed point, reached without the two-iterate cycle of a slack switch.
pub const RELAXATION: f64 = 0.5;

/// The Newton corrector stops one pass early when the change the next pass would make,
/// predicted from the measured contraction, is this many times under the tolerance.
pub const PREDICTION_SAFETY: f64 = 2.0;

/// The largest contraction a predicted stop trusts (the distance left to the fixed point is
/// then at most the last change).
pub const MAX_PREDICTED_CONTRACTION: f64 = 0.5;

/// An element's branch of the slack-safe step stress: which of its start and end strains are
/// taut. The stress is smooth in the end strain within a branch.
#[inline]
fn branch(eps0: f64, eps1: f64) -> u8 {
    u8::from(eps0 >= 0.0) | (u8::from(eps1 > 0.0) << 1)
}

/// Start-of-step element vectors and the predictor (Eq. 1–2).
fn predict(st: &State, sc: &mut Scratch, dt: f64) {
    let n = st.x.len();
    for (d, w) in sc.d0[..n - 1].iter_mut().zip(st.x.windows(2)) {
        *d = w[1] - w[0];
    }
    for (dx, v) in sc.dx[..n].iter_mut().zip(&st.v) {
        *dx = dt * v;
    }
    sc.v1[..n].copy_from_slice(&st.v[..n]);
    sc.a1[..n].copy_from_slice(&st.a[..n]);
}

impl<G: Gravity, A: Aero> Stepper for Midpoint<'_, G, A> {
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        let sc = &mut ws.midpoint;
        sc.resize(x0.len());
        sc.drag_live = true;
        self.model
            .load(&mut ws.state, x0, v0, self.dt, &mut sc.f, &mut sc.drag);
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        let (st, sc) = (&mut ws.state, &mut ws.midpoint);
        let masses = self.model.masses;
        let n = masses.len();
        let p = &self.params;
        let am = p.alpha_m;
        let u = Update {
            dt,
            am,
            one_am: 1.0 - am,
            c1: dt * dt * (0.5 - p.beta),
            c2: dt * dt * p.beta,
            c3: dt * (1.0 - p.gamma),
            c4: dt * p.gamma,
            cv: p.damping_factor(dt),
            drag_mass: self.drag_mass,
        };

        predict(st, sc, dt);

        let one_pass = self.corrector == Corrector::OnePass;
        let inv_dt = 1.0 / dt;
        if one_pass {
            // The viscous stress, evaluated once like the elastic one, takes its strain rate at
            // the predicted mid-step velocity v_n + ½dt·a_n (second order), not at v_n.
            let rate_dx = if self.model.tether.viscosity > 0.0 {
                for ((r, v), a) in sc.dx_rate.iter_mut().zip(&st.v).zip(&st.a) {
                    *r = dt * v + (0.5 * dt * dt) * a;
                }
                &sc.dx_rate
            } else {
                &sc.dx
            };
            self.model.step_forces(
                &st.x,
                &sc.d0,
                &st.strain,
                &sc.dx,
                rate_dx,
                inv_dt,
                &mut sc.eps1,
                &mut sc.visc,
                &mut sc.f_cons,
                &mut st.counters,
            );
        }

        let conv = &self.convergence;
        let mut iterations = 0u32;
        let mut tangents = 0u32;
        let mut inside;
        if !one_pass && conv.solver == CorrectorSolver::Newton {
            (iterations, tangents, inside) = self.newton(st, sc, &u, inv_dt)?;
        } else {
            loop {
                iterations += 1;
                inside = self.pass_forces(st, sc, inv_dt, one_pass);
                let (change, scale) =
                    fixed_point_update::<A>(&u, masses, st, sc, inside, conv.position_floor)?;
                // One pass without drag in play is the explicit scheme: a single evaluation.
                if one_pass && inside == 0 {
                    break;
                }
                if change <= conv.tolerance * scale {
                    break;
                }
                if iterations >= conv.max_iterations {
                    return Err(StepFailure::NotConverged {
                        residual: change / scale,
                    });
                }
            }
        }

        let evaluations = if one_pass {
            1 + if A::ACTIVE && inside > 0 {
                iterations
            } else {
                0
            }
        } else {
            iterations + tangents
        };
        let mut drag_work = 0.0;
        if A::ACTIVE && inside > 0 {
            for i in 0..n {
                drag_work += sc.drag[i].force.dot(&sc.dx[i]);
            }
        }
        let damping_work = self
            .model
            .tether
            .damping_work(&st.strain, &sc.eps1, &sc.visc);
        for i in 0..n {
            st.x[i] += sc.dx[i];
        }
        self.model.end_step(st, &mut sc.v1, &mut sc.a1, dt);
        Ok(StepInfo {
            iterations,
            tangents,
            evaluations,
            inside,
            drag_work,
            damping_work,
        })
    }

    fn energy(&self, st: &State) -> f64 {
        self.model.energy(&st.x, &st.v, &st.strain)
    }

    /// The algorithmic energy `Ẽ = E + ½dt²(β − γ/2)·Σ m_i|a_i|²` [J].
    ///
    /// With α_f = 1/2 and forces whose step work equals minus the change of their potential
    /// (the discrete gradient and the slack-safe element law), a converged step of size dt
    /// changes the physical energy by `ΔE = dt²(γ/2 − β)·F_mid·Δa`, which oscillates with |a|²
    /// along an eccentric orbit: E alone is not monotone at ρ_b < 1. Writing
    /// `F_mid = M[(1 − α_m)a_{n+1} + α_m a_n]` gives
    /// `ΔẼ = dt²(γ/2 − β)(1/2 − α_m)·Σ m_i|Δa_i|² ≤ 0` for ρ_b ≤ 1, with equality at ρ_b = 1
    /// (then β = γ/2 and Ẽ = E), whatever the accelerations the step started from: `Ẽ` taken
    /// with the dt of the steps between two states never rises. Drag and material damping only
    /// take more energy out.
    fn algorithmic_energy(&self, st: &State) -> AlgorithmicEnergy {
        let p = &self.params;
        AlgorithmicEnergy {
            energy: self.energy(st),
            coefficient: p.beta - 0.5 * p.gamma,
            mass_acceleration2: self.model.mass_weighted_acceleration2(&st.a),
        }
    }

    fn internal_energy(&self, st: &State) -> f64 {
        self.model.internal_energy(&st.v, &st.strain)
    }

    fn angular_momentum(&self, st: &State) -> V3 {
        self.model.angular_momentum(&st.x, &st.v)
    }
}
