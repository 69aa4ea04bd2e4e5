//! Event-chain round-trip benchmark: the latency floor of lockstep over iceoryx2.
//!
//! Rings of P = 2, 6 and 9 processes (9: the process count of `adcs run --transport ipc` with
//! four wheels), bare iceoryx2 events (`raw`) and the `adcs-bus` wrapper (`bus`); the method is
//! documented in [`adcs_bus::chain`]. Members 1..P are this executable re-run with
//! [`adcs_bus::chain::CHILD_ENV`] set. Run with `cargo bench -p adcs-bus --bench event_chain`;
//! `ADCS_BUS_WAIT=block|spin|hybrid` chooses how the `bus` rings wait ([`adcs_bus::WaitStrategy`];
//! the `raw` rings always block), `ADCS_CHAIN_RINGS=2,9` the ring sizes.

use adcs_bus::chain::{ChainMode, run_member_from_env, run_ring};
use std::process::Command;

const WARMUP: u64 = 500;
const STEPS: u64 = 5000;

fn main() {
    if let Some(result) = run_member_from_env() {
        if let Err(e) = result {
            eprintln!("ring member: {e}");
            std::process::exit(1);
        }
        return;
    }
    let exe = std::env::current_exe().expect("own executable");
    println!(
        "event-chain round trip (iceoryx2 0.10.0), {STEPS} timed steps after {WARMUP} warm-up"
    );
    let strategy = adcs_bus::WaitStrategy::from_env().unwrap_or_else(|e| panic!("{e}"));
    let rings: Vec<usize> = std::env::var("ADCS_CHAIN_RINGS")
        .ok()
        .map(|v| v.split(',').filter_map(|r| r.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![2, 6, 9]);
    println!("bus rings wait by: {}", strategy.name());
    println!("mode  P  step_p50_us  step_p99_us  step_mean_us  hop_p50_us  hop_mean_us");
    for mode in [ChainMode::Raw, ChainMode::Bus] {
        for &ring in &rings {
            let s = run_ring(mode, ring, WARMUP, STEPS, &|| Command::new(&exe))
                .unwrap_or_else(|e| panic!("{} ring of {ring}: {e}", mode.name()));
            println!(
                "{:<4} {:>2}  {:>11.1}  {:>11.1}  {:>12.1}  {:>10.1}  {:>11.1}",
                mode.name(),
                ring,
                s.p50_us,
                s.p99_us,
                s.mean_us,
                s.p50_us / ring as f64,
                s.mean_us / ring as f64
            );
        }
    }
}
