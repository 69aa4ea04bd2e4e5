//! The recorder process of `adcs run --transport ipc` (binary `adcs-recorder`): subscribes to
//! every service, rebuilds each step's `StepMessages` exactly as the in-process engine hands them
//! to its observers (membership changes, then sensors, truth, attitude, modes, every rotor's
//! telemetry, the commands and statuses of the wheel nodes on the bus — all in id order — and the
//! dipole) and feeds them to the same `Metrics` and `Recorder`. It writes `run.mcap` and the
//! metrics in the exact text form of `Metrics::drain_exact` (streamed every
//! [`METRICS_FLUSH_STEPS`] steps, so memory does not grow with the run), from which the launcher writes
//! `summary.json` and `timeseries.csv` as the in-process run does. It is outside the lockstep
//! chain and may lag up to the services' buffer (64 steps) before it throttles the chain. A wheel
//! node whose process died is dropped (see "Dead wheels" in `adcs_node_common`).
//!
//! # Monitor taps
//! Once a step is recorded, the recorder copies its messages of the services that are not per
//! wheel onto the monitor taps (`adcs_messages::TAPS`, `adcs/tap/...`): services with safe
//! overflow and no start-up barrier, where a monitor (`examples/python/monitor.py`), a plotter
//! or a ground-station bridge reads a live run without ever holding it back. Best effort: a tap
//! that cannot be opened or sent on is reported once and dropped; the recording goes on.
//!
//! # Live view
//! With `--foxglove HOST:PORT` (given by `adcs run --foxglove`) the recorder also serves what it
//! records to the Foxglove app (`adcs_live`): the views are made here, where every step passes
//! in both transports' form, so the ipc run serves what the in-process one does.

use adcs_bus::{BusError, BusNode, Publisher, Subscriber, ZeroCopySend};
use adcs_messages::contract::NodeKind;
use adcs_messages::{
    AttitudeBus, BusMessage, DipoleCommand, Membership, MembershipChange, ModeState, SensorFrame,
    Service, Truth, WheelCommand, WheelStatus, WheelTelemetry,
};
use adcs_metrics::Metrics;
use adcs_node_common::{self as common, NodeArgs, NodeError, RECORDER};
use adcs_recording::Recorder;
use adcs_runtime::{Observer, StepMessages};
use clap::Parser;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

/// Steps between two writes of the metrics' exact text, each flushed to the OS: bounds what
/// the process holds and, as the recording's chunks ([`adcs_recording::format::CHUNK_STEPS`]),
/// what a `kill -9` of the recorder loses (the launcher writes `summary.json` from what was
/// flushed).
pub const METRICS_FLUSH_STEPS: u64 = adcs_recording::format::CHUNK_STEPS;

/// Command line of `adcs-recorder`.
#[derive(Debug, Parser)]
#[command(
    name = "adcs-recorder",
    version,
    about = "ADCS recorder process (started by `adcs run --transport ipc`)"
)]
pub struct Args {
    #[command(flatten)]
    node: NodeArgs,
    /// The MCAP file to write.
    #[arg(long)]
    mcap: PathBuf,
    /// The metrics file to write (exact text form).
    #[arg(long)]
    metrics: PathBuf,
    /// Scenario name recorded in the MCAP metadata.
    #[arg(long)]
    label: String,
    /// Serve what is recorded to the Foxglove app on `HOST:PORT` while the run goes
    /// (`adcs run --foxglove`; see `adcs_live`).
    #[arg(long, value_name = "HOST:PORT")]
    foxglove: Option<String>,
}

/// Entry point of `adcs-recorder`.
pub fn main() -> ExitCode {
    let args = Args::parse();
    common::exit_code("adcs-recorder", run(&args))
}

