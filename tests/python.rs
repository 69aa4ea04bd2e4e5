//! The open bus: the Python package `python/adcs_bus` and a wheel node written in Python.
//!
//! - The committed generated module `python/adcs_bus/messages.py` equals what
//!   `adcs bus schema --python` prints (no Python needed).
//! - roll30 over ipc with wheel rw4 run by `examples/python/wheel_node.py` gives a `run.mcap`
//!   (and `timeseries.csv`) byte-identical to the in-process run; the same law moved by one ulp
//!   gives a different file; a Python wheel killed with SIGKILL is recorded as lost and the run
//!   goes on.
//!
//! The Python tests need an interpreter with `iceoryx2==0.10.0`: `$ADCS_PYTHON` (`.ci/run` makes
//! `target/py-venv` and sets it). The package is taken from this checkout (`PYTHONPATH=python`).
//! Without an interpreter they are skipped with a loud message, unless `ADCS_REQUIRE_PYTHON` is
//! set to anything but `0` (CI sets 1), where they fail.

mod common;

use common::{adcs, describe, out_dir, run};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_committed_python_schema_is_current() {
    let out = run(&["bus", "schema", "--python"]);
    let generated = String::from_utf8(out.stdout).unwrap();
    let path = repo().join("python/adcs_bus/messages.py");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        generated == committed,
        "{} is stale: regenerate it with `adcs bus schema --python > python/adcs_bus/messages.py`",
        path.display()
    );
    for needle in [
        "class AttitudeBus(ctypes.Structure):",
        "VALID_TORQUE = 0x1",
        "EVENT_ID_MAX = 255",
        "\"Truth\": ServiceSpec(\"adcs/truth\"",
    ] {
        assert!(generated.contains(needle), "{needle}");
    }
}

/// The interpreter, or `None` (skip) when there is none and CI does not require one.
fn python() -> Option<String> {
    python_with("iceoryx2")
}

/// The interpreter if it imports `modules` (comma-separated), or `None` (skip) when it does not
/// and CI does not require it.
fn python_with(modules: &str) -> Option<String> {
    let required = std::env::var("ADCS_REQUIRE_PYTHON").is_ok_and(|v| !v.is_empty() && v != "0");
    let py = std::env::var("ADCS_PYTHON").ok().filter(|p| !p.is_empty());
    let usable = py.as_ref().is_some_and(|p| {
        Command::new(p)
            .args(["-c", &format!("import {modules}")])
            .status()
            .is_ok_and(|s| s.success())
    });
    if usable {
        return py;
    }
    if required {
        panic!("ADCS_REQUIRE_PYTHON is set but $ADCS_PYTHON ({py:?}) cannot import {modules}");
    }
    let _ = std::io::Write::write_all(
        &mut std::io::stderr(),
        format!(
            "\n\n!!!!! SKIPPED a test of tests/python.rs: no $ADCS_PYTHON that imports {modules} \
             (`.ci/run` makes target/py-venv). Set ADCS_REQUIRE_PYTHON=1 to fail instead.\n\n"
        )
        .as_bytes(),
    );
    None
}

