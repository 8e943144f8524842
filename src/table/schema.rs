//! The summary row schema, declared once. Every column carries its unit in its name and in the
//! Arrow field metadata (`unit`, `description`); dimensionless columns have unit `"1"`.

use crate::observe::RunSummary;
use crate::observe::peak::window_stem;

/// Column data type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    /// 64-bit float.
    F64,
    /// Unsigned 64-bit integer.
    U64,
    /// Signed 64-bit integer.
    I64,
    /// Boolean.
    Bool,
    /// UTF-8 string.
    Utf8,
}

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A float.
    F64(f64),
    /// An unsigned integer.
    U64(u64),
    /// A signed integer.
    I64(i64),
    /// A boolean.
    Bool(bool),
    /// A string.
    Str(String),
}

/// A column's declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    /// Column name, ending in its unit where it has one (`delta_apoapse_m`).
    pub name: String,
    /// Data type.
    pub dtype: DType,
    /// Unit (`"m"`, `"s"`, `"Pa"`, `"1"` for dimensionless, `""` for labels).
    pub unit: String,
    /// One-line meaning.
    pub description: String,
}

impl ColumnSpec {
    /// Declares a column.
    pub fn new(name: &str, dtype: DType, unit: &str, description: &str) -> Self {
        ColumnSpec {
            name: name.into(),
            dtype,
            unit: unit.into(),
            description: description.into(),
        }
    }
}

/// A summary column: its declaration and how to read it from a [`RunSummary`].
pub struct SummaryColumn {
    /// Name.
    pub name: &'static str,
    /// Type.
    pub dtype: DType,
    /// Unit.
    pub unit: &'static str,
    /// Meaning.
    pub description: &'static str,
    /// Getter.
    pub get: fn(&RunSummary) -> Value,
}

macro_rules! col {
    ($name:literal, F64, $unit:literal, $doc:literal, |$s:ident| $e:expr) => {
        SummaryColumn {
            name: $name,
            dtype: DType::F64,
            unit: $unit,
            description: $doc,
            get: |$s: &RunSummary| Value::F64($e),
        }
    };
    ($name:literal, U64, $unit:literal, $doc:literal, |$s:ident| $e:expr) => {
        SummaryColumn {
            name: $name,
            dtype: DType::U64,
            unit: $unit,
            description: $doc,
            get: |$s: &RunSummary| Value::U64($e),
        }
    };
    ($name:literal, I64, $unit:literal, $doc:literal, |$s:ident| $e:expr) => {
        SummaryColumn {
            name: $name,
            dtype: DType::I64,
            unit: $unit,
            description: $doc,
            get: |$s: &RunSummary| Value::I64($e),
        }
    };
    ($name:literal, Bool, $unit:literal, $doc:literal, |$s:ident| $e:expr) => {
        SummaryColumn {
            name: $name,
            dtype: DType::Bool,
            unit: $unit,
            description: $doc,
            get: |$s: &RunSummary| Value::Bool($e),
        }
    };
    ($name:literal, Utf8, $unit:literal, $doc:literal, |$s:ident| $e:expr) => {
        SummaryColumn {
            name: $name,
            dtype: DType::Utf8,
            unit: $unit,
            description: $doc,
            get: |$s: &RunSummary| Value::Str($e),
        }
    };
}

