//! The `aerotether` command line: one clap `Args` struct per subcommand, every failure an
//! [`Error`] whose exit code is printed to the shell.
//!
//! Exit codes: 0 ok; 1 I/O error; 2 invalid input (clap's usage errors included) or a refused
//! request; 3 `run` ended with a status other than `ok`; 130 interrupted. `status` uses 1 for
//! an incomplete campaign, and `slurm --submit` for a failed `sbatch`.

use std::path::PathBuf;
use std::process::ExitCode;

use aerotether::campaign::cli::{self, CampaignArgs, CheckArgs, SlurmArgs, StatusArgs};
use aerotether::error::{Error, SpecError};
use aerotether::input::or_none;
use aerotether::report::cli::PrecisionArgs;
use aerotether::run::run_scene;
use aerotether::scene::{Scene, SceneSpec, paths};
use aerotether::stepper::Workspace;
use aerotether::study::sizing::SizeArgs;
use aerotether::study::target::TargetArgs;
use aerotether::table::schema::SummaryLayout;
use aerotether::table::{self, Table};
use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "aerotether",
    version,
    about = "Tether aerobraking trade studies"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scene, print a summary, write DIR/summary.parquet (and the time series if asked).
    Run(RunArgs),
    /// Print the run table's columns (name, type, unit, meaning) as markdown.
    Schema,
    /// Run a campaign (or one shard of it) into DIR/campaign.json and DIR/runs/part-*.parquet.
    ///
    /// Exit codes: 0 done (failed runs are rows, not errors), 1 I/O error, 2 invalid input or a
    /// DIR that holds another campaign (or rows, without --resume), 130 interrupted.
    Campaign(CampaignArgs),
    /// Validate a campaign file; print its runs, axes, dispersions and a cost estimate.
    Check(CheckArgs),
    /// Report a campaign directory: runs done, missing run ids, duplicates, failures by status.
    ///
    /// Exit codes: 0 complete (every run id exactly once), 1 incomplete, 2 error.
    Status(StatusArgs),
    /// Work-precision report of one scene: every stepper mode, RK4 and DOP853 against a tight
    /// reference; writes DIR/precision.parquet, DIR/reference.json and (via analysis/) the plot.
    Precision(PrecisionArgs),
    /// Tether-mass sizing: per outer grid point, bisect on the tether diameter for the smallest
    /// one whose peak stress stays below the strength / safety factor; writes
    /// DIR/sizing.parquet and DIR/sizing.json. Exit 0 done, 1 I/O error, 2 invalid input.
    Size(SizeArgs),
    /// Periapse targeting: per outer grid point, bisect on the initial periapse altitude for
    /// the one whose pass lowers the apoapse to [target] apoapse_altitude_m, then the corridor
    /// of periapses landing within the apoapse band with the tether surviving; writes
    /// DIR/target.parquet and DIR/target.json. Exit 0 done, 1 I/O error, 2 invalid input.
    Target(TargetArgs),
    /// Mesh and step convergence of one scene: every segment count × step factor, in
    /// parallel, into DIR/convergence.parquet, then (via analysis/) convergence.md and .png.
    Converge(aerotether::report::converge::ConvergeArgs),
    /// Write a Slurm job-array script (one task per shard) and optionally submit it.
    Slurm(SlurmArgs),
}

