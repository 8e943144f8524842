//! The scene file: what a run simulates, as written in TOML, and its validation.
//!
//! Every key carries its unit in its name (`length_m`, `inclination_deg`). Unknown keys are
//! errors. [`SceneSpec::validate`] checks physical ranges and names the offending key path, the
//! value and what is allowed; it runs before any simulation starts.

use serde::{Deserialize, Serialize};

use crate::error::SpecError;
use crate::input::deserialize_at;
pub use crate::mission::MissionSpec;
use crate::stepper::config::IntegratorSpec;

/// A whole scene: planet, models, bodies, tether, orbit, integrator and what to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Free-form name, copied to the outputs.
    #[serde(default)]
    pub name: String,
    /// The central body.
    #[serde(default)]
    pub planet: PlanetSpec,
    /// Gravity model.
    #[serde(default)]
    pub gravity: GravitySpec,
    /// Atmosphere model (none by default).
    #[serde(default)]
    pub atmosphere: AtmosphereSpec,
    /// The upper end mass.
    pub orbiter: BodySpec,
    /// The lower end mass.
    pub probe: BodySpec,
    /// The tether between them.
    pub tether: TetherSpec,
    /// Initial orbit of the centre of mass and initial tether attitude.
    pub orbit: OrbitSpec,
    /// Stepper settings.
    #[serde(default)]
    pub integrator: IntegratorSpec,
    /// Duration and guards.
    pub run: RunSpec,
    /// Optional outputs.
    #[serde(default)]
    pub output: OutputSpec,
    /// The mission the tether replaces a burn of (propellant equivalence).
    #[serde(default)]
    pub mission: MissionSpec,
}

/// Planet constants; every value defaults to the preset's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetSpec {
    /// Preset the other keys override: `"mars"`.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Gravitational parameter [m³/s²].
    pub gm_m3_per_s2: Option<f64>,
    /// Equatorial radius of the surface ellipsoid [m].
    pub equatorial_radius_m: Option<f64>,
    /// Polar radius of the surface ellipsoid [m].
    pub polar_radius_m: Option<f64>,
    /// J2 coefficient.
    pub j2: Option<f64>,
    /// Reference radius of the J2 term [m] (defaults to the equatorial radius).
    pub j2_reference_radius_m: Option<f64>,
    /// Rotation rate about +z [rad/s].
    pub rotation_rate_rad_per_s: Option<f64>,
}

fn default_preset() -> String {
    "mars".into()
}

impl Default for PlanetSpec {
    fn default() -> Self {
        PlanetSpec {
            preset: default_preset(),
            gm_m3_per_s2: None,
            equatorial_radius_m: None,
            polar_radius_m: None,
            j2: None,
            j2_reference_radius_m: None,
            rotation_rate_rad_per_s: None,
        }
    }
}

/// Which gravity model the scene includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GravityModel {
    /// Central point mass.
    PointMass,
    /// Point mass plus the J2 zonal term (Eq. 12 with k = 2).
    J2,
}

/// Gravity section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// `"point-mass"` or `"j2"`.
    #[serde(default = "default_gravity")]
    pub model: GravityModel,
}

fn default_gravity() -> GravityModel {
    GravityModel::J2
}

impl Default for GravitySpec {
    fn default() -> Self {
        GravitySpec {
            model: default_gravity(),
        }
    }
}

/// Which atmosphere model the scene includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AtmosphereModel {
    /// No atmosphere: no density is ever evaluated and there is no drag.
    None,
    /// Exponential density over the oblate surface (Eq. 14–15).
    Exponential,
}

/// Atmosphere section (NUMERICS §6 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereSpec {
    /// `"none"` or `"exponential"`.
    #[serde(default = "default_atmosphere")]
    pub model: AtmosphereModel,
    /// ρ_ref of Eq. 14 [kg/m³].
    #[serde(default = "default_rho_ref")]
    pub reference_density_kg_per_m3: f64,
    /// H_r of Eq. 14 [m].
    #[serde(default)]
    pub reference_height_m: f64,
    /// H of Eq. 14 [m].
    #[serde(default = "default_scale_height")]
    pub scale_height_m: f64,
    /// Above this altitude the density is zero and nothing is evaluated [m].
    #[serde(default = "default_limit")]
    pub limit_altitude_m: f64,
    /// Multiplier on the density (a dispersion knob; 1 = nominal).
    #[serde(default = "one")]
    pub density_scale: f64,
    /// Whether the atmosphere co-rotates with the planet.
    #[serde(default = "yes")]
    pub rotating: bool,
}

