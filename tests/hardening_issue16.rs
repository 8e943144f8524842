//! Issue 16 acceptance: hostile files, absurd values and bad directories are refused with exit
//! code 2, a message naming the key path (or file and field) and the value, no panic or
//! backtrace, and nothing written. One table-driven test per class (1, 3, 4, 5, 6, 7).

mod campaign_common;

use std::path::{Path, PathBuf};

use campaign_common::*;

/// A small grid campaign over the test base scene: 2 runs of 60 s.
const GOOD: &str = "name = \"good\"\nbase = \"base.toml\"\n[set]\n\"run.duration_s\" = 60.0\n[[axes]]\npath = \"tether.length_m\"\nvalues = [1.0e5, 1.2e5]\n";

/// A finished 2-run campaign directory, copied to `name` under `tmp`; returns (spec, dir).
fn finished_dir(tmp: &Path, name: &str) -> (PathBuf, PathBuf) {
    let spec = write_spec(tmp, "good", GOOD);
    let master = tmp.join("master");
    if !master.exists() {
        run_ok(&[
            "campaign",
            spec.to_str().unwrap(),
            "--out",
            master.to_str().unwrap(),
            "--quiet",
        ]);
    }
    let dir = tmp.join(name);
    std::fs::create_dir_all(dir.join("runs")).unwrap();
    std::fs::copy(master.join("campaign.json"), dir.join("campaign.json")).unwrap();
    for e in std::fs::read_dir(master.join("runs")).unwrap().flatten() {
        std::fs::copy(e.path(), dir.join("runs").join(e.file_name())).unwrap();
    }
    (spec, dir)
}

fn first_part(dir: &Path) -> PathBuf {
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    parts.sort();
    parts[0].clone()
}

