//! A whole aerobraking campaign in one run (issue 31; `[aerobraking]`, [`spec`]): pass after
//! pass in one continuous simulation, corridor manoeuvres at apoapse ([`corridor`]), one
//! [`PassRow`] per pass and the campaign's totals on the run row
//! ([`crate::observe::passes`]); the section is [`spec`]. `docs/aerobraking.md` describes the model and its limits.
//!
//! **Segments.** Pass k is the segment from the apoapse before it (the run's start for pass 1)
//! to the first step at or past the apoapse after it: the centre of mass's radial velocity
//! `r·v` turning from positive to non-positive after it turned from negative to non-negative
//! (the periapse). Every segment has its own [`crate::observe::RunObservers`], so each pass
//! has its own pass window, snap windows, peaks and thermal state; the stepper's state (nodes,
//! velocities, accelerations, step count, time) carries over untouched, so the tether's spin,
//! libration and snap loads after one pass are the entry state of the next.
//!
//! **Manoeuvres.** At the end of a segment the same Δv is added to every node's velocity,
//! along the centre of mass's velocity: the tether's relative motion, its strains and the
//! accelerations of a point outside the atmosphere (gravity, elastic and damping forces) do not
//! change, so the stepper continues without a restart. The corridor sets the Δv before every
//! pass but the first; when a pass leaves the apoapse at or below the target, the periapse is
//! raised to `final_periapse_altitude_m` and the run ends.
//!
//! **Caveat.** Every pass's tether temperatures start at `tether.initial_temperature_k`: the
//! coast between passes is many thermal time constants long (~550 s at 200 K against hours).

pub mod corridor;

/// The `[aerobraking]` section, declared with the observers (`crate::observe::aerobraking`).
pub use crate::observe::aerobraking as spec;

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::V3;
use crate::forces::drag::{Aero, AtmosphericDrag, NoAero};
use crate::forces::gravity::Gravity;
use crate::mission::propellant_mass;
use crate::observe::passes::{CampaignEnd, CampaignRecord, PassRow, fold_pass};
use crate::observe::{Bound, RunObservers, RunSummary, Status, guards};
use crate::orbit::{centre_of_mass, centre_of_mass_apsides};
use crate::scene::{GravityChoice, Scene};
use crate::stepper::{StepInfo, Stepper, StepperMode, Workspace};
use corridor::{Controller, delta_v_for_periapse};
use spec::{AerobrakingSpec, CorridorQuantity, Predictor};

use super::{RunOutput, implicit_for, midpoint_for, observe_config, retry, sample};

/// Runs a scene with `[aerobraking]` as a multi-pass campaign.
pub(crate) fn run(scene: &Scene, spec: &AerobrakingSpec, ws: &mut Workspace) -> RunOutput {
    match (&scene.gravity, &scene.drag) {
        (GravityChoice::PointMass(g), None) => fly(scene, spec, g, |_| (NoAero, None), ws),
        (GravityChoice::PointMass(g), Some(d)) => fly(scene, spec, g, |f| scaled(d, f), ws),
        (GravityChoice::J2(g), None) => fly(scene, spec, g, |_| (NoAero, None), ws),
        (GravityChoice::J2(g), Some(d)) => fly(scene, spec, g, |f| scaled(d, f), ws),
    }
}

/// The drag of a pass whose densities are `factor` times the scene's (twice: the stepper's
/// and the observers').
fn scaled(d: &AtmosphericDrag, factor: f64) -> (AtmosphericDrag, Option<AtmosphericDrag>) {
    let mut air = d.clone();
    if factor != 1.0 {
        air.atmosphere = d.atmosphere.scaled(factor);
    }
    (air.clone(), Some(air))
}

/// The density factor of pass `k` (from 1): `exp(σ z)`, z standard normal, the first draw of
/// ChaCha8 seeded with `seed` on stream k, so that it does not depend on the other passes, threads or shards.
pub(crate) fn density_factor(seed: u64, k: u64, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return 1.0;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    let z: f64 = StandardNormal.sample(&mut rng);
    (sigma * z).exp()
}

/// How a segment ended.
struct Segment {
    summary: RunSummary,
    start_time: f64,
    /// Lowest altitude of any node at a step with a node inside the atmosphere [m] (NaN: none).
    lowest_node: f64,
}

/// The lowest altitude of any node of `x` above the planet's ellipsoid [m].
fn lowest_node(scene: &Scene, x: &[V3]) -> f64 {
    x.iter()
        .map(|x| scene.planet.altitude(x))
        .fold(f64::INFINITY, f64::min)
}

/// The centre of mass's radial velocity `r·v` [m²/s].
fn radial(masses: &[f64], ws: &Workspace) -> f64 {
    let (r, v) = centre_of_mass(masses, &ws.state.x, &ws.state.v);
    r.dot(&v)
}

/// Where a segment ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SegmentEnd {
    /// At the apoapse after the next periapse (a pass of the campaign).
    Apoapse,
    /// At the first step after the periapse with no node in the atmosphere, once a node has
    /// been in it (else [`TRIAL_AIRLESS_S`] after the periapse): a trial of the pass
    /// ([`Predictor::Shooting`]), whose pass quantities are then complete.
    AirExit,
}

