//! The checks of a scenario that go beyond its types (issue 17, defects 7 and 8), run by
//! [`crate::Scenario::parse`] and so by both `adcs scenario check` and `adcs run`: check ok ⇒
//! the run starts and is not refused later for its input.
//!
//! Each check names the field and what was expected. Sizes get bounds so that a typo cannot
//! ask for a run that never ends ([`MAX_STEPS`], [`MAX_ROTOR_SUBSTEPS`], [`MAX_WHEELS`],
//! [`MAX_TIMELINE_EVENTS`]).

use crate::{OrbitSpec, Scenario, ScenarioError, TimelineEvent};
use adcs_environment::parse_utc;
use adcs_environment::time::{Duration, decimal_year};
use std::collections::BTreeMap;

/// Most bus steps of one run (10⁸: 3.2 years at 1 s).
pub const MAX_STEPS: f64 = 1e8;
/// Most rotor sub-steps per bus step.
pub const MAX_ROTOR_SUBSTEPS: u32 = 10_000;
/// Most wheels (initial and added).
pub const MAX_WHEELS: usize = 64;
/// Most timeline events.
pub const MAX_TIMELINE_EVENTS: usize = 100_000;
/// Lowest perigee altitude accepted \[km\]: below it the atmosphere ends the orbit within
/// hours and the density model leaves its range.
pub const MIN_PERIGEE_ALTITUDE_KM: f64 = 100.0;
/// Largest orbit altitude accepted \[km\] (beyond geostationary the models do not apply).
pub const MAX_ALTITUDE_KM: f64 = 50_000.0;
/// Largest Euler angle accepted \[deg\].
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Smallest principal moment of inertia accepted \[kg m²\].
pub const MIN_INERTIA_KG_M2: f64 = 1e-9;
/// Largest principal moment of inertia accepted \[kg m²\].
pub const MAX_INERTIA_KG_M2: f64 = 1e9;
/// Largest initial body rate accepted \[deg/s\].
pub const MAX_RATE_DEG_S: f64 = 3600.0;
/// Largest PD natural frequency accepted \[rad/s\] (the thesis flies 0.1 and 0.01).
pub const MAX_OMEGA_N_RAD_S: f64 = 10.0;
/// Largest PD damping ratio accepted (the thesis flies 1.5 and 3).
pub const MAX_ZETA: f64 = 100.0;

/// Equatorial radius \[km\] (WGS-84), for the perigee check.
const EARTH_RADIUS_KM: f64 = 6378.137;

fn bad(file: &str, field: &str, message: String) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.into(),
        field: field.into(),
        message,
    }
}

/// A finite number within `[lo, hi]`.
fn within(
    file: &str,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(bad(
            file,
            field,
            format!("is {v}; expected a finite value in [{lo}, {hi}]{unit}"),
        ))
    }
}

/// A physically possible inertia matrix: finite, symmetric, positive definite with principal
/// moments in range, and the triangle inequality between them (Jᵢ + Jⱼ ≥ Jₖ: a rigid body's
/// moments satisfy it, thesis eq. 2's J being a sum of m·(r² − rᵢ²) terms).
pub fn check_inertia(file: &str, field: &str, rows: &[[f64; 3]; 3]) -> Result<(), ScenarioError> {
    if rows.iter().flatten().any(|x| !x.is_finite()) {
        return Err(bad(file, field, "expected finite entries".into()));
    }
    let scale = rows.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, row) in rows.iter().enumerate() {
        for (j, other) in rows.iter().enumerate().take(i) {
            if (row[j] - other[i]).abs() > 1e-9 * scale {
                return Err(bad(
                    file,
                    field,
                    format!(
                        "is not symmetric (row {i} column {j}: {} vs {}); expected J = Jᵀ",
                        rows[i][j], rows[j][i]
                    ),
                ));
            }
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| rows[i][j]);
    let mut moments: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    moments.sort_by(f64::total_cmp);
    if moments[0] < MIN_INERTIA_KG_M2 || moments[2] > MAX_INERTIA_KG_M2 {
        return Err(bad(
            file,
            field,
            format!(
                "has principal moments {moments:?} kg m²; expected each in \
                 [{MIN_INERTIA_KG_M2}, {MAX_INERTIA_KG_M2}] kg m²"
            ),
        ));
    }
    if moments[0] + moments[1] < moments[2] * (1.0 - 1e-9) {
        return Err(bad(
            file,
            field,
            format!(
                "has principal moments {moments:?} kg m², which break the triangle inequality \
                 (J1 + J2 >= J3 holds for every rigid body)"
            ),
        ));
    }
    Ok(())
}

