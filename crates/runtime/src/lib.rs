//! Scenarios, the deterministic lockstep engine that runs the plant and the flight-software
//! nodes in one process, and run summaries.

pub mod engine;
pub mod lifecycle;
pub mod recorder;
pub mod roles;
pub mod scenario;
pub mod summary;

pub use engine::{Engine, Observer, RunError, StepMessages};
pub use recorder::{Fanout, Recorder};
pub use scenario::{DEFAULT_SCENARIO, DEFAULT_SCENARIO_NAME, Scenario, ScenarioError};
pub use summary::{Metrics, Summary};
