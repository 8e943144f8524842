//! The `[aerobraking]` section (issue 31): when a run is a whole aerobraking campaign instead
//! of one pass, and how its corridor is held. Declared at the observers' layer (as `[heating]`
//! is) so that the scene spec can hold it; read whole by its one consumer, the multi-pass
//! driver [`crate::run::aerobraking`], whose predictor is [`crate::run::aerobraking::corridor`].

use serde::{Deserialize, Serialize};

use crate::error::SpecError;

/// Most passes one run may fly (`aerobraking.max_passes`).
pub const MAX_PASSES: u32 = 10_000;

/// `[aerobraking]`: fly pass after pass in one continuous simulation until the centre of
/// mass's apoapse altitude is at or below `target_apoapse_altitude_m`, or `max_passes`, or
/// `max_days`, or a failure. Absent: the run is the single pass it always was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AerobrakingSpec {
    /// The campaign ends when a pass leaves the centre of mass's osculating apoapse altitude at
    /// or below this [m] (then the periapse is raised out of the air, `final_periapse_altitude_m`).
    pub target_apoapse_altitude_m: f64,
    /// Most passes (default 100; 1 to [`MAX_PASSES`]).
    #[serde(default = "default_max_passes")]
    pub max_passes: u32,
    /// Longest campaign [days] (absent: no limit): checked at the end of each pass.
    #[serde(default)]
    pub max_days: Option<f64>,
    /// Periapse altitude the final manoeuvre raises the orbit to once the target apoapse is
    /// reached [m] (its Δv is counted against the benefit). Default: the atmosphere's limit
    /// altitude (out of the air), or no raise in a scene without atmosphere.
    #[serde(default)]
    pub final_periapse_altitude_m: Option<f64>,
    /// Standard deviation of the natural log of a per-pass density factor (log-normal, median
    /// 1): every pass's atmosphere is the scene's times its own factor, drawn from the run's
    /// stream ([`AerobrakingSpec::seed`]). Default 0 (every pass the same air); at most 2.
    #[serde(default)]
    pub pass_density_sigma: f64,
    /// Seed of the per-pass density factors: pass k's factor is drawn from a stream seeded by
    /// (seed, k), so a run's passes are the same whatever the threads or shards. In a campaign
    /// a run with `pass_density_sigma > 0` and no seed of its own gets one from its random
    /// stream (its own sequence of passes). Absent: 0 in a single run. Kept absent in the
    /// serialised spec, so that a campaign's base scene does not carry a seed for every run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The corridor the manoeuvres at apoapse hold (absent: no corridor control, only the
    /// final raise).
    #[serde(default)]
    pub corridor: Option<CorridorSpec>,
}

fn default_max_passes() -> u32 {
    100
}

/// The quantity of a pass the corridor holds within its band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CorridorQuantity {
    /// Peak tether temperature of the pass [K] (needs heating).
    PeakTetherTemperatureK,
    /// Peak Green strain in the pass window.
    PeakStrainPass,
    /// Peak stagnation heat flux of the probe [W/m²] (needs heating and a probe nose).
    ProbePeakHeatRateWPerM2,
    /// Peak dynamic pressure at the probe [Pa] (needs heating, which measures it).
    PeakDynamicPressurePa,
}

impl CorridorQuantity {
    /// Its name, as in the spec and the tables.
    pub fn as_str(self) -> &'static str {
        match self {
            CorridorQuantity::PeakTetherTemperatureK => "peak_tether_temperature_k",
            CorridorQuantity::PeakStrainPass => "peak_strain_pass",
            CorridorQuantity::ProbePeakHeatRateWPerM2 => "probe_peak_heat_rate_w_per_m2",
            CorridorQuantity::PeakDynamicPressurePa => "peak_dynamic_pressure_pa",
        }
    }

    /// Whether it is set by the probe's depth (its heating and dynamic pressure) rather than
    /// the whole tether's lowest point (its temperature and strain): the look-ahead predictor's
    /// control altitude.
    pub(crate) fn at_probe(self) -> bool {
        matches!(
            self,
            CorridorQuantity::ProbePeakHeatRateWPerM2 | CorridorQuantity::PeakDynamicPressurePa
        )
    }

    /// Whether it is measured by the heating observer.
    pub(crate) fn needs_heating(self) -> bool {
        !matches!(self, CorridorQuantity::PeakStrainPass)
    }
}

