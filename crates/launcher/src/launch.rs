//! `adcs run --transport ipc`: the run's processes started, followed step by step and reaped.

use adcs_bus::adcs_messages::{
    AnnounceAction, MAX_WHEELS, Membership, MembershipChange, Service, WheelAnnounce, encode_name,
};
use adcs_bus::{BusError, BusNode, RunConfig, WaitPolicy};
use adcs_node_common::{self as common, LAUNCHER};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

// What the launcher takes from the runtime (kept together: the runtime is being split).
use adcs_metrics::Metrics;
use adcs_runtime::Engine;
use adcs_scenario::Scenario;
use adcs_scenario::TimelineEvent;
use adcs_scenario::nodes::{live_wheel_spec, wheel_node_config, wheel_spec_by_id};

use crate::children::{Children, a_child_ended, describe, note_own_stall};
use crate::control::{self, AddWheel, ControlDir, Reply, Request};
use crate::registry::{self, Registration};
use crate::{LaunchError, Monitor};

/// The launcher's polls: short, so a dead child is noticed quickly even while the chain
/// waits for it.
const POLL: WaitPolicy = WaitPolicy {
    timeout: Duration::from_millis(100),
    liveness_period: Duration::from_millis(50),
};
/// Added to the watchdog for the launcher's own stall check: every node's watchdog fires
/// before this.
const STALL_MARGIN: Duration = Duration::from_secs(10);
/// How long the children get to finish after the last step or after a failure, before the
/// launcher kills them.
const EXIT_GRACE: Duration = Duration::from_secs(30);
/// How long the children get to stop after a Ctrl-C before the launcher kills them.
const STOP_GRACE: Duration = Duration::from_secs(10);
/// A run directory untouched for this long and without an alive node is a dead run's.
const STALE_AGE: Duration = Duration::from_secs(60);

/// The node binaries the launcher starts, found next to the running executable.
const PROGRAMS: [&str; 6] = [
    "adcs-plant",
    "adcs-ads",
    "adcs-modes",
    "adcs-mtq",
    "adcs-wheel",
    "adcs-recorder",
];

/// What the launcher needs.
pub struct Launch<'a> {
    /// The scenario's name (in messages and the registry).
    pub name: &'a str,
    /// The scenario's text, copied for the nodes.
    pub text: &'a str,
    /// The scenario, parsed (with the seed override applied).
    pub scenario: &'a Scenario,
    /// `--seed`, passed on to the nodes.
    pub seed: Option<u64>,
    /// The output directory (`run.mcap` and the recorder's metrics).
    pub out: &'a Path,
    /// `--speed`: a factor of real time, or as fast as possible.
    pub speed: Option<f64>,
    /// Watchdog of every node and of the launcher (`--watchdog-s`).
    pub watchdog: Duration,
    /// The output directory's lock ([`crate::OutLock::raw_fd`]), inherited by every node so
    /// that it stays held while any node of the run lives.
    pub lock_fd: std::os::fd::RawFd,
    /// `--wheel-exec`: wheel name → command replacing `adcs-wheel`.
    pub wheel_exec: BTreeMap<String, String>,
    /// `--foxglove`: the recorder serves the live view there.
    pub foxglove: Option<&'a str>,
    /// `--wait`: passed to every node as [`adcs_bus::WAIT_ENV`].
    pub wait: adcs_bus::WaitStrategy,
}

/// The launcher's result: the metrics of the steps run (handed over by the recorder in exact
/// form), the wall time and, if the run stopped early, why.
pub struct IpcOutcome {
    /// What the recorder measured.
    pub metrics: Metrics,
    /// From the first node started to the last reaped \[s\].
    pub wall_s: f64,
    /// Why the run stopped early: the node to blame first, then the others.
    pub error: Option<String>,
}

