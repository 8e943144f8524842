//! Multi-pass aerobraking runs (issue 31, `[aerobraking]`): a pass of a campaign is the same
//! physics as a single run over the same steps; manoeuvres without air land the periapse where
//! they aim and change the apsides as vis-viva says; the run's totals are the sums of its
//! passes; bad sections are refused naming the key.

use aerotether::observe::passes::{CampaignEnd, PassRow};
use aerotether::problems::{PAPER_AEROBRAKING, scene_with};
use aerotether::run::{RunOutput, Status, run_scene};
use aerotether::scene::{Scene, SceneSpec};
use aerotether::stepper::Workspace;

/// The paper scene without its accuracy target, with `extra` overrides.
fn paper(extra: &[(&str, &str)]) -> SceneSpec {
    let mut o = vec![("integrator.accuracy", "0.0")];
    o.extend_from_slice(extra);
    scene_with(PAPER_AEROBRAKING, &o)
}

fn run(spec: &SceneSpec) -> RunOutput {
    let scene = Scene::build(spec).expect("scene");
    run_scene(&scene, &mut Workspace::new())
}

fn passes(out: &RunOutput) -> &[PassRow] {
    out.passes.as_deref().expect("a multi-pass run has passes")
}

#[test]
fn a_pass_of_a_campaign_is_a_single_run_over_the_same_steps() {
    // dt = 1.5 s exactly (a multiple of it as the duration), so both runs take the same steps.
    let common = [
        ("integrator.dt_s", "1.5"),
        ("run.duration_s", "15000.0"),
        ("orbit.periapse_altitude_m", "250000.0"),
    ];
    let mut multi = common.to_vec();
    multi.extend([
        ("aerobraking.target_apoapse_altitude_m", "1000000.0"),
        ("aerobraking.max_passes", "1"),
    ]);
    let m = run(&paper(&multi));
    let rows = passes(&m);
    assert_eq!(rows.len(), 1);
    assert_eq!(m.summary.campaign.end, CampaignEnd::MaxPasses);
    let steps = m.summary.work.steps;
    let duration = format!("{:.1}", steps as f64 * 1.5);
    let mut single = common.to_vec();
    single[1] = ("run.duration_s", duration.as_str());
    let s = run(&paper(&single));
    assert_eq!(s.summary.work.steps, steps);
    let (a, b) = (&m.summary, &s.summary);
    // Bit for bit: the same stepper and observers over the same steps.
    assert_eq!(a.strain, b.strain);
    assert_eq!(a.probe, b.probe);
    assert_eq!(a.heating, b.heating);
    assert_eq!(a.pass, b.pass);
    assert_eq!(a.windows, b.windows);
    assert_eq!(a.orbit.apoapse_end, b.orbit.apoapse_end);
    assert_eq!(a.orbit.delta_v_equivalent, b.orbit.delta_v_equivalent);
    assert_eq!(rows[0].drag_delta_v, b.orbit.delta_v_equivalent);
    assert_eq!(
        rows[0].peak_tether_temperature,
        b.heating.peak_tether_temperature
    );
    // The segment ended at the apoapse after the pass: within a step, the centre of mass's
    // apoapse altitude at the end is that of the osculating orbit (the radius there).
    assert!(rows[0].end_time > 0.9 * Scene::build(&paper(&single)).unwrap().period);
}

#[test]
fn walk_in_manoeuvres_without_air_land_the_periapse_where_vis_viva_puts_it() {
    // The periapse at 500 km: the probe, ~120 km below, stays above the 300 km limit, so the corridor
    // walks the periapse in by 5 km per pass (each Δv well below the 5 m/s cap). Point-mass
    // gravity and ρ_b = 1, converged.
    let spec = paper(&[
        ("gravity.model", "\"point-mass\""),
        ("integrator.rho_b", "1.0"),
        ("orbit.periapse_altitude_m", "500000.0"),
        ("aerobraking.target_apoapse_altitude_m", "1000000.0"),
        ("aerobraking.max_passes", "4"),
        ("aerobraking.corridor.quantity", "\"peak_strain_pass\""),
        ("aerobraking.corridor.low", "0.001"),
        ("aerobraking.corridor.high", "0.002"),
        ("aerobraking.corridor.predictor", "\"periapse\""),
    ]);
    let out = run(&spec);
    let rows = passes(&out);
    assert_eq!(out.summary.outcome.status, Status::Ok);
    assert_eq!(rows.len(), 4);
    assert_eq!(out.summary.campaign.passes, 4);
    assert_eq!(out.summary.campaign.end, CampaignEnd::MaxPasses);
    let mu = Scene::build(&spec).unwrap().planet.gm;
    let r_ref = 3_397_000.0;
    for w in rows.windows(2) {
        let (prev, next) = (&w[0], &w[1]);
        assert!(prev.peak_strain_pass.is_nan() && !prev.corridor_inside);
        // The burn aimed 5 km below the previous segment's starting periapse, and hit it.
        let aim = prev.periapse_altitude - 5e3;
        assert!(
            (next.periapse_altitude - aim).abs() < 1e-6,
            "{} vs {aim}",
            next.periapse_altitude
        );
        // Vis-viva at apoapse: v_a = sqrt(2μ r_p / (r_a (r_a + r_p))) before and after; the
        // burn is within one step of the apoapse, where the radial speed is ~0.5 m/s against
        // ~1.2 km/s, so the closed form holds to ~1e-4 of the Δv.
        let va = |ra: f64, rp: f64| (2.0 * mu * rp / (ra * (ra + rp))).sqrt();
        let before = va(prev.apoapse_after + r_ref, prev.periapse_after + r_ref);
        let after = va(next.apoapse_before + r_ref, next.periapse_altitude + r_ref);
        let dv = next.manoeuvre_delta_v;
        assert!(dv < 0.0 && dv > -5.0, "{dv}");
        assert!(
            ((after - before) - dv).abs() < 1e-3 * dv.abs(),
            "{} vs {dv}",
            after - before
        );
        // (Between the burns the centre of mass's osculating apsides still wander, by 1-21 km
        // here: the centre of mass of a librating tether is not on a Keplerian orbit. The
        // vis-viva check at the burn itself, to 1e-9, is the driver's unit test.)
    }
    // Each segment alone conserves energy (ρ_b = 1, converged, no drag): the manoeuvres are
    // between segments.
    assert!(
        out.summary.energy.energy_drift_rel < 1e-8,
        "{}",
        out.summary.energy.energy_drift_rel
    );
    let c = &out.summary.campaign;
    let total: f64 = rows.iter().map(|r| r.manoeuvre_delta_v.abs()).sum();
    assert_eq!(c.manoeuvre_delta_v, total);
    assert_eq!(c.walk_in_passes, 4);
    assert!(c.corridor_hit_rate.is_nan());
}

