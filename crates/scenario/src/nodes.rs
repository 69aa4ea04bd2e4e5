//! The configuration of each node of the decentralized architecture, derived from a scenario once:
//! what the flight-software nodes of `adcs-fsw` are built from (by the in-process engine, the node
//! processes and replay alike), the wheels a scenario mentions and when each is on the bus.
//!
//! The flight software is configured from what it believes ([`Scenario::knowledge`]), the plant
//! from the truth.
//!
//! # Limitations
//! - A wheel name is added or removed at most once per run ([`wheel_node_span`] uses the first
//!   `add_wheel` and the first `remove_wheel` of a name).

use crate::{Navigation, Scenario, TimelineEvent, WheelSpec};
use adcs_fsw::ads::{GainsConfig, Navigation as FswNavigation, TargetConfig};
use adcs_fsw::mtq::DetumbleConfig;
pub use adcs_fsw::wheel::WheelNodeConfig;
use adcs_fsw::{AdsConfig, MainMode, ModesConfig, MtqConfig, WheelConfig};
use adcs_messages::encode_name;
use nalgebra::Vector3;

/// The ads configuration of a scenario: start epoch, navigation, estimator, the inertia estimate
/// of the initial (stowed or deployed) configuration, LVLH target and PD gains.
pub fn ads_config(scenario: &Scenario) -> AdsConfig {
    // What the flight software believes ([knowledge]), not the plant's truth.
    let inertia = scenario.believed_inertia_kg_m2(scenario.spacecraft.deployed);
    let [roll, pitch, yaw] = scenario.control.target_euler123_deg.map(f64::to_radians);
    AdsConfig {
        start_epoch_utc: scenario.simulation.start_utc.clone(),
        navigation: match scenario.control.navigation {
            Navigation::Mekf => FswNavigation::Mekf,
            Navigation::Perfect => FswNavigation::Perfect,
        },
        estimator: adcs_fsw::ads::EstimatorConfig {
            magnetic_model: scenario.environment.magnetic_model,
            albedo_reflectance: scenario.environment.albedo_reflectance,
            ..Default::default()
        },
        inertia_estimate_kg_m2: inertia,
        target: match scenario.control.target_q_bi {
            Some(q_bi) => TargetConfig::Inertial { q_bi },
            None => TargetConfig::Lvlh {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            },
        },
        gains: GainsConfig::Explicit {
            omega_n_rad_s: scenario.control.omega_n_rad_s,
            zeta: scenario.control.zeta,
        },
        regulation_on: true,
        max_epsilon_for_regulation: None,
    }
}

/// The mode manager's configuration: the run starts in pointing mode.
pub fn modes_config() -> ModesConfig {
    ModesConfig {
        initial_mode: MainMode::Pointing,
        ..ModesConfig::default()
    }
}

/// The magnetorquer node's configuration: the detumbling law and gain of `[control.detumble]`,
/// the desaturation of `[control.desaturation]`, the duty cycle of `[control.duty_cycle]` and the
/// coil limits of `[devices.magnetorquers]` (defaults: B-dot, k = 8.3765e-3 N m s, desaturation
/// on with the gain of eq. 174, the 2 s / 2 s / 1 s cycle of thesis §10.3, the Infante coils
/// 0.52, 0.52, 1.0 A·m²).
pub fn mtq_config(scenario: &Scenario) -> MtqConfig {
    let d = &scenario.control.detumble;
    MtqConfig {
        detumble: DetumbleConfig {
            law: d.law,
            k_nms: d.k_nms,
            rate_factor: d.rate_factor,
            epsilon: d.epsilon,
            omega_max_rad_s: d.omega_max_deg_s.to_radians(),
            rate_input: d.rate_input,
        },
        desaturation: scenario.control.desaturation,
        max_dipole_am2: scenario.devices.magnetorquers.max_dipole_am2,
        duty_cycle: scenario.control.duty_cycle,
    }
}

/// The wheel node's configuration of one wheel: its own axis and limits only (docs/design-notes.md §4).
pub fn wheel_config(spec: &WheelSpec, scenario: &Scenario) -> WheelConfig {
    let hw = Scenario::wheel_hardware(spec);
    WheelConfig {
        id: spec.id,
        name: spec.name.clone(),
        axis_b: scenario.believed_wheel_axis(spec).into_inner().into(),
        spin_inertia_kg_m2: hw.params.rotor_inertia_kg_m2,
        max_torque_nm: hw.params.current_limit_a * hw.params.torque_constant_nm_per_a,
        max_momentum_nms: hw.params.max_momentum_nms(),
        distribution: spec.distribution,
        // What a central allocator designed for the scenario's initial wheels would know (used
        // by the `pseudo_inverse` law only).
        design_assembly: {
            let mut list: Vec<(u32, [f64; 3])> = scenario
                .devices
                .wheels
                .iter()
                .map(|w| (w.id, scenario.believed_wheel_axis(w).into_inner().into()))
                .collect();
            list.sort_by_key(|(id, _)| *id);
            list
        },
        momentum_management: adcs_fsw::wheel::MomentumManagementConfig {
            enabled: scenario.control.momentum_management,
            ..Default::default()
        },
        blind_max_rate_rad_s: adcs_fsw::wheel::BLIND_MAX_RATE_RAD_S,
    }
}

