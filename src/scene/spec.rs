//! The scene file: what a run simulates, as written in TOML, and its validation.
//!
//! Every key carries its unit in its name (`length_m`, `inclination_deg`). Unknown keys are
//! errors. [`SceneSpec::validate`] checks physical ranges and names the offending key path, the
//! value and what is allowed; it runs before any simulation starts.

use serde::{Deserialize, Serialize};

use crate::error::SpecError;
use crate::input::deserialize_at;
pub use crate::mission::MissionSpec;
pub use crate::observe::aerobraking::AerobrakingSpec;
pub use crate::observe::energy::EnergySettings;
pub use crate::observe::heating::{HeatingModel, HeatingSettings};
pub use crate::observe::pass::{MAX_SNAP_WINDOWS, PassSettings};
pub use crate::observe::strain::StrainSettings;
pub use crate::observe::timeseries::OutputSpec;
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
    /// Aerothermal heating (issue 30): `model = "passive"` (default) or `"none"`.
    #[serde(default)]
    pub heating: HeatingSettings,
    /// The mission the tether replaces a burn of (propellant equivalence).
    #[serde(default)]
    pub mission: MissionSpec,
    /// A whole aerobraking campaign in one run (issue 31; absent: one pass,
    /// [`crate::run::aerobraking`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aerobraking: Option<AerobrakingSpec>,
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
    /// A tabulated profile (`profile = "FILE"`), log-linear between its rows
    /// ([`crate::forces::atmosphere::table`]).
    Table,
}

/// Atmosphere section (NUMERICS §6 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereSpec {
    /// `"none"`, `"exponential"` or `"table"`.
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
    /// The profile of `model = "table"`: a CSV file of altitude [m], density [kg/m³] and
    /// optionally temperature [K], relative to the scene file (in a campaign's `[set]` or
    /// axes: to the campaign file). Required with `"table"`, refused otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// Moves the whole profile up by this much [m] (the dust-storm case: the density at h is
    /// the undisturbed one at h − Δh). For the exponential it is the same as adding it to
    /// `reference_height_m`. The limit altitude does not move.
    #[serde(default)]
    pub altitude_shift_m: f64,
    /// A random density factor along the pass (`sigma = 0`, the default: none).
    #[serde(default)]
    pub perturbation: PerturbationSpec,
}

/// `[atmosphere.perturbation]`: a smooth log-normal density factor of mean 1 frozen in space
/// ([`crate::forces::atmosphere::perturbation`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationSpec {
    /// Relative 1-σ of the factor (0: no perturbation, up to 3).
    #[serde(default)]
    pub sigma: f64,
    /// Correlation length of the log-factor along any line through the field (the orbit's
    /// path, the tether) [m]: its correlation is e^(−1/2) at this distance.
    #[serde(default = "default_correlation_length")]
    pub correlation_length_m: f64,
    /// The field's seed. A campaign fills it per run from the run's own random stream when it
    /// is not given; a single run without it uses 0.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_seed"
    )]
    pub seed: Option<u64>,
}

/// A seed: an integer ≥ 0, or a float that is one (below 2⁵³). A campaign widens an integer
/// it writes at a path its base scene leaves out to a float (`[set]`, axes), so the seed of a
/// base without one arrives as `7.0`.
fn whole_seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    use serde::de::Error;
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seed {
        Int(u64),
        Float(f64),
    }
    match Seed::deserialize(d).map_err(|_| D::Error::custom("expected an integer >= 0"))? {
        Seed::Int(i) => Ok(Some(i)),
        Seed::Float(f) if f.fract() == 0.0 && (0.0..9_007_199_254_740_992.0).contains(&f) => {
            Ok(Some(f as u64))
        }
        Seed::Float(f) => Err(D::Error::custom(format!(
            "expected an integer >= 0, found {f}"
        ))),
    }
}

fn default_correlation_length() -> f64 {
    50_000.0
}

impl Default for PerturbationSpec {
    fn default() -> Self {
        PerturbationSpec {
            sigma: 0.0,
            correlation_length_m: default_correlation_length(),
            seed: None,
        }
    }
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
            profile: None,
            altitude_shift_m: 0.0,
            perturbation: PerturbationSpec::default(),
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
    /// Nose radius R_n of the stagnation-point heating [m] (Sutton–Graves,
    /// [`crate::forces::heating::ProbeHeating`]); default the radius of a sphere of frontal
    /// area S, `√(S/π)` ([`BodySpec::nose_radius`]).
    pub nose_radius_m: Option<f64>,
}

