//! Unit-level checks of every law against independent truth: the thesis' closed forms and printed
//! values (eq. 101, 134–140, 160–162), hand calculations, vector identities, linear analysis,
//! conservation and analytic solutions.

mod common;

use adcs_attitude::{
    Axis, EulerSequence, attitude_matrix, elementary_matrix, euler_to_matrix,
    quaternion_from_matrix, to_body,
};
use adcs_control::ControlError;
use adcs_control::assembly::{WheelAssembly, WheelId, pseudo_inverse_of, registry};
use adcs_control::detumble::{
    DetumbleLaw, DipoleLimits, DynamicGain, Table8Row, bang_bang_dipole, bdot_dipole,
    gyro_feedback_dipole, k_star_nms,
};
use adcs_control::distortion::{closed_loop_modes, distortion_report, distribution_sweep};
use adcs_control::distribution::{
    BlindAllocator, BlindConfig, RegistryAllocator, delivered_torque, dot_shares,
    pseudo_inverse_shares,
};
use adcs_control::momentum::{
    AttitudeDesaturation, MomentumManagement, k_prime_per_s, magnetic_desaturation_dipole,
};
use adcs_control::pd::{PdGains, pd_control, pd_torque};
use adcs_control::target::{
    TargetAttitude, attitude_error, attitude_from_euler123, desired_attitude,
};
use nalgebra::{Complex, DMatrix, Matrix3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Closed forms evaluated in f64: a few ulps of O(1) numbers.
const EXACT: f64 = 1e-12;

fn deg(x: f64) -> f64 {
    x.to_radians()
}

fn inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.9, 5.6, 5.3))
}

fn assert_mat_close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) {
    let d = (a - b).abs().max();
    assert!(d < tol, "max difference {d:e} ≥ {tol:e}\n{a}\n{b}");
}

// ---------------------------------------------------------------------------------------------
// Assemblies and distortion (eq. 98–101, 133–140)
// ---------------------------------------------------------------------------------------------

/// Eq. 137: 4-wheel 30° pyramid, 𝔻 = diag(1.5, 1.5, 1.0); eq. 101: Dᵖ rows (±1/√3, 0, 0.5),
/// (0, ±1/√3, 0.5); eq. 98 axes; eq. 100 null space (1, 1, −1, −1).
#[test]
fn pyramid4_30deg_matches_eq98_101_137() {
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let h = 3f64.sqrt() / 2.0;
    let eq98 = [[h, 0.0, 0.5], [-h, 0.0, 0.5], [0.0, h, 0.5], [0.0, -h, 0.5]];
    for (w, e) in asm.axes().iter().zip(eq98) {
        assert!((w.into_inner() - Vector3::from(e)).norm() < EXACT);
    }
    assert_mat_close(
        &asm.distortion_matrix(),
        &Matrix3::from_diagonal(&Vector3::new(1.5, 1.5, 1.0)),
        EXACT,
    );
    let p = asm.pseudo_inverse().unwrap();
    let s = 1.0 / 3f64.sqrt();
    let eq101 = DMatrix::from_row_slice(
        4,
        3,
        &[s, 0.0, 0.5, -s, 0.0, 0.5, 0.0, s, 0.5, 0.0, -s, 0.5],
    );
    assert!((p - eq101).abs().max() < EXACT);
    let n4 = nalgebra::DVector::from_column_slice(&[1.0, 1.0, -1.0, -1.0]);
    assert!((asm.distribution_matrix() * n4).norm() < EXACT);
}

/// Eq. 134 and 136 for symmetric pyramids at several angles: Dᵖ = ½[1/a, 0, b/(b²+d²)]… and
/// 𝔻 = diag(2cos²γ, 2cos²γ, 4sin²γ).
#[test]
fn pyramid4_closed_forms_eq134_136() {
    for g in [15.0, 20.0, 30.0, 45.0, 60.0, 75.0] {
        let (b, a) = deg(g).sin_cos();
        let asm = WheelAssembly::pyramid4(deg(g));
        let dd = Matrix3::from_diagonal(&Vector3::new(2.0 * a * a, 2.0 * a * a, 4.0 * b * b));
        assert_mat_close(&asm.distortion_matrix(), &dd, EXACT);
        let p = asm.pseudo_inverse().unwrap();
        let z = 0.5 * b / (2.0 * b * b);
        let eq134 = DMatrix::from_row_slice(
            4,
            3,
            &[
                0.5 / a,
                0.0,
                z,
                -0.5 / a,
                0.0,
                z,
                0.0,
                0.5 / a,
                z,
                0.0,
                -0.5 / a,
                z,
            ],
        );
        assert!((p - eq134).abs().max() < 1e-11, "γ = {g}°");
    }
}

/// Eq. 134 for an asymmetric pyramid (wheels 1–2 at φ in x–z, 3–4 at γ in y–z):
/// `D Dᵀ = diag(2a², 2c², 2(b² + d²))` and `D⁺ = ½ [a⁻¹ 0 b/(b²+d²); …]` with
/// `a, b = cos φ, sin φ` and `c, d = cos γ, sin γ`.
#[test]
fn asymmetric_pyramid4_matches_eq134() {
    let (phi, gamma) = (deg(25.0), deg(35.0));
    let asm = WheelAssembly::pyramid4_asymmetric(phi, gamma);
    let (a, b, c, d) = (phi.cos(), phi.sin(), gamma.cos(), gamma.sin());
    let k = b * b + d * d;
    assert_mat_close(
        &asm.distortion_matrix(),
        &Matrix3::from_diagonal(&Vector3::new(2.0 * a * a, 2.0 * c * c, 2.0 * k)),
        EXACT,
    );
    let exact = DMatrix::from_row_slice(
        4,
        3,
        &[
            0.5 / a,
            0.0,
            b / (2.0 * k),
            -0.5 / a,
            0.0,
            b / (2.0 * k),
            0.0,
            0.5 / c,
            d / (2.0 * k),
            0.0,
            -0.5 / c,
            d / (2.0 * k),
        ],
    );
    assert!((asm.pseudo_inverse().unwrap() - exact).abs().max() < EXACT);
}

