//! Shared glue of the node processes of `adcs run --transport ipc`: command-line arguments,
//! node names, the expected subscribers of every service (start-up barriers), step-matched reads
//! that need more than [`Subscriber::wait_for_step`], and the exit-code convention.
//!
//! # Lockstep over iceoryx2
//! Every process runs the role of `adcs_runtime::roles` that the in-process engine calls, in the
//! engine's causal order (see `adcs_runtime::engine`), with each input matched by step number.
//! What each process reads (and at which step), which input wakes it and what it publishes is
//! the node contract, `adcs_messages::contract::NODES`: a process opens its inputs with
//! [`input`] (woken or polled as declared; an undeclared input is refused) and its publishers
//! wait for the subscribers the contract counts ([`expected_subscribers`]). In short:
//!
//! | process | woken by (step k) | publishes, in this order |
//! |---|---|---|
//! | plant | `DipoleCommand(k−1)` | `Membership(k)` list + marker, `WheelTelemetry_l(k)`, `Truth(k)`, `SensorFrame(k)` |
//! | ads | `SensorFrame(k)` | `AttitudeBus(k)` |
//! | modes | `AttitudeBus(k)` | `ModeState(k)` |
//! | wheel l | `ModeState(k)` | `WheelCommand_l(k)`, `WheelStatus(k)` |
//! | mtq | `ModeState(k)`, then every `WheelStatus(k)` | `DipoleCommand(k)` |
//! | recorder | `Membership(k)`, `DipoleCommand(k)` | `run.mcap`, the exact metrics file |
//!
//! # Wake-ups
//! A process is woken (iceoryx2 listener) only by the inputs in bold: its causally last input
//! of the step. The others are polled subscribers ([`adcs_bus::BusNode::polled_subscriber`]),
//! read once the waking input is in: by the publication order above, every message sent before
//! it is already queued (the plant sends the sensor frame last; the attitude follows the frame,
//! the modes follow the attitude; each wheel sends its status after its command and the mtq its
//! dipole after every status, so the dipole follows every message of the step). A process wakes
//! once or twice per step instead of once per input, and a publisher notifies only the
//! listeners that exist. If the order were ever broken, a polled read still returns the right
//! message, only later (it polls every [`adcs_bus::POLLED_WAIT_PERIOD`]).
//!
//! # Membership list
//! Every step the plant publishes the membership changes of the step (valid records) followed by
//! one record with `valid == 0` — the end-of-step marker ([`membership_marker`]) — so a reader
//! knows when it has the whole list ([`read_membership`]); the marker is not a change and is
//! never recorded.
//!
//! # Start-up and joins
//! Samples are not kept for late subscribers (history 0), so every process creates its
//! subscribers before its publishers, and every publisher waits, before its first sample, until
//! the subscribers of [`expected_subscribers`] are registered. A wheel added at step `k₀` is
//! started by the launcher when it reads `Membership(k₀)`; the plant holds `SensorFrame(k₀)`
//! back until the new wheel's ports (and the recorder's) exist.
//!
//! # Dead wheels
//! A wheel process that dies (killed, crashed) does not stop the run: the plant sees its command
//! service lose its publisher ([`BusError::PeerLost`]), integrates the step without that wheel's
//! command (its rotor unpowered) and records the wheel `Lost` at the next step boundary; until
//! then the mtq and the recorder, which wait on the shared status service, drop a wheel whose
//! node is gone ([`StatusCollector::collect_live`], [`wheel_gone`]). A dead wheel's command and
//! status of the step it died in may be seen by some readers and not by others. Every other
//! node's death fails the run.
//!
//! # End of run
//! The recorder may lag behind the chain; a process never leaves while samples it published may
//! still be unread: at the end every process waits for the recorder to exit
//! ([`wait_for_recorder_exit`]), a removed wheel waits until its command service has no
//! subscriber left ([`wait_unsubscribed`]).

