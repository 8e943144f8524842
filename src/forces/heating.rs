//! Aerothermal heating of the tether and the probe (issue 30, item 1 and 3): the heat flux of
//! the relative wind, radiation, a lumped heat capacity, and a time integrator for the
//! temperatures of thermal stations along the tether. `docs/heating.md` derives and cites
//! what is used here and gives the numbers (Knudsen number, conduction length).
//!
//! The model is **passive**: nothing here returns a force, so it cannot change the
//! mechanics. It takes the density as a number (any atmosphere model can supply it) and the
//! node positions and velocities of a step.
//!
//! Per unit length of a round tether of diameter d, at a station whose tether direction is t̂,
//! in a relative wind V (θ the angle between V and t̂):
//!
//! - absorbed, free-molecular: `q_abs = α·½ρ|V|³·d·|sin θ|` (the kinetic energy flux through
//!   the projected width, accommodated with α; hypersonic limit, the gas's thermal speed and
//!   the wall's re-emitted energy neglected);
//! - bridged to continuum by the wire's Knudsen number ([`bridged_stanton`]);
//! - radiated: `q_rad = π d ε σ (T⁴ − T_bg⁴)`;
//! - optional solar absorption `α_s S d |sin θ_s|` ([`Solar`], off by default);
//! - heat capacity `m′c = ρ_t (π d²/4) c`, no conduction along the tether (the diffusion
//!   length of a pass is centimetres against kilometre station spacing, `docs/heating.md`).
//!
//! So `m′c dT/dt = q_abs − q_rad` at each station, integrated by [`Wire::step`].

use crate::V3;
use crate::material::Material;

/// Stefan–Boltzmann constant σ [W/(m²·K⁴)] (CODATA 2018, exact in the SI since 2019).
pub(crate) const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;

/// Sutton–Graves constant k for a CO₂ atmosphere [kg^½/m], `q = k √(ρ/R_n) V³` in W/m²:
/// 1.898e-4, as AMAT uses for Mars (`AMAT/vehicle.py`, 1.8980e-8 with q in W/cm²); Sutton &
/// Graves (1971), NASA TR R-376, tabulate it per gas (other tabulations give 1.9027e-4 for
/// CO₂). Caveat: convective only, no radiative heating (small at Mars aerobraking speeds).
pub(crate) const SUTTON_GRAVES_MARS: f64 = 1.898e-4;

/// Mass of a CO₂ molecule [kg] (44.01 u).
pub(crate) const CO2_MOLECULE_MASS: f64 = 44.01 * 1.660_539_066_60e-27;

/// Molecular diameter of CO₂ [m]: the variable-hard-sphere reference diameter at 273 K of
/// Bird (1994), *Molecular Gas Dynamics and the Direct Simulation of Gas Flows*, Table A1,
/// 5.62e-10 m. Caveat: taken as a hard sphere at every temperature (at Mars's 120–160 K
/// thermosphere the VHS diameter is ~10–15 % larger, the mean free path ~20–30 % shorter).
pub(crate) const CO2_MOLECULE_DIAMETER: f64 = 5.62e-10;

/// Mean free path of CO₂ at density ρ [m]: hard-sphere `λ = m/(√2 π d² ρ)` (Bird 1994,
/// Eq. 1.27 with n = ρ/m), with [`CO2_MOLECULE_MASS`] and [`CO2_MOLECULE_DIAMETER`].
/// Infinite at ρ = 0.
pub(crate) fn mean_free_path(rho: f64) -> f64 {
    CO2_MOLECULE_MASS
        / (std::f64::consts::SQRT_2
            * std::f64::consts::PI
            * CO2_MOLECULE_DIAMETER
            * CO2_MOLECULE_DIAMETER
            * rho)
}

/// Knudsen number `Kn = λ/L` of a body of size `length` [m] in CO₂ at density ρ
/// ([`mean_free_path`]).
pub(crate) fn knudsen(rho: f64, length: f64) -> f64 {
    mean_free_path(rho) / length
}

/// The free-molecular fraction of the bridging relation,
/// `F(Kn) = sin²(π (3/8 + log₁₀(Kn)/8))` for 10⁻³ < Kn < 10, 0 below, 1 above: the bridge
/// of Wilmoth, Mitcheltree & Moss (1997), "Low-density aerodynamics of the Stardust sample
/// return capsule", AIAA 97-2510, used there for aerodynamic coefficients and here for the
/// Stanton number. Continuous and monotone in Kn.
pub(crate) fn free_molecular_fraction(kn: f64) -> f64 {
    if kn.is_nan() || kn <= 1e-3 {
        0.0
    } else if kn >= 10.0 {
        1.0
    } else {
        let s = (std::f64::consts::PI * (0.375 + 0.125 * kn.log10())).sin();
        s * s
    }
}

/// Bridged Stanton number `Ch = Ch_c + (Ch_fm − Ch_c)·F(Kn)` ([`free_molecular_fraction`]),
/// with `Ch = q / (½ρV³)` per unit projected area. The continuum value is first capped at the
/// free-molecular one (`Ch_c ← min(Ch_c, Ch_fm)`): a continuum correlation such as
/// Sutton–Graves grows as ρ^(−½) and exceeds the whole incident energy flux at low density,
/// where it does not apply. So `Ch ≤ Ch_fm` always, `Ch = Ch_fm` for Kn ≥ 10 and
/// `Ch = min(Ch_c, Ch_fm)` for Kn ≤ 10⁻³. The cap is this engine's choice (documented in
/// `docs/heating.md`), not part of the cited bridge.
pub(crate) fn bridged_stanton(ch_fm: f64, ch_continuum: f64, kn: f64) -> f64 {
    let ch_c = ch_continuum.min(ch_fm);
    ch_c + (ch_fm - ch_c) * free_molecular_fraction(kn)
}

/// Sutton–Graves stagnation-point heat flux `q = k √(ρ/R_n) V³` [W/m²] with the Mars/CO₂
/// constant [`SUTTON_GRAVES_MARS`] (Sutton & Graves 1971). Continuum, convective only.
pub fn sutton_graves(rho: f64, nose_radius: f64, speed: f64) -> f64 {
    SUTTON_GRAVES_MARS * (rho / nose_radius).sqrt() * speed * speed * speed
}

/// Free-molecular heat flux on a surface facing the flow, `q = α·½ρV³` [W/m²] (hypersonic
/// limit: the whole kinetic energy flux, accommodated with α).
pub fn free_molecular_flux(accommodation: f64, rho: f64, speed: f64) -> f64 {
    0.5 * accommodation * rho * speed * speed * speed
}

/// Dynamic pressure `½ρV²` [Pa].
pub fn dynamic_pressure(rho: f64, speed: f64) -> f64 {
    0.5 * rho * speed * speed
}

/// The probe's stagnation-point heating: Sutton–Graves in the continuum, bridged by the nose's
/// Knudsen number (length 2R_n) to the free-molecular `α·½ρV³` ([`bridged_stanton`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeHeating {
    /// Nose radius R_n [m] (`probe.nose_radius_m`; default [`ProbeHeating::sphere_radius`]).
    pub nose_radius: f64,
    /// Energy accommodation α of the free-molecular limit (0–1).
    pub accommodation: f64,
}

impl ProbeHeating {
    /// Radius of a sphere whose frontal area is `frontal_area` [m²]: `√(S/π)` (the default
    /// nose radius; caveat: a blunt capsule's nose radius is larger than its body's).
    pub(crate) fn sphere_radius(frontal_area: f64) -> f64 {
        (frontal_area / std::f64::consts::PI).sqrt()
    }

