//! Run metrics: what a run is judged by.
//!
//! - [`summary`]: an observer of every step ([`Metrics`]) and the figures of `summary.json`
//!   ([`Summary`]): pointing and estimation errors, the attitude in LVLH, the manoeuvre;
//! - [`mission`]: the mission figures of a run flown by the mode manager (thesis ch. 11–12);
//! - [`requirements`]: the evaluation of a scenario's `[[requirements]]` and the run's verdict.

pub mod mission;
pub mod requirements;
pub mod summary;

pub use summary::{Metrics, Summary};