/// The checks of the module documentation.
///
/// # Errors
/// The first value out of its range, naming the field and the range.
pub fn check(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let sim = &s.simulation;
    let steps = sim.duration_s / sim.dt_s;
    if steps.is_nan() || steps > MAX_STEPS {
        return Err(bad(
            file,
            "simulation.duration_s",
            format!(
                "is {} s, {steps:.3e} steps of {} s; expected at most {MAX_STEPS:e} steps",
                sim.duration_s, sim.dt_s
            ),
        ));
    }
    if sim.rotor_substeps > MAX_ROTOR_SUBSTEPS {
        return Err(bad(
            file,
            "simulation.rotor_substeps",
            format!(
                "is {}; expected 1 to {MAX_ROTOR_SUBSTEPS}",
                sim.rotor_substeps
            ),
        ));
    }
    check_orbit(s, file)?;
    let sc = &s.spacecraft;
    check_inertia(
        file,
        "spacecraft.inertia_stowed_kg_m2",
        &sc.inertia_stowed_kg_m2,
    )?;
    check_inertia(
        file,
        "spacecraft.inertia_deployed_kg_m2",
        &sc.inertia_deployed_kg_m2,
    )?;
    check_knowledge(s, file)?;
    for (i, w) in sc.initial_rate_deg_s.iter().enumerate() {
        within(
            file,
            &format!("spacecraft.initial_rate_deg_s[{i}]"),
            *w,
            -MAX_RATE_DEG_S,
            MAX_RATE_DEG_S,
            " deg/s",
        )?;
    }
    if let Some(angles) = sc.initial_attitude_lvlh_euler123_deg {
        for (i, a) in angles.iter().enumerate() {
            within(
                file,
                &format!("spacecraft.initial_attitude_lvlh_euler123_deg[{i}]"),
                *a,
                -MAX_ANGLE_DEG,
                MAX_ANGLE_DEG,
                " deg",
            )?;
        }
    }
    within(
        file,
        "environment.albedo_reflectance",
        s.environment.albedo_reflectance,
        0.0,
        1.0,
        " (a reflectance)",
    )?;
    let up = s.environment.update_period_s;
    if !(up.is_finite() && up >= 0.0) {
        return Err(bad(
            file,
            "environment.update_period_s",
            format!("is {up}; expected a finite period >= 0 s"),
        ));
    }
    check_gains(file, "control", s.control.omega_n_rad_s, s.control.zeta)?;
    for (i, a) in s.control.target_euler123_deg.iter().enumerate() {
        within(
            file,
            &format!("control.target_euler123_deg[{i}]"),
            *a,
            -MAX_ANGLE_DEG,
            MAX_ANGLE_DEG,
            " deg",
        )?;
    }
    check_magnetic_validity(s, file)?;
    check_sar_passes(s, file)?;
    check_wheels(s, file)?;
    check_timeline(s, file)?;
    Ok(())
}

