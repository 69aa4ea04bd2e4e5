//! Inter-process tests of the bus: lockstep exchange between two OS processes, parallel runs,
//! `kill -9` detection, layout-hash refusal, SIGTERM handling and stale-resource cleanup.
//!
//! The child process is this test executable itself, re-run with `--exact child_process` and the
//! environment variable [`ROLE_ENV`] selecting its role; without it `child_process` does nothing.
//! Every test uses its own run id, so the tests run in parallel without colliding.

use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use adcs_bus::{
    BusError, BusNode, PeerState, RunConfig, WaitPolicy, ZeroCopySend, cleanup_stale, run_peers,
    shm_files_of,
};
use adcs_messages::{BusMessage, Service, WheelCommand, WheelHealth, WheelTelemetry, fnv1a64};

const ROLE_ENV: &str = "ADCS_BUS_TEST_ROLE";
const RUN_ENV: &str = "ADCS_BUS_TEST_RUN";
const STEPS_ENV: &str = "ADCS_BUS_TEST_STEPS";
const WHEEL_ID: u32 = 1;
const WHEEL_NAME: &str = "wheel-1";

/// Exit code of the echo child when its wait returned `Terminated` (SIGINT/SIGTERM).
const EXIT_TERMINATED: i32 = 3;
/// Exit code of the echo child on any other bus error.
const EXIT_BUS_ERROR: i32 = 2;

/// Steps of the lockstep exchange required by the brief.
const LOCKSTEP_STEPS: u64 = 1000;
/// Bound on the wall time from `kill -9` to the error naming the dead node. The liveness period
/// is 100 ms, so detection takes 0.1–0.2 s on an idle machine; 2 s leaves room for a loaded
/// 2-core CI machine.
const KILL_DETECTION_BOUND: Duration = Duration::from_secs(2);
/// Bound on the wall time from SIGTERM to the child's clean exit (same reasoning).
const SIGTERM_EXIT_BOUND: Duration = Duration::from_secs(2);

fn test_policy() -> WaitPolicy {
    WaitPolicy {
        // Generous: a child process must start (exec + node creation) within it.
        timeout: Duration::from_secs(20),
        liveness_period: Duration::from_millis(100),
    }
}

fn unique_run(tag: &str) -> RunConfig {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    // ≤ 20 characters (the Unix socket path limit, see `RunConfig`): pid and nanos in hex.
    RunConfig::new(&format!("{:x}{nanos:x}{tag}", std::process::id())).unwrap()
}

/// splitmix64 (Steele, Lea, Flood 2014): arbitrary 64-bit patterns, NaNs included, so the payload
/// check is bit-exact rather than value-equal.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn telemetry(step: u64, rng: &mut u64) -> WheelTelemetry {
    WheelTelemetry {
        step,
        wheel_id: WHEEL_ID,
        status: u32::from(WheelHealth::Ok),
        valid: WheelTelemetry::VALID_SPEED,
        _pad: 0,
        speed_rad_s: f64::from_bits(splitmix64(rng)),
        momentum_nms: f64::from_bits(splitmix64(rng)),
    }
}

/// The child's answer: its bits depend on every payload bit it received.
fn echo_torque_bits(t: &WheelTelemetry) -> u64 {
    t.speed_rad_s.to_bits() ^ t.momentum_nms.to_bits().rotate_left(17) ^ t.step
}

