//! Issue 2, acceptance 1: the measured spectral radius of one step on the linear oscillator
//! (from stepping basis states) matches NUMERICS §2 to 1e-3 in both modes, and the one-pass
//! scheme is stable below Ω_s and unstable above it.

use aerotether::V3;
use aerotether::problems::{self, Harmonic};
use aerotether::stepper::{
    Convergence, Corrector, CorrectorSolver, DragMass, GenAlphaParams, Midpoint, Stepper,
    StepperMode, Workspace,
};
use nalgebra::Matrix3;

fn corrector(mode: StepperMode) -> Corrector {
    match mode {
        StepperMode::OnePass => Corrector::OnePass,
        _ => Corrector::Converged,
    }
}

/// Amplification matrix of one step on ẍ = −x (m = 1, ω = 1, dt = Ω), state (x, v·dt, a·dt²).
fn amplification(mode: StepperMode, rho_b: f64, omega_dt: f64) -> Matrix3<f64> {
    let masses = [1.0];
    let gravity = Harmonic { omega2: 1.0 };
    let stepper = Midpoint {
        model: problems::oscillator(&masses, &gravity),
        params: GenAlphaParams::midpoint(rho_b),
        dt: omega_dt,
        corrector: corrector(mode),
        convergence: Convergence {
            tolerance: 1e-13,
            max_iterations: 20_000,
            position_floor: 1e-300,
            solver: CorrectorSolver::FixedPoint,
        },
        drag_mass: DragMass::Block,
    };
    let mut ws = Workspace::new();
    stepper.init(&mut ws, &[V3::zeros()], &[V3::zeros()]);
    let dt = omega_dt;
    let mut m = Matrix3::zeros();
    for k in 0..3 {
        let mut s = [0.0; 3];
        s[k] = 1.0;
        ws.state.x[0] = V3::new(s[0], 0.0, 0.0);
        ws.state.v[0] = V3::new(s[1] / dt, 0.0, 0.0);
        ws.state.a[0] = V3::new(s[2] / (dt * dt), 0.0, 0.0);
        stepper.step(&mut ws).expect("step converges");
        m[(0, k)] = ws.state.x[0].x;
        m[(1, k)] = ws.state.v[0].x * dt;
        m[(2, k)] = ws.state.a[0].x * dt * dt;
    }
    m
}

fn spectral_radius(mode: StepperMode, rho_b: f64, omega_dt: f64) -> f64 {
    amplification(mode, rho_b, omega_dt)
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

#[test]
fn one_pass_spectral_radius_matches_numerics() {
    let cases = [
        (0.5, 0.5, 0.9989),
        (0.5, 1.0, 0.9820),
        (0.5, 2f64.sqrt(), 0.9236),
    ];
    for (rho, omega, expected) in cases {
        let r = spectral_radius(StepperMode::OnePass, rho, omega);
        assert!(
            (r - expected).abs() < 1e-3,
            "rho {rho} Omega {omega}: {r} vs {expected}"
        );
    }
}

#[test]
fn converged_spectral_radius_matches_numerics() {
    let cases = [
        (0.0, 0.5, 0.9873),
        (0.0, 1.0, 0.9189),
        (0.0, 2f64.sqrt(), 0.8368),
    ];
    for (rho, omega, expected) in cases {
        let r = spectral_radius(StepperMode::Converged, rho, omega);
        assert!(
            (r - expected).abs() < 1e-3,
            "rho {rho} Omega {omega}: {r} vs {expected}"
        );
    }
}

#[test]
fn one_pass_is_stable_below_and_unstable_above_omega_s() {
    for rho in [0.0, 0.25, 0.5, 0.9] {
        let limit = GenAlphaParams::midpoint(rho).one_pass_stability_limit();
        let below = spectral_radius(StepperMode::OnePass, rho, 0.99 * limit);
        let above = spectral_radius(StepperMode::OnePass, rho, 1.01 * limit);
        assert!(
            below <= 1.0 + 1e-12,
            "rho {rho}: radius {below} below the limit {limit}"
        );
        assert!(
            above > 1.0 + 1e-6,
            "rho {rho}: radius {above} above the limit {limit}"
        );
    }
}

#[test]
fn rho_one_conserves_the_oscillator_amplitude() {
    // ρ_b = 1 has no numerical damping: every eigenvalue on the unit circle below the limit.
    for mode in [StepperMode::OnePass, StepperMode::Converged] {
        let r = spectral_radius(mode, 1.0, 1.0);
        assert!((r - 1.0).abs() < 1e-9, "{mode:?}: {r}");
    }
}
