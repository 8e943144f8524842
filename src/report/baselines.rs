//! The classical baselines of the work-precision report, observed like a generalized-α run.
//!
//! Both integrate [`LumpedOde`] — the same node masses, tension-only elements, analytic gravity
//! gradient and drag that the generalized-α stepper discretises — extended by one state
//! component, the drag work `W' = Σ F_drag·v` (stored in MJ, so that it never drives DOP853's
//! step-size control). `W` is thus integrated at the method's own order, and the energy balance
//! `E_end − E_start − W` of a baseline measures its integration error, not a quadrature error.
//!
//! - [`rk4_observed`]: fixed-step classical RK4 (with the compensated update of
//!   [`crate::stepper::reference::rk4`]) that calls [`StrainObserver`] after every step, exactly
//!   as [`crate::run`] does after every generalized-α step: same parabola-vertex peak, same slack
//!   counting, same pass window ("any node below the atmosphere limit", checked at the step end
//!   instead of the step mid-point).
//! - [`dop853_observed`]: adaptive DOP853 ([`dop853_each`]) whose output grid is uniform with
//!   spacing `h_s` (the report uses an eighth of the axial period `2π/ω_max`). The strains are
//!   observed on that grid; the grid caps the DOP853 step at `h_s`, which is part of its cost.
//!   Peaks are then refined: the `K` grid intervals with the highest parabola-vertex peaks (for
//!   the in-pass and for the whole-run peak) are integrated again from their stored start state
//!   with `2R` output points, and the peak is read off that fine grid.
//!
//! # How sampling limits the strain measurements
//!
//! A peak located by the parabola through three samples `h` apart errs by `O((ωh)³)` of the
//! oscillation amplitude, ω the frequency of the peaking motion. For the generalized-α and RK4
//! runs `h = dt`, so this sampling error shrinks with the step like `dt³`: below the
//! generalized-α's `dt²` truncation error, but *above* RK4's `dt⁴` one — RK4's in-pass peak
//! strain converges at order 3 once the sampling error dominates. For DOP853 the refinement
//! brings the sampling error to `O((ω h_s/R)³)`, about 1e-9 of the amplitude at
//! `ω h_s = π/4, R = 256`; the peak can still be missed if more than `K` intervals have coarse
//! peaks above the true maximum's coarse estimate (K = 8 by default). Slack events are counted
//! on the samples: a slack episode shorter than the sample spacing can be missed (DOP853:
//! `h_s`; the steppers: `dt`).

use std::time::Instant;

use crate::V3;
use crate::forces::drag::Aero;
use crate::forces::gravity::Gravity;
use crate::observe::StrainObserver;
use crate::orbit::apsides;
use crate::scene::Scene;
use crate::stepper::ode::LumpedOde;
use crate::stepper::reference::{OdeSystem, RefError, dop853_each};

use super::precision::Observation;

/// Drag work is carried in the state in units of 1/WORK_SCALE J (MJ).
const WORK_SCALE: f64 = 1e-6;

/// A Green strain beyond this ends a baseline run as `diverged` (a physical tether breaks
/// long before; an unstable fixed-step run gets here long before overflowing).
const STRAIN_GUARD: f64 = 1.0;

/// Thread CPU time [s] where the platform offers it (64-bit Linux), else `None`.
pub fn thread_cpu_time() -> Option<f64> {
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        unsafe extern "C" {
            fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
        }
        const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
        let mut ts = Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable `struct timespec` of the 64-bit Linux ABI.
        let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return Some(ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64);
        }
    }
    None
}

/// Measures the CPU time of the calling thread (wall time where that is unavailable).
#[derive(Debug, Clone, Copy)]
pub struct CpuTimer {
    cpu: Option<f64>,
    wall: Instant,
}

impl CpuTimer {
    /// Starts measuring.
    pub fn start() -> Self {
        CpuTimer {
            cpu: thread_cpu_time(),
            wall: Instant::now(),
        }
    }

    /// Seconds since [`CpuTimer::start`].
    pub fn seconds(&self) -> f64 {
        match (self.cpu, thread_cpu_time()) {
            (Some(a), Some(b)) => b - a,
            _ => self.wall.elapsed().as_secs_f64(),
        }
    }

