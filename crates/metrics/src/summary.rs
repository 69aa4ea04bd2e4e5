//! Run metrics: an [`Observer`] that reduces every step to the figures of `summary.json` and a
//! plot-friendly time series.
//!
//! - Pointing (control) error: the rotation angle between the true attitude and the desired one.
//! - Estimation (knowledge) error: the rotation angle between the true and estimated attitudes.
//! - Attitude in LVLH: 1-2-3 Euler angles of the true body frame relative to LVLH (eq. 141), the
//!   way the thesis plots its manoeuvres (figs 50–55).

use adcs_attitude::{EulerSequence, from_thesis, matrix_to_euler, rotation_angle};
use adcs_environment::frames::gci_to_lvlh;
use adcs_messages::{AttitudeBus, MembershipChange};
use adcs_runtime::{Observer, StepMessages};
use adcs_scenario::Scenario;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// One row of the time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time \[s\].
    pub t_s: f64,
    /// True attitude relative to LVLH, 1-2-3 Euler angles (roll, pitch, yaw) \[deg\].
    pub euler123_lvlh_deg: [f64; 3],
    /// Pointing error \[deg\] (`None` while no reference is published).
    pub pointing_error_deg: Option<f64>,
    /// Estimation error \[deg\] (`None` while no estimate is published).
    pub estimation_error_deg: Option<f64>,
    /// True body rate norm \[deg/s\].
    pub rate_deg_s: f64,
    /// ε = 1000·trace(P).
    pub epsilon: f64,
    /// Main mode code.
    pub main_mode: u32,
    /// `SensorFrame::valid` bits: which sensors produced a measurement.
    pub sensors_valid: u32,
    /// 1 in eclipse.
    pub eclipse: u32,
}

/// A membership change, as recorded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MembershipRecord {
    /// Step at which it took effect.
    pub step: u64,
    /// Wheel id.
    pub wheel_id: u32,
    /// Wheel name.
    pub name: String,
    /// `joined`, `left`, `lost` or `failed`.
    pub change: String,
}

/// Statistics of one error signal \[deg\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Value at the last step.
    pub final_deg: f64,
    /// Largest value over the run.
    pub max_deg: f64,
    /// Largest value over the last quarter of the run (steady state).
    pub max_last_quarter_deg: f64,
    /// Root mean square over the last quarter of the run.
    pub rms_last_quarter_deg: f64,
}

/// Collects the per-step figures.
#[derive(Debug, Default)]
pub struct Metrics {
    /// Every step.
    pub samples: Vec<Sample>,
    /// Every membership change.
    pub membership: Vec<MembershipRecord>,
    /// Main-mode transitions `(step, from, to)`.
    pub mode_transitions: Vec<(u64, u32, u32)>,
    /// Mode-manager and power record of every step (the full mode manager only, else empty).
    pub mission: Vec<crate::mission::MissionSample>,
    /// Main mode of the last sample written out by [`Metrics::drain_exact`].
    last_main_mode: Option<u32>,
}

/// Attitude relative to LVLH as 1-2-3 Euler angles (roll, pitch, yaw) \[rad\] (eq. 141), from the
/// attitude `q̄_BI` and the orbit state in GCI. A degenerate orbit state gives the angles to GCI.
pub fn euler123_in_lvlh_rad(
    q_bi: &nalgebra::UnitQuaternion<f64>,
    r_gci_m: &Vector3<f64>,
    v_gci_m_s: &Vector3<f64>,
) -> [f64; 3] {
    let a_li = gci_to_lvlh(r_gci_m, v_gci_m_s).unwrap_or_else(Matrix3::identity);
    matrix_to_euler(
        EulerSequence::S123,
        &(adcs_attitude::attitude_matrix(q_bi) * a_li.transpose()),
    )
}

