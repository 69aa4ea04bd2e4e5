//! `adcs distortion`: what the blind dot distribution (eq. 132) does to the commanded torque of a
//! wheel assembly, and what that does to the closed loop (thesis §9, §10.2, docs/design-notes.md §3).
//!
//! With the dot law each wheel applies `u_l = w_l·L`, so the body receives `D Dᵀ L`: the general
//! distortion is the full matrix 𝔻 = D·Dᵀ (eq. 133 corrected). Along a principal direction of 𝔻
//! with eigenvalue λ the PD loop's ωn and ζ are both scaled by √λ (eq. 157–159).

use super::{Failure, csv_sink, plot_failure, save_figure, write_line};
use adcs_actuators::assembly::WheelAssembly;
use adcs_control::distortion::{closed_loop_modes, distortion_report, distribution_sweep};
use adcs_control::pd::PdGains;
use adcs_plot::{Axis, Figure, Panel, Series};
use clap::{Args, ValueEnum};
use nalgebra::{Matrix3, Vector3};
use serde_json::json;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AssemblyKind {
    /// Four wheels on a pyramid (eq. 98), elevation `--angle-deg`.
    Pyramid4,
    /// Six wheels on a pyramid (eq. 138), elevation `--angle-deg`.
    Pyramid6,
    /// Two four-wheel pyramids, the second turned 45° about z.
    DoublePyramid4,
    /// Three orthogonal wheels.
    Orthogonal3,
    /// Any axes, from `--axes`.
    Custom,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct DistortionArgs {
    /// Wheel layout.
    #[arg(long, value_enum, default_value = "pyramid4")]
    assembly: AssemblyKind,
    /// Pyramid elevation of the wheel axes above the x–y plane (deg).
    #[arg(long, default_value_t = 30.0)]
    angle_deg: f64,
    /// Custom axes, `x,y,z;x,y,z;…` (body frame; normalised).
    #[arg(long)]
    axes: Option<String>,
    /// Remove wheel I (1-based, as numbered by the layout) to study a wheel failure.
    #[arg(long)]
    remove: Vec<u32>,
    /// Design natural frequency ωn (rad/s), eq. 152.
    #[arg(long, default_value_t = 0.1)]
    omega_n: f64,
    /// Design damping ζ, eq. 153.
    #[arg(long, default_value_t = 1.0)]
    zeta: f64,
    /// Inertia diagonal for the closed-loop eigenvalue check (kg m²); default: Infante deployed.
    #[arg(long, value_delimiter = ',', num_args = 3, default_values_t = [2.511, 5.137, 6.826])]
    inertia: Vec<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Sweep the pyramid angle from 1° to 89° instead (figs 47 and 49): CSV of the dot and
    /// pseudo-inverse coefficients and the distortion diagonal.
    #[arg(long)]
    sweep: bool,
    /// Write the sweep CSV here instead of stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw the sweep (.svg or .png).
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn build(args: &DistortionArgs, angle_rad: f64) -> Result<WheelAssembly, Failure> {
    let mut assembly = match args.assembly {
        AssemblyKind::Pyramid4 => WheelAssembly::pyramid4(angle_rad),
        AssemblyKind::Pyramid6 => WheelAssembly::pyramid6(angle_rad),
        AssemblyKind::DoublePyramid4 => {
            WheelAssembly::double_pyramid4(angle_rad, std::f64::consts::FRAC_PI_4)
        }
        AssemblyKind::Orthogonal3 => WheelAssembly::orthogonal_triad(),
        AssemblyKind::Custom => {
            let text = args.axes.as_deref().ok_or_else(|| {
                Failure::Input("--assembly custom needs --axes x,y,z;x,y,z;…".into())
            })?;
            let mut axes = Vec::new();
            for (i, triple) in text.split(';').enumerate() {
                let v: Vec<f64> = triple
                    .split(',')
                    .map(|c| c.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        Failure::Input(format!(
                            "--axes: axis {} is `{triple}`; expected three numbers x,y,z",
                            i + 1
                        ))
                    })?;
                if v.len() != 3 {
                    return Err(Failure::Input(format!(
                        "--axes: axis {} has {} components; expected 3",
                        i + 1,
                        v.len()
                    )));
                }
                axes.push((i as u32 + 1, Vector3::new(v[0], v[1], v[2])));
            }
            WheelAssembly::from_axes(&axes).map_err(|e| Failure::Input(format!("--axes: {e}")))?
        }
    };
    for id in &args.remove {
        if !assembly.wheels().iter().any(|w| w.id == *id) {
            return Err(Failure::Input(format!(
                "--remove {id}: the assembly has wheels {:?}",
                assembly.wheels().iter().map(|w| w.id).collect::<Vec<_>>()
            )));
        }
        assembly = assembly.without(*id);
    }
    Ok(assembly)
}

/// Effective damping below this is flagged (1 less a round-off allowance, so that an exactly
/// critically damped axis is not flagged).
const UNDERDAMPED_BELOW: f64 = 1.0 - 1e-9;

/// Runs the command.
pub fn run(args: &DistortionArgs) -> Result<(), Failure> {
    if args.sweep {
        return sweep(args);
    }
    let assembly = build(args, args.angle_deg.to_radians())?;
    let dd = assembly.distortion_matrix();
    let report = distortion_report(&dd, args.omega_n, args.zeta)
        .map_err(|e| Failure::Input(format!("this assembly cannot be controlled: {e}")))?;
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        args.inertia[0],
        args.inertia[1],
        args.inertia[2],
    ));
    let gains = PdGains::from_response(&inertia, args.omega_n, args.zeta)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let modes =
        closed_loop_modes(&dd, &inertia, &gains).map_err(|e| Failure::Input(e.to_string()))?;
    // `+ 0.0` turns −0 into 0 for printing.
    let matrix: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| dd[(i, j)] + 0.0).collect())
        .collect();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        let principal: Vec<_> = report
            .principal
            .iter()
            .map(|p| {
                json!({
                    "eigenvalue": p.eigenvalue,
                    "direction_b": [p.direction_b.x, p.direction_b.y, p.direction_b.z],
                    "scale": p.scale,
                    "effective_omega_n_rad_s": p.effective_omega_n_rad_s,
                    "effective_zeta": p.effective_zeta,
                    "underdamped": p.effective_zeta < UNDERDAMPED_BELOW,
                })
            })
            .collect();
        let v = json!({
            "assembly": format!("{:?}", args.assembly).to_lowercase(),
            "angle_deg": args.angle_deg,
            "wheels": assembly.wheels().iter().map(|w| json!({"id": w.id, "axis_b": [w.axis_b.x, w.axis_b.y, w.axis_b.z]})).collect::<Vec<_>>(),
            "matrix": matrix,
            "principal": principal,
            "underdamped": report.principal.iter().any(|p| p.effective_zeta < UNDERDAMPED_BELOW),
            "closed_loop": {
                "eigenvalues": modes.eigenvalues.iter().map(|l| [l.re, l.im]).collect::<Vec<_>>(),
                "stability_margin_rad_s": modes.stability_margin_rad_s,
                "min_damping_ratio": modes.min_damping_ratio,
                "stable": modes.is_stable(),
            },
        });
        return write_line(&mut out, format_args!("{v:#}"));
    }
    write_line(
        &mut out,
        format_args!("distortion 𝔻 = D·Dᵀ ({} wheels):", assembly.wheels().len()),
    )?;
    for row in &matrix {
        write_line(
            &mut out,
            format_args!("  [{:>9.5} {:>9.5} {:>9.5}]", row[0], row[1], row[2]),
        )?;
    }
    for p in &report.principal {
        write_line(
            &mut out,
            format_args!(
                "direction ({:>7.4}, {:>7.4}, {:>7.4}): λ = {:.5}, scale √λ = {:.4}, ωn → {:.5} rad/s, ζ → {:.4}{}",
                p.direction_b.x,
                p.direction_b.y,
                p.direction_b.z,
                p.eigenvalue,
                p.scale,
                p.effective_omega_n_rad_s,
                p.effective_zeta,
                if p.effective_zeta < UNDERDAMPED_BELOW {
                    "  ← under-damped (ζ < 1)"
                } else {
                    ""
                }
            ),
        )?;
    }
    write_line(
        &mut out,
        format_args!(
            "linearised closed loop: {} (margin {:.5} rad/s, least damping ratio {:.4})",
            if modes.is_stable() {
                "stable"
            } else {
                "UNSTABLE"
            },
            modes.stability_margin_rad_s,
            modes.min_damping_ratio
        ),
    )
}