fn edit_meta(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join("campaign.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
}

/// Class 1 and 6: `status DIR` and `campaign SPEC --resume` on damaged directories both exit 2
/// naming the file (and the field), and the resume writes nothing.
#[test]
fn issue16_class1_and_6_untrusted_directories() {
    let tmp = tempfile::tempdir().unwrap();
    type Damage = fn(&Path);
    let cases: Vec<(&str, Damage, Vec<&str>)> = vec![
        (
            "absurd run_count",
            |d| edit_meta(d, |v| v["run_count"] = serde_json::json!(u64::MAX)),
            vec!["campaign.json", "`run_count`", "18446744073709551615"],
        ),
        (
            "run_count disagreeing with grid_points x samples",
            |d| edit_meta(d, |v| v["run_count"] = serde_json::json!(7)),
            vec!["campaign.json", "`run_count`", "7"],
        ),
        (
            "edited spec_text",
            |d| edit_meta(d, |v| v["spec_text"] = serde_json::json!("name = \"x\"")),
            vec!["campaign.json", "`spec_hash`"],
        ),
        (
            "garbage campaign.json",
            |d| std::fs::write(d.join("campaign.json"), "\u{1}garbage{").unwrap(),
            vec!["campaign.json", "not a valid"],
        ),
        (
            "campaign.json of the wrong type",
            |d| edit_meta(d, |v| v["run_count"] = serde_json::json!("many")),
            vec!["campaign.json", "run_count"],
        ),
        (
            "truncated part file",
            |d| {
                let p = first_part(d);
                let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
                f.set_len(100).unwrap();
            },
            vec!["part-s000of001-000000.parquet", "not a readable part file"],
        ),
        (
            "part file that is not Parquet",
            |d| std::fs::write(d.join("runs/part-s000of001-000007.parquet"), "x").unwrap(),
            vec!["part-s000of001-000007.parquet", "not a readable part file"],
        ),
        (
            "part-file name with an absurd shard count",
            |d| {
                let p = first_part(d);
                std::fs::copy(&p, d.join("runs/part-s000of99999999999999-000001.parquet")).unwrap();
            },
            vec!["part-s000of99999999999999-000001.parquet", "0 <= K < N"],
        ),
        (
            "part-file name with an absurd number",
            |d| {
                std::fs::write(
                    d.join("runs/part-s000of001-18446744073709551615.parquet.tmp"),
                    "",
                )
                .unwrap()
            },
            vec!["part-s000of001-18446744073709551615.parquet.tmp", "SSSSSS"],
        ),
    ];
    let mut failures = Vec::new();
    for (k, (what, damage, needles)) in cases.into_iter().enumerate() {
        let (spec, dir) = finished_dir(tmp.path(), &format!("d{k}"));
        damage(&dir);
        let before = listing(&dir);
        let o = run(&["status", dir.to_str().unwrap()]);
        refused(&format!("status: {what}"), &o, &needles, &mut failures);
        let o = campaign(&spec, &dir, &["--resume"]);
        refused(&format!("resume: {what}"), &o, &needles, &mut failures);
        if listing(&dir) != before {
            failures.push(format!("resume: {what}: the directory changed"));
        }
        // slurm reads only campaign.json (the part files are the tasks' business).
        if needles[0] == "campaign.json" {
            let o = run(&[
                "slurm",
                spec.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
                "--shards",
                "2",
            ]);
            refused(&format!("slurm: {what}"), &o, &needles, &mut failures);
            if listing(&dir) != before {
                failures.push(format!("slurm: {what}: the directory changed"));
            }
        }
    }
    finish(failures);
}

/// Class 3: a scene, base or campaign path that is a device, a directory, a FIFO or a huge
/// file is refused from its metadata (no hang, no read to exhaustion).
#[test]
fn issue16_class3_unbounded_reads() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let huge = t.join("huge.toml");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(aerotether::input::MAX_SPEC_BYTES + 1).unwrap();
    let dir = t.join("adir.toml");
    std::fs::create_dir(&dir).unwrap();
    let fifo = t.join("fifo.toml");
    let have_fifo = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let spec_with_base = |name: &str, base: &Path| {
        write_spec(
            t,
            name,
            &format!("name = \"b\"\nbase = {:?}\n", base.to_str().unwrap()),
        )
    };
    let mut cases: Vec<(String, Vec<String>, Vec<String>)> = vec![
        (
            "run /dev/zero".into(),
            vec!["run".into(), "/dev/zero".into()],
            vec!["/dev/zero".into(), "character device".into()],
        ),
        (
            "check /dev/urandom".into(),
            vec!["check".into(), "/dev/urandom".into()],
            vec!["/dev/urandom".into(), "not a regular file".into()],
        ),
        (
            "run on a huge file".into(),
            vec!["run".into(), huge.display().to_string()],
            vec!["huge.toml".into(), "bytes allowed".into()],
        ),
        (
            "check on a directory".into(),
            vec!["check".into(), dir.display().to_string()],
            vec!["adir.toml".into(), "a directory".into()],
        ),
        (
            "base = /dev/zero".into(),
            vec![
                "check".into(),
                spec_with_base("dev", Path::new("/dev/zero"))
                    .display()
                    .to_string(),
            ],
            vec![
                "`base`".into(),
                "/dev/zero".into(),
                "character device".into(),
            ],
        ),
        (
            "base is huge".into(),
            vec![
                "check".into(),
                spec_with_base("big", &huge).display().to_string(),
            ],
            vec!["`base`".into(), "huge.toml".into()],
        ),
        (
            "size on /dev/zero".into(),
            vec!["size".into(), "/dev/zero".into()],
            vec!["sizing file".into(), "/dev/zero".into()],
        ),
        (
            "target on a directory".into(),
            vec!["target".into(), dir.display().to_string()],
            vec!["target file".into(), "a directory".into()],
        ),
    ];
    if have_fifo {
        cases.push((
            "run on a FIFO".into(),
            vec!["run".into(), fifo.display().to_string()],
            vec!["fifo.toml".into(), "FIFO".into()],
        ));
        cases.push((
            "base is a FIFO".into(),
            vec![
                "check".into(),
                spec_with_base("fifo_base", &fifo).display().to_string(),
            ],
            vec!["`base`".into(), "FIFO".into()],
        ));
    }
    let mut failures = Vec::new();
    let out = t.join("out");
    for (what, args, needles) in &cases {
        let mut args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        if args[0] == "run" {
            args.extend(["--out", out.to_str().unwrap()]);
        }
        let o = run(&args);
        let needles: Vec<&str> = needles.iter().map(|s| s.as_str()).collect();
        refused(what, &o, &needles, &mut failures);
    }
    assert!(!out.exists(), "nothing may be written");
    finish(failures);
}

