//! `[recording]` of a scenario and the recording periods it defaults to: how often the recorder
//! (crate `adcs-recording`) writes bus messages and views.

/// Default simulated time between two view messages \[s\].
pub const VIEW_PERIOD_S: f64 = 5.0;
/// Runs longer than this record their bus messages every [`LONG_RUN_BUS_PERIOD_S`] and their views
/// every [`LONG_RUN_VIEW_PERIOD_S`] by default \[s\].
pub const LONG_RUN_S: f64 = 6.0 * 3600.0;
/// Default view period of runs longer than [`LONG_RUN_S`] \[s\].
pub const LONG_RUN_VIEW_PERIOD_S: f64 = 10.0;
/// Default bus-message period of runs longer than [`LONG_RUN_S`] \[s\].
pub const LONG_RUN_BUS_PERIOD_S: f64 = 10.0;
/// The default view period of a run of `duration_s` \[s\]: [`VIEW_PERIOD_S`], or
/// [`LONG_RUN_VIEW_PERIOD_S`] beyond [`LONG_RUN_S`].
pub fn default_view_period_s(duration_s: f64) -> f64 {
    if duration_s > LONG_RUN_S {
        LONG_RUN_VIEW_PERIOD_S
    } else {
        VIEW_PERIOD_S
    }
}

/// `[recording]` of a scenario: how often the recorder writes.
///
/// Bit-exact replay (`adcs replay`) needs the bus messages of every step; a run of 36 h at
/// 1 s holds 1.5 million of them, whose noisy full-precision `f64`s and 16-byte index entries do
/// not compress below about 80 MB per simulated day (`docs/recordings.md`). So runs longer than
/// [`LONG_RUN_S`] record the bus messages of every [`LONG_RUN_BUS_PERIOD_S`] by default (every
/// channel, all fields, bit-exact values, at 0.1 Hz: plots and reports work, replay refuses), and
/// `bus_period_s = dt` asks for every step.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingSpec {
    /// Simulated time between two recorded steps of the bus messages \[s\], rounded to whole
    /// steps (absent: every step up to [`LONG_RUN_S`], [`LONG_RUN_BUS_PERIOD_S`] beyond).
    /// Membership changes and the node log are always written.
    pub bus_period_s: Option<f64>,
    /// Simulated time between two views \[s\], rounded to whole steps (absent:
    /// [`default_view_period_s`]).
    pub view_period_s: Option<f64>,
}

impl RecordingSpec {
    /// `(bus, views)` periods in steps for a run of `duration_s` at `dt_s`.
    ///
    /// # Errors
    /// A period that is not a positive finite number.
    pub fn every_steps(&self, duration_s: f64, dt_s: f64) -> Result<(u64, u64), String> {
        let steps = |name: &str, period_s: f64| {
            if !(period_s.is_finite() && period_s > 0.0) {
                return Err(format!(
                    "[recording] {name} = {period_s}: expected a positive number of seconds"
                ));
            }
            Ok(((period_s / dt_s).round() as u64).max(1))
        };
        let bus_default = if duration_s > LONG_RUN_S {
            LONG_RUN_BUS_PERIOD_S
        } else {
            dt_s
        };
        Ok((
            steps("bus_period_s", self.bus_period_s.unwrap_or(bus_default))?,
            steps(
                "view_period_s",
                self.view_period_s
                    .unwrap_or_else(|| default_view_period_s(duration_s)),
            )?,
        ))
    }
}