/// Every column of a run's summary, in table order (after `run_id` and the parameters).
pub static SUMMARY_COLUMNS: &[SummaryColumn] = &[
    col!(
        "status",
        Utf8,
        "",
        "ok, diverged, corrector_failed, surface_impact, energy_growth or slack_chatter; in a campaign also invalid_parameters (the row's parameters make no valid scene) or panic",
        |s| s.status.as_str().to_string()
    ),
    col!(
        "status_detail",
        Utf8,
        "",
        "what happened, where and when, for a run that did not end ok",
        |s| s.status_detail.clone()
    ),
    col!(
        "end_time_s",
        F64,
        "s",
        "simulated time at which the run ended",
        |s| s.end_time
    ),
    col!("nodes", U64, "1", "lumped nodes (segments + 1)", |s| s
        .nodes),
    col!(
        "tether_mass_kg",
        F64,
        "kg",
        "tether mass (0 for a massless tether)",
        |s| s.tether_mass
    ),
    col!(
        "peak_strain",
        F64,
        "1",
        "whole-run peak Green strain, located between steps",
        |s| s.peak_strain
    ),
    col!(
        "peak_strain_element",
        I64,
        "1",
        "element of the whole-run peak (0 at the orbiter)",
        |s| s.peak_strain_element
    ),
    col!(
        "peak_strain_time_s",
        F64,
        "s",
        "time of the whole-run peak",
        |s| s.peak_strain_time
    ),
    col!(
        "peak_strain_orbiter_link",
        F64,
        "1",
        "whole-run peak strain of the element attached to the orbiter",
        |s| s.peak_strain_orbiter_link
    ),
    col!(
        "peak_strain_probe_link",
        F64,
        "1",
        "whole-run peak strain of the element attached to the probe",
        |s| s.peak_strain_probe_link
    ),
    col!(
        "peak_stress_pa",
        F64,
        "Pa",
        "E times the whole-run peak strain",
        |s| s.peak_stress
    ),
    col!(
        "peak_strain_pass",
        F64,
        "1",
        "peak strain during the atmospheric pass window (null without a pass)",
        |s| s.peak_strain_pass
    ),
    col!(
        "peak_strain_pass_element",
        I64,
        "1",
        "element of the in-pass peak",
        |s| s.peak_strain_pass_element
    ),
    col!(
        "peak_strain_pass_time_s",
        F64,
        "s",
        "time of the in-pass peak",
        |s| s.peak_strain_pass_time
    ),
    col!(
        "strain_limit_exceeded",
        Bool,
        "",
        "whole-run peak strain above the material strain limit",
        |s| s.strain_limit_exceeded
    ),
    col!(
        "strength_exceeded",
        Bool,
        "",
        "whole-run peak stress above the tensile strength",
        |s| s.strength_exceeded
    ),
    col!(
        "slack_events",
        U64,
        "1",
        "taut-to-slack transitions over all elements, whole run",
        |s| s.slack_events
    ),
    col!(
        "slack_events_pass",
        U64,
        "1",
        "taut-to-slack transitions inside the pass window",
        |s| s.slack_events_pass
    ),
    col!(
        "slack_time_s",
        F64,
        "s",
        "time during which at least one element is slack",
        |s| s.slack_time
    ),
    col!(
        "slack_flip_run_max",
        U64,
        "1",
        "longest run of consecutive steps in which one element flipped slack/taut at every step (period-2 chatter of an axial mode beyond the stability limit; run.slack_chatter_steps)",
        |s| s.slack_flip_run_max
    ),
    col!(
        "pass_start_s",
        F64,
        "s",
        "first time a node was inside the atmosphere (null without a pass)",
        |s| s.pass_start
    ),
    col!(
        "pass_end_s",
        F64,
        "s",
        "end of the pass window (last exit plus post_pass_time_s)",
        |s| s.pass_end
    ),
    col!(
        "apoapse_start_m",
        F64,
        "m",
        "osculating apoapse altitude of the centre of mass at t = 0",
        |s| s.apoapse_start
    ),
    col!(
        "apoapse_end_m",
        F64,
        "m",
        "osculating apoapse altitude of the centre of mass at the end",
        |s| s.apoapse_end
    ),
    col!(
        "delta_apoapse_m",
        F64,
        "m",
        "apoapse_end_m - apoapse_start_m",
        |s| s.apoapse_end - s.apoapse_start
    ),
    col!(
        "delta_v_equivalent_m_per_s",
        F64,
        "m/s",
        "impulsive periapse burn giving the same apoapse change of the centre of mass's two-body orbit: v_p(r_a0) - v_p(r_a1), v_p(r_a) = sqrt(2 mu r_a / (r_p (r_p + r_a))), r_p the start periapse radius, r_a0/r_a1 the start/end apoapse radii (> 0 when the apoapse drops; null unless status ok)",
        |s| s.delta_v_equivalent
    ),
    col!(
        "propellant_mass_equivalent_kg",
        F64,
        "kg",
        "propellant the spacecraft without the tether burns for that dv: m_sc (exp(dv / (mission.isp_s g0)) - 1), m_sc = orbiter + probe, g0 = 9.80665 m/s^2 (since issue 34; before, m_sys (1 - exp(-dv/(Isp g0))) with the tether aboard; null unless status ok)",
        |s| s.propellant_mass_equivalent
    ),
    col!(
        "mass_benefit_kg",
        F64,
        "kg",
        "propellant_mass_equivalent_kg - tether_mass_kg - mission.deployer_mass_kg: mass the tether system saves on this pass (null unless status ok)",
        |s| s.mass_benefit
    ),
    col!(
        "periapse_start_m",
        F64,
        "m",
        "osculating periapse altitude of the centre of mass at t = 0",
        |s| s.periapse_start
    ),
    col!(
        "periapse_end_m",
        F64,
        "m",
        "osculating periapse altitude of the centre of mass at the end",
        |s| s.periapse_end
    ),
    col!(
        "min_probe_altitude_m",
        F64,
        "m",
        "lowest probe altitude above the ellipsoid",
        |s| s.min_probe_altitude
    ),
    col!(
        "energy_start_j",
        F64,
        "J",
        "mechanical energy (kinetic + gravity + strain) at t = 0",
        |s| s.energy_start
    ),
    col!(
        "energy_end_j",
        F64,
        "J",
        "mechanical energy at the end",
        |s| s.energy_end
    ),
    col!(
        "energy_drift_rel",
        F64,
        "1",
        "largest |E - E0 - W|/|E0| over the energy samples, W the drag plus material-damping work (energy drift; energy-balance residual with drag or damping)",
        |s| s.energy_drift_rel
    ),
    col!(
        "algorithmic_energy_max_rise_j",
        F64,
        "J",
        "largest rise of E + dt^2 (beta - gamma/2) sum m|a|^2 / 2 between energy samples (at most round-off in converged mode without drag)",
        |s| s.algorithmic_energy_max_rise
    ),
    col!(
        "energy_growth_max",
        F64,
        "1",
        "largest energy rise in a drag-free phase over the energy guard's scale (what run.energy_growth_limit bounds); null when energy is not observed",
        |s| s.energy_growth_max
    ),
    col!(
        "angular_momentum_drift_rel",
        F64,
        "1",
        "largest |L - L0|/|L0| over the energy samples",
        |s| s.angular_momentum_drift_rel
    ),
    col!(
        "angular_momentum_z_drift_rel",
        F64,
        "1",
        "largest |Lz - Lz0|/|L0| over the energy samples",
        |s| s.angular_momentum_z_drift_rel
    ),
    col!("drag_work_j", F64, "J", "work of all drag forces", |s| s
        .drag_work),
    col!(
        "internal_damping_work_j",
        F64,
        "J",
        "work of the tether's material (Kelvin-Voigt) damping, <= 0 (0 without tether.viscosity_pa_s)",
        |s| s.internal_damping_work
    ),
    col!(
        "energy_balance_rel",
        F64,
        "1",
        "(E_end - E_start - W)/|W|, W the drag plus material-damping work (null without either)",
        |s| s.energy_balance_rel
    ),
    col!(
        "tether_rate_start_rad_per_s",
        F64,
        "rad/s",
        "inertial angular rate of the orbiter-probe line at t = 0",
        |s| s.tether_rate_start
    ),
    col!(
        "tether_rate_end_rad_per_s",
        F64,
        "rad/s",
        "inertial angular rate of the orbiter-probe line at the end",
        |s| s.tether_rate_end
    ),
    col!("steps", U64, "1", "steps taken", |s| s.steps),
    col!("dt_s", F64, "s", "step size", |s| s.dt),
    col!(
        "omega_dt",
        F64,
        "1",
        "omega_max * dt, omega_max the stiffness bound of NUMERICS section 2",
        |s| s.omega_dt
    ),
    col!(
        "omega_dt_exact",
        F64,
        "1",
        "omega_exact * dt, omega_exact the true highest axial frequency of the taut chain at the design strain (Sturm bisection; the Omega of the limits of NUMERICS section 2)",
        |s| s.omega_dt_exact
    ),
    col!(
        "step_retries",
        U64,
        "1",
        "failed steps restored and retaken as halved sub-steps (integrator.max_step_halvings)",
        |s| s.step_retries
    ),
    col!(
        "corrector_iterations_mean",
        F64,
        "1",
        "mean corrector passes per step",
        |s| s.corrector_iterations_mean
    ),
    col!(
        "corrector_iterations_max",
        U64,
        "1",
        "most corrector passes in one step",
        |s| s.corrector_iterations_max
    ),
    col!(
        "force_evaluations_per_step",
        F64,
        "1",
        "mean work per step in force evaluations: each pass over the force set counts 1 (one-pass: the conservative forces once, then each drag pass in the atmosphere), each Newton tangent assembled and factorised 1 more",
        |s| s.force_evaluations_per_step
    ),
    col!(
        "elastic_evaluations",
        U64,
        "1",
        "whole-tether elastic force evaluations",
        |s| s.counters.elastic
    ),
    col!(
        "aero_evaluations",
        U64,
        "1",
        "whole-system drag evaluations",
        |s| s.counters.aero
    ),
    col!(
        "density_evaluations",
        U64,
        "1",
        "node density evaluations (0 without atmosphere)",
        |s| s.counters.density
    ),
    col!(
        "wall_time_s",
        F64,
        "s",
        "wall-clock time of the run (the only non-deterministic column)",
        |s| s.wall_time
    ),
];

