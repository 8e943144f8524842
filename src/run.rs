//! One run: build the stepper for a scene, step it to the end with the observers, and return
//! the summary row (and the time series when the scene asks for it).
//!
//! The force models are resolved here, once per run, into a monomorphised step loop
//! (`run_with::<Gravity, Aero>`): a scene without atmosphere runs a loop that contains no
//! density or drag code at all. Failures (non-finite state, corrector non-convergence, a node
//! below the surface, energy growth without drag, optionally a strain runaway) end the run with
//! a status, the time and the step where they happened; they never panic. Optionally a failed
//! step is retried with halved sub-steps ([`step_with_retry`]).

use std::time::Instant;

use crate::V3;
use crate::forces::drag::{Aero, Counters, NoAero};
use crate::forces::gravity::Gravity;
use crate::observe::{StrainObserver, TimeSeries};
use crate::orbit::apsides;
use crate::scene::spec::StepperMode;
use crate::scene::{GravityChoice, Scene};
use crate::stepper::Stepper;
use crate::stepper::genalpha::{GenAlpha, StepFailure, StepInfo, Workspace};
use crate::stepper::implicit::Implicit;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// Reached the end time.
    Ok,
    /// The state became non-finite.
    Diverged,
    /// The corrector did not converge within the iteration cap.
    CorrectorFailed,
    /// A node went below the planet's surface.
    SurfaceImpact,
    /// Mechanical energy grew beyond the guard in a phase without drag.
    EnergyGrowth,
    /// An element flipped slack ↔ taut at every step for longer than the guard allows: an
    /// unstable axial mode saturated by the tension-only law (`run.slack_chatter_steps`).
    SlackChatter,
}

impl Status {
    /// Name used in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::CorrectorFailed => "corrector_failed",
            Status::SurfaceImpact => "surface_impact",
            Status::EnergyGrowth => "energy_growth",
            Status::SlackChatter => "slack_chatter",
        }
    }
}

/// Everything a run reports; one row of `summary.parquet` or of a campaign table.
/// Units are SI; see [`crate::table::schema`] for the column list with units.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// How the run ended.
    pub status: Status,
    /// Human-readable detail of a failure (empty when ok).
    pub status_detail: String,
    /// Time at which the run ended [s].
    pub end_time: f64,
    /// Nodes (segments + 1).
    pub nodes: u64,
    /// Tether mass [kg].
    pub tether_mass: f64,
    /// Whole-run peak strain.
    pub peak_strain: f64,
    /// Element of the whole-run peak (0 at the orbiter).
    pub peak_strain_element: i64,
    /// Time of the whole-run peak [s].
    pub peak_strain_time: f64,
    /// Whole-run peak strain of the element attached to the orbiter.
    pub peak_strain_orbiter_link: f64,
    /// Whole-run peak strain of the element attached to the probe.
    pub peak_strain_probe_link: f64,
    /// E·peak strain [Pa].
    pub peak_stress: f64,
    /// Peak strain during the atmospheric pass (NaN without a pass).
    pub peak_strain_pass: f64,
    /// Element of the in-pass peak.
    pub peak_strain_pass_element: i64,
    /// Time of the in-pass peak [s].
    pub peak_strain_pass_time: f64,
    /// Whether the whole-run peak strain exceeded the material's strain limit.
    pub strain_limit_exceeded: bool,
    /// Whether the whole-run peak stress exceeded the tensile strength.
    pub strength_exceeded: bool,
    /// Slack events over the run.
    pub slack_events: u64,
    /// Slack events in the pass window.
    pub slack_events_pass: u64,
    /// Time with at least one slack element [s].
    pub slack_time: f64,
    /// Longest run of consecutive steps in which one element flipped slack ↔ taut every step.
    pub slack_flip_run_max: u64,
    /// Start of the pass window (NaN without a pass) [s].
    pub pass_start: f64,
    /// End of the pass window [s].
    pub pass_end: f64,
    /// Osculating apoapse altitude of the centre of mass at t = 0 [m].
    pub apoapse_start: f64,
    /// … at the end [m].
    pub apoapse_end: f64,
    /// Osculating periapse altitude at t = 0 [m].
    pub periapse_start: f64,
    /// … at the end [m].
    pub periapse_end: f64,
    /// Lowest altitude of the probe above the ellipsoid [m].
    pub min_probe_altitude: f64,
    /// Mechanical energy at t = 0 [J].
    pub energy_start: f64,
    /// Mechanical energy at the end [J].
    pub energy_end: f64,
    /// Largest |E − E₀ − W_drag|/|E₀| over the energy samples (the energy drift of a
    /// conservative scene, the energy-balance residual of one with drag); NaN when not observed.
    pub energy_drift_rel: f64,
    /// Largest rise of the algorithmic energy (see [`GenAlpha::algorithmic_energy`]) between
    /// two energy samples [J]; ≤ round-off when it never increases.
    pub algorithmic_energy_max_rise: f64,
    /// Largest rise of the mechanical energy in a drag-free phase over the energy guard's scale
    /// (internal energy at the phase start, at least the strain energy at the strain limit):
    /// the quantity the `energy_growth` guard compares with `run.energy_growth_limit`; NaN when
    /// energy is not observed.
    pub energy_growth_max: f64,
    /// Largest |L − L₀|/|L₀| over the samples.
    pub angular_momentum_drift_rel: f64,
    /// Largest |L_z − L_z0|/|L₀| over the samples.
    pub angular_momentum_z_drift_rel: f64,
    /// Work of all drag forces [J] (≤ 0).
    pub drag_work: f64,
    /// `(E_end − E_start − W_drag)/|W_drag|`, NaN when there was no drag.
    pub energy_balance_rel: f64,
    /// Inertial angular rate of the orbiter–probe line at t = 0 [rad/s].
    pub tether_rate_start: f64,
    /// … at the end [rad/s].
    pub tether_rate_end: f64,
    /// Steps taken.
    pub steps: u64,
    /// Step [s].
    pub dt: f64,
    /// Ω = ω_max·dt with the scene's stiffness bound.
    pub omega_dt: f64,
    /// Ω = ω_exact·dt with the true highest axial frequency of the taut chain at the design
    /// strain ([`crate::stepper::spectrum`]); the Ω of the limits of NUMERICS §2.
    pub omega_dt_exact: f64,
    /// Failed steps restored and retaken with halved sub-steps (one per restoration; 0 when
    /// `integrator.max_step_halvings = 0`).
    pub step_retries: u64,
    /// Mean corrector passes per step.
    pub corrector_iterations_mean: f64,
    /// Most corrector passes in one step.
    pub corrector_iterations_max: u64,
    /// Force-evaluation counters.
    pub counters: Counters,
    /// Wall-clock time of the run [s].
    pub wall_time: f64,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The summary row.
    pub summary: RunSummary,
    /// The time series, when the scene asked for one.
    pub timeseries: Option<TimeSeries>,
}