/// Every wheel the scenario mentions (initial ones, then added ones in timeline order).
fn all_wheel_specs(scenario: &Scenario) -> impl Iterator<Item = &WheelSpec> {
    scenario
        .devices
        .wheels
        .iter()
        .chain(scenario.timeline.iter().filter_map(|e| match e {
            TimelineEvent::AddWheel { wheel, .. } => Some(wheel),
            _ => None,
        }))
}

/// The spec of the wheel named `name` (initial or added by the timeline).
pub fn wheel_spec<'a>(scenario: &'a Scenario, name: &str) -> Option<&'a WheelSpec> {
    all_wheel_specs(scenario).find(|w| w.name == name)
}

/// The spec of the wheel with id `id` (initial or added by the timeline).
pub fn wheel_spec_by_id(scenario: &Scenario, id: u32) -> Option<&WheelSpec> {
    all_wheel_specs(scenario).find(|w| w.id == id)
}

/// Relative tolerance of the announced hardware against the table 7 wheel: the figures are the
/// same `f64` computations on both sides, so only a different wheel fails it.
const ANNOUNCE_REL_TOL: f64 = 1e-9;

/// The spec of a wheel added live (`adcs wheel add`): the table 7 wheel (default parameters), at
/// rest, on `axis` (normalised).
///
/// # Errors
/// A name that does not fit the bus encoding, or an axis that is not finite and non-zero.
pub fn live_wheel_spec(name: &str, id: u32, axis: [f64; 3]) -> Result<WheelSpec, String> {
    // It names the wheel's node process and its log lines: printable, not blank.
    if name.trim().is_empty() || name.chars().any(char::is_control) {
        return Err(format!(
            "wheel name {name:?}: expected a non-blank name without control characters"
        ));
    }
    encode_name(name).map_err(|e| format!("wheel name {name:?}: {e}"))?;
    let v = Vector3::from(axis);
    // The norm must be finite too: 1e308 components overflow it and normalise to a zero axis.
    if !(v.iter().all(|c| c.is_finite()) && v.norm().is_finite() && v.norm() > 0.0) {
        return Err(format!(
            "wheel axis {axis:?}: expected a finite, non-zero vector"
        ));
    }
    let u = v.normalize();
    Ok(WheelSpec {
        name: name.to_string(),
        id,
        axis: [u.x, u.y, u.z],
        initial_speed_rpm: 0.0,
        params: None,
        distribution: Default::default(),
    })
}

/// The `WheelAnnounce` of a joining (`Join`) or leaving (`Leave`) wheel: its hardware as its node
/// knows it ([`wheel_config`]). `requested_step` 0 means "the next step boundary".
pub fn wheel_announce(
    spec: &WheelSpec,
    scenario: &Scenario,
    action: adcs_messages::AnnounceAction,
) -> adcs_messages::WheelAnnounce {
    adcs_fsw::wheel::config_announce(&wheel_config(spec, scenario), action)
}

/// The spec of a wheel from its `Join` announcement (the inverse of [`wheel_announce`] for a
/// [`live_wheel_spec`]).
///
/// # Errors
/// An invalid announcement or name, or hardware other than the table 7 wheel (the announcement
/// does not carry a full motor model: only the table 7 wheel can be hot-plugged).
pub fn spec_from_announce(
    a: &adcs_messages::WheelAnnounce,
    scenario: &Scenario,
) -> Result<WheelSpec, String> {
    if a.valid & adcs_messages::WheelAnnounce::VALID_ANNOUNCE == 0 {
        return Err("announcement without VALID_ANNOUNCE".into());
    }
    let name = a.name_str().map_err(|e| format!("announced name: {e}"))?;
    let spec = live_wheel_spec(name, a.wheel_id, a.axis_b)?;
    let expected = wheel_config(&spec, scenario);
    let close = |x: f64, y: f64| (x - y).abs() <= ANNOUNCE_REL_TOL * y.abs().max(f64::MIN_POSITIVE);
    if !(close(a.spin_inertia_kg_m2, expected.spin_inertia_kg_m2)
        && close(a.max_torque_nm, expected.max_torque_nm)
        && close(a.max_momentum_nms, expected.max_momentum_nms))
    {
        return Err(format!(
            "wheel {name:?}: announced J = {} kg·m², τmax = {} N·m, hmax = {} N·m·s; only the \
             table 7 wheel (J = {} kg·m², τmax = {} N·m, hmax = {} N·m·s) can be hot-plugged",
            a.spin_inertia_kg_m2,
            a.max_torque_nm,
            a.max_momentum_nms,
            expected.spin_inertia_kg_m2,
            expected.max_torque_nm,
            expected.max_momentum_nms
        ));
    }
    Ok(spec)
}