/// Records one run. Whatever stops it, the recording is finalised and the metrics of the steps
/// seen are written.
///
/// # Errors
/// Bus, scenario or file failures.
pub fn run(args: &Args) -> Result<(), NodeError> {
    // Before the bus: binding takes milliseconds that must not fall between the start-up
    // barriers and step 0 (see the taps in `record`).
    let live = args
        .foxglove
        .as_deref()
        .and_then(|addr| adcs_live::LiveServer::start_or_warn("adcs-recorder", addr));
    let (run, scenario) = common::open(&args.node)?;
    // The scenario text again (`open` parsed it): recorded so `adcs replay` can rebuild the nodes.
    let text = std::fs::read_to_string(&args.node.scenario)
        .map_err(|e| NodeError::Scenario(format!("{}: {e}", args.node.scenario.display())))?;
    let mut recorder = Recorder::create_for_run(&args.mcap, &scenario, &args.label, &text)
        .map_err(NodeError::Output)?;
    if let Some(live) = live {
        recorder.set_live(Box::new(live));
    }
    let metrics_err =
        |e: std::io::Error| NodeError::Output(format!("{}: {e}", args.metrics.display()));
    let mut metrics_file =
        std::io::BufWriter::new(std::fs::File::create(&args.metrics).map_err(metrics_err)?);
    let mut metrics = Metrics::default();
    let mut result = record(
        &run,
        &scenario,
        &mut metrics,
        &mut recorder,
        &mut metrics_file,
    );
    // A node that vanished ends the run: the recording says which, at the step it waited for,
    // when the bus names it; a Ctrl-C (Terminated) is an orderly stop of every node.
    match &result {
        Ok(()) | Err(NodeError::Bus(BusError::Terminated)) => {}
        Err(NodeError::Bus(BusError::PeerLost {
            step, dead_nodes, ..
        })) if !dead_nodes.is_empty() => {
            for node in dead_nodes {
                if let Err(e) = recorder.node_lost(*step, node) {
                    result = Err(NodeError::Output(format!("{}: {e}", args.mcap.display())));
                    break;
                }
            }
            recorder.abandon_node_log();
        }
        Err(_) => recorder.abandon_node_log(),
    }
    let finished = recorder
        .finish()
        .map_err(|e| NodeError::Output(format!("{}: {e}", args.mcap.display())));
    let written = metrics
        .finish_exact(&mut metrics_file)
        .and_then(|()| std::io::Write::flush(&mut metrics_file))
        .map_err(metrics_err);
    result.and(finished).and(written)
}

fn record(
    run: &adcs_bus::RunConfig,
    scenario: &adcs_scenario::Scenario,
    metrics: &mut Metrics,
    recorder: &mut Recorder,
    metrics_file: &mut impl std::io::Write,
) -> Result<(), NodeError> {
    let node = BusNode::new(run, RECORDER)?;
    let policy = common::step_policy();
    // The taps first: opening a service takes milliseconds, which must not fall between the
    // start-up barriers and step 0 (the plant runs ahead as soon as they pass).
    let mut tap = Taps::open(&node);
    // Woken by the membership list (a joining wheel's services must be subscribed before the
    // plant goes on) and by the dipole, the causally last message of a step (the mtq sends it
    // after every wheel's status, each wheel its status after its command; see
    // adcs_node_common, "Wake-ups"): every other message of the step is queued on a polled
    // subscriber by then.
    let mut membership =
        common::input::<Membership>(&node, NodeKind::Recorder, Service::Membership, None)?;
    let mut sensors =
        common::input::<SensorFrame>(&node, NodeKind::Recorder, Service::Sensors, None)?;
    let mut truth = common::input::<Truth>(&node, NodeKind::Recorder, Service::Truth, None)?;
    let mut attitude =
        common::input::<AttitudeBus>(&node, NodeKind::Recorder, Service::Attitude, None)?;
    let mut modes = common::input::<ModeState>(&node, NodeKind::Recorder, Service::Modes, None)?;
    let mut status =
        common::input::<WheelStatus>(&node, NodeKind::Recorder, Service::WheelStatus, None)?;
    let mut dipole =
        common::input::<DipoleCommand>(&node, NodeKind::Recorder, Service::Dipole, None)?;
    // Rotors (telemetry) and wheel nodes (commands, statuses), ascending id.
    let mut telemetry: BTreeMap<u32, Subscriber<'_, WheelTelemetry>> = BTreeMap::new();
    let mut commands: BTreeMap<u32, Subscriber<'_, WheelCommand>> = BTreeMap::new();
    for w in &scenario.devices.wheels {
        telemetry.insert(
            w.id,
            common::input(
                &node,
                NodeKind::Recorder,
                Service::WheelTelemetry,
                Some(w.id),
            )?,
        );
        commands.insert(
            w.id,
            common::input(&node, NodeKind::Recorder, Service::WheelCommand, Some(w.id))?,
        );
    }
    // Names of the wheel nodes, to tell a dead one (scenario wheels, then every joined one).
    let mut names: BTreeMap<u32, String> = scenario
        .devices
        .wheels
        .iter()
        .map(|w| (w.id, w.name.clone()))
        .collect();
    let mut collector = common::StatusCollector::default();
    for k in 0..scenario.steps() {
        if k > 0 && k % METRICS_FLUSH_STEPS == 0 {
            metrics
                .drain_exact(metrics_file)
                .and_then(|()| std::io::Write::flush(metrics_file))
                .map_err(|e| NodeError::Output(format!("metrics file: {e}")))?;
        }
        let changes = common::read_membership(&mut membership, k, &policy)?;
        for c in &changes {
            if let Ok(name) = c.name_str() {
                names.entry(c.wheel_id).or_insert_with(|| name.to_string());
            }
        }
        for c in &changes {
            match MembershipChange::try_from(c.change) {
                Ok(MembershipChange::Joined) => {
                    let id = c.wheel_id;
                    if let std::collections::btree_map::Entry::Vacant(e) = telemetry.entry(id) {
                        e.insert(common::input(
                            &node,
                            NodeKind::Recorder,
                            Service::WheelTelemetry,
                            Some(id),
                        )?);
                    }
                    if let std::collections::btree_map::Entry::Vacant(e) = commands.entry(id) {
                        e.insert(common::input(
                            &node,
                            NodeKind::Recorder,
                            Service::WheelCommand,
                            Some(id),
                        )?);
                    }
                }
                Ok(MembershipChange::Left | MembershipChange::Lost) => {
                    commands.remove(&c.wheel_id);
                }
                _ => {}
            }
        }
        dipole.wait_for_arrival(k, &policy)?;
        let frame = sensors.wait_for_step(k, &policy)?;
        let t = truth.wait_for_step(k, &policy)?;
        let att = attitude.wait_for_step(k, &policy)?;
        let mode = modes.wait_for_step(k, &policy)?;
        let mut tlm = Vec::with_capacity(telemetry.len());
        for sub in telemetry.values_mut() {
            tlm.push(sub.wait_for_step(k, &policy)?);
        }
        let mut cmds = Vec::with_capacity(commands.len());
        let mut dead = Vec::new();
        for (id, sub) in commands.iter_mut() {
            match common::wait_wheel_step(&node, sub, k, &policy)? {
                Some(c) => cmds.push(c),
                // A wheel process died (see "Dead wheels" in adcs_node_common).
                None => dead.push(*id),
            }
        }
        for id in &dead {
            commands.remove(id);
        }
        let ids: Vec<u32> = commands.keys().copied().collect();
        let mut gone = |id: u32| names.get(&id).is_some_and(|n| common::wheel_gone(&node, n));
        let (stats, dead) = collector.collect_live(&mut status, k, &ids, &policy, &mut gone)?;
        for id in &dead {
            commands.remove(id);
        }
        let d = dipole.wait_for_step(k, &policy)?;
        let messages = StepMessages {
            step: k,
            sensors: &frame,
            truth: &t,
            attitude: &att,
            modes: &mode,
            wheel_telemetry: &tlm,
            wheel_commands: &cmds,
            wheel_status: &stats,
            dipole: &d,
            membership: &changes,
        };
        // The engine's observer order (Fanout of metrics, then recording).
        metrics.on_step(&messages).map_err(NodeError::Output)?;
        recorder.on_step(&messages).map_err(NodeError::Output)?;
        tap.send(&messages);
    }
    Ok(())
}