/// A run id unique on this host: process id and the low bits of the wall clock.
fn new_run_id() -> String {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| {
        d.subsec_nanos() ^ (d.as_secs() as u32).rotate_left(16)
    });
    format!("a{:x}-{:08x}", std::process::id(), nanos)
}

/// Removes the resources of runs whose processes are all gone (best effort).
fn clean_stale_runs() {
    let Ok(entries) = std::fs::read_dir(adcs_bus::default_root_dir()) else {
        return;
    };
    for entry in entries.flatten() {
        let Ok(run_id) = entry.file_name().into_string() else {
            continue;
        };
        // Only run roots (the registry, `runs.d`, is not a run id).
        if !adcs_bus::is_valid_run_id(&run_id) || !entry.path().is_dir() {
            continue;
        }
        let old = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AGE);
        let Ok(run) = RunConfig::new(&run_id) else {
            continue;
        };
        let alive = adcs_bus::run_peers(&run).map_or(true, |peers| {
            peers.iter().any(|p| p.state == adcs_bus::PeerState::Alive)
        });
        if old && !alive {
            let _ = adcs_bus::cleanup_stale_run(&run);
        }
    }
}

/// Runs the scenario with one process per node (the `adcs-*` binaries next to the running
/// executable).
///
/// It gives the run a unique id (the iceoryx2 namespace: at most 20 characters, the bus's
/// socket-path limit), removes the leftovers of dead runs, registers the run, starts one process
/// per node, follows the run on the membership list (starting a wheel added by the timeline when
/// the plant announces it, answering `adcs wheel add/remove`), supervises the children, names the
/// node to blame when one exits with an error, dies or stops, reaps every child and removes the
/// run's shared memory.
///
/// # Errors
/// A node binary is missing, the scenario cannot start ([`LaunchError::Scenario`], bad input),
/// or the bus or the registry refuses. A run that starts and then fails is no error: its
/// [`IpcOutcome::error`] says why, with the metrics of the steps run.
pub fn run_ipc(l: &Launch<'_>, monitor: &mut dyn Monitor) -> Result<IpcOutcome, LaunchError> {
    let exe = std::env::current_exe().map_err(|source| LaunchError::CurrentExe { source })?;
    let dir = exe
        .parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| LaunchError::NoExeDir { exe: exe.clone() })?;
    for program in PROGRAMS {
        if !dir.join(program).is_file() {
            return Err(LaunchError::NodeBinaryMissing { program, dir });
        }
    }
    // The same set-up checks as in process, before any process starts: the same message and
    // exit code (bad input) for a scenario that cannot start.
    Engine::new(l.scenario).map_err(|source| LaunchError::Scenario {
        name: l.name.to_string(),
        source,
    })?;
    clean_stale_runs();
    registry::collect_dead_entries();
    let run_id = new_run_id();
    let run = RunConfig::new(&run_id)?.with_watchdog(l.watchdog);
    let (registration, warning) = Registration::new(&run_id, l.name, l.out);
    if let Some(w) = warning {
        monitor.warning(&w);
    }
    // The scenario copy lives in the private registry (removed with the run's entry, or by a
    // later `adcs ps` or run when the launcher was killed).
    let scenario_path = registry::scenario_copy_path(&run_id)?;
    registry::write_private(&scenario_path, l.text).map_err(|source| LaunchError::Io {
        path: scenario_path.clone(),
        source,
    })?;
    let metrics_path = l.out.join(format!(".metrics-{run_id}.txt"));
    let result = supervise(l, &run, &dir, &scenario_path, &metrics_path, monitor);
    drop(registration);
    // Every child is reaped by now; remove what the run left in /dev/shm and its root.
    let cleanup = cleanup_after_monitors(&run, monitor);
    let _ = std::fs::remove_file(&scenario_path);
    // A recorder killed mid-line leaves a torn last line: keep the complete ones.
    let metrics = std::fs::read_to_string(&metrics_path).ok().map(|text| {
        let complete = text.rfind('\n').map_or("", |i| &text[..=i]);
        Metrics::read_exact(complete.as_bytes())
    });
    let _ = std::fs::remove_file(&metrics_path);
    let (wall_s, mut error) = result?;
    let metrics = match metrics {
        Some(Ok(m)) => m,
        Some(Err(e)) => {
            error.get_or_insert(format!("recorder metrics: {e}"));
            Metrics::default()
        }
        None => {
            error.get_or_insert("the recorder wrote no metrics".to_string());
            Metrics::default()
        }
    };
    if let Err(e) = cleanup {
        error.get_or_insert(format!("cleaning up run {run_id}: {e}"));
    }
    Ok(IpcOutcome {
        metrics,
        wall_s,
        error,
    })
}

