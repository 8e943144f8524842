//! Implicit generalized-α with Newton's method on a block-tridiagonal tangent (issue 5;
//! NUMERICS §2, last paragraph).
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
//! ([`crate::forces::elastic::ElasticTether::dissipative_step_stress`]). On a taut element it
//! weights the end stresses by α_f, so the linearised scheme is Chung–Hulbert's. The work the
//! tether absorbs over a step, `A₀l₀·S̃(ε_{n+1} − ε_n) + (A₀/l₀)·S̃θ|Δd|²`, is never below the
//! strain-energy change, so the tether never pumps energy, through slack included. (Forces at
//! the configuration `x_{n+1−α_f}` do: they let the 96-segment tether gain energy at
//! ρ_b ≥ 0.5, docs/stability.md.) At α_f = 1/2 this is the converged mode's force. It is
//! solved for `a_{n+1}` by Newton's method with the exact tangent `(1 − α_m)M − ∂F/∂a_{n+1}`:
//! the element block `β dt²·(A₀/l₀)[S̃(1 − α_f) I + (∂S̃/∂ε_{n+1}) d_{n+1−α_f} d_{n+1}ᵀ/l₀²]`
//! (not symmetric through slack), the gravity Hessian, and the drag tangents (damping block, density gradient,
//! co-rotating wind). The tether is a chain, so the tangent is block-tridiagonal with 3×3 blocks
//! and each Newton iteration is one O(N) block-Thomas solve. There is no stability limit: steps
//! far beyond Eq. 9 damp the unresolved axial modes at the rate ρ_b per step.

use nalgebra::Matrix3;

use super::genalpha::{GenAlpha, StepFailure, StepInfo, Workspace};
use super::params::GenAlphaParams;
use crate::V3;
use crate::forces::drag::Aero;
use crate::forces::gravity::Gravity;

/// Buffers of the block-Thomas solve, owned by the [`Workspace`].
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    diag: Vec<Matrix3<f64>>,
    upper: Vec<Matrix3<f64>>,
    lower: Vec<Matrix3<f64>>,
    dinv: Vec<Matrix3<f64>>,
    rhs: Vec<V3>,
    delta: Vec<V3>,
}

impl Scratch {
    pub(crate) fn resize(&mut self, nodes: usize) {
        let z = Matrix3::zeros();
        for b in [&mut self.diag, &mut self.dinv] {
            b.clear();
            b.resize(nodes, z);
        }
        for b in [&mut self.upper, &mut self.lower] {
            b.clear();
            b.resize(nodes.saturating_sub(1), z);
        }
        for b in [&mut self.rhs, &mut self.delta] {
            b.clear();
            b.resize(nodes, V3::zeros());
        }
    }

    /// Solves the block-tridiagonal system in place: `delta = S⁻¹ rhs`. Returns false when a
    /// pivot block is singular.
    fn solve(&mut self) -> bool {
        let n = self.diag.len();
        // Forward elimination: D'_i = D_i − L_i D'_{i−1}⁻¹ U_{i−1}, r'_i = r_i − L_i D'_{i−1}⁻¹ r'_{i−1}.
        match self.diag[0].try_inverse() {
            Some(inv) => self.dinv[0] = inv,
            None => return false,
        }
        for i in 1..n {
            let l = self.lower[i - 1] * self.dinv[i - 1];
            let d = self.diag[i] - l * self.upper[i - 1];
            let r = self.rhs[i] - l * self.rhs[i - 1];
            self.rhs[i] = r;
            match d.try_inverse() {
                Some(inv) => self.dinv[i] = inv,
                None => return false,
            }
        }
        // Back substitution.
        self.delta[n - 1] = self.dinv[n - 1] * self.rhs[n - 1];
        for i in (0..n - 1).rev() {
            self.delta[i] = self.dinv[i] * (self.rhs[i] - self.upper[i] * self.delta[i + 1]);
        }
        true
    }
}

/// The implicit Newton stepper for one scene. It shares its models, masses and settings with
/// a [`GenAlpha`] (whose `params` must be [`GenAlphaParams::chung_hulbert`]).
#[derive(Debug, Clone, Copy)]
pub struct Implicit<'s, G: Gravity, A: Aero> {
    /// Models, masses, step and tolerances.
    pub base: GenAlpha<'s, G, A>,
}

