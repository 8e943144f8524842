//! How far a run's outputs can be trusted, measured by the run itself (issue 15): an error
//! estimate from a second step size, a mesh error estimate from a second segment count
//! (issue 34), an accuracy target met by halving the step and doubling the segments, and the
//! chaotic spread over replicas with a moved initial periapse.
//!
//! # Error estimate (`integrator.error_estimate`)
//!
//! Every scheme of the stepper is second order (NUMERICS §1–2; measured in
//! `tests/convergence_reference.rs`), so an output computed with step `h` is `q(h) ≈ q* + C h²`.
//! Two runs with steps `h` (reported) and `h'` give `C = (q(h') − q(h))/(h'² − h²)` and the
//! error of the reported value
//!
//! ```text
//! e(h) = |q(h) − q(h')| · h² / |h'² − h²|          (Richardson, order p = 2)
//! ```
//!
//! — `|q(h) − q(2h)|/3` for the usual coarse partner `h' = 2h`, which costs half a run (+50 %).
//! When twice the step is beyond the explicit modes' limits of NUMERICS §2 ([`coarse_viable`]:
//! the converged mode at its automatic step, Ω ≈ 1.23 at the true frequency, is one) or the
//! coarse run does not end `ok`, the partner is `h' = h/2` instead (`e = 4/3 |q(h) − q(h/2)|`,
//! +200 %), and the row still reports the value at `h`. Counts
//! (`slack_events_pass`) get the plain difference `|n(h) − n(h')|`: a count has no error
//! expansion.
//!
//! Caveat: the estimate assumes the asymptotic h² regime. Through slack/taut kinks, or when
//! the coarse step no longer resolves the axial modes, the order drops and the estimate is only
//! an indication (`docs/accuracy.md` measures when it holds).
//!
//! # Accuracy target (`integrator.accuracy = ε`)
//!
//! The step is halved (at most `integrator.max_refinements` times) until every estimate listed
//! in `integrator.accuracy_on` is ≤ ε·|q|, and the row reports the finest run (`dt_s` is the
//! step it settled on, `refinements` the halvings). A refined run's estimate is the larger of
//! its own pair's (`h/2ᵏ` against `h/2ᵏ⁻¹`) and the previous pair's (`h/2ᵏ⁻¹` against
//! `h/2ᵏ⁻²`): two consecutive pairs must agree. In the asymptotic regime this overstates the
//! error up to 4× (one halving more than needed); through slack it is what keeps an accidental
//! agreement from passing for convergence: the whole-run peak strain can jump between two snap
//! events as the step changes, and two neighbouring runs that catch the same event agree
//! (`paper_benchmark`: the peak is at t ≈ 2160 s at dt = 1.69 and 0.85 s, 12 % below the
//! converged value at t ≈ 18 370 s of every finer step). A row that hits the cap keeps
//! `accuracy_met = false` and the estimate it reached.
//!
//! # Mesh error (`integrator.mesh_error_estimate`) and the mesh target
//!
//! A partner run with ⌊N/2⌋ or 2N segments gives Richardson in the segment length `h = L/N`
//! at order 2 (measured: docs/accuracy.md, "Mesh error") for the outputs that converge in N
//! ([`Estimated::converges_in_segments`]); the others get none. With an accuracy target too,
//! the target applies to those mesh estimates of `accuracy_on`, and
//! `integrator.max_mesh_refinements` lets the row start again at 2N (its own step ladder)
//! while one is above ε·|q|; the run reported at N is then the partner of the estimate at 2N
//! (`run_assessed`). Caveat: each part is held to ε on its own, so the total error bar is
//! up to 2ε.
//!
//! # Chaotic spread (`run.sensitivity_replicas = K`)
//!
//! The scene is re-run K times at the reported step with the initial periapse moved by
//! `δ·(+1, −1, +2, −2, …)` (`δ = run.sensitivity_offset_m`); `q_spread` is the max − min of q
//! over the reported run and the replicas (NaN when a replica does not end `ok`). A spread far
//! above the error estimate means the quantity is chaotic, not inaccurate: a smaller step will
//! not make it converge.
//!
//! Everything runs sequentially in the caller's workspace: the result does not depend on the
//! thread count.

