//! Typed iceoryx2 transport of the attitude bus, with deterministic event-driven lockstep.
//!
//! # What this is
//! The process boundary of the decentralized architecture (thesis chapter 9, fig. 45): each unit
//! (plant, `ads`, one `wheel` per reaction wheel, `mtq`, `modes`, `recorder`) is a process with one
//! [`BusNode`]; it publishes the messages of `adcs-messages` on the services of
//! [`adcs_messages::SERVICES`] through zero-copy shared memory (iceoryx2 0.10.0) and waits for its
//! inputs of step *k* with [`Subscriber::wait_for_step`]. Node logic stays plain code; this crate is
//! the thin adapter (docs/design-notes.md §4).
//!
//! # Determinism rules implemented here
//! - Inputs are matched by step number, never "latest sample": [`Subscriber::wait_for_step`]
//!   returns exactly the message of step *k*, discards older steps (late duplicates) and fails with
//!   [`BusError::StepSkipped`] when a later step arrives first.
//! - Events are only wake-ups: every [`Publisher::send`] publishes the sample and then notifies the
//!   service's companion event service (same name, event pattern); a waiting subscriber drains its
//!   listener (docs/design-notes.md §5: a listener that is not drained keeps firing) and then drains its
//!   subscriber. A [`BusNode::polled_subscriber`] has no listener: the node reads it once its
//!   causally last input, waited for with [`Subscriber::wait_for_arrival`], has arrived, so a
//!   process wakes once per step rather than once per input (the order is argued in
//!   `adcs_node_common`, "Wake-ups").
//! - No sample is lost: services are created without safe overflow and with the
//!   `RetryUntilDelivered` back-pressure strategy, so a slow consumer (the recorder) throttles its
//!   producer instead of losing data. A consumer that is alive but slow (stopped by a debugger or
//!   `kill -STOP`, starved by a loaded machine) is waited for up to the run's watchdog
//!   ([`RunConfig::watchdog`]); while waiting the publisher cleans up dead nodes of the run every
//!   [`SEND_LIVENESS_PERIOD`], so a dead consumer's connection closes and delivery to it stops.
//!   Past the watchdog the send fails with [`BusError::ConsumerStalled`] naming the consumer.
//! - Every run has its own iceoryx2 [`Config`] ([`RunConfig`]: own prefix and root path), never
//!   `Config::global_config()`: parallel runs and tests never collide.
//!
//! # Liveness
//! iceoryx2 does not push death notices. While a subscriber waits it checks, every
//! [`WaitPolicy::liveness_period`], for dead nodes of the run ([`iceoryx2::node::Node::list`]),
//! cleans them up ([`iceoryx2::node::Node::try_cleanup_dead_nodes`]) and fails with
//! [`BusError::PeerLost`] naming them when the service it waits on has lost its publisher; after
//! [`WaitPolicy::timeout`] it fails with [`BusError::Timeout`]. [`BusNode::peers`] and
//! [`BusNode::check_peers`] report which named node is alive, dead or absent. The launcher must
//! reap its children: a zombie still holds its node's monitoring token as alive to some checks.
//!
//! iceoryx2 captures SIGINT/SIGTERM in every process that has a node; waits return
//! [`BusError::Terminated`] so a node loop can exit cleanly.
//!
//! # Limitations
//! - iceoryx2 checks only the payload's type name, size and alignment. The layout hash of
//!   [`BusMessage::LAYOUT_HASH`] is stored as the service attribute [`LAYOUT_HASH_KEY`] and checked
//!   on every open ([`BusError::LayoutMismatch`]).
//! - iceoryx2 does not enforce unique node names; [`BusNode::new`] refuses a name that an alive
//!   node of the run already has. Two processes starting with the same name at the same instant may
//!   both be refused (never both accepted).
//! - Same-host only (no gateway).
//!
//! # Example
//! A wheel node's loop (the plant publishes [`WheelTelemetry`](adcs_messages::WheelTelemetry) and waits for
//! [`WheelCommand`](adcs_messages::WheelCommand)):
//! ```no_run
//! use adcs_bus::{BusNode, RunConfig, WaitPolicy};
//! use adcs_messages::{AttitudeBus, Service, WheelCommand, WheelTelemetry};
//!
//! # fn main() -> Result<(), adcs_bus::BusError> {
//! let run = RunConfig::new("mission-42")?;
//! let node = BusNode::new(&run, "wheel-3")?;
//! let mut attitude = node.subscriber::<AttitudeBus>(Service::Attitude, None)?;
//! let mut telemetry = node.subscriber::<WheelTelemetry>(Service::WheelTelemetry, Some(3))?;
//! let command = node.publisher::<WheelCommand>(Service::WheelCommand, Some(3))?;
//! let policy = WaitPolicy::default();
//! for step in 0..1000 {
//!     let att = attitude.wait_for_step(step, &policy)?; // exactly step k, or an error
//!     let tlm = telemetry.wait_for_step(step, &policy)?;
//!     let torque_cmd_nm = if att.valid & AttitudeBus::VALID_ESTIMATE != 0 { 1e-3 } else { 0.0 };
//!     let _ = tlm;
//!     command.send(&WheelCommand {
//!         step,
//!         wheel_id: 3,
//!         valid: WheelCommand::VALID_TORQUE,
//!         torque_cmd_nm,
//!     })?;
//! }
//! # Ok(())
//! # }
//! ```
//!
//! # iceoryx2 0.10 calls used
//! `NodeBuilder::new().name(..).config(..).create::<ipc::Service>()`, `Node::list`,
//! `Node::try_cleanup_dead_nodes`, `Node::wait(Duration::ZERO)` (termination check),
//! `node.service_builder(..).publish_subscribe::<T>()` with `max_publishers`, `max_subscribers`,
//! `max_nodes`, `history_size`, `subscriber_max_buffer_size`, `subscriber_max_borrowed_samples`,
//! `enable_safe_overflow(false)` and `open_or_create_with_attributes(AttributeVerifier::require)`,
//! `publisher_builder().backpressure_strategy(RetryUntilDelivered).set_backpressure_handler(..)`,
//! `Publisher::loan_uninit().write_payload(..).send()`, `Subscriber::receive`,
//! `service_builder(..).event()` with `max_notifiers`, `max_listeners`, `max_nodes`,
//! `event_id_max_value`, `Notifier::notify_with_custom_event_id`, `Listener::try_wait` and
//! `Listener::timed_wait(|_| {}, timeout)`, `dynamic_config().number_of_publishers()`.

use core::fmt;
use core::marker::PhantomData;
use std::collections::VecDeque;
use std::path::{Path as StdPath, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use adcs_messages::{BusMessage, Service, ServiceSpec, service_name, spec_of};
use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use iceoryx2::service::Service as IoxService;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue};
use thiserror::Error;

pub mod chain;

pub use adcs_messages;
pub use iceoryx2::prelude::ZeroCopySend;

/// Attribute key under which a service stores the layout hash of its payload (16 hex digits).
pub const LAYOUT_HASH_KEY: &str = "adcs.layout_hash";

/// Default watchdog of a run ([`RunConfig::watchdog`]): how long a node that is alive but makes
/// no progress is waited for before the run fails. Far above a scheduling hiccup, a suspended
/// laptop lid or a short debugger stop (a healthy step takes tens of µs).
pub const DEFAULT_WATCHDOG: Duration = Duration::from_secs(30);