/// `[aerobraking.corridor]`: before every pass but the first, one impulsive manoeuvre at
/// apoapse (the same Δv on every node, along the centre of mass's velocity) moves the
/// periapse so that the coming pass's `quantity` is predicted at the band's geometric middle
/// `√(low·high)` ([`crate::run::aerobraking::corridor`], [`Predictor`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorridorSpec {
    /// What is held.
    pub quantity: CorridorQuantity,
    /// Lower end of the band (in the quantity's unit; > 0).
    pub low: f64,
    /// Upper end of the band (> `low`).
    pub high: f64,
    /// Largest |Δv| of one corridor manoeuvre [m/s] (default 5; the final raise is not capped).
    #[serde(default = "default_max_dv")]
    pub max_delta_v_m_per_s: f64,
    /// How far one walk-in manoeuvre lowers the periapse while a pass measures nothing of the
    /// quantity (no air reached) [m] (default 5 km; still capped by the Δv).
    #[serde(default = "default_walk_in")]
    pub walk_in_step_m: f64,
    /// What the predictor takes the quantity to follow ([`Predictor`]; default `"shooting"`).
    #[serde(default)]
    pub predictor: Predictor,
}

/// What the corridor's predictor models the quantity against ([`crate::run::aerobraking::corridor`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// The centre of mass's osculating periapse altitude: blind to the tether's attitude.
    Periapse,
    /// The lowest altitude of the tether (of any node; of the probe for the probe's heating
    /// and dynamic pressure), predicted for the coming pass by flying the coast to the periapse
    /// ahead without air on a copy of the state (one more half orbit of stepping per pass): it
    /// sees where the tether's attitude will put its lowest point.
    LookAhead,
    /// Trial flights of the coming pass itself (model-predictive): starting from the
    /// look-ahead's manoeuvre, the coming pass is flown on a copy of the state, with the
    /// manoeuvre, the scene's nominal air (density factor 1) and its observers, up to its
    /// exit from the atmosphere; the Δv is corrected by the secant of `ln(q − offset)` in Δv
    /// over at most [`SHOOTING_TRIALS`] trials, and the trial nearest the band's middle is
    /// flown. It sees the tether's attitude after the manoeuvre and what the air does to it;
    /// what it cannot know is the coming pass's density dispersion. Each trial costs about
    /// half an orbit of stepping. The default.
    #[default]
    Shooting,
}

/// Most trial flights of the coming pass per manoeuvre ([`Predictor::Shooting`]).
pub const SHOOTING_TRIALS: usize = 4;

fn default_max_dv() -> f64 {
    5.0
}

fn default_walk_in() -> f64 {
    5e3
}

impl AerobrakingSpec {
    /// A section with every key present (the optional ones at placeholder values): what a
    /// campaign types `aerobraking.*` paths by when its base scene has no such section.
    pub(crate) fn typing_reference() -> toml::Value {
        let full = AerobrakingSpec {
            target_apoapse_altitude_m: 0.0,
            max_passes: default_max_passes(),
            max_days: Some(0.0),
            final_periapse_altitude_m: Some(0.0),
            pass_density_sigma: 0.0,
            seed: Some(0),
            corridor: Some(CorridorSpec {
                quantity: CorridorQuantity::PeakTetherTemperatureK,
                low: 0.0,
                high: 0.0,
                max_delta_v_m_per_s: default_max_dv(),
                walk_in_step_m: default_walk_in(),
                predictor: Predictor::Shooting,
            }),
        };
        toml::Value::try_from(&full).unwrap_or(toml::Value::Table(Default::default()))
    }

