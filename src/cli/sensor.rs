//! `adcs sensor allan`: the overlapping Allan deviation of a simulated gyroscope (eq. 88).

use super::{Failure, csv_sink, plot_failure, save_figure, write_line};
use adcs_plot::{Axis, Figure, LineStyle, Panel, RefLine, Series};
use adcs_sensors::{allan::gyro_allan_curve, gyro::GyroParams};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum SensorCommand {
    /// Simulate a gyroscope at rest and print its overlapping Allan deviation (eq. 88) at
    /// log-spaced cluster times as CSV `tau_s,adev_deg_s,analytic_deg_s,relative_uncertainty`
    /// (figs 28–30). `analytic_deg_s` is the Allan deviation of the modelled process (angle random
    /// walk plus first-order Gauss–Markov bias), the test's independent truth.
    Allan(AllanArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum GyroKind {
    /// Bosch BMG250, the coarse gyro (table 3).
    Bmg250,
    /// Safran STIM210, the precise gyro (table 4).
    Stim210,
}

#[derive(Debug, Args)]
pub struct AllanArgs {
    /// Which gyroscope.
    #[arg(long, value_enum)]
    gyro: GyroKind,
    /// Number of samples.
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Sample interval (s).
    #[arg(long, default_value_t = 1.0)]
    dt_s: f64,
    /// Write the CSV here instead of stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw the log-log plot (figs 28–30) to this .svg or .png file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Runs the command.
pub fn run(cmd: &SensorCommand) -> Result<(), Failure> {
    let SensorCommand::Allan(args) = cmd;
    let params = match args.gyro {
        GyroKind::Bmg250 => GyroParams::bmg250(),
        GyroKind::Stim210 => GyroParams::stim210(),
    };
    let curve = gyro_allan_curve(&params, args.samples, args.seed, args.dt_s)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let mut out = csv_sink(args.csv.as_deref())?;
    write_line(
        &mut out,
        format_args!("tau_s,adev_deg_s,analytic_deg_s,relative_uncertainty"),
    )?;
    for p in &curve {
        write_line(
            &mut out,
            format_args!(
                "{},{:.9e},{:.9e},{:.4}",
                p.tau_s,
                p.adev_rad_per_s.to_degrees(),
                p.analytic_rad_per_s.to_degrees(),
                p.relative_uncertainty
            ),
        )?;
    }
    out.flush().map_err(super::output_failure)?;
    if let Some(path) = &args.plot {
        let tau: Vec<f64> = curve.iter().map(|p| p.tau_s).collect();
        let sim: Vec<f64> = curve
            .iter()
            .map(|p| p.adev_rad_per_s.to_degrees())
            .collect();
        let model: Vec<f64> = curve
            .iter()
            .map(|p| p.analytic_rad_per_s.to_degrees())
            .collect();
        // The −½-slope angle-random-walk line N/√τ, which meets the datasheet ARW at τ = 1 s.
        let arw_deg = params.arw_rad_per_sqrt_s.to_degrees();
        let arw: Vec<f64> = tau.iter().map(|t| arw_deg / t.sqrt()).collect();
        let name = format!("{:?}", args.gyro);
        let figure = Figure::new(
            900,
            600,
            format!(
                "Allan deviation, {name} ({} samples, dt {} s)",
                args.samples, args.dt_s
            ),
        )
        .map_err(plot_failure)?
        .panel(
            Panel::new(
                Axis::log10("cluster time τ [s]"),
                Axis::log10("Allan deviation [°/s]"),
            )
            .series(Series::new("simulated (eq. 88)", tau.clone(), sim).map_err(plot_failure)?)
            .series(
                Series::new("model, analytic", tau.clone(), model)
                    .map_err(plot_failure)?
                    .dashed(),
            )
            .series(
                Series::new("ARW N/√τ", tau, arw)
                    .map_err(plot_failure)?
                    .line(LineStyle::Dotted),
            )
            .ref_line(
                RefLine::vertical(1.0)
                    .map_err(plot_failure)?
                    .label("τ = 1 s"),
            ),
        );
        save_figure(&figure, path)?;
    }
    Ok(())
}
