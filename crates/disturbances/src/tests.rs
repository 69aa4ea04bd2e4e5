//! Tests against independent truth: closed forms derived by hand in the comments, conservation
//! (moment transfer, projected area), numerical quadrature, and the thesis' own equations.
use approx::assert_relative_eq;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::aero::{GasSurfaceModel, plate_force_coefficient, relative_velocity};
use crate::*;

/// f64 sums of a handful of terms agree to a few ulp; 1e-12 relative leaves ample margin.
const EXACT_REL: f64 = 1e-12;
/// Circular speed at 500 km, used as a wind speed where only the direction matters.
const V_500_M_S: f64 = 7612.6;
/// Fixed test density at 500 km for moderate solar activity (NRLMSISE-00 gives 2e-13 to 1.5e-12
/// at 500 km between solar minimum and maximum; 5e-13 is the usual mid-cycle figure).
const RHO_500_KG_M3: f64 = 5e-13;
/// Fixed test density at 400 km, moderate activity (NRLMSISE-00 range ≈1e-12 to 6e-12).
const RHO_400_KG_M3: f64 = 3e-12;

fn infante() -> Geometry {
    Geometry::infante(0.0)
}

fn stowed() -> Geometry {
    let mut g = infante();
    g.wings.state = WingState::Stowed;
    g
}

// ---------------------------------------------------------------- geometry

#[test]
fn deployed_has_ten_faces_with_the_analytic_wetted_area() {
    let g = infante();
    let p = g.panels().unwrap();
    assert_eq!(p.len(), 10);
    let (bx, by, bz) = (0.890, 0.292, 0.250);
    let (lx, lw) = (0.892, 0.876);
    let wetted = 2.0 * (bx * by + bx * bz + by * bz) + 4.0 * lx * lw;
    let sum: f64 = p.iter().map(|p| p.area_m2).sum();
    assert_relative_eq!(sum, wetted, max_relative = EXACT_REL);
    assert_eq!(stowed().panels().unwrap().len(), 6);
    // Body normals point outwards: centroid (from the geometric centre) along the normal.
    for panel in p.iter().filter(|p| p.convex_solid == Some(0)) {
        assert!(
            panel.centroid_b_m.dot(&panel.normal_b) > 0.0,
            "{:?}",
            panel.id
        );
    }
}

#[test]
fn wing_sits_on_the_bottom_edge_as_eq_71_and_72_need() {
    let dz = 0.02;
    let g = Geometry::infante(dz);
    let p = g.panels().unwrap();
    let w = p.iter().find(|p| p.id == PanelId::RightWingTop).unwrap();
    // eq. 72 (y): (b_y + l_w)/2 from the centre line; z: b_z/2 below the box centre.
    assert_relative_eq!(
        w.centroid_b_m.y,
        (0.292 + 0.876) / 2.0,
        max_relative = EXACT_REL
    );
    assert_relative_eq!(w.centroid_b_m.z, 0.125 - dz, max_relative = EXACT_REL);
    assert_relative_eq!(w.centroid_b_m.x, -0.011, max_relative = EXACT_REL);
}

#[test]
fn geometry_deserialises_strictly() {
    let good = r#"{
        "body": {"length_x_m": 0.89, "width_y_m": 0.292, "height_z_m": 0.25},
        "wings": {"chord_x_m": 0.892, "span_y_m": 0.876, "segments": 4, "state": "deployed"},
        "com_offset_m": [0.011, 0.0, 0.007],
        "optics": {
            "body": {"absorbed": 0.6, "specular": 0.1, "diffuse": 0.3},
            "wing_top": {"absorbed": 0.8, "specular": 0.1, "diffuse": 0.1},
            "wing_bottom": {"absorbed": 0.6, "specular": 0.1, "diffuse": 0.3}
        }
    }"#;
    let g: Geometry = serde_json::from_str(good).unwrap();
    assert_eq!(g.wings.state, WingState::Deployed);
    let bad = good.replace("\"segments\": 4", "\"segments\": 4, \"fold\": 1");
    assert!(serde_json::from_str::<Geometry>(&bad).is_err());
}

#[test]
fn validation_names_the_field() {
    let mut g = infante();
    g.com_offset_m[2] = 0.2;
    let e = g.panels().unwrap_err();
    assert!(e.to_string().contains("com_offset_m[2]"), "{e}");
    let mut g = infante();
    g.wings.span_y_m = 4.0 * 0.292; // table 2's 4×292: a segment taller than the 250 mm side
    let e = g.validate().unwrap_err();
    assert!(e.to_string().contains("wings.span_y_m"), "{e}");
    let mut g = infante();
    g.optics.wing_top.diffuse = 0.5;
    assert!(
        g.validate()
            .unwrap_err()
            .to_string()
            .contains("optics.wing_top")
    );
}

// ---------------------------------------------------------------- mass