impl<G: Gravity, A: Aero> Implicit<'_, G, A> {
    /// Loads the initial state (consistent accelerations) and sizes the solver buffers.
    pub fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        self.base.init(ws, x0, v0);
        ws.resize_implicit(self.base.masses.len());
    }

    /// Advances `ws` by one step.
    pub fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure> {
        self.step_dt(ws, self.base.dt)
    }

    /// Advances `ws` by one step of the given `dt` (used by the run driver's retry).
    pub fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        let b = &self.base;
        let n = b.masses.len();
        let p: &GenAlphaParams = &b.params;
        let (am, af) = (p.alpha_m, p.alpha_f);
        let (one_am, one_af) = (1.0 - am, 1.0 - af);
        let c1 = dt * dt * (0.5 - p.beta);
        let c2 = dt * dt * p.beta;
        let c3 = dt * (1.0 - p.gamma);
        let c4 = dt * p.gamma;
        let kx = one_af * c2; // ∂x_α/∂a = (1 − α_f)β dt²
        let kv = one_af * c4; // ∂v_α/∂a = (1 − α_f)γ dt
        let tether = &b.tether;
        let a_l = tether.area_over_length();
        let l2 = tether.element_length * tether.element_length;

        for i in 0..n {
            ws.a1[i] = ws.a[i];
        }
        for e in 0..n - 1 {
            ws.d0[e] = ws.x[e + 1] - ws.x[e];
        }
        let mut iterations = 0u32;
        let mut inside = 0usize;
        loop {
            iterations += 1;
            // State at the generalized mid-point for the current a_{n+1}.
            for i in 0..n {
                ws.dx[i] = dt * ws.v[i] + c1 * ws.a[i] + c2 * ws.a1[i];
                ws.v1[i] = ws.v[i] + c3 * ws.a[i] + c4 * ws.a1[i];
                ws.xm[i] = ws.x[i] + one_af * ws.dx[i];
                ws.vm[i] = one_af * ws.v1[i] + af * ws.v[i];
            }
            // Forces and tangent blocks.
            let sc = &mut ws.implicit;
            for i in 0..n {
                let m = b.masses[i];
                ws.f[i] = -m * b.gravity.gradient(&ws.xm[i]);
                sc.diag[i] =
                    one_am * m * Matrix3::identity() + (kx * m) * b.gravity.hessian(&ws.xm[i]);
            }
            ws.counters.elastic += 1;
            ws.counters.gravity += 1;
            // Elastic forces of the generalized energy-momentum form (module doc): the
            // dissipative step stress on the element vector at the generalized mid-point,
            // d_{n+1−α_f} = d_n + (1 − α_f)Δd.
            for e in 0..n - 1 {
                let dd = ws.dx[e + 1] - ws.dx[e];
                let d1 = ws.d0[e] + dd;
                let eps1 = (d1.norm_squared() - l2) / (2.0 * l2);
                let (stress, slope) =
                    b.tether
                        .dissipative_step_stress(ws.strain[e], eps1, 0.5 - af);
                if stress == 0.0 && slope == 0.0 {
                    sc.upper[e] = Matrix3::zeros();
                    sc.lower[e] = Matrix3::zeros();
                    continue;
                }
                let dg = ws.d0[e] + one_af * dd;
                let fj = (a_l * stress) * dg;
                ws.f[e] += fj;
                ws.f[e + 1] -= fj;
                // ∂(A₀/l₀ S̃ d_g)/∂Δd = A₀/l₀ [S̃(1 − α_f) I + S̃' d_g d_{n+1}ᵀ/l₀²] (not
                // symmetric through slack); Δx depends on a_{n+1} through β dt².
                let k = a_l
                    * (stress * one_af * Matrix3::identity() + (slope / l2) * dg * d1.transpose());
                let kk = c2 * k;
                sc.diag[e] += kk;
                sc.diag[e + 1] += kk;
                sc.upper[e] = -kk;
                sc.lower[e] = -kk;
            }
            if A::ACTIVE {
                inside = b
                    .aero
                    .evaluate(&ws.xm, &ws.vm, &mut ws.drag, &mut ws.counters);
                if inside > 0 {
                    for i in 0..n {
                        let s = &ws.drag[i];
                        if s.damping > 0.0 {
                            ws.f[i] += s.force;
                            let c = s.damping
                                * (Matrix3::identity() + s.direction * s.direction.transpose());
                            sc.diag[i] += kv * c - kx * b.aero.position_tangent(&ws.xm[i], s);
                        }
                    }
                }
            }
            for i in 0..n {
                sc.rhs[i] = ws.f[i] - b.masses[i] * (one_am * ws.a1[i] + am * ws.a[i]);
            }
            if !sc.solve() {
                return Err(StepFailure::NonFinite);
            }
            let mut change2 = 0.0;
            let mut norm2 = 0.0;
            for i in 0..n {
                ws.a1[i] += sc.delta[i];
                change2 += (c2 * sc.delta[i]).norm_squared();
                norm2 += (dt * ws.v[i] + c1 * ws.a[i] + c2 * ws.a1[i]).norm_squared();
            }
            if !(change2.is_finite() && norm2.is_finite()) {
                return Err(StepFailure::NonFinite);
            }
            let scale = norm2.sqrt().max(b.position_floor);
            let change = change2.sqrt();
            if change <= b.tolerance * scale {
                break;
            }
            if iterations >= b.max_iterations {
                return Err(StepFailure::NotConverged {
                    residual: change / scale,
                });
            }
        }

        let mut drag_work = 0.0;
        for i in 0..n {
            ws.dx[i] = dt * ws.v[i] + c1 * ws.a[i] + c2 * ws.a1[i];
            ws.v1[i] = ws.v[i] + c3 * ws.a[i] + c4 * ws.a1[i];
            if A::ACTIVE && inside > 0 {
                drag_work += ws.drag[i].force.dot(&ws.dx[i]);
            }
            ws.x[i] += ws.dx[i];
        }
        std::mem::swap(&mut ws.v, &mut ws.v1);
        std::mem::swap(&mut ws.a, &mut ws.a1);
        for e in 0..n - 1 {
            ws.strain[e] = b.tether.strain(&(ws.x[e + 1] - ws.x[e]));
        }
        ws.t += dt;
        ws.step += 1;
        Ok(StepInfo {
            iterations,
            inside,
            drag_work,
        })
    }
}
