//! Observers: cheap per-step measurements that become a run's summary row.
//!
//! - strain ([`StrainObserver`]): peak Green strain (NUMERICS §4) per element, located between
//!   steps by the parabola through the last three samples (step samples read low), over the
//!   whole run and over the atmospheric pass; slack events (ε > 0 → ε ≤ 0, an unstretched
//!   element at t = 0 counting as taut) and the time during which any element is slack; the
//!   longest run of consecutive steps in which one element flipped between slack and taut at
//!   every step (period-2 slack chatter: the signature of an axial mode beyond the step's
//!   stability limit that the tension-only law saturates, NUMERICS §2);
//! - [`TimeSeries`]: optional samples every k-th step (time, strains, node states);
//! - the energy, angular momentum and orbit measurements live in [`crate::run`], which calls the
//!   stepper's energy functions only every `energy_every` steps, or never when that is 0.

use crate::V3;

/// Peak strain and slack bookkeeping over a run.
#[derive(Debug, Clone)]
pub struct StrainObserver {
    prev2: Vec<f64>,
    prev1: Vec<f64>,
    taut: Vec<bool>,
    /// Consecutive steps, up to now, in which each element flipped slack ↔ taut.
    flips: Vec<u32>,
    samples: u64,
    /// Whole-run peak strain of each element (sample or parabola vertex).
    pub element_peaks: Vec<f64>,
    /// Whole-run peak.
    pub peak: Peak,
    /// Peak while in the atmospheric pass window.
    pub peak_pass: Peak,
    /// Slack events over the run.
    pub slack_events: u64,
    /// Slack events inside the pass window.
    pub slack_events_pass: u64,
    /// Time during which at least one element is slack [s].
    pub slack_time: f64,
    /// Longest run of consecutive steps in which one element flipped slack ↔ taut at every
    /// step (a resolved mode, period ≥ 2π/Ω_s ≈ 3 steps, breaks such a run within a few steps).
    pub flip_run_max: u64,
    /// Element of [`StrainObserver::flip_run_max`] (−1 when no element ever flipped).
    pub flip_run_element: i64,
}

/// A located strain maximum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Green strain.
    pub value: f64,
    /// Element index (0 at the orbiter).
    pub element: i64,
    /// Time [s].
    pub time: f64,
}

impl Peak {
    fn none() -> Self {
        Peak {
            value: f64::NAN,
            element: -1,
            time: f64::NAN,
        }
    }

    fn offer(&mut self, value: f64, element: usize, time: f64) {
        // Also taken when no peak is recorded yet (NaN).
        if self.value.is_nan() || value > self.value {
            *self = Peak {
                value,
                element: element as i64,
                time,
            };
        }
    }
}

impl StrainObserver {
    /// Starts observing with the strains at t = 0.
    pub fn new(strain0: &[f64]) -> Self {
        let mut peak = Peak::none();
        for (e, s) in strain0.iter().enumerate() {
            peak.offer(*s, e, 0.0);
        }
        StrainObserver {
            prev2: strain0.to_vec(),
            prev1: strain0.to_vec(),
            // Unstretched at t = 0 counts as taut; only a compressed start is slack.
            taut: strain0.iter().map(|s| *s >= 0.0).collect(),
            flips: vec![0; strain0.len()],
            samples: 1,
            element_peaks: strain0.to_vec(),
            peak,
            peak_pass: Peak::none(),
            slack_events: 0,
            slack_events_pass: 0,
            slack_time: 0.0,
            flip_run_max: 0,
            flip_run_element: -1,
        }
    }