    /// Stagnation-point heat flux [W/m²] at density ρ and speed `speed` relative to the air:
    /// `Ch·½ρV³` with `Ch` bridged between `2k/√(ρR_n)` (Sutton–Graves) and α. 0 at ρ = 0.
    pub fn heat_rate(&self, rho: f64, speed: f64) -> f64 {
        if rho <= 0.0 {
            return 0.0;
        }
        let q_inf = 0.5 * rho * speed * speed * speed;
        let ch_c = 2.0 * SUTTON_GRAVES_MARS / (rho * self.nose_radius).sqrt();
        let kn = knudsen(rho, 2.0 * self.nose_radius);
        bridged_stanton(self.accommodation, ch_c, kn) * q_inf
    }
}

/// Optional solar absorption on the tether (off unless given): per unit length
/// `α_s S d |sin θ_s|`, θ_s between the sun direction and the tether. Caveat: no eclipse, no
/// planetary albedo or infrared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solar {
    /// Solar flux S at the planet [W/m²] (Mars mean ~590).
    pub flux: f64,
    /// Solar absorptivity α_s of the tether's surface (0–1).
    pub absorptivity: f64,
    /// Unit vector towards the sun (inertial frame, fixed over a pass).
    pub direction: V3,
}

/// `|sin θ|` of the angle between `a` and the unit vector `t`: `|a × t|/|a|` (0 for a zero
/// vector).
fn sin_angle(a: &V3, t: &V3) -> f64 {
    let n = a.norm();
    if n > 0.0 { a.cross(t).norm() / n } else { 0.0 }
}

/// The thermal constants of a round tether per unit length, and its per-station heat balance
/// `m′c dT/dt = q_abs − π d ε σ (T⁴ − T_bg⁴)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wire {
    /// Diameter d [m].
    pub diameter: f64,
    /// Heat capacity per unit length m′c [J/(m·K)] ([`Material::heat_capacity_per_length`]).
    pub heat_capacity: f64,
    /// Energy accommodation α (0–1; `tether.heat_accommodation`).
    pub accommodation: f64,
    /// Emissivity ε (0–1).
    pub emissivity: f64,
    /// Temperature the tether radiates to [K] (0 K: deep space; the planet filling part of
    /// the sky would raise it, not modelled).
    pub background_temperature: f64,
    /// Optional solar absorption (`None`: off).
    pub solar: Option<Solar>,
}

/// One step of [`Wire::step`]: the new temperature and the step's energies per unit length,
/// with `m′c (T₁ − T₀) = absorbed − radiated` to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalStep {
    /// Temperature at the end of the step [K].
    pub temperature: f64,
    /// Heat absorbed over the step [J/m] (the scheme's quadrature of the given input).
    pub absorbed: f64,
    /// Heat radiated over the step [J/m] (net, to the background).
    pub radiated: f64,
}

/// Relative size of the last Newton update of [`Wire::implicit_solve`]. For
/// `f(Y) = m′c·Y + k·Y⁴ − b` Newton's error obeys `e' ≤ f''/(2f')·e² ≤ 1.5 e²/Y`, and the last
/// update is the error before it, so stopping after an update of at most 1e-5·Y leaves at most
/// 1.5e-10·Y (1.5e-7 K at 1000 K, five orders below the default `heating.tolerance_k`). The
/// heat balance does not depend on it ([`Wire::step`] forms T₁ from the energies).
const NEWTON_STOP: f64 = 1e-5;

/// γ = 1 − 1/√2 of the two-stage L-stable SDIRK scheme (Alexander 1977).
const SDIRK_GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

impl Wire {
    /// A wire of `material` with diameter `d` [m] and accommodation α, radiating to 0 K,
    /// no sun.
    pub fn new(material: &Material, d: f64, accommodation: f64) -> Self {
        Wire {
            diameter: d,
            heat_capacity: material.heat_capacity_per_length(d),
            accommodation,
            emissivity: material.emissivity,
            background_temperature: 0.0,
            solar: None,
        }
    }

    /// `π d ε σ` [W/(m·K⁴)]: the radiative conductance per unit length.
    pub(crate) fn radiative_coefficient(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.emissivity * STEFAN_BOLTZMANN
    }

    /// Net radiated power per unit length at temperature T [W/m]: `π d ε σ (T⁴ − T_bg⁴)`.
    pub fn radiated(&self, t: f64) -> f64 {
        let tb = self.background_temperature;
        self.radiative_coefficient() * (t * t * t * t - tb * tb * tb * tb)
    }

    /// Radiative equilibrium under an absorbed power q per unit length [K]:
    /// `T = (q/(π d ε σ) + T_bg⁴)^¼`.
    pub fn equilibrium_temperature(&self, q: f64) -> f64 {
        let tb = self.background_temperature;
        (q / self.radiative_coefficient() + tb * tb * tb * tb).powf(0.25)
    }

    /// Thermal time constant at temperature T [s]: `m′c / (4 π d ε σ T³)` (linearised
    /// radiation; ~4 s at 1000 K, ~550 s at 200 K for 2 mm Spectra).
    pub(crate) fn time_constant(&self, t: f64) -> f64 {
        self.heat_capacity / (4.0 * self.radiative_coefficient() * t * t * t)
    }

    /// Free-molecular absorbed power per unit length [W/m]: `α·½ρ|V|³·d·|sin θ|`, V the wind
    /// relative to the tether, `tangent` the unit tether direction.
    pub fn free_molecular(&self, rho: f64, v_rel: &V3, tangent: &V3) -> f64 {
        let speed = v_rel.norm();
        free_molecular_flux(self.accommodation, rho, speed)
            * self.diameter
            * sin_angle(v_rel, tangent)
    }

    /// Absorbed aerodynamic power per unit length [W/m], bridged between free-molecular and
    /// continuum by the wire's Knudsen number `λ/d`: `Ch·½ρ|V|³·d·|sin θ|`, with the continuum
    /// Stanton number of the cylinder's stagnation line, Sutton–Graves at radius d/2 reduced by
    /// 1/√2 (a cylinder's stagnation-line heating against a sphere's of the same radius),
    /// `Ch_c = √2 k/√(ρ d/2)`, taken over the whole projected width (an upper bound: the flux
    /// falls away from the stagnation line). Capped at α ([`bridged_stanton`]), that is α itself
    /// wherever `ρ d/2 < 2k²/α²`: for a 2 mm wire at α = 1, ρ < 7.2e-5 kg/m³ (below ~62 km in
    /// the paper's atmosphere), so through a pass the bridge is the free-molecular flux.
    /// Caveat: a swept cylinder's continuum heating falls faster than `|sin θ|`.
    pub fn absorbed(&self, rho: f64, v_rel: &V3, tangent: &V3) -> f64 {
        if rho <= 0.0 {
            return 0.0;
        }
        let speed2 = v_rel.norm_squared();
        // Where the continuum value is capped at α (ρd/2 ≤ 2k²/α², all of a pass for a thin
        // wire) the bridge is α whatever Kn: skip the Knudsen number, its log and sine.
        let rd2 = rho * 0.5 * self.diameter;
        let alpha = self.accommodation;
        let ch = if rd2 * alpha * alpha <= 2.0 * SUTTON_GRAVES_MARS * SUTTON_GRAVES_MARS {
            alpha
        } else {
            let ch_c = std::f64::consts::SQRT_2 * SUTTON_GRAVES_MARS / rd2.sqrt();
            bridged_stanton(alpha, ch_c, knudsen(rho, self.diameter))
        };
        // |V|³ |sin θ| = |V|² |V × t̂| (t̂ a unit vector, or zero for a degenerate element).
        0.5 * ch * rho * speed2 * self.diameter * v_rel.cross(tangent).norm()
    }

    /// Solar power absorbed per unit length [W/m] at tether direction `tangent` (0 without
    /// [`Wire::solar`]).
    pub(crate) fn solar_absorbed(&self, tangent: &V3) -> f64 {
        match &self.solar {
            None => 0.0,
            Some(s) => s.absorptivity * s.flux * self.diameter * sin_angle(&s.direction, tangent),
        }
    }

