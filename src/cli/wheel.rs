//! `adcs wheel add/remove` and `adcs ps`: requests to the launcher of a running ipc run and the
//! list of the registered runs ([`adcs_launcher::control`], [`adcs_launcher::registry`]).

use super::{Failure, write_line};
use adcs_launcher::{AddWheel, RemoveWheel, Request};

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
    let (run, request) = match cmd {
        WheelCommand::Add {
            run,
            axis,
            name,
            id,
            exec,
            external,
        } => {
            let axis = parse_axis(axis).map_err(|e| Failure::Input(format!("--axis {e}")))?;
            (
                run,
                Request::Add(AddWheel {
                    axis,
                    name: name.clone(),
                    id: *id,
                    exec: exec.clone(),
                    external: *external,
                }),
            )
        }
        WheelCommand::Remove { run, name } => {
            (run, Request::Remove(RemoveWheel { name: name.clone() }))
        }
    };
    let message = adcs_launcher::control::send(run, &request)?;
    write_line(&mut std::io::stdout().lock(), format_args!("{message}"))
}

/// Runs `adcs ps`: every registered run with its nodes; dead runs are reported and removed.
pub fn ps() -> Result<(), Failure> {
    // The private registry exists from the first use on (the launcher also makes it).
    let _ = adcs_launcher::registry::private_runs_dir();
    let (entries, skipped) = adcs_launcher::list_runs();
    for text in &skipped {
        eprintln!("adcs: warning: {text}");
    }
    let mut out = std::io::stdout().lock();
    if entries.is_empty() {
        write_line(&mut out, format_args!("no ipc runs"))?;
    }
    for e in &entries {
        let state = if e.alive { "running" } else { "dead" };
        write_line(
            &mut out,
            format_args!(
                "run {}  {state}  launcher pid {}  up {:.0} s  scenario {}",
                e.run_id,
                e.pid,
                e.age_s(),
                e.scenario
            ),
        )?;
        for p in &e.nodes() {
            write_line(
                &mut out,
                format_args!("  node {:<16} pid {:<8} {:?}", p.name, p.pid, p.state),
            )?;
        }
        if !e.alive {
            e.remove();
            write_line(
                &mut out,
                format_args!("  (launcher gone: entry and resources removed)"),
            )?;
        }
    }
    Ok(())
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
mod tests {
    #[test]
    fn axes_parse() {
        assert_eq!(super::parse_axis("0, 0,1").unwrap(), [0.0, 0.0, 1.0]);
        assert!(super::parse_axis("0,1").is_err());
        assert!(super::parse_axis("0,1,x").is_err());
    }
}
