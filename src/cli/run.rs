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
struct ProgressLine {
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

    fn new(label: &'static str, total_steps: u64, dt_s: f64, start: Instant) -> Self {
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
    fn update(&mut self, step: u64) {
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
    fn finish(&mut self) {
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

/// What the ipc launcher reports, shown as in process: the progress line and the warnings.
#[derive(Default)]
struct IpcMonitor {
    line: Option<ProgressLine>,
}

impl adcs_launcher::Monitor for IpcMonitor {
    fn steps_begin(&mut self, total_steps: u64, dt_s: f64) {
        self.line = Some(ProgressLine::new("ipc", total_steps, dt_s, Instant::now()));
    }

    fn step_done(&mut self, step: u64) {
        if let Some(line) = &mut self.line {
            line.update(step);
        }
    }

    fn steps_ended(&mut self) {
        if let Some(line) = &mut self.line {
            line.finish();
        }
    }

    fn warning(&mut self, text: &str) {
        eprintln!("adcs: warning: {text}");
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
    // One run at a time per output directory (held by the ipc nodes too).
    let lock = adcs_launcher::OutLock::acquire(&out)?;
    adcs_launcher::remove_stale_metrics(&out);

    let outcome = match args.transport {
        Transport::Inproc => run_inproc(
            &name,
            &text,
            &scenario,
            &out,
            speed,
            args.foxglove.as_deref(),
        )?,
        Transport::Ipc => {
            let launch = adcs_launcher::Launch {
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
            };
            let o = adcs_launcher::run_ipc(&launch, &mut IpcMonitor::default())?;
            Outcome {
                metrics: o.metrics,
                wall_s: o.wall_s,
                error: o.error,
            }
        }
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
