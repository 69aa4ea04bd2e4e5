//! Foxglove views of a run, derived from the bus messages of a step and written by the recorder
//! beside the raw messages: a frame tree, a 3D model, the ground track and plot-friendly values.
//!
//! # What is published (JSON, Foxglove well-known schemas)
//! | topic | schema | content |
//! |---|---|---|
//! | `/views/tf` | `foxglove.FrameTransforms` | `gci` → `lvlh` (origin at the spacecraft, eq. 25–27 LVLH axes), `lvlh` → `body` (true attitude), `lvlh` → `body_est` (estimate), `body` → `wheel_ID` (z along each spin axis) |
//! | `/views/scene` | `foxglove.SceneUpdate` | in `body`: the 890×292×250 mm box (thesis §3), the two wings deployed or stowed, one arrow per wheel axis (grey once its node left) |
//! | `/views/ground_track` | `foxglove.LocationFix` | the sub-satellite point (WGS 84 geodetic, GMST rotation of §5.4) |
//! | `/views/sar_target` | `foxglove.LocationFix` | while the mission machine is in SAR scan: where the body +z axis (the SAR boresight when aligned with nadir) meets the Earth (sphere of mean radius) |
//! | `/views/plot` | `adcs.PlotValues` (`jsonschema`) | Euler angles in LVLH and the Euler pointing and estimation errors in degrees (1-2-3, eq. 141), error angles, wheel momenta (each rotor and the body sum Σ hₗ aₗ), ε, the main mode and sub-machine states |
//!
//! Foxglove recognises a well-known schema by its name with `jsonschema` encoding; the schema
//! texts here list the fields Foxglove's documentation gives for each type (checked in a test).
//! Views are written every [`VIEW_PERIOD_S`] of simulated time (the raw bus messages stay at
//! every step): enough to watch a manoeuvre, and it keeps the views under 10 % of the file.
//!
//! # Conventions
//! A Foxglove transform gives the child frame's pose in its parent: its rotation turns child
//! coordinates into parent ones. The thesis' `A(q̄_BI)` turns inertial into body coordinates, so
//! the `body` rotation in `gci` is the nalgebra quaternion of `q̄_BI` itself (NOTES §2), and in
//! `lvlh` it is `A_LI · A(q̄_BI)ᵀ`.
//!
//! # Limitations
//! - The wings are drawn from the thesis' nominal sizes (4 panels of 219 mm per wing, §3), not
//!   from the scenario's aerodynamic geometry.
//! - Deployment is taken from the scenario (`spacecraft.deployed` and `deploy` events); a
//!   scripted deployment fault is not shown.
//! - The SAR target uses a spherical Earth; the mission machine's index and SAR-scan state are
//!   [`MISSION_MACHINE`] and [`SAR_SCAN_STATE`] (thesis fig. 73).

use crate::engine::StepMessages;
use adcs_attitude::{EulerSequence, attitude_matrix, from_thesis, matrix_to_euler, rotation_angle};
use adcs_environment::constants::R_EARTH_MEAN_M;
use adcs_environment::{Epoch, frames, gmst_rad};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};

/// Significant digits kept in view values: they are for display (the bus messages beside them
/// keep every bit), and rounded numbers compress several times better.
pub const VIEW_DIGITS: i32 = 7;

/// `x` rounded to [`VIEW_DIGITS`] significant digits (non-finite and zero unchanged).
pub fn round_sig(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(VIEW_DIGITS - 1 - x.abs().log10().floor() as i32);
    if !scale.is_finite() || scale == 0.0 {
        return x;
    }
    (x * scale).round() / scale
}

/// Rounds every float of a view message in place ([`round_sig`]).
pub fn round_view(v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(x) = n.as_f64().map(round_sig)
                && let Some(r) = serde_json::Number::from_f64(x)
            {
                *n = r;
            }
        }
        Value::Array(a) => a.iter_mut().for_each(round_view),
        Value::Object(o) => o.values_mut().for_each(round_view),
        _ => {}
    }
}

