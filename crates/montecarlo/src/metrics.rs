//! Per-run metrics: an [`Observer`] beside the runtime's [`Metrics`] that reduces one run to the
//! columns of the campaign table.
//!
//! | column | definition |
//! |---|---|
//! | `steps_run` | steps integrated |
//! | `final_rate_deg_s` | true body-rate norm at the last step \[deg/s\] |
//! | `detumble_time_s` | first time the true rate norm is below `detumble_below_deg_s` (thesis §10.3 uses 0.02 rad/s); empty if never |
//! | `mode_transitions`, `final_main_mode` | main-mode changes over the run, and the last main mode |
//! | `pointing_pP_A_B_deg` | `P`-th percentile of the pointing (control) error over samples with `A ≤ t ≤ B` \[deg\]; empty with no sample |
//! | `estimation_pP_A_B_deg` | the same for the estimation (knowledge) error |
//! | `wheel_momentum_peak_nms` | largest `|h_l|` of any wheel at any step \[N m s\] |
//! | `wheel_energy_j` | mechanical work of the wheel motors, `Σ_k Σ_l |τ_l ω_l| Δt` (command held over the step, speed at its start) \[J\] |
//! | `h_total_final_nms` | norm of the total angular momentum (body + rotors) at the end \[N m s\] |
//! | `success` | 1 when every requirement holds and the run completed, else 0 (only with requirements) |
//!
//! The thesis' requirements are percentiles of the error in a window (control 3σ 0.75° in SAR,
//! knowledge 3σ 0.25°): a 99.7th percentile in the window is the 3σ figure of one run.

use crate::spec::{CampaignSpec, MetricsSpec};
use crate::stats::percentile;
use adcs_messages::{WheelCommand, WheelTelemetry};
use adcs_metrics::Metrics;
use adcs_metrics::requirements::run_metrics;
use adcs_metrics::summary::{Sample, Summary};
use adcs_runtime::{Observer, StepMessages};
use adcs_scenario::Scenario;
use nalgebra::Vector3;

/// The wheel-side figures the runtime's [`Metrics`] does not keep.
#[derive(Debug, Default)]
pub struct WheelFigures {
    /// Largest `|h_l|` seen \[N m s\].
    pub momentum_peak_nms: f64,
    /// Motor mechanical work \[J\].
    pub energy_j: f64,
    /// Total angular momentum norm at the last step \[N m s\].
    pub h_total_final_nms: f64,
    /// Bus step \[s\].
    pub dt_s: f64,
}

impl Observer for WheelFigures {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        // Wheels in id order (the engine's order), so the sum is fixed.
        for t in m.wheel_telemetry {
            if t.valid & WheelTelemetry::VALID_SPEED == 0 {
                continue;
            }
            self.momentum_peak_nms = self.momentum_peak_nms.max(t.momentum_nms.abs());
            if let Some(c) = m.wheel_commands.iter().find(|c| c.wheel_id == t.wheel_id)
                && c.valid & WheelCommand::VALID_TORQUE != 0
            {
                self.energy_j += (c.torque_cmd_nm * t.speed_rad_s).abs() * self.dt_s;
            }
        }
        self.h_total_final_nms = Vector3::from(m.truth.h_total_i_nms).norm();
        Ok(())
    }
}

fn name_f(v: f64) -> String {
    format!("{v}")
}

/// Column names of the metrics, in table order (without `success`).
pub fn metric_columns(spec: &MetricsSpec) -> Vec<String> {
    let mut c = vec!["steps_run".to_string(), "final_rate_deg_s".to_string()];
    if spec.detumble_below_deg_s.is_some() {
        c.push("detumble_time_s".into());
    }
    c.push("mode_transitions".into());
    c.push("final_main_mode".into());
    for (kind, windows) in [
        ("pointing", &spec.pointing_windows_s),
        ("estimation", &spec.estimation_windows_s),
    ] {
        for [a, b] in windows {
            for p in &spec.percentiles {
                c.push(format!(
                    "{kind}_p{}_{}_{}_deg",
                    name_f(*p),
                    name_f(*a),
                    name_f(*b)
                ));
            }
        }
    }
    c.push("wheel_momentum_peak_nms".into());
    c.push("wheel_energy_j".into());
    c.push("h_total_final_nms".into());
    c
}

/// The run metrics of `adcs_metrics::requirements` that `[metrics] run_metrics` or a
/// requirement names and the campaign's own columns do not have (for a mission:
/// `sar1_max_pointing_error_deg`, …), in that order.
pub fn run_metric_columns(spec: &CampaignSpec) -> Vec<String> {
    let own = metric_columns(&spec.metrics);
    let mut c: Vec<String> = Vec::new();
    let named = spec.metrics.run_metrics.iter();
    for m in named.chain(spec.requirements.iter().map(|r| &r.metric)) {
        if !own.contains(m) && !c.contains(m) && m != "success" {
            c.push(m.clone());
        }
    }
    c
}

