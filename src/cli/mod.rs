//! Command-line interface (clap derive). Each subcommand lives in its own module.
//!
//! Exit codes (documented in the README):
//! - 0: success;
//! - 1: the run itself failed (a model refused a state, an I/O error while writing);
//! - 2: bad input: unknown flag, unparsable number, invalid value, malformed input file;
//! - 3: the run ran to the end but a requirement of the scenario (`[[requirements]]`) failed.

mod analyze;
mod bench;
mod bus;
mod distortion;
mod env;
mod export;
mod montecarlo;
mod orbit;
mod replay;
mod report;
mod report_summary;
mod run;
mod scenario;
mod sensor;
mod study;
mod wheel;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code for a run that failed for a reason other than its input.
pub const EXIT_RUN_FAILED: u8 = 1;
/// Exit code for bad input (also what clap uses for usage errors).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a run that ran but failed a requirement.
pub const EXIT_REQUIREMENT_FAILED: u8 = 3;

/// A failure, classified by whose fault it is.
#[derive(Debug)]
pub enum Failure {
    /// The user's input is wrong: exit code 2.
    Input(String),
    /// Something went wrong while running: exit code 1.
    Run(String),
    /// The run ran to the end but a requirement failed: exit code 3.
    Requirement(String),
    /// The reader of stdout went away (`adcs export … | head`): a normal end, exit 0 silently.
    OutputClosed,
}

impl Failure {
    fn exit_code(&self) -> u8 {
        match self {
            Failure::Input(_) => EXIT_BAD_INPUT,
            Failure::Run(_) => EXIT_RUN_FAILED,
            Failure::Requirement(_) => EXIT_REQUIREMENT_FAILED,
            Failure::OutputClosed => 0,
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Input(m) | Failure::Run(m) | Failure::Requirement(m) => f.write_str(m),
            Failure::OutputClosed => f.write_str("the reader of the output went away"),
        }
    }
}

/// The launcher's errors by whose fault they are: the caller's input (exit code 2) or the run (1).
impl From<adcs_launcher::LaunchError> for Failure {
    fn from(e: adcs_launcher::LaunchError) -> Self {
        if e.is_bad_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Run(e.to_string())
        }
    }
}

/// Attitude determination and control simulator for small satellites (thesis case study: Infante).
#[derive(Debug, Parser)]
#[command(name = "adcs", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (default: the embedded 36-hour mission of scenarios/infante_mission.toml)
    /// and write its summary, time series and recording to the output directory.
    Run(run::RunArgs),
    /// Scenario files: check, list, show (resolved), the reference of every field.
    #[command(subcommand)]
    Scenario(scenario::ScenarioCommand),
    /// Figures of a recorded run (PNG and SVG) and an HTML page with its summary.
    Report(report::ReportArgs),
    /// Feed one node the inputs recorded in a run and compare its outputs with the recorded
    /// ones, bit for bit.
    Replay(replay::ReplayArgs),
    /// List the channels of a recording, or export one as JSON lines or CSV.
    Export(export::ExportArgs),
    /// The recorded test fixtures of `tests/fixtures/` (`regen` records them again).
    #[command(subcommand)]
    Fixtures(replay::FixturesCommand),
    /// The torque distortion 𝔻 = D·Dᵀ of the dot distribution for a wheel assembly, its effect on
    /// ωn and ζ (eq. 157–159) and a linearised closed-loop stability check.
    Distortion(distortion::DistortionArgs),
    /// Whole-run throughput of both transports (steps/s, per-step bus overhead), measured in
    /// one invocation.
    Bench(bench::BenchArgs),
    /// Propagate an orbit and print its GCI state as CSV (Keplerian with J2 RAAN drift).
    Orbit(orbit::OrbitArgs),
    /// Evaluate the environment models at points read from a CSV file.
    #[command(subcommand)]
    Env(env::EnvCommand),
    /// Inspect a sensor model (Allan deviation of the gyroscopes).
    #[command(subcommand)]
    Sensor(sensor::SensorCommand),
    /// Analyses of the disturbance environment (the optimal pitch study of §6.4).
    #[command(subcommand)]
    Analyze(analyze::AnalyzeCommand),
    /// Control studies that are not full runs: detumbling (table 8), desaturation (figs 65–66).
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Monte Carlo campaigns: plan, run shards (locally or as a Slurm array), status, merge,
    /// rerun one run.
    #[command(subcommand, name = "montecarlo")]
    MonteCarlo(montecarlo::MonteCarloCommand),
    /// List the running `--transport ipc` runs and their nodes (dead runs are cleaned up).
    Ps,
    /// The attitude bus for nodes written in other languages (`schema --python`).
    #[command(subcommand)]
    Bus(bus::BusCommand),
    /// Hot-plug wheels into a running `--transport ipc` run.
    #[command(subcommand)]
    Wheel(wheel::WheelCommand),
}