fn default_atmosphere() -> AtmosphereModel {
    AtmosphereModel::None
}
fn default_rho_ref() -> f64 {
    0.020
}
fn default_scale_height() -> f64 {
    11_100.0
}
fn default_limit() -> f64 {
    300_000.0
}
fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}

impl Default for AtmosphereSpec {
    fn default() -> Self {
        AtmosphereSpec {
            model: default_atmosphere(),
            reference_density_kg_per_m3: default_rho_ref(),
            reference_height_m: 0.0,
            scale_height_m: default_scale_height(),
            limit_altitude_m: default_limit(),
            density_scale: 1.0,
            rotating: true,
        }
    }
}

/// A point mass at one end of the tether, a sphere for drag (Eq. 17–18).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Drag coefficient C_d.
    #[serde(default)]
    pub drag_coefficient: f64,
    /// Frontal area S [m²].
    #[serde(default)]
    pub frontal_area_m2: f64,
}

/// How the tether's own drag acts on its nodes (Eq. 19; NUMERICS §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TetherDragModel {
    /// The paper's lumped area: diameter × half of each adjacent element, any orientation.
    Lumped,
    /// The same area, with the wind split against the local tether direction: the normal part
    /// drags with `drag_coefficient_normal`, the tangential with `drag_coefficient_tangential`
    /// ([`crate::forces::drag`]).
    CrossFlow,
}

/// The tether: material, geometry and discretisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherSpec {
    /// Unstretched length [m].
    pub length_m: f64,
    /// Diameter [m].
    pub diameter_m: f64,
    /// Number of elastic segments N ≥ 1 (N + 1 nodes).
    #[serde(default = "one_u32")]
    pub segments: u32,
    /// A massless tether: no node masses from the tether (requires `segments = 1`).
    #[serde(default)]
    pub massless: bool,
    /// Material preset: `"spectra-2000"`.
    #[serde(default = "default_material")]
    pub material: String,
    /// Young's modulus override [Pa].
    pub youngs_modulus_pa: Option<f64>,
    /// Density override [kg/m³].
    pub density_kg_per_m3: Option<f64>,
    /// Tensile strength override [Pa].
    pub tensile_strength_pa: Option<f64>,
    /// Strain limit override (dimensionless).
    pub strain_limit: Option<f64>,
    /// Kelvin–Voigt viscosity η of the material [Pa·s]: element stress `E·ε + η·ε̇` while
    /// taut (never compressive). 0 (the default) is the paper's purely elastic tether; see
    /// `docs/damping.md` for values of Spectra.
    #[serde(default)]
    pub viscosity_pa_s: f64,
    /// Drag coefficient of the tether C_dt.
    #[serde(default)]
    pub drag_coefficient: f64,
    /// Green strain of every element at t = 0 (0: unstretched; < 0: the tether starts slack,
    /// its nodes closer together than the unstretched length; > 0: pre-tensioned).
    #[serde(default)]
    pub initial_strain: f64,
    /// Tether drag model: `"lumped"` (the paper's, the default) or `"cross-flow"`.
    #[serde(default = "default_tether_drag")]
    pub drag_model: TetherDragModel,
    /// Cross-flow drag: coefficient of the wind normal to the tether (default
    /// `drag_coefficient`).
    pub drag_coefficient_normal: Option<f64>,
    /// Cross-flow drag: coefficient of the wind along the tether (default `drag_coefficient`).
    pub drag_coefficient_tangential: Option<f64>,
}

fn one_u32() -> u32 {
    1
}
fn default_material() -> String {
    "spectra-2000".into()
}
fn default_tether_drag() -> TetherDragModel {
    TetherDragModel::Lumped
}

/// Where on the orbit the run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartPoint {
    /// True anomaly 0.
    Periapse,
    /// True anomaly 180°.
    Apoapse,
    /// The true anomaly given by `true_anomaly_deg`.
    TrueAnomaly,
}

/// Initial rotation of the straight tether.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialRotation {
    /// Every node moves with the centre of mass.
    None,
    /// Rigid rotation at the orbit's instantaneous angular rate.
    OrbitRate,
}