/// Eq. 138–140 and 161: 6-wheel pyramid; 𝔻(30°) = diag(2.25, 2.25, 1.5). Eq. 139 with its
/// fourth x entry read as −2/a (printed +2a⁻¹, a sign slip: Dᵖ₄ₓ = w₄ₓ/(3a²) = −1/(3a)).
#[test]
fn pyramid6_matches_eq138_140_161() {
    let asm = WheelAssembly::pyramid6(deg(30.0));
    assert_mat_close(
        &asm.distortion_matrix(),
        &Matrix3::from_diagonal(&Vector3::new(2.25, 2.25, 1.5)),
        EXACT,
    );
    for beta in [20.0, 35.0, 50.0] {
        let (b, a) = deg(beta).sin_cos();
        let asm = WheelAssembly::pyramid6(deg(beta));
        let r3 = 3f64.sqrt();
        let eq138 = DMatrix::from_row_slice(
            3,
            6,
            &[
                a,
                a / 2.0,
                -a / 2.0,
                -a,
                -a / 2.0,
                a / 2.0, //
                0.0,
                a * r3 / 2.0,
                a * r3 / 2.0,
                0.0,
                -a * r3 / 2.0,
                -a * r3 / 2.0, //
                b,
                b,
                b,
                b,
                b,
                b,
            ],
        );
        assert!((asm.distribution_matrix() - &eq138).abs().max() < EXACT);
        let dd = Matrix3::from_diagonal(&Vector3::new(3.0 * a * a, 3.0 * a * a, 6.0 * b * b));
        assert_mat_close(&asm.distortion_matrix(), &dd, EXACT);
        let eq139 = DMatrix::from_row_slice(
            3,
            6,
            &[
                2.0 / a,
                1.0 / a,
                -1.0 / a,
                -2.0 / a,
                -1.0 / a,
                1.0 / a, //
                0.0,
                r3 / a,
                r3 / a,
                0.0,
                -r3 / a,
                -r3 / a, //
                1.0 / b,
                1.0 / b,
                1.0 / b,
                1.0 / b,
                1.0 / b,
                1.0 / b,
            ],
        )
        .transpose()
            / 6.0;
        assert!((asm.pseudo_inverse().unwrap() - eq139).abs().max() < 1e-11);
    }
}

/// §10.2 / §9: two 4-wheel pyramids distort twice as much as one ("for n = 8 the distortion is
/// twice the one in fig. 47"); the orthogonal triad has 𝔻 = I and Dᵖ = Dᵀ (§9).
#[test]
fn double_pyramid_and_triad() {
    for g in [25.0, 30.0, 40.0] {
        let one = WheelAssembly::pyramid4(deg(g)).distortion_matrix();
        let two = WheelAssembly::double_pyramid4(deg(g), deg(45.0));
        assert_eq!(two.len(), 8);
        assert_mat_close(&two.distortion_matrix(), &(one * 2.0), EXACT);
        // Two coincident copies (the thesis' "two equal sets") distort the same.
        let same = WheelAssembly::double_pyramid4(deg(g), 0.0);
        assert_mat_close(&same.distortion_matrix(), &(one * 2.0), EXACT);
        // Any turn of the second set keeps the z entry and the x–y trace (a rotation about z).
        let turned = WheelAssembly::double_pyramid4(deg(g), deg(20.0)).distortion_matrix();
        assert!((turned[(2, 2)] - 2.0 * one[(2, 2)]).abs() < EXACT);
        assert!(
            (turned[(0, 0)] + turned[(1, 1)] - 2.0 * (one[(0, 0)] + one[(1, 1)])).abs() < EXACT
        );
    }
    // eq. 137 doubled at 30°: diag(3, 3, 2).
    assert_mat_close(
        &WheelAssembly::double_pyramid4(deg(30.0), 0.0).distortion_matrix(),
        &Matrix3::from_diagonal(&Vector3::new(3.0, 3.0, 2.0)),
        EXACT,
    );
    let tri = WheelAssembly::orthogonal_triad();
    assert_mat_close(&tri.distortion_matrix(), &Matrix3::identity(), EXACT);
    assert!(
        (tri.pseudo_inverse().unwrap() - tri.distribution_matrix().transpose())
            .abs()
            .max()
            < EXACT
    );
}

/// Wheel loss: the 30° pyramid without wheel 4 (0, −c, s) has, by hand,
/// 𝔻 = [[2c², 0, 0], [0, c², cs], [0, cs, 3s²]] = [[1.5, 0, 0], [0, 0.75, √3/4], [0, √3/4, 0.75]]
/// (docs/design-notes.md §3: non-diagonal after a loss).
#[test]
fn wheel_loss_distortion_is_full_matrix() {
    let asm = WheelAssembly::pyramid4(deg(30.0)).without(4);
    let r = 3f64.sqrt() / 4.0;
    let dd = Matrix3::new(1.5, 0.0, 0.0, 0.0, 0.75, r, 0.0, r, 0.75);
    assert_mat_close(&asm.distortion_matrix(), &dd, EXACT);
    let tri = WheelAssembly::orthogonal_triad();
    assert_eq!(
        tri.without(9),
        tri,
        "removing an absent wheel changes nothing"
    );
}

#[test]
fn assembly_errors_name_the_problem() {
    assert_eq!(pseudo_inverse_of(&[]), Err(ControlError::EmptyAssembly));
    assert_eq!(
        WheelAssembly::from_axes(&[]),
        Err(adcs_actuators::ActuatorError::EmptyAssembly)
    );
    assert!(matches!(
        WheelAssembly::from_axes(&[(0, Vector3::x()), (1, Vector3::zeros())]),
        Err(adcs_actuators::ActuatorError::Invalid {
            field: "axis_b",
            ..
        })
    ));
    assert!(matches!(
        WheelAssembly::from_axes(&[(2, Vector3::x()), (2, Vector3::y())]),
        Err(adcs_actuators::ActuatorError::DuplicateWheelId { id: 2 })
    ));
    // A flat pyramid has no z authority.
    assert_eq!(
        pseudo_inverse_of(&WheelAssembly::pyramid4(0.0).axes()),
        Err(ControlError::SingularAssembly { rank: 2 })
    );
    // Two axes span only a plane (the layout is accepted; the math refuses it).
    let two = WheelAssembly::from_axes(&[
        (7, Vector3::new(0.0, 0.0, 2.0)),
        (3, Vector3::new(1.0, 1.0, 0.0)),
    ])
    .unwrap();
    assert_eq!(
        pseudo_inverse_of(&two.axes()),
        Err(ControlError::SingularAssembly { rank: 2 })
    );
    // A non-finite inclination is refused where the axes are used.
    assert!(matches!(
        pseudo_inverse_of(&WheelAssembly::pyramid4(f64::NAN).axes()),
        Err(ControlError::NonFinite { .. })
    ));
    assert!(distribution_sweep(WheelAssembly::pyramid4, &[f64::NAN]).is_err());
}

