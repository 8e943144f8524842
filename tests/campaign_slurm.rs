//! `aerotether slurm`: the batch script (array, resources, the exact command with absolute
//! paths), submission through a stand-in `sbatch` on PATH (job id on the last stdout line; a
//! failing sbatch gives exit 1 with its stderr), and the script itself run once per array task
//! with the Slurm variables set, which must complete the campaign.

mod campaign_common;

use std::path::Path;
use std::process::Command;

use campaign_common::*;

const SPEC: &str = r#"
name = "slurm test"
seed = 5
base = "base.toml"
[set]
"run.duration_s" = 20.0
[[axes]]
path = "tether.length_m"
values = [150e3, 160e3, 170e3, 180e3, 190e3]
[[axes]]
path = "probe.mass_kg"
values = [400.0, 500.0]
"#;

fn fake_sbatch(dir: &Path, body: &str) -> std::path::PathBuf {
    let bin = dir.join("fakebin");
    std::fs::create_dir_all(&bin).unwrap();
    let p = bin.join("sbatch");
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    bin
}

fn path_with(bin: &Path) -> String {
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

#[test]
fn script_submission_and_array_tasks() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "slurm", SPEC);
    let out = tmp.path().join("array");
    let o = run_ok(&[
        "slurm",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--shards",
        "3",
        "--partition",
        "debug",
        "--time",
        "00:10:00",
        "--cpus-per-task",
        "2",
    ]);
    let out = std::fs::canonicalize(&out).unwrap();
    let script = out.join("slurm").join("campaign.sbatch");
    assert_eq!(stdout(&o).trim(), script.display().to_string());
    assert!(out.join("campaign.json").exists());
    let text = std::fs::read_to_string(&script).unwrap();
    let exe = std::fs::canonicalize(env!("CARGO_BIN_EXE_aerotether")).unwrap();
    let abs_spec = std::fs::canonicalize(&spec).unwrap();
    for line in [
        "#!/bin/bash",
        "#SBATCH --job-name=slurm_test",
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=00:10:00",
        "#SBATCH --partition=debug",
        &format!("#SBATCH --output={}/slurm/%A_%a.out", out.display()),
        &format!(
            "exec {} campaign {} --out {} --shard ${{SLURM_ARRAY_TASK_ID}}/3 --threads ${{SLURM_CPUS_PER_TASK:-1}} --resume --quiet",
            exe.display(),
            abs_spec.display(),
            out.display()
        ),
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "no line {line:?} in\n{text}"
        );
    }

    // Run the array "by hand": each task as Slurm would start it, from another directory.
    for task in 0..3 {
        let s = Command::new("bash")
            .arg(&script)
            .current_dir("/")
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        assert!(s.status.success(), "task {task}: {}", stderr(&s));
    }
    // Re-running a task is safe (--resume): nothing is duplicated.
    let s = Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", stderr(&s));
    let st = run(&["status", out.to_str().unwrap()]);
    assert_eq!(st.status.code(), Some(0), "{}", stdout(&st));
    let rows = read_rows(&out);
    assert_eq!(rows.unique().len(), 10);

    // The same rows as one process.
    let single = tmp.path().join("single");
    let o = campaign(&spec, &single, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_rows(&single).comparable(), rows.comparable());
}

#[test]
fn submit_prints_the_job_id_last() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "slurm", SPEC);
    let out = tmp.path().join("array");
    let log = tmp.path().join("sbatch_args");
    let bin = fake_sbatch(
        tmp.path(),
        &format!("echo \"$@\" > {}\necho '4242;cluster'", log.display()),
    );
    let o = bin_cmd()
        .args(["slurm", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--shards", "2", "--submit"])
        .env("PATH", path_with(&bin))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.lines().last(), Some("4242"), "{text}");
    let args = std::fs::read_to_string(&log).unwrap();
    assert!(args.starts_with("--parsable "), "{args}");
    assert!(args.trim_end().ends_with("slurm/campaign.sbatch"), "{args}");

    // A failing sbatch: exit 1 with its message.
    let bin = fake_sbatch(
        tmp.path(),
        "echo 'sbatch: error: invalid partition' >&2\nexit 1",
    );
    let o = bin_cmd()
        .args(["slurm", spec.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--shards", "2", "--submit"])
        .env("PATH", path_with(&bin))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("invalid partition"), "{}", stderr(&o));
}

fn bin_cmd() -> Command {
    bin()
}
