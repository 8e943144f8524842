//! The shared generalized-α stepper with α_f = 1/2 (paper Eq. 1–8, NUMERICS §2–3).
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
//! Modes (NUMERICS §2): [`StepperMode::OnePass`] evaluates the elastic and gravity forces once,
//! at the predictor, and iterates only drag (Hulbert–Chung explicit); [`StepperMode::Converged`]
//! iterates every force to the tolerance. `M_corr` is the 3×3 per-node block
//! `m_i I + c_v k_i|V_i|(I + ê êᵀ)` of NUMERICS §3, inverted in closed form.
//!
//! Nothing here allocates: [`Workspace`] owns every buffer and is resized (never shrunk) when a
//! run of another size starts, so a worker reuses one workspace run after run.

use crate::V3;
use crate::forces::drag::{Aero, Counters, DragSample};
use crate::forces::elastic::ElasticTether;
use crate::forces::gravity::Gravity;
use crate::scene::spec::StepperMode;
use crate::stepper::params::GenAlphaParams;

/// Every buffer a step needs, reused across steps and runs.
#[derive(Debug, Default, Clone)]
pub struct Workspace {
    /// Node positions at the current time [m].
    pub x: Vec<V3>,
    /// Node velocities [m/s].
    pub v: Vec<V3>,
    /// Node accelerations [m/s²].
    pub a: Vec<V3>,
    /// Element strains at the current time (Green strain, NUMERICS §4).
    pub strain: Vec<f64>,
    /// Position increment of the step being computed [m].
    pub(crate) dx: Vec<V3>,
    pub(crate) v1: Vec<V3>,
    pub(crate) a1: Vec<V3>,
    pub(crate) f: Vec<V3>,
    pub(crate) f_cons: Vec<V3>,
    pub(crate) xm: Vec<V3>,
    pub(crate) vm: Vec<V3>,
    pub(crate) drag: Vec<DragSample>,
    /// Whether `drag` may hold a non-zero sample (cleared when a pass skips the model).
    pub(crate) drag_live: bool,
    pub(crate) d0: Vec<V3>,
    pub(crate) eps1: Vec<f64>,
    /// Start-of-step copy of `x, v, a, strain` for the step-halving retry (sized with the rest,
    /// written only when the run driver asks for it, so the retry allocates nothing).
    pub(crate) saved_x: Vec<V3>,
    pub(crate) saved_v: Vec<V3>,
    pub(crate) saved_a: Vec<V3>,
    pub(crate) saved_strain: Vec<f64>,
    pub(crate) saved_t: f64,
    pub(crate) saved_step: u64,
    /// Block-tridiagonal buffers of the implicit mode (empty otherwise).
    pub(crate) implicit: crate::stepper::implicit::Scratch,
    /// Force-evaluation counters since [`GenAlpha::init`].
    pub counters: Counters,
    /// Current time [s].
    pub t: f64,
    /// Steps taken since [`GenAlpha::init`].
    pub step: u64,
}

impl Workspace {
    /// An empty workspace; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    pub(crate) fn resize(&mut self, nodes: usize) {
        let z = V3::zeros();
        for b in [
            &mut self.x,
            &mut self.v,
            &mut self.a,
            &mut self.dx,
            &mut self.v1,
            &mut self.a1,
            &mut self.f,
            &mut self.f_cons,
            &mut self.xm,
            &mut self.vm,
            &mut self.saved_x,
            &mut self.saved_v,
            &mut self.saved_a,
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
        self.strain.clear();
        self.strain.resize(elements, 0.0);
        self.saved_strain.clear();
        self.saved_strain.resize(elements, 0.0);
    }

    /// Saves the start-of-step state (`x, v, a, strain, t, step`) into the retry buffers.
    pub fn save_state(&mut self) {
        self.saved_x.copy_from_slice(&self.x);
        self.saved_v.copy_from_slice(&self.v);
        self.saved_a.copy_from_slice(&self.a);
        self.saved_strain.copy_from_slice(&self.strain);
        self.saved_t = self.t;
        self.saved_step = self.step;
    }

    /// Restores the state saved by [`Workspace::save_state`] (the force counters keep the
    /// failed work; the drag samples are marked for clearing).
    pub fn restore_state(&mut self) {
        self.x.copy_from_slice(&self.saved_x);
        self.v.copy_from_slice(&self.saved_v);
        self.a.copy_from_slice(&self.saved_a);
        self.strain.copy_from_slice(&self.saved_strain);
        self.t = self.saved_t;
        self.step = self.saved_step;
        self.drag_live = true;
    }