impl Observer for Metrics {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        let t = m.truth;
        let q_true = from_thesis(t.q_true_bi).map_err(|e| format!("truth quaternion: {e}"))?;
        let euler = euler123_in_lvlh_rad(
            &q_true,
            &Vector3::from(t.r_gci_m),
            &Vector3::from(t.v_gci_m_s),
        )
        .map(f64::to_degrees);
        let a = m.attitude;
        let angle_to = |q: [f64; 4]| {
            from_thesis(q)
                .ok()
                .map(|q| rotation_angle(&(q.inverse() * q_true)).to_degrees())
        };
        let pointing = (a.valid & AttitudeBus::VALID_REFERENCE != 0)
            .then(|| angle_to(a.q_desired_bi))
            .flatten();
        let estimation = (a.valid & AttitudeBus::VALID_ESTIMATE != 0)
            .then(|| angle_to(a.q_est_bi))
            .flatten();
        if let Some(last) = self
            .samples
            .last()
            .map(|s| s.main_mode)
            .or(self.last_main_mode)
            && last != m.modes.main_mode
        {
            self.mode_transitions
                .push((m.step, last, m.modes.main_mode));
        }
        self.samples.push(Sample {
            t_s: t.t_ns as f64 * 1e-9,
            euler123_lvlh_deg: euler,
            pointing_error_deg: pointing,
            estimation_error_deg: estimation,
            rate_deg_s: Vector3::from(t.omega_true_b_rad_s).norm().to_degrees(),
            epsilon: a.epsilon,
            main_mode: m.modes.main_mode,
            sensors_valid: m.sensors.valid,
            eclipse: t.eclipse,
        });
        if let Some(x) = crate::mission::MissionSample::of(m.modes, m.sensors) {
            self.mission.push(x);
        }
        for c in m.membership {
            self.membership.push(MembershipRecord {
                step: c.step,
                wheel_id: c.wheel_id,
                name: c.name_str().unwrap_or("?").to_string(),
                change: MembershipChange::try_from(c.change)
                    .map(|c| format!("{c:?}").to_lowercase())
                    .unwrap_or_else(|_| format!("unknown {}", c.change)),
            });
        }
        Ok(())
    }
}