/// How often a publisher blocked on a full subscriber buffer looks for dead nodes of the run
/// (and removes them, which closes their connections so the send goes on without them).
pub const SEND_LIVENESS_PERIOD: Duration = Duration::from_millis(100);

/// Largest event id used on the companion event services. Ids are wake-ups only; the step number
/// modulo this bound is sent to ease debugging.
pub const EVENT_ID_MAX: usize = 255;

/// Samples a subscriber may hold borrowed at once (every service; a reader copies a sample out
/// and releases it before the next one).
pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;

/// The per-user directory of adcs's run state: `/tmp/adcs-<effective uid>`, created 0700.
///
/// Per user so that one user's runs never collide with (or can be listed, read or cleaned by)
/// another's. Not `$XDG_RUNTIME_DIR`: the run id appears twice in iceoryx2's event-socket paths,
/// which must fit a Unix socket path (see [`RunConfig`]); `/tmp/adcs-<uid>` is as short as the
/// former shared `/tmp/adcs-iox2` for uids of up to four digits.
pub fn user_dir() -> PathBuf {
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    PathBuf::from(format!("/tmp/adcs-{uid}"))
}

/// Default root directory of per-run iceoryx2 state (static service and node files): the
/// [`user_dir`]; each run has its own subdirectory named by its run id.
pub fn default_root_dir() -> PathBuf {
    user_dir()
}

/// Creates `dir` (and its parents) if needed as a directory private to this user (mode 0700) and
/// checks it is one: a real directory (not a symbolic link), owned by the effective user, with no
/// access for group or others. Refuses (naming the path and what was found) a directory that
/// someone else created or opened up.
pub fn ensure_private_dir(dir: &StdPath) -> Result<(), BusError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let io_err = |source| BusError::Io {
        path: dir.to_path_buf(),
        source,
    };
    match std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
    {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(io_err(e)),
    }
    let meta = std::fs::symlink_metadata(dir).map_err(io_err)?;
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    let mode = meta.permissions().mode() & 0o7777;
    if !meta.file_type().is_dir() || meta.uid() != uid || mode & 0o077 != 0 {
        return Err(BusError::UnsafeDirectory {
            path: dir.to_path_buf(),
            detail: format!(
                "expected a directory owned by uid {uid} with mode 0700, found {} owned by uid {} \
                 with mode {mode:04o}",
                if meta.file_type().is_dir() {
                    "a directory"
                } else if meta.file_type().is_symlink() {
                    "a symbolic link"
                } else {
                    "a file"
                },
                meta.uid()
            ),
        });
    }
    Ok(())
}

/// Where iceoryx2 places its shared-memory files on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Longest accepted run id. The run id appears twice in the path of iceoryx2's event sockets
/// (`<root>/<run_id>/adcs_<run_id>_<u128 id>.event`), which must fit a Unix socket path
/// (`sun_path`, 108 bytes with the terminating zero): with a 14-byte root (`/tmp/adcs-1000`)
/// 67 + 2·20 = 107.
const MAX_RUN_ID_LEN: usize = 20;

/// Longest Unix-domain socket path (Linux `sun_path` is 108 bytes including the zero).
const MAX_SOCKET_PATH_LEN: usize = 107;
/// Longest iceoryx2 event-socket file name after the prefix: a u128 in decimal (39 digits) and
/// the `.event` suffix (measured: `adcs_pr_316912954115444698093071633313.event`).
const EVENT_SOCKET_NAME_LEN: usize = 39 + ".event".len();