fn spawn_child(role: &str, run: &RunConfig, steps: u64) -> Child {
    Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_process",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(ROLE_ENV, role)
        .env(RUN_ENV, &run.run_id)
        .env(STEPS_ENV, steps.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap()
}

fn wait_child(child: &mut Child, bound: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > bound {
            let _ = child.kill();
            let _ = child.wait();
            panic!("child did not exit within {bound:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Child entry point (a no-op unless started by a test with [`ROLE_ENV`]).
#[test]
fn child_process() {
    let Ok(role) = std::env::var(ROLE_ENV) else {
        return;
    };
    let run = RunConfig::new(&std::env::var(RUN_ENV).unwrap()).unwrap();
    let steps: u64 = std::env::var(STEPS_ENV).unwrap().parse().unwrap();
    let code = match role.as_str() {
        "echo" => match echo(&run, steps) {
            Ok(()) => 0,
            Err(BusError::Terminated) => EXIT_TERMINATED,
            Err(e) => {
                eprintln!("echo child: {e}");
                EXIT_BUS_ERROR
            }
        },
        other => panic!("unknown role {other}"),
    };
    std::process::exit(code);
}

/// A wheel-like node: waits for telemetry of step k, answers with a command of step k.
fn echo(run: &RunConfig, steps: u64) -> Result<(), BusError> {
    let node = BusNode::new(run, WHEEL_NAME)?;
    let mut tlm = node.subscriber::<WheelTelemetry>(Service::WheelTelemetry, Some(WHEEL_ID))?;
    let cmd = node.publisher::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))?;
    let policy = test_policy();
    for step in 0..steps {
        let t = tlm.wait_for_step(step, &policy)?;
        cmd.send(&WheelCommand {
            step,
            wheel_id: t.wheel_id,
            valid: WheelCommand::VALID_TORQUE,
            torque_cmd_nm: f64::from_bits(echo_torque_bits(&t)),
        })?;
    }
    Ok(())
}

/// The plant side of one lockstep exchange of `steps` steps; returns the command steps received.
fn run_plant(run: &RunConfig, seed: u64, steps: u64) -> Vec<u64> {
    let node = BusNode::new(run, "plant").unwrap();
    let tlm = node
        .publisher::<WheelTelemetry>(Service::WheelTelemetry, Some(WHEEL_ID))
        .unwrap();
    let mut cmd = node
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))
        .unwrap();
    let mut child = spawn_child("echo", run, steps);
    let policy = test_policy();
    tlm.wait_for_subscribers(1, &policy).unwrap();
    let mut rng = seed;
    let mut received = Vec::with_capacity(steps as usize);
    for step in 0..steps {
        let sent = telemetry(step, &mut rng);
        tlm.send(&sent).unwrap();
        let c = cmd.wait_for_step(step, &policy).unwrap();
        assert_eq!(c.wheel_id, WHEEL_ID);
        assert_eq!(
            c.torque_cmd_nm.to_bits(),
            echo_torque_bits(&sent),
            "payload of step {step} not bit-identical (run {})",
            run.run_id
        );
        received.push(c.step);
    }
    assert!(
        cmd.receive().unwrap().is_none(),
        "extra message after the last step"
    );
    let status = wait_child(&mut child, Duration::from_secs(20));
    assert!(status.success(), "child failed: {status:?}");
    drop(cmd);
    drop(tlm);
    drop(node);
    cleanup_stale(&run.run_id).unwrap();
    received
}

#[test]
fn two_processes_exchange_1000_steps_in_lockstep() {
    let run = unique_run("lock");
    let start = Instant::now();
    let received = run_plant(&run, 0x5eed, LOCKSTEP_STEPS);
    let elapsed = start.elapsed();
    let expected: Vec<u64> = (0..LOCKSTEP_STEPS).collect();
    assert_eq!(received, expected);
    eprintln!(
        "lockstep: {LOCKSTEP_STEPS} steps incl. child start-up in {:.1} ms",
        elapsed.as_secs_f64() * 1e3
    );
    assert!(shm_files_of(&run).unwrap().is_empty());
}

#[test]
fn parallel_runs_do_not_collide() {
    // Same service names, different runs; different seeds so that cross-talk would show up as a
    // payload mismatch inside `run_plant`.
    let handles: Vec<_> = (0..3u64)
        .map(|i| {
            std::thread::spawn(move || {
                let run = unique_run(&format!("par{i}"));
                run_plant(&run, 1000 + i, 300)
            })
        })
        .collect();
    for h in handles {
        let received = h.join().unwrap();
        assert_eq!(received, (0..300).collect::<Vec<u64>>());
    }
}

