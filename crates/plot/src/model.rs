//! The figure description: what to draw, independent of the output format.
//!
//! Every fallible builder checks its input when it is called, so a [`Figure`] that exists is
//! always renderable. Data values themselves are not checked: points that cannot be drawn
//! (NaN, ±∞, or ≤ 0 on a logarithmic axis) are skipped and break the line there; see
//! [`Panel::unplottable_points`].

use crate::error::PlotError;

/// Largest accepted figure side in pixels; keeps the RGBA raster at most 256 MiB.
pub const MAX_DIMENSION_PX: u32 = 8192;

/// Largest accepted series line width in pixels (anything wider is surely a unit mistake).
pub const MAX_LINE_WIDTH_PX: f64 = 50.0;

/// Default series line width in pixels.
pub const DEFAULT_LINE_WIDTH_PX: f64 = 1.6;

/// An opaque sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Okabe–Ito blue.
    pub const BLUE: Rgb = Rgb(0x00, 0x72, 0xB2);
    /// Okabe–Ito vermillion.
    pub const VERMILLION: Rgb = Rgb(0xD5, 0x5E, 0x00);
    /// Okabe–Ito bluish green.
    pub const GREEN: Rgb = Rgb(0x00, 0x9E, 0x73);
    /// Okabe–Ito orange.
    pub const ORANGE: Rgb = Rgb(0xE6, 0x9F, 0x00);
    /// Okabe–Ito reddish purple.
    pub const PURPLE: Rgb = Rgb(0xCC, 0x79, 0xA7);
    /// Okabe–Ito sky blue.
    pub const SKY_BLUE: Rgb = Rgb(0x56, 0xB4, 0xE9);
    /// Black.
    pub const BLACK: Rgb = Rgb(0x00, 0x00, 0x00);
    /// Okabe–Ito yellow (weak on white: last in the palette).
    pub const YELLOW: Rgb = Rgb(0xF0, 0xE4, 0x42);
    /// Dark grey used for reference lines.
    pub const DARK_GREY: Rgb = Rgb(0x40, 0x40, 0x40);
    /// Grey used for shaded bands.
    pub const GREY: Rgb = Rgb(0x80, 0x80, 0x80);
}

/// The colour-blind-safe palette of Okabe & Ito (2008, "Color Universal Design"), ordered so
/// that the first colours contrast most on white. Series without an explicit colour take
/// `PALETTE[i % 8]`, `i` being their index in the panel.
pub const PALETTE: [Rgb; 8] = [
    Rgb::BLUE,
    Rgb::VERMILLION,
    Rgb::GREEN,
    Rgb::ORANGE,
    Rgb::PURPLE,
    Rgb::SKY_BLUE,
    Rgb::BLACK,
    Rgb::YELLOW,
];

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear axis with 1-2-5 ticks.
    Linear,
    /// Base-10 logarithmic axis with decade ticks and 2…9 minor ticks; non-positive data are
    /// skipped.
    Log10,
}

/// One axis of a panel: label, scale and an optional fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub(crate) label: String,
    pub(crate) scale: Scale,
    pub(crate) range: Option<(f64, f64)>,
    pub(crate) ticks: Vec<(f64, String)>,
}

impl Axis {
    /// A linear axis with automatic range.
    pub fn linear(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
            ticks: Vec::new(),
        }
    }

    /// A base-10 logarithmic axis with automatic range.
    pub fn log10(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            scale: Scale::Log10,
            range: None,
            ticks: Vec::new(),
        }
    }

    /// Fixes the range to `[lo, hi]`; needs finite `lo < hi`, and `lo > 0` on a log axis.
    /// Data outside the range are clipped at the plot frame.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Result<Axis, PlotError> {
        let reason = if !lo.is_finite() || !hi.is_finite() {
            Some("bounds must be finite")
        } else if lo >= hi {
            Some("expected lo < hi")
        } else if self.scale == Scale::Log10 && lo <= 0.0 {
            Some("a log10 axis needs lo > 0")
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(PlotError::BadRange {
                axis: self.label,
                lo,
                hi,
                reason,
            });
        }
        self.range = Some((lo, hi));
        Ok(self)
    }

    /// Named ticks (value, name) in place of the numbered ones, e.g. one per sensor of an
    /// on/off timeline; honoured on the y axis (an x axis keeps its numbers).
    pub fn with_ticks(mut self, ticks: impl IntoIterator<Item = (f64, String)>) -> Axis {
        self.ticks = ticks.into_iter().collect();
        self
    }

    /// The named ticks, if any.
    pub fn ticks(&self) -> &[(f64, String)] {
        &self.ticks
    }

    /// The axis label.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The axis scale.
    pub fn scale(&self) -> Scale {
        self.scale
    }

    /// The fixed range, if any.
    pub fn range(&self) -> Option<(f64, f64)> {
        self.range
    }
}