/// A scene file: the test base with `key = value` replaced in its section.
fn scene_with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// Class 4: inputs valid alone whose derived quantities overflow or underflow.
#[test]
fn issue16_class4_derived_quantities() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "diameter 1e200 (infinite cross-section and mass)",
            scene_with("diameter_m = 0.002", "diameter_m = 1e200"),
            vec!["`tether.diameter_m`", "1e200"],
        ),
        (
            "diameter 1e-300 (zero cross-section)",
            scene_with("diameter_m = 0.002", "diameter_m = 1e-300"),
            vec!["`tether.diameter_m`", "1e-300"],
        ),
        (
            "length 1e300 with a dense tether (infinite mass)",
            scene_with(
                "length_m = 180_000.0",
                "length_m = 1e300\ndensity_kg_per_m3 = 1e100",
            ),
            vec!["`tether.", "inf"],
        ),
        (
            "orbiter mass 1.7e308 (infinite kinetic energy)",
            scene_with("mass_kg = 1000.0", "mass_kg = 1.7976931348623157e308"),
            vec!["`orbiter.mass_kg`", "1.7976931348623157e308"],
        ),
        (
            "probe mass 1e300 (infinite weight)",
            scene_with("mass_kg = 500.0", "mass_kg = 1e300"),
            vec!["`probe.mass_kg`", "1e300"],
        ),
        (
            "diameter 1e150 (infinite tension scale)",
            scene_with("diameter_m = 0.002", "diameter_m = 1e150"),
            vec!["`tether.diameter_m`", "1e150"],
        ),
    ];
    let mut failures = Vec::new();
    let out = t.join("out");
    for (k, (what, text, needles)) in cases.iter().enumerate() {
        let p = t.join(format!("s{k}.toml"));
        std::fs::write(&p, text).unwrap();
        let o = run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        refused(what, &o, needles, &mut failures);
        if out.exists() {
            failures.push(format!("{what}: wrote {}", out.display()));
            std::fs::remove_dir_all(&out).unwrap();
        }
    }
    // The same through a campaign axis and a sizing bound.
    let spec = write_spec(
        t,
        "axis",
        "name = \"a\"\nbase = \"base.toml\"\n[[axes]]\npath = \"tether.diameter_m\"\nvalues = [0.002, 1e200]\n",
    );
    let o = run(&["check", spec.to_str().unwrap()]);
    refused(
        "axis value 1e200",
        &o,
        &["`axes[0].values[1] → tether.diameter_m`", "1e200"],
        &mut failures,
    );
    let sizing = write_spec(
        t,
        "sizing",
        "name = \"s\"\nbase = \"base.toml\"\n[sizing]\ndiameter_min_m = 1e-3\ndiameter_max_m = 1e200\ntolerance_m = 1e190\n",
    );
    let o = run(&[
        "size",
        sizing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    refused(
        "sizing.diameter_max_m 1e200",
        &o,
        &["`sizing.diameter_max_m`", "1e200"],
        &mut failures,
    );
    assert!(!out.exists(), "nothing may be written");
    finish(failures);
}

/// Class 5: what the user wrote is not silently changed: a non-integer on an integer key is
/// refused on an axis and in [set] as in a scene; `check` does not call a campaign whose
/// sampled runs are invalid "valid".
#[test]
fn issue16_class5_silent_changes() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let h = "name = \"c5\"\nbase = \"base.toml\"\n";
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "non-integer axis value of tether.segments",
            format!("{h}[[axes]]\npath = \"tether.segments\"\nvalues = [6, 12.5]\n"),
            vec!["`axes[0].values[1]`", "12.5", "tether.segments", "integer"],
        ),
        (
            "non-integer linspace value of tether.segments",
            format!(
                "{h}[[axes]]\npath = \"tether.segments\"\nlinspace = {{ start = 2, stop = 5, num = 3 }}\n"
            ),
            vec!["`axes[0].linspace[1]`", "3.5", "integer"],
        ),
        (
            "non-integer [set] value of integrator.max_iterations",
            format!("{h}[set]\n\"integrator.max_iterations\" = 7.5\n"),
            vec!["integrator.max_iterations", "7.5", "integer"],
        ),
        (
            "every sampled Monte-Carlo draw invalid",
            format!(
                "{h}[monte_carlo]\nsamples = 8\n[[monte_carlo.dispersions]]\npath = \"probe.mass_kg\"\ndistribution = \"uniform\"\napply = \"absolute\"\nlow = -20.0\nhigh = -10.0\n"
            ),
            vec![
                "8 of 8 sampled runs have invalid parameters",
                "probe.mass_kg",
            ],
        ),
    ];
    let mut failures = Vec::new();
    for (k, (what, text, needles)) in cases.iter().enumerate() {
        let spec = write_spec(t, &format!("c{k}"), text);
        let o = run(&["check", spec.to_str().unwrap()]);
        refused(what, &o, needles, &mut failures);
        if String::from_utf8_lossy(&o.stdout).contains("is valid") {
            failures.push(format!("{what}: check says valid"));
        }
    }
    // Some draws invalid: a loud warning, and no plain "valid".
    let spec = write_spec(
        t,
        "some",
        &format!(
            "{h}[monte_carlo]\nsamples = 64\n[[monte_carlo.dispersions]]\npath = \"probe.mass_kg\"\ndistribution = \"uniform\"\napply = \"absolute\"\nlow = -100.0\nhigh = 500.0\n"
        ),
    );
    let o = run(&["check", spec.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    let outp = String::from_utf8_lossy(&o.stdout);
    if !(o.status.success()
        && err.contains("warning:")
        && outp.contains("sampled runs have invalid"))
    {
        failures.push(format!(
            "some draws invalid: no warning\n  stdout: {outp}\n  stderr: {err}"
        ));
    }
    finish(failures);
}

/// Class 6: `--threads` is bounded for every subcommand that takes it.
#[test]
fn issue16_class6_threads_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "good", GOOD);
    let scene = tmp.path().join("base.toml");
    let out = tmp.path().join("out");
    let (s, sc, o) = (
        spec.to_str().unwrap(),
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let mut failures = Vec::new();
    for n in ["0", "1025", "100000000", "99999999999999999999999"] {
        for args in [
            vec!["campaign", s, "--out", o, "--threads", n],
            vec!["check", s, "--threads", n],
            vec!["size", s, "--out", o, "--threads", n],
            vec!["target", s, "--out", o, "--threads", n],
            vec!["converge", sc, "--out", o, "--threads", n],
            vec![
                "slurm",
                s,
                "--out",
                o,
                "--shards",
                "2",
                "--cpus-per-task",
                n,
            ],
        ] {
            let r = run(&args);
            let opt = if args[0] == "slurm" {
                "--cpus-per-task"
            } else {
                "--threads"
            };
            refused(&format!("{args:?}"), &r, &[opt, n], &mut failures);
        }
    }
    assert!(!out.exists(), "nothing may be written");
    finish(failures);
}