fn sweep(args: &DistortionArgs) -> Result<(), Failure> {
    if !matches!(
        args.assembly,
        AssemblyKind::Pyramid4 | AssemblyKind::Pyramid6
    ) {
        return Err(Failure::Input(
            "--sweep needs --assembly pyramid4 or pyramid6".into(),
        ));
    }
    let angles: Vec<f64> = (1..=89).map(|d| f64::from(d).to_radians()).collect();
    let kind = args.assembly;
    let sweep = distribution_sweep(
        |a| match kind {
            AssemblyKind::Pyramid6 => WheelAssembly::pyramid6(a),
            _ => WheelAssembly::pyramid4(a),
        },
        &angles,
    )
    .map_err(|e| Failure::Run(e.to_string()))?;
    // xy and z coefficients of wheel 1 under each law, and the distortion diagonal.
    let rows: Vec<[f64; 7]> = sweep
        .iter()
        .map(|r| {
            [
                r.angle_rad.to_degrees().round(),
                r.dot_xy,
                r.pinv_xy,
                r.dot_z,
                r.pinv_z,
                r.distortion_xy,
                r.distortion_z,
            ]
        })
        .collect();
    let mut out = csv_sink(args.csv.as_deref())?;
    write_line(
        &mut out,
        format_args!("angle_deg,dot_xy,pinv_xy,dot_z,pinv_z,distortion_xy,distortion_z"),
    )?;
    for r in &rows {
        write_line(
            &mut out,
            format_args!(
                "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                r[0], r[1], r[2], r[3], r[4], r[5], r[6]
            ),
        )?;
    }
    out.flush().map_err(super::output_failure)?;
    if let Some(path) = &args.plot {
        let col = |i: usize| rows.iter().map(|r| r[i]).collect::<Vec<f64>>();
        let x = col(0);
        let figure = Figure::new(
            1000,
            800,
            format!("{:?}: dot vs pseudo-inverse (figs 47, 49)", args.assembly),
        )
        .map_err(plot_failure)?
        .panel(
            Panel::new(
                Axis::linear("elevation [°]"),
                Axis::linear("wheel 1 coefficient"),
            )
            .series(Series::new("dot, xy", x.clone(), col(1)).map_err(plot_failure)?)
            .series(
                Series::new("pseudo-inverse, xy", x.clone(), col(2))
                    .map_err(plot_failure)?
                    .dashed(),
            )
            .series(Series::new("dot, z", x.clone(), col(3)).map_err(plot_failure)?)
            .series(
                Series::new("pseudo-inverse, z", x.clone(), col(4))
                    .map_err(plot_failure)?
                    .dashed(),
            ),
        )
        .panel(
            Panel::new(
                Axis::linear("elevation [°]"),
                Axis::linear("distortion D·D^T diagonal"),
            )
            .series(Series::new("xx = yy", x.clone(), col(5)).map_err(plot_failure)?)
            .series(Series::new("zz", x, col(6)).map_err(plot_failure)?),
        );
        save_figure(&figure, path)?;
    }
    Ok(())
}