/// How a series' line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    /// Continuous line.
    Solid,
    /// Dashes of 4 line widths with gaps of 2.5 line widths.
    Dashed,
    /// Dots one line width long with gaps of 2 line widths.
    Dotted,
    /// No line (markers only).
    None,
}

/// Marker drawn at each data point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// No marker.
    None,
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Diagonal cross.
    Cross,
}

/// A filled band between two curves sampled at the series' `x` (e.g. estimate ± 3σ).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub(crate) name: String,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) color: Option<Rgb>,
    pub(crate) line: LineStyle,
    pub(crate) marker: Marker,
    pub(crate) width_px: f64,
    pub(crate) step: bool,
    pub(crate) band: Option<Band>,
}

impl Series {
    /// A solid-line series; `x` and `y` must have the same length (may be zero). An empty
    /// `name` keeps the series out of the legend.
    pub fn new(
        name: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Result<Series, PlotError> {
        let name = name.into();
        let x = x.into();
        let y = y.into();
        if x.len() != y.len() {
            return Err(PlotError::LengthMismatch {
                series: name,
                field: "y",
                expected: x.len(),
                got: y.len(),
            });
        }
        Ok(Series {
            name,
            x,
            y,
            color: None,
            line: LineStyle::Solid,
            marker: Marker::None,
            width_px: DEFAULT_LINE_WIDTH_PX,
            step: false,
            band: None,
        })
    }

    /// Sets the colour (default: the palette colour of the series' index).
    pub fn color(mut self, color: Rgb) -> Series {
        self.color = Some(color);
        self
    }

    /// Sets the line style.
    pub fn line(mut self, line: LineStyle) -> Series {
        self.line = line;
        self
    }

    /// Shorthand for a dashed line.
    pub fn dashed(self) -> Series {
        self.line(LineStyle::Dashed)
    }

    /// Sets the marker.
    pub fn marker(mut self, marker: Marker) -> Series {
        self.marker = marker;
        self
    }

    /// Draws the series as a step function holding each value until the next `x`
    /// ("post" steps, as for on/off timelines). Sort `x` ascending for a sensible result.
    pub fn step(mut self) -> Series {
        self.step = true;
        self
    }

    /// Sets the line width in pixels, in `(0, MAX_LINE_WIDTH_PX]`.
    pub fn width_px(mut self, width_px: f64) -> Result<Series, PlotError> {
        if !(width_px.is_finite() && width_px > 0.0 && width_px <= MAX_LINE_WIDTH_PX) {
            return Err(PlotError::BadLineWidth {
                series: self.name,
                width_px,
                max_px: MAX_LINE_WIDTH_PX,
            });
        }
        self.width_px = width_px;
        Ok(self)
    }

    /// Adds a band filled between `lower` and `upper` (same length as `x`) in the series colour
    /// at 20 % opacity. Points where either edge or `x` cannot be drawn split the band.
    pub fn band(
        mut self,
        lower: impl Into<Vec<f64>>,
        upper: impl Into<Vec<f64>>,
    ) -> Result<Series, PlotError> {
        let lower = lower.into();
        let upper = upper.into();
        for (field, v) in [("band lower", &lower), ("band upper", &upper)] {
            if v.len() != self.x.len() {
                return Err(PlotError::LengthMismatch {
                    series: self.name,
                    field,
                    expected: self.x.len(),
                    got: v.len(),
                });
            }
        }
        self.band = Some(Band { lower, upper });
        Ok(self)
    }

    /// The series name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// Orientation of a reference line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// `y = value` across the panel.
    Horizontal,
    /// `x = value` across the panel.
    Vertical,
}

/// A straight reference line (a `y = 0` line, a requirement limit, a marked optimum).
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    pub(crate) orientation: Orientation,
    pub(crate) value: f64,
    pub(crate) label: String,
    pub(crate) color: Rgb,
    pub(crate) line: LineStyle,
}

