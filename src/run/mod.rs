//! One run: build the scheme for a scene, step it to the end under the observers, and return
//! the summary row (and the time series when the scene asks for it).
//!
//! The force models are resolved here, once per run, into a monomorphised step loop
//! (`run_with::<Gravity, Aero>`): a scene without atmosphere runs a loop that contains no
//! density or drag code at all. Failures (non-finite state, corrector non-convergence, or a
//! guard of [`crate::observe`]) end the run with a status, the time and the step where they
//! happened; they never panic. Optionally a failed step is retried with halved sub-steps
//! ([`retry`]). A scene that asks for an error estimate, an accuracy target or chaotic-spread
//! replicas runs several times ([`assess`]).

pub mod aerobraking;
pub mod assess;
pub mod retry;

use std::time::Instant;

pub use crate::observe::{RunSummary, Status, TimeSeries};

use crate::forces::drag::{Aero, NoAero};
use crate::forces::gravity::Gravity;
use crate::observe::strain::StrainSettings;
use crate::observe::{Bound, Energetics, ObserveConfig, RunObservers, Sample, guards};
use crate::scene::{GravityChoice, Scene};
use crate::stepper::{
    Corrector, DragMass, Implicit, Midpoint, Model, StepInfo, Stepper, StepperMode, Workspace,
};

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The summary row.
    pub summary: RunSummary,
    /// The time series, when the scene asked for one.
    pub timeseries: Option<TimeSeries>,
    /// The passes of a multi-pass run (`[aerobraking]`; `None` for a single pass).
    pub passes: Option<Vec<crate::observe::passes::PassRow>>,
}

/// Runs a scene to its end time with a reusable workspace: one run, or the runs of its
/// assessment when it asks for one ([`assess::run_assessed`]).
pub fn run_scene(scene: &Scene, ws: &mut Workspace) -> RunOutput {
    if assess::requested(scene) {
        assess::run_assessed(scene, ws)
    } else {
        run_single(scene, ws)
    }
}

/// Runs a scene once at its own step, ignoring any assessment it asks for (the
/// work-precision and convergence reports, which vary the step themselves).
pub fn run_single(scene: &Scene, ws: &mut Workspace) -> RunOutput {
    if let Some(a) = &scene.source.aerobraking {
        return aerobraking::run(scene, a, ws);
    }
    match (&scene.gravity, &scene.drag) {
        (GravityChoice::PointMass(g), None) => run_with(scene, g, &NoAero, ws),
        (GravityChoice::PointMass(g), Some(d)) => run_with(scene, g, d, ws),
        (GravityChoice::J2(g), None) => run_with(scene, g, &NoAero, ws),
        (GravityChoice::J2(g), Some(d)) => run_with(scene, g, d, ws),
    }
}

/// The model of a scene with explicit force models.
pub(crate) fn model_of<'s, G: Gravity, A: Aero>(
    scene: &'s Scene,
    gravity: &'s G,
    aero: &'s A,
) -> Model<'s, G, A> {
    Model {
        masses: &scene.masses,
        tether: scene.tether,
        gravity,
        aero,
    }
}

/// The mid-point scheme of a scene (its one-pass or converged corrector; the implicit mode is
/// run as converged by this scheme) with explicit force models (tests inject their own).
pub fn midpoint_for<'s, G: Gravity, A: Aero>(
    scene: &'s Scene,
    gravity: &'s G,
    aero: &'s A,
) -> Midpoint<'s, G, A> {
    Midpoint {
        model: model_of(scene, gravity, aero),
        params: scene.params,
        dt: scene.dt,
        corrector: match scene.mode {
            StepperMode::OnePass => Corrector::OnePass,
            StepperMode::Converged | StepperMode::Implicit => Corrector::Converged,
        },
        convergence: scene.convergence,
        drag_mass: DragMass::default(),
    }
}

/// The implicit scheme of a scene with explicit force models (the scene's parameters must be
/// Chung–Hulbert's, as [`Scene::build`] gives them in the implicit mode).
pub fn implicit_for<'s, G: Gravity, A: Aero>(
    scene: &'s Scene,
    gravity: &'s G,
    aero: &'s A,
) -> Implicit<'s, G, A> {
    Implicit {
        model: model_of(scene, gravity, aero),
        params: scene.params,
        dt: scene.dt,
        convergence: scene.convergence,
    }
}