    /// Sizes the implicit mode's buffers (called by its `init` only).
    pub(crate) fn resize_implicit(&mut self, nodes: usize) {
        self.implicit.resize(nodes);
    }

    /// Drag force on each node at the last step's mid-point [N] (zero outside the atmosphere).
    pub fn drag_forces(&self) -> impl Iterator<Item = &V3> {
        self.drag.iter().map(|d| &d.force)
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

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Corrector passes (force evaluations of the iterated part).
    pub iterations: u32,
    /// Nodes inside the atmosphere at the mid-point.
    pub inside: usize,
    /// Work of the drag forces over the step, `Σ F_aero·Δx` [J].
    pub drag_work: f64,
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

/// One corrector update on every node (residual form, NUMERICS §2–3): new accelerations,
/// increments and velocities from the forces in `ws.f`; returns `(‖ΔΔx‖², ‖Δx‖²)`.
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
    let (dt, am, one_am) = (u.dt, u.am, u.one_am);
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
        let dx_new = dt * v[i] + u.c1 * a[i] + u.c2 * a1[i];
        diff2 += (dx_new - dx[i]).norm_squared();
        norm2 += dx_new.norm_squared();
        dx[i] = dx_new;
        v1[i] = v[i] + u.c3 * a[i] + u.c4 * a1[i];
    }
    (diff2, norm2)
}

/// The generalized-α stepper for one scene, generic over its gravity and aerodynamic models so
/// that a model the scene leaves out is not in the compiled step at all.
#[derive(Debug, Clone, Copy)]
pub struct GenAlpha<'s, G: Gravity, A: Aero> {
    /// Lumped node masses [kg].
    pub masses: &'s [f64],
    /// Tether elements.
    pub tether: ElasticTether,
    /// Gravity model.
    pub gravity: &'s G,
    /// Aerodynamic model.
    pub aero: &'s A,
    /// Scheme parameters.
    pub params: GenAlphaParams,
    /// Step [s].
    pub dt: f64,
    /// Corrector mode.
    pub mode: StepperMode,
    /// Relative tolerance of the corrector.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: u32,
    /// Floor of the convergence scale [m].
    pub position_floor: f64,
    /// Drag iteration mass.
    pub drag_mass: DragMass,
}