#[test]
fn the_run_totals_are_the_sums_and_worsts_of_its_passes() {
    let spec = paper(&[
        ("orbit.periapse_altitude_m", "235000.0"),
        ("tether.material", "\"zylon-pbo\""),
        ("aerobraking.target_apoapse_altitude_m", "6000000.0"),
        ("aerobraking.max_passes", "6"),
        ("aerobraking.pass_density_sigma", "0.3"),
        ("aerobraking.seed", "11"),
        (
            "aerobraking.corridor.quantity",
            "\"peak_tether_temperature_k\"",
        ),
        ("aerobraking.corridor.low", "400.0"),
        ("aerobraking.corridor.high", "500.0"),
    ]);
    let out = run(&spec);
    let rows = passes(&out);
    let (s, c) = (&out.summary, &out.summary.campaign);
    assert_eq!(s.outcome.status, Status::Ok, "{}", s.outcome.status_detail);
    assert_eq!(c.passes as usize, rows.len());
    assert!(rows.len() >= 2);
    let drag: f64 = rows.iter().map(|r| r.drag_delta_v).sum();
    assert_eq!(c.drag_delta_v, drag);
    assert_eq!(s.orbit.delta_v_equivalent, drag);
    let man: f64 =
        rows.iter().map(|r| r.manoeuvre_delta_v.abs()).sum::<f64>() + c.final_raise_delta_v.abs();
    assert!((c.manoeuvre_delta_v - man).abs() <= 1e-12 * man.max(1.0));
    let worst = rows
        .iter()
        .map(|r| r.peak_strain_pass)
        .fold(f64::MIN, f64::max);
    assert_eq!(s.strain.peak_strain_pass, worst);
    let hottest = rows
        .iter()
        .map(|r| r.peak_tether_temperature)
        .fold(f64::MIN, f64::max);
    assert_eq!(s.heating.peak_tether_temperature, hottest);
    let lowest = rows
        .iter()
        .map(|r| r.min_probe_altitude)
        .fold(f64::MAX, f64::min);
    assert_eq!(s.probe.min_probe_altitude, lowest);
    let slack: u64 = rows.iter().map(|r| r.slack_events).sum();
    assert_eq!(s.strain.slack_events, slack);
    // Each pass one after the other, and the apoapse carried over from pass to pass.
    for w in rows.windows(2) {
        assert_eq!(w[1].start_time, w[0].end_time);
        assert_eq!(w[1].pass, w[0].pass + 1);
    }
    // Densities dispersed pass by pass, the same in a second run (determinism).
    assert!(rows.iter().any(|r| (r.density_factor - 1.0).abs() > 1e-3));
    let again = run(&spec);
    assert_eq!(passes(&again), rows);
    // The propellant balance: the spacecraft without tether for the drag Δv, less the
    // manoeuvres of the tethered system (rocket equation, Isp 320 s).
    let scene = Scene::build(&spec).unwrap();
    let m_all: f64 = scene.masses.iter().sum();
    let m_sc = m_all - scene.tether_mass;
    let prop = |m: f64, dv: f64| m * (dv / (320.0 * 9.80665)).exp_m1();
    let saved = prop(m_sc, drag) - prop(m_all, c.manoeuvre_delta_v);
    assert!((c.propellant_saved - saved).abs() < 1e-9 * saved.abs().max(1.0));
    assert!((c.mass_benefit - (saved - scene.tether_mass)).abs() < 1e-9 * saved.abs().max(1.0));
}