    /// Which clock this platform measures with.
    pub fn clock_name() -> &'static str {
        if thread_cpu_time().is_some() {
            "thread CPU time (clock_gettime CLOCK_THREAD_CPUTIME_ID)"
        } else {
            "wall-clock time"
        }
    }
}

/// [`LumpedOde`] plus the drag work as a last state component.
struct WorkOde<'s, G: Gravity, A: Aero> {
    inner: LumpedOde<'s, G, A>,
    n: usize,
}

impl<'s, G: Gravity, A: Aero> WorkOde<'s, G, A> {
    fn new(scene: &'s Scene, gravity: &'s G, aero: &'s A) -> Self {
        let inner = LumpedOde::new(&scene.masses, scene.tether, gravity, aero);
        let n = inner.dim();
        WorkOde { inner, n }
    }
}

impl<G: Gravity, A: Aero> OdeSystem for WorkOde<'_, G, A> {
    fn dim(&self) -> usize {
        self.n + 1
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.n;
        self.inner.rhs(t, &y[..n], &mut dydt[..n]);
        dydt[n] = WORK_SCALE * self.inner.drag_power();
    }
}

/// Initial state `(x, v, W = 0)`.
fn initial_state(scene: &Scene) -> Vec<f64> {
    let mut y = Vec::with_capacity(6 * scene.nodes() + 1);
    for p in &scene.x0 {
        y.extend_from_slice(p.as_slice());
    }
    for p in &scene.v0 {
        y.extend_from_slice(p.as_slice());
    }
    y.push(0.0);
    y
}

#[inline]
fn node(y: &[f64], i: usize) -> V3 {
    V3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2])
}

#[inline]
fn velocity(y: &[f64], nodes: usize, i: usize) -> V3 {
    node(y, nodes + i)
}

/// Mechanical energy (kinetic + gravity + strain) of a packed state [J]; the same formula as
/// [`crate::stepper::genalpha::GenAlpha::energy`].
fn energy<G: Gravity>(scene: &Scene, gravity: &G, y: &[f64]) -> f64 {
    let n = scene.nodes();
    let mut e = 0.0;
    for i in 0..n {
        let m = scene.masses[i];
        e += 0.5 * m * velocity(y, n, i).norm_squared() + m * gravity.potential(&node(y, i));
    }
    for k in 0..n - 1 {
        e += scene
            .tether
            .energy(scene.tether.strain(&(node(y, k + 1) - node(y, k))));
    }
    e
}

/// Apoapse radius of the centre of mass of a packed state [m].
fn apoapse(scene: &Scene, y: &[f64]) -> f64 {
    let n = scene.nodes();
    let mt: f64 = scene.masses.iter().sum();
    let mut r = V3::zeros();
    let mut u = V3::zeros();
    for i in 0..n {
        r += scene.masses[i] * node(y, i);
        u += scene.masses[i] * velocity(y, n, i);
    }
    apsides(scene.planet.gm, &(r / mt), &(u / mt)).apoapse_radius
}

fn strains_into(scene: &Scene, y: &[f64], out: &mut [f64]) {
    for (k, s) in out.iter_mut().enumerate() {
        *s = scene.tether.strain(&(node(y, k + 1) - node(y, k)));
    }
}

/// Whether any node is below the atmosphere limit (never, without atmosphere).
fn any_inside(scene: &Scene, y: &[f64]) -> bool {
    let Some(drag) = scene.drag.as_ref() else {
        return false;
    };
    let atm = &drag.atmosphere;
    (0..scene.nodes()).any(|i| {
        let x = node(y, i);
        atm.may_be_inside(&x) && scene.planet.altitude(&x) < atm.limit_altitude
    })
}

/// A node below the surface, as in [`crate::run`].
fn node_below_surface(scene: &Scene, y: &[f64]) -> Option<usize> {
    let p = &scene.planet;
    let r_max = p.equatorial_radius.max(p.polar_radius);
    (0..scene.nodes()).find(|&i| {
        let x = node(y, i);
        x.norm_squared() < r_max * r_max && p.altitude(&x) < 0.0
    })
}

/// Parabola vertex through `(−h, p2), (0, p1), (h, s)` when `p1` is a local maximum, as in
/// [`StrainObserver`].
#[inline]
fn vertex(p2: f64, p1: f64, s: f64) -> Option<f64> {
    if p1 >= p2 && p1 >= s {
        let curv = p2 - 2.0 * p1 + s;
        if curv < 0.0 {
            let d = p2 - s;
            Some(p1 - d * d / (8.0 * curv))
        } else {
            Some(p1)
        }
    } else {
        None
    }
}