/// Runs a scene to its end time with a reusable workspace.
pub fn run_scene(scene: &Scene, ws: &mut Workspace) -> RunOutput {
    match (&scene.gravity, &scene.drag) {
        (GravityChoice::PointMass(g), None) => run_with(scene, g, &NoAero, ws),
        (GravityChoice::PointMass(g), Some(d)) => run_with(scene, g, d, ws),
        (GravityChoice::J2(g), None) => run_with(scene, g, &NoAero, ws),
        (GravityChoice::J2(g), Some(d)) => run_with(scene, g, d, ws),
    }
}

/// The stepper of a scene with explicit models (used by tests that inject their own).
pub fn stepper_for<'s, G: Gravity, A: Aero>(
    scene: &'s Scene,
    gravity: &'s G,
    aero: &'s A,
) -> GenAlpha<'s, G, A> {
    GenAlpha {
        masses: &scene.masses,
        tether: scene.tether,
        gravity,
        aero,
        params: scene.params,
        dt: scene.dt,
        mode: scene.mode,
        tolerance: scene.tolerance,
        max_iterations: scene.max_iterations,
        position_floor: scene.position_floor,
        drag_mass: Default::default(),
    }
}

fn centre_of_mass(m: &[f64], x: &[V3], v: &[V3]) -> (V3, V3) {
    let mt: f64 = m.iter().sum();
    let r = m.iter().zip(x).map(|(m, x)| *m * x).sum::<V3>() / mt;
    let u = m.iter().zip(v).map(|(m, v)| *m * v).sum::<V3>() / mt;
    (r, u)
}

fn line_rate(x: &[V3], v: &[V3]) -> f64 {
    let n = x.len() - 1;
    let d = x[0] - x[n];
    let dd = v[0] - v[n];
    (d.cross(&dd) / d.norm_squared()).norm()
}