/// Class 7: messages name the full key path and the value as written (short), no serde
/// wording, and a scene given for a campaign (or the reverse) says so.
#[test]
fn issue16_class7_messages() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let out = t.join("out");
    let h = "name = \"c7\"\nbase = \"base.toml\"\n";
    let cases: Vec<(&str, &str, String, Vec<&str>)> = vec![
        (
            "run",
            "scene with a non-integer segment count",
            scene_with("segments = 4", "segments = 12.5"),
            vec!["`tether.segments`", "12.5", "an integer"],
        ),
        (
            "run",
            "scene with a string segment count",
            scene_with("segments = 4", "segments = \"six\""),
            vec!["`tether.segments`", "\"six\"", "an integer"],
        ),
        (
            "run",
            "scene with a string rho_b",
            scene_with("rho_b = 0.9", "rho_b = \"high\""),
            vec!["`integrator.rho_b`", "\"high\"", "a number"],
        ),
        (
            "run",
            "scene with an unknown integrator key",
            scene_with("rho_b = 0.9", "rho_b = 0.9\nrho_x = 1"),
            vec!["`integrator.rho_x`", "a known key", "`rho_b`"],
        ),
        (
            "run",
            "scene with an unknown mode",
            scene_with("mode = \"one-pass\"", "mode = \"convergent\""),
            vec!["`integrator.mode`", "\"convergent\"", "`converged`"],
        ),
        (
            "run",
            "scene with an unknown solver",
            scene_with("rho_b = 0.9", "rho_b = 0.9\nsolver = \"jacobi\""),
            vec!["`integrator.solver`", "\"jacobi\"", "`newton`"],
        ),
        (
            "run",
            "scene with a table where a number goes",
            scene_with("rho_b = 0.9", "rho_b = { value = 0.9 }"),
            vec!["`integrator.rho_b`", "a number"],
        ),
        (
            "run",
            "a 300-digit value",
            scene_with(
                "length_m = 180_000.0",
                &format!("length_m = -1{}.0", "0".repeat(300)),
            ),
            vec!["`tether.length_m`", "-1e300"],
        ),
        (
            "check",
            "monte_carlo as an array",
            format!("{h}monte_carlo = [1, 2]\n"),
            vec!["`monte_carlo", "[1, 2]"],
        ),
        (
            "check",
            "linspace as a number",
            format!("{h}[[axes]]\npath = \"tether.length_m\"\nlinspace = 3\n"),
            vec!["`axes[0].linspace`", "3", "a table"],
        ),
        (
            "check",
            "a distribution as a table",
            format!(
                "{h}[monte_carlo]\nsamples = 2\n[[monte_carlo.dispersions]]\npath = \"probe.mass_kg\"\ndistribution = {{ normal = 1 }}\napply = \"factor\"\n"
            ),
            vec!["`monte_carlo.dispersions[0].distribution`"],
        ),
        (
            "check",
            "a scene given as a campaign",
            BASE.to_string(),
            vec!["scene file", "aerotether run"],
        ),
        (
            "run",
            "a campaign given as a scene",
            GOOD.to_string(),
            vec!["campaign file", "aerotether campaign"],
        ),
    ];
    let mut failures = Vec::new();
    for (k, (cmd, what, text, needles)) in cases.iter().enumerate() {
        let p = write_spec(t, &format!("m{k}"), text);
        let o = if *cmd == "run" {
            run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
        } else {
            run(&["check", p.to_str().unwrap()])
        };
        refused(what, &o, needles, &mut failures);
        let err = String::from_utf8_lossy(&o.stderr);
        for serde_words in [
            "unit variant",
            "struct ",
            "invalid type",
            "expected u32",
            "expected f64",
            "0000000000",
        ] {
            if err.contains(serde_words) {
                failures.push(format!("{what}: stderr has {serde_words:?}: {err}"));
            }
        }
    }
    assert!(!out.exists(), "nothing may be written");
    finish(failures);
}

