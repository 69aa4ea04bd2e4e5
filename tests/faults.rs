//! Seeded fault injection over ipc (issue 17): `kill -9`, a SIGSTOP longer than the former 2 s
//! send-retry limit followed by SIGCONT, and a SIGSTOP that lasts past the watchdog, on every
//! node kind (plant, ads, wheel, mtq, modes, recorder) and on the launcher.
//!
//! What must hold:
//! - a killed wheel is lost and the run goes on to the end (exit 0);
//! - a stopped-then-resumed node (the launcher included) leaves the run bit-identical
//!   (`run.mcap`, `timeseries.csv`) to an undisturbed one;
//! - any other killed node, and any node stopped past the watchdog, fails the run (exit 1)
//!   within the watchdog plus the launcher's grace, naming that node first, with `summary.json`
//!   written and `run.mcap` readable up to the failure;
//! - nothing is left behind: no process of the run, no `/dev/shm` file, no registry entry (a
//!   killed launcher's entry is collected by the next `adcs ps`).
//!
//! CI runs `ADCS_FAULT_TRIALS` trials (default 1) per node kind and fault with a 6 s watchdog.
//! The full campaign (≥ 30 trials each) is
//! `ADCS_FAULT_TRIALS=30 cargo test --release --test faults -- --nocapture`; the seed of the
//! injection times is `ADCS_FAULT_SEED` (default 17), printed with every trial.

mod common;

use common::describe;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Watchdog of the trials (`--watchdog-s`): short for CI, well above a scheduling hiccup.
const WATCHDOG_S: f64 = 6.0;
/// Length of a stop that must be survived: longer than the former 2 s retry limit, shorter
/// than the watchdog.
const SHORT_STOP: Duration = Duration::from_millis(3000);
/// Pace of the runs: 300 simulated seconds take 7.5 s, so a stop of 3 s is 120 steps, more
/// than a subscriber buffer (64): the producers block on the stopped node.
const SPEED: &str = "40";
const DURATION_S: f64 = 300.0;
/// Bound on a failing run's wall time after the fault: watchdog, launcher grace (3 s) and room
/// for a loaded machine.
const FAIL_BOUND: Duration = Duration::from_secs(30);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    Kill,
    StopThenResume,
    StopForever,
}

/// The node kinds, as (label in messages, process name).
const TARGETS: [(&str, &str); 7] = [
    ("plant", "adcs-plant"),
    ("ads", "adcs-ads"),
    ("wheel-rw2", "adcs-wheel"),
    ("mtq", "adcs-mtq"),
    ("modes", "adcs-modes"),
    ("recorder", "adcs-recorder"),
    ("launcher", "adcs"),
];

fn trials() -> usize {
    std::env::var("ADCS_FAULT_TRIALS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1)
}

/// splitmix64: the seeded injection times.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adcs-fault-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// roll30 shortened to `DURATION_S` (its timeline has no event after 300 s that matters here).
fn scenario(dir: &Path) -> String {
    let text = std::fs::read_to_string(common::scenario("roll30.toml")).unwrap();
    let mut out = String::new();
    let mut in_timeline_past_end = false;
    for l in text.lines() {
        if l.trim_start().starts_with("[[timeline]]") {
            in_timeline_past_end = false;
        }
        if let Some(t) = l.trim().strip_prefix("t_s = ")
            && t.parse::<f64>().is_ok_and(|t| t > DURATION_S)
        {
            in_timeline_past_end = true;
        }
        if l.trim_start().starts_with("duration_s") {
            out.push_str(&format!("duration_s = {DURATION_S:?}\n"));
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    assert!(
        !in_timeline_past_end,
        "roll30 has events past {DURATION_S} s"
    );
    let path = dir.join("roll30-short.toml");
    std::fs::write(&path, out).unwrap();
    path.to_string_lossy().to_string()
}

fn launch(scenario: &str, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_adcs"))
        .args(["run", scenario, "--transport", "ipc", "--speed", SPEED])
        .args(["--watchdog-s", &WATCHDOG_S.to_string()])
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `pid (comm) state ppid …` of `/proc/<pid>/stat`.
fn stat_of(pid: u32) -> Option<(String, u32)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let (open, close) = (stat.find('(')?, stat.rfind(')')?);
    let ppid = stat[close + 2..].split(' ').nth(1)?.parse().ok()?;
    Some((stat[open + 1..close].to_string(), ppid))
}

/// The children of `parent` named `comm` (for a wheel: the one running `--wheel rw2`).
fn child_named(parent: u32, comm: &str) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let (name, ppid) = stat_of(pid)?;
        if name != comm || ppid != parent {
            return None;
        }
        if comm == "adcs-wheel" {
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let args: Vec<&[u8]> = cmd.split(|b| *b == 0).collect();
            if !args
                .windows(2)
                .any(|a| a[0] == b"--wheel" && a[1] == b"rw2")
            {
                return None;
            }
        }
        Some(pid)
    })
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

fn runs_dir() -> PathBuf {
    // SAFETY: geteuid has no preconditions.
    PathBuf::from(format!("/tmp/adcs-{}/runs.d", unsafe { libc::geteuid() }))
}

/// The run id that launcher `pid` registered.
fn registered_run(pid: u32) -> Option<String> {
    std::fs::read_dir(runs_dir()).ok()?.flatten().find_map(|e| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.path()).ok()?).ok()?;
        (v["pid"].as_u64() == Some(u64::from(pid)))
            .then(|| v["run_id"].as_str().map(String::from))?
    })
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: kill has no memory effects; the pid is a process of this test's run.
    unsafe {
        libc::kill(pid as libc::pid_t, sig);
    }
}

