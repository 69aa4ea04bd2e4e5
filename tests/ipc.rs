//! `adcs run --transport ipc`: every node its own OS process over iceoryx2, bit-identical to the
//! in-process engine (the independent reference here: the same node code called directly, in
//! the documented causal order). Membership changes work across processes, parallel runs do not
//! collide, a killed node fails the run with its name (a killed wheel does not: the run goes on
//! without it), wheels hot-plug into and leave a running run (`adcs ps`, `adcs wheel add/remove`),
//! and no shared memory is left behind.

mod common;

use common::{describe, run, shortened};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The SIGINT test runs alone (write lock), the others side by side (read locks): beside five
/// other ipc runs on two loaded cores its interrupted ipc run was seen not to stop within its
/// limit (2 of 3 full test runs), while it passes alone under the same load. Cause not found yet
/// (issue 17 stays open).
static ALONE: std::sync::RwLock<()> = std::sync::RwLock::new(());

fn beside_others() -> std::sync::RwLockReadGuard<'static, ()> {
    ALONE
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// `adcs` as a command still to be configured (spawned in the background by some tests).
fn adcs(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_adcs"));
    c.args(args);
    c
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adcs-ipc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn same_files(a: &Path, b: &Path, what: &str) {
    for file in ["timeseries.csv", "run.mcap"] {
        let x = std::fs::read(a.join(file)).unwrap();
        let y = std::fs::read(b.join(file)).unwrap();
        assert!(!x.is_empty());
        assert!(x == y, "{file} differs: {what}");
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `/dev/shm` entries of the runs launched by process `pid` (run ids start with `a<pid hex>-`).
fn shm_left_by(pid: u32) -> Vec<String> {
    let prefix = format!("adcs_a{pid:x}-");
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

#[test]
fn default_scenario_over_ipc_is_bit_identical_to_inproc() {
    let _shared = beside_others();
    let dir = out_dir("default");
    let scenario = shortened("roll30.toml", 300.0, &dir);
    let (a, b) = (dir.join("inproc"), dir.join("ipc"));
    let (a_s, b_s) = (a.to_string_lossy(), b.to_string_lossy());
    run(&["run", &scenario, "--out", &a_s]);
    let child = adcs(&["run", &scenario, "--out", &b_s, "--transport", "ipc"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", describe(&["run", "ipc"], &out));
    same_files(&a, &b, "inproc vs ipc, roll30 shortened to 300 s");
    let s = summary(&b);
    assert_eq!(s["transport"], "ipc");
    assert_eq!(s["steps"], 300);
    assert_eq!(s["completed"], true);
    assert_eq!(summary(&a)["pointing_error"], s["pointing_error"]);
    // Nothing but the three results is left in the output directory, and nothing in /dev/shm.
    // (Hidden files aside: `.adcs-run.lock` stays, held by no one once the run is over.)
    let mut files: Vec<String> = std::fs::read_dir(&b)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| !n.starts_with('.'))
        .collect();
    files.sort();
    assert_eq!(files, ["run.mcap", "summary.json", "timeseries.csv"]);
    assert_eq!(shm_left_by(pid), Vec::<String>::new());
}

/// Every waiting strategy (`--wait`, issue 21) changes only timing: over ipc with `spin` and
/// `hybrid` the recording and time series equal the in-process run's byte for byte; a bad value
/// is refused as bad input.
#[test]
fn every_wait_strategy_over_ipc_is_bit_identical_to_inproc() {
    let _shared = beside_others();
    let dir = out_dir("wait");
    let scenario = shortened("roll30.toml", 120.0, &dir);
    let a = dir.join("inproc");
    run(&["run", &scenario, "--out", &a.to_string_lossy()]);
    for wait in ["spin", "hybrid"] {
        let b = dir.join(wait);
        run(&[
            "run",
            &scenario,
            "--out",
            &b.to_string_lossy(),
            "--transport",
            "ipc",
            "--wait",
            wait,
        ]);
        same_files(&a, &b, &format!("inproc vs ipc --wait {wait}"));
        assert_eq!(summary(&b)["steps"], 120);
    }
    let args = ["run", &scenario, "--transport", "ipc", "--wait", "busy"];
    let out = adcs(&args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("expected block, spin or hybrid"),
        "{}",
        describe(&args, &out)
    );
}

#[test]
fn wheels_leave_join_and_fail_across_processes_as_in_process() {
    let _shared = beside_others();
    let dir = out_dir("swap");
    let scenario = shortened("wheel_swap.toml", 1300.0, &dir);
    let (a, b) = (dir.join("inproc"), dir.join("ipc"));
    let (a_s, b_s) = (a.to_string_lossy(), b.to_string_lossy());
    run(&["run", &scenario, "--out", &a_s]);
    let out = run(&["run", &scenario, "--out", &b_s, "--transport", "ipc"]);
    let changes = |dir: &Path| summary(dir)["membership"].clone();
    assert_eq!(changes(&a), changes(&b));
    // The three changes of the scenario, at their steps (remove 400 s, add 800 s, fail 1200 s).
    let steps: Vec<u64> = changes(&b)
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, [400, 800, 1200]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("step 800: wheel rw5 (5) joined"),
        "{stdout}"
    );
    same_files(&a, &b, "inproc vs ipc, wheel_swap shortened to 1300 s");
}

/// The `registry` law (each wheel applies its own row of the minimum-norm pseudo-inverse of the
/// wheels present, read from their status) through the scripted swap of `wheel_swap.toml`:
/// a wheel leaves, one joins on a new axis, one seizes. Over ipc each wheel process reads the
/// others' status from shared memory; the run must be bit-identical to the in-process one, and
/// differ from the dot-law run (the law is in effect, not silently the dot fallback).
#[test]
fn the_registry_law_across_processes_is_bit_identical_to_inproc_through_a_swap() {
    let _shared = beside_others();
    let dir = out_dir("registry");
    let dot = shortened("wheel_swap.toml", 1000.0, &dir);
    let text = std::fs::read_to_string(&dot).unwrap();
    let mut registry = String::new();
    for line in text.lines() {
        registry.push_str(line);
        registry.push('\n');
        // Every scenario wheel block: `id = N` follows `name = ...`.
        if line.starts_with("id = ") {
            registry.push_str("distribution = \"registry\"\n");
        }
    }
    let joined = "axis = [0.0, 0.0, 1.0] }";
    assert!(registry.contains(joined));
    let registry = registry.replace(
        joined,
        "axis = [0.0, 0.0, 1.0], distribution = \"registry\" }",
    );
    assert_eq!(registry.matches("distribution = \"registry\"").count(), 5);
    let scenario = dir.join("wheel_swap_registry.toml");
    std::fs::write(&scenario, registry).unwrap();
    let scenario = scenario.to_string_lossy().to_string();
    let (a, b, c) = (dir.join("inproc"), dir.join("ipc"), dir.join("dot"));
    let (a_s, b_s, c_s) = (
        a.to_string_lossy(),
        b.to_string_lossy(),
        c.to_string_lossy(),
    );
    run(&["run", &scenario, "--out", &a_s]);
    run(&["run", &scenario, "--out", &b_s, "--transport", "ipc"]);
    run(&["run", &dot, "--out", &c_s]);
    same_files(
        &a,
        &b,
        "inproc vs ipc, registry law through wheel_swap shortened to 1000 s",
    );
    // The attitude history differs from the dot law's before the swap (4-wheel pyramid: the
    // registry law removes the diag(1.5, 1.5, 1) distortion) and after it.
    let rows = |d: &Path| -> Vec<String> {
        std::fs::read_to_string(d.join("timeseries.csv"))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let (reg, dot) = (rows(&a), rows(&c));
    assert_eq!(reg.len(), dot.len());
    assert_ne!(reg[1..400], dot[1..400]);
    assert_ne!(reg[800..], dot[800..]);
}

#[test]
fn two_ipc_runs_at_once_do_not_collide() {
    let _shared = beside_others();
    let dir = out_dir("parallel");
    let scenario = shortened("roll30.toml", 200.0, &dir);
    let outs: Vec<PathBuf> = (0..2).map(|i| dir.join(format!("ipc{i}"))).collect();
    // A different seed for the second: a collision would mix the two runs' messages.
    let children: Vec<_> = outs
        .iter()
        .zip(["1", "2"])
        .map(|(o, seed)| {
            adcs(&[
                "run",
                &scenario,
                "--out",
                &o.to_string_lossy(),
                "--transport",
                "ipc",
                "--seed",
                seed,
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            describe(&["parallel ipc"], &out)
        );
    }
    for (o, seed) in outs.iter().zip(["1", "2"]) {
        let reference = dir.join(format!("inproc{seed}"));
        run(&[
            "run",
            &scenario,
            "--out",
            &reference.to_string_lossy(),
            "--seed",
            seed,
        ]);
        same_files(&reference, o, "parallel ipc run vs inproc of the same seed");
    }
    assert_ne!(
        std::fs::read(outs[0].join("timeseries.csv")).unwrap(),
        std::fs::read(outs[1].join("timeseries.csv")).unwrap()
    );
}

/// Children of process `pid` whose command name is `comm`.
fn children_named(pid: u32, comm: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid ...
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let name = &stat[open + 1..close];
        let ppid = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|p| p.parse().ok());
        if name == comm && ppid == Some(pid) {
            out.push(stat[..open].trim().parse().unwrap());
        }
    }
    out
}

/// The pid of the `adcs-wheel` child of `pid` that runs wheel `name`.
fn wheel_process(pid: u32, name: &str) -> Option<u32> {
    children_named(pid, "adcs-wheel").into_iter().find(|w| {
        std::fs::read(format!("/proc/{w}/cmdline")).is_ok_and(|c| {
            c.split(|b| *b == 0)
                .collect::<Vec<_>>()
                .windows(2)
                .any(|a| a[0] == b"--wheel" && a[1] == name.as_bytes())
        })
    })
}

/// The per-user run registry (`/tmp/adcs-<uid>/runs.d`).
fn runs_dir() -> PathBuf {
    // SAFETY: geteuid has no preconditions.
    PathBuf::from(format!("/tmp/adcs-{}/runs.d", unsafe { libc::geteuid() }))
}

/// The run id the launcher `pid` registered in the run registry.
fn registered_run(pid: u32) -> Option<String> {
    std::fs::read_dir(runs_dir())
        .ok()?
        .flatten()
        .filter_map(|e| {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(e.path()).ok()?).ok()?;
            (v["pid"].as_u64() == Some(u64::from(pid)))
                .then(|| v["run_id"].as_str().map(String::from))?
        })
        .next()
}

/// The steps of every message of `topic` in a recording, in order.
fn recorded_steps(mcap_path: &Path, topic: &str) -> Vec<u64> {
    messages_of(mcap_path, topic)
        .iter()
        .map(|v| v["step"].as_u64().unwrap())
        .collect()
}

/// Every message of `topic`, decoded, with the project's checked reader: a recording cut short
/// (a recorder stopped the hard way on a loaded machine) is read up to its last whole chunk.
fn messages_of(mcap_path: &Path, topic: &str) -> Vec<serde_json::Value> {
    let mut out = Vec::new();
    adcs_recording::replay::for_each_message(mcap_path, &|t| t == topic, &mut |_, _, v| {
        out.push(v);
        Ok(())
    })
    .unwrap();
    out
}

/// The values of field `field` of every message of `topic` in a recording, in order.
fn recorded_values(mcap_path: &Path, topic: &str, field: &str) -> Vec<f64> {
    let bytes = std::fs::read(mcap_path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            let v = adcs_recording::replay::message_value(&m.channel, &m.data)
                .unwrap()
                .unwrap();
            v[field].as_f64().unwrap()
        })
        .collect()
}

/// Every `/nodes` record of a recording as `(step, node, event)`.
fn node_events(mcap_path: &Path) -> Vec<(u64, String, String)> {
    messages_of(mcap_path, "/nodes")
        .iter()
        .map(|v| {
            (
                v["step"].as_u64().unwrap(),
                v["node"].as_str().unwrap().to_string(),
                v["event"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// The 30° roll step of roll30 never gets worse than the step itself plus the overshoot of ζ = 1
/// (thesis figs 50–51: 0.7°, rounded up), whatever the wheel set does.
const HOTPLUG_MAX_ERROR_DEG: f64 = 31.0;
/// After the three changes three wheels that span the body axes remain (rw1 and rw4 of the
/// pyramid and the new +z wheel): the manoeuvre still completes within 300 s (the run without
/// changes ends at 0.08°).
const HOTPLUG_FINAL_ERROR_DEG: f64 = 1.0;

/// A rotor that holds momentum in the manoeuvre spins at several rad/s (up to ~20 rad/s).
const SPINNING_RAD_S: f64 = 0.5;
/// Steps for an unpowered rotor to stop: Coulomb friction of the table 7 wheel takes ~1.2 rad/s
/// off per 1 s step (seen in the recording), from at most ~20 rad/s in this manoeuvre (17 steps;
/// 40 leaves room).
const SPIN_DOWN_STEPS: usize = 40;
/// Residual speed of a stopped rotor: the stick-slip of the friction model under the body's
/// motion stays at ~1e-5 rad/s.
const SPUN_DOWN_RAD_S: f64 = 1e-3;

#[test]
fn wheels_hot_plug_leave_and_die_in_a_running_ipc_run() {
    let _shared = beside_others();
    let dir = out_dir("hotplug");
    let scenario = shortened("roll30.toml", 300.0, &dir);
    let out = dir.join("ipc");
    // 300 steps at 20× real time: about 15 s.
    let child = adcs(&[
        "run",
        &scenario,
        "--out",
        &out.to_string_lossy(),
        "--transport",
        "ipc",
        "--speed",
        "20",
    ])
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let pid = child.id();
    let start = Instant::now();
    // `adcs ps` lists the run and its nodes once they are up.
    let run_id = loop {
        if let Some(id) = registered_run(pid) {
            let ps = String::from_utf8_lossy(&run(&["ps"]).stdout).to_string();
            let listed = ps
                .lines()
                .any(|l| l.starts_with(&format!("run {id}  running")));
            if listed
                && ["plant", "recorder", "mtq", "wheel-rw1", "wheel-rw4"]
                    .iter()
                    .all(|n| ps.contains(&format!("node {n} ")))
            {
                break id;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the run is not listed"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    // Add once the run is going: the recorder has closed its first chunk (30 steps). A fixed
    // wait would, on a loaded machine, add the wheel before step 0 (a join at 0 is valid but
    // not what this test is about).
    let mcap_path = out.join("run.mcap");
    while !mcap_path.is_file() || recorded_steps(&mcap_path, "/sensors").is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run makes no progress"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let added = run(&[
        "wheel", "add", "--run", &run_id, "--axis", "0,0,1", "--name", "rw5",
    ]);
    assert!(String::from_utf8_lossy(&added.stdout).contains("rw5 (id 5"));
    // Duplicate names and ids are refused with the reason (bad input: exit code 2).
    for dup in [
        vec![
            "wheel", "add", "--run", &run_id, "--axis", "1,0,0", "--name", "rw1",
        ],
        vec![
            "wheel", "add", "--run", &run_id, "--axis", "1,0,0", "--id", "5",
        ],
    ] {
        let o = adcs(&dup).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", describe(&dup, &o));
        assert!(String::from_utf8_lossy(&o.stderr).contains("already used"));
    }
    std::thread::sleep(Duration::from_millis(2000));
    run(&["wheel", "remove", "--run", &run_id, "rw2"]);
    std::thread::sleep(Duration::from_millis(2000));
    let victim = wheel_process(pid, "rw3").expect("rw3 runs");
    assert!(
        Command::new("kill")
            .args(["-KILL", &victim.to_string()])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", describe(&["run", "hot-plug"], &o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "wheel-rw3 (pid {victim}) was killed by signal 9; the run continues"
        )),
        "{err}"
    );
    eprintln!("hot-plug run took {:.1} s", start.elapsed().as_secs_f64());

    // summary.json: the three changes, in order, at their steps.
    let s = summary(&out);
    assert_eq!(
        (s["completed"].clone(), s["steps"].clone()),
        (true.into(), 300.into())
    );
    let changes: Vec<(u64, u64, String, String)> = s["membership"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["step"].as_u64().unwrap(),
                m["wheel_id"].as_u64().unwrap(),
                m["name"].as_str().unwrap().to_string(),
                m["change"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let who: Vec<(u64, &str, &str)> = changes
        .iter()
        .map(|c| (c.1, c.2.as_str(), c.3.as_str()))
        .collect();
    assert_eq!(
        who,
        [(5, "rw5", "joined"), (2, "rw2", "left"), (3, "rw3", "lost")]
    );
    let (joined, left, lost) = (changes[0].0, changes[1].0, changes[2].0);
    assert!(
        0 < joined && joined < left && left < lost && lost < 300,
        "{changes:?}"
    );
    eprintln!("joined at {joined}, left at {left}, lost at {lost}");

    // The attitude stays within the bounds through the changes.
    let p = &s["pointing_error"];
    let (max_deg, final_deg) = (
        p["max_deg"].as_f64().unwrap(),
        p["final_deg"].as_f64().unwrap(),
    );
    eprintln!("pointing error: max {max_deg:.3}°, final {final_deg:.4}°");
    assert!(max_deg < HOTPLUG_MAX_ERROR_DEG, "{max_deg}");
    assert!(final_deg < HOTPLUG_FINAL_ERROR_DEG, "{final_deg}");

    // The recording shows each change at the step it took effect.
    // (`mcap_path` is the recording, finished now.)
    assert_eq!(
        recorded_steps(&mcap_path, "/membership"),
        [joined, left, lost]
    );
    // The node log: the initial nodes start at 0, each wheel node's change is at its step, and
    // the survivors stop at the last step.
    let events = node_events(&mcap_path);
    let e = |step: u64, node: &str, event: &str| (step, node.to_string(), event.to_string());
    assert!(events.contains(&e(0, "plant", "started")), "{events:?}");
    assert!(events.contains(&e(0, "wheel-rw3", "started")), "{events:?}");
    assert!(
        events.contains(&e(joined, "wheel-rw5", "started")),
        "{events:?}"
    );
    assert!(
        events.contains(&e(left, "wheel-rw2", "stopped")),
        "{events:?}"
    );
    assert!(events.contains(&e(lost, "wheel-rw3", "lost")), "{events:?}");
    assert!(
        events.contains(&e(299, "wheel-rw5", "stopped")),
        "{events:?}"
    );
    assert!(
        events.contains(&e(299, "recorder", "stopped")),
        "{events:?}"
    );
    assert!(
        !events.contains(&e(299, "wheel-rw3", "stopped")),
        "{events:?}"
    );
    // rw5 commands from its join step to the end; its rotor reports from the join step.
    let rw5 = recorded_steps(&mcap_path, "/wheel/5/command");
    assert_eq!(rw5, (joined..300).collect::<Vec<_>>());
    assert_eq!(recorded_steps(&mcap_path, "/wheel/5/telemetry")[0], joined);
    // rw2 commands up to the step before it left; its rotor stays mounted to the end.
    assert_eq!(
        recorded_steps(&mcap_path, "/wheel/2/command"),
        (0..left).collect::<Vec<_>>()
    );
    assert_eq!(
        recorded_steps(&mcap_path, "/wheel/2/telemetry").last(),
        Some(&299)
    );
    // rw3 has no command from its lost step on; its rotor is still there, spinning down.
    let rw3 = recorded_steps(&mcap_path, "/wheel/3/command");
    assert!(*rw3.last().unwrap() < lost);
    let speed = recorded_values(&mcap_path, "/wheel/3/telemetry", "speed_rad_s");
    assert_eq!(speed.len(), 300);
    let spinning = speed[..lost as usize - 1]
        .iter()
        .fold(0.0f64, |m, w| m.max(w.abs()));
    let after = speed[lost as usize + SPIN_DOWN_STEPS..]
        .iter()
        .fold(0.0f64, |m, w| m.max(w.abs()));
    eprintln!(
        "rw3 rotor speed: max {spinning:.3} rad/s powered, max {after:.2e} rad/s once spun down"
    );
    assert!(spinning > SPINNING_RAD_S, "{spinning}");
    assert!(after < SPUN_DOWN_RAD_S, "{after}");
    assert_eq!(shm_left_by(pid), Vec::<String>::new());
    assert_eq!(registered_run(pid), None);
}

#[test]
fn a_killed_node_fails_the_run_with_its_name() {
    let _shared = beside_others();
    let dir = out_dir("crash");
    let child = adcs(&["run", "--out", &dir.to_string_lossy(), "--transport", "ipc"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let start = Instant::now();
    // A wheel may die (the run goes on without it); any other node's death is fatal.
    let victim = loop {
        if let Some(w) = children_named(pid, "adcs-mtq").first() {
            break *w;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no mtq process");
        std::thread::sleep(Duration::from_millis(20));
    };
    // Let the run get going, then kill the magnetorquer node the hard way.
    std::thread::sleep(Duration::from_millis(500));
    let killed = Command::new("kill")
        .args(["-KILL", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", describe(&["crash"], &out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("node mtq (pid {victim}) was killed by signal 9")),
        "{err}"
    );
    assert_eq!(summary(&dir)["completed"], false);
    // The recording's node log claims no orderly stop (the launcher's error names the node; the
    // recorder learns of the loss second-hand, see adcs_runtime::lifecycle), and names the mtq
    // if it names anyone.
    let events = node_events(&dir.join("run.mcap"));
    assert!(
        events
            .iter()
            .all(|(_, node, event)| event == "started" || (event == "lost" && node == "mtq")),
        "node log of the crashed run: {events:?}"
    );
    // On a loaded machine the mtq may die before step 0 ended: then no node has started, and
    // the recording (finalised: the launcher stops the waiting recorder with SIGTERM) is empty.
    if !recorded_steps(&dir.join("run.mcap"), "/sensors").is_empty() {
        assert!(events.contains(&(0, "mtq".to_string(), "started".to_string())));
    }
    assert_eq!(shm_left_by(pid), Vec::<String>::new());
}

#[test]
fn adcs_ps_reports_and_removes_a_dead_runs_entry() {
    let _shared = beside_others();
    // A registry entry whose launcher is gone: the pid of a process that has exited and been
    // reaped.
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let run_id = format!("dead{pid:x}");
    // The registry exists once any ipc run or `adcs ps` made it.
    let _ = run(&["ps"]);
    let entry = runs_dir().join(format!("{run_id}.json"));
    let text = format!(
        r#"{{"run_id":"{run_id}","pid":{pid},"scenario":"x.toml","out":"/tmp","start_unix_s":0.0}}"#
    );
    std::fs::write(&entry, text).unwrap();
    // Issue 17: an entry whose run id leads out of the registry is ignored, nothing of it is
    // removed (here a file next to the registry that `../<id>.json` would name).
    let victim = runs_dir()
        .parent()
        .unwrap()
        .join(format!("victim{pid:x}.json"));
    std::fs::write(&victim, "{}").unwrap();
    let evil = runs_dir().join(format!("evil{pid:x}.json"));
    let text = format!(
        r#"{{"run_id":"../victim{pid:x}","pid":{pid},"scenario":"x.toml","out":"/tmp","start_unix_s":0.0}}"#
    );
    std::fs::write(&evil, text).unwrap();
    let o = run(&["ps"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(victim.exists(), "a path outside the registry was removed");
    assert!(
        err.contains("not a registry entry of a valid run id"),
        "{err}"
    );
    let _ = std::fs::remove_file(&victim);
    let _ = std::fs::remove_file(&evil);
    // The registry is private to the user.
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(runs_dir()).unwrap().permissions().mode();
    assert_eq!(mode & 0o077, 0, "registry mode {mode:o}");
    assert!(
        out.contains(&format!("run {run_id}  dead  launcher pid {pid}")),
        "{out}"
    );
    assert!(!entry.exists());
    // A request to a run that does not exist is refused as bad input.
    let args = ["wheel", "remove", "--run", &run_id, "rw1"];
    let o = adcs(&args).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&args, &o));
}

/// Every process whose command line has `--run RUN_ID`.
fn processes_of_run(run_id: &str) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let pid: u32 = e.file_name().to_str()?.parse().ok()?;
            let cmdline = std::fs::read(e.path().join("cmdline")).ok()?;
            let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
            args.windows(2)
                .any(|a| a[0] == b"--run" && a[1] == run_id.as_bytes())
                .then_some(pid)
        })
        .collect()
}

/// Waits up to `limit` for `child` to exit.
fn wait_with_limit(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(
            start.elapsed() < limit,
            "the run did not stop within {limit:?} of SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Real-time factor of the interrupted runs: 1200 simulated seconds take 30 s of wall time, so
/// the SIGINT after `INTERRUPT_AFTER` lands in the middle of the run on any machine.
const INTERRUPT_SPEED: &str = "40";
const INTERRUPT_AFTER: Duration = Duration::from_secs(4);
/// A node finishes its step and the recorder its file well within this (launcher grace: 10 s).
const STOP_LIMIT: Duration = Duration::from_secs(20);

#[test]
fn sigint_stops_both_transports_cleanly_with_the_recording_finalised() {
    let _alone = ALONE
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = out_dir("sigint");
    let scenario = shortened("roll30.toml", 1200.0, &dir);
    for transport in ["inproc", "ipc"] {
        let out = dir.join(transport);
        let out_s = out.to_string_lossy().to_string();
        let mut child = adcs(&[
            "run",
            &scenario,
            "--out",
            &out_s,
            "--transport",
            transport,
            "--speed",
            INTERRUPT_SPEED,
        ])
        // Not pipes: nobody reads them until the run has stopped, and the nodes share the
        // launcher's stderr; iceoryx2's multi-kilobyte warnings (dead nodes of other tests'
        // runs) could fill a pipe and block the run on a write: the old flake of this test.
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join(format!("{transport}.stderr"))).unwrap())
        .spawn()
        .unwrap();
        let pid = child.id();
        std::thread::sleep(INTERRUPT_AFTER);
        let run_id = (transport == "ipc").then(|| registered_run(pid).expect("run registered"));
        // SIGINT to the launcher only, as a script or a scheduler would send it (a terminal's
        // Ctrl-C reaches the whole process group): the launcher must pass it on.
        assert!(
            Command::new("kill")
                .args(["-INT", &pid.to_string()])
                .status()
                .unwrap()
                .success()
        );
        let status = wait_with_limit(&mut child, STOP_LIMIT);
        let stderr =
            std::fs::read_to_string(dir.join(format!("{transport}.stderr"))).unwrap_or_default();
        let what = format!("run {transport} then SIGINT: {status}\n--- stderr\n{stderr}");
        assert!(!status.success(), "an interrupted run must fail: {what}");
        assert!(stderr.contains("stopped before the end (Ctrl-C)"), "{what}");
        // Nothing is lost: the summary says how far it got, and the recording is complete up to
        // there (every step of the truth channel, in order, readable to the end).
        let s = summary(&out);
        assert_eq!(s["completed"], false, "{what}");
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < 1200, "{steps} steps: {what}");
        let truth = recorded_steps(&out.join("run.mcap"), "/truth");
        assert!(
            truth.len() as u64 + 1 >= steps && !truth.is_empty(),
            "{transport}: {} truth messages for {steps} steps",
            truth.len()
        );
        assert_eq!(truth, (0..truth.len() as u64).collect::<Vec<_>>());
        let summary_of_file = mcap::Summary::read(&std::fs::read(out.join("run.mcap")).unwrap());
        assert!(
            summary_of_file.is_ok_and(|x| x.is_some()),
            "{transport}: the recording was not finalised (no MCAP summary section)"
        );
        if let Some(run_id) = run_id {
            // No node of the run survives its launcher (an orphan would have been re-parented,
            // so look for the run id on every command line), and no shared memory is left.
            assert_eq!(processes_of_run(&run_id), Vec::<u32>::new());
            assert_eq!(shm_left_by(pid), Vec::<String>::new());
        }
    }
}

/// Issue 17 (defect 9): a wheel removed by the timeline and added again later completes over
/// ipc as in process (it used to deadlock at the re-add), bit-identical.
#[test]
fn a_wheel_removed_and_added_again_completes_over_ipc_as_in_process() {
    let _shared = beside_others();
    let dir = out_dir("readd");
    let base = shortened("roll30.toml", 60.0, &dir);
    let mut text = std::fs::read_to_string(&base).unwrap();
    text.push_str(
        "\n[[timeline]]\nt_s = 15.0\nevent = \"remove_wheel\"\nwheel = \"rw4\"\n\n\
         [[timeline]]\nt_s = 30.0\nevent = \"add_wheel\"\n\
         wheel = { name = \"rw4\", id = 4, axis = [0.0, -0.8660254037844387, 0.5] }\n",
    );
    let scn = dir.join("readd.toml");
    std::fs::write(&scn, text).unwrap();
    let scn = scn.to_string_lossy().to_string();
    // The same name and id again is refused by the scenario's validation (a wheel is added
    // once): both transports say so the same way, and neither hangs.
    let outs = [dir.join("inproc"), dir.join("ipc")];
    // Runs the scenario over both transports: each one's exit code and stderr.
    let both = || -> Vec<(Option<i32>, String)> {
        outs.iter()
            .zip(["inproc", "ipc"])
            .map(|(out, transport)| {
                let o = out.to_string_lossy().to_string();
                let args = ["run", &scn, "--transport", transport, "--out", &o];
                let mut child = adcs(&args)
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap();
                let status = wait_with_limit(&mut child, Duration::from_secs(120));
                let out = child.wait_with_output().unwrap();
                (status.code(), describe(&args, &out))
            })
            .collect()
    };
    let refused = both();
    for (code, what) in &refused {
        assert_eq!(*code, Some(2), "{what}");
    }
    let stderr = |what: &str| what.split("--- stderr\n").nth(1).unwrap_or("").to_string();
    let errors: Vec<String> = refused.iter().map(|(_, w)| stderr(w)).collect();
    assert!(
        errors[0].contains("duplicate wheel name `rw4`"),
        "{}",
        errors[0]
    );
    assert_eq!(errors[0], errors[1]);
    // Under a new name the wheel comes back, bit-identical across transports.
    std::fs::write(
        &scn,
        std::fs::read_to_string(&scn)
            .unwrap()
            .replace("name = \"rw4\", id = 4", "name = \"rw6\", id = 6"),
    )
    .unwrap();
    for (code, what) in both() {
        assert_eq!(code, Some(0), "{what}");
    }
    same_files(&outs[0], &outs[1], "remove rw4, add rw6");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 17 (defects 3 and 9): a set-up error exits 2 with the same message over both
/// transports, and a second run into a directory that a run is writing is refused.
#[test]
fn set_up_errors_agree_across_transports_and_a_busy_out_dir_is_refused() {
    let _shared = beside_others();
    let dir = out_dir("setup");
    let base = shortened("roll30.toml", 30.0, &dir);
    // A hub inertia that is not positive definite parses but the plant refuses it at set-up.
    let text: String = std::fs::read_to_string(&base)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("inertia_deployed_kg_m2") {
                "inertia_deployed_kg_m2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -5.0]]\n"
                    .to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let scn = dir.join("bad.toml");
    std::fs::write(&scn, text).unwrap();
    let scn = scn.to_string_lossy().to_string();
    let mut errors = Vec::new();
    for transport in ["inproc", "ipc"] {
        let o = dir.join(transport).to_string_lossy().to_string();
        let args = ["run", &scn, "--transport", transport, "--out", &o];
        let out = adcs(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{}", describe(&args, &out));
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(
            err.contains("inertia_deployed_kg_m2"),
            "{}",
            describe(&args, &out)
        );
        errors.push(err);
    }
    assert_eq!(errors[0], errors[1]);
    // A run in progress holds its output directory.
    let busy = dir.join("busy");
    let b = busy.to_string_lossy().to_string();
    let long = shortened("roll30.toml", 200.0, &dir);
    let mut first = adcs(&[
        "run",
        &long,
        "--transport",
        "ipc",
        "--speed",
        "40",
        "--out",
        &b,
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let args = ["run", &long, "--out", &b];
    let second = adcs(&args).output().unwrap();
    assert_eq!(
        second.status.code(),
        Some(2),
        "{}",
        describe(&args, &second)
    );
    assert!(
        String::from_utf8_lossy(&second.stderr).contains("another run is writing"),
        "{}",
        describe(&args, &second)
    );
    let _ = first.kill();
    let _ = first.wait();
    let _ = std::fs::remove_dir_all(&dir);
}