/// Inertia by brute-force midpoint quadrature over the solids, independent of the closed forms
/// in `mass.rs`. The midpoint rule on `x²` underestimates by `m h²/12`, relative `1/N²`.
fn quadrature_inertia(g: &Geometry, m: &MassModel, n: usize) -> (Matrix3<f64>, Vector3<f64>) {
    let b = &g.body;
    let body_mass = m.total_mass_kg - 2.0 * m.wing_mass_kg;
    let mut pts: Vec<(f64, Vector3<f64>)> = Vec::new();
    let cell = |k: usize, len: f64| ((k as f64 + 0.5) / n as f64 - 0.5) * len;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = Vector3::new(
                    cell(i, b.length_x_m),
                    cell(j, b.width_y_m),
                    cell(k, b.height_z_m),
                );
                pts.push((body_mass / (n * n * n) as f64, p));
            }
        }
    }
    let seg = g.wings.span_y_m / g.wings.segments as f64;
    for side in [1.0, -1.0] {
        for i in 0..n {
            for j in 0..n {
                let p = match g.wings.state {
                    WingState::Deployed => Vector3::new(
                        cell(i, g.wings.chord_x_m),
                        side * (b.width_y_m / 2.0
                            + g.wings.span_y_m / 2.0
                            + cell(j, g.wings.span_y_m)),
                        b.height_z_m / 2.0,
                    ),
                    WingState::Stowed => Vector3::new(
                        cell(i, g.wings.chord_x_m),
                        side * b.width_y_m / 2.0,
                        b.height_z_m / 2.0 - seg / 2.0 + cell(j, seg),
                    ),
                };
                pts.push((m.wing_mass_kg / (n * n) as f64, p));
            }
        }
    }
    let total: f64 = pts.iter().map(|(w, _)| w).sum();
    let com: Vector3<f64> = pts.iter().map(|(w, p)| p * *w).sum::<Vector3<f64>>() / total;
    let mut j = Matrix3::zeros();
    for (w, p) in &pts {
        let d = p - com;
        j += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *w;
    }
    (j, com)
}

#[test]
fn inertia_matches_quadrature_for_both_wing_states() {
    // Midpoint error is relative 1/N² = 1.6e-4 at N = 80 on the largest terms; 5e-4 covers it.
    const QUADRATURE_REL: f64 = 5e-4;
    let m = MassModel::default();
    for g in [infante(), stowed()] {
        let j = m.inertia_b_kg_m2(&g).unwrap();
        let (jq, comq) = quadrature_inertia(&g, &m, 80);
        for k in 0..3 {
            assert_relative_eq!(j[(k, k)], jq[(k, k)], max_relative = QUADRATURE_REL);
        }
        // Mirror symmetry in x and y: products of inertia vanish.
        assert!(j[(0, 1)].abs() < 1e-12 && j[(0, 2)].abs() < 1e-12 && j[(1, 2)].abs() < 1e-12);
        let com = m.uniform_com_offset_m(&g).unwrap();
        assert!((com - comq).norm() < 1e-9, "{com} vs {comq}");
    }
    let jd = m.inertia_b_kg_m2(&infante()).unwrap();
    let js = m.inertia_b_kg_m2(&stowed()).unwrap();
    assert!(
        jd[(0, 0)] > js[(0, 0)] && jd[(2, 2)] > js[(2, 2)],
        "§3: deployed inertia is larger"
    );
    println!(
        "deployed J diag = {:.4?}, stowed J diag = {:.4?}",
        jd.diagonal(),
        js.diagonal()
    );
}

// ---------------------------------------------------------------- gravity gradient

/// Eq. 53 with the second row corrected (derived in the test from n = A e_z; cf. Markley & Crassidis §3.3.6): roll φ, pitch θ.
fn eq53(j: [f64; 3], r_m: f64, roll: f64, pitch: f64) -> Vector3<f64> {
    let k = 3.0 * MU_EARTH_M3_S2 / r_m.powi(3);
    let (sp, cp) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    Vector3::new(
        (j[2] - j[1]) * cp * cp * cr * sr,
        (j[2] - j[0]) * cp * sp * cr,
        (j[0] - j[1]) * cp * sp * sr,
    ) * k
}

#[test]
fn gravity_gradient_equals_eq_53_and_its_small_angle_form() {
    let j = [2.6, 5.1, 6.8];
    let jm = Matrix3::from_diagonal(&Vector3::from(j));
    let r = 6_878_137.0;
    for &(yaw, pitch, roll) in &[(0.3, 0.2, -0.4), (-1.0, 0.05, 0.01), (2.0, -0.7, 1.1)] {
        let a =
            adcs_attitude::euler_to_matrix(adcs_attitude::EulerSequence::S321, [yaw, pitch, roll]);
        let l = gravity_gradient_torque(&jm, &(a * Vector3::z()), r).unwrap();
        let e = eq53(j, r, roll, pitch);
        assert!((l - e).norm() <= EXACT_REL * e.norm(), "{l} vs {e}");
    }
    // Small angles: L ≈ 3μ/r³ [(J3−J2) φ, (J3−J1) θ, 0]; the neglected terms are second order,
    // relative error ≈ angle (1e-4 here), hence the 2e-4 bound.
    const SMALL_ANGLE_REL: f64 = 2e-4;
    let (roll, pitch) = (1e-4, -0.8e-4);
    let a = adcs_attitude::euler_to_matrix(adcs_attitude::EulerSequence::S321, [0.0, pitch, roll]);
    let l = gravity_gradient_torque(&jm, &(a * Vector3::z()), r).unwrap();
    let k = 3.0 * MU_EARTH_M3_S2 / r.powi(3);
    assert_relative_eq!(
        l.x,
        k * (j[2] - j[1]) * roll,
        max_relative = SMALL_ANGLE_REL
    );
    assert_relative_eq!(
        l.y,
        k * (j[2] - j[0]) * pitch,
        max_relative = SMALL_ANGLE_REL
    );
    assert!(l.z.abs() < SMALL_ANGLE_REL * l.y.abs());
}