/// The snap-load window columns follow this static column.
const WINDOWS_AFTER: &str = "pass_end_s";

/// The default snap-load windows (`run.snap_windows_s`) [s].
pub const DEFAULT_SNAP_WINDOWS_S: [f64; 2] = [300.0, 1000.0];

/// The columns of one snap-load window of W seconds (`run.snap_windows_s`, issue 14).
pub fn window_specs(after_s: f64) -> [ColumnSpec; 5] {
    let stem = window_stem(after_s);
    let w = format!("from the start of the atmospheric pass to the last exit + {after_s} s");
    [
        ColumnSpec::new(
            &format!("peak_strain_{stem}"),
            DType::F64,
            "1",
            &format!("peak Green strain {w} (snap-load window; null without a pass)"),
        ),
        ColumnSpec::new(
            &format!("peak_strain_{stem}_element"),
            DType::I64,
            "1",
            &format!("element of peak_strain_{stem}"),
        ),
        ColumnSpec::new(
            &format!("peak_strain_{stem}_time_s"),
            DType::F64,
            "s",
            &format!("time of peak_strain_{stem}"),
        ),
        ColumnSpec::new(
            &format!("slack_events_{stem}"),
            DType::U64,
            "1",
            &format!("taut-to-slack transitions {w}"),
        ),
        ColumnSpec::new(
            &format!("{stem}_complete"),
            DType::Bool,
            "",
            &format!(
                "the run lasted to the last exit + {after_s} s (else the window is cut short)"
            ),
        ),
    ]
}

