//! Issue 33 acceptance: impossible or ambiguous work is refused before any of it is done (exit
//! 2, the option or key and the value named, nothing written), valid edge cases are still
//! accepted, an override of one of two exclusive keys replaces the other, `check` validates the
//! studies, and implausible values warn without changing the run.

mod campaign_common;

use std::path::Path;

use arrow_array::{Array, Float64Array, RecordBatch};
use campaign_common::*;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// The row of a `run` output directory (its `summary.parquet`) without `wall_time_s`.
fn run_row(dir: &Path) -> RecordBatch {
    let f = std::fs::File::open(dir.join("summary.parquet")).unwrap();
    let mut reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let batch = reader.next().unwrap().unwrap();
    let keep: Vec<usize> = (0..batch.num_columns())
        .filter(|&i| batch.schema().field(i).name() != "wall_time_s")
        .collect();
    batch.project(&keep).unwrap()
}

/// A float column of a `run` row.
fn run_value(dir: &Path, name: &str) -> f64 {
    let b = run_row(dir);
    let c = b.column_by_name(name).unwrap();
    c.as_any().downcast_ref::<Float64Array>().unwrap().value(0)
}

/// Asserts that `got` are `want` to 1e-9 s (a step count times the fitted step).
fn times(got: Vec<f64>, want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-9, "{got:?} vs {want:?}");
    }
}

/// Five axes of 10⁶ values each: 10³⁰ runs. The base scene does not exist, so a refusal that
/// names the run count (and not the missing base) shows that the count was judged from the
/// axis lengths alone, before any scene file was read or built.
const HUGE: &str = r#"name = "huge"
base = "no_such_base.toml"
[[axes]]
path = "tether.length_m"
linspace = { start = 1.0e5, stop = 2.0e5, num = 1000000 }
[[axes]]
path = "tether.diameter_m"
linspace = { start = 1.0e-3, stop = 3.0e-3, num = 1000000 }
[[axes]]
path = "orbit.periapse_altitude_m"
linspace = { start = 1.8e5, stop = 2.2e5, num = 1000000 }
[[axes]]
path = "integrator.rho_b"
linspace = { start = 0.0, stop = 1.0, num = 1000000 }
[[axes]]
path = "probe.mass_kg"
linspace = { start = 400.0, stop = 600.0, num = 1000000 }
"#;

const SIZING: &str =
    "\n[sizing]\ndiameter_min_m = 1.0e-3\ndiameter_max_m = 4.0e-3\ntolerance_m = 1.0e-4\n";
const TARGET: &str = "\n[target]\napoapse_altitude_m = 4.0e6\ntolerance_m = 5.0e4\nperiapse_min_m = 1.8e5\nperiapse_max_m = 2.3e5\napoapse_band_m = 2.0e5\nperiapse_tolerance_m = 1000.0\n";

