//! The event-chain floor of lockstep over iceoryx2: a token passed round a ring of processes.
//!
//! # Method
//! P processes form a ring; member 0 is the measuring process, members 1..P are child processes
//! (any executable that calls [`run_member_from_env`] when [`CHILD_ENV`] is set). Once per step a
//! token goes round the ring: member i waits for the token of step k and passes it to member
//! i+1 (mod P). Member 0 times each full round with `Instant`; [`ChainStats`] gives, per round
//! (P hops), the median, the 99th percentile and the mean over the timed steps after the warm-up
//! steps.
//!
//! Two modes:
//! - [`ChainMode::Raw`]: bare iceoryx2 events. Member i listens on event service `chain/i` and
//!   notifies `chain/(i+1)`; a hop is `notify_with_custom_event_id(step % 256)` and the peer's
//!   `Listener::timed_wait`. This is the floor: no payload, no matching, no liveness checks.
//! - [`ChainMode::Bus`]: the real [`crate::BusNode`] wrapper with a `WheelCommand` payload: a hop
//!   is [`crate::Publisher::send`] and [`crate::Subscriber::wait_for_step`].
//!
//! Every member waits, before its first send, until its downstream port exists, so no token is
//! lost at start-up. All members block in the kernel between hops (no busy polling), so the
//! figures hold with more processes than cores: this is the same waiting discipline as the
//! node processes of `adcs run --transport ipc`, which is why `adcs bench` measures this ring with
//! the same process count as its ipc run.

use std::process::{Child, Command};
use std::time::{Duration, Instant};

use adcs_messages::{Service, WheelCommand};
use iceoryx2::prelude::*;

use crate::{BusNode, RunConfig, WaitPolicy, cleanup_stale_run};

/// Environment variable that makes a process a ring member (its value: `raw` or `bus`).
pub const CHILD_ENV: &str = "ADCS_CHAIN_ROLE";
const RUN_ENV: &str = "ADCS_CHAIN_RUN";
const INDEX_ENV: &str = "ADCS_CHAIN_INDEX";
const RING_ENV: &str = "ADCS_CHAIN_P";
const STEPS_ENV: &str = "ADCS_CHAIN_STEPS";
/// A hop that takes longer than this means a peer is gone.
pub const HOP_TIMEOUT: Duration = Duration::from_secs(10);

/// What a hop is made of.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum ChainMode {
    /// Bare iceoryx2 events.
    Raw,
    /// The `adcs-bus` wrapper with a payload.
    Bus,
}

impl ChainMode {
    /// `raw` or `bus`.
    pub fn name(self) -> &'static str {
        match self {
            ChainMode::Raw => "raw",
            ChainMode::Bus => "bus",
        }
    }
}

/// Round-trip statistics of one ring \[µs per round of P hops\].
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct ChainStats {
    /// Processes in the ring.
    pub processes: usize,
    /// Timed rounds.
    pub rounds: usize,
    /// Median round \[µs\].
    pub p50_us: f64,
    /// 99th percentile round \[µs\].
    pub p99_us: f64,
    /// Mean round \[µs\].
    pub mean_us: f64,
}

impl ChainStats {
    /// Statistics of round times \[ns\] (nearest-rank percentiles; the mean sums in order).
    /// `None` when there is no sample.
    pub fn from_rounds_ns(processes: usize, rounds_ns: &[u64]) -> Option<Self> {
        if rounds_ns.is_empty() {
            return None;
        }
        let mut sorted = rounds_ns.to_vec();
        sorted.sort_unstable();
        let pct = |p: f64| sorted[((sorted.len() - 1) as f64 * p).round() as usize] as f64 / 1e3;
        let mean = sorted.iter().map(|&t| t as f64).sum::<f64>() / sorted.len() as f64 / 1e3;
        Some(Self {
            processes,
            rounds: sorted.len(),
            p50_us: pct(0.5),
            p99_us: pct(0.99),
            mean_us: mean,
        })
    }
}