impl BodySpec {
    /// The nose radius [m]: `nose_radius_m`, else `√(S/π)`; `None` when neither is given (no
    /// frontal area: the body has no stagnation point to heat).
    pub fn nose_radius(&self) -> Option<f64> {
        self.nose_radius_m.or_else(|| {
            (self.frontal_area_m2 > 0.0)
                .then(|| crate::forces::heating::ProbeHeating::sphere_radius(self.frontal_area_m2))
        })
    }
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
    /// Material preset: one of [`crate::material::PRESET_NAMES`] (`"spectra-2000"`, the
    /// default, `"kevlar-49"`, `"zylon-pbo"`; `docs/materials.md`).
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
    /// Specific heat override [J/(kg·K)].
    pub specific_heat_j_per_kg_k: Option<f64>,
    /// Emissivity override (0 < ε ≤ 1).
    pub emissivity: Option<f64>,
    /// Maximum service temperature override [K] (the survival rule's thermal limit; below the
    /// melting/decomposition temperature).
    pub max_temperature_k: Option<f64>,
    /// Melting/decomposition temperature override [K].
    pub melting_temperature_k: Option<f64>,
    /// Energy accommodation α of the aerodynamic heating (0 < α ≤ 1; 1, the default, is the
    /// conservative bound: every incident joule stays in the tether).
    #[serde(default = "one")]
    pub heat_accommodation: f64,
    /// Temperature of the whole tether at t = 0 [K] (default 200 K, `docs/heating.md`).
    #[serde(default = "default_initial_temperature")]
    pub initial_temperature_k: f64,
    /// Spacing of the thermal stations along the tether [m], independent of `segments`
    /// (default 500 m, `docs/heating.md`; [`crate::forces::heating::Stations`]).
    #[serde(default = "default_thermal_spacing")]
    pub thermal_spacing_m: f64,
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
fn default_initial_temperature() -> f64 {
    200.0
}
fn default_thermal_spacing() -> f64 {
    500.0
}

/// Most thermal stations a tether may have (`tether.length_m / tether.thermal_spacing_m`).
pub(crate) const MAX_THERMAL_STATIONS: f64 = 1e6;

impl TetherSpec {
    /// The tether's material: the preset `material` with every override applied, checked
    /// (each error names the key of the override or `tether.material`).
    pub fn material(&self) -> Result<crate::material::Material, SpecError> {
        let mut m = crate::material::Material::preset_at("tether.material", &self.material)?;
        let overrides = [
            (&mut m.youngs_modulus, self.youngs_modulus_pa),
            (&mut m.density, self.density_kg_per_m3),
            (&mut m.tensile_strength, self.tensile_strength_pa),
            (&mut m.strain_limit, self.strain_limit),
            (&mut m.specific_heat, self.specific_heat_j_per_kg_k),
            (&mut m.emissivity, self.emissivity),
            (&mut m.max_temperature, self.max_temperature_k),
            (&mut m.melting_temperature, self.melting_temperature_k),
        ];
        for (field, value) in overrides {
            if let Some(v) = value {
                *field = v;
            }
        }
        m.check("tether.")?;
        Ok(m)
    }

    /// The heating models of this tether and of `probe` (issue 30), resolved from the keys
    /// and the material: the wire (`heat_accommodation`, the material's specific heat and
    /// emissivity; it radiates to an effective background at `initial_temperature_k`), the
    /// stations every ≤ `thermal_spacing_m`, the probe's nose ([`BodySpec::nose_radius`]).
    pub fn heating(
        &self,
        probe: &BodySpec,
    ) -> Result<crate::forces::heating::TetherHeating, SpecError> {
        use crate::forces::heating::{ProbeHeating, Stations, TetherHeating, Wire};
        let m = self.material()?;
        self.validate_thermal(&m)?;
        self.check_station_count()?;
        let wire = Wire {
            background_temperature: self.initial_temperature_k,
            ..Wire::new(&m, self.diameter_m, self.heat_accommodation)
        };
        Ok(TetherHeating {
            wire,
            stations: Stations::new(
                self.length_m,
                self.thermal_spacing_m,
                self.segments as usize,
            ),
            initial_temperature: self.initial_temperature_k,
            max_temperature: m.max_temperature,
            probe: probe.nose_radius().map(|r| ProbeHeating {
                nose_radius: r,
                accommodation: self.heat_accommodation,
            }),
        })
    }