/// Arguments of `aerotether run`.
#[derive(Args)]
struct RunArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Override a scene parameter, `KEY.PATH=VALUE` in TOML syntax (repeatable), e.g.
    /// `--set integrator.rho_b=1 --set integrator.mode='"converged"'`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = paths::parse_set_option)]
    set: Vec<(String, toml::Value)>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn dispatch(cmd: Command) -> Result<u8, Error> {
    match cmd {
        Command::Run(a) => cmd_run(&a),
        Command::Schema => {
            print!(
                "Every float column is nullable: a value that does not apply (no pass, no window, \
                 no estimate, a failed run) is null, never NaN.\n\n{}",
                table::schema::markdown(&table::schema::summary_specs())
            );
            let all = SummaryLayout {
                windows_s: table::schema::DEFAULT_SNAP_WINDOWS_S.to_vec(),
                estimates: true,
                accuracy: true,
                spread: true,
                mesh: true,
                heating: true,
                aerobraking: false,
            };
            print!(
                "\nAssessment columns, at the end of the row when the scene asks for them \
                 (integrator.error_estimate or integrator.accuracy: error_est; \
                 integrator.accuracy: accuracy_met, refinements; with a mesh estimate too: \
                 step_accuracy_met, mesh_accuracy_met, mesh_refinements, segments_run; \
                 integrator.mesh_error_estimate: mesh_error_est; run.sensitivity_replicas: \
                 spread; docs/accuracy.md):\n\n{}",
                table::schema::markdown(&table::schema::assessment_specs(&all))
            );
            use aerotether::observe::passes::CampaignRecord;
            let multi = SummaryLayout {
                aerobraking: true,
                ..Default::default()
            };
            print!(
                "\nMulti-pass columns, before the assessment columns when the scene has [aerobraking] \
                 (docs/aerobraking.md):\n\n{}\nThe passes table (passes/part-*.parquet; \
                 passes.parquet of aerotether run), one row per pass:\n\n{}",
                table::schema::markdown(&<CampaignRecord as aerotether::column::Columns>::specs(
                    &multi
                ),),
                table::schema::markdown(&aerotether::observe::passes::PassRow::specs())
            );
            Ok(0)
        }
        Command::Campaign(a) => cli::campaign(&a),
        Command::Check(a) => {
            let threads = aerotether::campaign::pool::thread_count(a.threads.unwrap_or(0));
            match aerotether::study::outer::study_of(&a.spec)? {
                Some("sizing") => aerotether::study::sizing::check_cli(&a.spec, threads),
                Some(_) => aerotether::study::target::check_cli(&a.spec, threads),
                None => cli::check(&a),
            }
        }
        Command::Status(a) => cli::status_cmd(&a),
        Command::Precision(a) => aerotether::report::cli::cli(&a).map(|()| 0),
        Command::Size(a) => aerotether::study::sizing::cli(&a),
        Command::Target(a) => aerotether::study::target::cli(&a),
        Command::Converge(a) => aerotether::report::converge::cli(&a),
        Command::Slurm(a) => cli::slurm(&a),
    }
}

/// The scene of `run`: the file, with every `--set` applied, and the note of the file's keys
/// an override replaced ([`paths::Overridden::note`]).
fn run_spec(a: &RunArgs) -> Result<(SceneSpec, Option<String>), SpecError> {
    if a.set.is_empty() {
        return SceneSpec::from_file(&a.scene).map(|s| (s, None));
    }
    let o = paths::read_with_sets(&a.scene, &a.set)?;
    let note = o.note();
    SceneSpec::from_toml_value(o.tree)
        .map(|s| (s, note))
        .map_err(|e| paths::name_option(e, &a.set, &[]).in_file(&a.scene))
}

fn cmd_run(a: &RunArgs) -> Result<u8, Error> {
    let (path, out, quiet) = (&a.scene, &a.out, a.quiet);
    let (spec, replaced) = run_spec(a)?;
    let scene =
        Scene::build(&spec).map_err(|e| paths::name_option(e, &a.set, &[]).in_file(path))?;
    if !quiet {
        eprintln!(
            "{}: {} nodes, {} steps of {:.4} s ({:.1} h), mode {}, rho_b {}{}",
            if spec.name.is_empty() {
                path.display().to_string()
            } else {
                spec.name.clone()
            },
            scene.nodes(),
            scene.steps,
            scene.dt,
            scene.duration() / 3600.0,
            scene.mode.as_str(),
            scene.params.rho_b,
            replaced.map(|r| format!(" ({r})")).unwrap_or_default()
        );
        for w in aerotether::scene::plausible::warnings(&spec, scene.tether_mass) {
            eprintln!("warning: {w}");
        }
    }
    let mut ws = Workspace::new();
    let output = run_scene(&scene, &mut ws);
    let s = &output.summary;
    std::fs::create_dir_all(out).map_err(|e| Error::io("create", out, e))?;

    let spec_value = toml::Value::try_from(&spec)
        .map_err(|e| Error::Io(format!("cannot write the scene as TOML: {e}")))?;
    let (specs, row) =
        table::params::scene_row(&spec.name, &spec_value, &[], &SummaryLayout::of(&spec), s);
    let mut t = Table::new(specs);
    t.push_row(row);
    let meta = vec![(
        "aerotether_version".to_string(),
        aerotether::VERSION.to_string(),
    )];
    let summary = out.join("summary.parquet");
    table::write_parquet(&summary, &t, &meta).map_err(|e| Error::io("write", &summary, e))?;
    if let Some(ts) = &output.timeseries {
        let tt = table::timeseries::timeseries_table(ts);
        let p = out.join("timeseries.parquet");
        table::write_parquet(&p, &tt, &meta).map_err(|e| Error::io("write", &p, e))?;
    }
    if let Some(rows) = &output.passes {
        let mut pt = table::Table::new(aerotether::observe::passes::PassRow::specs());
        for r in rows {
            pt.push_row(r.values(0));
        }
        let p = out.join("passes.parquet");
        table::write_parquet(&p, &pt, &meta).map_err(|e| Error::io("write", &p, e))?;
    }
    if !quiet {
        print_summary(s, &scene);
        if output.passes.is_some() {
            print_campaign(s);
        }
        eprintln!("wrote {}", summary.display());
    }
    Ok(if s.outcome.status == aerotether::run::Status::Ok {
        0
    } else {
        3
    })
}