/// The recorder's publishers on the monitor taps (see "Monitor taps" above).
struct Taps {
    sensors: Option<Publisher<SensorFrame>>,
    truth: Option<Publisher<Truth>>,
    attitude: Option<Publisher<AttitudeBus>>,
    modes: Option<Publisher<ModeState>>,
    status: Option<Publisher<WheelStatus>>,
    dipole: Option<Publisher<DipoleCommand>>,
    membership: Option<Publisher<Membership>>,
}

impl Taps {
    fn open(node: &BusNode) -> Self {
        Self {
            sensors: open_tap(node, Service::Sensors),
            truth: open_tap(node, Service::Truth),
            attitude: open_tap(node, Service::Attitude),
            modes: open_tap(node, Service::Modes),
            status: open_tap(node, Service::WheelStatus),
            dipole: open_tap(node, Service::Dipole),
            membership: open_tap(node, Service::Membership),
        }
    }

    /// The step's messages in the lockstep's publication order (membership changes and the
    /// list's end marker, sensors, truth, attitude, modes, statuses, dipole last).
    fn send(&mut self, m: &StepMessages<'_>) {
        for c in m.membership {
            send_tap(&mut self.membership, c);
        }
        send_tap(&mut self.membership, &common::membership_marker(m.step));
        send_tap(&mut self.sensors, m.sensors);
        send_tap(&mut self.truth, m.truth);
        send_tap(&mut self.attitude, m.attitude);
        send_tap(&mut self.modes, m.modes);
        for s in m.wheel_status {
            send_tap(&mut self.status, s);
        }
        send_tap(&mut self.dipole, m.dipole);
    }
}

fn open_tap<T: BusMessage + ZeroCopySend>(
    node: &BusNode,
    service: Service,
) -> Option<Publisher<T>> {
    node.tap_publisher(service)
        .map_err(|e| eprintln!("adcs-recorder: warning: no monitor tap for {service:?}: {e}"))
        .ok()
}

fn send_tap<T: BusMessage + ZeroCopySend>(tap: &mut Option<Publisher<T>>, msg: &T) {
    if let Some(p) = tap
        && let Err(e) = p.send(msg)
    {
        eprintln!(
            "adcs-recorder: warning: monitor tap {} dropped: {e}",
            p.service()
        );
        *tap = None;
    }
}
