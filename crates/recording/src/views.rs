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
//! texts here list the fields Foxglove's documentation gives for each type (checked in a test),
//! and a test reads every view into the Foxglove SDK's typed message (`foxglove::messages`).
//!
//! # JSON, not the SDK's protobuf
//! Measured with `crates/live/examples/view_encodings.rs` (the same recording rewritten with the
//! recorder's options, `tf`, `scene` and the location fixes as the SDK's protobuf messages):
//! mission (default recording) 16 386 140 B in JSON, 16 650 464 B in protobuf (+1.6 %; the
//! views 29.0 MB → 15.1 MB before compression); roll30 1 311 629 B → 1 313 954 B (+0.2 %).
//! Values rounded to [`VIEW_DIGITS`] digits compress better as text than as 8-byte doubles, so
//! the recording would grow, and every reader of views (report, export, the Python reader)
//! would need protobuf. The views stay JSON; the live view serves the same bytes.
//! Views are written every [`VIEW_PERIOD_S`](adcs_scenario::recording::VIEW_PERIOD_S) of simulated time by default (the raw bus messages
//! stay at every step): enough to watch a manoeuvre. Runs longer than [`LONG_RUN_S`](adcs_scenario::recording::LONG_RUN_S) write them
//! every [`LONG_RUN_VIEW_PERIOD_S`](adcs_scenario::recording::LONG_RUN_VIEW_PERIOD_S) (`[recording] view_period_s` chooses any period): they are
//! derived for display, never replayed, and an orbit of 95 min is still drawn with 570 points.
//!
//! # Cost
//! Each view is written straight into a reused byte buffer by a small JSON writer ([`Json`]):
//! no `serde_json::Value` tree, no per-value allocation. Floats are rounded to [`VIEW_DIGITS`]
//! significant digits and printed by `ryu` (through `serde_json`), as before.
//!
//! # Conventions
//! A Foxglove transform gives the child frame's pose in its parent: its rotation turns child
//! coordinates into parent ones. The thesis' `A(q̄_BI)` turns inertial into body coordinates, so
//! the `body` rotation in `gci` is the nalgebra quaternion of `q̄_BI` itself (docs/design-notes.md §2), and in
//! `lvlh` it is `A_LI · A(q̄_BI)ᵀ`.
//!
//! # Limitations
//! - The wings are drawn from the thesis' nominal sizes (4 panels of 219 mm per wing, §3), not
//!   from the scenario's aerodynamic geometry.
//! - Deployment is taken from the scenario (`spacecraft.deployed` and `deploy` events); a
//!   scripted deployment fault is not shown.
//! - The SAR target uses a spherical Earth; the mission machine's index and SAR-scan state are
//!   [`MISSION_MACHINE`] and [`SAR_SCAN_STATE`] (thesis fig. 73).

use adcs_attitude::{EulerSequence, attitude_matrix, from_thesis, matrix_to_euler, rotation_angle};
use adcs_environment::constants::R_EARTH_MEAN_M;
use adcs_environment::{Epoch, frames, gmst_rad};
use adcs_runtime::StepMessages;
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

    /// Writes the name of wheel `id` (`wheelID` when the scenario does not name it).
    fn wheel_name(&self, j: &mut Json<'_>, id: u32) {
        match self.wheel_names.iter().find(|(i, _)| *i == id) {
            Some((_, n)) => {
                j.str(n);
            }
            None => {
                j.raw_value(format_args!("\"wheel{id}\""));
            }
        }
    }
}

/// A JSON writer appending to a byte buffer: commas are placed automatically, floats are rounded
/// to [`VIEW_DIGITS`] significant digits ([`round_sig`]); non-finite floats are `null`.
pub struct Json<'a> {
    out: &'a mut Vec<u8>,
    /// No value written yet in the current object or array (or a key was just written).
    first: bool,
}