    /// The thermal keys that are not the material's: α, the initial temperature (positive,
    /// below the melting temperature) and the station spacing (> 0).
    fn validate_thermal(&self, m: &crate::material::Material) -> Result<(), SpecError> {
        let a = self.heat_accommodation;
        if !(a > 0.0 && a <= 1.0) {
            return Err(SpecError::new(
                "tether.heat_accommodation",
                a,
                "an energy accommodation coefficient > 0 and at most 1",
            ));
        }
        let t0 = self.initial_temperature_k;
        if !(t0 > 0.0 && t0 < m.melting_temperature) {
            return Err(SpecError::new(
                "tether.initial_temperature_k",
                t0,
                format!(
                    "a temperature > 0 K and below the material's melting/decomposition \
                     temperature, {} K",
                    m.melting_temperature
                ),
            ));
        }
        crate::error::check::positive("tether.thermal_spacing_m", self.thermal_spacing_m)
    }

    /// The station count of `thermal_spacing_m` along `length_m`, at most
    /// [`MAX_THERMAL_STATIONS`] (checked when the stations are built, [`TetherSpec::heating`],
    /// not by [`SceneSpec::validate`]: a scene that computes no heating is not refused for it).
    fn check_station_count(&self) -> Result<(), SpecError> {
        let s = self.thermal_spacing_m;
        if self.length_m / s > MAX_THERMAL_STATIONS {
            return Err(SpecError::new(
                "tether.thermal_spacing_m",
                s,
                format!(
                    "a spacing giving at most {MAX_THERMAL_STATIONS:e} stations along \
                     tether.length_m = {:e} m",
                    self.length_m
                ),
            ));
        }
        Ok(())
    }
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

/// `[run]`: the duration and the chaotic-spread replicas, and the settings of the observers,
/// each part owned by the observer that uses it and passed to it whole (in the TOML file all
/// are keys of `[run]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Simulated time [s] (exclusive with `duration_orbits`).
    pub duration_s: Option<f64>,
    /// Simulated time in initial osculating periods (exclusive with `duration_s`).
    pub duration_orbits: Option<f64>,
    /// Chaotic-spread replicas (issue 15): re-run the scene this many times with the initial
    /// periapse moved by ±`sensitivity_offset_m`, ±2·`sensitivity_offset_m`, … and write the
    /// spread `q_spread` of each key output ([`crate::run::assess`]). 0 (default): none.
    #[serde(default)]
    pub sensitivity_replicas: u32,
    /// The periapse offset of the first replica pair [m] (default 1 mm).
    #[serde(default = "default_sensitivity_offset")]
    pub sensitivity_offset_m: f64,
    /// The pass window and snap-load windows ([`PassSettings`], owned by the pass observer).
    #[serde(flatten)]
    pub pass: PassSettings,
    /// The strain guards ([`StrainSettings`], owned by the strain observer).
    #[serde(flatten)]
    pub strain: StrainSettings,
    /// The energy observer and its guard ([`EnergySettings`]).
    #[serde(flatten)]
    pub energy: EnergySettings,
    /// Keys of `[run]` that no part knows: refused by [`SceneSpec::validate`] (serde cannot
    /// deny unknown keys of a struct with flattened parts).
    #[serde(flatten, skip_serializing)]
    pub unknown: std::collections::BTreeMap<String, toml::Value>,
}

impl RunSpec {
    /// The keys of `[run]` that are its own (the parts' are theirs: `PassSettings::KEYS`, …).
    pub(crate) const OWN_KEYS: &[&str] = &[
        "duration_s",
        "duration_orbits",
        "sensitivity_replicas",
        "sensitivity_offset_m",
    ];

    /// Every key `[run]` knows, in the order the error for an unknown one lists them.
    pub fn keys() -> Vec<&'static str> {
        [
            Self::OWN_KEYS,
            PassSettings::KEYS,
            EnergySettings::KEYS,
            StrainSettings::KEYS,
        ]
        .concat()
    }

