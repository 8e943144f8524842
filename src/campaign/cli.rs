//! The bodies of the campaign commands of the `aerotether` binary (`campaign`, `check`,
//! `status`, `slurm`): argument checks, the library calls and what they print.
//!
//! Exit codes: 0 done; 1 I/O failure, an incomplete `status`, a failed `sbatch`; 2 invalid
//! input (campaign file, `--shard`, `--threads`, a directory holding another campaign or rows
//! without `--resume`); 130 interrupted by Ctrl-C (finished runs are kept).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::estimate::{describe, estimate};
use super::exec::{ExecOptions, Output, ProgressMode, install_ctrl_c, run_campaign, thread_count};
use super::meta::prepare_dir;
use super::shard::{MAX_SHARDS, Shard};
use super::slurm::{SlurmOptions, batch_script, job_name, submit, valid_partition, valid_time};
use super::status::status;
use super::{Campaign, CampaignError};
use crate::error::SpecError;

/// Exit code of an interrupted campaign.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Arguments of `aerotether campaign`.
#[derive(Debug, Clone, Default)]
pub struct CampaignArgs {
    /// Campaign file.
    pub spec: PathBuf,
    /// Output directory (default `out/NAME`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: available cores).
    pub threads: Option<usize>,
    /// Run only the missing ids.
    pub resume: bool,
    /// `K/N`.
    pub shard: Option<String>,
    /// No progress or summary.
    pub quiet: bool,
}

fn threads_arg(t: Option<usize>) -> Result<usize, CampaignError> {
    match t {
        Some(0) => Err(SpecError::new("--threads", 0, "an integer >= 1").into()),
        Some(n) => Ok(n),
        None => Ok(thread_count(0)),
    }
}

/// The default output directory of a campaign.
pub fn default_out(c: &Campaign) -> PathBuf {
    PathBuf::from("out").join(&c.name)
}

fn quoted(p: &Path) -> String {
    super::slurm::shell_quote(&p.display().to_string())
}