    /// The root Y > 0 of `m′c·Y + k·Y⁴ = b` (b > 0, k ≥ 0) by Newton's method: the left side
    /// is increasing and convex, so Newton from any point where it is ≥ b descends
    /// monotonically to the root, and one Newton step from a positive point below the root
    /// lands at such a point (at most `b/m′c`). `guess` (the stage's start) is used when
    /// positive: a step is a small change, so the first iterate is already close. The
    /// iteration stops after an update of at most [`NEWTON_STOP`]·Y: convergence is quadratic,
    /// so the iterate it leaves is within 1.5e-10·Y of the root (and the step's heat balance
    /// does not depend on it: [`Wire::step`] forms T₁ from the energies).
    fn implicit_solve(&self, k: f64, b: f64, guess: f64) -> f64 {
        let c = self.heat_capacity;
        let mut y = if guess > 0.0 && guess.is_finite() {
            guess
        } else if k > 0.0 {
            (b / c).min((b / k).sqrt().sqrt())
        } else {
            b / c
        };
        for _ in 0..100 {
            let y3 = y * y * y;
            let dy = (c * y + k * y3 * y - b) / (c + 4.0 * k * y3);
            y -= dy;
            if dy.is_nan() || dy.abs() <= NEWTON_STOP * y {
                break;
            }
        }
        y
    }

    /// Advances a station's temperature over a step of `h` seconds from T₀ with an absorbed
    /// power per unit length varying linearly from `q0` (start) to `q1` (end) [W/m]
    /// (aerodynamic + solar, ≥ 0).
    ///
    /// The scheme is the two-stage, second-order, L-stable, stiffly accurate SDIRK of
    /// Alexander (1977), `γ = 1 − 1/√2`; each stage is implicit in T⁴ and solved by a
    /// monotone Newton iteration ([`Wire::implicit_solve`]), so any step is stable and its
    /// temperatures positive, however stiff the radiation. When the explicit part of the
    /// second stage would be non-positive (a step far beyond the time constant), the step is
    /// one backward-Euler step instead (first order, unconditionally positive). The
    /// energies are the scheme's own quadrature, so `m′c (T₁ − T₀) = absorbed − radiated`
    /// holds to rounding (T₁ is formed from them).
    pub fn step(&self, t0: f64, q0: f64, q1: f64, h: f64) -> ThermalStep {
        let c = self.heat_capacity;
        let a = self.radiative_coefficient();
        let tb4 = self.background_temperature.powi(4);
        let g = SDIRK_GAMMA;
        // Stage 1 at t₀ + γh: C(Y₁ − T₀) = γh (q(γ) − a(Y₁⁴ − T_bg⁴)).
        let q_g = (1.0 - g) * q0 + g * q1;
        let y1 = self.implicit_solve(g * h * a, c * t0 + g * h * (q_g + a * tb4), t0);
        let f1 = q_g - a * (y1.powi(4) - tb4); // C·dT/dt at stage 1 [W/m]
        // Stage 2 at t₀ + h: C(Y₂ − T₀) = h((1 − γ) f₁ + γ (q₁ − a(Y₂⁴ − T_bg⁴))).
        let known = c * t0 + h * (1.0 - g) * f1 + g * h * (q1 + a * tb4);
        let (absorbed, radiated) = if known > 0.0 {
            // Stage 2 starts from stage 1's line extended to t₀ + h (T₀ + h·f₁/m′c), a
            // first-order guess where Y₁ itself is off by the whole step's remaining change.
            let guess = t0 + (y1 - t0) / g;
            let y2 = self.implicit_solve(g * h * a, known, if guess > 0.0 { guess } else { y1 });
            (
                h * ((1.0 - g) * q_g + g * q1),
                h * a * ((1.0 - g) * (y1.powi(4) - tb4) + g * (y2.powi(4) - tb4)),
            )
        } else {
            let y = self.implicit_solve(h * a, c * t0 + h * (q1 + a * tb4), y1);
            (h * q1, h * a * (y.powi(4) - tb4))
        };
        ThermalStep {
            temperature: t0 + (absorbed - radiated) / c,
            absorbed,
            radiated,
        }
    }
}

/// The position, velocity and unit tether direction of one thermal station.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StationKinematics {
    /// Position [m].
    pub position: V3,
    /// Velocity [m/s].
    pub velocity: V3,
    /// Unit direction of the element the station lies on, from its probe-side node towards
    /// its orbiter-side node (zero for a degenerate element).
    pub tangent: V3,
}

/// Thermal stations along the tether, at a spacing independent of the elements: `n + 1`
/// stations at distances `0, L/n, …, L` from the probe along the unstretched tether,
/// `n = ⌈L/Δ⌉` (so the spacing is ≤ Δ and the probe end, the hottest point, is a station).
/// Each station stands for the length `weight` (trapezoid rule: L/n, half at the two ends),
/// the weights of its heat bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct Stations {
    /// Distance of each station from the probe along the unstretched tether [m].
    pub distance_from_probe: Vec<f64>,
    /// Length each station stands for [m] (sums to the tether's length).
    pub weight: Vec<f64>,
    /// Element of each station (element e joins nodes e and e + 1; node 0 is the orbiter).
    element: Vec<usize>,
    /// Position within its element, 0 at node e, 1 at node e + 1.
    xi: Vec<f64>,
}

impl Stations {
    /// Stations every ≤ `spacing` metres on a tether of unstretched `length` [m] in
    /// `segments` equal elements. The station at distance s from the probe lies at material
    /// coordinate `u = N (1 − s/L)` (node units from the orbiter): element ⌊u⌋, ξ = u − ⌊u⌋.
    /// Needs `length > 0` and `spacing > 0` (the scene's validation checks both, and at most
    /// [`crate::scene::spec::MAX_THERMAL_STATIONS`] stations); `segments` 0 counts as 1.
    pub fn new(length: f64, spacing: f64, segments: usize) -> Self {
        let segments = segments.max(1);
        let n = (length / spacing).ceil().max(1.0) as usize;
        let cell = length / n as f64;
        let mut s = Stations {
            distance_from_probe: Vec::with_capacity(n + 1),
            weight: Vec::with_capacity(n + 1),
            element: Vec::with_capacity(n + 1),
            xi: Vec::with_capacity(n + 1),
        };
        for j in 0..=n {
            let frac = j as f64 / n as f64;
            let u = segments as f64 * (1.0 - frac);
            let e = (u.floor() as usize).min(segments - 1);
            s.distance_from_probe.push(frac * length);
            s.weight
                .push(if j == 0 || j == n { 0.5 * cell } else { cell });
            s.element.push(e);
            s.xi.push(u - e as f64);
        }
        s
    }

    /// Number of stations.
    pub fn len(&self) -> usize {
        self.weight.len()
    }

    /// Whether there are none (never: a tether has at least its two ends).
    pub fn is_empty(&self) -> bool {
        self.weight.is_empty()
    }

    /// The element each station lies on (for skipping stations of elements above the
    /// atmosphere).
    pub fn element(&self, j: usize) -> usize {
        self.element[j]
    }

    /// Station kinematics from the node positions `x` and velocities `v` (node 0 = orbiter,
    /// node N = probe): linear interpolation along each element in its material coordinate
    /// (an element of the lumped-mass chain is a straight, uniformly stretched spring), the
    /// tangent the element's chord direction, towards the orbiter.
    pub(crate) fn kinematics(&self, x: &[V3], v: &[V3], out: &mut [StationKinematics]) {
        for (j, k) in out.iter_mut().enumerate() {
            k.position = self.position_of(j, x);
            k.velocity = self.velocity_of(j, v);
            k.tangent = Self::tangent_of(self.element[j], x);
        }
    }

