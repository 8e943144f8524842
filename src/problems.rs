//! Reference problems, kept in one place and reused by tests, benches and the reports.
//!
//! - the seed paper's two scenes, from the ready files in `campaigns/` (embedded at build time);
//! - variants used for verification: a spinning (always taut) benchmark, a 6-segment tether
//!   without air, the stiff 96-segment tether;
//! - a linear oscillator expressed through the stepper's own model traits (a harmonic
//!   "gravity" on a single node), for spectral-radius measurements (NUMERICS §2).

use crate::V3;
use crate::forces::drag::NoAero;
use crate::forces::elastic::ElasticTether;
use crate::forces::gravity::Gravity;
use crate::scene::SceneSpec;
use crate::scene::paths;
use crate::stepper::Model;

/// `campaigns/paper_benchmark.toml`: Tables 2–3 of the paper.
pub const PAPER_BENCHMARK: &str = include_str!("../campaigns/paper_benchmark.toml");
/// `campaigns/paper_aerobraking.toml`: Tables 4–5 of the paper.
pub const PAPER_AEROBRAKING: &str = include_str!("../campaigns/paper_aerobraking.toml");

/// Parses one of the embedded scenes with `path = value` overrides (TOML syntax values).
pub fn scene_with(text: &str, overrides: &[(&str, &str)]) -> SceneSpec {
    let mut value: toml::Value = toml::from_str(text).expect("embedded scene parses");
    for (k, v) in overrides {
        let (k, v) = paths::parse_assignment(&format!("{k}={v}")).expect("override parses");
        paths::set(&mut value, &k, v).expect("override applies");
    }
    SceneSpec::from_toml_value(value).expect("reference scene is valid")
}

/// The paper's benchmark scene.
pub fn paper_benchmark() -> SceneSpec {
    scene_with(PAPER_BENCHMARK, &[])
}

/// The paper's aerobraking scene.
pub fn paper_aerobraking() -> SceneSpec {
    scene_with(PAPER_AEROBRAKING, &[])
}

/// The benchmark link spinning at 0.02 rad/s about the orbit normal, pre-stretched to about its
/// centrifugal equilibrium (Green strain 0.0124): it stays taut for the whole run, so the
/// solution is smooth (convergence-order studies).
pub fn spinning_benchmark(duration_s: f64) -> SceneSpec {
    scene_with(
        PAPER_BENCHMARK,
        &[
            ("orbit.spin_rate_rad_per_s", "0.02"),
            ("tether.initial_strain", "0.0124"),
        ],
    )
    .with_duration(duration_s)
}

/// The aerobraking tether (6 segments, J2) without atmosphere: a conservative multi-node scene.
pub fn six_segment_vacuum() -> SceneSpec {
    scene_with(PAPER_AEROBRAKING, &[("atmosphere.model", "\"none\"")])
}

impl SceneSpec {
    /// The same scene as one plain run at its own step: no error estimate, accuracy target or
    /// replicas (tests of the stepper at a given step).
    pub fn single_run(mut self) -> Self {
        self.integrator.error_estimate = false;
        self.integrator.accuracy = 0.0;
        self.run.sensitivity_replicas = 0;
        self
    }

    /// The same scene over `duration_s` seconds.
    pub fn with_duration(mut self, duration_s: f64) -> Self {
        self.run.duration_s = Some(duration_s);
        self.run.duration_orbits = None;
        self
    }
}

/// A harmonic potential `V = ½ω²|x|²` per unit mass: with one node and no tether the stepper
/// integrates the linear oscillator `ẍ = −ω²x`. Its mid-point gradient is its exact discrete
/// gradient.
#[derive(Debug, Clone, Copy)]
pub struct Harmonic {
    /// ω² [1/s²].
    pub omega2: f64,
}

impl Gravity for Harmonic {
    fn potential(&self, x: &V3) -> f64 {
        0.5 * self.omega2 * x.norm_squared()
    }
    fn gradient(&self, x: &V3) -> V3 {
        self.omega2 * x
    }
    fn discrete_gradient(&self, x0: &V3, x1: &V3) -> V3 {
        self.omega2 * 0.5 * (x0 + x1)
    }
    fn hessian(&self, _: &V3) -> nalgebra::Matrix3<f64> {
        self.omega2 * nalgebra::Matrix3::identity()
    }
}

/// The linear oscillator `ẍ = −ω²x` as a one-node model (no tether elements, no air), on the
/// given mass and [`Harmonic`] "gravity": the stepper's spectral radius and order measured on
/// its own model (NUMERICS §2).
pub fn oscillator<'s>(masses: &'s [f64], gravity: &'s Harmonic) -> Model<'s, Harmonic, NoAero> {
    Model {
        masses,
        // One node: the tether has no elements; its constants are never used.
        tether: ElasticTether {
            element_length: 1.0,
            area: 1.0,
            youngs_modulus: 1.0,
            viscosity: 0.0,
        },
        gravity,
        aero: &NoAero,
    }
}