    /// Records the strains at time `t` after a step of `dt`; `pass_prev` and `pass_now` tell
    /// whether the previous and the current sample lie in the atmospheric pass window.
    pub fn observe(&mut self, t: f64, dt: f64, strain: &[f64], pass_prev: bool, pass_now: bool) {
        let mut any_slack = false;
        let enough = self.samples >= 2;
        for (e, &s) in strain.iter().enumerate() {
            let (p2, p1) = (self.prev2[e], self.prev1[e]);
            if enough && p1 >= p2 && p1 >= s {
                // Vertex of the parabola through (−dt, p2), (0, p1), (dt, s).
                let curv = p2 - 2.0 * p1 + s;
                let (value, tau) = if curv < 0.0 {
                    let d = p2 - s;
                    (p1 - d * d / (8.0 * curv), 0.5 * dt * d / curv)
                } else {
                    (p1, 0.0)
                };
                let tp = t - dt + tau;
                self.peak.offer(value, e, tp);
                self.element_peaks[e] = self.element_peaks[e].max(value);
                if pass_prev {
                    self.peak_pass.offer(value, e, tp);
                }
            }
            self.peak.offer(s, e, t);
            self.element_peaks[e] = self.element_peaks[e].max(s);
            if pass_now {
                self.peak_pass.offer(s, e, t);
            }
            let taut = s > 0.0;
            if self.taut[e] && !taut {
                self.slack_events += 1;
                if pass_now {
                    self.slack_events_pass += 1;
                }
            }
            if self.taut[e] != taut {
                let run = self.flips[e] + 1;
                self.flips[e] = run;
                if run as u64 > self.flip_run_max {
                    self.flip_run_max = run as u64;
                    self.flip_run_element = e as i64;
                }
            } else {
                self.flips[e] = 0;
            }
            self.taut[e] = taut;
            any_slack |= !taut;
            self.prev2[e] = p1;
            self.prev1[e] = s;
        }
        if any_slack {
            self.slack_time += dt;
        }
        self.samples += 1;
    }
}

/// Time series of one run, sampled every k-th step.
#[derive(Debug, Clone, Default)]
pub struct TimeSeries {
    /// Number of elements.
    pub elements: usize,
    /// Step index of each sample.
    pub steps: Vec<u64>,
    /// Time of each sample [s].
    pub time: Vec<f64>,
    /// Strains, `elements` per sample.
    pub strain: Vec<f64>,
    /// Node positions, `elements + 1` per sample [m].
    pub position: Vec<V3>,
    /// Node velocities, `elements + 1` per sample [m/s].
    pub velocity: Vec<V3>,
}

impl TimeSeries {
    /// Appends one sample.
    pub fn push(&mut self, step: u64, t: f64, strain: &[f64], x: &[V3], v: &[V3]) {
        self.elements = strain.len();
        self.steps.push(step);
        self.time.push(t);
        self.strain.extend_from_slice(strain);
        self.position.extend_from_slice(x);
        self.velocity.extend_from_slice(v);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_locates_peak_between_samples() {
        // ε(t) = 0.01 − (t − 0.3)², sampled at integer steps around the peak.
        let f = |t: f64| 0.01 - (t - 0.3) * (t - 0.3) * 1e-3;
        let mut o = StrainObserver::new(&[f(-2.0)]);
        for k in -1..=3 {
            let t = k as f64;
            o.observe(t, 1.0, &[f(t)], false, false);
        }
        assert!((o.peak.value - 0.01).abs() < 1e-15);
        assert!((o.peak.time - 0.3).abs() < 1e-12);
    }

    #[test]
    fn slack_events_count_transitions() {
        let mut o = StrainObserver::new(&[0.0]);
        for (k, s) in [-1e-3, 1e-3, 2e-3, -1e-4, -2e-4, 0.0, 1e-5]
            .iter()
            .enumerate()
        {
            o.observe(k as f64 + 1.0, 1.0, &[*s], false, k >= 3);
        }
        assert_eq!(o.slack_events, 2);
        assert_eq!(o.slack_events_pass, 1);
        assert_eq!(o.slack_time, 4.0);
        // Flips at steps 1, 2 (slack → taut), 4 and 6: the longest consecutive run is 2.
        assert_eq!((o.flip_run_max, o.flip_run_element), (2, 0));
    }

    #[test]
    fn period_two_chatter_is_one_long_flip_run() {
        // Element 1 alternates sign every step; element 0 follows a resolved oscillation of
        // period 3.2 steps (Ω = 2π/3.2 ≈ 1.96, just under the one-pass limit at ρ_b = 1).
        let mut o = StrainObserver::new(&[1e-3, 1e-3]);
        for k in 1..=40 {
            let t = k as f64;
            let resolved = 1e-3 * (std::f64::consts::TAU * t / 3.2).cos();
            let chatter = if k % 2 == 0 { 1e-4 } else { -1e-4 };
            o.observe(t, 1.0, &[resolved, chatter], false, false);
        }
        assert_eq!((o.flip_run_max, o.flip_run_element), (40, 1));
        let mut r = StrainObserver::new(&[1e-3]);
        for k in 1..=400 {
            let t = k as f64;
            r.observe(
                t,
                1.0,
                &[(std::f64::consts::TAU * t / 3.2).cos()],
                false,
                false,
            );
        }
        assert!(r.flip_run_max <= 3, "{}", r.flip_run_max);
    }
}