/// Runs a ring of `processes` members (this process is member 0; the others are `child`
/// commands, to which the ring's environment is added) for `warmup + steps` rounds and returns
/// the statistics of the last `steps` rounds.
///
/// # Errors
/// A member that cannot start, a peer that never joins or times out, a child that fails.
pub fn run_ring(
    mode: ChainMode,
    processes: usize,
    warmup: u64,
    steps: u64,
    child: &dyn Fn() -> Command,
) -> Result<ChainStats, String> {
    if processes < 2 {
        return Err(format!(
            "a ring needs at least 2 processes, asked for {processes}"
        ));
    }
    let run = RunConfig::new(&format!(
        "chain-{}-{}-{processes}",
        std::process::id(),
        mode.name()
    ))
    .map_err(|e| e.to_string())?;
    let total = warmup + steps;
    let mut children: Vec<Child> = Vec::new();
    for index in 1..processes {
        let spawned = child()
            .env(CHILD_ENV, mode.name())
            .env(RUN_ENV, &run.run_id)
            .env(INDEX_ENV, index.to_string())
            .env(RING_ENV, processes.to_string())
            .env(STEPS_ENV, total.to_string())
            .spawn();
        match spawned {
            Ok(c) => children.push(c),
            Err(e) => {
                for mut c in children {
                    let _ = c.kill();
                    let _ = c.wait();
                }
                return Err(format!("starting ring member {index}: {e}"));
            }
        }
    }
    let result = member(mode, &run, 0, processes, total);
    let mut failure = None;
    for mut c in children {
        if result.is_err() {
            let _ = c.kill();
        }
        match c.wait() {
            Ok(s) if s.success() => {}
            Ok(s) => {
                failure.get_or_insert(format!("a ring member failed: {s}"));
            }
            Err(e) => {
                failure.get_or_insert(format!("waiting for a ring member: {e}"));
            }
        }
    }
    let _ = cleanup_stale_run(&run);
    let times = result?;
    if let Some(f) = failure {
        return Err(f);
    }
    let timed = times.get(warmup as usize..).unwrap_or(&[]);
    ChainStats::from_rounds_ns(processes, timed).ok_or_else(|| "no timed round".to_string())
}

/// The body of a child member: reads the ring from the environment and runs it. `None` when this
/// process is not a ring member ([`CHILD_ENV`] unset).
pub fn run_member_from_env() -> Option<Result<(), String>> {
    let mode = match std::env::var(CHILD_ENV).ok()?.as_str() {
        "raw" => ChainMode::Raw,
        "bus" => ChainMode::Bus,
        other => return Some(Err(format!("{CHILD_ENV}={other}: expected raw or bus"))),
    };
    let var = |key: &str| std::env::var(key).map_err(|_| format!("{key} is not set"));
    let parse = |key: &str| -> Result<u64, String> {
        var(key)?
            .parse::<u64>()
            .map_err(|e| format!("{key}: {e}; expected a whole number"))
    };
    Some((|| {
        let run = RunConfig::new(&var(RUN_ENV)?).map_err(|e| e.to_string())?;
        let index = parse(INDEX_ENV)? as usize;
        let ring = parse(RING_ENV)? as usize;
        let total = parse(STEPS_ENV)?;
        member(mode, &run, index, ring, total).map(|_| ())
    })())
}

/// One member of the ring; member 0 starts each step and returns the round times \[ns\].
fn member(
    mode: ChainMode,
    run: &RunConfig,
    index: usize,
    ring: usize,
    total: u64,
) -> Result<Vec<u64>, String> {
    match mode {
        ChainMode::Raw => member_raw(run, index, ring, total),
        ChainMode::Bus => member_bus(run, index, ring, total),
    }
}