use adcs_bus::{BusError, BusNode, Publisher, RunConfig, Subscriber, WaitPolicy, ZeroCopySend};
use adcs_fsw::node::{StepFailed, StepSource};
use adcs_fsw::wheel::RegistryEntry;
use adcs_messages::contract::{self, Deployment, NodeKind, When};
use adcs_messages::{
    AttitudeBus, BusMessage, DipoleCommand, Membership, ModeState, SensorFrame, Service, Truth,
    WheelStatus, WheelTelemetry,
};
#[cfg(feature = "scenario")]
use adcs_scenario::Scenario;
use std::collections::{BTreeMap, BTreeSet};
#[cfg(feature = "scenario")]
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Node name of the plant process.
pub const PLANT: &str = "plant";
/// Node name of the attitude determination process.
pub const ADS: &str = "ads";
/// Node name of the mode manager process.
pub const MODES: &str = "modes";
/// Node name of the magnetorquer process.
pub const MTQ: &str = "mtq";
/// Node name of the recorder process.
pub const RECORDER: &str = "recorder";
/// Node name of the launcher (`adcs run --transport ipc`).
pub const LAUNCHER: &str = "launcher";

/// Node name of the process of wheel `name`.
pub fn wheel_node_name(name: &str) -> String {
    format!("wheel-{name}")
}

/// Exit code of a node that stopped on SIGINT/SIGTERM (128 + SIGINT, the shell convention).
pub const EXIT_TERMINATED: u8 = 130;
/// Exit code of a node that failed.
pub const EXIT_FAILED: u8 = 1;

/// Waits of the lockstep with the default watchdog ([`adcs_bus::DEFAULT_WATCHDOG`]): a healthy
/// step takes well under a millisecond, the watchdog only fires when a peer hangs (a dead peer is
/// reported within about one liveness period). The nodes use [`step_policy`], which follows
/// `--watchdog-s`.
pub const STEP_POLICY: WaitPolicy = WaitPolicy {
    timeout: adcs_bus::DEFAULT_WATCHDOG,
    liveness_period: Duration::from_millis(100),
};

/// The watchdog of this process, set once by [`open`] from `--watchdog-s`.
static WATCHDOG: std::sync::OnceLock<Duration> = std::sync::OnceLock::new();

/// Waits of the lockstep: [`STEP_POLICY`] with this run's watchdog (`--watchdog-s`).
pub fn step_policy() -> WaitPolicy {
    WaitPolicy {
        timeout: WATCHDOG.get().copied().unwrap_or(STEP_POLICY.timeout),
        ..STEP_POLICY
    }
}

/// Parses a watchdog in seconds: finite, at least [`MIN_WATCHDOG_S`] and at most
/// [`MAX_WATCHDOG_S`].
///
/// # Errors
/// A text naming the flag and the accepted range.
pub fn parse_watchdog_s(text: &str) -> Result<Duration, String> {
    text.parse::<f64>()
        .ok()
        .filter(|s| s.is_finite() && (MIN_WATCHDOG_S..=MAX_WATCHDOG_S).contains(s))
        .map(Duration::from_secs_f64)
        .ok_or_else(|| {
            format!(
                "--watchdog-s is `{text}`; expected seconds from {MIN_WATCHDOG_S} to {MAX_WATCHDOG_S}"
            )
        })
}

/// Shortest accepted watchdog \[s\]: above a liveness period and a process start.
pub const MIN_WATCHDOG_S: f64 = 1.0;
/// Longest accepted watchdog \[s\] (one day).
pub const MAX_WATCHDOG_S: f64 = 86_400.0;

/// Start-up barriers: process start, a debug build's first step and a joining wheel's start.
pub const STARTUP_POLICY: WaitPolicy = WaitPolicy {
    timeout: Duration::from_secs(60),
    liveness_period: Duration::from_millis(100),
};

/// How long a finished process waits for the recorder to drain and exit.
pub const DRAIN_TIMEOUT: Duration = Duration::from_secs(120);

/// The arguments every node process takes.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Run id (the iceoryx2 namespace shared by every process of the run).
    #[arg(long = "run")]
    pub run_id: String,
    /// Watchdog \[s\]: how long a peer that is alive but silent is waited for before this node
    /// fails (default 30).
    #[arg(long = "watchdog-s", value_parser = parse_watchdog_s)]
    pub watchdog: Option<Duration>,
}

