//! Requirements and the verdict of a run.
//!
//! A scenario (`[[requirements]]`) or a Monte Carlo campaign declares requirements in one form:
//! a named run metric and a `max` and/or `min` (both inclusive). At the end of a run every
//! requirement is evaluated against the run's metrics ([`run_metrics`]); the run's verdict is
//! `pass` when every one holds. `adcs run` prints one line per requirement, writes them with the
//! verdict into `summary.json` and exits 3 when any fails.
//!
//! # Run metrics
//! | metric | definition |
//! |---|---|
//! | `completed` | 1 when every scheduled step ran, else 0 |
//! | `steps_run` | steps integrated |
//! | `pointing_max_deg`, `pointing_final_deg`, `pointing_last_quarter_max_deg`, `pointing_last_quarter_rms_deg` | pointing (control) error: largest, last, largest and RMS over the last quarter \[deg\] |
//! | `estimation_…` | the same four for the estimation (knowledge) error \[deg\] |
//! | `maneuver_settle_time_s` | time from the scenario's last attitude command until the pointing error stays below 0.25° \[s\] (only with an `attitude` event) |
//!
//! With `[modes]` (the mission figures of [`crate::mission`]):
//!
//! | metric | definition |
//! |---|---|
//! | `detumbled_h` | first entry into regulation (a2x) \[h\] |
//! | `detumble_margin_h` | time from detumbling to the first SAR preparation (the first pass's `JD_mission` − `sensor_time_min`) \[h\]; negative: detumbled too late |
//! | `panels_deployed`, `outer_mag_deployed` | 1 when reported deployed during the run, else 0 |
//! | `panels_deployed_h`, `outer_mag_deployed_h` | when \[h\] |
//! | `sar_scans_performed` | number of SAR passes scanned |
//! | `sarN_performed` | 1 when pass N (1-based, in `[modes].sar` order) was scanned, else 0 |
//! | `sarN_max_pointing_error_deg`, `sarN_max_knowledge_error_deg`, `sarN_mean_roll_deg` | during pass N's scan \[deg\] (absent when not scanned: a bound on them then fails) |
//! | `regulating_pointing_max_deg`, `regulating_pointing_rms_deg` | pointing error while pointing in stand-by or SAR (regulation on, wheels powered, outside the SAR slews, once acquired) \[deg\] |
//! | `battery_min_level`, `battery_final_level` | state of charge, 0–1 |
//! | `battery_empty_s` | time spent with an empty battery \[s\] |
//! | `low_powerN_recovery_h` | time from the N-th `low_power` event until the battery is back at `battery_high` \[h\] |
//! | `failureN_max_pointing_error_deg` | transient after the N-th failure of the timeline \[deg\] |
//! | `regulation_fraction` | fraction of the steps with regulation on |

use crate::mission::MissionSummary;
use crate::summary::{ErrorStats, Summary};
use adcs_scenario::Scenario;
use adcs_scenario::requirements::{
    ErrorStat, Requirement, RunMetric, SarMetric, first_sar_preparation_s, run_metric_keys,
};
use serde::Serialize;

/// One evaluated requirement, as written into `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RequirementResult {
    /// Metric name.
    pub metric: String,
    /// Its value in this run (`None`: the run has no such value, e.g. a scan not performed).
    pub value: Option<f64>,
    /// Smallest acceptable value.
    pub min: Option<f64>,
    /// Largest acceptable value.
    pub max: Option<f64>,
    /// Whether it held.
    pub pass: bool,
}

/// `pass` when every requirement held, else `fail`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Every requirement held (and the run completed).
    Pass,
    /// A requirement failed or the run did not complete.
    Fail,
}

/// Evaluates `requirements` against the named metrics of a run.
pub fn evaluate(
    requirements: &[Requirement],
    metrics: &[(String, Option<f64>)],
) -> Vec<RequirementResult> {
    requirements
        .iter()
        .map(|r| {
            let value = metrics
                .iter()
                .find(|(n, _)| *n == r.metric)
                .and_then(|(_, v)| *v);
            RequirementResult {
                metric: r.metric.clone(),
                value,
                min: r.min,
                max: r.max,
                pass: r.met_by(value),
            }
        })
        .collect()
}

/// The verdict of a run: every requirement held and every step ran.
pub fn verdict(results: &[RequirementResult], completed: bool) -> Verdict {
    if completed && results.iter().all(|r| r.pass) {
        Verdict::Pass
    } else {
        Verdict::Fail
    }
}

fn error_stat(s: &ErrorStats, stat: ErrorStat) -> f64 {
    match stat {
        ErrorStat::Max => s.max_deg,
        ErrorStat::Final => s.final_deg,
        ErrorStat::LastQuarterMax => s.max_last_quarter_deg,
        ErrorStat::LastQuarterRms => s.rms_last_quarter_deg,
    }
}

