//! Dispersions: sampling the varied parameters of one run and writing them into a parsed
//! [`Scenario`] through typed paths (never by editing TOML text).
//!
//! # Targets
//! | path | components | meaning |
//! |---|---|---|
//! | `spacecraft.initial_rate_deg_s` (or `…[i]`) | 3 (1) | initial body rate \[deg/s\] |
//! | `spacecraft.initial_attitude_lvlh_euler123_deg` (or `…[i]`) | 3 (1) | initial attitude in LVLH \[deg\]; the scenario must give it |
//! | `spacecraft.initial_attitude_rotation_deg` | 3 | small rotation vector δθ \[deg\], body axes, applied to `initial_attitude_q_bi` as `q_new = δq(δθ) ⊗ q` (thesis product, eq. 7) |
//! | `spacecraft.inertia_deployed_kg_m2[i][j]`, `…_stowed_…` | 1 | one inertia element \[kg m²\]; off-diagonal elements stay symmetric |
//! | `spacecraft.inertia_deployed_kg_m2.diagonal`, `…_stowed_…` | 3 | principal moments \[kg m²\] |
//! | `spacecraft.com_offset_m` (or `…[i]`) | 3 (1) | centre-of-mass offset from the box centre \[m\] |
//! | `devices.wheels[NAME].axis_misalignment_deg` | 3 | small rotation \[deg\] of the wheel's spin axis (body axes) |
//! | `devices.wheels[NAME].initial_speed_rpm` | 1 | initial rotor speed \[rpm\] |
//! | `devices.sensors.SENSOR.FIELD` (or `…[i]`) | 1 | any numeric parameter of a fitted sensor (`gyro_precise.arw_rad_per_sqrt_s`, `star_tracker.systematic_sigma_rad[0]`, `mag_outer.bias_sigma_t`, …) |
//! | `control.omega_n_rad_s`, `control.zeta` | 1 | PD gains |
//! | `timeline.fail_wheel[NAME]` | 1 | the wheel fails (`mode`, default `unpowered`) at the sampled time \[s\] |
//! | `timeline.remove_wheel[NAME]` | 1 | the wheel's node leaves at the sampled time \[s\]: the in-process equivalent of a killed wheel process (its rotor stays mounted and coasts) |
//! | `timeline.power_off[DEVICE]` | 1 | a device is switched off at the sampled time \[s\] |
//!
//! `NAME` may be `*`: every wheel of the scenario, each with its own samples. The inertia and
//! axis targets also take a `truth.` prefix (truth only) or have a `knowledge.` form
//! (`knowledge.inertia_deployed_kg_m2.diagonal`, `knowledge.wheels[NAME].axis_misalignment_deg`:
//! the flight software's belief only); see the last assumption below.
//!
//! # Sampling
//! Each dispersion draws from its own ChaCha8 stream keyed by (run seed, FNV-1a of its label),
//! so adding, removing or reordering dispersions never changes another's samples, and the
//! samples of run `i` depend only on the campaign seed and `i` (see [`crate::seed`]). Vector
//! targets draw their components in order from the same distribution. The scenario's own
//! `simulation.seed` (every sensor noise stream) becomes the run seed.
//!
//! # Assumptions and limitations
//! - Event times below 0 are clamped to 0; a time past the end of the run means the device
//!   survived it (no event). Events are inserted after every event at or before their time.
//! - Truth and knowledge: the plant flies `[spacecraft]` and `[devices]`, the ads and the wheel
//!   nodes are configured from `[knowledge]` where the scenario declares it, else from the same
//!   truth. So `spacecraft.inertia_…` and `devices.wheels[…].axis_misalignment_deg` move the
//!   truth and, where nothing is declared, the belief with it (as before the split);
//!   `truth.spacecraft.inertia_…` / `truth.devices.wheels[…].axis_misalignment_deg` move the
//!   truth only (the belief stays at the nominal value: an unknown error), and
//!   `knowledge.inertia_…` / `knowledge.wheels[…].axis_misalignment_deg` the belief only.
//! - A dispersed inertia must stay physical (symmetric positive definite, principal moments
//!   obeying the triangle inequality), else the run's scenario is refused.

use crate::seed::fnv1a64;
use crate::spec::{Apply, DispersionSpec, Distribution};
use adcs_scenario::Scenario;
use adcs_scenario::{FailureMode, TimelineEvent};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Where a dispersion writes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// `spacecraft.initial_rate_deg_s`, components.
    InitialRate(Vec<usize>),
    /// `spacecraft.initial_attitude_lvlh_euler123_deg`, components.
    InitialEuler(Vec<usize>),
    /// `spacecraft.initial_attitude_rotation_deg`.
    AttitudeRotation,
    /// One inertia element (deployed?, row, column).
    InertiaElement(bool, usize, usize),
    /// The principal moments (deployed?).
    InertiaDiagonal(bool),
    /// `spacecraft.com_offset_m`, components.
    ComOffset(Vec<usize>),
    /// Axis misalignment of the wheel at this index of `devices.wheels`.
    WheelMisalignment(usize),
    /// Initial speed of the wheel at this index.
    WheelSpeed(usize),
    /// A numeric sensor parameter: sensor key, field, optional component.
    Sensor(String, String, Option<usize>),
    /// `control.omega_n_rad_s`.
    OmegaN,
    /// `control.zeta`.
    Zeta,
    /// A wheel failure at the sampled time.
    FailWheel(String, FailureMode),
    /// A wheel node leaving at the sampled time.
    RemoveWheel(String),
    /// A device switched off at the sampled time.
    PowerOff(adcs_plant::Device),
}

impl Target {
    /// Number of sampled components.
    pub fn components(&self) -> usize {
        match self {
            Target::InitialRate(c) | Target::InitialEuler(c) | Target::ComOffset(c) => c.len(),
            Target::AttitudeRotation
            | Target::InertiaDiagonal(_)
            | Target::WheelMisalignment(_) => 3,
            _ => 1,
        }
    }
}

/// Which side of the truth/knowledge split a dispersion moves (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The truth and, where the scenario declares no `[knowledge]` of it, the flight software's
    /// belief with it (`spacecraft.…`, `devices.…`).
    Both,
    /// The truth only: the belief is pinned to the value before the dispersion (`truth.…`).
    Truth,
    /// The flight software's belief only (`knowledge.…`).
    Knowledge,
}