/// The arguments of a node that reads the scenario (all but the wheel).
#[cfg(feature = "scenario")]
#[derive(Debug, Clone, clap::Args)]
pub struct NodeArgs {
    /// Run id and watchdog.
    #[command(flatten)]
    pub run: RunArgs,
    /// Scenario file (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Why a node stopped.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario could not be read or is invalid.
    #[error("scenario: {0}")]
    Scenario(String),
    /// A bad argument.
    #[error("argument {arg}: {detail}")]
    Argument {
        /// The argument.
        arg: &'static str,
        /// What was wrong.
        detail: String,
    },
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// A role refused its configuration or state.
    #[cfg(feature = "scenario")]
    #[error(transparent)]
    Run(#[from] adcs_runtime::RunError),
    /// The node's configuration (`--config`) was refused.
    #[error("{0}")]
    Config(String),
    /// Writing a result failed.
    #[error("{0}")]
    Output(String),
    /// A node used the bus against its declared contract (a programming error).
    #[error("node contract: {0}")]
    Contract(String),
    /// A node refused its state at a step.
    #[error(transparent)]
    Step(#[from] StepFailed),
}

/// The run namespace of a node; sets the floating-point mode of the process (`adcs_fsw::fp`)
/// and the watchdog.
///
/// # Errors
/// An invalid run id.
pub fn open_run(args: &RunArgs) -> Result<RunConfig, NodeError> {
    // The same floating-point mode as `adcs run` in process (bit-identical transports).
    adcs_fsw::fp::flush_subnormals_to_zero();
    let mut run = RunConfig::new(&args.run_id)?;
    if let Some(w) = args.watchdog {
        run = run.with_watchdog(w);
        let _ = WATCHDOG.set(w);
    }
    Ok(run)
}

/// The run namespace and the scenario of a node ([`open_run`]).
///
/// # Errors
/// An invalid run id, or a scenario that cannot be read or parsed.
#[cfg(feature = "scenario")]
pub fn open(args: &NodeArgs) -> Result<(RunConfig, Scenario), NodeError> {
    let run = open_run(&args.run)?;
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| NodeError::Scenario(format!("{}: {e}", args.scenario.display())))?;
    let mut scenario = Scenario::parse(&args.scenario.display().to_string(), &text)
        .map_err(|e| NodeError::Scenario(e.to_string()))?;
    if let Some(seed) = args.seed {
        scenario.simulation.seed = seed;
    }
    Ok((run, scenario))
}

/// Runs a node body and maps its outcome to the exit code: 0, [`EXIT_TERMINATED`] after
/// SIGINT/SIGTERM, else [`EXIT_FAILED`] with the error on stderr prefixed by the program name.
pub fn exit_code(program: &str, outcome: Result<(), NodeError>) -> ExitCode {
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(NodeError::Bus(BusError::Terminated)) => ExitCode::from(EXIT_TERMINATED),
        Err(e) => {
            eprintln!("{program}: error: {e}");
            ExitCode::from(EXIT_FAILED)
        }
    }
}

/// Number of wheel nodes on the bus at step 0.
#[cfg(feature = "scenario")]
pub fn initial_wheels(scenario: &Scenario) -> usize {
    scenario.devices.wheels.len()
}

/// Subscribers a publisher of `service` waits for before its first sample: the readers the node
/// contract declares ([`adcs_messages::contract::startup_subscribers`]; the launcher is one of
/// them for `Membership`; every per-wheel service also has the recorder).
#[cfg(feature = "scenario")]
pub fn expected_subscribers(service: Service, scenario: &Scenario) -> usize {
    contract::startup_subscribers(service, &scenario.deployment())
}

/// The subscriber of input `service` of a node of `kind`: woken or polled as the node contract
/// says ([`adcs_messages::contract::Input::wakes`]).
///
/// # Errors
/// The contract does not list this input for `kind` (a node reading what it has not declared),
/// or the bus refuses the port.
pub fn input<T: BusMessage + ZeroCopySend>(
    node: &BusNode,
    kind: NodeKind,
    service: Service,
    wheel_id: Option<u32>,
) -> Result<Subscriber<'_, T>, NodeError> {
    let Some(declared) = contract::spec(kind).input(service) else {
        return Err(NodeError::Contract(format!(
            "{kind:?} reads {service:?}, which its node contract does not declare"
        )));
    };
    Ok(if declared.wakes {
        node.subscriber::<T>(service, wheel_id)?
    } else {
        node.polled_subscriber::<T>(service, wheel_id)?
    })
}