use std::time::Instant;

use super::{RunOutput, run_single};
use crate::observe::{Assessment, RunSummary, Status};
use crate::scene::{Scene, SceneSpec};
use crate::stepper::Workspace;
use crate::stepper::config::MeshEstimate;

pub use crate::observe::estimated::{Estimated, SNAP_WINDOWS};

/// The error estimate of `q` at step `h` from its value at step `h2` (module docs).
pub fn richardson(q: f64, h: f64, q2: f64, h2: f64, count: bool) -> f64 {
    if count {
        (q - q2).abs()
    } else {
        (q - q2).abs() * h * h / (h2 * h2 - h * h).abs()
    }
}

/// What a run measures of its own accuracy (issue 15), as its spec asks: the keys of
/// `[integrator]` and `[run]` it is read from whole ([`AssessSettings::of`]), not copied into
/// the scene. The default measures nothing: one run.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct AssessSettings {
    /// `integrator.error_estimate`.
    pub estimate: bool,
    /// `integrator.accuracy` (`None`: no target).
    pub accuracy: Option<f64>,
    /// `integrator.accuracy_on` (summary column names).
    pub accuracy_on: Vec<String>,
    /// `integrator.max_refinements`.
    pub max_refinements: u32,
    /// `run.sensitivity_replicas`.
    pub replicas: u32,
    /// `run.sensitivity_offset_m` [m].
    pub offset_m: f64,
    /// `integrator.mesh_error_estimate`.
    pub mesh: MeshEstimate,
    /// `integrator.max_mesh_refinements`.
    pub max_mesh_refinements: u32,
}

impl AssessSettings {
    /// The assessment `spec` asks for.
    pub fn of(spec: &SceneSpec) -> Self {
        let (i, r) = (&spec.integrator, &spec.run);
        AssessSettings {
            estimate: i.error_estimate,
            accuracy: i.accuracy_target(),
            accuracy_on: i.accuracy_on.clone(),
            max_refinements: i.max_refinements,
            replicas: r.sensitivity_replicas,
            offset_m: r.sensitivity_offset_m,
            mesh: i.mesh_error_estimate,
            max_mesh_refinements: i.max_mesh_refinements,
        }
    }

    /// Whether it asks for anything (estimate, accuracy target, replicas or mesh partner).
    pub fn any(&self) -> bool {
        self.estimate
            || self.accuracy.is_some()
            || self.replicas > 0
            || self.mesh != MeshEstimate::None
    }
}

/// Whether a scene asks for any assessment ([`AssessSettings::any`]).
pub(crate) fn requested(scene: &Scene) -> bool {
    AssessSettings::of(&scene.source).any()
}

/// The fewest segments the coarse mesh partner may have: below, the lumped tether is not yet in
/// its asymptotic range (on the paper system a 3-segment partner puts the 6-segment estimate
/// 3–8× too low, a 6-segment partner the 12-segment one within 0.7–1.5×: docs/accuracy.md).
pub(crate) const MIN_COARSE_PARTNER_SEGMENTS: u32 = 6;

/// The segment count of the mesh partner of a scene of `segments` ([`MeshEstimate`]): ⌊N/2⌋
/// (coarse; none when that is below [`MIN_COARSE_PARTNER_SEGMENTS`], and the estimate is null)
/// or 2N (fine).
pub(crate) fn mesh_partner_segments(mesh: MeshEstimate, segments: u32) -> Option<u32> {
    match mesh {
        MeshEstimate::None => None,
        MeshEstimate::Coarse => {
            (segments / 2 >= MIN_COARSE_PARTNER_SEGMENTS).then_some(segments / 2)
        }
        MeshEstimate::Fine => segments.checked_mul(2),
    }
}