    /// The position of station `j` alone (as [`Stations::kinematics`] gives it) [m].
    pub(crate) fn position_of(&self, j: usize, x: &[V3]) -> V3 {
        let (e, xi) = (self.element[j], self.xi[j]);
        x[e] + xi * (x[e + 1] - x[e])
    }

    /// The velocity of station `j` alone (as [`Stations::kinematics`] gives it) [m/s].
    pub(crate) fn velocity_of(&self, j: usize, v: &[V3]) -> V3 {
        let (e, xi) = (self.element[j], self.xi[j]);
        v[e] + xi * (v[e + 1] - v[e])
    }

    /// The unit direction of element `e` from its probe-side node towards its orbiter-side
    /// node (as [`Stations::kinematics`] gives it; zero for a degenerate element).
    pub(crate) fn tangent_of(e: usize, x: &[V3]) -> V3 {
        let chord = x[e] - x[e + 1];
        let l = chord.norm();
        if l > 0.0 { chord / l } else { V3::zeros() }
    }
}

/// How the stations are stepped ([`TetherTemperatures::update`], `[heating]` settings,
/// `docs/heating.md`): each station on its own clock. A heated station's next step is chosen
/// from the error of its last one, the absorbed power being taken linear within a step: the
/// trapezoid's error over a step of `h` is `h³|q̈|/12` per unit length, q̈ estimated from the
/// slopes of the station's last two steps (at least `2λ²q` for an input growing at the rate
/// λ of its last step, as an exponential ingress does), and the second-order scheme's own
/// error on the radiative relaxation is `h³|Ṫ|/(12τ²)` (τ [`Wire::time_constant`]), so the
/// temperature error per step, `h³(|q̈|/m′c + |Ṫ|/τ²)/12`, is held at `tolerance`. A station
/// weakly heated (high on the tether) thus takes steps of up to `longest`; the hottest ones
/// near their peak take seconds. Caveat: a per-step bound, not a global one: the run's worst
/// station temperature error is a few tolerances (measured in `docs/heating.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// The first step of a station that starts to be heated, and how often the input of an
    /// unheated station is looked at [s] (`heating.time_step_s`).
    pub first: f64,
    /// The longest step of a heated station [s] (`heating.max_time_step_s`).
    pub longest: f64,
    /// The temperature error per step a station's next step is chosen for [K]
    /// (`heating.tolerance_k`); 0: every station steps every `first` seconds.
    pub tolerance: f64,
}

impl StepControl {
    /// Steps of `h` seconds for every station (no error control).
    pub fn fixed(h: f64) -> Self {
        StepControl {
            first: h,
            longest: h,
            tolerance: 0.0,
        }
    }
}

/// The time of a station's next observation after one at `t` with the step `h` [s]: for a
/// step of at least two `grid`s (the first step), the latest multiple of `grid` at or before
/// `t + h` (the step shortened by less than half); else `t + h`. Long-stepping stations that
/// share grid points are observed together, so that the run's steps look through the
/// stations less often.
fn on_grid(t: f64, h: f64, grid: f64) -> f64 {
    if h >= 2.0 * grid {
        ((t + h) / grid).floor() * grid
    } else {
        t + h
    }
}

/// The step of a heated station at most this many of its radiative time constants at the
/// step's end ([`Wire::time_constant`]): beyond it the L-stable scheme is stable but its
/// cooling lags.
const RADIATIVE_STEPS: f64 = 1.0;

/// Stations per block of [`TetherTemperatures::update`]'s scan: a block whose earliest
/// observation is not due is passed over whole.
const DUE_BLOCK: usize = 16;

/// Largest growth of a station's input over one step at its last rate of growth
/// ([`TetherTemperatures::next_step`]).
const INPUT_GROWTH: f64 = 2.0;

/// Largest growth of a station's step from one step to the next.
const STEP_GROWTH: f64 = 2.0;

/// The step factors f [`TetherTemperatures::next_step`] rounds down to, from
/// [`STEP_GROWTH`], each with the least `tolerance/error` that allows it, `(f/0.9)³` (below
/// the last, the exact factor).
const STEP_FACTORS: [(f64, f64); 5] = [
    (STEP_GROWTH, cube(STEP_GROWTH / 0.9)),
    (1.5, cube(1.5 / 0.9)),
    (1.2, cube(1.2 / 0.9)),
    (1.0, cube(1.0 / 0.9)),
    (0.8, cube(0.8 / 0.9)),
];

const fn cube(x: f64) -> f64 {
    x * x * x
}

/// The temperatures of a tether's stations through a run, with the whole run's heat balance
/// and the peak. Each station has its own time: its input is observed at a time t
/// ([`TetherTemperatures::advance`]: every station at every call; [`TetherTemperatures::update`]:
/// the stations whose step is due), and its temperature is integrated from its previous
/// observation to t with the input linear in between. A station that absorbs nothing at both
/// observations (above the atmosphere, no sun) is not stepped but "coasts": its state stays at
/// the start of the coast and the coast is integrated, in substeps of one time constant, when
/// it is heated again or at [`TetherTemperatures::settle`] (radiative cooling is monotone, so a
/// coast never makes a new peak). That keeps stations above the atmosphere almost free.
#[derive(Debug, Clone, PartialEq)]
pub struct TetherTemperatures {
    /// Temperature of each station [K], at its [`TetherTemperatures::time`] (of a coasting
    /// station: the start of its coast).
    pub temperature: Vec<f64>,
    /// Time of each station's temperature [s].
    pub time: Vec<f64>,
    /// Time each station's input was last observed [s].
    seen: Vec<f64>,
    /// Absorbed power of each station at its last observation [W/m].
    last_input: Vec<f64>,
    /// Slope of each station's input over its last step [W/(m·s)] (NaN: none, the step
    /// started from rest or a coast).
    slope: Vec<f64>,
    /// Second derivative of each station's input from the slopes of its last two steps
    /// [W/(m·s²)] (NaN: not two steps yet).
    curvature: Vec<f64>,
    /// Length of each station's last step [s].
    span: Vec<f64>,
    /// Rate of change of each station's temperature over its last step [K/s].
    rate: Vec<f64>,
    /// The tolerance of the last [`TetherTemperatures::update`] [K] (0: none; a coast then
    /// takes substeps of one time constant).
    tolerance: f64,
    /// When each station's next observation is due [s].
    due: Vec<f64>,
    /// The earliest of `due` in each block of [`DUE_BLOCK`] stations.
    block_due: Vec<f64>,
    /// The earliest of `due`.
    next_due: f64,
    /// Number of stations whose last input was positive.
    heated: usize,
    /// The initial temperature [K].
    pub initial_temperature: f64,
    /// Total heat absorbed by the tether so far [J] (Σ over stations of weight × J/m).
    pub absorbed: f64,
    /// Total heat radiated so far [J].
    pub radiated: f64,
    /// Peak temperature so far [K], its station and its time [s].
    pub peak: (f64, usize, f64),
    /// Each station's own peak temperature so far [K] (at its step ends, as `peak`; a coast
    /// cools, so it makes none).
    pub station_peak: Vec<f64>,
    /// Time each station has spent above [`TetherTemperatures::limit`] [s] (linear
    /// interpolation within a step at a crossing).
    pub time_over_limit: Vec<f64>,
    /// The temperature the time over limit counts above [K].
    pub limit: f64,
    /// Station steps taken (coast substeps included): the cost of the thermal model.
    pub steps: u64,
    /// Station observations (input evaluations, or skips of a station outside the air).
    pub observations: u64,
}