/// Osculating orbit of the centre of mass at t = 0, and the tether's attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSpec {
    /// Periapse altitude above `altitude_reference_radius_m` [m].
    pub periapse_altitude_m: f64,
    /// Eccentricity, 0 ≤ e < 1.
    pub eccentricity: f64,
    /// Inclination [deg].
    #[serde(default)]
    pub inclination_deg: f64,
    /// Right ascension of the ascending node [deg].
    #[serde(default)]
    pub raan_deg: f64,
    /// Argument of periapse [deg].
    #[serde(default)]
    pub arg_periapse_deg: f64,
    /// `"periapse"`, `"apoapse"` or `"true-anomaly"`.
    #[serde(default = "default_start")]
    pub start: StartPoint,
    /// True anomaly at t = 0 when `start = "true-anomaly"` [deg].
    pub true_anomaly_deg: Option<f64>,
    /// Radius that altitudes of the orbit (input and output) are measured from [m];
    /// defaults to the planet's equatorial radius.
    pub altitude_reference_radius_m: Option<f64>,
    /// `"none"` or `"orbit-rate"`.
    #[serde(default = "default_rotation")]
    pub rotation: InitialRotation,
    /// Extra rigid spin of the tether about the orbit normal, added to `rotation` [rad/s]
    /// (a spinning tether stays taut: used for convergence studies).
    #[serde(default)]
    pub spin_rate_rad_per_s: f64,
}

impl OrbitSpec {
    /// The osculating elements of the centre of mass at true anomaly `nu` [rad], the periapse
    /// altitude measured from `r_ref` [m], angles converted from degrees.
    pub fn elements(&self, r_ref: f64, nu: f64) -> crate::orbit::Elements {
        crate::orbit::Elements {
            periapse_radius: r_ref + self.periapse_altitude_m,
            eccentricity: self.eccentricity,
            inclination: self.inclination_deg.to_radians(),
            raan: self.raan_deg.to_radians(),
            arg_periapse: self.arg_periapse_deg.to_radians(),
            true_anomaly: nu,
        }
    }
}

fn default_start() -> StartPoint {
    StartPoint::Periapse
}
fn default_rotation() -> InitialRotation {
    InitialRotation::None
}

/// Duration, pass window and guards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated time [s] (exclusive with `duration_orbits`).
    pub duration_s: Option<f64>,
    /// Simulated time in initial osculating periods (exclusive with `duration_s`).
    pub duration_orbits: Option<f64>,
    /// The atmospheric pass lasts while any node is below the atmosphere limit, plus this [s].
    #[serde(default)]
    pub post_pass_time_s: f64,
    /// Guard: in a phase without drag, mechanical energy may not rise above its value at the
    /// start of the phase by more than this fraction of the system's internal energy scale
    /// (`energy_growth`); ≤ 0 disables the guard.
    #[serde(default = "default_energy_guard")]
    pub energy_growth_limit: f64,
    /// Steps between energy evaluations (energy observer and guard); 0 turns both off.
    #[serde(default = "default_energy_every")]
    pub energy_every: u32,
    /// Guard: a Green strain above this ends the run (`diverged`, "strain runaway"): an
    /// instability that the tension-only law saturates (elements go slack, so energy may stay
    /// bounded) still drives strains far beyond anything physical. ≤ 0 (the default) disables
    /// it; the stability campaigns use 1.0 (33x the 3 % strain limit).
    #[serde(default)]
    pub strain_runaway_limit: f64,
    /// Guard: an element that flips slack ↔ taut at every one of this many consecutive steps
    /// ends the run (`slack_chatter`). Period-2 flipping is what an axial mode beyond the
    /// stability limit does once the tension-only law saturates it (energy then stays bounded,
    /// so the energy guard cannot see it); a resolved mode (period ≥ 2π/Ω_s ≈ 3 steps) breaks
    /// the run within a few steps. Explicit modes only: the implicit mode steps far beyond the
    /// limit on purpose, and its unresolved modes, damped by ρ_b per step, chatter while they
    /// decay (at ρ_b = 0.9 the 384-segment tether flips for 16 steps at q = 20 and is within
    /// 115 m of the reference Δapoapse). 0 disables the guard.
    #[serde(default = "default_chatter_steps")]
    pub slack_chatter_steps: u32,
    /// Snap-load windows: for each W, the peak strain and slack events from the start of the
    /// pass to the last exit plus W seconds (columns `peak_strain_exit_{W}s`, …). Whole
    /// seconds, increasing, at most [`MAX_SNAP_WINDOWS`]; `[]` records none.
    #[serde(default = "default_snap_windows")]
    pub snap_windows_s: Vec<f64>,
    /// Chaotic-spread replicas (issue 15): re-run the scene this many times with the initial
    /// periapse moved by ±`sensitivity_offset_m`, ±2·`sensitivity_offset_m`, … and write the
    /// spread `q_spread` of each key output ([`crate::run::assess`]). 0 (default): none.
    #[serde(default)]
    pub sensitivity_replicas: u32,
    /// The periapse offset of the first replica pair [m] (default 1 mm).
    #[serde(default = "default_sensitivity_offset")]
    pub sensitivity_offset_m: f64,
}

