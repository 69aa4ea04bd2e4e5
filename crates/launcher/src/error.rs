//! The launcher's errors.
//!
//! Each variant's text is the whole message, its cause included (the convention of
//! `adcs_bus::BusError`); the cause is also kept as the error's `source`. Whose fault an error
//! is (the caller's input or the run) is [`LaunchError::is_bad_input`], which the CLI maps to its
//! exit codes.

use std::path::PathBuf;
use thiserror::Error;

use crate::control::ProtocolError;

/// Why the launcher, the registry or a control request failed.
#[derive(Debug, Error)]
pub enum LaunchError {
    /// The path of the running executable, next to which the node binaries are, is unknown.
    #[error("locating the adcs executable: {source}")]
    CurrentExe {
        /// The system's answer.
        source: std::io::Error,
    },
    /// The running executable's path has no parent directory.
    #[error("{} has no directory", exe.display())]
    NoExeDir {
        /// The executable.
        exe: PathBuf,
    },
    /// A node binary is missing beside the executable.
    #[error(
        "{program} not found in {} (the node binaries are built with `cargo build`, next to adcs)",
        dir.display()
    )]
    NodeBinaryMissing {
        /// The binary (`adcs-plant`, …).
        program: &'static str,
        /// Where it was looked for.
        dir: PathBuf,
    },
    /// The scenario cannot start (the same set-up check as in process).
    #[error("{name}: {source}")]
    Scenario {
        /// The scenario's name.
        name: String,
        /// What the engine refused.
        source: adcs_runtime::RunError,
    },
    /// The bus refused (a run id, the launcher's node, a service, the registry directory).
    #[error(transparent)]
    Bus(#[from] adcs_bus::BusError),
    /// A file of the launcher could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's answer.
        source: std::io::Error,
    },
    /// The output directory's lock could not be taken for a reason other than another run.
    #[error("{}: locking: {source}", path.display())]
    Lock {
        /// The lock file.
        path: PathBuf,
        /// The system's answer.
        source: std::io::Error,
    },
    /// Another run holds the output directory's lock.
    #[error(
        "{}: another run is writing this directory (lock {} is held); wait for it to end or \
         choose another --out",
        out.display(),
        lock.display()
    )]
    OutDirBusy {
        /// The output directory.
        out: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// A control request names a run id that is not one.
    #[error(
        "--run {run_id:?}: expected a run id of 1 to 20 characters [A-Za-z0-9_-] (see `adcs ps`)"
    )]
    BadRunId {
        /// What was given.
        run_id: String,
    },
    /// No run of this id is registered.
    #[error("no run {run_id:?} (see `adcs ps`; runs are registered in {})", runs_dir.display())]
    NoSuchRun {
        /// The run id.
        run_id: String,
        /// The registry.
        runs_dir: PathBuf,
    },
    /// The run is registered but its launcher has died.
    #[error("run {run_id}: its launcher (pid {pid}) is dead")]
    LauncherDead {
        /// The run id.
        run_id: String,
        /// The launcher's process id in the registry entry.
        pid: u32,
    },
    /// The launcher did not answer a control request in time.
    #[error("run {run_id}: no answer from the launcher within {} s", timeout_s)]
    NoReply {
        /// The run id.
        run_id: String,
        /// How long the client waited \[s\].
        timeout_s: u64,
    },
    /// The launcher's reply file is not a reply.
    #[error("{}: {source}", path.display())]
    BadReply {
        /// The reply file.
        path: PathBuf,
        /// Why it is not one.
        source: ProtocolError,
    },
    /// The launcher refused the request, with its reason.
    #[error("refused: {reason}")]
    Refused {
        /// The launcher's reason.
        reason: String,
    },
}

impl LaunchError {
    /// The error is the caller's input (exit code 2 in the CLI), not a failure of the run (1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Scenario { .. }
                | Self::OutDirBusy { .. }
                | Self::BadRunId { .. }
                | Self::NoSuchRun { .. }
                | Self::LauncherDead { .. }
                | Self::Refused { .. }
        )
    }
}