#[test]
fn bad_aerobraking_sections_are_refused_naming_the_key() {
    let cases: [(&[(&str, &str)], &str); 5] = [
        (
            &[("aerobraking.target_apoapse_altitude_m", "-1.0")],
            "aerobraking.target_apoapse_altitude_m",
        ),
        (
            &[
                ("aerobraking.target_apoapse_altitude_m", "1e6"),
                ("aerobraking.max_passes", "0"),
            ],
            "aerobraking.max_passes",
        ),
        (
            &[
                ("aerobraking.target_apoapse_altitude_m", "1e6"),
                ("aerobraking.corridor.quantity", "\"peak_strain_pass\""),
                ("aerobraking.corridor.low", "2.0"),
                ("aerobraking.corridor.high", "1.0"),
            ],
            "aerobraking.corridor.high",
        ),
        (
            &[
                ("aerobraking.target_apoapse_altitude_m", "1e6"),
                ("heating.model", "\"none\""),
                (
                    "aerobraking.corridor.quantity",
                    "\"peak_tether_temperature_k\"",
                ),
                ("aerobraking.corridor.low", "300.0"),
                ("aerobraking.corridor.high", "400.0"),
            ],
            "aerobraking.corridor.quantity",
        ),
        (
            &[
                ("aerobraking.target_apoapse_altitude_m", "1e6"),
                ("integrator.accuracy", "0.01"),
            ],
            "aerobraking",
        ),
    ];
    for (overrides, key) in cases {
        let mut tree: toml::Value = toml::from_str(PAPER_AEROBRAKING).unwrap();
        let mut all = vec![("integrator.accuracy", "0.0")];
        all.extend_from_slice(overrides);
        for (k, v) in all {
            let (k, v) = aerotether::scene::paths::parse_assignment(&format!("{k}={v}")).unwrap();
            aerotether::scene::paths::set(&mut tree, &k, v).unwrap();
        }
        let err = SceneSpec::from_toml_value(tree)
            .and_then(|s| Scene::build(&s).map(|_| ()))
            .expect_err(key);
        assert!(err.to_string().contains(key), "{key}: {err}");
    }
}

#[test]
fn a_pass_the_tether_does_not_survive_ends_the_campaign_naming_it() {
    // The paper pass at 200 km heats the Spectra tether to ~1060 K (limit 373 K).
    let out = run(&paper(&[
        ("aerobraking.target_apoapse_altitude_m", "1000000.0"),
        ("aerobraking.max_passes", "5"),
    ]));
    let c = &out.summary.campaign;
    assert_eq!(out.summary.outcome.status, Status::Ok);
    assert_eq!(c.end, CampaignEnd::TetherFailed);
    assert_eq!(c.passes, 1);
    assert!(c.end_detail.starts_with("pass 1:"), "{}", c.end_detail);
    assert!(
        c.end_detail.contains("K (limit 373.1 K)"),
        "{}",
        c.end_detail
    );
    assert!(passes(&out)[0].peak_tether_temperature > 900.0);
}

#[test]
fn shooting_holds_the_temperature_band_on_every_pass_without_dispersions() {
    // The paper system in Zylon with the documented damping, from a 250 km periapse, 8 passes,
    // corridor 400–520 K on the peak tether temperature: the shooting predictor flies each
    // coming pass on a copy of the state, so without density dispersions every pass after the
    // walk-in lands in the band, although the centre of mass's periapse that does it moves by
    // tens of km from pass to pass (the tether's attitude at periapse does not repeat).
    let spec = paper(&[
        ("orbit.periapse_altitude_m", "250000.0"),
        ("tether.viscosity_pa_s", "2.5e9"),
        ("tether.material", "\"zylon-pbo\""),
        ("aerobraking.target_apoapse_altitude_m", "1.0"),
        ("aerobraking.max_passes", "8"),
        (
            "aerobraking.corridor.quantity",
            "\"peak_tether_temperature_k\"",
        ),
        ("aerobraking.corridor.low", "400.0"),
        ("aerobraking.corridor.high", "520.0"),
        ("aerobraking.corridor.max_delta_v_m_per_s", "15.0"),
        ("aerobraking.corridor.predictor", "\"shooting\""),
    ]);
    let out = run(&spec);
    let rows = passes(&out);
    assert_eq!(rows.len(), 8);
    assert_eq!(out.summary.campaign.end, CampaignEnd::MaxPasses);
    assert!(
        !rows[0].corridor_inside,
        "the first pass is the walk-in's start"
    );
    for r in &rows[1..] {
        assert!(
            r.corridor_inside && r.status == Status::Ok,
            "pass {}: {} K",
            r.pass,
            r.corridor_value
        );
    }
    assert_eq!(out.summary.campaign.corridor_hit_rate, 1.0);
    let periapses: Vec<f64> = rows[1..].iter().map(|r| r.periapse_altitude).collect();
    let spread = periapses.iter().cloned().fold(f64::MIN, f64::max)
        - periapses.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 50e3, "periapse spread {spread} m");
}