impl<'a> Json<'a> {
    /// A writer appending to `out`.
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        Self { out, first: true }
    }

    fn sep(&mut self) {
        if !self.first {
            self.out.push(b',');
        }
        self.first = false;
    }

    /// Opens an object (as a value).
    pub fn obj(&mut self) -> &mut Self {
        self.sep();
        self.out.push(b'{');
        self.first = true;
        self
    }

    /// Opens an array (as a value).
    pub fn arr(&mut self) -> &mut Self {
        self.sep();
        self.out.push(b'[');
        self.first = true;
        self
    }

    /// Closes an object.
    pub fn end_obj(&mut self) -> &mut Self {
        self.out.push(b'}');
        self.first = false;
        self
    }

    /// Closes an array.
    pub fn end_arr(&mut self) -> &mut Self {
        self.out.push(b']');
        self.first = false;
        self
    }

    /// Writes an object key (a plain identifier: no escaping needed); the next value is its value.
    pub fn key(&mut self, k: &str) -> &mut Self {
        self.sep();
        self.out.push(b'"');
        self.out.extend_from_slice(k.as_bytes());
        self.out.extend_from_slice(b"\":");
        self.first = true;
        self
    }

    /// Writes a float, rounded.
    pub fn f(&mut self, x: f64) -> &mut Self {
        self.sep();
        let r = round_sig(x);
        // `serde_json` prints the shortest round-trip form (ryu) and `null` for a non-finite
        // value; writing into a `Vec` cannot fail.
        let _ = serde_json::to_writer(&mut *self.out, &r);
        self
    }

    /// Writes an unsigned integer.
    pub fn u(&mut self, x: u64) -> &mut Self {
        self.raw_value(format_args!("{x}"))
    }

    /// Writes a boolean.
    pub fn b(&mut self, x: bool) -> &mut Self {
        self.raw_value(format_args!("{x}"))
    }

    /// Writes a string, escaped.
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.sep();
        let _ = serde_json::to_writer(&mut *self.out, s);
        self
    }

    /// Writes `null`.
    pub fn null(&mut self) -> &mut Self {
        self.raw_value(format_args!("null"))
    }

    /// Writes an already formatted value.
    fn raw_value(&mut self, v: std::fmt::Arguments<'_>) -> &mut Self {
        use std::io::Write as _;
        self.sep();
        let _ = self.out.write_fmt(v);
        self
    }

    /// `key: x` for a float.
    pub fn kf(&mut self, k: &str, x: f64) -> &mut Self {
        self.key(k).f(x)
    }

    /// `key: [x…]` for floats.
    pub fn kfs(&mut self, k: &str, xs: &[f64]) -> &mut Self {
        self.key(k).arr();
        for x in xs {
            self.f(*x);
        }
        self.end_arr()
    }

    /// `key: {"x":…, "y":…, "z":…}`.
    fn kxyz(&mut self, k: &str, v: [f64; 3]) -> &mut Self {
        self.key(k)
            .obj()
            .kf("x", v[0])
            .kf("y", v[1])
            .kf("z", v[2])
            .end_obj()
    }

    /// `key: {"x","y","z","w"}` of a quaternion.
    fn kquat(&mut self, k: &str, q: &UnitQuaternion<f64>) -> &mut Self {
        self.key(k)
            .obj()
            .kf("x", q.i)
            .kf("y", q.j)
            .kf("z", q.k)
            .kf("w", q.w)
            .end_obj()
    }

    /// `key: {"sec", "nsec"}` of a Unix time.
    fn ktime(&mut self, k: &str, unix_ns: u64) -> &mut Self {
        self.key(k)
            .obj()
            .key("sec")
            .u(unix_ns / 1_000_000_000)
            .key("nsec")
            .u(unix_ns % 1_000_000_000)
            .end_obj()
    }

    /// `key: {"r","g","b","a"}`.
    fn kcolor(&mut self, k: &str, c: [f64; 4]) -> &mut Self {
        self.key(k)
            .obj()
            .kf("r", c[0])
            .kf("g", c[1])
            .kf("b", c[2])
            .kf("a", c[3])
            .end_obj()
    }
}

