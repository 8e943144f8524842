//! The outputs that get an error estimate and a chaotic spread (issue 15; the assessment
//! itself is [`crate::run::assess`]): which summary columns they are, their units, and their
//! values in a [`RunSummary`]. Here, below the scene, because the scene's settings
//! (`integrator.accuracy_on`) name them and are validated against this list.

use super::RunSummary;
use super::peak::window_stem;

/// The `integrator.accuracy_on` entry that stands for the peak of every snap-load window
/// (`peak_strain_exit_{W}s` for each W of `run.snap_windows_s`, whatever they are).
pub const SNAP_WINDOWS: &str = "snap_windows";

/// An output that gets an error estimate and a spread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimated {
    /// `delta_apoapse_m`.
    DeltaApoapse,
    /// `peak_strain_pass`.
    PeakStrainPass,
    /// `peak_strain_exit_{W}s` of the i-th snap-load window.
    Window(usize),
    /// `peak_strain` (whole run).
    PeakStrain,
    /// `min_probe_altitude_m`.
    MinProbeAltitude,
    /// `slack_events_pass` (a count: plain difference).
    SlackEventsPass,
    /// `slack_events` (whole run; a count).
    SlackEvents,
}

impl Estimated {
    /// Every estimated output of a scene with snap-load windows `windows_s`, in column order.
    pub fn all(windows_s: &[f64]) -> Vec<Estimated> {
        let mut v = vec![Estimated::DeltaApoapse, Estimated::PeakStrainPass];
        v.extend((0..windows_s.len()).map(Estimated::Window));
        v.extend([
            Estimated::PeakStrain,
            Estimated::MinProbeAltitude,
            Estimated::SlackEventsPass,
            Estimated::SlackEvents,
        ]);
        v
    }

    /// The summary column it estimates.
    pub fn name(self, windows_s: &[f64]) -> String {
        match self {
            Estimated::DeltaApoapse => "delta_apoapse_m".into(),
            Estimated::PeakStrainPass => "peak_strain_pass".into(),
            Estimated::Window(i) => format!("peak_strain_{}", window_stem(windows_s[i])),
            Estimated::PeakStrain => "peak_strain".into(),
            Estimated::MinProbeAltitude => "min_probe_altitude_m".into(),
            Estimated::SlackEventsPass => "slack_events_pass".into(),
            Estimated::SlackEvents => "slack_events".into(),
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Estimated::DeltaApoapse | Estimated::MinProbeAltitude => "m",
            _ => "1",
        }
    }

    /// Whether it converges as the segment count grows, and so gets a mesh error estimate:
    /// Δapoapse and the probe's lowest altitude (integrals of the drag over the pass, second
    /// order in the segment length: observed order 2.1, `aerotether converge`). The strain
    /// peaks of an elastic tether do not (the snap fronts sharpen with the mesh), nor do the
    /// slack counts (docs/accuracy.md, "Mesh error").
    pub fn converges_in_segments(self) -> bool {
        matches!(self, Estimated::DeltaApoapse | Estimated::MinProbeAltitude)
    }

    /// Whether it is a count (plain difference instead of Richardson).
    pub fn is_count(self) -> bool {
        matches!(self, Estimated::SlackEventsPass | Estimated::SlackEvents)
    }

    /// Its value in a summary (NaN when not applicable, e.g. no pass).
    pub fn value(self, s: &RunSummary) -> f64 {
        match self {
            Estimated::DeltaApoapse => s.apoapse_end - s.apoapse_start,
            Estimated::PeakStrainPass => s.peak_strain_pass,
            Estimated::Window(i) => s.snap_windows.get(i).map_or(f64::NAN, |w| w.peak.value),
            Estimated::PeakStrain => s.peak_strain,
            Estimated::MinProbeAltitude => s.min_probe_altitude,
            Estimated::SlackEventsPass => {
                if s.pass_start.is_nan() {
                    f64::NAN
                } else {
                    s.slack_events_pass as f64
                }
            }
            Estimated::SlackEvents => s.slack_events as f64,
        }
    }
}