/// Simulated time between two view messages \[s\].
pub const VIEW_PERIOD_S: f64 = 5.0;
/// Simulated time between two scene updates when nothing changes \[s\] (a scene is also written
/// at every change of deployment or wheel membership).
pub const SCENE_PERIOD_S: f64 = 600.0;
/// Index of the mission-handling machine in `ModeState::sub_states` (thesis fig. 73, machine b).
pub const MISSION_MACHINE: usize = 1;
/// The mission machine's SAR-scan state (thesis fig. 73: 50).
pub const SAR_SCAN_STATE: u32 = 50;

/// Body box, x ahead × y right × z down \[m\] (thesis §3: 890 × 292 × 250 mm).
pub const BODY_SIZE_M: [f64; 3] = [0.890, 0.292, 0.250];
/// One wing: 4 panels of 219 mm (thesis §3 text; table 2 prints 292) along y, the body length
/// along x \[m\].
pub const WING_SPAN_M: f64 = 4.0 * 0.219;
/// Panel thickness drawn \[m\].
const PANEL_THICKNESS_M: f64 = 0.02;

/// What the views need to know about the run beyond the bus messages.
#[derive(Debug, Clone, Default)]
pub struct ViewContext {
    /// Scenario start, Unix nanoseconds.
    pub start_unix_ns: u64,
    /// Steps between two view messages.
    pub every_steps: u64,
    /// Steps between two unchanged scene updates.
    pub scene_every_steps: u64,
    /// Wings deployed at step 0.
    pub deployed_at_start: bool,
    /// Steps of the `deploy` events.
    pub deploy_steps: Vec<u64>,
    /// `(id, name)` of every wheel the scenario knows.
    pub wheel_names: Vec<(u32, String)>,
}

impl ViewContext {
    /// Whether the wings are deployed at step `k`.
    pub fn deployed(&self, k: u64) -> bool {
        self.deployed_at_start || self.deploy_steps.iter().any(|s| *s <= k)
    }

    fn wheel_name(&self, id: u32) -> String {
        self.wheel_names
            .iter()
            .find(|(i, _)| *i == id)
            .map_or_else(|| format!("wheel{id}"), |(_, n)| n.clone())
    }
}

