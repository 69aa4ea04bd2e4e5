//! `adcs scenario …`: check, list and print scenarios, their resolved form and the reference of
//! every table and field (`docs/scenarios.md` is its output); and the name lookup of `adcs run`.

use super::{Failure, write_line};
use adcs_scenario::Scenario;
use clap::Subcommand;
use std::path::{Path, PathBuf};

/// Every scenario of `scenarios/`, embedded by name (a test keeps the list equal to the folder).
pub const EMBEDDED: &[(&str, &str)] = &[
    (
        "bench_rw_pd",
        include_str!("../../scenarios/bench_rw_pd.toml"),
    ),
    (
        "cruise_sun_mag",
        include_str!("../../scenarios/cruise_sun_mag.toml"),
    ),
    (
        "detumble_table8",
        include_str!("../../scenarios/detumble_table8.toml"),
    ),
    (
        "fig62_double4_dot",
        include_str!("../../scenarios/fig62_double4_dot.toml"),
    ),
    (
        "fig62_pyramid4_blind",
        include_str!("../../scenarios/fig62_pyramid4_blind.toml"),
    ),
    (
        "fig62_pyramid4_dot",
        include_str!("../../scenarios/fig62_pyramid4_dot.toml"),
    ),
    (
        "fig62_pyramid4_pinv",
        include_str!("../../scenarios/fig62_pyramid4_pinv.toml"),
    ),
    (
        "fig62_pyramid4_registry",
        include_str!("../../scenarios/fig62_pyramid4_registry.toml"),
    ),
    (
        "fig62_pyramid6_dot",
        include_str!("../../scenarios/fig62_pyramid6_dot.toml"),
    ),
    (
        "gains_switch",
        include_str!("../../scenarios/gains_switch.toml"),
    ),
    (
        "infante_mission",
        include_str!("../../scenarios/infante_mission.toml"),
    ),
    (
        "mc_pointing60",
        include_str!("../../scenarios/mc_pointing60.toml"),
    ),
    (
        "roll2_zeta05_dot",
        include_str!("../../scenarios/roll2_zeta05_dot.toml"),
    ),
    (
        "roll2_zeta05_pinv",
        include_str!("../../scenarios/roll2_zeta05_pinv.toml"),
    ),
    ("roll30", include_str!("../../scenarios/roll30.toml")),
    (
        "steady_lvlh_st",
        include_str!("../../scenarios/steady_lvlh_st.toml"),
    ),
    (
        "steady_roll30_st",
        include_str!("../../scenarios/steady_roll30_st.toml"),
    ),
    (
        "step60_zeta10",
        include_str!("../../scenarios/step60_zeta10.toml"),
    ),
    (
        "step60_zeta15",
        include_str!("../../scenarios/step60_zeta15.toml"),
    ),
    (
        "wheel_swap",
        include_str!("../../scenarios/wheel_swap.toml"),
    ),
];

#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Validate a scenario without running it.
    Check {
        /// Scenario file, or the name of an embedded scenario (`adcs scenario list`).
        file: PathBuf,
    },
    /// List the embedded scenarios (the files of scenarios/) with their first comment line.
    List,
    /// Print a scenario: an embedded one by name as written, or with --resolved any scenario
    /// with every default filled in.
    Show {
        /// Name of an embedded scenario (`roll30`) or, with --resolved, a file.
        name: PathBuf,
        /// Print the scenario as the simulator reads it: every table and default filled in.
        #[arg(long)]
        resolved: bool,
    },
    /// Print a scenario with every default filled in (same as `show --resolved`; default: the
    /// mission `adcs run` flies without a scenario).
    Defaults {
        /// Scenario file or embedded name.
        file: Option<PathBuf>,
    },
    /// Print the reference of every scenario table and field as Markdown (docs/scenarios.md).
    Reference,
}

/// The embedded scenario called `name` (`roll30` or `roll30.toml`).
pub fn embedded(name: &str) -> Option<&'static str> {
    let stem = name.strip_suffix(".toml").unwrap_or(name);
    EMBEDDED.iter().find(|(n, _)| *n == stem).map(|(_, t)| *t)
}