    /// Checks the ranges and what the section needs of the rest of the scene: `heats` is
    /// whether the scene computes heating, `atmosphere` whether it has air, and `assessed`
    /// whether it asks for error estimates, an accuracy target or replicas. Errors name the key.
    pub fn validate(
        &self,
        heats: bool,
        atmosphere: bool,
        assessed: bool,
        timeseries: bool,
    ) -> Result<(), SpecError> {
        let t = self.target_apoapse_altitude_m;
        if !(t.is_finite() && t > 0.0) {
            return Err(SpecError::new(
                "aerobraking.target_apoapse_altitude_m",
                t,
                "a finite altitude > 0 m",
            ));
        }
        if !(1..=MAX_PASSES).contains(&self.max_passes) {
            return Err(SpecError::new(
                "aerobraking.max_passes",
                self.max_passes,
                format!("an integer from 1 to {MAX_PASSES}"),
            ));
        }
        if let Some(d) = self.max_days
            && !(d.is_finite() && d > 0.0)
        {
            return Err(SpecError::new(
                "aerobraking.max_days",
                d,
                "a finite number of days > 0 (absent: no limit)",
            ));
        }
        if let Some(h) = self.final_periapse_altitude_m
            && !(h.is_finite() && h > 0.0)
        {
            return Err(SpecError::new(
                "aerobraking.final_periapse_altitude_m",
                h,
                "a finite altitude > 0 m (absent: the atmosphere's limit altitude)",
            ));
        }
        let s = self.pass_density_sigma;
        if !(s.is_finite() && (0.0..=2.0).contains(&s)) {
            return Err(SpecError::new(
                "aerobraking.pass_density_sigma",
                s,
                "a log-normal sigma from 0 (no dispersion) to 2",
            ));
        }
        if s > 0.0 && !atmosphere {
            return Err(SpecError::new(
                "aerobraking.pass_density_sigma",
                s,
                "0 in a scene without atmosphere (atmosphere.model = \"none\")",
            ));
        }
        if assessed {
            return Err(SpecError::new(
                "aerobraking",
                "(with an assessment)",
                "a scene without integrator.accuracy, integrator.error_estimate, \
                 integrator.mesh_error_estimate and run.sensitivity_replicas (a multi-pass run \
                 is not assessed yet)",
            ));
        }
        if timeseries {
            return Err(SpecError::new(
                "output.timeseries_every",
                "(with [aerobraking])",
                "0: a multi-pass run records its passes (passes.parquet), not a time series",
            ));
        }
        if let Some(c) = &self.corridor {
            c.validate(heats)?;
        }
        Ok(())
    }
}

impl CorridorSpec {
    /// Checks the band, the cap and whether the quantity is measured (`heats`).
    fn validate(&self, heats: bool) -> Result<(), SpecError> {
        if !(self.low.is_finite() && self.low > 0.0) {
            return Err(SpecError::new(
                "aerobraking.corridor.low",
                self.low,
                "a finite value > 0 in the quantity's unit",
            ));
        }
        if !(self.high.is_finite() && self.high > self.low) {
            return Err(SpecError::new(
                "aerobraking.corridor.high",
                self.high,
                format!(
                    "a finite value above aerobraking.corridor.low ({})",
                    self.low
                ),
            ));
        }
        let dv = self.max_delta_v_m_per_s;
        if !(dv.is_finite() && dv > 0.0 && dv <= 1e3) {
            return Err(SpecError::new(
                "aerobraking.corridor.max_delta_v_m_per_s",
                dv,
                "a Δv cap > 0 and at most 1000 m/s",
            ));
        }
        let w = self.walk_in_step_m;
        if !(w.is_finite() && w > 0.0 && w <= 1e6) {
            return Err(SpecError::new(
                "aerobraking.corridor.walk_in_step_m",
                w,
                "a periapse step > 0 and at most 1000 km [m]",
            ));
        }
        if self.quantity.needs_heating() && !heats {
            return Err(SpecError::new(
                "aerobraking.corridor.quantity",
                self.quantity.as_str(),
                "peak_strain_pass, or a heated scene (an atmosphere and [heating] model = \
                 \"passive\") for the heating quantities",
            ));
        }
        Ok(())
    }
}