#[test]
fn kill_9_of_a_wheel_is_detected_and_named() {
    let run = unique_run("kill");
    let node = BusNode::new(&run, "plant").unwrap();
    let tlm = node
        .publisher::<WheelTelemetry>(Service::WheelTelemetry, Some(WHEEL_ID))
        .unwrap();
    let mut cmd = node
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))
        .unwrap();
    let mut child = spawn_child("echo", &run, u64::MAX);
    let policy = test_policy();
    tlm.wait_for_subscribers(1, &policy).unwrap();
    let mut rng = 7;
    for step in 0..50 {
        tlm.send(&telemetry(step, &mut rng)).unwrap();
        cmd.wait_for_step(step, &policy).unwrap();
    }
    assert_eq!(node.peer_state(WHEEL_NAME).unwrap(), PeerState::Alive);
    node.check_peers(&["plant", WHEEL_NAME]).unwrap();

    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap(); // the launcher reaps its children
    let killed_at = Instant::now();
    tlm.send(&telemetry(50, &mut rng)).unwrap();
    let err = cmd.wait_for_step(50, &policy).unwrap_err();
    let detection = killed_at.elapsed();
    eprintln!(
        "kill -9 detected after {:.1} ms: {err}",
        detection.as_secs_f64() * 1e3
    );
    match &err {
        BusError::PeerLost {
            dead_nodes, step, ..
        } => {
            assert_eq!(*step, 50);
            assert_eq!(dead_nodes, &vec![WHEEL_NAME.to_owned()]);
        }
        other => panic!("expected PeerLost, got {other}"),
    }
    assert!(detection < KILL_DETECTION_BOUND, "{detection:?}");
    // After the cleanup the wheel is gone from the run.
    assert_eq!(node.peer_state(WHEEL_NAME).unwrap(), PeerState::Absent);
    match node.check_peers(&["plant", WHEEL_NAME]) {
        Err(BusError::PeersMissing { missing }) => {
            assert_eq!(missing, vec![(WHEEL_NAME.to_owned(), PeerState::Absent)]);
        }
        other => panic!("expected PeersMissing, got {other:?}"),
    }
    drop(cmd);
    drop(tlm);
    drop(node);
    cleanup_stale(&run.run_id).unwrap();
}

#[test]
fn sigterm_ends_a_waiting_node_cleanly() {
    let run = unique_run("term");
    let node = BusNode::new(&run, "plant").unwrap();
    let tlm = node
        .publisher::<WheelTelemetry>(Service::WheelTelemetry, Some(WHEEL_ID))
        .unwrap();
    let mut child = spawn_child("echo", &run, u64::MAX);
    tlm.wait_for_subscribers(1, &test_policy()).unwrap();
    // The child now waits for step 0, which never comes.
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let sent_at = Instant::now();
    let status = wait_child(&mut child, Duration::from_secs(10));
    let took = sent_at.elapsed();
    assert_eq!(status.code(), Some(EXIT_TERMINATED), "{status:?}");
    assert!(took < SIGTERM_EXIT_BOUND, "{took:?}");
    drop(tlm);
    drop(node);
    cleanup_stale(&run.run_id).unwrap();
}

/// An older `WheelCommand` layout: same versioned type name, same size and alignment, fields in
/// another order. iceoryx2 alone would accept it.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("adcs::WheelCommand::v1")]
struct ReorderedWheelCommand {
    step: u64,
    torque_cmd_nm: f64,
    wheel_id: u32,
    valid: u32,
}

impl BusMessage for ReorderedWheelCommand {
    const TYPE_NAME: &'static str = WheelCommand::TYPE_NAME;
    const SCHEMA_NAME: &'static str = WheelCommand::SCHEMA_NAME;
    const LAYOUT: &'static str =
        "adcs::WheelCommand::v1{step:u64;torque_cmd_nm:f64;wheel_id:u32;valid:u32;}";
    const LAYOUT_HASH: u64 = fnv1a64(Self::LAYOUT.as_bytes());
    fn step(&self) -> u64 {
        self.step
    }
}

