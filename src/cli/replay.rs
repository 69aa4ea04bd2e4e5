//! `adcs replay RUN.mcap --node ads|modes|mtq|wheel:NAME [--check]` and `adcs fixtures regen`.
//!
//! Replay feeds one node the inputs recorded in a run and compares its outputs with the recorded
//! ones bit for bit (see `adcs_recording::replay` for which channels are inputs and outputs). The
//! fixtures are small recordings in `tests/fixtures/` that `cargo test` replays: each
//! `tests/fixtures/NAME.toml` scenario is recorded to `tests/fixtures/NAME.mcap` by
//! `adcs fixtures regen`, which refuses to overwrite a recording unless `--force` is given.

use super::Failure;
use adcs_recording::Recorder;
use adcs_recording::replay::{NodeSel, replay_file};
use adcs_runtime::Engine;
use adcs_scenario::Scenario;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The recording (`run.mcap`, or a run directory holding one).
    recording: PathBuf,
    /// The node to replay: `ads`, `modes`, `mtq` or `wheel:NAME` (e.g. `wheel:rw3`).
    #[arg(long)]
    node: String,
    /// Stop at the first difference and exit with status 1 if there is one.
    #[arg(long)]
    check: bool,
    /// Replay with this scenario file instead of the one recorded in the file (the recorded
    /// seed is kept): shows how a changed configuration changes the node's outputs.
    #[arg(long)]
    scenario: Option<PathBuf>,
}

/// Runs `adcs replay`.
pub fn run(args: &ReplayArgs) -> Result<(), Failure> {
    let path = if args.recording.is_dir() {
        args.recording.join("run.mcap")
    } else {
        args.recording.clone()
    };
    let node: NodeSel = args.node.parse().map_err(Failure::Input)?;
    let over = match &args.scenario {
        Some(p) => Some((
            p.display().to_string(),
            std::fs::read_to_string(p)
                .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?,
        )),
        None => None,
    };
    // Streams the file: memory does not grow with the recording's length (issue 20).
    let (report, truncated) = replay_file(
        &path,
        over.as_ref().map(|(f, t)| (f.as_str(), t.as_str())),
        &node,
        args.check,
    )
    .map_err(Failure::Input)?;
    if let Some(why) = &truncated {
        println!(
            "{}: the file ends early ({why}); replayed what is complete",
            path.display()
        );
    }
    let last = report.first_step + report.steps;
    println!(
        "{}: replayed {node} over steps {}..{last}: {} output messages compared, {} differ",
        path.display(),
        report.first_step,
        report.messages,
        report.differing_messages
    );
    if let Some(why) = &report.stopped {
        println!("stopped: {why}");
    }
    match &report.first {
        // Nothing compared is nothing proven: never "bit-identical" over 0 messages.
        None if report.messages == 0 => Err(Failure::Input(format!(
            "{}: replay of {node} compared no output message (no step of the recording holds \
             all of its inputs and outputs)",
            path.display()
        ))),
        None => {
            println!("bit-identical");
            Ok(())
        }
        Some(m) => {
            println!("first difference: {m}");
            if args.check {
                Err(Failure::Run(format!(
                    "replay of {node} differs from the recording at step {}: {} {}",
                    m.step,
                    m.topic,
                    if m.field.is_empty() {
                        "(message)"
                    } else {
                        &m.field
                    }
                )))
            } else {
                Ok(())
            }
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum FixturesCommand {
    /// Record every `DIR/NAME.toml` scenario to `DIR/NAME.mcap` (in-process transport).
    Regen {
        /// Fixture directory.
        #[arg(long, default_value = "tests/fixtures")]
        dir: PathBuf,
        /// Overwrite recordings that exist.
        #[arg(long)]
        force: bool,
    },
}

/// Largest fixture recording: fixtures are committed, so they stay small.
const MAX_FIXTURE_BYTES: u64 = 2 * 1024 * 1024;

/// Records one scenario to `mcap`, in process, as `adcs run` does.
pub fn record(label: &str, text: &str, scenario: &Scenario, mcap: &Path) -> Result<u64, Failure> {
    let mut engine = Engine::new(scenario).map_err(|e| Failure::Input(format!("{label}: {e}")))?;
    let mut recorder =
        Recorder::create_for_run(mcap, scenario, label, text).map_err(Failure::Run)?;
    let steps = engine
        .run(&mut recorder, &AtomicBool::new(false))
        .map_err(|e| Failure::Run(format!("{label}: {e}")));
    recorder
        .finish()
        .map_err(|e| Failure::Run(format!("{}: {e}", mcap.display())))?;
    steps
}

/// Runs `adcs fixtures …`.
pub fn fixtures(cmd: &FixturesCommand) -> Result<(), Failure> {
    let FixturesCommand::Regen { dir, force } = cmd;
    let mut scenarios: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Failure::Input(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenarios.sort();
    if scenarios.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no NAME.toml scenarios to record",
            dir.display()
        )));
    }
    let targets: Vec<(PathBuf, PathBuf)> = scenarios
        .into_iter()
        .map(|s| (s.with_extension("mcap"), s))
        .collect();
    let existing: Vec<String> = targets
        .iter()
        .filter(|(m, _)| m.exists())
        .map(|(m, _)| m.display().to_string())
        .collect();
    if !existing.is_empty() && !force {
        return Err(Failure::Input(format!(
            "{} exist; pass --force to overwrite them",
            existing.join(", ")
        )));
    }
    for (mcap, toml) in &targets {
        let text = std::fs::read_to_string(toml)
            .map_err(|e| Failure::Input(format!("{}: {e}", toml.display())))?;
        // The label is the file name only, so a fixture does not depend on where it was made.
        let label = toml.file_name().map_or_else(
            || toml.display().to_string(),
            |n| n.to_string_lossy().into(),
        );
        let scenario = Scenario::parse(&label, &text).map_err(|e| Failure::Input(e.to_string()))?;
        let steps = record(&label, &text, &scenario, mcap)?;
        let bytes = std::fs::metadata(mcap)
            .map_err(|e| Failure::Run(format!("{}: {e}", mcap.display())))?
            .len();
        println!("{}: {steps} steps, {bytes} bytes", mcap.display());
        if bytes > MAX_FIXTURE_BYTES {
            return Err(Failure::Input(format!(
                "{}: {bytes} bytes, more than the {MAX_FIXTURE_BYTES} allowed for a fixture: \
                 shorten {}",
                mcap.display(),
                toml.display()
            )));
        }
    }
    Ok(())
}