/// Figs 47 and 49: the sweep rows against the closed forms, and the thesis' statements: no xy
/// distortion at 45° and no z distortion at 30° (4 wheels); 𝔻 ≤ 2 in both directions over
/// 25°–45° (4 wheels, "less than 100 %"); the 6-wheel xy and z distortions are equal at
/// tan²β = 1/2 (β = 35.26°, the "small distortion between 35° and 40°").
#[test]
fn sweep_rows_match_closed_forms_and_thesis_statements() {
    let angles: Vec<f64> = (1..90).map(|d| deg(f64::from(d))).collect();
    let rows4 = distribution_sweep(WheelAssembly::pyramid4, &angles).unwrap();
    for r in &rows4 {
        let (b, a) = r.angle_rad.sin_cos();
        assert!((r.dot_xy - a).abs() < EXACT && (r.dot_z - b).abs() < EXACT);
        assert!((r.pinv_xy - 0.5 / a).abs() < 1e-10 && (r.pinv_z - 0.25 / b).abs() < 1e-10);
        assert!(
            (r.distortion_xy - r.dot_xy / r.pinv_xy).abs() < 1e-10,
            "eq. 133 ratio form"
        );
        assert!((r.distortion_z - r.dot_z / r.pinv_z).abs() < 1e-10);
    }
    let at = |rows: &[adcs_control::distortion::SweepRow], d: usize| rows[d - 1];
    assert!(at(&rows4, 45).distortion_xy_percent().abs() < 1e-9);
    assert!(at(&rows4, 30).distortion_z_percent().abs() < 1e-9);
    for d in 25..45 {
        let r = at(&rows4, d);
        assert!(
            r.distortion_xy_percent().abs() < 100.0 && r.distortion_z_percent().abs() < 100.0,
            "{d}°"
        );
    }
    let rows6 = distribution_sweep(WheelAssembly::pyramid6, &angles).unwrap();
    for r in &rows6 {
        let (b, a) = r.angle_rad.sin_cos();
        assert!(
            (r.pinv_xy - 1.0 / (3.0 * a)).abs() < 1e-10
                && (r.pinv_z - 1.0 / (6.0 * b)).abs() < 1e-10
        );
    }
    let balanced = (0.5f64).sqrt().atan();
    let row = distribution_sweep(WheelAssembly::pyramid6, &[balanced]).unwrap()[0];
    assert!((row.distortion_xy - row.distortion_z).abs() < 1e-12);
    assert!(distribution_sweep(WheelAssembly::pyramid4, &[0.0]).is_err());
}

/// Eq. 157–160 and 162: √λ scaling of ω_n and ζ along the principal directions.
#[test]
fn effective_response_eq158_160_162() {
    let r4 = distortion_report(
        &WheelAssembly::pyramid4(deg(30.0)).distortion_matrix(),
        0.1,
        1.5,
    )
    .unwrap();
    // Eq. 160 prints 1.2247 (4 decimals): √1.5 = 1.224744…
    assert!((r4.principal[0].scale - 1.2247).abs() < 5e-5);
    assert!((r4.principal[1].scale - 1.2247).abs() < 5e-5);
    assert!((r4.principal[2].scale - 1.0).abs() < EXACT);
    // §10.2 text: ω̌ = 0.123 and ζ̌ = 1.84 in xy. √1.5·0.1 = 0.12247 (the thesis rounds it up to
    // 0.123), √1.5·1.5 = 1.8371: bounds of 1e-3 and 5e-3 cover the printed rounding.
    assert!((r4.principal[0].effective_omega_n_rad_s - 0.123).abs() < 1e-3);
    assert!((r4.principal[0].effective_zeta - 1.84).abs() < 5e-3);
    assert!(!r4.any_underdamped());
    let r6 = distortion_report(
        &WheelAssembly::pyramid6(deg(30.0)).distortion_matrix(),
        0.1,
        1.5,
    )
    .unwrap();
    assert!((r6.principal[0].scale - 1.5).abs() < EXACT);
    assert!((r6.principal[2].scale - 1.2247).abs() < 5e-5);
    // z of the 4-pyramid is the eigenvector of λ = 1.
    assert!((r4.principal[2].direction_b.z.abs() - 1.0).abs() < EXACT);
}

/// §10.2 warning: removing a wheel can make the loop under-damped. Pyramid without wheel 4:
/// eigenvalues 1.5 and 0.75 ± √3/4 (hand, from the matrix above); the smallest,
/// 0.75 − 0.4330 = 0.3170, gives ζ̌ = 1.5·√0.317 = 0.845 < 1.
#[test]
fn wheel_loss_flags_underdamping() {
    let dd = WheelAssembly::pyramid4(deg(30.0))
        .without(4)
        .distortion_matrix();
    let rep = distortion_report(&dd, 0.1, 1.5).unwrap();
    let lmin = 0.75 - 3f64.sqrt() / 4.0;
    assert!((rep.principal[2].eigenvalue - lmin).abs() < EXACT);
    assert!((rep.principal[0].eigenvalue - 1.5).abs() < EXACT);
    assert!((rep.principal[2].effective_zeta - 1.5 * lmin.sqrt()).abs() < EXACT);
    assert!(rep.principal[2].underdamped && rep.any_underdamped());
}

/// Roots of s² + 2ζω s + ω² (quadratic formula), the independent truth for the 6×6 modes.
fn second_order_roots(omega: f64, zeta: f64) -> [Complex<f64>; 2] {
    let disc = Complex::new(zeta * zeta - 1.0, 0.0).sqrt() * omega;
    [
        Complex::new(-zeta * omega, 0.0) + disc,
        Complex::new(-zeta * omega, 0.0) - disc,
    ]
}

fn assert_same_roots(mut got: Vec<Complex<f64>>, mut want: Vec<Complex<f64>>, tol: f64) {
    let key =
        |a: &Complex<f64>, b: &Complex<f64>| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im));
    got.sort_by(key);
    want.sort_by(key);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).norm() < tol, "{g} vs {w}\n{got:?}\n{want:?}");
    }
}

/// The linearised 6×6 loop: for each eigenvalue λ of 𝔻 the modes are the roots of
/// s² + 2ζω_nλ s + ω_n²λ = 0 (eq. 157), checked by the quadratic formula — here for the wheel-loss
/// assembly (non-diagonal 𝔻) and a non-diagonal inertia with the full-J gains of eq. 154.
#[test]
fn closed_loop_modes_match_quadratic_roots() {
    // Eigenvalues from a 6×6 Schur decomposition of a matrix with entries ~0.1: 1e-9 is far above
    // its round-off (~1e-15) and far below any physical difference.
    const EIG_TOL: f64 = 1e-9;
    let j = Matrix3::new(1.9, 0.1, -0.05, 0.1, 5.6, 0.2, -0.05, 0.2, 5.3);
    let (wn, zeta) = (0.1, 1.5);
    let gains = PdGains::from_response(&j, wn, zeta).unwrap();
    let dd = WheelAssembly::pyramid4(deg(30.0))
        .without(4)
        .distortion_matrix();
    let modes = closed_loop_modes(&dd, &j, &gains).unwrap();
    let lambdas = [1.5, 0.75 + 3f64.sqrt() / 4.0, 0.75 - 3f64.sqrt() / 4.0];
    let want: Vec<_> = lambdas
        .iter()
        .flat_map(|l| second_order_roots(wn * l.sqrt(), zeta * l.sqrt()))
        .collect();
    assert_same_roots(modes.eigenvalues.to_vec(), want, EIG_TOL);
    assert!(modes.is_stable());
    // Under-damped pair: ζ̌ = 0.845 → the minimum modal damping ratio is that ζ̌.
    assert!((modes.min_damping_ratio - 1.5 * lambdas[2].sqrt()).abs() < 1e-9);
    // Slowest decay: the over-damped λ = 1.5 pair's slow root.
    let slow = second_order_roots(wn * 1.5f64.sqrt(), zeta * 1.5f64.sqrt())[0].re;
    assert!((modes.stability_margin_rad_s + slow).abs() < EIG_TOL);
    // Undistorted with ζ = 1: a double root at −ω_n (eq. 151–152). Defective eigenvalues are
    // perturbed by ~√(round-off) ≈ 1e-8, hence the looser bound.
    let g1 = PdGains::from_response(&inertia(), wn, 1.0).unwrap();
    let m1 = closed_loop_modes(&Matrix3::identity(), &inertia(), &g1).unwrap();
    for l in m1.eigenvalues {
        assert!((l - Complex::new(-wn, 0.0)).norm() < 1e-6, "{l}");
    }
    // A reversed torque sign destabilises the loop (the "no minus sign" of eq. 146 matters).
    let bad = closed_loop_modes(&(-Matrix3::identity()), &inertia(), &g1).unwrap();
    assert!(!bad.is_stable());
}