impl TetherTemperatures {
    /// `stations` stations at `initial` K at t = 0, counting time above `limit` K.
    pub fn new(stations: usize, initial: f64, limit: f64) -> Self {
        TetherTemperatures {
            temperature: vec![initial; stations],
            time: vec![0.0; stations],
            seen: vec![0.0; stations],
            last_input: vec![0.0; stations],
            slope: vec![f64::NAN; stations],
            curvature: vec![f64::NAN; stations],
            span: vec![0.0; stations],
            rate: vec![0.0; stations],
            tolerance: 0.0,
            due: vec![0.0; stations],
            block_due: vec![0.0; stations.div_ceil(DUE_BLOCK)],
            next_due: 0.0,
            heated: 0,
            initial_temperature: initial,
            absorbed: 0.0,
            radiated: 0.0,
            peak: (initial, 0, 0.0),
            station_peak: vec![initial; stations],
            time_over_limit: vec![0.0; stations],
            limit,
            steps: 0,
            observations: 0,
        }
    }

    /// Whether any station absorbed power at its last observation (while none did and no
    /// node is in the air, the whole tether coasts).
    pub(crate) fn any_heated(&self) -> bool {
        self.heated > 0
    }

    /// Whether a station is due for an observation at time `t` [s].
    pub(crate) fn is_due(&self, t: f64) -> bool {
        t >= self.next_due
    }

    /// Observes every station's input at time `t_end` [s] (`input` [W/m], one per station) and
    /// integrates each from its previous observation (fixed steps: the offline estimate and
    /// the tests). The energies are weighted by `stations.weight`.
    pub fn advance(&mut self, wire: &Wire, stations: &Stations, t_end: f64, input: &[f64]) {
        for (j, &q) in input.iter().enumerate().take(self.temperature.len()) {
            self.observe(wire, stations, j, t_end, q);
        }
    }

    /// Observes the stations that are due at time `t` [s] (every one not yet observed at `t`
    /// when `all`), their input from `input(j)` = (absorbed power [W/m], a time [s] for which
    /// it stays zero for certain, 0 when not known), integrates each from its previous
    /// observation, and schedules its next observation by `control` (an unheated station's
    /// no earlier than its certain quiet time).
    pub fn update(
        &mut self,
        wire: &Wire,
        stations: &Stations,
        control: &StepControl,
        t: f64,
        all: bool,
        mut input: impl FnMut(usize) -> (f64, f64),
    ) {
        self.tolerance = control.tolerance;
        let n = self.temperature.len();
        let mut next = f64::INFINITY;
        for b in 0..self.block_due.len() {
            // A block none of whose stations is due is skipped whole (the hot stations, with
            // the short steps, sit together at the probe end).
            if !all && self.block_due[b] > t {
                next = next.min(self.block_due[b]);
                continue;
            }
            let mut block_next = f64::INFINITY;
            for j in b * DUE_BLOCK..((b + 1) * DUE_BLOCK).min(n) {
                if (all && self.seen[j] < t) || self.due[j] <= t {
                    let (q, quiet) = input(j);
                    let h = if q == 0.0 && self.last_input[j] == 0.0 {
                        // Still unheated (most looks: stations waiting for the air): what
                        // `observe` and `next_step` would do, without their work.
                        if t > self.seen[j] {
                            self.seen[j] = t;
                            self.observations += 1;
                            (self.slope[j], self.curvature[j]) = (f64::NAN, f64::NAN);
                        }
                        control.first.max(quiet)
                    } else {
                        self.observe(wire, stations, j, t, q);
                        let h = self.next_step(wire, control, j);
                        if q == 0.0 { h.max(quiet) } else { h }
                    };
                    self.due[j] = on_grid(t, h, control.first);
                }
                block_next = block_next.min(self.due[j]);
            }
            self.block_due[b] = block_next;
            next = next.min(block_next);
        }
        self.next_due = next;
    }

    /// The step after station `j`'s last observation: `first` without error control, after
    /// a start or a coast, or while unheated; else the error-controlled step of
    /// [`StepControl`], growing at most [`STEP_GROWTH`]× per step, at most `longest` and
    /// [`RADIATIVE_STEPS`] time constants.
    fn next_step(&self, wire: &Wire, control: &StepControl, j: usize) -> f64 {
        let (q2, h) = (self.curvature[j], self.span[j]);
        if self.last_input[j] == 0.0 || control.tolerance <= 0.0 || !q2.is_finite() || h <= 0.0 {
            return control.first;
        }
        // A growing input (the exponential tail of a pass as the station descends) curves
        // more, the step after, than its past slopes say: its curvature is taken as at least
        // that of the exponential it follows at its last rate λ, λ²q, grown by INPUT_GROWTH
        // within the coming step.
        let q1 = self.last_input[j];
        let q0 = q1 - self.slope[j] * h;
        let lambda = if q0 > 0.0 && q1 > q0 {
            (q1 / q0).ln() / h
        } else {
            0.0
        };
        let q2 = q2.abs().max(lambda * lambda * q1 * INPUT_GROWTH);
        // The scheme's own error on the radiative relaxation: for dT/dt = −(T − T_eq)/τ a
        // second-order step errs by about |dT/dt|·h³/(12τ²) (the rate from the last step).
        let tau = wire.time_constant(self.temperature[j].max(1.0));
        let error = h * h * h * (q2 / wire.heat_capacity + self.rate[j].abs() / (tau * tau)) / 12.0;
        // The factor 0.9 (tol/error)^⅓, at most STEP_GROWTH, rounded down to one of
        // STEP_FACTORS (no cube root: the factor needs no precision).
        let ratio = control.tolerance / error;
        let grow = STEP_FACTORS
            .iter()
            .find(|(_, threshold)| ratio >= *threshold)
            .map(|(f, _)| *f)
            .unwrap_or_else(|| 0.9 * ratio.cbrt());
        let next = (h * grow).min(control.longest).min(RADIATIVE_STEPS * tau);
        // And it grows at most INPUT_GROWTH× over the step at that rate, unless even so grown
        // its whole energy over the step (a bound of the linear ramp's error) is within the
        // tolerance.
        if lambda * next > INPUT_GROWTH.ln() {
            let grown = q1 * (lambda * next).exp();
            if grown * next > 2.0 * wire.heat_capacity * control.tolerance {
                return INPUT_GROWTH.ln() / lambda;
            }
        }
        next
    }

    /// Station `j`'s input observed at time `t` [s]: `q` [W/m]. Integrates its coast (if it
    /// was coasting) up to its previous observation, then a step from there to `t` with the
    /// input linear between the two observations; or, when both inputs are zero, lets it
    /// coast on.
    fn observe(&mut self, wire: &Wire, stations: &Stations, j: usize, t: f64, q1: f64) {
        let (q0, t0) = (self.last_input[j], self.seen[j]);
        let h = t - t0;
        if h <= 0.0 {
            return;
        }
        self.seen[j] = t;
        self.observations += 1;
        if q0 == 0.0 && q1 == 0.0 {
            (self.slope[j], self.curvature[j]) = (f64::NAN, f64::NAN);
            return;
        }
        self.coast(wire, stations, j, t0);
        let temp0 = self.temperature[j];
        let s = wire.step(temp0, q0, q1, h);
        let w = stations.weight[j];
        self.absorbed += w * s.absorbed;
        self.radiated += w * s.radiated;
        self.time_over_limit[j] += time_above(temp0, s.temperature, h, self.limit);
        self.rate[j] = (s.temperature - temp0) / h;
        self.temperature[j] = s.temperature;
        self.time[j] = t;
        self.steps += 1;
        let slope = (q1 - q0) / h;
        self.curvature[j] = if q0 > 0.0 && self.slope[j].is_finite() {
            2.0 * (slope - self.slope[j]) / (h + self.span[j])
        } else {
            f64::NAN
        };
        (self.slope[j], self.span[j]) = (if q0 > 0.0 { slope } else { f64::NAN }, h);
        match (q0 > 0.0, q1 > 0.0) {
            (false, true) => self.heated += 1,
            (true, false) => self.heated -= 1,
            _ => {}
        }
        self.last_input[j] = q1;
        self.station_peak[j] = self.station_peak[j].max(s.temperature);
        if s.temperature > self.peak.0 {
            self.peak = (s.temperature, j, t);
        }
    }