/// `scene`'s spec with `m` segments, built anew (masses, initial state and automatic step
/// follow the mesh; a fixed `integrator.dt_s` is scaled by N/m, so that Ω = ω_max·dt is the
/// scene's); `None` when it does not build. The mesh partner and the mesh target's finer mesh.
fn with_segments(scene: &Scene, m: u32) -> Option<Scene> {
    let n = scene.source.tether.segments;
    let mut spec = scene.source.clone();
    spec.tether.segments = m;
    if let Some(dt) = spec.integrator.dt_s {
        spec.integrator.dt_s = Some(dt * f64::from(n) / f64::from(m));
    }
    Scene::build(&spec).ok()
}

/// The mesh partner of `scene` at refinement level `level`: [`with_segments`] at the partner's
/// segment count ([`mesh_partner_segments`]), at the same refinement level; `None` when there
/// is no partner or it does not build.
fn mesh_partner(scene: &Scene, level: i32) -> Option<Scene> {
    let n = scene.source.tether.segments;
    let m = mesh_partner_segments(AssessSettings::of(&scene.source).mesh, n)?;
    // (Run with `run_single`: a partner is never assessed itself.)
    let mut s = with_segments(scene, m)?;
    s.source.output.timeseries_every = 0;
    Some(at_level(&s, level.max(0)))
}

/// The mesh error estimates of the reported run `a` (`n` segments) from its partner `b` (`m`
/// segments): Richardson in the segment length `h = L/N` at order 2 for the outputs that
/// [`Estimated::converges_in_segments`], NaN for the others and when the partner failed.
fn mesh_estimates(
    quantities: &[Estimated],
    a: &RunSummary,
    n: u32,
    b: &RunSummary,
    m: u32,
) -> Vec<f64> {
    quantities
        .iter()
        .map(|q| {
            if !q.converges_in_segments()
                || b.outcome.status != Status::Ok
                || a.outcome.status != Status::Ok
            {
                return f64::NAN;
            }
            richardson(
                q.value(a),
                1.0 / f64::from(n),
                q.value(b),
                1.0 / f64::from(m),
                false,
            )
        })
        .collect()
}

/// A scene at refinement level `k`: `steps·2ᵏ` steps for k ≥ 0, `⌈steps/2⌉` for k = −1 (the
/// coarse partner of the error estimate).
fn at_level(scene: &Scene, k: i32) -> Scene {
    let mut s = scene.clone();
    let steps = if k >= 0 {
        scene.steps << k
    } else {
        scene.steps.div_ceil(2)
    };
    let duration = scene.duration();
    if k < 0 {
        // The partner of an estimate must be a plain run at its step: no halved retries.
        s.max_step_halvings = 0;
    }
    s.steps = steps;
    s.dt = duration / steps as f64;
    s
}

/// Whether twice the scene's step stays inside the explicit modes' limits of NUMERICS §2 at
/// the true highest axial frequency: below Ω_s for one-pass, below 0.8·Ω_iter for the
/// converged corrector (whose fixed point contracts at (Ω/Ω_iter)² per pass, so a partner
/// nearer the limit would run out of passes); always for the implicit mode. When it does not,
/// the estimate's partner is `h/2` without trying `2h`.
pub(crate) fn coarse_viable(scene: &Scene) -> bool {
    let omega = 2.0 * scene.omega_exact * scene.dt;
    let explicit = crate::stepper::GenAlphaParams::midpoint(scene.params.rho_b);
    match scene.mode {
        crate::stepper::StepperMode::Implicit => true,
        crate::stepper::StepperMode::OnePass => omega < explicit.one_pass_stability_limit(),
        crate::stepper::StepperMode::Converged => omega < 0.8 * explicit.fixed_point_limit(),
    }
}

/// The runs of one row, by refinement level.
struct Ladder<'a> {
    scene: &'a Scene,
    runs: Vec<(i32, RunOutput)>,
}