// ---------------------------------------------------------------------------------------------
// Target attitude and PD law (eq. 141–154)
// ---------------------------------------------------------------------------------------------

/// Eq. 141–142: q_yaw ⊗ q_pitch ⊗ q_roll has A = A₃(ψ) A₂(θ) A₁(φ) (eq. 3–5 matrices).
#[test]
fn euler123_target_matches_elementary_matrices() {
    let (r, p, y) = (deg(30.0), deg(-12.0), deg(47.0));
    let q = attitude_from_euler123(r, p, y);
    let want = elementary_matrix(Axis::Z, y)
        * elementary_matrix(Axis::Y, p)
        * elementary_matrix(Axis::X, r);
    assert_mat_close(&attitude_matrix(&q), &want, EXACT);
    assert_mat_close(
        &attitude_matrix(&q),
        &euler_to_matrix(EulerSequence::S123, [r, p, y]),
        EXACT,
    );
}

/// Eq. 143 (factor order corrected): a 30° roll relative to LVLH must turn the body about the
/// LVLH x axis, so the body z axis is cos φ o₃ − sin φ o₂ and body x is o₁, with the LVLH triad
/// built explicitly from r and v of an inclined orbit. The printed order (as an eq. 7 product)
/// fails this check.
#[test]
fn desired_attitude_rolls_about_lvlh_x() {
    let orbit = common::CircularOrbit::infante();
    let a_li = orbit.lvlh_matrix(1234.0);
    let (o1, o2, o3) = (
        a_li.row(0).transpose(),
        a_li.row(1).transpose(),
        a_li.row(2).transpose(),
    );
    let q_li = quaternion_from_matrix(&a_li);
    let phi = deg(30.0);
    let q_d = desired_attitude(&q_li, &attitude_from_euler123(phi, 0.0, 0.0));
    let a_d = attitude_matrix(&q_d);
    assert!((a_d.row(0).transpose() - o1).norm() < EXACT);
    assert!((a_d.row(2).transpose() - (o3 * phi.cos() - o2 * phi.sin())).norm() < EXACT);
    let printed = adcs_attitude::thesis_product(&q_li, &attitude_from_euler123(phi, 0.0, 0.0));
    assert!((attitude_matrix(&printed).row(0).transpose() - o1).norm() > 0.1);
}

/// Eq. 144–145: q̂ = δq ⊗ q_d, and a small rotation δθ of the body away from the target gives
/// δq₁:₃ ≈ δθ/2 (A(δq) ≈ I − [δθ×]).
#[test]
fn error_quaternion_eq145() {
    let q_d = UnitQuaternion::from_euler_angles(0.4, -0.3, 2.0);
    let dtheta = Vector3::new(1e-4, -2e-4, 3e-4);
    // Body rotated by +δθ from the desired frame: A(q̂) = (I − [δθ×]) A(q_d) to first order.
    let a_hat =
        adcs_attitude::quaternion_from_matrix(&(elementary_rot(&dtheta) * attitude_matrix(&q_d)));
    let dq = attitude_error(&a_hat, &q_d);
    // Second-order terms: |δθ|²/8 ≈ 2e-8 relative.
    assert!((dq.imag() - dtheta / 2.0).norm() < 1e-11);
    let back = adcs_attitude::thesis_product(&dq, &q_d);
    assert!(back.angle_to(&a_hat) < 1e-12);
}

/// Exact rotation matrix exp(−[δθ×]) (passive, the attitude of a frame rotated by +δθ).
fn elementary_rot(dtheta: &Vector3<f64>) -> Matrix3<f64> {
    UnitQuaternion::from_scaled_axis(*dtheta)
        .to_rotation_matrix()
        .matrix()
        .transpose()
}

/// Eq. 153: K_p = 2Jω_n², K_d = 2Jζω_n, by hand for J = diag(1.9, 5.6, 5.3):
/// dynamic set (0.1, 1.5): K_p = (0.038, 0.112, 0.106) N m, K_d = (0.57, 1.68, 1.59) N m s;
/// cruise set (0.01, 3): K_p = (3.8e-4, 1.12e-3, 1.06e-3), K_d = (0.114, 0.336, 0.318).
#[test]
#[allow(clippy::approx_constant)] // 0.318 N m s is K_d,z = 2·5.3·3·0.01, not 1/π
fn gains_eq153_by_hand() {
    let d = PdGains::dynamic(&inertia()).unwrap();
    assert!((d.kp_nm.diagonal() - Vector3::new(0.038, 0.112, 0.106)).norm() < EXACT);
    assert!((d.kd_nms.diagonal() - Vector3::new(0.57, 1.68, 1.59)).norm() < EXACT);
    let c = PdGains::cruise(&inertia()).unwrap();
    assert!((c.kp_nm.diagonal() - Vector3::new(3.8e-4, 1.12e-3, 1.06e-3)).norm() < EXACT);
    assert!((c.kd_nms.diagonal() - Vector3::new(0.114, 0.336, 0.318)).norm() < EXACT);
    assert!(PdGains::from_response(&inertia(), 0.0, 1.0).is_err());
    assert!(PdGains::from_response(&-inertia(), 0.1, 1.0).is_err());
}

