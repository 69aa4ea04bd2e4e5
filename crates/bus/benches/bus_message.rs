//! Shared-memory hand-over of one message inside one process: `Publisher::send` (loan, write,
//! send, notify) followed by `Subscriber::wait_for_step` (drain the listener, receive, match the
//! step, copy out), for the largest message (`Truth`, 520 bytes) and the smallest
//! (`WheelCommand`). The cost per message of the bus without any process switch: compare with
//! the per-hop figures of `event_chain`, which add the wake-up of another process.
//! Run with `cargo bench -p adcs-bus --bench bus_message`.

use adcs_bus::{BusNode, RunConfig, WaitPolicy, cleanup_stale_run};
use adcs_messages::{Service, Truth, WheelCommand};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let run = RunConfig::new(&format!("bench-msg-{}", std::process::id())).expect("run id");
    {
        let node = BusNode::new(&run, "bench").expect("node");
        let policy = WaitPolicy::default();

        let mut sub = node
            .subscriber::<Truth>(Service::Truth, None)
            .expect("subscriber");
        let publ = node
            .publisher::<Truth>(Service::Truth, None)
            .expect("publisher");
        let mut step = 0u64;
        c.bench_function("bus send + wait_for_step, Truth", |b| {
            b.iter(|| {
                let msg = Truth {
                    step,
                    t_ns: step as i64,
                    ..Truth::default()
                };
                publ.send(black_box(&msg)).expect("send");
                let got = sub.wait_for_step(step, &policy).expect("receive");
                step += 1;
                got.t_ns
            })
        });

        let mut sub = node
            .subscriber::<WheelCommand>(Service::WheelCommand, Some(1))
            .expect("subscriber");
        let publ = node
            .publisher::<WheelCommand>(Service::WheelCommand, Some(1))
            .expect("publisher");
        let mut step = 0u64;
        c.bench_function("bus send + wait_for_step, WheelCommand", |b| {
            b.iter(|| {
                let msg = WheelCommand {
                    step,
                    wheel_id: 1,
                    valid: WheelCommand::VALID_TORQUE,
                    torque_cmd_nm: 1e-4,
                };
                publ.send(black_box(&msg)).expect("send");
                let got = sub.wait_for_step(step, &policy).expect("receive");
                step += 1;
                got.torque_cmd_nm
            })
        });
    }
    let _ = cleanup_stale_run(&run);
}

criterion_group!(benches, bench);
criterion_main!(benches);