/// Every column a run yields (metrics, the run metrics the requirements name, then `success`
/// when there are requirements).
pub fn all_metric_columns(spec: &CampaignSpec) -> Vec<String> {
    let mut c = metric_columns(&spec.metrics);
    c.extend(run_metric_columns(spec));
    if !spec.requirements.is_empty() {
        c.push("success".into());
    }
    c
}

fn window_values(
    samples: &[Sample],
    pick: impl Fn(&Sample) -> Option<f64>,
    [a, b]: [f64; 2],
) -> Vec<f64> {
    samples
        .iter()
        .filter(|s| s.t_s >= a && s.t_s <= b)
        .filter_map(pick)
        .collect()
}

/// The metric values of one run, in [`all_metric_columns`] order. `completed` is whether every
/// scheduled step ran.
pub fn evaluate(
    spec: &CampaignSpec,
    scenario: &Scenario,
    metrics: &Metrics,
    wheels: &WheelFigures,
    completed: bool,
) -> Vec<Option<f64>> {
    let m = &spec.metrics;
    let s = &metrics.samples;
    let mut v: Vec<Option<f64>> = vec![Some(s.len() as f64), s.last().map(|x| x.rate_deg_s)];
    if let Some(threshold) = m.detumble_below_deg_s {
        v.push(s.iter().find(|x| x.rate_deg_s < threshold).map(|x| x.t_s));
    }
    v.push(Some(metrics.mode_transitions.len() as f64));
    v.push(s.last().map(|x| f64::from(x.main_mode)));
    for (pick, windows) in [
        (
            (|x: &Sample| x.pointing_error_deg) as fn(&Sample) -> Option<f64>,
            &m.pointing_windows_s,
        ),
        (|x: &Sample| x.estimation_error_deg, &m.estimation_windows_s),
    ] {
        for w in windows {
            let values = window_values(s, pick, *w);
            for p in &m.percentiles {
                v.push(percentile(&values, *p));
            }
        }
    }
    v.push(Some(wheels.momentum_peak_nms));
    v.push(Some(wheels.energy_j));
    v.push(Some(wheels.h_total_final_nms));
    let run_columns = run_metric_columns(spec);
    if !run_columns.is_empty() {
        let summary = Summary::of_run("campaign run", "inproc", scenario, metrics, 0.0);
        let run = run_metrics(scenario, &summary);
        for c in &run_columns {
            v.push(run.iter().find(|(n, _)| n == c).and_then(|(_, x)| *x));
        }
    }
    if !spec.requirements.is_empty() {
        let mut names = metric_columns(m);
        names.extend(run_columns);
        let ok = completed
            && spec.requirements.iter().all(|r| {
                names
                    .iter()
                    .position(|n| *n == r.metric)
                    .is_some_and(|i| r.met_by(v[i]))
            });
        v.push(Some(if ok { 1.0 } else { 0.0 }));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, rate: f64, pointing: Option<f64>) -> Sample {
        Sample {
            t_s,
            euler123_lvlh_deg: [0.0; 3],
            pointing_error_deg: pointing,
            estimation_error_deg: None,
            rate_deg_s: rate,
            epsilon: 0.0,
            main_mode: 20,
            sensors_valid: 0,
            eclipse: 0,
        }
    }

    #[test]
    fn windows_detumble_time_and_requirements() {
        let spec = CampaignSpec::parse(
            "c.toml",
            "[metrics]\ndetumble_below_deg_s = 1.0\npointing_windows_s = [[2.0, 4.0]]\npercentiles = [50.0, 100.0]\n[[requirements]]\nmetric = \"pointing_p100_2_4_deg\"\nmax = 3.0\n",
        )
        .unwrap();
        let mut m = Metrics::default();
        // Pointing errors 0..5 at t = 0..5; the window [2, 4] holds 2, 3, 4.
        for k in 0..6 {
            let t = f64::from(k);
            m.samples.push(sample(t, 3.0 - t, Some(t)));
        }
        let wheels = WheelFigures::default();
        let cols = all_metric_columns(&spec);
        let scenario = Scenario::parse("roll30", adcs_scenario::ROLL30_SCENARIO).unwrap();
        let v = evaluate(&spec, &scenario, &m, &wheels, true);
        assert_eq!(cols.len(), v.len());
        let get = |n: &str| v[cols.iter().position(|c| c == n).unwrap()];
        // Rates 3, 2, 1, 0, …: first below 1.0 at t = 3.
        assert_eq!(get("detumble_time_s"), Some(3.0));
        assert_eq!(get("pointing_p50_2_4_deg"), Some(3.0));
        assert_eq!(get("pointing_p100_2_4_deg"), Some(4.0));
        // The 100th percentile (4) breaks max = 3.
        assert_eq!(get("success"), Some(0.0));
        assert_eq!(get("steps_run"), Some(6.0));
    }
}