/// The step inputs of a node process on the bus: the [`StepSource`] its
/// [`Node::step_from`](adcs_fsw::node::Node::step_from) reads, so the process reads exactly what
/// the node contract declares, as the in-process engine and replay do.
///
/// [`BusSource::open`] creates a subscriber (woken or polled, through [`input`]) for each input
/// of the node's contract whose condition holds; [`BusSource::wake`] waits for the node's
/// waking input of a step; each read then waits for the sample of its step. The wheel statuses
/// are not read here: what a node waits for (the mtq: the live wheels, dropping dead ones; a
/// `registry` wheel: every status of the previous step) is the node's own bookkeeping, which
/// fills [`BusSource::statuses`] or [`BusSource::registry`] before its step. The membership list is
/// the node's lifecycle, read by its loop.
pub struct BusSource<'n> {
    kind: NodeKind,
    wake: Option<Service>,
    sensors: Option<Subscriber<'n, SensorFrame>>,
    truth: Option<Subscriber<'n, Truth>>,
    attitude: Option<Subscriber<'n, AttitudeBus>>,
    modes: Option<Subscriber<'n, ModeState>>,
    dipole: Option<Subscriber<'n, DipoleCommand>>,
    telemetry: Option<Subscriber<'n, WheelTelemetry>>,
    /// This step's `WheelStatus` of the wheels the node waits for, id order (set by the node).
    pub statuses: Vec<WheelStatus>,
    /// This step's registry (set by a `registry` wheel).
    pub registry: Vec<RegistryEntry>,
}

impl<'n> BusSource<'n> {
    /// Opens the subscribers of the contract's inputs of `kind` (but the membership list and the
    /// wheel statuses, see [`BusSource`]) whose condition `reads` accepts; `wheel_id` is the
    /// wheel of a per-wheel input.
    ///
    /// # Errors
    /// As [`input`].
    pub fn open(
        node: &'n BusNode,
        kind: NodeKind,
        wheel_id: Option<u32>,
        reads: impl Fn(When) -> bool,
    ) -> Result<Self, NodeError> {
        let spec = contract::spec(kind);
        let mut source = Self {
            kind,
            wake: spec.inputs.first().filter(|i| i.wakes).map(|i| i.service),
            sensors: None,
            truth: None,
            attitude: None,
            modes: None,
            dipole: None,
            telemetry: None,
            statuses: Vec::new(),
            registry: Vec::new(),
        };
        for i in spec.inputs.iter().filter(|i| reads(i.when)) {
            match i.service {
                Service::Sensors => source.sensors = Some(input(node, kind, i.service, None)?),
                Service::Truth => source.truth = Some(input(node, kind, i.service, None)?),
                Service::Attitude => source.attitude = Some(input(node, kind, i.service, None)?),
                Service::Modes => source.modes = Some(input(node, kind, i.service, None)?),
                Service::Dipole => source.dipole = Some(input(node, kind, i.service, None)?),
                Service::WheelTelemetry => {
                    source.telemetry = Some(input(node, kind, i.service, wheel_id)?);
                }
                _ => {}
            }
        }
        Ok(source)
    }

    /// Waits until the node's waking input (the first of its contract) of step `k` has arrived:
    /// every other input of the step is then queued (see "Wake-ups").
    ///
    /// # Errors
    /// As [`Subscriber::wait_for_arrival`].
    pub fn wake(&mut self, k: u64) -> Result<(), NodeError> {
        let policy = step_policy();
        match self.wake {
            Some(Service::Sensors) => arrival(&mut self.sensors, k, &policy),
            Some(Service::Attitude) => arrival(&mut self.attitude, k, &policy),
            Some(Service::Modes) => arrival(&mut self.modes, k, &policy),
            _ => Ok(()),
        }
    }
}

/// A node read an input it did not open (a programming error: see [`BusSource::open`]).
fn undeclared(kind: NodeKind, service: Service) -> NodeError {
    NodeError::Contract(format!(
        "{kind:?} reads {service:?}, which it did not open (undeclared, or its condition does not \
         hold)"
    ))
}

