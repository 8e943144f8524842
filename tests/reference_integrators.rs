//! Verification of the reference integrators in `stepper::reference` against closed-form
//! solutions: an eccentric Mars orbit (Kepler problem) and a linear oscillator.

use aerotether::stepper::reference::{OdeSystem, RefError, dop853, dop853_at, rk4};
use std::f64::consts::TAU;

/// Mars gravitational parameter [m³/s²].
const MU: f64 = 4.282837e13;
/// Semi-major axis [m].
const A: f64 = 7192e3;
/// Eccentricity.
const ECC: f64 = 0.5;
/// Inclination, RAAN, argument of periapsis [rad] (a genuinely 3-D orbit).
const INC: f64 = 0.6;
const RAAN: f64 = 1.1;
const ARGP: f64 = -0.4;
/// Mean anomaly at t = 0 [rad] (not at periapsis, so no symmetry helps).
const M0: f64 = 0.7;

/// Two-body point-mass gravity, state [x, y, z, vx, vy, vz].
struct Kepler {
    mu: f64,
}

impl OdeSystem for Kepler {
    fn dim(&self) -> usize {
        6
    }

    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        let r2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
        let k = -self.mu / (r2 * r2.sqrt());
        dydt[0] = y[3];
        dydt[1] = y[4];
        dydt[2] = y[5];
        dydt[3] = k * y[0];
        dydt[4] = k * y[1];
        dydt[5] = k * y[2];
    }
}

fn mean_motion() -> f64 {
    (MU / (A * A * A)).sqrt()
}

fn period() -> f64 {
    TAU / mean_motion()
}

/// Velocity scale sqrt(μ/a) [m/s], used to scale the absolute tolerance and errors.
fn v_scale() -> f64 {
    (MU / A).sqrt()
}

/// Solves Kepler's equation E − e sin E = M by Newton's method.
fn eccentric_anomaly(m: f64) -> f64 {
    let m = m.rem_euclid(TAU);
    let mut e_anom = if ECC > 0.8 { std::f64::consts::PI } else { m };
    for _ in 0..50 {
        let step = (e_anom - ECC * e_anom.sin() - m) / (1.0 - ECC * e_anom.cos());
        e_anom -= step;
        if step.abs() < 1e-15 {
            return e_anom;
        }
    }
    panic!("Kepler's equation did not converge for M = {m}");
}

/// Analytic two-body state at time t.
fn kepler_state(t: f64) -> [f64; 6] {
    let n = mean_motion();
    let e_anom = eccentric_anomaly(M0 + n * t);
    let (se, ce) = e_anom.sin_cos();
    let b = A * (1.0 - ECC * ECC).sqrt();
    let e_dot = n / (1.0 - ECC * ce);
    // Perifocal frame.
    let p = [A * (ce - ECC), b * se];
    let v = [-A * se * e_dot, b * ce * e_dot];
    // Rotation R3(Ω) R1(i) R3(ω): columns P̂ and Q̂.
    let (so, co) = RAAN.sin_cos();
    let (si, ci) = INC.sin_cos();
    let (sw, cw) = ARGP.sin_cos();
    let p_hat = [co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si];
    let q_hat = [-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si];
    let mut s = [0.0; 6];
    for k in 0..3 {
        s[k] = p[0] * p_hat[k] + p[1] * q_hat[k];
        s[k + 3] = v[0] * p_hat[k] + v[1] * q_hat[k];
    }
    s
}

fn energy(y: &[f64]) -> f64 {
    let r = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
    let v2 = y[3] * y[3] + y[4] * y[4] + y[5] * y[5];
    0.5 * v2 - MU / r
}

fn angular_momentum(y: &[f64]) -> [f64; 3] {
    [
        y[1] * y[5] - y[2] * y[4],
        y[2] * y[3] - y[0] * y[5],
        y[0] * y[4] - y[1] * y[3],
    ]
}