/// Runs a scene with the given models; the generic core of [`run_scene`]. The scene's mode
/// picks the stepper (explicit/multi-corrector generalized-α, or the implicit Newton mode).
pub fn run_with<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    aero: &A,
    ws: &mut Workspace,
) -> RunOutput {
    let base = stepper_for(scene, gravity, aero);
    if scene.mode == StepperMode::Implicit {
        drive(scene, &Implicit { base }, A::ACTIVE, ws)
    } else {
        drive(scene, &base, A::ACTIVE, ws)
    }
}

fn halvings_note(max_halvings: u32) -> String {
    if max_halvings == 0 {
        String::new()
    } else {
        format!(
            " (also with the step cut into {} sub-steps)",
            1u64 << max_halvings
        )
    }
}

/// One step of `dt` with the optional step-halving retry (`integrator.max_step_halvings`).
///
/// With `max_halvings = 0` this is exactly `stepper.step`. Otherwise the start-of-step state is
/// saved in the workspace's retry buffers (no allocation); a step that fails with a non-finite
/// state or a corrector that does not converge (the failures a smaller Ω can cure: the
/// fixed-point iteration of the converged mode converges iff Ω < Ω_iter, NUMERICS §2, and
/// Newton's basin grows as dt shrinks) is restored and retaken as 2 equal sub-steps; if any
/// sub-step fails, the whole step is restored again and retaken as 4, … up to
/// `2^max_halvings` sub-steps. Each restoration adds one to `retries`. The scheme is one-step,
/// so sub-steps need no start-up; the step counter and time advance by one nominal step.
/// Energy growth is not retried: it is a property of the trajectory, sampled every
/// `run.energy_every` steps, not of one step. The returned info sums the corrector passes and
/// drag work of the sub-steps.
fn step_with_retry<S: Stepper>(
    stepper: &S,
    ws: &mut Workspace,
    dt: f64,
    max_halvings: u32,
    retries: &mut u64,
) -> Result<StepInfo, StepFailure> {
    if max_halvings == 0 {
        return stepper.step(ws);
    }
    ws.save_state();
    let mut failure = match stepper.step(ws) {
        Ok(info) => return Ok(info),
        Err(e) => e,
    };
    for h in 1..=max_halvings {
        ws.restore_state();
        *retries += 1;
        let parts = 1u64 << h;
        let sub = dt / parts as f64;
        let mut total = StepInfo {
            iterations: 0,
            inside: 0,
            drag_work: 0.0,
        };
        let mut done = true;
        for _ in 0..parts {
            match stepper.step_dt(ws, sub) {
                Ok(info) => {
                    total.iterations += info.iterations;
                    total.inside = total.inside.max(info.inside);
                    total.drag_work += info.drag_work;
                }
                Err(e) => {
                    failure = e;
                    done = false;
                    break;
                }
            }
        }
        if done {
            ws.t = ws.saved_t + dt;
            ws.step = ws.saved_step + 1;
            return Ok(total);
        }
    }
    Err(failure)
}