impl Ladder<'_> {
    fn get(&mut self, k: i32, ws: &mut Workspace) -> &RunOutput {
        if let Some(i) = self.runs.iter().position(|(l, _)| *l == k) {
            return &self.runs[i].1;
        }
        let out = run_single(&at_level(self.scene, k), ws);
        self.runs.push((k, out));
        &self.runs.last().expect("just pushed").1
    }

    /// Whether the run at level `k` ended ok (run on demand; the coarse level −1 only when
    /// [`coarse_viable`]).
    fn ok(&mut self, k: i32, ws: &mut Workspace) -> bool {
        (k >= 0 || coarse_viable(self.scene))
            && self.get(k, ws).summary.outcome.status == Status::Ok
    }

    /// The estimates for the run at level `r`, from its coarser neighbour when that ended ok,
    /// else from its finer one; NaN when the run at `r` or both neighbours failed.
    fn estimate(&mut self, r: i32, quantities: &[Estimated], ws: &mut Workspace) -> Vec<f64> {
        let nan = vec![f64::NAN; quantities.len()];
        if !self.ok(r, ws) {
            return nan;
        }
        let partner = if self.ok(r - 1, ws) {
            r - 1
        } else if self.ok(r + 1, ws) {
            r + 1
        } else {
            return nan;
        };
        let a = self.get(r, ws).summary.clone();
        let b = self.get(partner, ws).summary.clone();
        let mut est: Vec<f64> = quantities
            .iter()
            .map(|q| richardson(q.value(&a), a.work.dt, q.value(&b), b.work.dt, q.is_count()))
            .collect();
        // A refined run (r ≥ 1) takes the larger of its own pair's estimate and the previous
        // pair's, so that two runs agreeing by accident (a peak that jumps between events as
        // the step changes) do not pass for converged (module docs).
        if r >= 1 && partner == r - 1 && self.ok(r - 2, ws) {
            let c = self.get(r - 2, ws).summary.clone();
            for (e, q) in est.iter_mut().zip(quantities) {
                let prev = richardson(q.value(&b), b.work.dt, q.value(&c), c.work.dt, q.is_count());
                *e = e.max(prev);
            }
        }
        est
    }
}

/// The indices of `quantities` that the accuracy target applies to (`integrator.accuracy_on`).
fn target_indices(a: &AssessSettings, quantities: &[Estimated], windows: &[f64]) -> Vec<usize> {
    (0..quantities.len())
        .filter(|&i| {
            let q = quantities[i];
            a.accuracy_on.iter().any(|name| {
                *name == q.name(windows)
                    || (name == SNAP_WINDOWS && matches!(q, Estimated::Window(_)))
            })
        })
        .collect()
}

/// Whether every estimate `est[i]` of `targets` is at most `eps·|q_i|` of the ok run `s`.
fn within(
    s: &RunSummary,
    quantities: &[Estimated],
    targets: &[usize],
    est: &[f64],
    eps: f64,
) -> bool {
    s.outcome.status == Status::Ok
        && targets
            .iter()
            .all(|&i| est[i] <= eps * quantities[i].value(s).abs())
}

/// What the step part of a row's assessment found at one mesh.
struct StepAssessed {
    /// The reported run (the finest step the target settled on).
    reported: RunOutput,
    /// Its step halvings.
    level: i32,
    /// Its step estimates, when asked for.
    error_est: Option<Vec<f64>>,
    /// Whether they met the target, when one is set.
    met: Option<bool>,
    /// Runs taken.
    runs: u64,
}

/// The step estimate and the step refinement of the accuracy target at `scene`'s mesh.
fn assess_step(
    scene: &Scene,
    a: &AssessSettings,
    quantities: &[Estimated],
    targets: &[usize],
    ws: &mut Workspace,
) -> StepAssessed {
    let mut ladder = Ladder {
        scene,
        runs: Vec::new(),
    };
    let mut level = 0i32;
    let mut error_est = None;
    let mut met = None;
    if a.estimate || a.accuracy.is_some() {
        let mut est = ladder.estimate(0, quantities, ws);
        if let Some(eps) = a.accuracy {
            let mut ok = within(
                &ladder.get(level, ws).summary,
                quantities,
                targets,
                &est,
                eps,
            );
            while !ok && level < a.max_refinements as i32 {
                level += 1;
                est = ladder.estimate(level, quantities, ws);
                ok = within(
                    &ladder.get(level, ws).summary,
                    quantities,
                    targets,
                    &est,
                    eps,
                );
            }
            met = Some(ok);
        }
        error_est = Some(est);
    } else {
        ladder.get(0, ws);
    }
    ladder.get(level, ws);
    let runs = ladder.runs.len() as u64;
    let i = ladder
        .runs
        .iter()
        .position(|(l, _)| *l == level)
        .expect("the reported level was run");
    StepAssessed {
        reported: ladder.runs.swap_remove(i).1,
        level,
        error_est,
        met,
        runs,
    }
}