/// A dispersion resolved against the nominal scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// Canonical label (the target path with wildcards expanded): the stream key and the
    /// column name of its samples.
    pub label: String,
    /// Where it writes.
    pub target: Target,
    /// What it draws from.
    pub distribution: Distribution,
    /// How a sample combines with the nominal value.
    pub apply: Apply,
    /// Truth, belief or both.
    pub side: Side,
}

impl Dispersion {
    /// Column names of the samples: the label, with `[i]` for multi-component targets.
    pub fn columns(&self) -> Vec<String> {
        match self.target.components() {
            1 => vec![self.label.clone()],
            n => (0..n).map(|i| format!("{}[{i}]", self.label)).collect(),
        }
    }
}

/// One segment of a target path: a name and its `[…]` selectors.
fn segments(path: &str) -> Option<Vec<(String, Vec<String>)>> {
    let mut out = Vec::new();
    for seg in path.split('.') {
        let (name, mut rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if name.is_empty() {
            return None;
        }
        let mut sel = Vec::new();
        while !rest.is_empty() {
            let close = rest.find(']')?;
            if !rest.starts_with('[') || close < 2 {
                return None;
            }
            sel.push(rest[1..close].to_string());
            rest = &rest[close + 1..];
        }
        out.push((name.to_string(), sel));
    }
    Some(out)
}

const SENSORS: [&str; 6] = [
    "gyro_coarse",
    "gyro_precise",
    "sun_sensor",
    "mag_inner",
    "mag_outer",
    "star_tracker",
];

fn sensor_json(scenario: &Scenario, sensor: &str) -> Result<Option<serde_json::Value>, String> {
    let suite = scenario.plant_setup()?.sensors;
    let v = match sensor {
        "gyro_coarse" => suite.gyro_coarse.map(serde_json::to_value),
        "gyro_precise" => suite.gyro_precise.map(serde_json::to_value),
        "sun_sensor" => suite.sun_sensor.map(serde_json::to_value),
        "mag_inner" => suite.mag_inner.map(serde_json::to_value),
        "mag_outer" => suite.mag_outer.map(serde_json::to_value),
        "star_tracker" => suite.star_tracker.map(serde_json::to_value),
        other => return Err(format!("unknown sensor `{other}`")),
    };
    v.transpose().map_err(|e| e.to_string())
}

fn set_sensor_json(
    scenario: &mut Scenario,
    sensor: &str,
    value: serde_json::Value,
) -> Result<(), String> {
    let s = &mut scenario.devices.sensors;
    let e = |e: serde_json::Error| format!("devices.sensors.{sensor}: {e}");
    match sensor {
        "gyro_coarse" => s.gyro_coarse = Some(serde_json::from_value(value).map_err(e)?),
        "gyro_precise" => s.gyro_precise = Some(serde_json::from_value(value).map_err(e)?),
        "sun_sensor" => s.sun_sensor = Some(serde_json::from_value(value).map_err(e)?),
        "mag_inner" => s.mag_inner = Some(serde_json::from_value(value).map_err(e)?),
        "mag_outer" => s.mag_outer = Some(serde_json::from_value(value).map_err(e)?),
        "star_tracker" => s.star_tracker = Some(serde_json::from_value(value).map_err(e)?),
        other => return Err(format!("unknown sensor `{other}`")),
    }
    Ok(())
}

fn components(sel: &[String], path: &str) -> Result<Vec<usize>, String> {
    match sel {
        [] => Ok(vec![0, 1, 2]),
        [i] => match i.parse::<usize>() {
            Ok(i) if i < 3 => Ok(vec![i]),
            _ => Err(format!("`{path}`: index `{i}`; expected 0, 1 or 2")),
        },
        _ => Err(format!("`{path}`: expected at most one index")),
    }
}

fn device_from_name(name: &str) -> Result<adcs_plant::Device, String> {
    #[derive(serde::Deserialize)]
    struct D {
        d: adcs_plant::Device,
    }
    toml::from_str::<D>(&format!("d = {name:?}"))
        .map(|d| d.d)
        .map_err(|_| {
            format!(
                "unknown device `{name}`; expected gyro_coarse, gyro_precise, sun_sensor, mag_inner, mag_outer, star_tracker or magnetorquers"
            )
        })
}

/// The nominal value of a target that must stay positive, and what it is.
fn positive_gain(target: &Target, scenario: &Scenario) -> Option<(f64, &'static str)> {
    match target {
        Target::Zeta => Some((scenario.control.zeta, "a damping ratio")),
        Target::OmegaN => Some((
            scenario.control.omega_n_rad_s,
            "a natural frequency [rad/s]",
        )),
        _ => None,
    }
}

/// How many standard deviations below its mean a normal dispersion of a positive gain must
/// stay positive: 5σ, a probability of 3·10⁻⁷ per run (the drawn values of every planned run
/// are checked as well, by [`dispersed_scenario`]).
pub const POSITIVE_SIGMAS: f64 = 5.0;

/// Refuses, at planning, a dispersion of a gain that must stay positive (the PD law's `zeta`
/// and `omega_n`) whose values can reach 0 or below: a bounded distribution over its whole
/// range, a normal one within [`POSITIVE_SIGMAS`] of its mean. Otherwise such a campaign is
/// planned and every run drawing a negative gain fails at set-up.
fn check_positive_range(
    label: &str,
    what: &str,
    nominal: f64,
    distribution: &Distribution,
    apply: Apply,
) -> Result<(), String> {
    let (lo, hi, normal) = match distribution {
        Distribution::Uniform { low, high } => (*low, *high, false),
        Distribution::Choice(v) => (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            false,
        ),
        Distribution::Normal { mean, sigma } => (
            mean - POSITIVE_SIGMAS * sigma,
            mean + POSITIVE_SIGMAS * sigma,
            true,
        ),
    };
    let (a, b) = (combine(apply, nominal, lo), combine(apply, nominal, hi));
    let least = a.min(b);
    if least.is_nan() || least <= 0.0 {
        let range = if normal {
            format!("its mean − {POSITIVE_SIGMAS}σ gives")
        } else {
            "its range reaches".to_string()
        };
        let how = match apply {
            Apply::Set => "set",
            Apply::Add => "add",
            Apply::Scale => "scale",
        };
        return Err(format!(
            "`{label}` is {what} and must stay > 0; with `apply = \"{how}\"` on the nominal \
             {nominal}, {range} {least}; expected a distribution whose values stay > 0 \
             (narrow it, or use a uniform range above 0)"
        ));
    }
    Ok(())
}

/// Resolves the dispersions of a specification against the nominal scenario: parses every
/// target path, expands `*`, and checks that what it names exists.
///
/// # Errors
/// `(index of the dispersion, message)` naming the path and what was expected.
pub fn resolve(
    specs: &[DispersionSpec],
    scenario: &Scenario,
) -> Result<Vec<Dispersion>, (usize, String)> {
    let mut out: Vec<Dispersion> = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let err = |m: String| (i, m);
        let distribution = spec
            .distribution()
            .map_err(|(k, m)| err(format!("{k}: {m}")))?;
        let (side, path) = side_of(&spec.target).map_err(err)?;
        let canonical = DispersionSpec {
            target: path,
            ..spec.clone()
        };
        for (label, target) in resolve_one(&canonical, scenario).map_err(err)? {
            let label = match side {
                Side::Both => label,
                Side::Truth => format!("truth.{label}"),
                Side::Knowledge => knowledge_label(&label),
            };
            let has_belief = matches!(
                target,
                Target::InertiaElement(..)
                    | Target::InertiaDiagonal(_)
                    | Target::WheelMisalignment(_)
            );
            if side != Side::Both && !has_belief {
                return Err(err(format!(
                    "`{label}`: only the inertia and the wheel axes have a flight-software belief \
                     apart from the truth; disperse `{}` without `truth.`/`knowledge.`",
                    canonical.target
                )));
            }
            if out.iter().any(|d| d.label == label) {
                return Err(err(format!("`{label}` is dispersed twice")));
            }
            let rotation = matches!(
                target,
                Target::AttitudeRotation | Target::WheelMisalignment(_)
            );
            let event = matches!(
                target,
                Target::FailWheel(..) | Target::RemoveWheel(_) | Target::PowerOff(_)
            );
            if rotation && spec.apply != Apply::Add {
                return Err(err(format!(
                    "`{label}` is a rotation; expected `apply = \"add\"` (the default)"
                )));
            }
            if event && spec.apply != Apply::Set {
                return Err(err(format!(
                    "`{label}` samples an event time; expected `apply = \"set\"`"
                )));
            }
            if spec.mode.is_some() && !matches!(target, Target::FailWheel(..)) {
                return Err(err(format!(
                    "`mode` only belongs to a `timeline.fail_wheel[…]` target, not `{label}`"
                )));
            }
            if let Some((nominal, what)) = positive_gain(&target, scenario) {
                check_positive_range(&label, what, nominal, &distribution, spec.apply)
                    .map_err(err)?;
            }
            out.push(Dispersion {
                label,
                target,
                distribution: distribution.clone(),
                apply: spec.apply,
                side,
            });
        }
    }
    Ok(out)
}