/// Per-sample bookkeeping shared by the baselines: strains, the [`StrainObserver`], the pass
/// window (the logic of [`crate::run`], on samples) and the failure guards.
struct Sampler<'s> {
    scene: &'s Scene,
    strain: Vec<f64>,
    observer: StrainObserver,
    last_inside: f64,
    pass_prev: bool,
    /// Largest sampled (not interpolated) strain, whole run and in the pass.
    raw_peak: f64,
    raw_peak_pass: f64,
    failure: Option<(&'static str, String)>,
}

impl<'s> Sampler<'s> {
    fn new(scene: &'s Scene, y0: &[f64]) -> Self {
        let mut strain = vec![0.0; scene.elements()];
        strains_into(scene, y0, &mut strain);
        let raw_peak = strain.iter().copied().fold(f64::NAN, f64::max);
        Sampler {
            scene,
            observer: StrainObserver::new(&strain),
            strain,
            last_inside: f64::NAN,
            pass_prev: false,
            raw_peak,
            raw_peak_pass: f64::NAN,
            failure: None,
        }
    }

    /// Observes the state `y` at time `t`, `h` after the previous sample; returns whether the
    /// sample was in the pass window. Records a failure (and ignores later samples) on a
    /// non-finite state, a node below the surface or an absurd strain.
    fn sample(&mut self, t: f64, h: f64, y: &[f64]) -> bool {
        if self.failure.is_some() {
            return false;
        }
        let scene = self.scene;
        if !y.iter().all(|v| v.is_finite()) {
            self.failure = Some(("diverged", format!("non-finite state at t = {t:.6} s")));
            return false;
        }
        strains_into(scene, y, &mut self.strain);
        if let Some(i) = node_below_surface(scene, y) {
            self.failure = Some((
                "surface_impact",
                format!("node {i} below the surface at t = {t:.6} s"),
            ));
            return false;
        }
        if let Some(e) = self.strain.iter().position(|s| s.abs() > STRAIN_GUARD) {
            self.failure = Some((
                "diverged",
                format!(
                    "strain {:.3e} of element {e} at t = {t:.6} s (unstable)",
                    self.strain[e]
                ),
            ));
            return false;
        }
        if any_inside(scene, y) {
            self.last_inside = t;
        }
        let pass_now = !self.last_inside.is_nan() && t - self.last_inside <= scene.post_pass_time;
        self.observer
            .observe(t, h, &self.strain, self.pass_prev, pass_now);
        self.pass_prev = pass_now;
        for &s in &self.strain {
            self.raw_peak = self.raw_peak.max(s);
            if pass_now {
                self.raw_peak_pass = self.raw_peak_pass.max(s);
            }
        }
        pass_now
    }