/// Errors of the bus.
#[derive(Debug, Error)]
pub enum BusError {
    /// The run id is empty, too long or contains characters other than `[A-Za-z0-9_-]`.
    #[error("invalid run id {run_id:?}: expected 1..={max} characters of [A-Za-z0-9_-]")]
    InvalidRunId {
        /// The offending id.
        run_id: String,
        /// Longest accepted id.
        max: usize,
    },
    /// The run's event-socket paths would exceed the Unix socket path limit.
    #[error(
        "run root {root:?} with prefix {prefix:?} gives event-socket paths of up to {len} bytes; \
         the Unix limit is {max}: use a shorter run id or root directory"
    )]
    RunPathTooLong {
        /// Root path.
        root: PathBuf,
        /// File prefix.
        prefix: String,
        /// Longest socket path.
        len: usize,
        /// Limit.
        max: usize,
    },
    /// The node name is not accepted by iceoryx2 or is empty.
    #[error("invalid node name {name:?}: {detail}")]
    InvalidNodeName {
        /// The offending name.
        name: String,
        /// Why.
        detail: String,
    },
    /// Another alive node of the run already has this name.
    #[error("node name {name:?} is already used by an alive node (pid {pid}) of run {run_id:?}")]
    DuplicateNodeName {
        /// The name.
        name: String,
        /// Process id of the other node.
        pid: i64,
        /// The run.
        run_id: String,
    },
    /// An iceoryx2 call failed.
    #[error("iceoryx2 {operation} failed on {target:?}: {detail}")]
    Iceoryx {
        /// What was attempted.
        operation: &'static str,
        /// Service or node involved.
        target: String,
        /// The iceoryx2 error.
        detail: String,
    },
    /// The service exists with a payload of another layout (same type name and size).
    #[error(
        "layout mismatch on service {service:?} (type {type_name}): this process has layout hash \
         {expected:016x}, the service was created with {found}; rebuild all nodes from the same \
         adcs-messages"
    )]
    LayoutMismatch {
        /// Service name.
        service: String,
        /// Type name.
        type_name: &'static str,
        /// Our layout hash.
        expected: u64,
        /// The service's layout hash attribute(s), or "none".
        found: String,
    },
    /// The service exists with another payload type name, size or alignment.
    #[error(
        "service {service:?} carries another payload type than {type_name} (iceoryx2: {detail})"
    )]
    IncompatibleType {
        /// Service name.
        service: String,
        /// Our type name.
        type_name: &'static str,
        /// The iceoryx2 error.
        detail: String,
    },
    /// The service table could not name the service.
    #[error(transparent)]
    ServiceName(#[from] adcs_messages::ServiceNameError),
    /// [`WAIT_ENV`] holds a value that is not a [`WaitStrategy`].
    #[error("environment variable ADCS_BUS_WAIT is {value:?}: expected block, spin or hybrid")]
    InvalidWaitStrategy {
        /// The value found.
        value: String,
    },
    /// A sample could not be sent.
    #[error("sending step {step} on {service:?} failed: {detail}")]
    Send {
        /// Service name.
        service: String,
        /// Step of the sample.
        step: u64,
        /// The iceoryx2 error.
        detail: String,
    },
    /// A later step arrived while waiting for `expected`: a message was lost or sent out of order.
    #[error("waiting for step {expected} on {service:?}, but step {received} arrived first")]
    StepSkipped {
        /// Service name.
        service: String,
        /// Step waited for.
        expected: u64,
        /// Step that arrived.
        received: u64,
    },
    /// The inputs of a step did not arrive within the watchdog timeout.
    #[error(
        "no message of step {step} on {service:?} within {waited_ms} ms (publishers: {publishers}; dead nodes seen: {dead_nodes:?})"
    )]
    Timeout {
        /// Service name.
        service: String,
        /// Step waited for.
        step: u64,
        /// Wall time waited \[ms\].
        waited_ms: u128,
        /// Publishers connected to the service when giving up.
        publishers: usize,
        /// Names of nodes of the run found dead while waiting.
        dead_nodes: Vec<String>,
    },
    /// A consumer of the service is alive but took no sample for the whole watchdog: the send
    /// gave up. The consumer is the node that stalls the run.
    #[error(
        "node {consumer} (a consumer of {service:?}) took nothing for {waited_ms} ms: it is alive \
         but stalled past the watchdog (step {step} could not be delivered to it)"
    )]
    ConsumerStalled {
        /// The stalled consumer's node name (`?` when it could not be found).
        consumer: String,
        /// Service name.
        service: String,
        /// Step of the sample.
        step: u64,
        /// Wall time waited \[ms\].
        waited_ms: u128,
    },
    /// A directory of the run state is not private to this user.
    #[error("{path:?} is not a private directory: {detail}")]
    UnsafeDirectory {
        /// The directory.
        path: PathBuf,
        /// What was found.
        detail: String,
    },
    /// The service lost its publisher(s) while waiting: the named nodes died.
    #[error(
        "service {service:?} lost its publisher while waiting for step {step}; dead nodes: {dead_nodes:?}"
    )]
    PeerLost {
        /// Service name.
        service: String,
        /// Step waited for.
        step: u64,
        /// Names of the nodes found dead (empty when the publisher left in an orderly way).
        dead_nodes: Vec<String>,
    },
    /// Expected peers are not alive.
    #[error("peers not alive: {missing:?}")]
    PeersMissing {
        /// `(name, state)` of every expected peer that is not alive, sorted by name.
        missing: Vec<(String, PeerState)>,
    },
    /// SIGINT or SIGTERM was received.
    #[error("termination requested (SIGINT/SIGTERM)")]
    Terminated,
    /// Alive nodes still use the run; its resources cannot be removed.
    #[error("run {run_id:?} still has alive nodes {alive:?}; refusing to clean it up")]
    RunAlive {
        /// The run.
        run_id: String,
        /// Names of the alive nodes.
        alive: Vec<String>,
    },
    /// A file-system operation of the cleanup failed.
    #[error("cleanup of {path:?} failed: {source}")]
    Io {
        /// Path involved.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

fn ice_err(operation: &'static str, target: impl Into<String>, e: impl fmt::Debug) -> BusError {
    BusError::Iceoryx {
        operation,
        target: target.into(),
        detail: format!("{e:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Run configuration.

/// Whether `run_id` is a valid run id: 1 to 20 characters of `[A-Za-z0-9_-]` (so it is a plain
/// file name: no `/`, no `..`, never a path out of the directory it names an entry of).
pub fn is_valid_run_id(run_id: &str) -> bool {
    !run_id.is_empty()
        && run_id.len() <= MAX_RUN_ID_LEN
        && run_id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// The iceoryx2 namespace of one run: every process of a run uses the same one, and no two runs
/// (or parallel tests) share one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunConfig {
    /// Run identifier, `[A-Za-z0-9_-]{1,20}`.
    pub run_id: String,
    /// Prefix of every iceoryx2 file of the run (`adcs_<run_id>_`).
    pub prefix: String,
    /// Directory of the run's static iceoryx2 state (`/tmp/adcs-<uid>/<run_id>/`).
    pub root_path: PathBuf,
    /// How long a node that is alive but makes no progress is waited for (by a blocked send or a
    /// wait of the lockstep) before the run fails; [`DEFAULT_WATCHDOG`] unless set.
    pub watchdog: Duration,
}

impl RunConfig {
    /// The namespace of run `run_id`, with its root under [`default_root_dir`].
    pub fn new(run_id: &str) -> Result<Self, BusError> {
        Self::with_root_dir(run_id, &default_root_dir())
    }

    /// The same namespace with another watchdog ([`RunConfig::watchdog`]).
    pub fn with_watchdog(mut self, watchdog: Duration) -> Self {
        self.watchdog = watchdog;
        self
    }

    /// The namespace of run `run_id`, with its root under `root_dir`.
    pub fn with_root_dir(run_id: &str, root_dir: &StdPath) -> Result<Self, BusError> {
        if !is_valid_run_id(run_id) {
            return Err(BusError::InvalidRunId {
                run_id: run_id.to_owned(),
                max: MAX_RUN_ID_LEN,
            });
        }
        let run = Self {
            run_id: run_id.to_owned(),
            prefix: format!("adcs_{run_id}_"),
            root_path: root_dir.join(run_id),
            watchdog: DEFAULT_WATCHDOG,
        };
        // +1 for the separator between root directory and file name.
        let len = run.root_path.as_os_str().len() + 1 + run.prefix.len() + EVENT_SOCKET_NAME_LEN;
        if len > MAX_SOCKET_PATH_LEN {
            return Err(BusError::RunPathTooLong {
                root: run.root_path,
                prefix: run.prefix,
                len,
                max: MAX_SOCKET_PATH_LEN,
            });
        }
        Ok(run)
    }

    /// The iceoryx2 configuration of the run: defaults (no config file is read) with this run's
    /// prefix and root path.
    pub fn iceoryx_config(&self) -> Result<Config, BusError> {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes())
            .map_err(|e| ice_err("config prefix", &self.prefix, e))?;
        let mut root = self.root_path.to_string_lossy().into_owned();
        if !root.ends_with('/') {
            root.push('/');
        }
        let root_path =
            Path::new(root.as_bytes()).map_err(|e| ice_err("config root path", &root, e))?;
        cfg.global.set_root_path(&root_path);
        Ok(cfg)
    }
}

/// What [`cleanup_stale`] removed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose resources iceoryx2 removed.
    pub dead_nodes_cleaned: u64,
    /// Shared-memory files removed from `/dev/shm`, sorted.
    pub shm_files_removed: Vec<String>,
    /// Whether the run's root directory existed and was removed.
    pub root_removed: bool,
}

/// Names of the `/dev/shm` entries that belong to `run`, sorted.
pub fn shm_files_of(run: &RunConfig) -> Result<Vec<String>, BusError> {
    let dir = StdPath::new(SHM_DIR);
    let entries = std::fs::read_dir(dir).map_err(|source| BusError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.starts_with(&run.prefix))
        .collect();
    out.sort();
    Ok(out)
}

fn node_states(cfg: &Config) -> Result<Vec<PeerInfo>, BusError> {
    let mut out = Vec::new();
    Node::<ipc::Service>::list(cfg, |state| {
        let (name, pid, s) = match &state {
            NodeState::Alive(v) => (
                details_name(v.details()),
                details_pid(v.details()),
                PeerState::Alive,
            ),
            NodeState::Dead(v) => (
                details_name(v.details()),
                details_pid(v.details()),
                PeerState::Dead,
            ),
            NodeState::Inaccessible(_) => (String::new(), -1, PeerState::Inaccessible),
            NodeState::Undefined(_) => (String::new(), -1, PeerState::Undefined),
        };
        out.push(PeerInfo {
            name,
            pid,
            state: s,
            id: state.node_id().value(),
        });
        CallbackProgression::Continue
    })
    .map_err(|e| ice_err("Node::list", "run", e))?;
    out.sort_by(|a, b| (&a.name, a.id).cmp(&(&b.name, b.id)));
    Ok(out)
}

fn details_name(d: &Option<iceoryx2::node::NodeDetails>) -> String {
    d.as_ref()
        .map(|d| d.name().as_str().to_owned())
        .unwrap_or_default()
}

fn details_pid(d: &Option<iceoryx2::node::NodeDetails>) -> i64 {
    d.as_ref()
        .map(|d| i64::from(d.process_id().value()))
        .unwrap_or(-1)
}

/// Every node of run `run` (alive or dead), sorted by name then id, without joining the run.
/// For launchers and monitors: a killed process shows as [`PeerState::Dead`] until someone cleans
/// it up.
pub fn run_peers(run: &RunConfig) -> Result<Vec<PeerInfo>, BusError> {
    if !run.root_path.exists() {
        return Ok(Vec::new());
    }
    node_states(&run.iceoryx_config()?)
}

/// Removes the resources of a run whose processes are all gone: the dead nodes' iceoryx2
/// resources, every `/dev/shm/<prefix>*` file and the run's root directory. Refuses with
/// [`BusError::RunAlive`] while any node of the run lives. The caller must have reaped the run's
/// processes (a zombie may still count as alive).
pub fn cleanup_stale(run_id: &str) -> Result<CleanupReport, BusError> {
    cleanup_stale_run(&RunConfig::new(run_id)?)
}

/// [`cleanup_stale`] for a run with a non-default root directory.
pub fn cleanup_stale_run(run: &RunConfig) -> Result<CleanupReport, BusError> {
    let mut report = CleanupReport::default();
    if run.root_path.exists() {
        let cfg = run.iceoryx_config()?;
        let peers = node_states(&cfg)?;
        let alive: Vec<String> = peers
            .iter()
            .filter(|p| p.state == PeerState::Alive)
            .map(|p| p.name.clone())
            .collect();
        if !alive.is_empty() {
            return Err(BusError::RunAlive {
                run_id: run.run_id.clone(),
                alive,
            });
        }
        Node::<ipc::Service>::list(&cfg, |state| {
            if let NodeState::Dead(view) = state
                && view.try_remove_stale_resources().is_ok()
            {
                report.dead_nodes_cleaned += 1;
            }
            CallbackProgression::Continue
        })
        .map_err(|e| ice_err("Node::list", &run.run_id, e))?;
    }
    for name in shm_files_of(run)? {
        let path = StdPath::new(SHM_DIR).join(&name);
        match std::fs::remove_file(&path) {
            Ok(()) => report.shm_files_removed.push(name),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => return Err(BusError::Io { path, source }),
        }
    }
    if run.root_path.exists() {
        std::fs::remove_dir_all(&run.root_path).map_err(|source| BusError::Io {
            path: run.root_path.clone(),
            source,
        })?;
        report.root_removed = true;
    }
    Ok(report)
}

// ---------------------------------------------------------------------------------------------
// Nodes and peers.

/// Liveness of a node of the run as iceoryx2 sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PeerState {
    /// The process holds its node alive.
    Alive,
    /// The process died without cleaning up.
    Dead,
    /// No node of that name exists in the run.
    Absent,
    /// Not enough permissions to tell.
    Inaccessible,
    /// Inconsistent node resources.
    Undefined,
}

/// One node of the run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeerInfo {
    /// Node name (empty when unknown).
    pub name: String,
    /// Process id (−1 when unknown).
    pub pid: i64,
    /// Liveness.
    pub state: PeerState,
    /// iceoryx2 unique node id.
    pub id: u128,
}

