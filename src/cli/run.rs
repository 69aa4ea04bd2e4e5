//! `adcs run`.

use super::Failure;
use adcs_metrics::requirements::RequirementResult;
use adcs_metrics::{Metrics, Summary};
use adcs_recording::{Fanout, Recorder, RecorderThread};
use adcs_runtime::{Engine, Observer, StepMessages};
use adcs_scenario::{MISSION_SCENARIO, MISSION_SCENARIO_NAME, Scenario};
use clap::{Args, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Transport {
    /// Every node in this process, called in the documented causal order.
    Inproc,
    /// Every node its own OS process (`adcs-plant`, `adcs-ads`, `adcs-modes`, `adcs-mtq`, one
    /// `adcs-wheel` per wheel, `adcs-recorder`, found next to this executable), in lockstep over
    /// iceoryx2 shared memory. Same results, bit for bit, as `inproc`.
    Ipc,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML), or the name of a scenario of scenarios/ (`roll30`; `adcs scenario
    /// list`). Default: the embedded infante_mission (the 36-hour mission of thesis ch. 12).
    scenario: Option<PathBuf>,
    /// Output directory (default: `runs/SCENARIO-seedN`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// `max` (as fast as possible) or a factor of real time (1 = wall-clock pace, for
    /// hardware in the loop). Results are identical either way.
    #[arg(long, default_value = "max")]
    speed: String,
    /// How the nodes talk: direct calls in this process, or one process per node over iceoryx2.
    #[arg(long, value_enum, default_value = "inproc")]
    transport: Transport,
    /// ipc: how long a node that is alive but makes no progress (stopped, starved, at a
    /// breakpoint) is waited for before the run fails naming it, in seconds. A dead node fails
    /// the run at once.
    #[arg(long = "watchdog-s", default_value = "30", value_parser = adcs_node_common::parse_watchdog_s)]
    watchdog: Duration,
    /// With `--transport ipc`: start `CMD` instead of `adcs-wheel` for wheel `NAME` (repeatable).
    /// `CMD` runs through `sh -c`, with the arguments the launcher gives `adcs-wheel` appended
    /// (`--run R --scenario S [--seed N] --wheel NAME`), and `ADCS_BIN_DIR` set to the directory
    /// of this executable. See docs/bus-protocol.md.
    #[arg(long = "wheel-exec", value_name = "NAME=CMD")]
    wheel_exec: Vec<String>,
    /// Serve the run live to the Foxglove app on `HOST:PORT` (alone: 127.0.0.1:8765, the app's
    /// default; port 0: one the system chooses, printed on stderr): the views and, to the clients
    /// that subscribe, the bus channels, as they are recorded. Results and recording are the
    /// same with or without it; a slow client loses messages, never slows the run. Put the
    /// scenario before it (or write `--foxglove=HOST:PORT`).
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = adcs_live::DEFAULT_ADDR)]
    foxglove: Option<String>,
    /// With `--transport ipc`: how every node waits for its next message: `block` (sleep in the
    /// kernel), `spin` (busy-poll: only with a free core per node), `hybrid` (poll yielding the
    /// core for 50 µs, then block). Timing only: results are identical. See BENCHMARKS.md.
    #[arg(long, default_value = "block", value_parser = adcs_bus::WaitStrategy::parse)]
    wait: adcs_bus::WaitStrategy,
}

/// The `--wheel-exec NAME=CMD` pairs, checked against the scenario's wheels.
fn wheel_execs(
    args: &RunArgs,
    scenario: &Scenario,
) -> Result<std::collections::BTreeMap<String, String>, Failure> {
    let mut out = std::collections::BTreeMap::new();
    if !args.wheel_exec.is_empty() && !matches!(args.transport, Transport::Ipc) {
        return Err(Failure::Input(
            "--wheel-exec: only with --transport ipc (a wheel process replaces adcs-wheel)".into(),
        ));
    }
    for pair in &args.wheel_exec {
        let Some((name, cmd)) = pair
            .split_once('=')
            .filter(|(n, c)| !n.is_empty() && !c.trim().is_empty())
        else {
            return Err(Failure::Input(format!(
                "--wheel-exec {pair:?}: expected NAME=CMD (a wheel name and a command)"
            )));
        };
        if adcs_scenario::nodes::wheel_spec(scenario, name).is_none() {
            return Err(Failure::Input(format!(
                "--wheel-exec {pair:?}: the scenario has no wheel named {name:?} (devices.wheels or an add_wheel event)"
            )));
        }
        if out.insert(name.to_string(), cmd.to_string()).is_some() {
            return Err(Failure::Input(format!(
                "--wheel-exec: wheel {name:?} is given twice"
            )));
        }
    }
    Ok(out)
}

fn load(path: Option<&PathBuf>) -> Result<(String, String, Scenario), Failure> {
    let (name, text) = match path {
        Some(p) => super::scenario::read(p)?,
        None => (
            MISSION_SCENARIO_NAME.to_string(),
            MISSION_SCENARIO.to_string(),
        ),
    };
    let scenario = Scenario::parse(&name, &text).map_err(|e| Failure::Input(e.to_string()))?;
    Ok((name, text, scenario))
}

/// The progress line on stderr (only when stderr is a terminal), the same for both transports:
/// a bar, simulated time, speed as a factor of real time and the estimated time to the end.
pub(crate) struct ProgressLine {
    label: &'static str,
    total_steps: u64,
    dt_s: f64,
    start: Instant,
    last_print: Option<Instant>,
    show: bool,
}

impl ProgressLine {
    /// How often the line is redrawn.
    const PERIOD: Duration = Duration::from_millis(200);

    pub(crate) fn new(label: &'static str, total_steps: u64, dt_s: f64, start: Instant) -> Self {
        Self {
            label,
            total_steps,
            dt_s,
            start,
            last_print: None,
            show: std::io::stderr().is_terminal(),
        }
    }

    /// Steps `0..=step` are done.
    pub(crate) fn update(&mut self, step: u64) {
        if !self.show || self.last_print.is_some_and(|t| t.elapsed() < Self::PERIOD) {
            return;
        }
        self.last_print = Some(Instant::now());
        eprint!("\r{} ", self.text(step, self.start.elapsed().as_secs_f64()));
    }

    /// The line after `step` with `wall_s` elapsed.
    fn text(&self, step: u64, wall_s: f64) -> String {
        let done_steps = (step + 1).min(self.total_steps);
        let done = done_steps as f64 / self.total_steps.max(1) as f64;
        let sim_s = done_steps as f64 * self.dt_s;
        let eta_s = if done > 0.0 {
            wall_s * (1.0 - done) / done
        } else {
            0.0
        };
        const WIDTH: usize = 30;
        let filled = ((done * WIDTH as f64) as usize).min(WIDTH);
        format!(
            "[{}] [{}{}] {:>5.1}%  t = {} of {}  {:.0}× real time  ETA {:.0} s",
            self.label,
            "#".repeat(filled),
            " ".repeat(WIDTH - filled),
            done * 100.0,
            clock(sim_s),
            clock(self.total_steps as f64 * self.dt_s),
            sim_s / wall_s.max(1e-9),
            eta_s
        )
    }

    /// Ends the line (if one was drawn); also done on drop, so an early error starts on a
    /// fresh line.
    pub(crate) fn finish(&mut self) {
        if self.show && self.last_print.take().is_some() {
            eprintln!();
        }
    }
}

impl Drop for ProgressLine {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Simulated time as `h:mm:ss`.
fn clock(t_s: f64) -> String {
    let s = t_s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Feeds the observers, paces to wall-clock time when asked and draws the progress line.
struct Progress<'a> {
    observers: Fanout<'a>,
    line: ProgressLine,
    dt_s: f64,
    start: Instant,
    speed: Option<f64>,
}

impl Observer for Progress<'_> {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.observers.on_step(m)?;
        if let Some(factor) = self.speed {
            let sim_s = (m.step + 1) as f64 * self.dt_s;
            let due = Duration::from_secs_f64(sim_s / factor);
            let elapsed = self.start.elapsed();
            if due > elapsed {
                std::thread::sleep(due - elapsed);
            }
        }
        self.line.update(m.step);
        Ok(())
    }
}

/// What a transport hands back: the metrics of the steps run, the wall time and, if the run
/// stopped early, why.
struct Outcome {
    metrics: Metrics,
    wall_s: f64,
    error: Option<String>,
}