/// The observed step loop, generic over the stepper.
fn drive<S: Stepper>(
    scene: &Scene,
    stepper: &S,
    aero_active: bool,
    ws: &mut Workspace,
) -> RunOutput {
    let wall = Instant::now();
    stepper.init(ws, &scene.x0, &scene.v0);
    let n = scene.nodes();
    let gm = scene.planet.gm;
    let r_ref = scene.altitude_reference_radius;
    let planet = scene.planet;
    let r_max = planet.equatorial_radius.max(planet.polar_radius);
    let r_max2 = r_max * r_max;

    let (rc, vc) = centre_of_mass(&scene.masses, &ws.x, &ws.v);
    let ap0 = apsides(gm, &rc, &vc);
    let energy_start = stepper.energy(ws);
    let l_start = stepper.angular_momentum(ws);
    let tether_rate_start = line_rate(&ws.x, &ws.v);
    let material = scene.material;
    let energy_floor = 0.5
        * material.youngs_modulus
        * material.strain_limit
        * material.strain_limit
        * scene.tether.area
        * scene.tether.element_length
        * scene.elements() as f64;

    let mut strain = StrainObserver::new(&ws.strain);
    // Period-2 slack chatter means an unstable mode only for the explicit modes: the implicit
    // mode's unresolved modes chatter legitimately while it damps them by ρ_b per step.
    let chatter_guard = scene.slack_chatter_steps > 0 && scene.mode != StepperMode::Implicit;
    let mut series = (scene.timeseries_every > 0).then(|| {
        let mut s = TimeSeries::default();
        s.push(0, 0.0, &ws.strain, &ws.x, &ws.v);
        s
    });

    let mut status = Status::Ok;
    let mut detail = String::new();
    let mut iter_sum = 0u64;
    let mut retries = 0u64;
    let mut iter_max = 0u64;
    let mut drag_work = 0.0;
    let mut min_probe_alt = planet.altitude(&ws.x[n - 1]);
    let mut pass_start = f64::NAN;
    let mut last_inside = f64::NAN;
    let mut pass_prev = false;
    let mut energy_drift = 0.0f64;
    let mut l_drift = 0.0f64;
    let mut lz_drift = 0.0f64;
    let mut energy_prev = stepper.algorithmic_energy(ws);
    let mut energy_max_rise = f64::NEG_INFINITY;
    // Energy guard state: reference energy at the start of the current drag-free phase.
    let mut guard_ref = energy_start;
    let mut guard_scale = stepper.internal_energy(ws).max(energy_floor);
    let mut drag_since_sample = false;
    let mut growth_max = f64::NEG_INFINITY;
    let observe_energy = scene.energy_every > 0;
    let l_norm = l_start.norm();

    // A node already below the surface at t = 0 ends the run at once.
    let below = |x: &[V3]| {
        x.iter()
            .position(|x| x.norm_squared() < r_max2 && planet.altitude(x) < 0.0)
    };
    if let Some(i) = below(&ws.x) {
        status = Status::SurfaceImpact;
        detail = format!("node {i} starts below the surface");
    }

    while status == Status::Ok && ws.step < scene.steps {
        let info = match step_with_retry(
            stepper,
            ws,
            scene.dt,
            scene.max_step_halvings,
            &mut retries,
        ) {
            Ok(info) => info,
            Err(StepFailure::NonFinite) => {
                status = Status::Diverged;
                detail = format!(
                    "non-finite state in step {} at t = {:.6} s{}",
                    ws.step + 1,
                    ws.t,
                    halvings_note(scene.max_step_halvings)
                );
                break;
            }
            Err(StepFailure::NotConverged { residual }) => {
                status = Status::CorrectorFailed;
                detail = format!(
                    "corrector did not converge in {} iterations (relative change {residual:.3e}) in step {} at t = {:.6} s{}",
                    scene.max_iterations,
                    ws.step + 1,
                    ws.t,
                    halvings_note(scene.max_step_halvings)
                );
                break;
            }
        };
        let t = ws.t;
        iter_sum += info.iterations as u64;
        iter_max = iter_max.max(info.iterations as u64);
        drag_work += info.drag_work;
        if info.inside > 0 {
            if pass_start.is_nan() {
                pass_start = t - scene.dt;
            }
            last_inside = t;
            drag_since_sample = true;
        }
        let pass_now = !last_inside.is_nan() && t - last_inside <= scene.post_pass_time;
        strain.observe(t, scene.dt, &ws.strain, pass_prev, pass_now);
        pass_prev = pass_now;
        if scene.strain_runaway_limit > 0.0 && strain.peak.value > scene.strain_runaway_limit {
            status = Status::Diverged;
            detail = format!(
                "strain runaway: element {} at Green strain {:.3e} (guard {}) in step {} at t = {t:.6} s",
                strain.peak.element, strain.peak.value, scene.strain_runaway_limit, ws.step
            );
            break;
        }
        if chatter_guard && strain.flip_run_max >= scene.slack_chatter_steps as u64 {
            status = Status::SlackChatter;
            detail = format!(
                "slack chatter: element {} flipped slack/taut at each of {} consecutive steps (guard {}), an axial mode beyond the stability limit (omega_dt_exact {:.3}), step {} at t = {t:.6} s",
                strain.flip_run_element,
                strain.flip_run_max,
                scene.slack_chatter_steps,
                scene.omega_exact * scene.dt,
                ws.step
            );
            break;
        }

        let probe_alt = planet.altitude(&ws.x[n - 1]);
        min_probe_alt = min_probe_alt.min(probe_alt);
        if let Some(i) = below(&ws.x) {
            status = Status::SurfaceImpact;
            detail = format!(
                "node {i} below the surface in step {} at t = {t:.6} s",
                ws.step
            );
            break;
        }

        if observe_energy
            && (ws.step.is_multiple_of(scene.energy_every as u64) || ws.step == scene.steps)
        {
            let e = stepper.energy(ws);
            let l = stepper.angular_momentum(ws);
            energy_drift =
                energy_drift.max((e - energy_start - drag_work).abs() / energy_start.abs());
            l_drift = l_drift.max((l - l_start).norm() / l_norm);
            lz_drift = lz_drift.max((l.z - l_start.z).abs() / l_norm);
            let ea = stepper.algorithmic_energy(ws);
            energy_max_rise = energy_max_rise.max(ea - energy_prev);
            energy_prev = ea;
            if !e.is_finite() {
                status = Status::Diverged;
                detail = format!("non-finite energy in step {} at t = {t:.6} s", ws.step);
                break;
            }
            let drag_free = !drag_since_sample;
            if drag_since_sample {
                guard_ref = e;
                guard_scale = stepper.internal_energy(ws).max(energy_floor);
                drag_since_sample = false;
            } else {
                growth_max = growth_max.max((e - guard_ref) / guard_scale);
            }
            if drag_free
                && scene.energy_growth_limit > 0.0
                && e - guard_ref > scene.energy_growth_limit * guard_scale
            {
                status = Status::EnergyGrowth;
                detail = format!(
                    "energy rose by {:.3e} J (guard {:.3e} J) without drag, step {} at t = {t:.6} s",
                    e - guard_ref,
                    scene.energy_growth_limit * guard_scale,
                    ws.step
                );
                break;
            }
        }
        if let Some(s) = series.as_mut()
            && (ws.step.is_multiple_of(scene.timeseries_every as u64) || ws.step == scene.steps)
        {
            s.push(ws.step, t, &ws.strain, &ws.x, &ws.v);
        }
    }

    let (rc, vc) = centre_of_mass(&scene.masses, &ws.x, &ws.v);
    let ap1 = apsides(gm, &rc, &vc);
    let energy_end = stepper.energy(ws);
    let e_mod = scene.tether.youngs_modulus;
    let peak = strain.peak;
    let ppass = strain.peak_pass;
    let has_drag = aero_active && !pass_start.is_nan();
    let finite_end = energy_end.is_finite();
    let summary = RunSummary {
        status,
        status_detail: detail,
        end_time: ws.t,
        nodes: n as u64,
        tether_mass: scene.tether_mass,
        peak_strain: peak.value,
        peak_strain_element: peak.element,
        peak_strain_time: peak.time,
        peak_strain_orbiter_link: strain.element_peaks[0],
        peak_strain_probe_link: strain.element_peaks[scene.elements() - 1],
        peak_stress: e_mod * peak.value.max(0.0),
        peak_strain_pass: ppass.value,
        peak_strain_pass_element: ppass.element,
        peak_strain_pass_time: ppass.time,
        strain_limit_exceeded: peak.value > material.strain_limit,
        strength_exceeded: e_mod * peak.value > material.tensile_strength,
        slack_events: strain.slack_events,
        slack_events_pass: strain.slack_events_pass,
        slack_time: strain.slack_time,
        slack_flip_run_max: strain.flip_run_max,
        pass_start,
        pass_end: if last_inside.is_nan() {
            f64::NAN
        } else {
            (last_inside + scene.post_pass_time).min(ws.t)
        },
        apoapse_start: ap0.apoapse_radius - r_ref,
        apoapse_end: ap1.apoapse_radius - r_ref,
        periapse_start: ap0.periapse_radius - r_ref,
        periapse_end: ap1.periapse_radius - r_ref,
        min_probe_altitude: min_probe_alt,
        energy_start,
        energy_end,
        energy_drift_rel: if observe_energy && finite_end {
            energy_drift
        } else {
            f64::NAN
        },
        algorithmic_energy_max_rise: if observe_energy && ws.step > 0 {
            energy_max_rise
        } else {
            f64::NAN
        },
        energy_growth_max: if observe_energy && growth_max > f64::NEG_INFINITY {
            growth_max
        } else {
            f64::NAN
        },
        angular_momentum_drift_rel: if observe_energy { l_drift } else { f64::NAN },
        angular_momentum_z_drift_rel: if observe_energy { lz_drift } else { f64::NAN },
        drag_work,
        energy_balance_rel: if has_drag {
            (energy_end - energy_start - drag_work) / drag_work.abs()
        } else {
            f64::NAN
        },
        tether_rate_start,
        tether_rate_end: line_rate(&ws.x, &ws.v),
        steps: ws.step,
        dt: scene.dt,
        omega_dt: scene.omega_max * scene.dt,
        omega_dt_exact: scene.omega_exact * scene.dt,
        step_retries: retries,
        corrector_iterations_mean: if ws.step > 0 {
            iter_sum as f64 / ws.step as f64
        } else {
            0.0
        },
        corrector_iterations_max: iter_max,
        counters: ws.counters,
        wall_time: wall.elapsed().as_secs_f64(),
    };
    RunOutput {
        summary,
        timeseries: series,
    }
}