/// The value of one mission metric (`None` without the mission summary, i.e. without `[modes]`).
fn mission_metric(
    metric: RunMetric,
    scenario: &Scenario,
    m: Option<&MissionSummary>,
) -> Option<f64> {
    let m = m?;
    let h = |s: Option<f64>| s.map(|s| s / 3600.0);
    let flag = |s: Option<f64>| Some(if s.is_some() { 1.0 } else { 0.0 });
    let regulating = m.pointing_while_regulating.as_ref();
    match metric {
        RunMetric::DetumbledH => h(m.detumbled_t_s),
        RunMetric::DetumbleMarginH => m
            .detumbled_t_s
            .zip(first_sar_preparation_s(scenario))
            .map(|(d, p)| (p - d) / 3600.0),
        RunMetric::PanelsDeployed => flag(m.panels_deployed_t_s),
        RunMetric::PanelsDeployedH => h(m.panels_deployed_t_s),
        RunMetric::OuterMagDeployed => flag(m.outer_mag_deployed_t_s),
        RunMetric::OuterMagDeployedH => h(m.outer_mag_deployed_t_s),
        RunMetric::SarScansPerformed => Some(m.scans.iter().filter(|s| s.performed).count() as f64),
        RunMetric::Sar { index, metric } => {
            let scan = m.scans.get(index);
            match metric {
                SarMetric::Performed => scan.map(|s| if s.performed { 1.0 } else { 0.0 }),
                SarMetric::MaxPointingError => scan.and_then(|s| s.max_pointing_error_deg),
                SarMetric::MaxKnowledgeError => scan.and_then(|s| s.max_estimation_error_deg),
                SarMetric::MeanRoll => scan.and_then(|s| s.mean_roll_deg),
            }
        }
        RunMetric::RegulatingPointingMax => regulating.map(|s| s.max_deg),
        RunMetric::RegulatingPointingRms => regulating.map(|s| s.rms_deg),
        RunMetric::BatteryMinLevel => m.min_battery_level,
        RunMetric::BatteryFinalLevel => m.final_battery_level,
        RunMetric::BatteryEmptyS => Some(m.battery_empty_s),
        RunMetric::LowPowerRecoveryH(i) => m
            .low_power
            .get(i)
            .and_then(|lp| lp.recovered_t_s.map(|r| (r - lp.t_s) / 3600.0)),
        RunMetric::FailureMaxPointingError(i) => {
            m.failures.get(i).and_then(|f| f.max_pointing_error_deg)
        }
        RunMetric::RegulationFraction => Some(m.regulation_fraction),
        RunMetric::Completed
        | RunMetric::StepsRun
        | RunMetric::Error { .. }
        | RunMetric::ManeuverSettleTime => None,
    }
}

/// Evaluates the scenario's `[[requirements]]` against a finished run and sets the summary's
/// results and verdict.
pub fn judge(scenario: &Scenario, summary: &mut Summary) {
    let metrics = run_metrics(scenario, summary);
    summary.requirements = evaluate(&scenario.requirements, &metrics);
    summary.verdict = verdict(&summary.requirements, summary.completed);
}

/// Every run metric of `summary` (a run of `scenario`), in the fixed order and with the names of
/// [`run_metric_keys`] (which depend on the scenario only).
pub fn run_metrics(scenario: &Scenario, summary: &Summary) -> Vec<(String, Option<f64>)> {
    run_metric_keys(scenario)
        .into_iter()
        .map(|key| {
            let value = match key {
                RunMetric::Completed => Some(if summary.completed { 1.0 } else { 0.0 }),
                RunMetric::StepsRun => Some(summary.steps as f64),
                RunMetric::Error { estimation, stat } => {
                    let stats = if estimation {
                        summary.estimation_error.as_ref()
                    } else {
                        summary.pointing_error.as_ref()
                    };
                    stats.map(|s| error_stat(s, stat))
                }
                RunMetric::ManeuverSettleTime => summary.maneuver.and_then(|m| m.settle_time_s),
                mission => mission_metric(mission, scenario, summary.mission.as_ref()),
            };
            (key.name(), value)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_fails_on_any_failed_requirement_or_an_incomplete_run() {
        let metrics = vec![("a".to_string(), Some(1.0)), ("b".to_string(), None)];
        let reqs = [
            Requirement {
                metric: "a".into(),
                min: None,
                max: Some(1.0),
            },
            Requirement {
                metric: "b".into(),
                min: Some(0.0),
                max: None,
            },
        ];
        let results = evaluate(&reqs, &metrics);
        assert!(results[0].pass);
        assert!(!results[1].pass, "an absent value fails");
        assert_eq!(verdict(&results, true), Verdict::Fail);
        assert_eq!(verdict(&results[..1], true), Verdict::Pass);
        assert_eq!(verdict(&results[..1], false), Verdict::Fail);
        assert_eq!(verdict(&[], true), Verdict::Pass);
    }
}