/// The chaotic spread of the reported run `reported` of `scene` at step level `level` over
/// `a.replicas` re-runs with the periapse moved (module docs); NaN when one fails.
fn replica_spread(
    scene: &Scene,
    level: i32,
    reported: &RunSummary,
    a: &AssessSettings,
    quantities: &[Estimated],
    ws: &mut Workspace,
) -> Vec<f64> {
    let base: Vec<f64> = quantities.iter().map(|q| q.value(reported)).collect();
    let (mut lo, mut hi) = (base.clone(), base);
    let mut failed = reported.outcome.status != Status::Ok;
    for j in 0..a.replicas {
        let k = f64::from(j / 2 + 1);
        let offset = if j % 2 == 0 { k } else { -k } * a.offset_m;
        let mut spec = scene.source.clone();
        spec.orbit.periapse_altitude_m += offset;
        match Scene::build(&spec) {
            Ok(mut s) => {
                // (Run with `run_single`: a replica is never assessed itself.)
                s.source.output.timeseries_every = 0;
                let s = at_level(&s, level);
                let out = run_single(&s, ws);
                failed |= out.summary.outcome.status != Status::Ok;
                for (i, q) in quantities.iter().enumerate() {
                    let v = q.value(&out.summary);
                    lo[i] = lo[i].min(v);
                    hi[i] = hi[i].max(v);
                }
            }
            Err(_) => failed = true,
        }
    }
    if failed {
        vec![f64::NAN; quantities.len()]
    } else {
        hi.iter().zip(&lo).map(|(h, l)| h - l).collect()
    }
}

