//! Monte Carlo campaigns of the in-process engine, sized to run as Slurm job arrays.
//!
//! A campaign is a nominal scenario, a specification of what varies (`crate::spec`,
//! `crate::disperse`), a seed `S0` and a run count `N`, split into `K` shards. Everything a
//! run needs is in the manifest, so any machine with the binary and the campaign directory
//! (a shared filesystem on a cluster) can run any shard; each run's result is a file of its
//! own written atomically, and the campaign's state is read from those files alone.
//!
//! - [`seed`]: run seeds from `(S0, index)` (SplitMix64) and the campaign id (FNV-1a).
//! - [`spec`]: the campaign file or `[montecarlo]` section: dispersions, metrics, requirements.
//! - [`disperse`]: sampling and writing the dispersions into a parsed scenario.
//! - [`metrics`]: the per-run metric columns.
//! - [`campaign`]: manifest, shards, running runs on threads, status.
//! - [`results`]: the result files (atomic write) and their states.
//! - [`merge`]: the campaign table (CSV) and report (percentiles, histograms, worst runs).
//! - [`stats`]: percentiles (type 7), Wilson intervals, histograms.
//!
//! # Determinism
//! A run depends only on the embedded scenario and specification, `S0` and its index: not on
//! `K`, the shard, the thread count or the execution order. The engine itself is bit-for-bit
//! deterministic (`crates/runtime/src/engine.rs`), dispersions draw from per-label streams, and
//! merging reads the exact bits, so the same campaign gives the same `campaign.csv` bytes
//! however it was run.
//!
//! # Limitations
//! - Runs use the in-process engine only. A killed node process is modelled by the
//!   `timeline.remove_wheel[…]` target (the rotor stays mounted and coasts, as when an ipc wheel
//!   process dies); the watchdog's detection latency of the ipc transport is not.
//! - Inertia and wheel-axis dispersions move the truth and the flight software's knowledge
//!   together (see [`disperse`]).

pub mod campaign;
pub mod disperse;
pub mod merge;
pub mod metrics;
pub mod results;
pub mod seed;
pub mod spec;
pub mod stats;

pub use campaign::{Campaign, Executed, Manifest, McError, PlanRequest};
pub use results::{RunResult, RunState, RunStatus};
