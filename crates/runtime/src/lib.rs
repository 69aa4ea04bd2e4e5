//! Scenarios, the deterministic lockstep engine that runs the plant and the flight-software
//! nodes in one process, and run summaries.

pub mod engine;
pub use adcs_fsw::fp;
pub mod lifecycle;
pub mod mcap_read;
pub mod mission;
pub mod recorder;
pub mod replay;
pub mod requirements;
pub mod roles;
pub mod scenario;
pub mod scenario_defaults;
pub mod scenario_reference;
pub mod summary;
pub mod validate;
pub mod views;

pub use engine::{Engine, Observer, RunError, StepMessages};
pub use recorder::{Fanout, Recorder, RecorderThread};
pub use scenario::{
    MISSION_SCENARIO, MISSION_SCENARIO_NAME, ROLL30_SCENARIO, ROLL30_SCENARIO_NAME, Scenario,
    ScenarioError,
};
pub use summary::{Metrics, Summary};
