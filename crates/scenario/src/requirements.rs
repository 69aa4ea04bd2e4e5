//! Requirements of a scenario: a named run metric and its inclusive bounds, and the vocabulary of
//! run metrics a requirement may name.
//!
//! The metrics are evaluated at the end of a run by crate `adcs-metrics`
//! (`adcs_metrics::requirements`, which documents each one); the names and their order are
//! declared here once ([`run_metric_keys`]), so a scenario is checked against them when it is
//! parsed and the evaluation yields exactly these names.

use crate::{Scenario, TimelineEvent};
use serde::{Deserialize, Serialize};

/// One requirement: a run metric and its inclusive bounds.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Requirement {
    /// Metric name (a column of the campaign table, or a run metric of this module).
    pub metric: String,
    /// Largest acceptable value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Smallest acceptable value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
}

impl Requirement {
    /// Whether a value meets the requirement (an absent or NaN value never does).
    pub fn met_by(&self, value: Option<f64>) -> bool {
        value.is_some_and(|v| {
            !v.is_nan() && self.max.is_none_or(|m| v <= m) && self.min.is_none_or(|m| v >= m)
        })
    }

    /// Checks the bounds alone: at least one, each finite, `min <= max`. The message says what
    /// was expected; the caller names the file and the field.
    pub fn check_bounds(&self) -> Result<(), String> {
        if self.max.is_none() && self.min.is_none() {
            return Err("has neither `max` nor `min`; expected at least one bound".into());
        }
        for (name, bound) in [("max", self.max), ("min", self.min)] {
            if let Some(b) = bound
                && !b.is_finite()
            {
                return Err(format!("`{name}` is {b}; expected a finite number"));
            }
        }
        if let (Some(min), Some(max)) = (self.min, self.max)
            && min > max
        {
            return Err(format!(
                "`min` ({min}) is above `max` ({max}); expected min <= max"
            ));
        }
        Ok(())
    }

    /// The bound as text: `<= 0.25`, `>= 0`, `in [0, 1]`.
    pub fn bound_text(&self) -> String {
        match (self.min, self.max) {
            (Some(a), Some(b)) => format!("in [{a}, {b}]"),
            (None, Some(b)) => format!("<= {b}"),
            (Some(a), None) => format!(">= {a}"),
            (None, None) => "unbounded".into(),
        }
    }
}

/// The four statistics of an error series (`pointing_…`, `estimation_…`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorStat {
    /// Largest value.
    Max,
    /// Last value.
    Final,
    /// Largest over the last quarter of the run.
    LastQuarterMax,
    /// RMS over the last quarter of the run.
    LastQuarterRms,
}

/// The per-pass metrics of one SAR pass (`sarN_…`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SarMetric {
    /// 1 when scanned, else 0.
    Performed,
    /// Largest pointing error during the scan.
    MaxPointingError,
    /// Largest knowledge (estimation) error during the scan.
    MaxKnowledgeError,
    /// Mean roll during the scan.
    MeanRoll,
}

/// One run metric a requirement may name (its name: [`RunMetric::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunMetric {
    /// `completed`.
    Completed,
    /// `steps_run`.
    StepsRun,
    /// `pointing_…` (`estimation: false`) or `estimation_…`.
    Error {
        /// The estimation error, else the pointing error.
        estimation: bool,
        /// Which statistic.
        stat: ErrorStat,
    },
    /// `maneuver_settle_time_s`.
    ManeuverSettleTime,
    /// `detumbled_h`.
    DetumbledH,
    /// `detumble_margin_h`.
    DetumbleMarginH,
    /// `panels_deployed`.
    PanelsDeployed,
    /// `panels_deployed_h`.
    PanelsDeployedH,
    /// `outer_mag_deployed`.
    OuterMagDeployed,
    /// `outer_mag_deployed_h`.
    OuterMagDeployedH,
    /// `sar_scans_performed`.
    SarScansPerformed,
    /// `sarN_…` of pass `index` (0-based; the name is 1-based).
    Sar {
        /// Pass index in `[modes].sar` order.
        index: usize,
        /// Which metric of the pass.
        metric: SarMetric,
    },
    /// `regulating_pointing_max_deg`.
    RegulatingPointingMax,
    /// `regulating_pointing_rms_deg`.
    RegulatingPointingRms,
    /// `battery_min_level`.
    BatteryMinLevel,
    /// `battery_final_level`.
    BatteryFinalLevel,
    /// `battery_empty_s`.
    BatteryEmptyS,
    /// `low_powerN_recovery_h` of the `index`-th (0-based) `low_power` event.
    LowPowerRecoveryH(usize),
    /// `failureN_max_pointing_error_deg` of the `index`-th (0-based) failure of the timeline.
    FailureMaxPointingError(usize),
    /// `regulation_fraction`.
    RegulationFraction,
}