/// Eq. 146 by hand: body rolled +10° from an inertial target and rotating at +0.01 rad/s about x.
/// δq = (sin 5°, 0, 0, cos 5°), L_x = K_p sin 5° + K_d (1 + sin²5°) 0.01 — positive: the motor
/// pushes the wheel +x, the body feels −x, restoring (docs/design-notes.md §2).
#[test]
fn pd_torque_by_hand_and_sign() {
    let g = PdGains::dynamic(&inertia()).unwrap();
    let target = TargetAttitude::inertial(UnitQuaternion::identity());
    let q_hat = adcs_attitude::from_thesis([deg(5.0).sin(), 0.0, 0.0, deg(5.0).cos()]).unwrap();
    let w = Vector3::new(0.01, 0.0, 0.0);
    let out = pd_control(&g, &q_hat, &w, &target).unwrap();
    let s = deg(5.0).sin();
    let want = 0.038 * s + 0.57 * (1.0 + s * s) * 0.01;
    assert!((out.torque_nm - Vector3::new(want, 0.0, 0.0)).norm() < EXACT);
    // Anti-unwinding: −q̂ is the same attitude and must give the same torque.
    let neg = UnitQuaternion::new_unchecked(-q_hat.into_inner());
    let out_neg = pd_control(&g, &neg, &w, &target).unwrap();
    assert!((out_neg.torque_nm - out.torque_nm).norm() < EXACT);
    // A 350° error is a −10° error: the P term reverses.
    let far = adcs_attitude::from_thesis([deg(175.0).sin(), 0.0, 0.0, deg(175.0).cos()]).unwrap();
    let t = pd_torque(&g, &far, &Vector3::zeros());
    assert!(t.x < 0.0 && (t.x + 0.038 * s).abs() < EXACT);
    assert!(pd_control(&g, &q_hat, &Vector3::new(f64::NAN, 0.0, 0.0), &target).is_err());
}

/// ω_local: a body held at a fixed offset in LVLH, co-rotating with it, has ω_local = 0 and feels
/// only the P term; ω_local equals ω_BI − A(q̂) A(q_LI)ᵀ ω_LI^L (the GCI route).
#[test]
fn omega_local_subtracts_lvlh_rate() {
    let orbit = common::CircularOrbit::infante();
    let a_li = orbit.lvlh_matrix(500.0);
    let q_li = quaternion_from_matrix(&a_li);
    let w_l = orbit.lvlh_rate_l();
    let target = TargetAttitude::lvlh_euler123(&q_li, [deg(30.0), deg(5.0), 0.0], &w_l);
    // Estimated body: rolled 31° instead of 30°, fixed in LVLH.
    let q_att_hat = attitude_from_euler123(deg(31.0), deg(5.0), 0.0);
    let q_hat = desired_attitude(&q_li, &q_att_hat);
    let omega_bi = to_body(&q_att_hat, &w_l); // the body's GCI rate when fixed in LVLH
    let g = PdGains::dynamic(&inertia()).unwrap();
    let out = pd_control(&g, &q_hat, &omega_bi, &target).unwrap();
    assert!(out.omega_local_b_rad_s.norm() < 1e-18);
    assert!((out.torque_nm - pd_torque(&g, &out.dq, &Vector3::zeros())).norm() < EXACT);
    // Same quantity via GCI: A(q̂) A(q_LI)ᵀ ω_L.
    let other = attitude_matrix(&q_hat) * a_li.transpose() * w_l;
    let probe = Vector3::new(1e-3, -2e-3, 4e-4);
    let out2 = pd_control(&g, &q_hat, &probe, &target).unwrap();
    assert!((out2.omega_local_b_rad_s - (probe - other)).norm() < 1e-17);
}

// ---------------------------------------------------------------------------------------------
// Distribution laws (eq. 101–102, 132)
// ---------------------------------------------------------------------------------------------

fn random_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// (a) delivers 𝔻 L; (b) delivers L with the smallest wheel-torque norm of all exact solutions
/// (adding any null-space vector n₄ only increases it); (c) each wheel's registry row equals its
/// row of the central pseudo-inverse.
#[test]
fn dot_pinv_and_registry_agree_with_theory() {
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let axes = asm.axes();
    let l = Vector3::new(2e-3, -1e-3, 5e-4);
    let dot = dot_shares(&axes, &l);
    assert!((delivered_torque(&axes, &dot) - asm.distortion_matrix() * l).norm() < 1e-15);
    let p = pseudo_inverse_shares(&axes, &l).unwrap();
    assert!((delivered_torque(&axes, &p) - l).norm() < 1e-15);
    let norm = |u: &[f64]| u.iter().map(|x| x * x).sum::<f64>().sqrt();
    for k in [-1e-3, -1e-5, 1e-5, 1e-3] {
        let shifted: Vec<f64> = p
            .iter()
            .zip([1.0, 1.0, -1.0, -1.0])
            .map(|(u, n)| u + k * n)
            .collect();
        assert!((delivered_torque(&axes, &shifted) - l).norm() < 1e-15);
        assert!(norm(&shifted) > norm(&p));
    }
    let registry = registry(&asm);
    let pinv = asm.pseudo_inverse().unwrap();
    for (i, (id, _)) in registry.iter().enumerate() {
        let r = RegistryAllocator::new(*id, &registry).unwrap();
        assert_eq!(r.rank(), 3);
        for c in 0..3 {
            assert!((r.row()[c] - pinv[(i, c)]).abs() < EXACT);
        }
        assert!((r.share(&l) - p[i]).abs() < 1e-15);
    }
}

/// (c) membership change: wheel 4 leaves; the others recompute (and only then) and the three
/// remaining wheels deliver L exactly; registry errors name the problem.
#[test]
fn registry_recomputes_on_membership_change() {
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let full = registry(&asm);
    let mut allocs: Vec<RegistryAllocator> = full[..3]
        .iter()
        .map(|(id, _)| RegistryAllocator::new(*id, &full).unwrap())
        .collect();
    assert!(
        !allocs[0].update(&full).unwrap(),
        "no change, no recomputation"
    );
    let reduced = registry(&asm.without(4));
    for a in &mut allocs {
        assert!(a.update(&reduced).unwrap());
    }
    let l = Vector3::new(-3e-3, 2e-3, 1e-3);
    let u: Vec<f64> = allocs.iter().map(|a| a.share(&l)).collect();
    let axes: Vec<_> = reduced.iter().map(|(_, w)| *w).collect();
    assert!((delivered_torque(&axes, &u) - l).norm() < 1e-15);
    let mut swapped = full.clone();
    swapped.swap(0, 1);
    assert!(matches!(
        allocs[0].update(&swapped),
        Err(ControlError::RegistryNotSorted { index: 1, id: 1 })
    ));
    let mut lone = RegistryAllocator::new(WheelId(1), &full).unwrap();
    assert_eq!(
        lone.update(&full[1..]),
        Err(ControlError::OwnWheelMissing { id: 1 })
    );
    // Two wheels left: rank 2, least-squares row reported.
    let two = RegistryAllocator::new(WheelId(1), &full[..2]).unwrap();
    assert_eq!(two.rank(), 2);
}