/// The most chaotic-spread replicas a run may ask for (`run.sensitivity_replicas`).
pub const MAX_SENSITIVITY_REPLICAS: u32 = 64;

fn default_sensitivity_offset() -> f64 {
    1e-3
}

fn default_chatter_steps() -> u32 {
    8
}

fn default_snap_windows() -> Vec<f64> {
    vec![300.0, 1000.0]
}

/// Most snap-load windows a run may have (each adds four columns to the run table).
pub const MAX_SNAP_WINDOWS: usize = 8;

fn default_energy_guard() -> f64 {
    1.0
}
fn default_energy_every() -> u32 {
    16
}

/// What to record besides the summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Record a time series every `timeseries_every` steps (0 = none).
    #[serde(default)]
    pub timeseries_every: u32,
}

/// The error for a campaign, sizing or target file given where a scene is expected (issue 16,
/// class 7), if `text` is one: it has a campaign's top-level keys.
fn campaign_given(text: &str) -> Option<SpecError> {
    let t: toml::Table = toml::from_str(text).ok()?;
    let (key, what) = if t.contains_key("sizing") {
        ("sizing", "a sizing spec: run it with `aerotether size`")
    } else if t.contains_key("target") {
        ("target", "a target spec: run it with `aerotether target`")
    } else {
        let k = ["base", "base_scene", "axes", "set", "monte_carlo"]
            .into_iter()
            .find(|k| t.contains_key(*k))?;
        (
            k,
            "a campaign file: run it with `aerotether campaign`, or give its base scene",
        )
    };
    Some(SpecError::new(
        key,
        format!("`{key}` (a campaign key)"),
        format!(
            "a scene file ([orbiter], [probe], [tether], [orbit], [run], ...): this looks like {what}"
        ),
    ))
}