    /// Integrates station `j`'s coast (no input) from its time up to `until` [s] in substeps
    /// of at most [`COAST_STEP`] time constants (and, under a tolerance, the relaxation error
    /// of [`TetherTemperatures::next_step`] held at it); nothing for a station that is not
    /// behind.
    fn coast(&mut self, wire: &Wire, stations: &Stations, j: usize, until: f64) {
        let mut left = until - self.time[j];
        let w = stations.weight[j];
        while left > 0.0 {
            let t0 = self.temperature[j];
            let tau = wire.time_constant(t0.max(1.0));
            let mut h = COAST_STEP * tau;
            if self.tolerance > 0.0 {
                // The relaxation error |dT/dt|·h³/(12τ²) of `next_step` held at the tolerance.
                let rate = wire.radiated(t0).abs() / wire.heat_capacity;
                if rate > 0.0 {
                    h = h.min((12.0 * self.tolerance * tau * tau / rate).cbrt());
                }
            }
            let h = h.min(left);
            let s = wire.step(t0, 0.0, 0.0, h);
            self.absorbed += w * s.absorbed;
            self.radiated += w * s.radiated;
            self.time_over_limit[j] += time_above(t0, s.temperature, h, self.limit);
            self.temperature[j] = s.temperature;
            self.steps += 1;
            left -= h;
        }
        self.time[j] = self.time[j].max(until);
    }

    /// Brings every coasting station up to time `t` [s] (call before reading
    /// [`TetherTemperatures::temperature`] or the balance; a heated station stays at its last
    /// observation, which [`TetherTemperatures::update`] with `all` brings to `t`).
    pub fn settle(&mut self, wire: &Wire, stations: &Stations, t: f64) {
        for j in 0..self.temperature.len() {
            if self.last_input[j] == 0.0 {
                self.coast(wire, stations, j, t);
            }
        }
    }

    /// The length of tether whose stations' peak temperature exceeded `threshold` [K]: the sum
    /// of their trapezoid weights [m] (so it is resolved to the station spacing).
    pub(crate) fn length_above(&self, stations: &Stations, threshold: f64) -> f64 {
        self.station_peak
            .iter()
            .zip(&stations.weight)
            .filter(|(peak, _)| **peak > threshold)
            .map(|(_, w)| w)
            .sum()
    }

    /// [`TetherTemperatures::settle`] for the stations above the limit only: what the peak
    /// and the time over the limit need (a coast cools, so a station at or below the limit
    /// stays there and adds nothing to either); the others keep their coast's start.
    pub(crate) fn settle_over_limit(&mut self, wire: &Wire, stations: &Stations, t: f64) {
        for j in 0..self.temperature.len() {
            if self.last_input[j] == 0.0 && self.temperature[j] > self.limit {
                self.coast(wire, stations, j, t);
            }
        }
    }

    /// The heat stored since the start [J]: `Σ_j weight_j · m′c · (T_j − T_initial)`; after
    /// [`TetherTemperatures::settle`] it equals `absorbed − radiated` to rounding.
    pub fn stored(&self, wire: &Wire, stations: &Stations) -> f64 {
        self.temperature
            .iter()
            .zip(&stations.weight)
            .map(|(t, w)| w * wire.heat_capacity * (t - self.initial_temperature))
            .sum()
    }
}

/// Everything a heating observer needs of a scene, resolved once
/// ([`crate::scene::spec::TetherSpec::heating`]): the wire, its stations, the initial
/// temperature and the limit the time over limit counts above, and the probe's nose.
///
/// Per step an observer calls [`TetherHeating::inputs`] with the node states at the end of
/// the step and the atmosphere (density and wind-relative velocity at a point), then
/// [`TetherTemperatures::update`] with the inputs of the stations due; the probe's heat rate is
/// [`ProbeHeating::heat_rate`] at the probe node's density and relative speed.
#[derive(Debug, Clone, PartialEq)]
pub struct TetherHeating {
    /// The tether's per-length thermal constants. Its background temperature is the initial
    /// temperature: the sun and the planet's infrared outside the atmosphere are lumped into
    /// an effective background that keeps an unheated tether where it started
    /// (`docs/heating.md`).
    pub wire: Wire,
    /// The thermal stations.
    pub stations: Stations,
    /// Temperature of every station at t = 0 [K].
    pub initial_temperature: f64,
    /// The material's maximum service temperature [K] (time over limit, survival).
    pub max_temperature: f64,
    /// The probe's stagnation heating (`None` for a probe without frontal area or nose).
    pub probe: Option<ProbeHeating>,
}

impl TetherHeating {
    /// A fresh thermal state: every station at the initial temperature.
    pub fn temperatures(&self) -> TetherTemperatures {
        TetherTemperatures::new(
            self.stations.len(),
            self.initial_temperature,
            self.max_temperature,
        )
    }

    /// The absorbed aerodynamic (and solar) power of every station [W/m] into `q`, from the
    /// node positions `x` and velocities `v` ([`Stations::kinematics`] into `kin`) and
    /// `air(position, velocity) = (ρ, V_rel)`, the density and the wind-relative velocity of
    /// the scene's atmosphere there (ρ = 0 outside it).
    pub fn inputs(
        &self,
        x: &[V3],
        v: &[V3],
        kin: &mut [StationKinematics],
        q: &mut [f64],
        mut air: impl FnMut(&V3, &V3) -> (f64, V3),
    ) {
        self.stations.kinematics(x, v, kin);
        for (qj, k) in q.iter_mut().zip(kin.iter()) {
            let (rho, rel) = air(&k.position, &k.velocity);
            *qj = self.absorbed(&k.tangent, rho, &rel);
        }
    }

    /// The absorbed aerodynamic and solar power [W/m] at a station of unit direction
    /// `tangent` where the density is `rho` and the wind-relative velocity `rel` (as
    /// [`TetherHeating::inputs`] gives it).
    pub fn absorbed(&self, tangent: &V3, rho: f64, rel: &V3) -> f64 {
        self.wire.absorbed(rho, rel, tangent) + self.wire.solar_absorbed(tangent)
    }
}

/// The substep of a coasting station, in units of its radiative time constant at the substep's
/// start ([`Wire::time_constant`]).
const COAST_STEP: f64 = 1.0;