/// Reads a scenario given on the command line: a file if it exists, else `scenarios/NAME.toml`
/// under the current directory, else the embedded scenario of that name. Returns the name used
/// in messages and the text.
///
/// # Errors
/// Nothing of that name (the message lists the embedded names), or an unreadable file.
pub fn read(arg: &Path) -> Result<(String, String), Failure> {
    let read_file = |p: &Path| {
        std::fs::read_to_string(p)
            .map(|t| (p.display().to_string(), t))
            .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))
    };
    if arg.exists() {
        return read_file(arg);
    }
    let bare_name = arg.components().count() == 1;
    if let Some(name) = arg.to_str().filter(|_| bare_name) {
        let stem = name.strip_suffix(".toml").unwrap_or(name);
        let in_folder = Path::new("scenarios").join(format!("{stem}.toml"));
        if in_folder.exists() {
            return read_file(&in_folder);
        }
        if let Some(text) = embedded(stem) {
            return Ok((
                format!("scenarios/{stem}.toml (embedded)"),
                text.to_string(),
            ));
        }
    }
    Err(Failure::Input(format!(
        "{}: no such file, and not the name of an embedded scenario (have: {})",
        arg.display(),
        EMBEDDED
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

fn parse(arg: &Path) -> Result<(String, Scenario), Failure> {
    let (name, text) = read(arg)?;
    let s = Scenario::parse(&name, &text).map_err(|e| Failure::Input(e.to_string()))?;
    Ok((name, s))
}

/// The first comment line of a scenario file, its one-line summary.
fn summary_line(text: &str) -> &str {
    text.lines()
        .find_map(|l| l.strip_prefix('#'))
        .map_or("", str::trim)
}

/// `scenario` as TOML with every default filled in.
///
/// # Errors
/// A value TOML cannot hold (a bug: every scenario type serialises).
pub fn resolved_toml(scenario: &Scenario) -> Result<String, Failure> {
    toml::to_string(&scenario.resolved())
        .map_err(|e| Failure::Run(format!("writing the resolved scenario: {e}")))
}

/// Runs `adcs scenario …`.
pub fn run(cmd: &ScenarioCommand) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match cmd {
        ScenarioCommand::Check { file } => {
            let (name, s) = parse(file)?;
            // The complete set-up `adcs run` makes (plant, every node's configuration): check
            // ok ⇒ the run starts.
            adcs_runtime::Engine::new(&s).map_err(|e| Failure::Input(format!("{name}: {e}")))?;
            write_line(
                &mut out,
                format_args!(
                    "{name}: ok ({} steps of {} s, {} wheels, {} timeline events)",
                    s.steps(),
                    s.simulation.dt_s,
                    s.devices.wheels.len(),
                    s.timeline.len()
                ),
            )
        }
        ScenarioCommand::List => {
            let width = EMBEDDED.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
            for (name, text) in EMBEDDED {
                write_line(
                    &mut out,
                    format_args!("{name:width$}  {}", summary_line(text)),
                )?;
            }
            Ok(())
        }
        ScenarioCommand::Show { name, resolved } => {
            if *resolved {
                let (_, s) = parse(name)?;
                return write_line(&mut out, format_args!("{}", resolved_toml(&s)?.trim_end()));
            }
            let text = name.to_str().and_then(embedded).ok_or_else(|| {
                Failure::Input(format!(
                    "{}: not the name of an embedded scenario (`adcs scenario list`); \
                     use --resolved to print a file",
                    name.display()
                ))
            })?;
            write_line(&mut out, format_args!("{}", text.trim_end()))
        }
        ScenarioCommand::Defaults { file } => {
            let (_, s) = parse(file.as_deref().unwrap_or(Path::new("infante_mission")))?;
            write_line(&mut out, format_args!("{}", resolved_toml(&s)?.trim_end()))
        }
        ScenarioCommand::Reference => {
            let text = adcs_scenario::reference::markdown()
                .map_err(|e| Failure::Run(format!("building the reference: {e}")))?;
            write_line(&mut out, format_args!("{}", text.trim_end()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_the_scenarios_folder_is_embedded() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| {
                let name = e.unwrap().file_name().into_string().unwrap();
                name.strip_suffix(".toml").map(str::to_string)
            })
            .collect();
        on_disk.sort();
        let embedded: Vec<String> = EMBEDDED.iter().map(|(n, _)| n.to_string()).collect();
        assert_eq!(embedded, on_disk);
        for (name, text) in EMBEDDED {
            assert!(!summary_line(text).is_empty(), "{name} has no summary line");
            let on_disk = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
            assert_eq!(*text, on_disk);
        }
    }

    #[test]
    fn a_bare_name_finds_the_embedded_scenario() {
        let (name, text) = read(Path::new("roll30")).unwrap();
        assert!(name.contains("roll30.toml"), "{name}");
        assert!(text.contains("[simulation]"));
        let e = read(Path::new("no_such_scenario")).unwrap_err().to_string();
        assert!(
            e.contains("no_such_scenario") && e.contains("roll30"),
            "{e}"
        );
        assert!(read(Path::new("nowhere/roll30")).is_err());
    }

    #[test]
    fn the_resolved_form_of_every_embedded_scenario_reads_back_the_same() {
        for (name, text) in EMBEDDED {
            let s = Scenario::parse(name, text).unwrap();
            let resolved = resolved_toml(&s).unwrap();
            let back = Scenario::parse(name, &resolved)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{resolved}"));
            assert_eq!(back, s.resolved(), "{name}");
            assert_eq!(
                format!("{:?}", back.plant_setup()),
                format!("{:?}", s.plant_setup()),
                "{name}"
            );
        }
    }
}