impl RunMetric {
    /// The metric's name, as a requirement and the campaign table write it.
    pub fn name(&self) -> String {
        match *self {
            RunMetric::Completed => "completed".into(),
            RunMetric::StepsRun => "steps_run".into(),
            RunMetric::Error { estimation, stat } => {
                let kind = if estimation { "estimation" } else { "pointing" };
                let stat = match stat {
                    ErrorStat::Max => "max_deg",
                    ErrorStat::Final => "final_deg",
                    ErrorStat::LastQuarterMax => "last_quarter_max_deg",
                    ErrorStat::LastQuarterRms => "last_quarter_rms_deg",
                };
                format!("{kind}_{stat}")
            }
            RunMetric::ManeuverSettleTime => "maneuver_settle_time_s".into(),
            RunMetric::DetumbledH => "detumbled_h".into(),
            RunMetric::DetumbleMarginH => "detumble_margin_h".into(),
            RunMetric::PanelsDeployed => "panels_deployed".into(),
            RunMetric::PanelsDeployedH => "panels_deployed_h".into(),
            RunMetric::OuterMagDeployed => "outer_mag_deployed".into(),
            RunMetric::OuterMagDeployedH => "outer_mag_deployed_h".into(),
            RunMetric::SarScansPerformed => "sar_scans_performed".into(),
            RunMetric::Sar { index, metric } => {
                let what = match metric {
                    SarMetric::Performed => "performed",
                    SarMetric::MaxPointingError => "max_pointing_error_deg",
                    SarMetric::MaxKnowledgeError => "max_knowledge_error_deg",
                    SarMetric::MeanRoll => "mean_roll_deg",
                };
                format!("sar{}_{what}", index + 1)
            }
            RunMetric::RegulatingPointingMax => "regulating_pointing_max_deg".into(),
            RunMetric::RegulatingPointingRms => "regulating_pointing_rms_deg".into(),
            RunMetric::BatteryMinLevel => "battery_min_level".into(),
            RunMetric::BatteryFinalLevel => "battery_final_level".into(),
            RunMetric::BatteryEmptyS => "battery_empty_s".into(),
            RunMetric::LowPowerRecoveryH(i) => format!("low_power{}_recovery_h", i + 1),
            RunMetric::FailureMaxPointingError(i) => {
                format!("failure{}_max_pointing_error_deg", i + 1)
            }
            RunMetric::RegulationFraction => "regulation_fraction".into(),
        }
    }
}

/// Every run metric a run of `scenario` yields, in the fixed order of `summary.json` and the
/// campaign table. The mission metrics exist only with `[modes]`; one `sarN_…` group per pass,
/// one `low_powerN_…` per `low_power` event, one `failureN_…` per wheel or device failure.
pub fn run_metric_keys(scenario: &Scenario) -> Vec<RunMetric> {
    use RunMetric as M;
    let mut out = vec![M::Completed, M::StepsRun];
    for estimation in [false, true] {
        for stat in [
            ErrorStat::Max,
            ErrorStat::Final,
            ErrorStat::LastQuarterMax,
            ErrorStat::LastQuarterRms,
        ] {
            out.push(M::Error { estimation, stat });
        }
    }
    if scenario
        .timeline
        .iter()
        .any(|e| matches!(e, TimelineEvent::Attitude { .. }))
    {
        out.push(M::ManeuverSettleTime);
    }
    let Some(modes) = scenario.modes.as_ref() else {
        return out;
    };
    out.extend([
        M::DetumbledH,
        M::DetumbleMarginH,
        M::PanelsDeployed,
        M::PanelsDeployedH,
        M::OuterMagDeployed,
        M::OuterMagDeployedH,
        M::SarScansPerformed,
    ]);
    for index in 0..modes.sar.len() {
        for metric in [
            SarMetric::Performed,
            SarMetric::MaxPointingError,
            SarMetric::MaxKnowledgeError,
            SarMetric::MeanRoll,
        ] {
            out.push(M::Sar { index, metric });
        }
    }
    out.extend([
        M::RegulatingPointingMax,
        M::RegulatingPointingRms,
        M::BatteryMinLevel,
        M::BatteryFinalLevel,
        M::BatteryEmptyS,
    ]);
    let count = |f: fn(&TimelineEvent) -> bool| scenario.timeline.iter().filter(|e| f(e)).count();
    let low_power = count(|e| matches!(e, TimelineEvent::LowPower { .. }));
    out.extend((0..low_power).map(M::LowPowerRecoveryH));
    let failures = count(|e| {
        matches!(
            e,
            TimelineEvent::FailWheel { .. } | TimelineEvent::FailDevice { .. }
        )
    });
    out.extend((0..failures).map(M::FailureMaxPointingError));
    out.push(M::RegulationFraction);
    out
}

