//! Campaign output: exact row counts (grid, grid × Monte Carlo), column order, types and
//! metadata, campaign.json, and failures as rows (a physics failure, invalid Monte-Carlo
//! parameters, a panic).

mod campaign_common;

use arrow_schema::DataType;
use campaign_common::*;

#[test]
fn grid_has_one_row_per_point_in_documented_order() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "grid",
        r#"
name = "grid"
base = "base.toml"
[set]
"run.duration_s" = 50.0
"atmosphere.density_scale" = 1.0
[[axes]]
path = "orbit.periapse_altitude_m"
values = [190e3, 200e3, 210e3]
[[axes]]
path = "tether.segments"
linspace = { start = 2, stop = 4, num = 2 }
[[axes]]
path = "integrator.mode"
values = ["one-pass", "converged"]
[execution]
batch_rows = 5
"#,
    );
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 12);
    assert_eq!(rows.files.len(), 3, "12 rows in batches of 5");
    assert_eq!(rows.uints("run_id"), (0..12).collect::<Vec<_>>());
    assert_eq!(rows.uints("grid_index"), (0..12).collect::<Vec<_>>());
    assert_eq!(rows.uints("sample"), vec![0; 12]);
    // First axis slowest, last fastest.
    let peri = rows.floats("periapse_altitude_m");
    assert_eq!(&peri[..4], &[190e3; 4]);
    assert_eq!(&peri[8..], &[210e3; 4]);
    assert_eq!(
        rows.uints("segments")[..4],
        [2, 2, 4, 4],
        "integer axis emits integers"
    );
    assert_eq!(
        rows.strings("mode")[..4],
        ["one-pass", "converged", "one-pass", "converged"]
    );
    assert!(rows.strings("status").iter().all(|s| s == "ok"));

    // Column order: ids, core parameters, the other varied/fixed paths, the summary.
    let names: Vec<&str> = rows.columns.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        &names[..12],
        &[
            "run_id",
            "grid_index",
            "sample",
            "periapse_altitude_m",
            "eccentricity",
            "tether_length_m",
            "tether_diameter_m",
            "segments",
            "rho_b",
            "mode",
            "orbiter_mass_kg",
            "probe_mass_kg"
        ]
    );
    assert!(names.contains(&"run_duration_s"));
    assert!(names.contains(&"atmosphere_density_scale"));
    for required in [
        "peak_strain",
        "peak_strain_element",
        "peak_strain_time_s",
        "peak_stress_pa",
        "peak_strain_pass",
        "strain_limit_exceeded",
        "strength_exceeded",
        "slack_events",
        "slack_events_pass",
        "slack_time_s",
        "apoapse_start_m",
        "apoapse_end_m",
        "delta_apoapse_m",
        "periapse_end_m",
        "min_probe_altitude_m",
        "steps",
        "dt_s",
        "corrector_iterations_mean",
        "corrector_iterations_max",
        "wall_time_s",
        "status",
        "status_detail",
        "tether_mass_kg",
    ] {
        assert!(names.contains(&required), "missing column {required}");
    }
    let ty = |n: &str| rows.columns[rows.col(n)].1.clone();
    assert_eq!(ty("run_id"), DataType::UInt64);
    assert_eq!(ty("segments"), DataType::UInt64);
    assert_eq!(ty("status"), DataType::Utf8);
    assert_eq!(ty("delta_apoapse_m"), DataType::Float64);

    // Metadata: campaign.json and every part file agree on the hash.
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    assert_eq!(meta["run_count"], 12);
    assert_eq!(meta["grid_points"], 12);
    assert_eq!(meta["samples"], 1);
    assert_eq!(meta["kind"], "grid");
    assert_eq!(meta["strain_limit"], 0.03);
    assert_eq!(
        meta["spec_text"].as_str().unwrap(),
        std::fs::read_to_string(&spec).unwrap()
    );
    assert_eq!(
        meta["varied"],
        serde_json::json!(["periapse_altitude_m", "segments", "mode"])
    );
    let hash = meta["spec_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 64);
    for f in &rows.files {
        let kv = kv_metadata(f);
        assert_eq!(kv["spec_hash"], hash);
        assert_eq!(kv["campaign"], "grid");
        assert_eq!(kv["aerotether_version"], env!("CARGO_PKG_VERSION"));
    }
}

#[test]
fn monte_carlo_rows_are_grid_points_times_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "mc",
        r#"
name = "mc"
seed = 99
base = "base.toml"
[set]
"run.duration_s" = 30.0
[[axes]]
path = "tether.length_m"
values = [150e3, 180e3]
[monte_carlo]
samples = 7
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 1000.0
[[monte_carlo.dispersions]]
path = "atmosphere.density_scale"
distribution = "log-normal"
apply = "absolute"
mean = 0.0
sigma = 0.3
[[monte_carlo.dispersions]]
path = "probe.mass_kg"
distribution = "uniform"
apply = "factor"
low = 0.95
high = 1.05
[[monte_carlo.dispersions]]
path = "tether.segments"
distribution = "truncated-normal"
apply = "absolute"
mean = 3.0
sigma = 1.0
low = 1.5
high = 4.49
"#,
    );
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 14);
    assert_eq!(
        rows.uints("grid_index"),
        (0..14).map(|i| i / 7).collect::<Vec<_>>()
    );
    assert_eq!(
        rows.uints("sample"),
        (0..14).map(|i| i % 7).collect::<Vec<_>>()
    );
    let len = rows.floats("tether_length_m");
    assert!(len[..7].iter().all(|&l| l == 150e3) && len[7..].iter().all(|&l| l == 180e3));
    let peri = rows.floats("periapse_altitude_m");
    assert!(
        peri.iter()
            .all(|p| (p - 200e3).abs() < 6000.0 && *p != 200e3)
    );
    let scale = rows.floats("atmosphere_density_scale");
    assert!(scale.iter().all(|s| *s > 0.0 && *s != 1.0));
    let mass = rows.floats("probe_mass_kg");
    assert!(mass.iter().all(|m| (475.0..525.0).contains(m)));
    let seg = rows.uints("segments");
    assert!(seg.iter().all(|s| (2..=4).contains(s)), "{seg:?}");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    assert_eq!(meta["kind"], "monte_carlo");
    assert_eq!(meta["samples"], 7);
    assert_eq!(meta["run_count"], 14);
}

