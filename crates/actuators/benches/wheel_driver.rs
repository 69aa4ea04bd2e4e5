//! One wheel-driver call of one 10 ms plant sub-step (ten 1 kHz loop ticks), and of one 1 s step
//! (1000 ticks: the benchmark scenario's call), both between limits (the closed form).

use adcs_actuators::wheel::{TorqueLoopParams, WheelDriver, WheelParams};
use criterion::{Criterion, black_box, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let p = WheelParams::tekever_ec20();
    let mut d = WheelDriver::new(p.clone(), TorqueLoopParams::default_for(&p)).unwrap();
    let mut omega = 100.0;
    c.bench_function("wheel_driver_step_10ms", |b| {
        b.iter(|| {
            let o = d
                .step(black_box(0.01), black_box(2e-3), black_box(omega))
                .unwrap();
            omega = (omega + o.motor_torque_nm / p.rotor_inertia_kg_m2 * 0.01).clamp(-900.0, 900.0);
            o
        })
    });
    // The command pushes the rotor back towards 100 rad/s: it stays away from every limit.
    let mut omega = 100.0;
    c.bench_function("wheel_driver_step_1s", |b| {
        b.iter(|| {
            let cmd = if omega > 100.0 { -1e-3 } else { 1e-3 };
            let o = d
                .step(black_box(1.0), black_box(cmd), black_box(omega))
                .unwrap();
            omega = (omega + o.motor_torque_nm / p.rotor_inertia_kg_m2).clamp(-900.0, 900.0);
            o
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
