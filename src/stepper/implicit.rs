//! Implicit generalized-α with Newton's method on a block-tridiagonal tangent (NUMERICS §2,
//! last paragraph).
//!
//! Parameters are Chung & Hulbert's for an implicit solve, `α_m = (2ρ_b − 1)/(ρ_b + 1)`,
//! `α_f = ρ_b/(1 + ρ_b)`, `γ = 1/2 − α_m + α_f`, `β = (1 − α_m + α_f)²/4`, whose spectral radius
//! tends to exactly ρ_b as Ω → ∞ (with α_f = 1/2 one root tends to −1 whatever α_m and β are).
//! The balance is taken at the generalized mid-points,
//!
//! ```text
//! M[(1 − α_m)a_{n+1} + α_m a_n] = F_grav(x_{n+1−α_f}) + F_aero(x_{n+1−α_f}, v_{n+1−α_f}) − F_int,
//! x_{n+1−α_f} = x_n + (1 − α_f)Δx,  v_{n+1−α_f} = (1 − α_f)v_{n+1} + α_f v_n,
//! F_int,j = −F_int,i = (A₀/l₀)·S̃(ε_n, ε_{n+1})·d_{n+1−α_f}        (element i → j)
//! ```
//!
//! with the Newmark updates of Eq. 4. The elastic force is a generalized energy-momentum form
//! (Kuhl & Crisfield's idea): `S̃ = max(0, S(ε_n, ε_{n+1}) + θ(σ(ε_{n+1}) − σ(ε_n)))`,
//! `θ = 1/2 − α_f`, with `S` the slack-safe step stress of NUMERICS §4 and `σ = E·max(ε, 0)`
//! ([`crate::forces::elastic::ElasticTether::dissipative_step_stress`]; with material damping
//! the Kelvin–Voigt stress is added and clamped like the mid-point scheme's,
//! [`crate::forces::elastic::ElasticTether::damped_dissipative_step_stress`], its `η/dt` in the
//! tangent's slope). On a taut element it
//! weights the end stresses by α_f, so the linearised scheme is Chung–Hulbert's. The work the
//! tether absorbs over a step, `A₀l₀·S̃(ε_{n+1} − ε_n) + (A₀/l₀)·S̃θ|Δd|²`, is never below the
//! strain-energy change, so the tether never pumps energy, through slack included (forces at
//! the configuration `x_{n+1−α_f}` would: `docs/stability.md`). At α_f = 1/2 this is the
//! converged mode's force. It is
//! solved for `a_{n+1}` by Newton's method with the exact tangent `(1 − α_m)M − ∂F/∂a_{n+1}`:
//! the element block `β dt²·(A₀/l₀)[S̃(1 − α_f) I + (∂S̃/∂ε_{n+1}) d_{n+1−α_f} d_{n+1}ᵀ/l₀²]`
//! (not symmetric through slack), the gravity Hessian, and the drag tangents (damping block, density gradient,
//! co-rotating wind). The tether is a chain, so the tangent is block-tridiagonal with 3×3 blocks
//! and each Newton iteration is one O(N) block-Thomas solve. There is no stability limit: steps
//! far beyond Eq. 9 damp the unresolved axial modes at the rate ρ_b per step.

use nalgebra::Matrix3;

use super::config::Convergence;
use super::model::Model;
use super::params::GenAlphaParams;
use super::scratch::ImplicitScratch as Scratch;
use super::state::{State, Workspace};
use super::{StepFailure, StepInfo, Stepper};
use crate::V3;
use crate::forces::drag::Aero;
use crate::forces::gravity::Gravity;

/// The implicit Newton scheme for one scene.
#[derive(Debug, Clone, Copy)]
pub struct Implicit<'s, G: Gravity, A: Aero> {
    /// Masses, tether and force models.
    pub model: Model<'s, G, A>,
    /// Scheme parameters ([`GenAlphaParams::chung_hulbert`]).
    pub params: GenAlphaParams,
    /// Step [s].
    pub dt: f64,
    /// Tolerance, iteration cap and floor of Newton's iteration.
    pub convergence: Convergence,
}