fn run_inproc(
    name: &str,
    text: &str,
    scenario: &Scenario,
    out: &Path,
    speed: Option<f64>,
    foxglove: Option<&str>,
) -> Result<Outcome, Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second handler cannot be installed in one process; ignore that case (tests).
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let mut engine = Engine::new(scenario).map_err(|e| Failure::Input(format!("{name}: {e}")))?;
    let mut metrics = Metrics::default();
    let mcap_path = out.join("run.mcap");
    let mut recorder =
        Recorder::create_for_run(&mcap_path, scenario, name, text).map_err(Failure::Run)?;
    if let Some(live) = foxglove.and_then(|addr| adcs_live::LiveServer::start_or_warn("adcs", addr))
    {
        recorder.set_live(Box::new(live));
    }
    // On a thread of its own: the engine's loop only copies the step's messages.
    let mut recorder = RecorderThread::spawn(recorder).map_err(Failure::Run)?;
    let start = Instant::now();
    let result = {
        let mut progress = Progress {
            observers: Fanout(vec![&mut metrics, &mut recorder]),
            line: ProgressLine::new("inproc", scenario.steps(), scenario.simulation.dt_s, start),
            dt_s: scenario.simulation.dt_s,
            start,
            speed,
        };
        let r = engine.run(&mut progress, &stop);
        progress.line.finish();
        r
    };
    let wall_s = start.elapsed().as_secs_f64();
    // Finalise the recording whatever happened, so it is readable up to the last step.
    recorder
        .finish()
        .map_err(|e| Failure::Run(format!("{}: {e}", mcap_path.display())))?;
    Ok(Outcome {
        metrics,
        wall_s,
        error: result.err().map(|e| e.to_string()),
    })
}

/// Runs `adcs run`.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let (name, text, mut scenario) = load(args.scenario.as_ref())?;
    if let Some(seed) = args.seed {
        scenario.simulation.seed = seed;
    }
    let speed = match args.speed.as_str() {
        "max" => None,
        s => Some(
            s.parse::<f64>()
                .ok()
                .filter(|f| f.is_finite() && *f > 0.0)
                .ok_or_else(|| {
                    Failure::Input(format!("--speed is `{s}`; expected `max` or a factor > 0"))
                })?,
        ),
    };
    let stem = args
        .scenario
        .as_ref()
        .and_then(|p| p.file_stem())
        .map_or("infante_mission".to_string(), |s| {
            s.to_string_lossy().to_string()
        });
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(format!("{stem}-seed{}", scenario.simulation.seed))
    });
    let wheel_exec = wheel_execs(args, &scenario)?;
    if let Some(addr) = &args.foxglove {
        adcs_live::parse_addr(addr).map_err(|e| {
            Failure::Input(format!(
                "{e}; to give the scenario after the flag, write --foxglove=HOST:PORT"
            ))
        })?;
    }
    std::fs::create_dir_all(&out).map_err(|e| Failure::Run(format!("{}: {e}", out.display())))?;
    // One run at a time per output directory (held by the ipc nodes too, see `out_lock`).
    let lock = out_lock::OutLock::acquire(&out)?;
    out_lock::remove_stale_metrics(&out);

    let outcome = match args.transport {
        Transport::Inproc => run_inproc(
            &name,
            &text,
            &scenario,
            &out,
            speed,
            args.foxglove.as_deref(),
        )?,
        Transport::Ipc => ipc::run_ipc(&ipc::Launch {
            name: &name,
            text: &text,
            scenario: &scenario,
            seed: args.seed,
            out: &out,
            speed,
            watchdog: args.watchdog,
            lock_fd: lock.raw_fd(),
            wheel_exec,
            foxglove: args.foxglove.as_deref(),
            wait: args.wait,
        })
        .map(|o| Outcome {
            metrics: o.metrics,
            wall_s: o.wall_s,
            error: o.error,
        })?,
    };
    let Outcome {
        metrics,
        wall_s,
        error,
    } = outcome;
    let _lock = lock;
    // Whatever happened, write what we have: nothing is lost.
    let summary = Summary::of_run(
        &name,
        &format!("{:?}", args.transport).to_lowercase(),
        &scenario,
        &metrics,
        wall_s,
    );
    let steps = summary.steps;
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Failure::Run(format!("summary: {e}")))?;
    let write = |file: &str, text: &str| {
        let path = out.join(file);
        std::fs::write(&path, text).map_err(|e| Failure::Run(format!("{}: {e}", path.display())))
    };
    write("summary.json", &json)?;
    write("timeseries.csv", &metrics.to_csv())?;
    if let Some(e) = error {
        return Err(Failure::Run(format!("{name}: {e}")));
    }
    let mut stdout = std::io::stdout().lock();
    let line = |s: &mut std::io::StdoutLock<'_>, text: String| {
        writeln!(s, "{text}").map_err(super::output_failure)
    };
    line(
        &mut stdout,
        format!(
            "{name}: {} steps ({:.0} s simulated) in {wall_s:.2} s, {:.0} steps/s",
            steps, summary.sim_time_s, summary.steps_per_s
        ),
    )?;
    // A mission's whole-run error includes the tumbling and the 30° SAR slews, which say
    // nothing about the control: its headline is the error while regulating, outside the slews.
    let regulating = summary
        .mission
        .as_ref()
        .map(|m| (m.pointing_while_regulating, m.estimation_while_regulating));
    if let Some((pointing, estimation)) = regulating {
        for (what, s) in [("pointing", pointing), ("estimation", estimation)] {
            line(
                &mut stdout,
                match s {
                    Some(s) => format!(
                        "{what} error while pointing (stand-by and SAR once acquired, outside slews: {:.1} % of the run): max {:.3}°, rms {:.4}°",
                        s.fraction_of_steps * 100.0,
                        s.max_deg,
                        s.rms_deg
                    ),
                    None => format!("{what} error: never pointing"),
                },
            )?;
        }
    } else {
        for (what, s) in [
            ("pointing", summary.pointing_error),
            ("estimation", summary.estimation_error),
        ] {
            if let Some(p) = s {
                line(
                    &mut stdout,
                    format!(
                        "{what} error: final {:.4}°, max {:.3}°, last quarter max {:.4}° rms {:.4}°",
                        p.final_deg, p.max_deg, p.max_last_quarter_deg, p.rms_last_quarter_deg
                    ),
                )?;
            }
        }
    }
    if let Some(mission) = &summary.mission {
        for text in mission_lines(mission) {
            line(&mut stdout, text)?;
        }
    }
    for m in &summary.membership {
        line(
            &mut stdout,
            format!(
                "step {}: wheel {} ({}) {}",
                m.step, m.name, m.wheel_id, m.change
            ),
        )?;
    }
    for text in requirement_lines(&summary.requirements) {
        line(&mut stdout, text)?;
    }
    line(
        &mut stdout,
        format!(
            "wrote {}/summary.json, timeseries.csv and run.mcap",
            out.display()
        ),
    )?;
    if !summary.completed {
        return Err(Failure::Run("stopped before the end (Ctrl-C)".into()));
    }
    let failed: Vec<&str> = summary
        .requirements
        .iter()
        .filter(|r| !r.pass)
        .map(|r| r.metric.as_str())
        .collect();
    if !failed.is_empty() {
        return Err(Failure::Requirement(format!(
            "{name}: {} of {} requirements failed: {}",
            failed.len(),
            summary.requirements.len(),
            failed.join(", ")
        )));
    }
    Ok(())
}

/// One line per evaluated requirement, then the verdict (nothing without requirements).
fn requirement_lines(results: &[RequirementResult]) -> Vec<String> {
    if results.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<String> = results
        .iter()
        .map(|r| {
            let req = adcs_scenario::requirements::Requirement {
                metric: r.metric.clone(),
                min: r.min,
                max: r.max,
            };
            format!(
                "requirement {} {}: {} {}",
                r.metric,
                req.bound_text(),
                r.value.map_or("no value".to_string(), |v| {
                    if v.fract() == 0.0 && v.abs() < 1e15 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.4}")
                    }
                }),
                if r.pass { "pass" } else { "FAIL" }
            )
        })
        .collect();
    let held = results.iter().filter(|r| r.pass).count();
    out.push(format!(
        "verdict: {} ({held} of {} requirements held)",
        if held == results.len() {
            "pass"
        } else {
            "FAIL"
        },
        results.len()
    ));
    out
}