fn arrival<T: BusMessage + ZeroCopySend>(
    sub: &mut Option<Subscriber<'_, T>>,
    k: u64,
    policy: &WaitPolicy,
) -> Result<(), NodeError> {
    match sub {
        Some(s) => Ok(s.wait_for_arrival(k, policy)?),
        None => Ok(()),
    }
}

/// The sample of `step` on `sub`, or the contract error `undeclared`.
fn read<T: BusMessage + ZeroCopySend>(
    sub: &mut Option<Subscriber<'_, T>>,
    step: u64,
    undeclared: impl FnOnce() -> NodeError,
) -> Result<T, NodeError> {
    match sub {
        Some(s) => Ok(s.wait_for_step(step, &step_policy())?),
        None => Err(undeclared()),
    }
}

impl StepSource for BusSource<'_> {
    type Error = NodeError;

    fn sensors(&mut self, step: u64) -> Result<SensorFrame, NodeError> {
        let kind = self.kind;
        read(&mut self.sensors, step, || {
            undeclared(kind, Service::Sensors)
        })
    }

    fn truth(&mut self, step: u64) -> Result<Truth, NodeError> {
        let kind = self.kind;
        read(&mut self.truth, step, || undeclared(kind, Service::Truth))
    }

    fn attitude(&mut self, step: u64) -> Result<AttitudeBus, NodeError> {
        let kind = self.kind;
        read(&mut self.attitude, step, || {
            undeclared(kind, Service::Attitude)
        })
    }

    fn modes(&mut self, step: u64) -> Result<ModeState, NodeError> {
        let kind = self.kind;
        read(&mut self.modes, step, || undeclared(kind, Service::Modes))
    }

    fn dipole(&mut self, step: u64) -> Result<DipoleCommand, NodeError> {
        let kind = self.kind;
        read(&mut self.dipole, step, || undeclared(kind, Service::Dipole))
    }

    /// The node's own wheel's telemetry (the only one it subscribes to).
    fn wheel_telemetry(
        &mut self,
        _wheel_id: u32,
        step: u64,
    ) -> Result<Option<WheelTelemetry>, NodeError> {
        let kind = self.kind;
        read(&mut self.telemetry, step, || {
            undeclared(kind, Service::WheelTelemetry)
        })
        .map(Some)
    }

    fn wheel_statuses(&mut self, _step: u64) -> Result<&[WheelStatus], NodeError> {
        Ok(&self.statuses)
    }

    fn wheel_registry(&mut self, _step: u64) -> Result<&[RegistryEntry], NodeError> {
        Ok(&self.registry)
    }
}

/// [`Publisher::wait_for_subscribers`] with the count the node contract gives for `deployment`
/// ([`adcs_messages::contract::startup_subscribers`]).
///
/// # Errors
/// The barrier timed out.
pub fn startup_barrier<T: BusMessage + ZeroCopySend>(
    publisher: &Publisher<T>,
    service: Service,
    deployment: &Deployment,
) -> Result<(), BusError> {
    publisher.wait_for_subscribers(
        contract::startup_subscribers(service, deployment),
        &STARTUP_POLICY,
    )
}

/// [`startup_barrier`] with the scenario's deployment ([`expected_subscribers`]).
///
/// # Errors
/// The barrier timed out.
#[cfg(feature = "scenario")]
pub fn barrier<T: BusMessage + ZeroCopySend>(
    publisher: &Publisher<T>,
    service: Service,
    scenario: &Scenario,
) -> Result<(), BusError> {
    startup_barrier(publisher, service, &scenario.deployment())
}

/// The end-of-step marker of the membership list of step `k` (`valid == 0`: no change).
pub fn membership_marker(k: u64) -> Membership {
    Membership {
        step: k,
        ..Membership::default()
    }
}

/// Reads the membership list of step `k` up to its marker; returns the changes, in order.
///
/// # Errors
/// As [`Subscriber::wait_for_step`].
pub fn read_membership(
    sub: &mut Subscriber<'_, Membership>,
    k: u64,
    policy: &WaitPolicy,
) -> Result<Vec<Membership>, BusError> {
    let mut out = Vec::new();
    loop {
        let m = sub.wait_for_step(k, policy)?;
        if m.valid & Membership::VALID_MEMBERSHIP == 0 {
            return Ok(out);
        }
        out.push(m);
    }
}