impl<G: Gravity, A: Aero> Stepper for Implicit<'_, G, A> {
    fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        let sc = &mut ws.implicit;
        sc.resize(x0.len());
        self.model
            .load(&mut ws.state, x0, v0, self.dt, &mut sc.f, &mut sc.drag);
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    // Node and element loops index several buffers in step; indices read clearer than zips.
    #[allow(clippy::needless_range_loop)]
    fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        let (st, sc) = (&mut ws.state, &mut ws.implicit);
        let model = &self.model;
        let masses = model.masses;
        let n = masses.len();
        let k = Coefficients::new(&self.params, dt);
        let (c1, c2, c3, c4, one_af) = (k.c1, k.c2, k.c3, k.c4, k.one_af);
        let tether = &model.tether;
        let a_l = tether.area_over_length();
        let conv = &self.convergence;

        sc.a1[..n].copy_from_slice(&st.a[..n]);
        for e in 0..n - 1 {
            sc.d0[e] = st.x[e + 1] - st.x[e];
        }
        let mut iterations = 0u32;
        let inside = loop {
            iterations += 1;
            let inside = self.assemble(st, sc, &k);
            if !sc.solve() {
                return Err(StepFailure::NonFinite);
            }
            let mut change2 = 0.0;
            let mut norm2 = 0.0;
            for i in 0..n {
                sc.a1[i] += sc.delta[i];
                change2 += (c2 * sc.delta[i]).norm_squared();
                norm2 += (dt * st.v[i] + c1 * st.a[i] + c2 * sc.a1[i]).norm_squared();
            }
            if !(change2.is_finite() && norm2.is_finite()) {
                return Err(StepFailure::NonFinite);
            }
            let scale = norm2.sqrt().max(conv.position_floor);
            let change = change2.sqrt();
            if change <= conv.tolerance * scale {
                break inside;
            }
            if iterations >= conv.max_iterations {
                return Err(StepFailure::NotConverged {
                    residual: change / scale,
                });
            }
        };

        let mut drag_work = 0.0;
        for i in 0..n {
            sc.dx[i] = dt * st.v[i] + c1 * st.a[i] + c2 * sc.a1[i];
            sc.v1[i] = st.v[i] + c3 * st.a[i] + c4 * sc.a1[i];
            if A::ACTIVE && inside > 0 {
                drag_work += sc.drag[i].force.dot(&sc.dx[i]);
            }
            st.x[i] += sc.dx[i];
        }
        // Work of the viscous stresses on the generalized mid-point element vectors of the
        // final iterate, −(A₀/l₀) Σ visc_e d_{n+1−α_f}·Δd.
        let mut damping_work = 0.0;
        if tether.viscosity > 0.0 {
            for e in 0..n - 1 {
                let dd = sc.dx[e + 1] - sc.dx[e];
                damping_work -= a_l * sc.visc[e] * (sc.d0[e] + one_af * dd).dot(&dd);
            }
        }
        model.end_step(st, &mut sc.v1, &mut sc.a1, dt);
        Ok(StepInfo {
            iterations,
            tangents: iterations,
            evaluations: 2 * iterations,
            inside,
            drag_work,
            damping_work,
        })
    }

    fn energy(&self, st: &State) -> f64 {
        self.model.energy(&st.x, &st.v, &st.strain)
    }

    fn internal_energy(&self, st: &State) -> f64 {
        self.model.internal_energy(&st.v, &st.strain)
    }

    fn angular_momentum(&self, st: &State) -> V3 {
        self.model.angular_momentum(&st.x, &st.v)
    }
}

/// The step's Newmark and generalized-α coefficients (NUMERICS §3) for a step of `dt`.
#[derive(Clone, Copy)]
struct Coefficients {
    dt: f64,
    /// dt²(½ − β)
    c1: f64,
    /// dt²β
    c2: f64,
    /// dt(1 − γ)
    c3: f64,
    /// dtγ
    c4: f64,
    /// ∂x_α/∂a = (1 − α_f)β dt²
    kx: f64,
    /// ∂v_α/∂a = (1 − α_f)γ dt
    kv: f64,
    am: f64,
    af: f64,
    one_am: f64,
    one_af: f64,
    inv_dt: f64,
}

impl Coefficients {
    fn new(p: &GenAlphaParams, dt: f64) -> Self {
        let (am, af) = (p.alpha_m, p.alpha_f);
        let (one_am, one_af) = (1.0 - am, 1.0 - af);
        let c2 = dt * dt * p.beta;
        let c4 = dt * p.gamma;
        Coefficients {
            dt,
            c1: dt * dt * (0.5 - p.beta),
            c2,
            c3: dt * (1.0 - p.gamma),
            c4,
            kx: one_af * c2,
            kv: one_af * c4,
            am,
            af,
            one_am,
            one_af,
            inv_dt: 1.0 / dt,
        }
    }
}

