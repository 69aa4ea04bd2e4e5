//! Writes `demo.svg` and `demo.png` into the directory given as the first argument.
//!
//! ```text
//! cargo run -p adcs-plot --example demo -- /tmp/plot-demo
//! ```
//!
//! The data are synthetic stand-ins shaped like the thesis figures: an Allan deviation from the
//! analytic noise model σ²(τ) = N²/τ + (2 ln 2/π) B² + K² τ/3 (IEEE Std 952, Annex C), a
//! sinusoidal torque-vs-pitch sweep, an estimation error with a shrinking ±3σ band, and an
//! on/off timeline with eclipse intervals.

use std::path::PathBuf;

use adcs_plot::{
    Axis, Figure, LegendPos, LineStyle, Marker, Panel, PlotError, RefLine, Rgb, Series, Shade,
    to_png, to_svg,
};

fn build() -> Result<Figure, PlotError> {
    // Allan deviation of three gyro axes.
    let tau_s: Vec<f64> = (0..=40)
        .map(|k| 10f64.powf(-1.0 + k as f64 * 0.125))
        .collect();
    let adev = |n: f64, b: f64, k: f64| -> Vec<f64> {
        let c = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;
        tau_s
            .iter()
            .map(|&t| (n * n / t + c * b * b + k * k * t / 3.0).sqrt())
            .collect()
    };
    let allan = Panel::new(Axis::log10("τ [s]"), Axis::log10("σ(τ) [rad/s]"))
        .title("Allan deviation (cf. figs. 28–30)")
        .series(Series::new("x", tau_s.clone(), adev(1.5e-4, 2e-6, 3e-8))?.marker(Marker::Circle))
        .series(Series::new("y", tau_s.clone(), adev(1.1e-4, 3e-6, 2e-8))?)
        .series(Series::new("z", tau_s.clone(), adev(2.0e-4, 1.5e-6, 5e-8))?.dashed())
        .ref_line(
            RefLine::vertical(1.0)?
                .label("N at τ = 1 s")
                .line(LineStyle::Dotted),
        )
        .legend(LegendPos::Best);

    // Disturbance torque over pitch angle with a marked optimum.
    let pitch_deg: Vec<f64> = (0..=90).map(|k| -45.0 + k as f64).collect();
    let torque = |a: f64, ph: f64| -> Vec<f64> {
        pitch_deg
            .iter()
            .map(|&p| a * ((p + ph).to_radians() * 2.0).sin().abs() + 2e-7)
            .collect()
    };
    let sweep = Panel::new(Axis::linear("pitch [°]"), Axis::linear("mean |L| [N·m]"))
        .title("Disturbance torque vs pitch (cf. figs. 21–24)")
        .series(Series::new(
            "aerodynamic",
            pitch_deg.clone(),
            torque(3e-6, 10.0),
        )?)
        .series(Series::new(
            "gravity gradient",
            pitch_deg.clone(),
            torque(1e-6, 0.0),
        )?)
        .ref_line(
            RefLine::vertical(-10.0)?
                .label("optimum −10°")
                .color(Rgb::VERMILLION),
        );

    // Estimation error with ±3σ.
    let t_s: Vec<f64> = (0..=600).map(|k| k as f64 * 10.0).collect();
    let sigma: Vec<f64> = t_s
        .iter()
        .map(|t| 0.05 + 0.4 * (-t / 800.0).exp())
        .collect();
    let err: Vec<f64> = t_s
        .iter()
        .zip(&sigma)
        .map(|(t, s)| s * (0.9 * (t / 37.0).sin() + 0.4 * (t / 11.0).cos()))
        .collect();
    let lo: Vec<f64> = sigma.iter().map(|s| -3.0 * s).collect();
    let hi: Vec<f64> = sigma.iter().map(|s| 3.0 * s).collect();
    let est = Panel::new(Axis::linear("time [s]"), Axis::linear("roll error [°]"))
        .title("Estimation error and ±3σ (cf. figs. 40–42)")
        .series(Series::new("error", t_s.clone(), err)?.band(lo, hi)?)
        .ref_line(RefLine::horizontal(0.0)?)
        .ref_line(
            RefLine::horizontal(0.25)?
                .label("req. 0.25°")
                .line(LineStyle::Dashed)
                .color(Rgb::GREEN),
        );

    // Timeline: on/off steps and eclipses.
    let t_h: Vec<f64> = (0..=36).map(|k| k as f64).collect();
    let sar: Vec<f64> = t_h
        .iter()
        .map(|&t| {
            if (10.0..12.0).contains(&t) || (28.0..30.0).contains(&t) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let low_power: Vec<f64> = t_h
        .iter()
        .map(|&t| if (18.0..22.0).contains(&t) { 0.5 } else { 0.0 })
        .collect();
    let mut timeline = Panel::new(Axis::linear("mission time [h]"), Axis::linear("mode"))
        .title("Mode timeline")
        .series(Series::new("SAR", t_h.clone(), sar)?.step().width_px(2.0)?)
        .series(
            Series::new("low power", t_h.clone(), low_power)?
                .step()
                .width_px(2.0)?,
        );
    for k in 0..3 {
        let t0 = 5.0 + 12.0 * k as f64;
        timeline = timeline.shade(Shade::new(t0, t0 + 1.5)?.label("eclipse"));
    }

    Ok(Figure::new(1200, 860, "adcs-plot demo — synthetic data")?
        .grid(2, 2)?
        .panel(allan)
        .panel(sweep)
        .panel(est)
        .panel(timeline))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: demo <output directory>")?,
    );
    std::fs::create_dir_all(&dir)?;
    let fig = build()?;
    std::fs::write(dir.join("demo.svg"), to_svg(&fig)?)?;
    std::fs::write(dir.join("demo.png"), to_png(&fig)?)?;
    println!(
        "wrote {} and {}",
        dir.join("demo.svg").display(),
        dir.join("demo.png").display()
    );
    Ok(())
}