/// How long past the centre of mass's periapse a trial that met no air flies on [s] (the
/// lowest point may trail the centre of mass by a swing of the tether).
const TRIAL_AIRLESS_S: f64 = 600.0;

/// Flies one segment with `stepper` from the current state to its `end`, or until a guard
/// stops it or `max_steps` more steps were taken.
fn segment<S: Stepper>(
    scene: &Scene,
    stepper: &S,
    config: &crate::observe::ObserveConfig<'_>,
    ws: &mut Workspace,
    max_steps: u64,
    end: SegmentEnd,
) -> Segment {
    let none = StepInfo {
        iterations: 0,
        tangents: 0,
        evaluations: 0,
        inside: 0,
        drag_work: 0.0,
        damping_work: 0.0,
    };
    let (start_time, start_step, counters0) = (ws.state.t, ws.state.step, ws.state.counters);
    let mut obs = RunObservers::new(config, scene.elements());
    let mut stop = obs
        .start(&sample(ws, scene.dt, none, &Bound(stepper, &ws.state)))
        .err();
    let mut retries = 0u64;
    let mut rv = radial(&scene.masses, ws);
    let mut past_periapse = false;
    let mut lowest = f64::NAN;
    let (mut in_air, mut entered, mut periapse_time) = (false, false, f64::NAN);
    while stop.is_none() && ws.state.step < start_step + max_steps {
        let halvings = scene.max_step_halvings;
        match retry::step_with_retry(stepper, ws, scene.dt, halvings, &mut retries) {
            Ok(info) => {
                let system = Bound(stepper, &ws.state);
                stop = obs.after_step(sample(ws, scene.dt, info, &system)).err();
                in_air = info.inside > 0;
                if in_air {
                    lowest = lowest.min(lowest_node(scene, &ws.state.x));
                    entered = true;
                }
            }
            Err(f) => {
                let (step, t) = (ws.state.step, ws.state.t);
                let max_iterations = scene.convergence.max_iterations;
                stop = Some(guards::step_failure(f, step, t, max_iterations, halvings));
            }
        }
        let next = radial(&scene.masses, ws);
        if rv < 0.0 && next >= 0.0 && !past_periapse {
            past_periapse = true;
            periapse_time = ws.state.t;
        } else if past_periapse && rv > 0.0 && next <= 0.0 {
            break;
        }
        if end == SegmentEnd::AirExit
            && past_periapse
            && !in_air
            && (entered || ws.state.t > periapse_time + TRIAL_AIRLESS_S)
        {
            break;
        }
        rv = next;
    }
    let system = Bound(stepper, &ws.state);
    let last = sample(ws, scene.dt, none, &system);
    let (mut summary, _) = obs.finish(&last, stop);
    let c = ws.state.counters;
    summary.outcome.nodes = scene.nodes() as u64;
    summary.outcome.tether_mass = scene.tether_mass;
    summary.work.dt = scene.dt;
    summary.work.omega_dt = scene.omega_max * scene.dt;
    summary.work.omega_dt_exact = scene.omega_exact * scene.dt;
    summary.work.step_retries = retries;
    summary.work.counters.elastic = c.elastic - counters0.elastic;
    summary.work.counters.gravity = c.gravity - counters0.gravity;
    summary.work.counters.aero = c.aero - counters0.aero;
    summary.work.counters.density = c.density - counters0.density;
    Segment {
        summary,
        start_time,
        lowest_node: lowest,
    }
}

/// Adds `dv` [m/s] to every node's velocity along the centre of mass's velocity.
fn manoeuvre(masses: &[f64], ws: &mut Workspace, dv: f64) {
    if dv == 0.0 {
        return;
    }
    let (_, v) = centre_of_mass(masses, &ws.state.x, &ws.state.v);
    let add: V3 = dv * v / v.norm();
    for u in &mut ws.state.v {
        *u += add;
    }
}

/// The corridor quantity's value of a pass (NaN where it was not measured).
fn corridor_value(q: CorridorQuantity, s: &RunSummary) -> f64 {
    match q {
        CorridorQuantity::PeakTetherTemperatureK => s.heating.peak_tether_temperature,
        CorridorQuantity::PeakStrainPass => s.strain.peak_strain_pass,
        CorridorQuantity::ProbePeakHeatRateWPerM2 => s.heating.probe_peak_heat_rate,
        CorridorQuantity::PeakDynamicPressurePa => s.heating.peak_dynamic_pressure,
    }
}

