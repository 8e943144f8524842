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
//! - **Determinism**: rows are identical (every column but `wall_time_s`) whatever the thread
//!   count, shard split or resume history.

pub mod cli;
pub mod dist;
pub mod estimate;
pub mod exec;
pub mod expand;
pub mod meta;
pub mod resume;
pub mod shard;
pub mod sink;
pub mod slurm;
pub mod spec;
pub mod status;

pub use exec::{ExecOptions, Outcome, Output, ProgressMode, run_campaign};
pub use shard::Shard;
pub use spec::Campaign;

use crate::error::SpecError;

/// Why a campaign command could not do its work.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The campaign file (or a command-line value) is invalid: exit code 2.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The request conflicts with what the output directory holds (another campaign, rows
    /// present without `--resume`): exit code 2.
    #[error("{0}")]
    Refused(String),
    /// Reading or writing files failed: exit code 1.
    #[error("{0}")]
    Io(String),
}

impl CampaignError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CampaignError::Spec(_) | CampaignError::Refused(_) => 2,
            CampaignError::Io(_) => 1,
        }
    }
}