/// Environment variable choosing the [`WaitStrategy`] of every wait of this process
/// (`block`, `spin` or `hybrid`): set by `adcs run --wait` on each node process it starts, read
/// once per process. An environment variable rather than an argument so that every process of a
/// run (nodes, the event chain's members) takes it without each parsing a flag.
pub const WAIT_ENV: &str = "ADCS_BUS_WAIT";

/// How a waiting subscriber spends the time until its message arrives. Changes only timing,
/// never what is received (the same messages are matched by step either way).
///
/// Per-hop cost model (BENCHMARKS.md, "Waiting strategies"): `block` pays a kernel sleep and
/// wake-up on every hop (≈ 15 µs on this 2-vCPU VM) but leaves the cores to whoever runs;
/// `spin` pays only a shared-memory poll (≈ 0.1–0.2 µs) while it has a core of its own, and
/// collapses when the waiting processes outnumber the cores (a spinner may hold the core the
/// token's holder needs until the scheduler's time slice ends); `hybrid` polls with
/// `sched_yield` between polls for up to [`HYBRID_SPIN`], then blocks: a yield hands the core to
/// any runnable process, so the token's holder is not kept off it, and a wait longer than
/// [`HYBRID_SPIN`] costs what `block` costs plus the spin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WaitStrategy {
    /// Sleep in the kernel on the listener (`Listener::timed_wait`).
    #[default]
    Block,
    /// Busy-poll the subscriber (`std::hint::spin_loop`), never sleep; the liveness and
    /// watchdog checks still run every [`WaitPolicy::liveness_period`].
    Spin,
    /// Poll with `sched_yield` between polls for [`HYBRID_SPIN`], then block.
    Hybrid,
}

/// How long a [`WaitStrategy::Hybrid`] wait polls before it blocks: a few blocking hops' worth
/// (a hop's wake-up costs ≈ 15 µs here), so a message that comes within a hop or two is caught
/// awake and a long wait costs little more than blocking.
pub const HYBRID_SPIN: Duration = Duration::from_micros(50);

impl WaitStrategy {
    /// Every strategy, in the order of `--wait`'s documentation.
    pub const ALL: [WaitStrategy; 3] = [
        WaitStrategy::Block,
        WaitStrategy::Spin,
        WaitStrategy::Hybrid,
    ];

    /// `block`, `spin` or `hybrid`.
    pub fn name(self) -> &'static str {
        match self {
            WaitStrategy::Block => "block",
            WaitStrategy::Spin => "spin",
            WaitStrategy::Hybrid => "hybrid",
        }
    }

    /// Parses a [`WaitStrategy::name`].
    ///
    /// # Errors
    /// A text naming the accepted values.
    pub fn parse(text: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == text)
            .ok_or_else(|| format!("wait strategy `{text}`: expected block, spin or hybrid"))
    }

    /// The strategy [`WAIT_ENV`] names (unset or empty: [`WaitStrategy::Block`]).
    ///
    /// # Errors
    /// [`BusError::InvalidWaitStrategy`] for any other value.
    pub fn from_env() -> Result<Self, BusError> {
        match std::env::var(WAIT_ENV) {
            Ok(v) if !v.is_empty() => {
                Self::parse(&v).map_err(|_| BusError::InvalidWaitStrategy { value: v })
            }
            _ => Ok(Self::default()),
        }
    }
}

/// Gives this thread's core to any other runnable thread (`sched_yield`; returns at once when
/// none is).
fn yield_core() {
    // SAFETY: `sched_yield` takes no argument and only asks the scheduler to run another thread.
    unsafe {
        libc::sched_yield();
    }
}

/// The strategy of this process: [`WaitStrategy::from_env`] on first use (an invalid value is
/// refused by [`BusNode::new`] before any wait).
fn process_wait_strategy() -> WaitStrategy {
    static STRATEGY: std::sync::OnceLock<WaitStrategy> = std::sync::OnceLock::new();
    *STRATEGY.get_or_init(|| WaitStrategy::from_env().unwrap_or_default())
}

/// How long and how a subscriber waits for a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WaitPolicy {
    /// Watchdog: give up after this wall time without the step's message.
    pub timeout: Duration,
    /// Period of the dead-node check while no message arrives.
    pub liveness_period: Duration,
}