/// One `foxglove.FrameTransform`.
fn transform(
    j: &mut Json<'_>,
    unix_ns: u64,
    parent: &str,
    child: std::fmt::Arguments<'_>,
    t: &Vector3<f64>,
    r: &UnitQuaternion<f64>,
) {
    j.obj()
        .ktime("timestamp", unix_ns)
        .key("parent_frame_id")
        .str(parent)
        .key("child_frame_id")
        .raw_value(format_args!("\"{child}\""))
        .kxyz("translation", [t.x, t.y, t.z])
        .kquat("rotation", r)
        .end_obj();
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

/// Writes the `foxglove.FrameTransforms` of a step into `out`; `false` (nothing written) for a
/// degenerate orbit.
pub fn frame_transforms(out: &mut Vec<u8>, m: &StepMessages<'_>, unix_ns: u64) -> bool {
    let t = m.truth;
    let (r, v) = (Vector3::from(t.r_gci_m), Vector3::from(t.v_gci_m_s));
    let (Some(a_li), Some(lvlh)) = (frames::gci_to_lvlh(&r, &v), lvlh_in_gci(&r, &v)) else {
        return false;
    };
    let mut j = Json::new(out);
    j.obj().key("transforms").arr();
    transform(&mut j, unix_ns, "gci", format_args!("lvlh"), &r, &lvlh);
    let zero = Vector3::zeros();
    if let Ok(q) = from_thesis(t.q_true_bi) {
        let b = body_in_lvlh(&q, &a_li);
        transform(&mut j, unix_ns, "lvlh", format_args!("body"), &zero, &b);
    }
    if m.attitude.valid & adcs_messages::AttitudeBus::VALID_ESTIMATE != 0
        && let Ok(q) = from_thesis(m.attitude.q_est_bi)
    {
        let b = body_in_lvlh(&q, &a_li);
        transform(&mut j, unix_ns, "lvlh", format_args!("body_est"), &zero, &b);
    }
    for s in m.wheel_status {
        let axis = Vector3::from(s.axis_b);
        if axis.norm() > 0.0 {
            // Wheel frame: z along the spin axis, origin on the axis at a quarter body length.
            let z_onto =
                UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
            let id = s.wheel_id;
            let origin = axis.normalize() * 0.1;
            transform(
                &mut j,
                unix_ns,
                "body",
                format_args!("wheel_{id}"),
                &origin,
                &z_onto,
            );
        }
    }
    j.end_arr().end_obj();
    true
}

fn cube(j: &mut Json<'_>, position: [f64; 3], size: [f64; 3], rgba: [f64; 4]) {
    j.obj()
        .key("pose")
        .obj()
        .kxyz("position", position)
        .kquat("orientation", &UnitQuaternion::identity())
        .end_obj()
        .kxyz("size", size)
        .kcolor("color", rgba)
        .end_obj();
}

/// Writes the `foxglove.SceneUpdate` of the spacecraft at step `k` into `out`: body, wings,
/// wheel axes (`axes`: `(id, axis, node on the bus)`).
pub fn scene(
    out: &mut Vec<u8>,
    ctx: &ViewContext,
    k: u64,
    unix_ns: u64,
    axes: &[(u32, [f64; 3], bool)],
) {
    let [lx, ly, lz] = BODY_SIZE_M;
    let panel = [0.20, 0.25, 0.55, 1.0];
    let deployed = ctx.deployed(k);
    let mut j = Json::new(out);
    j.obj().key("deletions").arr().end_arr();
    j.key("entities").arr().obj();
    j.ktime("timestamp", unix_ns)
        .key("frame_id")
        .str("body")
        .key("id")
        .str("spacecraft")
        .key("lifetime")
        .obj()
        .key("sec")
        .u(0)
        .key("nsec")
        .u(0)
        .end_obj()
        .key("frame_locked")
        .b(true);
    j.key("metadata")
        .arr()
        .obj()
        .key("key")
        .str("deployed")
        .key("value")
        .str(if deployed { "true" } else { "false" })
        .end_obj()
        .end_arr();
    j.key("arrows").arr();
    for (_, a, on) in axes {
        let axis = Vector3::from(*a);
        if axis.norm() > 0.0 {
            let color = if *on {
                [0.9, 0.4, 0.1, 1.0]
            } else {
                [0.5, 0.5, 0.5, 0.6]
            };
            j.obj()
                .key("pose")
                .obj()
                .kxyz("position", [0.0; 3])
                .kquat("orientation", &x_onto(&axis))
                .end_obj()
                .kf("shaft_length", 0.45)
                .kf("shaft_diameter", 0.015)
                .kf("head_length", 0.08)
                .kf("head_diameter", 0.04)
                .kcolor("color", color)
                .end_obj();
        }
    }
    j.end_arr();
    j.key("cubes").arr();
    cube(&mut j, [0.0; 3], BODY_SIZE_M, [0.75, 0.75, 0.72, 1.0]);
    for side in [-1.0, 1.0] {
        if deployed {
            // Deployed: each wing spans y from the body side outwards, in the x-y plane.
            cube(
                &mut j,
                [0.0, side * (ly / 2.0 + WING_SPAN_M / 2.0), 0.0],
                [lx, WING_SPAN_M, PANEL_THICKNESS_M],
                panel,
            );
        } else {
            // Stowed: folded flat against the ±y faces.
            cube(
                &mut j,
                [0.0, side * (ly / 2.0 + PANEL_THICKNESS_M / 2.0), 0.0],
                [lx, PANEL_THICKNESS_M, lz],
                panel,
            );
        }
    }
    j.end_arr();
    for key in ["spheres", "cylinders", "lines", "triangles"] {
        j.key(key).arr().end_arr();
    }
    j.key("texts").arr();
    for (id, a, _) in axes {
        let p = Vector3::from(*a) * 0.6;
        j.obj()
            .key("pose")
            .obj()
            .kxyz("position", [p.x, p.y, p.z])
            .kquat("orientation", &UnitQuaternion::identity())
            .end_obj()
            .key("billboard")
            .b(true)
            .kf("font_size", 14.0)
            .key("scale_invariant")
            .b(true)
            .kcolor("color", [1.0; 4])
            .key("text");
        ctx.wheel_name(&mut j, *id);
        j.end_obj();
    }
    j.end_arr();
    j.key("models").arr().end_arr();
    j.end_obj().end_arr().end_obj();
}

fn location_fix(
    out: &mut Vec<u8>,
    unix_ns: u64,
    frame: &str,
    lat_deg: f64,
    lon_deg: f64,
    alt_m: f64,
) {
    let mut j = Json::new(out);
    j.obj()
        .ktime("timestamp", unix_ns)
        .key("frame_id")
        .str(frame)
        .kf("latitude", lat_deg)
        .kf("longitude", lon_deg)
        .kf("altitude", alt_m)
        .kfs("position_covariance", &[0.0; 9])
        .key("position_covariance_type")
        .u(0)
        .end_obj();
}

/// GCI → ECEF at `unix_ns` (GMST rotation).
fn gmst_at(unix_ns: u64) -> f64 {
    gmst_rad(&Epoch::from_unix_seconds(unix_ns as f64 * 1e-9))
}

/// Writes the sub-satellite point as a `foxglove.LocationFix` (geodetic, altitude above WGS 84)
/// into `out`.
pub fn ground_track(out: &mut Vec<u8>, r_gci_m: &Vector3<f64>, unix_ns: u64) {
    let geo = frames::ecef_to_geodetic(&frames::gci_to_ecef_position(r_gci_m, gmst_at(unix_ns)));
    location_fix(
        out,
        unix_ns,
        "ground_track",
        geo.lat_rad.to_degrees(),
        geo.lon_rad.to_degrees(),
        geo.alt_m,
    );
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

/// Writes the point the body +z axis looks at as a `foxglove.LocationFix` into `out`; `false`
/// (nothing written) if it misses the Earth.
pub fn sar_target(
    out: &mut Vec<u8>,
    r_gci_m: &Vector3<f64>,
    q_bi: &UnitQuaternion<f64>,
    unix_ns: u64,
) -> bool {
    // The nalgebra quaternion of q̄_BI turns body coordinates into inertial ones (docs/design-notes.md §2).
    let boresight = q_bi * Vector3::z();
    let Some(p) = ray_sphere(r_gci_m, &boresight, R_EARTH_MEAN_M) else {
        return false;
    };
    let e = frames::gci_to_ecef_position(&p, gmst_at(unix_ns));
    let lat = (e.z / e.norm()).asin();
    let lon = e.y.atan2(e.x);
    location_fix(
        out,
        unix_ns,
        "sar_target",
        lat.to_degrees(),
        lon.to_degrees(),
        0.0,
    );
    true
}

/// 1-2-3 Euler angles of `A(q) A(q_ref)ᵀ` (the attitude `q` relative to `q_ref`) \[deg\].
fn euler_error_deg(q: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> [f64; 3] {
    matrix_to_euler(
        EulerSequence::S123,
        &(attitude_matrix(q) * attitude_matrix(q_ref).transpose()),
    )
    .map(f64::to_degrees)
}

/// Writes the `adcs.PlotValues` of a step into `out`.
pub fn plot_values(out: &mut Vec<u8>, ctx: &ViewContext, m: &StepMessages<'_>) {
    let t = m.truth;
    let a = m.attitude;
    let q_true = from_thesis(t.q_true_bi).ok();
    let (r, v) = (Vector3::from(t.r_gci_m), Vector3::from(t.v_gci_m_s));
    let euler_lvlh = q_true
        .map(|q| adcs_metrics::summary::euler123_in_lvlh_rad(&q, &r, &v).map(f64::to_degrees));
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
    // Σ hₗ aₗ over the wheel nodes' reports, in id order.
    let h_body = m.wheel_status.iter().fold(Vector3::zeros(), |acc, s| {
        acc + Vector3::from(s.axis_b) * s.momentum_nms
    });
    let mut j = Json::new(out);
    let opt3 = |j: &mut Json<'_>, k: &str, x: Option<[f64; 3]>| match x {
        Some(x) => {
            j.kfs(k, &x);
        }
        None => {
            j.key(k).null();
        }
    };
    let opt = |j: &mut Json<'_>, k: &str, x: Option<f64>| match x {
        Some(x) => {
            j.kf(k, x);
        }
        None => {
            j.key(k).null();
        }
    };
    j.obj().kf("t_s", t.t_ns as f64 * 1e-9);
    opt3(&mut j, "euler_lvlh_deg", euler_lvlh);
    opt3(&mut j, "pointing_error_euler_deg", pointing_euler);
    opt(&mut j, "pointing_error_deg", pointing);
    opt3(&mut j, "estimation_error_euler_deg", estimation_euler);
    opt(&mut j, "estimation_error_deg", estimation);
    j.kfs("rate_deg_s", &t.omega_true_b_rad_s.map(f64::to_degrees));
    // Keyed by wheel name; the names are the scenario's (unique, checked by the scenario).
    j.key("wheel_momentum_nms").obj();
    for w in m.wheel_telemetry {
        // A key is a string value followed by `:`; names are escaped like any string.
        j.sep();
        j.first = true;
        ctx.wheel_name(&mut j, w.wheel_id);
        j.out.push(b':');
        j.first = true;
        j.f(w.momentum_nms);
    }
    j.end_obj();
    j.kfs("wheel_momentum_body_nms", &[h_body.x, h_body.y, h_body.z])
        .kf("epsilon", a.epsilon)
        .key("main_mode")
        .u(u64::from(m.modes.main_mode));
    j.key("sub_states").arr();
    for s in m.modes.sub_states {
        j.u(u64::from(s));
    }
    j.end_arr().key("eclipse").u(u64::from(t.eclipse)).end_obj();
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

    fn parse(bytes: &[u8]) -> Value {
        serde_json::from_slice(bytes)
            .unwrap_or_else(|e| panic!("not JSON: {e}: {}", String::from_utf8_lossy(bytes)))
    }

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
        let mut out = Vec::new();
        ground_track(&mut out, &r, unix);
        let fix = parse(&out);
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
        let mut out = Vec::new();
        assert!(frame_transforms(&mut out, &m, 0));
        let tf = parse(&out);
        let list = tf["transforms"].as_array().unwrap();
        assert_eq!(
            list.len(),
            4,
            "gci→lvlh, lvlh→body, lvlh→body_est, body→wheel_1"
        );
        for t in list {
            assert_eq!(keys(t), sorted(FRAME_TRANSFORM));
        }
        out.clear();
        scene(&mut out, &ctx, 0, 0, &[(1, [0.0, 0.0, 1.0], true)]);
        let sc = parse(&out);
        let e = &sc["entities"][0];
        assert_eq!(keys(e), sorted(SCENE_ENTITY));
        assert_eq!(keys(&e["cubes"][0]), sorted(CUBE));
        assert_eq!(keys(&e["arrows"][0]), sorted(ARROW));
        out.clear();
        plot_values(&mut out, &ctx, &m);
        let p = parse(&out);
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

    /// Every key of `ours` is in `typed` with the same value, recursively: `typed` is `ours`
    /// read into an SDK type and written back, so a key the SDK type does not have (a typo, a
    /// field Foxglove does not know) or a value it reads differently shows here.
    fn subset_of(ours: &Value, typed: &Value, at: &str) {
        match (ours, typed) {
            (Value::Object(a), Value::Object(b)) => {
                for (k, v) in a {
                    let there = b
                        .get(k)
                        .unwrap_or_else(|| panic!("{at}.{k}: not a field of the SDK type"));
                    subset_of(v, there, &format!("{at}.{k}"));
                }
            }
            (Value::Array(a), Value::Array(b)) => {
                assert_eq!(a.len(), b.len(), "{at}");
                for (i, (x, y)) in a.iter().zip(b).enumerate() {
                    subset_of(x, y, &format!("{at}[{i}]"));
                }
            }
            (Value::Number(x), Value::Number(y)) => {
                assert_eq!(x.as_f64(), y.as_f64(), "{at}");
            }
            // An enumeration: a number in Foxglove's JSON schemas, its name in the SDK's serde.
            (Value::Number(x), Value::String(name)) => {
                assert_eq!(covariance_type_name(x), Some(name.as_str()), "{at}");
            }
            _ => assert_eq!(ours, typed, "{at}"),
        }
    }

    /// The SDK's name of a `LocationFix.position_covariance_type` number.
    fn covariance_type_name(x: &serde_json::Number) -> Option<&'static str> {
        use foxglove::messages::location_fix::PositionCovarianceType;
        let n = i32::try_from(x.as_i64()?).ok()?;
        PositionCovarianceType::try_from(n)
            .ok()
            .map(|t| t.as_str_name())
    }

    /// The views read as the Foxglove SDK's typed schemas (`foxglove::messages`, the types of
    /// `@foxglove/schemas`) and keep every field and value.
    #[test]
    fn views_read_as_the_foxglove_sdk_typed_schemas() {
        fn check<T: serde::de::DeserializeOwned + serde::Serialize>(bytes: &[u8], what: &str) {
            let ours = parse(bytes);
            // Foxglove's JSON schemas give enumerations as numbers, the SDK's serde by name.
            let mut named = ours.clone();
            if let Some(n) = named
                .get("position_covariance_type")
                .and_then(Value::as_number)
            {
                let name = covariance_type_name(n).expect("a known covariance type");
                named["position_covariance_type"] = Value::from(name);
                // `metadata`, added to LocationFix after these views were written, is optional
                // for Foxglove (an absent list is empty); the SDK's serde wants it present.
                if named.get("metadata").is_none() {
                    named["metadata"] = Value::Array(Vec::new());
                }
            }
            let typed: T = serde_json::from_value(named)
                .unwrap_or_else(|e| panic!("{what} is not a valid SDK message: {e}"));
            let back = serde_json::to_value(&typed).unwrap();
            subset_of(&ours, &back, what);
        }
        let (r, v) = orbit();
        let q = lvlh_attitude(&r, &v, 0.2);
        let truth = Truth {
            r_gci_m: r.into(),
            v_gci_m_s: v.into(),
            q_true_bi: adcs_attitude::to_thesis(&q),
            ..Default::default()
        };
        let attitude = AttitudeBus {
            q_est_bi: adcs_attitude::to_thesis(&q),
            valid: AttitudeBus::VALID_ESTIMATE,
            ..Default::default()
        };
        let status = [adcs_messages::WheelStatus {
            wheel_id: 2,
            axis_b: [0.0, 0.6, 0.8],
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
        let unix = 1_562_846_400_123_456_789u64;
        let mut out = Vec::new();
        assert!(frame_transforms(&mut out, &m, unix));
        check::<foxglove::messages::FrameTransforms>(&out, "FrameTransforms");
        let ctx = ViewContext {
            wheel_names: vec![(2, "rw\"2".into())],
            ..Default::default()
        };
        for on in [true, false] {
            out.clear();
            scene(&mut out, &ctx, 0, unix, &[(2, [0.0, 0.6, 0.8], on)]);
            check::<foxglove::messages::SceneUpdate>(&out, "SceneUpdate");
        }
        out.clear();
        ground_track(&mut out, &r, unix);
        check::<foxglove::messages::LocationFix>(&out, "LocationFix (ground track)");
        out.clear();
        assert!(sar_target(&mut out, &r, &q, unix));
        check::<foxglove::messages::LocationFix>(&out, "LocationFix (SAR target)");
    }

    #[test]
    fn view_values_keep_seven_significant_digits() {
        assert_eq!(round_sig(0.123_456_789_1), 0.123_456_8);
        assert_eq!(round_sig(-6_878_137.456), -6_878_137.0);
        assert_eq!(round_sig(1.234_567_89e-7), 1.234_568e-7);
        assert_eq!(round_sig(0.0), 0.0);
        let mut out = Vec::new();
        Json::new(&mut out)
            .obj()
            .kfs("a", &[1.000_000_04, f64::NAN])
            .key("b")
            .obj()
            .kf("c", 1.234_567_891_2)
            .key("n")
            .u(2)
            .end_obj()
            .end_obj();
        assert_eq!(
            parse(&out),
            serde_json::json!({"a": [1.0, null], "b": {"c": 1.234_568, "n": 2}})
        );
    }

    /// The writer's output, parsed by `serde_json`, equals the value `serde_json::json!` builds
    /// from the same content: commas, nesting, empty containers, escapes.
    #[test]
    fn the_json_writer_writes_what_serde_json_reads() {
        let mut out = Vec::new();
        let mut j = Json::new(&mut out);
        j.arr()
            .obj()
            .key("e")
            .arr()
            .end_arr()
            .key("s")
            .str("a\"b\\c\n")
            .end_obj();
        j.arr().u(1).b(false).null().end_arr();
        j.obj().end_obj().f(-0.5).f(1e300).end_arr();
        assert_eq!(
            parse(&out),
            serde_json::json!([{"e": [], "s": "a\"b\\c\n"}, [1, false, null], {}, -0.5, 1e300])
        );
    }

    #[test]
    fn wings_fold_and_unfold_with_the_scenario() {
        let ctx = ViewContext {
            deployed_at_start: false,
            deploy_steps: vec![10],
            ..Default::default()
        };
        let span_y = |k: u64| {
            let mut out = Vec::new();
            scene(&mut out, &ctx, k, 0, &[]);
            parse(&out)["entities"][0]["cubes"][1]["size"]["y"]
                .as_f64()
                .unwrap()
        };
        assert_relative_eq!(span_y(9), PANEL_THICKNESS_M);
        assert_relative_eq!(span_y(10), WING_SPAN_M);
    }
}