    /// The observation of a finished (or failed) run ending in state `y`.
    fn finish<G: Gravity>(
        &self,
        gravity: &G,
        y0: &[f64],
        y: &[f64],
        error: Option<(&'static str, String)>,
        counters: (u64, u64, u64),
    ) -> Observation {
        let scene = self.scene;
        let n = scene.nodes();
        let (status, detail) = error
            .or_else(|| self.failure.clone())
            .map(|(s, d)| (s.to_string(), d))
            .unwrap_or_else(|| ("ok".to_string(), String::new()));
        let has_air = scene.drag.is_some();
        Observation {
            status,
            detail,
            x_final: (0..n).map(|i| node(y, i)).collect(),
            delta_apoapse: apoapse(scene, y) - apoapse(scene, y0),
            peak_strain_pass: if has_air {
                self.observer.peak_pass.value
            } else {
                f64::NAN
            },
            slack_events_pass: if has_air {
                self.observer.slack_events_pass as f64
            } else {
                f64::NAN
            },
            peak_strain: self.observer.peak.value,
            slack_events: self.observer.slack_events as f64,
            energy_start: energy(scene, gravity, y0),
            energy_end: energy(scene, gravity, y),
            drag_work: y[6 * n] / WORK_SCALE,
            steps: counters.0,
            force_evaluations: counters.1,
            aero_evaluations: counters.2,
            corrector_iterations_mean: f64::NAN,
        }
    }
}

/// Fixed-step RK4 over `steps` steps of `duration/steps`, observed after every step.
pub fn rk4_observed<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    aero: &A,
    duration: f64,
    steps: u64,
) -> Observation {
    let mut sys = WorkOde::new(scene, gravity, aero);
    let d = sys.dim();
    let y0 = initial_state(scene);
    let mut y = y0.clone();
    let dt = duration / steps as f64;
    let half = 0.5 * dt;
    let sixth = dt / 6.0;
    let mut k1 = vec![0.0; d];
    let mut k2 = vec![0.0; d];
    let mut k3 = vec![0.0; d];
    let mut k4 = vec![0.0; d];
    let mut tmp = vec![0.0; d];
    let mut comp = vec![0.0; d];
    let mut sampler = Sampler::new(scene, &y0);
    let mut taken = 0u64;
    for i in 0..steps {
        let t = i as f64 * dt;
        let t_end = if i + 1 == steps {
            duration
        } else {
            (i + 1) as f64 * dt
        };
        sys.rhs(t, &y, &mut k1);
        for ((w, &yi), &k) in tmp.iter_mut().zip(&y).zip(&k1) {
            *w = yi + half * k;
        }
        sys.rhs(t + half, &tmp, &mut k2);
        for ((w, &yi), &k) in tmp.iter_mut().zip(&y).zip(&k2) {
            *w = yi + half * k;
        }
        sys.rhs(t + half, &tmp, &mut k3);
        for ((w, &yi), &k) in tmp.iter_mut().zip(&y).zip(&k3) {
            *w = yi + dt * k;
        }
        sys.rhs(t_end, &tmp, &mut k4);
        for (((((yi, ci), &a), &b), &c), &e) in y
            .iter_mut()
            .zip(comp.iter_mut())
            .zip(&k1)
            .zip(&k2)
            .zip(&k3)
            .zip(&k4)
        {
            let dy = sixth * (a + 2.0 * (b + c) + e) + *ci;
            let sum = *yi + dy;
            *ci = dy - (sum - *yi);
            *yi = sum;
        }
        taken += 1;
        sampler.sample(t_end, dt, &y);
        if sampler.failure.is_some() {
            break;
        }
    }
    let c = sys.inner.counters;
    sampler.finish(gravity, &y0, &y, None, (taken, c.elastic, c.aero))
}

/// A grid interval whose coarse samples show a strain peak, kept for refinement.
#[derive(Debug, Clone)]
struct Candidate {
    /// Coarse (parabola-vertex) estimate of the interval's peak.
    value: f64,
    /// Start of the two-sample interval around the peaking sample [s].
    t0: f64,
    /// Its end [s].
    t1: f64,
    /// State at `t0`.
    y0: Vec<f64>,
    /// Whether the peaking sample was in the pass window.
    pass: bool,
}

/// Keeps the `k` highest candidates, one per interval.
fn offer(list: &mut Vec<Candidate>, k: usize, c: &Candidate) {
    if let Some(existing) = list.iter_mut().find(|o| o.t0 == c.t0) {
        existing.value = existing.value.max(c.value);
        return;
    }
    if list.len() < k {
        list.push(c.clone());
        return;
    }
    let worst = list
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.value.total_cmp(&b.1.value))
        .map(|(i, w)| (i, w.value));
    if let Some((i, v)) = worst
        && c.value > v
    {
        list[i] = c.clone();
    }
}

/// Options of [`dop853_observed`].
#[derive(Debug, Clone, Copy)]
pub struct Dop853Sampling {
    /// Output-grid spacing h_s [s].
    pub spacing: f64,
    /// Grid intervals refined per peak kind (in-pass, whole run).
    pub candidates: usize,
    /// Refinement factor R: a refined interval of 2·h_s gets 2R output points.
    pub refine: usize,
}