fn check_orbit(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    match &s.orbit {
        OrbitSpec::SunSynchronous {
            altitude_km,
            ltan_h,
            start_latitude_deg,
            eccentricity,
            ..
        } => {
            within(file, "orbit.eccentricity", *eccentricity, 0.0, 0.9, "")?;
            let perigee = (EARTH_RADIUS_KM + altitude_km) * (1.0 - eccentricity) - EARTH_RADIUS_KM;
            if !(altitude_km.is_finite()
                && *altitude_km <= MAX_ALTITUDE_KM
                && perigee >= MIN_PERIGEE_ALTITUDE_KM)
            {
                return Err(bad(
                    file,
                    "orbit.altitude_km",
                    format!(
                        "is {altitude_km} km (perigee {perigee:.1} km); expected an orbit with \
                         its perigee at least {MIN_PERIGEE_ALTITUDE_KM} km up and an altitude \
                         of at most {MAX_ALTITUDE_KM} km"
                    ),
                ));
            }
            within(file, "orbit.ltan_h", *ltan_h, 0.0, 24.0, " h")?;
            within(
                file,
                "orbit.start_latitude_deg",
                *start_latitude_deg,
                -90.0,
                90.0,
                " deg",
            )?;
        }
        OrbitSpec::Elements {
            a_km,
            e,
            i_deg,
            raan_deg,
            argp_deg,
            m0_deg,
        } => {
            within(file, "orbit.e", *e, 0.0, 0.9, "")?;
            let perigee = a_km * (1.0 - e) - EARTH_RADIUS_KM;
            if !(a_km.is_finite()
                && *a_km <= EARTH_RADIUS_KM + MAX_ALTITUDE_KM
                && perigee >= MIN_PERIGEE_ALTITUDE_KM)
            {
                return Err(bad(
                    file,
                    "orbit.a_km",
                    format!(
                        "is {a_km} km (perigee altitude {perigee:.1} km); expected a perigee at \
                         least {MIN_PERIGEE_ALTITUDE_KM} km above the {EARTH_RADIUS_KM} km \
                         equatorial radius"
                    ),
                ));
            }
            within(file, "orbit.i_deg", *i_deg, 0.0, 180.0, " deg")?;
            for (key, v) in [
                ("raan_deg", raan_deg),
                ("argp_deg", argp_deg),
                ("m0_deg", m0_deg),
            ] {
                within(
                    file,
                    &format!("orbit.{key}"),
                    *v,
                    -MAX_ANGLE_DEG,
                    MAX_ANGLE_DEG,
                    " deg",
                )?;
            }
        }
    }
    Ok(())
}

/// The magnetic model must be valid at the end of the run too (the plant checks the start).
fn check_magnetic_validity(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let Ok(start) = parse_utc(&s.simulation.start_utc) else {
        return Ok(()); // named by the caller's check of start_utc
    };
    let end = start + Duration::from_seconds(s.simulation.duration_s);
    for (at, epoch) in [("start", start), ("end", end)] {
        let year = decimal_year(&epoch);
        if let Err(e) = adcs_geomag::Model::from_kind(s.environment.magnetic_model, year) {
            return Err(bad(
                file,
                "environment.magnetic_model",
                format!(
                    "{e} at the {at} of the run ({year:.3}, simulation.start_utc + \
                     duration_s); expected a model valid over the whole run"
                ),
            ));
        }
    }
    Ok(())
}

/// PD gains (eq. 152–153) `omega_n_rad_s` and `zeta` under `prefix`: finite, > 0 and at most
/// [`MAX_OMEGA_N_RAD_S`] and [`MAX_ZETA`] (a huge gain overflows the commanded torque to NaN at
/// step 0).
pub fn check_gains(
    file: &str,
    prefix: &str,
    omega_n_rad_s: f64,
    zeta: f64,
) -> Result<(), ScenarioError> {
    for (key, v, hi, unit) in [
        ("omega_n_rad_s", omega_n_rad_s, MAX_OMEGA_N_RAD_S, " rad/s"),
        ("zeta", zeta, MAX_ZETA, ""),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= hi) {
            return Err(bad(
                file,
                &format!("{prefix}.{key}"),
                format!("is {v}; expected a finite value > 0 and at most {hi}{unit}"),
            ));
        }
    }
    Ok(())
}