/// Starts and supervises the children; returns the wall time and the failure, if any.
fn supervise(
    l: &Launch<'_>,
    run: &RunConfig,
    dir: &Path,
    scenario_path: &Path,
    metrics_path: &Path,
    monitor: &mut dyn Monitor,
) -> Result<(f64, Option<String>), LaunchError> {
    let bus = BusNode::new(run, LAUNCHER)?;
    let mut membership = bus.subscriber::<Membership>(Service::Membership, None)?;
    let run_args = vec![
        "--run".to_string(),
        run.run_id.clone(),
        "--watchdog-s".to_string(),
        l.watchdog.as_secs_f64().to_string(),
    ];
    let mut scenario_args = vec![
        "--scenario".to_string(),
        scenario_path.display().to_string(),
    ];
    if let Some(seed) = l.seed {
        scenario_args.extend(["--seed".to_string(), seed.to_string()]);
    }
    let announce = bus.publisher::<WheelAnnounce>(Service::WheelAnnounce, None)?;
    let mut children = Children {
        dir: dir.to_path_buf(),
        run_args,
        scenario_args,
        lock_fd: l.lock_fd,
        wait: l.wait,
        nodes: Vec::new(),
        failures: Vec::new(),
        wheel_losses: Vec::new(),
        early_wheel_failures: Vec::new(),
        started: false,
        wheel_exec: l.wheel_exec.clone(),
        monitor,
    };
    let start = Instant::now();
    let error = follow(
        l,
        &mut children,
        &mut membership,
        &announce,
        &run.run_id,
        metrics_path,
    )
    .err();
    // The progress display ends with the steps, whatever ended them.
    children.monitor.steps_ended();
    let terminated = matches!(error.as_deref(), Some(TERMINATED));
    if terminated {
        children.terminate();
    } else if error.is_some() {
        children.blame_stopped(l.watchdog);
        // The others may be in a start-up barrier that counts the dead node's ports and
        // would wait for it past the grace period: stop them (each leaves its wait; their
        // exit 130 is no failure). Not the recorder: it must not take the stop for an
        // orderly one; it sees its publishers go, records no false "stopped" and finalises
        // the file up to the failure (`finish` stops it too if it lingers).
        children.terminate_all_but(common::RECORDER);
    }
    // Stopped on request: the nodes finish their step and the recorder its file. Failed:
    // the others are stuck waiting for the dead one, so do not wait long.
    let grace = if terminated {
        STOP_GRACE
    } else if error.is_some() {
        Duration::from_secs(3)
    } else {
        EXIT_GRACE
    };
    children.finish(grace, terminated || error.is_some());
    let wall_s = start.elapsed().as_secs_f64();
    // A child's own failure explains more than the launcher's view of it.
    let error = match (error, children.report()) {
        (Some(e), _) if e == TERMINATED => Some("stopped before the end (Ctrl-C)".to_string()),
        (_, Some(child)) => Some(child),
        (e, None) => e,
    };
    Ok((wall_s, error))
}

const TERMINATED: &str = "terminated";

