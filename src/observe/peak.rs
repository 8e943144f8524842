//! What the strain observer ([`super::strain`]) hands to the summary row: a located strain
//! peak and the peak and slack events of one snap-load window, with the name stem of that
//! window's columns. Plain data, below both the observer that fills it and the row that holds
//! it.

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
    /// No peak yet (NaN value, element −1).
    pub fn none() -> Self {
        Peak {
            value: f64::NAN,
            element: -1,
            time: f64::NAN,
        }
    }

    /// Takes `other` when it is above this peak (or there is none).
    pub fn offer_peak(&mut self, other: Peak) {
        if self.value.is_nan() || other.value > self.value {
            *self = other;
        }
    }

    /// Takes `value` of `element` at `time` when it is above the peak (or there is none).
    pub fn offer(&mut self, value: f64, element: usize, time: f64) {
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

/// What a snap-load window measured: from the start of the pass to the last exit plus
/// `after_s` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowPeak {
    /// Window length after the last exit [s].
    pub after_s: f64,
    /// Peak strain in the window (NaN without a pass).
    pub peak: Peak,
    /// Slack events in the window.
    pub slack_events: u64,
    /// Whether the run lasted to the window's end (false without a pass, or when the run
    /// stopped before exit + `after_s`: the peak is then of a shorter window).
    pub complete: bool,
}

/// The name stem of a snap-load window's columns: `exit_300s` for W = 300 s
/// (`peak_strain_exit_300s`, `slack_events_exit_300s`, …; `run.snap_windows_s`, issue 14).
pub fn window_stem(after_s: f64) -> String {
    format!("exit_{after_s}s")
}
