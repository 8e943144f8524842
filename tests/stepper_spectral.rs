//! Issue 2, acceptance 1: the measured spectral radius of one step on the linear oscillator
//! (from stepping basis states) matches the closed-form amplification matrix of NUMERICS §2 in
//! both modes, and the one-pass scheme is stable below Ω_s and unstable above it.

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

/// The amplification matrix of the mid-point scheme on ẍ = −x in closed form (independent of
/// the stepper's code), state (x, v·dt, a·dt²), Ω = dt: the balance (NUMERICS §2)
/// `(1 − α_m)a₁ + α_m a₀ = −Ω² x_f` with the force taken at `x_f = (x₀ + x₁)/2` (converged:
/// the discrete gradient of ½x², x₁ the Newmark update of Eq. 4b) or at `x₀ + v₀/2` (one pass:
/// the force once at the predictor `x* = x₀ + v₀`), then the Newmark updates of Eq. 4.
fn closed_form(mode: StepperMode, rho: f64, omega_dt: f64) -> Matrix3<f64> {
    let p = GenAlphaParams::midpoint(rho);
    let (am, g, b) = (p.alpha_m, p.gamma, p.beta);
    let w2 = omega_dt * omega_dt;
    let mut m = Matrix3::zeros();
    for k in 0..3 {
        let mut s = [0.0; 3];
        s[k] = 1.0;
        let (x0, v0, a0) = (s[0], s[1], s[2]);
        let a1 = match mode {
            // x_f = x₀ + ½(v₀ + (½ − β)a₀) + ½β a₁, solved for a₁.
            StepperMode::OnePass => (-w2 * (x0 + 0.5 * v0) - am * a0) / (1.0 - am),
            _ => (-w2 * (x0 + 0.5 * (v0 + (0.5 - b) * a0)) - am * a0) / ((1.0 - am) + 0.5 * w2 * b),
        };
        m[(0, k)] = x0 + v0 + (0.5 - b) * a0 + b * a1;
        m[(1, k)] = v0 + (1.0 - g) * a0 + g * a1;
        m[(2, k)] = a1;
    }
    m
}

fn radius(m: &Matrix3<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

fn closed_form_radius(mode: StepperMode, rho: f64, omega_dt: f64) -> f64 {
    radius(&closed_form(mode, rho, omega_dt))
}

/// The stepper's amplification matrix against the closed form, entry by entry, at the ρ_b and
/// Ω of NUMERICS §2's reference values and near the limits; and the spectral radius at the
/// reference points themselves. The converged corrector stops at 1e-13, so the two agree to
/// about that (1e-10 allowed); a wrong parameter or force point moves the radius by far more
/// (the last two assertions: another mode or another ρ_b moves it by more than 1e-3). The radius is not compared where roots
/// coincide (one-pass ρ_b = 0 at Ω_b = √2: a triple root, as sensitive as the cube root of the
/// round-off).
#[test]
fn amplification_matches_the_closed_form() {
    for mode in [StepperMode::OnePass, StepperMode::Converged] {
        for rho in [0.0, 0.5, 0.9, 1.0] {
            // Near Ω_iter the fixed point contracts by (Ω/Ω_iter)² per pass and stalls on
            // round-off above 1e-13: the converged mode is checked to 0.8 of it.
            let near_limit = match mode {
                StepperMode::OnePass => {
                    0.95 * GenAlphaParams::midpoint(rho).one_pass_stability_limit()
                }
                _ => 0.8 * GenAlphaParams::midpoint(rho).fixed_point_limit(),
            };
            for omega in [0.5, 1.0, 2f64.sqrt(), near_limit] {
                let m = amplification(mode, rho, omega);
                let want = closed_form(mode, rho, omega);
                let err = (m - want).abs().max() / want.abs().max();
                assert!(
                    err < 1e-10,
                    "{mode:?} rho {rho} Omega {omega}: {m} vs closed form {want}"
                );
            }
        }
    }
    // NUMERICS §2's reference points (one pass at ρ_b = 0.5, converged at ρ_b = 0).
    for (mode, rho) in [(StepperMode::OnePass, 0.5), (StepperMode::Converged, 0.0)] {
        for omega in [0.5, 1.0, 2f64.sqrt()] {
            let r = spectral_radius(mode, rho, omega);
            let want = closed_form_radius(mode, rho, omega);
            assert!(
                (r - want).abs() < 1e-10,
                "{mode:?} rho {rho} Omega {omega}: {r} vs closed form {want}"
            );
        }
    }
    // The closed form tells the two modes apart and depends on ρ_b at these Ω.
    let one_pass = closed_form_radius(StepperMode::OnePass, 0.5, 1.0);
    assert!((one_pass - closed_form_radius(StepperMode::Converged, 0.5, 1.0)).abs() > 1e-3);
    assert!((one_pass - closed_form_radius(StepperMode::OnePass, 0.4, 1.0)).abs() > 1e-3);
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
