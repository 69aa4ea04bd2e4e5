//! Mission figures of a run flown by the full mode manager (thesis ch. 11–12): when it was
//! detumbled, when the panels and the outer magnetometer deployed, each SAR scan with its
//! pointing error, each low-power event and each failure with its transient, and every state
//! machine transition with the step it fired.
//!
//! The per-step record ([`MissionSample`]) is collected by [`crate::Metrics`] from the
//! `ModeState` and `SensorFrame` of each step; [`mission_summary`] reduces it with the scenario.

use crate::summary::Sample;
use adcs_fsw::modes::FLAG_SAR_STATUS;
use adcs_fsw::modes::machines::MACHINES;
use adcs_messages::{ModeState, SensorFrame};
use adcs_scenario::{Scenario, TimelineEvent};
use serde::Serialize;

/// Thesis §3: attitude knowledge and control requirement during SAR, 3σ \[deg\].
pub const SAR_REQUIREMENT_DEG: f64 = 0.25;

/// Thesis §3: control requirement in stand-by \[deg\].
pub const STANDBY_REQUIREMENT_DEG: f64 = 5.0;

/// How long after a failure its transient is measured \[s\]: two orbits (≈ 2 × 5670 s), long
/// enough for a night with the coarse gyro only.
pub const TRANSIENT_WINDOW_S: f64 = 11_400.0;

/// What the mode manager and the power system said at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionSample {
    /// `ModeState::flags`.
    pub flags: u32,
    /// `ModeState::sub_states`.
    pub sub_states: [u32; 8],
    /// `ModeState::fired`.
    pub fired: u32,
    /// Battery level (NaN: not published).
    pub battery_level: f64,
    /// `SensorFrame::status` (0 when not published).
    pub status: u32,
}

impl MissionSample {
    /// The record of one step (the full manager only: `None` without `VALID_COMMANDS`).
    pub fn of(modes: &ModeState, sensors: &SensorFrame) -> Option<Self> {
        (modes.valid & ModeState::VALID_COMMANDS != 0).then_some(Self {
            flags: modes.flags,
            sub_states: modes.sub_states,
            fired: modes.fired,
            battery_level: if sensors.valid & SensorFrame::VALID_POWER != 0 {
                sensors.battery_level
            } else {
                f64::NAN
            },
            status: if sensors.valid & SensorFrame::VALID_STATUS != 0 {
                sensors.status
            } else {
                0
            },
        })
    }
}

/// One state-machine transition.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TransitionRecord {
    /// Step at which it fired.
    pub step: u64,
    /// Machine label (a … h, thesis ch. 11).
    pub machine: &'static str,
    /// State left.
    pub from: u32,
    /// State entered.
    pub to: u32,
}

/// One SAR pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScanRecord {
    /// `JD_mission` as UTC.
    pub utc: String,
    /// Whether `sar_status` was raised (the scan happened).
    pub performed: bool,
    /// First and last second of the scan \[s\].
    pub scan_s: Option<[f64; 2]>,
    /// Largest pointing (control) error during the scan \[deg\] (requirement 0.25°).
    pub max_pointing_error_deg: Option<f64>,
    /// Largest estimation (knowledge) error during the scan \[deg\].
    pub max_estimation_error_deg: Option<f64>,
    /// Mean LVLH roll during the scan \[deg\] (commanded 30°).
    pub mean_roll_deg: Option<f64>,
}

/// One scripted low-power event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LowPowerRecord {
    /// Time of the event \[s\].
    pub t_s: f64,
    /// Time the battery was back at `battery_high` \[s\] (`None`: not in the run).
    pub recovered_t_s: Option<f64>,
    /// Largest pointing error from the event to recovery plus one orbit \[deg\].
    pub max_pointing_error_deg: Option<f64>,
}