impl<G: Gravity, A: Aero> GenAlpha<'_, G, A> {
    /// Loads the initial state into `ws` and computes consistent initial accelerations
    /// `a₀ = M⁻¹ F(x₀, v₀)` from the forces at that configuration.
    pub fn init(&self, ws: &mut Workspace, x0: &[V3], v0: &[V3]) {
        let n = self.masses.len();
        ws.resize(n);
        ws.x.copy_from_slice(x0);
        ws.v.copy_from_slice(v0);
        ws.counters = Counters::default();
        ws.t = 0.0;
        ws.step = 0;
        for f in ws.f.iter_mut() {
            *f = V3::zeros();
        }
        self.tether.add_static_forces(&ws.x, &mut ws.f);
        for i in 0..n {
            ws.f[i] -= self.masses[i] * self.gravity.gradient(&ws.x[i]);
        }
        ws.drag_live = true;
        if A::ACTIVE {
            self.aero
                .evaluate(&ws.x, &ws.v, &mut ws.drag, &mut ws.counters);
            for i in 0..n {
                ws.f[i] += ws.drag[i].force;
            }
        }
        for i in 0..n {
            ws.a[i] = ws.f[i] / self.masses[i];
        }
        for e in 0..n - 1 {
            ws.strain[e] = self.tether.strain(&(ws.x[e + 1] - ws.x[e]));
        }
    }

    /// Conservative forces over the step: elastic (Eq. 10, NUMERICS §4) and gravity by the
    /// discrete gradient (NUMERICS §5), written to `out`.
    #[inline]
    #[allow(clippy::too_many_arguments)] // disjoint borrows of the workspace's buffers
    fn conservative_forces(
        &self,
        ws_x: &[V3],
        d0: &[V3],
        eps0: &[f64],
        dx: &[V3],
        eps1: &mut [f64],
        out: &mut [V3],
        counters: &mut Counters,
    ) {
        for (i, f) in out.iter_mut().enumerate() {
            let x1 = ws_x[i] + dx[i];
            *f = -self.masses[i] * self.gravity.discrete_gradient(&ws_x[i], &x1);
        }
        self.tether.add_step_forces(d0, eps0, dx, eps1, out);
        counters.elastic += 1;
        counters.gravity += 1;
    }

    /// The predictor of a step (Eq. 1–2): start-of-step element vectors, `Δx* = dt·v_n`,
    /// `v* = v_n`, `a⁽⁰⁾ = a_n`. [`GenAlpha::step`] calls it first; it is public so that a bench
    /// can set up the state on which [`GenAlpha::evaluate_forces`] is timed.
    pub fn predict(&self, ws: &mut Workspace) {
        self.predict_dt(ws, self.dt)
    }

    fn predict_dt(&self, ws: &mut Workspace, dt: f64) {
        let n = self.masses.len();
        for e in 0..n - 1 {
            ws.d0[e] = ws.x[e + 1] - ws.x[e];
        }
        for i in 0..n {
            ws.dx[i] = dt * ws.v[i];
            ws.v1[i] = ws.v[i];
            ws.a1[i] = ws.a[i];
        }
    }

    /// The force evaluation of one converged corrector pass on the iterate in `ws` (after
    /// [`GenAlpha::predict`] or a step): elastic + gravity over the step and, when the model
    /// is active, drag at the mid-point state, summed into the workspace's force buffer.
    /// Returns the number of nodes inside the atmosphere. The state itself is not advanced.
    pub fn evaluate_forces(&self, ws: &mut Workspace) -> usize {
        self.pass_forces(ws, false)
    }

    /// Forces of one corrector pass into `ws.f`; with `one_pass` the conservative part is
    /// copied from `ws.f_cons` (evaluated once per step at the predictor).
    #[inline(always)]
    fn pass_forces(&self, ws: &mut Workspace, one_pass: bool) -> usize {
        let n = self.masses.len();
        if one_pass {
            ws.f.copy_from_slice(&ws.f_cons);
        } else {
            self.conservative_forces(
                &ws.x,
                &ws.d0,
                &ws.strain,
                &ws.dx,
                &mut ws.eps1,
                &mut ws.f,
                &mut ws.counters,
            );
        }
        let mut inside = 0;
        if A::ACTIVE && !self.aero.may_act(&ws.x[..n], &ws.dx[..n]) {
            // Out of reach: no evaluation; the samples only need clearing once after a pass
            // that had drag, so that they read zero force.
            if ws.drag_live {
                ws.drag.fill(DragSample::default());
                ws.drag_live = false;
            }
        } else if A::ACTIVE {
            let (x, dx) = (&ws.x[..n], &ws.dx[..n]);
            for ((xm, x), dx) in ws.xm[..n].iter_mut().zip(x).zip(dx) {
                *xm = x + 0.5 * dx;
            }
            let (v, v1) = (&ws.v[..n], &ws.v1[..n]);
            for ((vm, v), v1) in ws.vm[..n].iter_mut().zip(v).zip(v1) {
                *vm = 0.5 * (v + v1);
            }
            inside = self
                .aero
                .evaluate(&ws.xm, &ws.vm, &mut ws.drag, &mut ws.counters);
            ws.drag_live = inside > 0;
            if inside > 0 {
                for (f, d) in ws.f[..n].iter_mut().zip(&ws.drag[..n]) {
                    *f += d.force;
                }
            }
        }
        inside
    }

    /// Advances `ws` by one step of `dt`.
    pub fn step(&self, ws: &mut Workspace) -> Result<StepInfo, StepFailure> {
        self.step_dt(ws, self.dt)
    }

    /// Advances `ws` by one step of the given `dt` (the run driver's step-halving retry takes
    /// sub-steps of `self.dt / 2^h`; the scheme itself is one-step, so nothing else changes).
    pub fn step_dt(&self, ws: &mut Workspace, dt: f64) -> Result<StepInfo, StepFailure> {
        let n = self.masses.len();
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

        // Start-of-step element vectors and strains; predictor.
        self.predict_dt(ws, dt);

        let one_pass = self.mode == StepperMode::OnePass;
        if one_pass {
            self.conservative_forces(
                &ws.x,
                &ws.d0,
                &ws.strain,
                &ws.dx,
                &mut ws.eps1,
                &mut ws.f_cons,
                &mut ws.counters,
            );
        }

        let mut iterations = 0u32;
        let mut inside;
        loop {
            iterations += 1;
            inside = self.pass_forces(ws, one_pass);

            let (m, v, a, f, dr) = (self.masses, &ws.v, &ws.a, &ws.f, &ws.drag);
            let (a1, dx, v1) = (&mut ws.a1, &mut ws.dx, &mut ws.v1);
            let (diff2, norm2) = if A::ACTIVE && inside > 0 {
                correct::<true>(&u, m, v, a, f, dr, a1, dx, v1)
            } else {
                correct::<false>(&u, m, v, a, f, dr, a1, dx, v1)
            };
            if !(diff2.is_finite() && norm2.is_finite()) {
                return Err(StepFailure::NonFinite);
            }
            // One pass without drag in play is the explicit scheme: a single evaluation.
            if one_pass && inside == 0 {
                break;
            }
            let scale = norm2.sqrt().max(self.position_floor);
            let change = diff2.sqrt();
            if change <= self.tolerance * scale {
                break;
            }
            if iterations >= self.max_iterations {
                return Err(StepFailure::NotConverged {
                    residual: change / scale,
                });
            }
        }

        let mut drag_work = 0.0;
        if A::ACTIVE && inside > 0 {
            for i in 0..n {
                drag_work += ws.drag[i].force.dot(&ws.dx[i]);
            }
        }
        for i in 0..n {
            ws.x[i] += ws.dx[i];
        }
        std::mem::swap(&mut ws.v, &mut ws.v1);
        std::mem::swap(&mut ws.a, &mut ws.a1);
        for e in 0..n - 1 {
            ws.strain[e] = self.tether.strain(&(ws.x[e + 1] - ws.x[e]));
        }
        ws.t += dt;
        ws.step += 1;
        Ok(StepInfo {
            iterations,
            inside,
            drag_work,
        })
    }

    /// Total mechanical energy of the state in `ws`: kinetic + gravitational + elastic [J].
    pub fn energy(&self, ws: &Workspace) -> f64 {
        let mut e = 0.0;
        for i in 0..self.masses.len() {
            let m = self.masses[i];
            e += 0.5 * m * ws.v[i].norm_squared() + m * self.gravity.potential(&ws.x[i]);
        }
        for s in &ws.strain {
            e += self.tether.energy(*s);
        }
        e
    }

    /// The algorithmic energy `Ẽ = E + ½dt²(β − γ/2)·Σ m_i|a_i|²` [J].
    ///
    /// With α_f = 1/2 and forces whose step work equals minus the change of their potential
    /// (the discrete gradient and the slack-safe element law), a converged step changes the
    /// physical energy by `ΔE = dt²(γ/2 − β)·F_mid·Δa`, which oscillates with |a|² along an
    /// eccentric orbit: E alone is not monotone at ρ_b < 1. Writing
    /// `F_mid = M[(1 − α_m)a_{n+1} + α_m a_n]` gives `ΔẼ = dt²(γ/2 − β)(1/2 − α_m)·Σ m_i|Δa_i|² ≤ 0` for ρ_b ≤ 1, with
    /// equality at ρ_b = 1 (then β = γ/2 and Ẽ = E). This is the quantity that never increases.
    pub fn algorithmic_energy(&self, ws: &Workspace) -> f64 {
        let p = &self.params;
        let a2: f64 = self
            .masses
            .iter()
            .zip(&ws.a)
            .map(|(m, a)| m * a.norm_squared())
            .sum();
        self.energy(ws) + 0.5 * self.dt * self.dt * (p.beta - 0.5 * p.gamma) * a2
    }

    /// Energy of the motion relative to the centre of mass plus the strain energy [J]: the
    /// scale against which numerical energy growth of the tether dynamics is judged.
    pub fn internal_energy(&self, ws: &Workspace) -> f64 {
        let mt: f64 = self.masses.iter().sum();
        let vc = self
            .masses
            .iter()
            .zip(&ws.v)
            .map(|(m, v)| *m * v)
            .sum::<V3>()
            / mt;
        let mut e = 0.0;
        for i in 0..self.masses.len() {
            e += 0.5 * self.masses[i] * (ws.v[i] - vc).norm_squared();
        }
        for s in &ws.strain {
            e += self.tether.energy(*s);
        }
        e
    }

    /// Total angular momentum about the planet's centre [kg m²/s].
    pub fn angular_momentum(&self, ws: &Workspace) -> V3 {
        self.masses
            .iter()
            .zip(ws.x.iter().zip(&ws.v))
            .map(|(m, (x, v))| *m * x.cross(v))
            .sum()
    }
}