/// What the launcher knows of a wheel name/id of the run (names and ids are never reused).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum WheelState {
    /// Added by the timeline later on.
    Planned,
    /// Started by `adcs wheel add`; not yet on the bus.
    Starting,
    /// Its node is on the bus.
    OnBus,
    /// `adcs wheel remove` was asked for; not yet off the bus.
    Leaving,
    /// Off the bus (left or lost).
    Off,
}

struct Wheels {
    by_id: BTreeMap<u32, (String, WheelState)>,
    /// `adcs wheel add` requests whose wheel is not yet on the bus.
    pending_adds: Vec<PendingAdd>,
}

impl Wheels {
    fn id_of(&self, name: &str) -> Option<u32> {
        self.by_id
            .iter()
            .find(|(_, (n, _))| n == name)
            .map(|(id, _)| *id)
    }
}

/// A hot-plug request answered when its wheel joins (or its process dies).
struct PendingAdd {
    id: u32,
    label: String,
    /// The request to answer.
    reply: PathBuf,
    message: String,
}

/// How the launcher answers a request.
enum Answer {
    /// Carried out (or refused) now, with this reply.
    Now(Reply),
    /// A wheel was started: answered when it joins, or refused if its process dies first
    /// (the last of [`Wheels::pending_adds`]).
    AtJoin,
}

/// Answers the pending `adcs wheel add` requests whose wheel has joined (ok) or whose
/// process has ended before joining (refused; the name and id are free again).
fn answer_adds(wheels: &mut Wheels, children: &Children<'_>, control: &ControlDir) {
    let mut still = Vec::new();
    for add in std::mem::take(&mut wheels.pending_adds) {
        let state = wheels.by_id.get(&add.id).map(|w| w.1);
        let ended = children
            .nodes
            .iter()
            .find(|n| n.label == add.label)
            .and_then(|n| n.status);
        match (state, ended) {
            (Some(WheelState::OnBus | WheelState::Leaving | WheelState::Off), _) => {
                control.reply(&add.reply, &Reply::done(add.message));
            }
            (_, Some(status)) => {
                wheels.by_id.remove(&add.id);
                control.reply(
                    &add.reply,
                    &Reply::refused(format!(
                        "node {} {} before joining the run (see the run's output); its \
                         name and id are free again",
                        add.label,
                        describe(&status)
                    )),
                );
            }
            _ => still.push(add),
        }
    }
    wheels.pending_adds = still;
}

/// The run's state a request is answered against.
struct Hotplug<'r, 'm> {
    wheels: &'r mut Wheels,
    children: &'r mut Children<'m>,
    announce: &'r adcs_bus::Publisher<WheelAnnounce>,
    run_id: &'r str,
    scenario: &'r Scenario,
}

impl Hotplug<'_, '_> {
    /// Answers one control request: starts a hot-plugged wheel or asks the plant to take one
    /// off the bus.
    fn handle(&mut self, request: &Request) -> Answer {
        match request {
            Request::Add(add) => self.add(add),
            Request::Remove(remove) => Answer::Now(self.remove(&remove.name)),
        }
    }