/// Runs a scene with the given models; the generic core of [`run_scene`]. The scene's mode
/// picks the scheme.
pub fn run_with<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    aero: &A,
    ws: &mut Workspace,
) -> RunOutput {
    if scene.mode == StepperMode::Implicit {
        drive(scene, &implicit_for(scene, gravity, aero), A::ACTIVE, ws)
    } else {
        drive(scene, &midpoint_for(scene, gravity, aero), A::ACTIVE, ws)
    }
}

/// What the observers of a scene need to know of it.
pub(crate) fn observe_config(scene: &Scene, aero_active: bool) -> ObserveConfig<'_> {
    let material = scene.material;
    let run = &scene.source.run;
    ObserveConfig {
        planet: scene.planet,
        masses: &scene.masses,
        altitude_reference_radius: scene.altitude_reference_radius,
        aero_active,
        steps: scene.steps,
        // The strain energy of the whole tether at its strain limit.
        energy_floor: 0.5
            * material.youngs_modulus
            * material.strain_limit
            * material.strain_limit
            * scene.tether.area
            * scene.tether.element_length
            * scene.elements() as f64,
        pass: run.pass.clone(),
        energy: run.energy.clone(),
        // Period-2 slack chatter means an unstable mode only for the explicit modes: the
        // implicit mode's unresolved modes chatter legitimately while it damps them by ρ_b per
        // step.
        strain: StrainSettings {
            slack_chatter_steps: if scene.mode == StepperMode::Implicit {
                0
            } else {
                run.strain.slack_chatter_steps
            },
            ..run.strain.clone()
        },
        output: scene.source.output.clone(),
        omega_dt_exact: scene.omega_exact * scene.dt,
        locate_peaks: true,
        youngs_modulus: scene.tether.youngs_modulus,
        strain_limit: material.strain_limit,
        tensile_strength: material.tensile_strength,
        tether_mass: scene.tether_mass,
        mission: &scene.source.mission,
        air: scene.drag.as_ref(),
        heating: scene.heating.as_ref(),
        heating_settings: scene.source.heating,
    }
}

/// The observers' view of the state in `ws` after a step that did `info`.
fn sample<'a>(
    ws: &'a Workspace,
    dt: f64,
    info: StepInfo,
    system: &'a dyn Energetics,
) -> Sample<'a> {
    let st = &ws.state;
    Sample {
        step: st.step,
        t: st.t,
        dt,
        x: &st.x,
        v: &st.v,
        strain: &st.strain,
        iterations: info.iterations,
        evaluations: info.evaluations,
        inside: info.inside > 0,
        drag_work: info.drag_work,
        damping_work: info.damping_work,
        pass_prev: false,
        pass_now: false,
        system,
    }
}

/// The observed step loop, generic over the scheme: step (with retries), observe, stop.
fn drive<S: Stepper>(
    scene: &Scene,
    stepper: &S,
    aero_active: bool,
    ws: &mut Workspace,
) -> RunOutput {
    let wall = Instant::now();
    stepper.init(ws, &scene.x0, &scene.v0);
    let none = StepInfo {
        iterations: 0,
        tangents: 0,
        evaluations: 0,
        inside: 0,
        drag_work: 0.0,
        damping_work: 0.0,
    };
    let mut obs = RunObservers::new(&observe_config(scene, aero_active), scene.elements());
    let mut stop = obs
        .start(&sample(ws, scene.dt, none, &Bound(stepper, &ws.state)))
        .err();
    let mut retries = 0u64;
    while stop.is_none() && ws.state.step < scene.steps {
        let halvings = scene.max_step_halvings;
        match retry::step_with_retry(stepper, ws, scene.dt, halvings, &mut retries) {
            Ok(info) => {
                let system = Bound(stepper, &ws.state);
                stop = obs.after_step(sample(ws, scene.dt, info, &system)).err();
            }
            Err(f) => {
                let (step, t) = (ws.state.step, ws.state.t);
                let max_iterations = scene.convergence.max_iterations;
                stop = Some(guards::step_failure(f, step, t, max_iterations, halvings));
            }
        }
    }
    let system = Bound(stepper, &ws.state);
    let last = sample(ws, scene.dt, none, &system);
    let (mut summary, timeseries) = obs.finish(&last, stop);
    summary.outcome.nodes = scene.nodes() as u64;
    summary.outcome.tether_mass = scene.tether_mass;
    summary.work.dt = scene.dt;
    summary.work.omega_dt = scene.omega_max * scene.dt;
    summary.work.omega_dt_exact = scene.omega_exact * scene.dt;
    summary.work.step_retries = retries;
    summary.work.counters = ws.state.counters;
    summary.work.wall_time = wall.elapsed().as_secs_f64();
    RunOutput {
        summary,
        timeseries,
        passes: None,
    }
}
