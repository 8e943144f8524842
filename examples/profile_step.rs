//! Steps the aerobraking tether from periapse (every node in the atmosphere) for profiling:
//! `profile_step [one-pass|converged|newton|implicit] [segments] [steps] [air|vacuum] [repetitions]`
//! (`converged`: the converged mode with its default fixed-point solver; `newton`: with
//! `integrator.solver = "newton"`), e.g. under
//! `valgrind --tool=callgrind target/release/examples/profile_step converged 48 200 air`.
use aerotether::forces::drag::{Aero, NoAero};
use aerotether::forces::gravity::Gravity;
use aerotether::problems::{PAPER_AEROBRAKING, scene_with};
use aerotether::run::{implicit_for, midpoint_for};
use aerotether::scene::{GravityChoice, Scene};
use aerotether::stepper::Stepper;
use aerotether::stepper::StepperMode;
use aerotether::stepper::Workspace;

/// Runs `k` steps from the initial state `reps` times; returns (passes per step, the fastest
/// repetition's time per step [s], total time [s]). The minimum over short repetitions is
/// robust to other processes on a shared machine.
fn steps<G: Gravity, A: Aero>(scene: &Scene, g: &G, a: &A, k: u64, reps: u32) -> (f64, f64, f64) {
    if scene.mode == StepperMode::Implicit {
        repeat(scene, &implicit_for(scene, g, a), k, reps)
    } else {
        repeat(scene, &midpoint_for(scene, g, a), k, reps)
    }
}

fn repeat<S: Stepper>(scene: &Scene, st: &S, k: u64, reps: u32) -> (f64, f64, f64) {
    let mut ws = Workspace::new();
    let mut best = f64::INFINITY;
    let mut iters = 0u64;
    let mut tangents = 0u64;
    let mut built_twice = 0u64;
    let total = std::time::Instant::now();
    for _ in 0..reps {
        st.init(&mut ws, &scene.x0, &scene.v0);
        let t = std::time::Instant::now();
        iters = 0;
        tangents = 0;
        built_twice = 0;
        for _ in 0..k {
            let info = st.step(&mut ws).expect("step");
            iters += info.iterations as u64;
            tangents += info.tangents as u64;
            built_twice += u64::from(info.tangents >= 2);
        }
        best = best.min(t.elapsed().as_secs_f64() / k as f64);
    }
    eprintln!(
        "tangents/step {:.3}, steps that built two or more {built_twice}",
        tangents as f64 / k as f64
    );
    (iters as f64 / k as f64, best, total.elapsed().as_secs_f64())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("converged");
    let segments = args.get(2).map(String::as_str).unwrap_or("48");
    let k: u64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(200);
    let air = args.get(4).map(String::as_str).unwrap_or("air") == "air";
    let reps: u32 = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(1);
    let (mode, solver) = match mode {
        "newton" => ("converged", "\"newton\""),
        m => (m, "\"fixed-point\""),
    };
    let mode_toml = format!("\"{mode}\"");
    let mut over = vec![
        ("tether.segments", segments),
        ("orbit.start", "\"periapse\""),
        ("integrator.mode", mode_toml.as_str()),
        ("integrator.solver", solver),
    ];
    if !air {
        over.push(("atmosphere.model", "\"none\""));
    }
    let scene = Scene::build(&scene_with(PAPER_AEROBRAKING, &over)).expect("scene");
    assert_eq!(scene.mode.as_str(), mode);
    let GravityChoice::J2(g) = scene.gravity else {
        panic!("J2 scene")
    };
    let (passes, best, total) = match &scene.drag {
        Some(d) => steps(&scene, &g, d, k, reps),
        None => steps(&scene, &g, &NoAero, k, reps),
    };
    println!(
        "{mode} N={segments} air={air}: {reps} x {k} steps, {passes:.2} passes/step, {:.3} us/step (fastest repetition), {:.0} steps/s, {total:.2} s in all",
        best * 1e6,
        1.0 / best
    );
}