/// Drives blind allocators with random command directions and the exact delivered torque
/// (τ = D P L), returning the final effective map M = D P.
fn run_blind(
    allocs: &mut [BlindAllocator],
    axes: &[Unit<Vector3<f64>>],
    updates: usize,
    seed: u64,
) -> Matrix3<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..updates {
        let l = random_unit(&mut rng) * 5e-3;
        let u: Vec<f64> = allocs.iter().map(|a| a.share(&l)).collect();
        let tau = delivered_torque(axes, &u);
        for a in allocs.iter_mut() {
            a.adapt(&l, &tau);
        }
    }
    effective_map(allocs, axes)
}

fn effective_map(allocs: &[BlindAllocator], axes: &[Unit<Vector3<f64>>]) -> Matrix3<f64> {
    axes.iter().zip(allocs).fold(Matrix3::zeros(), |m, (w, a)| {
        m + w.into_inner() * a.row().transpose()
    })
}

/// (d) The blind row converges to the minimum-norm pseudo-inverse (eq. 101 numbers) with exact
/// torque feedback, and after a wheel loss to the inverse of the remaining 3×3 D — the analysis in
/// the `distribution` module doc.
#[test]
fn blind_rows_converge_to_pseudo_inverse() {
    // Contraction (1 − μλ) per update along each excited direction, λ ≥ 1, μ = 0.05, with random
    // directions ≈ 1/3 of an update each: (1 − 0.05/3)^3000 ≈ 1e-22; 1e-9 leaves margin for the
    // randomness of the excitation.
    const CONVERGED: f64 = 1e-9;
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let axes = asm.axes();
    let cfg = BlindConfig {
        step: 0.05,
        ..BlindConfig::default()
    };
    let mut allocs: Vec<BlindAllocator> = axes
        .iter()
        .map(|w| BlindAllocator::new(*w, cfg).unwrap())
        .collect();
    let m0 = effective_map(&allocs, &axes);
    assert_mat_close(&m0, &asm.distortion_matrix(), EXACT);
    let m = run_blind(&mut allocs, &axes, 3000, 7);
    assert_mat_close(&m, &Matrix3::identity(), CONVERGED);
    let s = 1.0 / 3f64.sqrt();
    let eq101 = [[s, 0.0, 0.5], [-s, 0.0, 0.5], [0.0, s, 0.5], [0.0, -s, 0.5]];
    for (a, e) in allocs.iter().zip(eq101) {
        assert!(
            (a.row() - Vector3::from(e)).norm() < CONVERGED,
            "{}",
            a.row()
        );
    }
    // Wheel 4 (index 3) fails: the three others keep adapting, blind, to D₃⁻¹.
    let axes3 = axes[..3].to_vec();
    let mut allocs3 = allocs[..3].to_vec();
    let m3_before = effective_map(&allocs3, &axes3);
    assert!((m3_before - Matrix3::identity()).norm() > 0.1);
    let m3 = run_blind(&mut allocs3, &axes3, 6000, 8);
    assert_mat_close(&m3, &Matrix3::identity(), CONVERGED);
    let d3 = Matrix3::from_columns(&[
        axes3[0].into_inner(),
        axes3[1].into_inner(),
        axes3[2].into_inner(),
    ]);
    let d3_inv = d3.try_inverse().unwrap();
    for (i, a) in allocs3.iter().enumerate() {
        assert!((a.row() - d3_inv.row(i).transpose()).norm() < 1e-8);
    }
}

/// (d) The stability bound 0 < μ λ_max(𝔻) < 2: with the command held along x (λ = 1.5 for the
/// 30° pyramid), μ = 1.2 (μλ = 1.8) contracts the error and μ = 1.5 (μλ = 2.25) diverges.
#[test]
fn blind_step_stability_bound() {
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let axes = asm.axes();
    let l = Vector3::new(5e-3, 0.0, 0.0);
    let err_after = |mu: f64| {
        let cfg = BlindConfig {
            step: mu,
            max_row_norm: 1e9,
            regularisation_nm2: 0.0,
            ..BlindConfig::default()
        };
        let mut allocs: Vec<BlindAllocator> = axes
            .iter()
            .map(|w| BlindAllocator::new(*w, cfg).unwrap())
            .collect();
        for _ in 0..40 {
            let u: Vec<f64> = allocs.iter().map(|a| a.share(&l)).collect();
            let tau = delivered_torque(&axes, &u);
            allocs.iter_mut().for_each(|a| {
                a.adapt(&l, &tau);
            });
        }
        ((effective_map(&allocs, &axes) - Matrix3::identity()) * Vector3::x()).norm()
    };
    // Initial error along x is 0.5; predicted |1 − μλ|^40: 0.8^40 ≈ 1.3e-4, 1.25^40 ≈ 7.5e3.
    let stable = err_after(1.2);
    let unstable = err_after(1.5);
    assert!((stable - 0.5 * 0.8f64.powi(40)).abs() < 1e-9, "{stable}");
    assert!(
        (unstable - 0.5 * 1.25f64.powi(40)).abs() / unstable < 1e-9,
        "{unstable}"
    );
    // Dead zone: a tiny command does not adapt.
    let mut a = BlindAllocator::new(axes[0], BlindConfig::default()).unwrap();
    assert!(!a.adapt(&Vector3::new(1e-6, 0.0, 0.0), &Vector3::zeros()));
    assert_eq!(*a.row(), axes[0].into_inner());
}

// ---------------------------------------------------------------------------------------------
// Detumbling (eq. 163–171)
// ---------------------------------------------------------------------------------------------

/// Eq. 169 and 174 by hand for Infante (500 km circular, i = 97.4°, J_min = 1.9 kg m²).
/// Values from: python3 -c "import math; mu=3.986004418e14; r=6378137.0+500e3;
/// n=math.sqrt(mu/r**3); i=math.radians(97.4); print(n, 2*n*(1+math.sin(i))*1.9, n*(1+math.sin(i)))"
/// (Python 3.11 float arithmetic) → 0.0011067834463349404 0.00837652495765944 0.0022043486730682735
#[test]
fn k_star_and_k_prime_by_hand() {
    let n = 0.001_106_783_446_334_940_4;
    assert!((k_star_nms(n, deg(97.4), 1.9).unwrap() - 0.008_376_524_957_659_44).abs() < 1e-15);
    assert!((k_prime_per_s(n, deg(97.4)).unwrap() - 0.002_204_348_673_068_273_5).abs() < 1e-15);
    // Eq. 174: k' = k*/(2 J_min).
    assert!(
        (k_prime_per_s(n, deg(97.4)).unwrap() - k_star_nms(n, deg(97.4), 1.9).unwrap() / 3.8).abs()
            < 1e-15
    );
    assert!(k_star_nms(-1.0, 0.0, 1.0).is_err());
}

