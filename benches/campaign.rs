//! Campaign throughput through the library API: 32 runs of the paper's aerobraking scene
//! (one-pass, periapse altitude varied from 190 to 210 km) on 1 and 2 worker threads, rows
//! discarded (so the number is expansion + scene build + stepping + row assembly), and the
//! same with the rows written to Parquet part files in a temporary directory.
//!
//! `cargo bench --bench campaign`; divan reports runs/s as items/s. Parallel efficiency is
//! (runs/s on 2 threads) / (2 × runs/s on 1 thread).

use std::path::PathBuf;

use aerotether::campaign::{Campaign, ExecOptions, Output, run_campaign};
use divan::Bencher;
use divan::counter::ItemsCount;

const RUNS: u64 = 32;

fn campaign(batch_rows: u64) -> Campaign {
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
"integrator.mode" = "one-pass"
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
