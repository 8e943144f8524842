//! `aerotether check`: a readable description of a validated campaign and an estimate of its
//! cost, from the scenes of a few sample runs (node-steps) and one timed calibration run.

use std::fmt::Write as _;
use std::time::Instant;

use super::expand::expand;
use super::spec::Campaign;
use crate::input::show;
use crate::run::run_scene;
use crate::scene::Scene;
use crate::stepper::Workspace;

/// Scenes sampled for the node-step average.
const SAMPLE_RUNS: u64 = 64;
/// Most node-steps timed by the calibration run (the scene is cut short beyond).
const CALIBRATION_BUDGET: u64 = 2_000_000;

/// A sampled run's scene size.
#[derive(Debug, Clone)]
pub struct SampleScene {
    /// Run id.
    pub run_id: u64,
    /// Nodes, steps and step, or why the scene is invalid.
    pub scene: Result<(usize, u64, f64), String>,
}

/// The cost estimate.
#[derive(Debug, Clone)]
pub struct Estimate {
    /// First, middle and last run.
    pub shown: Vec<SampleScene>,
    /// Runs whose scenes were sampled.
    pub sampled: u64,
    /// Of those, invalid.
    pub sampled_invalid: u64,
    /// The first invalid sampled run: its id and why.
    pub first_invalid: Option<(u64, String)>,
    /// Mean node-steps per (valid) run.
    pub mean_node_steps: f64,
    /// Estimated node-steps of the whole campaign.
    pub total_node_steps: f64,
    /// Calibration: (run id, node-steps run, wall seconds, whether cut short).
    pub calibration: Option<(u64, u64, f64, bool)>,
    /// Measured per-run cost besides stepping (expansion, scene build, row) [s].
    pub setup_seconds: Option<f64>,
    /// Estimated CPU seconds.
    pub cpu_seconds: Option<f64>,
    /// Estimated wall seconds on `threads`.
    pub wall_seconds: Option<f64>,
    /// Threads assumed.
    pub threads: usize,
    /// Whether the estimate is an upper bound (multi-pass runs, [`planned_steps`]).
    pub upper_bound: bool,
}

