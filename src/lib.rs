//! # aerotether
//!
//! A Rust engine for tether aerobraking trade studies: an orbiter and a probe joined by a long,
//! thin elastic tether dip into Mars's atmosphere, and the probe's drag lowers the apoapse.
//! The physics is Jokic, Daniel & Longuski (AIAA 2002), with the corrections of `NUMERICS.md`.
//!
//! The data flow, one module per arrow:
//!
//! ```text
//! campaign spec ─expand→ run parameters ─build→ scene ─step→ stepper ─observe→ observers
//!   (campaign)            (campaign::expand)   (scene)      (stepper)         (observe, run)
//!                ─collect→ one row per run ─batch→ Parquet part files (table)
//! ```
//!
//! Nothing below [`campaign`] knows that campaigns exist: a [`scene::Scene`] runs the same from
//! `aerotether run`, a campaign worker, a test or a bench, through [`run::run_scene`]. The
//! modules' layer order and what each may import are written in `docs/architecture.md` and
//! checked by `tests/architecture.rs`.
#![deny(missing_docs)]

pub mod campaign;
pub mod error;
pub mod forces;
pub mod input;
pub mod mission;
pub mod observe;
pub mod orbit;
pub mod planet;
pub mod problems;
pub mod report;
pub mod run;
pub mod scene;
pub mod sizing;
pub mod stats;
pub mod stepper;
pub mod table;
pub mod target;

/// Version of this build, from `Cargo.toml` (`CARGO_PKG_VERSION`): the one definition, written
/// to every output that records which aerotether made it (`campaign.json`, part files, study and
/// report metadata).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A 3-vector of f64 (positions, velocities, forces; SI units).
pub type V3 = nalgebra::Vector3<f64>;
