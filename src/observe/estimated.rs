//! The outputs that get an error estimate and a chaotic spread (issue 15; the assessment
//! itself is [`crate::run::assess`]): which summary columns they are, their units, and their
//! values in a [`RunSummary`]. Here, below the scene, because the scene's settings
//! (`integrator.accuracy_on`) name them and are validated against this list.

use super::RunSummary;
use super::peak::window_stem;
use super::summary::{Assessment, Part, SummaryLayout};
use crate::column::{ColumnSpec, Columns, DType, Value};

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
    /// `peak_tether_temperature_k` (scenes with heating, issue 30).
    PeakTetherTemperature,
}

impl Estimated {
    /// Every estimated output of a scene with snap-load windows `windows_s` and, when it
    /// computes heating (`heating`, [`crate::observe::SummaryLayout::heating`]), the peak tether
    /// temperature last, in column order.
    pub fn all(windows_s: &[f64], heating: bool) -> Vec<Estimated> {
        let mut v = vec![Estimated::DeltaApoapse, Estimated::PeakStrainPass];
        v.extend((0..windows_s.len()).map(Estimated::Window));
        v.extend([
            Estimated::PeakStrain,
            Estimated::MinProbeAltitude,
            Estimated::SlackEventsPass,
            Estimated::SlackEvents,
        ]);
        if heating {
            v.push(Estimated::PeakTetherTemperature);
        }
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
            Estimated::PeakTetherTemperature => "peak_tether_temperature_k".into(),
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Estimated::DeltaApoapse | Estimated::MinProbeAltitude => "m",
            Estimated::PeakTetherTemperature => "K",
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
    pub(crate) fn is_count(self) -> bool {
        matches!(self, Estimated::SlackEventsPass | Estimated::SlackEvents)
    }

    /// Its value in a summary (NaN when not applicable, e.g. no pass).
    pub fn value(self, s: &RunSummary) -> f64 {
        match self {
            Estimated::DeltaApoapse => s.orbit.apoapse_end - s.orbit.apoapse_start,
            Estimated::PeakStrainPass => s.strain.peak_strain_pass,
            Estimated::Window(i) => s.windows.0.get(i).map_or(f64::NAN, |w| w.peak.value),
            Estimated::PeakStrain => s.strain.peak_strain,
            Estimated::MinProbeAltitude => s.probe.min_probe_altitude,
            Estimated::SlackEventsPass => {
                if s.pass.pass_start.is_nan() {
                    f64::NAN
                } else {
                    s.strain.slack_events_pass as f64
                }
            }
            Estimated::SlackEvents => s.strain.slack_events as f64,
            Estimated::PeakTetherTemperature => s.heating.peak_tether_temperature,
        }
    }
}

/// The assessment columns of a row, in order (after every observer's): `assessment_runs`, then
/// per estimated output its step error estimate, `accuracy_met` and `refinements`, its mesh
/// error estimate and its chaotic spread, each group when the layout asks for it. A row without
/// an assessment (a run whose scene asks for none, in a table that has the columns) writes one
/// run and nulls.
impl Columns for Option<Assessment> {
    type Layout = SummaryLayout;

    fn specs(layout: &SummaryLayout) -> Vec<ColumnSpec> {
        assessment_specs(layout)
    }