#[test]
fn gravity_gradient_vanishes_on_principal_axes() {
    // A non-diagonal inertia: diag(3, 4, 6) turned by an arbitrary rotation.
    let rot = Rotation3::from_euler_angles(0.3, -0.5, 1.2);
    let j = rot.matrix()
        * Matrix3::from_diagonal(&Vector3::new(3.0, 4.0, 6.0))
        * rot.matrix().transpose();
    for k in 0..3 {
        let axis = rot.matrix().column(k).into_owned();
        for s in [1.0, -1.0] {
            let l = gravity_gradient_torque(&j, &(axis * s), 6.9e6).unwrap();
            // 3μ/r³ ≈ 3.6e-6 times J ≈ 6: torques ~2e-5 N m off-axis; rounding leaves ~1e-20.
            assert!(l.norm() < 1e-18, "axis {k}: {l}");
        }
    }
}

#[test]
fn gravity_gradient_hand_case() {
    // J = diag(1, 2, 3), n = (1, 1, 0)/√2: J n = (1, 2, 0)/√2, n × J n = (0, 0, 2 − 1)/2.
    let j = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0));
    let r = 7.0e6;
    let l = gravity_gradient_torque(&j, &Vector3::new(1.0, 1.0, 0.0), r).unwrap();
    let k = 3.0 * 3.986_004_418e14 / (7.0e6_f64 * 7.0e6 * 7.0e6);
    assert_relative_eq!(l.z, 0.5 * k, max_relative = EXACT_REL);
    assert!(l.x.abs() < 1e-30 && l.y.abs() < 1e-30);
    // From the position: nadir = −r̂; n × Jn is even in n, so the torque is the same.
    let l2 = gravity_gradient_torque_from_position(
        &j,
        &Vector3::new(-1.0, -1.0, 0.0).scale(r / 2f64.sqrt()),
    )
    .unwrap();
    assert_relative_eq!(l2.z, 0.5 * k, max_relative = EXACT_REL);
    assert!(gravity_gradient_torque(&j, &Vector3::zeros(), r).is_err());
}

// ---------------------------------------------------------------- aerodynamics

fn cd_forward(params: &AeroParams) -> f64 {
    let g = infante();
    let v = Vector3::new(V_500_M_S, 0.0, 0.0);
    let ft = aero_force_torque(
        &g.panels().unwrap(),
        &v,
        RHO_500_KG_M3,
        params,
        Resolution::default(),
    )
    .unwrap();
    drag_coefficient(&ft.force_b_n, &v, RHO_500_KG_M3, 0.292 * 0.250).unwrap()
}

#[test]
fn forward_flight_drag_coefficient() {
    // Forward flight: the spacecraft moves along +x body relative to the air, v_rel = (V, 0, 0);
    // the air flows along −x. Only the front face sees the flow (all others are parallel), so
    // C_d on A_ref = b_z b_y (eq. 76) is the normal-incidence plate value.
    let r = (1.0f64 - 0.85).sqrt(); // eq. 64
    let cd = cd_forward(&AeroParams::default());
    assert_relative_eq!(cd, 2.0 * (1.0 + 2.0 / 3.0 * r), max_relative = EXACT_REL);
    let eq63 = AeroParams {
        model: GasSurfaceModel::ThesisEq63,
        ..AeroParams::default()
    };
    assert_relative_eq!(
        cd_forward(&eq63),
        2.0 * (1.0 + 2.0 / 3.0 * r),
        max_relative = EXACT_REL
    );
    let printed = AeroParams {
        model: GasSurfaceModel::ThesisEq65Printed,
        ..AeroParams::default()
    };
    let cd_printed = cd_forward(&printed);
    assert_relative_eq!(
        cd_printed,
        2.0 * (1.0 - 2.0 / 3.0 * r),
        max_relative = EXACT_REL
    );
    println!(
        "C_d forward, α = 0.85: diffuse {cd:.4}, printed eq. 65 {cd_printed:.4} (thesis ≈ 2.1)"
    );
    // Neither reaches the thesis' 2.1: the printed eq. 65 is below 2 for any r ≥ 0.
    assert!(cd > 2.3 && cd_printed < 1.9);
}

#[test]
fn thesis_drag_coefficient_needs_full_accommodation() {
    // α = 1 with a 300 K wall: r² = 4 R T_w / V² (eq. 61 with E_w kept), C_d = 2(1 + ⅔ r).
    let params = AeroParams {
        accommodation: 1.0,
        wall_temperature_k: Some(300.0),
        ..AeroParams::default()
    };
    let r = (4.0 * (8.314 / 15e-3) * 300.0 / (V_500_M_S * V_500_M_S)).sqrt();
    let cd = cd_forward(&params);
    assert_relative_eq!(cd, 2.0 * (1.0 + 2.0 / 3.0 * r), max_relative = EXACT_REL);
    println!("C_d forward, α = 1, T_w = 300 K: {cd:.4}");
    assert!((1.9..=2.3).contains(&cd), "thesis ≈ 2.1, got {cd}");
}