impl Metrics {
    /// Statistics of an error signal picked from the samples (steps without it are skipped).
    pub fn stats(&self, pick: impl Fn(&Sample) -> Option<f64>) -> Option<ErrorStats> {
        let values: Vec<f64> = self.samples.iter().filter_map(&pick).collect();
        let last = *values.last()?;
        let tail = &values[values.len() * 3 / 4..];
        let tail_max = tail.iter().copied().fold(0.0, f64::max);
        let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len().max(1) as f64).sqrt();
        Some(ErrorStats {
            final_deg: last,
            max_deg: values.iter().copied().fold(0.0, f64::max),
            max_last_quarter_deg: tail_max,
            rms_last_quarter_deg: rms,
        })
    }

    /// Writes the exact text form of the samples collected so far (`S` lines, and `X` lines of
    /// the mission records) and forgets them, so a long run's recorder process holds no more
    /// than the steps since the last call. [`Metrics::finish_exact`] writes the rest.
    ///
    /// The exact text form hands the metrics from the recorder process to the launcher: one
    /// line per sample (`S`), mission record (`X`), membership change (`M`) and mode transition
    /// (`T`), every `f64` as the 16 hex digits of its IEEE-754 bits (`-` for an absent value),
    /// so [`Metrics::read_exact`] restores the very same bits. Lines of one kind keep their
    /// order; kinds may interleave.
    ///
    /// # Errors
    /// The writer's.
    pub fn drain_exact(&mut self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let f = |v: f64| format!("{:016x}", v.to_bits());
        let o = |v: Option<f64>| v.map_or("-".to_string(), f);
        if let Some(last) = self.samples.last() {
            self.last_main_mode = Some(last.main_mode);
        }
        for s in self.samples.drain(..) {
            writeln!(
                w,
                "S {} {} {} {} {} {} {} {} {} {} {}",
                f(s.t_s),
                f(s.euler123_lvlh_deg[0]),
                f(s.euler123_lvlh_deg[1]),
                f(s.euler123_lvlh_deg[2]),
                o(s.pointing_error_deg),
                o(s.estimation_error_deg),
                f(s.rate_deg_s),
                f(s.epsilon),
                s.main_mode,
                s.sensors_valid,
                s.eclipse
            )?;
        }
        for x in self.mission.drain(..) {
            let s = x.sub_states.map(|v| v.to_string()).join(" ");
            writeln!(
                w,
                "X {} {s} {} {} {}",
                x.flags,
                x.fired,
                f(x.battery_level),
                x.status
            )?;
        }
        Ok(())
    }

    /// [`Metrics::drain_exact`], then the membership changes and mode transitions.
    ///
    /// # Errors
    /// The writer's.
    pub fn finish_exact(&mut self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        self.drain_exact(w)?;
        for m in &self.membership {
            writeln!(w, "M {} {} {} {}", m.step, m.wheel_id, m.change, m.name)?;
        }
        for (step, from, to) in &self.mode_transitions {
            writeln!(w, "T {step} {from} {to}")?;
        }
        Ok(())
    }

    /// Parses the exact text form from a file or any reader, a line at a time.
    ///
    /// # Errors
    /// An unreadable or malformed line, named by its number and what was expected.
    pub fn read_exact(reader: impl std::io::BufRead) -> Result<Self, String> {
        let mut m = Metrics::default();
        for (i, line) in reader.lines().enumerate() {
            let line = line.map_err(|e| format!("metrics line {}: {e}", i + 1))?;
            m.parse_exact_line(i + 1, &line)?;
        }
        Ok(m)
    }

    /// Parses line `number` of the exact text form into `self`.
    fn parse_exact_line(&mut self, number: usize, line: &str) -> Result<(), String> {
        let m = self;
        {
            let bad = |what: &str| format!("metrics line {number}: expected {what}: {line:?}");
            let f = |t: &str| {
                u64::from_str_radix(t, 16)
                    .map(f64::from_bits)
                    .map_err(|_| bad("16 hex digits of an f64"))
            };
            let o = |t: &str| if t == "-" { Ok(None) } else { f(t).map(Some) };
            let n = |t: &str| t.parse::<u64>().map_err(|_| bad("an unsigned integer"));
            let u = |t: &str| t.parse::<u32>().map_err(|_| bad("a u32"));
            let fields: Vec<&str> = line.split(' ').collect();
            match fields.as_slice() {
                ["S", t, r, p, y, pe, ee, rate, eps, mode, valid, ecl] => {
                    m.samples.push(Sample {
                        t_s: f(t)?,
                        euler123_lvlh_deg: [f(r)?, f(p)?, f(y)?],
                        pointing_error_deg: o(pe)?,
                        estimation_error_deg: o(ee)?,
                        rate_deg_s: f(rate)?,
                        epsilon: f(eps)?,
                        main_mode: u(mode)?,
                        sensors_valid: u(valid)?,
                        eclipse: u(ecl)?,
                    });
                }
                ["M", step, id, change, name @ ..] if !name.is_empty() => {
                    m.membership.push(MembershipRecord {
                        step: n(step)?,
                        wheel_id: u(id)?,
                        change: (*change).to_string(),
                        name: name.join(" "),
                    });
                }
                ["T", step, from, to] => m.mode_transitions.push((n(step)?, u(from)?, u(to)?)),
                ["X", flags, rest @ ..] if rest.len() == 11 => {
                    let mut sub_states = [0u32; 8];
                    for (d, t) in sub_states.iter_mut().zip(rest) {
                        *d = u(t)?;
                    }
                    m.mission.push(crate::mission::MissionSample {
                        flags: u(flags)?,
                        sub_states,
                        fired: u(rest[8])?,
                        battery_level: f(rest[9])?,
                        status: u(rest[10])?,
                    });
                }
                [""] => {}
                _ => {
                    return Err(bad(
                        "`S` with 11 fields, `M` with 4, `T` with 3 or `X` with 12",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The time series as CSV.
    ///
    /// The bytes of `format!` with `{}`, `{:.6}` and `{:.6e}`, written by `adcs_numfmt`
    /// (exact integer arithmetic, several times faster; the file is written after the run).
    pub fn to_csv(&self) -> String {
        use adcs_numfmt::{write_display, write_fixed, write_sci};
        use std::fmt::Write;
        let mut out = String::with_capacity(100 * (self.samples.len() + 1));
        out.push_str(
            "t_s,roll_deg,pitch_deg,yaw_deg,pointing_error_deg,estimation_error_deg,rate_deg_s,epsilon,main_mode,sensors_valid,eclipse\n",
        );
        for s in &self.samples {
            write_display(&mut out, s.t_s);
            for v in s.euler123_lvlh_deg {
                out.push(',');
                write_fixed(&mut out, v, 6);
            }
            for v in [s.pointing_error_deg, s.estimation_error_deg] {
                out.push(',');
                if let Some(v) = v {
                    write_fixed(&mut out, v, 6);
                }
            }
            out.push(',');
            write_fixed(&mut out, s.rate_deg_s, 6);
            out.push(',');
            write_sci(&mut out, s.epsilon, 6);
            // Writing into a String cannot fail.
            let _ = writeln!(out, ",{},{},{}", s.main_mode, s.sensors_valid, s.eclipse);
        }
        out
    }
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scenario file.
    pub scenario: String,
    /// Transport used.
    pub transport: String,
    /// Seed.
    pub seed: u64,
    /// Steps run.
    pub steps: u64,
    /// Whether every scheduled step ran (false after Ctrl-C).
    pub completed: bool,
    /// Simulated time \[s\].
    pub sim_time_s: f64,
    /// Wall-clock time \[s\].
    pub wall_time_s: f64,
    /// Steps per wall-clock second.
    pub steps_per_s: f64,
    /// Membership changes with the step they took effect.
    pub membership: Vec<MembershipRecord>,
    /// Main-mode transitions `[step, from, to]`.
    pub mode_transitions: Vec<(u64, u32, u32)>,
    /// Pointing (control) error statistics.
    pub pointing_error: Option<ErrorStats>,
    /// Estimation (knowledge) error statistics.
    pub estimation_error: Option<ErrorStats>,
    /// The response to the scenario's last attitude command (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub maneuver: Option<ManeuverStats>,
    /// The mission figures of a run flown by the full mode manager (thesis ch. 11–12; absent
    /// otherwise): [`crate::mission::mission_summary`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mission: Option<crate::mission::MissionSummary>,
    /// The scenario's `[[requirements]]`, evaluated at the end of the run.
    pub requirements: Vec<crate::requirements::RequirementResult>,
    /// `pass` when the run completed and every requirement held, else `fail`.
    pub verdict: crate::requirements::Verdict,
}

impl Summary {
    /// The summary of a run of `scenario` (named `name` in messages) over `transport`, from
    /// its metrics, with the scenario's requirements evaluated
    /// ([`crate::requirements::judge`]).
    pub fn of_run(
        name: &str,
        transport: &str,
        scenario: &Scenario,
        metrics: &Metrics,
        wall_s: f64,
    ) -> Self {
        let steps = metrics.samples.len() as u64;
        let mut summary = Summary {
            scenario: name.to_string(),
            transport: transport.to_string(),
            seed: scenario.simulation.seed,
            steps,
            completed: steps == scenario.steps(),
            sim_time_s: steps as f64 * scenario.simulation.dt_s,
            wall_time_s: wall_s,
            steps_per_s: steps as f64 / wall_s.max(1e-9),
            membership: metrics.membership.clone(),
            mode_transitions: metrics.mode_transitions.clone(),
            pointing_error: metrics.stats(|s| s.pointing_error_deg),
            estimation_error: metrics.stats(|s| s.estimation_error_deg),
            maneuver: last_attitude_step(scenario)
                .and_then(|(t, from, to)| maneuver_stats(&metrics.samples, t, from, to)),
            mission: crate::mission::mission_summary(scenario, &metrics.samples, &metrics.mission),
            requirements: Vec::new(),
            verdict: crate::requirements::Verdict::Fail,
        };
        crate::requirements::judge(scenario, &mut summary);
        summary
    }
}

/// The scenario's last `attitude` event as `(t_s, previous target, new target)` (LVLH 1-2-3
/// degrees), for the manoeuvre figures of `summary.json`.
fn last_attitude_step(scenario: &Scenario) -> Option<(f64, [f64; 3], [f64; 3])> {
    let mut target = scenario.control.target_euler123_deg;
    let mut last = None;
    let mut events: Vec<_> = scenario.timeline.iter().collect();
    events.sort_by(|a, b| a.t_s().total_cmp(&b.t_s()));
    for e in events {
        if let adcs_scenario::TimelineEvent::Attitude { t_s, euler123_deg } = e {
            last = Some((*t_s, target, *euler123_deg));
            target = *euler123_deg;
        }
    }
    last
}

/// Thesis §10.2, fig. 62: "the maneuver is considered complete when the control error is less
/// than 0.25°" \[deg\].
pub const MANEUVER_SETTLED_DEG: f64 = 0.25;

/// The response to one attitude step (figs 50–55, 62).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ManeuverStats {
    /// Time of the command \[s\].
    pub command_t_s: f64,
    /// Time from the command until the pointing error falls below [`MANEUVER_SETTLED_DEG`] for
    /// good \[s\] (`None`: not settled by the end of the run).
    pub settle_time_s: Option<f64>,
    /// Per LVLH 1-2-3 angle: how far it went past the commanded value, in the direction of the
    /// step (for an axis not stepped: the largest excursion either way) \[deg\].
    pub overshoot_deg: [f64; 3],
}

/// [`ManeuverStats`] of the samples for a step from `from_deg` to `to_deg` (LVLH 1-2-3) at
/// `command_t_s`; `None` when no sample follows the command.
pub fn maneuver_stats(
    samples: &[Sample],
    command_t_s: f64,
    from_deg: [f64; 3],
    to_deg: [f64; 3],
) -> Option<ManeuverStats> {
    let after: Vec<&Sample> = samples.iter().filter(|s| s.t_s >= command_t_s).collect();
    if after.is_empty() {
        return None;
    }
    let mut overshoot_deg = [0.0_f64; 3];
    for (i, o) in overshoot_deg.iter_mut().enumerate() {
        let dir = to_deg[i] - from_deg[i];
        for s in &after {
            // Wrapped to ±180° so a step near the Euler branch cut is measured the short way.
            let e = (s.euler123_lvlh_deg[i] - to_deg[i] + 540.0).rem_euclid(360.0) - 180.0;
            let past = if dir == 0.0 {
                e.abs()
            } else {
                e * dir.signum()
            };
            *o = o.max(past);
        }
    }
    let settled_from = after.iter().rposition(|s| {
        s.pointing_error_deg
            .is_none_or(|e| e >= MANEUVER_SETTLED_DEG)
    });
    let settle_time_s = match settled_from {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].t_s - command_t_s),
        Some(_) => None,
    };
    Some(ManeuverStats {
        command_t_s,
        settle_time_s,
        overshoot_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_text_restores_every_bit() {
        let tricky = [
            0.1 + 0.2,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            f64::MAX,
            1.0 / 3.0,
            f64::NAN,
            -f64::INFINITY,
        ];
        let mut m = Metrics::default();
        for (i, v) in tricky.iter().enumerate() {
            m.samples.push(Sample {
                t_s: i as f64 * 0.5,
                euler123_lvlh_deg: [*v, -v, v * 7.0],
                pointing_error_deg: (i % 2 == 0).then_some(*v),
                estimation_error_deg: (i % 3 == 0).then_some(v * 1e-300),
                rate_deg_s: v.abs(),
                epsilon: v + 1.0,
                main_mode: i as u32,
                sensors_valid: u32::MAX - i as u32,
                eclipse: (i % 2) as u32,
            });
        }
        m.membership.push(MembershipRecord {
            step: 400,
            wheel_id: 3,
            name: "rw 3".into(),
            change: "left".into(),
        });
        m.mode_transitions.push((12, 1, 2));
        let mut text = Vec::new();
        let mut sent = Metrics {
            samples: m.samples.clone(),
            membership: m.membership.clone(),
            mode_transitions: m.mode_transitions.clone(),
            ..Metrics::default()
        };
        // In two parts, as the recorder process streams it.
        let rest = sent.samples.split_off(2);
        sent.drain_exact(&mut text).unwrap();
        assert!(sent.samples.is_empty());
        sent.samples = rest;
        sent.finish_exact(&mut text).unwrap();
        let back = Metrics::read_exact(&text[..]).unwrap();
        assert_eq!(back.samples.len(), m.samples.len());
        let bits = |s: &Sample| {
            let mut v = vec![s.t_s.to_bits(), s.rate_deg_s.to_bits(), s.epsilon.to_bits()];
            v.extend(s.euler123_lvlh_deg.map(f64::to_bits));
            v.push(s.pointing_error_deg.map_or(1, f64::to_bits));
            v.push(s.estimation_error_deg.map_or(1, f64::to_bits));
            (v, s.main_mode, s.sensors_valid, s.eclipse)
        };
        for (a, b) in m.samples.iter().zip(&back.samples) {
            assert_eq!(bits(a), bits(b));
            assert_eq!(
                a.pointing_error_deg.is_some(),
                b.pointing_error_deg.is_some()
            );
        }
        assert_eq!(back.membership, m.membership);
        assert_eq!(back.mode_transitions, m.mode_transitions);
        assert_eq!(back.to_csv(), m.to_csv());
        let err = Metrics::read_exact(&b"S 1 2"[..]).unwrap_err();
        assert!(err.contains("metrics line 1"), "{err}");
    }
}
