//! The deterministic lockstep engine that runs the plant and the flight-software nodes in one
//! process, the roles those nodes play on either transport, and the node lifecycle log.
//!
//! - [`roles`]: the step logic of each unit of the decentralized architecture, shared by the
//!   in-process [`Engine`] and the node processes of `adcs run --transport ipc`;
//! - [`engine`]: the engine and the causal order of a step;
//! - [`lifecycle`]: which node started, stopped or was lost, and when.
//!
//! Scenarios are crate `adcs-scenario`; metrics (`adcs-metrics`) and recordings
//! (`adcs-recording`) observe the engine's steps.

pub mod engine;
pub mod lifecycle;
pub mod roles;

pub use engine::{Engine, Observer, RunError, StepMessages};