/// DOP853 at `(rtol, atol)` on a uniform output grid, with the peak refinement of the module
/// docs; the returned counters include the refinement integrations.
pub fn dop853_observed<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    aero: &A,
    duration: f64,
    rtol: f64,
    atol: f64,
    sampling: Dop853Sampling,
) -> Observation {
    let mut sys = WorkOde::new(scene, gravity, aero);
    let y0 = initial_state(scene);
    let samples = (duration / sampling.spacing).ceil().max(2.0) as usize;
    let h = duration / samples as f64;
    let times: Vec<f64> = (1..=samples)
        .map(|k| if k == samples { duration } else { k as f64 * h })
        .collect();

    let mut sampler = Sampler::new(scene, &y0);
    let elements = scene.elements();
    // The two previous samples: (time, state, strains, pass flag).
    let mut hist: Vec<(f64, Vec<f64>, Vec<f64>, bool)> =
        vec![(0.0, y0.clone(), sampler.strain.clone(), false)];
    let mut pass_list: Vec<Candidate> = Vec::new();
    let mut whole_list: Vec<Candidate> = Vec::new();
    let mut y_end = y0.clone();
    let k = sampling.candidates;
    let result = dop853_each(&mut sys, 0.0, &y0, &times, rtol, atol, |_, t, y| {
        let pass_now = sampler.sample(t, h, y);
        y_end.copy_from_slice(y);
        if sampler.failure.is_some() {
            return;
        }
        if hist.len() == 2 {
            let (t2, y2, s2, _) = &hist[0];
            let (_, _, s1, pass1) = &hist[1];
            let mut best = f64::NEG_INFINITY;
            for e in 0..elements {
                if let Some(v) = vertex(s2[e], s1[e], sampler.strain[e]) {
                    best = best.max(v);
                }
            }
            if best.is_finite() {
                let c = Candidate {
                    value: best,
                    t0: *t2,
                    t1: t,
                    y0: y2.clone(),
                    pass: *pass1,
                };
                if c.pass {
                    offer(&mut pass_list, k, &c);
                }
                offer(&mut whole_list, k, &c);
            }
            hist.remove(0);
        }
        hist.push((t, y.to_vec(), sampler.strain.clone(), pass_now));
    });

    let mut steps = 0u64;
    let mut error = match result {
        Ok(stats) => {
            steps += stats.steps as u64;
            None
        }
        Err(RefError::NonFinite { t }) => Some((
            "diverged",
            format!("DOP853: non-finite state or derivative at t = {t:.6} s"),
        )),
        Err(e) => Some(("solver_failed", format!("DOP853: {e}"))),
    };
    let mut obs_peak = sampler.raw_peak;
    let mut obs_peak_pass = sampler.raw_peak_pass;
    if error.is_none() && sampler.failure.is_none() {
        // Refine the candidate intervals (each once, even when it is in both lists).
        let mut all: Vec<Candidate> = whole_list.clone();
        for c in &pass_list {
            if !all.iter().any(|o| o.t0 == c.t0) {
                all.push(c.clone());
            }
        }
        let points = 2 * sampling.refine.max(1);
        let mut strain = vec![0.0; elements];
        for c in &all {
            let hf = (c.t1 - c.t0) / points as f64;
            let fine: Vec<f64> = (1..=points)
                .map(|j| {
                    if j == points {
                        c.t1
                    } else {
                        c.t0 + j as f64 * hf
                    }
                })
                .collect();
            strains_into(scene, &c.y0, &mut strain);
            let mut p2 = strain.clone();
            let mut p1 = strain.clone();
            let mut count = 1usize;
            let mut peak = strain.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let r = dop853_each(&mut sys, c.t0, &c.y0, &fine, rtol, atol, |_, _, y| {
                strains_into(scene, y, &mut strain);
                for e in 0..elements {
                    if count >= 2
                        && let Some(v) = vertex(p2[e], p1[e], strain[e])
                    {
                        peak = peak.max(v);
                    }
                    peak = peak.max(strain[e]);
                    p2[e] = p1[e];
                    p1[e] = strain[e];
                }
                count += 1;
            });
            match r {
                Ok(stats) => steps += stats.steps as u64,
                Err(e) => {
                    error = Some(("solver_failed", format!("DOP853 peak refinement: {e}")));
                    break;
                }
            }
            obs_peak = obs_peak.max(peak);
            if pass_list.iter().any(|o| o.t0 == c.t0) {
                obs_peak_pass = obs_peak_pass.max(peak);
            }
        }
    }
    let c = sys.inner.counters;
    let mut obs = sampler.finish(gravity, &y0, &y_end, error, (steps, c.elastic, c.aero));
    obs.peak_strain = obs_peak;
    if scene.drag.is_some() {
        obs.peak_strain_pass = obs_peak_pass;
    }
    obs
}