impl Default for WaitPolicy {
    /// 5 s watchdog (far above a healthy step, which takes tens of µs; long enough for a process to
    /// start and join), 100 ms liveness period (a `kill -9` is reported within ≈ 0.1–0.2 s).
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(5),
            liveness_period: Duration::from_millis(100),
        }
    }
}

/// One process's membership in a run: an iceoryx2 node with a unique name.
pub struct BusNode {
    node: Node<ipc::Service>,
    run: RunConfig,
    name: String,
}

impl fmt::Debug for BusNode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BusNode")
            .field("run_id", &self.run.run_id)
            .field("name", &self.name)
            .finish()
    }
}

impl BusNode {
    /// Joins run `run` as node `name`. Refuses a name an alive node of the run already has.
    pub fn new(run: &RunConfig, name: &str) -> Result<Self, BusError> {
        // A mistyped ADCS_BUS_WAIT fails the node at start, not silently at its first wait.
        WaitStrategy::from_env()?;
        if name.is_empty() {
            return Err(BusError::InvalidNodeName {
                name: name.to_owned(),
                detail: "empty".to_owned(),
            });
        }
        // The per-user directory is created private before iceoryx2 creates the run's root in it.
        if let Some(parent) = run.root_path.parent()
            && parent == default_root_dir()
        {
            ensure_private_dir(parent)?;
        }
        let cfg = run.iceoryx_config()?;
        let node_name = NodeName::new(name).map_err(|e| BusError::InvalidNodeName {
            name: name.to_owned(),
            detail: format!("{e:?}"),
        })?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(|e| ice_err("NodeBuilder::create", name, e))?;
        // iceoryx2 installs its SIGINT/SIGTERM handlers lazily, on the first termination check:
        // install them now, so a signal that arrives before the first wait is not fatal.
        node.wait(Duration::ZERO)
            .map_err(|_| BusError::Terminated)?;
        let own_id = node.id().value();
        // Check after creating, so of two racing processes at least the later one sees the other.
        let peers = node_states(&cfg)?;
        if let Some(other) = peers
            .iter()
            .find(|p| p.name == name && p.id != own_id && p.state == PeerState::Alive)
        {
            return Err(BusError::DuplicateNodeName {
                name: name.to_owned(),
                pid: other.pid,
                run_id: run.run_id.clone(),
            });
        }
        Ok(Self {
            node,
            run: run.clone(),
            name: name.to_owned(),
        })
    }

    /// This node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The run.
    pub fn run(&self) -> &RunConfig {
        &self.run
    }

    /// Every node of the run, sorted by name then id.
    pub fn peers(&self) -> Result<Vec<PeerInfo>, BusError> {
        node_states(self.node.config())
    }

    /// The state of the node named `name` (Alive wins over Dead when both exist, e.g. a restarted
    /// wheel whose predecessor is not yet cleaned up).
    pub fn peer_state(&self, name: &str) -> Result<PeerState, BusError> {
        Ok(self
            .peers()?
            .iter()
            .filter(|p| p.name == name)
            .map(|p| p.state)
            .min()
            .unwrap_or(PeerState::Absent))
    }