    /// The error serde gives on `[run]` without naming the key (a wrong type in a flattened
    /// part), located: each part deserialised alone from the section names its key.
    fn locate(section: &toml::Value) -> Option<SpecError> {
        deserialize_at::<PassSettings>("run", section)
            .err()
            .or_else(|| deserialize_at::<StrainSettings>("run", section).err())
            .or_else(|| deserialize_at::<EnergySettings>("run", section).err())
    }
}

/// The most chaotic-spread replicas a run may ask for (`run.sensitivity_replicas`).
pub(crate) const MAX_SENSITIVITY_REPLICAS: u32 = 64;

fn default_sensitivity_offset() -> f64 {
    1e-3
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
                        Err(located) if located.key == "run" => {
                            v.get("run").and_then(RunSpec::locate).unwrap_or(located)
                        }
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

    /// Whether runs of this scene compute heating: an atmosphere and `[heating] model =
    /// "passive"`.
    pub fn heats(&self) -> bool {
        self.atmosphere.model != AtmosphereModel::None
            && self.heating.model == HeatingModel::Passive
    }

    /// Reads and validates a scene file; a relative `atmosphere.profile` is resolved against
    /// the file's directory.
    pub fn from_file(path: &std::path::Path) -> Result<Self, SpecError> {
        let text = crate::input::read_spec_text(path, "scene file")?;
        let mut spec = Self::from_toml_str(&text).map_err(|e| e.in_file(path))?;
        // A table profile is relative to the scene file (super::paths::anchor_profile).
        if let Some(p) = &mut spec.atmosphere.profile {
            let dir = path.parent().unwrap_or(std::path::Path::new(""));
            *p = super::paths::anchored(dir, p);
        }
        Ok(spec)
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
        self.mission.validate()?;
        if let Some(a) = &self.aerobraking {
            let i = &self.integrator;
            let assessed = i.estimates_error()
                || i.accuracy_target().is_some()
                || i.mesh_error_estimate != crate::stepper::config::MeshEstimate::None
                || self.run.sensitivity_replicas > 0;
            a.validate(
                self.heats(),
                self.atmosphere.model != AtmosphereModel::None,
                assessed,
                self.output.timeseries_every > 0,
            )?;
        }
        Ok(())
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
        self.validate_atmosphere_extras()?;

        for (name, b) in [("orbiter", &self.orbiter), ("probe", &self.probe)] {
            check::positive(&format!("{name}.mass_kg"), b.mass_kg)?;
            check::non_negative(&format!("{name}.drag_coefficient"), b.drag_coefficient)?;
            check::non_negative(&format!("{name}.frontal_area_m2"), b.frontal_area_m2)?;
            check::opt_positive(&format!("{name}.nose_radius_m"), b.nose_radius_m)?;
        }
        Ok(())
    }

    /// The table profile's presence, the profile shift and `[atmosphere.perturbation]` (the
    /// profile file itself is read and checked when the scene is built).
    fn validate_atmosphere_extras(&self) -> Result<(), SpecError> {
        use crate::error::check;
        let a = &self.atmosphere;
        match (a.model, &a.profile) {
            (AtmosphereModel::Table, None) => {
                return Err(SpecError::new(
                    "atmosphere.profile",
                    "(missing)",
                    "a CSV profile file (altitude_m, density_kg_per_m3[, temperature_k]) when \
                     atmosphere.model = \"table\"",
                ));
            }
            (AtmosphereModel::Table, Some(p)) if p.trim().is_empty() => {
                return Err(SpecError::new(
                    "atmosphere.profile",
                    "\"\"",
                    "the path of a CSV profile file",
                ));
            }
            (AtmosphereModel::None | AtmosphereModel::Exponential, Some(p)) => {
                return Err(SpecError::new(
                    "atmosphere.profile",
                    format!("{p:?}"),
                    "absent unless atmosphere.model = \"table\"",
                ));
            }
            _ => {}
        }
        if !(a.altitude_shift_m.is_finite() && a.altitude_shift_m.abs() <= 1e6) {
            return Err(SpecError::new(
                "atmosphere.altitude_shift_m",
                a.altitude_shift_m,
                "a profile shift of at most 1000 km either way [m]",
            ));
        }
        let p = &a.perturbation;
        let max = crate::forces::atmosphere::perturbation::MAX_SIGMA;
        if !(p.sigma.is_finite() && (0.0..=max).contains(&p.sigma)) {
            return Err(SpecError::new(
                "atmosphere.perturbation.sigma",
                p.sigma,
                format!("a relative standard deviation from 0 (none) to {max}"),
            ));
        }
        check::positive(
            "atmosphere.perturbation.correlation_length_m",
            p.correlation_length_m,
        )?;
        if !(p.correlation_length_m >= 1.0 && p.correlation_length_m <= 1e8) {
            return Err(SpecError::new(
                "atmosphere.perturbation.correlation_length_m",
                p.correlation_length_m,
                "a correlation length from 1 m to 1e8 m",
            ));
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
        check::opt_positive("tether.youngs_modulus_pa", t.youngs_modulus_pa)?;
        check::opt_positive("tether.density_kg_per_m3", t.density_kg_per_m3)?;
        check::opt_positive("tether.tensile_strength_pa", t.tensile_strength_pa)?;
        check::opt_positive("tether.strain_limit", t.strain_limit)?;
        let material = t.material()?;
        t.validate_thermal(&material)?;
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
        if let Some((key, value)) = r.unknown.iter().next() {
            let known: Vec<String> = RunSpec::keys().iter().map(|k| format!("`{k}`")).collect();
            return Err(SpecError::new(
                format!("run.{key}"),
                crate::input::show(value),
                format!("a known key: one of {}", known.join(", ")),
            ));
        }
        self.heating.validate()?;
        r.pass.validate()?;
        r.energy.validate()?;
        r.strain.validate()?;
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
        let w = &r.pass.snap_windows_s;
        let names = crate::observe::estimated::Estimated::all(w, self.heats());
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

    /// Issue 29 item 2: `[run]` is composed of the observers' settings (flattened), so serde's
    /// own unknown-key check and the key of a type error are gone; the spec restores both.
    #[test]
    fn run_section_keys_unknown_and_mistyped_are_named() {
        let base = crate::problems::PAPER_AEROBRAKING;
        let with = |line: &str| base.replace("[run]\n", &format!("[run]\n{line}\n"));
        let err = SceneSpec::from_toml_str(&with("slack_chatter_stesp = 4")).unwrap_err();
        assert_eq!(err.key, "run.slack_chatter_stesp", "{err}");
        assert!(err.allowed.contains("`slack_chatter_steps`"), "{err}");
        assert!(err.allowed.contains("`duration_orbits`"), "{err}");
        for (line, key) in [
            ("slack_chatter_steps = \"x\"", "run.slack_chatter_steps"),
            ("snap_windows_s = 3", "run.snap_windows_s"),
            ("energy_every = 2.5", "run.energy_every"),
            ("sensitivity_replicas = -1", "run.sensitivity_replicas"),
        ] {
            let err = SceneSpec::from_toml_str(&with(line)).unwrap_err();
            assert_eq!(err.key, key, "{line}: {err}");
        }
        // Every key `[run]` knows is one its parts serialise, and the other way round.
        let mut spec = SceneSpec::from_toml_str(base).unwrap();
        spec.run.duration_s = Some(1.0);
        spec.run.duration_orbits = Some(1.0);
        let tree = toml::Value::try_from(&spec).unwrap();
        let mut written: Vec<&str> = tree["run"]
            .as_table()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        let mut known = RunSpec::keys();
        written.sort_unstable();
        known.sort_unstable();
        assert_eq!(written, known);
    }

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

    /// Issue 32: a table needs its profile, another model refuses one, and the perturbation's
    /// and shift's ranges are checked, each error naming its key.
    #[test]
    fn issue32_atmosphere_keys_are_checked() {
        let base = crate::problems::PAPER_AEROBRAKING;
        let with = |sets: &[(&str, &str)]| {
            let mut v: toml::Value = toml::from_str(base).unwrap();
            for (k, x) in sets {
                let (k, x) = crate::scene::paths::parse_assignment(&format!("{k}={x}")).unwrap();
                crate::scene::paths::set(&mut v, &k, x).unwrap();
            }
            SceneSpec::from_toml_value(v)
        };
        for (sets, key) in [
            (
                vec![("atmosphere.model", "\"table\"")],
                "atmosphere.profile",
            ),
            (
                vec![("atmosphere.profile", "\"a.csv\"")],
                "atmosphere.profile",
            ),
            (
                vec![("atmosphere.perturbation.sigma", "-0.1")],
                "atmosphere.perturbation.sigma",
            ),
            (
                vec![("atmosphere.perturbation.sigma", "nan")],
                "atmosphere.perturbation.sigma",
            ),
            (
                vec![("atmosphere.perturbation.correlation_length_m", "0.0")],
                "atmosphere.perturbation.correlation_length_m",
            ),
            (
                vec![("atmosphere.altitude_shift_m", "inf")],
                "atmosphere.altitude_shift_m",
            ),
        ] {
            let err = with(&sets).expect_err(key);
            assert_eq!(err.key, key, "{sets:?}: {err}");
        }
        let ok = with(&[
            ("atmosphere.model", "\"table\""),
            ("atmosphere.profile", "\"a.csv\""),
            ("atmosphere.perturbation.sigma", "0.3"),
        ]);
        assert!(ok.is_ok(), "{:?}", ok.err());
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

    /// Issue 30: the material presets and the thermal keys. An unknown material is refused
    /// with the list of known ones; each thermal override out of range is refused naming its
    /// key; a preset changes the built scene's material and nothing else of the paper scene.
    #[test]
    fn issue30_material_presets_and_thermal_keys() {
        let base = crate::problems::PAPER_AEROBRAKING;
        let try_with = |k: &str, v: &str| {
            let mut tree: toml::Value = toml::from_str(base).unwrap();
            let (k, v) = crate::scene::paths::parse_assignment(&format!("{k}={v}")).unwrap();
            crate::scene::paths::set(&mut tree, &k, v).unwrap();
            SceneSpec::from_toml_value(tree)
        };
        let err = try_with("tether.material", "\"steel\"").expect_err("unknown material");
        assert_eq!(err.key, "tether.material", "{err}");
        for name in crate::material::PRESET_NAMES {
            assert!(err.allowed.contains(name), "{err}");
        }
        for (key, bad) in [
            ("tether.specific_heat_j_per_kg_k", "0.0"),
            ("tether.emissivity", "1.5"),
            ("tether.emissivity", "0.0"),
            ("tether.heat_accommodation", "0.0"),
            ("tether.heat_accommodation", "1.01"),
            ("tether.max_temperature_k", "500.0"), // above Spectra's melting point
            ("tether.melting_temperature_k", "-1.0"),
            ("tether.initial_temperature_k", "0.0"),
            ("tether.initial_temperature_k", "450.0"),
            ("tether.thermal_spacing_m", "0.0"),
            ("probe.nose_radius_m", "0.0"),
        ] {
            let err = try_with(key, bad).expect_err(&format!("{key} = {bad}"));
            assert_eq!(err.key, key, "{key} = {bad}: {err}");
            assert!(!err.allowed.is_empty(), "{err}");
        }
        // 1.8e6 stations: refused when the stations are built, not by the scene's validation
        // (a scene computes no heating yet; issue 16's huge lengths keep their own errors).
        let fine = try_with("tether.thermal_spacing_m", "0.1").expect("valid scene");
        let err = fine
            .tether
            .heating(&fine.probe)
            .expect_err("1.8e6 stations");
        assert_eq!(err.key, "tether.thermal_spacing_m", "{err}");
        let paper = crate::scene::Scene::build(&crate::problems::scene_with(base, &[])).unwrap();
        assert_eq!(paper.material, crate::material::Material::spectra_2000());
        let kevlar = crate::problems::scene_with(base, &[("tether.material", "\"kevlar-49\"")]);
        let kevlar = crate::scene::Scene::build(&kevlar).unwrap();
        assert_eq!(kevlar.material, crate::material::Material::kevlar_49());
        assert_eq!(kevlar.tether.youngs_modulus, 131e9);
        assert!((kevlar.tether_mass / paper.tether_mass - 1440.0 / 970.0).abs() < 1e-12);
        let hot = crate::problems::scene_with(
            base,
            &[
                ("tether.material", "\"zylon-pbo\""),
                ("tether.max_temperature_k", "600.0"),
                ("tether.emissivity", "0.8"),
            ],
        );
        let m = crate::scene::Scene::build(&hot).unwrap().material;
        assert_eq!((m.max_temperature, m.emissivity), (600.0, 0.8));
        assert_eq!(m.youngs_modulus, 180e9);
        // The probe's nose: a sphere of its 1 m² frontal area unless given.
        let p = &paper.source.probe;
        assert_eq!(p.nose_radius(), Some((1.0 / std::f64::consts::PI).sqrt()));
    }
}
