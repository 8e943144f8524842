//! The campaign file: what is varied around which base scene, as written in TOML, and its
//! validation into a resolved [`Campaign`].
//!
//! ```toml
//! name = "trade_study"
//! seed = 20261214                  # campaign seed (default 0)
//! base = "paper_aerobraking.toml"  # relative to this file; or an inline [base_scene] table
//! [set]                            # fixed overrides of the base scene
//! "integrator.mode" = "one-pass"
//! [[axes]]                         # grid axes: values | linspace | logspace, optional zip label
//! path = "orbit.periapse_altitude_m"
//! linspace = { start = 180e3, stop = 220e3, num = 5 }
//! [monte_carlo]
//! samples = 100
//! [[monte_carlo.dispersions]]
//! path = "probe.mass_kg"
//! distribution = "uniform"         # normal | truncated-normal | uniform | log-normal
//! apply = "factor"                 # offset | factor | absolute
//! low = 0.95
//! high = 1.05
//! [execution]
//! batch_rows = 1000
//! flush_seconds = 10.0
//! ```
//!
//! Everything is checked before any run starts, and every error names the key path
//! (`axes[2].linspace.num`, `monte_carlo.dispersions[0].sigma`), the value and what is allowed:
//! unknown keys, wrong types, empty axes, bad ranges, zip groups of unequal length, unknown scene
//! paths (found by applying the override to the base scene and deserialising it), bad laws, and
//! every axis value, by building the scene with that value alone (the scene's own message,
//! prefixed by the axis key: `axes[1].values[3] → tether.length_m`). When the grid has at most
//! [`GRID_BUILD_LIMIT`] points, every grid point's scene is built as well, which catches
//! cross-field errors. Monte-Carlo draws are not checked: a draw that makes an invalid scene
//! becomes a row with status `invalid_parameters`.
//!
//! Values are typed by the base scene: a path whose base value is an integer (`tether.segments`,
//! `integrator.max_iterations`) receives integers (an axis or `[set]` value must be a whole
//! number, a computed linspace value within 1e-9 of one; draws are rounded), a float path
//! receives floats (an integer written in the campaign is widened).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::dist::{Law, LawParams};
use crate::error::SpecError;
use crate::input::{deserialize_at, join_key, show};
use crate::scene::{Scene, SceneSpec, paths};
use crate::table::params;
use crate::table::schema::SummaryLayout;
use crate::table::{ColumnSpec, DType, Value};

/// The scene path of the snap-load windows, which name columns and so cannot vary.
const SNAP_WINDOWS_PATH: &str = "run.snap_windows_s";

/// Grids with at most this many points have every point's scene built during validation.
pub(crate) const GRID_BUILD_LIMIT: u64 = 200_000;

/// Most runs one campaign may hold: 10⁹, the largest campaign whose memory was measured (flat,
/// the ids to do are streamed, see [`super::idset`]); the bound keeps absurd specs out.
pub const MAX_RUNS: u64 = 1_000_000_000;

/// Most values one axis may have.
pub(crate) const MAX_AXIS_VALUES: u64 = 1_000_000;

/// The campaign file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CampaignSpec {
    /// Campaign name (defaults to the file stem).
    #[serde(default)]
    pub name: String,
    /// Campaign seed; run `i` draws from stream `i` of ChaCha8 seeded with it.
    #[serde(default)]
    pub seed: u64,
    /// Base scene file, relative to the campaign file.
    #[serde(default)]
    pub base: Option<String>,
    /// Inline base scene (exclusive with `base`).
    #[serde(default)]
    pub base_scene: Option<toml::Table>,
    /// Fixed overrides of the base scene: key path → value.
    #[serde(default)]
    pub set: toml::Table,
    /// Grid axes.
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
    /// Monte-Carlo sampling at each grid point.
    #[serde(default)]
    pub monte_carlo: Option<MonteCarloSpec>,
    /// Output batching.
    #[serde(default)]
    pub execution: ExecutionSpec,
}

/// One grid axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AxisSpec {
    /// Scene key path (`tether.length_m`).
    pub path: String,
    /// Explicit values (numbers, strings or booleans).
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// `num` evenly spaced values from `start` to `stop` inclusive.
    #[serde(default)]
    pub linspace: Option<RangeSpec>,
    /// `num` geometrically spaced values from `start` to `stop` inclusive (both > 0).
    #[serde(default)]
    pub logspace: Option<RangeSpec>,
    /// Axes with the same label vary together and form one factor of the product.
    #[serde(default)]
    pub zip: Option<String>,
}

/// A `linspace` or `logspace` range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RangeSpec {
    /// First value.
    pub start: f64,
    /// Last value.
    pub stop: f64,
    /// Number of values ≥ 1.
    pub num: u64,
}

/// Monte-Carlo section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MonteCarloSpec {
    /// Samples per grid point, K ≥ 1.
    pub samples: u64,
    /// What is drawn, in draw order.
    #[serde(default)]
    pub dispersions: Vec<DispersionSpec>,
}

/// Dispersion law names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum Distribution {
    /// `mean`, `sigma`.
    Normal,
    /// `mean`, `sigma`, `low`, `high`.
    TruncatedNormal,
    /// `low`, `high`.
    Uniform,
    /// `mean`, `sigma` of the underlying normal.
    LogNormal,
}

impl Distribution {
    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Distribution::Normal => "normal",
            Distribution::TruncatedNormal => "truncated-normal",
            Distribution::Uniform => "uniform",
            Distribution::LogNormal => "log-normal",
        }
    }
}

/// How a draw changes the parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Apply {
    /// value += draw.
    Offset,
    /// value *= draw.
    Factor,
    /// value = draw.
    Absolute,
}

impl Apply {
    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Apply::Offset => "offset",
            Apply::Factor => "factor",
            Apply::Absolute => "absolute",
        }
    }
}

/// One dispersion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DispersionSpec {
    /// Scene key path.
    pub path: String,
    /// The law.
    pub distribution: Distribution,
    /// How the draw is applied.
    pub apply: Apply,
    /// Mean (normal, truncated-normal; log-normal: of the underlying normal).
    #[serde(default)]
    pub mean: Option<f64>,
    /// Standard deviation.
    #[serde(default)]
    pub sigma: Option<f64>,
    /// Lower bound (uniform, truncated-normal).
    #[serde(default)]
    pub low: Option<f64>,
    /// Upper bound.
    #[serde(default)]
    pub high: Option<f64>,
}

/// Output batching.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExecutionSpec {
    /// Rows per part file.
    #[serde(default = "default_batch_rows")]
    pub batch_rows: u64,
    /// A part file is also written when its first row is this old [s].
    #[serde(default = "default_flush_seconds")]
    pub flush_seconds: f64,
}