#[test]
fn impossible_run_counts_are_refused_from_the_axis_lengths() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let plain = write_spec(t, "huge", HUGE);
    let size_text = HUGE
        .replace("path = \"tether.diameter_m\"", "path = \"tether.segments\"")
        .replace("start = 1.0e-3, stop = 3.0e-3", "start = 1, stop = 1000000");
    let size = write_spec(t, "huge_size", &(size_text + SIZING));
    let target = write_spec(
        t,
        "huge_target",
        &(HUGE.replace("orbit.periapse_altitude_m", "orbiter.mass_kg") + TARGET),
    );
    let out = t.join("out");
    let before = listing(t);
    let needles = ["`axes`", "1.000e30 runs", "at most 1000000000 runs"];
    let mut failures = Vec::new();
    for (what, args) in [
        ("check", vec!["check", plain.to_str().unwrap()]),
        (
            "campaign",
            vec![
                "campaign",
                plain.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        ),
        (
            "slurm",
            vec![
                "slurm",
                plain.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--shards",
                "4",
            ],
        ),
        (
            "size",
            vec![
                "size",
                size.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        ),
        ("check size", vec!["check", size.to_str().unwrap()]),
        (
            "target",
            vec![
                "target",
                target.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        ),
        ("check target", vec!["check", target.to_str().unwrap()]),
    ] {
        let o = run(&args);
        refused(what, &o, &needles, &mut failures);
        if stderr(&o).contains("no_such_base") {
            failures.push(format!("{what}: the base scene was read before the count"));
        }
    }
    if listing(t) != before {
        failures.push("a refused command wrote files".into());
    }
    finish(failures);
}

#[test]
fn the_largest_run_count_the_limit_allows_is_accepted() {
    let tmp = tempfile::tempdir().unwrap();
    // 1000 × 1000 grid points × 1000 samples = 10⁹ runs, exactly the limit.
    let spec = write_spec(
        tmp.path(),
        "limit",
        "name = \"limit\"\nbase = \"base.toml\"\n\
         [[axes]]\npath = \"tether.length_m\"\nlinspace = { start = 1.5e5, stop = 1.8e5, num = 1000 }\n\
         [[axes]]\npath = \"integrator.rho_b\"\nlinspace = { start = 0.0, stop = 1.0, num = 1000 }\n\
         [monte_carlo]\nsamples = 1000\n[[monte_carlo.dispersions]]\npath = \"probe.mass_kg\"\n\
         distribution = \"uniform\"\napply = \"factor\"\nlow = 0.95\nhigh = 1.05\n",
    );
    let o = run_ok(&["check", spec.to_str().unwrap()]);
    assert!(
        stdout(&o).contains("runs         1000000000 = 1000000 grid points x 1000 samples"),
        "{}",
        stdout(&o)
    );
    // One sample more is one run too many per grid point.
    let over = std::fs::read_to_string(&spec)
        .unwrap()
        .replace("samples = 1000", "samples = 1001");
    let spec2 = tmp.path().join("over.toml");
    std::fs::write(&spec2, over).unwrap();
    let mut failures = Vec::new();
    refused(
        "10^9 + 10^6 runs",
        &run(&["check", spec2.to_str().unwrap()]),
        &["`axes`", "1.001e9 runs"],
        &mut failures,
    );
    finish(failures);
}

#[test]
fn unbounded_precision_ladders_are_refused_before_running() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, BASE).unwrap();
    let out = tmp.path().join("out");
    let mut failures = Vec::new();
    for (opt, value, needle) in [
        ("--rungs", "30", "an integer from 2 to 12"),
        ("--rungs", "1", "an integer from 2 to 12"),
        ("--extra-coarse-rungs", "9", "an integer from 0 to 4"),
        (
            "--richardson-steps",
            "4000000000",
            "an integer from 1 to 1073741824",
        ),
    ] {
        let o = run(&[
            "precision",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plot",
            opt,
            value,
        ]);
        refused(
            &format!("precision {opt} {value}"),
            &o,
            &[&format!("`{opt}`"), value, needle],
            &mut failures,
        );
    }
    // The per-scene bound: 12 rungs of a 200-orbit scene of 96 segments exceed 2^30 steps.
    let long = BASE
        .replace("duration_s = 300.0", "duration_s = 3.0e6")
        .replace("segments = 4", "segments = 96")
        .replace("model = \"exponential\"", "model = \"none\"");
    std::fs::write(&scene, long).unwrap();
    let o = run(&[
        "precision",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--rungs",
        "12",
    ]);
    refused(
        "precision of a long stiff scene",
        &o,
        &[
            "`--rungs`",
            "12",
            "rungs on this scene",
            "1073741824 steps per run",
        ],
        &mut failures,
    );
    if out.exists() {
        failures.push("precision wrote its output directory".into());
    }
    finish(failures);
}

#[test]
fn slurm_options_are_validated_in_slurm_syntax() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(
        tmp.path(),
        "small",
        "name = \"small\"\nbase = \"base.toml\"\n[[axes]]\npath = \"tether.length_m\"\nvalues = [1.5e5, 1.8e5]\n",
    );
    let out = tmp.path().join("out");
    let s = spec.to_str().unwrap();
    let o = out.to_str().unwrap();
    let mut failures = Vec::new();
    for (opt, value) in [
        ("--time", "::::"),
        ("--time", "1:60"),
        ("--time", "1-24:00:00"),
        ("--time", "2:00:00:00"),
        ("--time", "1h"),
        ("--partition", "a,,b"),
        ("--partition", "-x"),
        ("--cpus-per-task", "0"),
        ("--cpus-per-task", "5000"),
    ] {
        let arg = format!("{opt}={value}");
        let r = run(&["slurm", s, "--out", o, "--shards", "2", &arg]);
        refused(
            &format!("slurm {opt} {value}"),
            &r,
            &[opt, value],
            &mut failures,
        );
    }
    if out.exists() {
        failures.push("a refused slurm command wrote its directory".into());
    }
    finish(failures);
    for time in ["90", "1-00:00:00", "30:00", "2-12"] {
        let dir = tmp.path().join(format!("ok_{}", time.replace(':', "_")));
        run_ok(&[
            "slurm",
            s,
            "--out",
            dir.to_str().unwrap(),
            "--shards",
            "2",
            "--time",
            time,
            "--partition",
            "short,long",
        ]);
        let script = std::fs::read_to_string(dir.join("slurm/campaign.sbatch")).unwrap();
        assert!(
            script.contains(&format!("#SBATCH --time={time}\n")),
            "{script}"
        );
        assert!(
            script.contains("#SBATCH --partition=short,long\n"),
            "{script}"
        );
    }
}