/// `aerotether campaign SPEC [--out DIR] [--threads N] [--resume] [--shard K/N] [--quiet]`.
pub fn campaign(a: &CampaignArgs) -> Result<u8, CampaignError> {
    let c = Campaign::from_file(&a.spec)?;
    let shard = match &a.shard {
        Some(s) => s.parse::<Shard>()?,
        None => Shard::WHOLE,
    };
    let threads = threads_arg(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&c));
    if !a.quiet
        && let Ok(m) = super::meta::read(&out)
        && m.spec_hash == c.spec_hash
        && m.aerotether_version != super::meta::VERSION
    {
        eprintln!(
            "warning: {} was started by aerotether {}, this is {}: rows of the two versions may differ",
            out.display(),
            m.aerotether_version,
            super::meta::VERSION
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    install_ctrl_c(stop.clone(), a.quiet)?;
    let opts = ExecOptions {
        threads,
        output: Output::Dir(out.clone()),
        resume: a.resume,
        shard,
        progress: if a.quiet {
            ProgressMode::Quiet
        } else {
            ProgressMode::Auto
        },
        stop,
        ..Default::default()
    };
    if !a.quiet {
        eprintln!(
            "campaign {}: {} runs ({} grid points x {} samples){}, {threads} threads, into {}",
            c.name,
            c.run_count,
            c.grid_points,
            c.samples,
            if shard == Shard::WHOLE {
                String::new()
            } else {
                format!(", shard {shard} ({} runs)", shard.len(c.run_count))
            },
            out.display()
        );
    }
    let o = run_campaign(&c, &opts)?;
    let statuses: Vec<String> = o
        .by_status
        .iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    if !a.quiet {
        if o.removed_tmp > 0 {
            eprintln!(
                "removed {} unfinished part file(s) of a previous run",
                o.removed_tmp
            );
        }
        println!(
            "{}: ran {} of {} runs in {:.2} s ({:.1} runs/s on {} threads){}; {} already present; {} part files written",
            c.name,
            o.ran,
            o.to_do,
            o.wall_time_s,
            o.ran as f64 / o.wall_time_s.max(1e-9),
            o.threads,
            if statuses.is_empty() {
                String::new()
            } else {
                format!(" [{}]", statuses.join(", "))
            },
            o.already_done,
            o.parts.len()
        );
    }
    if o.interrupted {
        let mut cmd = format!(
            "aerotether campaign {} --out {} --resume",
            quoted(&a.spec),
            quoted(&out)
        );
        if shard != Shard::WHOLE {
            cmd.push_str(&format!(" --shard {shard}"));
        }
        eprintln!(
            "interrupted: {} runs finished and kept in {}, {} still to do; resume with:\n  {cmd}",
            o.already_done + o.ran,
            out.display(),
            o.shard_runs - o.already_done - o.ran
        );
        return Ok(EXIT_INTERRUPTED);
    }
    Ok(0)
}

/// `aerotether check SPEC [--threads N]`: validation, the runs, axes and a cost estimate.
pub fn check(spec: &Path, threads: Option<usize>) -> Result<u8, CampaignError> {
    let c = Campaign::from_file(spec)?;
    let threads = threads_arg(threads)?;
    print!("{}", describe(&c));
    print!("{}", estimate(&c, threads).render());
    println!("ok: {} is valid", spec.display());
    Ok(0)
}

/// `aerotether status DIR`: 0 when complete, 1 when incomplete (errors are the caller's 2).
pub fn status_cmd(dir: &Path) -> Result<u8, CampaignError> {
    let r = status(dir)?;
    print!("{}", r.render());
    Ok(if r.complete() { 0 } else { 1 })
}

/// Arguments of `aerotether slurm`.
#[derive(Debug, Clone, Default)]
pub struct SlurmArgs {
    /// Campaign file.
    pub spec: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Array tasks.
    pub shards: u64,
    /// Submit with sbatch.
    pub submit: bool,
    /// Slurm partition.
    pub partition: Option<String>,
    /// Time limit per task.
    pub time: String,
    /// CPUs per task (= threads).
    pub cpus_per_task: u32,
}

/// `aerotether slurm SPEC --out DIR --shards N [--submit] ...`: writes `DIR/campaign.json` and
/// `DIR/slurm/campaign.sbatch`, prints the script path, and with `--submit` the job id as the
/// last line.
pub fn slurm(a: &SlurmArgs) -> Result<u8, CampaignError> {
    let c = Campaign::from_file(&a.spec)?;
    if a.shards == 0 || a.shards > MAX_SHARDS {
        return Err(SpecError::new(
            "--shards",
            a.shards,
            format!("an integer from 1 to {MAX_SHARDS}"),
        )
        .into());
    }
    if !valid_time(&a.time) {
        return Err(SpecError::new(
            "--time",
            format!("{:?}", a.time),
            "a Slurm time limit such as 30, 01:00:00 or 1-12:00:00",
        )
        .into());
    }
    if let Some(p) = &a.partition
        && !valid_partition(p)
    {
        return Err(SpecError::new(
            "--partition",
            format!("{p:?}"),
            "a partition name (letters, digits, _ - . ,)",
        )
        .into());
    }
    if a.cpus_per_task == 0 {
        return Err(SpecError::new("--cpus-per-task", 0, "an integer >= 1").into());
    }
    prepare_dir(&a.out, &c)?;
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .map_err(|e| CampaignError::Io(format!("cannot resolve {}: {e}", p.display())))
    };
    let out = abs(&a.out)?;
    let spec = abs(&a.spec)?;
    let exe = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .map_err(|e| CampaignError::Io(format!("cannot find this binary's path: {e}")))?;
    let script_dir = out.join("slurm");
    std::fs::create_dir_all(&script_dir)
        .map_err(|e| CampaignError::Io(format!("cannot create {}: {e}", script_dir.display())))?;
    let script = script_dir.join("campaign.sbatch");
    let text = batch_script(&SlurmOptions {
        exe,
        spec,
        out: out.clone(),
        shards: a.shards,
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus_per_task: a.cpus_per_task,
        job_name: job_name(&c.name),
    });
    super::meta::write_atomic(&script, text.as_bytes())
        .map_err(|e| CampaignError::Io(format!("cannot write {}: {e}", script.display())))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755));
    }
    println!("{}", script.display());
    if a.submit {
        match submit(&script) {
            Ok(id) => println!("{id}"),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(1);
            }
        }
    } else {
        eprintln!(
            "{} runs in {} shards of ~{} runs; submit with: sbatch {}",
            c.run_count,
            a.shards,
            c.run_count.div_ceil(a.shards),
            quoted(&script)
        );
    }
    Ok(0)
}