/// The steps during which a wheel's node is on the bus: `start_step..end_step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelSpan {
    /// First step the node computes (0, or the step of its `add_wheel`).
    pub start_step: u64,
    /// First step it no longer computes (its `remove_wheel`, else the scenario's step count).
    pub end_step: u64,
}

/// When the node of wheel `name` is on the bus (`None`: the scenario has no such wheel).
pub fn wheel_node_span(scenario: &Scenario, name: &str) -> Option<WheelSpan> {
    let initial = scenario.devices.wheels.iter().any(|w| w.name == name);
    let added = scenario.timeline.iter().find_map(|e| match e {
        TimelineEvent::AddWheel { t_s, wheel } if wheel.name == name => Some(*t_s),
        _ => None,
    });
    let start_step = if initial {
        0
    } else {
        scenario.event_step(added?)
    };
    let end_step = scenario
        .timeline
        .iter()
        .find_map(|e| match e {
            TimelineEvent::RemoveWheel { t_s, wheel } if wheel == name => {
                Some(scenario.event_step(*t_s))
            }
            _ => None,
        })
        .unwrap_or(scenario.steps())
        .min(scenario.steps());
    Some(WheelSpan {
        start_step,
        end_step: end_step.max(start_step),
    })
}

/// What the process of wheel `spec` is given (`adcs-wheel --config`): its node configuration,
/// its steps on the bus ([`wheel_node_span`]; `live`: a hot-plugged wheel, which joins when the
/// plant takes it) and the run's deployment.
pub fn wheel_node_config(spec: &WheelSpec, scenario: &Scenario, live: bool) -> WheelNodeConfig {
    let span = wheel_node_span(scenario, &spec.name);
    WheelNodeConfig {
        wheel: wheel_config(spec, scenario),
        start_step: if live {
            None
        } else {
            Some(span.map_or(0, |s| s.start_step))
        },
        end_step: if live {
            scenario.steps()
        } else {
            span.map_or(scenario.steps(), |s| s.end_step)
        },
        run_steps: scenario.steps(),
        deployment: scenario.deployment(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SWAP: &str = include_str!("../../../scenarios/wheel_swap.toml");

    #[test]
    fn wheel_spans_follow_the_timeline_at_step_boundaries() {
        let s = Scenario::parse("wheel_swap.toml", SWAP).unwrap();
        // remove_wheel rw3 at 400 s, add_wheel rw5 at 800 s, dt 1 s, 2400 steps.
        assert_eq!(
            wheel_node_span(&s, "rw3"),
            Some(WheelSpan {
                start_step: 0,
                end_step: 400
            })
        );
        assert_eq!(
            wheel_node_span(&s, "rw5"),
            Some(WheelSpan {
                start_step: 800,
                end_step: 2400
            })
        );
        // A failed wheel's node stays on the bus.
        assert_eq!(wheel_node_span(&s, "rw1").map(|w| w.end_step), Some(2400));
        assert_eq!(wheel_node_span(&s, "rw9"), None);
        assert_eq!(
            wheel_spec_by_id(&s, 5).map(|w| w.name.as_str()),
            Some("rw5")
        );
    }

    /// `[control.duty_cycle]` and `[control.desaturation]` reach the magnetorquer node (the one
    /// home of its windows and desaturation: the scenario), absent they are the thesis'; a bad
    /// window is refused when the scenario is parsed, naming the section and the field.
    #[test]
    fn the_magnetorquer_cycle_and_desaturation_come_from_the_scenario() {
        let plain = Scenario::parse("roll30", crate::ROLL30_SCENARIO).unwrap();
        let c = mtq_config(&plain);
        assert_eq!(
            (
                c.duty_cycle.magnetometer_s,
                c.duty_cycle.torquer_s,
                c.duty_cycle.dither_s
            ),
            (2.0, 2.0, 1.0)
        );
        assert_eq!(c.desaturation, adcs_fsw::mtq::DesaturationConfig::default());
        let text = format!(
            "{}\n[control.duty_cycle]\nmagnetometer_s = 3.0\ndither_s = 0.5\n\
             [control.desaturation]\ngain_per_s = 1e-4\nenabled = false\n",
            crate::ROLL30_SCENARIO
        );
        let s = Scenario::parse("roll30+", &text).unwrap();
        let c = mtq_config(&s);
        assert_eq!(
            (
                c.duty_cycle.magnetometer_s,
                c.duty_cycle.torquer_s,
                c.duty_cycle.dither_s
            ),
            (3.0, 2.0, 0.5)
        );
        assert_eq!(c.desaturation.gain_per_s, Some(1e-4));
        assert!(!c.desaturation.enabled);
        let bad = format!(
            "{}\n[control.duty_cycle]\ntorquer_s = -1.0\n",
            crate::ROLL30_SCENARIO
        );
        let e = Scenario::parse("bad.toml", &bad).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains("duty_cycle.torquer_s"),
            "{e}"
        );
    }
}
