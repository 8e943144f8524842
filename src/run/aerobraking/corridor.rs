//! Corridor control at apoapse (issue 31, item 2): which periapse the next pass should fly, and
//! the impulsive manoeuvre that puts it there.
//!
//! **Predictor.** The corridor quantity q of a pass (less `offset`: the start temperature for
//! the tether temperature, so that the model describes its rise) is taken log-linear in a
//! control altitude x of the pass, `ln(q − offset) = c − s·x`, as an exponential atmosphere
//! makes every rate ∝ ρ(x) ∝ exp(−x/H). x is ([`Predictor`]) the centre of mass's osculating
//! periapse altitude, or the tether's (the probe's) lowest altitude. The slope s starts at
//! `1/H(x)` (H the atmosphere's local scale height: the heat load of a pass much shorter than
//! the tether's thermal time constant, the probe's heat rate and pressure and the drag strain
//! all ∝ ρ) and is replaced by the secant of the last two passes once their x differ by more
//! than [`SECANT_MIN_DH`] and it lies within ½–2 × 1/H (a secant beyond is the attitude's
//! scatter, not the atmosphere's). The next pass's x is the one the line predicts at the
//! band's geometric middle √(low·high), at most [`MAX_STEP_SCALE_HEIGHTS`] scale heights from
//! the last pass's: x*. The manoeuvre then moves the centre of mass's periapse by
//! `x* − x_pred`, x_pred the coming pass's x without a manoeuvre: the periapse itself
//! (`periapse`), or the probe's lowest altitude on a copy of the state flown to the periapse
//! without air (`look-ahead`), which sees the tether's attitude there. `shooting` (the
//! default) starts from the look-ahead's manoeuvre and corrects it by trial flights of the
//! coming pass itself (`crate::run::aerobraking`'s `shoot`, the secant of `ln(q − offset)` in
//! Δv).
//!
//! **Limits.** With `periapse` the probe's altitude at periapse also depends on the tether's
//! attitude there, which a hanging, librating or tumbling tether does not repeat from pass to
//! pass; `look-ahead` takes the attitude of the unmanoeuvred coast (a few m/s of Δv shift the
//! periapse time by seconds) and ignores what the air does to it before the lowest point;
//! `shooting` knows both but not the coming pass's density dispersion. A
//! pass that measured nothing (no air reached, q ≤ offset) walks x in by `walk_in_step_m`;
//! every corridor manoeuvre is capped at `max_delta_v_m_per_s`.

use super::spec::{CorridorQuantity, CorridorSpec, Predictor};
use crate::V3;
use crate::orbit::apsides;

/// Smallest periapse change between two passes whose secant replaces the predictor's slope [m].
pub(crate) const SECANT_MIN_DH: f64 = 100.0;

/// Largest change of the control altitude from one pass to the next, in local scale heights.
pub(crate) const MAX_STEP_SCALE_HEIGHTS: f64 = 1.0;

/// The corridor controller of one run.
#[derive(Debug, Clone)]
pub(crate) struct Controller {
    spec: CorridorSpec,
    /// Subtracted from the measured quantity before its logarithm.
    offset: f64,
    /// Current slope s of `ln(q − offset)` against −h_p [1/m] (NaN: not yet seeded).
    slope: f64,
    /// The slope the predictor starts from [1/m] (NaN: not yet seeded).
    seed_slope: f64,
    /// The last measured pass: (periapse altitude [m], ln(q − offset)).
    last: Option<(f64, f64)>,
}

impl Controller {
    /// A controller for `spec`; `initial_temperature` is the tether's start temperature [K]
    /// (the offset of the temperature quantity).
    pub fn new(spec: &CorridorSpec, initial_temperature: f64) -> Self {
        let offset = match spec.quantity {
            CorridorQuantity::PeakTetherTemperatureK => initial_temperature,
            _ => 0.0,
        };
        Controller {
            spec: spec.clone(),
            offset,
            slope: f64::NAN,
            seed_slope: f64::NAN,
            last: None,
        }
    }

    /// Whether a pass's value `q` lies inside the band.
    pub fn inside(&self, q: f64) -> bool {
        q >= self.spec.low && q <= self.spec.high
    }

    /// The quantity's value of a pass (NaN where it was not measured).
    pub fn quantity(&self) -> CorridorQuantity {
        self.spec.quantity
    }

    /// The predictor's control altitude.
    pub fn predictor(&self) -> Predictor {
        self.spec.predictor
    }

    /// The control altitude x* the next pass should fly at [m], from the last pass: its control
    /// altitude `h_p` [m], its measured quantity `q` and the atmosphere's inverse scale height
    /// there `inv_h` [1/m].
    pub fn next_periapse(&mut self, h_p: f64, q: f64, inv_h: f64) -> f64 {
        let excess = q - self.offset;
        if !(excess > 0.0 && excess.is_finite()) {
            return h_p - self.spec.walk_in_step_m;
        }
        if self.seed_slope.is_nan() {
            self.seed_slope = inv_h;
            self.slope = self.seed_slope;
        }
        let y = excess.ln();
        if let Some((h0, y0)) = self.last
            && (h_p - h0).abs() > SECANT_MIN_DH
        {
            let secant = -(y - y0) / (h_p - h0);
            if secant >= 0.5 * self.seed_slope && secant <= 2.0 * self.seed_slope {
                self.slope = secant;
            }
        }
        self.last = Some((h_p, y));
        let middle = (self.spec.low * self.spec.high).sqrt() - self.offset;
        if middle.is_nan() || middle <= 0.0 {
            // A band at or below the start temperature: as high as the walk-in allows.
            return h_p + self.spec.walk_in_step_m;
        }
        let most = MAX_STEP_SCALE_HEIGHTS / self.seed_slope;
        h_p + ((y - middle.ln()) / self.slope).clamp(-most, most)
    }