fn print_campaign(s: &aerotether::run::RunSummary) {
    let c = &s.campaign;
    println!(
        "aerobraking campaign   {} passes in {:.2} days: {}; drag dv {:.2} m/s, manoeuvres {:.2} m/s (final raise {:.2})",
        c.passes,
        c.days,
        c.end.as_str(),
        c.drag_delta_v,
        c.manoeuvre_delta_v,
        c.final_raise_delta_v
    );
    println!(
        "campaign benefit       propellant saved {:.1} kg, mass benefit {:.1} kg; worst pass strain {:.5}, temperature {:.1} K",
        c.propellant_saved,
        c.mass_benefit,
        s.strain.peak_strain_pass,
        s.heating.peak_tether_temperature
    );
    if !c.corridor_hit_rate.is_nan() || c.walk_in_passes > 0 {
        println!(
            "corridor               walk-in {} passes, then hit rate {:.3} ({} violations); probe lowest altitude spread {:.2} km",
            c.walk_in_passes,
            c.corridor_hit_rate,
            c.corridor_violations,
            c.min_probe_altitude_spread / 1e3
        );
    }
}

fn print_summary(s: &aerotether::run::RunSummary, scene: &Scene) {
    let km = |m: f64| m / 1e3;
    println!(
        "status                 {}{}",
        s.outcome.status.as_str(),
        if s.outcome.status_detail.is_empty() {
            String::new()
        } else {
            format!(" ({})", s.outcome.status_detail)
        }
    );
    println!(
        "simulated              {:.1} s in {} steps of {:.4} s (Omega = {:.3}), {:.4} s wall",
        s.outcome.end_time, s.work.steps, s.work.dt, s.work.omega_dt, s.work.wall_time
    );
    println!(
        "corrector passes       mean {:.2}, max {}",
        s.work.corrector_iterations_mean, s.work.corrector_iterations_max
    );
    println!(
        "apoapse altitude       {:.3} km -> {:.3} km (delta {:+.3} km)",
        km(s.orbit.apoapse_start),
        km(s.orbit.apoapse_end),
        km(s.orbit.apoapse_end - s.orbit.apoapse_start)
    );
    println!(
        "periapse altitude      {:.3} km -> {:.3} km",
        km(s.orbit.periapse_start),
        km(s.orbit.periapse_end)
    );
    println!(
        "peak strain            {:.5} (element {}, t = {:.1} s), stress {:.3} GPa{}",
        s.strain.peak_strain,
        s.strain.peak_strain_element,
        s.strain.peak_strain_time,
        s.strain.peak_stress / 1e9,
        if s.strain.strain_limit_exceeded {
            "  ABOVE STRAIN LIMIT"
        } else {
            ""
        }
    );
    println!(
        "end-link peak strains   orbiter link {:.5}, probe link {:.5}",
        s.strain.peak_strain_orbiter_link, s.strain.peak_strain_probe_link
    );
    if !s.pass.pass_start.is_nan() {
        println!(
            "atmospheric pass       {:.1} s to {:.1} s, min probe altitude {:.2} km",
            s.pass.pass_start,
            s.pass.pass_end,
            km(s.probe.min_probe_altitude)
        );
        println!(
            "peak strain in pass    {:.6} (element {}, t = {:.1} s)",
            s.strain.peak_strain_pass,
            s.strain.peak_strain_pass_element,
            s.strain.peak_strain_pass_time
        );
        println!(
            "drag work              {:.4e} J, energy balance {:.2e}",
            s.energy.drag_work, s.energy.energy_balance_rel
        );
    }
    println!(
        "slack events           {} ({} in pass), slack time {:.1} s",
        s.strain.slack_events, s.strain.slack_events_pass, s.strain.slack_time
    );
    println!(
        "energy drift           {:.3e} rel; angular momentum {:.3e} rel (Lz {:.3e})",
        s.energy.energy_drift_rel,
        s.energy.angular_momentum_drift_rel,
        s.energy.angular_momentum_z_drift_rel
    );
    println!(
        "tether line rate       {:.3e} -> {:.3e} rad/s; tether mass {:.1} kg, {} nodes",
        s.attitude.tether_rate_start,
        s.attitude.tether_rate_end,
        scene.tether_mass,
        s.outcome.nodes
    );
    let m = &scene.source.mission;
    println!(
        "propellant equivalent  dv {} m/s; without the tether {} kg (Isp {} s); mass benefit {} kg (tether {:.1} kg + deployer {} kg)",
        or_none(s.orbit.delta_v_equivalent, |x| format!("{x:.3}")),
        or_none(s.orbit.propellant_mass_equivalent, |x| format!("{x:.2}")),
        m.isp_s,
        or_none(s.orbit.mass_benefit, |x| format!("{x:.2}")),
        scene.tether_mass,
        m.deployer_mass_kg
    );
    if let Some(a) = &s.assessment {
        let heating = scene.heating.is_some();
        print_assessment(s, a, &scene.source.run.pass.snap_windows_s, heating);
    }
}