fn time(unix_ns: u64) -> Value {
    json!({"sec": unix_ns / 1_000_000_000, "nsec": unix_ns % 1_000_000_000})
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

fn vec3(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn transform(
    stamp: &Value,
    parent: &str,
    child: &str,
    t: &Vector3<f64>,
    r: &UnitQuaternion<f64>,
) -> Value {
    json!({
        "timestamp": stamp,
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": vec3(t),
        "rotation": quat(r),
    })
}

/// The rotation taking +x onto `axis` (the direction an arrow primitive points), or identity.
pub fn x_onto(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // Antiparallel: half a turn about z.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// The rotation of the LVLH frame in GCI (child → parent), or `None` for a degenerate orbit.
pub fn lvlh_in_gci(
    r_gci_m: &Vector3<f64>,
    v_gci_m_s: &Vector3<f64>,
) -> Option<UnitQuaternion<f64>> {
    let a_li = frames::gci_to_lvlh(r_gci_m, v_gci_m_s)?;
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(a_li.transpose()),
    ))
}

/// The rotation of the body frame in LVLH (child → parent) for the attitude `q_bi`.
pub fn body_in_lvlh(q_bi: &UnitQuaternion<f64>, a_li: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let r = a_li * attitude_matrix(q_bi).transpose();
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// The `foxglove.FrameTransforms` of a step.
pub fn frame_transforms(m: &StepMessages<'_>, unix_ns: u64) -> Option<Value> {
    let stamp = time(unix_ns);
    let t = m.truth;
    let (r, v) = (Vector3::from(t.r_gci_m), Vector3::from(t.v_gci_m_s));
    let a_li = frames::gci_to_lvlh(&r, &v)?;
    let lvlh = lvlh_in_gci(&r, &v)?;
    let mut list = vec![transform(&stamp, "gci", "lvlh", &r, &lvlh)];
    let zero = Vector3::zeros();
    if let Ok(q) = from_thesis(t.q_true_bi) {
        list.push(transform(
            &stamp,
            "lvlh",
            "body",
            &zero,
            &body_in_lvlh(&q, &a_li),
        ));
    }
    if m.attitude.valid & adcs_messages::AttitudeBus::VALID_ESTIMATE != 0
        && let Ok(q) = from_thesis(m.attitude.q_est_bi)
    {
        list.push(transform(
            &stamp,
            "lvlh",
            "body_est",
            &zero,
            &body_in_lvlh(&q, &a_li),
        ));
    }
    for s in m.wheel_status {
        let axis = Vector3::from(s.axis_b);
        if axis.norm() > 0.0 {
            // Wheel frame: z along the spin axis, origin on the axis at a quarter body length.
            let z_onto =
                UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
            list.push(transform(
                &stamp,
                "body",
                &format!("wheel_{}", s.wheel_id),
                &(axis.normalize() * 0.1),
                &z_onto,
            ));
        }
    }
    Some(json!({"transforms": list}))
}

fn cube(position: [f64; 3], size: [f64; 3], rgba: [f64; 4]) -> Value {
    json!({
        "pose": {"position": {"x": position[0], "y": position[1], "z": position[2]},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "size": {"x": size[0], "y": size[1], "z": size[2]},
        "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]},
    })
}

/// The `foxglove.SceneUpdate` of the spacecraft at step `k`: body, wings, wheel axes (`axes`:
/// `(id, axis, node on the bus)`).
pub fn scene(ctx: &ViewContext, k: u64, unix_ns: u64, axes: &[(u32, [f64; 3], bool)]) -> Value {
    let [lx, ly, lz] = BODY_SIZE_M;
    let panel = [0.20, 0.25, 0.55, 1.0];
    let mut cubes = vec![cube([0.0; 3], BODY_SIZE_M, [0.75, 0.75, 0.72, 1.0])];
    if ctx.deployed(k) {
        // Deployed: each wing spans y from the body side outwards, in the x-y plane.
        for side in [-1.0, 1.0] {
            cubes.push(cube(
                [0.0, side * (ly / 2.0 + WING_SPAN_M / 2.0), 0.0],
                [lx, WING_SPAN_M, PANEL_THICKNESS_M],
                panel,
            ));
        }
    } else {
        // Stowed: folded flat against the ±y faces.
        for side in [-1.0, 1.0] {
            cubes.push(cube(
                [0.0, side * (ly / 2.0 + PANEL_THICKNESS_M / 2.0), 0.0],
                [lx, PANEL_THICKNESS_M, lz],
                panel,
            ));
        }
    }
    let arrows: Vec<Value> = axes
        .iter()
        .filter(|(_, a, _)| Vector3::from(*a).norm() > 0.0)
        .map(|(_, a, on)| {
            let color = if *on {
                json!({"r": 0.9, "g": 0.4, "b": 0.1, "a": 1.0})
            } else {
                json!({"r": 0.5, "g": 0.5, "b": 0.5, "a": 0.6})
            };
            json!({
                "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                         "orientation": quat(&x_onto(&Vector3::from(*a)))},
                "shaft_length": 0.45, "shaft_diameter": 0.015,
                "head_length": 0.08, "head_diameter": 0.04,
                "color": color,
            })
        })
        .collect();
    let texts: Vec<Value> = axes
        .iter()
        .map(|(id, a, _)| {
            let p = Vector3::from(*a) * 0.6;
            json!({
                "pose": {"position": vec3(&p), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                "billboard": true, "font_size": 14.0, "scale_invariant": true,
                "color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0},
                "text": ctx.wheel_name(*id),
            })
        })
        .collect();
    json!({
        "deletions": [],
        "entities": [{
            "timestamp": time(unix_ns),
            "frame_id": "body",
            "id": "spacecraft",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": true,
            "metadata": [{"key": "deployed", "value": ctx.deployed(k).to_string()}],
            "arrows": arrows, "cubes": cubes, "spheres": [], "cylinders": [], "lines": [],
            "triangles": [], "texts": texts, "models": [],
        }],
    })
}

fn location_fix(unix_ns: u64, frame: &str, lat_deg: f64, lon_deg: f64, alt_m: f64) -> Value {
    let covariance = [0.0f64; 9];
    json!({
        "timestamp": time(unix_ns),
        "frame_id": frame,
        "latitude": lat_deg,
        "longitude": lon_deg,
        "altitude": alt_m,
        "position_covariance": covariance,
        "position_covariance_type": 0,
    })
}

/// GCI → ECEF at `unix_ns` (GMST rotation).
fn gmst_at(unix_ns: u64) -> f64 {
    gmst_rad(&Epoch::from_unix_seconds(unix_ns as f64 * 1e-9))
}

/// The sub-satellite point as a `foxglove.LocationFix` (geodetic, altitude above WGS 84).
pub fn ground_track(r_gci_m: &Vector3<f64>, unix_ns: u64) -> Value {
    let geo = frames::ecef_to_geodetic(&frames::gci_to_ecef_position(r_gci_m, gmst_at(unix_ns)));
    location_fix(
        unix_ns,
        "ground_track",
        geo.lat_rad.to_degrees(),
        geo.lon_rad.to_degrees(),
        geo.alt_m,
    )
}

/// Where the ray from `r_gci_m` along `d_gci` (unit) first meets a sphere of radius `radius_m`.
pub fn ray_sphere(
    r_gci_m: &Vector3<f64>,
    d_gci: &Vector3<f64>,
    radius_m: f64,
) -> Option<Vector3<f64>> {
    // |r + s d|² = R²: s² + 2 (r·d) s + |r|² − R² = 0, the smaller positive root.
    let b = r_gci_m.dot(d_gci);
    let c = r_gci_m.norm_squared() - radius_m * radius_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = -b - disc.sqrt();
    (s > 0.0).then(|| r_gci_m + d_gci * s)
}

/// The point the body +z axis looks at, as a `foxglove.LocationFix`, or `None` if it misses the
/// Earth.
pub fn sar_target(
    r_gci_m: &Vector3<f64>,
    q_bi: &UnitQuaternion<f64>,
    unix_ns: u64,
) -> Option<Value> {
    // The nalgebra quaternion of q̄_BI turns body coordinates into inertial ones (NOTES §2).
    let boresight = q_bi * Vector3::z();
    let p = ray_sphere(r_gci_m, &boresight, R_EARTH_MEAN_M)?;
    let e = frames::gci_to_ecef_position(&p, gmst_at(unix_ns));
    let lat = (e.z / e.norm()).asin();
    let lon = e.y.atan2(e.x);
    Some(location_fix(
        unix_ns,
        "sar_target",
        lat.to_degrees(),
        lon.to_degrees(),
        0.0,
    ))
}

/// 1-2-3 Euler angles of `A(q) A(q_ref)ᵀ` (the attitude `q` relative to `q_ref`) \[deg\].
fn euler_error_deg(q: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> [f64; 3] {
    matrix_to_euler(
        EulerSequence::S123,
        &(attitude_matrix(q) * attitude_matrix(q_ref).transpose()),
    )
    .map(f64::to_degrees)
}

/// The `adcs.PlotValues` of a step.
pub fn plot_values(ctx: &ViewContext, m: &StepMessages<'_>) -> Value {
    let t = m.truth;
    let a = m.attitude;
    let q_true = from_thesis(t.q_true_bi).ok();
    let (r, v) = (Vector3::from(t.r_gci_m), Vector3::from(t.v_gci_m_s));
    let euler_lvlh =
        q_true.map(|q| crate::summary::euler123_in_lvlh_rad(&q, &r, &v).map(f64::to_degrees));
    let rel = |key: [f64; 4], bit: u32| -> (Option<[f64; 3]>, Option<f64>) {
        match (
            q_true,
            (a.valid & bit != 0)
                .then(|| from_thesis(key).ok())
                .flatten(),
        ) {
            (Some(q), Some(r)) => (
                Some(euler_error_deg(&q, &r)),
                Some(rotation_angle(&(r.inverse() * q)).to_degrees()),
            ),
            _ => (None, None),
        }
    };
    let (pointing_euler, pointing) =
        rel(a.q_desired_bi, adcs_messages::AttitudeBus::VALID_REFERENCE);
    let (estimation_euler, estimation) =
        rel(a.q_est_bi, adcs_messages::AttitudeBus::VALID_ESTIMATE);
    let mut momenta = serde_json::Map::new();
    for w in m.wheel_telemetry {
        momenta.insert(ctx.wheel_name(w.wheel_id), json!(w.momentum_nms));
    }
    // Σ hₗ aₗ over the wheel nodes' reports, in id order.
    let h_body = m.wheel_status.iter().fold(Vector3::zeros(), |acc, s| {
        acc + Vector3::from(s.axis_b) * s.momentum_nms
    });
    json!({
        "t_s": t.t_ns as f64 * 1e-9,
        "euler_lvlh_deg": euler_lvlh,
        "pointing_error_euler_deg": pointing_euler,
        "pointing_error_deg": pointing,
        "estimation_error_euler_deg": estimation_euler,
        "estimation_error_deg": estimation,
        "rate_deg_s": t.omega_true_b_rad_s.map(f64::to_degrees),
        "wheel_momentum_nms": momenta,
        "wheel_momentum_body_nms": [h_body.x, h_body.y, h_body.z],
        "epsilon": a.epsilon,
        "main_mode": m.modes.main_mode,
        "sub_states": m.modes.sub_states,
        "eclipse": t.eclipse,
    })
}

/// The JSON schema of `adcs.PlotValues`.
pub fn plot_values_schema() -> Value {
    let num = json!({"type": "number"});
    let vec3 = json!({"type": "array", "items": {"type": "number"}});
    json!({
        "title": "adcs.PlotValues",
        "type": "object",
        "properties": {
            "t_s": num, "euler_lvlh_deg": vec3, "pointing_error_euler_deg": vec3,
            "pointing_error_deg": num, "estimation_error_euler_deg": vec3,
            "estimation_error_deg": num, "rate_deg_s": vec3,
            "wheel_momentum_nms": {"type": "object", "additionalProperties": num},
            "wheel_momentum_body_nms": vec3, "epsilon": num,
            "main_mode": {"type": "integer"},
            "sub_states": {"type": "array", "items": {"type": "integer"}},
            "eclipse": {"type": "integer"},
        },
    })
}

/// A compact JSON schema of a Foxglove well-known type: its top-level fields (Foxglove decodes
/// the type by its name; the schema documents it for other tools).
pub fn foxglove_schema(name: &str) -> Value {
    let fields: &[&str] = match name {
        "foxglove.FrameTransforms" => &["transforms"],
        "foxglove.SceneUpdate" => &["deletions", "entities"],
        "foxglove.LocationFix" => LOCATION_FIX_FIELDS,
        _ => &[],
    };
    let props: serde_json::Map<String, Value> =
        fields.iter().map(|f| (f.to_string(), json!({}))).collect();
    json!({"title": name, "type": "object", "properties": props})
}

/// `foxglove.LocationFix` fields (Foxglove schema documentation).
const LOCATION_FIX_FIELDS: &[&str] = &[
    "timestamp",
    "frame_id",
    "latitude",
    "longitude",
    "altitude",
    "position_covariance",
    "position_covariance_type",
];

#[cfg(test)]
mod tests {
    use super::*;
    use adcs_messages::{AttitudeBus, DipoleCommand, ModeState, SensorFrame, Truth};
    use approx::assert_relative_eq;

    // Fields of the Foxglove schemas, from Foxglove's message-schema documentation (FrameTransform,
    // SceneEntity, CubePrimitive, ArrowPrimitive, LocationFix), not from this module.
    const FRAME_TRANSFORM: &[&str] = &[
        "timestamp",
        "parent_frame_id",
        "child_frame_id",
        "translation",
        "rotation",
    ];
    const SCENE_ENTITY: &[&str] = &[
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ];
    const CUBE: &[&str] = &["pose", "size", "color"];
    const ARROW: &[&str] = &[
        "pose",
        "shaft_length",
        "shaft_diameter",
        "head_length",
        "head_diameter",
        "color",
    ];
    const LOCATION_FIX: &[&str] = &[
        "timestamp",
        "frame_id",
        "latitude",
        "longitude",
        "altitude",
        "position_covariance",
        "position_covariance_type",
    ];

    fn keys(v: &Value) -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    }
    fn sorted(s: &[&str]) -> Vec<String> {
        let mut k: Vec<String> = s.iter().map(|x| x.to_string()).collect();
        k.sort();
        k
    }

    /// A circular equatorial orbit state: r along x, v along y.
    fn orbit() -> (Vector3<f64>, Vector3<f64>) {
        (
            Vector3::new(6_878_137.0, 0.0, 0.0),
            Vector3::new(0.0, 7612.6, 0.0),
        )
    }

    fn lvlh_attitude(r: &Vector3<f64>, v: &Vector3<f64>, roll_rad: f64) -> UnitQuaternion<f64> {
        // Body = LVLH rotated by `roll` about x: A_BI = R_x(roll)ᵀ-passive · A_LI.
        let a_li = frames::gci_to_lvlh(r, v).unwrap();
        let a_bl = Rotation3::from_axis_angle(&Vector3::x_axis(), roll_rad)
            .matrix()
            .transpose();
        let a_bi = a_bl * a_li;
        // The nalgebra quaternion is body → inertial: the transpose of A_BI.
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(a_bi.transpose()))
    }

    #[test]
    fn body_in_lvlh_is_the_roll_commanded() {
        let (r, v) = orbit();
        let a_li = frames::gci_to_lvlh(&r, &v).unwrap();
        let aligned = body_in_lvlh(&lvlh_attitude(&r, &v, 0.0), &a_li);
        assert_relative_eq!(aligned.angle(), 0.0, epsilon = 1e-12);
        let rolled = body_in_lvlh(&lvlh_attitude(&r, &v, 30f64.to_radians()), &a_li);
        // A 30° roll: the quaternion (sin 15°, 0, 0, cos 15°) up to sign.
        let s = rolled.w.signum();
        assert_relative_eq!(rolled.i * s, 15f64.to_radians().sin(), epsilon = 1e-12);
        assert_relative_eq!(rolled.w * s, 15f64.to_radians().cos(), epsilon = 1e-12);
        // LVLH z (nadir) expressed in GCI is −r̂.
        let z_gci = lvlh_in_gci(&r, &v).unwrap() * Vector3::z();
        assert_relative_eq!(z_gci, -r.normalize(), epsilon = 1e-12);
    }

    #[test]
    fn the_sar_target_sits_at_the_off_nadir_ground_distance() {
        let (r, v) = orbit();
        let rm = R_EARTH_MEAN_M;
        let h = r.norm() - rm;
        let eta = 30f64.to_radians();
        let q = lvlh_attitude(&r, &v, eta);
        let p = ray_sphere(&r, &(q * Vector3::z()), rm).unwrap();
        // Spherical-Earth geometry: Earth central angle λ = asin((R+h)/R · sin η) − η.
        let lambda = ((rm + h) / rm * eta.sin()).asin() - eta;
        assert_relative_eq!(p.norm(), rm, epsilon = 1e-6);
        assert_relative_eq!(
            p.normalize().dot(&r.normalize()).acos(),
            lambda,
            epsilon = 1e-9
        );
        // Nadir pointing looks straight down.
        let nadir = ray_sphere(&r, &(lvlh_attitude(&r, &v, 0.0) * Vector3::z()), rm).unwrap();
        assert_relative_eq!(nadir, r.normalize() * rm, epsilon = 1e-6);
        // Pointing away from the Earth misses it.
        assert!(ray_sphere(&r, &r.normalize(), rm).is_none());
    }

    #[test]
    fn an_arrow_points_along_its_axis() {
        for a in [[0.866, 0.0, 0.5], [-1.0, 0.0, 0.0], [0.0, -0.866, 0.5]] {
            let axis = Vector3::from(a).normalize();
            assert_relative_eq!(x_onto(&axis) * Vector3::x(), axis, epsilon = 1e-12);
        }
    }

    #[test]
    fn the_ground_track_of_a_point_on_the_prime_meridian() {
        // A point on the equator at the sidereal angle GMST lies on the prime meridian.
        let unix = 1_562_846_400_000_000_000u64; // 2019-07-11T12:00:00Z
        let g = gmst_at(unix);
        let r = Vector3::new(g.cos(), g.sin(), 0.0) * 6_878_137.0;
        let fix = ground_track(&r, unix);
        assert_relative_eq!(fix["latitude"].as_f64().unwrap(), 0.0, epsilon = 1e-9);
        assert_relative_eq!(fix["longitude"].as_f64().unwrap(), 0.0, epsilon = 1e-9);
        assert_relative_eq!(fix["altitude"].as_f64().unwrap(), 500_000.0, epsilon = 1e-3);
        assert_eq!(keys(&fix), sorted(LOCATION_FIX));
    }

    #[test]
    fn views_carry_the_foxglove_field_names() {
        let (r, v) = orbit();
        let q = lvlh_attitude(&r, &v, 0.0);
        let truth = Truth {
            r_gci_m: r.into(),
            v_gci_m_s: v.into(),
            q_true_bi: adcs_attitude::to_thesis(&q),
            ..Default::default()
        };
        let attitude = AttitudeBus {
            q_est_bi: adcs_attitude::to_thesis(&q),
            q_desired_bi: adcs_attitude::to_thesis(&q),
            valid: AttitudeBus::VALID_ESTIMATE | AttitudeBus::VALID_REFERENCE,
            ..Default::default()
        };
        let status = [adcs_messages::WheelStatus {
            wheel_id: 1,
            axis_b: [0.0, 0.0, 1.0],
            momentum_nms: 0.1,
            ..Default::default()
        }];
        let m = StepMessages {
            step: 0,
            sensors: &SensorFrame::default(),
            truth: &truth,
            attitude: &attitude,
            modes: &ModeState::default(),
            wheel_telemetry: &[],
            wheel_commands: &[],
            wheel_status: &status,
            dipole: &DipoleCommand::default(),
            membership: &[],
        };
        let ctx = ViewContext::default();
        let tf = frame_transforms(&m, 0).unwrap();
        let list = tf["transforms"].as_array().unwrap();
        assert_eq!(
            list.len(),
            4,
            "gci→lvlh, lvlh→body, lvlh→body_est, body→wheel_1"
        );
        for t in list {
            assert_eq!(keys(t), sorted(FRAME_TRANSFORM));
        }
        let sc = scene(&ctx, 0, 0, &[(1, [0.0, 0.0, 1.0], true)]);
        let e = &sc["entities"][0];
        assert_eq!(keys(e), sorted(SCENE_ENTITY));
        assert_eq!(keys(&e["cubes"][0]), sorted(CUBE));
        assert_eq!(keys(&e["arrows"][0]), sorted(ARROW));
        let p = plot_values(&ctx, &m);
        assert_relative_eq!(
            p["pointing_error_deg"].as_f64().unwrap(),
            0.0,
            epsilon = 1e-9
        );
        assert_relative_eq!(p["wheel_momentum_body_nms"][2].as_f64().unwrap(), 0.1);
        for k in keys(&p) {
            assert!(plot_values_schema()["properties"].get(&k).is_some(), "{k}");
        }
    }

    #[test]
    fn view_values_keep_seven_significant_digits() {
        assert_eq!(round_sig(0.123_456_789_1), 0.123_456_8);
        assert_eq!(round_sig(-6_878_137.456), -6_878_137.0);
        assert_eq!(round_sig(1.234_567_89e-7), 1.234_568e-7);
        assert_eq!(round_sig(0.0), 0.0);
        let mut v = serde_json::json!({"a": [1.000_000_04, 2], "b": {"c": 1.234_567_891_2}});
        round_view(&mut v);
        assert_eq!(v, serde_json::json!({"a": [1.0, 2], "b": {"c": 1.234_568}}));
    }

    #[test]
    fn wings_fold_and_unfold_with_the_scenario() {
        let ctx = ViewContext {
            deployed_at_start: false,
            deploy_steps: vec![10],
            ..Default::default()
        };
        let span_y = |k: u64| {
            scene(&ctx, k, 0, &[])["entities"][0]["cubes"][1]["size"]["y"]
                .as_f64()
                .unwrap()
        };
        assert_relative_eq!(span_y(9), PANEL_THICKNESS_M);
        assert_relative_eq!(span_y(10), WING_SPAN_M);
    }
}
