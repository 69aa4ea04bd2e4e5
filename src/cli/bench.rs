//! `adcs bench`: whole-run throughput of both transports, beside Basilisk and the iceoryx2 floor,
//! measured in one invocation.
//!
//! # Method (BENCHMARKS.md has the figures)
//! For each scenario (default: the embedded `scenarios/bench_rw_pd.toml`, then
//! `scenarios/infante_mission.toml` when that file exists), `--repeat` rounds, each round in this
//! order so that a background load (five engineers compiling on two cores) hits every contender
//! alike and ratios are taken pair by pair within one round:
//! 1. Basilisk (`rw_pd_scenario.py` of the same workload, only for the benchmark scenario and only
//!    when its venv exists): its own `wall_run_s` (set-up and Python imports excluded);
//! 2. `engine`: the in-process engine of this process with no observer (no recording, no metrics):
//!    the cost of the models and nodes alone;
//! 3. `inproc`: a fresh `adcs run --transport inproc` (recording and metrics on);
//! 4. `ipc`: a fresh `adcs run --transport ipc` (every node its own process, recording on);
//! 5. `chain`: the raw iceoryx2 event ring ([`adcs_bus::chain`]) with as many processes as the ipc
//!    run had, 5000 rounds: the floor of lockstep with that process count.
//!
//! `adcs run` wall times are the engine's own clock from the first step to the last
//! (`summary.json`), so process start-up is excluded on both sides. Peak and last RSS come from
//! `/proc/<pid>/status` (`VmHWM`, `VmRSS`) of the run process and each of its child processes,
//! sampled every 100 ms (a process's last sample before it exits is its steady RSS). The per-step
//! bus overhead is `(ipc wall − inproc wall) / steps` of the same round; it is compared with the
//! median chain round of the same round.
//!
//! # Limitations
//! Wall-clock figures on a shared machine: quote the ratios of one round, not absolute times.

use super::{Failure, write_line};
use adcs_runtime::{Engine, Observer, StepMessages};
use adcs_scenario::Scenario;
use clap::Args;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// The benchmark scenario, embedded so that `adcs bench` runs from anywhere.
const BENCH_SCENARIO: &str = include_str!("../../scenarios/bench_rw_pd.toml");
const BENCH_SCENARIO_NAME: &str = "scenarios/bench_rw_pd.toml";
const MISSION_SCENARIO: &str = "scenarios/infante_mission.toml";
/// Warm-up rounds of the event chain, not timed.
const CHAIN_WARMUP: u64 = 500;
/// How often the RSS of the run's processes is sampled.
const RSS_PERIOD: Duration = Duration::from_millis(100);

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scenarios (default: the embedded scenarios/bench_rw_pd.toml, then
    /// scenarios/infante_mission.toml when it exists).
    scenarios: Vec<PathBuf>,
    /// Rounds (each: Basilisk, engine, inproc, ipc, chain); medians and per-round ratios are
    /// reported.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Simulated duration of every scenario in seconds (default: each scenario's own).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Timed rounds of the raw event chain.
    #[arg(long, default_value_t = 5000)]
    chain_rounds: u64,
    /// Do not run Basilisk even when its venv exists.
    #[arg(long)]
    no_basilisk: bool,
    /// The python of a venv with Basilisk (PyPI bsk 2.12.1). Default: `VENV`/bin/python, else
    /// the first of `BASILISK_BENCH_DIR`/.venv-bsk, `target/bsk-venv` of this build,
    /// ./.venv-bsk, ../shared/bench/basilisk/.venv-bsk.
    #[arg(long, value_name = "PYTHON")]
    basilisk_python: Option<PathBuf>,
    /// Basilisk's benchmark script (default: `BASILISK_BENCH_DIR`/rw_pd_scenario.py, else the
    /// copy of bench/basilisk/rw_pd_scenario.py built into adcs).
    #[arg(long, value_name = "SCRIPT")]
    basilisk_script: Option<PathBuf>,
    /// Do not run the ipc transport (and the chain).
    #[arg(long)]
    no_ipc: bool,
    /// How the ipc run's nodes wait (`adcs run --wait`): block, spin or hybrid.
    #[arg(long, default_value = "block", value_parser = adcs_bus::WaitStrategy::parse)]
    wait: adcs_bus::WaitStrategy,
    /// Internal: this process is a member of the event ring.
    #[arg(long, hide = true)]
    chain_member: bool,
}