#[test]
fn plate_laws_agree_with_eq_59_term_by_term() {
    // Incidence 30°: sin = 0.5, cos = √3/2. Eq. 59 with eq. 60 and the diffuse re-emission
    // p_r = ⅔ r sin θ, τ_r = 0 (per ρV²), written out by hand in (n, t) components.
    let n = Unit::new_normalize(Vector3::new(0.0, 0.0, -1.0));
    let t = Vector3::new(1.0, 0.0, 0.0);
    let flow = Unit::new_normalize(-n.into_inner() * 0.5 + t * (3f64.sqrt() / 2.0));
    let r = 0.4;
    let (s, c) = (0.5, 3f64.sqrt() / 2.0);
    let expected = -n.into_inner() * (s * s + 2.0 / 3.0 * r * s) + t * (s * c);
    let got = plate_force_coefficient(GasSurfaceModel::SchambergDiffuse, &n, &flow, r);
    assert!((got - expected).norm() < 1e-15, "{got} vs {expected}");
    // Eq. 63 variant: p_r = ⅔ r sin²θ, τ_r = ⅔ r sin θ cos θ.
    let expected63 =
        -n.into_inner() * (s * s * (1.0 + 2.0 / 3.0 * r)) + t * (s * c * (1.0 - 2.0 / 3.0 * r));
    let got63 = plate_force_coefficient(GasSurfaceModel::ThesisEq63, &n, &flow, r);
    assert!((got63 - expected63).norm() < 1e-15);
    // A plate seen from behind feels nothing.
    assert_eq!(
        plate_force_coefficient(GasSurfaceModel::SchambergDiffuse, &-n, &flow, r),
        Vector3::zeros()
    );
}

#[test]
fn no_torque_when_centre_of_mass_at_centre_and_flow_along_x() {
    let mut g = infante();
    g.com_offset_m = [0.0, 0.0, 0.0];
    let p = g.panels().unwrap();
    let ft = aero_force_torque(
        &p,
        &Vector3::new(V_500_M_S, 0.0, 0.0),
        RHO_500_KG_M3,
        &AeroParams::default(),
        Resolution::default(),
    )
    .unwrap();
    // Force ≈ 1.5e-6 N at arms < 1 m: rounding leaves < 1e-20 N m.
    assert!(ft.torque_b_nm.norm() < 1e-20, "{}", ft.torque_b_nm);
    assert!(ft.force_b_n.y.abs() < 1e-22 && ft.force_b_n.z.abs() < 1e-22);
}

#[test]
fn yaw_mirror_symmetry() {
    // The spacecraft is symmetric in y: yaw +β and −β give (Lx, Ly, Lz) → (−Lx, Ly, −Lz).
    let p = Geometry::infante(0.01).panels().unwrap();
    let params = AeroParams::default();
    let (s, c) = 0.2f64.sin_cos();
    let a = aero_force_torque(
        &p,
        &Vector3::new(c, s, 0.03),
        1e-12,
        &params,
        Resolution::default(),
    )
    .unwrap();
    let b = aero_force_torque(
        &p,
        &Vector3::new(c, -s, 0.03),
        1e-12,
        &params,
        Resolution::default(),
    )
    .unwrap();
    let tol = 1e-12 * a.torque_b_nm.norm();
    assert!((a.torque_b_nm.x + b.torque_b_nm.x).abs() < tol);
    assert!((a.torque_b_nm.y - b.torque_b_nm.y).abs() < tol);
    assert!((a.torque_b_nm.z + b.torque_b_nm.z).abs() < tol);
    assert!(
        a.torque_b_nm.z.abs() > 1e3 * tol,
        "yaw gives a real yaw torque"
    );
}

#[test]
fn moving_the_centre_of_mass_ahead_makes_pitch_aerodynamically_stable() {
    // Nose up 2° (pitch about +y): v_rel_b = A_2(θ) (V, 0, 0) = V (cos θ, 0, sin θ).
    let theta = 2f64.to_radians();
    let v = Vector3::new(theta.cos(), 0.0, theta.sin()) * V_500_M_S;
    let params = AeroParams::default();
    let at = |dx: f64| {
        let mut g = infante();
        g.com_offset_m[0] = dx;
        aero_force_torque(
            &g.panels().unwrap(),
            &v,
            RHO_500_KG_M3,
            &params,
            Resolution::default(),
        )
        .unwrap()
    };
    let (a0, a1) = (at(0.0), at(0.1));
    // Moment transfer: moving the reference point by d changes the torque by −d × F.
    let expected = a0.torque_b_nm - Vector3::new(0.1, 0.0, 0.0).cross(&a0.force_b_n);
    assert!((a1.torque_b_nm - expected).norm() < 1e-12 * expected.norm());
    // Nose up: the bottom faces are pushed up (F_z < 0); a CoM ahead turns that into a
    // nose-down (negative pitch) torque change, ΔL_y = Δx F_z.
    assert!(a0.force_b_n.z < 0.0);
    assert!(a1.torque_b_nm.y < a0.torque_b_nm.y);
}

