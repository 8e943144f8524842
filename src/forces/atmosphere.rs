//! The atmosphere's density over the oblate surface: the paper's exponential (Eq. 14–15,
//! NUMERICS §6) or a tabulated profile ([`table`]), optionally times a random perturbation
//! field ([`perturbation`]); `docs/atmosphere.md`.
//!
//! Exponential: `ρ = s·ρ_ref·exp((H_r − h)/H)` with `h = |x| − R_pl(φ)` the height above the
//! ellipsoid along the radius and `s` a density scale factor (1 nominal; a Monte-Carlo knob).
//! Above the atmosphere limit the density is zero and no density is evaluated: a cheap radius
//! test (`|x| − R_eq ≥ limit` implies `h ≥ limit`) skips nodes far from the planet without a
//! square root.

pub mod perturbation;
pub mod table;

use crate::V3;
use crate::planet::Planet;
use perturbation::Perturbation;
use table::Table;

/// Exponential density model.
#[derive(Debug, Clone, Copy)]
pub struct Exponential {
    /// `s·ρ_ref·exp(H_r/H)`, the density extrapolated to h = 0 [kg/m³].
    rho0: f64,
    /// 1/H [1/m].
    inv_scale_height: f64,
    /// Atmosphere limit altitude [m].
    pub limit_altitude: f64,
    /// `(R_eq + limit)²`: beyond this squared radius no node can be inside.
    outer_radius2: f64,
}

impl Exponential {
    /// From Eq. 14's constants: ρ_ref [kg/m³], H_r [m], H [m], the limit [m] and a scale factor.
    pub fn new(
        planet: &Planet,
        reference_density: f64,
        reference_height: f64,
        scale_height: f64,
        limit_altitude: f64,
        density_scale: f64,
    ) -> Self {
        let outer = planet.equatorial_radius.max(planet.polar_radius) + limit_altitude;
        Exponential {
            rho0: density_scale * reference_density * (reference_height / scale_height).exp(),
            inv_scale_height: 1.0 / scale_height,
            limit_altitude,
            outer_radius2: outer * outer,
        }
    }

    /// Whether `x` may be inside the atmosphere (a necessary condition, no square root).
    #[inline]
    pub fn may_be_inside(&self, x: &V3) -> bool {
        x.norm_squared() < self.outer_radius2
    }

    /// 1/H [1/m].
    #[inline]
    pub(crate) fn inv_scale_height(&self) -> f64 {
        self.inv_scale_height
    }

    /// Density at altitude `h` (Eq. 14) [kg/m³]; zero at or above the limit.
    #[inline]
    pub fn density(&self, h: f64) -> f64 {
        if h < self.limit_altitude {
            self.rho0 * (-h * self.inv_scale_height).exp()
        } else {
            0.0
        }
    }
}

/// The density profile `ρ(h)` of an [`Atmosphere`].
#[derive(Debug, Clone)]
pub enum Profile {
    /// The paper's exponential (Eq. 14).
    Exponential(Exponential),
    /// A tabulated profile, log-linear between its nodes.
    Table(Table),
}

/// The atmosphere a drag model reads: a profile, its limit altitude and an optional
/// perturbation field, `ρ(x) = ρ_profile(h(x))·f(x)` below the limit, 0 at or above it.
///
/// With the exponential profile and no perturbation, [`Atmosphere::density`] performs exactly
/// the floating-point operations of [`Exponential::density`] (the engine's results before
/// issue 32 are bit-identical).
#[derive(Debug, Clone)]
pub struct Atmosphere {
    /// The profile.
    pub profile: Profile,
    /// The density perturbation field, `None` for the unperturbed profile.
    pub perturbation: Option<Perturbation>,
    /// Atmosphere limit altitude [m].
    pub limit_altitude: f64,
    /// `(R_eq + limit)²`: beyond this squared radius no node can be inside.
    outer_radius2: f64,
}