/// The pass loop with explicit force models: `air_of(f)` gives a pass's aerodynamics and the
/// observers' air for density factor f.
fn fly<G: Gravity, A: Aero>(
    scene: &Scene,
    spec: &AerobrakingSpec,
    gravity: &G,
    air_of: impl Fn(f64) -> (A, Option<AtmosphericDrag>),
    ws: &mut Workspace,
) -> RunOutput {
    let wall = std::time::Instant::now();
    let gm = scene.planet.gm;
    let r_ref = scene.altitude_reference_radius;
    let masses = &scene.masses;
    let (air0, _) = air_of(1.0);
    if scene.mode == StepperMode::Implicit {
        implicit_for(scene, gravity, &air0).init(ws, &scene.x0, &scene.v0);
    } else {
        midpoint_for(scene, gravity, &air0).init(ws, &scene.x0, &scene.v0);
    }
    let mut controller = spec.corridor.as_ref().map(|c| {
        let t0 = scene
            .heating
            .as_ref()
            .map_or(0.0, |h| h.initial_temperature);
        Controller::new(c, t0)
    });
    let final_periapse = spec
        .final_periapse_altitude_m
        .or_else(|| scene.drag.as_ref().map(|d| d.atmosphere.limit_altitude));
    // A segment longer than two periods of the start orbit has lost its apoapse (an escape or
    // a failure the guards missed): it ends there.
    let max_steps = ((2.0 * scene.period / scene.dt).ceil() as u64).max(1);
    let mut run = RunSummary::empty();
    let mut rows: Vec<PassRow> = Vec::new();
    let (mut drag_dv, mut man_dv, mut raise_dv) = (0.0, 0.0, 0.0);
    let mut dv_before = 0.0;
    let (mut end, mut end_detail) = (CampaignEnd::MaxPasses, String::new());
    // The shooting predictor's trials fly the scene's nominal air (density factor 1).
    let (nominal_aero, nominal_drag) = air_of(1.0);
    let mut nominal_config = observe_config(scene, A::ACTIVE);
    nominal_config.air = nominal_drag.as_ref();
    nominal_config.steps = u64::MAX;
    for k in 1..=spec.max_passes as u64 {
        let factor = density_factor(spec.seed.unwrap_or(0), k, spec.pass_density_sigma);
        let (aero, drag) = air_of(factor);
        let mut config = observe_config(scene, A::ACTIVE);
        config.air = drag.as_ref();
        config.steps = u64::MAX;
        let before = centre_of_mass_apsides(gm, masses, &ws.state.x, &ws.state.v);
        let seg = fly_segment(
            scene,
            gravity,
            (&aero, &config),
            ws,
            max_steps,
            SegmentEnd::Apoapse,
        );
        let s = &seg.summary;
        let value = controller
            .as_ref()
            .map_or(f64::NAN, |c| corridor_value(c.quantity(), s));
        let inside = controller.as_ref().is_some_and(|c| c.inside(value));
        let ok = s.outcome.status == Status::Ok;
        let row = pass_row(k, &seg, &before, r_ref, factor, dv_before, value, inside);
        if ok {
            drag_dv += s.orbit.delta_v_equivalent;
        }
        fold_pass(&mut run, s, k == 1);
        rows.push(row);
        let (r, v) = centre_of_mass(masses, &ws.state.x, &ws.state.v);
        let after = crate::orbit::apsides(gm, &r, &v);
        if let Some((why, detail)) = ending(scene, spec, k, s, &after, final_periapse) {
            if why == CampaignEnd::TargetReached
                && let Some(h) = final_periapse
                && after.periapse_radius < r_ref + h
            {
                // Out of the air at the next periapse (its Δv counted).
                raise_dv = delta_v_for_periapse(gm, &r, &v, r_ref + h, f64::INFINITY);
                manoeuvre(masses, ws, raise_dv);
                man_dv += raise_dv.abs();
            }
            (end, end_detail) = (why, detail);
            break;
        }
        // The corridor manoeuvre before the next pass.
        dv_before = controller.as_mut().map_or(0.0, |c| {
            let apsides = (before.periapse_radius, after.periapse_radius);
            let dv = corridor_manoeuvre(scene, gravity, c, &seg, value, apsides, ws, max_steps);
            if c.predictor() == Predictor::Shooting {
                let nominal = (&nominal_aero, &nominal_config);
                shoot(scene, c, ws, dv, |dv| {
                    trial(scene, gravity, nominal, c.quantity(), ws, dv, max_steps)
                })
            } else {
                dv
            }
        });
        manoeuvre(masses, ws, dv_before);
        man_dv += dv_before.abs();
    }
    campaign_totals(
        scene,
        &mut run,
        &rows,
        (end, end_detail),
        [drag_dv, man_dv, raise_dv],
        ws.state.t,
    );
    run.work.wall_time = wall.elapsed().as_secs_f64();
    RunOutput {
        summary: run,
        timeseries: None,
        passes: Some(rows),
    }
}