    fn values(&self, layout: &SummaryLayout, out: &mut Vec<Value>) {
        if !layout.assessed() {
            return;
        }
        let n = Estimated::all(&layout.windows_s, layout.heating).len();
        let a = self.as_ref();
        let floats = |v: Option<&Vec<f64>>, out: &mut Vec<Value>| {
            out.extend(
                (0..n).map(|i| Value::F64(v.and_then(|v| v.get(i).copied()).unwrap_or(f64::NAN))),
            )
        };
        out.push(Value::U64(a.map_or(1, |a| a.runs)));
        if layout.estimates {
            floats(a.and_then(|a| a.error_est.as_ref()), out);
        }
        if layout.accuracy {
            out.push(Value::Bool(a.and_then(|a| a.accuracy_met).unwrap_or(false)));
            out.push(Value::U64(a.map_or(0, |a| u64::from(a.refinements))));
            if mesh_target(layout) {
                let met = a.and_then(|a| a.step_mesh_met);
                out.push(Value::Bool(met.is_some_and(|m| m.0)));
                out.push(Value::Bool(met.is_some_and(|m| m.1)));
                out.push(Value::U64(a.map_or(0, |a| u64::from(a.mesh_refinements))));
                out.push(Value::U64(a.map_or(0, |a| u64::from(a.segments_run))));
            }
        }
        if layout.mesh {
            floats(a.and_then(|a| a.mesh_error_est.as_ref()), out);
        }
        if layout.spread {
            floats(a.and_then(|a| a.spread.as_ref()), out);
        }
    }
}

impl Part for Option<Assessment> {
    fn blank() -> Self {
        None
    }
}

/// Whether the accuracy target applies to the mesh estimate too (a target and a mesh
/// estimate, `integrator.max_mesh_refinements`): the columns `step_accuracy_met`,
/// `mesh_accuracy_met`, `mesh_refinements` and `segments_run`.
fn mesh_target(layout: &SummaryLayout) -> bool {
    layout.accuracy && layout.mesh
}

/// The assessment columns of `layout`, in order.
pub fn assessment_specs(layout: &SummaryLayout) -> Vec<ColumnSpec> {
    let mut out = Vec::new();
    if !layout.assessed() {
        return out;
    }
    let w = &layout.windows_s;
    out.push(ColumnSpec::new(
        "assessment_runs",
        DType::U64,
        "1",
        "runs this row took: the reported one, the error estimate's partner, refinements, replicas",
    ));
    if layout.estimates {
        for q in Estimated::all(w, layout.heating) {
            let name = q.name(w);
            let how = if q.is_count() {
                "plain difference from the partner step's count"
            } else {
                "Richardson, order 2, from a second step: 2·dt, or dt/2 where 2·dt is beyond the stability limit or fails"
            };
            out.push(ColumnSpec::new(
                &format!("{name}_error_est"),
                DType::F64,
                q.unit(),
                &format!("estimated |error| of {name} at the reported step ({how}); null when not available"),
            ));
        }
    }
    if layout.accuracy {
        out.push(ColumnSpec::new(
            "accuracy_met",
            DType::Bool,
            "",
            "every estimate of integrator.accuracy_on is <= integrator.accuracy * |value|",
        ));
        out.push(ColumnSpec::new(
            "refinements",
            DType::U64,
            "1",
            "step halvings the accuracy target took (dt_s is the step settled on)",
        ));
        if mesh_target(layout) {
            out.push(ColumnSpec::new(
                "step_accuracy_met",
                DType::Bool,
                "",
                "every step estimate (q_error_est) of integrator.accuracy_on is <= integrator.accuracy * |value| at the reported mesh",
            ));
            out.push(ColumnSpec::new(
                "mesh_accuracy_met",
                DType::Bool,
                "",
                "every mesh estimate (q_mesh_error_est) of the integrator.accuracy_on outputs that converge in N is <= integrator.accuracy * |value|; accuracy_met is step_accuracy_met and mesh_accuracy_met",
            ));
            out.push(ColumnSpec::new(
                "mesh_refinements",
                DType::U64,
                "1",
                "segment-count doublings the accuracy target took (integrator.max_mesh_refinements)",
            ));
            out.push(ColumnSpec::new(
                "segments_run",
                DType::U64,
                "1",
                "segments of the reported run: segments * 2^mesh_refinements (nodes, the step and every output are that run's); 0 when the row did not run",
            ));
        }
    }
    if layout.mesh {
        for q in Estimated::all(w, layout.heating) {
            let name = q.name(w);
            let how = if q.converges_in_segments() {
                "Richardson in the segment length, order 2, from a partner with N/2 or 2N segments (integrator.mesh_error_estimate); null when the partner failed"
            } else {
                "always null: it does not converge as the segment count grows (strain peaks of an elastic tether sharpen with the mesh, counts jump), so no mesh error can be given"
            };
            out.push(ColumnSpec::new(
                &format!("{name}_mesh_error_est"),
                DType::F64,
                q.unit(),
                &format!("estimated |mesh error| of {name} at the run's segment count ({how}); the total error bar is error_est + mesh_error_est"),
            ));
        }
    }
    if layout.spread {
        for q in Estimated::all(w, layout.heating) {
            let name = q.name(w);
            out.push(ColumnSpec::new(
                &format!("{name}_spread"),
                DType::F64,
                q.unit(),
                &format!(
                    "max - min of {name} over the run and its replicas with the periapse moved by +-k * run.sensitivity_offset_m (chaotic spread); null when a replica failed"
                ),
            ));
        }
    }
    out
}