impl Atmosphere {
    /// The atmosphere of `profile` up to `limit_altitude` [m] over `planet`.
    pub fn new(
        planet: &Planet,
        profile: Profile,
        perturbation: Option<Perturbation>,
        limit_altitude: f64,
    ) -> Self {
        let outer = planet.equatorial_radius.max(planet.polar_radius) + limit_altitude;
        Atmosphere {
            profile,
            perturbation,
            limit_altitude,
            outer_radius2: outer * outer,
        }
    }

    /// The paper's exponential alone (no perturbation), with its own limit.
    pub fn exponential(planet: &Planet, e: Exponential) -> Self {
        Self::new(planet, Profile::Exponential(e), None, e.limit_altitude)
    }

    /// The same atmosphere with every density times `factor` (> 0): a pass's density
    /// dispersion (`aerobraking.pass_density_sigma`, [`crate::run::aerobraking`]). The scale
    /// heights, the limit and the perturbation field are unchanged.
    pub(crate) fn scaled(&self, factor: f64) -> Self {
        let mut out = self.clone();
        match &mut out.profile {
            Profile::Exponential(e) => e.rho0 *= factor,
            Profile::Table(t) => t.scale(factor),
        }
        out
    }

    /// Whether `x` may be inside the atmosphere (a necessary condition, no square root).
    #[inline]
    pub fn may_be_inside(&self, x: &V3) -> bool {
        x.norm_squared() < self.outer_radius2
    }

    /// The radius of the sphere outside which nothing is in the atmosphere [m] (the larger
    /// radius of the planet plus the limit altitude; [`Atmosphere::may_be_inside`]).
    #[inline]
    pub(crate) fn outer_radius(&self) -> f64 {
        self.outer_radius2.sqrt()
    }

    /// A lower bound of the distance from the straight segment `a`–`b` to the atmosphere [m]:
    /// positive only when no point of it can be inside. Along the segment `|p(s)|²` is a
    /// convex quadratic in the arc length with curvature 2, so its least value is at least
    /// `min(|a|², |b|²) − |a − b|²/4`; the bound is that radius less the outer radius of
    /// [`Atmosphere::may_be_inside`].
    #[inline]
    pub(crate) fn segment_clearance(&self, a: &V3, b: &V3) -> f64 {
        let r2 = a.norm_squared().min(b.norm_squared()) - 0.25 * (a - b).norm_squared();
        if r2 <= self.outer_radius2 {
            return 0.0;
        }
        r2.sqrt() - self.outer_radius()
    }

    /// Density at altitude `h` of the node at position `x` [kg/m³]; zero at or above the
    /// limit. `x` feeds the perturbation field only.
    #[inline]
    pub fn density(&self, h: f64, x: &V3) -> f64 {
        let rho = match &self.profile {
            Profile::Exponential(e) => e.density(h),
            Profile::Table(t) => {
                if h < self.limit_altitude {
                    t.density(h)
                } else {
                    0.0
                }
            }
        };
        match &self.perturbation {
            None => rho,
            Some(p) => rho * p.factor(x),
        }
    }

    /// The profile's `−d ln ρ/dh` at the node at `x` [1/m] (the exponential's 1/H; the table's
    /// local value). The perturbation's gradient is left out: it serves the implicit mode's
    /// Newton tangent, where it changes how fast the iteration converges, not to what.
    #[inline]
    pub(crate) fn inv_scale_height_at(&self, planet: &Planet, x: &V3) -> f64 {
        match &self.profile {
            Profile::Exponential(e) => e.inv_scale_height(),
            Profile::Table(t) => t.inv_scale_height(planet.altitude(x)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mars_density_at_100_km() {
        let p = Planet::mars();
        let a = Exponential::new(&p, 0.020, 0.0, 11_100.0, 300e3, 1.0);
        // NUMERICS §6: 2.4e-6 kg/m³ at 100 km.
        let rho = a.density(100e3);
        assert!((rho / 2.4e-6 - 1.0).abs() < 0.02, "{rho}");
        assert_eq!(a.density(300e3), 0.0);
    }
}