impl RefLine {
    fn new(orientation: Orientation, value: f64, what: &'static str) -> Result<RefLine, PlotError> {
        if !value.is_finite() {
            return Err(PlotError::NonFinite { what, value });
        }
        Ok(RefLine {
            orientation,
            value,
            label: String::new(),
            color: Rgb::DARK_GREY,
            line: LineStyle::Solid,
        })
    }

    /// A horizontal line at `y`.
    pub fn horizontal(y: f64) -> Result<RefLine, PlotError> {
        RefLine::new(Orientation::Horizontal, y, "horizontal reference line y")
    }

    /// A vertical line at `x`.
    pub fn vertical(x: f64) -> Result<RefLine, PlotError> {
        RefLine::new(Orientation::Vertical, x, "vertical reference line x")
    }

    /// Text written next to the line (at its right end, or its top).
    pub fn label(mut self, label: impl Into<String>) -> RefLine {
        self.label = label.into();
        self
    }

    /// Line colour (default dark grey).
    pub fn color(mut self, color: Rgb) -> RefLine {
        self.color = color;
        self
    }

    /// Line style (default solid; [`LineStyle::None`] draws nothing but the label).
    pub fn line(mut self, line: LineStyle) -> RefLine {
        self.line = line;
        self
    }
}

/// A shaded vertical band `x0 ≤ x ≤ x1` over the full panel height (a mode, an eclipse).
#[derive(Debug, Clone, PartialEq)]
pub struct Shade {
    pub(crate) x0: f64,
    pub(crate) x1: f64,
    pub(crate) label: String,
    pub(crate) color: Rgb,
}

impl Shade {
    /// A grey band between `x0` and `x1` (either order, both finite).
    pub fn new(x0: f64, x1: f64) -> Result<Shade, PlotError> {
        for (what, value) in [("shade x0", x0), ("shade x1", x1)] {
            if !value.is_finite() {
                return Err(PlotError::NonFinite { what, value });
            }
        }
        Ok(Shade {
            x0: x0.min(x1),
            x1: x0.max(x1),
            label: String::new(),
            color: Rgb::GREY,
        })
    }

    /// Text written at the top of the band.
    pub fn label(mut self, label: impl Into<String>) -> Shade {
        self.label = label.into();
        self
    }

    /// Fill colour, drawn at 18 % opacity (default grey).
    pub fn color(mut self, color: Rgb) -> Shade {
        self.color = color;
        self
    }
}

/// Where the legend box goes inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPos {
    /// The corner whose box crosses the fewest series segments and markers (default); ties go
    /// to the first of top right, top left, bottom right, bottom left.
    Best,
    /// Upper right corner.
    TopRight,
    /// Upper left corner.
    TopLeft,
    /// Lower right corner.
    BottomRight,
    /// Lower left corner.
    BottomLeft,
    /// No legend.
    None,
}

/// One subplot: two axes, series, reference lines, shaded bands and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub(crate) title: String,
    pub(crate) x: Axis,
    pub(crate) y: Axis,
    pub(crate) series: Vec<Series>,
    pub(crate) ref_lines: Vec<RefLine>,
    pub(crate) shades: Vec<Shade>,
    pub(crate) legend: LegendPos,
}

impl Panel {
    /// An empty panel with the given axes.
    pub fn new(x: Axis, y: Axis) -> Panel {
        Panel {
            title: String::new(),
            x,
            y,
            series: Vec::new(),
            ref_lines: Vec::new(),
            shades: Vec::new(),
            legend: LegendPos::Best,
        }
    }

