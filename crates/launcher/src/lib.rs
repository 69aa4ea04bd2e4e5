//! The ipc launcher of `adcs run --transport ipc`, and what `adcs ps` and `adcs wheel
//! add/remove` ask of it.
//!
//! # What it does
//! [`run_ipc`] runs a scenario with one OS process per node (the `adcs-*` binaries next to the
//! running executable, in lockstep over iceoryx2, docs/bus-protocol.md):
//! - it gives the run a unique id, registers it in the per-user run registry ([`registry`]) and
//!   removes the leftovers of dead runs;
//! - it starts the nodes, follows the run step by step on the membership list (starting a wheel
//!   that the timeline adds when the plant announces it) and answers the hot-plug requests of
//!   `adcs wheel add/remove` ([`control`], a typed, versioned file protocol);
//! - it supervises the children: a node that dies or exits with an error fails the run (a wheel
//!   after step 0 does not: the run goes on without it); when the run stalls it names the cause
//!   first: a stopped node, a launcher that was itself stopped past the watchdog, a node killed
//!   by a signal, then the error exits that followed;
//! - it reaps every child, removes the run's shared memory and hands back the recorder's
//!   metrics in exact form, so the caller writes `summary.json` and `timeseries.csv` with the
//!   same code as in process.
//!
//! [`OutLock`] keeps one run at a time per output directory (both transports).
//!
//! # What it does not do
//! It parses no flags and prints nothing itself: the caller passes a [`Launch`] and a
//! [`Monitor`] (the progress line, the warnings) and maps [`LaunchError`] to its exit codes
//! ([`LaunchError::is_bad_input`]).

mod children;
pub mod control;
mod error;
mod launch;
mod out_lock;
pub mod registry;

pub use control::{AddWheel, PROTOCOL_VERSION, ProtocolError, RemoveWheel, Reply, Request};
pub use error::LaunchError;
pub use launch::{IpcOutcome, Launch, run_ipc};
pub use out_lock::{LOCK_FILE, OutLock, remove_stale_metrics};
pub use registry::{RunEntry, list_runs};

/// What the launcher tells its caller while a run goes.
pub trait Monitor {
    /// The nodes are started; `total_steps` steps of `dt_s` seconds follow.
    fn steps_begin(&mut self, total_steps: u64, dt_s: f64);
    /// Steps `0..=step` are done.
    fn step_done(&mut self, step: u64);
    /// No more steps follow (the last is done, or the run stopped); called at least once.
    fn steps_ended(&mut self);
    /// Something the user should know that does not fail the run (a wheel lost after step 0,
    /// a monitor that stays attached, a run that could not be registered).
    fn warning(&mut self, text: &str);
}