/// Time within a step of `h` seconds from T₀ to T₁ spent above `limit`, T linear in between.
fn time_above(t0: f64, t1: f64, h: f64, limit: f64) -> f64 {
    match (t0 > limit, t1 > limit) {
        (true, true) => h,
        (false, false) => 0.0,
        (true, false) => h * (t0 - limit) / (t0 - t1),
        (false, true) => h * (t1 - limit) / (t1 - t0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 mm Spectra 2000 wire, α = 1, radiating to `tb` K.
    fn spectra_wire(tb: f64) -> Wire {
        Wire {
            background_temperature: tb,
            ..Wire::new(&Material::spectra_2000(), 2e-3, 1.0)
        }
    }

    /// A steady flux drives a station to radiative equilibrium
    /// T = (q/(π d ε σ) + T_bg⁴)^¼, from below and from above, even at steps far beyond the
    /// time constant (L-stability).
    #[test]
    fn steady_flux_reaches_radiative_equilibrium() {
        let w = spectra_wire(150.0);
        let q = 40.0; // W/m: ~1000 K
        let te = (q / (std::f64::consts::PI * 2e-3 * 0.9 * STEFAN_BOLTZMANN) + 150.0f64.powi(4))
            .powf(0.25);
        assert!((w.equilibrium_temperature(q) / te - 1.0).abs() < 1e-14);
        for (t_start, h) in [(200.0, 0.5), (1500.0, 0.5), (200.0, 500.0), (1500.0, 5e4)] {
            let mut t = t_start;
            for _ in 0..2000 {
                t = w.step(t, q, q, h).temperature;
                assert!(t > 0.0);
            }
            assert!(
                (t / te - 1.0).abs() < 1e-6,
                "from {t_start} K, h = {h} s: {t} vs {te}"
            );
        }
    }

    /// Without radiation (ε → 0) the temperature rises as ∫q dt/(m′c): linearly for a
    /// constant flux, exactly for a flux linear over each step.
    #[test]
    fn without_radiation_temperature_rises_linearly() {
        let w = Wire {
            emissivity: 0.0,
            ..spectra_wire(0.0)
        };
        let (h, q0, q1) = (0.25, 3.0, 7.0);
        let mut t = 200.0;
        let mut time = 0.0f64;
        for i in 0..400 {
            // Input ramps from q0 to q1 over the run, linearly per step.
            let qa = q0 + (q1 - q0) * i as f64 / 400.0;
            let qb = q0 + (q1 - q0) * (i + 1) as f64 / 400.0;
            t = w.step(t, qa, qb, h).temperature;
            time += h;
        }
        let exact = 200.0 + 0.5 * (q0 + q1) * time / w.heat_capacity;
        assert!((t / exact - 1.0).abs() < 1e-13, "{t} vs {exact}");
        let constant = w.step(200.0, 5.0, 5.0, 10.0).temperature;
        let by_hand = 200.0 + 5.0 * 10.0 / w.heat_capacity;
        assert!((constant / by_hand - 1.0).abs() < 1e-15);
    }

    /// Radiation-only cooling to 0 K follows t(T) = m′c/(3 π d ε σ)·(T⁻³ − T₀⁻³), i.e.
    /// T(t) = (T₀⁻³ + 3 π d ε σ t/m′c)^(−⅓); the scheme is second order (error ratio ≈ 4 per
    /// halving) and within 1e-6 at a step of 1/400 of the initial time constant.
    #[test]
    fn radiative_cooling_matches_the_closed_form() {
        let w = spectra_wire(0.0);
        let t0: f64 = 1000.0;
        let a = w.radiative_coefficient();
        let span = 60.0; // s: from 1000 K to ~360 K
        let exact = (t0.powi(-3) + 3.0 * a * span / w.heat_capacity).powf(-1.0 / 3.0);
        let err = |n: usize| {
            let h = span / n as f64;
            let mut t = t0;
            for _ in 0..n {
                t = w.step(t, 0.0, 0.0, h).temperature;
            }
            (t - exact) / exact
        };
        let tau0 = w.time_constant(t0);
        let n_fine = (400.0 * span / tau0).ceil() as usize;
        let e = [err(n_fine / 4), err(n_fine / 2), err(n_fine)];
        eprintln!(
            "cooling: relative errors {e:?} at n = {} steps of {span} s",
            n_fine
        );
        assert!(e[2].abs() < 1e-6, "{e:?} (exact {exact} K)");
        for k in 0..2 {
            let ratio = e[k] / e[k + 1];
            assert!((3.5..4.5).contains(&ratio), "order: {e:?}");
        }
    }

    /// The whole run's balance absorbed − radiated = Σ weight·m′c·ΔT closes to 1e-9 relative
    /// over a pass-like input: a heating pulse on part of the stations, steps far beyond the
    /// time constant, and coasts in between.
    #[test]
    fn heat_balance_of_a_run_closes() {
        let w = Wire {
            solar: None,
            ..spectra_wire(3.0)
        };
        let st = Stations::new(180e3, 1000.0, 6);
        let mut temps = TetherTemperatures::new(st.len(), 200.0, 373.15);
        let mut q = vec![0.0; st.len()];
        let mut time: f64 = 0.0;
        for i in 0..20_000u32 {
            let h = if i % 5000 == 4999 { 400.0 } else { 0.05 };
            time += h;
            let pulse = (-((time - 150.0) / 60.0).powi(2)).exp();
            for (j, qj) in q.iter_mut().enumerate() {
                // Heated near the probe only, fading up the tether; nothing beyond 60 km.
                let s = st.distance_from_probe[j];
                *qj = if s < 60e3 {
                    50.0 * pulse * (-s / 10e3).exp()
                } else {
                    0.0
                };
            }
            temps.advance(&w, &st, time, &q);
        }
        temps.settle(&w, &st, time);
        let stored = temps.stored(&w, &st);
        let net = temps.absorbed - temps.radiated;
        let scale = temps.absorbed.max(temps.radiated);
        assert!(temps.absorbed > 0.0 && temps.radiated > 0.0);
        eprintln!(
            "balance: (stored - net)/scale = {:e}",
            (stored - net) / scale
        );
        assert!(
            ((stored - net) / scale).abs() <= 1e-9,
            "stored {stored} J, absorbed - radiated {net} J"
        );
        // The peak is where the heating is strongest: at the probe.
        assert_eq!(temps.peak.1, 0);
        assert!(temps.time_over_limit[0] > 0.0);
        assert_eq!(*temps.time_over_limit.last().unwrap(), 0.0);
    }

    /// The error-controlled steps ([`StepControl`], [`TetherTemperatures::update`]) against
    /// every-sample steps on a pass-like pulse whose amplitude falls by five decades along the
    /// tether, sampled every 0.5 s: every station's temperature, every 25 s, and the peak
    /// within the tolerance's order (0.05 K per step) with far fewer steps, the heat balance
    /// still closed, and stations outside the pulse never stepped.
    #[test]
    fn controlled_steps_follow_every_sample_steps() {
        let w = spectra_wire(200.0);
        let st = Stations::new(180e3, 1000.0, 6);
        let n = st.len();
        let power = |j: usize, t: f64| {
            let s = st.distance_from_probe[j];
            if s > 150e3 {
                return 0.0;
            }
            let pulse = (-((t - 600.0) / (120.0 + s / 1e3)).powi(2)).exp();
            300.0 * pulse * (-s / 13e3).exp()
        };
        // The run, and every station's temperature every 25 s (each brought to that time on
        // a copy, as the time series does).
        let run = |control: &StepControl| {
            let mut temps = TetherTemperatures::new(n, 200.0, 373.15);
            let mut seen = Vec::new();
            let mut t = 0.0;
            for i in 1..=3000 {
                t = 0.5 * i as f64;
                if temps.is_due(t) {
                    temps.update(&w, &st, control, t, false, |j| (power(j, t), 0.0));
                }
                if i % 50 == 0 {
                    let mut now = temps.clone();
                    now.update(&w, &st, control, t, true, |j| (power(j, t), 0.0));
                    now.settle(&w, &st, t);
                    seen.push(now.temperature);
                }
            }
            temps.update(&w, &st, control, t, true, |j| (power(j, t), 0.0));
            temps.settle(&w, &st, t);
            (temps, seen)
        };
        let (fine, fine_seen) = run(&StepControl::fixed(0.5));
        let control = StepControl {
            first: 2.0,
            longest: 120.0,
            tolerance: 0.05,
        };
        let worst_against_fine = |seen: &[Vec<f64>]| {
            fine_seen
                .iter()
                .flatten()
                .zip(seen.iter().flatten())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (ctl, ctl_seen) = run(&control);
        let worst = worst_against_fine(&ctl_seen);
        let (tight, tight_seen) = run(&StepControl {
            tolerance: 0.01,
            ..control
        });
        let tight_worst = worst_against_fine(&tight_seen);
        // Measured: 0.23 K at 0.05 K per step, 0.073 K at 0.01 (the tolerance is per step;
        // the time series' worst error is that of the hottest, fastest-changing station).
        assert!(worst < 0.5, "worst difference {worst} K");
        assert!(tight_worst < 0.15, "worst difference {tight_worst} K");
        assert!(tight_worst < worst, "{tight_worst} against {worst}");
        assert!(tight.steps > ctl.steps);
        assert!(fine.peak.0 > 800.0, "a real pulse: {:?}", fine.peak);
        assert!(
            (ctl.peak.0 - fine.peak.0).abs() < 0.1,
            "{:?} {:?}",
            ctl.peak,
            fine.peak
        );
        assert!(
            5 * ctl.steps < fine.steps,
            "steps {} against {}",
            ctl.steps,
            fine.steps
        );
        let balance = (ctl.stored(&w, &st) - (ctl.absorbed - ctl.radiated)) / ctl.absorbed;
        assert!(balance.abs() < 1e-9, "{balance:e}");
        // Beyond 150 km the input is zero: those stations coast throughout, never stepped.
        let quiet = st
            .distance_from_probe
            .iter()
            .filter(|s| **s > 150e3)
            .count();
        assert!(quiet > 0 && ctl.temperature[n - 1] == 200.0);
    }

    /// The free-molecular absorbed power α·½ρ|V|³·d·|sin θ| by hand: full across the wind,
    /// none along it, √½ at 45°; below Kn = 10 the bridge keeps it (the capped continuum
    /// value of a 2 mm wire is α itself down to 80 km in the paper's atmosphere).
    #[test]
    fn free_molecular_flux_on_the_projected_width() {
        let w = spectra_wire(0.0);
        let (rho, speed) = (1e-6, 4800.0);
        let across = V3::new(speed, 0.0, 0.0);
        let t = V3::new(0.0, 0.0, 1.0);
        let by_hand = 0.5 * rho * speed.powi(3) * 2e-3;
        assert!((w.free_molecular(rho, &across, &t) / by_hand - 1.0).abs() < 1e-14);
        assert_eq!(w.free_molecular(rho, &V3::new(0.0, 0.0, speed), &t), 0.0);
        let oblique = V3::new(speed, 0.0, speed) * std::f64::consts::FRAC_1_SQRT_2;
        let got = w.free_molecular(rho, &oblique, &t);
        assert!((got / (by_hand * std::f64::consts::FRAC_1_SQRT_2) - 1.0).abs() < 1e-12);
        let rho80 = 0.020 * (-80e3f64 / 11.1e3).exp();
        let fm = w.free_molecular(rho80, &across, &t);
        assert!((w.absorbed(rho80, &across, &t) / fm - 1.0).abs() < 1e-14);
        assert_eq!(w.absorbed(0.0, &across, &t), 0.0);
    }

    /// The bridge: 0 at Kn ≤ 1e-3, ½ at Kn = 0.1, 1 at Kn ≥ 10, monotone; the probe's heat
    /// rate is Sutton–Graves in the continuum and α·½ρV³ in free-molecular flow, never above
    /// the latter.
    #[test]
    fn bridge_and_probe_heating_limits() {
        assert_eq!(free_molecular_fraction(1e-4), 0.0);
        assert_eq!(free_molecular_fraction(10.0), 1.0);
        assert!((free_molecular_fraction(0.1) - 0.5).abs() < 1e-15);
        let mut last = 0.0;
        for i in 0..=400 {
            let f = free_molecular_fraction(10f64.powf(-3.0 + 4.0 * i as f64 / 400.0));
            assert!(f >= last - 1e-15, "not monotone at {i}");
            last = f;
        }
        let p = ProbeHeating {
            nose_radius: ProbeHeating::sphere_radius(1.0),
            accommodation: 1.0,
        };
        assert!((p.nose_radius - (1.0 / std::f64::consts::PI).sqrt()).abs() < 1e-15);
        let v: f64 = 4800.0;
        // Continuum: λ = 5e-8/ρ, Kn(2R_n) < 1e-3 at ρ > 5e-5.
        let rho = 1e-4;
        assert!(knudsen(rho, 2.0 * p.nose_radius) < 1e-3);
        let sg = SUTTON_GRAVES_MARS * (rho / p.nose_radius).sqrt() * v.powi(3);
        assert!((p.heat_rate(rho, v) / sg - 1.0).abs() < 1e-14);
        // Free-molecular: Kn > 10 at ρ < 4.6e-9.
        let rho = 1e-9;
        assert!(knudsen(rho, 2.0 * p.nose_radius) > 10.0);
        let fm = 0.5 * rho * v.powi(3);
        assert!((p.heat_rate(rho, v) / fm - 1.0).abs() < 1e-14);
        for i in 0..100 {
            let rho = 10f64.powf(-10.0 + 7.0 * i as f64 / 100.0);
            assert!(p.heat_rate(rho, v) <= free_molecular_flux(1.0, rho, v) * (1.0 + 1e-15));
        }
        assert_eq!(p.heat_rate(0.0, v), 0.0);
        assert_eq!(dynamic_pressure(2e-5, 100.0), 0.1);
    }

    /// Stations: as many as the spacing asks for whatever the segments, weights summing to the
    /// length, the ends on the end nodes, and a linear field along a straight stretched chain
    /// reproduced exactly.
    #[test]
    fn stations_interpolate_the_nodes() {
        let (length, spacing) = (180e3, 7000.0);
        for segments in [1usize, 6, 7, 96] {
            let st = Stations::new(length, spacing, segments);
            assert_eq!(st.len(), 27, "{segments} segments");
            let total: f64 = st.weight.iter().sum();
            assert!((total / length - 1.0).abs() < 1e-14);
            // A straight chain stretched by 1 %, orbiter (node 0) at the top, spinning so that
            // the velocity is linear in the position.
            let stretch = 1.01;
            let base = V3::new(3.6e6, 1.0e5, -2.0e4);
            let up = V3::new(0.6, 0.0, 0.8);
            let x: Vec<V3> = (0..=segments)
                .map(|i| base - up * (stretch * length * i as f64 / segments as f64))
                .collect();
            let omega = V3::new(0.0, 1e-3, 0.0);
            let v: Vec<V3> = x.iter().map(|x| omega.cross(x)).collect();
            let mut k = vec![StationKinematics::default(); st.len()];
            st.kinematics(&x, &v, &mut k);
            assert_eq!(k[0].position, x[segments]);
            assert!((k[st.len() - 1].position - x[0]).norm() < 1e-6);
            for (j, kj) in k.iter().enumerate() {
                let want = x[segments] + up * (stretch * st.distance_from_probe[j]);
                assert!(
                    (kj.position - want).norm() < 1e-6,
                    "{segments}: station {j}"
                );
                assert!((kj.velocity - omega.cross(&want)).norm() < 1e-9);
                assert!((kj.tangent - up).norm() < 1e-12);
            }
        }
    }

    /// A very stiff step (h ≫ time constant) stays positive and lands on equilibrium; a huge
    /// cooling step stays positive.
    #[test]
    fn stiff_steps_stay_positive() {
        let w = spectra_wire(0.0);
        let te = w.equilibrium_temperature(100.0);
        let s = w.step(200.0, 100.0, 100.0, 1e6);
        assert!(
            (s.temperature / te - 1.0).abs() < 1e-3,
            "{} vs {te}",
            s.temperature
        );
        let s = w.step(2000.0, 0.0, 0.0, 1e7);
        assert!(s.temperature > 0.0 && s.temperature < 2000.0);
        let bal = w.heat_capacity * (s.temperature - 2000.0) - (s.absorbed - s.radiated);
        assert!(bal.abs() <= 1e-12 * s.radiated);
    }
}