    /// A title above the panel.
    pub fn title(mut self, title: impl Into<String>) -> Panel {
        self.title = title.into();
        self
    }

    /// Adds a series (drawn in insertion order, later on top).
    pub fn series(mut self, series: Series) -> Panel {
        self.series.push(series);
        self
    }

    /// Adds a reference line.
    pub fn ref_line(mut self, line: RefLine) -> Panel {
        self.ref_lines.push(line);
        self
    }

    /// Adds a shaded vertical band.
    pub fn shade(mut self, shade: Shade) -> Panel {
        self.shades.push(shade);
        self
    }

    /// Sets the legend position.
    pub fn legend(mut self, legend: LegendPos) -> Panel {
        self.legend = legend;
        self
    }

    /// Number of series points and band points that will be skipped: a non-finite coordinate,
    /// or a non-positive one on a log axis. Use it to reject such data where silence would hide
    /// a bug.
    pub fn unplottable_points(&self) -> usize {
        let ok_x = |v: f64| plottable(v, self.x.scale);
        let ok_y = |v: f64| plottable(v, self.y.scale);
        let mut n = 0;
        for s in &self.series {
            n +=
                s.x.iter()
                    .zip(&s.y)
                    .filter(|&(&x, &y)| !(ok_x(x) && ok_y(y)))
                    .count();
            if let Some(b) = &s.band {
                n +=
                    s.x.iter()
                        .zip(b.lower.iter().zip(&b.upper))
                        .filter(|&(&x, (&lo, &hi))| !(ok_x(x) && ok_y(lo) && ok_y(hi)))
                        .count();
            }
        }
        n
    }
}

/// True if `v` can be placed on an axis of scale `scale`.
pub(crate) fn plottable(v: f64, scale: Scale) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

/// A whole figure: size, title and panels laid out on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub(crate) width_px: u32,
    pub(crate) height_px: u32,
    pub(crate) title: String,
    pub(crate) cols: usize,
    pub(crate) rows: Option<usize>,
    pub(crate) panels: Vec<Panel>,
}

impl Figure {
    /// A figure of `width_px × height_px` (each in `1..=MAX_DIMENSION_PX`) whose panels are
    /// stacked vertically until [`Figure::grid`] says otherwise. An empty title takes no space.
    pub fn new(
        width_px: u32,
        height_px: u32,
        title: impl Into<String>,
    ) -> Result<Figure, PlotError> {
        let ok = |v: u32| (1..=MAX_DIMENSION_PX).contains(&v);
        if !ok(width_px) || !ok(height_px) {
            return Err(PlotError::BadSize {
                width_px,
                height_px,
                max_px: MAX_DIMENSION_PX,
            });
        }
        Ok(Figure {
            width_px,
            height_px,
            title: title.into(),
            cols: 1,
            rows: None,
            panels: Vec::new(),
        })
    }

    /// Lays panels out row by row on a `rows × cols` grid; if more panels are added than cells,
    /// rows are appended.
    pub fn grid(mut self, rows: usize, cols: usize) -> Result<Figure, PlotError> {
        if rows == 0 || cols == 0 {
            return Err(PlotError::BadGrid { rows, cols });
        }
        self.rows = Some(rows);
        self.cols = cols;
        Ok(self)
    }

    /// Adds a panel.
    pub fn panel(mut self, panel: Panel) -> Figure {
        self.panels.push(panel);
        self
    }

    /// Width in pixels.
    pub fn width_px(&self) -> u32 {
        self.width_px
    }

    /// Height in pixels.
    pub fn height_px(&self) -> u32 {
        self.height_px
    }

    /// The panels in insertion order.
    pub fn panels(&self) -> &[Panel] {
        &self.panels
    }

    /// Effective `(rows, cols)` of the layout.
    pub fn layout(&self) -> (usize, usize) {
        let needed = self.panels.len().div_ceil(self.cols).max(1);
        (self.rows.unwrap_or(needed).max(needed), self.cols)
    }
}