    /// The band's lower end.
    pub fn low(&self) -> f64 {
        self.spec.low
    }

    /// The band's upper end.
    pub fn high(&self) -> f64 {
        self.spec.high
    }

    /// The Δv cap of a corridor manoeuvre [m/s].
    pub fn max_delta_v(&self) -> f64 {
        self.spec.max_delta_v_m_per_s
    }

    /// `ln(q − offset)` of a pass's value q: the predictor's variable (NaN when q is at or
    /// below the offset or not measured: no air reached).
    pub fn log_excess(&self, q: f64) -> f64 {
        let excess = q - self.offset;
        if excess > 0.0 && excess.is_finite() {
            excess.ln()
        } else {
            f64::NAN
        }
    }

    /// `ln(√(low·high) − offset)`: where the predictor aims (NaN for a band at or below the
    /// offset).
    pub fn log_target(&self) -> f64 {
        self.log_excess((self.spec.low * self.spec.high).sqrt())
    }

    /// The slope the predictor started from, `1/H` at the first pass's control altitude [1/m]
    /// (NaN before the first pass was measured).
    pub fn seed_slope(&self) -> f64 {
        self.seed_slope
    }

    /// How far one walk-in manoeuvre lowers the periapse [m].
    pub fn walk_in_step(&self) -> f64 {
        self.spec.walk_in_step_m
    }
}

/// The signed Δv [m/s] along the velocity `v` at position `r` (μ = `gm`) that gives the
/// osculating orbit the periapse radius `r_p_target`, within ±`cap` (and within half the
/// speed, where the periapse radius does not decrease with the speed): bisection on the
/// periapse radius after the burn (vis-viva through [`apsides`]). The bound is returned when
/// the target lies beyond it.
pub(crate) fn delta_v_for_periapse(gm: f64, r: &V3, v: &V3, r_p_target: f64, cap: f64) -> f64 {
    let speed = v.norm();
    let cap = cap.min(0.5 * speed);
    let dir = v / speed;
    let periapse = |dv: f64| apsides(gm, r, &(v + dv * dir)).periapse_radius;
    let (mut lo, mut hi) = (-cap, cap);
    if periapse(lo) >= r_p_target {
        return lo;
    }
    if periapse(hi) <= r_p_target {
        return hi;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if periapse(mid) < r_p_target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MU: f64 = 4.282837e13;

    fn band(q: CorridorQuantity, low: f64, high: f64) -> CorridorSpec {
        CorridorSpec {
            quantity: q,
            low,
            high,
            max_delta_v_m_per_s: 5.0,
            walk_in_step_m: 5e3,
            predictor: Predictor::Periapse,
        }
    }

    #[test]
    fn an_exponential_quantity_is_centred_in_two_passes() {
        // q = 1e4 exp(−(h − 100 km)/10 km) with the seed slope 1/(8 km) off by 25 %: the first
        // prediction misses, the secant of the two passes is exact and the second lands on √(low·high).
        let q = |h: f64| 1e4 * (-(h - 1e5) / 1e4).exp();
        let mut c = Controller::new(&band(CorridorQuantity::PeakStrainPass, 2e3, 8e3), 200.0);
        let h1 = 1.1e5;
        let h2 = c.next_periapse(h1, q(h1), 1.0 / 8e3);
        assert!(
            (q(h2) - 4e3).abs() > 10.0,
            "first guess should miss: {}",
            q(h2)
        );
        let h3 = c.next_periapse(h2, q(h2), 1.0 / 8e3);
        assert!((q(h3) - 4e3).abs() < 1e-6 * 4e3, "{}", q(h3));
    }

    #[test]
    fn a_pass_that_measures_nothing_walks_in() {
        let mut c = Controller::new(
            &band(CorridorQuantity::PeakTetherTemperatureK, 300.0, 400.0),
            200.0,
        );
        assert_eq!(c.next_periapse(1.5e5, 200.0, 1e-4), 1.45e5);
        assert_eq!(c.next_periapse(1.45e5, f64::NAN, 1e-4), 1.40e5);
    }

    #[test]
    fn the_burn_gives_the_periapse_vis_viva_predicts() {
        // At apoapse of r_a = 13.4e6, r_p = 3.6e6 m: v_a = sqrt(2μ r_p/(r_a (r_a + r_p))).
        let (ra, rp) = (13.4e6, 3.6e6);
        let va = (2.0 * MU * rp / (ra * (ra + rp))).sqrt();
        let r = V3::new(ra, 0.0, 0.0);
        let v = V3::new(0.0, va, 0.0);
        // Lower the periapse by 10 km: the closed form at apoapse gives the new speed.
        let target = rp - 1e4;
        let va_new = (2.0 * MU * target / (ra * (ra + target))).sqrt();
        let dv = delta_v_for_periapse(MU, &r, &v, target, 5.0);
        assert!((dv - (va_new - va)).abs() < 1e-9, "{dv} vs {}", va_new - va);
        // Beyond the cap: the cap.
        assert_eq!(delta_v_for_periapse(MU, &r, &v, rp - 1e6, 5.0), -5.0);
    }
}
