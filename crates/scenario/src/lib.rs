//! Scenarios: what to simulate and what the flight software is configured with.
//!
//! - [`spec`]: the scenario types, parsed strictly from TOML (every error names the file, the
//!   field and what was expected), with [`defaults`] for the tables that default to the thesis'
//!   hardware and [`validate`] for the checks beyond the types;
//! - [`nodes`]: the configuration of every node of the decentralized architecture, derived from a
//!   scenario once (the flight software from what it believes, `[knowledge]`);
//! - [`recording`]: `[recording]`, how often the recorder writes;
//! - [`requirements`]: `[[requirements]]` and the vocabulary of run metrics they may name;
//! - [`reference`](mod@reference): the reference of every table and field (`docs/scenarios.md`).
//!
//! This crate is the bottom of the run's crates: `adcs-runtime` (the engine and the roles),
//! `adcs-metrics` and `adcs-recording` build on it, never the other way.

pub mod defaults;
pub mod nodes;
pub mod recording;
pub mod reference;
pub mod requirements;
pub mod spec;
pub mod validate;

pub use spec::*;
