//! Drawing a [`Figure`] with `plotters`, on any of its backends (SVG string, RGB buffer).
//!
//! The figure model of this crate is the adapter: the call sites describe panels, series,
//! reference lines and shades; this module maps them onto plotters' chart context. What
//! plotters has no notion of (fill-between bands, step series, shaded intervals with labels
//! that do not overprint, categorical tick labels, a legend placed away from the data) is drawn
//! here from plotters primitives, in pixel coordinates of the plotting area.
//!
//! Text goes through `ab_glyph` with DejaVu Sans embedded in the binary (`fonts/`, Bitstream
//! Vera licence), registered once under [`FAMILY`]; no system font lookup happens.

use crate::clip::{Rect, clip_polygon, clip_polyline};
use crate::model::{Figure, LegendPos, LineStyle, Marker, PALETTE, Panel, Rgb, Scale, plottable};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// The embedded font (DejaVu Sans 2.37).
const FONT_TTF: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Font family name: the key of the registered font and the SVG `font-family` (viewers without
/// DejaVu Sans fall back to their sans-serif).
pub const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Text sizes in px as plotters counts them; its SVG writes `font-size` = size / 1.24, so these
/// are 1.24 × a whole SVG size (18, 15, 14, 12, 12, 11).
const TITLE_PX: f64 = 1.24 * 18.0;
const PANEL_TITLE_PX: f64 = 1.24 * 15.0;
const AXIS_DESC_PX: f64 = 1.24 * 14.0;
const TICK_PX: f64 = 1.24 * 12.0;
const LEGEND_PX: f64 = 1.24 * 12.0;
const ANNOTATION_PX: f64 = 1.24 * 11.0;

/// Margin added to automatic ranges (fraction of the span; decades on log axes).
pub const AUTO_MARGIN: f64 = 0.05;

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The embedded bytes are a valid TrueType file (tested); a failure would surface as
        // FontUnavailable at the first text, reported as a render error.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_TTF);
    });
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

fn text_style(size: f64, colour: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: (FAMILY, size).into_font(),
        color: colour.to_backend_color(),
        pos: Pos::new(h, v),
    }
}

/// Draws `fig` on `root` (which must have the figure's size).
pub(crate) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), String> {
    register_font();
    root.fill(&WHITE).map_err(err)?;
    let body = if fig.title.is_empty() || fig.height_px < 60 {
        root.clone()
    } else {
        root.titled(&fig.title, font(TITLE_PX).color(&BLACK))
            .map_err(err)?
    };
    let (rows, cols) = fig.layout();
    let cells = body.split_evenly((rows, cols));
    // One y label width for every panel, so that stacked plot areas line up.
    let y_area = fig
        .panels
        .iter()
        .map(|p| y_label_area(&body, p))
        .max()
        .unwrap_or(0);
    for (panel, cell) in fig.panels.iter().zip(&cells) {
        draw_panel(cell, panel, y_area)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Axis space: log10 of the value on a log axis, the value itself on a linear one.
fn to_axis(v: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => v,
        Scale::Log10 => v.log10(),
    }
}

fn from_axis(v: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => v,
        Scale::Log10 => 10f64.powf(v),
    }
}

/// The range of one axis in axis space: the fixed range, or the data span plus the margin.
fn axis_range(fixed: Option<(f64, f64)>, scale: Scale, values: &[f64]) -> (f64, f64) {
    if let Some((lo, hi)) = fixed {
        return (to_axis(lo, scale), to_axis(hi, scale));
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in values {
        if plottable(v, scale) {
            let a = to_axis(v, scale);
            lo = lo.min(a);
            hi = hi.max(a);
        }
    }
    if !lo.is_finite() {
        return match scale {
            Scale::Linear => (0.0, 1.0),
            Scale::Log10 => (0.0, 1.0),
        };
    }
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        let pad = match scale {
            Scale::Linear => (lo.abs() * 0.1).max(0.5),
            Scale::Log10 => 0.5,
        };
        return (lo - pad, hi + pad);
    }
    let m = (hi - lo) * AUTO_MARGIN;
    (lo - m, hi + m)
}

/// Everything of a panel in axis space, ready for plotters.
struct Prepared {
    x: (f64, f64),
    y: (f64, f64),
}