/// Eq. 163–164: m × B = −k (I − bbᵀ) ω with b = B/‖B‖ (the vector triple product), so ω·L ≤ 0.
#[test]
fn gyro_feedback_torque_identity_and_dissipation() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let w = random_unit(&mut rng) * 0.08;
        let b = random_unit(&mut rng) * 3e-5;
        let k = 6e-3;
        let m = gyro_feedback_dipole(k, &w, &b).unwrap();
        let torque = m.cross(&b);
        let bh = b.normalize();
        let want = -(Matrix3::identity() - bh * bh.transpose()) * w * k;
        assert!((torque - want).norm() < 1e-15 * k.max(1.0));
        assert!(w.dot(&torque) <= 1e-20);
    }
    assert!(matches!(
        gyro_feedback_dipole(1e-3, &Vector3::x(), &Vector3::zeros()),
        Err(ControlError::WeakField { .. })
    ));
}

/// B-dot (eq. 166 on the unit direction) equals the gyro law in the limit of eq. 165: a body
/// spinning at ω in a constant inertial field sees b(t) = A(t) b_I, and the backward difference
/// over 0.01 s gives the gyro dipole to O(‖ω‖Δt) ≈ 1e-3.
#[test]
fn bdot_matches_gyro_law_for_rotation_in_fixed_field() {
    const DT_S: f64 = 0.01;
    // First-order difference of a rotation at ‖ω‖ = 0.087 rad/s: relative error ≈ ‖ω‖Δt/2 ≈ 4e-4.
    const REL_TOL: f64 = 2e-3;
    let w = Vector3::new(0.05, 0.05, 0.05);
    let b_i = Vector3::new(2e-5, -1e-5, 3e-5);
    let q0 = UnitQuaternion::from_euler_angles(0.3, 0.2, -0.4);
    // Body rotating at constant ω (body = inertial rate axis for a constant-ω spin).
    let q1 = q0 * UnitQuaternion::from_scaled_axis(w * DT_S);
    let (b_prev, b_now) = (to_body(&q0, &b_i), to_body(&q1, &b_i));
    let k = 6e-3;
    let m_bdot = bdot_dipole(k, &b_now, &b_prev, DT_S).unwrap();
    let m_gyro = gyro_feedback_dipole(k, &w, &b_now).unwrap();
    let rel = (m_bdot - m_gyro).norm() / m_gyro.norm();
    assert!(rel < REL_TOL, "relative difference {rel:e}");
    // Bang-bang: opposite sign to each Ḃ component, at the limits.
    let lim = DipoleLimits::infante();
    let bb = bang_bang_dipole(&lim, &b_now, &b_prev, DT_S).unwrap();
    let bdot = b_now - b_prev;
    for i in 0..3 {
        assert_eq!(bb[i], -lim.max_a_m2[i] * bdot[i].signum());
    }
}

/// Direction-preserving saturation by hand: (1.04, 0.26, 0.5) exceeds x by 2× → (0.52, 0.13, 0.25).
#[test]
fn dipole_saturation_preserves_direction() {
    let lim = DipoleLimits::infante();
    let s = lim.saturate(&Vector3::new(1.04, 0.26, 0.5));
    assert!((s - Vector3::new(0.52, 0.13, 0.25)).norm() < EXACT);
    let inside = Vector3::new(0.1, -0.2, 0.9);
    assert_eq!(lim.saturate(&inside), inside);
    let z = lim.saturate(&Vector3::new(0.1, 0.1, -3.0));
    assert!((z - Vector3::new(0.1, 0.1, -3.0) / 3.0).norm() < EXACT);
}

/// Eq. 170–171: k** = k/(φp + ε), p = ‖ω‖/(√3 ω_max): p = 0 → k/ε; p = 1 → k/(φ + ε);
/// table 8 presets (0.75k*, k*, k*, 1.5k*); missing inputs are refused by name.
#[test]
fn dynamic_gain_and_table8() {
    let dg = DynamicGain {
        rate_factor: 12.0,
        epsilon: 1.0,
        omega_max_rad_s: 0.1,
    };
    assert!((dg.gain(2.0, 0.0) - 2.0).abs() < EXACT);
    assert!((dg.gain(2.0, 3f64.sqrt() * 0.1) - 2.0 / 13.0).abs() < EXACT);
    assert!(
        (dg.gain(2.0, 10.0) - 2.0 / 13.0).abs() < EXACT,
        "p clamped to 1"
    );
    let ks = 8e-3;
    assert_eq!(
        DetumbleLaw::table8(Table8Row::GyroStatic, ks, 0.1),
        DetumbleLaw::GyroStatic { k_nms: 6e-3 }
    );
    assert_eq!(
        DetumbleLaw::table8(Table8Row::BdotDynamic, ks, 0.1),
        DetumbleLaw::BdotDynamic {
            k_nms: 1.2e-2,
            dynamic: dg
        }
    );
    let lim = DipoleLimits::infante();
    let b = Vector3::new(2e-5, 1e-5, -3e-5);
    let law = DetumbleLaw::table8(Table8Row::GyroDynamic, ks, 0.1);
    assert!(matches!(
        law.dipole(None, &b, None, 1.0, &lim),
        Err(ControlError::MissingInput {
            field: "omega_b_rad_s",
            ..
        })
    ));
    let bd = DetumbleLaw::table8(Table8Row::BdotStatic, ks, 0.1);
    assert!(matches!(
        bd.dipole(None, &b, None, 1.0, &lim),
        Err(ControlError::MissingInput {
            field: "b_prev_t",
            ..
        })
    ));
    // Dynamic gyro law: ‖ω‖ = √3·0.05 → p = 0.5, k** = k*/7.
    let w = Vector3::new(0.05, 0.05, 0.05);
    let m = law.dipole(Some(&w), &b, None, 1.0, &lim).unwrap();
    let want = lim.saturate(&gyro_feedback_dipole(ks / 7.0, &w, &b).unwrap());
    assert!((m - want).norm() < 1e-12);
}

/// Closed-loop detumbling against the analytic solution: isotropic J, ω ⟂ B_I (fixed in GCI),
/// gyro law unsaturated: the torque is −kω (ω keeps its direction, in body and in GCI, and stays
/// ⟂ B), so ω(t) = ω₀ e^{−kt/J}. The dipole is held over 0.05 s steps (zero-order hold), whose
/// exact discrete solution is ω₀ (1 − kh/J)^N; both are checked.
#[test]
fn gyro_detumbling_decays_exponentially() {
    // RK4 integrates the held, linear-in-ω torque exactly (ω̇ constant over a step).
    const DISCRETE_TOL: f64 = 1e-12;
    // Hold vs continuous: per step (kh/J)²/2 = 1.25e-9 relative, over 20 000 steps 2.5e-5.
    const CONTINUOUS_TOL: f64 = 1e-4;
    let (j, k, h, n) = (4.0, 4e-3, 0.05, 20_000);
    let mut p = common::Plant::new(
        Matrix3::identity() * j,
        WheelAssembly::orthogonal_triad().axes(),
    );
    let b_i = Vector3::new(0.0, 0.0, 3e-5);
    p.omega_b = Vector3::new(0.03, -0.04, 0.0);
    let w0 = p.omega_b.norm();
    let huge = DipoleLimits {
        max_a_m2: Vector3::repeat(1e9),
    };
    let law = DetumbleLaw::GyroStatic { k_nms: k };
    for _ in 0..n {
        let b_b = to_body(&p.q_bi, &b_i);
        let m = law
            .dipole(Some(&p.omega_b), &b_b, None, 1.0, &huge)
            .unwrap();
        p.step(&[0.0, 0.0, 0.0], &m.cross(&b_b), h, 1);
    }
    let got = p.omega_b.norm();
    let discrete = w0 * (1.0 - k * h / j).powi(n);
    let continuous = w0 * (-k * h * f64::from(n) / j).exp();
    assert!(
        (got - discrete).abs() / discrete < DISCRETE_TOL,
        "{got} vs {discrete}"
    );
    assert!(
        (got - continuous).abs() / continuous < CONTINUOUS_TOL,
        "{got} vs {continuous}"
    );
}