fn median(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One scenario to benchmark.
struct Case {
    /// Name for the report.
    label: String,
    /// The scenario file the runs read (a copy in the work directory).
    file: PathBuf,
    scenario: Scenario,
    /// Basilisk runs the same workload.
    basilisk_twin: bool,
}

/// Memory of one process \[kB\].
#[derive(Debug, Clone, Default)]
struct ProcMem {
    name: String,
    hwm_kb: u64,
    rss_kb: u64,
}

/// Reads `Name`, `VmHWM` and `VmRSS` of a process.
fn read_mem(pid: u32) -> Option<ProcMem> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let mut m = ProcMem::default();
    for line in text.lines() {
        let kb = |l: &str| {
            l.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0)
        };
        if let Some(n) = line.strip_prefix("Name:") {
            m.name = n.trim().to_string();
        } else if line.starts_with("VmHWM:") {
            m.hwm_kb = kb(line);
        } else if line.starts_with("VmRSS:") {
            m.rss_kb = kb(line);
        }
    }
    Some(m)
}

/// Direct children of a process (from `/proc/<pid>/task/*/children`).
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    if let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) {
        for t in tasks.flatten() {
            if let Ok(text) = std::fs::read_to_string(t.path().join("children")) {
                out.extend(
                    text.split_whitespace()
                        .filter_map(|p| p.parse::<u32>().ok()),
                );
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// A finished child process with the memory of it and of its children, by pid.
struct Watched {
    status: std::process::ExitStatus,
    /// pid → last sample; the root process first.
    mem: BTreeMap<u32, ProcMem>,
    root: u32,
}

impl Watched {
    fn children(&self) -> impl Iterator<Item = &ProcMem> {
        self.mem
            .iter()
            .filter(move |(pid, _)| **pid != self.root)
            .map(|(_, m)| m)
    }
    fn max_hwm_kb(&self) -> u64 {
        self.mem.values().map(|m| m.hwm_kb).max().unwrap_or(0)
    }
}

/// Runs a command to its end while sampling the memory of it and its children.
/// Its standard output goes to `stdout` (discarded when `None`), its standard error to `stderr`.
fn run_watched(
    cmd: &mut Command,
    stdout: Option<std::fs::File>,
    stderr: &Path,
) -> Result<Watched, Failure> {
    let err = std::fs::File::create(stderr)
        .map_err(|e| Failure::Run(format!("{}: {e}", stderr.display())))?;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(stdout.map_or_else(Stdio::null, Stdio::from))
        .stderr(err)
        .spawn()
        .map_err(|e| Failure::Run(format!("starting {cmd:?}: {e}")))?;
    let root = child.id();
    let mut mem: BTreeMap<u32, ProcMem> = BTreeMap::new();
    let mut wait = Duration::from_millis(20);
    loop {
        std::thread::sleep(wait);
        wait = RSS_PERIOD;
        // Sample before reaping: a reaped root takes its children's entries with it.
        for pid in std::iter::once(root).chain(children_of(root)) {
            if let Some(m) = read_mem(pid)
                && m.hwm_kb > 0
            {
                mem.insert(pid, m);
            }
        }
        match child.try_wait() {
            Ok(Some(status)) => return Ok(Watched { status, mem, root }),
            Ok(None) => {}
            Err(e) => return Err(Failure::Run(format!("waiting for {cmd:?}: {e}"))),
        }
    }
}

/// One `adcs run` of a case.
struct RunResult {
    steps: u64,
    wall_s: f64,
    final_error_deg: f64,
    watched: Watched,
}

fn adcs_run(
    exe: &Path,
    case: &Case,
    transport: &str,
    wait: adcs_bus::WaitStrategy,
    out: &Path,
) -> Result<RunResult, Failure> {
    std::fs::create_dir_all(out).map_err(|e| Failure::Run(format!("{}: {e}", out.display())))?;
    let stderr = out.join("stderr.txt");
    let watched = run_watched(
        Command::new(exe)
            .arg("run")
            .arg(&case.file)
            .args(["--transport", transport, "--wait", wait.name(), "--out"])
            .arg(out),
        None,
        &stderr,
    )?;
    if !watched.status.success() {
        let text = std::fs::read_to_string(&stderr).unwrap_or_default();
        return Err(Failure::Run(format!(
            "{}: adcs run --transport {transport} failed ({}): {}",
            case.label,
            watched.status,
            text.trim()
        )));
    }
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
    let steps = v["steps"].as_u64().unwrap_or(0);
    let wall_s = v["wall_time_s"].as_f64().unwrap_or(f64::NAN);
    let final_error_deg = v["pointing_error"]["final_deg"]
        .as_f64()
        .unwrap_or(f64::NAN);
    Ok(RunResult {
        steps,
        wall_s,
        final_error_deg,
        watched,
    })
}

/// An observer that does nothing: the engine's own cost.
struct Discard;

impl Observer for Discard {
    fn on_step(&mut self, _: &StepMessages<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// CPU time of this process \[s\] (`CLOCK_PROCESS_CPUTIME_ID`): unlike wall time, it does not
/// count the time the scheduler gave to the other engineers' compilers.
fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `clock_gettime` writes one `timespec` through a valid pointer to a local.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        f64::NAN
    }
}

/// The engine of a case in this process with no observer: (steps, wall time, CPU time \[s\]).
fn engine_only(case: &Case) -> Result<(u64, f64, f64), Failure> {
    let mut engine =
        Engine::new(&case.scenario).map_err(|e| Failure::Input(format!("{}: {e}", case.label)))?;
    let stop = AtomicBool::new(false);
    let (start, cpu0) = (Instant::now(), process_cpu_s());
    let steps = engine
        .run(&mut Discard, &stop)
        .map_err(|e| Failure::Run(format!("{}: {e}", case.label)))?;
    Ok((steps, start.elapsed().as_secs_f64(), process_cpu_s() - cpu0))
}

/// Basilisk's reference script (`bench/basilisk/rw_pd_scenario.py`), embedded so that `adcs
/// bench` runs it from any build directory; written to the bench's work directory when used.
const BASILISK_SCRIPT: &str = include_str!("../../bench/basilisk/rw_pd_scenario.py");
/// The script's file name in the work directory and in `BASILISK_BENCH_DIR`.
const BASILISK_SCRIPT_NAME: &str = "rw_pd_scenario.py";

/// Where a Basilisk interpreter and script come from (`--basilisk-python`, `--basilisk-script`,
/// the environment and the places tried by default), kept apart from the process so that the
/// search is testable.
struct BasiliskSearch<'a> {
    python_flag: Option<&'a Path>,
    script_flag: Option<&'a Path>,
    /// `VENV`: a venv with `bsk` installed.
    venv: Option<PathBuf>,
    /// `BASILISK_BENCH_DIR`: a directory with the script and, maybe, `.venv-bsk`.
    bench_dir: Option<PathBuf>,
    /// The running `adcs` (its build directory holds `target/bsk-venv` two levels up).
    exe: &'a Path,
    /// The current directory (`.venv-bsk` and `../shared/bench/basilisk/.venv-bsk` below it).
    cwd: &'a Path,
}

/// The Basilisk to run: its interpreter, and its script (`None`: the embedded copy).
#[derive(Debug, PartialEq)]
struct BasiliskFound {
    python: PathBuf,
    script: Option<PathBuf>,
}

impl BasiliskSearch<'_> {
    /// Venvs tried in order when neither `--basilisk-python` nor `VENV` names one.
    fn default_venvs(&self) -> Vec<PathBuf> {
        let mut v = Vec::new();
        if let Some(d) = &self.bench_dir {
            v.push(d.join(".venv-bsk"));
        }
        // `target/release/adcs` → `target/bsk-venv` (where docs/benchmarks put it).
        if let Some(target) = self.exe.parent().and_then(Path::parent) {
            v.push(target.join("bsk-venv"));
        }
        v.push(self.cwd.join(".venv-bsk"));
        v.push(self.cwd.join("../shared/bench/basilisk/.venv-bsk"));
        v.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/bench/basilisk/.venv-bsk"));
        v
    }

    /// `Ok(None)`: no Basilisk anywhere tried (the bench runs without it). An explicit flag or
    /// `VENV` that names nothing usable is an input error, not a silent skip.
    fn find(&self) -> Result<Option<BasiliskFound>, Failure> {
        let script = match (self.script_flag, &self.bench_dir) {
            (Some(s), _) if s.is_file() => Some(s.to_path_buf()),
            (Some(s), _) => {
                return Err(Failure::Input(format!(
                    "--basilisk-script {}: not a file; expected Basilisk's rw_pd_scenario.py",
                    s.display()
                )));
            }
            (None, Some(d)) if d.join(BASILISK_SCRIPT_NAME).is_file() => {
                Some(d.join(BASILISK_SCRIPT_NAME))
            }
            (None, _) => None,
        };
        if let Some(p) = self.python_flag {
            return if p.is_file() {
                Ok(Some(BasiliskFound {
                    python: p.to_path_buf(),
                    script,
                }))
            } else {
                Err(Failure::Input(format!(
                    "--basilisk-python {}: not a file; expected the python of a venv with bsk \
                     2.12.1 (e.g. target/bsk-venv/bin/python)",
                    p.display()
                )))
            };
        }
        if let Some(venv) = &self.venv {
            let python = venv.join("bin/python");
            return if python.is_file() {
                Ok(Some(BasiliskFound { python, script }))
            } else {
                Err(Failure::Input(format!(
                    "VENV={}: {} is not a file; expected a venv with bsk 2.12.1",
                    venv.display(),
                    python.display()
                )))
            };
        }
        Ok(self
            .default_venvs()
            .into_iter()
            .map(|v| v.join("bin/python"))
            .find(|p| p.is_file())
            .map(|python| BasiliskFound { python, script }))
    }
}

/// Finds Basilisk for `adcs bench` (see [`BasiliskSearch`]) and resolves its script: the one
/// given, or the embedded copy written into `work`.
fn basilisk(
    args: &BenchArgs,
    exe: &Path,
    work: &Path,
) -> Result<Option<(PathBuf, PathBuf)>, Failure> {
    let cwd = std::env::current_dir().unwrap_or_default();
    let search = BasiliskSearch {
        python_flag: args.basilisk_python.as_deref(),
        script_flag: args.basilisk_script.as_deref(),
        venv: std::env::var_os("VENV").map(PathBuf::from),
        bench_dir: std::env::var_os("BASILISK_BENCH_DIR").map(PathBuf::from),
        exe,
        cwd: &cwd,
    };
    let Some(found) = search.find()? else {
        return Ok(None);
    };
    let script = match found.script {
        Some(s) => s,
        None => {
            let s = work.join(BASILISK_SCRIPT_NAME);
            std::fs::write(&s, BASILISK_SCRIPT)
                .map_err(|e| Failure::Run(format!("{}: {e}", s.display())))?;
            s
        }
    };
    Ok(Some((found.python, script)))
}

/// One Basilisk run: (steps, steps/s, CPU time of the run \[s\], final error \[deg\], peak RSS
/// \[kB\]).
fn basilisk_run(
    python: &Path,
    script: &Path,
    scenario: &Scenario,
    out: &Path,
) -> Result<(u64, f64, f64, f64, u64), Failure> {
    std::fs::create_dir_all(out).map_err(|e| Failure::Run(format!("{}: {e}", out.display())))?;
    let stdout = out.join("stdout.txt");
    let file = std::fs::File::create(&stdout)
        .map_err(|e| Failure::Run(format!("{}: {e}", stdout.display())))?;
    let sim = &scenario.simulation;
    let hours = scenario.steps() as f64 * sim.dt_s / 3600.0;
    let mut cmd = Command::new(python);
    cmd.arg(script)
        .args(["--hours", &hours.to_string(), "--dt", &sim.dt_s.to_string()])
        .arg("--json")
        .env("TZ", "UTC");
    let watched = run_watched(&mut cmd, Some(file), &out.join("stderr.txt"))?;
    let text = std::fs::read_to_string(&stdout).unwrap_or_default();
    if !watched.status.success() {
        return Err(Failure::Run(format!(
            "Basilisk {} failed ({}): {}",
            script.display(),
            watched.status,
            std::fs::read_to_string(out.join("stderr.txt"))
                .unwrap_or_default()
                .trim()
        )));
    }
    let json = text
        .lines()
        .find_map(|l| l.strip_prefix("JSON "))
        .ok_or_else(|| Failure::Run(format!("Basilisk printed no JSON line: {text}")))?;
    let v: serde_json::Value =
        serde_json::from_str(json).map_err(|e| Failure::Run(format!("Basilisk JSON line: {e}")))?;
    Ok((
        v["steps"].as_u64().unwrap_or(0),
        v["steps_per_s"].as_f64().unwrap_or(f64::NAN),
        v["cpu_run_s"].as_f64().unwrap_or(f64::NAN),
        v["final_err_deg"].as_f64().unwrap_or(f64::NAN),
        watched.max_hwm_kb(),
    ))
}

/// Replaces `duration_s` of `[simulation]` in a scenario text.
fn with_duration(text: &str, duration_s: f64) -> Option<String> {
    let mut in_simulation = false;
    let mut done = false;
    let mut out = String::with_capacity(text.len() + 16);
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('[') {
            in_simulation = t.starts_with("[simulation]");
        }
        if in_simulation && !done && t.starts_with("duration_s") && t.contains('=') {
            out.push_str(&format!("duration_s = {duration_s:?}"));
            done = true;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    done.then_some(out)
}

fn load_cases(args: &BenchArgs, work: &Path) -> Result<Vec<Case>, Failure> {
    let mut sources: Vec<(String, String)> = Vec::new();
    if args.scenarios.is_empty() {
        sources.push((
            format!("{BENCH_SCENARIO_NAME} (embedded)"),
            BENCH_SCENARIO.to_string(),
        ));
        let mission = [
            PathBuf::from(MISSION_SCENARIO),
            Path::new(env!("CARGO_MANIFEST_DIR")).join(MISSION_SCENARIO),
        ]
        .into_iter()
        .find(|p| p.is_file());
        if let Some(p) = mission {
            let text = std::fs::read_to_string(&p)
                .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?;
            sources.push((MISSION_SCENARIO.to_string(), text));
        }
    } else {
        for p in &args.scenarios {
            let text = std::fs::read_to_string(p)
                .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?;
            sources.push((p.display().to_string(), text));
        }
    }
    let mut cases = Vec::new();
    for (i, (label, mut text)) in sources.into_iter().enumerate() {
        if let Some(d) = args.duration_s {
            text = with_duration(&text, d).ok_or_else(|| {
                Failure::Input(format!(
                    "{label}: simulation.duration_s: not found; --duration-s needs it"
                ))
            })?;
        }
        let scenario = Scenario::parse(&label, &text).map_err(|e| Failure::Input(e.to_string()))?;
        let file = work.join(format!("scenario-{i}.toml"));
        std::fs::write(&file, &text)
            .map_err(|e| Failure::Run(format!("{}: {e}", file.display())))?;
        let basilisk_twin = label.contains("bench_rw_pd.toml");
        cases.push(Case {
            label,
            file,
            scenario,
            basilisk_twin,
        });
    }
    Ok(cases)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into())
}

fn mb(kb: u64) -> f64 {
    kb as f64 / 1024.0
}

/// Runs the command.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    if args.chain_member {
        return match adcs_bus::chain::run_member_from_env() {
            Some(r) => r.map_err(Failure::Run),
            None => Err(Failure::Input(format!(
                "--chain-member is internal: {} is not set",
                adcs_bus::chain::CHILD_ENV
            ))),
        };
    }
    if args.repeat == 0 {
        return Err(Failure::Input("--repeat is 0; expected at least 1".into()));
    }
    if args.chain_rounds == 0 {
        return Err(Failure::Input(
            "--chain-rounds is 0; expected at least 1".into(),
        ));
    }
    if let Some(d) = args.duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(Failure::Input(format!(
            "--duration-s is {d}; expected a positive number of seconds"
        )));
    }
    let exe =
        std::env::current_exe().map_err(|e| Failure::Run(format!("current executable: {e}")))?;
    let work = std::env::temp_dir().join(format!("adcs-bench-{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(|e| Failure::Run(format!("{}: {e}", work.display())))?;
    let result = bench(args, &exe, &work);
    let _ = std::fs::remove_dir_all(&work);
    result
}

/// Everything measured for one case, one entry per round.
#[derive(Default)]
struct Rounds {
    steps: u64,
    /// Basilisk: (steps/s, CPU time \[s\]).
    basilisk: Vec<(f64, f64)>,
    engine: Vec<f64>,
    engine_cpu: Vec<f64>,
    inproc: Vec<f64>,
    ipc: Vec<f64>,
    chain_p50_us: Vec<f64>,
    processes: usize,
    inproc_error_deg: f64,
    basilisk_error_deg: f64,
    basilisk_hwm_kb: u64,
    inproc_hwm_kb: u64,
    /// Per ipc process name: (count, peak VmHWM, largest last VmRSS) \[kB\], over rounds.
    ipc_mem: BTreeMap<String, (usize, u64, u64)>,
}

fn bench(args: &BenchArgs, exe: &Path, work: &Path) -> Result<(), Failure> {
    let cases = load_cases(args, work)?;
    let bsk = if args.no_basilisk {
        None
    } else {
        basilisk(args, exe, work)?
    };
    let mut out = std::io::stdout().lock();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    write_line(
        &mut out,
        format_args!(
            "# adcs bench: {} round(s), {cores} cores, load average {} at start, ipc --wait {}; \
             Basilisk: {}",
            args.repeat,
            loadavg(),
            args.wait.name(),
            match &bsk {
                Some((p, _)) => p.display().to_string(),
                None if args.no_basilisk => "skipped (--no-basilisk)".into(),
                None => "not found (--basilisk-python, VENV, BASILISK_BENCH_DIR, target/bsk-venv, \
                          .venv-bsk, ../shared/bench/basilisk/.venv-bsk)"
                    .into(),
            }
        ),
    )?;
    write_line(
        &mut out,
        format_args!("scenario,round,runner,steps,wall_s,steps_per_s,peak_rss_mb,processes"),
    )?;
    let mut all: Vec<(String, Rounds)> = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let mut r = Rounds::default();
        let label = &case.label;
        let row = |out: &mut std::io::StdoutLock<'_>,
                   k: usize,
                   runner: &str,
                   steps: u64,
                   wall_s: f64,
                   rss_kb: u64,
                   procs: usize|
         -> Result<(), Failure> {
            write_line(
                out,
                format_args!(
                    "{label},{k},{runner},{steps},{wall_s:.4},{:.0},{:.1},{procs}",
                    steps as f64 / wall_s,
                    mb(rss_kb)
                ),
            )?;
            out.flush().map_err(super::output_failure)
        };
        for k in 0..args.repeat {
            let dir = work.join(format!("case{ci}-round{k}"));
            if case.basilisk_twin
                && let Some((python, script)) = &bsk
            {
                let (steps, sps, cpu, err, hwm) =
                    basilisk_run(python, script, &case.scenario, &dir.join("basilisk"))?;
                r.basilisk.push((sps, cpu));
                r.basilisk_error_deg = err;
                r.basilisk_hwm_kb = r.basilisk_hwm_kb.max(hwm);
                row(&mut out, k, "basilisk", steps, steps as f64 / sps, hwm, 1)?;
            }
            let (steps, wall, cpu) = engine_only(case)?;
            r.engine.push(wall);
            r.engine_cpu.push(cpu);
            row(&mut out, k, "engine", steps, wall, 0, 1)?;
            let inproc = adcs_run(exe, case, "inproc", args.wait, &dir.join("inproc"))?;
            r.steps = inproc.steps;
            r.inproc.push(inproc.wall_s);
            r.inproc_error_deg = inproc.final_error_deg;
            r.inproc_hwm_kb = r.inproc_hwm_kb.max(inproc.watched.max_hwm_kb());
            row(
                &mut out,
                k,
                "inproc",
                inproc.steps,
                inproc.wall_s,
                inproc.watched.max_hwm_kb(),
                1,
            )?;
            if args.no_ipc {
                continue;
            }
            let ipc = adcs_run(exe, case, "ipc", args.wait, &dir.join("ipc"))?;
            let procs = ipc.watched.children().count();
            r.processes = r.processes.max(procs);
            r.ipc.push(ipc.wall_s);
            let mut seen: BTreeMap<String, usize> = BTreeMap::new();
            for m in ipc.watched.children() {
                *seen.entry(m.name.clone()).or_default() += 1;
                let e = r.ipc_mem.entry(m.name.clone()).or_default();
                e.1 = e.1.max(m.hwm_kb);
                e.2 = e.2.max(m.rss_kb);
            }
            for (name, n) in seen {
                let e = r.ipc_mem.entry(name).or_default();
                e.0 = e.0.max(n);
            }
            let launcher = ipc.watched.mem.get(&ipc.watched.root).cloned();
            if let Some(l) = launcher {
                let e = r
                    .ipc_mem
                    .entry(format!("{} (launcher)", l.name))
                    .or_default();
                e.0 = 1;
                e.1 = e.1.max(l.hwm_kb);
                e.2 = e.2.max(l.rss_kb);
            }
            row(
                &mut out,
                k,
                "ipc",
                ipc.steps,
                ipc.wall_s,
                ipc.watched.max_hwm_kb(),
                procs,
            )?;
            if procs >= 2 {
                let stats = adcs_bus::chain::run_ring(
                    adcs_bus::chain::ChainMode::Raw,
                    procs,
                    CHAIN_WARMUP,
                    args.chain_rounds,
                    &|| {
                        let mut c = Command::new(exe);
                        c.args(["bench", "--chain-member"]);
                        c
                    },
                )
                .map_err(|e| Failure::Run(format!("raw event chain of {procs}: {e}")))?;
                r.chain_p50_us.push(stats.p50_us);
                write_line(
                    &mut out,
                    format_args!(
                        "{label},{k},chain_raw,{},{:.4},{:.0},,{procs}",
                        stats.rounds,
                        stats.mean_us * stats.rounds as f64 / 1e6,
                        1e6 / stats.mean_us
                    ),
                )?;
            }
        }
        all.push((case.label.clone(), r));
    }
    report(&mut out, &all)
}