/// `x` in exponent notation with 2 decimals.
fn exp2(x: f64) -> String {
    format!("{x:.2e}")
}

/// The error estimates, accuracy target and spreads of an assessed run (issue 15).
fn print_assessment(
    s: &aerotether::run::RunSummary,
    a: &aerotether::observe::Assessment,
    w: &[f64],
    heating: bool,
) {
    use aerotether::run::assess::Estimated;
    if let Some((step, mesh)) = a.step_mesh_met {
        let word = |m: bool| if m { "met" } else { "NOT MET" };
        println!(
            "accuracy target        step {} after {} halvings, mesh {} after {} doublings \
             ({} segments; {} runs)",
            word(step),
            a.refinements,
            word(mesh),
            a.mesh_refinements,
            a.segments_run,
            a.runs
        );
    } else if let Some(met) = a.accuracy_met {
        println!(
            "accuracy target        {} after {} step halvings ({} runs)",
            if met { "met" } else { "NOT MET" },
            a.refinements,
            a.runs
        );
    } else {
        println!("assessment             {} runs", a.runs);
    }
    for (i, q) in Estimated::all(w, heating).into_iter().enumerate() {
        let v = q.value(s);
        let est = a.error_est.as_ref().map(|e| e[i]);
        let spread = a.spread.as_ref().map(|e| e[i]);
        let mesh = a.mesh_error_est.as_ref().map(|e| e[i]);
        if v.is_nan() && est.is_none_or(f64::is_nan) {
            continue;
        }
        let rel = |e: f64| {
            if v != 0.0 && e.is_finite() {
                format!(" ({:.2e} rel)", e / v.abs())
            } else {
                String::new()
            }
        };
        let value = or_none(v, |x| format!("{x:.6e}"));
        let mut line = format!("  {:<24} {value}", q.name(w));
        if let Some(e) = est {
            line.push_str(&format!("  error est {}{}", or_none(e, exp2), rel(e)));
        }
        if let Some(m) = mesh {
            line.push_str(&format!("  mesh error est {}{}", or_none(m, exp2), rel(m)));
        }
        if let Some(d) = spread {
            line.push_str(&format!("  spread {}{}", or_none(d, exp2), rel(d)));
        }
        println!("{line}");
    }
}
