//! Studies over an outer grid: a campaign spec whose grid points each run a search (several
//! runs) instead of one run. [`sizing`] (`aerotether size`) bisects on the tether diameter for
//! the lightest tether within a stress limit; [`target`] (`aerotether target`) bisects on the
//! periapse for a target apoapse and finds the survivable corridor (and, with dispersions, the
//! probability of success). What they share — the spec split, the parallel loop over grid
//! points, the progress and summary lines, the output files and `check`'s dry run — is in
//! [`outer`]. A coming study (many passes, heating) belongs here too.
//!
//! The layer above [`crate::campaign`]: a study uses campaigns (their specs, expansion and
//! worker pool), never the other way round (`docs/architecture.md`).

pub mod outer;
pub mod sizing;
pub mod target;