/// The side a target path names and the path of the truth it maps onto: `truth.P` → `P`;
/// `knowledge.inertia_…` → `spacecraft.inertia_…`; `knowledge.wheels[…].axis_misalignment_deg`
/// → `devices.wheels[…].axis_misalignment_deg`.
fn side_of(path: &str) -> Result<(Side, String), String> {
    if let Some(rest) = path.strip_prefix("truth.") {
        return Ok((Side::Truth, rest.to_string()));
    }
    if let Some(rest) = path.strip_prefix("knowledge.") {
        if rest.starts_with("inertia_") {
            return Ok((Side::Knowledge, format!("spacecraft.{rest}")));
        }
        if rest.starts_with("wheels") {
            return Ok((Side::Knowledge, format!("devices.{rest}")));
        }
        return Err(format!(
            "`{path}`: expected knowledge.inertia_deployed_kg_m2[i][j] (or .diagonal, or \
             _stowed_) or knowledge.wheels[NAME].axis_misalignment_deg"
        ));
    }
    Ok((Side::Both, path.to_string()))
}

/// The label of a belief dispersion from the label of its truth target.
fn knowledge_label(truth: &str) -> String {
    let rest = truth
        .strip_prefix("spacecraft.")
        .or_else(|| truth.strip_prefix("devices."))
        .unwrap_or(truth);
    format!("knowledge.{rest}")
}