fn report(out: &mut impl Write, all: &[(String, Rounds)]) -> Result<(), Failure> {
    for (label, r) in all {
        let n = r.steps.max(1) as f64;
        write_line(out, format_args!(""))?;
        write_line(out, format_args!("# {label}: {} steps", r.steps))?;
        write_line(
            out,
            format_args!(
                "round,basilisk_steps_per_s,engine_steps_per_s,inproc_steps_per_s,ipc_steps_per_s,\
                 engine_over_basilisk,inproc_over_basilisk,ipc_over_basilisk,\
                 bus_overhead_us_per_step,chain_raw_p50_us,overhead_over_chain,\
                 engine_over_basilisk_cpu"
            ),
        )?;
        let rounds = r.inproc.len();
        let at = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(f64::NAN);
        let mut ratios: [Vec<f64>; 5] = Default::default();
        for k in 0..rounds {
            let bsk = r.basilisk.get(k).map_or(f64::NAN, |b| b.0);
            let (e, i, p) = (
                n / at(&r.engine, k),
                n / at(&r.inproc, k),
                n / at(&r.ipc, k),
            );
            let overhead_us = (at(&r.ipc, k) - at(&r.inproc, k)) / n * 1e6;
            let chain = at(&r.chain_p50_us, k);
            // CPU seconds per step, Basilisk's over ours: the ratio a loaded machine disturbs least.
            let cpu_ratio = r.basilisk.get(k).map_or(f64::NAN, |b| b.1) / at(&r.engine_cpu, k);
            let row = [e / bsk, i / bsk, p / bsk, overhead_us / chain, cpu_ratio];
            for (acc, v) in ratios.iter_mut().zip(row) {
                acc.push(v);
            }
            write_line(
                out,
                format_args!(
                    "{k},{bsk:.0},{e:.0},{i:.0},{p:.0},{:.2},{:.2},{:.3},{overhead_us:.2},{chain:.2},{:.2},{:.2}",
                    row[0], row[1], row[2], row[3], row[4]
                ),
            )?;
        }
        write_line(
            out,
            format_args!(
                "# medians: engine/basilisk {:.2} (CPU time {:.2}), inproc/basilisk {:.2}, \
                 ipc/basilisk {:.3}, bus overhead {:.2} µs/step = {:.2} × the raw chain of {} \
                 processes ({:.2} µs/round)",
                median(&ratios[0]),
                median(&ratios[4]),
                median(&ratios[1]),
                median(&ratios[2]),
                (median(&r.ipc) - median(&r.inproc)) / n * 1e6,
                median(&ratios[3]),
                r.processes,
                median(&r.chain_p50_us)
            ),
        )?;
        if !r.basilisk.is_empty() {
            write_line(
                out,
                format_args!(
                    "# final attitude error: adcs {:.3e}°, Basilisk {:.3e}°",
                    r.inproc_error_deg, r.basilisk_error_deg
                ),
            )?;
        }
        write_line(out, format_args!("process,count,peak_rss_mb,steady_rss_mb"))?;
        if r.basilisk_hwm_kb > 0 {
            write_line(
                out,
                format_args!("basilisk (python),1,{:.1},", mb(r.basilisk_hwm_kb)),
            )?;
        }
        write_line(
            out,
            format_args!("adcs run (inproc),1,{:.1},", mb(r.inproc_hwm_kb)),
        )?;
        for (name, (count, hwm, rss)) in &r.ipc_mem {
            write_line(
                out,
                format_args!("{name},{count},{:.1},{:.1}", mb(*hwm), mb(*rss)),
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duration_is_replaced_only_in_the_simulation_table() {
        let text = "[simulation]\nstart_utc = \"x\"\nduration_s = 129600.0  # 36 h\n\
                    [orbit]\nduration_s = 5\n";
        let t = with_duration(text, 200.0).unwrap();
        assert!(
            t.contains("[simulation]\nstart_utc = \"x\"\nduration_s = 200.0\n"),
            "{t}"
        );
        assert!(t.contains("[orbit]\nduration_s = 5\n"), "{t}");
        assert!(with_duration("[orbit]\nduration_s = 5\n", 1.0).is_none());
    }

    #[test]
    fn the_embedded_benchmark_scenario_accepts_a_shorter_duration() {
        let t = with_duration(BENCH_SCENARIO, 300.0).unwrap();
        let s = Scenario::parse("bench", &t).unwrap();
        assert_eq!(s.steps(), 300);
    }

    #[test]
    fn median_ignores_missing_values() {
        assert_eq!(median(&[3.0, f64::NAN, 1.0, 2.0]), 2.0);
        assert!(median(&[f64::NAN]).is_nan());
    }

    /// A fake venv (`bin/python`, an empty file: the search only checks that it exists).
    fn fake_venv(dir: &Path) -> PathBuf {
        std::fs::create_dir_all(dir.join("bin")).unwrap();
        let python = dir.join("bin/python");
        std::fs::write(&python, "").unwrap();
        python
    }

    /// Basilisk is found by the flag, then `VENV`, then beside the build (`target/bsk-venv`)
    /// from a directory that is not the workspace; a flag or `VENV` naming nothing is a bad
    /// input (exit 2), not a silent skip; the script is the given one or the embedded copy.
    #[test]
    fn basilisk_is_found_by_flag_venv_or_beside_the_build_from_any_directory() {
        let root = std::env::temp_dir().join(format!("adcs-bsk-find-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let exe = root.join("build/target/release/adcs");
        let cwd = root.join("elsewhere");
        std::fs::create_dir_all(&cwd).unwrap();
        let search = |python_flag, script_flag, venv: Option<PathBuf>| BasiliskSearch {
            python_flag,
            script_flag,
            venv,
            bench_dir: None,
            exe: &exe,
            cwd: &cwd,
        };
        // Nothing anywhere (the workspace's own ../shared is not under `root`: skip when it has
        // a venv, which a developer machine may).
        let shared =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/bench/basilisk/.venv-bsk");
        if !shared.join("bin/python").is_file() {
            assert_eq!(search(None, None, None).find().unwrap(), None);
        }
        let beside = fake_venv(&root.join("build/target/bsk-venv"));
        assert_eq!(
            search(None, None, None).find().unwrap(),
            Some(BasiliskFound {
                python: beside.clone(),
                script: None
            })
        );
        let other = fake_venv(&root.join("other-venv"));
        assert_eq!(
            search(None, None, Some(root.join("other-venv")))
                .find()
                .unwrap()
                .unwrap()
                .python,
            other
        );
        let flagged = fake_venv(&root.join("flagged"));
        let script = root.join("my_script.py");
        std::fs::write(&script, "").unwrap();
        assert_eq!(
            search(Some(&flagged), Some(&script), Some(root.join("other-venv")))
                .find()
                .unwrap(),
            Some(BasiliskFound {
                python: flagged.clone(),
                script: Some(script.clone())
            })
        );
        let missing = root.join("nowhere/bin/python");
        match search(Some(&missing), None, None).find() {
            Err(Failure::Input(e)) => assert!(
                e.contains("--basilisk-python") && e.contains("nowhere"),
                "{e}"
            ),
            other => panic!("{:?}", other.map(|_| ())),
        }
        match search(None, None, Some(root.join("nowhere"))).find() {
            Err(Failure::Input(e)) => {
                assert!(e.starts_with("VENV=") && e.contains("bin/python"), "{e}")
            }
            other => panic!("{:?}", other.map(|_| ())),
        }
        match search(None, Some(&missing), None).find() {
            Err(Failure::Input(e)) => assert!(e.contains("--basilisk-script"), "{e}"),
            other => panic!("{:?}", other.map(|_| ())),
        }
        let _ = std::fs::remove_dir_all(&root);
        // The embedded script is Basilisk's benchmark, with the JSON line `adcs bench` reads.
        assert!(BASILISK_SCRIPT.contains("--json") && BASILISK_SCRIPT.contains("Basilisk"));
    }
}