#[test]
fn body_shadows_the_wing_downstream_as_eq_70_to_73() {
    // Flow moving right and down (from upper left), no x component: the molecules travel along
    // f = (0, f_y, f_z), v_rel = −f. The body (above the wing plane) shades the right wing's top
    // face from the hinge out to l_shadow = b_z f_y / f_z (eq. 71).
    let (fy, fz) = (0.3, 1.0);
    let v_rel = -Vector3::new(0.0, fy, fz) * V_500_M_S;
    let g = infante();
    let p = g.panels().unwrap();
    let n = 96;
    let up = Unit::new_normalize(v_rel);
    let e = exposures(
        &p,
        &up,
        Resolution {
            samples_per_edge: n,
        },
    )
    .unwrap();
    let (lx, lw, by, bz) = (0.892, 0.876, 0.292, 0.250);
    let l_shadow = bz * fy / fz;
    let k = p
        .iter()
        .position(|p| p.id == PanelId::RightWingTop)
        .unwrap();
    // Grid resolution: the shadow edge is resolved to one row of cells, l_x · l_w / N.
    let area_tol = lx * lw / n as f64;
    assert!(
        (e[k].lit_area_m2 - (lw - l_shadow) * lx).abs() <= area_tol,
        "{} vs {}",
        e[k].lit_area_m2,
        (lw - l_shadow) * lx
    );
    // Centre of pressure, eq. 73 (y), to half a cell.
    let y73 = lw - (lw - l_shadow) / 2.0 + by / 2.0;
    assert!((e[k].lit_centroid_b_m.y - y73).abs() <= 0.5 * lw / n as f64);
    // The left wing is upstream of the body: fully lit.
    let kl = p.iter().position(|p| p.id == PanelId::LeftWingTop).unwrap();
    assert_relative_eq!(e[kl].lit_area_m2, lx * lw, max_relative = EXACT_REL);
    // Flow from below at 45° from the right: the right wing screens the whole right side face
    // (§6.2: side faces "are not exposed when v_z < 0").
    let up2 = Unit::new_normalize(Vector3::new(0.0, 1.0, 1.0));
    let e2 = exposures(&p, &up2, Resolution::default()).unwrap();
    let ks = p.iter().position(|p| p.id == PanelId::BodyRight).unwrap();
    assert!(e2[ks].cos_incidence > 0.0);
    assert_eq!(e2[ks].lit_area_m2, 0.0);
}

/// A direction uniform on the sphere from a SplitMix64 stream (deterministic, no dependency).
fn random_direction(state: &mut u64) -> Unit<Vector3<f64>> {
    let mut next = || {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let z = 2.0 * next() - 1.0;
    let phi = std::f64::consts::TAU * next();
    let s = (1.0 - z * z).sqrt();
    Unit::new_normalize(Vector3::new(s * phi.cos(), s * phi.sin(), z))
}

#[test]
fn row_interval_exposures_match_the_ray_by_ray_reference() {
    // The closed-form row intervals of `exposures` decide the same samples as one ray per sample
    // (`exposures_sampled`): identical lit counts (so identical areas) and centroids to 1e-12 m.
    // Random directions, plus the special ones where shadow edges meet sample rows or plates
    // are coplanar (forward flight, the eq. 70–73 case, flow along the wing plane).
    let mut special = vec![
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.3, 1.0),
        Vector3::new(0.0, -0.3, -1.0),
        Vector3::new(0.0, 1.0, 1.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(0.99, 0.05, -0.1),
    ];
    let mut state = 0x5eed_u64;
    let mut compared = 0usize;
    let mut shadowed = 0usize;
    for (geometry, n_random) in [
        (infante(), 1000),
        (Geometry::infante(0.007), 500),
        (stowed(), 500),
    ] {
        let panels = geometry.panels().unwrap();
        let dirs: Vec<Unit<Vector3<f64>>> = special
            .drain(..)
            .map(Unit::new_normalize)
            .chain((0..n_random).map(|_| random_direction(&mut state)))
            .collect();
        special = dirs.iter().take(9).map(|d| d.into_inner()).collect();
        for (k, d) in dirs.iter().enumerate() {
            let n = [1, 7, 24][k % 3];
            let res = Resolution {
                samples_per_edge: n,
            };
            let fast = exposures(&panels, d, res).unwrap();
            let reference = exposures_sampled(&panels, d, res).unwrap();
            for ((f, r), panel) in fast.iter().zip(&reference).zip(&panels) {
                assert_eq!(f.cos_incidence, r.cos_incidence);
                assert_eq!(f.lit_area_m2, r.lit_area_m2, "direction {d:?}, N = {n}");
                assert!(
                    (f.lit_centroid_b_m - r.lit_centroid_b_m).norm() <= 1e-12,
                    "direction {d:?}, N = {n}: {} vs {}",
                    f.lit_centroid_b_m,
                    r.lit_centroid_b_m
                );
                compared += 1;
                // Partly shadowed panels are where the two could differ.
                if f.cos_incidence > 0.0 && f.lit_area_m2 < panel.area_m2 {
                    shadowed += 1;
                }
            }
        }
    }
    // The comparison covered shadowed panels, not only trivially lit ones.
    assert!(
        compared > 10_000 && shadowed > 1000,
        "{compared} {shadowed}"
    );
}

#[test]
fn ray_traced_body_area_equals_the_projected_box_area() {
    // A convex body: its lit faces' area projected on the flow equals the box's projected area
    // |d_x| b_y b_z + |d_y| b_x b_z + |d_z| b_x b_y, whatever the direction.
    let p = stowed().panels().unwrap();
    let (bx, by, bz) = (0.890, 0.292, 0.250);
    for d in [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.3, -0.7, 0.2),
        Vector3::new(-0.9, 0.1, -0.5),
        Vector3::new(0.01, 0.02, -1.0),
    ] {
        let u = Unit::new_normalize(d);
        let e = exposures(
            &p,
            &u,
            Resolution {
                samples_per_edge: 7,
            },
        )
        .unwrap();
        let projected: f64 = e.iter().map(|e| e.lit_area_m2 * e.cos_incidence).sum();
        let box_area = u.x.abs() * by * bz + u.y.abs() * bx * bz + u.z.abs() * bx * by;
        assert_relative_eq!(projected, box_area, max_relative = EXACT_REL);
    }
}

