//! Errors of figure construction and rendering.

use thiserror::Error;

/// Everything that can go wrong when a figure is built or rendered.
///
/// Errors are raised where the bad value enters (the builder call), so that a rendered figure
/// is always valid; rendering fails only if plotters or the PNG encoder report an error.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlotError {
    /// Figure width or height outside `1..=MAX_DIMENSION_PX`.
    #[error(
        "figure size: width_px and height_px must be in 1..={max_px}, got {width_px}×{height_px}"
    )]
    BadSize {
        /// Requested width in pixels.
        width_px: u32,
        /// Requested height in pixels.
        height_px: u32,
        /// Largest accepted side in pixels.
        max_px: u32,
    },
    /// A subplot grid with zero rows or columns.
    #[error("figure grid: rows and cols must both be at least 1, got {rows}×{cols}")]
    BadGrid {
        /// Requested rows.
        rows: usize,
        /// Requested columns.
        cols: usize,
    },
    /// A per-point array whose length differs from the series' `x`.
    #[error("series '{series}': {field} has {got} values, expected {expected} (the length of x)")]
    LengthMismatch {
        /// Series name.
        series: String,
        /// Which array (`y`, `band lower`, `band upper`).
        field: &'static str,
        /// Length of `x`.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A fixed axis range that cannot be drawn.
    #[error("axis '{axis}': range [{lo}, {hi}] is invalid: {reason}")]
    BadRange {
        /// Axis label.
        axis: String,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// A scalar parameter that must be finite (reference line position, band edge, …).
    #[error("{what}: expected a finite number, got {value}")]
    NonFinite {
        /// Which parameter.
        what: &'static str,
        /// Value given.
        value: f64,
    },
    /// A line width outside `(0, MAX_LINE_WIDTH_PX]`.
    #[error("series '{series}': line width must be finite and in (0, {max_px}] px, got {width_px}")]
    BadLineWidth {
        /// Series name.
        series: String,
        /// Width given in pixels.
        width_px: f64,
        /// Largest accepted width in pixels.
        max_px: f64,
    },
    /// plotters reported an error while drawing (not expected for valid figures).
    #[error("drawing failed: {0}")]
    Render(String),
    /// The PNG encoder reported an error (not expected for valid figures).
    #[error("PNG encoding failed: {0}")]
    Png(String),
}