/// Runs `scene` with the assessment it asks for ([`requested`]); the reported summary carries
/// an [`Assessment`], its `wall_time` is the whole row's.
///
/// With an accuracy target and a mesh estimate the target applies to the mesh estimates of
/// the `accuracy_on` outputs that converge in N as well: while one is above ε·|q| (and
/// `integrator.max_mesh_refinements` allows) the row starts again at 2N segments with its own
/// step ladder, and the run it reported at N is the coarse partner of the estimate at 2N
/// (`e = |q(2N) − q(N)|/3`), so a doubling costs the finer mesh's runs only.
pub(crate) fn run_assessed(scene: &Scene, ws: &mut Workspace) -> RunOutput {
    let wall = Instant::now();
    let a = &AssessSettings::of(&scene.source);
    let windows = &scene.source.run.pass.snap_windows_s;
    let quantities = Estimated::all(windows, scene.heating.is_some());
    let targets = target_indices(a, &quantities, windows);
    let mesh_targets: Vec<usize> = targets
        .iter()
        .copied()
        .filter(|&i| quantities[i].converges_in_segments())
        .collect();
    let mut runs = 0u64;
    let mut current = std::borrow::Cow::Borrowed(scene);
    // The run reported at the previous (coarser) mesh: (segments, summary).
    let mut coarser: Option<(u32, RunSummary)> = None;
    let mut mesh_refinements = 0u32;
    let (step, mesh_error_est, mesh_met) = loop {
        let step = assess_step(&current, a, &quantities, &targets, ws);
        runs += step.runs;
        let n = current.source.tether.segments;
        let reported = &step.reported.summary;
        let mesh_error_est = (a.mesh != MeshEstimate::None).then(|| match &coarser {
            Some((m, b)) => mesh_estimates(&quantities, reported, n, b, *m),
            // A failed reported run has no value to estimate: its partner is not run.
            None => match (reported.outcome.status == Status::Ok)
                .then(|| mesh_partner(&current, step.level))
                .flatten()
            {
                Some(partner) => {
                    runs += 1;
                    let m = mesh_partner_segments(a.mesh, n).expect("a partner was built");
                    let b = run_single(&partner, ws).summary;
                    mesh_estimates(&quantities, reported, n, &b, m)
                }
                None => vec![f64::NAN; quantities.len()],
            },
        });
        let mesh_met = match (a.accuracy, &mesh_error_est) {
            (Some(eps), Some(est)) => Some(within(reported, &quantities, &mesh_targets, est, eps)),
            _ => None,
        };
        if mesh_met == Some(false)
            && reported.outcome.status == Status::Ok
            && mesh_refinements < a.max_mesh_refinements
            // The finer mesh keeps its time series (when asked for): it is the row's.
            && let Some(finer) = n.checked_mul(2).and_then(|m| with_segments(&current, m))
        {
            coarser = Some((n, step.reported.summary));
            current = std::borrow::Cow::Owned(finer);
            mesh_refinements += 1;
            continue;
        }
        break (step, mesh_error_est, mesh_met);
    };
    let spread = (a.replicas > 0).then(|| {
        runs += u64::from(a.replicas);
        replica_spread(
            &current,
            step.level,
            &step.reported.summary,
            a,
            &quantities,
            ws,
        )
    });
    let step_mesh_met = step.met.zip(mesh_met);
    let mut out = step.reported;
    out.summary.assessment = Some(Assessment {
        error_est: step.error_est,
        accuracy_met: step_mesh_met.map_or(step.met, |(s, m)| Some(s && m)),
        refinements: step.level as u32,
        step_mesh_met,
        mesh_refinements,
        segments_run: current.source.tether.segments,
        spread,
        mesh_error_est,
        runs,
    });
    out.summary.work.wall_time = wall.elapsed().as_secs_f64();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn richardson_of_an_exact_quadratic_error_is_exact() {
        // q(h) = 1 + 3h²: the error at h = 0.1 is 0.03, from either partner.
        let q = |h: f64| 1.0 + 3.0 * h * h;
        let e_coarse = richardson(q(0.1), 0.1, q(0.2), 0.2, false);
        let e_fine = richardson(q(0.1), 0.1, q(0.05), 0.05, false);
        assert!((e_coarse - 0.03).abs() < 1e-15, "{e_coarse}");
        assert!((e_fine - 0.03).abs() < 1e-15, "{e_fine}");
        assert_eq!(richardson(7.0, 0.1, 4.0, 0.2, true), 3.0);
    }

    #[test]
    fn mesh_partners_halve_or_double_and_coarse_needs_six_segments() {
        let p = |m, n| mesh_partner_segments(m, n);
        assert_eq!(p(MeshEstimate::None, 12), None);
        assert_eq!(p(MeshEstimate::Fine, 6), Some(12));
        assert_eq!(p(MeshEstimate::Fine, u32::MAX), None);
        assert_eq!(p(MeshEstimate::Coarse, 24), Some(12));
        assert_eq!(p(MeshEstimate::Coarse, 13), Some(6));
        assert_eq!(p(MeshEstimate::Coarse, 12), Some(6));
        assert_eq!(p(MeshEstimate::Coarse, 11), None);
        assert_eq!(p(MeshEstimate::Coarse, 6), None);
    }

    #[test]
    fn estimated_names_follow_the_windows() {
        let names: Vec<String> = Estimated::all(&[300.0, 1000.0], false)
            .iter()
            .map(|q| q.name(&[300.0, 1000.0]))
            .collect();
        assert_eq!(
            names,
            [
                "delta_apoapse_m",
                "peak_strain_pass",
                "peak_strain_exit_300s",
                "peak_strain_exit_1000s",
                "peak_strain",
                "min_probe_altitude_m",
                "slack_events_pass",
                "slack_events"
            ]
        );
    }
}
