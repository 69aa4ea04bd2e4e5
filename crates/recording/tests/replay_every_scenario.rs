//! Every node of every scenario in `scenarios/` replays bit for bit from a recording of that
//! scenario (issue 18: the replay, the in-process engine and the node processes must not drift).
//!
//! Each scenario is cut to at most [`CUT_S`] ([`MISSION_CUT_S`] for a scenario with `[modes]`),
//! without the timeline events and SAR passes past the cut, and recorded at every step. Then each
//! flight-software node — ads, modes, mtq, and every wheel the scenario has or adds before the
//! cut — is rebuilt from the recorded scenario text (as `adcs replay` does) and must reproduce
//! every one of its recorded outputs bit for bit. A node built differently by replay than by the
//! engine (the `[modes]` bug of issue 18) fails here at step 0.

use adcs_recording::Recorder;
use adcs_recording::replay::{NodeSel, replay_file};
use adcs_runtime::Engine;
use adcs_scenario::Scenario;
use adcs_scenario::TimelineEvent;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Longest simulated span replayed per scenario \[s\]: covers the wheel removals and additions
/// and the gain switches of the short scenarios.
const CUT_S: f64 = 2400.0;
/// The cut of a mission (`[modes]`): past the separation, the first mode transitions and into
/// detumbling.
const MISSION_CUT_S: f64 = 1800.0;

fn scenarios() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

/// The scenario text cut to `cut_s`, recorded at every step.
fn cut(text: &str, file: &str) -> String {
    let mut doc: toml::Table = text.parse().unwrap_or_else(|e| panic!("{file}: {e}"));
    let parsed = Scenario::parse(file, text).unwrap_or_else(|e| panic!("{e}"));
    let limit = if parsed.modes.is_some() {
        MISSION_CUT_S
    } else {
        CUT_S
    };
    let duration = parsed.simulation.duration_s.min(limit);
    let dt = parsed.simulation.dt_s;
    let sim = doc["simulation"].as_table_mut().expect("[simulation]");
    sim.insert("duration_s".into(), duration.into());
    if let Some(events) = doc.get_mut("timeline").and_then(|t| t.as_array_mut()) {
        events.retain(|e| e.get("t_s").and_then(toml::Value::as_float).unwrap_or(0.0) < duration);
    }
    if let Some(sar) = doc
        .get_mut("modes")
        .and_then(|m| m.get_mut("sar"))
        .and_then(|s| s.as_array_mut())
    {
        let start = adcs_environment::parse_utc(&parsed.simulation.start_utc).unwrap();
        sar.retain(|p| {
            let utc = p.get("utc").and_then(toml::Value::as_str).unwrap_or("");
            adcs_environment::parse_utc(utc).is_ok_and(|at| (at - start).to_seconds() <= duration)
        });
    }
    // Requirements may name what the cut removed (a SAR pass); replay does not read them.
    doc.remove("requirements");
    let recording = doc
        .entry("recording")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    recording
        .as_table_mut()
        .expect("[recording]")
        .insert("bus_period_s".into(), dt.into());
    toml::to_string(&doc).unwrap()
}

/// Every wheel on the bus at some step of the (cut) scenario.
fn wheel_names(s: &Scenario) -> Vec<String> {
    let mut names: Vec<String> = s.devices.wheels.iter().map(|w| w.name.clone()).collect();
    for e in &s.timeline {
        if let TimelineEvent::AddWheel { wheel, .. } = e {
            names.push(wheel.name.clone());
        }
    }
    names
}

#[test]
fn every_node_of_every_scenario_replays_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("adcs-replay-every-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = scenarios();
    assert!(files.len() >= 20, "scenarios/ has {} files", files.len());
    let mut replayed = Vec::new();
    for file in &files {
        let name = file.file_stem().unwrap().to_string_lossy().to_string();
        let text = cut(&std::fs::read_to_string(file).unwrap(), &name);
        let label = format!("{name}-cut.toml");
        let scenario = Scenario::parse(&label, &text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let mcap = dir.join(format!("{name}.mcap"));
        let mut engine = Engine::new(&scenario).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut recorder = Recorder::create_for_run(&mcap, &scenario, &label, &text).unwrap();
        let steps = engine
            .run(&mut recorder, &AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(steps, scenario.steps(), "{name}");
        recorder.finish().unwrap();

        let mut nodes = vec![NodeSel::Ads, NodeSel::Modes, NodeSel::Mtq];
        nodes.extend(wheel_names(&scenario).into_iter().map(NodeSel::Wheel));
        for node in &nodes {
            let (report, truncated) = replay_file(&mcap, None, node, true)
                .unwrap_or_else(|e| panic!("{name} {node}: {e}"));
            assert_eq!(truncated, None, "{name} {node}");
            assert_eq!(report.first, None, "{name} {node}: {report:?}");
            assert_eq!(report.stopped, None, "{name} {node}");
            assert!(
                report.steps > 0 && report.messages >= report.steps,
                "{name} {node}: {report:?}"
            );
            if !matches!(node, NodeSel::Wheel(_)) {
                // Every step, from the first: the node's state was rebuilt all the way.
                assert_eq!(
                    (report.first_step, report.steps),
                    (0, steps),
                    "{name} {node}"
                );
            }
            replayed.push(format!("{name} {node}"));
        }
        std::fs::remove_file(&mcap).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    // ads, modes, mtq and at least one wheel per scenario.
    assert!(replayed.len() >= 4 * files.len(), "{replayed:?}");
}