#[test]
fn overrides_of_exclusive_keys_replace_the_other_and_duplicates_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // The base scene gives the duration in orbits.
    let orbits = BASE.replace("duration_s = 300.0", "duration_orbits = 0.01");
    let scene = t.join("scene.toml");
    std::fs::write(&scene, &orbits).unwrap();
    let sc = scene.to_str().unwrap();

    // `run --set run.duration_s=...` asks for that duration, and says what it replaced.
    let out = t.join("run");
    let o = run_ok(&[
        "run",
        sc,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "run.duration_s=120",
    ]);
    assert!(
        stderr(&o).contains("(--set run.duration_s replaces run.duration_orbits of the file)"),
        "{}",
        stderr(&o)
    );
    times(vec![run_value(&out, "end_time_s")], &[120.0]);

    // A campaign's [set] does the same for its base scene.
    std::fs::write(t.join("base.toml"), &orbits).unwrap();
    let spec = t.join("c.toml");
    std::fs::write(
        &spec,
        "name = \"c\"\nbase = \"base.toml\"\n[set]\n\"run.duration_s\" = 90.0\n[[axes]]\npath = \"tether.length_m\"\nvalues = [1.5e5, 1.8e5]\n",
    )
    .unwrap();
    let o = run_ok(&["check", spec.to_str().unwrap()]);
    assert!(
        stdout(&o)
            .contains("run.duration_s = 90.0 (replaces run.duration_orbits of the base scene)"),
        "{}",
        stdout(&o)
    );
    let cdir = t.join("c_out");
    let r = campaign(&spec, &cdir, &[]);
    assert!(r.status.success(), "{}", stderr(&r));
    times(read_rows(&cdir).floats("end_time_s"), &[90.0, 90.0]);

    // An axis over the other key of the pair replaces it run by run.
    let axis = t.join("axis.toml");
    std::fs::write(
        &axis,
        "name = \"axis\"\nbase = \"base.toml\"\n[[axes]]\npath = \"run.duration_s\"\nvalues = [60.0, 80.0]\n",
    )
    .unwrap();
    let adir = t.join("axis_out");
    let r = campaign(&axis, &adir, &[]);
    assert!(r.status.success(), "{}", stderr(&r));
    let mut d = read_rows(&adir).floats("end_time_s");
    d.sort_by(f64::total_cmp);
    times(d, &[60.0, 80.0]);

    // Refused: a key given twice, both keys of a pair together, two keys of one file.
    let mut failures = Vec::new();
    let (x1, x2, x3) = (t.join("x1"), t.join("x2"), t.join("x3"));
    for (what, args, needles) in [
        (
            "--set twice",
            vec![
                "run",
                sc,
                "--out",
                x1.to_str().unwrap(),
                "--set",
                "run.duration_s=700",
                "--set",
                "run.duration_s=800",
            ],
            vec!["`--set run.duration_s`", "800", "given once"],
        ),
        (
            "--set both of a pair",
            vec![
                "run",
                sc,
                "--out",
                x2.to_str().unwrap(),
                "--set",
                "run.duration_s=700",
                "--set",
                "run.duration_orbits=2",
            ],
            vec!["`--set run.duration_orbits`", "2", "exclusive"],
        ),
        (
            "converge --set twice",
            vec![
                "converge",
                sc,
                "--out",
                x3.to_str().unwrap(),
                "--segments",
                "2,4",
                "--set",
                "tether.diameter_m=0.002",
                "--set",
                "tether.diameter_m=0.003",
            ],
            vec!["`--set tether.diameter_m`", "0.003"],
        ),
    ] {
        refused(what, &run(&args), &needles, &mut failures);
    }
    for (name, text, needles) in [
        (
            "set_twice",
            "base = \"base.toml\"\n[set]\n\"tether.length_m\" = 1.5e5\n[set.tether]\nlength_m = 1.6e5\n",
            // `[set]` is read as a sorted table: either spelling may be the second.
            vec!["set.\"tether.length_m\"", "given once"],
        ),
        (
            "set_pair",
            "base = \"base.toml\"\n[set]\n\"run.duration_s\" = 60.0\n\"run.duration_orbits\" = 0.5\n",
            vec!["set.\"run.duration_", "run.duration_orbits", "exclusive"],
        ),
        (
            "set_and_axis_pair",
            "base = \"base.toml\"\n[set]\n\"run.duration_s\" = 60.0\n[[axes]]\npath = \"run.duration_orbits\"\nvalues = [0.1, 0.2]\n",
            vec!["axes[0].path", "run.duration_orbits", "exclusive"],
        ),
    ] {
        let p = t.join(format!("{name}.toml"));
        std::fs::write(&p, text).unwrap();
        refused(
            name,
            &run(&["check", p.to_str().unwrap()]),
            &needles,
            &mut failures,
        );
    }
    let both = t.join("both.toml");
    std::fs::write(
        &both,
        orbits.replace("[run]\n", "[run]\nduration_s = 60.0\n"),
    )
    .unwrap();
    refused(
        "both keys in one file",
        &run(&[
            "run",
            both.to_str().unwrap(),
            "--out",
            t.join("x4").to_str().unwrap(),
        ]),
        &["run.duration_orbits", "(both given)"],
        &mut failures,
    );
    for d in ["x1", "x2", "x3", "x4"] {
        if t.join(d).exists() {
            failures.push(format!("{d}: a refused run wrote its directory"));
        }
    }
    finish(failures);
}