#[test]
fn layout_hash_mismatch_is_refused_with_a_clear_error() {
    assert_eq!(
        core::mem::size_of::<ReorderedWheelCommand>(),
        core::mem::size_of::<WheelCommand>()
    );
    assert_ne!(
        ReorderedWheelCommand::LAYOUT_HASH,
        WheelCommand::LAYOUT_HASH
    );
    let run = unique_run("lay");
    let old = BusNode::new(&run, "old-wheel").unwrap();
    let _old_pub = old
        .publisher::<ReorderedWheelCommand>(Service::WheelCommand, Some(2))
        .unwrap();
    let plant = BusNode::new(&run, "plant").unwrap();
    let err = plant
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(2))
        .unwrap_err();
    let text = err.to_string();
    eprintln!("{text}");
    match &err {
        BusError::LayoutMismatch {
            service,
            expected,
            found,
            ..
        } => {
            assert_eq!(service, "adcs/wheel/2/command");
            assert_eq!(*expected, WheelCommand::LAYOUT_HASH);
            assert_eq!(
                found,
                &format!("{:016x}", ReorderedWheelCommand::LAYOUT_HASH)
            );
        }
        other => panic!("expected LayoutMismatch, got {other}"),
    }
    assert!(text.contains(&format!("{:016x}", WheelCommand::LAYOUT_HASH)));
    // The matching layout still opens other services of the same run.
    plant
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(3))
        .unwrap();
    // A type that the table does not carry on a service is refused before iceoryx2 is asked.
    assert!(matches!(
        plant.publisher::<WheelTelemetry>(Service::WheelCommand, Some(3)),
        Err(BusError::IncompatibleType { .. })
    ));
    drop(_old_pub);
    drop(old);
    drop(plant);
    cleanup_stale(&run.run_id).unwrap();
}

#[test]
fn duplicate_node_names_are_refused() {
    let run = unique_run("dup");
    let first = BusNode::new(&run, "wheel-4").unwrap();
    match BusNode::new(&run, "wheel-4") {
        Err(BusError::DuplicateNodeName { name, pid, .. }) => {
            assert_eq!(name, "wheel-4");
            assert_eq!(pid, i64::from(std::process::id()));
        }
        other => panic!("expected DuplicateNodeName, got {other:?}"),
    }
    let other = BusNode::new(&run, "wheel-5").unwrap();
    drop(first);
    // Once the first is gone the name is free again.
    let again = BusNode::new(&run, "wheel-4").unwrap();
    drop((other, again));
    cleanup_stale(&run.run_id).unwrap();
}