/// Whether the campaign ends after pass `k` (its segment's summary `s`, the centre of mass's
/// apsides `after` it), and why: a failed segment; a tether that did not survive the pass
/// ([`crate::material::survival`] on the segment's peak strain and peak temperature, safety
/// factor 1); the target apoapse reached (or overshot: an apoapse below the final periapse
/// altitude, which no raise at apoapse can leave the air from); `max_days`; `max_passes`.
fn ending(
    scene: &Scene,
    spec: &AerobrakingSpec,
    k: u64,
    s: &RunSummary,
    after: &crate::orbit::Apsides,
    final_periapse: Option<f64>,
) -> Option<(CampaignEnd, String)> {
    let r_ref = scene.altitude_reference_radius;
    if s.outcome.status != Status::Ok {
        let why = format!("pass {k}: {}", s.outcome.status.as_str());
        return Some((CampaignEnd::Failed, why));
    }
    let m = &scene.material;
    let (strain, temperature) = (s.strain.peak_strain, s.heating.peak_tether_temperature);
    if !crate::material::survival(m, 1.0, strain, temperature).survives() {
        let why = format!(
            "pass {k}: peak strain {strain:.5} (limit {:.5}, strength {:.5}), peak tether temperature {temperature:.1} K (limit {:.1} K)",
            m.strain_limit,
            m.tensile_strength / m.youngs_modulus,
            m.max_temperature
        );
        return Some((CampaignEnd::TetherFailed, why));
    }
    let apoapse = after.apoapse_radius - r_ref;
    if apoapse <= spec.target_apoapse_altitude_m {
        if let Some(h) = final_periapse
            && apoapse <= h
        {
            let why = format!(
                "pass {k}: apoapse {:.1} km, below the final periapse altitude {:.1} km",
                apoapse / 1e3,
                h / 1e3
            );
            return Some((CampaignEnd::Overshot, why));
        }
        return Some((CampaignEnd::TargetReached, String::new()));
    }
    if spec
        .max_days
        .is_some_and(|d| s.outcome.end_time >= d * 86_400.0)
    {
        return Some((CampaignEnd::MaxDays, String::new()));
    }
    (k == spec.max_passes as u64).then(|| (CampaignEnd::MaxPasses, String::new()))
}

/// The corridor manoeuvre [m/s] at the state in `ws` after the segment `seg` whose corridor
/// quantity was `value`, the centre of mass's periapse radius `(before, after)` it [m]: the
/// control altitude the pass flew at and the one the coming pass would fly at without a
/// manoeuvre ([`Predictor`]), the controller's target ([`corridor_target`]), and the Δv that
/// moves the periapse by their difference within the cap ([`delta_v_for_periapse`]).
#[allow(clippy::too_many_arguments)]
fn corridor_manoeuvre<G: Gravity>(
    scene: &Scene,
    gravity: &G,
    c: &mut Controller,
    seg: &Segment,
    value: f64,
    (before, after): (f64, f64),
    ws: &Workspace,
    max_steps: u64,
) -> f64 {
    let r_ref = scene.altitude_reference_radius;
    let (x_meas, x_pred) = match c.predictor() {
        Predictor::Periapse => (before - r_ref, after - r_ref),
        Predictor::LookAhead | Predictor::Shooting => {
            let (probe, node) = look_ahead(scene, gravity, ws, max_steps);
            if c.quantity().at_probe() {
                (seg.summary.probe.min_probe_altitude, probe)
            } else {
                (seg.lowest_node, node)
            }
        }
    };
    // A pass that reached no air measured nothing: the walk-in starts from the coming one.
    let x_meas = if x_meas.is_finite() { x_meas } else { x_pred };
    let x_target = corridor_target(scene, c, x_meas, value);
    let (r, v) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
    delta_v_for_periapse(
        scene.planet.gm,
        &r,
        &v,
        after + (x_target - x_pred),
        c.max_delta_v(),
    )
}

/// The corridor value of a trial of the coming pass (the shooting predictor): a copy of the
/// state in `ws` with the manoeuvre `dv` [m/s], flown in the nominal air `aero` with its
/// observers `config` to the pass's exit from the atmosphere.
fn trial<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    (aero, config): (&A, &crate::observe::ObserveConfig<'_>),
    quantity: CorridorQuantity,
    ws: &Workspace,
    dv: f64,
    max_steps: u64,
) -> f64 {
    let mut copy = ws.clone();
    manoeuvre(&scene.masses, &mut copy, dv);
    let seg = fly_segment(
        scene,
        gravity,
        (aero, config),
        &mut copy,
        max_steps,
        SegmentEnd::AirExit,
    );
    corridor_value(quantity, &seg.summary)
}

