//! The in-process engine on the benchmark scenario with no observer, for instruction counts:
//! `valgrind --tool=callgrind target/release/deps/engine_steps-* [STEPS]` (default 600 steps).
//! Not a criterion bench: one run, printed steps/s (`adcs bench` is the timed comparison) and
//! the heap allocations per step (a counting global allocator).

use adcs_runtime::engine::{Engine, Observer, StepMessages};
use adcs_scenario::Scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The system allocator, counting allocations (and reallocations).
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call is forwarded unchanged to `System`.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract is `System`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const SCENARIO: &str = include_str!("../../../scenarios/bench_rw_pd.toml");

struct Discard;

impl Observer for Discard {
    fn on_step(&mut self, _: &StepMessages<'_>) -> Result<(), String> {
        Ok(())
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a bare number is the step count.
    let steps: f64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(600.0);
    // `ftz`: flush subnormals to zero as `adcs run` and every node process do
    // (`adcs_fsw::fp`); without it the run shows what IEEE subnormal arithmetic costs.
    if std::env::args().any(|a| a == "ftz") {
        adcs_fsw::fp::flush_subnormals_to_zero();
    }
    let mut scenario = Scenario::parse("bench_rw_pd.toml", SCENARIO).expect("scenario");
    scenario.simulation.duration_s = steps * scenario.simulation.dt_s;
    let mut engine = Engine::new(&scenario).expect("engine");
    // The first step sizes the reused buffers: counted apart.
    engine.step(&mut Discard).expect("step 0");
    let allocs0 = ALLOCATIONS.load(Ordering::Relaxed);
    let start = Instant::now();
    // The run in tenths, each timed: a phase that is slower per step (saturated wheels while
    // slewing, or subnormal numbers once the error has decayed) shows up here.
    let total = scenario.steps();
    let mut tenths = Vec::with_capacity(10);
    for tenth in 1..=10u64 {
        let t0 = Instant::now();
        let (from, to) = (engine.plant().step_number(), total * tenth / 10);
        while engine.plant().step_number() < to {
            engine.step(&mut Discard).expect("step");
        }
        tenths.push((to - from) as f64 / t0.elapsed().as_secs_f64().max(1e-9));
    }
    let n = engine.plant().step_number();
    let wall = start.elapsed().as_secs_f64();
    let allocs = ALLOCATIONS.load(Ordering::Relaxed) - allocs0;
    println!(
        "engine_steps: {n} steps in {wall:.3} s = {:.0} steps/s; {:.2} allocations per step",
        (n - 1) as f64 / wall,
        allocs as f64 / (n - 1).max(1) as f64
    );
    // The target is the inertial frame (`target_q_bi` = identity): the error is the attitude.
    let tenths: Vec<String> = tenths.iter().map(|r| format!("{:.0}k", r / 1e3)).collect();
    println!("steps/s by tenth of the run: {}", tenths.join(" "));
    let sc = engine.plant().spacecraft();
    let q = sc.attitude();
    let speeds: Vec<f64> = sc.rotors().iter().map(|r| r.speed_rad_s).collect();
    println!(
        "final error {:e} deg, q = {:?}, rate {:?} rad/s, rotor speeds {speeds:?} rad/s",
        q.angle().to_degrees(),
        q.coords.as_slice(),
        sc.body_rate().as_slice()
    );
}