impl SceneSpec {
    /// Parses a scene from TOML text. Unknown keys and wrong types are errors naming the key.
    pub fn from_toml_str(text: &str) -> Result<Self, SpecError> {
        let spec: SceneSpec = toml::from_str(text).map_err(|e| {
            campaign_given(text).unwrap_or_else(|| {
                // Valid TOML of the wrong shape: name the key path, the value and what is
                // allowed (issue 16, class 7), as for a campaign file; a syntax error keeps
                // TOML's line and column.
                match toml::from_str::<toml::Value>(text) {
                    Ok(v) => match deserialize_at::<SceneSpec>("", &v) {
                        Err(located) => located,
                        Ok(_) => SpecError::parse(e.to_string()),
                    },
                    Err(_) => SpecError::parse(e.to_string()),
                }
            })
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// Parses a scene from a TOML value (used by campaign expansion).
    pub fn from_toml_value(value: toml::Value) -> Result<Self, SpecError> {
        let spec: SceneSpec = value
            .try_into()
            .map_err(|e: toml::de::Error| SpecError::parse(e.to_string()))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads and validates a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, SpecError> {
        let text = crate::input::read_spec_text(path, "scene file")?;
        Self::from_toml_str(&text).map_err(|e| e.in_file(path))
    }

    /// Checks every physical range; the error names the key path, value and allowed range.
    pub fn validate(&self) -> Result<(), SpecError> {
        let n = &self.name;
        if n.starts_with('.') || n.chars().any(|c| c == '/' || c == '\\' || c.is_control()) {
            // It names output directories (out/precision/NAME, out/converge/NAME; issue 16).
            return Err(SpecError::new(
                "name",
                format!("{:?}", n.chars().take(60).collect::<String>()),
                "a name without '/', '\\' or control characters, not starting with '.' (it \
                 names output directories)",
            ));
        }
        self.validate_planet_and_bodies()?;
        self.validate_tether()?;
        self.validate_orbit()?;
        self.integrator.validate()?;
        self.validate_run()?;
        self.mission.validate()
    }

    /// `[planet]`, `[atmosphere]`, `[orbiter]` and `[probe]`.
    fn validate_planet_and_bodies(&self) -> Result<(), SpecError> {
        use crate::error::check;
        let p = &self.planet;
        if p.preset != "mars" {
            return Err(SpecError::new("planet.preset", &p.preset, "\"mars\""));
        }
        check::opt_positive("planet.gm_m3_per_s2", p.gm_m3_per_s2)?;
        check::opt_positive("planet.equatorial_radius_m", p.equatorial_radius_m)?;
        check::opt_positive("planet.polar_radius_m", p.polar_radius_m)?;
        check::opt_positive("planet.j2_reference_radius_m", p.j2_reference_radius_m)?;
        check::opt_finite("planet.j2", p.j2)?;
        check::opt_finite("planet.rotation_rate_rad_per_s", p.rotation_rate_rad_per_s)?;

        let a = &self.atmosphere;
        check::positive(
            "atmosphere.reference_density_kg_per_m3",
            a.reference_density_kg_per_m3,
        )?;
        check::finite("atmosphere.reference_height_m", a.reference_height_m)?;
        check::positive("atmosphere.scale_height_m", a.scale_height_m)?;
        check::positive("atmosphere.limit_altitude_m", a.limit_altitude_m)?;
        check::non_negative("atmosphere.density_scale", a.density_scale)?;

        for (name, b) in [("orbiter", &self.orbiter), ("probe", &self.probe)] {
            check::positive(&format!("{name}.mass_kg"), b.mass_kg)?;
            check::non_negative(&format!("{name}.drag_coefficient"), b.drag_coefficient)?;
            check::non_negative(&format!("{name}.frontal_area_m2"), b.frontal_area_m2)?;
        }
        Ok(())
    }

    /// `[tether]`.
    fn validate_tether(&self) -> Result<(), SpecError> {
        use crate::error::check;
        let t = &self.tether;
        check::positive("tether.length_m", t.length_m)?;
        check::positive("tether.diameter_m", t.diameter_m)?;
        if t.segments == 0 || t.segments > 100_000 {
            return Err(SpecError::new(
                "tether.segments",
                t.segments,
                "an integer from 1 to 100000",
            ));
        }
        if t.massless && t.segments != 1 {
            return Err(SpecError::new(
                "tether.segments",
                t.segments,
                "1 when tether.massless = true (a massless tether has no interior nodes)",
            ));
        }
        if t.material != "spectra-2000" {
            return Err(SpecError::new(
                "tether.material",
                &t.material,
                "\"spectra-2000\"",
            ));
        }
        check::opt_positive("tether.youngs_modulus_pa", t.youngs_modulus_pa)?;
        check::opt_positive("tether.density_kg_per_m3", t.density_kg_per_m3)?;
        check::opt_positive("tether.tensile_strength_pa", t.tensile_strength_pa)?;
        check::opt_positive("tether.strain_limit", t.strain_limit)?;
        check::non_negative("tether.drag_coefficient", t.drag_coefficient)?;
        check::non_negative("tether.viscosity_pa_s", t.viscosity_pa_s)?;
        for (key, v) in [
            ("tether.drag_coefficient_normal", t.drag_coefficient_normal),
            (
                "tether.drag_coefficient_tangential",
                t.drag_coefficient_tangential,
            ),
        ] {
            if let Some(v) = v {
                if t.drag_model != TetherDragModel::CrossFlow {
                    return Err(SpecError::new(
                        key,
                        v,
                        "absent unless tether.drag_model = \"cross-flow\"",
                    ));
                }
                check::non_negative(key, v)?;
            }
        }
        if !(t.initial_strain.is_finite() && t.initial_strain > -0.5 && t.initial_strain < 0.5) {
            return Err(SpecError::new(
                "tether.initial_strain",
                t.initial_strain,
                "a Green strain between -0.5 and 0.5",
            ));
        }
        Ok(())
    }

    /// `[orbit]`, including a periapse above the surface.
    fn validate_orbit(&self) -> Result<(), SpecError> {
        use crate::error::check;
        let o = &self.orbit;
        check::finite("orbit.periapse_altitude_m", o.periapse_altitude_m)?;
        if !(o.eccentricity >= 0.0 && o.eccentricity < 1.0) {
            return Err(SpecError::new(
                "orbit.eccentricity",
                o.eccentricity,
                "0 <= e < 1 (closed orbits)",
            ));
        }
        check::finite("orbit.inclination_deg", o.inclination_deg)?;
        check::finite("orbit.raan_deg", o.raan_deg)?;
        check::finite("orbit.arg_periapse_deg", o.arg_periapse_deg)?;
        check::opt_positive(
            "orbit.altitude_reference_radius_m",
            o.altitude_reference_radius_m,
        )?;
        match (o.start, o.true_anomaly_deg) {
            (StartPoint::TrueAnomaly, None) => {
                return Err(SpecError::new(
                    "orbit.true_anomaly_deg",
                    "(missing)",
                    "a finite angle in degrees when orbit.start = \"true-anomaly\"",
                ));
            }
            (StartPoint::TrueAnomaly, Some(nu)) => check::finite("orbit.true_anomaly_deg", nu)?,
            (_, Some(nu)) => {
                return Err(SpecError::new(
                    "orbit.true_anomaly_deg",
                    nu,
                    "absent unless orbit.start = \"true-anomaly\"",
                ));
            }
            _ => {}
        }
        let planet = self.planet();
        let r_ref = self.altitude_reference_radius(&planet);
        let r_p = r_ref + o.periapse_altitude_m;
        // The surface under the periapse point itself (issue 16: comparing with the smaller
        // radius alone let a periapse inside the equatorial bulge pass).
        let periapse = o.elements(r_ref, 0.0);
        let surface = if r_p > 0.0 {
            planet.surface_radius(&periapse.to_state(planet.gm).0)
        } else {
            planet.polar_radius.min(planet.equatorial_radius)
        };
        if r_p <= surface {
            return Err(SpecError::new(
                "orbit.periapse_altitude_m",
                o.periapse_altitude_m,
                format!(
                    "an altitude above the surface (periapse radius {r_p:.0} m is inside the \
                     planet, whose surface is at {surface:.0} m there)"
                ),
            ));
        }
        Ok(())
    }

    /// `[run]`.
    fn validate_run(&self) -> Result<(), SpecError> {
        use crate::error::check;
        let r = &self.run;
        match (r.duration_s, r.duration_orbits) {
            (Some(d), None) => check::positive("run.duration_s", d)?,
            (None, Some(d)) => check::positive("run.duration_orbits", d)?,
            (Some(_), Some(_)) => {
                return Err(SpecError::new(
                    "run.duration_orbits",
                    "(both given)",
                    "exactly one of run.duration_s and run.duration_orbits",
                ));
            }
            (None, None) => {
                return Err(SpecError::new(
                    "run.duration_s",
                    "(missing)",
                    "exactly one of run.duration_s and run.duration_orbits",
                ));
            }
        }
        check::non_negative("run.post_pass_time_s", r.post_pass_time_s)?;
        check::finite("run.energy_growth_limit", r.energy_growth_limit)?;
        check::finite("run.strain_runaway_limit", r.strain_runaway_limit)?;
        let w = &r.snap_windows_s;
        if w.len() > MAX_SNAP_WINDOWS
            || w.iter()
                .any(|w| !(w.is_finite() && *w > 0.0 && w.fract() == 0.0 && *w <= 1e9))
            || w.windows(2).any(|p| p[1] <= p[0])
        {
            return Err(SpecError::new(
                "run.snap_windows_s",
                format!("{w:?}"),
                format!(
                    "at most {MAX_SNAP_WINDOWS} increasing whole numbers of seconds > 0 (they name the columns peak_strain_exit_<W>s)"
                ),
            ));
        }
        if r.sensitivity_replicas > MAX_SENSITIVITY_REPLICAS {
            return Err(SpecError::new(
                "run.sensitivity_replicas",
                r.sensitivity_replicas,
                format!(
                    "an integer from 0 to {MAX_SENSITIVITY_REPLICAS} (each replica is one more run)"
                ),
            ));
        }
        if !(r.sensitivity_offset_m > 0.0 && r.sensitivity_offset_m <= 1e4) {
            return Err(SpecError::new(
                "run.sensitivity_offset_m",
                r.sensitivity_offset_m,
                "a periapse offset > 0 and at most 10 km [m]",
            ));
        }
        let names = crate::observe::estimated::Estimated::all(w);
        for (i, q) in self.integrator.accuracy_on.iter().enumerate() {
            if q != crate::observe::estimated::SNAP_WINDOWS
                && !names.iter().any(|e| e.name(w) == *q)
            {
                let allowed: Vec<String> = names.iter().map(|e| e.name(w)).collect();
                return Err(SpecError::new(
                    format!("integrator.accuracy_on[{i}]"),
                    format!("{q:?}"),
                    format!(
                        "one of {}, or \"{}\" (every snap-load window's peak)",
                        allowed.join(", "),
                        crate::observe::estimated::SNAP_WINDOWS
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The planet with the spec's overrides applied to the preset.
    pub fn planet(&self) -> crate::planet::Planet {
        let mut p = crate::planet::Planet::mars();
        let s = &self.planet;
        if let Some(v) = s.gm_m3_per_s2 {
            p.gm = v;
        }
        if let Some(v) = s.equatorial_radius_m {
            p.equatorial_radius = v;
            p.j2_reference_radius = v;
        }
        if let Some(v) = s.polar_radius_m {
            p.polar_radius = v;
        }
        if let Some(v) = s.j2 {
            p.j2 = v;
        }
        if let Some(v) = s.j2_reference_radius_m {
            p.j2_reference_radius = v;
        }
        if let Some(v) = s.rotation_rate_rad_per_s {
            p.rotation_rate = v;
        }
        p
    }

    /// Radius that orbit altitudes are measured from [m].
    pub fn altitude_reference_radius(&self, planet: &crate::planet::Planet) -> f64 {
        self.orbit
            .altitude_reference_radius_m
            .unwrap_or(planet.equatorial_radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 16: a scene name becomes an output directory (out/precision/NAME,
    /// out/converge/NAME), so a path in it is refused naming the key.
    #[test]
    fn issue16_scene_name_with_a_path_is_refused() {
        let base = crate::problems::PAPER_AEROBRAKING;
        for bad in ["../escape", "a/b", ".hidden", "tab\there"] {
            let text = base.replace("name = \"paper_aerobraking\"", &format!("name = {:?}", bad));
            let err = SceneSpec::from_toml_str(&text).expect_err(bad);
            assert_eq!(err.key, "name", "{bad}: {err}");
        }
        let ok = base.replace(
            "name = \"paper_aerobraking\"",
            "name = \"paper (2002) run 3\"",
        );
        assert!(SceneSpec::from_toml_str(&ok).is_ok());
    }

    /// Issue 16: a fixed step longer than the run is refused, not silently turned into one step.
    #[test]
    fn issue16_dt_longer_than_the_run_is_refused() {
        let spec = crate::problems::scene_with(
            crate::problems::PAPER_AEROBRAKING,
            &[("run.duration_s", "100.0"), ("integrator.dt_s", "500.0")],
        );
        let err = crate::scene::Scene::build(&spec).expect_err("dt_s > duration");
        assert_eq!(err.key, "integrator.dt_s", "{err}");
        let spec = crate::problems::scene_with(
            crate::problems::PAPER_AEROBRAKING,
            &[("run.duration_s", "100.0"), ("integrator.dt_s", "1.0")],
        );
        assert_eq!(crate::scene::Scene::build(&spec).unwrap().steps, 100);
    }

    /// Issue 16: a periapse over the equator but inside the equatorial bulge (above the polar
    /// radius, below the equatorial one) is inside the planet; over the pole it is not.
    #[test]
    fn issue16_periapse_inside_the_equatorial_bulge_is_refused() {
        let planet = crate::planet::Planet::mars();
        let between = 0.5 * (planet.polar_radius + planet.equatorial_radius);
        let at = |arg_periapse_deg: f64| {
            let mut v: toml::Value = toml::from_str(crate::problems::PAPER_AEROBRAKING).unwrap();
            for (k, x) in [
                ("orbit.altitude_reference_radius_m", planet.polar_radius),
                ("orbit.periapse_altitude_m", between - planet.polar_radius),
                ("orbit.inclination_deg", 90.0),
                ("orbit.arg_periapse_deg", arg_periapse_deg),
            ] {
                crate::scene::paths::set(&mut v, k, toml::Value::Float(x)).unwrap();
            }
            SceneSpec::from_toml_value(v)
        };
        let err = at(0.0).expect_err("equatorial periapse inside the bulge");
        assert_eq!(err.key, "orbit.periapse_altitude_m", "{err}");
        assert!(at(90.0).is_ok(), "over the pole: {:?}", at(90.0).err());
    }
}