/// Every SAR pass of `[modes]` lies within the run (a pass before the start or after the end is
/// never flown: a typo in its date, or a run cut shorter than its mission), in time order.
fn check_sar_passes(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let Some(modes) = &s.modes else {
        return Ok(());
    };
    let Ok(start) = parse_utc(&s.simulation.start_utc) else {
        return Ok(()); // named by the caller's check of start_utc
    };
    let end_s = s.simulation.duration_s;
    let mut previous: Option<f64> = None;
    for (i, pass) in modes.sar.iter().enumerate() {
        let field = format!("modes.sar[{i}].utc");
        let Ok(at) = parse_utc(&pass.utc) else {
            return Ok(()); // named by the mode machines' own check, which ran before
        };
        let t = (at - start).to_seconds();
        if !(0.0..=end_s).contains(&t) {
            let when = if t < 0.0 {
                format!("{:.0} s before the start", -t)
            } else {
                format!(
                    "{:.0} s after the start, {:.0} s past the end",
                    t,
                    t - end_s
                )
            };
            return Err(bad(
                file,
                &field,
                format!(
                    "is {}, {when} of the run (simulation.start_utc {}, duration_s {end_s}); \
                     expected a pass within the run: remove it, or move the run to cover it",
                    pass.utc, s.simulation.start_utc
                ),
            ));
        }
        if let Some(p) = previous
            && t < p
        {
            return Err(bad(
                file,
                &field,
                format!(
                    "is {}, before the previous pass; expected the passes in time order",
                    pass.utc
                ),
            ));
        }
        previous = Some(t);
    }
    Ok(())
}

/// `[knowledge]`: physical inertia estimates, believed axes of wheels the scenario has (each
/// once), finite and non-zero.
fn check_knowledge(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let k = &s.knowledge;
    if let Some(j) = &k.inertia_stowed_kg_m2 {
        check_inertia(file, "knowledge.inertia_stowed_kg_m2", j)?;
    }
    if let Some(j) = &k.inertia_deployed_kg_m2 {
        check_inertia(file, "knowledge.inertia_deployed_kg_m2", j)?;
    }
    for (i, b) in k.wheels.iter().enumerate() {
        let field = format!("knowledge.wheels[{i}]");
        if crate::nodes::wheel_spec(s, &b.name).is_none() {
            return Err(bad(
                file,
                &format!("{field}.name"),
                format!(
                    "is {:?}; expected a wheel of devices.wheels or of an add_wheel event",
                    b.name
                ),
            ));
        }
        if k.wheels[..i].iter().any(|o| o.name == b.name) {
            return Err(bad(
                file,
                &format!("{field}.name"),
                format!("is {:?} again; expected each wheel once", b.name),
            ));
        }
        for (c, a) in b.axis.iter().enumerate() {
            within(file, &format!("{field}.axis[{c}]"), *a, -1e6, 1e6, "")?;
        }
        if nalgebra::Vector3::from(b.axis).norm() < 1e-9 {
            return Err(bad(
                file,
                &format!("{field}.axis"),
                "is zero; expected a direction".into(),
            ));
        }
    }
    Ok(())
}

fn check_wheels(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let added = s
        .timeline
        .iter()
        .filter(|e| matches!(e, TimelineEvent::AddWheel { .. }))
        .count();
    if s.devices.wheels.len() + added > MAX_WHEELS {
        return Err(bad(
            file,
            "devices.wheels",
            format!(
                "{} wheels (with those the timeline adds); expected at most {MAX_WHEELS}",
                s.devices.wheels.len() + added
            ),
        ));
    }
    let mut all: Vec<(String, &crate::WheelSpec)> = s
        .devices
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| (format!("devices.wheels[{i}]"), w))
        .collect();
    for (i, e) in s.timeline.iter().enumerate() {
        if let TimelineEvent::AddWheel { wheel, .. } = e {
            all.push((format!("timeline[{i}].wheel"), wheel));
        }
    }
    for (field, w) in all {
        // The name is a topic and process label: printable, no separators.
        if w.name.is_empty()
            || w.name.len() > 32
            || !w
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(
                file,
                &format!("{field}.name"),
                format!(
                    "is {:?}; expected 1 to 32 characters among A-Z a-z 0-9 _ -",
                    w.name
                ),
            ));
        }
        for (i, a) in w.axis.iter().enumerate() {
            within(file, &format!("{field}.axis[{i}]"), *a, -1e6, 1e6, "")?;
        }
        within(
            file,
            &format!("{field}.initial_speed_rpm"),
            w.initial_speed_rpm,
            -1e6,
            1e6,
            " rpm",
        )?;
    }
    Ok(())
}

