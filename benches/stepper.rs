//! Steps per second of each stepper mode on the aerobraking tether, N = 6, 48, 384 segments,
//! in the atmosphere (periapse start: every node below the 300 km limit) and in vacuum (the
//! same scene with `atmosphere.model = "none"`), and the "a scene computes only what it
//! includes" comparison: the same nodes stepped with `NoAero` and with an `AtmosphericDrag`
//! whose atmosphere they never enter.
//!
//! Each iteration re-initialises the workspace (no allocation: it is already sized) and takes
//! `STEPS` steps; the counter is steps, so divan's `item/s` is steps/s (table in
//! `benches/README.md`).
//!
//! Run: `cargo bench --bench stepper` (a few minutes on 2 cores).

use std::time::Duration;

use aerotether::forces::atmosphere::{Atmosphere, Exponential};
use aerotether::forces::drag::{Aero, AtmosphericDrag, NoAero};
use aerotether::forces::gravity::Gravity;
use aerotether::problems::{PAPER_AEROBRAKING, paper_benchmark, scene_with};
use aerotether::run::{implicit_for, midpoint_for};
use aerotether::scene::{GravityChoice, Scene};
use aerotether::stepper::Corrector;
use aerotether::stepper::CorrectorSolver;
use aerotether::stepper::Stepper;
use aerotether::stepper::StepperMode;
use aerotether::stepper::Workspace;
use divan::Bencher;
use divan::counter::ItemsCount;

/// A stepper mode and a segment count, shown as `mode/N` in divan's output.
#[derive(Clone, Copy)]
struct Case(StepperMode, usize);

impl std::fmt::Display for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.0.as_str(), self.1)
    }
}

const CASES: &[Case] = &[
    Case(StepperMode::OnePass, 6),
    Case(StepperMode::OnePass, 48),
    Case(StepperMode::OnePass, 384),
    Case(StepperMode::Converged, 6),
    Case(StepperMode::Converged, 48),
    Case(StepperMode::Converged, 384),
    Case(StepperMode::Implicit, 6),
    Case(StepperMode::Implicit, 48),
    Case(StepperMode::Implicit, 384),
];
/// Steps per timed iteration.
const STEPS: u64 = 32;

fn mode_of(name: &str) -> StepperMode {
    match name {
        "one-pass" => StepperMode::OnePass,
        "converged" => StepperMode::Converged,
        "implicit" => StepperMode::Implicit,
        other => panic!("unknown mode {other}"),
    }
}

/// The aerobraking tether at periapse, with or without its atmosphere, in `mode` (the scene
/// builder picks the mode's parameters: Chung–Hulbert for the implicit mode), with the
/// automatic step times `dt_factor`.
fn aerobraking(n: usize, air: bool, mode: StepperMode, dt_factor: f64) -> Scene {
    let segments = n.to_string();
    let mode = format!("\"{}\"", mode.as_str());
    let mut over = vec![
        ("tether.segments", segments.as_str()),
        ("orbit.start", "\"periapse\""),
        ("integrator.mode", mode.as_str()),
    ];
    if !air {
        over.push(("atmosphere.model", "\"none\""));
    }
    let spec = scene_with(PAPER_AEROBRAKING, &over);
    let mut scene = Scene::build(&spec).expect("bench scene builds");
    if dt_factor != 1.0 {
        let mut spec = spec;
        spec.integrator.dt_s = Some(scene.dt * dt_factor);
        scene = Scene::build(&spec).expect("bench scene builds");
    }
    scene
}

/// Times `STEPS` steps from the scene's initial state in `mode` (the implicit mode runs the
/// Newton stepper on the scene's parameters, so its scene must be built in that mode).
fn bench_steps<G: Gravity, A: Aero>(
    bencher: Bencher,
    scene: &Scene,
    gravity: &G,
    aero: &A,
    mode: StepperMode,
) {
    if mode == StepperMode::Implicit {
        assert_eq!(
            scene.mode,
            StepperMode::Implicit,
            "scene built in implicit mode"
        );
        time_steps(bencher, scene, &implicit_for(scene, gravity, aero));
    } else {
        let mut st = midpoint_for(scene, gravity, aero);
        st.corrector = match mode {
            StepperMode::OnePass => Corrector::OnePass,
            _ => Corrector::Converged,
        };
        time_steps(bencher, scene, &st);
    }
}

fn time_steps<S: Stepper>(bencher: Bencher, scene: &Scene, st: &S) {
    let mut ws = Workspace::new();
    st.init(&mut ws, &scene.x0, &scene.v0);
    bencher.counter(ItemsCount::new(STEPS)).bench_local(|| {
        st.init(&mut ws, &scene.x0, &scene.v0);
        let mut passes = 0;
        for _ in 0..STEPS {
            passes += st.step(divan::black_box(&mut ws)).expect("step").iterations;
        }
        passes
    });
}