fn prepare(p: &Panel) -> Prepared {
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for s in &p.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if plottable(x, p.x.scale) && plottable(y, p.y.scale) {
                xs.push(x);
                ys.push(y);
            }
        }
        if let Some(b) = &s.band {
            ys.extend(b.lower.iter().chain(&b.upper).copied());
        }
    }
    for r in &p.ref_lines {
        match r.orientation {
            crate::model::Orientation::Horizontal => ys.push(r.value),
            crate::model::Orientation::Vertical => xs.push(r.value),
        }
    }
    for s in &p.shades {
        xs.push(s.x0);
        xs.push(s.x1);
    }
    Prepared {
        x: axis_range(p.x.range, p.x.scale, &xs),
        y: axis_range(p.y.range, p.y.scale, &ys),
    }
}

/// Width in px of the area left of a panel's plot: tick labels (the widest named tick, or room
/// for numbers) and the axis description.
fn y_label_area<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> i32 {
    let tick_w = if p.y.ticks.is_empty() {
        62
    } else {
        p.y.ticks
            .iter()
            .map(|(_, s)| {
                area.estimate_text_size(s, &font(TICK_PX))
                    .map_or(0, |d| d.0)
            })
            .max()
            .unwrap_or(0) as i32
            + 14
    };
    tick_w + if p.y.label.is_empty() { 4 } else { 26 }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    y_area: i32,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    // Too small for axes: leave the cell blank rather than fail.
    if w < 160 || h < 110 {
        return Ok(());
    }
    let r = prepare(p);
    let (x0, x1) = (from_axis(r.x.0, p.x.scale), from_axis(r.x.1, p.x.scale));
    let (y0, y1) = (from_axis(r.y.0, p.y.scale), from_axis(r.y.1, p.y.scale));
    match (p.x.scale, p.y.scale) {
        (Scale::Linear, Scale::Linear) => chart(area, p, &r, y_area, x0..x1, y0..y1),
        (Scale::Linear, Scale::Log10) => chart(area, p, &r, y_area, x0..x1, (y0..y1).log_scale()),
        (Scale::Log10, Scale::Linear) => chart(area, p, &r, y_area, (x0..x1).log_scale(), y0..y1),
        (Scale::Log10, Scale::Log10) => chart(
            area,
            p,
            &r,
            y_area,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
        ),
    }
}

/// A number for a linear-axis tick: at most 6 significant digits, no trailing zeros, a true
/// minus sign, `a·10ⁿ` outside 10⁻³…10⁶.
pub fn format_linear(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".into();
    }
    let a = v.abs();
    let s = if (1e-3..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let s = format!("{a:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let e = a.log10().floor();
        let m = a / 10f64.powf(e);
        let m = format!("{m:.3}");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}·10{}", superscript(e as i32))
    };
    if v < 0.0 { format!("−{s}") } else { s }
}