/// Collects the `WheelStatus` of one step from every wheel node on the shared status service.
///
/// Several publishers share the service; a lagging reader (the recorder) may find later steps of
/// one wheel queued before an earlier step of another. Samples of later steps are kept here until
/// their step is read; samples of wheels not asked for are dropped.
///
/// With [`StatusCollector::collect_live`] a wheel whose process died is dropped instead of waited
/// for (see "Dead wheels" in the crate docs).
#[derive(Debug, Default)]
pub struct StatusCollector {
    stash: BTreeMap<(u64, u32), WheelStatus>,
    /// Wheels that have sent at least one status (only those can be declared dead: a joining
    /// wheel's process may not have started yet).
    seen: BTreeSet<u32>,
}

impl StatusCollector {
    /// The statuses of step `k` of the wheels `ids` (ascending), in id order.
    ///
    /// # Errors
    /// As [`Subscriber::wait_for_step`].
    pub fn collect(
        &mut self,
        sub: &mut Subscriber<'_, WheelStatus>,
        k: u64,
        ids: &[u32],
        policy: &WaitPolicy,
    ) -> Result<Vec<WheelStatus>, BusError> {
        loop {
            if ids.iter().all(|id| self.stash.contains_key(&(k, *id))) {
                break;
            }
            let m = match sub.wait_for_step(k, policy) {
                Ok(m) => m,
                Err(BusError::StepSkipped { .. }) => match sub.receive()? {
                    Some(m) => m,
                    None => continue,
                },
                Err(e) => return Err(e),
            };
            self.stash.insert((m.step, m.wheel_id), m);
        }
        let out = ids
            .iter()
            .filter_map(|id| self.stash.get(&(k, *id)).copied())
            .collect();
        // Drop this step and anything older (wheels not asked for).
        self.stash = self.stash.split_off(&(k + 1, 0));
        Ok(out)
    }

    /// As [`Self::collect`], but a wheel that has sent a status before and for which `is_dead`
    /// says its process is gone is not waited for: returns the statuses of step `k` (id order)
    /// and the ids found dead. `is_dead` is asked every `policy.liveness_period` of waiting.
    ///
    /// # Errors
    /// As [`Subscriber::wait_for_step`]; a timeout after `policy.timeout`.
    pub fn collect_live(
        &mut self,
        sub: &mut Subscriber<'_, WheelStatus>,
        k: u64,
        ids: &[u32],
        policy: &WaitPolicy,
        is_dead: &mut dyn FnMut(u32) -> bool,
    ) -> Result<(Vec<WheelStatus>, Vec<u32>), BusError> {
        let slice = WaitPolicy {
            timeout: policy.liveness_period,
            liveness_period: policy.liveness_period,
        };
        let start = Instant::now();
        let mut dead = Vec::new();
        loop {
            let missing: Vec<u32> = ids
                .iter()
                .copied()
                .filter(|id| !dead.contains(id) && !self.stash.contains_key(&(k, *id)))
                .collect();
            if missing.is_empty() {
                break;
            }
            let m = match sub.wait_for_step(k, &slice) {
                Ok(m) => m,
                Err(BusError::StepSkipped { .. }) => match sub.receive()? {
                    Some(m) => m,
                    None => continue,
                },
                Err(BusError::Timeout { .. } | BusError::PeerLost { .. }) => {
                    for id in missing {
                        if self.seen.contains(&id) && is_dead(id) {
                            dead.push(id);
                        }
                    }
                    let waited = start.elapsed();
                    if waited >= policy.timeout {
                        return Err(BusError::Timeout {
                            service: sub.service().to_string(),
                            step: k,
                            waited_ms: waited.as_millis(),
                            publishers: sub.publisher_count(),
                            dead_nodes: Vec::new(),
                        });
                    }
                    continue;
                }
                Err(e) => return Err(e),
            };
            self.seen.insert(m.wheel_id);
            self.stash.insert((m.step, m.wheel_id), m);
        }
        let out = ids
            .iter()
            .filter_map(|id| self.stash.get(&(k, *id)).copied())
            .collect();
        self.stash = self.stash.split_off(&(k + 1, 0));
        dead.sort_unstable();
        Ok((out, dead))
    }
}