fn norm3(v: &[f64]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn diff3(a: &[f64], b: &[f64]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Position error relative to a.
fn pos_err(y: &[f64], reference: &[f64]) -> f64 {
    norm3(&diff3(&y[..3], &reference[..3])) / A
}

/// Velocity error relative to sqrt(μ/a).
fn vel_err(y: &[f64], reference: &[f64]) -> f64 {
    norm3(&diff3(&y[3..], &reference[3..])) / v_scale()
}

const RTOL: f64 = 1e-12;

fn atol() -> f64 {
    // Scalar absolute tolerance scaled to the smaller (velocity) unit.
    RTOL * v_scale()
}

#[test]
fn analytic_kepler_solution_is_self_consistent() {
    // The reference itself: conserved quantities and periodicity of the closed form.
    let y0 = kepler_state(0.0);
    let y1 = kepler_state(3.3 * period());
    assert!(((energy(&y1) - energy(&y0)) / energy(&y0)).abs() < 1e-14);
    assert!((energy(&y0) + MU / (2.0 * A)).abs() / (MU / (2.0 * A)) < 1e-14);
    let h0 = angular_momentum(&y0);
    let h1 = angular_momentum(&y1);
    assert!(norm3(&diff3(&h1, &h0)) / norm3(&h0) < 1e-14);
    assert!(pos_err(&kepler_state(period()), &y0) < 1e-14);
}

/// Integrates 10 periods with DOP853 and returns (relative energy error, relative
/// angular-momentum error, position error / a, velocity error / v).
fn kepler_ten_periods(rtol: f64) -> (f64, f64, f64, f64) {
    let y0 = kepler_state(0.0);
    let t1 = 10.0 * period();
    let mut sys = Kepler { mu: MU };
    let (y, stats) = dop853(&mut sys, 0.0, &y0, t1, rtol, rtol * v_scale()).expect("dop853 failed");
    assert!(stats.steps > 0 && stats.evaluations >= 12 * stats.steps);

    let e0 = energy(&y0);
    let de = ((energy(&y) - e0) / e0).abs();
    let h0 = angular_momentum(&y0);
    let dh = norm3(&diff3(&angular_momentum(&y), &h0)) / norm3(&h0);
    let exact = kepler_state(t1);
    let dr = pos_err(&y, &exact);
    let dv = vel_err(&y, &exact);
    eprintln!(
        "dop853 Kepler 10 periods, rtol {rtol:e}: rel energy err {de:.3e}, rel ang-mom err {dh:.3e}, \
         pos err/a {dr:.3e}, vel err/v {dv:.3e}, stats {stats:?}"
    );
    (de, dh, dr, dv)
}

#[test]
fn dop853_kepler_ten_periods_conserves_invariants_and_matches_analytic() {
    // rtol = 1e-13 with atol = rtol·sqrt(μ/a): the invariants hold to 1e-11.
    let (de, dh, dr, dv) = kepler_ten_periods(1e-13);
    assert!(de <= 1e-11, "relative energy error {de:e}");
    assert!(dh <= 1e-11, "relative angular-momentum error {dh:e}");
    assert!(dr <= 1e-8, "position error / a = {dr:e}");
    assert!(dv <= 1e-8, "velocity error / v = {dv:e}");

    // rtol = 1e-12: DOP853 itself (russell_ode, and SciPy's independent DOP853 alike)
    // drifts by ≈ 4.6e-11 in energy over 10 periods of this e = 0.5 orbit, so the
    // invariant bound is 1e-10 here; the trajectory still meets 1e-8 of a.
    let (de12, dh12, dr12, dv12) = kepler_ten_periods(1e-12);
    assert!(de12 <= 1e-10, "relative energy error {de12:e}");
    assert!(dh12 <= 1e-10, "relative angular-momentum error {dh12:e}");
    assert!(dr12 <= 1e-8, "position error / a = {dr12:e}");
    assert!(dv12 <= 1e-8, "velocity error / v = {dv12:e}");

    // The error tracks the tolerance (tolerance proportionality).
    assert!(de12 / de > 4.0, "energy error ratio {}", de12 / de);
    assert!(dr12 / dr > 4.0, "position error ratio {}", dr12 / dr);
}

#[test]
fn dop853_at_matches_independent_dop853_calls() {
    let y0 = kepler_state(0.0);
    let p = period();
    let times = [
        0.0,
        0.125 * p,
        0.125 * p,
        0.9 * p,
        1.37 * p,
        2.5 * p,
        4.0 * p,
        6.71 * p,
    ];
    let mut sys = Kepler { mu: MU };
    let (states, stats) =
        dop853_at(&mut sys, 0.0, &y0, &times, RTOL, atol()).expect("dop853_at failed");
    assert_eq!(states.len(), times.len());
    assert_eq!(
        states[0],
        y0.to_vec(),
        "output at t0 must be the initial state"
    );
    assert!(stats.steps > 0);

    let mut worst_pair = 0.0f64;
    let mut worst_exact = 0.0f64;
    for (&t, y_at) in times.iter().zip(&states) {
        let (y_single, _) = dop853(&mut sys, 0.0, &y0, t, RTOL, atol()).expect("dop853 failed");
        let pair = pos_err(y_at, &y_single).max(vel_err(y_at, &y_single));
        let exact = kepler_state(t);
        let vs_exact = pos_err(y_at, &exact).max(vel_err(y_at, &exact));
        worst_pair = worst_pair.max(pair);
        worst_exact = worst_exact.max(vs_exact);
        assert!(
            pair <= 1e-9,
            "t = {t}: dop853_at vs dop853 relative difference {pair:e}"
        );
        assert!(
            vs_exact <= 1e-8,
            "t = {t}: dop853_at vs analytic {vs_exact:e}"
        );
    }
    eprintln!(
        "dop853_at: max rel diff vs independent dop853 {worst_pair:.3e}, vs analytic {worst_exact:.3e}, stats {stats:?}"
    );

    // Backward output times (time reversal) return to the analytic states as well.
    let t_end = times[times.len() - 1];
    let back_times = [4.0 * p, 1.37 * p, 0.0];
    let (back, _) = dop853_at(
        &mut sys,
        t_end,
        &states[states.len() - 1],
        &back_times,
        RTOL,
        atol(),
    )
    .expect("backward dop853_at failed");
    for (&t, y) in back_times.iter().zip(&back) {
        let exact = kepler_state(t);
        let err = pos_err(y, &exact).max(vel_err(y, &exact));
        assert!(err <= 1e-8, "backward t = {t}: error vs analytic {err:e}");
    }
}

#[test]
fn rk4_kepler_converges_with_fourth_order() {
    let y0 = kepler_state(0.0);
    let t1 = period();
    let exact = kepler_state(t1);
    // At n = 16000 the error (~6.5e-14 of a) comes within ~15x of the round-off floor
    // (a few 1e-15: last-bit energy errors of the initial state turn into phase drift),
    // which already shifts the observed order by ~0.08; so the ladder stops at 8000.
    let ladder = [1000usize, 2000, 4000, 8000];
    let mut errors = Vec::new();
    let mut sys = Kepler { mu: MU };
    for &n in &ladder {
        let (y, stats) = rk4(&mut sys, 0.0, &y0, t1, n).expect("rk4 failed");
        assert_eq!(stats.steps, n);
        assert_eq!(stats.rejected, 0);
        assert_eq!(stats.evaluations, 4 * n);
        errors.push(pos_err(&y, &exact));
    }
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let errs: Vec<String> = errors.iter().map(|e| format!("{e:.3e}")).collect();
    eprintln!(
        "rk4 Kepler one period: n {ladder:?}, pos err/a {errs:?}, observed orders {orders:.4?}"
    );
    for (pair, &p) in orders.iter().enumerate() {
        assert!(
            (p - 4.0).abs() <= 0.15,
            "observed order {p} between n = {} and n = {}",
            ladder[pair],
            ladder[pair + 1]
        );
    }
}

/// y'' = −ω² y as a first-order system [y, y'].
struct Oscillator {
    omega: f64,
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }

    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = y[1];
        dydt[1] = -self.omega * self.omega * y[0];
    }
}