#[test]
fn failures_are_rows() {
    let tmp = tempfile::tempdir().unwrap();
    // Converged mode with a one-iteration cap fails in the first step; 50 is fine. The
    // Monte-Carlo draw of the diameter is negative for about half the samples: those runs are
    // invalid_parameters rows, not a campaign error.
    let spec = write_spec(
        tmp.path(),
        "fail",
        r#"
name = "fail"
seed = 3
base = "base.toml"
[set]
"run.duration_s" = 20.0
"integrator.mode" = "converged"
[[axes]]
path = "integrator.max_iterations"
values = [1, 50]
[monte_carlo]
samples = 6
[[monte_carlo.dispersions]]
path = "tether.diameter_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 0.004
"#,
    );
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 12);
    let status = rows.strings("status");
    let detail = rows.strings("status_detail");
    let diam = rows.floats("tether_diameter_m");
    let mut saw = [0; 3];
    for i in 0..12 {
        if diam[i] <= 0.0 {
            assert_eq!(status[i], "invalid_parameters", "run {i}");
            assert!(detail[i].contains("tether.diameter_m"), "{}", detail[i]);
            saw[0] += 1;
        } else if i < 6 {
            assert_eq!(status[i], "corrector_failed", "run {i}: {}", detail[i]);
            saw[1] += 1;
        } else {
            assert_eq!(status[i], "ok", "run {i}: {}", detail[i]);
            saw[2] += 1;
        }
    }
    assert!(
        saw.iter().all(|&n| n > 0),
        "every kind of row occurs: {saw:?}"
    );
}

#[test]
fn a_panicking_run_is_a_row() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "p",
        r#"
name = "p"
base = "base.toml"
[set]
"run.duration_s" = 10.0
[[axes]]
path = "tether.length_m"
values = [150e3, 160e3, 170e3]
"#,
    );
    let out = tmp.path().join("out");
    let o = bin()
        .args(["campaign", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--quiet")
        .env("AEROTETHER_TEST_PANIC_RUN", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.strings("status"), ["ok", "panic", "ok"]);
    assert!(rows.strings("status_detail")[1].contains("injected panic"));
    assert_eq!(rows.floats("tether_length_m")[1], 160e3);
}

/// Issue 14: the snap-load window columns follow `run.snap_windows_s` of the campaign (one
/// setting for all runs), placed after `pass_end_s`, and a run shorter than a window marks it
/// incomplete.
#[test]
fn issue14_snap_window_columns_follow_the_campaign_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "windows",
        r#"
name = "windows"
base = "base.toml"
[set]
"run.duration_s" = 50.0
"run.snap_windows_s" = [20.0, 600.0]
[[axes]]
path = "tether.segments"
values = [2, 3]
"#,
    );
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &["--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 2);
    let names: Vec<&str> = rows.columns.iter().map(|(n, _)| n.as_str()).collect();
    let at = |n: &str| names.iter().position(|c| *c == n);
    let pass_end = at("pass_end_s").expect("pass_end_s");
    assert_eq!(
        &names[pass_end + 1..pass_end + 6],
        &[
            "peak_strain_exit_20s",
            "peak_strain_exit_20s_element",
            "peak_strain_exit_20s_time_s",
            "slack_events_exit_20s",
            "exit_20s_complete",
        ]
    );
    assert!(at("peak_strain_exit_600s").is_some());
    for default in ["peak_strain_exit_300s", "peak_strain_exit_1000s"] {
        assert!(
            at(default).is_none(),
            "{default} is not a window of this campaign"
        );
    }
}

/// Issue 16 item 8: a value that does not apply is null, never NaN. The test base's 300 s
/// started at apoapse (true anomaly 180°) never reach the atmosphere, so every in-pass column is null; an ok row
/// has no NaN anywhere (floats that apply are finite).
#[test]
fn issue16_not_applicable_values_are_null_not_nan() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "nulls",
        "name = \"nulls\"\nbase = \"base.toml\"\n[set]\n\"orbit.true_anomaly_deg\" = 180.0\n[[axes]]\npath = \"tether.length_m\"\nvalues = [150e3, 180e3]\n",
    );
    let out = tmp.path().join("out");
    let o = campaign(&spec, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 2);
    for name in [
        "peak_strain_pass",
        "pass_start_s",
        "pass_end_s",
        "peak_strain_exit_300s",
        "energy_balance_rel",
    ] {
        let i = rows.col(name);
        for r in rows.unique() {
            assert_eq!(r[i], Cell::Null, "{name} must be null without a pass");
        }
    }
    let status = rows.col("status");
    for r in rows.unique() {
        assert_eq!(r[status], Cell::S("ok".into()));
        for (j, (name, _)) in rows.columns.iter().enumerate() {
            if let Cell::F(bits) = r[j] {
                assert!(
                    f64::from_bits(bits).is_finite(),
                    "{name} is not finite in an ok row"
                );
            }
        }
    }
}