    /// Succeeds when every node of `expected` is alive; otherwise names the others and their state.
    pub fn check_peers(&self, expected: &[&str]) -> Result<(), BusError> {
        let peers = self.peers()?;
        let mut missing: Vec<(String, PeerState)> = expected
            .iter()
            .filter_map(|&name| {
                let state = peers
                    .iter()
                    .filter(|p| p.name == name)
                    .map(|p| p.state)
                    .min()
                    .unwrap_or(PeerState::Absent);
                (state != PeerState::Alive).then(|| (name.to_owned(), state))
            })
            .collect();
        missing.sort();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(BusError::PeersMissing { missing })
        }
    }

    /// Names of the dead nodes of the run, sorted, then removes their resources (so their ports
    /// vanish from every service). Returns the names found dead.
    pub fn reap_dead_nodes(&self) -> Result<Vec<String>, BusError> {
        let dead: Vec<String> = self
            .peers()?
            .into_iter()
            .filter(|p| p.state == PeerState::Dead)
            .map(|p| p.name)
            .collect();
        if !dead.is_empty() {
            self.node.try_cleanup_dead_nodes();
        }
        Ok(dead)
    }

    /// `Err(Terminated)` once SIGINT or SIGTERM was received by this process.
    pub fn check_termination(&self) -> Result<(), BusError> {
        self.node
            .wait(Duration::ZERO)
            .map_err(|_| BusError::Terminated)
    }

    fn open_pubsub<T: BusMessage + ZeroCopySend>(
        &self,
        spec: &ServiceSpec,
        name: &str,
    ) -> Result<PubSubFactory<T>, BusError> {
        let sname = ServiceName::new(name).map_err(|e| ice_err("ServiceName::new", name, e))?;
        let key: AttributeKey = LAYOUT_HASH_KEY
            .try_into()
            .map_err(|e| ice_err("AttributeKey", name, e))?;
        let value: AttributeValue = format!("{:016x}", T::LAYOUT_HASH)
            .as_str()
            .try_into()
            .map_err(|e| ice_err("AttributeValue", name, e))?;
        let verifier = AttributeVerifier::new()
            .require(&key, &value)
            .map_err(|e| ice_err("AttributeVerifier::require", name, e))?;
        let l = spec.limits;
        let result = self
            .node
            .service_builder(&sname)
            .publish_subscribe::<T>()
            .max_publishers(l.max_publishers)
            .max_subscribers(l.max_subscribers)
            .max_nodes(l.max_nodes)
            .history_size(l.history_size)
            .subscriber_max_buffer_size(l.subscriber_buffer_size)
            .subscriber_max_borrowed_samples(SUBSCRIBER_MAX_BORROWED_SAMPLES)
            .enable_safe_overflow(l.safe_overflow)
            .open_or_create_with_attributes(&verifier);
        match result {
            Ok(f) => Ok(f),
            Err(e) => Err(self.explain_open_error(&sname, name, T::TYPE_NAME, T::LAYOUT_HASH, e)),
        }
    }

    fn explain_open_error(
        &self,
        sname: &ServiceName,
        name: &str,
        type_name: &'static str,
        expected: u64,
        e: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError,
    ) -> BusError {
        use iceoryx2::service::builder::publish_subscribe::{
            PublishSubscribeOpenError as O, PublishSubscribeOpenOrCreateError as E,
        };
        match e {
            E::PublishSubscribeOpenError(O::IncompatibleAttributes) => {
                let found = self
                    .service_layout_attribute(sname)
                    .unwrap_or_else(|| "none".to_owned());
                BusError::LayoutMismatch {
                    service: name.to_owned(),
                    type_name,
                    expected,
                    found,
                }
            }
            E::PublishSubscribeOpenError(O::IncompatibleTypes) => BusError::IncompatibleType {
                service: name.to_owned(),
                type_name,
                detail: format!("{e:?}"),
            },
            other => ice_err("publish_subscribe open_or_create", name, other),
        }
    }

    /// The layout-hash attribute of an existing pub/sub service, for error messages.
    fn service_layout_attribute(&self, sname: &ServiceName) -> Option<String> {
        let details = <ipc::Service as IoxService>::details(
            sname,
            self.node.config(),
            MessagingPattern::PublishSubscribe,
        )
        .ok()??;
        let attrs = details.static_details.attributes();
        let mut values = Vec::new();
        for a in attrs.iter() {
            if a.key() == LAYOUT_HASH_KEY {
                values.push(a.value().to_string());
            }
        }
        (!values.is_empty()).then(|| values.join(","))
    }

    fn open_event(&self, spec: &ServiceSpec, name: &str) -> Result<EventFactory, BusError> {
        let sname = ServiceName::new(name).map_err(|e| ice_err("ServiceName::new", name, e))?;
        let l = spec.limits;
        self.node
            .service_builder(&sname)
            .event()
            .max_notifiers(l.max_notifiers)
            .max_listeners(l.max_listeners)
            .max_nodes(l.max_nodes)
            .event_id_max_value(EVENT_ID_MAX)
            .open_or_create()
            .map_err(|e| ice_err("event open_or_create", name, e))
    }

    /// A publisher of `T` on `service` (per-wheel services need `wheel_id`). Fails with
    /// [`BusError::LayoutMismatch`] when the service exists with another layout of the same type
    /// name and size, and with [`BusError::IncompatibleType`] when its type differs.
    pub fn publisher<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
        wheel_id: Option<u32>,
    ) -> Result<Publisher<T>, BusError> {
        let spec = checked_spec::<T>(service)?;
        let name = service_name(service, wheel_id)?;
        self.publisher_on(spec, name)
    }

    /// A publisher on the monitor tap of `service` ([`adcs_messages::TAPS`]): its sends never
    /// wait for a subscriber (safe overflow) and it has no start-up barrier.
    pub fn tap_publisher<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
    ) -> Result<Publisher<T>, BusError> {
        let spec = checked_tap_spec::<T>(service)?;
        self.publisher_on(spec, spec.name_pattern.to_owned())
    }

    /// A subscriber on the monitor tap of `service`, polled (no listener): what a monitor of a
    /// live run reads. It may miss samples (the tap overflows safely); it never slows the run.
    pub fn tap_subscriber<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
    ) -> Result<Subscriber<'_, T>, BusError> {
        let spec = checked_tap_spec::<T>(service)?;
        self.subscriber_on(spec, spec.name_pattern.to_owned(), false)
    }

    fn publisher_on<T: BusMessage + ZeroCopySend>(
        &self,
        spec: &ServiceSpec,
        name: String,
    ) -> Result<Publisher<T>, BusError> {
        let factory = self.open_pubsub::<T>(spec, &name)?;
        let events = self.open_event(spec, &name)?;
        let port_name =
            PortName::new(&self.name).map_err(|e| ice_err("PortName::new", &name, e))?;
        let stall = Arc::new(Mutex::new(StallState::default()));
        let handler = backpressure_handler(
            self.node.config().clone(),
            self.run.watchdog,
            Arc::clone(&stall),
        );
        let publisher = factory
            .publisher_builder()
            .name(&port_name)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(handler)
            .create()
            .map_err(|e| ice_err("publisher create", &name, e))?;
        let notifier = events
            .notifier_builder()
            .name(&port_name)
            .create()
            .map_err(|e| ice_err("notifier create", &name, e))?;
        Ok(Publisher {
            publisher,
            notifier,
            factory,
            _events: events,
            name,
            stall,
        })
    }

    /// A subscriber of `T` on `service` (per-wheel services need `wheel_id`); same checks as
    /// [`BusNode::publisher`].
    pub fn subscriber<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
        wheel_id: Option<u32>,
    ) -> Result<Subscriber<'_, T>, BusError> {
        self.subscriber_with(service, wheel_id, true)
    }

    /// A subscriber without a listener: it is never woken, so publishers do not pay a
    /// notification for it, and it is read with [`Subscriber::receive`] once a causally later
    /// message has arrived on another service (every sample sent before that message is then in
    /// its queue). [`Subscriber::wait_for_step`] still works on it, by polling every
    /// [`POLLED_WAIT_PERIOD`]. Used by a wheel with the `registry` law to read the other wheels'
    /// status without waking on each of them.
    pub fn polled_subscriber<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
        wheel_id: Option<u32>,
    ) -> Result<Subscriber<'_, T>, BusError> {
        self.subscriber_with(service, wheel_id, false)
    }

    fn subscriber_with<T: BusMessage + ZeroCopySend>(
        &self,
        service: Service,
        wheel_id: Option<u32>,
        woken: bool,
    ) -> Result<Subscriber<'_, T>, BusError> {
        let spec = checked_spec::<T>(service)?;
        let name = service_name(service, wheel_id)?;
        self.subscriber_on(spec, name, woken)
    }

    fn subscriber_on<T: BusMessage + ZeroCopySend>(
        &self,
        spec: &ServiceSpec,
        name: String,
        woken: bool,
    ) -> Result<Subscriber<'_, T>, BusError> {
        let factory = self.open_pubsub::<T>(spec, &name)?;
        let events = self.open_event(spec, &name)?;
        let port_name =
            PortName::new(&self.name).map_err(|e| ice_err("PortName::new", &name, e))?;
        let subscriber = factory
            .subscriber_builder()
            .name(&port_name)
            .buffer_size(spec.limits.subscriber_buffer_size)
            .create()
            .map_err(|e| ice_err("subscriber create", &name, e))?;
        let listener = if woken {
            Some(
                events
                    .listener_builder()
                    .name(&port_name)
                    .create()
                    .map_err(|e| ice_err("listener create", &name, e))?,
            )
        } else {
            None
        };
        Ok(Subscriber {
            bus: self,
            subscriber,
            listener,
            factory,
            _events: events,
            name,
            pending: VecDeque::new(),
            seen_publisher: false,
            _t: PhantomData,
        })
    }
}

/// The table row of `service`, checked against `T`.
fn checked_spec<T: BusMessage>(service: Service) -> Result<&'static ServiceSpec, BusError> {
    let spec = spec_of(service);
    if spec.type_name != T::TYPE_NAME {
        return Err(BusError::IncompatibleType {
            service: spec.name_pattern.to_owned(),
            type_name: T::TYPE_NAME,
            detail: format!(
                "the service table carries {} on this service",
                spec.type_name
            ),
        });
    }
    Ok(spec)
}

/// The tap row of `service`, checked to carry `T`.
fn checked_tap_spec<T: BusMessage>(service: Service) -> Result<&'static ServiceSpec, BusError> {
    let spec = adcs_messages::tap_spec(service).ok_or_else(|| BusError::IncompatibleType {
        service: spec_of(service).name_pattern.to_owned(),
        type_name: T::TYPE_NAME,
        detail: "this service has no monitor tap (adcs_messages::TAPS)".to_owned(),
    })?;
    checked_spec::<T>(service)?;
    Ok(spec)
}

type PubSubFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// What a publisher's back-pressure handler saw of the last full subscriber buffer.
#[derive(Debug, Default)]
struct StallState {
    /// Port id of the subscriber whose full buffer made the last send give up.
    gave_up_on: Option<u128>,
    /// Time waited when giving up.
    waited: Duration,
    /// Elapsed time of the current retry at the last dead-node check.
    last_check: Duration,
}

