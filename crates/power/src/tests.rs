use super::*;
use std::f64::consts::{FRAC_PI_3, PI, TAU};

/// Round-off allowance of an energy sum over `n` steps of joule-sized terms (relative to the
/// capacity): a few ulps per step.
const BALANCE_REL_TOL: f64 = 1e-12;

fn panel(normal_b: [f64; 3], area_m2: f64) -> SolarPanel {
    SolarPanel {
        normal_b,
        area_m2,
        efficiency: 0.2,
    }
}

#[test]
fn generation_follows_the_cosine_law_and_is_zero_behind_and_in_eclipse() {
    let p = [panel([0.0, 0.0, -2.0], 1.5)];
    let s = 1361.0;
    let full = 0.2 * 1.5 * s;
    let at = |angle: f64| generation_w(&p, &Vector3::new(angle.sin(), 0.0, -angle.cos()), s, false);
    // Hand values: cos 0 = 1, cos 60° = 1/2, cos 90° = 0, a Sun behind the panel gives nothing.
    assert!((at(0.0) - full).abs() < 1e-12 * full);
    assert!((at(FRAC_PI_3) - 0.5 * full).abs() < 1e-12 * full);
    assert!(at(PI / 2.0).abs() < 1e-12 * full);
    assert_eq!(at(PI), 0.0);
    assert_eq!(
        generation_w(&p, &Vector3::new(0.0, 0.0, -1.0), s, true),
        0.0
    );
    assert_eq!(generation_w(&p, &Vector3::zeros(), s, false), 0.0);
    // The length of the Sun vector does not matter.
    let long = generation_w(&p, &Vector3::new(0.0, 0.0, -7.0), s, false);
    assert!((long - full).abs() < 1e-12 * full);
}

#[test]
fn a_cube_lit_on_a_diagonal_sums_three_faces() {
    // Six unit faces: a Sun along (1,1,1)/√3 lights three faces at cos = 1/√3 each, so the
    // total is √3 times one face at normal incidence.
    let faces: Vec<SolarPanel> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
    .into_iter()
    .map(|n| panel(n, 1.0))
    .collect();
    let g = generation_w(&faces, &Vector3::new(1.0, 1.0, 1.0), 1000.0, false);
    let one = 0.2 * 1000.0;
    assert!((g - 3f64.sqrt() * one).abs() < 1e-12 * one);
}

#[test]
fn energy_balance_closes_over_an_orbit_with_eclipse() {
    // A 5670 s orbit at 1 s steps: a panel facing the Sun for the sunlit part with a rotating
    // Sun angle, eclipse for 35 % of the orbit, a load that changes with the step. The stored
    // energy must equal the initial energy plus the sum of every step's flows.
    let p = [panel([0.0, 0.0, -1.0], 1.0)];
    let mut b = Battery::new(20.0, 0.5).unwrap();
    let e0 = b.energy_j();
    let (mut gen_sum, mut load_sum, mut spill, mut unmet) = (0.0, 0.0, 0.0, 0.0);
    let n = 5670;
    let mut eclipse_gen = 0.0;
    for k in 0..n {
        let phase = TAU * k as f64 / n as f64;
        let eclipse = phase > TAU * 0.65;
        let sun = Vector3::new(phase.sin(), 0.0, -phase.cos());
        let g = generation_w(&p, &sun, 1361.0, eclipse);
        if eclipse {
            eclipse_gen += g;
        }
        let load = 60.0 + 40.0 * (k % 7) as f64;
        let f = b.step(1.0, g, load);
        gen_sum += f.generated_j;
        load_sum += f.consumed_j;
        spill += f.spilled_j;
        unmet += f.unmet_j;
        assert!((0.0..=1.0).contains(&b.level()));
    }
    assert_eq!(eclipse_gen, 0.0);
    // The loads are large enough to empty the battery and the Sun strong enough to fill it, so
    // both clamps were exercised.
    assert!(spill > 0.0 && unmet > 0.0, "spill {spill} unmet {unmet}");
    let closed = e0 + gen_sum - load_sum - spill + unmet;
    assert!(
        (b.energy_j() - closed).abs() < BALANCE_REL_TOL * b.capacity_j() * n as f64,
        "{} vs {closed}",
        b.energy_j()
    );
}

#[test]
fn charging_at_constant_power_is_linear_until_full() {
    // 10 Wh battery at 0.2, +36 W net: 0.1 of capacity (3600 J) every 100 s, full after 800 s.
    let mut b = Battery::new(10.0, 0.2).unwrap();
    for _ in 0..100 {
        b.step(1.0, 46.0, 10.0);
    }
    assert!((b.level() - 0.3).abs() < 1e-12);
    for _ in 0..800 {
        b.step(1.0, 46.0, 10.0);
    }
    assert_eq!(b.level(), 1.0);
    b.set_level(0.05);
    assert!((b.level() - 0.05).abs() < 1e-15);
}

#[test]
fn bad_parameters_are_named() {
    assert_eq!(
        Battery::new(0.0, 0.5).unwrap_err().field,
        "power.capacity_wh"
    );
    assert_eq!(
        Battery::new(10.0, 1.5).unwrap_err().field,
        "power.initial_level"
    );
    let mut p = PowerParams {
        capacity_wh: 10.0,
        initial_level: 0.5,
        solar_constant_w_m2: SOLAR_CONSTANT_W_M2,
        panels_stowed: vec![panel([0.0, 0.0, 0.0], 1.0)],
        panels_deployed: vec![],
        loads: Loads {
            base_w: 1.0,
            gyro_coarse_w: 0.0,
            gyro_precise_w: 0.0,
            sun_sensor_w: 0.0,
            mag_inner_w: 0.0,
            mag_outer_w: 0.0,
            star_tracker_w: 0.0,
            magnetorquers_w: 0.0,
            wheel_w: -1.0,
            survival_base_w: Some(-0.5),
        },
    };
    let e = p.validate().unwrap_err();
    assert!(
        e.field == "power.panels_stowed" && e.message.contains("normal_b"),
        "{e}"
    );
    p.panels_stowed[0].normal_b = [1.0, 0.0, 0.0];
    assert_eq!(p.validate().unwrap_err().field, "power.loads.wheel_w");
    p.loads.wheel_w = 0.5;
    assert_eq!(
        p.validate().unwrap_err().field,
        "power.loads.survival_base_w"
    );
    p.loads.survival_base_w = Some(0.3);
    assert!(p.validate().is_ok());
}