#[test]
fn stale_resources_of_a_killed_run_are_cleaned() {
    // No node in this process: the only process of the run is the child, so nobody cleans up
    // after its `kill -9` but `cleanup_stale`.
    let run = unique_run("stale");
    let mut child = spawn_child("echo", &run, u64::MAX);
    let start = Instant::now();
    // The child is ready once its command publisher exists (it creates it last).
    while !shm_files_of(&run)
        .unwrap()
        .iter()
        .any(|f| f.ends_with(".connection") || f.ends_with(".data"))
        || run_peers(&run).unwrap().is_empty()
    {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "child never joined"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(50));
    let peers = run_peers(&run).unwrap();
    assert_eq!(peers.len(), 1);
    assert_eq!(
        (peers[0].name.as_str(), peers[0].state),
        (WHEEL_NAME, PeerState::Alive)
    );
    assert_eq!(peers[0].pid, i64::from(child.id()));

    // While a node lives the run is refused.
    match cleanup_stale(&run.run_id) {
        Err(BusError::RunAlive { alive, .. }) => assert_eq!(alive, vec![WHEEL_NAME.to_owned()]),
        other => panic!("expected RunAlive, got {other:?}"),
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let peers = run_peers(&run).unwrap();
    assert_eq!(peers[0].state, PeerState::Dead);
    let before = shm_files_of(&run).unwrap();
    assert!(
        !before.is_empty(),
        "the killed child left no shared memory?"
    );
    assert!(run.root_path.exists());

    let report = cleanup_stale(&run.run_id).unwrap();
    eprintln!(
        "cleanup: {} dead nodes, {} of {} shm files removed, root removed {}",
        report.dead_nodes_cleaned,
        report.shm_files_removed.len(),
        before.len(),
        report.root_removed
    );
    assert_eq!(report.dead_nodes_cleaned, 1);
    assert!(report.root_removed);
    assert!(shm_files_of(&run).unwrap().is_empty());
    assert!(!run.root_path.exists());
    assert!(run_peers(&run).unwrap().is_empty());
    // Idempotent.
    assert_eq!(cleanup_stale(&run.run_id).unwrap(), Default::default());
}

#[test]
fn run_ids_are_validated() {
    for bad in ["", "a/b", "a b", &"x".repeat(21), "é"] {
        assert!(
            matches!(RunConfig::new(bad), Err(BusError::InvalidRunId { .. })),
            "{bad:?}"
        );
    }
    let run = RunConfig::new("ok-run_1").unwrap();
    assert_eq!(run.prefix, "adcs_ok-run_1_");
    assert!(run.root_path.ends_with("ok-run_1"));
    let cfg = run.iceoryx_config().unwrap();
    assert_eq!(cfg.global.prefix.to_string(), "adcs_ok-run_1_");
    // 20 characters fit the socket-path limit under the default root, not under a deep root.
    RunConfig::new(&"x".repeat(20)).unwrap();
    assert!(matches!(
        RunConfig::with_root_dir("abcdefghij", std::path::Path::new(&"/d".repeat(30))),
        Err(BusError::RunPathTooLong { .. })
    ));
}

/// A polled subscriber (no listener) receives every sample sent after it exists, and
/// `wait_for_arrival` waits for a step without taking it: the two halves of the one-wake-up
/// reading of the node processes (adcs_node_common, "Wake-ups").
#[test]
fn polled_subscribers_and_arrival_waits_keep_every_sample_in_step_order() {
    let run = unique_run("pol");
    let node = BusNode::new(&run, "node").unwrap();
    let mut woken = node
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))
        .unwrap();
    let mut polled = node
        .polled_subscriber::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))
        .unwrap();
    let publisher = node
        .publisher::<WheelCommand>(Service::WheelCommand, Some(WHEEL_ID))
        .unwrap();
    let command = |step| WheelCommand {
        step,
        wheel_id: WHEEL_ID,
        valid: WheelCommand::VALID_TORQUE,
        torque_cmd_nm: step as f64 * 1e-4,
    };
    for step in 0..3 {
        publisher.send(&command(step)).unwrap();
    }
    // The arrival of step 1 is seen (step 0 is there too), nothing is taken.
    woken.wait_for_arrival(1, &test_policy()).unwrap();
    woken.wait_for_arrival(0, &test_policy()).unwrap();
    for step in 0..3 {
        assert_eq!(
            woken.wait_for_step(step, &test_policy()).unwrap(),
            command(step)
        );
        assert_eq!(
            polled.wait_for_step(step, &test_policy()).unwrap(),
            command(step)
        );
    }
    // Nothing sent for step 3: a polled wait times out like a woken one.
    let short = WaitPolicy {
        timeout: Duration::from_millis(50),
        liveness_period: Duration::from_millis(10),
    };
    assert!(matches!(
        polled.wait_for_step(3, &short),
        Err(BusError::Timeout { step: 3, .. })
    ));
    assert!(matches!(
        woken.wait_for_arrival(3, &short),
        Err(BusError::Timeout { step: 3, .. })
    ));
}
