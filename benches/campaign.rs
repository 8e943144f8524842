//! Campaign throughput through the library API: 32 runs of the paper's aerobraking scene
//! (one-pass, periapse altitude varied from 190 to 210 km) on 1 and 2 worker threads, rows
//! discarded (so the number is expansion + scene build + stepping + row assembly), and the
//! same with the rows written to Parquet part files in a temporary directory.
//!
//! `cargo bench --bench campaign`; divan reports runs/s as items/s. Parallel efficiency is
//! (runs/s on 2 threads) / (2 × runs/s on 1 thread).
//!
//! `assessment` (issue 15): the same 32 rows on one thread with the per-run assessment off,
//! with `integrator.error_estimate` and with the paper scene's 1 % accuracy target, in the
//! one-pass and the converged mode; the cost of an estimate is the ratio of its time to `off`.

use std::path::PathBuf;

use aerotether::campaign::{Campaign, ExecOptions, Output, run_campaign};
use divan::Bencher;
use divan::counter::ItemsCount;

const RUNS: u64 = 32;

fn campaign(batch_rows: u64) -> Campaign {
    campaign_with(
        batch_rows,
        "\"integrator.mode\" = \"one-pass\"\n\"integrator.accuracy\" = 0.0",
    )
}

/// The bench campaign with `set` as its `[set]` lines.
fn campaign_with(batch_rows: u64, set: &str) -> Campaign {
    let base: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "campaigns",
        "paper_aerobraking.toml",
    ]
    .iter()
    .collect();
    let text = format!(
        r#"
name = "bench"
base = {base:?}
[set]
{set}
[[axes]]
path = "orbit.periapse_altitude_m"
linspace = {{ start = 190e3, stop = 210e3, num = {RUNS} }}
[execution]
batch_rows = {batch_rows}
"#,
        base = base.display().to_string()
    );
    Campaign::from_text(&text, None).expect("bench campaign is valid")
}

fn main() {
    divan::main();
}

#[divan::bench(args = [1, 2], sample_count = 10, sample_size = 1)]
fn discard_rows(bencher: Bencher, threads: usize) {
    let c = campaign(1000);
    bencher.counter(ItemsCount::new(RUNS)).bench_local(|| {
        let o = run_campaign(
            &c,
            &ExecOptions {
                threads,
                output: Output::Discard,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(o.ran, RUNS);
    });
}

#[divan::bench(args = [1, 2], sample_count = 10, sample_size = 1)]
fn write_parts(bencher: Bencher, threads: usize) {
    let c = campaign(8);
    bencher
        .counter(ItemsCount::new(RUNS))
        .with_inputs(|| tempfile::tempdir().unwrap())
        .bench_local_values(|dir| {
            let o = run_campaign(
                &c,
                &ExecOptions {
                    threads,
                    output: Output::Dir(dir.path().join("out")),
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(o.parts.len(), 4);
            dir
        });
}

/// Issue 15: the cost of the per-run assessment, `(mode, assessment)`.
#[divan::bench(
    args = [
        ("one-pass", "off"),
        ("one-pass", "estimate"),
        ("one-pass", "accuracy"),
        ("converged", "off"),
        ("converged", "estimate"),
        ("converged", "accuracy"),
    ],
    sample_count = 10,
    sample_size = 1
)]
fn assessment(bencher: Bencher, (mode, assessment): (&str, &str)) {
    let extra = match assessment {
        "off" => "\"integrator.accuracy\" = 0.0",
        "estimate" => "\"integrator.accuracy\" = 0.0\n\"integrator.error_estimate\" = true",
        _ => "", // the paper scene's 1 % target
    };
    let c = campaign_with(1000, &format!("\"integrator.mode\" = \"{mode}\"\n{extra}"));
    bencher.counter(ItemsCount::new(RUNS)).bench_local(|| {
        let o = run_campaign(
            &c,
            &ExecOptions {
                threads: 1,
                output: Output::Discard,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(o.ran, RUNS);
    });
}