/// `scenarios/roll30.toml` with `duration_s` set, written into `dir`.
fn roll30(duration_s: f64, dir: &Path) -> String {
    let text = std::fs::read_to_string(repo().join("scenarios/roll30.toml")).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("duration_s") {
                format!("duration_s = {duration_s:?}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("roll30.toml");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().to_string()
}

/// `adcs run …` with the checkout's Python package on the path.
fn adcs_py(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_adcs"));
    c.args(args)
        .env("PYTHONPATH", repo().join("python"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn run_py(args: &[&str]) -> std::process::Output {
    let out = adcs_py(args).output().unwrap();
    assert!(out.status.success(), "{}", describe(args, &out));
    out
}

fn example(py: &str, script: &str) -> String {
    format!(
        "exec {py} {}",
        repo().join("examples/python").join(script).display()
    )
}

#[test]
fn a_python_wheel_joins_roll30_bit_for_bit_and_one_ulp_is_seen() {
    let Some(py) = python() else { return };
    let dir = out_dir("py-roll30");
    let scenario = roll30(1200.0, &dir);
    let (a, b, c) = (dir.join("inproc"), dir.join("ipc-py"), dir.join("ipc-ulp"));
    run(&["run", &scenario, "--out", &a.to_string_lossy()]);
    let exec = format!("rw4={}", example(&py, "wheel_node.py"));
    let args = [
        "run",
        &scenario,
        "--out",
        &b.to_string_lossy(),
        "--transport",
        "ipc",
        "--wheel-exec",
        &exec,
    ];
    run_py(&args);
    for file in ["run.mcap", "timeseries.csv"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(!x.is_empty());
        assert!(
            x == y,
            "{file}: the Python wheel's run differs from the in-process run"
        );
    }
    // The same law, one ulp up on every command: the recording must tell.
    let variant = dir.join("ulp_node.py");
    std::fs::write(
        &variant,
        format!(
            "import math, sys\nsys.path.insert(0, {:?})\nimport wheel_node\n\
             from adcs_bus.wheel import run_wheel\n\
             def law(*a):\n    return math.nextafter(wheel_node.dot_law(*a), math.inf)\n\
             sys.exit(run_wheel(law))\n",
            repo().join("examples/python").display().to_string()
        ),
    )
    .unwrap();
    let exec = format!("rw4=exec {py} {}", variant.display());
    let args = [
        "run",
        &scenario,
        "--out",
        &c.to_string_lossy(),
        "--transport",
        "ipc",
        "--wheel-exec",
        &exec,
    ];
    run_py(&args);
    let (x, z) = (
        std::fs::read(a.join("run.mcap")).unwrap(),
        std::fs::read(c.join("run.mcap")).unwrap(),
    );
    assert!(x != z, "a law one ulp off gave the same recording");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Processes whose parent is `pid` and whose command line mentions `needle`.
fn children_running(pid: u32, needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        let Some(close) = stat.rfind(')') else {
            continue;
        };
        let ppid: Option<u32> = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|p| p.parse().ok());
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        if ppid == Some(pid)
            && String::from_utf8_lossy(&cmdline).contains(needle)
            && let Some(p) = entry.file_name().to_str().and_then(|s| s.parse().ok())
        {
            out.push(p);
        }
    }
    out
}

#[test]
fn a_killed_python_wheel_is_recorded_as_lost() {
    let Some(py) = python() else { return };
    let dir = out_dir("py-kill");
    let scenario = roll30(600.0, &dir);
    let out = dir.join("ipc");
    // The example's law, leaving a mark once it has flown step 50: the wheel is killed
    // mid-run, never during start-up (a wheel that dies before step 0 fails the run).
    let marker = dir.join("flying");
    let wrapper = dir.join("marked_node.py");
    std::fs::write(
        &wrapper,
        format!(
            "import sys\nsys.path.insert(0, {:?})\nimport wheel_node\n\
             from adcs_bus.wheel import run_wheel\n\
             def law(att, *rest):\n    if att.step == 50:\n        open({:?}, 'w').close()\n\
             \x20   return wheel_node.dot_law(att, *rest)\n\
             sys.exit(run_wheel(law))\n",
            repo().join("examples/python").display().to_string(),
            marker.display().to_string()
        ),
    )
    .unwrap();
    let exec = format!("rw4=exec {py} {}", wrapper.display());
    // Paced, so the wheel is surely still running when it is killed.
    let args = [
        "run",
        &scenario,
        "--out",
        &out.to_string_lossy(),
        "--transport",
        "ipc",
        "--speed",
        "200",
        "--wheel-exec",
        &exec,
    ];
    let child = adcs_py(&args).spawn().unwrap();
    let pid = child.id();
    let start = Instant::now();
    while !marker.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the Python wheel never reached step 50"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let victim = *children_running(pid, "marked_node.py")
        .first()
        .expect("the Python wheel's process");
    assert!(
        Command::new("kill")
            .args(["-KILL", &victim.to_string()])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", describe(&args, &o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("wheel-rw4 (pid {victim}) was killed by signal 9")),
        "{err}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let lost: Vec<(u64, String)> = s["membership"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["wheel_id"].as_u64().unwrap(),
                m["change"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(lost, [(4, "lost".to_string())], "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_wheel_exec_for_an_unknown_wheel_is_bad_input() {
    let args = [
        "run",
        "--transport",
        "ipc",
        "--wheel-exec",
        "rw9=true",
        "--out",
        "/nonexistent/x",
    ];
    let o = adcs(&args);
    assert_eq!(o.status.code(), Some(2), "{}", describe(&args, &o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rw9"));
    let args = ["run", "--wheel-exec", "rw1=true", "--out", "/nonexistent/x"];
    let o = adcs(&args);
    assert_eq!(o.status.code(), Some(2), "{}", describe(&args, &o));
}

/// Compares, in Python, every CDR channel of a recording as `examples/python/read_recording.py`
/// loads it (the MCAP project's `mcap-ros2-support` decoding the `adcs/msg/*` schemas stored in
/// the file) with `adcs export --topic` of the same channel: every message, every field, every
/// bit (floats by `float.hex`). Prints `ok CHANNELS MESSAGES`.
const COMPARE_WITH_EXPORT: &str = r#"
import importlib.util, json, math, os, sys
spec = importlib.util.spec_from_file_location("read_recording", sys.argv[1])
rr = importlib.util.module_from_spec(spec); spec.loader.exec_module(rr)
mcap_path, export_dir = sys.argv[2], sys.argv[3]
topics = [l.strip() for l in open(os.path.join(export_dir, "topics.txt")) if l.strip()]
run = rr.load(mcap_path)
if sorted(run) != sorted(topics):
    sys.exit(f"channels: python {sorted(run)} != adcs export {sorted(topics)}")
def same(a, b):
    if isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if b is None:  # serde_json writes NaN as null
        return isinstance(a, float) and math.isnan(a)
    if isinstance(b, float) or isinstance(a, float):
        return float(a).hex() == float(b).hex()
    return int(a) == int(b)
n = 0
for topic in topics:
    rows = [json.loads(l) for l in open(os.path.join(export_dir, topic.strip("/").replace("/", "_") + ".jsonl"))]
    fields = run[topic]
    if len(fields["step"]) != len(rows):
        sys.exit(f"{topic}: python {len(fields['step'])} messages, adcs export {len(rows)}")
    for i, row in enumerate(rows):
        for key, want in row.items():
            got = fields[key.lstrip("_")][i].tolist()
            if not same(got, want):
                sys.exit(f"{topic} message {i} field {key}: python {got!r}, adcs export {want!r}")
        n += 1
print(f"ok {len(topics)} {n}")
"#;

#[test]
fn python_reads_every_bus_channel_of_the_fixtures_as_adcs_export_does() {
    let Some(py) = python_with("mcap, mcap_ros2, numpy") else {
        return;
    };
    let dir = out_dir("py-read");
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("compare.py");
    std::fs::write(&script, COMPARE_WITH_EXPORT).unwrap();
    // roll30: four wheels; wheel_removal: a membership channel and a wheel that leaves.
    for name in ["roll30", "wheel_removal"] {
        let mcap = repo().join("tests/fixtures").join(format!("{name}.mcap"));
        let mcap = mcap.to_string_lossy().to_string();
        let export_dir = dir.join(name);
        std::fs::create_dir_all(&export_dir).unwrap();
        let list = String::from_utf8(run(&["export", &mcap]).stdout).unwrap();
        let mut topics = String::new();
        for line in list.lines().skip(1) {
            let mut cols = line.split(',');
            let (Some(topic), Some(schema)) = (cols.next(), cols.next()) else {
                continue;
            };
            if !schema.starts_with("adcs/msg/") {
                continue; // the JSON views and node log
            }
            let jsonl = run(&["export", &mcap, "--topic", topic]).stdout;
            let file = format!("{}.jsonl", topic.trim_matches('/').replace('/', "_"));
            std::fs::write(export_dir.join(file), jsonl).unwrap();
            let _ = writeln!(topics, "{topic}");
        }
        std::fs::write(export_dir.join("topics.txt"), &topics).unwrap();
        let out = Command::new(&py)
            .arg(&script)
            .arg(repo().join("examples/python/read_recording.py"))
            .arg(&mcap)
            .arg(&export_dir)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {}{}",
            stdout,
            String::from_utf8_lossy(&out.stderr)
        );
        let counts: Vec<usize> = stdout
            .trim()
            .strip_prefix("ok ")
            .unwrap_or_default()
            .split(' ')
            .filter_map(|x| x.parse().ok())
            .collect();
        let channels = topics.lines().count();
        assert!(channels >= 15, "{name}: only {channels} bus channels");
        assert_eq!(counts.first(), Some(&channels), "{name}: {stdout}");
        assert!(
            counts.get(1).is_some_and(|n| *n > 400 * 10),
            "{name}: {stdout}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A wheel command that cannot start (here it exits at once) fails the run within seconds,
/// naming the wheel first, instead of the other nodes waiting for its ports until the watchdog.
#[test]
fn a_wheel_that_cannot_start_fails_the_run_at_once_naming_it() {
    let dir = out_dir("py-nostart");
    let scenario = roll30(300.0, &dir);
    let out = dir.join("ipc");
    let args = [
        "run",
        &scenario,
        "--out",
        &out.to_string_lossy(),
        "--transport",
        "ipc",
        "--watchdog-s",
        "60",
        "--wheel-exec",
        "rw4=echo this wheel does not start >&2; exit 7",
    ];
    let start = Instant::now();
    let o = adcs(&args);
    let took = start.elapsed();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&args, &o));
    let err = String::from_utf8_lossy(&o.stderr);
    let first = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
    assert!(
        first.contains("node wheel-rw4") && first.contains("before the run completed step 0"),
        "{err}"
    );
    assert!(err.contains("this wheel does not start"), "{err}");
    assert!(took < Duration::from_secs(30), "took {took:?}: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A monitor on the taps prints the live attitude error of a paced run; a second monitor,
/// stopped (SIGSTOP) for the whole run, cannot hold it back: the run ends in time and its
/// `run.mcap` is byte-identical to the in-process run's.
#[test]
fn monitors_watch_a_live_run_and_a_stopped_one_cannot_hold_it_back() {
    let Some(py) = python() else { return };
    let dir = out_dir("py-monitor");
    let scenario = roll30(300.0, &dir);
    let (a, b) = (dir.join("inproc"), dir.join("ipc"));
    run(&["run", &scenario, "--out", &a.to_string_lossy()]);
    let args = [
        "run",
        &scenario,
        "--out",
        &b.to_string_lossy(),
        "--transport",
        "ipc",
        "--speed",
        "60",
    ];
    let launcher = adcs_py(&args).spawn().unwrap();
    let monitor = |every: &str| {
        Command::new(&py)
            .arg(repo().join("examples/python/monitor.py"))
            .args([
                "--out",
                &b.to_string_lossy(),
                "--wait-s",
                "30",
                "--every-s",
                every,
            ])
            .env("PYTHONPATH", repo().join("python"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let watcher = monitor("30");
    let mut frozen = monitor("1");
    // Freeze the second monitor once it reads the taps (its first line), for the rest of the run.
    let mut first = String::new();
    {
        use std::io::BufRead;
        let out = frozen.stdout.take().unwrap();
        let mut lines = std::io::BufReader::new(out);
        while !first.contains("pointing error") {
            first.clear();
            if lines.read_line(&mut first).unwrap_or(0) == 0 {
                break;
            }
        }
        std::mem::forget(lines); // keep the pipe open: the frozen monitor must not die of SIGPIPE
    }
    assert!(
        first.contains("pointing error"),
        "the second monitor never read the taps"
    );
    let signal = |sig: &str, pid: u32| {
        Command::new("kill")
            .args([sig, &pid.to_string()])
            .status()
            .unwrap()
            .success()
    };
    assert!(signal("-STOP", frozen.id()));
    let start = Instant::now();
    let o = launcher.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", describe(&args, &o));
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "the run took {:?} beside a stopped monitor",
        start.elapsed()
    );
    assert!(signal("-CONT", frozen.id()));
    let w = watcher.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&w.stdout);
    assert!(
        w.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&w.stderr)
    );
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("pointing error"))
        .collect();
    assert!(lines.len() >= 3, "{text}");
    assert!(frozen.wait().unwrap().success());
    let (x, y) = (
        std::fs::read(a.join("run.mcap")).unwrap(),
        std::fs::read(b.join("run.mcap")).unwrap(),
    );
    assert!(
        !x.is_empty() && x == y,
        "the monitored ipc run differs from the in-process run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