#[test]
fn dop853_linear_oscillator_error_below_1e_10() {
    let omega = 3.0;
    let (x0, v0) = (1.0, 0.5);
    let t1 = 10.0;
    let mut sys = Oscillator { omega };
    let (y, stats) = dop853(&mut sys, 0.0, &[x0, v0], t1, 1e-12, 1e-12).expect("dop853 failed");
    let (s, c) = (omega * t1).sin_cos();
    let x_exact = x0 * c + v0 / omega * s;
    let v_exact = -x0 * omega * s + v0 * c;
    let err = (y[0] - x_exact).abs().max((y[1] - v_exact).abs() / omega);
    eprintln!("dop853 oscillator t = 10: error {err:.3e}, stats {stats:?}");
    assert!(err < 1e-10, "oscillator error {err:e}");

    // Backward integration returns to the initial state.
    let (back, _) = dop853(&mut sys, t1, &y, 0.0, 1e-12, 1e-12).expect("backward dop853 failed");
    assert!((back[0] - x0).abs() < 1e-10 && (back[1] - v0).abs() < 1e-9);
}

/// A system whose right-hand side turns NaN after t = 1.
struct BlowsUp;

impl OdeSystem for BlowsUp {
    fn dim(&self) -> usize {
        1
    }

    fn rhs(&mut self, t: f64, _y: &[f64], dydt: &mut [f64]) {
        dydt[0] = if t > 1.0 { f64::NAN } else { 1.0 };
    }
}

#[test]
fn errors_are_reported() {
    let mut osc = Oscillator { omega: 1.0 };
    assert!(matches!(
        dop853(&mut osc, 0.0, &[1.0], 1.0, 1e-9, 1e-9),
        Err(RefError::DimensionMismatch {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        rk4(&mut osc, 0.0, &[1.0, 0.0], 1.0, 0),
        Err(RefError::InvalidArgument(_))
    ));
    assert!(matches!(
        dop853(&mut osc, 0.0, &[1.0, 0.0], 1.0, 0.0, 1e-9),
        Err(RefError::InvalidArgument(_))
    ));
    assert!(matches!(
        dop853_at(&mut osc, 0.0, &[1.0, 0.0], &[0.5, 0.2], 1e-9, 1e-9),
        Err(RefError::InvalidArgument(_))
    ));
    assert!(matches!(
        dop853(&mut osc, 0.0, &[f64::NAN, 0.0], 1.0, 1e-9, 1e-9),
        Err(RefError::NonFinite { .. })
    ));
    match dop853(&mut BlowsUp, 0.0, &[0.0], 2.0, 1e-9, 1e-9) {
        Err(RefError::NonFinite { t }) => assert!(t > 1.0 && t <= 2.0, "t = {t}"),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    match rk4(&mut BlowsUp, 0.0, &[0.0], 2.0, 10) {
        Err(e @ RefError::NonFinite { .. }) => assert!(!e.to_string().is_empty()),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    // Zero-length integration returns the initial state untouched.
    let (y, stats) = dop853(&mut osc, 1.0, &[0.3, 0.4], 1.0, 1e-9, 1e-9).expect("t1 == t0");
    assert_eq!(y, vec![0.3, 0.4]);
    assert_eq!(stats.evaluations, 0);
}