/// `adcs run --transport ipc`: the launcher of the node processes.
///
/// It gives the run a unique id (the iceoryx2 namespace: at most 20 characters, the bus's
/// socket-path limit), removes the leftovers of dead runs, starts one process per node (the
/// `adcs-*` binaries next to this executable), follows the run on the membership list (starting a
/// wheel added by the timeline when the plant announces it), supervises the children, fails with
/// the name and exit status of a node that exits with an error or dies, reaps every child and
/// removes the run's shared memory. The recorder hands the metrics over in exact form, so
/// `summary.json` and `timeseries.csv` are written by the same code as in process.
mod ipc {
    use adcs_bus::adcs_messages::{
        AnnounceAction, Membership, MembershipChange, Service, WheelAnnounce,
    };
    use adcs_bus::{BusError, BusNode, RunConfig, WaitPolicy};
    use adcs_metrics::Metrics;
    use adcs_node_common::{self as common, LAUNCHER};
    use adcs_scenario::Scenario;
    use std::os::unix::process::ExitStatusExt;
    use std::path::{Path, PathBuf};
    use std::process::{Child, Command, ExitStatus, Stdio};
    use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

    use super::Failure;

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

    /// What the launcher needs.
    pub struct Launch<'a> {
        pub name: &'a str,
        pub text: &'a str,
        pub scenario: &'a Scenario,
        pub seed: Option<u64>,
        pub out: &'a Path,
        pub speed: Option<f64>,
        /// Watchdog of every node and of the launcher (`--watchdog-s`).
        pub watchdog: Duration,
        /// The output directory's lock, inherited by every node so that it stays held while
        /// any node of the run lives.
        pub lock_fd: std::os::fd::RawFd,
        /// `--wheel-exec`: wheel name → command replacing `adcs-wheel`.
        pub wheel_exec: std::collections::BTreeMap<String, String>,
        /// `--foxglove`: the recorder serves the live view there.
        pub foxglove: Option<&'a str>,
        /// `--wait`: passed to every node as [`adcs_bus::WAIT_ENV`].
        pub wait: adcs_bus::WaitStrategy,
    }

    /// The launcher's result.
    pub struct IpcOutcome {
        pub metrics: Metrics,
        pub wall_s: f64,
        pub error: Option<String>,
    }

    struct Node {
        label: String,
        child: Child,
        status: Option<ExitStatus>,
        /// A wheel node: its death is not fatal (the plant records the wheel lost).
        wheel: bool,
    }

    fn describe(status: &ExitStatus) -> String {
        match (status.code(), status.signal()) {
            (Some(c), _) => format!("exited with code {c}"),
            (None, Some(sig)) => format!("was killed by signal {sig}"),
            _ => "ended".to_string(),
        }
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

    /// Whether process `pid` is stopped (`kill -STOP`, a debugger): state `T` or `t` in
    /// `/proc/<pid>/stat`.
    fn is_stopped(pid: u32) -> bool {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
            stat.rfind(')')
                .and_then(|i| stat[i + 1..].split_whitespace().next())
                .is_some_and(|state| state == "T" || state == "t")
        })
    }

    /// Notes a stall of the launcher itself: more than `watchdog` since `last_tick`, the previous
    /// call (the loop calls this at least every poll, [`POLL`]). Every node that waited for the
    /// launcher gave up meanwhile, so the launcher's stall goes first in the report (ahead of
    /// their error exits, and of a node killed by a signal seen at the same time); reported once.
    fn note_own_stall(children: &mut Children, last_tick: &mut Instant, watchdog: Duration) {
        let now = Instant::now();
        let gap = now.duration_since(*last_tick);
        *last_tick = now;
        if gap > watchdog
            && !children
                .failures
                .iter()
                .any(|(_, t)| t.starts_with(OWN_STALL))
        {
            children.failures.insert(
                0,
                (
                    0,
                    format!(
                        "{OWN_STALL} (pid {}) was stopped for {:.1} s, past the {} s watchdog: \
                         the nodes that waited for it gave up",
                        std::process::id(),
                        gap.as_secs_f64(),
                        watchdog.as_secs_f64()
                    ),
                ),
            );
        }
    }

    /// How the report of the launcher's own stall starts.
    const OWN_STALL: &str = "the launcher";

    /// Whether some child of this process has ended and is not yet reaped (one system call, no
    /// reaping: `Children::check` reaps and names it).
    fn a_child_ended() -> bool {
        // SAFETY: `siginfo_t` is plain data; waitid writes it and only peeks (WNOWAIT).
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            let r = libc::waitid(
                libc::P_ALL,
                0,
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            );
            r == 0 && info.si_pid() != 0
        }
    }

    struct Children {
        dir: PathBuf,
        /// Every node's arguments: the run id and the watchdog.
        run_args: Vec<String>,
        /// The scenario file and seed, for every node but the Rust wheels (they get their
        /// configuration instead: `adcs-wheel --config`).
        scenario_args: Vec<String>,
        /// The output directory's lock: kept open (not close-on-exec) in every child.
        lock_fd: std::os::fd::RawFd,
        /// `--wait`, set as [`adcs_bus::WAIT_ENV`] in every child.
        wait: adcs_bus::WaitStrategy,
        nodes: Vec<Node>,
        /// `(rank, text)` of every failed child: 0 killed by a signal, 1 error exit, 2 killed by
        /// the launcher after the grace period.
        failures: Vec<(u8, String)>,
        /// Wheel nodes that died or failed while the run went on without them.
        wheel_losses: Vec<String>,
        /// Indexes in `failures` of the wheels that exited before step 0 completed: named
        /// first, unless a stopped node explains them (they timed out waiting for it).
        early_wheel_failures: Vec<usize>,
        /// Step 0 has completed: every node has passed its start-up barriers. A wheel that
        /// dies before that fails the run (named first) instead of being lost: the others'
        /// barriers count its ports and would wait for it until the watchdog.
        started: bool,
        /// Wheel name → command started instead of `adcs-wheel` (`--wheel-exec`, `--exec`).
        wheel_exec: std::collections::BTreeMap<String, String>,
    }

    impl Children {
        /// The process of `program`; a wheel with a `--wheel-exec` command runs that command
        /// instead, as `sh -c 'CMD "$@"' sh ARGS…` (the arguments appended, unquoted by the shell).
        fn command_for(&self, program: &str, extra: &[String]) -> (Command, String) {
            let exec = (program == "adcs-wheel")
                .then(|| extra.iter().position(|a| a == "--wheel"))
                .flatten()
                .and_then(|i| extra.get(i + 1))
                .and_then(|name| self.wheel_exec.get(name));
            match exec {
                Some(cmd) => {
                    let mut c = Command::new("sh");
                    c.arg("-c")
                        .arg(format!("{cmd} \"$@\""))
                        .arg("sh")
                        .env("ADCS_BIN_DIR", &self.dir);
                    (c, format!("sh -c {cmd:?}"))
                }
                None => {
                    let path = self.dir.join(program);
                    let shown = path.display().to_string();
                    (Command::new(path), shown)
                }
            }
        }

        /// Starts the process of wheel `config` (a hot-plugged one with `live` = its axis and
        /// id, as text). `adcs-wheel` gets its configuration (JSON) and no scenario; a
        /// `--wheel-exec` command gets the scenario, the wheel's name (and axis and id when
        /// hot-plugged) and the configuration too.
        fn spawn_wheel(
            &mut self,
            config: &adcs_scenario::nodes::WheelNodeConfig,
            live: Option<(&str, u32)>,
        ) -> Result<(), String> {
            let name = config.wheel.name.clone();
            let mut extra = vec!["--wheel".to_string(), name.clone()];
            let external = self.wheel_exec.contains_key(&name);
            if external && let Some((axis, id)) = live {
                extra.extend([
                    "--axis".to_string(),
                    axis.to_string(),
                    "--id".to_string(),
                    id.to_string(),
                ]);
            }
            extra.extend(["--config".to_string(), config.to_json()]);
            self.spawn_with(
                "adcs-wheel",
                &common::wheel_node_name(&name),
                &extra,
                external,
            )
        }

        fn spawn(&mut self, program: &str, label: &str, extra: &[String]) -> Result<(), String> {
            self.spawn_with(program, label, extra, true)
        }

        fn spawn_with(
            &mut self,
            program: &str,
            label: &str,
            extra: &[String],
            with_scenario: bool,
        ) -> Result<(), String> {
            use std::os::unix::process::CommandExt;
            let launcher = std::process::id();
            let lock_fd = self.lock_fd;
            let (mut command, shown) = self.command_for(program, extra);
            command.args(&self.run_args);
            if with_scenario {
                command.args(&self.scenario_args);
            }
            command
                .env(adcs_bus::WAIT_ENV, self.wait.name())
                .args(extra)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::inherit());
            // SAFETY: only async-signal-safe calls between fork and exec (prctl, getppid,
            // fcntl, _exit), no allocation.
            unsafe {
                command.pre_exec(move || {
                    // A killed launcher takes its nodes down (SIGTERM: they stop cleanly and the
                    // recorder finalises its file) instead of leaving orphans that go on writing.
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                    // The launcher may have died before the prctl: then we are already orphaned.
                    if libc::getppid() != launcher as libc::pid_t {
                        libc::_exit(i32::from(common::EXIT_TERMINATED));
                    }
                    // Share the output directory's lock: it is released when the last process
                    // of the run ends, so a new run cannot start into a directory still written.
                    if lock_fd >= 0 {
                        libc::fcntl(lock_fd, libc::F_SETFD, 0);
                    }
                    Ok(())
                });
            }
            let child = command
                .spawn()
                .map_err(|e| format!("starting {shown}: {e}"))?;
            self.nodes.push(Node {
                label: label.to_string(),
                wheel: program == "adcs-wheel",
                child,
                status: None,
            });
            Ok(())
        }

        /// Reaps the children that ended; returns whether one failed (see `failures`).
        fn check(&mut self, terminated: bool) -> bool {
            for n in &mut self.nodes {
                if n.status.is_none()
                    && let Ok(Some(status)) = n.child.try_wait()
                {
                    n.status = Some(status);
                    let stopped_on_signal_request =
                        terminated && status.code() == Some(i32::from(common::EXIT_TERMINATED));
                    if !status.success() && !stopped_on_signal_request {
                        // A death by signal is the cause; an error exit is usually a consequence.
                        let rank = if status.signal().is_some() { 0 } else { 1 };
                        let text = format!(
                            "node {} (pid {}) {}",
                            n.label,
                            n.child.id(),
                            describe(&status)
                        );
                        if n.wheel && !terminated && self.started {
                            // A wheel may die: the run goes on, its rotor unpowered.
                            eprintln!("adcs: warning: {text}; the run continues without it");
                            self.wheel_losses.push(text);
                        } else if n.wheel && !terminated {
                            self.early_wheel_failures.push(self.failures.len());
                            self.failures.push((
                                0,
                                format!(
                                    "{text} before the run completed step 0 (a wheel that \
                                     cannot start fails the run: check its command and its \
                                     messages above)"
                                ),
                            ));
                        } else {
                            self.failures.push((rank, text));
                        }
                    }
                }
            }
            !self.failures.is_empty()
        }

        /// Passes a stop request (SIGINT or SIGTERM to the launcher) on to every child still
        /// running, as SIGTERM: a Ctrl-C in a terminal reaches the whole process group anyway,
        /// but `kill -INT <launcher>` from a script or a scheduler reaches only the launcher.
        /// Each node then leaves its loop cleanly; the recorder finalises the recording.
        fn terminate(&mut self) {
            self.terminate_all_but("");
        }

        /// [`Self::terminate`] for every child but the one labelled `spared`.
        fn terminate_all_but(&mut self, spared: &str) {
            for n in &mut self.nodes {
                if n.status.is_none()
                    && n.label != spared
                    && let Ok(pid) = libc::pid_t::try_from(n.child.id())
                {
                    // SAFETY: `kill` has no memory effects; `pid` is our own unreaped child (it
                    // cannot have been recycled: we have not waited on it yet).
                    unsafe {
                        libc::kill(pid, libc::SIGTERM);
                    }
                }
            }
        }

        /// Names every child that is stopped (alive but not scheduled) as the cause of a failure:
        /// the others failed waiting for it. Ranked before everything else.
        fn blame_stopped(&mut self, watchdog: Duration) {
            let before = self.failures.len();
            for n in &self.nodes {
                if n.status.is_none() && is_stopped(n.child.id()) {
                    self.failures.push((
                        0,
                        format!(
                            "node {} (pid {}) is stopped (alive, not running) and made no \
                             progress within the {} s watchdog",
                            n.label,
                            n.child.id(),
                            watchdog.as_secs_f64()
                        ),
                    ));
                }
            }
            if self.failures.len() > before {
                // A wheel that timed out in its first step while a peer was stopped is a
                // consequence of the stop, not a wheel that cannot start.
                for &i in &self.early_wheel_failures {
                    if let Some(f) = self.failures.get_mut(i) {
                        f.0 = 1;
                    }
                }
            }
        }

        /// Waits up to `limit` for the child labelled `label` to end (a wheel leaving before a
        /// process of the same name starts); `false` if it is still running.
        fn wait_for_exit_of(&mut self, label: &str, limit: Duration) -> bool {
            let start = Instant::now();
            loop {
                self.check(false);
                let running = self
                    .nodes
                    .iter()
                    .any(|n| n.label == label && n.status.is_none());
                if !running {
                    return true;
                }
                if start.elapsed() > limit {
                    return false;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        }

        fn all_ended(&self) -> bool {
            self.nodes.iter().all(|n| n.status.is_some())
        }

        /// Waits up to `grace` for every child to end; then (if they were not already asked)
        /// asks the rest to stop with SIGTERM and waits up to `grace` again, so that a recorder
        /// still waiting for a dead node finalises `run.mcap` instead of losing its last chunk;
        /// then kills and reaps the rest.
        fn finish(&mut self, grace: Duration, terminated: bool) {
            let start = Instant::now();
            while !self.all_ended() && start.elapsed() < grace {
                self.check(terminated);
                std::thread::sleep(Duration::from_millis(5));
            }
            self.check(terminated);
            if !terminated && !self.all_ended() {
                let asked: Vec<(String, u32)> = self
                    .nodes
                    .iter()
                    .filter(|n| n.status.is_none())
                    .map(|n| (n.label.clone(), n.child.id()))
                    .collect();
                self.terminate();
                let start = Instant::now();
                while !self.all_ended() && start.elapsed() < grace {
                    // `true`: a node's exit on this SIGTERM is not a failure of its own.
                    self.check(true);
                    std::thread::sleep(Duration::from_millis(5));
                }
                self.check(true);
                for (label, pid) in asked {
                    if self
                        .nodes
                        .iter()
                        .any(|n| n.child.id() == pid && n.status.is_some())
                    {
                        self.failures.push((
                            2,
                            format!(
                                "node {label} (pid {pid}) did not finish within {} s and was \
                                 stopped (SIGTERM)",
                                grace.as_secs()
                            ),
                        ));
                    }
                }
            }
            for n in &mut self.nodes {
                if n.status.is_none() {
                    let _ = n.child.kill();
                    n.status = n.child.wait().ok();
                    self.failures.push((
                        2,
                        format!(
                            "node {} (pid {}) did not finish within {} s and was killed",
                            n.label,
                            n.child.id(),
                            grace.as_secs()
                        ),
                    ));
                }
            }
        }

        /// Every failure, the most likely cause first.
        fn report(&mut self) -> Option<String> {
            self.failures.sort_by_key(|(rank, _)| *rank);
            let mut texts = self.failures.iter().map(|(_, t)| t.as_str());
            let first = texts.next()?;
            let rest: Vec<&str> = texts.collect();
            Some(if rest.is_empty() {
                first.to_string()
            } else {
                format!("{first}; then: {}", rest.join("; "))
            })
        }
    }

    /// Runs the scenario with one process per node.
    pub fn run_ipc(l: &Launch<'_>) -> Result<IpcOutcome, Failure> {
        let exe = std::env::current_exe()
            .map_err(|e| Failure::Run(format!("locating the adcs executable: {e}")))?;
        let dir = exe
            .parent()
            .map(Path::to_path_buf)
            .ok_or_else(|| Failure::Run(format!("{} has no directory", exe.display())))?;
        let programs = [
            "adcs-plant",
            "adcs-ads",
            "adcs-modes",
            "adcs-mtq",
            "adcs-wheel",
            "adcs-recorder",
        ];
        for p in programs {
            if !dir.join(p).is_file() {
                return Err(Failure::Run(format!(
                    "{p} not found in {} (the node binaries are built with `cargo build`, next to adcs)",
                    dir.display()
                )));
            }
        }
        // The same set-up checks as in process, before any process starts: the same message and
        // exit code (bad input) for a scenario that cannot start.
        adcs_runtime::Engine::new(l.scenario)
            .map_err(|e| Failure::Input(format!("{}: {e}", l.name)))?;
        clean_stale_runs();
        super::control::collect_dead_entries();
        let run_id = new_run_id();
        let run = RunConfig::new(&run_id)
            .map_err(|e| Failure::Run(e.to_string()))?
            .with_watchdog(l.watchdog);
        let registration = super::control::Registration::new(&run_id, l.name, l.out);
        // The scenario copy lives in the private registry (removed with the run's entry, or by a
        // later `adcs ps` or run when the launcher was killed).
        let scenario_path = super::control::scenario_copy_path(&run_id)?;
        super::control::write_private(&scenario_path, l.text)
            .map_err(|e| Failure::Run(format!("{}: {e}", scenario_path.display())))?;
        let metrics_path = l.out.join(format!(".metrics-{run_id}.txt"));
        let result = supervise(l, &run, &dir, &scenario_path, &metrics_path);
        drop(registration);
        // Every child is reaped by now; remove what the run left in /dev/shm and its root.
        let cleanup = cleanup_after_monitors(&run);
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
    ) -> Result<(f64, Option<String>), Failure> {
        let bus = BusNode::new(run, LAUNCHER).map_err(|e| Failure::Run(e.to_string()))?;
        let mut membership = bus
            .subscriber::<Membership>(Service::Membership, None)
            .map_err(|e| Failure::Run(e.to_string()))?;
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
        let announce = bus
            .publisher::<WheelAnnounce>(Service::WheelAnnounce, None)
            .map_err(|e| Failure::Run(e.to_string()))?;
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
        by_id: std::collections::BTreeMap<u32, (String, WheelState)>,
        /// `adcs wheel add` requests whose wheel is not yet on the bus.
        pending_adds: Vec<PendingAdd>,
    }

    /// A hot-plug request answered when its wheel joins (or its process dies).
    struct PendingAdd {
        id: u32,
        label: String,
        /// The request to answer.
        reply: PathBuf,
        message: String,
    }

    /// Answers the pending `adcs wheel add` requests whose wheel has joined (ok) or whose
    /// process has ended before joining (refused; the name and id are free again).
    fn answer_adds(wheels: &mut Wheels, children: &Children, control: &super::control::Control) {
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
                    control.reply(&add.reply, true, &add.message);
                }
                (_, Some(status)) => {
                    wheels.by_id.remove(&add.id);
                    control.reply(
                        &add.reply,
                        false,
                        &format!(
                            "node {} {} before joining the run (see the run's output); its \
                             name and id are free again",
                            add.label,
                            describe(&status)
                        ),
                    );
                }
                _ => still.push(add),
            }
        }
        wheels.pending_adds = still;
    }

    impl Wheels {
        fn id_of(&self, name: &str) -> Option<u32> {
            self.by_id
                .iter()
                .find(|(_, (n, _))| n == name)
                .map(|(id, _)| *id)
        }
    }

    /// Answers one control request (see `super::control`): starts a hot-plugged wheel or asks the
    /// plant to take one off the bus. Returns `(ok, message)`.
    fn handle_request(
        req: &serde_json::Value,
        wheels: &mut Wheels,
        children: &mut Children,
        announce: &adcs_bus::Publisher<WheelAnnounce>,
        run_id: &str,
        scenario: &adcs_scenario::Scenario,
    ) -> (bool, String) {
        let op = req["op"].as_str().unwrap_or("");
        match op {
            "add" => {
                let Some(axis) = req["axis"].as_array().and_then(|a| {
                    let v: Vec<f64> = a.iter().filter_map(serde_json::Value::as_f64).collect();
                    <[f64; 3]>::try_from(v).ok()
                }) else {
                    return (
                        false,
                        "add: the request has no axis of three numbers".into(),
                    );
                };
                let mounted = wheels.by_id.len();
                if mounted >= adcs_bus::adcs_messages::MAX_WHEELS {
                    return (
                        false,
                        format!("run {run_id} already has {mounted} wheels (the maximum)"),
                    );
                }
                let id = match req["id"].as_u64() {
                    Some(i) => match u32::try_from(i) {
                        Ok(i) => i,
                        Err(_) => return (false, format!("--id {i}: expected a 32-bit id")),
                    },
                    None => wheels.by_id.keys().max().map_or(1, |m| m + 1),
                };
                let name = req["name"]
                    .as_str()
                    .map_or_else(|| format!("rw{id}"), str::to_string);
                if let Some((n, _)) = wheels.by_id.get(&id) {
                    return (
                        false,
                        format!("wheel id {id} is already used in run {run_id} (by wheel {n})"),
                    );
                }
                if let Some(other) = wheels.id_of(&name) {
                    return (
                        false,
                        format!("wheel name {name} is already used in run {run_id} (id {other})"),
                    );
                }
                let spec = match adcs_scenario::nodes::live_wheel_spec(&name, id, axis) {
                    Ok(spec) => spec,
                    Err(e) => return (false, e),
                };
                let axis_text = format!("{},{},{}", axis[0], axis[1], axis[2]);
                if req["external"].as_bool() == Some(true) {
                    return register_external(wheels, id, &name, &axis_text, run_id);
                }
                if let Some(cmd) = req["exec"].as_str() {
                    children.wheel_exec.insert(name.clone(), cmd.to_string());
                }
                let label = common::wheel_node_name(&name);
                let config = adcs_scenario::nodes::wheel_node_config(&spec, scenario, true);
                if let Err(e) = children.spawn_wheel(&config, Some((&axis_text, id))) {
                    return (false, e);
                }
                wheels
                    .by_id
                    .insert(id, (name.clone(), WheelState::Starting));
                // Answered once the wheel is on the bus, or refused if its process dies first
                // (see `answer_adds`).
                wheels.pending_adds.push(PendingAdd {
                    id,
                    label,
                    reply: std::path::PathBuf::new(),
                    message: format!(
                        "wheel {name} (id {id}, axis {axis_text}) joined run {run_id}"
                    ),
                });
                (true, String::new())
            }
            "remove" => {
                let name = req["name"].as_str().unwrap_or("");
                let Some(id) = wheels.id_of(name) else {
                    return (false, format!("run {run_id} has no wheel named {name:?}"));
                };
                let state = wheels.by_id[&id].1;
                if state != WheelState::OnBus {
                    return (
                        false,
                        format!("wheel {name} (id {id}) is not on the bus ({state:?})"),
                    );
                }
                let a = WheelAnnounce {
                    wheel_id: id,
                    action: AnnounceAction::Leave.into(),
                    name: adcs_bus::adcs_messages::encode_name(name).unwrap_or([0; 24]),
                    valid: WheelAnnounce::VALID_ANNOUNCE,
                    ..WheelAnnounce::default()
                };
                if let Err(e) = announce.send(&a) {
                    return (false, format!("asking the plant: {e}"));
                }
                if let Some(w) = wheels.by_id.get_mut(&id) {
                    w.1 = WheelState::Leaving;
                }
                (
                    true,
                    format!(
                        "wheel {name} (id {id}) leaves run {run_id} at the next step boundary \
                         (rotor stays mounted, unpowered)"
                    ),
                )
            }
            other => (false, format!("unknown request {other:?}")),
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
    ) -> (bool, String) {
        wheels
            .by_id
            .insert(id, (name.to_string(), WheelState::Starting));
        (
            true,
            format!(
                "wheel {name} (id {id}, axis {axis_text}) registered in run {run_id}: start its \
                 node with `--run {run_id} --scenario <the run's scenario> --wheel {name} --axis \
                 {axis_text} --id {id}`; it joins at the first step boundary after it announces \
                 itself"
            ),
        )
    }

    /// How long the launcher waits, at the end, for monitors (nodes that are not the run's, on
    /// the taps) to notice the run has ended and leave before it removes the run's resources.
    const MONITOR_LEAVE_TIMEOUT: Duration = Duration::from_secs(2);

    /// [`adcs_bus::cleanup_stale_run`] once every node has left. A node still alive after the
    /// run's own processes are reaped is a monitor (`examples/python/monitor.py`, a bridge): it
    /// is given [`MONITOR_LEAVE_TIMEOUT`] to leave; one that stays keeps the run's shared memory
    /// (a warning; a later run or `adcs ps` removes it) and never fails the run.
    fn cleanup_after_monitors(run: &RunConfig) -> Result<(), adcs_bus::BusError> {
        let start = Instant::now();
        loop {
            match adcs_bus::cleanup_stale_run(run) {
                Err(adcs_bus::BusError::RunAlive { alive, .. }) => {
                    if start.elapsed() >= MONITOR_LEAVE_TIMEOUT {
                        eprintln!(
                            "adcs: warning: run {}: {alive:?} still attached after the run \
                             ended; their shared memory is left to them (removed by a later \
                             run or `adcs ps`)",
                            run.run_id
                        );
                        return Ok(());
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                other => return other.map(|_| ()),
            }
        }
    }

    /// Starts the nodes and follows the run step by step on the membership list, answering the
    /// control requests of `adcs wheel add/remove` in between.
    fn follow(
        l: &Launch<'_>,
        children: &mut Children,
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
            by_id: std::collections::BTreeMap::new(),
            pending_adds: Vec::new(),
        };
        for w in &s.devices.wheels {
            children.spawn_wheel(&adcs_scenario::nodes::wheel_node_config(w, s, false), None)?;
            wheels
                .by_id
                .insert(w.id, (w.name.clone(), WheelState::OnBus));
        }
        for e in &s.timeline {
            if let adcs_scenario::TimelineEvent::AddWheel { wheel, .. } = e {
                wheels
                    .by_id
                    .entry(wheel.id)
                    .or_insert((wheel.name.clone(), WheelState::Planned));
            }
        }
        let control = super::control::Control::new(run_id);
        let mut last_control = Instant::now();
        let mut last_tick = last_control;
        let total = s.steps();
        let mut line = super::ProgressLine::new("ipc", total, s.simulation.dt_s, Instant::now());
        let mut last_progress = Instant::now();
        for k in 0..total {
            // The list of step k, read up to its marker (kept across polls).
            loop {
                if last_control.elapsed() >= super::control::POLL_PERIOD {
                    last_control = Instant::now();
                    for (path, req) in control.pending() {
                        let (ok, message) =
                            handle_request(&req, &mut wheels, children, announce, run_id, s);
                        match wheels.pending_adds.last_mut() {
                            // Answered at join: taken out of the pending requests now, so the
                            // next poll does not handle it again (and refuse the name as used).
                            Some(add) if ok && message.is_empty() => {
                                let taken = path.with_extension("taken");
                                add.reply = if std::fs::rename(&path, &taken).is_ok() {
                                    taken
                                } else {
                                    path
                                };
                            }
                            _ => control.reply(&path, ok, &message),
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
                                    let spec =
                                        adcs_scenario::nodes::wheel_spec_by_id(s, m.wheel_id)
                                            .ok_or_else(|| {
                                                format!(
                                                    "step {k}: wheel id {} is not in the scenario",
                                                    m.wheel_id
                                                )
                                            })?;
                                    children.spawn_wheel(
                                        &adcs_scenario::nodes::wheel_node_config(spec, s, false),
                                        None,
                                    )?;
                                }
                                Some(WheelState::Off) => {
                                    // Removed earlier and added again by the timeline: a new
                                    // process, once the old one (same node name) has left.
                                    let spec =
                                        adcs_scenario::nodes::wheel_spec_by_id(s, m.wheel_id)
                                            .ok_or_else(|| {
                                                format!(
                                                    "step {k}: wheel id {} is not in the scenario",
                                                    m.wheel_id
                                                )
                                            })?;
                                    let label = common::wheel_node_name(&spec.name);
                                    if !children.wait_for_exit_of(&label, l.watchdog) {
                                        return Err(format!(
                                            "step {k}: node {label} did not leave within the \
                                             watchdog, so it cannot join again"
                                        ));
                                    }
                                    // That wait was the launcher's work, not a stall.
                                    last_tick = Instant::now();
                                    children.spawn_wheel(
                                        &adcs_scenario::nodes::wheel_node_config(spec, s, false),
                                        None,
                                    )?;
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
            line.update(k);
        }
        line.finish();
        // Requests that came too late are refused, not left waiting.
        for (path, _) in control.pending() {
            control.reply(&path, false, "the run has finished its last step");
        }
        for add in std::mem::take(&mut wheels.pending_adds) {
            control.reply(
                &add.reply,
                false,
                "the run finished its last step before the wheel joined",
            );
        }
        Ok(())
    }
}

/// The run registry and the control channel of the ipc launcher, and the commands that use them
/// (`adcs ps`, `adcs wheel add/remove`).
///
/// # Design
/// Every `adcs run --transport ipc` registers itself as `RUNS/<run id>.json` (launcher
/// pid, scenario, output directory, start time), removed when it exits; `RUNS` is the per-user
/// `/tmp/adcs-<uid>/runs.d` ([`runs_dir`](control::runs_dir), mode 0700, files 0600), so
/// `adcs ps` lists and cleans only the caller's runs. The run's scenario copy is
/// `RUNS/<run id>.toml`. Control requests are
/// files in `RUNS/<run id>.ctl/`: the client writes `<request>.req` (JSON, written
/// under a temporary name and renamed, so the launcher never reads half a request); the launcher
/// polls the directory every [`POLL_PERIOD`](control::POLL_PERIOD) while it follows the run, answers with
/// `<request>.reply` (same atomic rename) and removes the request. Files rather than an iceoryx2
/// service because the launcher must reply (refusing duplicates with a reason), the bus has
/// publish/subscribe only and history 0 (a late subscriber misses the answer), and a file
/// request needs no shared-memory resources in the client, works while the run is starting and
/// leaves a readable trace when something hangs. The launcher validates a request against every
/// wheel name and id of the run (scenario, timeline and hot-plugged; never reused), starts a
/// hot-plugged wheel process itself (so it supervises and reaps it), and sends a removal to the
/// plant as a `WheelAnnounce` `Leave`; the plant applies both at its next step boundary
/// (`adcs_runtime::roles::PlantRole::apply_live`).
///
/// A registry entry whose launcher pid is gone is a dead run's: `adcs ps` reports it as dead and
/// removes it with the run's iceoryx2 resources (a new ipc run removes them silently). Run ids
/// are checked (`adcs_bus::is_valid_run_id`, and equal to the entry's file name) before any
/// path is built from them: an entry naming `../x` is reported and left alone.
pub mod control {
    use super::Failure;
    use std::path::{Path, PathBuf};
    use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

    /// Directory of the run registry and control requests: `runs.d` in the per-user
    /// `adcs_bus::user_dir` (a name no run id can have, so it is never taken for a run root).
    pub fn runs_dir() -> PathBuf {
        adcs_bus::user_dir().join("runs.d")
    }

    /// [`runs_dir`], created private (0700) if needed.
    fn private_runs_dir() -> Result<PathBuf, Failure> {
        let dir = runs_dir();
        adcs_bus::ensure_private_dir(&dir).map_err(|e| Failure::Run(e.to_string()))?;
        Ok(dir)
    }

    /// Where the launcher of run `run_id` keeps its copy of the scenario for the nodes.
    pub fn scenario_copy_path(run_id: &str) -> Result<PathBuf, Failure> {
        Ok(private_runs_dir()?.join(format!("{run_id}.toml")))
    }

    /// Writes `text` to a new file readable by this user only (0600).
    pub fn write_private(path: &Path, text: &str) -> std::io::Result<()> {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .mode(0o600)
            .open(path)?;
        f.write_all(text.as_bytes())
    }

    /// Removes the registry entry, control directory and scenario copy of run `run_id`.
    fn remove_entry(run_id: &str) {
        let _ = std::fs::remove_file(entry_path(run_id));
        let _ = std::fs::remove_dir_all(control_dir(run_id));
        let _ = std::fs::remove_file(runs_dir().join(format!("{run_id}.toml")));
    }

    /// Removes the entries (and iceoryx2 resources) of registered runs whose launcher is gone.
    pub fn collect_dead_entries() {
        for e in list_entries().0 {
            if !e.alive {
                if let Ok(r) = adcs_bus::RunConfig::new(&e.run_id) {
                    let _ = adcs_bus::cleanup_stale_run(&r);
                }
                remove_entry(&e.run_id);
            }
        }
    }

    /// Every readable registry entry with a valid run id, sorted by id, and the files that were
    /// skipped with the reason.
    fn list_entries() -> (Vec<Entry>, Vec<String>) {
        let mut entries = Vec::new();
        let mut skipped = Vec::new();
        let Ok(dir) = std::fs::read_dir(runs_dir()) else {
            return (entries, skipped);
        };
        for path in dir.flatten().map(|e| e.path()) {
            if path.extension().is_none_or(|x| x != "json") {
                continue;
            }
            match read_entry(&path) {
                Some(e) => entries.push(e),
                None => skipped.push(format!(
                    "{}: not a registry entry of a valid run id (ignored, nothing removed)",
                    path.display()
                )),
            }
        }
        entries.sort_by(|a, b| a.run_id.cmp(&b.run_id));
        (entries, skipped)
    }
    /// How often the launcher looks for requests (a request is answered within about this, plus
    /// one step of a run paced slower than that).
    pub const POLL_PERIOD: Duration = Duration::from_millis(50);
    /// How long a client waits for the launcher's answer.
    pub const REPLY_TIMEOUT: Duration = Duration::from_secs(10);

    /// Registry paths are only ever built from a checked run id (never `/`, never `..`).
    fn entry_path(run_id: &str) -> PathBuf {
        debug_assert!(adcs_bus::is_valid_run_id(run_id));
        runs_dir().join(format!("{run_id}.json"))
    }

    fn control_dir(run_id: &str) -> PathBuf {
        debug_assert!(adcs_bus::is_valid_run_id(run_id));
        runs_dir().join(format!("{run_id}.ctl"))
    }

    fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
        let tmp = path.with_extension("tmp");
        write_private(&tmp, text)?;
        std::fs::rename(&tmp, path)
    }

    fn now_unix_s() -> f64 {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64())
    }

    /// The launcher's registry entry and control directory; removed on drop.
    pub struct Registration {
        run_id: String,
    }

    impl Registration {
        /// Registers a run (best effort: a run without a registry entry still runs, it just
        /// cannot be listed or controlled).
        pub fn new(run_id: &str, scenario: &str, out: &Path) -> Self {
            let entry = serde_json::json!({
                "run_id": run_id,
                "pid": std::process::id(),
                "scenario": scenario,
                "out": out.display().to_string(),
                "start_unix_s": now_unix_s(),
            });
            let made = private_runs_dir().map_err(|e| e.to_string()).and_then(|_| {
                std::fs::create_dir_all(control_dir(run_id))
                    .and_then(|()| write_atomic(&entry_path(run_id), &entry.to_string()))
                    .map_err(|e| e.to_string())
            });
            if let Err(e) = made {
                eprintln!(
                    "adcs: warning: cannot register run {run_id} in {}: {e}",
                    runs_dir().display()
                );
            }
            Self {
                run_id: run_id.to_string(),
            }
        }
    }

    impl Drop for Registration {
        fn drop(&mut self) {
            remove_entry(&self.run_id);
        }
    }

    /// The launcher's side of the control directory.
    pub struct Control {
        dir: PathBuf,
    }

    impl Control {
        /// The control directory of run `run_id`.
        pub fn new(run_id: &str) -> Self {
            Self {
                dir: control_dir(run_id),
            }
        }

        /// The waiting requests, oldest name first (unreadable ones are answered as refused).
        pub fn pending(&self) -> Vec<(PathBuf, serde_json::Value)> {
            let Ok(entries) = std::fs::read_dir(&self.dir) else {
                return Vec::new();
            };
            let mut paths: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "req"))
                .collect();
            paths.sort();
            paths
                .into_iter()
                .map(|p| {
                    let v = std::fs::read_to_string(&p)
                        .ok()
                        .and_then(|t| serde_json::from_str(&t).ok())
                        .unwrap_or(serde_json::Value::Null);
                    (p, v)
                })
                .collect()
        }

        /// Answers the request at `path` and removes it.
        pub fn reply(&self, path: &Path, ok: bool, message: &str) {
            let answer = serde_json::json!({ "ok": ok, "message": message });
            let _ = write_atomic(&path.with_extension("reply"), &answer.to_string());
            let _ = std::fs::remove_file(path);
        }
    }

    /// Sends a request to the launcher of `run_id` and waits for its answer.
    fn request(run_id: &str, req: &serde_json::Value) -> Result<String, Failure> {
        if !adcs_bus::is_valid_run_id(run_id) {
            return Err(Failure::Input(format!(
                "--run {run_id:?}: expected a run id of 1 to 20 characters [A-Za-z0-9_-] (see `adcs ps`)"
            )));
        }
        let entry = read_entry(&entry_path(run_id)).ok_or_else(|| {
            Failure::Input(format!(
                "no run {run_id:?} (see `adcs ps`; runs are registered in {})",
                runs_dir().display()
            ))
        })?;
        if !entry.alive {
            return Err(Failure::Input(format!(
                "run {run_id}: its launcher (pid {}) is dead",
                entry.pid
            )));
        }
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let path = control_dir(run_id).join(format!("{nanos:020}-{}.req", std::process::id()));
        write_atomic(&path, &req.to_string())
            .map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
        let reply = path.with_extension("reply");
        let start = Instant::now();
        loop {
            if let Ok(text) = std::fs::read_to_string(&reply) {
                let _ = std::fs::remove_file(&reply);
                let v: serde_json::Value = serde_json::from_str(&text)
                    .map_err(|e| Failure::Run(format!("{}: {e}", reply.display())))?;
                let message = v["message"].as_str().unwrap_or("").to_string();
                return if v["ok"].as_bool() == Some(true) {
                    Ok(message)
                } else {
                    Err(Failure::Input(format!("refused: {message}")))
                };
            }
            if start.elapsed() > REPLY_TIMEOUT {
                let _ = std::fs::remove_file(&path);
                return Err(Failure::Run(format!(
                    "run {run_id}: no answer from the launcher within {} s",
                    REPLY_TIMEOUT.as_secs()
                )));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    struct Entry {
        run_id: String,
        pid: u32,
        scenario: String,
        start_unix_s: f64,
        alive: bool,
    }

    /// Whether process `pid` runs (not gone, not a zombie).
    fn pid_alive(pid: u32) -> bool {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
            stat.rfind(')')
                .and_then(|i| stat[i + 1..].split_whitespace().next())
                .is_some_and(|state| state != "Z" && state != "X")
        })
    }

    /// The entry at `path`, if it is one: its run id must be valid and equal to the file's name
    /// (an id is never trusted to build a path).
    fn read_entry(path: &Path) -> Option<Entry> {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
        let pid = u32::try_from(v["pid"].as_u64()?).ok()?;
        let run_id = v["run_id"].as_str()?;
        let stem = path.file_stem()?.to_str()?;
        if !adcs_bus::is_valid_run_id(run_id) || run_id != stem {
            return None;
        }
        Some(Entry {
            run_id: run_id.to_string(),
            pid,
            scenario: v["scenario"].as_str().unwrap_or("").to_string(),
            start_unix_s: v["start_unix_s"].as_f64().unwrap_or(0.0),
            alive: pid_alive(pid),
        })
    }

    /// `adcs wheel …`.
    #[derive(Debug, clap::Subcommand)]
    pub enum WheelCommand {
        /// Hot-plug a new wheel (the table 7 wheel, at rest) into a running ipc run: it joins at
        /// the next step boundary after its process announces itself.
        Add {
            /// Run id (see `adcs ps`).
            #[arg(long)]
            run: String,
            /// Spin axis in body axes, `X,Y,Z` (normalised).
            #[arg(long, allow_hyphen_values = true)]
            axis: String,
            /// Wheel name (default `rw<id>`); must be new in the run.
            #[arg(long)]
            name: Option<String>,
            /// Wheel id (default: one more than the largest of the run); must be new in the run.
            #[arg(long)]
            id: Option<u32>,
            /// Start `CMD` (through `sh -c`, the `adcs-wheel` arguments appended) instead of
            /// `adcs-wheel`, e.g. a Python wheel node.
            #[arg(long, value_name = "CMD", conflicts_with = "external")]
            exec: Option<String>,
            /// Start nothing: register a wheel whose process you start yourself (the launcher
            /// then accepts its join; the reply prints the arguments to give it).
            #[arg(long)]
            external: bool,
        },
        /// Take a wheel's node off the bus at the next step boundary. As the scenario's
        /// `remove_wheel`: the rotor stays mounted, unpowered, and spins down by friction.
        Remove {
            /// Run id (see `adcs ps`).
            #[arg(long)]
            run: String,
            /// Wheel name.
            name: String,
        },
    }

    /// Runs `adcs wheel …`.
    pub fn wheel(cmd: &WheelCommand) -> Result<(), Failure> {
        let (run, req) = match cmd {
            WheelCommand::Add {
                run,
                axis,
                name,
                id,
                exec,
                external,
            } => {
                let axis =
                    super::parse_axis(axis).map_err(|e| Failure::Input(format!("--axis {e}")))?;
                (
                    run,
                    serde_json::json!({
                        "op": "add", "axis": axis, "name": name, "id": id,
                        "exec": exec, "external": external,
                    }),
                )
            }
            WheelCommand::Remove { run, name } => {
                (run, serde_json::json!({ "op": "remove", "name": name }))
            }
        };
        let message = request(run, &req)?;
        println!("{message}");
        Ok(())
    }

    /// Runs `adcs ps`: every registered run with its nodes; dead runs are reported and removed.
    pub fn ps() -> Result<(), Failure> {
        // The private registry exists from the first use on (the launcher also makes it).
        let _ = private_runs_dir();
        let (entries, skipped) = list_entries();
        for text in &skipped {
            eprintln!("adcs: warning: {text}");
        }
        let mut out = std::io::stdout().lock();
        let now = now_unix_s();
        if entries.is_empty() {
            super::super::write_line(&mut out, format_args!("no ipc runs"))?;
        }
        for e in &entries {
            let state = if e.alive { "running" } else { "dead" };
            super::super::write_line(
                &mut out,
                format_args!(
                    "run {}  {state}  launcher pid {}  up {:.0} s  scenario {}",
                    e.run_id,
                    e.pid,
                    (now - e.start_unix_s).max(0.0),
                    e.scenario
                ),
            )?;
            let peers = adcs_bus::RunConfig::new(&e.run_id)
                .and_then(|r| adcs_bus::run_peers(&r))
                .unwrap_or_default();
            for p in &peers {
                super::super::write_line(
                    &mut out,
                    format_args!("  node {:<16} pid {:<8} {:?}", p.name, p.pid, p.state),
                )?;
            }
            if !e.alive {
                if let Ok(r) = adcs_bus::RunConfig::new(&e.run_id) {
                    let _ = adcs_bus::cleanup_stale_run(&r);
                }
                remove_entry(&e.run_id);
                super::super::write_line(
                    &mut out,
                    format_args!("  (launcher gone: entry and resources removed)"),
                )?;
            }
        }
        Ok(())
    }
}

/// One run at a time per output directory: `OUT/.adcs-run.lock`, held with `flock` by the
/// launcher and (inherited, see `ipc::Children::spawn`) by every node process of an ipc run, so
/// it stays held while any process of the run still writes, even after the launcher was killed.
mod out_lock {
    use super::Failure;
    use std::os::fd::{AsRawFd, RawFd};
    use std::path::Path;

    /// Name of the lock file in the output directory.
    pub const LOCK_FILE: &str = ".adcs-run.lock";

    /// The held lock (released on drop, or when the last process holding it ends).
    pub struct OutLock {
        file: std::fs::File,
    }

    impl OutLock {
        /// Takes the lock of `out`, or refuses (bad input: the directory is in use).
        pub fn acquire(out: &Path) -> Result<Self, Failure> {
            let path = out.join(LOCK_FILE);
            let file = std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
            // SAFETY: flock on a file descriptor we own; no memory effects.
            let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
            if r != 0 {
                let e = std::io::Error::last_os_error();
                return Err(if e.kind() == std::io::ErrorKind::WouldBlock {
                    Failure::Input(format!(
                        "{}: another run is writing this directory (lock {} is held); wait for \
                         it to end or choose another --out",
                        out.display(),
                        path.display()
                    ))
                } else {
                    Failure::Run(format!("{}: locking: {e}", path.display()))
                });
            }
            Ok(Self { file })
        }

        /// The descriptor the ipc nodes inherit.
        pub fn raw_fd(&self) -> RawFd {
            self.file.as_raw_fd()
        }
    }

    /// Removes the `.metrics-<run id>.txt` files of earlier ipc runs into `out` that were killed
    /// before removing them (called with the lock held: no live run writes there).
    pub fn remove_stale_metrics(out: &Path) {
        let Ok(entries) = std::fs::read_dir(out) else {
            return;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with(".metrics-") && name.ends_with(".txt") {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

/// The mission figures of `summary.json` (thesis ch. 12) as lines for the terminal.
fn mission_lines(m: &adcs_metrics::mission::MissionSummary) -> Vec<String> {
    let hours = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{:.2} h", t / 3600.0));
    let at = |what: &str, t: Option<f64>| {
        t.map_or(format!("not {what}"), |t| {
            format!("{what} at {:.2} h", t / 3600.0)
        })
    };
    let deg = |d: Option<f64>| d.map_or("-".to_string(), |d| format!("{d:.3}°"));
    let mut out = vec![format!(
        "mission: {} (thesis: about 8 h); panels {}, outer magnetometer {}; regulating {:.1} % of the time",
        at("detumbled", m.detumbled_t_s),
        at("deployed", m.panels_deployed_t_s),
        at("deployed", m.outer_mag_deployed_t_s),
        m.regulation_fraction * 100.0
    )];
    for scan in &m.scans {
        out.push(if scan.performed {
            format!(
                "SAR scan {}: performed, max pointing error {} (requirement 0.25°), max knowledge error {}, mean roll {}",
                scan.utc,
                deg(scan.max_pointing_error_deg),
                deg(scan.max_estimation_error_deg),
                deg(scan.mean_roll_deg)
            )
        } else {
            format!("SAR scan {}: NOT performed", scan.utc)
        });
    }
    for lp in &m.low_power {
        out.push(format!(
            "low power at {}: battery recovered at {}, max pointing error {}",
            hours(Some(lp.t_s)),
            hours(lp.recovered_t_s),
            deg(lp.max_pointing_error_deg)
        ));
    }
    for f in &m.failures {
        out.push(format!(
            "{} failed at {}: max pointing error {} (before: {}; thesis: about 5–15°)",
            f.what,
            hours(Some(f.t_s)),
            deg(f.max_pointing_error_deg),
            deg(f.pointing_error_before_deg)
        ));
    }
    if let (Some(min), Some(last)) = (m.min_battery_level, m.final_battery_level) {
        out.push(format!(
            "battery: lowest {min:.4}, final {last:.3}, empty for {:.0} s",
            m.battery_empty_s
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{ProgressLine, clock};
    use std::time::Instant;

    #[test]
    fn the_progress_line_shows_simulated_time_speed_and_eta() {
        // 1 s steps, 3600 of them; 900 done (steps 0..=899) in 30 s of wall time: a quarter
        // done, 900 s simulated → 30× real time, 90 s to go at the same pace.
        let line = ProgressLine::new("ipc", 3600, 1.0, Instant::now());
        let text = line.text(899, 30.0);
        assert!(text.starts_with("[ipc] [#######"), "{text}");
        assert!(text.contains(" 25.0%"), "{text}");
        assert!(text.contains("t = 0:15:00 of 1:00:00"), "{text}");
        assert!(text.contains("30× real time"), "{text}");
        assert!(text.ends_with("ETA 90 s"), "{text}");
        // The last step fills the bar.
        assert!(
            line.text(3599, 1.0)
                .contains(&format!("[{}]", "#".repeat(30)))
        );
    }

    #[test]
    fn clock_formats_hours_minutes_seconds() {
        assert_eq!(clock(0.0), "0:00:00");
        assert_eq!(clock(129_600.0), "36:00:00");
        assert_eq!(clock(3_661.4), "1:01:01");
    }
}

/// Parses a wheel axis `X,Y,Z` (`adcs wheel add --axis`).
///
/// # Errors
/// Not three comma-separated numbers.
fn parse_axis(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let bad = || format!("{text:?}: expected three numbers X,Y,Z");
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p.parse().map_err(|_| bad())?;
    }
    Ok(out)
}

#[cfg(test)]
mod axis_tests {
    #[test]
    fn axes_parse() {
        assert_eq!(super::parse_axis("0, 0,1").unwrap(), [0.0, 0.0, 1.0]);
        assert!(super::parse_axis("0,1").is_err());
        assert!(super::parse_axis("0,1,x").is_err());
    }
}