fn bench_scene(bencher: Bencher, scene: &Scene, mode: StepperMode) {
    match (&scene.gravity, &scene.drag) {
        (GravityChoice::J2(g), Some(d)) => bench_steps(bencher, scene, g, d, mode),
        (GravityChoice::J2(g), None) => bench_steps(bencher, scene, g, &NoAero, mode),
        (GravityChoice::PointMass(g), Some(d)) => bench_steps(bencher, scene, g, d, mode),
        (GravityChoice::PointMass(g), None) => bench_steps(bencher, scene, g, &NoAero, mode),
    }
}

/// Aerobraking tether in the atmosphere, every node inside at the start.
#[divan::bench(args = CASES)]
fn in_air(bencher: Bencher, case: Case) {
    bench_scene(bencher, &aerobraking(case.1, true, case.0, 1.0), case.0);
}

/// The same tether and start without atmosphere.
#[divan::bench(args = CASES)]
fn vacuum(bencher: Bencher, case: Case) {
    bench_scene(bencher, &aerobraking(case.1, false, case.0, 1.0), case.0);
}

/// The implicit mode at 10× the automatic (explicit-stability) step, in the atmosphere: what
/// it is for. Steps/s here buy ten times the simulated time of the rows above.
#[divan::bench(args = [6, 48, 384])]
fn implicit_10x_dt_in_air(bencher: Bencher, n: usize) {
    let scene = aerobraking(n, true, StepperMode::Implicit, 10.0);
    bench_scene(bencher, &scene, StepperMode::Implicit);
}

/// An atmosphere the paper benchmark's nodes never enter (limit 50 km; they stay above
/// 100 km): the drag model is compiled in and tested per node, but never evaluates a density.
fn unreachable_air(scene: &Scene) -> AtmosphericDrag {
    let atmosphere = Atmosphere::exponential(
        &scene.planet,
        Exponential::new(&scene.planet, 0.020, 0.0, 11_100.0, 50e3, 1.0),
    );
    AtmosphericDrag {
        atmosphere,
        planet: scene.planet,
        rotating: true,
        half_cds: vec![0.5; scene.nodes()],
        cross_flow: None,
    }
}

/// "A scene computes only what it includes": the paper benchmark stepped without an
/// aerodynamic model (`NoAero`) and with an atmosphere it never enters. 0 = NoAero,
/// 1 = unreachable atmosphere; the ratio of the two is the cost of an omitted model.
#[divan::bench(args = ["one-pass", "converged"], consts = [0, 1])]
fn benchmark_scene_air<const WITH_AIR: usize>(bencher: Bencher, mode: &str) {
    let scene = Scene::build(&paper_benchmark()).expect("benchmark scene");
    let GravityChoice::PointMass(g) = scene.gravity else {
        panic!("the benchmark uses point-mass gravity")
    };
    if WITH_AIR == 1 {
        let air = unreachable_air(&scene);
        bench_steps(bencher, &scene, &g, &air, mode_of(mode));
    } else {
        bench_steps(bencher, &scene, &g, &NoAero, mode_of(mode));
    }
}

/// The same comparison on the 48-segment aerobraking tether at apoapse (its own 300 km
/// atmosphere, never reached during the timed steps) against the same scene without air.
#[divan::bench(args = ["one-pass", "converged", "implicit"], consts = [0, 1])]
fn apoapse_48_air<const WITH_AIR: usize>(bencher: Bencher, mode: &str) {
    let mode_toml = format!("\"{mode}\"");
    let mut over = vec![("tether.segments", "48"), ("integrator.mode", &mode_toml)];
    if WITH_AIR == 0 {
        over.push(("atmosphere.model", "\"none\""));
    }
    let scene = Scene::build(&scene_with(PAPER_AEROBRAKING, &over)).expect("scene");
    bench_scene(bencher, &scene, mode_of(mode));
}

/// Issue 17: the converged corrector solved by Newton and by the fixed-point iteration against
/// the one-pass corrector, all three at the converged scene's step (the same dt), on the
/// aerobraking tether of 6, 24 and 96 segments from periapse; `WITH_AIR` 1 = in the
/// atmosphere, 0 = without it. The ratio newton / one-pass is the step-cost ratio.
///
/// Goals of the Newton solver's tuning (the pass counts behind these timings; they were test
/// assertions until issue 29, and a tuning change may trade them, not the fixed point, which
/// `tests/newton_corrector.rs` holds): over the first 300 steps from periapse Newton takes
/// fewer passes per step than the fixed-point iteration on 6 and 24 segments in air and in
/// vacuum and on 96 in air; on 24 segments in vacuum fewer than 1.5 passes per step (the
/// predicted stop); on 24 segments in air over the first 600 steps at most one tangent per
/// step and at most 1 % of steps building two or more (a rebuilt tangent is judged from its
/// second pass). Counted by `examples/profile_step newton N STEPS air|vacuum` (passes,
/// tangents and steps that built two per step); `benches/README.md` has the counts.
#[divan::bench(args = ["one-pass", "newton", "fixed-point"], consts = [0, 1])]
fn corrector_same_dt_6<const WITH_AIR: usize>(bencher: Bencher, solver: &str) {
    same_dt(bencher, 6, WITH_AIR == 1, solver);
}