fn default_batch_rows() -> u64 {
    1000
}
fn default_flush_seconds() -> f64 {
    10.0
}

impl Default for ExecutionSpec {
    fn default() -> Self {
        ExecutionSpec {
            batch_rows: default_batch_rows(),
            flush_seconds: default_flush_seconds(),
        }
    }
}

/// How an axis's values were given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisKind {
    /// `values = [...]`.
    Values,
    /// `linspace = {...}`.
    Linspace,
    /// `logspace = {...}`.
    Logspace,
}

impl AxisKind {
    fn as_str(self) -> &'static str {
        match self {
            AxisKind::Values => "values",
            AxisKind::Linspace => "linspace",
            AxisKind::Logspace => "logspace",
        }
    }
}

/// A resolved axis: its values typed for the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Scene key path.
    pub path: String,
    /// Table column.
    pub column: String,
    /// Values, typed like the base value (integers for integer paths).
    pub values: Vec<toml::Value>,
    /// Zip label.
    pub zip: Option<String>,
    /// How the values were given.
    pub kind: AxisKind,
}

/// A resolved dispersion.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// Scene key path.
    pub path: String,
    /// Table column.
    pub column: String,
    /// The law.
    pub law: Law,
    /// How the draw is applied.
    pub apply: Apply,
    /// Whether the path takes integers (draw results are rounded).
    pub integer: bool,
}

/// A parameter column: the scene path and its type.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamColumn {
    /// Scene key path.
    pub path: String,
    /// Cell type.
    pub dtype: DType,
}

