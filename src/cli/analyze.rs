//! `adcs analyze disturbances`: the optimal-pitch study of §6.4 (figs 21–24).

use super::{Failure, csv_sink, plot_failure, save_figure, write_line};
use adcs_disturbances::{
    AeroParams, Geometry, MassModel, PitchStudyInput, Resolution, pitch_study,
};
use adcs_estimation::scenario::{SequenceConfig, run_sequence};
use adcs_nrlmsise00::{Input, Switches, evaluate, local_solar_time_h};
use adcs_plot::{Axis, Figure, Panel, RefLine, Series};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// Sweep the pitch angle in LVLH and print the gravity-gradient, aerodynamic and total pitch
    /// torque as CSV `pitch_deg,gg_torque_y_nm,aero_torque_y_nm,total_torque_y_nm`, then the
    /// optimal pitch (zero total torque) on stderr.
    ///
    /// Density: NRLMSISE-00 (with anomalous oxygen) averaged around a noon/midnight polar circle
    /// at the altitude on 10 July (the mission's season) with F10.7 = F10.7A = 150 and Ap = 4,
    /// unless `--density-kg-m3` is given. Inertia: the deployed uniform-density mass model of the
    /// Infante geometry (71.58 kg, 2 kg per wing).
    Disturbances(DisturbanceArgs),
    /// The attitude-determination sequence of §8.0.6 (figs 40–42): the sun sensor lost in
    /// eclipse, the precise gyro switched on, the magnetometer off at 3000 s, the star tracker
    /// cycled, then star tracker + precise gyro from 6000 s. Prints CSV
    /// `t_s,err_x_deg,err_y_deg,err_z_deg,sigma3_x_deg,sigma3_y_deg,sigma3_z_deg,epsilon`.
    EstimationSequence(SequenceArgs),
}