/// One failure and its transient.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureRecord {
    /// Time \[s\].
    pub t_s: f64,
    /// What failed.
    pub what: String,
    /// Largest pointing error over [`TRANSIENT_WINDOW_S`] after the event (or until the next
    /// failure), outside SAR scans \[deg\] (thesis §12: "temporary error around 5°", "only around 15°").
    pub max_pointing_error_deg: Option<f64>,
    /// Pointing error just before the event \[deg\].
    pub pointing_error_before_deg: Option<f64>,
}

/// Error statistics over the steps flown in stand-by or SAR pointing
/// ([`MissionSummary::pointing_while_regulating`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegulatingStats {
    /// Largest value \[deg\].
    pub max_deg: f64,
    /// Root mean square \[deg\].
    pub rms_deg: f64,
    /// Share of the run's steps these statistics cover.
    pub fraction_of_steps: f64,
}

/// Machine b's manoeuvre (30) and roll-back (60) states (fig. 73): the commanded attitude is a
/// 30° step, so the pointing error is the slew itself.
const SLEW_STATES: [u32; 2] = [30, 60];

/// The mission figures of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionSummary {
    /// First entry into a2x: detumbling done \[s\] (thesis: about 8 h).
    pub detumbled_t_s: Option<f64>,
    /// The same in hours.
    pub detumbled_h: Option<f64>,
    /// Solar panels reported deployed \[s\].
    pub panels_deployed_t_s: Option<f64>,
    /// Outer magnetometer reported deployed \[s\].
    pub outer_mag_deployed_t_s: Option<f64>,
    /// First entry into a4x (`ready_flag`) \[s\].
    pub ready_t_s: Option<f64>,
    /// The SAR passes of `[modes].sar`.
    pub scans: Vec<ScanRecord>,
    /// The low-power events of the timeline.
    pub low_power: Vec<LowPowerRecord>,
    /// The failures of the timeline.
    pub failures: Vec<FailureRecord>,
    /// Pointing error while pointing in stand-by or SAR: regulation on with the wheels
    /// powered, outside the SAR slews (machine b in 30 manoeuvre or 60 roll back, where the
    /// error is the slew itself), once acquired (below [`STANDBY_REQUIREMENT_DEG`] since the
    /// last start of regulation): what the headline reports.
    pub pointing_while_regulating: Option<RegulatingStats>,
    /// Estimation (knowledge) error over the same steps.
    pub estimation_while_regulating: Option<RegulatingStats>,
    /// Lowest battery level.
    pub min_battery_level: Option<f64>,
    /// Time with an empty battery (level 0) \[s\].
    pub battery_empty_s: f64,
    /// Battery level at the end.
    pub final_battery_level: Option<f64>,
    /// Fraction of the steps with regulation on.
    pub regulation_fraction: f64,
    /// Every transition of the eight machines, with its step.
    pub transitions: Vec<TransitionRecord>,
}

/// `GyroPrecise` → `gyro_precise` (the scenario's spelling).
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

fn max_of(it: impl Iterator<Item = f64>) -> Option<f64> {
    it.fold(None, |m, v| Some(m.map_or(v, |m: f64| m.max(v))))
}