/// Waits up to `limit` for `child`; kills it (and fails the trial) past that.
fn wait_for(child: &mut Child, limit: Duration, what: &str) -> std::process::Output {
    let start = Instant::now();
    let mut timed_out = false;
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            timed_out = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // Piped output may exceed the pipe buffer only for very long runs; these are short.
    let mut stdout = Vec::new();
    let mut stderr = Vec::new();
    use std::io::Read;
    if let Some(mut o) = child.stdout.take() {
        o.read_to_end(&mut stdout).unwrap();
    }
    if let Some(mut e) = child.stderr.take() {
        e.read_to_end(&mut stderr).unwrap();
    }
    let out = std::process::Output {
        status: child.wait().unwrap(),
        stdout,
        stderr,
    };
    assert!(
        !timed_out,
        "{what}: the launcher did not end within {limit:?}\n{}",
        describe(&[], &out)
    );
    out
}

/// The recording read by the checked reader behind `adcs export|replay|report`, message by
/// message up to its end; returns the messages read. A finalised file must read to its footer.
/// A recorder killed with `kill -9` cannot finalise its file (`torn_end_allowed`): it must read
/// up to its last closed chunk (one every `CHUNK_STEPS` recorded steps), say where it stops,
/// and hold messages if the run got that far (`steps_reached`: `u64::MAX` when the fault was
/// injected late enough for a closed chunk, see the trials' delays).
fn recording_readable(mcap: &Path, torn_end_allowed: bool, steps_reached: u64) -> u64 {
    let read = adcs_recording::mcap_read::read_mcap(mcap, &mut |_| Ok(()))
        .unwrap_or_else(|e| panic!("{}: does not read: {e}", mcap.display()));
    match &read.truncated {
        None => {}
        Some(why) if torn_end_allowed => {
            eprintln!(
                "recording of a killed recorder: {} messages, {} chunks; {why}",
                read.messages, read.chunks_checked
            );
            assert!(why.contains("readable up to byte "), "{why}");
            // The recorder may be up to a subscriber buffer (64 steps) behind the plant,
            // whose steps `summary.json` counts, and loses its open chunk.
            let chunk = adcs_recording::format::CHUNK_STEPS;
            if steps_reached > chunk + 64 {
                assert!(
                    read.messages > 0,
                    "{}: 0 readable messages after {steps_reached} steps: {why}",
                    mcap.display()
                );
            }
        }
        Some(why) => panic!("{}: not finalised: {why}", mcap.display()),
    }
    read.messages
}

/// The steps `summary.json` says the run reached.
fn steps_reached(dir: &Path) -> u64 {
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default(),
    )
    .unwrap_or_default();
    s["steps"].as_u64().unwrap_or(0)
}

/// Nothing of run `run_id` is left: processes, shared memory, registry entry.
fn assert_nothing_left(run_id: &str, what: &str) {
    let start = Instant::now();
    while !processes_of_run(run_id).is_empty() && start.elapsed() < Duration::from_secs(15) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(
        processes_of_run(run_id),
        Vec::<u32>::new(),
        "{what}: processes"
    );
    let prefix = format!("adcs_{run_id}_");
    let shm: Vec<String> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with(&prefix))
        .collect();
    assert_eq!(shm, Vec::<String>::new(), "{what}: shared memory");
    assert!(
        !runs_dir().join(format!("{run_id}.json")).exists(),
        "{what}: registry entry"
    );
    assert!(
        !runs_dir().join(format!("{run_id}.toml")).exists(),
        "{what}: scenario copy"
    );
}