/// The back-pressure handler of every publisher: retry while the subscriber is alive, up to
/// `watchdog`; every [`SEND_LIVENESS_PERIOD`] of retrying, remove the run's dead nodes (a dead
/// subscriber's connection then closes and iceoryx2 stops retrying on it).
fn backpressure_handler(
    cfg: Config,
    watchdog: Duration,
    stall: Arc<Mutex<StallState>>,
) -> impl Fn(&BackpressureInfo) -> BackpressureAction + Send + 'static {
    move |info: &BackpressureInfo| {
        let Ok(mut state) = stall.lock() else {
            return BackpressureAction::DiscardDataAndFail;
        };
        if info.retries == 0 {
            state.last_check = Duration::ZERO;
        }
        if info.elapsed_time >= watchdog {
            state.gave_up_on = Some(info.receiver_port_id);
            state.waited = info.elapsed_time;
            return BackpressureAction::DiscardDataAndFail;
        }
        if info.elapsed_time >= state.last_check + SEND_LIVENESS_PERIOD {
            state.last_check = info.elapsed_time;
            remove_dead_nodes(&cfg);
        }
        BackpressureAction::Retry
    }
}

/// Removes the resources of every dead node of the run (best effort).
fn remove_dead_nodes(cfg: &Config) {
    let _ = Node::<ipc::Service>::list(cfg, |state| {
        if let NodeState::Dead(view) = state {
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
}

/// Publishes `T` on one service and wakes its subscribers.
pub struct Publisher<T: BusMessage + ZeroCopySend> {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    factory: PubSubFactory<T>,
    _events: EventFactory,
    name: String,
    stall: Arc<Mutex<StallState>>,
}

impl<T: BusMessage + ZeroCopySend> fmt::Debug for Publisher<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Publisher")
            .field("service", &self.name)
            .field("type", &T::TYPE_NAME)
            .finish()
    }
}

impl<T: BusMessage + ZeroCopySend> Publisher<T> {
    /// Copies `msg` into shared memory, delivers it to every subscriber (waiting for a full one
    /// while it is alive, up to the run's watchdog) and then notifies the event service. Fails
    /// with [`BusError::ConsumerStalled`] naming the subscriber that stalled past the watchdog.
    pub fn send(&self, msg: &T) -> Result<(), BusError> {
        let send_err = |detail: String| BusError::Send {
            service: self.name.clone(),
            step: msg.step(),
            detail,
        };
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| send_err(format!("loan: {e:?}")))?;
        if let Err(e) = sample.write_payload(*msg).send() {
            let stalled = self
                .stall
                .lock()
                .ok()
                .and_then(|mut s| s.gave_up_on.take().map(|port| (port, s.waited)));
            return Err(match stalled {
                Some((port, waited)) => BusError::ConsumerStalled {
                    consumer: self.subscriber_name(port).unwrap_or_else(|| "?".to_owned()),
                    service: self.name.clone(),
                    step: msg.step(),
                    waited_ms: waited.as_millis(),
                },
                None => send_err(format!("send: {e:?}")),
            });
        }
        let id = EventId::new((msg.step() % (EVENT_ID_MAX as u64 + 1)) as usize);
        self.notifier
            .notify_with_custom_event_id(id)
            .map_err(|e| send_err(format!("notify: {e:?}")))?;
        Ok(())
    }

    /// The service name.
    pub fn service(&self) -> &str {
        &self.name
    }

    /// The port name (= node name) of the subscriber with unique port id `port`.
    fn subscriber_name(&self, port: u128) -> Option<String> {
        let mut found = None;
        self.factory.dynamic_config().list_subscribers(|d| {
            if d.subscriber_id.value() == port {
                found = Some(d.subscriber_name.as_str().to_owned());
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        });
        found
    }

    /// Subscribers currently registered on the service.
    pub fn subscriber_count(&self) -> usize {
        self.factory.dynamic_config().number_of_subscribers()
    }

    /// Start-up barrier: waits until at least `n` subscribers are registered (samples sent before a
    /// subscriber exists never reach it, as the services keep no history). Polls every millisecond;
    /// fails with [`BusError::Timeout`] (step 0) after `policy.timeout`.
    pub fn wait_for_subscribers(&self, n: usize, policy: &WaitPolicy) -> Result<(), BusError> {
        let start = Instant::now();
        loop {
            let count = self.subscriber_count();
            if count >= n {
                return Ok(());
            }
            let waited = start.elapsed();
            if waited >= policy.timeout {
                return Err(BusError::Timeout {
                    service: self.name.clone(),
                    step: 0,
                    waited_ms: waited.as_millis(),
                    publishers: 1,
                    dead_nodes: Vec::new(),
                });
            }
            // A run stopped during start-up (a node died, Ctrl-C) ends here, not after the
            // launcher's grace period.
            if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
                return Err(BusError::Terminated);
            }
            std::thread::sleep(STARTUP_POLL);
        }
    }
}

/// Poll period of the start-up barriers (start-up only; steps are event driven).
const STARTUP_POLL: Duration = Duration::from_millis(1);

/// Poll period of [`Subscriber::wait_for_step`] on a [`BusNode::polled_subscriber`].
pub const POLLED_WAIT_PERIOD: Duration = Duration::from_micros(200);

/// Receives `T` from one service, matched by step.
pub struct Subscriber<'n, T: BusMessage + ZeroCopySend> {
    bus: &'n BusNode,
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>,
    /// `None` for a [`BusNode::polled_subscriber`].
    listener: Option<iceoryx2::port::listener::Listener<ipc::Service>>,
    factory: PubSubFactory<T>,
    _events: EventFactory,
    name: String,
    /// Received messages not yet handed out (a later step arrived while draining).
    pending: VecDeque<T>,
    seen_publisher: bool,
    _t: PhantomData<T>,
}

impl<T: BusMessage + ZeroCopySend> fmt::Debug for Subscriber<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Subscriber")
            .field("service", &self.name)
            .field("type", &T::TYPE_NAME)
            .field("pending", &self.pending.len())
            .finish()
    }
}