#[derive(Debug, Args)]
pub struct SequenceArgs {
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the CSV here instead of stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw errors and ±3σ bounds per axis to this .svg or .png file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct DisturbanceArgs {
    /// Altitude (km).
    #[arg(long, default_value_t = 500.0)]
    alt_km: f64,
    /// Centre-of-mass offset ahead of the geometric centre, Δx (mm).
    #[arg(long, default_value_t = 11.0)]
    dx_mm: f64,
    /// Centre-of-mass offset below the geometric centre, Δz (mm); default from the mass model.
    #[arg(long)]
    dz_mm: Option<f64>,
    /// Atmospheric density (kg/m³) instead of NRLMSISE-00.
    #[arg(long)]
    density_kg_m3: Option<f64>,
    /// First pitch of the sweep (deg).
    #[arg(long, default_value_t = -5.0)]
    pitch_min_deg: f64,
    /// Last pitch of the sweep (deg).
    #[arg(long, default_value_t = 5.0)]
    pitch_max_deg: f64,
    /// Pitch step (deg).
    #[arg(long, default_value_t = 0.1)]
    pitch_step_deg: f64,
    /// Write the CSV here instead of stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw the torques against pitch (figs 21–24) to this .svg or .png file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Orbit-average NRLMSISE-00 density on a circular noon/midnight polar orbit at `alt_km`.
fn orbit_average_density(alt_km: f64) -> Result<f64, Failure> {
    // 72 points around the orbit: latitude follows the argument of latitude; the ascending half
    // is at local noon, the descending half at midnight (sun-synchronous noon/midnight orbit).
    const POINTS: usize = 72;
    const DOY: u16 = 191; // 10 July
    const UT_S: f64 = 43_200.0;
    let mut sum = 0.0;
    for k in 0..POINTS {
        let u = std::f64::consts::TAU * k as f64 / POINTS as f64;
        let lat_deg = u.sin().asin().to_degrees();
        let lst_h = if u.cos() >= 0.0 { 12.0 } else { 0.0 };
        // longitude consistent with that local solar time at UT 12 h
        let lon_deg = (lst_h - UT_S / 3600.0) * 15.0;
        let mut input = Input::new(DOY, UT_S, alt_km, lat_deg, lon_deg, 150.0, 150.0, 4.0);
        input.lst_h = local_solar_time_h(UT_S, lon_deg);
        let out = evaluate(&input, &Switches::default())
            .map_err(|e| Failure::Input(format!("atmosphere at {alt_km} km: {e}")))?;
        sum += out.rho_kg_m3();
    }
    Ok(sum / POINTS as f64)
}

/// Runs the command.
pub fn run(cmd: &AnalyzeCommand) -> Result<(), Failure> {
    match cmd {
        AnalyzeCommand::Disturbances(args) => disturbances(args),
        AnalyzeCommand::EstimationSequence(args) => estimation_sequence(args),
    }
}

fn estimation_sequence(args: &SequenceArgs) -> Result<(), Failure> {
    let samples = run_sequence(&SequenceConfig::thesis(), args.seed)
        .map_err(|e| Failure::Run(e.to_string()))?;
    let mut out = csv_sink(args.csv.as_deref())?;
    write_line(
        &mut out,
        format_args!(
            "t_s,err_x_deg,err_y_deg,err_z_deg,sigma3_x_deg,sigma3_y_deg,sigma3_z_deg,epsilon"
        ),
    )?;
    for s in &samples {
        let e = s.error_rad.map(f64::to_degrees);
        let b = s.sigma3_rad.map(f64::to_degrees);
        write_line(
            &mut out,
            format_args!(
                "{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                s.t_s, e.x, e.y, e.z, b.x, b.y, b.z, s.epsilon
            ),
        )?;
    }
    out.flush().map_err(super::output_failure)?;
    if let Some(path) = &args.plot {
        let t: Vec<f64> = samples.iter().map(|s| f64::from(s.t_s)).collect();
        let mut figure = Figure::new(
            1000,
            900,
            format!("MEKF, thesis 8.0.6 sequence (seed {})", args.seed),
        )
        .map_err(plot_failure)?;
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let err: Vec<f64> = samples
                .iter()
                .map(|s| s.error_rad[axis].to_degrees())
                .collect();
            let hi: Vec<f64> = samples
                .iter()
                .map(|s| s.sigma3_rad[axis].to_degrees())
                .collect();
            let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
            figure = figure.panel(
                Panel::new(
                    Axis::linear("t [s]"),
                    Axis::linear(format!("error {name} [°]")),
                )
                .series(
                    Series::new("±3σ", t.clone(), hi.clone())
                        .map_err(plot_failure)?
                        .band(lo, hi)
                        .map_err(plot_failure)?
                        .dashed(),
                )
                .series(Series::new("error", t.clone(), err).map_err(plot_failure)?)
                .ref_line(
                    RefLine::vertical(3000.0)
                        .map_err(plot_failure)?
                        .label("magnetometer off"),
                )
                .ref_line(
                    RefLine::vertical(6000.0)
                        .map_err(plot_failure)?
                        .label("star tracker + STIM210"),
                ),
            );
        }
        save_figure(&figure, path)?;
    }
    Ok(())
}

fn disturbances(args: &DisturbanceArgs) -> Result<(), Failure> {
    if !(args.alt_km.is_finite() && args.alt_km > 100.0) {
        return Err(Failure::Input(format!(
            "--alt-km is {}; expected an altitude above 100 km",
            args.alt_km
        )));
    }
    let density = match args.density_kg_m3 {
        Some(rho) if rho.is_finite() && rho >= 0.0 => rho,
        Some(rho) => {
            return Err(Failure::Input(format!(
                "--density-kg-m3 is {rho}; expected a finite number >= 0"
            )));
        }
        None => orbit_average_density(args.alt_km)?,
    };
    let mass = MassModel::default();
    let dz_m = match args.dz_mm {
        Some(dz) => dz * 1e-3,
        None => {
            mass.uniform_com_offset_m(&Geometry::infante(0.0))
                .map_err(|e| Failure::Input(e.to_string()))?
                .z
        }
    };
    let mut geometry = Geometry::infante(dz_m);
    geometry.com_offset_m[0] = args.dx_mm * 1e-3;
    let inertia = mass
        .inertia_b_kg_m2(&geometry)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let input = PitchStudyInput {
        altitude_m: args.alt_km * 1e3,
        density_kg_m3: density,
        inertia_b_kg_m2: inertia,
        geometry,
        aero: AeroParams::default(),
        resolution: Resolution::default(),
        pitch_min_deg: args.pitch_min_deg,
        pitch_max_deg: args.pitch_max_deg,
        pitch_step_deg: args.pitch_step_deg,
    };
    let study = pitch_study(&input).map_err(|e| Failure::Input(e.to_string()))?;
    let mut out = csv_sink(args.csv.as_deref())?;
    write_line(
        &mut out,
        format_args!("pitch_deg,gg_torque_y_nm,aero_torque_y_nm,total_torque_y_nm"),
    )?;
    for r in &study.rows {
        write_line(
            &mut out,
            format_args!(
                "{:.4},{:.6e},{:.6e},{:.6e}",
                r.pitch_deg, r.gg_torque_y_nm, r.aero_torque_y_nm, r.total_torque_y_nm
            ),
        )?;
    }
    out.flush().map_err(super::output_failure)?;
    eprintln!(
        "altitude {} km, Δx {} mm, Δz {:.2} mm, density {density:.3e} kg/m³",
        args.alt_km,
        args.dx_mm,
        dz_m * 1e3
    );
    match study.optimal_pitch_deg {
        Some(p) => eprintln!("optimal pitch: {p:.4}°"),
        None => {
            eprintln!("optimal pitch: none in the sweep (the total torque does not cross zero)")
        }
    }
    if let Some(path) = &args.plot {
        let pitch: Vec<f64> = study.rows.iter().map(|r| r.pitch_deg).collect();
        let column = |f: fn(&adcs_disturbances::PitchRow) -> f64| -> Vec<f64> {
            study.rows.iter().map(f).collect()
        };
        let mut panel = Panel::new(
            Axis::linear("pitch [°]"),
            Axis::linear("pitch torque [N m]"),
        )
        .series(
            Series::new(
                "gravity gradient",
                pitch.clone(),
                column(|r| r.gg_torque_y_nm),
            )
            .map_err(plot_failure)?,
        )
        .series(
            Series::new("aerodynamic", pitch.clone(), column(|r| r.aero_torque_y_nm))
                .map_err(plot_failure)?,
        )
        .series(
            Series::new("total", pitch, column(|r| r.total_torque_y_nm))
                .map_err(plot_failure)?
                .dashed(),
        )
        .ref_line(RefLine::horizontal(0.0).map_err(plot_failure)?);
        if let Some(p) = study.optimal_pitch_deg {
            panel = panel.ref_line(
                RefLine::vertical(p)
                    .map_err(plot_failure)?
                    .label(format!("optimum {p:.3}°")),
            );
        }
        let figure = Figure::new(
            900,
            600,
            format!(
                "Pitch torques at {} km, Δx = {} mm (figs 21–24)",
                args.alt_km, args.dx_mm
            ),
        )
        .map_err(plot_failure)?
        .panel(panel);
        save_figure(&figure, path)?;
    }
    Ok(())
}