/// A validated campaign, ready to expand any run id. Built by [`Campaign::from_file`],
/// [`Campaign::from_text`] or [`Campaign::from_value`]; read through its methods.
#[derive(Debug, Clone)]
pub struct Campaign {
    name: String,
    seed: u64,
    spec_text: String,
    spec_hash: String,
    base_text: String,
    base_path: Option<PathBuf>,
    /// The base scene with `set` applied, as a full TOML tree (every default written out):
    /// axis values and draws are applied to copies of it.
    base_tree: toml::Value,
    base_spec: SceneSpec,
    fixed: Vec<(String, toml::Value)>,
    axes: Vec<Axis>,
    /// Product factors in order (first slowest): each lists its axes (one, or a zip group).
    factors: Vec<Vec<usize>>,
    factor_lens: Vec<u64>,
    dispersions: Vec<Dispersion>,
    samples: u64,
    grid_points: u64,
    run_count: u64,
    params: Vec<ParamColumn>,
    columns: Vec<ColumnSpec>,
    /// The summary columns' shape, the base scene's (every run must share it).
    layout: SummaryLayout,
    batch_rows: usize,
    flush_seconds: f64,
    strain_limit: f64,
    /// (`set` key, the exclusive key of the base scene it replaced).
    replaced: Vec<(String, &'static str)>,
}

/// Deserialises the campaign file so that an error names the exact key path, array indices
/// included (`axes[2].linspace.num`).
fn parse_spec(root: &toml::Value) -> Result<CampaignSpec, SpecError> {
    if let Ok(spec) = CampaignSpec::deserialize(root.clone()) {
        return Ok(spec);
    }
    // Find the failing element of the arrays of tables first, then the rest.
    if let Some(toml::Value::Array(axes)) = root.get("axes") {
        for (i, a) in axes.iter().enumerate() {
            deserialize_at::<AxisSpec>(&format!("axes[{i}]"), a)?;
        }
    }
    if let Some(mc) = root.get("monte_carlo")
        && let Some(toml::Value::Array(ds)) = mc.get("dispersions")
    {
        for (i, d) in ds.iter().enumerate() {
            deserialize_at::<DispersionSpec>(&format!("monte_carlo.dispersions[{i}]"), d)?;
        }
    }
    deserialize_at::<CampaignSpec>("", root)
}

/// Refuses a scene file given where a campaign is expected (issue 16, class 7): its top-level
/// tables are a scene's and it has none of a campaign's keys.
fn wrong_kind_of_file(root: &toml::Value) -> Result<(), SpecError> {
    let Some(t) = root.as_table() else {
        return Ok(());
    };
    let campaign_keys = ["base", "base_scene", "axes", "set", "monte_carlo"];
    let scene_keys = [
        "orbiter",
        "probe",
        "tether",
        "orbit",
        "run",
        "planet",
        "integrator",
    ];
    if !campaign_keys.iter().any(|k| t.contains_key(*k))
        && let Some(k) = scene_keys.iter().find(|k| t.contains_key(**k))
    {
        return Err(SpecError::new(
            *k,
            format!("[{k}] (a scene table)"),
            "a campaign file (name, base or [base_scene], [set], [[axes]], [monte_carlo]): this \
             looks like a scene file; run it with `aerotether run`, or name it in a campaign \
             as `base = \"FILE\"`",
        ));
    }
    Ok(())
}

/// Flattens `set` (dotted keys or nested tables) into (path, value) pairs.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = join_key(prefix, k);
        match v {
            toml::Value::Table(t) => flatten(&path, t, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// Types a value for the scene path whose reference (base) value is `reference`: integers for
/// integer paths (a whole number, checked by [`whole_for_integer`], or a linspace value within
/// its rounding error of one), floats for float paths.
fn coerce(reference: Option<&toml::Value>, v: toml::Value) -> toml::Value {
    match (reference, v) {
        (Some(toml::Value::Integer(_)), toml::Value::Float(f))
            if f.is_finite() && f.abs() < 9.0e18 =>
        {
            toml::Value::Integer(f.round() as i64)
        }
        (Some(toml::Value::Float(_)) | None, toml::Value::Integer(i)) => {
            toml::Value::Float(i as f64)
        }
        (_, v) => v,
    }
}

/// Refuses a non-integer number `v` for a scene path whose base value is an integer (issue
/// 16, class 5: `tether.segments = [6, 12.5]` on an axis was rounded while `segments = 12.5`
/// in a scene is an error). `slack` is the relative distance from an integer still taken as
/// that integer (the rounding error of a computed linspace value; 0 for values as written).
fn whole_for_integer(
    key: &str,
    path: &str,
    reference: Option<&toml::Value>,
    v: &toml::Value,
    slack: f64,
) -> Result<(), SpecError> {
    if let (Some(toml::Value::Integer(_)), toml::Value::Float(f)) = (reference, v)
        && (f - f.round()).abs() > slack * f.abs().max(1.0)
    {
        return Err(SpecError::new(
            key,
            show(v),
            format!("an integer: `{path}` takes whole numbers (they are not rounded)"),
        ));
    }
    Ok(())
}

/// Applies `path = value` to a copy of `base` and deserialises the scene.
/// `Err(None)` when the path is not a scene parameter (unknown key, or not a leaf), otherwise
/// the scene's error.
fn try_override(
    base: &toml::Value,
    path: &str,
    value: toml::Value,
) -> Result<SceneSpec, Option<SpecError>> {
    let mut tree = base.clone();
    if path.is_empty() || path.split('.').any(|k| k.is_empty()) {
        return Err(None);
    }
    if let Some(existing) = paths::get(base, path)
        && existing.is_table()
    {
        return Err(None);
    }
    paths::set(&mut tree, path, value).map_err(|_| None)?;
    SceneSpec::from_toml_value(tree).map_err(|e| {
        if e.key.is_empty() && e.allowed.contains("unknown field") {
            None
        } else {
            Some(e)
        }
    })
}

fn unknown_path(key: &str, path: &str, base: &toml::Value) -> SpecError {
    let head = path.split('.').next().unwrap_or("");
    let sections: Vec<&str> = base
        .as_table()
        .map(|t| t.keys().map(|k| k.as_str()).collect())
        .unwrap_or_default();
    let hint = match base.get(head).and_then(|t| t.as_table()) {
        Some(t) => format!(
            "a scene parameter; `{head}` has {} (and optional keys the base scene leaves out)",
            t.keys()
                .map(|k| format!("{head}.{k}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => format!(
            "a scene parameter path `section.key` with section one of {}",
            sections.join(", ")
        ),
    };
    SpecError::new(key, format!("{path:?}"), hint)
}

/// A located scene error for `key` (e.g. `axes[1].values[3]`) with value `v`.
fn scene_error(key: &str, v: &toml::Value, e: SpecError) -> SpecError {
    if e.key.is_empty() {
        // A type error from deserialisation: its message ends with the field's key path.
        match e.allowed.rsplit_once("\nin `") {
            Some((message, field)) => SpecError::new(
                format!("{key} → {}", field.trim().trim_end_matches('`')),
                show(v),
                message.trim(),
            ),
            None => SpecError::new(key, show(v), e.allowed),
        }
    } else {
        e.under(&format!("{key} → "))
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of the campaign text followed by the base scene text, hex.
pub(crate) fn spec_hash(spec_text: &str, base_text: &str) -> String {
    let mut h = Sha256::new();
    h.update(spec_text.as_bytes());
    h.update(b"\n\0base scene\0\n");
    h.update(base_text.as_bytes());
    hex(&h.finalize())
}

fn axis_values(key: &str, a: &AxisSpec) -> Result<(AxisKind, Vec<toml::Value>), SpecError> {
    let given = [
        a.values.is_some(),
        a.linspace.is_some(),
        a.logspace.is_some(),
    ];
    let n_given = given.iter().filter(|g| **g).count();
    if n_given != 1 {
        return Err(SpecError::new(
            key,
            if n_given == 0 {
                "(no values)".to_string()
            } else {
                "(more than one of values, linspace, logspace)".to_string()
            },
            "exactly one of `values = [...]`, `linspace = {start, stop, num}`, `logspace = {start, stop, num}`",
        ));
    }
    if let Some(values) = &a.values {
        if values.is_empty() {
            return Err(SpecError::new(
                format!("{key}.values"),
                "[]",
                "a non-empty list of values",
            ));
        }
        if values.len() as u64 > MAX_AXIS_VALUES {
            return Err(SpecError::new(
                format!("{key}.values"),
                format!("{} values", values.len()),
                format!("at most {MAX_AXIS_VALUES} values"),
            ));
        }
        for (j, v) in values.iter().enumerate() {
            let ok = match v {
                toml::Value::Float(f) => f.is_finite(),
                toml::Value::Integer(_) | toml::Value::String(_) | toml::Value::Boolean(_) => true,
                _ => false,
            };
            if !ok {
                return Err(SpecError::new(
                    format!("{key}.values[{j}]"),
                    show(v),
                    "a finite number, a string or a boolean",
                ));
            }
        }
        return Ok((AxisKind::Values, values.clone()));
    }
    let (kind, r) = match (&a.linspace, &a.logspace) {
        (Some(r), _) => (AxisKind::Linspace, *r),
        (_, Some(r)) => (AxisKind::Logspace, *r),
        _ => unreachable!("one range is given"),
    };
    let rk = format!("{key}.{}", kind.as_str());
    if r.num == 0 || r.num > MAX_AXIS_VALUES {
        return Err(SpecError::new(
            format!("{rk}.num"),
            r.num,
            format!("an integer from 1 to {MAX_AXIS_VALUES}"),
        ));
    }
    for (name, v) in [("start", r.start), ("stop", r.stop)] {
        let ok = match kind {
            AxisKind::Logspace => v.is_finite() && v > 0.0,
            _ => v.is_finite(),
        };
        if !ok {
            return Err(SpecError::new(
                format!("{rk}.{name}"),
                v,
                if kind == AxisKind::Logspace {
                    "a finite number > 0 (logspace spaces values geometrically between start and stop)"
                } else {
                    "a finite number"
                },
            ));
        }
    }
    let n = r.num;
    let values = (0..n)
        .map(|k| {
            let f = if n == 1 {
                r.start
            } else if k == n - 1 {
                r.stop
            } else {
                let s = k as f64 / (n - 1) as f64;
                match kind {
                    AxisKind::Logspace => r.start * (r.stop / r.start).powf(s),
                    _ => r.start + (r.stop - r.start) * s,
                }
            };
            toml::Value::Float(f)
        })
        .collect();
    Ok((kind, values))
}

/// The base scene as loaded: the file's text and path (empty and none for an inline
/// `[base_scene]`), its tree as written, and that tree validated as a scene.
struct LoadedBase {
    text: String,
    path: Option<PathBuf>,
    value: toml::Value,
    spec: SceneSpec,
}

/// The base scene with `[set]` applied.
struct FixedBase {
    /// `set` as (path, value), in file order, typed like the base values.
    fixed: Vec<(String, toml::Value)>,
    /// (`set` key, the exclusive key of the base scene it replaced).
    replaced: Vec<(String, &'static str)>,
    spec: SceneSpec,
    /// `spec` as a full tree (every default written out).
    tree: toml::Value,
    strain_limit: f64,
}

/// Step 1: the campaign name, the file stem when the spec has none. The name is the default
/// output directory `out/NAME`, so a given name must be one plain path component (issue 16: a
/// name with `/` or `..` wrote outside `out/`).
fn campaign_name(spec: &CampaignSpec, spec_path: Option<&Path>) -> Result<String, SpecError> {
    if spec.name.is_empty() {
        return Ok(spec_path
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "campaign".into()));
    }
    let n = &spec.name;
    let plain = n.len() <= 200
        && n != "."
        && n != ".."
        && !n.starts_with(['.', ' '])
        && !n.ends_with(' ')
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | ' '));
    if !plain {
        return Err(SpecError::new(
            "name",
            show(&toml::Value::String(n.chars().take(60).collect())),
            "a plain name of letters, digits, '_', '-', '.' and inner spaces (not starting with \
             '.', at most 200 characters): it names the output directory out/NAME",
        ));
    }
    Ok(n.clone())
}

/// The directory of the file at `path` (empty: the working directory).
fn dir_of(path: Option<&Path>) -> PathBuf {
    path.and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Resolves every `atmosphere.profile` value the campaign file itself gives (in `[set]`, in
/// either spelling, and an axis's values) against the campaign file's directory `dir`
/// ([`paths::anchored`]): a path is relative to the file it is written in.
fn anchor_profiles(spec: &mut CampaignSpec, dir: &Path) {
    fn walk(prefix: &str, table: &mut toml::Table, dir: &Path) {
        for (k, v) in table.iter_mut() {
            let path = join_key(prefix, k);
            match v {
                toml::Value::Table(t) => walk(&path, t, dir),
                toml::Value::String(s) if path == paths::PROFILE_PATH => {
                    *s = paths::anchored(dir, s);
                }
                _ => {}
            }
        }
    }
    walk("", &mut spec.set, dir);
    for a in spec
        .axes
        .iter_mut()
        .filter(|a| a.path == paths::PROFILE_PATH)
    {
        for v in a.values.iter_mut().flatten() {
            if let toml::Value::String(s) = v {
                *s = paths::anchored(dir, s);
            }
        }
    }
}

/// Step 2: reads the base scene (a file relative to the campaign file, or the inline table)
/// and checks that it builds on its own.
fn load_base(spec: &CampaignSpec, spec_path: Option<&Path>) -> Result<LoadedBase, SpecError> {
    let (text, path, value) = match (&spec.base, &spec.base_scene) {
        (Some(_), Some(_)) => {
            return Err(SpecError::new(
                "base",
                "(both base and base_scene)",
                "exactly one of `base = \"FILE\"` and an inline `[base_scene]` table",
            ));
        }
        (None, None) => {
            return Err(SpecError::new(
                "base",
                "(missing)",
                "exactly one of `base = \"FILE\"` (relative to the campaign file) and an inline `[base_scene]` table",
            ));
        }
        (Some(file), None) => {
            let dir = spec_path
                .and_then(|p| p.parent())
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let p = dir.join(file);
            let text = crate::input::read_spec_text(&p, "scene file").map_err(|e| {
                SpecError::new(
                    "base",
                    format!("{file:?}"),
                    format!(
                        "an existing, readable scene file, relative to the campaign file's \
                         directory ({})",
                        e.allowed
                    ),
                )
            })?;
            let v: toml::Value = toml::from_str::<toml::Table>(&text)
                .map(toml::Value::Table)
                .map_err(|e| SpecError::parse(e.to_string()).in_file(&p))?;
            (text, Some(p), v)
        }
        (None, Some(t)) => (String::new(), None, toml::Value::Table(t.clone())),
    };
    // A profile written in the base scene file is relative to that file; in an inline
    // `[base_scene]`, to the campaign file (the file it is written in).
    let mut value = value;
    let written_in = path.as_deref().or(spec_path);
    paths::anchor_profile(&mut value, &dir_of(written_in));
    let locate = |e: SpecError| match &path {
        Some(p) => e.in_file(p),
        None => e.under("base_scene."),
    };
    let base_only = SceneSpec::from_toml_value(value.clone()).map_err(locate)?;
    Scene::build(&base_only).map_err(locate)?;
    Ok(LoadedBase {
        text,
        path,
        value,
        spec: base_only,
    })
}

/// Step 3: applies `[set]`, each override checked against the base alone, then all together.
fn apply_set(spec: &CampaignSpec, base: &LoadedBase) -> Result<FixedBase, SpecError> {
    let base_key = if spec.base.is_some() {
        "base"
    } else {
        "base_scene"
    };
    let mut full_base = toml::Value::try_from(&base.spec)
        .map_err(|e| SpecError::parse(format!("{base_key}: {e}")))?;
    // An optional section the base leaves out still types its keys (integers stay integers).
    if let Some(t) = full_base.as_table_mut()
        && !t.contains_key("aerobraking")
    {
        t.insert(
            "aerobraking".into(),
            crate::observe::aerobraking::AerobrakingSpec::typing_reference(),
        );
    }
    let mut fixed = Vec::new();
    flatten("", &spec.set, &mut fixed);
    // `"run.duration_s"` and `[set.run] duration_s` are one key written twice.
    paths::check_overrides(
        fixed
            .iter()
            .map(|(p, v)| (format!("set.{p:?}"), p.as_str(), show(v))),
        false,
    )?;
    let mut tree = base.value.clone();
    let mut replaced = Vec::new();
    for (path, v) in fixed.iter_mut() {
        let key = format!("set.{path:?}");
        whole_for_integer(&key, path, paths::get(&full_base, path), v, 0.0)?;
        *v = coerce(paths::get(&full_base, path), v.clone());
        if let Err(e) = try_override(&base.value, path, v.clone()) {
            match e {
                None => return Err(unknown_path(&key, path, &full_base)),
                // Cross-field errors (start = "true-anomaly" without the anomaly) and a new
                // section's missing keys ("aerobraking.corridor.low" before its quantity) may
                // be fixed by another `set` entry; the combined check below reports them.
                Some(e) if !e.key.is_empty() || e.allowed.contains("missing field") => {}
                Some(e) => return Err(scene_error(&key, v, e)),
            }
        }
        if let Some(r) = paths::set(&mut tree, path, v.clone()).map_err(|e| e.under("set: "))? {
            replaced.push((path.clone(), r));
        }
    }
    let base_spec = SceneSpec::from_toml_value(tree).map_err(|e| e.under("set → "))?;
    let base_scene = Scene::build(&base_spec).map_err(|e| e.under("set → "))?;
    let base_tree =
        toml::Value::try_from(&base_spec).map_err(|e| SpecError::parse(format!("set: {e}")))?;
    Ok(FixedBase {
        fixed,
        replaced,
        spec: base_spec,
        tree: base_tree,
        strain_limit: base_scene.material.strain_limit,
    })
}

/// Step 7b: no two of `[set]`, the axes and the dispersions override the two keys of an
/// exclusive pair ([`paths::EXCLUSIVE_KEYS`]): each replaces the base scene's other, so the
/// later would silently undo the earlier. (One key in several layers is allowed: a dispersion
/// may scale an axis value.)
fn exclusive_across_layers(
    base: &FixedBase,
    axes: &[Axis],
    dispersions: &[Dispersion],
) -> Result<(), SpecError> {
    let set = base
        .fixed
        .iter()
        .map(|(p, _)| (format!("set.{p:?}"), p.as_str()));
    let axes = axes
        .iter()
        .enumerate()
        .map(|(i, a)| (format!("axes[{i}].path"), a.path.as_str()));
    let draws = dispersions.iter().enumerate().map(|(i, d)| {
        (
            format!("monte_carlo.dispersions[{i}].path"),
            d.path.as_str(),
        )
    });
    paths::check_overrides(
        set.chain(axes)
            .chain(draws)
            .map(|(label, p)| (label, p, format!("{p:?}"))),
        true,
    )
}

/// Step 4: the `[execution]` table.
fn check_execution(ex: &ExecutionSpec) -> Result<(), SpecError> {
    if ex.batch_rows == 0 || ex.batch_rows > 1_000_000 {
        return Err(SpecError::new(
            "execution.batch_rows",
            ex.batch_rows,
            "an integer from 1 to 1000000 (a batch is held in memory)",
        ));
    }
    if !(ex.flush_seconds.is_finite() && ex.flush_seconds > 0.0) {
        return Err(SpecError::new(
            "execution.flush_seconds",
            ex.flush_seconds,
            "a finite number of seconds > 0",
        ));
    }
    Ok(())
}

/// Step 5: the axes, each value typed for its path and checked by building the scene with it
/// alone (a zipped axis's with the same step of its group, [`check_zipped_steps`]).
fn resolve_axes(spec: &CampaignSpec, base: &FixedBase) -> Result<Vec<Axis>, SpecError> {
    let fixed_paths: HashMap<&str, ()> = base.fixed.iter().map(|(p, _)| (p.as_str(), ())).collect();
    let base_tree = &base.tree;
    let mut axes: Vec<Axis> = Vec::new();
    for (i, a) in spec.axes.iter().enumerate() {
        let key = format!("axes[{i}]");
        if let Some(j) = axes.iter().position(|b| b.path == a.path) {
            return Err(SpecError::new(
                format!("{key}.path"),
                format!("{:?}", a.path),
                format!("a path not used by another axis (axes[{j}] has it)"),
            ));
        }
        if fixed_paths.contains_key(a.path.as_str()) {
            return Err(SpecError::new(
                format!("{key}.path"),
                format!("{:?}", a.path),
                "a path not fixed in [set] (an axis overrides the base value itself)",
            ));
        }
        if a.path == SNAP_WINDOWS_PATH {
            return Err(SpecError::new(
                format!("{key}.path"),
                format!("{:?}", a.path),
                "a path that may vary: the snap-load windows name the table's columns, so they \
                 are one setting for the whole campaign (give it in [set] or the base scene)",
            ));
        }
        if let Some(z) = &a.zip
            && z.trim().is_empty()
        {
            return Err(SpecError::new(
                format!("{key}.zip"),
                format!("{z:?}"),
                "a non-empty label",
            ));
        }
        let (kind, raw) = axis_values(&key, a)?;
        let reference = paths::get(base_tree, &a.path);
        for (j, v) in raw.iter().enumerate() {
            // A computed linspace/logspace value may miss an integer by a rounding error.
            let slack = if kind == AxisKind::Values { 0.0 } else { 1e-9 };
            whole_for_integer(
                &format!("{key}.{}[{j}]", kind.as_str()),
                &a.path,
                reference,
                v,
                slack,
            )?;
        }
        let values: Vec<toml::Value> = raw.into_iter().map(|v| coerce(reference, v)).collect();
        if a.zip.is_none() {
            // (A zipped axis's values are checked with its group's, step by step, below.)
            for (j, v) in values.iter().enumerate() {
                let vkey = format!("{key}.{}[{j}]", kind.as_str());
                check_axis_value(base, base_tree, &[], &vkey, &a.path, v, &key)?;
            }
        }
        axes.push(Axis {
            path: a.path.clone(),
            column: params::column_name(&a.path),
            values,
            zip: a.zip.clone(),
            kind,
        });
    }
    check_zipped_steps(base, &axes)?;
    Ok(axes)
}

/// Checks the axis value `v` of `path` (its key `vkey`, the axis's `key`) by building the scene
/// of `base_tree` with `partners` (path, value) and it applied: a valid scene with the base's
/// table layout.
fn check_axis_value(
    base: &FixedBase,
    base_tree: &toml::Value,
    partners: &[(&str, &toml::Value)],
    vkey: &str,
    path: &str,
    v: &toml::Value,
    key: &str,
) -> Result<(), SpecError> {
    let mut tree = base_tree.clone();
    for (p, pv) in partners {
        let _ = paths::set(&mut tree, p, (*pv).clone());
    }
    match try_override(&tree, path, v.clone()) {
        Ok(s) => {
            Scene::build(&s).map_err(|e| scene_error(vkey, v, e))?;
            if SummaryLayout::of(&s) != SummaryLayout::of(&base.spec) {
                return Err(SpecError::new(
                    vkey,
                    show(v),
                    "a value that keeps the table's columns: whether runs estimate \
                     their error (integrator.error_estimate, integrator.accuracy) or \
                     run replicas (run.sensitivity_replicas) is one setting for the \
                     whole campaign (give it in [set] or the base scene)",
                ));
            }
            Ok(())
        }
        Err(None) => Err(unknown_path(&format!("{key}.path"), path, base_tree)),
        Err(Some(e)) => Err(scene_error(vkey, v, e)),
    }
}

/// The zipped axes' values, step by step: step j of a group is its axes' j-th values applied
/// together (a corridor's `low` with its `high`), each axis's value checked with the others of
/// its step. Groups of unequal lengths are left to [`zip_groups`].
fn check_zipped_steps(base: &FixedBase, axes: &[Axis]) -> Result<(), SpecError> {
    for (i, a) in axes.iter().enumerate() {
        let Some(z) = &a.zip else { continue };
        let group: Vec<&Axis> = axes.iter().filter(|b| b.zip.as_ref() == Some(z)).collect();
        let steps = group.iter().map(|b| b.values.len()).min().unwrap_or(0);
        for j in 0..steps.min(a.values.len()) {
            let partners: Vec<(&str, &toml::Value)> = group
                .iter()
                .filter(|b| b.path != a.path)
                .map(|b| (b.path.as_str(), &b.values[j]))
                .collect();
            let key = format!("axes[{i}]");
            let vkey = format!("{key}.{}[{j}]", a.kind.as_str());
            check_axis_value(
                base,
                &base.tree,
                &partners,
                &vkey,
                &a.path,
                &a.values[j],
                &key,
            )?;
        }
    }
    Ok(())
}

/// Step 6: the product factors (a zip group is one factor, at its first axis's position)
/// and their lengths.
fn zip_groups(axes: &[Axis]) -> Result<(Vec<Vec<usize>>, Vec<u64>), SpecError> {
    let mut factors: Vec<Vec<usize>> = Vec::new();
    let mut group_of: BTreeMap<String, usize> = BTreeMap::new();
    for (i, a) in axes.iter().enumerate() {
        match &a.zip {
            None => factors.push(vec![i]),
            Some(z) => match group_of.get(z) {
                Some(&f) => {
                    let first = factors[f][0];
                    if axes[first].values.len() != a.values.len() {
                        return Err(SpecError::new(
                            format!("axes[{i}].zip"),
                            format!("{z:?} ({} values)", a.values.len()),
                            format!(
                                "axes zipped together have equal lengths: axes[{first}] ({}) has {} values",
                                axes[first].path,
                                axes[first].values.len()
                            ),
                        ));
                    }
                    factors[f].push(i);
                }
                None => {
                    group_of.insert(z.clone(), factors.len());
                    factors.push(vec![i]);
                }
            },
        }
    }
    let factor_lens = factors
        .iter()
        .map(|f| axes[f[0]].values.len() as u64)
        .collect();
    Ok((factors, factor_lens))
}

/// Step 1b: the run count as written, from the axis lengths and the sample count alone, so
/// that a campaign of 10³⁰ runs is refused before any axis value's scene is built (issue 33).
///
/// A zip group counts its shortest member (unequal lengths are an error of step 6), an axis
/// without exactly one of `values`/`linspace`/`logspace` counts 1 (an error of step 5): the
/// result is a lower bound of the resolved count, so nothing refused here would pass later.
/// Returns the bound when it is at most [`MAX_RUNS`].
fn declared_run_count(spec: &CampaignSpec) -> Result<u64, SpecError> {
    let len = |a: &AxisSpec| -> u64 {
        match (&a.values, &a.linspace, &a.logspace) {
            (Some(v), None, None) => v.len() as u64,
            (None, Some(r), None) | (None, None, Some(r)) => r.num,
            _ => 1,
        }
        .max(1)
    };
    let mut zipped: BTreeMap<&str, u64> = BTreeMap::new();
    let mut factors: Vec<u64> = Vec::new();
    for a in &spec.axes {
        match &a.zip {
            None => factors.push(len(a)),
            Some(z) => {
                let n = zipped.entry(z.as_str()).or_insert(u64::MAX);
                *n = (*n).min(len(a));
            }
        }
    }
    factors.extend(zipped.into_values());
    factors.push(spec.monte_carlo.as_ref().map_or(1, |m| m.samples.max(1)));
    let exact = factors
        .iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .filter(|&n| n <= MAX_RUNS);
    exact.ok_or_else(|| too_many_runs(factors.iter().map(|&n| n as f64).product()))
}

/// The error of a campaign of `runs` runs, more than [`MAX_RUNS`].
fn too_many_runs(runs: f64) -> SpecError {
    SpecError::new(
        "axes",
        format!("{runs:.3e} runs (the product of the axis lengths and monte_carlo.samples)"),
        format!("at most {MAX_RUNS} runs in one campaign (split it into several)"),
    )
}

/// Step 7: the Monte-Carlo section: the samples per grid point and the dispersions.
fn resolve_monte_carlo(
    mc: Option<&MonteCarloSpec>,
    axes: &[Axis],
    base_tree: &toml::Value,
) -> Result<(u64, Vec<Dispersion>), SpecError> {
    let Some(mc) = mc else {
        return Ok((1, Vec::new()));
    };
    if mc.samples == 0 {
        return Err(SpecError::new(
            "monte_carlo.samples",
            0,
            "an integer >= 1 (samples per grid point)",
        ));
    }
    if mc.dispersions.is_empty() {
        return Err(SpecError::new(
            "monte_carlo.dispersions",
            "[]",
            "at least one [[monte_carlo.dispersions]] table",
        ));
    }
    let axis_paths: HashMap<&str, ()> = axes.iter().map(|a| (a.path.as_str(), ())).collect();
    let mut dispersions: Vec<Dispersion> = Vec::new();
    for (i, d) in mc.dispersions.iter().enumerate() {
        let key = format!("monte_carlo.dispersions[{i}]");
        if let Some(j) = dispersions.iter().position(|x| x.path == d.path) {
            return Err(SpecError::new(
                format!("{key}.path"),
                format!("{:?}", d.path),
                format!("a path not dispersed twice (monte_carlo.dispersions[{j}] has it)"),
            ));
        }
        dispersions.push(resolve_dispersion(&key, d, &axis_paths, base_tree)?);
    }
    Ok((mc.samples, dispersions))
}

/// One dispersion: its law, and a check that its path is a numeric scene parameter that can
/// be offset or scaled (or set, for `absolute`).
fn resolve_dispersion(
    key: &str,
    d: &DispersionSpec,
    axis_paths: &HashMap<&str, ()>,
    base_tree: &toml::Value,
) -> Result<Dispersion, SpecError> {
    let law = Law::new(
        key,
        d.distribution.as_str(),
        LawParams {
            mean: d.mean,
            sigma: d.sigma,
            low: d.low,
            high: d.high,
        },
    )?;
    let path_key = format!("{key}.path");
    let reference = paths::get(base_tree, &d.path);
    let base_num = match reference {
        Some(toml::Value::Float(f)) => Some(*f),
        Some(toml::Value::Integer(i)) => Some(*i as f64),
        Some(other) if !other.is_table() => {
            return Err(SpecError::new(
                path_key,
                format!("{:?} (= {})", d.path, show(other)),
                "a numeric scene parameter",
            ));
        }
        _ => None,
    };
    if base_num.is_none() && d.apply != Apply::Absolute && !axis_paths.contains_key(d.path.as_str())
    {
        // Either not a parameter at all, or an optional one without a value.
        if try_override(base_tree, &d.path, toml::Value::Float(law.center()))
            .is_err_and(|e| e.is_none())
        {
            return Err(unknown_path(&path_key, &d.path, base_tree));
        }
        return Err(SpecError::new(
            format!("{key}.apply"),
            format!("{:?}", d.apply.as_str()),
            format!(
                "\"absolute\": the base scene has no value of `{}` to {}",
                d.path,
                if d.apply == Apply::Offset {
                    "offset"
                } else {
                    "scale"
                }
            ),
        ));
    }
    let integer = matches!(reference, Some(toml::Value::Integer(_)));
    let center = law.center();
    let probe = match (d.apply, base_num) {
        (Apply::Offset, Some(b)) => b + center,
        (Apply::Factor, Some(b)) => b * center,
        _ => center,
    };
    let probe = if integer {
        toml::Value::Integer(probe.round() as i64)
    } else {
        toml::Value::Float(probe)
    };
    match try_override(base_tree, &d.path, probe) {
        Ok(_) => {}
        Err(None) => return Err(unknown_path(&path_key, &d.path, base_tree)),
        // A type error means the path does not take numbers.
        Err(Some(e)) if e.key.is_empty() => {
            return Err(SpecError::new(
                path_key,
                format!("{:?}", d.path),
                format!("a numeric scene parameter ({})", e.allowed),
            ));
        }
        // The central value being out of range is a property of the draws, which become
        // `invalid_parameters` rows.
        Err(Some(_)) => {}
    }
    Ok(Dispersion {
        path: d.path.clone(),
        column: params::column_name(&d.path),
        law,
        apply: d.apply,
        integer,
    })
}

/// Step 8: the columns of a row: run_id, grid_index, sample, the core parameters, then every
/// other varied, dispersed or fixed path, then the summary. Returns the parameter columns and
/// all columns; column names must be distinct.
fn row_columns(
    base: &FixedBase,
    axes: &[Axis],
    dispersions: &[Dispersion],
) -> Result<(Vec<ParamColumn>, Vec<ColumnSpec>), SpecError> {
    let base_tree = &base.tree;
    let mut params: Vec<ParamColumn> = Vec::new();
    let mut push_param = |path: &str| {
        if !params.iter().any(|p| p.path == path) {
            let dtype = params::column_spec(base_tree, path).dtype;
            params.push(ParamColumn {
                path: path.to_string(),
                dtype,
            });
        }
    };
    for (p, _, _) in params::CORE_PARAMETERS {
        push_param(p);
    }
    for a in axes {
        push_param(&a.path);
    }
    for d in dispersions {
        push_param(&d.path);
    }
    for (p, _) in &base.fixed {
        push_param(p);
    }
    let mut columns = vec![
        ColumnSpec::new(
            "run_id",
            DType::U64,
            "1",
            "run index 0..n-1 (grid_index * samples + sample)",
        ),
        ColumnSpec::new(
            "grid_index",
            DType::U64,
            "1",
            "grid point, row-major over the axes (first axis slowest)",
        ),
        ColumnSpec::new(
            "sample",
            DType::U64,
            "1",
            "Monte-Carlo sample at the grid point (0 without Monte Carlo)",
        ),
    ];
    for p in &params {
        let mut c = params::column_spec(base_tree, &p.path);
        c.dtype = p.dtype;
        columns.push(c);
    }
    columns.extend(crate::table::schema::summary_specs_for(&SummaryLayout::of(
        &base.spec,
    )));
    let mut seen: HashMap<&str, ()> = HashMap::new();
    for c in &columns {
        if seen.insert(c.name.as_str(), ()).is_some() {
            return Err(SpecError::new(
                "axes",
                format!("column {:?}", c.name),
                "parameter paths whose column names differ from each other and from the summary columns",
            ));
        }
    }
    Ok((params, columns))
}

impl Campaign {
    /// Reads and validates a campaign file.
    pub fn from_file(path: &Path) -> Result<Campaign, SpecError> {
        let text = crate::input::read_spec_text(path, "campaign file")?;
        Campaign::from_text(&text, Some(path))
    }

    /// Validates a campaign given as text; `path` (when given) names it in errors and anchors
    /// a relative `base`.
    pub fn from_text(text: &str, path: Option<&Path>) -> Result<Campaign, SpecError> {
        let root = toml::from_str::<toml::Table>(text)
            .map_err(|e| SpecError::parse(e.to_string()))
            .map_err(|e| match path {
                Some(p) => e.in_file(p),
                None => e,
            })?;
        Campaign::from_value(root, text, path)
    }

    /// Validates a campaign already parsed from TOML: `root` is the file's top-level table,
    /// possibly without tables that are not the campaign's (a sizing spec's `[sizing]`);
    /// `text` is the file as written, kept as [`Campaign::spec_text`] and hashed into
    /// [`Campaign::spec_hash`]; `path` as in [`Campaign::from_text`].
    pub(crate) fn from_value(
        root: toml::Table,
        text: &str,
        path: Option<&Path>,
    ) -> Result<Campaign, SpecError> {
        let r = Self::resolve(toml::Value::Table(root), text, path);
        match path {
            Some(p) => r.map_err(|e| if e.file.is_none() { e.in_file(p) } else { e }),
            None => r,
        }
    }

    /// The validation, step by step: spec, base scene, `[set]`, execution, axes, zip groups,
    /// Monte Carlo, columns, then the grid points' scenes.
    fn resolve(
        root: toml::Value,
        text: &str,
        spec_path: Option<&Path>,
    ) -> Result<Campaign, SpecError> {
        wrong_kind_of_file(&root)?;
        let mut spec = parse_spec(&root)?;
        anchor_profiles(&mut spec, &dir_of(spec_path));
        declared_run_count(&spec)?;
        let name = campaign_name(&spec, spec_path)?;
        let loaded = load_base(&spec, spec_path)?;
        let base = apply_set(&spec, &loaded)?;
        check_execution(&spec.execution)?;
        let axes = resolve_axes(&spec, &base)?;
        let (factors, factor_lens) = zip_groups(&axes)?;
        // Bounded by `declared_run_count`: the resolved lengths are the declared ones.
        let product = |lens: &[u64]| lens.iter().map(|&n| n as f64).product::<f64>();
        let grid_points = factor_lens
            .iter()
            .try_fold(1u64, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| too_many_runs(product(&factor_lens)))?;
        let (samples, dispersions) =
            resolve_monte_carlo(spec.monte_carlo.as_ref(), &axes, &base.tree)?;
        exclusive_across_layers(&base, &axes, &dispersions)?;
        let run_count = grid_points
            .checked_mul(samples)
            .filter(|&n| n <= MAX_RUNS)
            .ok_or_else(|| too_many_runs(grid_points as f64 * samples as f64))?;
        let (params, columns) = row_columns(&base, &axes, &dispersions)?;
        let layout = SummaryLayout::of(&base.spec);
        let campaign = Campaign {
            name,
            seed: spec.seed,
            spec_text: text.to_string(),
            spec_hash: spec_hash(text, &loaded.text),
            base_text: loaded.text,
            base_path: loaded.path,
            base_tree: base.tree,
            base_spec: base.spec,
            fixed: base.fixed,
            axes,
            factors,
            factor_lens,
            dispersions,
            samples,
            grid_points,
            run_count,
            params,
            columns,
            layout,
            batch_rows: spec.execution.batch_rows as usize,
            flush_seconds: spec.execution.flush_seconds,
            strain_limit: base.strain_limit,
            replaced: base.replaced,
        };
        campaign.check_grid()?;
        Ok(campaign)
    }

    /// Step 9: builds every grid point's scene (when there are at most [`GRID_BUILD_LIMIT`]
    /// and more than one axis), reporting the first failing point.
    fn check_grid(&self) -> Result<(), SpecError> {
        if self.axes.len() < 2 || self.grid_points > GRID_BUILD_LIMIT {
            return Ok(());
        }
        let failure = (0..self.grid_points).into_par_iter().find_map_first(|g| {
            let tree = self.grid_tree(g);
            let r = SceneSpec::from_toml_value(tree).and_then(|s| Scene::build(&s).map(|_| ()));
            r.err().map(|e| (g, e))
        });
        match failure {
            None => Ok(()),
            Some((g, e)) => {
                let coords = self.grid_coordinates(g);
                let mut parts = Vec::new();
                for (f, &k) in self.factors.iter().zip(&coords) {
                    for &i in f {
                        let a = &self.axes[i];
                        parts.push(format!("axes[{i}] {} = {}", a.path, show(&a.values[k])));
                    }
                }
                let key = format!("grid point {g} ({})", parts.join(", "));
                Err(if e.key.is_empty() {
                    SpecError::new(key, "", e.allowed)
                } else {
                    e.under(&format!("{key} → "))
                })
            }
        }
    }

    /// Campaign name (the spec's `name`, else the file stem).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Campaign seed: run `i` draws from stream `i` of ChaCha8 seeded with it.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The campaign file exactly as given.
    pub fn spec_text(&self) -> &str {
        &self.spec_text
    }

    /// SHA-256 (hex) of the campaign text followed by the base scene text.
    pub fn spec_hash(&self) -> &str {
        &self.spec_hash
    }

    /// The base scene file's text (empty for an inline `[base_scene]`).
    pub(crate) fn base_text(&self) -> &str {
        &self.base_text
    }

    /// The base scene file's path (none for an inline `[base_scene]`).
    pub fn base_path(&self) -> Option<&Path> {
        self.base_path.as_deref()
    }

    /// The base scene with `[set]` applied, as a full TOML tree (every default written out).
    pub(crate) fn base_tree(&self) -> &toml::Value {
        &self.base_tree
    }

    /// The base scene with `[set]` applied.
    pub(crate) fn base_spec(&self) -> &SceneSpec {
        &self.base_spec
    }

    /// `[set]` as (path, value), in file order, typed like the base values.
    pub fn fixed(&self) -> &[(String, toml::Value)] {
        &self.fixed
    }

    /// (`[set]` key, the exclusive key of the base scene it replaced, [`paths::set`]).
    pub fn replaced(&self) -> &[(String, &'static str)] {
        &self.replaced
    }

    /// Grid axes in file order.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Dispersions in draw order (none without Monte Carlo).
    pub fn dispersions(&self) -> &[Dispersion] {
        &self.dispersions
    }

    /// Samples per grid point K (1 without Monte Carlo).
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Grid points: the product of the axis lengths, a zip group counted once.
    pub fn grid_points(&self) -> u64 {
        self.grid_points
    }

    /// Runs: grid points × K.
    pub fn run_count(&self) -> u64 {
        self.run_count
    }

    /// Parameter columns, in table order (core parameters first).
    pub fn params(&self) -> &[ParamColumn] {
        &self.params
    }

    /// Every column of a row, in order.
    pub fn columns(&self) -> &[ColumnSpec] {
        &self.columns
    }

    /// The shape of the summary columns (snap-load windows, assessment columns).
    pub fn layout(&self) -> &SummaryLayout {
        &self.layout
    }

    /// The columns of the axis parameters, in axis order.
    pub(crate) fn axis_columns(&self) -> Vec<ColumnSpec> {
        self.axes
            .iter()
            .map(|a| params::column_spec(&self.base_tree, &a.path))
            .collect()
    }

    /// Rows per part file.
    pub fn batch_rows(&self) -> usize {
        self.batch_rows
    }

    /// Part-file age limit [s].
    pub fn flush_seconds(&self) -> f64 {
        self.flush_seconds
    }

    /// Strain limit of the base scene's material.
    pub fn strain_limit(&self) -> f64 {
        self.strain_limit
    }

    /// Index into each product factor of a grid point (row-major, first factor slowest).
    fn grid_coordinates(&self, grid_index: u64) -> Vec<usize> {
        let mut coords = vec![0usize; self.factor_lens.len()];
        let mut rest = grid_index;
        for (k, &n) in self.factor_lens.iter().enumerate().rev() {
            coords[k] = (rest % n) as usize;
            rest /= n;
        }
        coords
    }

    /// The scene tree of a grid point: the base with every axis value applied.
    pub fn grid_tree(&self, grid_index: u64) -> toml::Value {
        let mut tree = self.base_tree.clone();
        for (factor, &k) in self.factors.iter().zip(&self.grid_coordinates(grid_index)) {
            for &i in factor {
                let a = &self.axes[i];
                // Paths were checked during validation; a set cannot fail on the same base.
                let _ = paths::set(&mut tree, &a.path, a.values[k].clone());
            }
        }
        tree
    }

    /// The cells of the axis parameters at a grid point, in [`Campaign::axis_columns`] order.
    pub(crate) fn axis_cells(&self, grid_index: u64) -> Vec<Value> {
        let tree = self.grid_tree(grid_index);
        self.axis_columns()
            .iter()
            .zip(&self.axes)
            .map(|(c, a)| params::cell(&tree, &a.path, c.dtype))
            .collect()
    }

    /// Whether the campaign draws samples.
    pub(crate) fn is_monte_carlo(&self) -> bool {
        !self.dispersions.is_empty()
    }

    /// `"monte_carlo"` or `"grid"`.
    pub fn kind(&self) -> &'static str {
        if self.is_monte_carlo() {
            "monte_carlo"
        } else {
            "grid"
        }
    }

    /// Column names of the varied and dispersed parameters.
    pub fn varied(&self) -> Vec<String> {
        let mut v: Vec<String> = self.axes.iter().map(|a| a.column.clone()).collect();
        for d in &self.dispersions {
            if !v.contains(&d.column) {
                v.push(d.column.clone());
            }
        }
        v
    }

    /// Index of a column by name.
    pub(crate) fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
}
