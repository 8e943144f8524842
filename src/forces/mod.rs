//! Force models, one physical model per module. A scene composes only those it names; the
//! stepper is generic over them, so an omitted model costs nothing (no call, no branch per node).
//!
//! - [`elastic`]: tether elements, Eq. 10–11 (NUMERICS §4).
//! - [`gravity`]: point mass or J2, Eq. 12–13 (NUMERICS §5).
//! - [`atmosphere`]: exponential density over the oblate surface, Eq. 14–15 (NUMERICS §6).
//! - [`drag`]: drag on bodies and tether nodes, Eq. 16–19, damping blocks of Eq. 7 (NUMERICS §3).

pub mod atmosphere;
pub mod drag;
pub mod elastic;
pub mod gravity;