// ---------------------------------------------------------------------------------------------
// Desaturation and momentum management (eq. 172–179)
// ---------------------------------------------------------------------------------------------

/// Eq. 172–173: m × B = −k' (I − bbᵀ) H^w (triple product), opposing the wheel momentum.
#[test]
fn magnetic_desaturation_torque_identity() {
    let h = Vector3::new(0.02, -0.01, 0.03);
    let b = Vector3::new(1e-5, 2e-5, -2.5e-5);
    let k = 2.2e-3;
    let torque = magnetic_desaturation_dipole(k, &h, &b).unwrap().cross(&b);
    let bh = b.normalize();
    let want = -(Matrix3::identity() - bh * bh.transpose()) * h * k;
    assert!((torque - want).norm() < 1e-18);
    assert!(torque.dot(&h) < 0.0);
}

/// Eq. 175 analysis: Ḣ_y = τ₀ + s θ with θ = −k H_y (clamped) has the solution
/// H(t) = H* + (H₀ − H*) e^{−skt}, H* = τ₀/(sk). Integrated by RK4 at 10 s and compared.
#[test]
fn attitude_desaturation_settles_at_predicted_momentum() {
    let (tau0, slope) = (2e-7, 4e-6); // N m, N m/rad (fig. 21 order of magnitude)
    let des = AttitudeDesaturation::new(5.0, deg(10.0)).unwrap();
    let h_star = des.equilibrium_momentum_nms(tau0, slope).unwrap();
    assert!((h_star - 0.01).abs() < 1e-15);
    let f = |h: f64| tau0 + slope * des.pitch_offset_rad(h);
    let (mut h, dt) = (0.02, 10.0);
    for _ in 0..20_000 {
        let k1 = f(h);
        let k2 = f(h + dt / 2.0 * k1);
        let k3 = f(h + dt / 2.0 * k2);
        let k4 = f(h + dt * k3);
        h += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let t: f64 = 200_000.0;
    let want = h_star + (0.02 - h_star) * (-slope * 5.0 * t).exp();
    assert!((h - want).abs() < 1e-12, "{h} vs {want}");
    // The clamp holds the pointing bound; a wrong-sign gain has no equilibrium.
    assert!((des.pitch_offset_rad(1.0) + deg(10.0)).abs() < EXACT);
    assert!(
        AttitudeDesaturation::new(-5.0, 0.1)
            .unwrap()
            .equilibrium_momentum_nms(tau0, slope)
            .is_none()
    );
}

/// Eq. 179 by hand and the null-space analysis: with ideal attitude regulation holding D h = 0,
/// ḣ = N k (s H_des − h), N = I − Dᵀ(DDᵀ)⁻¹D. Starting in the null space along n₄ = (1,1,−1,−1)
/// at α₀ = 0.002 N m s per wheel, each wheel's |h| follows α(t) = H_des + (α₀ − H_des) e^{−kt}.
#[test]
fn momentum_management_converges_in_null_space() {
    let mm = MomentumManagement::default();
    assert!((mm.torque_nm(0.03) - 1e-6 * (0.01 - 0.03)).abs() < 1e-20);
    assert!((mm.torque_nm(-0.002) - 1e-6 * (-0.01 + 0.002)).abs() < 1e-20);
    assert!((mm.torque_nm(0.0) - 1e-8).abs() < 1e-20, "sign(0) = +1");
    let asm = WheelAssembly::pyramid4(deg(30.0));
    let d = asm.distribution_matrix();
    let proj = DMatrix::identity(4, 4) - asm.pseudo_inverse().unwrap() * &d;
    let mut h = nalgebra::DVector::from_column_slice(&[0.002, 0.002, -0.002, -0.002]);
    let rate = |h: &nalgebra::DVector<f64>| {
        let l = nalgebra::DVector::from_iterator(4, h.iter().map(|x| mm.torque_nm(*x)));
        &proj * l
    };
    let dt = 100.0;
    for _ in 0..30_000 {
        let k1 = rate(&h);
        let k2 = rate(&(&h + &k1 * (dt / 2.0)));
        let k3 = rate(&(&h + &k2 * (dt / 2.0)));
        let k4 = rate(&(&h + &k3 * dt));
        h += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    let t: f64 = 3e6;
    let alpha = 0.01 + (0.002 - 0.01) * (-1e-6 * t).exp();
    let want = nalgebra::DVector::from_column_slice(&[alpha, alpha, -alpha, -alpha]);
    assert!((&h - want).norm() < 1e-12, "{h}");
    assert!((&d * &h).norm() < 1e-15, "stays in the null space");
}

/// §10.5: "the maximum management torque produced by this algorithm in a worst case scenario is
/// 1e-7 N m". Eq. 179 gives `|L| = k |sign(H) H_des − H|`; over every momentum the wheel can hold
/// (a failed neighbour can leave this wheel anywhere in ±H_max) the largest value is
/// `k max(H_des, H_max − H_des)`, reached at `|H| = H_max`: with the thesis' k = 1e-6 1/s,
/// H_des = 0.01 N m s and table 7's H_max = 83.9 mN m s that is 7.39e-8 N m ≤ 1e-7 N m.
/// The same gain makes the null-space convergence time constant 1/k = 1e6 s (11.6 days), not
/// the "few hours" of figs 67–68 (docs/DIFFERENCES.md).
#[test]
fn momentum_management_torque_never_exceeds_1e_7() {
    const H_MAX_NMS: f64 = 83.9e-3;
    let mm = MomentumManagement::default();
    let bound = mm.gain_per_s * (H_MAX_NMS - mm.desired_nms).max(mm.desired_nms);
    assert!((bound - 7.39e-8).abs() < 1e-15);
    let worst = (0..=20_000)
        .map(|i| -H_MAX_NMS + 2.0 * H_MAX_NMS * f64::from(i) / 20_000.0)
        .map(|h| mm.torque_nm(h).abs())
        .fold(0.0, f64::max);
    assert!((worst - bound).abs() < 1e-18, "{worst} vs {bound}");
    assert!(worst <= 1e-7);
}