/// `n` in superscript digits (`⁻¹²`).
pub fn superscript(n: i32) -> String {
    let digits = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if n < 0 {
        out.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        out.push(digits[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
}

/// A log-axis tick: decades as `10ⁿ`; of the minor ticks 2…9, 2 and 5 are labelled when the
/// axis spans less than 2.5 decades, none otherwise.
fn format_log(v: f64, decades: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-9 {
        return format!("10{}", superscript(e.round() as i32));
    }
    let mantissa = v / 10f64.powf(e.floor());
    let labelled = [2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6);
    if decades < 2.5 && labelled {
        format_linear(v)
    } else {
        String::new()
    }
}

/// A pixel rectangle `(x0, y0, x1, y1)` in the plotting area.
type PixelBox = (i32, i32, i32, i32);

/// Pixel position of an axis-space point inside the plotting area.
struct PixelMap {
    /// Plotting area size in px.
    w: f64,
    h: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl PixelMap {
    fn px(&self, a: (f64, f64)) -> (i32, i32) {
        let fx = (a.0 - self.x.0) / (self.x.1 - self.x.0);
        let fy = (a.1 - self.y.0) / (self.y.1 - self.y.0);
        (
            (fx * (self.w - 1.0)).round() as i32,
            ((1.0 - fy) * (self.h - 1.0)).round() as i32,
        )
    }
}

fn chart<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    r: &Prepared,
    y_area: i32,
    xs: X,
    ys: Y,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(8)
        .margin_right(16)
        .margin_left(4)
        .x_label_area_size(if p.x.label.is_empty() { 28 } else { 50 })
        .y_label_area_size(y_area);
    if !p.title.is_empty() {
        builder.caption(&p.title, font(PANEL_TITLE_PX).color(&BLACK));
    }
    let mut chart = builder.build_cartesian_2d(xs, ys).map_err(err)?;
    let (w, _) = area.dim_in_pixel();
    let x_decades = r.x.1 - r.x.0;
    let y_decades = r.y.1 - r.y.0;
    let (xscale, yscale) = (p.x.scale, p.y.scale);
    let fx = move |v: &f64| match xscale {
        Scale::Linear => format_linear(*v),
        Scale::Log10 => format_log(*v, x_decades),
    };
    let fy = move |v: &f64| match yscale {
        Scale::Linear => format_linear(*v),
        Scale::Log10 => format_log(*v, y_decades),
    };
    let grid_bold = RGBColor(0xD0, 0xD0, 0xD0);
    let grid_light = RGBColor(0xEE, 0xEE, 0xEE);
    {
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(p.x.label.as_str())
            .y_desc(p.y.label.as_str())
            .label_style(font(TICK_PX).color(&BLACK))
            .axis_desc_style(font(AXIS_DESC_PX).color(&BLACK))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .bold_line_style(grid_bold)
            .light_line_style(grid_light)
            .axis_style(BLACK)
            // On a log axis, plotters gives the minor ticks 2…9 only when asked for many points.
            .x_labels(if xscale == Scale::Linear {
                // About one number per 100 px, so that narrow panels do not crowd them.
                (w as usize / 100).clamp(3, 10)
            } else {
                40
            })
            .x_max_light_lines(if xscale == Scale::Linear { 1 } else { 0 })
            .y_max_light_lines(if yscale == Scale::Linear { 1 } else { 0 })
            .y_labels(match (p.y.ticks.is_empty(), yscale) {
                (false, _) => 0,
                (true, Scale::Linear) => 8,
                (true, Scale::Log10) => 40,
            });
        if !p.y.ticks.is_empty() {
            mesh.disable_y_mesh();
        }
        mesh.draw().map_err(err)?;
    }
    let plot = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = plot.dim_in_pixel();
    let map = PixelMap {
        w: f64::from(pw),
        h: f64::from(ph),
        x: r.x,
        y: r.y,
    };
    let frame = Rect {
        x0: r.x.0,
        y0: r.y.0,
        x1: r.x.1,
        y1: r.y.1,
    };
    // Categorical y ticks: a faint line and the name left of the frame.
    if !p.y.ticks.is_empty() {
        let base = plot.get_base_pixel();
        let cell = area.get_base_pixel();
        for (v, name) in &p.y.ticks {
            if !plottable(*v, p.y.scale) {
                continue;
            }
            let a = to_axis(*v, p.y.scale);
            if a < r.y.0 || a > r.y.1 {
                continue;
            }
            let (_, py) = map.px((r.x.0, a));
            plot.draw(&PathElement::new(
                vec![(0, py), (pw as i32, py)],
                grid_light.stroke_width(1),
            ))
            .map_err(err)?;
            let (ax, ay) = (base.0 - cell.0 - 6, base.1 - cell.1 + py);
            area.draw(&Text::new(
                name.clone(),
                (ax, ay),
                text_style(TICK_PX, BLACK, HPos::Right, VPos::Center),
            ))
            .map_err(err)?;
        }
    }

    // Shades, behind everything else; their labels come last (on top).
    let mut labels: Vec<Placed> = Vec::new();
    for s in &p.shades {
        let a = to_axis(s.x0, p.x.scale).max(r.x.0);
        let b = to_axis(s.x1, p.x.scale).min(r.x.1);
        if a > b {
            continue;
        }
        let (pa, _) = map.px((a, r.y.1));
        let (pb, _) = map.px((b, r.y.1));
        plot.draw(&Rectangle::new(
            // At least 3 px, so that a 60 s SAR scan shows on a 36 h axis.
            [(pa, 0), (pb.max(pa + 3), ph as i32)],
            rgb(s.color).mix(0.18).filled(),
        ))
        .map_err(err)?;
        if !s.label.is_empty() {
            labels.push(Placed {
                text: s.label.clone(),
                x: pa + 3,
                x_end: pb,
                colour: RGBColor(0x30, 0x30, 0x30),
                align: HPos::Left,
                event: false,
            });
        }
    }

    // Reference lines; the boxes of their labels are kept clear of the legend.
    let mut obstacles: Vec<PixelBox> = Vec::new();
    let mut late: Vec<(String, PixelBox, RGBColor)> = Vec::new();
    for rl in &p.ref_lines {
        if !plottable(
            rl.value,
            match rl.orientation {
                crate::model::Orientation::Horizontal => p.y.scale,
                crate::model::Orientation::Vertical => p.x.scale,
            },
        ) {
            continue;
        }
        let style = rgb(rl.color).stroke_width(1);
        match rl.orientation {
            crate::model::Orientation::Horizontal => {
                let a = to_axis(rl.value, p.y.scale);
                if a < r.y.0 || a > r.y.1 {
                    continue;
                }
                let (_, py) = map.px((r.x.0, a));
                stroke(&plot, &[(0, py), (pw as i32 - 1, py)], rl.line, 1, style)?;
                if !rl.label.is_empty() {
                    let w = plot
                        .estimate_text_size(&rl.label, &font(ANNOTATION_PX))
                        .map_or(0, |d| d.0 as i32);
                    let lh = ANNOTATION_PX as i32;
                    let right = pw as i32 - 4;
                    // Above the line at the right end; else below it; else further left, clear
                    // of the labels already there (lines close together on a log axis).
                    let free = |b: &PixelBox, taken: &[PixelBox]| {
                        taken
                            .iter()
                            .all(|o| b.2 <= o.0 || b.0 >= o.2 || b.3 <= o.1 || b.1 >= o.3)
                    };
                    let above = (right - w, py - 2 - lh, right, py - 2);
                    let below = (right - w, py + 2, right, py + 2 + lh);
                    let b = if free(&above, &obstacles) {
                        above
                    } else if free(&below, &obstacles) {
                        below
                    } else {
                        let left = obstacles
                            .iter()
                            .filter(|o| !(above.3 <= o.1 || above.1 >= o.3))
                            .map(|o| o.0)
                            .min()
                            .unwrap_or(right);
                        (left - 12 - w, above.1, left - 12, above.3)
                    };
                    obstacles.push(b);
                    // Written after the series, on a light box, so data do not hide it.
                    late.push((rl.label.clone(), b, rgb(rl.color)));
                }
            }
            crate::model::Orientation::Vertical => {
                let a = to_axis(rl.value, p.x.scale);
                if a < r.x.0 || a > r.x.1 {
                    continue;
                }
                let (px, _) = map.px((a, r.y.0));
                stroke(&plot, &[(px, 0), (px, ph as i32 - 1)], rl.line, 1, style)?;
                if !rl.label.is_empty() {
                    labels.push(Placed {
                        text: rl.label.clone(),
                        x: px + 3,
                        x_end: px + 3,
                        colour: rgb(rl.color),
                        align: HPos::Left,
                        event: true,
                    });
                }
            }
        }
    }

    // Series: bands, then lines, then markers. Pixel points are kept for the legend placement.
    let mut drawn: Vec<(i32, i32)> = Vec::new();
    for (i, s) in p.series.iter().enumerate() {
        let colour = rgb(s.color.unwrap_or(PALETTE[i % PALETTE.len()]));
        let width = s.width_px.round().max(1.0) as u32;
        if let Some(b) = &s.band {
            let mut run: Vec<(f64, f64, f64)> = Vec::new();
            let flush = |run: &mut Vec<(f64, f64, f64)>| -> Result<(), String> {
                if run.len() >= 2 {
                    let mut poly: Vec<(f64, f64)> = run.iter().map(|&(x, _, hi)| (x, hi)).collect();
                    poly.extend(run.iter().rev().map(|&(x, lo, _)| (x, lo)));
                    let clipped = clip_polygon(&poly, &frame);
                    if clipped.len() >= 3 {
                        let px: Vec<(i32, i32)> = clipped.iter().map(|&q| map.px(q)).collect();
                        plot.draw(&Polygon::new(px, colour.mix(0.2).filled()))
                            .map_err(err)?;
                    }
                }
                run.clear();
                Ok(())
            };
            for ((&x, &lo), &hi) in s.x.iter().zip(&b.lower).zip(&b.upper) {
                if plottable(x, p.x.scale) && plottable(lo, p.y.scale) && plottable(hi, p.y.scale) {
                    run.push((
                        to_axis(x, p.x.scale),
                        to_axis(lo, p.y.scale),
                        to_axis(hi, p.y.scale),
                    ));
                } else {
                    flush(&mut run)?;
                }
            }
            flush(&mut run)?;
        }
        // Runs of plottable points in axis space (a non-plottable point breaks the line).
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if plottable(x, p.x.scale) && plottable(y, p.y.scale) {
                let q = (to_axis(x, p.x.scale), to_axis(y, p.y.scale));
                let run = runs.last_mut().expect("runs is never empty");
                if s.step
                    && let Some(&last) = run.last()
                {
                    run.push((q.0, last.1));
                }
                run.push(q);
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        if s.line != LineStyle::None {
            for run in &runs {
                for piece in clip_polyline(run, &frame) {
                    let px = dedup_pixels(piece.iter().map(|&q| map.px(q)));
                    drawn.extend(sample(&px));
                    for part in split_sharp(px) {
                        stroke(&plot, &part, s.line, width, colour.stroke_width(width))?;
                    }
                }
            }
        }
        if s.marker != Marker::None {
            for &q in runs.iter().flatten() {
                if frame_contains(&frame, q) {
                    let c = map.px(q);
                    drawn.push(c);
                    draw_marker(&plot, c, s.marker, colour)?;
                }
            }
        }
    }

    // Labels at the top of the plot, on up to three rows, never over each other.
    for (text, b, colour) in late {
        plot.draw(&Rectangle::new(
            [(b.0 - 2, b.1 - 1), (b.2 + 2, b.3 + 1)],
            WHITE.mix(0.75).filled(),
        ))
        .map_err(err)?;
        plot.draw(&Text::new(
            text,
            (b.2, b.3),
            text_style(ANNOTATION_PX, colour, HPos::Right, VPos::Bottom),
        ))
        .map_err(err)?;
    }
    // Events (vertical reference lines) are placed before the labels of shaded bands.
    labels.sort_by_key(|l| !l.event);
    obstacles.extend(place_labels(&plot, labels, pw as i32)?);
    // Text is worse to cover than data: each label box counts as a dense patch of points.
    for (x0, y0, x1, y1) in obstacles {
        for x in (x0..=x1).step_by(3) {
            for y in (y0..=y1).step_by(3) {
                for _ in 0..4 {
                    drawn.push((x, y));
                }
            }
        }
    }
    legend(&plot, p, &drawn, (pw as i32, ph as i32))?;
    Ok(())
}

fn frame_contains(f: &Rect, q: (f64, f64)) -> bool {
    q.0 >= f.x0 && q.0 <= f.x1 && q.1 >= f.y0 && q.1 <= f.y1
}

/// Drops consecutive duplicate pixels (long series collapse to a few points per column).
fn dedup_pixels(it: impl Iterator<Item = (i32, i32)>) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::new();
    for q in it {
        if out.last() != Some(&q) {
            out.push(q);
        }
    }
    out
}

/// Splits a pixel polyline at turns sharper than 120°. plotters strokes wide lines with mitred
/// joins, whose spike grows as 1/sin(θ/2) for a turn of 180° − θ: a tumbling attitude's
/// ±180° wraps would otherwise draw spikes far outside the plot. Splitting bounds the miter at
/// twice the line width.
fn split_sharp(px: Vec<(i32, i32)>) -> Vec<Vec<(i32, i32)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    for (i, &b) in px.iter().enumerate() {
        cur.push(b);
        if i == 0 || i + 1 == px.len() {
            continue;
        }
        let (a, c) = (px[i - 1], px[i + 1]);
        let v1 = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let v2 = (f64::from(c.0 - b.0), f64::from(c.1 - b.1));
        let n = (v1.0.hypot(v1.1) * v2.0.hypot(v2.1)).max(1e-12);
        if (v1.0 * v2.0 + v1.1 * v2.1) / n < -0.5 {
            out.push(std::mem::take(&mut cur));
            cur.push(b);
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Points along a polyline, for the legend's overlap count (vertices and midpoints).
fn sample(px: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out = Vec::with_capacity(px.len() * 2);
    for w in px.windows(2) {
        out.push(w[0]);
        out.push(((w[0].0 + w[1].0) / 2, (w[0].1 + w[1].1) / 2));
    }
    out.extend(px.last());
    out
}

/// Strokes a pixel polyline solid, dashed or dotted.
fn stroke<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    px: &[(i32, i32)],
    line: LineStyle,
    width: u32,
    style: ShapeStyle,
) -> Result<(), String> {
    if px.len() < 2 {
        return Ok(());
    }
    let w = width as i32;
    match line {
        LineStyle::None => Ok(()),
        LineStyle::Solid => plot
            .draw(&PathElement::new(px.to_vec(), style))
            .map_err(err),
        LineStyle::Dashed => plot
            .draw(&DashedPathElement::new(
                px.to_vec(),
                4 * w + 2,
                3 * w,
                style,
            ))
            .map_err(err),
        LineStyle::Dotted => plot
            .draw(&DashedPathElement::new(px.to_vec(), w.max(2), 3 * w, style))
            .map_err(err),
    }
}

fn draw_marker<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    marker: Marker,
    colour: RGBColor,
) -> Result<(), String> {
    match marker {
        Marker::None => Ok(()),
        Marker::Circle => plot.draw(&Circle::new(c, 3, colour.filled())).map_err(err),
        Marker::Square => plot
            .draw(&Rectangle::new(
                [(c.0 - 3, c.1 - 3), (c.0 + 3, c.1 + 3)],
                colour.filled(),
            ))
            .map_err(err),
        Marker::Cross => plot
            .draw(&Cross::new(c, 4, colour.stroke_width(2)))
            .map_err(err),
    }
}

/// A label waiting for its place along the top edge.
struct Placed {
    text: String,
    x: i32,
    /// Right edge the label may slide to (a band's end; a line's label does not slide).
    x_end: i32,
    colour: RGBColor,
    align: HPos,
    /// A vertical reference line's label (placed first).
    event: bool,
}

/// Writes the labels along the top of the plot: each on the first of four rows where it
/// overlaps no label already placed (a band's label sliding right within its band to find
/// room), shifted left if it would leave the plot; a label with no free place is left out
/// rather than printed over another.
fn place_labels<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    labels: Vec<Placed>,
    pw: i32,
) -> Result<Vec<PixelBox>, String> {
    let mut boxes = Vec::new();
    let style = font(ANNOTATION_PX);
    let row_h = (ANNOTATION_PX * 1.05).round() as i32;
    let mut rows: [Vec<(i32, i32)>; 4] = Default::default();
    for l in labels {
        let w = plot
            .estimate_text_size(&l.text, &style)
            .map_or(l.text.chars().count() as i32 * 8, |d| d.0 as i32);
        let fit = |x: i32| x.min(pw - w - 3).max(2);
        // A band's label may slide right inside its band, in 12 px steps, on the lowest row
        // that has room.
        let last = fit((l.x_end - w - 3).max(l.x));
        let place = rows.iter().enumerate().find_map(|(row, used)| {
            let mut x = fit(l.x);
            loop {
                let span = (x - 3, x + w + 3);
                if used.iter().all(|&(a, b)| span.1 <= a || span.0 >= b) {
                    return Some((row, x, span));
                }
                if x >= last {
                    return None;
                }
                x = (x + 12).min(last);
            }
        });
        let Some((row, x, span)) = place else {
            continue;
        };
        rows[row].push(span);
        let y = 3 + row as i32 * row_h;
        boxes.push((x - 2, y - 1, x + w + 2, y + row_h - 1));
        plot.draw(&Rectangle::new(
            [(x - 2, y - 1), (x + w + 2, y + row_h - 1)],
            WHITE.mix(0.75).filled(),
        ))
        .map_err(err)?;
        plot.draw(&Text::new(
            l.text,
            (x, y),
            text_style(ANNOTATION_PX, l.colour, l.align, VPos::Top),
        ))
        .map_err(err)?;
    }
    Ok(boxes)
}

/// The legend box: named series only, in the requested corner or, for [`LegendPos::Best`], the
/// corner whose box covers the fewest drawn points (ties: top right, top left, bottom right,
/// bottom left).
fn legend<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    p: &Panel,
    drawn: &[(i32, i32)],
    (pw, ph): (i32, i32),
) -> Result<(), String> {
    let entries: Vec<(usize, &crate::model::Series)> = p
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .collect();
    if entries.is_empty() || p.legend == LegendPos::None {
        return Ok(());
    }
    let style = font(LEGEND_PX);
    let text_w = entries
        .iter()
        .map(|(_, s)| {
            plot.estimate_text_size(&s.name, &style)
                .map_or(s.name.chars().count() as i32 * 9, |d| d.0 as i32)
        })
        .max()
        .unwrap_or(0);
    let row_h = (LEGEND_PX * 1.25).round() as i32;
    let (bw, bh) = (text_w + 46, entries.len() as i32 * row_h + 8);
    let pad = 8;
    let corners = [
        (LegendPos::TopRight, (pw - bw - pad, pad)),
        (LegendPos::TopLeft, (pad, pad)),
        (LegendPos::BottomRight, (pw - bw - pad, ph - bh - pad)),
        (LegendPos::BottomLeft, (pad, ph - bh - pad)),
    ];
    let (x, y) = match p.legend {
        LegendPos::Best => {
            let cost = |&(cx, cy): &(i32, i32)| {
                drawn
                    .iter()
                    .filter(|&&(x, y)| x >= cx && x <= cx + bw && y >= cy && y <= cy + bh)
                    .count()
            };
            let mut best = corners[0].1;
            let mut best_cost = cost(&best);
            for (_, c) in &corners[1..] {
                let k = cost(c);
                if k < best_cost {
                    best = *c;
                    best_cost = k;
                }
            }
            best
        }
        pos => corners
            .iter()
            .find(|(p, _)| *p == pos)
            .map_or(corners[0].1, |(_, c)| *c),
    };
    let (x, y) = (x.max(0), y.max(0));
    plot.draw(&Rectangle::new(
        [(x, y), (x + bw, y + bh)],
        WHITE.mix(0.88).filled(),
    ))
    .map_err(err)?;
    plot.draw(&Rectangle::new(
        [(x, y), (x + bw, y + bh)],
        RGBColor(0x90, 0x90, 0x90).stroke_width(1),
    ))
    .map_err(err)?;
    for (row, (i, s)) in entries.iter().enumerate() {
        let colour = rgb(s.color.unwrap_or(PALETTE[i % PALETTE.len()]));
        let cy = y + 4 + row as i32 * row_h + row_h / 2;
        let width = s.width_px.round().clamp(1.0, 4.0) as u32;
        let sample = [(x + 8, cy), (x + 34, cy)];
        if s.band.is_some() {
            plot.draw(&Rectangle::new(
                [(x + 8, cy - 5), (x + 34, cy + 5)],
                colour.mix(0.2).filled(),
            ))
            .map_err(err)?;
        }
        stroke(plot, &sample, s.line, width, colour.stroke_width(width))?;
        draw_marker(plot, (x + 21, cy), s.marker, colour)?;
        plot.draw(&Text::new(
            s.name.clone(),
            (x + 40, cy),
            text_style(LEGEND_PX, BLACK, HPos::Left, VPos::Center),
        ))
        .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_signed() {
        assert_eq!(format_linear(0.30000000000000004), "0.3");
        assert_eq!(format_linear(-2.5), "−2.5");
        assert_eq!(format_linear(1500.0), "1500");
        assert_eq!(format_linear(2e-5), "2·10⁻⁵");
        assert_eq!(format_linear(0.0), "0");
        assert_eq!(format_log(1e-4, 3.0), "10⁻⁴");
        assert_eq!(format_log(3e-4, 3.0), "");
        assert_eq!(format_log(3e-4, 1.0), "");
        assert_eq!(format_log(2e-4, 1.0), "2·10⁻⁴");
        assert_eq!(format_log(0.05, 1.0), "0.05");
        assert_eq!(format_log(0.05, 3.0), "");
    }

    #[test]
    fn sharp_turns_split_the_line() {
        let zigzag = vec![(0, 0), (10, 0), (0, 1), (10, 2)];
        let parts = split_sharp(zigzag);
        assert_eq!(parts.len(), 3);
        assert!(parts.iter().all(|p| p.len() == 2));
        let gentle = vec![(0, 0), (10, 0), (20, 5), (30, 5)];
        assert_eq!(split_sharp(gentle).len(), 1);
    }

    #[test]
    fn the_embedded_font_loads() {
        register_font();
        let d = FontDesc::new(FontFamily::Name(FAMILY), 12.0, FontStyle::Normal);
        assert!(d.box_size("σ(τ) 10⁻⁴ °").is_ok_and(|(w, _)| w > 20));
    }
}