fn scene_of(c: &Campaign, run_id: u64) -> Result<Scene, String> {
    let p = expand(c, run_id);
    match p.spec {
        Ok(s) => Scene::build(&s).map_err(|e| e.to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// The steps a run of `s` is planned to take: its `steps`, or for a multi-pass scene
/// (`[aerobraking]`) an upper bound, `max_passes` periods of the start orbit (a campaign that
/// reaches its target or loses its tether takes fewer; each pass's orbit is shorter), each
/// pass with the predictor's own flights on top, one start period each (each stops soon
/// after the periapse ahead): the look-ahead's, and the shooting predictor's trials
/// ([`crate::observe::aerobraking::SHOOTING_TRIALS`]).
fn planned_steps(s: &Scene) -> u64 {
    match &s.source.aerobraking {
        Some(a) => {
            use crate::observe::aerobraking::{Predictor, SHOOTING_TRIALS};
            let flights = match a.corridor.as_ref().map(|c| c.predictor) {
                None | Some(Predictor::Periapse) => 1.0,
                Some(Predictor::LookAhead) => 2.0,
                Some(Predictor::Shooting) => 2.0 + SHOOTING_TRIALS as f64,
            };
            (flights * a.max_passes as f64 * (s.period / s.dt).ceil()).min(1e15) as u64
        }
        None => s.steps,
    }
}

/// Samples scenes and times one calibration run.
pub fn estimate(c: &Campaign, threads: usize) -> Estimate {
    let n = c.run_count();
    let mut shown_ids = vec![0, n / 2, n.saturating_sub(1)];
    shown_ids.dedup();
    let shown: Vec<SampleScene> = shown_ids
        .iter()
        .filter(|&&id| id < n)
        .map(|&id| SampleScene {
            run_id: id,
            scene: scene_of(c, id).map(|s| (s.nodes(), planned_steps(&s), s.dt)),
        })
        .collect();

    let k = SAMPLE_RUNS.min(n);
    let mut total = 0.0;
    let mut valid = 0u64;
    let mut invalid = 0u64;
    let mut first_invalid = None;
    let mut calib_scene: Option<(u64, Scene)> = None;
    for i in 0..k {
        let id = if k <= 1 { 0 } else { i * (n - 1) / (k - 1) };
        match scene_of(c, id) {
            Ok(s) => {
                total += s.nodes() as f64 * planned_steps(&s) as f64;
                valid += 1;
                if calib_scene.is_none() {
                    calib_scene = Some((id, s));
                }
            }
            Err(e) => {
                invalid += 1;
                first_invalid.get_or_insert((id, e));
            }
        }
    }
    let mean = if valid > 0 { total / valid as f64 } else { 0.0 };
    let total_node_steps = mean * n as f64 * (valid as f64 / k.max(1) as f64);

    let calibration = calib_scene.map(|(id, mut s)| {
        let full = s.nodes() as u64 * planned_steps(&s);
        let cut = full > CALIBRATION_BUDGET;
        if cut {
            s.steps = (CALIBRATION_BUDGET / s.nodes() as u64).max(1);
            let per_pass = s.nodes() as f64 * (s.period / s.dt).ceil();
            if let Some(a) = &mut s.source.aerobraking {
                // As many passes as the budget allows (at least one).
                a.max_passes = ((CALIBRATION_BUDGET as f64 / per_pass) as u32).max(1);
            }
        }
        s.source.output.timeseries_every = 0;
        let mut ws = Workspace::new();
        let t = Instant::now();
        let out = run_scene(&s, &mut ws);
        let wall = t.elapsed().as_secs_f64();
        (
            id,
            s.nodes() as u64 * out.summary.work.steps.max(1),
            wall,
            cut,
        )
    });
    // Per-run cost besides stepping: expansion (TOML tree, deserialisation), the scene build and
    // the row; it dominates campaigns of tiny runs. Timed on whole runs when they are cheap.
    let setup = calibration.map(|(id, _, wall, cut)| {
        let reps = 5;
        let t = Instant::now();
        if !cut && wall < 0.02 {
            let mut ws = Workspace::new();
            for _ in 0..reps {
                let _ = std::hint::black_box(super::exec::run_one(c, id, &mut ws));
            }
            (t.elapsed().as_secs_f64() / reps as f64 - wall).max(0.0)
        } else {
            for _ in 0..reps {
                let _ = std::hint::black_box(scene_of(c, id));
            }
            t.elapsed().as_secs_f64() / reps as f64
        }
    });
    let per_node_step = calibration.map(|(_, ns, wall, _)| wall / ns as f64);
    let cpu = per_node_step
        .zip(setup)
        .map(|(t, s)| t * total_node_steps + s * n as f64);
    Estimate {
        shown,
        sampled: k,
        sampled_invalid: invalid,
        first_invalid,
        mean_node_steps: mean,
        total_node_steps,
        calibration,
        setup_seconds: setup,
        cpu_seconds: cpu,
        wall_seconds: cpu.map(|c| c / threads.max(1) as f64),
        threads,
        upper_bound: c.layout().aerobraking,
    }
}

fn duration(s: f64) -> String {
    if s < 1.0 {
        format!("{:.1} ms", s * 1e3)
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The campaign as `check` prints it.
pub(crate) fn describe(c: &Campaign) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "campaign     {} (spec hash {})", c.name(), c.spec_hash());
    match c.base_path() {
        Some(p) => {
            let _ = writeln!(s, "base scene   {}", p.display());
        }
        None => {
            let _ = writeln!(s, "base scene   inline [base_scene]");
        }
    }
    let _ = writeln!(
        s,
        "runs         {} = {} grid points x {} samples ({})",
        c.run_count(),
        c.grid_points(),
        c.samples(),
        c.kind()
    );
    let _ = writeln!(s, "seed         {}", c.seed());
    for (p, v) in c.fixed() {
        let replaced = c
            .replaced()
            .iter()
            .find(|(k, _)| k == p)
            .map(|(_, r)| format!(" (replaces {r} of the base scene)"))
            .unwrap_or_default();
        let _ = writeln!(s, "set          {p} = {}{replaced}", show(v));
    }
    for (i, a) in c.axes().iter().enumerate() {
        let _ = writeln!(
            s,
            "axes[{i}]      {} -> column {}: {} values ({:?}), {} .. {}{}",
            a.path,
            a.column,
            a.values.len(),
            a.kind,
            a.values.first().map(show).unwrap_or_default(),
            a.values.last().map(show).unwrap_or_default(),
            a.zip
                .as_ref()
                .map(|z| format!(", zip {z:?}"))
                .unwrap_or_default()
        );
    }
    for (i, d) in c.dispersions().iter().enumerate() {
        let _ = writeln!(
            s,
            "dispersion {i} {} -> column {}: {} {}{}",
            d.path,
            d.column,
            d.apply.as_str(),
            d.law.describe(),
            if d.integer { " (rounded)" } else { "" }
        );
    }
    let _ = writeln!(
        s,
        "columns      {} (run_id, grid_index, sample, {} parameters, {} summary)",
        c.columns().len(),
        c.params().len(),
        c.columns().len() - 3 - c.params().len()
    );
    let _ = writeln!(
        s,
        "batching     {} rows per part file, or every {} s",
        c.batch_rows(),
        c.flush_seconds()
    );
    s
}

/// Axes with more values than this have only their first and last value checked by
/// [`warnings`].
const WARN_ALL_VALUES: usize = 1000;

/// The plausibility warnings of a campaign ([`crate::scene::plausible`]): those of the base
/// scene (with `[set]`), then, per axis, of each axis value applied alone to the base (only the
/// first and last when the axis has more than [`WARN_ALL_VALUES`]), one line per axis and key
/// with the number of values it concerns. Monte-Carlo draws are not checked.
pub fn warnings(c: &Campaign) -> Vec<String> {
    let of = |tree: toml::Value| -> Vec<crate::scene::plausible::Warning> {
        crate::scene::SceneSpec::from_toml_value(tree)
            .ok()
            .and_then(|spec| {
                Scene::build(&spec)
                    .ok()
                    .map(|s| crate::scene::plausible::warnings(&spec, s.tether_mass))
            })
            .unwrap_or_default()
    };
    let base = of(c.base_tree().clone());
    let mut out: Vec<String> = base.iter().map(|w| format!("base scene: {w}")).collect();
    for (i, a) in c.axes().iter().enumerate() {
        let n = a.values.len();
        let picked: Vec<usize> = if n <= WARN_ALL_VALUES {
            (0..n).collect()
        } else {
            vec![0, n - 1]
        };
        // (key, first warning, values it concerns), in first-seen order.
        let mut found: Vec<(String, String, usize)> = Vec::new();
        for &j in &picked {
            let mut tree = c.base_tree().clone();
            if crate::scene::paths::set(&mut tree, &a.path, a.values[j].clone()).is_err() {
                continue;
            }
            for w in of(tree) {
                if base.iter().any(|b| b.key == w.key) {
                    continue;
                }
                match found.iter_mut().find(|(k, _, _)| *k == w.key) {
                    Some(f) => f.2 += 1,
                    None => found.push((
                        w.key.clone(),
                        format!("axes[{i}] {} = {}: {w}", a.path, show(&a.values[j])),
                        1,
                    )),
                }
            }
        }
        for (_, first, count) in found {
            out.push(if count > 1 {
                format!("{first} (and {} more of the axis's values)", count - 1)
            } else {
                first
            });
        }
    }
    out
}

impl Estimate {
    /// The estimate of `factor` runs for each run of the campaign (a study's search): node-steps
    /// and times multiplied, the sampled scenes and the calibration kept.
    pub fn scaled(mut self, factor: f64) -> Estimate {
        self.total_node_steps *= factor;
        self.cpu_seconds = self.cpu_seconds.map(|c| c * factor);
        self.wall_seconds = self.wall_seconds.map(|w| w * factor);
        self
    }

    /// The estimate as `check` prints it.
    pub(crate) fn render(&self) -> String {
        let mut s = String::new();
        for sc in &self.shown {
            match &sc.scene {
                Ok((nodes, steps, dt)) => {
                    let _ = writeln!(
                        s,
                        "run {:<8} {nodes} nodes, {steps} steps of {dt:.4} s ({:.3e} node-steps)",
                        sc.run_id,
                        (*nodes as u64 * steps) as f64
                    );
                }
                Err(e) => {
                    let _ = writeln!(s, "run {:<8} invalid parameters: {e}", sc.run_id);
                }
            }
        }
        if self.sampled_invalid > 0 {
            let _ = writeln!(
                s,
                "sampled      {} of {} sampled runs have invalid parameters (they become invalid_parameters rows)",
                self.sampled_invalid, self.sampled
            );
        }
        let _ = writeln!(
            s,
            "cost         {:.3e} node-steps in all ({:.3e} per run, from {} sampled runs)",
            self.total_node_steps, self.mean_node_steps, self.sampled
        );
        match (self.calibration, self.cpu_seconds, self.wall_seconds) {
            (Some((id, ns, wall, cut)), Some(cpu), Some(w)) => {
                let _ = writeln!(
                    s,
                    "calibration  run {id}: {ns} node-steps in {:.4} s ({:.1} ns per node-step{})",
                    wall,
                    wall / ns as f64 * 1e9,
                    if cut {
                        ", first part of the run only"
                    } else {
                        ""
                    }
                );
                if let Some(setup) = self.setup_seconds {
                    let _ = writeln!(
                        s,
                        "setup        {:.1} us per run (expansion, scene build, row)",
                        setup * 1e6
                    );
                }
                let _ = writeln!(
                    s,
                    "estimate     {}{} CPU, {} wall on {} threads{}",
                    if self.upper_bound { "at most " } else { "" },
                    duration(cpu),
                    duration(w),
                    self.threads,
                    if self.upper_bound {
                        " (multi-pass: every run taken to aerobraking.max_passes periods of its \
                         start orbit, with every look-ahead and trial flight of the corridor's \
                         predictor a period more; a campaign that reaches its target or loses \
                         its tether stops sooner)"
                    } else {
                        ""
                    }
                );
            }
            _ => {
                let _ = writeln!(s, "estimate     (no valid sample scene to time)");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A multi-pass run's planned steps bound what it may step: its passes at the start
    /// orbit's period, and each pass's predictor flights (none, the look-ahead's, the
    /// look-ahead's and the shooting trials') a period each.
    #[test]
    fn multi_pass_plans_count_the_predictors_flights() {
        let plan = |extra: &[(&str, &str)]| {
            let mut sets = vec![
                ("integrator.accuracy", "0.0"),
                ("aerobraking.target_apoapse_altitude_m", "1.0"),
                ("aerobraking.max_passes", "7"),
            ];
            sets.extend_from_slice(extra);
            let spec = crate::problems::scene_with(crate::problems::PAPER_AEROBRAKING, &sets);
            let s = Scene::build(&spec).expect("scene");
            (planned_steps(&s), (s.period / s.dt).ceil() as u64)
        };
        let (none, per) = plan(&[]);
        assert_eq!(none, 7 * per);
        let corridor = |p: &'static str| {
            plan(&[
                ("aerobraking.corridor.quantity", "\"peak_strain_pass\""),
                ("aerobraking.corridor.low", "0.001"),
                ("aerobraking.corridor.high", "0.002"),
                ("aerobraking.corridor.predictor", p),
            ])
            .0
        };
        assert_eq!(corridor("\"periapse\""), 7 * per);
        assert_eq!(corridor("\"look-ahead\""), 2 * 7 * per);
        assert_eq!(
            corridor("\"shooting\""),
            (2 + crate::observe::aerobraking::SHOOTING_TRIALS as u64) * 7 * per
        );
    }
}
