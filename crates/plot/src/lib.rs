//! # adcs-plot — small deterministic line charts as SVG and PNG
//!
//! What this is: the figure renderer of `adcs` for the thesis-style plots — Allan deviation
//! log-log plots (thesis figs. 28–30), the disturbance-torque pitch sweep (figs. 21–24),
//! estimation errors with ±3σ bounds (figs. 40–42) and mission timelines. It models no physics.
//!
//! ## What a figure holds
//!
//! A [`Figure`] (size in px, title) holds [`Panel`]s stacked vertically or on a `rows × cols`
//! [`Figure::grid`]. A panel has two [`Axis`] (label, [`Scale::Linear`] or [`Scale::Log10`],
//! optional fixed range), [`Series`] (line / dashed / dotted / markers, colour from the
//! Okabe–Ito [`PALETTE`], optional step form and fill-between [`Series::band`]), reference lines
//! ([`RefLine`]), shaded vertical bands ([`Shade`]) and a legend ([`LegendPos`]).
//!
//! ```
//! use adcs_plot::{Axis, Figure, Panel, RefLine, Series, to_png, to_svg};
//! let tau_s: Vec<f64> = (0..30).map(|k| 10f64.powf(k as f64 / 5.0)).collect();
//! let adev: Vec<f64> = tau_s.iter().map(|t| 1e-4 / t.sqrt()).collect();
//! let fig = Figure::new(640, 420, "Allan deviation")?.panel(
//!     Panel::new(Axis::log10("τ [s]"), Axis::log10("σ(τ) [rad/s]"))
//!         .series(Series::new("gyro x", tau_s, adev)?)
//!         .ref_line(RefLine::vertical(1.0)?.label("τ = 1 s")),
//! );
//! let svg = to_svg(&fig)?;
//! assert!(svg.contains("10⁻⁴"));
//! let png = to_png(&fig)?;
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), adcs_plot::PlotError>(())
//! ```
//!
//! ## Rules and choices
//!
//! * Drawing is done by [`plotters`](https://docs.rs/plotters): its SVG backend for `.svg`,
//!   its RGB-buffer backend for `.png` (encoded by the `png` crate). This crate is the thin
//!   adapter the call sites use: they describe a figure, [`render`] maps it onto plotters.
//! * Text is drawn with DejaVu Sans, embedded in the binary (`fonts/DejaVuSans.ttf`, Bitstream
//!   Vera licence in `fonts/LICENSE-DejaVu.txt`) and rasterised by `ab_glyph`; no system font
//!   or fontconfig is looked up. The SVG names the family `DejaVu Sans, sans-serif`.
//! * Validation happens in the builders ([`PlotError`] names the field and what was expected);
//!   [`to_svg`] and [`to_png`] fail only if plotters or the PNG encoder report an error.
//! * **Unplottable points are skipped, not rejected**: a NaN or ±∞ coordinate, or a value ≤ 0
//!   on a log axis, is left out and the line (or band) is broken there. Call
//!   [`Panel::unplottable_points`] to reject such data yourself. An empty series draws nothing
//!   but keeps its legend entry.
//! * Automatic ranges cover every plottable series point, band edge, reference line and shade
//!   edge, plus 5 % of the span on each side ([`render::AUTO_MARGIN`], in decades on log axes).
//!   Fixed ranges clip everything to the plot frame ([`clip`]).
//! * Ticks are plotters' (decades labelled `10ⁿ` on log axes, minor ticks unlabelled when the
//!   axis spans two decades or more); [`Axis::with_ticks`] names the ticks of a y axis instead
//!   (a sensor timeline).
//! * Labels of shaded bands and vertical reference lines are set along the top edge on up to
//!   four rows and never over one another (a band's label may slide right within its band);
//!   a label with no free place is left out. Horizontal reference lines label their right end,
//!   above or below the line or further left, clear of each other; the legend avoids labels.
//! * Determinism: the same figure gives the same SVG bytes and the same PNG pixels (tested);
//!   plotters writes integer pixel coordinates.
//!
//! ## Limitations
//!
//! * Every data point is mapped to a pixel and consecutive duplicates dropped, so long series
//!   cost little in the SVG; still, decimate very long series (130 000 samples) for speed.
//! * Legend placement only chooses among the four corners.
//! * PNG blending is in sRGB space; no HiDPI scaling.

pub mod clip;
mod error;
mod model;
pub mod render;

pub use error::PlotError;
pub use model::{
    Axis, Band, DEFAULT_LINE_WIDTH_PX, Figure, LegendPos, LineStyle, MAX_DIMENSION_PX,
    MAX_LINE_WIDTH_PX, Marker, Orientation, PALETTE, Panel, RefLine, Rgb, Scale, Series, Shade,
};

use plotters::prelude::{BitMapBackend, IntoDrawingArea, SVGBackend};

/// Renders a figure as a standalone SVG document.
pub fn to_svg(fig: &Figure) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let root =
            SVGBackend::with_string(&mut out, (fig.width_px, fig.height_px)).into_drawing_area();
        render::draw(&root, fig).map_err(PlotError::Render)?;
    }
    Ok(out)
}

/// Renders a figure as an 8-bit RGB PNG of `width_px × height_px`.
pub fn to_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    let (w, h) = (fig.width_px, fig.height_px);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        render::draw(&root, fig).map_err(PlotError::Render)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut writer = enc
            .write_header()
            .map_err(|e| PlotError::Png(e.to_string()))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| PlotError::Png(e.to_string()))?;
        writer.finish().map_err(|e| PlotError::Png(e.to_string()))?;
    }
    Ok(out)
}
