//! Campaigns: a spec expands into many runs, executed in parallel and streamed to Parquet.
//!
//! ```text
//! SPEC.toml ─spec→ Campaign ─expand(run_id)→ scene ─exec (rayon)→ rows ─sink→ DIR/runs/part-*.parquet
//!                                                    resume/status scan DIR/runs ─┘
//! ```
//!
//! - **Run ids** are `0..run_count` with `run_id = grid_index × K + sample` (K Monte-Carlo
//!   samples per grid point, 1 without Monte Carlo); `grid_index` runs row-major over the axes
//!   in the order listed (first axis slowest). See [`expand`].
//! - **Randomness**: run `run_id` draws from ChaCha8 seeded with the campaign seed, stream
//!   `run_id`; nothing else. Any subset, shard or resume regenerates identical parameters.
//! - **Output**: `DIR/campaign.json` ([`meta`]) and `DIR/runs/part-s{K}of{N}-{seq}.parquet`
//!   ([`sink`]), each written to a temporary name and renamed.
//! - **Outer-grid studies** (`size`, `target`) run a search per grid point on the same worker
//!   pool; they live one layer up, in [`crate::study`].
//! - **Determinism**: rows are identical (every column but `wall_time_s`) whatever the thread
//!   count, shard split or resume history.

pub mod cli;
pub mod dist;
pub mod estimate;
pub mod exec;
pub mod expand;
pub mod idset;
pub mod meta;
pub mod pool;
pub mod resume;
pub mod shard;
pub mod sink;
pub mod slurm;
pub mod spec;
pub mod status;

pub use exec::{ExecOptions, Outcome, Output, ProgressMode, run_campaign};
pub use shard::Shard;
pub use spec::Campaign;