#[test]
fn relative_velocity_subtracts_corotation() {
    // Equatorial point r = (R, 0, 0): the atmosphere moves at ω_E R along +y.
    let r = Vector3::new(7.0e6, 0.0, 0.0);
    let v = Vector3::new(0.0, 7500.0, 0.0);
    let vr = relative_velocity(&r, &v);
    assert_relative_eq!(
        vr.y,
        7500.0 - 7.292_115e-5 * 7.0e6,
        max_relative = EXACT_REL
    );
}

#[test]
fn aero_rejects_bad_inputs() {
    let p = infante().panels().unwrap();
    let v = Vector3::new(V_500_M_S, 0.0, 0.0);
    let bad_alpha = AeroParams {
        accommodation: 1.2,
        ..AeroParams::default()
    };
    assert!(
        aero_force_torque(&p, &v, 1e-12, &bad_alpha, Resolution::default())
            .unwrap_err()
            .to_string()
            .contains("accommodation")
    );
    assert!(
        aero_force_torque(&p, &v, -1.0, &AeroParams::default(), Resolution::default()).is_err()
    );
    assert!(
        aero_force_torque(
            &p,
            &Vector3::zeros(),
            1e-12,
            &AeroParams::default(),
            Resolution::default()
        )
        .is_err()
    );
    assert!(
        aero_force_torque(
            &p,
            &v,
            1e-12,
            &AeroParams::default(),
            Resolution {
                samples_per_edge: 0
            }
        )
        .is_err()
    );
}

// ---------------------------------------------------------------- solar radiation pressure

#[test]
fn srp_on_a_face_normal_to_the_sun() {
    // Sun straight above (−z): only the top face is lit. Closed form with cos θ = 1:
    // F = −P A (1 + ρ_s + ⅔ ρ_d) n̂_top = +z P A (1 + 0.1 + 0.2).
    let p = stowed().panels().unwrap();
    let sun = Vector3::new(0.0, 0.0, -srp::AU_M);
    let ft = srp_force_torque(&p, &sun, true, Resolution::default()).unwrap();
    let expected = 4.56e-6 * 0.890 * 0.292 * 1.3;
    assert_relative_eq!(ft.force_b_n.z, expected, max_relative = EXACT_REL);
    // Inverse square: at 2 AU a quarter.
    let ft2 = srp_force_torque(&p, &(sun * 2.0), false, Resolution::default()).unwrap();
    assert_relative_eq!(ft2.force_b_n.z, expected / 4.0, max_relative = EXACT_REL);
}

#[test]
fn srp_on_a_black_body_is_pressure_times_projected_area() {
    // Fully absorbing: each photon gives its momentum along −ŝ, so F = −P A_proj ŝ, with the
    // box's projected area for any direction.
    let mut g = stowed();
    let black = SurfaceOptics {
        absorbed: 1.0,
        specular: 0.0,
        diffuse: 0.0,
    };
    g.optics = SurfaceOpticsSet {
        body: black,
        wing_top: black,
        wing_bottom: black,
    };
    let p = g.panels().unwrap();
    let s = Unit::new_normalize(Vector3::new(0.4, -0.5, -0.77));
    let ft = srp_force_torque(
        &p,
        &(s.into_inner() * srp::AU_M),
        true,
        Resolution::default(),
    )
    .unwrap();
    let (bx, by, bz) = (0.890, 0.292, 0.250);
    let a_proj = s.x.abs() * by * bz + s.y.abs() * bx * bz + s.z.abs() * bx * by;
    let expected = -s.into_inner() * (4.56e-6 * a_proj);
    assert!((ft.force_b_n - expected).norm() < EXACT_REL * expected.norm());
}

#[test]
fn disturbance_budget_at_500_km() {
    // LVLH-aligned at 500 km, forward flight, Sun 45° above the horizon ahead. The SRP torque is
    // bounded by Σ 2 P A |c| (each panel's force is at most 2PA); the budget reports the sizes.
    let g = Geometry::infante(0.007);
    let p = g.panels().unwrap();
    let j = MassModel::default().inertia_b_kg_m2(&g).unwrap();
    let r_m = R_EARTH_EQUATORIAL_M + 500e3;
    let pitch = 1f64.to_radians(); // a small error so that gravity gradient is not zero
    let a = adcs_attitude::elementary_matrix(adcs_attitude::Axis::Y, pitch);
    let sun = a * Vector3::new(1.0, 0.0, -1.0).normalize() * srp::AU_M;
    let b = torque_budget(
        &p,
        &j,
        &(a * Vector3::new(0.0, 0.0, -r_m)),
        &(a * Vector3::new(V_500_M_S, 0.0, 0.0)),
        RHO_500_KG_M3,
        Some(&sun),
        &AeroParams::default(),
        Resolution::default(),
    )
    .unwrap();
    let bound: f64 = p
        .iter()
        .map(|p| 2.0 * 4.56e-6 * p.area_m2 * p.centroid_b_m.norm())
        .sum();
    assert!(b.srp_b_nm.norm() <= bound);
    println!(
        "500 km, pitch 1°: |L_gg| = {:.3e}, |L_aero| = {:.3e}, |L_srp| = {:.3e} N m",
        b.gravity_gradient_b_nm.norm(),
        b.aero_b_nm.norm(),
        b.srp_b_nm.norm()
    );
    assert!(
        b.gravity_gradient_b_nm.norm() > 0.0 && b.aero_b_nm.norm() > 0.0 && b.srp_b_nm.norm() > 0.0
    );
}

