//! The power budget of `docs/power.md` against the simulator: the 36-hour mission
//! (`scenarios/infante_mission.toml`, seed 1) flown in process, with the plant's generation and
//! load read at every step and averaged by phase (stowed tumbling, stowed pointing, deployed),
//! beside the analytic orbit averages of the budget.
//!
//! `cargo test -p adcs-runtime --test power_budget -- --nocapture` prints the table of
//! docs/power.md ("measured" column).

use adcs_fsw::modes::{FLAG_SURVIVAL, machines::SURVIVAL_STATES};
use adcs_messages::SensorFrame;
use adcs_runtime::engine::{Engine, Observer, StepMessages};
use adcs_scenario::{MISSION_SCENARIO, Scenario};

/// What a step leaves for the averages: main state, deployed, survival requested.
#[derive(Default)]
struct Last {
    main: u32,
    deployed: bool,
    survival: bool,
}

impl Observer for Last {
    fn on_step(&mut self, m: &StepMessages<'_>) -> Result<(), String> {
        self.main = m.modes.sub_states[0];
        self.deployed = m.sensors.status & SensorFrame::STATUS_SOLAR_PANELS_DEPLOYED != 0;
        self.survival = m.modes.flags & FLAG_SURVIVAL != 0;
        Ok(())
    }
}

/// Sums of one phase.
#[derive(Default, Debug)]
struct Phase {
    steps: u64,
    generation_j: f64,
    load_j: f64,
}

impl Phase {
    fn add(&mut self, generation_w: f64, load_w: f64) {
        self.steps += 1;
        self.generation_j += generation_w;
        self.load_j += load_w;
    }
    fn mean_generation_w(&self) -> f64 {
        self.generation_j / self.steps as f64
    }
    fn mean_load_w(&self) -> f64 {
        self.load_j / self.steps as f64
    }
}

/// The orbit period of the 500 km circular orbit \[s\]: a phase shorter than this has no
/// orbit average.
const ORBIT_S: u64 = 5677;

#[test]
fn the_mission_generates_what_the_budget_says_and_survival_charges_the_battery() {
    let mut scenario = Scenario::parse("infante_mission.toml", MISSION_SCENARIO).expect("mission");
    // `ADCS_POWER_SEED=N` measures another seed (the figures of docs/power.md are seed 1's).
    if let Some(seed) = std::env::var("ADCS_POWER_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        scenario.simulation.seed = seed;
    }
    let power = scenario.power.clone().expect("[power]");
    let mut engine = Engine::new(&scenario).expect("engine");
    let mut last = Last::default();
    // Stowed tumbling (a10/a12), stowed survival (a12 alone), stowed pointing (a2x/a3x),
    // deployed pointing (a4x outside survival, wheels regulating or not).
    let (mut tumbling, mut survival, mut pointing, mut deployed) = (
        Phase::default(),
        Phase::default(),
        Phase::default(),
        Phase::default(),
    );
    // The low-power events of the timeline reset the battery, not the budget: the phases are
    // classified by the state that was in force while the plant integrated the step.
    for _ in 0..scenario.steps() {
        engine.step(&mut last).expect("step");
        let p = engine.plant().last_power();
        let (g, l) = (p.generation_w, p.load_w);
        match (last.deployed, last.main) {
            (false, 10 | 12) => {
                tumbling.add(g, l);
                if last.survival {
                    survival.add(g, l);
                }
            }
            (false, 20..=32) => pointing.add(g, l),
            (true, 40..=42) if !SURVIVAL_STATES.contains(&last.main) => deployed.add(g, l),
            _ => {}
        }
    }
    let l = &power.loads;
    let survival_base = l.survival_base_w.expect("survival_base_w");
    // Survival while tumbling stowed: survival base, coarse gyro, inner magnetometer and the
    // torquers driven 2 s of every 5 s (docs/power.md).
    let survival_load = survival_base + l.gyro_coarse_w + l.mag_inner_w + 0.4 * l.magnetorquers_w;
    eprintln!("phase               steps   mean generation [W]   mean load [W]");
    for (name, ph) in [
        ("stowed tumbling", &tumbling),
        ("  of which survival", &survival),
        ("stowed pointing", &pointing),
        ("deployed pointing", &deployed),
    ] {
        eprintln!(
            "{name:<20}{:>6}   {:>19.2}   {:>13.2}",
            ph.steps,
            ph.mean_generation_w(),
            ph.mean_load_w()
        );
    }
    assert!(tumbling.steps >= ORBIT_S && deployed.steps >= 10 * ORBIT_S);
    // The case the issue asks to close: stowed, tumbling, survival. What the tumbling panel
    // delivers over the hours it tumbles must exceed the survival load.
    assert!(
        tumbling.mean_generation_w() > survival_load,
        "stowed tumbling generates {:.2} W < survival load {survival_load:.2} W",
        tumbling.mean_generation_w()
    );
    // The survival steps themselves draw what the budget says (to the torquers' duty).
    if survival.steps > 0 {
        let drawn = survival.mean_load_w();
        assert!(
            (drawn - survival_load).abs() < 0.1 * survival_load,
            "survival draws {drawn:.2} W, budget {survival_load:.2} W"
        );
    }
    // Deployed, pointing in LVLH (−z zenith): the analytic orbit average is
    // P_peak cos β / π (docs/power.md), P_peak = η A S at the Sun distance of July.
    let area: f64 = power.panels_deployed.iter().map(|p| p.area_m2).sum();
    let analytic = 0.15 * area * 1316.9 * (2.80f64.to_radians()).cos() / std::f64::consts::PI;
    let measured = deployed.mean_generation_w();
    assert!(
        (measured - analytic).abs() < 0.05 * analytic,
        "deployed pointing: measured {measured:.1} W, analytic {analytic:.1} W"
    );
}