fn member_raw(run: &RunConfig, index: usize, ring: usize, total: u64) -> Result<Vec<u64>, String> {
    let cfg = run.iceoryx_config().map_err(|e| e.to_string())?;
    let node = NodeBuilder::new()
        .name(&NodeName::new(&format!("chain-{index}")).map_err(|e| format!("{e:?}"))?)
        .config(&cfg)
        .create::<ipc::Service>()
        .map_err(|e| format!("{e:?}"))?;
    let open = |i: usize| {
        let name = ServiceName::new(&format!("chain/{i}")).map_err(|e| format!("{e:?}"))?;
        node.service_builder(&name)
            .event()
            .max_notifiers(2)
            .max_listeners(2)
            .max_nodes(4)
            .event_id_max_value(255)
            .open_or_create()
            .map_err(|e| format!("{e:?}"))
    };
    let own = open(index)?;
    let next = open((index + 1) % ring)?;
    let listener = own
        .listener_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let notifier = next
        .notifier_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let start = Instant::now();
    while next.dynamic_config().number_of_listeners() == 0 {
        if start.elapsed() > HOP_TIMEOUT {
            return Err("downstream never joined".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let wait_token = |step: u64| -> Result<(), String> {
        let mut got = false;
        let deadline = Instant::now() + HOP_TIMEOUT;
        while !got {
            listener
                .timed_wait(
                    |activation| {
                        if activation.id.as_value() == (step % 256) as usize {
                            got = true;
                        }
                    },
                    HOP_TIMEOUT,
                )
                .map_err(|e| format!("{e:?}"))?;
            if !got && Instant::now() > deadline {
                return Err(format!("step {step} timed out"));
            }
        }
        Ok(())
    };
    let send_token = |step: u64| -> Result<(), String> {
        notifier
            .notify_with_custom_event_id(EventId::new((step % 256) as usize))
            .map(|_| ())
            .map_err(|e| format!("{e:?}"))
    };
    let mut times = Vec::with_capacity(total as usize);
    for step in 0..total {
        if index == 0 {
            let t0 = Instant::now();
            send_token(step)?;
            wait_token(step)?;
            times.push(t0.elapsed().as_nanos() as u64);
        } else {
            wait_token(step)?;
            send_token(step)?;
        }
    }
    Ok(times)
}

fn member_bus(run: &RunConfig, index: usize, ring: usize, total: u64) -> Result<Vec<u64>, String> {
    let node = BusNode::new(run, &format!("chain-{index}")).map_err(|e| e.to_string())?;
    let mut input = node
        .subscriber::<WheelCommand>(Service::WheelCommand, Some(index as u32))
        .map_err(|e| e.to_string())?;
    let output = node
        .publisher::<WheelCommand>(Service::WheelCommand, Some(((index + 1) % ring) as u32))
        .map_err(|e| e.to_string())?;
    let policy = WaitPolicy {
        timeout: HOP_TIMEOUT,
        ..WaitPolicy::default()
    };
    output
        .wait_for_subscribers(1, &policy)
        .map_err(|e| e.to_string())?;
    let token = |step: u64, torque_cmd_nm: f64| WheelCommand {
        step,
        wheel_id: index as u32,
        valid: WheelCommand::VALID_TORQUE,
        torque_cmd_nm,
    };
    let mut times = Vec::with_capacity(total as usize);
    for step in 0..total {
        if index == 0 {
            let t0 = Instant::now();
            output
                .send(&token(step, step as f64))
                .map_err(|e| e.to_string())?;
            let back = input
                .wait_for_step(step, &policy)
                .map_err(|e| e.to_string())?;
            times.push(t0.elapsed().as_nanos() as u64);
            if back.torque_cmd_nm.to_bits() != (step as f64).to_bits() {
                return Err(format!("token of step {step} corrupted"));
            }
        } else {
            let m = input
                .wait_for_step(step, &policy)
                .map_err(|e| e.to_string())?;
            output
                .send(&token(step, m.torque_cmd_nm))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_are_nearest_rank_and_in_microseconds() {
        // 1..=100 µs: median rank round(99·0.5) = 50 → 51 µs; p99 rank 98 → 99 µs; mean 50.5.
        let rounds: Vec<u64> = (1..=100u64).rev().map(|us| us * 1000).collect();
        let s = ChainStats::from_rounds_ns(3, &rounds).unwrap();
        assert_eq!((s.processes, s.rounds), (3, 100));
        assert_eq!(s.p50_us, 51.0);
        assert_eq!(s.p99_us, 99.0);
        assert!((s.mean_us - 50.5).abs() < 1e-12);
        assert!(ChainStats::from_rounds_ns(3, &[]).is_none());
    }

    #[test]
    fn a_ring_of_one_is_refused() {
        let e = run_ring(ChainMode::Raw, 1, 0, 1, &|| Command::new("true")).unwrap_err();
        assert!(e.contains("at least 2"), "{e}");
    }
}