/// The timeline's consistency: a wheel is added before it is used, removed once, recovered
/// only after a failure.
fn check_timeline(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    if s.timeline.len() > MAX_TIMELINE_EVENTS {
        return Err(bad(
            file,
            "timeline",
            format!(
                "{} events; expected at most {MAX_TIMELINE_EVENTS}",
                s.timeline.len()
            ),
        ));
    }
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Working,
        Failed,
        Removed,
    }
    let mut wheels: BTreeMap<&str, State> = s
        .devices
        .wheels
        .iter()
        .map(|w| (w.name.as_str(), State::Working))
        .collect();
    let mut failed_devices: Vec<String> = Vec::new();
    for (i, e) in s.timeline.iter().enumerate() {
        let field = format!("timeline[{i}]");
        let state = |name: &str| wheels.get(name).copied();
        match e {
            TimelineEvent::AddWheel { wheel, .. } => {
                wheels.insert(wheel.name.as_str(), State::Working);
            }
            TimelineEvent::FailWheel { wheel, .. } => match state(wheel) {
                // A failed wheel may fail again in another mode (unpowered, then stuck).
                Some(State::Working | State::Failed) => {
                    wheels.insert(wheel.as_str(), State::Failed);
                }
                other => return Err(wheel_state_error(file, &field, wheel, "fail", other)),
            },
            TimelineEvent::RecoverWheel { wheel, .. } => match state(wheel) {
                Some(State::Failed) => {
                    wheels.insert(wheel.as_str(), State::Working);
                }
                other => return Err(wheel_state_error(file, &field, wheel, "recover", other)),
            },
            TimelineEvent::RemoveWheel { wheel, .. } => match state(wheel) {
                Some(State::Working | State::Failed) => {
                    wheels.insert(wheel.as_str(), State::Removed);
                }
                other => return Err(wheel_state_error(file, &field, wheel, "remove", other)),
            },
            TimelineEvent::FailDevice { device, .. } => {
                failed_devices.push(format!("{device:?}"));
            }
            TimelineEvent::RecoverDevice { device, .. } => {
                let name = format!("{device:?}");
                match failed_devices.iter().position(|d| *d == name) {
                    Some(k) => {
                        failed_devices.remove(k);
                    }
                    None => {
                        return Err(bad(
                            file,
                            &format!("{field}.device"),
                            format!(
                                "recovers {name}, which has not failed before; expected a \
                                 fail_device event for it earlier in the timeline"
                            ),
                        ));
                    }
                }
            }
            TimelineEvent::Gains {
                omega_n_rad_s,
                zeta,
                ..
            } => check_gains(file, &field, *omega_n_rad_s, *zeta)?,
            TimelineEvent::Attitude { euler123_deg, .. } => {
                for (k, a) in euler123_deg.iter().enumerate() {
                    within(
                        file,
                        &format!("{field}.euler123_deg[{k}]"),
                        *a,
                        -MAX_ANGLE_DEG,
                        MAX_ANGLE_DEG,
                        " deg",
                    )?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn wheel_state_error(
    file: &str,
    field: &str,
    wheel: &str,
    verb: &str,
    state: Option<impl Sized + PartialEq + Copy>,
) -> ScenarioError {
    let why = match state {
        None => "is not on board at that time (added later, or never)".to_string(),
        Some(_) => match verb {
            "recover" => "has not failed (recover only after a fail_wheel)".to_string(),
            _ => "was removed earlier".to_string(),
        },
    };
    bad(
        file,
        &format!("{field}.wheel"),
        format!("cannot {verb} `{wheel}`: it {why}"),
    )
}