/// Class 7: an error caused by a command-line option names the option (`--set KEY`,
/// `--segments`), not only the scene key it became.
#[test]
fn issue16_class7_options_named() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_spec(tmp.path(), "unused", "");
    let scene = scene.with_file_name("base.toml");
    let sc = scene.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    let cases: Vec<(&str, Vec<&str>, Vec<&str>)> = vec![
        (
            "--set of a non-integer segment count",
            vec!["run", sc, "--out", o, "--set", "tether.segments=12.5"],
            vec!["`--set tether.segments`", "12.5", "an integer"],
        ),
        (
            "--set of a negative length",
            vec!["run", sc, "--out", o, "--set", "tether.length_m=-5"],
            vec!["`--set tether.length_m`", "-5"],
        ),
        (
            "--set of a huge diameter",
            vec!["run", sc, "--out", o, "--set", "tether.diameter_m=1e200"],
            vec!["`--set tether.diameter_m`", "1e200"],
        ),
        (
            "converge --segments 0",
            vec!["converge", sc, "--out", o, "--no-plot", "--segments", "0,6"],
            vec!["`--segments`", "0"],
        ),
        (
            "converge --segments above the limit",
            vec![
                "converge",
                sc,
                "--out",
                o,
                "--no-plot",
                "--segments",
                "6,100001",
            ],
            vec!["`--segments`", "100001"],
        ),
    ];
    let mut failures = Vec::new();
    for (what, args, needles) in &cases {
        let r = run(args);
        refused(what, &r, needles, &mut failures);
    }
    assert!(!out.exists(), "nothing may be written");
    finish(failures);
}