/// [`segment`] with the scene's stepper (its mode) over `gravity` and the air `aero`, observed
/// by `config`.
fn fly_segment<G: Gravity, A: Aero>(
    scene: &Scene,
    gravity: &G,
    (aero, config): (&A, &crate::observe::ObserveConfig<'_>),
    ws: &mut Workspace,
    max_steps: u64,
    end: SegmentEnd,
) -> Segment {
    if scene.mode == StepperMode::Implicit {
        let stepper = implicit_for(scene, gravity, aero);
        segment(scene, &stepper, config, ws, max_steps, end)
    } else {
        let stepper = midpoint_for(scene, gravity, aero);
        segment(scene, &stepper, config, ws, max_steps, end)
    }
}

/// The shooting predictor's Δv ([`Predictor::Shooting`]): from the look-ahead's `dv0`, trial
/// flights `value_of(dv)` of the coming pass (its corridor value) at most
/// [`spec::SHOOTING_TRIALS`] times, each next Δv from the secant of `ln(q − offset)` in Δv
/// through the last two trials that measured the quantity (after one: the periapse moved by
/// `(y − y*)·H`, at most one scale height, through [`delta_v_for_periapse`]; after a trial
/// that met no air: `walk_in_step_m` lower), within the cap. It stops at a trial inside the
/// band within a quarter of the band's half-width (in `ln`) of its middle and returns the
/// trial inside the band nearest the middle, else the nearest: always a Δv whose pass was
/// flown.
fn shoot(
    scene: &Scene,
    c: &Controller,
    ws: &Workspace,
    dv0: f64,
    mut value_of: impl FnMut(f64) -> f64,
) -> f64 {
    let target = c.log_target();
    if target.is_nan() {
        return dv0;
    }
    let (gm, cap) = (scene.planet.gm, c.max_delta_v());
    let (r, v) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
    let dir = v / v.norm();
    let periapse_after = |dv: f64| crate::orbit::apsides(gm, &r, &(v + dv * dir)).periapse_radius;
    let slope = if c.seed_slope().is_finite() {
        c.seed_slope()
    } else {
        let rp = periapse_after(dv0);
        scene.drag.as_ref().map_or(f64::NAN, |d| {
            d.atmosphere
                .inv_scale_height_at(&d.planet, &V3::new(rp, 0.0, 0.0))
        })
    };
    let accept = 0.125 * (c.log_excess(c.high()) - c.log_excess(c.low())).abs();
    // (Δv, miss in ln, inside) of the best trial, and (Δv, y) of the last that measured.
    let mut best: Option<(f64, f64, bool)> = None;
    let mut last: Option<(f64, f64)> = None;
    let mut dv = dv0;
    for _ in 0..spec::SHOOTING_TRIALS {
        let q = value_of(dv);
        let y = c.log_excess(q);
        let inside = c.inside(q);
        let miss = if y.is_finite() {
            (y - target).abs()
        } else {
            f64::INFINITY
        };
        if best.is_none_or(|(_, m, i)| (inside && !i) || (inside == i && miss < m)) {
            best = Some((dv, miss, inside));
        }
        if inside && miss <= accept {
            break;
        }
        let next = match last {
            _ if !y.is_finite() => {
                delta_v_for_periapse(gm, &r, &v, periapse_after(dv) - c.walk_in_step(), cap)
            }
            Some((dv1, y1)) if y != y1 && dv != dv1 => {
                (dv + (target - y) * (dv - dv1) / (y - y1)).clamp(-cap, cap)
            }
            _ => {
                let most = 1.0 / slope;
                let up = ((y - target) / slope).clamp(-most, most);
                delta_v_for_periapse(gm, &r, &v, periapse_after(dv) + up, cap)
            }
        };
        if y.is_finite() {
            last = Some((dv, y));
        }
        if !next.is_finite() || (next - dv).abs() < 1e-9 {
            break;
        }
        dv = next;
    }
    best.map_or(dv0, |(dv, _, _)| dv)
}

/// The control altitude the next pass should fly at [m] after a pass that flew at `x` [m]
/// and whose corridor quantity was `value` ([`Controller::next_periapse`], the atmosphere's
/// scale height at x).
fn corridor_target(scene: &Scene, c: &mut Controller, x: f64, value: f64) -> f64 {
    let r = scene.altitude_reference_radius + x;
    let inv_h = scene.drag.as_ref().map_or(f64::NAN, |d| {
        d.atmosphere
            .inv_scale_height_at(&d.planet, &V3::new(r, 0.0, 0.0))
    });
    c.next_periapse(x, value, inv_h)
}

/// How far the probe climbs from its lowest point past the periapse before the look-ahead
/// stops [m].
const LOOK_AHEAD_CLIMB_M: f64 = 20e3;

/// The probe's and the whole tether's lowest altitude [m] on the way to the next periapse
/// from the state in `ws`, flown without air on a copy (the look-ahead predictor,
/// [`Predictor::LookAhead`]): until the centre of mass is past its periapse and both are
/// [`LOOK_AHEAD_CLIMB_M`] above their lowest points, or `max_steps`.
fn look_ahead<G: Gravity>(
    scene: &Scene,
    gravity: &G,
    ws: &Workspace,
    max_steps: u64,
) -> (f64, f64) {
    let mut look = ws.clone();
    let p = scene.nodes() - 1;
    let (mut probe, mut node) = (f64::INFINITY, f64::INFINITY);
    let mut rv = radial(&scene.masses, &look);
    let (mut descended, mut past) = (false, false);
    let mut retries = 0u64;
    let stepper = midpoint_for(scene, gravity, &NoAero);
    for _ in 0..max_steps {
        let halvings = scene.max_step_halvings;
        if retry::step_with_retry(&stepper, &mut look, scene.dt, halvings, &mut retries).is_err() {
            break;
        }
        let (hp, hn) = (
            scene.planet.altitude(&look.state.x[p]),
            lowest_node(scene, &look.state.x),
        );
        (probe, node) = (probe.min(hp), node.min(hn));
        let next = radial(&scene.masses, &look);
        descended |= next < 0.0;
        past |= descended && rv < 0.0 && next >= 0.0;
        // Past the centre of mass's periapse and climbing away from the lowest points (the
        // probe may trail the centre of mass by a swing of the tether).
        if past && hp > probe + LOOK_AHEAD_CLIMB_M && hn > node + LOOK_AHEAD_CLIMB_M {
            break;
        }
        rv = next;
    }
    (probe, node)
}

/// The passes-table row of pass `k`: its segment, the apsides `before` it (after the manoeuvre
/// `dv_before`), its density factor and its corridor value.
#[allow(clippy::too_many_arguments)]
fn pass_row(
    k: u64,
    seg: &Segment,
    before: &crate::orbit::Apsides,
    r_ref: f64,
    factor: f64,
    dv_before: f64,
    value: f64,
    inside: bool,
) -> PassRow {
    let s = &seg.summary;
    PassRow {
        pass: k,
        start_time: seg.start_time,
        end_time: s.outcome.end_time,
        periapse_altitude: before.periapse_radius - r_ref,
        apoapse_before: before.apoapse_radius - r_ref,
        apoapse_after: s.orbit.apoapse_end,
        periapse_after: s.orbit.periapse_end,
        drag_delta_v: s.orbit.delta_v_equivalent,
        manoeuvre_delta_v: dv_before,
        density_factor: factor,
        peak_strain_pass: s.strain.peak_strain_pass,
        peak_strain: s.strain.peak_strain,
        peak_strain_window: s.windows.0.last().map_or(f64::NAN, |w| w.peak.value),
        slack_events: s.strain.slack_events,
        slack_events_pass: s.strain.slack_events_pass,
        slack_time: s.strain.slack_time,
        peak_tether_temperature: s.heating.peak_tether_temperature,
        probe_peak_heat_rate: s.heating.probe_peak_heat_rate,
        probe_heat_load: s.heating.probe_heat_load,
        peak_dynamic_pressure: s.heating.peak_dynamic_pressure,
        min_probe_altitude: s.probe.min_probe_altitude,
        min_tether_altitude: seg.lowest_node,
        corridor_value: value,
        corridor_inside: inside,
        status: s.outcome.status,
    }
}

/// The run row's campaign totals and its propellant equivalence, from its passes `rows`, how
/// it ended, the Δv sums `[drag, |manoeuvres|, final raise]` [m/s] and the end time `t` [s].
fn campaign_totals(
    scene: &Scene,
    run: &mut RunSummary,
    rows: &[PassRow],
    (end, end_detail): (CampaignEnd, String),
    [drag_dv, man_dv, raise_dv]: [f64; 3],
    t: f64,
) {
    let masses = &scene.masses;
    let mut totals = CampaignRecord::empty();
    let m_sc: f64 = masses.iter().sum::<f64>() - scene.tether_mass;
    let mission = &scene.source.mission;
    let m_system = masses.iter().sum::<f64>() + mission.deployer_mass_kg;
    let saved = propellant_mass(m_sc, drag_dv, mission.isp_s)
        - propellant_mass(m_system, man_dv, mission.isp_s);
    let all_ok = run.outcome.status == Status::Ok;
    run.orbit.apoapse_start = rows.first().map_or(f64::NAN, |r| r.apoapse_before);
    run.orbit.periapse_start = rows.first().map_or(f64::NAN, |r| r.periapse_altitude);
    run.orbit.delta_v_equivalent = if all_ok { drag_dv } else { f64::NAN };
    run.orbit.propellant_mass_equivalent = if all_ok {
        propellant_mass(m_sc, drag_dv, mission.isp_s)
    } else {
        f64::NAN
    };
    run.orbit.mass_benefit =
        run.orbit.propellant_mass_equivalent - scene.tether_mass - mission.deployer_mass_kg;
    totals.passes = rows.len() as u64;
    totals.end = end;
    totals.end_detail = end_detail;
    totals.days = t / 86_400.0;
    totals.drag_delta_v = drag_dv;
    totals.manoeuvre_delta_v = man_dv;
    totals.final_raise_delta_v = raise_dv;
    totals.propellant_saved = if all_ok { saved } else { f64::NAN };
    totals.mass_benefit = totals.propellant_saved - scene.tether_mass - mission.deployer_mass_kg;
    corridor_statistics(
        &mut totals,
        rows,
        scene
            .source
            .aerobraking
            .as_ref()
            .is_some_and(|a| a.corridor.is_some()),
    );
    run.campaign = totals;
}

/// The corridor's hit rate, violations and walk-in, and the spread of the probe's lowest
/// altitude, from the passes `rows` (`corridor`: whether there is one).
fn corridor_statistics(t: &mut CampaignRecord, rows: &[PassRow], corridor: bool) {
    let first_in = if corridor {
        rows.iter().position(|r| r.corridor_inside)
    } else {
        Some(0)
    };
    t.walk_in_passes = first_in.unwrap_or(rows.len()) as u64;
    let settled = first_in.map_or(&rows[..0], |i| &rows[i..]);
    if corridor && !settled.is_empty() {
        let hits = settled.iter().filter(|r| r.corridor_inside).count();
        t.corridor_violations = (settled.len() - hits) as u64;
        t.corridor_hit_rate = hits as f64 / settled.len() as f64;
    }
    let alts: Vec<f64> = settled
        .iter()
        .map(|r| r.min_probe_altitude)
        .filter(|a| a.is_finite())
        .collect();
    if alts.len() >= 2 {
        let n = alts.len() as f64;
        let mean = alts.iter().sum::<f64>() / n;
        let var = alts.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / (n - 1.0);
        t.min_probe_altitude_spread = var.sqrt();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_air_angular_momentum_and_energy_change_only_by_the_manoeuvres() {
        // The paper system in point-mass gravity, no air, ρ_b = 1, converged to 1e-12: a
        // segment (apoapse to apoapse) keeps the total angular momentum Σ m r × v and the
        // energy to 1e-12 (measured: ~4e-15); a burn of −3 m/s between two segments changes the angular momentum by
        // exactly Σ m r × Δv and the kinetic energy by Σ m (v·Δv + |Δv|²/2).
        let spec = crate::problems::scene_with(
            crate::problems::PAPER_AEROBRAKING,
            &[
                ("atmosphere.model", "\"none\""),
                ("gravity.model", "\"point-mass\""),
                ("integrator.rho_b", "1.0"),
                ("integrator.tolerance", "1e-12"),
                ("integrator.accuracy", "0.0"),
                ("heating.model", "\"none\""),
            ],
        );
        let scene = Scene::build(&spec).expect("scene");
        let g = crate::forces::gravity::PointMass {
            gm: scene.planet.gm,
        };
        let mut ws = Workspace::new();
        let stepper = midpoint_for(&scene, &g, &NoAero);
        stepper.init(&mut ws, &scene.x0, &scene.v0);
        let config = observe_config(&scene, false);
        let max_steps = ((2.0 * scene.period / scene.dt).ceil() as u64).max(1);
        let momentum = |ws: &Workspace| stepper.angular_momentum(&ws.state);
        let energy = |ws: &Workspace| stepper.energy(&ws.state);
        let (h0, e0) = (momentum(&ws), energy(&ws));
        let one = |ws: &mut Workspace| {
            segment(
                &scene,
                &stepper,
                &config,
                ws,
                max_steps,
                SegmentEnd::Apoapse,
            )
        };
        one(&mut ws);
        let (h1, e1) = (momentum(&ws), energy(&ws));
        assert!(
            (h1 - h0).norm() < 1e-12 * h0.norm(),
            "{}",
            (h1 - h0).norm() / h0.norm()
        );
        assert!((e1 - e0).abs() < 1e-12 * e0.abs(), "{}", (e1 - e0) / e0);
        // The burn: the change it makes, by hand.
        let (_, vc) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
        let dv = -3.0 * vc / vc.norm();
        let dh: V3 = (0..ws.state.x.len())
            .map(|i| scene.masses[i] * ws.state.x[i].cross(&dv))
            .sum();
        let de: f64 = (0..ws.state.x.len())
            .map(|i| scene.masses[i] * (ws.state.v[i].dot(&dv) + 0.5 * dv.norm_squared()))
            .sum();
        manoeuvre(&scene.masses, &mut ws, -3.0);
        let (h2, e2) = (momentum(&ws), energy(&ws));
        assert!((h2 - h1 - dh).norm() < 1e-12 * h1.norm());
        assert!((e2 - e1 - de).abs() < 1e-12 * e1.abs());
        one(&mut ws);
        let (h3, e3) = (momentum(&ws), energy(&ws));
        assert!(
            (h3 - h2).norm() < 1e-12 * h2.norm(),
            "{}",
            (h3 - h2).norm() / h2.norm()
        );
        assert!((e3 - e2).abs() < 1e-12 * e2.abs(), "{}", (e3 - e2) / e2);
    }

    #[test]
    fn a_manoeuvre_moves_the_apsides_as_vis_viva_predicts_and_keeps_the_tether_still() {
        // The paper system at apoapse (vacuum, point mass): add 3 m/s along the centre of
        // mass's velocity and compare the new osculating apsides with vis-viva by hand.
        let spec = crate::problems::scene_with(
            crate::problems::PAPER_AEROBRAKING,
            &[
                ("atmosphere.model", "\"none\""),
                ("gravity.model", "\"point-mass\""),
            ],
        );
        let scene = Scene::build(&spec).expect("scene");
        let mut ws = Workspace::new();
        let g = crate::forces::gravity::PointMass {
            gm: scene.planet.gm,
        };
        midpoint_for(&scene, &g, &NoAero).init(&mut ws, &scene.x0, &scene.v0);
        let rel_before: Vec<V3> = ws.state.v.iter().map(|v| v - ws.state.v[0]).collect();
        let mu = scene.planet.gm;
        let (r, v) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
        manoeuvre(&scene.masses, &mut ws, 3.0);
        let (r1, v1) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
        assert_eq!(r, r1);
        // Vis-viva: v'² = μ(2/r − 1/a'), h' = |r × v'|, r_p,a = a'(1 ∓ e'), e'² = 1 − h'²/(μ a').
        let speed = v.norm() + 3.0;
        let rn = r.norm();
        let a = 1.0 / (2.0 / rn - speed * speed / mu);
        let h = r.cross(&(v / v.norm())).norm() * speed;
        let e = (1.0 - h * h / (mu * a)).sqrt();
        let got = crate::orbit::apsides(mu, &r1, &v1);
        assert!(
            (got.apoapse_radius - a * (1.0 + e)).abs() < 1e-9 * a,
            "{got:?}"
        );
        assert!(
            (got.periapse_radius - a * (1.0 - e)).abs() < 1e-9 * a,
            "{got:?}"
        );
        assert!(((v1 - v).norm() - 3.0).abs() < 1e-9);
        // The tether's own motion is untouched: every node got the same Δv.
        for (i, u) in ws.state.v.iter().enumerate() {
            let d = u - ws.state.v[0] - rel_before[i];
            assert!(d.norm() < 1e-9, "node {i}: {d:?}");
        }
    }

    #[test]
    fn pass_density_factors_are_log_normal_and_each_its_own_draw() {
        let sigma = 0.3;
        let n = 20_000u64;
        let ln: Vec<f64> = (1..=n).map(|k| density_factor(7, k, sigma).ln()).collect();
        let mean = ln.iter().sum::<f64>() / n as f64;
        let sd = (ln.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt();
        // Mean of ln f within 4 standard errors of 0; its standard deviation within 3 %.
        assert!(mean.abs() < 4.0 * sigma / (n as f64).sqrt(), "{mean}");
        assert!((sd / sigma - 1.0).abs() < 0.03, "{sd}");
        // Pass k's factor does not depend on the others; another seed gives another sequence.
        assert_eq!(density_factor(7, 5, sigma), density_factor(7, 5, sigma));
        assert_ne!(density_factor(7, 5, sigma), density_factor(8, 5, sigma));
        assert_eq!(density_factor(7, 5, 0.0), 1.0);
    }

    #[test]
    fn shooting_lands_a_log_linear_quantity_in_its_band_within_its_trials() {
        // The paper system at apoapse and a synthetic pass: q − 200 K = 300 K · exp(−(r_p −
        // r*)/H') in the periapse radius after the burn, r* the radius 2 km below the orbit's,
        // H' = 8 km against the atmosphere's 11.1 km (the seed slope off by 28 %). The first
        // trial (Δv 0) is 1.1 off the band's middle in ln (9 km of periapse); the secant must
        // land within an eighth of the band's ln-width of it inside SHOOTING_TRIALS trials,
        // return a Δv that was one of them, and keep the cap.
        let spec = crate::problems::scene_with(crate::problems::PAPER_AEROBRAKING, &[]);
        let scene = Scene::build(&spec).expect("scene");
        let mut ws = Workspace::new();
        let g = crate::forces::gravity::PointMass {
            gm: scene.planet.gm,
        };
        midpoint_for(&scene, &g, &NoAero).init(&mut ws, &scene.x0, &scene.v0);
        let mu = scene.planet.gm;
        let (r, v) = centre_of_mass(&scene.masses, &ws.state.x, &ws.state.v);
        let rp = |dv: f64| crate::orbit::apsides(mu, &r, &(v + dv * v / v.norm())).periapse_radius;
        let r_star = rp(0.0) - 2e3;
        let q = |dv: f64| 200.0 + 300.0 * (-(rp(dv) - r_star) / 8e3).exp();
        let band = spec::CorridorSpec {
            quantity: CorridorQuantity::PeakTetherTemperatureK,
            low: 260.0,
            high: 290.0,
            max_delta_v_m_per_s: 5.0,
            walk_in_step_m: 5e3,
            predictor: Predictor::Shooting,
        };
        let mut c = Controller::new(&band, 200.0);
        let x = rp(0.0) - scene.altitude_reference_radius;
        let inv_h = 1.0 / 11.1e3;
        c.next_periapse(x, q(0.0), inv_h);
        let mut tried = Vec::new();
        let dv = shoot(&scene, &c, &ws, 0.0, |dv| {
            tried.push(dv);
            q(dv)
        });
        assert!(tried.len() <= spec::SHOOTING_TRIALS, "{tried:?}");
        assert!(tried.contains(&dv), "{dv} not among {tried:?}");
        assert!(dv.abs() <= 5.0);
        let miss = (c.log_excess(q(dv)) - c.log_target()).abs();
        let width = c.log_excess(290.0) - c.log_excess(260.0);
        assert!(
            c.inside(q(dv)) && miss <= 0.125 * width,
            "q {} miss {miss} after {tried:?}",
            q(dv)
        );
        // A band beyond the cap: the best trial is returned, at the cap, never an untried Δv.
        let far = spec::CorridorSpec {
            low: 1.0e6,
            high: 2.0e6,
            ..band
        };
        let c = Controller::new(&far, 200.0);
        let mut tried = Vec::new();
        let dv = shoot(&scene, &c, &ws, 0.0, |dv| {
            tried.push(dv);
            q(dv)
        });
        assert!(tried.contains(&dv) && dv == -5.0, "{dv} {tried:?}");
    }
}
