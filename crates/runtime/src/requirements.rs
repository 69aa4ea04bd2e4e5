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
use crate::scenario::{Scenario, TimelineEvent};
use crate::summary::{ErrorStats, Summary};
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

fn stats_metrics(out: &mut Vec<(String, Option<f64>)>, kind: &str, s: Option<&ErrorStats>) {
    out.push((format!("{kind}_max_deg"), s.map(|s| s.max_deg)));
    out.push((format!("{kind}_final_deg"), s.map(|s| s.final_deg)));
    out.push((
        format!("{kind}_last_quarter_max_deg"),
        s.map(|s| s.max_last_quarter_deg),
    ));
    out.push((
        format!("{kind}_last_quarter_rms_deg"),
        s.map(|s| s.rms_last_quarter_deg),
    ));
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

fn mission_metrics(
    out: &mut Vec<(String, Option<f64>)>,
    scenario: &Scenario,
    m: Option<&MissionSummary>,
) {
    let Some(modes) = scenario.modes.as_ref() else {
        return;
    };
    let h = |s: Option<f64>| s.map(|s| s / 3600.0);
    let flag = |s: Option<f64>| m.map(|_| if s.is_some() { 1.0 } else { 0.0 });
    out.push(("detumbled_h".into(), m.and_then(|m| h(m.detumbled_t_s))));
    out.push((
        "detumble_margin_h".into(),
        m.and_then(|m| m.detumbled_t_s)
            .zip(first_sar_preparation_s(scenario))
            .map(|(d, p)| (p - d) / 3600.0),
    ));
    out.push((
        "panels_deployed".into(),
        m.and_then(|m| flag(m.panels_deployed_t_s)),
    ));
    out.push((
        "panels_deployed_h".into(),
        m.and_then(|m| h(m.panels_deployed_t_s)),
    ));
    out.push((
        "outer_mag_deployed".into(),
        m.and_then(|m| flag(m.outer_mag_deployed_t_s)),
    ));
    out.push((
        "outer_mag_deployed_h".into(),
        m.and_then(|m| h(m.outer_mag_deployed_t_s)),
    ));
    out.push((
        "sar_scans_performed".into(),
        m.map(|m| m.scans.iter().filter(|s| s.performed).count() as f64),
    ));
    for i in 0..modes.sar.len() {
        let scan = m.and_then(|m| m.scans.get(i));
        let n = i + 1;
        out.push((
            format!("sar{n}_performed"),
            scan.map(|s| if s.performed { 1.0 } else { 0.0 }),
        ));
        out.push((
            format!("sar{n}_max_pointing_error_deg"),
            scan.and_then(|s| s.max_pointing_error_deg),
        ));
        out.push((
            format!("sar{n}_max_knowledge_error_deg"),
            scan.and_then(|s| s.max_estimation_error_deg),
        ));
        out.push((
            format!("sar{n}_mean_roll_deg"),
            scan.and_then(|s| s.mean_roll_deg),
        ));
    }
    let regulating = m.and_then(|m| m.pointing_while_regulating.as_ref());
    out.push((
        "regulating_pointing_max_deg".into(),
        regulating.map(|s| s.max_deg),
    ));
    out.push((
        "regulating_pointing_rms_deg".into(),
        regulating.map(|s| s.rms_deg),
    ));
    out.push((
        "battery_min_level".into(),
        m.and_then(|m| m.min_battery_level),
    ));
    out.push((
        "battery_final_level".into(),
        m.and_then(|m| m.final_battery_level),
    ));
    out.push(("battery_empty_s".into(), m.map(|m| m.battery_empty_s)));
    let low_power = scenario
        .timeline
        .iter()
        .filter(|e| matches!(e, TimelineEvent::LowPower { .. }))
        .count();
    for i in 0..low_power {
        out.push((
            format!("low_power{}_recovery_h", i + 1),
            m.and_then(|m| m.low_power.get(i))
                .and_then(|lp| lp.recovered_t_s.map(|r| (r - lp.t_s) / 3600.0)),
        ));
    }
    let failures = scenario
        .timeline
        .iter()
        .filter(|e| {
            matches!(
                e,
                TimelineEvent::FailWheel { .. } | TimelineEvent::FailDevice { .. }
            )
        })
        .count();
    for i in 0..failures {
        out.push((
            format!("failure{}_max_pointing_error_deg", i + 1),
            m.and_then(|m| m.failures.get(i))
                .and_then(|f| f.max_pointing_error_deg),
        ));
    }
    out.push((
        "regulation_fraction".into(),
        m.map(|m| m.regulation_fraction),
    ));
}

/// Evaluates the scenario's `[[requirements]]` against a finished run and sets the summary's
/// results and verdict.
pub fn judge(scenario: &Scenario, summary: &mut Summary) {
    let metrics = run_metrics(scenario, summary);
    summary.requirements = evaluate(&scenario.requirements, &metrics);
    summary.verdict = verdict(&summary.requirements, summary.completed);
}

/// Every run metric of `summary` (a run of `scenario`), in a fixed order; the names depend on
/// the scenario only ([`metric_names`]).
pub fn run_metrics(scenario: &Scenario, summary: &Summary) -> Vec<(String, Option<f64>)> {
    let mut out = vec![
        (
            "completed".to_string(),
            Some(if summary.completed { 1.0 } else { 0.0 }),
        ),
        ("steps_run".to_string(), Some(summary.steps as f64)),
    ];
    stats_metrics(&mut out, "pointing", summary.pointing_error.as_ref());
    stats_metrics(&mut out, "estimation", summary.estimation_error.as_ref());
    if has_attitude_event(scenario) {
        out.push((
            "maneuver_settle_time_s".into(),
            summary.maneuver.and_then(|m| m.settle_time_s),
        ));
    }
    mission_metrics(&mut out, scenario, summary.mission.as_ref());
    out
}

fn has_attitude_event(scenario: &Scenario) -> bool {
    scenario
        .timeline
        .iter()
        .any(|e| matches!(e, TimelineEvent::Attitude { .. }))
}

/// The names of the run metrics a run of `scenario` yields (what a requirement may name).
pub fn metric_names(scenario: &Scenario) -> Vec<String> {
    let mut out = vec![
        ("completed".to_string(), None),
        ("steps_run".to_string(), None),
    ];
    stats_metrics(&mut out, "pointing", None);
    stats_metrics(&mut out, "estimation", None);
    if has_attitude_event(scenario) {
        out.push(("maneuver_settle_time_s".into(), None));
    }
    mission_metrics(&mut out, scenario, None);
    out.into_iter().map(|(n, _)| n).collect()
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