/// Waits for the sample of step `k` on a per-wheel service of one wheel node (its command);
/// `Ok(None)` when the node's process is gone: the service has lost its only publisher once the
/// dead nodes of the run are cleaned up (checked every `policy.liveness_period`).
///
/// # Errors
/// As [`Subscriber::wait_for_step`]; a timeout after `policy.timeout` while the publisher lives.
pub fn wait_wheel_step<T: BusMessage + ZeroCopySend>(
    node: &BusNode,
    sub: &mut Subscriber<'_, T>,
    k: u64,
    policy: &WaitPolicy,
) -> Result<Option<T>, BusError> {
    let slice = WaitPolicy {
        timeout: policy.liveness_period,
        liveness_period: policy.liveness_period,
    };
    let start = Instant::now();
    loop {
        match sub.wait_for_step(k, &slice) {
            Ok(m) => return Ok(Some(m)),
            Err(BusError::PeerLost { .. }) => return Ok(None),
            Err(BusError::Timeout { .. }) => {
                node.reap_dead_nodes()?;
                if sub.publisher_count() == 0 {
                    // The step may have been sent just before the publisher died.
                    return Ok(sub.receive()?.filter(|m| m.step() == k));
                }
                let waited = start.elapsed();
                if waited >= policy.timeout {
                    return Err(BusError::Timeout {
                        service: sub.service().to_string(),
                        step: k,
                        waited_ms: waited.as_millis(),
                        publishers: sub.publisher_count(),
                        dead_nodes: Vec::new(),
                    });
                }
            }
            Err(e) => return Err(e),
        }
    }
}

/// Whether the process of wheel `name` has gone (its node is no longer alive in the run).
pub fn wheel_gone(node: &BusNode, name: &str) -> bool {
    node.peer_state(&wheel_node_name(name))
        .is_ok_and(|s| s != adcs_bus::PeerState::Alive)
}

/// Waits until the recorder has left the run (it has read every sample), or `DRAIN_TIMEOUT`.
///
/// # Errors
/// The recorder is still alive after the timeout.
pub fn wait_for_recorder_exit(node: &BusNode) -> Result<(), NodeError> {
    let start = Instant::now();
    while node.peer_state(RECORDER)? == adcs_bus::PeerState::Alive {
        if start.elapsed() > DRAIN_TIMEOUT {
            return Err(NodeError::Output(format!(
                "the recorder did not finish within {} s",
                DRAIN_TIMEOUT.as_secs()
            )));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

/// Waits until no subscriber is left on `publisher`'s service (a leaving wheel: the plant and
/// the recorder have dropped their subscribers once they are past its last step).
///
/// # Errors
/// Subscribers remain after `DRAIN_TIMEOUT`.
pub fn wait_unsubscribed<T: BusMessage + ZeroCopySend>(
    publisher: &Publisher<T>,
) -> Result<(), NodeError> {
    let start = Instant::now();
    while publisher.subscriber_count() > 0 {
        if start.elapsed() > DRAIN_TIMEOUT {
            return Err(NodeError::Output(format!(
                "{} still has {} subscriber(s) after {} s",
                publisher.service(),
                publisher.subscriber_count(),
                DRAIN_TIMEOUT.as_secs()
            )));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

#[cfg(all(test, feature = "scenario"))]
mod tests {
    use super::*;
    use adcs_scenario::Navigation;
    use adcs_scenario::ROLL30_SCENARIO;

    #[test]
    fn every_published_service_expects_its_consumers() {
        let s = Scenario::parse("roll30", ROLL30_SCENARIO).unwrap();
        // Four wheels: attitude goes to modes, mtq, recorder and the four wheels.
        assert_eq!(expected_subscribers(Service::Attitude, &s), 7);
        assert_eq!(expected_subscribers(Service::Truth, &s), 1);
        let mut p = s.clone();
        p.control.navigation = Navigation::Perfect;
        assert_eq!(expected_subscribers(Service::Truth, &p), 2);
        // Every count fits the service table's limits.
        for spec in adcs_messages::SERVICES {
            assert!(expected_subscribers(spec.service, &p) <= spec.limits.max_subscribers);
        }
        let marker = membership_marker(9);
        assert_eq!((marker.step, marker.valid), (9, 0));
    }
}
