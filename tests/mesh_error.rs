//! Issue 34 item 1: the row's mesh error estimate (`integrator.mesh_error_estimate`). On the
//! paper system's pass (2000 s from true anomaly −40°, the converged Newton corrector at its
//! automatic step, whose step error is ~1e-6 of the mesh error), the estimate of Δapoapse and of
//! the probe's lowest altitude brackets the true mesh error within 2× at 6, 12 and 24 segments,
//! the truth being the Richardson value of independent 48- and 96-segment runs; the estimate is
//! exactly the Richardson formula applied to an independent run of the partner mesh; outputs
//! that do not converge in N have none; and a scene without the setting is unchanged.

use aerotether::run::assess::Estimated;
use aerotether::run::{RunSummary, Status, run_scene};
use aerotether::scene::Scene;
use aerotether::stepper::Workspace;

fn pass_run(segments: u32, mesh: &str) -> RunSummary {
    pass_run_with(segments, mesh, &[])
}

/// [`pass_run`] with more `KEY=VALUE` settings (a key given again replaces the earlier one).
fn pass_run_with(segments: u32, mesh: &str, extra: &[&str]) -> RunSummary {
    let text = std::fs::read_to_string(format!(
        "{}/campaigns/paper_aerobraking.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut tree: toml::Value = toml::from_str(&text).unwrap();
    let sets = [
        format!("tether.segments={segments}"),
        "integrator.accuracy=0.0".into(),
        "integrator.solver=\"newton\"".into(),
        "run.duration_s=2000.0".into(),
        "orbit.start=\"true-anomaly\"".into(),
        "orbit.true_anomaly_deg=-40.0".into(),
        format!("integrator.mesh_error_estimate=\"{mesh}\""),
    ];
    for a in sets.iter().map(String::as_str).chain(extra.iter().copied()) {
        let (k, v) = aerotether::scene::paths::parse_assignment(a).unwrap();
        // (A later assignment of the same key replaces the earlier one.)
        aerotether::scene::paths::set(&mut tree, &k, v).unwrap();
    }
    let spec = aerotether::scene::SceneSpec::from_toml_value(tree).unwrap();
    let s = run_scene(&Scene::build(&spec).unwrap(), &mut Workspace::new()).summary;
    assert_eq!(
        s.outcome.status,
        Status::Ok,
        "{segments}: {}",
        s.outcome.status_detail
    );
    s
}

const QUANTITIES: [(Estimated, &str); 2] = [
    (Estimated::DeltaApoapse, "delta_apoapse_m"),
    (Estimated::MinProbeAltitude, "min_probe_altitude_m"),
];

fn mesh_est(s: &RunSummary, q: Estimated) -> f64 {
    let all = Estimated::all(
        &s.windows.0.iter().map(|_| 0.0).collect::<Vec<_>>(),
        !s.heating.peak_tether_temperature.is_nan(),
    );
    let i = all.iter().position(|x| *x == q).unwrap();
    s.assessment
        .as_ref()
        .unwrap()
        .mesh_error_est
        .as_ref()
        .unwrap()[i]
}

#[test]
fn the_mesh_estimate_brackets_the_true_mesh_error() {
    let r48 = pass_run(48, "none");
    let r96 = pass_run(96, "none");
    for (q, name) in QUANTITIES {
        // Order-2 Richardson of the two finest meshes: the reference value.
        let truth = q.value(&r96) + (q.value(&r96) - q.value(&r48)) / 3.0;
        for (n, partner) in [
            (6, "fine"),
            (12, "fine"),
            (24, "fine"),
            (12, "coarse"),
            (24, "coarse"),
        ] {
            let s = pass_run(n, partner);
            let true_error = (q.value(&s) - truth).abs();
            let est = mesh_est(&s, q);
            let ratio = est / true_error;
            println!(
                "{name} N = {n} ({partner}): value {:.6e}, true mesh error {true_error:.4e}, estimate {est:.4e} (ratio {ratio:.3})",
                q.value(&s)
            );
            assert!(
                (0.5..=2.0).contains(&ratio),
                "{name} at N = {n} ({partner}): estimate {est} against the true error {true_error}"
            );
        }
    }
}

#[test]
fn the_estimate_is_richardson_on_the_partner_mesh_and_null_where_n_does_not_converge() {
    let s6 = pass_run(6, "fine");
    let s12 = pass_run(12, "none");
    let c12 = pass_run(12, "coarse");
    let c6 = pass_run(6, "coarse");
    for (q, _) in QUANTITIES {
        let (a, b) = (q.value(&s6), q.value(&s12));
        // Richardson in h = L/N at order 2: 4/3 |q(h) − q(h/2)| and 1/3 |q(h) − q(2h)|.
        let fine = (a - b).abs() * (1.0 / 36.0) / (1.0 / 36.0 - 1.0 / 144.0);
        let coarse = (b - a).abs() * (1.0 / 144.0) / (1.0 / 36.0 - 1.0 / 144.0);
        assert!((mesh_est(&s6, q) - fine).abs() <= 1e-12 * fine, "{q:?}");
        assert!(
            (mesh_est(&c12, q) - coarse).abs() <= 1e-12 * coarse,
            "{q:?}"
        );
        // The setting does not change the reported run.
        assert_eq!(q.value(&s12), q.value(&c12));
        // A 3-segment partner is outside the asymptotic range: no estimate, not a small one.
        assert!(mesh_est(&c6, q).is_nan(), "{q:?}");
    }
    for q in Estimated::all(&[300.0, 1000.0], false) {
        if !q.converges_in_segments() {
            assert!(mesh_est(&s6, q).is_nan(), "{q:?} has no mesh estimate");
        }
    }
    let a = s6.assessment.as_ref().unwrap();
    assert_eq!(a.runs, 2, "the run and its partner");
    assert!(a.error_est.is_none(), "no step estimate was asked for");
    assert!(pass_run(6, "none").assessment.is_none());
}

/// Issue 34 item 1: the accuracy target refines N as well as dt. At 12 segments the coarse
/// estimate of Δapoapse is ~6 % of it, at 24 ~1 %; a 3 % target with two doublings allowed
/// stops at 24 (one doubling), reports exactly the 24-segment run, and estimates its mesh error
/// from the 12-segment run it already has (|q(24) − q(12)|/3); with no doubling allowed the row
/// says that the mesh target was not met.
#[test]
fn the_accuracy_target_doubles_the_mesh_until_its_mesh_estimate_meets_it() {
    let target = [
        "integrator.accuracy=0.03",
        "integrator.accuracy_on=[\"delta_apoapse_m\", \"min_probe_altitude_m\"]",
    ];
    let refine = |doublings: u32| {
        let d = format!("integrator.max_mesh_refinements={doublings}");
        let mut sets = target.to_vec();
        sets.push(&d);
        pass_run_with(12, "coarse", &sets)
    };
    let plain12 = pass_run(12, "none");
    let plain24 = pass_run(24, "none");

    let r = refine(2);
    let a = r.assessment.as_ref().unwrap();
    assert_eq!(a.mesh_refinements, 1, "one doubling: 12 -> 24");
    assert_eq!(a.segments_run, 24);
    assert_eq!(a.step_mesh_met, Some((true, true)));
    assert_eq!(a.accuracy_met, Some(true));
    assert_eq!(r.outcome.nodes, plain24.outcome.nodes);
    for (q, name) in QUANTITIES {
        // The reported run is the 24-segment run, bit for bit.
        assert_eq!(q.value(&r), q.value(&plain24), "{name}");
        let want = (q.value(&plain24) - q.value(&plain12)).abs() / 3.0;
        let got = mesh_est(&r, q);
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "{name}: {got} against {want}"
        );
        assert!(got <= 0.03 * q.value(&r).abs(), "{name}");
    }
    // The step ladders at 12 and 24 segments (each a run and its dt/2 partner) and the
    // 6-segment partner of the first estimate: five runs.
    assert_eq!(a.runs, 5);

    let capped = refine(0);
    let c = capped.assessment.as_ref().unwrap();
    assert_eq!((c.mesh_refinements, c.segments_run), (0, 12));
    assert_eq!(
        c.step_mesh_met,
        Some((true, false)),
        "the step met it, the mesh did not"
    );
    assert_eq!(c.accuracy_met, Some(false));
    let e = mesh_est(&capped, Estimated::DeltaApoapse);
    assert!(e > 0.03 * Estimated::DeltaApoapse.value(&capped).abs());
    assert_eq!(
        Estimated::DeltaApoapse.value(&capped),
        Estimated::DeltaApoapse.value(&plain12)
    );
}