/// What shapes a run table's summary columns: the snap-load windows (after the pass columns)
/// and, at the end, the assessment columns the scene asks for (issue 15,
/// [`crate::run::assess`]). One layout for a whole campaign.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SummaryLayout {
    /// `run.snap_windows_s` [s].
    pub windows_s: Vec<f64>,
    /// `q_error_est` columns (`integrator.error_estimate` or `integrator.accuracy`).
    pub estimates: bool,
    /// `accuracy_met` and `refinements` (`integrator.accuracy`).
    pub accuracy: bool,
    /// `q_spread` columns (`run.sensitivity_replicas` > 0).
    pub spread: bool,
    /// `q_mesh_error_est` columns (`integrator.mesh_error_estimate` not `none`).
    pub mesh: bool,
}

impl SummaryLayout {
    /// The layout of a scene's run table.
    pub fn of(spec: &crate::scene::SceneSpec) -> Self {
        SummaryLayout {
            windows_s: spec.run.snap_windows_s.clone(),
            estimates: spec.integrator.estimates_error(),
            accuracy: spec.integrator.accuracy_target().is_some(),
            spread: spec.run.sensitivity_replicas > 0,
            mesh: spec.integrator.mesh_error_estimate != crate::stepper::config::MeshEstimate::None,
        }
    }