fn same_files(a: &Path, b: &Path, what: &str) {
    for file in ["timeseries.csv", "run.mcap"] {
        let x = std::fs::read(a.join(file)).unwrap();
        let y = std::fs::read(b.join(file)).unwrap();
        assert!(!x.is_empty(), "{what}: {file} is empty");
        assert!(x == y, "{file} differs from the undisturbed run: {what}");
    }
}

/// One trial: launch, wait `delay`, inject `fault` into `target`, check the outcome.
fn trial(
    scn: &str,
    baseline: &Path,
    target: (&str, &str),
    fault: Fault,
    delay: Duration,
    n: usize,
) {
    let what = format!("{fault:?} of {} after {delay:?} (trial {n})", target.0);
    eprintln!("fault trial: {what}");
    let dir = out_dir(&format!("{}-{fault:?}-{n}", target.0));
    let mut child = launch(scn, &dir);
    let launcher = child.id();
    let start = Instant::now();
    // The target process (the launcher is the child itself).
    let pid = loop {
        let found = if target.1 == "adcs" {
            Some(launcher)
        } else {
            child_named(launcher, target.1)
        };
        if let Some(p) = found
            && registered_run(launcher).is_some()
        {
            break p;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "{what}: the node never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let run_id = registered_run(launcher).unwrap();
    if target.1 == "adcs-recorder" || target.1 == "adcs-wheel" {
        // Into the recorder only once it has closed its first chunk (and flushed its first
        // metrics), whatever the machine's load: what it wrote must then be readable. Into a
        // wheel only then too: the run is past step 0 (a wheel that dies before step 0 has
        // completed fails the run at once, named first: a set-up failure, tests/python.rs).
        let header_and_metadata = 4096;
        while std::fs::metadata(dir.join("run.mcap")).map_or(0, |m| m.len()) < header_and_metadata {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "{what}: no chunk written"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    std::thread::sleep(delay);
    let injected = Instant::now();
    match fault {
        Fault::Kill => signal(pid, libc::SIGKILL),
        Fault::StopThenResume => {
            signal(pid, libc::SIGSTOP);
            std::thread::sleep(SHORT_STOP);
            signal(pid, libc::SIGCONT);
        }
        Fault::StopForever => {
            signal(pid, libc::SIGSTOP);
            if target.1 == "adcs" {
                // A stopped launcher cannot report: resume it after the watchdog has passed,
                // when the nodes have given up on it.
                std::thread::sleep(Duration::from_secs_f64(WATCHDOG_S + 4.0));
                signal(pid, libc::SIGCONT);
            }
        }
    }
    if target.1 == "adcs" && fault == Fault::Kill {
        // The nodes notice their launcher is gone and stop; the recording is finalised.
        let _ = child.wait();
        let start = Instant::now();
        while !processes_of_run(&run_id).is_empty() && start.elapsed() < FAIL_BOUND {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert_eq!(
            processes_of_run(&run_id),
            Vec::<u32>::new(),
            "{what}: orphan nodes"
        );
        recording_readable(&dir.join("run.mcap"), false, 0);
        // The next `adcs ps` collects the dead run's entry and resources.
        let ps = common::run(&["ps"]);
        assert!(
            String::from_utf8_lossy(&ps.stdout).contains(&format!("run {run_id}  dead")),
            "{what}: {}",
            describe(&["ps"], &ps)
        );
        assert_nothing_left(&run_id, &what);
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    let out = wait_for(&mut child, FAIL_BOUND + Duration::from_secs(10), &what);
    let elapsed = injected.elapsed();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let survives =
        fault == Fault::StopThenResume || (fault == Fault::Kill && target.1 == "adcs-wheel");
    if survives {
        assert_eq!(
            out.status.code(),
            Some(0),
            "{what}\n{}",
            describe(&[], &out)
        );
        if fault == Fault::StopThenResume {
            same_files(baseline, &dir, &what);
        } else {
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            let lost = s["membership"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m["name"] == "rw2" && m["change"] == "lost");
            assert!(lost, "{what}: rw2 not recorded lost: {s}");
        }
    } else {
        assert_eq!(
            out.status.code(),
            Some(1),
            "{what}\n{}",
            describe(&[], &out)
        );
        // If the victim died after the last step, the run may have completed: it did not here
        // (the delay is in the first half of the run).
        let line = err
            .lines()
            .find(|l| l.starts_with("error:"))
            .unwrap_or_default()
            .to_string();
        let named = if target.1 == "adcs" {
            line.contains("launcher")
        } else {
            let after = line.split("node ").nth(1).unwrap_or_default();
            after.starts_with(&format!("{} ", target.0))
        };
        assert!(
            named,
            "{what}: the error does not name {} first: {line}\n{err}",
            target.0
        );
        assert!(
            elapsed < FAIL_BOUND + Duration::from_secs_f64(WATCHDOG_S),
            "{what}: failed after {elapsed:?}"
        );
        assert!(dir.join("summary.json").exists(), "{what}: no summary.json");
        // A recorder killed (by us, or by the launcher after its grace when stopped forever)
        // cannot finalise: its file reads up to its last closed chunk.
        let torn = target.1 == "adcs-recorder";
        // The recorder's faults come after its first closed chunk, so its file must hold
        // messages; `summary.json` counts the steps of the metrics it flushed (every
        // CHUNK_STEPS steps too).
        let steps = if torn { u64::MAX } else { steps_reached(&dir) };
        if torn {
            assert!(
                steps_reached(&dir) > 0,
                "{what}: summary.json counts 0 steps"
            );
        }
        let messages = recording_readable(&dir.join("run.mcap"), torn, steps);
        eprintln!("{what}: {messages} messages readable");
    }
    assert_nothing_left(&run_id, &what);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn faults_on_every_node_kind_are_survived_or_reported_naming_the_node() {
    let seed: u64 = std::env::var("ADCS_FAULT_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(17);
    let scn_dir = out_dir("scenario");
    let scn = scenario(&scn_dir);
    let baseline = out_dir("baseline");
    let mut child = launch(&scn, &baseline);
    let out = wait_for(&mut child, Duration::from_secs(120), "baseline");
    assert!(out.status.success(), "{}", describe(&[], &out));
    let mut rng = seed;
    // Every trial runs, a failed one too (its panic is caught and counted), so that a campaign
    // gives its figures: per node kind and fault, trials, passes and wall time.
    let mut tally: std::collections::BTreeMap<String, (u32, u32, Duration)> = Default::default();
    let mut failed: Vec<String> = Vec::new();
    let campaign = Instant::now();
    for n in 0..trials() {
        // `ADCS_FAULT_ONLY=recorder,launcher` runs a subset of the node kinds.
        let only = std::env::var("ADCS_FAULT_ONLY").unwrap_or_default();
        for target in TARGETS
            .into_iter()
            .filter(|t| only.is_empty() || only.split(',').any(|o| t.0.starts_with(o)))
        {
            for fault in [Fault::Kill, Fault::StopThenResume, Fault::StopForever] {
                // Inject within the first half of the 7.5 s run (after start-up; into the
                // recorder after its first closed chunk, see `trial`).
                let delay = Duration::from_millis(500 + next(&mut rng) % 3000);
                eprintln!("seed {seed}");
                let start = Instant::now();
                let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    trial(&scn, &baseline, target, fault, delay, n)
                }))
                .is_ok();
                let t = tally.entry(format!("{} {fault:?}", target.0)).or_default();
                t.0 += 1;
                t.1 += u32::from(ok);
                t.2 += start.elapsed();
                if !ok {
                    failed.push(format!(
                        "{fault:?} of {} after {delay:?} (trial {n})",
                        target.0
                    ));
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&baseline);
    let _ = std::fs::remove_dir_all(&scn_dir);
    eprintln!("fault campaign, seed {seed}: node fault trials passed mean_s");
    for (k, (trials, passed, wall)) in &tally {
        eprintln!(
            "fault campaign: {k} {trials} {passed} {:.1}",
            wall.as_secs_f64() / f64::from(*trials)
        );
    }
    eprintln!(
        "fault campaign: {} trials, {} failed, {:.0} s",
        tally.values().map(|t| t.0).sum::<u32>(),
        failed.len(),
        campaign.elapsed().as_secs_f64()
    );
    assert!(failed.is_empty(), "failed trials: {}", failed.join("; "));
}