/// The mission figures, from the per-step samples and mission records (same length, one per
/// step) and the scenario; `None` when the run was not flown by the full manager.
pub fn mission_summary(
    scenario: &Scenario,
    samples: &[Sample],
    mission: &[MissionSample],
) -> Option<MissionSummary> {
    let modes = scenario.modes.as_ref()?;
    if mission.is_empty() || mission.len() != samples.len() {
        return None;
    }
    let t = |i: usize| samples[i].t_s;
    let first = |f: &dyn Fn(&MissionSample) -> bool| mission.iter().position(f).map(t);
    let main = |m: &MissionSample| m.sub_states[0];
    let detumbled_t_s = first(&|m| main(m) >= 20);
    let panels = first(&|m| m.status & SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED != 0);
    let outer = first(&|m| m.status & SensorFrame::STATUS_OUTER_MAG_DEPLOYED != 0);
    let ready = first(&|m| main(m) >= 40);
    let scanning = |i: usize| mission[i].flags & FLAG_SAR_STATUS != 0;

    let mut transitions = Vec::new();
    let mut previous = [0u32; 8];
    for (i, x) in mission.iter().enumerate() {
        for (m, machine) in MACHINES.iter().enumerate() {
            if x.fired & (1 << m) != 0 {
                transitions.push(TransitionRecord {
                    step: i as u64,
                    machine: machine.name,
                    from: previous[m],
                    to: x.sub_states[m],
                });
            }
        }
        previous = x.sub_states;
    }

    let mut scans = Vec::new();
    let start = scenario.start().ok()?;
    for pass in &modes.sar {
        let Ok(epoch) = adcs_environment::parse_utc(&pass.utc) else {
            continue;
        };
        let t_pass = (epoch - start).to_seconds();
        let half = pass.scan_duration_s / 2.0;
        let idx: Vec<usize> = (0..samples.len())
            .filter(|&i| scanning(i) && (t(i) - t_pass).abs() <= half + 1.0)
            .collect();
        let n = idx.len() as f64;
        scans.push(ScanRecord {
            utc: pass.utc.clone(),
            performed: !idx.is_empty(),
            scan_s: idx.first().zip(idx.last()).map(|(a, b)| [t(*a), t(*b)]),
            max_pointing_error_deg: max_of(
                idx.iter().filter_map(|&i| samples[i].pointing_error_deg),
            ),
            max_estimation_error_deg: max_of(
                idx.iter().filter_map(|&i| samples[i].estimation_error_deg),
            ),
            mean_roll_deg: (!idx.is_empty()).then(|| {
                idx.iter()
                    .map(|&i| samples[i].euler123_lvlh_deg[0])
                    .sum::<f64>()
                    / n
            }),
        });
    }

    let period_s = 5670.0;
    let mut low_power = Vec::new();
    let mut failures = Vec::new();
    let at = |t_s: f64| samples.partition_point(|s| s.t_s < t_s);
    for e in &scenario.timeline {
        match e {
            TimelineEvent::LowPower { t_s, .. } => {
                let i0 = at(*t_s);
                let rec = (i0 + 1..mission.len())
                    .find(|&i| mission[i].battery_level >= modes.battery_high)
                    .map(t);
                let until = rec.map_or(samples.len(), |r| at(r + period_s).min(samples.len()));
                low_power.push(LowPowerRecord {
                    t_s: *t_s,
                    recovered_t_s: rec,
                    max_pointing_error_deg: max_of(
                        (i0..until).filter_map(|i| samples[i].pointing_error_deg),
                    ),
                });
            }
            TimelineEvent::FailWheel { t_s, wheel, mode } => {
                failures.push((*t_s, format!("wheel {wheel} ({mode:?})").to_lowercase()));
            }
            TimelineEvent::FailDevice { t_s, device } => {
                failures.push((*t_s, snake(&format!("{device:?}"))));
            }
            _ => {}
        }
    }
    let starts: Vec<f64> = failures.iter().map(|(t, _)| *t).collect();
    let failures = failures
        .into_iter()
        .map(|(t_s, what)| {
            let i0 = at(t_s);
            // The window ends at the next failure, so each transient is its own.
            let next = starts
                .iter()
                .copied()
                .filter(|&t| t > t_s)
                .fold(f64::INFINITY, f64::min);
            let i1 = at((t_s + TRANSIENT_WINDOW_S).min(next)).min(samples.len());
            FailureRecord {
                t_s,
                what,
                max_pointing_error_deg: max_of(
                    (i0..i1)
                        .filter(|&i| !scanning(i))
                        .filter_map(|i| samples[i].pointing_error_deg),
                ),
                pointing_error_before_deg: i0
                    .checked_sub(1)
                    .and_then(|i| samples.get(i))
                    .and_then(|s| s.pointing_error_deg),
            }
        })
        .collect();
    let mut levels = mission
        .iter()
        .map(|m| m.battery_level)
        .filter(|l| l.is_finite());
    let regulating = mission
        .iter()
        .filter(|m| m.flags & adcs_fsw::modes::FLAG_REGULATION != 0)
        .count();
    // Steps flown in stand-by or SAR pointing: regulation on with the wheels powered, outside
    // the SAR slews, once the error has come below the stand-by requirement after each
    // (re)start of regulation (the acquisition from a tumble or a low-power coast is a slew too).
    let mut acquired = false;
    let pointed: Vec<bool> = mission
        .iter()
        .zip(samples)
        .map(|(m, s)| {
            let flying = m.flags & adcs_fsw::modes::FLAG_REGULATION != 0
                && m.flags & adcs_fsw::modes::FLAG_WHEELS != 0
                && !SLEW_STATES.contains(&m.sub_states[1]);
            acquired = flying
                && (acquired
                    || s.pointing_error_deg
                        .is_some_and(|e| e < STANDBY_REQUIREMENT_DEG));
            acquired
        })
        .collect();
    let regulating_stats = |pick: fn(&Sample) -> Option<f64>| {
        let values: Vec<f64> = pointed
            .iter()
            .zip(samples)
            .filter(|(p, _)| **p)
            .filter_map(|(_, s)| pick(s))
            .collect();
        (!values.is_empty()).then(|| RegulatingStats {
            max_deg: values.iter().copied().fold(0.0, f64::max),
            rms_deg: (values.iter().map(|e| e * e).sum::<f64>() / values.len() as f64).sqrt(),
            fraction_of_steps: values.len() as f64 / mission.len() as f64,
        })
    };
    let pointing_while_regulating = regulating_stats(|s| s.pointing_error_deg);
    let estimation_while_regulating = regulating_stats(|s| s.estimation_error_deg);
    let empty_steps = mission.iter().filter(|m| m.battery_level == 0.0).count();
    Some(MissionSummary {
        detumbled_t_s,
        detumbled_h: detumbled_t_s.map(|s| s / 3600.0),
        panels_deployed_t_s: panels,
        outer_mag_deployed_t_s: outer,
        ready_t_s: ready,
        scans,
        low_power,
        failures,
        pointing_while_regulating,
        estimation_while_regulating,
        min_battery_level: levels.clone().reduce(f64::min),
        battery_empty_s: empty_steps as f64 * scenario.simulation.dt_s,
        final_battery_level: levels.next_back(),
        regulation_fraction: regulating as f64 / mission.len() as f64,
        transitions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use adcs_scenario::MISSION_SCENARIO;

    fn sample(t_s: f64, pointing: f64) -> Sample {
        Sample {
            t_s,
            euler123_lvlh_deg: [0.0; 3],
            pointing_error_deg: Some(pointing),
            estimation_error_deg: None,
            rate_deg_s: 0.0,
            epsilon: 0.0,
            main_mode: 0,
            sensors_valid: 0,
            eclipse: 0,
        }
    }

    /// Speed probe of the mission in the test profile (no assertion on time): run with
    /// `cargo test -p adcs-runtime -- --ignored --nocapture mission_speed`.
    #[test]
    #[ignore = "speed probe, prints steps/s"]
    fn mission_speed_probe() {
        struct Null;
        impl adcs_runtime::Observer for Null {
            fn on_step(&mut self, _: &adcs_runtime::StepMessages<'_>) -> Result<(), String> {
                Ok(())
            }
        }
        let mut s = Scenario::parse("m", MISSION_SCENARIO).unwrap();
        s.simulation.duration_s = 3600.0;
        s.timeline.clear();
        let mut e = adcs_runtime::Engine::new(&s).unwrap();
        let t0 = std::time::Instant::now();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let n = e.run(&mut Null, &stop).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        eprintln!("{n} steps in {wall:.2} s: {:.0} steps/s", n as f64 / wall);
    }

    #[test]
    fn the_pointing_headline_skips_tumbling_slews_and_acquisitions() {
        use adcs_fsw::modes::{FLAG_REGULATION, FLAG_WHEELS};
        let s = Scenario::parse("m", MISSION_SCENARIO).unwrap();
        let on = FLAG_REGULATION | FLAG_WHEELS;
        // (flags, machine b state, error, battery): tumbling (regulation off), acquisition
        // (on, error still above 5°), pointed, a SAR slew (b30), pointed, the wheels off in
        // low power (coasting), re-acquisition, pointed.
        let steps = [
            (0, 10, 120.0, 0.5),
            (on, 10, 40.0, 0.5),
            (on, 10, 2.0, 0.5),
            (on, 10, 3.0, 0.5),
            (on, 30, 30.0, 0.5),
            (on, 10, 4.0, 0.5),
            (FLAG_REGULATION, 10, 60.0, 0.05),
            (on, 10, 9.0, 0.0),
            (on, 10, 1.0, 0.3),
        ];
        let samples: Vec<Sample> = steps
            .iter()
            .enumerate()
            .map(|(i, x)| sample(i as f64, x.2))
            .collect();
        let mission: Vec<MissionSample> = steps
            .iter()
            .map(|&(flags, b, _, battery_level)| {
                let mut sub_states = [0; 8];
                sub_states[1] = b;
                MissionSample {
                    flags,
                    sub_states,
                    fired: 0,
                    battery_level,
                    status: 0,
                }
            })
            .collect();
        let m = mission_summary(&s, &samples, &mission).unwrap();
        let p = m.pointing_while_regulating.unwrap();
        // Counted: 2, 3, 4 and 1 (the acquisitions at 40° and 9° and the slew are not).
        assert_eq!(p.max_deg, 4.0);
        assert_eq!(p.rms_deg, ((4.0 + 9.0 + 16.0 + 1.0) / 4.0f64).sqrt());
        assert_eq!(p.fraction_of_steps, 4.0 / 9.0);
        // One step at exactly zero charge.
        assert_eq!(m.battery_empty_s, 1.0);
        assert!(m.estimation_while_regulating.is_none());
    }

    #[test]
    fn transitions_failures_and_low_power_are_read_from_the_records() {
        // A hand-made record: machine a goes 0 → 10 at step 0 and 10 → 20 at step 3; the
        // pointing error peaks at 7° one step after the gyro failure (25 h) and at 3° after the
        // wheel failure (27 h); the battery drops at 20 h and is back at 0.2 two steps later.
        let s = Scenario::parse("m", MISSION_SCENARIO).unwrap();
        let times = [
            0.0, 1.0, 2.0, 3.0, 72_000.0, 72_001.0, 72_002.0, 90_000.0, 90_001.0, 97_200.0,
            97_201.0,
        ];
        let errors = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 7.0, 1.0, 3.0];
        let samples: Vec<Sample> = times
            .iter()
            .zip(errors)
            .map(|(t, e)| sample(*t, e))
            .collect();
        let mut mission = Vec::new();
        for i in 0..times.len() {
            let mut sub_states = [0; 8];
            sub_states[0] = if i < 3 { 10 } else { 20 };
            mission.push(MissionSample {
                flags: 0,
                sub_states,
                fired: u32::from(i == 0 || i == 3),
                battery_level: if (4..6).contains(&i) { 0.05 } else { 0.5 },
                status: 0,
            });
        }
        let m = mission_summary(&s, &samples, &mission).unwrap();
        assert_eq!(
            m.transitions,
            [
                TransitionRecord {
                    step: 0,
                    machine: "a",
                    from: 0,
                    to: 10
                },
                TransitionRecord {
                    step: 3,
                    machine: "a",
                    from: 10,
                    to: 20
                }
            ]
        );
        assert_eq!(m.detumbled_t_s, Some(3.0));
        assert_eq!(m.failures[0].what, "gyro_precise");
        assert_eq!(m.failures[0].max_pointing_error_deg, Some(7.0));
        // The wheel's window starts at its own failure, not the gyro's peak.
        assert_eq!(m.failures[1].max_pointing_error_deg, Some(3.0));
        assert_eq!(m.low_power[0].recovered_t_s, Some(72_002.0));
        assert_eq!(m.min_battery_level, Some(0.05));
        assert!(m.scans.iter().all(|s| !s.performed));
    }
}
