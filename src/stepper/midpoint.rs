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

use super::config::{Convergence, CorrectorSolver};
use super::model::Model;
use super::newton_stop::{Branches, NewtonStop, Verdict};
use super::params::GenAlphaParams;
use super::scratch::MidpointScratch as Scratch;
use super::state::{State, Workspace};
use super::{AlgorithmicEnergy, StepFailure, StepInfo, Stepper};
use crate::V3;
use crate::forces::drag::{Aero, DragSample};
use crate::forces::gravity::Gravity;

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
    /// `S = (1 − α_m)M + β dt²·K_el + ½γ dt·C_drag` ([`Midpoint::assemble_tangent`]), or, on
    /// the block-diagonal passes, takes the fixed-point update itself (its predictor, loop and
    /// test, so a step the block diagonal settles is the fixed-point step bit for bit).
    ///
    /// Which passes are block-diagonal, when the kept factors are rebuilt, when the update is
    /// relaxed and when the step stops (the tolerance, or the predicted stop on the kept
    /// factors' contraction) is the policy of [`NewtonStop`] (module
    /// [`super::newton_stop`]); this function only runs the passes it asks for. A full-tangent
    /// step starts from `a⁽⁰⁾ = a_n` with the consistent increment `Δx(a_n) = dt·v_n + ½dt²a_n`
    /// (the fixed-point predictor is `dt·v_n`). Returns (passes, tangents built, nodes in the
    /// atmosphere at the last pass). What the policy costs and saves: `docs/stepper.md`.
    // The consistent start indexes several buffers in step; indices read clearer than zips.
    #[allow(clippy::needless_range_loop)]
    fn newton(
        &self,
        st: &mut State,
        sc: &mut Scratch,
        stop: &mut NewtonStop,
        u: &Update,
        inv_dt: f64,
    ) -> Result<(u32, u32, usize), StepFailure> {
        let masses = self.model.masses;
        let n = masses.len();
        let conv = &self.convergence;
        let undamped = self.model.tether.viscosity <= 0.0;
        if !stop.begin(u.dt, st.step, conv, undamped) {
            // The consistent start of a full-tangent step.
            let (v, a, a1) = (&st.v[..n], &st.a[..n], &sc.a1[..n]);
            let (dx, v1) = (&mut sc.dx[..n], &mut sc.v1[..n]);
            for i in 0..n {
                (dx[i], v1[i]) = u.increments(v[i], a[i], a1[i]);
            }
        }
        loop {
            let inside = self.pass_forces(st, sc, inv_dt, false);
            let (change, scale, verdict) = if stop.on_diagonal() {
                let (change, scale) =
                    fixed_point_update::<A>(u, masses, st, sc, inside, conv.position_floor)?;
                (change, scale, stop.diagonal_pass(change, scale))
            } else {
                let (change, scale) = self.full_tangent_update(st, sc, stop, u, inv_dt, inside)?;
                let branches = Branches {
                    start: &st.strain,
                    end: &sc.eps1,
                    element_length: self.model.tether.element_length,
                };
                (
                    change,
                    scale,
                    stop.full_pass(change, scale, inside > 0, &branches),
                )
            };
            if verdict.accepted() {
                return Ok((stop.passes(), stop.tangents(), inside));
            }
            if verdict == Verdict::NotConverged {
                return Err(StepFailure::NotConverged {
                    residual: change / scale,
                });
            }
        }
    }

    /// One full-tangent Newton update from the forces of the pass in `sc.f`: the residual
    /// (Eq. 6), new factors if the policy asks for them, `a ← a + relax·S⁻¹R` and the new
    /// increments (Eq. 1–2). Returns the change of `Δx` and the scale of the stopping test.
    fn full_tangent_update(
        &self,
        st: &State,
        sc: &mut Scratch,
        stop: &mut NewtonStop,
        u: &Update,
        inv_dt: f64,
        inside: usize,
    ) -> Result<(f64, f64), StepFailure> {
        let masses = self.model.masses;
        let n = masses.len();
        residual(u, masses, &st.a, &sc.f, &sc.a1, &mut sc.rhs);
        if stop.needs_tangent() {
            self.assemble_tangent(st, sc, u, inv_dt);
            let branches = Branches {
                start: &st.strain,
                end: &sc.eps1,
                element_length: self.model.tether.element_length,
            };
            stop.tangent_built(inside > 0, &branches);
            if !sc.tangent.factor() {
                stop.drop_factors();
                return Err(StepFailure::NonFinite);
            }
            stop.factored();
        }
        sc.tangent.solve(&mut sc.rhs, &mut sc.delta);
        let relax = stop.relaxation();
        if relax < 1.0 {
            for d in &mut sc.delta[..n] {
                *d *= relax;
            }
        }
        let (change2, norm2) = newton_update(
            u, &st.v, &st.a, &sc.delta, &mut sc.a1, &mut sc.dx, &mut sc.v1,
        );
        if !(change2.is_finite() && norm2.is_finite()) {
            stop.drop_factors();
            return Err(StepFailure::NonFinite);
        }
        Ok((
            change2.sqrt(),
            norm2.sqrt().max(self.convergence.position_floor),
        ))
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
        ws.newton.resize(x0.len().saturating_sub(1));
        sc.drag_live = true;
        self.model
            .load(&mut ws.state, x0, v0, self.dt, &mut sc.f, &mut sc.drag);
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        let (st, sc, stop) = (&mut ws.state, &mut ws.midpoint, &mut ws.newton);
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
            (iterations, tangents, inside) = self.newton(st, sc, stop, &u, inv_dt)?;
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