    fn add(&mut self, add: &AddWheel) -> Answer {
        let (wheels, run_id) = (&mut *self.wheels, self.run_id);
        let refuse = |reason: String| Answer::Now(Reply::refused(reason));
        let mounted = wheels.by_id.len();
        if mounted >= MAX_WHEELS {
            return refuse(format!(
                "run {run_id} already has {mounted} wheels (the maximum)"
            ));
        }
        let id = add
            .id
            .unwrap_or_else(|| wheels.by_id.keys().max().map_or(1, |m| m + 1));
        let name = add.name.clone().unwrap_or_else(|| format!("rw{id}"));
        if let Some((n, _)) = wheels.by_id.get(&id) {
            return refuse(format!(
                "wheel id {id} is already used in run {run_id} (by wheel {n})"
            ));
        }
        if let Some(other) = wheels.id_of(&name) {
            return refuse(format!(
                "wheel name {name} is already used in run {run_id} (id {other})"
            ));
        }
        let axis = add.axis;
        let spec = match live_wheel_spec(&name, id, axis) {
            Ok(spec) => spec,
            Err(e) => return refuse(e),
        };
        let axis_text = format!("{},{},{}", axis[0], axis[1], axis[2]);
        if add.external {
            return Answer::Now(register_external(wheels, id, &name, &axis_text, run_id));
        }
        if let Some(cmd) = &add.exec {
            self.children.wheel_exec.insert(name.clone(), cmd.clone());
        }
        let label = common::wheel_node_name(&name);
        let config = wheel_node_config(&spec, self.scenario, true);
        if let Err(e) = self.children.spawn_wheel(&config, Some((&axis_text, id))) {
            return refuse(e);
        }
        let wheels = &mut *self.wheels;
        wheels
            .by_id
            .insert(id, (name.clone(), WheelState::Starting));
        wheels.pending_adds.push(PendingAdd {
            id,
            label,
            reply: PathBuf::new(),
            message: format!("wheel {name} (id {id}, axis {axis_text}) joined run {run_id}"),
        });
        Answer::AtJoin
    }

    fn remove(&mut self, name: &str) -> Reply {
        let run_id = self.run_id;
        let Some(id) = self.wheels.id_of(name) else {
            return Reply::refused(format!("run {run_id} has no wheel named {name:?}"));
        };
        let state = self.wheels.by_id[&id].1;
        if state != WheelState::OnBus {
            return Reply::refused(format!(
                "wheel {name} (id {id}) is not on the bus ({state:?})"
            ));
        }
        let a = WheelAnnounce {
            wheel_id: id,
            action: AnnounceAction::Leave.into(),
            name: encode_name(name).unwrap_or([0; 24]),
            valid: WheelAnnounce::VALID_ANNOUNCE,
            ..WheelAnnounce::default()
        };
        if let Err(e) = self.announce.send(&a) {
            return Reply::refused(format!("asking the plant: {e}"));
        }
        if let Some(w) = self.wheels.by_id.get_mut(&id) {
            w.1 = WheelState::Leaving;
        }
        Reply::done(format!(
            "wheel {name} (id {id}) leaves run {run_id} at the next step boundary \
             (rotor stays mounted, unpowered)"
        ))
    }
}

/// `adcs wheel add --external`: the launcher accepts the join of a wheel process it does not
/// start (started by hand, e.g. in a debugger); it neither supervises nor reaps it.
fn register_external(
    wheels: &mut Wheels,
    id: u32,
    name: &str,
    axis_text: &str,
    run_id: &str,
) -> Reply {
    wheels
        .by_id
        .insert(id, (name.to_string(), WheelState::Starting));
    Reply::done(format!(
        "wheel {name} (id {id}, axis {axis_text}) registered in run {run_id}: start its \
         node with `--run {run_id} --scenario <the run's scenario> --wheel {name} --axis \
         {axis_text} --id {id}`; it joins at the first step boundary after it announces \
         itself"
    ))
}

/// How long the launcher waits, at the end, for monitors (nodes that are not the run's, on
/// the taps) to notice the run has ended and leave before it removes the run's resources.
const MONITOR_LEAVE_TIMEOUT: Duration = Duration::from_secs(2);