/// [`corrector_same_dt_6`] on 24 segments.
#[divan::bench(args = ["one-pass", "newton", "fixed-point"], consts = [0, 1])]
fn corrector_same_dt_24<const WITH_AIR: usize>(bencher: Bencher, solver: &str) {
    same_dt(bencher, 24, WITH_AIR == 1, solver);
}

/// [`corrector_same_dt_6`] on 96 segments.
#[divan::bench(args = ["one-pass", "newton", "fixed-point"], consts = [0, 1])]
fn corrector_same_dt_96<const WITH_AIR: usize>(bencher: Bencher, solver: &str) {
    same_dt(bencher, 96, WITH_AIR == 1, solver);
}

fn same_dt(bencher: Bencher, n: usize, air: bool, solver: &str) {
    let scene = aerobraking(n, air, StepperMode::Converged, 1.0);
    let GravityChoice::J2(g) = &scene.gravity else {
        panic!("the aerobraking scene uses J2")
    };
    match &scene.drag {
        Some(d) => time_solver(bencher, &scene, g, d, solver),
        None => time_solver(bencher, &scene, g, &NoAero, solver),
    }
}

fn time_solver<G: Gravity, A: Aero>(
    bencher: Bencher,
    scene: &Scene,
    gravity: &G,
    aero: &A,
    solver: &str,
) {
    let mut st = midpoint_for(scene, gravity, aero);
    match solver {
        "one-pass" => st.corrector = Corrector::OnePass,
        "newton" => st.convergence.solver = CorrectorSolver::Newton,
        "fixed-point" => st.convergence.solver = CorrectorSolver::FixedPoint,
        other => panic!("unknown solver {other}"),
    }
    time_steps(bencher, scene, &st);
}

fn main() {
    divan::Divan::default()
        .sample_count(100)
        .min_time(Duration::from_millis(300))
        .max_time(Duration::from_secs(3))
        .config_with_args()
        .main();
}

/// The cost of passive heating (issue 30): one whole run of `paper_aerobraking` (its 1 %
/// accuracy target off: one run at the automatic step, through the pass), `[heating] model =
/// "none"` against `"passive"` (361 thermal stations at the default 500 m spacing) with the
/// default step control (`default`: error-controlled steps per station, tolerance 0.01 K,
/// 2–60 s) and with fixed steps of 2 s (`fixed_2s`, `heating.tolerance_k = 0`: every station
/// every 2 s, the control before it). The ratio to `none` is what heating adds to a run
/// (issue 30's goal: at most 1.15).
#[divan::bench(args = ["none", "default", "fixed_2s"], sample_count = 20, sample_size = 1)]
fn paper_run_heating(bencher: Bencher, case: &str) {
    let mut sets = vec![("integrator.accuracy", "0.0".to_string())];
    match case {
        "none" => sets.push(("heating.model", "\"none\"".into())),
        "fixed_2s" => sets.push(("heating.tolerance_k", "0.0".into())),
        _ => {}
    }
    let sets: Vec<(&str, &str)> = sets.iter().map(|(k, v)| (*k, v.as_str())).collect();
    let scene = Scene::build(&scene_with(PAPER_AEROBRAKING, &sets)).expect("paper scene");
    let mut ws = Workspace::new();
    bencher.bench_local(|| aerotether::run::run_single(divan::black_box(&scene), &mut ws));
}

/// Issue 31, item 5: what a 100-pass campaign of the paper system at 6 segments costs against
/// one single-pass run of it (`single`: the paper scene as it is, 8 637 steps). `passes_100`:
/// the same system from the same orbit with a periapse of 300 km (every pass skims the air)
/// and the documented material damping (η = 2.5e9 Pa·s: the elastic tether's snap loads
/// between passes break it at pass 22) for exactly 100 passes, no corridor (so no
/// look-ahead), the accuracy target off in both. `_newton`: the same with the converged
/// corrector solved by Newton's method (`integrator.solver = "newton"`, the ready multi-pass
/// scene's). Ratios of the medians in `benches/README.md`.
#[divan::bench(
    args = ["single", "passes_100", "single_newton", "passes_100_newton"],
    sample_count = 3,
    sample_size = 1
)]
fn multi_pass(bencher: Bencher, case: &str) {
    let mut sets = vec![("integrator.accuracy", "0.0")];
    if case.ends_with("_newton") {
        sets.push(("integrator.solver", "\"newton\""));
    }
    if case.starts_with("passes_100") {
        sets.extend([
            ("orbit.periapse_altitude_m", "300000.0"),
            ("tether.viscosity_pa_s", "2.5e9"),
            ("aerobraking.target_apoapse_altitude_m", "1.0"),
            ("aerobraking.max_passes", "100"),
        ]);
    }
    let scene = Scene::build(&scene_with(PAPER_AEROBRAKING, &sets)).expect("paper scene");
    let mut ws = Workspace::new();
    bencher.bench_local(|| aerotether::run::run_single(divan::black_box(&scene), &mut ws));
}
