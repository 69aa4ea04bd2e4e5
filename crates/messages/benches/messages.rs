//! Encoding cost of the bus messages outside shared memory: the JSON text the recorder writes
//! into MCAP channels (serde_json of the two largest messages, `Truth` and `SensorFrame`, and of
//! the smallest, `WheelCommand`). The shared-memory hand-over (loan, write, send, receive) is
//! measured in `crates/bus/benches/bus_message.rs`.
//! Run with `cargo bench -p adcs-messages`.

use adcs_messages::{SensorFrame, Truth, WheelCommand};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    // Non-trivial values so that float formatting does real work (zeros print in one digit).
    let mut truth = Truth {
        step: 123_456,
        t_ns: 123_456_000_000_000,
        q_true_bi: [0.158_493_649, 0.591_506_351, 0.158_493_649, 0.774_519_053],
        omega_true_b_rad_s: [1.234e-4, -5.678e-4, 9.1011e-5],
        r_gci_m: [6_878_137.0 * 0.6, 6_878_137.0 * 0.8, 1234.5678],
        v_gci_m_s: [-4567.891, 3425.918, 7612.345],
        ..Truth::default()
    };
    truth.wheel_speeds_rad_s[..4].copy_from_slice(&[123.456, -234.567, 345.678, -456.789]);
    let frame = SensorFrame {
        step: 123_456,
        t_ns: 123_456_000_000_000,
        r_gci_m: truth.r_gci_m,
        v_gci_m_s: truth.v_gci_m_s,
        gyro_coarse_rad_s: [1.2e-4, -5.6e-4, 9.1e-5],
        gyro_precise_rad_s: [1.23e-4, -5.67e-4, 9.10e-5],
        sun_b: [0.6, -0.48, 0.64],
        mag_inner_t: [2.1e-5, -3.4e-6, 4.2e-5],
        mag_outer_t: [2.2e-5, -3.3e-6, 4.1e-5],
        star_tracker_q: truth.q_true_bi,
        ..SensorFrame::default()
    };
    let command = WheelCommand {
        step: 123_456,
        wheel_id: 3,
        valid: WheelCommand::VALID_TORQUE,
        torque_cmd_nm: -1.234_567e-4,
    };
    let mut buf = Vec::with_capacity(4096);
    c.bench_function("json encode Truth", |b| {
        b.iter(|| {
            buf.clear();
            serde_json::to_writer(&mut buf, black_box(&truth)).expect("serialisable");
            buf.len()
        })
    });
    c.bench_function("json encode SensorFrame", |b| {
        b.iter(|| {
            buf.clear();
            serde_json::to_writer(&mut buf, black_box(&frame)).expect("serialisable");
            buf.len()
        })
    });
    c.bench_function("json encode WheelCommand", |b| {
        b.iter(|| {
            buf.clear();
            serde_json::to_writer(&mut buf, black_box(&command)).expect("serialisable");
            buf.len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