/// [`adcs_bus::cleanup_stale_run`] once every node has left. A node still alive after the
/// run's own processes are reaped is a monitor (`examples/python/monitor.py`, a bridge): it
/// is given [`MONITOR_LEAVE_TIMEOUT`] to leave; one that stays keeps the run's shared memory
/// (a warning; a later run or `adcs ps` removes it) and never fails the run.
fn cleanup_after_monitors(run: &RunConfig, monitor: &mut dyn Monitor) -> Result<(), BusError> {
    let start = Instant::now();
    loop {
        match adcs_bus::cleanup_stale_run(run) {
            Err(BusError::RunAlive { alive, .. }) => {
                if start.elapsed() >= MONITOR_LEAVE_TIMEOUT {
                    monitor.warning(&format!(
                        "run {}: {alive:?} still attached after the run ended; their shared \
                         memory is left to them (removed by a later run or `adcs ps`)",
                        run.run_id
                    ));
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            other => return other.map(|_| ()),
        }
    }
}

/// The wheel of the scenario (or its timeline) with id `wheel_id`, which the plant announced
/// at step `k`.
fn planned_wheel(s: &Scenario, k: u64, wheel_id: u32) -> Result<&adcs_scenario::WheelSpec, String> {
    wheel_spec_by_id(s, wheel_id)
        .ok_or_else(|| format!("step {k}: wheel id {wheel_id} is not in the scenario"))
}

/// Starts the nodes and follows the run step by step on the membership list, answering the
/// control requests of `adcs wheel add/remove` in between.
fn follow(
    l: &Launch<'_>,
    children: &mut Children<'_>,
    membership: &mut adcs_bus::Subscriber<'_, Membership>,
    announce: &adcs_bus::Publisher<WheelAnnounce>,
    run_id: &str,
    metrics_path: &Path,
) -> Result<(), String> {
    let s = l.scenario;
    let mut recorder_args = vec![
        "--mcap".to_string(),
        l.out.join("run.mcap").display().to_string(),
        "--metrics".to_string(),
        metrics_path.display().to_string(),
        "--label".to_string(),
        l.name.to_string(),
    ];
    if let Some(addr) = l.foxglove {
        recorder_args.extend(["--foxglove".to_string(), addr.to_string()]);
    }
    children.spawn("adcs-recorder", common::RECORDER, &recorder_args)?;
    let mut plant_extra = Vec::new();
    if let Some(f) = l.speed {
        plant_extra.extend(["--speed".to_string(), f.to_string()]);
    }
    children.spawn("adcs-plant", common::PLANT, &plant_extra)?;
    children.spawn("adcs-ads", common::ADS, &[])?;
    children.spawn("adcs-modes", common::MODES, &[])?;
    children.spawn("adcs-mtq", common::MTQ, &[])?;
    let mut wheels = Wheels {
        by_id: BTreeMap::new(),
        pending_adds: Vec::new(),
    };
    for w in &s.devices.wheels {
        children.spawn_wheel(&wheel_node_config(w, s, false), None)?;
        wheels
            .by_id
            .insert(w.id, (w.name.clone(), WheelState::OnBus));
    }
    for e in &s.timeline {
        if let TimelineEvent::AddWheel { wheel, .. } = e {
            wheels
                .by_id
                .entry(wheel.id)
                .or_insert((wheel.name.clone(), WheelState::Planned));
        }
    }
    let control = ControlDir::new(registry::control_dir(run_id));
    let mut last_control = Instant::now();
    let mut last_tick = last_control;
    let total = s.steps();
    children.monitor.steps_begin(total, s.simulation.dt_s);
    let mut last_progress = Instant::now();
    for k in 0..total {
        // The list of step k, read up to its marker (kept across polls).
        loop {
            if last_control.elapsed() >= control::POLL_PERIOD {
                last_control = Instant::now();
                for (path, request) in control.pending() {
                    let request = match request {
                        Ok(request) => request,
                        Err(malformed) => {
                            control.reply(&path, &Reply::refused(malformed.to_string()));
                            continue;
                        }
                    };
                    let answer = Hotplug {
                        wheels: &mut wheels,
                        children: &mut *children,
                        announce,
                        run_id,
                        scenario: s,
                    }
                    .handle(&request);
                    match (answer, wheels.pending_adds.last_mut()) {
                        // Answered at join: taken out of the pending requests now, so the
                        // next poll does not handle it again (and refuse the name as used).
                        (Answer::AtJoin, Some(add)) => {
                            let taken = path.with_extension("taken");
                            add.reply = if std::fs::rename(&path, &taken).is_ok() {
                                taken
                            } else {
                                path
                            };
                        }
                        (Answer::AtJoin, None) => control.reply(
                            &path,
                            &Reply::refused("the launcher lost track of this request"),
                        ),
                        (Answer::Now(reply), _) => control.reply(&path, &reply),
                    }
                }
                children.check(false);
                answer_adds(&mut wheels, children, &control);
            }
            let waited = membership.wait_for_step(k, &POLL);
            // Before anything reads the children's ends: a launcher that was not scheduled
            // (stopped, suspended) past the watchdog is why its nodes gave up.
            note_own_stall(children, &mut last_tick, l.watchdog);
            match waited {
                Ok(m) if m.valid & Membership::VALID_MEMBERSHIP == 0 => break,
                Ok(m) => match MembershipChange::try_from(m.change) {
                    Ok(MembershipChange::Joined) => {
                        match wheels.by_id.get(&m.wheel_id).map(|w| w.1) {
                            Some(WheelState::Planned) => {
                                let spec = planned_wheel(s, k, m.wheel_id)?;
                                children.spawn_wheel(&wheel_node_config(spec, s, false), None)?;
                            }
                            Some(WheelState::Off) => {
                                // Removed earlier and added again by the timeline: a new
                                // process, once the old one (same node name) has left.
                                let spec = planned_wheel(s, k, m.wheel_id)?;
                                let label = common::wheel_node_name(&spec.name);
                                if !children.wait_for_exit_of(&label, l.watchdog) {
                                    return Err(format!(
                                        "step {k}: node {label} did not leave within the \
                                         watchdog, so it cannot join again"
                                    ));
                                }
                                // That wait was the launcher's work, not a stall.
                                last_tick = Instant::now();
                                children.spawn_wheel(&wheel_node_config(spec, s, false), None)?;
                            }
                            Some(_) => {}
                            None => {
                                return Err(format!(
                                    "step {k}: wheel id {} joined but was never started",
                                    m.wheel_id
                                ));
                            }
                        }
                        if let Some(w) = wheels.by_id.get_mut(&m.wheel_id) {
                            w.1 = WheelState::OnBus;
                        }
                    }
                    Ok(MembershipChange::Left | MembershipChange::Lost) => {
                        if let Some(w) = wheels.by_id.get_mut(&m.wheel_id) {
                            w.1 = WheelState::Off;
                        }
                    }
                    _ => {}
                },
                Err(BusError::Timeout { .. } | BusError::PeerLost { .. }) => {
                    if children.check(false) {
                        return Err(format!("a node failed at step {k}"));
                    }
                    let stall_limit = l.watchdog + STALL_MARGIN;
                    if last_progress.elapsed() > stall_limit {
                        return Err(format!(
                            "no progress past step {k} for {} s",
                            stall_limit.as_secs_f64()
                        ));
                    }
                }
                Err(BusError::Terminated) => return Err(TERMINATED.to_string()),
                Err(e) => return Err(e.to_string()),
            }
        }
        // A dead recorder (or any other node) fails the run at the step it died in, not
        // at the end: one non-reaping system call per step.
        if a_child_ended() && children.check(false) {
            return Err(format!("a node failed at step {k}"));
        }
        // The plant has begun step k ≥ 1: step 0 is done, every barrier passed.
        children.started |= k >= 1;
        last_progress = Instant::now();
        children.monitor.step_done(k);
    }
    children.monitor.steps_ended();
    // Requests that came too late are refused, not left waiting.
    for (path, _) in control.pending() {
        control.reply(&path, &Reply::refused("the run has finished its last step"));
    }
    for add in std::mem::take(&mut wheels.pending_adds) {
        control.reply(
            &add.reply,
            &Reply::refused("the run finished its last step before the wheel joined"),
        );
    }
    Ok(())
}