fn resolve_one(spec: &DispersionSpec, s: &Scenario) -> Result<Vec<(String, Target)>, String> {
    let path = spec.target.as_str();
    let segs = segments(path).ok_or_else(|| format!("`{path}` is not a path like `a.b[c].d`"))?;
    let names: Vec<&str> = segs.iter().map(|(n, _)| n.as_str()).collect();
    let sel = |k: usize| segs[k].1.as_slice();
    let unknown = || {
        format!(
            "unknown target `{path}`; expected one of spacecraft.initial_rate_deg_s, spacecraft.initial_attitude_lvlh_euler123_deg, spacecraft.initial_attitude_rotation_deg, spacecraft.inertia_deployed_kg_m2[i][j] (or .diagonal, or _stowed_), spacecraft.com_offset_m, devices.wheels[NAME].axis_misalignment_deg, devices.wheels[NAME].initial_speed_rpm, devices.sensors.SENSOR.FIELD, control.omega_n_rad_s, control.zeta, timeline.fail_wheel[NAME], timeline.remove_wheel[NAME], timeline.power_off[DEVICE]"
        )
    };
    let wheels = |name: &str| -> Result<Vec<(usize, String)>, String> {
        let all: Vec<(usize, String)> = s
            .devices
            .wheels
            .iter()
            .enumerate()
            .map(|(i, w)| (i, w.name.clone()))
            .collect();
        if name == "*" {
            return Ok(all);
        }
        all.into_iter()
            .find(|(_, n)| n == name)
            .map(|w| vec![w])
            .ok_or_else(|| {
                format!(
                    "`{path}`: `{name}` is not a wheel of the scenario (have: {})",
                    s.devices
                        .wheels
                        .iter()
                        .map(|w| w.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    };
    let one = |t: Target| Ok(vec![(path.to_string(), t)]);
    let no_sel = |ks: &[usize]| -> Result<(), String> {
        if ks.iter().any(|k| !sel(*k).is_empty()) {
            Err(format!("`{path}`: unexpected `[…]`"))
        } else {
            Ok(())
        }
    };
    match names.as_slice() {
        ["spacecraft", "initial_rate_deg_s"] => {
            no_sel(&[0])?;
            one(Target::InitialRate(components(sel(1), path)?))
        }
        ["spacecraft", "initial_attitude_lvlh_euler123_deg"] => {
            no_sel(&[0])?;
            if s.spacecraft.initial_attitude_lvlh_euler123_deg.is_none() {
                return Err(format!(
                    "`{path}`: the scenario gives its attitude as initial_attitude_q_bi; disperse spacecraft.initial_attitude_rotation_deg instead"
                ));
            }
            one(Target::InitialEuler(components(sel(1), path)?))
        }
        ["spacecraft", "initial_attitude_rotation_deg"] => {
            no_sel(&[0, 1])?;
            if s.spacecraft.initial_attitude_lvlh_euler123_deg.is_some() {
                return Err(format!(
                    "`{path}`: the scenario gives its attitude in LVLH; disperse spacecraft.initial_attitude_lvlh_euler123_deg instead"
                ));
            }
            one(Target::AttitudeRotation)
        }
        [
            "spacecraft",
            which @ ("inertia_deployed_kg_m2" | "inertia_stowed_kg_m2"),
            rest @ ..,
        ] => {
            no_sel(&[0])?;
            let deployed = *which == "inertia_deployed_kg_m2";
            match (sel(1), rest) {
                ([], ["diagonal"]) => {
                    no_sel(&[2])?;
                    one(Target::InertiaDiagonal(deployed))
                }
                ([r, c], []) => match (r.parse::<usize>(), c.parse::<usize>()) {
                    (Ok(r), Ok(c)) if r < 3 && c < 3 => one(Target::InertiaElement(deployed, r, c)),
                    _ => Err(format!("`{path}`: expected indices [i][j] in 0..=2")),
                },
                _ => Err(format!(
                    "`{path}`: expected `spacecraft.{which}[i][j]` or `spacecraft.{which}.diagonal`"
                )),
            }
        }
        ["spacecraft", "com_offset_m"] => {
            no_sel(&[0])?;
            one(Target::ComOffset(components(sel(1), path)?))
        }
        [
            "devices",
            "wheels",
            field @ ("axis_misalignment_deg" | "initial_speed_rpm"),
        ] => {
            no_sel(&[0, 2])?;
            let [name] = sel(1) else {
                return Err(format!(
                    "`{path}`: expected devices.wheels[NAME or *].{field}"
                ));
            };
            Ok(wheels(name)?
                .into_iter()
                .map(|(i, n)| {
                    let t = if *field == "initial_speed_rpm" {
                        Target::WheelSpeed(i)
                    } else {
                        Target::WheelMisalignment(i)
                    };
                    (format!("devices.wheels[{n}].{field}"), t)
                })
                .collect())
        }
        ["devices", "sensors", sensor, field] => {
            no_sel(&[0, 1, 2])?;
            if !SENSORS.contains(sensor) {
                return Err(format!(
                    "`{path}`: unknown sensor `{sensor}`; expected one of {}",
                    SENSORS.join(", ")
                ));
            }
            let params = sensor_json(s, sensor)
                .map_err(|e| format!("`{path}`: {e}"))?
                .ok_or_else(|| format!("`{path}`: `{sensor}` is not fitted in the scenario"))?;
            let fields: Vec<String> = params
                .as_object()
                .map(|o| o.keys().cloned().collect())
                .unwrap_or_default();
            let comp = match sel(3) {
                [] => None,
                [i] => Some(
                    i.parse::<usize>()
                        .map_err(|_| format!("`{path}`: index `{i}` is not a number"))?,
                ),
                _ => return Err(format!("`{path}`: expected at most one index")),
            };
            let value = params.get(*field).ok_or_else(|| {
                format!(
                    "`{path}`: `{sensor}` has no field `{field}` (have: {})",
                    fields.join(", ")
                )
            })?;
            let numeric = match (value, comp) {
                (serde_json::Value::Number(_), None) => true,
                (serde_json::Value::Array(a), Some(i)) => a.get(i).is_some_and(|v| v.is_number()),
                _ => false,
            };
            if !numeric {
                return Err(format!(
                    "`{path}`: `{sensor}.{field}` is {value}; expected a number (or an array with an index in range)"
                ));
            }
            one(Target::Sensor(sensor.to_string(), field.to_string(), comp))
        }
        ["control", "omega_n_rad_s"] => {
            no_sel(&[0, 1])?;
            one(Target::OmegaN)
        }
        ["control", "zeta"] => {
            no_sel(&[0, 1])?;
            one(Target::Zeta)
        }
        [
            "timeline",
            event @ ("fail_wheel" | "remove_wheel" | "power_off"),
        ] => {
            no_sel(&[0])?;
            let [name] = sel(1) else {
                return Err(format!("`{path}`: expected timeline.{event}[NAME]"));
            };
            if *event == "power_off" {
                return one(Target::PowerOff(
                    device_from_name(name).map_err(|e| format!("`{path}`: {e}"))?,
                ));
            }
            let mode = spec.mode.unwrap_or(FailureMode::Unpowered);
            Ok(wheels(name)?
                .into_iter()
                .map(|(_, n)| {
                    let t = if *event == "fail_wheel" {
                        Target::FailWheel(n.clone(), mode)
                    } else {
                        Target::RemoveWheel(n.clone())
                    };
                    (format!("timeline.{event}[{n}]"), t)
                })
                .collect())
        }
        _ => Err(unknown()),
    }
}

/// Draws one sample.
fn draw(d: &Distribution, rng: &mut ChaCha8Rng) -> f64 {
    match d {
        Distribution::Normal { mean, sigma } => {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            mean + sigma * z
        }
        Distribution::Uniform { low, high } => rng.gen_range(*low..*high),
        Distribution::Choice(values) => values[rng.gen_range(0..values.len())],
    }
}

/// The samples of one dispersion for a run: its own stream, keyed by the run seed and the
/// FNV-1a of its label.
pub fn samples(d: &Dispersion, run_seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed);
    rng.set_stream(fnv1a64(d.label.as_bytes()));
    (0..d.target.components())
        .map(|_| draw(&d.distribution, &mut rng))
        .collect()
}

fn combine(apply: Apply, nominal: f64, sample: f64) -> f64 {
    match apply {
        Apply::Set => sample,
        Apply::Add => nominal + sample,
        Apply::Scale => nominal * sample,
    }
}

/// Checks that an inertia matrix is physical: symmetric, positive definite, and its principal
/// moments obey the triangle inequality (each at most the sum of the other two).
pub fn check_inertia(j: &[[f64; 3]; 3]) -> Result<(), String> {
    let m = Matrix3::from_fn(|r, c| j[r][c]);
    if (m - m.transpose()).abs().max() > 0.0 {
        return Err("is not symmetric".into());
    }
    let mut e: Vec<f64> = m.symmetric_eigen().eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    if e[0].is_nan() || e[0] <= 0.0 {
        return Err(format!("has a principal moment {} <= 0", e[0]));
    }
    // Triangle inequality with a relative tolerance for the rounding of the eigen-solver.
    if e[2] > (e[0] + e[1]) * (1.0 + 1e-12) {
        return Err(format!(
            "principal moments {e:?} break the triangle inequality (largest > sum of the others)"
        ));
    }
    Ok(())
}

fn insert_event(s: &mut Scenario, t_s: f64, make: impl FnOnce(f64) -> TimelineEvent) {
    if t_s > s.simulation.duration_s {
        return;
    }
    let t = t_s.max(0.0);
    let at = s.timeline.partition_point(|e| e.t_s() <= t);
    s.timeline.insert(at, make(t));
}

/// Applies a dispersion's samples to a scenario.
///
/// # Errors
/// A value the target refuses (a sensor parameter that no longer deserialises, a degenerate
/// axis, a non-physical inertia), naming the label.
pub fn apply(d: &Dispersion, values: &[f64], s: &mut Scenario) -> Result<(), String> {
    match d.side {
        Side::Both => apply_truth(d, values, s),
        Side::Truth => {
            pin_belief(&d.target, s);
            apply_truth(d, values, s)
        }
        Side::Knowledge => apply_belief(d, values, s),
    }
}

/// Declares the flight software's current belief of what `target` disperses (the truth, when
/// the scenario declares none), so a truth-only dispersion leaves it where it was.
fn pin_belief(target: &Target, s: &mut Scenario) {
    match target {
        Target::InertiaElement(deployed, ..) | Target::InertiaDiagonal(deployed) => {
            let j = s.believed_inertia_kg_m2(*deployed);
            let k = &mut s.knowledge;
            let slot = if *deployed {
                &mut k.inertia_deployed_kg_m2
            } else {
                &mut k.inertia_stowed_kg_m2
            };
            *slot = Some(j);
        }
        Target::WheelMisalignment(i) => {
            if let Some(w) = s.devices.wheels.get(*i).cloned()
                && !s.knowledge.wheels.iter().any(|b| b.name == w.name)
            {
                s.knowledge.wheels.push(adcs_scenario::WheelBelief {
                    name: w.name,
                    axis: w.axis,
                });
            }
        }
        _ => {}
    }
}

/// Applies a belief-only dispersion to `[knowledge]` (starting from the truth where the scenario
/// declares no belief).
fn apply_belief(d: &Dispersion, values: &[f64], s: &mut Scenario) -> Result<(), String> {
    let label = &d.label;
    match &d.target {
        Target::InertiaElement(deployed, ..) | Target::InertiaDiagonal(deployed) => {
            let mut j = s.believed_inertia_kg_m2(*deployed);
            perturb_inertia(&d.target, d.apply, values, &mut j)
                .map_err(|e| format!("{label}: the dispersed inertia {e}"))?;
            let k = &mut s.knowledge;
            if *deployed {
                k.inertia_deployed_kg_m2 = Some(j);
            } else {
                k.inertia_stowed_kg_m2 = Some(j);
            }
        }
        Target::WheelMisalignment(i) => {
            let w = s
                .devices
                .wheels
                .get(*i)
                .cloned()
                .ok_or_else(|| format!("{label}: no wheel {i}"))?;
            pin_belief(&d.target, s);
            if let Some(b) = s.knowledge.wheels.iter_mut().find(|b| b.name == w.name) {
                b.axis = tilt(b.axis, values);
            }
        }
        _ => return Err(format!("{label}: no flight-software belief to disperse")),
    }
    Ok(())
}

/// Perturbs an inertia (element or principal moments) and checks it stays physical.
fn perturb_inertia(
    target: &Target,
    a: Apply,
    values: &[f64],
    j: &mut [[f64; 3]; 3],
) -> Result<(), String> {
    match target {
        Target::InertiaElement(_, r, c) => {
            let v = combine(a, j[*r][*c], values[0]);
            j[*r][*c] = v;
            j[*c][*r] = v;
        }
        Target::InertiaDiagonal(_) => {
            for (i, v) in values.iter().enumerate() {
                j[i][i] = combine(a, j[i][i], *v);
            }
        }
        _ => {}
    }
    check_inertia(j)
}

/// An axis tilted by the small rotation `values` \[deg\] (body axes).
fn tilt(axis: [f64; 3], values: &[f64]) -> [f64; 3] {
    let axis = Vector3::from(axis).normalize();
    let dtheta = Vector3::new(values[0], values[1], values[2]).map(f64::to_radians);
    let tilted = UnitQuaternion::from_scaled_axis(dtheta) * axis;
    [tilted.x, tilted.y, tilted.z]
}

/// Applies a dispersion to the truth (and so to the belief where the scenario declares none).
fn apply_truth(d: &Dispersion, values: &[f64], s: &mut Scenario) -> Result<(), String> {
    let a = d.apply;
    let label = &d.label;
    let sc = &mut s.spacecraft;
    match &d.target {
        Target::InitialRate(comps) => {
            for (c, v) in comps.iter().zip(values) {
                sc.initial_rate_deg_s[*c] = combine(a, sc.initial_rate_deg_s[*c], *v);
            }
        }
        Target::InitialEuler(comps) => {
            let e = sc
                .initial_attitude_lvlh_euler123_deg
                .as_mut()
                .ok_or_else(|| format!("{label}: the scenario has no LVLH attitude"))?;
            for (c, v) in comps.iter().zip(values) {
                e[*c] = combine(a, e[*c], *v);
            }
        }
        Target::AttitudeRotation => {
            let q = adcs_attitude::from_thesis(sc.initial_attitude_q_bi)
                .map_err(|e| format!("{label}: {e}"))?;
            let dtheta = Vector3::new(values[0], values[1], values[2]).map(f64::to_radians);
            // Thesis q_new = δq ⊗ q is nalgebra's q * δq (docs/design-notes.md §2).
            let q_new = q * UnitQuaternion::from_scaled_axis(dtheta);
            sc.initial_attitude_q_bi = adcs_attitude::to_thesis(&q_new);
        }
        Target::InertiaElement(deployed, ..) | Target::InertiaDiagonal(deployed) => {
            let j = if *deployed {
                &mut sc.inertia_deployed_kg_m2
            } else {
                &mut sc.inertia_stowed_kg_m2
            };
            perturb_inertia(&d.target, a, values, j)
                .map_err(|e| format!("{label}: the dispersed inertia {e}"))?;
        }
        Target::ComOffset(comps) => {
            let mut g = s.plant_setup()?.geometry;
            for (c, v) in comps.iter().zip(values) {
                g.com_offset_m[*c] = combine(a, g.com_offset_m[*c], *v);
            }
            s.spacecraft.geometry = Some(g);
        }
        Target::WheelMisalignment(i) => {
            let w = s
                .devices
                .wheels
                .get_mut(*i)
                .ok_or_else(|| format!("{label}: no wheel {i}"))?;
            w.axis = tilt(w.axis, values);
        }
        Target::WheelSpeed(i) => {
            let w = s
                .devices
                .wheels
                .get_mut(*i)
                .ok_or_else(|| format!("{label}: no wheel {i}"))?;
            w.initial_speed_rpm = combine(a, w.initial_speed_rpm, values[0]);
        }
        Target::Sensor(sensor, field, comp) => {
            let mut params = sensor_json(s, sensor)
                .map_err(|e| format!("{label}: {e}"))?
                .ok_or_else(|| format!("{label}: `{sensor}` is not fitted"))?;
            let slot = match comp {
                None => params.get_mut(field.as_str()),
                Some(i) => params.get_mut(field.as_str()).and_then(|v| v.get_mut(*i)),
            }
            .ok_or_else(|| format!("{label}: no such field"))?;
            let nominal = slot
                .as_f64()
                .ok_or_else(|| format!("{label}: not a number"))?;
            let v = combine(a, nominal, values[0]);
            *slot = serde_json::Number::from_f64(v)
                .map(serde_json::Value::Number)
                .ok_or_else(|| format!("{label}: the dispersed value {v} is not finite"))?;
            set_sensor_json(s, sensor, params).map_err(|e| format!("{label}: {e}"))?;
        }
        Target::OmegaN => {
            s.control.omega_n_rad_s = combine(a, s.control.omega_n_rad_s, values[0]);
        }
        Target::Zeta => s.control.zeta = combine(a, s.control.zeta, values[0]),
        Target::FailWheel(wheel, mode) => {
            insert_event(s, values[0], |t_s| TimelineEvent::FailWheel {
                t_s,
                wheel: wheel.clone(),
                mode: *mode,
            })
        }
        Target::RemoveWheel(wheel) => {
            insert_event(s, values[0], |t_s| TimelineEvent::RemoveWheel {
                t_s,
                wheel: wheel.clone(),
            })
        }
        Target::PowerOff(device) => insert_event(s, values[0], |t_s| TimelineEvent::Power {
            t_s,
            device: *device,
            on: false,
        }),
    }
    Ok(())
}

/// The scenario of one run: the nominal one with every dispersion applied in order and the run
/// seed as its seed, and the sampled values (one per dispersion column).
///
/// # Errors
/// A dispersed value the scenario refuses, naming the dispersion.
pub fn dispersed_scenario(
    nominal: &Scenario,
    dispersions: &[Dispersion],
    run_seed: u64,
) -> Result<(Scenario, Vec<f64>), String> {
    let mut s = nominal.clone();
    s.simulation.seed = run_seed;
    let mut drawn = Vec::new();
    for d in dispersions {
        let v = samples(d, run_seed);
        apply(d, &v, &mut s)?;
        drawn.extend(v);
    }
    // Every check of `adcs scenario check`, not only the plant's: a dispersed value the run
    // would refuse at set-up is refused here, at planning.
    s.check(&format!("the dispersed scenario of seed {run_seed}"))
        .map_err(|e| e.to_string())?;
    Ok((s, drawn))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::CampaignSpec;
    use adcs_scenario::{ROLL30_SCENARIO, ROLL30_SCENARIO_NAME};

    fn nominal() -> Scenario {
        Scenario::parse(ROLL30_SCENARIO_NAME, ROLL30_SCENARIO).unwrap()
    }

    fn resolved(text: &str) -> Result<Vec<Dispersion>, (usize, String)> {
        let spec = CampaignSpec::parse("c.toml", text).unwrap();
        resolve(&spec.dispersions, &nominal())
    }

    fn one(target: &str, dist: &str, apply: &str) -> String {
        format!("[[dispersions]]\ntarget = \"{target}\"\n{dist}\napply = \"{apply}\"\n")
    }

    const N01: &str = "distribution = \"normal\"\nmean = 0.0\nsigma = 1.0";

    /// Sample moments against the distribution's: the mean within 4 standard errors and the
    /// variance within 4 standard errors of the sample variance (normal: σ²·√(2/n); uniform:
    /// the fourth central moment (b−a)⁴/80 gives SE = √((µ4 − σ⁴)/n)).
    #[test]
    fn samples_have_the_moments_of_their_distribution() {
        const N: usize = 20_000;
        let check = |d: &Dispersion, mean: f64, var: f64, mu4: f64| {
            let x: Vec<f64> = (0..N as u64)
                .flat_map(|i| samples(d, crate::seed::run_seed(7, i)))
                .collect();
            let n = x.len() as f64;
            let m = x.iter().sum::<f64>() / n;
            let v = x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (n - 1.0);
            assert!(
                (m - mean).abs() < 4.0 * (var / n).sqrt(),
                "{}: mean {m}",
                d.label
            );
            let se_var = ((mu4 - var * var) / n).sqrt();
            assert!((v - var).abs() < 4.0 * se_var, "{}: var {v}", d.label);
        };
        let d = resolved(&one(
            "devices.wheels[rw1].initial_speed_rpm",
            "distribution = \"normal\"\nmean = 2.0\nsigma = 0.5",
            "set",
        ))
        .unwrap();
        check(&d[0], 2.0, 0.25, 3.0 * 0.25f64.powi(2));
        let d = resolved(&one(
            "spacecraft.initial_rate_deg_s",
            "distribution = \"uniform\"\nlow = -1.0\nhigh = 3.0",
            "set",
        ))
        .unwrap();
        check(&d[0], 1.0, 16.0 / 12.0, 4f64.powi(4) / 80.0);
        // A choice of {0, 1, 5}: mean 2, variance (4 + 1 + 9)/3, µ4 = (16 + 1 + 81)/3.
        let d = resolved(&one(
            "devices.wheels[rw1].initial_speed_rpm",
            "distribution = \"choice\"\nvalues = [0.0, 1.0, 5.0]",
            "set",
        ))
        .unwrap();
        check(&d[0], 2.0, 14.0 / 3.0, 98.0 / 3.0);
    }

    /// A gain that must stay positive (`zeta`, `omega_n`) cannot be dispersed to 0 or below
    /// (issue 17): refused when resolved, at planning, over the distribution's range (a normal
    /// one within 5σ); a dispersion that stays positive is kept.
    #[test]
    fn a_dispersion_that_can_make_a_gain_non_positive_is_refused() {
        let e = |text: &str| resolved(text).unwrap_err().1;
        let zeta = nominal().control.zeta;
        let err = e(&one("control.zeta", N01, "add"));
        assert!(
            err.contains("`control.zeta` is a damping ratio and must stay > 0")
                && err.contains(&format!("its mean − 5σ gives {}", zeta - 5.0)),
            "{err}"
        );
        let uniform = "distribution = \"uniform\"\nlow = -0.5\nhigh = 2.0";
        assert!(e(&one("control.zeta", uniform, "set")).contains("its range reaches -0.5"));
        assert!(e(&one("control.omega_n_rad_s", uniform, "scale")).contains("natural frequency"));
        let choice = "distribution = \"choice\"\nvalues = [1.0, 0.0]";
        assert!(e(&one("control.zeta", choice, "scale")).contains("its range reaches 0"));
        let fine = "distribution = \"normal\"\nmean = 1.0\nsigma = 0.1";
        assert!(resolved(&one("control.zeta", fine, "scale")).is_ok());
        assert!(resolved(&one("control.zeta", uniform, "add")).is_ok());
    }

    #[test]
    fn streams_are_independent_of_the_other_dispersions() {
        let a = one("devices.wheels[rw1].initial_speed_rpm", N01, "add");
        let b = one("spacecraft.initial_rate_deg_s", N01, "set");
        let alone = resolved(&a).unwrap();
        let both = resolved(&format!("{b}{a}")).unwrap();
        for seed in [1, 2, 99] {
            assert_eq!(samples(&alone[0], seed), samples(&both[1], seed));
        }
        assert_ne!(samples(&both[0], 1)[0], samples(&both[0], 2)[0]);
        // The three components are not the same draw.
        let v = samples(&both[0], 1);
        assert!(v[0] != v[1] && v[1] != v[2]);
    }

    #[test]
    fn set_add_and_scale_write_the_scenario() {
        let base = nominal();
        let d = resolved(&one(
            "control.zeta",
            "distribution = \"choice\"\nvalues = [3.0]",
            "scale",
        ))
        .unwrap();
        let (s, v) = dispersed_scenario(&base, &d, 5).unwrap();
        assert_eq!(v, vec![3.0]);
        assert_eq!(s.control.zeta, base.control.zeta * 3.0);
        assert_eq!(s.simulation.seed, 5);
        let d = resolved(&one(
            "spacecraft.initial_rate_deg_s[1]",
            "distribution = \"choice\"\nvalues = [0.25]",
            "add",
        ))
        .unwrap();
        let (s, _) = dispersed_scenario(&base, &d, 5).unwrap();
        assert_eq!(
            s.spacecraft.initial_rate_deg_s,
            [0.0, base.spacecraft.initial_rate_deg_s[1] + 0.25, 0.0]
        );
        let d = resolved(&one(
            "devices.sensors.star_tracker.systematic_sigma_rad[2]",
            "distribution = \"choice\"\nvalues = [1e-3]",
            "set",
        ))
        .unwrap();
        let (s, _) = dispersed_scenario(&base, &d, 5).unwrap();
        let st = s.plant_setup().unwrap().sensors.star_tracker.unwrap();
        let nominal_st = base.plant_setup().unwrap().sensors.star_tracker.unwrap();
        assert_eq!(st.systematic_sigma_rad[2], 1e-3);
        assert_eq!(
            st.systematic_sigma_rad[0],
            nominal_st.systematic_sigma_rad[0]
        );
    }

    /// A rotation δθ perpendicular to the axis tilts it by |δθ|; one along it changes nothing.
    #[test]
    fn a_wheel_misalignment_tilts_the_axis_by_the_rotation_angle() {
        let base = nominal();
        let d = resolved(&one(
            "devices.wheels[*].axis_misalignment_deg",
            "distribution = \"normal\"\nsigma = 0.5",
            "add",
        ))
        .unwrap();
        assert_eq!(d.len(), base.devices.wheels.len());
        assert_eq!(d[3].label, "devices.wheels[rw4].axis_misalignment_deg");
        // rw1 = (cos 30°, 0, sin 30°): a rotation about y (perpendicular to it) of 2°.
        let mut s = base.clone();
        apply(&d[0], &[0.0, 2.0, 0.0], &mut s).unwrap();
        let a0 = Vector3::from(base.devices.wheels[0].axis);
        let a1 = Vector3::from(s.devices.wheels[0].axis);
        assert!((a0.angle(&a1).to_degrees() - 2.0).abs() < 1e-12);
        assert!((a1.norm() - 1.0).abs() < 1e-15);
        let mut s = base.clone();
        let along = a0 * 3.0;
        apply(&d[0], &[along.x, along.y, along.z], &mut s).unwrap();
        let a2 = Vector3::from(s.devices.wheels[0].axis);
        assert!(a0.angle(&a2) < 1e-12);
    }

    /// Truth and knowledge: `devices.…` moves both (no belief declared), `truth.…` only the
    /// plant's axis (the node keeps believing the nominal one), `knowledge.…` only the node's.
    #[test]
    fn dispersions_target_the_truth_the_belief_or_both() {
        let base = nominal();
        let tilt_rw1 = |path: &str| {
            let d = resolved(&one(path, "distribution = \"normal\"\nsigma = 0.5", "add")).unwrap();
            assert_eq!(d.len(), 1, "{path}");
            let mut s = base.clone();
            apply(&d[0], &[0.0, 2.0, 0.0], &mut s).unwrap();
            let spec = s.devices.wheels[0].clone();
            let truth = Vector3::from(spec.axis);
            let belief = s.believed_wheel_axis(&spec).into_inner();
            let nominal = Vector3::from(base.devices.wheels[0].axis);
            (
                d[0].label.clone(),
                truth.angle(&nominal).to_degrees(),
                belief.angle(&nominal).to_degrees(),
            )
        };
        let (label, truth, belief) = tilt_rw1("devices.wheels[rw1].axis_misalignment_deg");
        assert_eq!(label, "devices.wheels[rw1].axis_misalignment_deg");
        assert!(
            (truth - 2.0).abs() < 1e-9 && (belief - 2.0).abs() < 1e-9,
            "{truth} {belief}"
        );
        let (label, truth, belief) = tilt_rw1("truth.devices.wheels[rw1].axis_misalignment_deg");
        assert_eq!(label, "truth.devices.wheels[rw1].axis_misalignment_deg");
        assert!(
            (truth - 2.0).abs() < 1e-9 && belief < 1e-12,
            "{truth} {belief}"
        );
        let (label, truth, belief) = tilt_rw1("knowledge.wheels[rw1].axis_misalignment_deg");
        assert_eq!(label, "knowledge.wheels[rw1].axis_misalignment_deg");
        assert!(
            truth < 1e-12 && (belief - 2.0).abs() < 1e-9,
            "{truth} {belief}"
        );

        // The inertia estimate alone: the plant's inertia is untouched.
        let d = resolved(&one(
            "knowledge.inertia_deployed_kg_m2.diagonal",
            "distribution = \"choice\"\nvalues = [1.1]",
            "scale",
        ))
        .unwrap();
        let (s, _) = dispersed_scenario(&base, &d, 5).unwrap();
        assert_eq!(
            s.spacecraft.inertia_deployed_kg_m2,
            base.spacecraft.inertia_deployed_kg_m2
        );
        let j = s.believed_inertia_kg_m2(true);
        assert_eq!(j[1][1], base.spacecraft.inertia_deployed_kg_m2[1][1] * 1.1);
        // The dispersed scenario still validates (its [knowledge] names a real wheel etc.).
        let text = toml::to_string(&s).unwrap();
        adcs_scenario::Scenario::parse("dispersed.toml", &text).unwrap();
        // Only the inertia and the axes have a belief.
        assert!(
            resolved(&one(
                "truth.control.zeta",
                "distribution = \"choice\"\nvalues = [3.0]",
                "set"
            ))
            .is_err()
        );
        assert!(
            resolved(&one(
                "knowledge.zeta",
                "distribution = \"choice\"\nvalues = [3.0]",
                "set"
            ))
            .is_err()
        );
    }

    #[test]
    fn event_times_are_inserted_in_order_clamped_or_dropped() {
        let base = nominal();
        let d = resolved(&one(
            "timeline.fail_wheel[rw2]",
            "distribution = \"choice\"\nvalues = [1.0]",
            "set",
        ))
        .unwrap();
        let n = base.timeline.len();
        for (t, expect_len, expect_t) in [
            (100.0, n + 1, Some(100.0)),
            (-5.0, n + 1, Some(0.0)),
            (1e9, n, None),
        ] {
            let mut s = base.clone();
            apply(&d[0], &[t], &mut s).unwrap();
            assert_eq!(s.timeline.len(), expect_len);
            let times: Vec<f64> = s.timeline.iter().map(TimelineEvent::t_s).collect();
            assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
            if let Some(t) = expect_t {
                assert!(s.timeline.iter().any(|e| matches!(e,
                    TimelineEvent::FailWheel { t_s, wheel, mode: FailureMode::Unpowered }
                        if *t_s == t && wheel == "rw2")));
            }
        }
    }

    #[test]
    fn bad_targets_are_refused_with_what_was_expected() {
        let e = |text: &str| resolved(text).unwrap_err().1;
        assert!(
            e(&one("spacecraft.mass_kg", N01, "add"))
                .starts_with("unknown target `spacecraft.mass_kg`; expected one of")
        );
        assert_eq!(
            e(&one("devices.wheels[rw9].initial_speed_rpm", N01, "add")),
            "`devices.wheels[rw9].initial_speed_rpm`: `rw9` is not a wheel of the scenario (have: rw1, rw2, rw3, rw4)"
        );
        assert!(
            e(&one("devices.sensors.gyro_precise.arw", N01, "add"))
                .contains("has no field `arw` (have: ")
        );
        assert!(
            e(&one("spacecraft.initial_rate_deg_s[3]", N01, "add")).contains("expected 0, 1 or 2")
        );
        assert!(
            e(&one("timeline.fail_wheel[rw1]", N01, "add")).contains("expected `apply = \"set\"`")
        );
        assert!(
            e(&one("spacecraft.initial_attitude_rotation_deg", N01, "add"))
                .contains("gives its attitude in LVLH")
        );
        assert!(
            e(&format!(
                "{}{}",
                one("devices.wheels[rw1].initial_speed_rpm", N01, "add"),
                one("devices.wheels[rw1].initial_speed_rpm", N01, "set")
            ))
            .contains("dispersed twice")
        );
    }

    /// Principal moments (1, 1, 3) break the triangle inequality; (1, 2, 2.5) do not.
    #[test]
    fn non_physical_inertia_is_refused() {
        assert!(check_inertia(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]).is_err());
        assert!(check_inertia(&[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.5]]).is_ok());
        assert!(check_inertia(&[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.5]]).is_err());
        let base = nominal();
        let d = resolved(&one(
            "spacecraft.inertia_deployed_kg_m2.diagonal",
            "distribution = \"choice\"\nvalues = [-10.0]",
            "add",
        ))
        .unwrap();
        let e = dispersed_scenario(&base, &d, 1).unwrap_err();
        assert!(
            e.contains("the dispersed inertia has a principal moment"),
            "{e}"
        );
    }
}