impl<T: BusMessage + ZeroCopySend> Subscriber<'_, T> {
    /// The next received message, in arrival order, without waiting (`None` when there is none).
    pub fn receive(&mut self) -> Result<Option<T>, BusError> {
        if let Some(m) = self.pending.pop_front() {
            return Ok(Some(m));
        }
        self.receive_raw()
    }

    fn receive_raw(&self) -> Result<Option<T>, BusError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(ice_err("Subscriber::receive", &self.name, e)),
        }
    }

    /// Drains every available message into `pending`.
    fn drain(&mut self) -> Result<(), BusError> {
        while let Some(m) = self.receive_raw()? {
            self.pending.push_back(m);
        }
        Ok(())
    }

    /// Takes the message of `step` from `pending`: `Ok(Some)` when found, `Ok(None)` when not yet
    /// there, `Err(StepSkipped)` when a later step is first.
    fn take_step(&mut self, step: u64) -> Result<Option<T>, BusError> {
        while let Some(front) = self.pending.front() {
            let s = front.step();
            if s < step {
                // A step already consumed (or a stale sample of an earlier run phase).
                self.pending.pop_front();
            } else if s == step {
                return Ok(self.pending.pop_front());
            } else {
                return Err(BusError::StepSkipped {
                    service: self.name.clone(),
                    expected: step,
                    received: s,
                });
            }
        }
        Ok(None)
    }

    /// Blocks until the message of `step` arrives and returns it. Discards older steps, fails with
    /// [`BusError::StepSkipped`] if a later step comes first, [`BusError::PeerLost`] if the
    /// service's publisher dies, [`BusError::Timeout`] after `policy.timeout`, and
    /// [`BusError::Terminated`] on SIGINT/SIGTERM.
    pub fn wait_for_step(&mut self, step: u64, policy: &WaitPolicy) -> Result<T, BusError> {
        self.wait_until(step, policy, Self::take_step)
    }

    /// Blocks until a message of `step` or later has arrived, without taking it (a later
    /// [`Subscriber::wait_for_step`] or [`Subscriber::receive`] returns it). Lets a node wake on
    /// its causally last input only: once that input of step k is in, every input sent before
    /// it is already queued on the other (polled) subscribers. Fails as
    /// [`Subscriber::wait_for_step`] does, except that a later step is not an error.
    pub fn wait_for_arrival(&mut self, step: u64, policy: &WaitPolicy) -> Result<(), BusError> {
        self.wait_until(step, policy, |me: &mut Self, step| {
            Ok(me.pending.iter().any(|m| m.step() >= step).then_some(()))
        })
    }

    /// The wait loop of [`Self::wait_for_step`] and [`Self::wait_for_arrival`]: drains, asks
    /// `ready`, sleeps on the listener (or polls), checks liveness and the timeout.
    fn wait_until<R>(
        &mut self,
        step: u64,
        policy: &WaitPolicy,
        ready: impl Fn(&mut Self, u64) -> Result<Option<R>, BusError>,
    ) -> Result<R, BusError> {
        // Already received (by an earlier drain, e.g. `wait_for_arrival` then `wait_for_step`):
        // no system call. The wake-ups it caused are drained by the next wait that does sleep.
        if let Some(m) = ready(self, step)? {
            return Ok(m);
        }
        let start = Instant::now();
        let mut next_liveness = start + policy.liveness_period;
        let mut dead_seen: Vec<String> = Vec::new();
        let mut woke = false;
        let mut spun = false;
        loop {
            // Drain wake-ups first, then samples: a sample published before its notification is
            // then always seen after the wake-up it caused.
            // (Once per wait: after a `timed_wait` the wake-ups it returned are consumed.)
            if let Some(listener) = self.listener.as_ref().filter(|_| !woke) {
                listener
                    .try_wait(|_| {})
                    .map_err(|e| ice_err("Listener::try_wait", &self.name, e))?;
            }
            self.drain()?;
            if let Some(m) = ready(self, step)? {
                return Ok(m);
            }
            let publishers = self.factory.dynamic_config().number_of_publishers();
            self.seen_publisher |= publishers > 0;

            let now = Instant::now();
            if now >= next_liveness {
                next_liveness = now + policy.liveness_period;
                self.bus.check_termination()?;
                for name in self.bus.reap_dead_nodes()? {
                    if !dead_seen.contains(&name) {
                        dead_seen.push(name);
                    }
                }
                // Ports of cleaned-up nodes vanish from the dynamic config.
                let publishers = self.factory.dynamic_config().number_of_publishers();
                if self.seen_publisher && publishers == 0 {
                    // The publisher may have sent the step just before dying.
                    self.drain()?;
                    if let Some(m) = ready(self, step)? {
                        return Ok(m);
                    }
                    dead_seen.sort();
                    return Err(BusError::PeerLost {
                        service: self.name.clone(),
                        step,
                        dead_nodes: dead_seen,
                    });
                }
            }
            let waited = now.duration_since(start);
            if waited >= policy.timeout {
                dead_seen.sort();
                return Err(BusError::Timeout {
                    service: self.name.clone(),
                    step,
                    waited_ms: waited.as_millis(),
                    publishers: self.factory.dynamic_config().number_of_publishers(),
                    dead_nodes: dead_seen,
                });
            }
            let slice = (start + policy.timeout)
                .min(next_liveness)
                .saturating_duration_since(now);
            match process_wait_strategy() {
                WaitStrategy::Block => {}
                // Poll until the next liveness check; the loop's head then checks liveness.
                WaitStrategy::Spin => {
                    if let Some(m) =
                        self.poll_until(step, now + slice, &ready, std::hint::spin_loop)?
                    {
                        return Ok(m);
                    }
                    continue;
                }
                // Poll once per wait, yielding the core between polls, then block.
                WaitStrategy::Hybrid if !spun => {
                    spun = true;
                    let until = now + HYBRID_SPIN.min(slice);
                    if let Some(m) = self.poll_until(step, until, &ready, yield_core)? {
                        return Ok(m);
                    }
                    continue;
                }
                WaitStrategy::Hybrid => {}
            }
            let Some(listener) = &self.listener else {
                std::thread::sleep(slice.min(POLLED_WAIT_PERIOD));
                continue;
            };
            match listener.timed_wait(|_| {}, slice) {
                Ok(_) => woke = true,
                Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                    // SIGINT/SIGTERM interrupts the wait; check_termination decides.
                    self.bus.check_termination()?;
                }
                Err(e) => return Err(ice_err("Listener::timed_wait", &self.name, e)),
            }
        }
    }

    /// Polls the subscriber (no system call: shared memory) until `ready` holds or `until`,
    /// calling `between` after each unsuccessful poll. The listener's wake-ups of messages found
    /// this way stay queued; the next wait that sleeps drains them first (as after any wait
    /// that found its message already received).
    fn poll_until<R>(
        &mut self,
        step: u64,
        until: Instant,
        ready: &impl Fn(&mut Self, u64) -> Result<Option<R>, BusError>,
        between: impl Fn(),
    ) -> Result<Option<R>, BusError> {
        loop {
            self.drain()?;
            if let Some(m) = ready(self, step)? {
                return Ok(Some(m));
            }
            if Instant::now() >= until {
                return Ok(None);
            }
            between();
        }
    }

    /// Publishers currently connected to the service.
    pub fn publisher_count(&self) -> usize {
        self.factory.dynamic_config().number_of_publishers()
    }

    /// Start-up barrier: waits until at least `n` publishers are registered; fails with
    /// [`BusError::Timeout`] (step 0) after `policy.timeout`.
    pub fn wait_for_publishers(&self, n: usize, policy: &WaitPolicy) -> Result<(), BusError> {
        let start = Instant::now();
        loop {
            let count = self.publisher_count();
            if count >= n {
                return Ok(());
            }
            let waited = start.elapsed();
            if waited >= policy.timeout {
                return Err(BusError::Timeout {
                    service: self.name.clone(),
                    step: 0,
                    waited_ms: waited.as_millis(),
                    publishers: count,
                    dead_nodes: Vec::new(),
                });
            }
            self.bus.check_termination()?;
            std::thread::sleep(STARTUP_POLL);
        }
    }

    /// The service name.
    pub fn service(&self) -> &str {
        &self.name
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--wait` and `ADCS_BUS_WAIT` take exactly the three names, each back to itself; anything
    /// else is refused with the accepted values named, and blocking is the default.
    #[test]
    fn wait_strategies_parse_by_name_and_refuse_anything_else() {
        for s in WaitStrategy::ALL {
            assert_eq!(WaitStrategy::parse(s.name()), Ok(s));
        }
        assert_eq!(WaitStrategy::default(), WaitStrategy::Block);
        for bad in ["", "Block", "busy", "spin "] {
            let e = WaitStrategy::parse(bad).unwrap_err();
            assert!(e.contains("expected block, spin or hybrid"), "{e}");
        }
        let e = BusError::InvalidWaitStrategy {
            value: "busy".into(),
        }
        .to_string();
        assert!(e.contains("ADCS_BUS_WAIT") && e.contains("\"busy\""), "{e}");
    }
}
