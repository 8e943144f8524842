//! The work-precision report's observed orders match theory: 2 for every generalized-α mode at
//! every ρ_b, 4 for RK4 (issue acceptance, ± 0.15), on the benchmark scene.
//!
//! Which scene: the plain benchmark goes slack hundreds of times per orbit, and the
//! tension-only force has a kink at zero strain, so neither the generalized-α nor RK4 sees a
//! smooth solution: in the full report (`docs/precision.md`) RK4's final-position error over
//! the plain benchmark's ladder goes 29, 26, 22, 9.1, 1.5, 3.3, 1.9 m — no slope at all. The
//! slopes are therefore measured on the taut variant [`problems::spinning_benchmark`] (the
//! benchmark link spinning at 0.02 rad/s, pre-stretched to its centrifugal equilibrium), over
//! 1000 s, through [`precision_report`] itself: the same ladders (coarsest Ω = ω_max·dt = 1.8,
//! halving), the same DOP853 reference (rtol 1e-12) and the same error measure as the report.
//!
//! Asymptotic range: Ω ≤ 0.0075 for the generalized-α — at ρ_b = 0 the Ω³ term of the error is
//! large (local orders 2.31, 2.18, 2.10 between Ω = 0.06 and 0.007) — and 0.95 ≥ Ω ≥ 0.1 for
//! RK4 (finer, its error approaches the reference's). The test takes about 2 s in release; run
//! with `--nocapture` to see the ladders.

use aerotether::problems;
use aerotether::report::precision::{
    Method, PrecisionOptions, Quantity, observed_order, precision_report, stepper_modes,
};

fn sci(v: &[(f64, f64)]) -> String {
    v.iter()
        .map(|(s, e)| format!("{s:.4}:{e:.3e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn observed_orders_are_two_for_generalized_alpha_and_four_for_rk4() {
    let spec = problems::spinning_benchmark(1000.0);
    let opts = PrecisionOptions {
        repeats: 1,
        rho_values: vec![0.0, 0.5, 0.9, 1.0],
        modes: None,
        coarse_omega_dt: 1.8,
        rungs: 12,
        extra_coarse_rungs: 0,
        rk4: true,
        rtols: Vec::new(),
        reference_rtols: vec![1e-12],
        richardson: false,
        perturbations_m: Vec::new(),
        ..PrecisionOptions::default()
    };
    let report = precision_report(&spec, &opts, &mut |_| {}).expect("report runs");
    let omega = report.omega_max;
    let q = Quantity::FinalPosition;

    let rk4: Vec<(f64, f64)> = report
        .ladder(&Method::Rk4.name(), q)
        .into_iter()
        .filter(|(dt, _)| omega * dt <= 0.95 && omega * dt >= 0.1)
        .collect();
    let p = observed_order(&rk4);
    eprintln!("rk4: order {p:.3}  [{}]", sci(&rk4));
    assert!(rk4.len() >= 3, "rk4 ladder too short: {rk4:?}");
    assert!((p - 4.0).abs() <= 0.15, "rk4 order {p:.3}: {rk4:?}");

    let modes = stepper_modes();
    assert!(
        modes.len() >= 2,
        "one-pass and converged at least: {modes:?}"
    );
    for mode in modes {
        for &rho_b in &opts.rho_values {
            let name = Method::GenAlpha { mode, rho_b }.name();
            let l: Vec<(f64, f64)> = report
                .ladder(&name, q)
                .into_iter()
                .filter(|(dt, _)| omega * dt <= 0.0075)
                .collect();
            let p = observed_order(&l);
            eprintln!("{name}: order {p:.3}  [{}]", sci(&l));
            assert!(l.len() >= 3, "{name}: ladder too short: {l:?}");
            assert!((p - 2.0).abs() <= 0.15, "{name}: order {p:.3}: {l:?}");
        }
    }
}
