//! The run table's summary schema: the concatenation of the observers' columns
//! ([`RunSummary::specs`]: each observer's record declares its own columns, in its own file
//! under `crate::observe`), the layout a scene gives it, and its markdown for `aerotether
//! schema` and the docs. Every column carries its unit in its name and in the Arrow field
//! metadata (`unit`, `description`); dimensionless columns have unit `"1"`.

pub use crate::column::{ColumnSpec, DType, Value};
pub use crate::observe::SummaryLayout;
pub use crate::observe::estimated::assessment_specs;
pub use crate::observe::peak::window_specs;

use crate::observe::RunSummary;

/// The default snap-load windows (`run.snap_windows_s`) [s].
pub const DEFAULT_SNAP_WINDOWS_S: [f64; 2] = [300.0, 1000.0];

impl SummaryLayout {
    /// The layout of a scene's run table: its snap-load windows and the assessment it asks
    /// for.
    pub fn of(spec: &crate::scene::SceneSpec) -> Self {
        SummaryLayout {
            windows_s: spec.run.pass.snap_windows_s.clone(),
            estimates: spec.integrator.estimates_error(),
            accuracy: spec.integrator.accuracy_target().is_some(),
            spread: spec.run.sensitivity_replicas > 0,
            mesh: spec.integrator.mesh_error_estimate != crate::stepper::config::MeshEstimate::None,
            heating: spec.heats(),
            aerobraking: spec.aerobraking.is_some(),
        }
    }
}

/// The summary columns of `layout`, in table order ([`RunSummary::specs`]).
pub fn summary_specs_for(layout: &SummaryLayout) -> Vec<ColumnSpec> {
    RunSummary::specs(layout)
}

/// [`summary_specs_for`] a scene with an atmosphere: the default snap-load windows and the
/// heating columns, no assessment.
pub fn summary_specs() -> Vec<ColumnSpec> {
    summary_specs_for(&SummaryLayout {
        heating: true,
        ..SummaryLayout::windows(&DEFAULT_SNAP_WINDOWS_S)
    })
}

/// The summary's cells in [`summary_specs_for`] order of `layout` (NaN estimates and spreads
/// where the run has none).
pub(crate) fn summary_values(s: &RunSummary, layout: &SummaryLayout) -> Vec<Value> {
    s.values(layout)
}

/// A markdown table of columns (for `aerotether schema` and the README).
pub fn markdown(specs: &[ColumnSpec]) -> String {
    let mut out = String::from("| column | type | unit | meaning |\n|---|---|---|---|\n");
    for c in specs {
        let t = match c.dtype {
            DType::F64 => "float64",
            DType::U64 => "uint64",
            DType::I64 => "int64",
            DType::Bool => "bool",
            DType::Utf8 => "string",
        };
        out.push_str(&format!(
            "| `{}` | {t} | {} | {} |\n",
            c.name, c.unit, c.description
        ));
    }
    out
}