// ---------------------------------------------------------------- albedo

#[test]
fn albedo_night_zero_subsolar_maximum_and_closed_form() {
    let params = AlbedoParams::default();
    let r = 6_878_137.0;
    let sun = Vector3::new(1.0, 0.0, 0.0);
    // Sub-solar point: a cos 0 = a; direction is the nadir.
    let sub = albedo(&Vector3::new(r, 0.0, 0.0), &sun, &params).unwrap();
    assert_relative_eq!(sub.irradiance_ratio, 0.3, max_relative = EXACT_REL);
    assert_relative_eq!(sub.direction_to_source.x, -1.0, max_relative = EXACT_REL);
    // β = 60°: a cos β = 0.15.
    let b60 = albedo(
        &(Vector3::new(0.5, 3f64.sqrt() / 2.0, 0.0) * r),
        &sun,
        &params,
    )
    .unwrap();
    assert_relative_eq!(b60.irradiance_ratio, 0.15, max_relative = EXACT_REL);
    // Night side (β > 90°) and the terminator: zero.
    for beta in [90.0f64, 120.0, 180.0] {
        let b = beta.to_radians();
        let al = albedo(&(Vector3::new(b.cos(), b.sin(), 0.0) * r), &sun, &params).unwrap();
        assert!(
            al.irradiance_ratio.abs() < 1e-16,
            "β = {beta}: {}",
            al.irradiance_ratio
        );
    }
    // Maximum over a sweep of β is at the sub-solar point.
    let best = (0..360)
        .map(|k| {
            let b = (k as f64).to_radians();
            (
                k,
                albedo(&(Vector3::new(b.cos(), 0.0, b.sin()) * r), &sun, &params)
                    .unwrap()
                    .irradiance_ratio,
            )
        })
        .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    assert_eq!(best.0, 0);
    // Eq. 82 corrected at the sub-solar point: ŝ + a (−r̂) = (1 − a) x̂.
    let l = light_vector_over_solar_constant(&Vector3::new(r, 0.0, 0.0), &sun, &params).unwrap();
    assert!((l - Vector3::new(0.7, 0.0, 0.0)).norm() < 1e-15);
}

#[test]
fn albedo_inverse_square_matches_a_lambertian_earth_at_the_subsolar_point() {
    // Independent truth: irradiance on a nadir-facing plate at the sub-solar point from a
    // Lambertian sphere of albedo a, radiance (a I/π) cos ζ, integrated over the visible cap
    // (midpoint rule in the central angle λ, 20 000 steps; converged to < 1e-8).
    let re = R_EARTH_EQUATORIAL_M;
    let r = re + 500e3;
    let lmax = (re / r).acos();
    let n = 20_000;
    let mut e = 0.0;
    for k in 0..n {
        let l = (k as f64 + 0.5) * lmax / n as f64;
        let d2 = re * re + r * r - 2.0 * re * r * l.cos();
        let d = d2.sqrt();
        let cos_surface = (r * l.cos() - re) / d;
        let cos_sc = (r - re * l.cos()) / d;
        e += l.cos() * cos_surface * cos_sc / d2
            * 2.0
            * std::f64::consts::PI
            * re
            * re
            * l.sin()
            * lmax
            / n as f64;
    }
    let exact_over_a = e / std::f64::consts::PI; // ≈ 0.855 at 500 km
    let sq = AlbedoParams {
        inverse_square: true,
        ..AlbedoParams::default()
    };
    let al = albedo(&Vector3::new(r, 0.0, 0.0), &Vector3::x(), &sq).unwrap();
    // The far-field (R/r)² form differs from the cap integral by the finite size of the cap:
    // 0.6 % at 500 km; 1 % bounds it.
    const FAR_FIELD_REL: f64 = 1e-2;
    assert_relative_eq!(
        al.irradiance_ratio / 0.3,
        exact_over_a,
        max_relative = FAR_FIELD_REL
    );
    println!(
        "Lambertian Earth at 500 km sub-solar: {exact_over_a:.4} a I (thesis eq. 81: 1.0 a I)"
    );
    assert!(exact_over_a < 0.9, "the thesis' point source overestimates");
}

// ---------------------------------------------------------------- pitch study

fn study_input(alt_m: f64, dx_m: f64, rho: f64, dz_m: f64) -> PitchStudyInput {
    let mut g = Geometry::infante(dz_m);
    g.com_offset_m[0] = dx_m;
    PitchStudyInput {
        altitude_m: alt_m,
        density_kg_m3: rho,
        inertia_b_kg_m2: MassModel::default().inertia_b_kg_m2(&g).unwrap(),
        geometry: g,
        aero: AeroParams::default(),
        resolution: Resolution {
            samples_per_edge: 8,
        },
        pitch_min_deg: -5.0,
        pitch_max_deg: 5.0,
        pitch_step_deg: 0.5,
    }
}