impl<G: Gravity, A: Aero> Implicit<'_, G, A> {
    /// One Newton iterate's residual and tangent (module doc): the state at the generalized
    /// mid-point for the current a_{n+1}, the forces (gravity, the tether's dissipative step
    /// stress with damping, drag) and their tangent blocks, the right-hand side. Returns the
    /// number of nodes inside the atmosphere.
    // Node and element loops index several buffers in step; indices read clearer than zips.
    #[allow(clippy::needless_range_loop)]
    fn assemble(&self, st: &mut State, sc: &mut Scratch, k: &Coefficients) -> usize {
        let model = &self.model;
        let masses = model.masses;
        let n = masses.len();
        let Coefficients {
            dt,
            c1,
            c2,
            c3,
            c4,
            kx,
            kv,
            am,
            af,
            one_am,
            one_af,
            inv_dt,
        } = *k;
        let tether = &model.tether;
        let a_l = tether.area_over_length();
        let l2 = tether.element_length * tether.element_length;
        let mut inside = 0usize;
        // State at the generalized mid-point for the current a_{n+1}.
        for i in 0..n {
            sc.dx[i] = dt * st.v[i] + c1 * st.a[i] + c2 * sc.a1[i];
            sc.v1[i] = st.v[i] + c3 * st.a[i] + c4 * sc.a1[i];
            sc.xm[i] = st.x[i] + one_af * sc.dx[i];
            sc.vm[i] = one_af * sc.v1[i] + af * st.v[i];
        }
        // Forces and tangent blocks.
        for i in 0..n {
            let m = masses[i];
            sc.f[i] = -m * model.gravity.gradient(&sc.xm[i]);
            sc.tangent.diag[i] =
                one_am * m * Matrix3::identity() + (kx * m) * model.gravity.hessian(&sc.xm[i]);
        }
        st.counters.elastic += 1;
        st.counters.gravity += 1;
        // Elastic forces of the generalized energy-momentum form (module doc): the
        // dissipative step stress on the element vector at the generalized mid-point,
        // d_{n+1−α_f} = d_n + (1 − α_f)Δd.
        for e in 0..n - 1 {
            let dd = sc.dx[e + 1] - sc.dx[e];
            let d1 = sc.d0[e] + dd;
            let eps1 = (d1.norm_squared() - l2) / (2.0 * l2);
            let (stress, slope, visc) =
                tether.damped_dissipative_step_stress(st.strain[e], eps1, 0.5 - af, inv_dt);
            sc.visc[e] = visc;
            if stress == 0.0 && slope == 0.0 {
                sc.tangent.set_element(e, None);
                continue;
            }
            let dg = sc.d0[e] + one_af * dd;
            let fj = (a_l * stress) * dg;
            sc.f[e] += fj;
            sc.f[e + 1] -= fj;
            // ∂(A₀/l₀ S̃ d_g)/∂Δd = A₀/l₀ [S̃(1 − α_f) I + S̃' d_g d_{n+1}ᵀ/l₀²] (not
            // symmetric through slack); Δx depends on a_{n+1} through β dt².
            let k =
                a_l * (stress * one_af * Matrix3::identity() + (slope / l2) * dg * d1.transpose());
            sc.tangent.set_element(e, Some(c2 * k));
        }
        if A::ACTIVE {
            inside = model
                .aero
                .evaluate(&sc.xm, &sc.vm, &mut sc.drag, &mut st.counters);
            if inside > 0 {
                for i in 0..n {
                    let s = &sc.drag[i];
                    if s.damping > 0.0 {
                        sc.f[i] += s.force;
                        let c = s.damping
                            * (Matrix3::identity() + s.direction * s.direction.transpose());
                        sc.tangent.diag[i] +=
                            kv * c - kx * model.aero.position_tangent(&sc.xm[i], s);
                    }
                }
            }
        }
        for i in 0..n {
            sc.rhs[i] = sc.f[i] - masses[i] * (one_am * sc.a1[i] + am * st.a[i]);
        }
        inside
    }
}