/// Parses the command line, runs the command, reports a failure on one line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Scenario(cmd) => scenario::run(&cmd),
        Command::Report(args) => report::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Fixtures(cmd) => replay::fixtures(&cmd),
        Command::Distortion(args) => distortion::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Orbit(args) => orbit::run(&args),
        Command::Env(cmd) => env::run(&cmd),
        Command::Sensor(cmd) => sensor::run(&cmd),
        Command::Analyze(cmd) => analyze::run(&cmd),
        Command::Study(cmd) => study::run(&cmd),
        Command::MonteCarlo(cmd) => montecarlo::run(&cmd),
        Command::Bus(cmd) => bus::run(&cmd),
        Command::Ps => wheel::ps(),
        Command::Wheel(cmd) => wheel::wheel(&cmd),
    };
    match result {
        Ok(()) | Err(Failure::OutputClosed) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {failure}");
            ExitCode::from(failure.exit_code())
        }
    }
}

/// Writes a line to stdout, turning a full disk into a run failure and a closed pipe into
/// [`Failure::OutputClosed`].
pub fn write_line(
    out: &mut impl std::io::Write,
    line: std::fmt::Arguments<'_>,
) -> Result<(), Failure> {
    out.write_fmt(line)
        .and_then(|()| out.write_all(b"\n"))
        .map_err(output_failure)
}

/// A failure to write the output: a closed pipe (`| head`) is a normal end of the output, any
/// other error a run failure.
pub fn output_failure(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::OutputClosed
    } else {
        Failure::Run(format!("writing output: {e}"))
    }
}

/// Opens the CSV destination: a file, or stdout when `path` is `None`.
pub fn csv_sink(path: Option<&std::path::Path>) -> Result<Box<dyn std::io::Write>, Failure> {
    match path {
        Some(p) => std::fs::File::create(p)
            .map(|f| Box::new(std::io::BufWriter::new(f)) as Box<dyn std::io::Write>)
            .map_err(|e| Failure::Run(format!("{}: {e}", p.display()))),
        None => Ok(Box::new(std::io::BufWriter::new(std::io::stdout()))),
    }
}

/// Writes a figure as SVG or PNG, chosen by the file extension.
pub fn save_figure(figure: &adcs_plot::Figure, path: &std::path::Path) -> Result<(), Failure> {
    let bytes = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => adcs_plot::to_svg(figure)
            .map_err(|e| Failure::Run(e.to_string()))?
            .into_bytes(),
        Some("png") => adcs_plot::to_png(figure).map_err(|e| Failure::Run(e.to_string()))?,
        _ => {
            return Err(Failure::Input(format!(
                "--plot {}: expected a file name ending in .svg or .png",
                path.display()
            )));
        }
    };
    std::fs::write(path, bytes).map_err(|e| Failure::Run(format!("{}: {e}", path.display())))
}

/// A plotting error is a bug in the figure code, reported as a run failure.
pub fn plot_failure(e: adcs_plot::PlotError) -> Failure {
    Failure::Run(format!("drawing the figure: {e}"))
}