/// Pitch torque of the unshadowed panel sum, written out by hand for a pitch-only attitude:
/// each lit face contributes `c × F` with the diffuse plate law and its full area.
fn hand_pitch_torque(input: &PitchStudyInput, theta: f64) -> f64 {
    let r = (1.0f64 - input.aero.accommodation).sqrt();
    let v = (MU_EARTH_M3_S2 / (R_EARTH_EQUATORIAL_M + input.altitude_m)).sqrt();
    let q = input.density_kg_m3 * v * v;
    let flow = -Vector3::new(theta.cos(), 0.0, theta.sin()); // molecules' direction
    let [dx, _, dz] = input.geometry.com_offset_m;
    let (bx, by, bz) = (0.445, 0.146, 0.125);
    let (lx, lw) = (0.892, 0.876);
    // (area, normal, centroid from the box centre): front, top, bottom, wing tops, wing bottoms.
    let faces = [
        (4.0 * by * bz, Vector3::x(), Vector3::new(bx, 0.0, 0.0)),
        (4.0 * bx * by, -Vector3::z(), Vector3::new(0.0, 0.0, -bz)),
        (4.0 * bx * by, Vector3::z(), Vector3::new(0.0, 0.0, bz)),
        (2.0 * lx * lw, -Vector3::z(), Vector3::new(0.0, 0.0, bz)),
        (2.0 * lx * lw, Vector3::z(), Vector3::new(0.0, 0.0, bz)),
    ];
    let mut ly = 0.0;
    for (a, n, c) in faces {
        let sin_i = -flow.dot(&n);
        if sin_i > 0.0 {
            let f = (flow - n * (2.0 / 3.0 * r)) * (q * a * sin_i);
            let arm = c - Vector3::new(dx, 0.0, dz);
            ly += arm.z * f.x - arm.x * f.z;
        }
    }
    ly
}

#[test]
fn pitch_study_rows_match_hand_sums_and_the_root_is_a_zero() {
    let input = study_input(500e3, 0.011, RHO_500_KG_M3, 0.04);
    let s = pitch_study(&input).unwrap();
    assert_eq!(s.rows.len(), 21);
    let j = input.inertia_b_kg_m2;
    let k = 3.0 * MU_EARTH_M3_S2 / s.radius_m.powi(3);
    for row in &s.rows {
        let th = row.pitch_deg.to_radians();
        // Gravity gradient: eq. 53 (corrected) pitch row, (J3 − J1) cos θ sin θ.
        assert_relative_eq!(
            row.gg_torque_y_nm,
            k * (j[(2, 2)] - j[(0, 0)]) * th.cos() * th.sin(),
            max_relative = 1e-10,
            epsilon = 1e-25
        );
        let hand = hand_pitch_torque(&input, th);
        assert!(
            (row.aero_torque_y_nm - hand).abs() <= 1e-9 * hand.abs().max(1e-12),
            "θ = {}: {} vs {hand}",
            row.pitch_deg,
            row.aero_torque_y_nm
        );
    }
    let opt = s.optimal_pitch_deg.unwrap();
    let at = pitch_torques(&input, opt.to_radians()).unwrap();
    // Bisection to PITCH_TOLERANCE_RAD: the residual is at most the local slope times that
    // bracket (slope from the two rows around the root, doubled for curvature).
    let w = s
        .rows
        .windows(2)
        .find(|w| w[0].pitch_deg <= opt && opt <= w[1].pitch_deg)
        .unwrap();
    let slope = (w[1].total_torque_y_nm - w[0].total_torque_y_nm)
        / (w[1].pitch_deg - w[0].pitch_deg).to_radians();
    let bound = 2.0 * slope.abs() * study::PITCH_TOLERANCE_RAD;
    assert!(
        at.total_torque_y_nm.abs() <= bound,
        "{} > {bound}",
        at.total_torque_y_nm
    );
    // Negative, as the thesis: nose down lets the gravity gradient cancel the front-face torque.
    assert!(opt < 0.0);
}

#[test]
fn pitch_study_thesis_cases() {
    // Figs. 21–24; Δz = uniform-model centre of mass (wings on the bottom edge pull it down).
    let m = MassModel::default();
    let dz = m.uniform_com_offset_m(&Geometry::infante(0.0)).unwrap().z;
    let mut out = Vec::new();
    for (alt, rho) in [(500e3, RHO_500_KG_M3), (400e3, RHO_400_KG_M3)] {
        for dx in [0.011, 0.1] {
            let s = pitch_study(&study_input(alt, dx, rho, dz)).unwrap();
            let opt = s.optimal_pitch_deg.unwrap();
            out.push((alt, dx, opt));
            println!(
                "h = {:.0} km, ρ = {rho:e}, Δx = {:.0} mm, Δz = {:.2} mm: optimal pitch {opt:.3}°",
                alt / 1e3,
                dx * 1e3,
                dz * 1e3
            );
        }
    }
    // The optimum is a small nose-down pitch in every case, as in the thesis (−0.42°, −0.44°).
    assert!(out.iter().all(|&(_, _, o)| (-3.0..0.0).contains(&o)));
}

#[test]
fn pitch_study_rejects_bad_ranges() {
    let mut input = study_input(500e3, 0.011, RHO_500_KG_M3, 0.0);
    input.pitch_step_deg = 0.0;
    assert!(
        pitch_study(&input)
            .unwrap_err()
            .to_string()
            .contains("pitch_step_deg")
    );
    input.pitch_step_deg = 1.0;
    input.pitch_max_deg = -10.0;
    assert!(pitch_study(&input).is_err());
}