#[test]
fn check_validates_and_estimates_the_studies() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let grid = "name = \"study\"\nbase = \"base.toml\"\n[set]\n\"run.snap_windows_s\" = [100.0]\n[[axes]]\npath = \"tether.length_m\"\nvalues = [1.5e5, 1.8e5]\n";
    let size = write_spec(t, "size", &format!("{grid}{SIZING}"));
    let o = run_ok(&["check", size.to_str().unwrap()]);
    // 2 + ceil(log2(3e-3 / 1e-4)) = 2 + 5 runs per grid point.
    assert!(
        stdout(&o).contains("at most: 7 runs per grid point, 14 runs in all"),
        "{}",
        stdout(&o)
    );
    assert!(stdout(&o).contains("ok: "), "{}", stdout(&o));
    let target = write_spec(t, "target", &format!("{grid}{TARGET}"));
    let o = run_ok(&["check", target.to_str().unwrap()]);
    // 2 + 3 ceil(log2(5e4 / 1e3)) + 4 replicas = 2 + 18 + 4.
    assert!(
        stdout(&o).contains("about: 24 runs per grid point, 48 runs in all"),
        "{}",
        stdout(&o)
    );
    // A bad study table is named, as `size`/`target` would name it.
    let bad = write_spec(
        t,
        "bad",
        &format!("{grid}{}", SIZING.replace("1.0e-4", "-1.0")),
    );
    let mut failures = Vec::new();
    refused(
        "check of a bad sizing table",
        &run(&["check", bad.to_str().unwrap()]),
        &["`sizing.tolerance_m`", "-1"],
        &mut failures,
    );
    finish(failures);
    // No output directory appeared: check runs nothing but its calibration in memory.
    assert!(!t.join("out").exists());
}

#[test]
fn implausible_values_warn_and_change_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let scene = t.join("scene.toml");
    std::fs::write(&scene, BASE).unwrap();
    let sc = scene.to_str().unwrap();
    let plain = t.join("plain");
    let o = run_ok(&["run", sc, "--out", plain.to_str().unwrap()]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // The same scene with a periapse of 150 m (meant km) and a scale height of 11.1 m.
    for (set, needles) in [
        (
            "orbit.periapse_altitude_m=150",
            ["warning: orbit.periapse_altitude_m = 150", "in km?"],
        ),
        (
            "atmosphere.scale_height_m=11.1",
            ["warning: atmosphere.scale_height_m = 11.1", "in km?"],
        ),
        (
            "tether.diameter_m=2.4",
            ["warning: tether.diameter_m = 2.4", "in mm?"],
        ),
    ] {
        let dir = t.join(set.replace(['.', '='], "_"));
        let loud = run(&["run", sc, "--out", dir.to_str().unwrap(), "--set", set]);
        for n in needles {
            assert!(stderr(&loud).contains(n), "{set}: {}", stderr(&loud));
        }
        // Warnings never change results: the quiet run (no warning printed) writes the same row.
        let qdir = t.join(format!("{}_quiet", dir.display()));
        let quiet = run(&[
            "run",
            sc,
            "--out",
            qdir.to_str().unwrap(),
            "--set",
            set,
            "--quiet",
        ]);
        assert_eq!(loud.status.code(), quiet.status.code());
        assert!(!stderr(&quiet).contains("warning"));
        assert_eq!(run_row(&dir), run_row(&qdir), "{set}");
    }
    // `check` warns of an axis value, naming the axis.
    let spec = write_spec(
        t,
        "km",
        "name = \"km\"\nbase = \"base.toml\"\n[[axes]]\npath = \"orbit.periapse_altitude_m\"\nlinspace = { start = 150.0, stop = 220.0, num = 8 }\n",
    );
    let o = run(&["check", spec.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("warning: axes[0] orbit.periapse_altitude_m = 150.0: orbit.periapse_altitude_m = 150: a periapse under 40 km"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("(and 7 more of the axis's values)"),
        "{}",
        stderr(&o)
    );
}