/// The names of the run metrics a run of `scenario` yields (what a requirement may name).
pub fn metric_names(scenario: &Scenario) -> Vec<String> {
    run_metric_keys(scenario)
        .iter()
        .map(RunMetric::name)
        .collect()
}

/// The first SAR preparation \[s from the start\]: the first pass's `JD_mission` minus
/// `sensor_time_min` (machine b leaves stand-by for the precise sensors then, fig. 73).
pub fn first_sar_preparation_s(scenario: &Scenario) -> Option<f64> {
    let modes = scenario.modes.as_ref()?;
    let start = scenario.start().ok()?;
    modes
        .sar
        .iter()
        .filter_map(|p| adcs_environment::parse_utc(&p.utc).ok())
        .map(|e| (e - start).to_seconds() - modes.sensor_time_min * 60.0)
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(min: Option<f64>, max: Option<f64>) -> Requirement {
        Requirement {
            metric: "m".into(),
            min,
            max,
        }
    }

    #[test]
    fn bounds_are_inclusive_and_a_missing_value_fails() {
        let r = req(Some(0.0), Some(0.25));
        assert!(r.met_by(Some(0.25)));
        assert!(r.met_by(Some(0.0)));
        assert!(!r.met_by(Some(0.250_000_1)));
        assert!(!r.met_by(Some(-1e-12)));
        assert!(!r.met_by(None));
        assert!(!r.met_by(Some(f64::NAN)));
    }

    #[test]
    fn bad_bounds_are_refused_with_what_was_expected() {
        assert!(
            req(None, None)
                .check_bounds()
                .unwrap_err()
                .contains("at least one")
        );
        assert!(
            req(Some(2.0), Some(1.0))
                .check_bounds()
                .unwrap_err()
                .contains("min <= max")
        );
        assert!(
            req(None, Some(f64::NAN))
                .check_bounds()
                .unwrap_err()
                .contains("finite")
        );
        assert!(req(Some(1.0), Some(1.0)).check_bounds().is_ok());
    }

    #[test]
    fn the_mission_names_every_pass_event_and_failure_of_its_scenario() {
        let s = Scenario::parse("mission", crate::MISSION_SCENARIO).unwrap();
        let names = metric_names(&s);
        for n in [
            "sar1_max_pointing_error_deg",
            "sar2_max_pointing_error_deg",
            "detumble_margin_h",
            "battery_empty_s",
            "low_power2_recovery_h",
            "failure2_max_pointing_error_deg",
        ] {
            assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
        }
        assert!(!names.iter().any(|x| x == "sar3_performed"));
        // The first SAR preparation: 2019-07-11 12:49:50 − 15 min, from 2019-07-10 22:15:00.
        let prep = first_sar_preparation_s(&s).unwrap();
        assert_eq!(prep, ((14 * 60 + 34) * 60 + 50 - 15 * 60) as f64);
        let roll = Scenario::parse("roll30", crate::ROLL30_SCENARIO).unwrap();
        assert!(!metric_names(&roll).iter().any(|x| x.starts_with("sar")));
    }
}