    /// The plain layout with snap-load windows `windows_s` and no assessment.
    pub fn windows(windows_s: &[f64]) -> Self {
        SummaryLayout {
            windows_s: windows_s.to_vec(),
            ..Default::default()
        }
    }

    fn assessed(&self) -> bool {
        self.estimates || self.accuracy || self.spread || self.mesh
    }
}

/// The assessment columns of `layout`, in order (after every static and window column).
pub fn assessment_specs(layout: &SummaryLayout) -> Vec<ColumnSpec> {
    use crate::observe::estimated::Estimated;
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
        for q in Estimated::all(w) {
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
    }
    if layout.mesh {
        for q in Estimated::all(w) {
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
        for q in Estimated::all(w) {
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

/// The summary columns of `layout`: the static columns with the snap-load window columns
/// after the pass columns, then the assessment columns, as plain declarations.
pub fn summary_specs_for(layout: &SummaryLayout) -> Vec<ColumnSpec> {
    let mut out = Vec::with_capacity(SUMMARY_COLUMNS.len() + 5 * layout.windows_s.len());
    for c in SUMMARY_COLUMNS {
        out.push(ColumnSpec::new(c.name, c.dtype, c.unit, c.description));
        if c.name == WINDOWS_AFTER {
            for &w in &layout.windows_s {
                out.extend(window_specs(w));
            }
        }
    }
    out.extend(assessment_specs(layout));
    out
}

/// [`summary_specs_for`] the default snap-load windows, no assessment.
pub fn summary_specs() -> Vec<ColumnSpec> {
    summary_specs_for(&SummaryLayout::windows(&DEFAULT_SNAP_WINDOWS_S))
}

/// The summary's cells in [`summary_specs_for`] order of `layout` (NaN estimates and spreads
/// where the run has none).
pub fn summary_values<'a>(
    s: &'a RunSummary,
    layout: &'a SummaryLayout,
) -> impl Iterator<Item = Value> + 'a {
    let fixed = SUMMARY_COLUMNS.iter().flat_map(move |c| {
        let mut cells = vec![(c.get)(s)];
        if c.name == WINDOWS_AFTER {
            for w in &s.snap_windows {
                cells.extend([
                    Value::F64(w.peak.value),
                    Value::I64(w.peak.element),
                    Value::F64(w.peak.time),
                    Value::U64(w.slack_events),
                    Value::Bool(w.complete),
                ]);
            }
        }
        cells
    });
    fixed.chain(assessment_values(s, layout))
}

fn assessment_values(s: &RunSummary, layout: &SummaryLayout) -> Vec<Value> {
    let mut out = Vec::new();
    if !layout.assessed() {
        return out;
    }
    let n = crate::observe::estimated::Estimated::all(&layout.windows_s).len();
    let a = s.assessment.as_ref();
    let floats = |v: Option<&Vec<f64>>| -> Vec<Value> {
        (0..n)
            .map(|i| Value::F64(v.and_then(|v| v.get(i).copied()).unwrap_or(f64::NAN)))
            .collect()
    };
    out.push(Value::U64(a.map_or(1, |a| a.runs)));
    if layout.estimates {
        out.extend(floats(a.and_then(|a| a.error_est.as_ref())));
    }
    if layout.accuracy {
        out.push(Value::Bool(a.and_then(|a| a.accuracy_met).unwrap_or(false)));
        out.push(Value::U64(a.map_or(0, |a| u64::from(a.refinements))));
    }
    if layout.mesh {
        out.extend(floats(a.and_then(|a| a.mesh_error_est.as_ref())));
    }
    if layout.spread {
        out.extend(floats(a.and_then(|a| a.spread.as_ref())));
    }
    out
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
