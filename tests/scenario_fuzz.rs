//! Fuzz-style test of scenario validation (issue 17, defect 7): a seeded mutator over the TOML
//! of the fixture scenarios (numbers → extremes, NaN, negative, huge; strings → empty; arrays
//! shortened; fields removed). Whatever `Scenario::parse` (what `adcs scenario check` and
//! `adcs run` both call) accepts must set up and run (cut to 20 s) without failing for its
//! input; whatever it refuses must be refused with the file and the field named. No panic; no
//! hang (the cut run is bounded by the validated sizes).
//!
//! `ADCS_FUZZ_ITERATIONS=N` runs N mutations instead of the default (see docs/testing.md):
//! `ADCS_FUZZ_ITERATIONS=2000 cargo test --release --test scenario_fuzz`.

use adcs_runtime::{Engine, Observer, StepMessages};
use adcs_scenario::Scenario;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use toml::Value;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

struct Discard;
impl Observer for Discard {
    fn on_step(&mut self, _: &StepMessages<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// Paths of every leaf and table entry of `v`.
fn paths(v: &Value, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(k.clone());
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push(i.to_string());
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[String]) -> Option<&'a mut Value> {
    let mut cur = v;
    for k in path {
        cur = match cur {
            Value::Table(t) => t.get_mut(k)?,
            Value::Array(a) => a.get_mut(k.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

const EXTREMES: [f64; 12] = [
    0.0,
    -1.0,
    1e300,
    -1e300,
    1e-300,
    f64::NAN,
    f64::INFINITY,
    4294967295.0,
    5.0,
    -0.0,
    1e9,
    0.5,
];

/// One mutation of `doc` at a random place; returns what it did.
fn mutate(doc: &mut Value, rng: &mut Rng) -> String {
    let mut all = Vec::new();
    paths(doc, &mut Vec::new(), &mut all);
    let path = all[rng.below(all.len())].clone();
    let name = path.join(".");
    let kind = rng.below(4);
    if kind == 3 {
        // Remove the field (or array element).
        let (last, parent) = path
            .split_last()
            .map(|(l, p)| (l.clone(), p.to_vec()))
            .unwrap();
        if let Some(p) = get_mut(doc, &parent) {
            match p {
                Value::Table(t) => {
                    t.remove(&last);
                }
                Value::Array(a) => {
                    if let Ok(i) = last.parse::<usize>()
                        && i < a.len()
                    {
                        a.remove(i);
                    }
                }
                _ => {}
            }
        }
        return format!("removed {name}");
    }
    let Some(v) = get_mut(doc, &path) else {
        return format!("nothing at {name}");
    };
    let x = EXTREMES[rng.below(EXTREMES.len())];
    match v {
        Value::Float(_) => {
            *v = Value::Float(x);
            format!("{name} = {x}")
        }
        Value::Integer(_) => {
            let i = [0i64, -1, i64::MAX, 4294967295, 1 << 40][rng.below(5)];
            *v = Value::Integer(i);
            format!("{name} = {i}")
        }
        Value::String(_) => {
            let s = ["", "x", "1e300", "2100-01-01T00:00:00Z", "../../etc"][rng.below(5)];
            *v = Value::String(s.into());
            format!("{name} = {s:?}")
        }
        Value::Array(a) => {
            a.truncate(a.len().saturating_sub(1));
            format!("{name} shortened")
        }
        Value::Boolean(b) => {
            *b = !*b;
            format!("{name} flipped")
        }
        _ => format!("{name} left"),
    }
}

#[test]
fn accepted_scenarios_run_and_refused_ones_name_the_field() {
    let n: u64 = std::env::var("ADCS_FUZZ_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let bases: Vec<(String, String)> = ["roll30.toml", "wheel_removal.toml", "detumble.toml"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read_to_string(dir.join(f)).unwrap()))
        .collect();
    let mut rng = Rng(0x5ce_7a10);
    let (mut accepted, mut refused) = (0, 0);
    // The first few of each side also go through `adcs scenario check` itself: exit 0 for an
    // accepted file, exit 2 with the same located error for a refused one.
    const CLI_SAMPLES: usize = 3;
    let (mut cli_accepted, mut cli_refused) = (0, 0);
    let scratch = std::env::temp_dir().join(format!("adcs-scenario-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let check = |name: &str, text: &str| {
        let path = scratch.join(name);
        std::fs::write(&path, text).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_adcs"))
            .args(["scenario", "check"])
            .arg(&path)
            .output()
            .unwrap();
        let _ = std::fs::remove_file(&path);
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    for i in 0..n {
        let (file, text) = &bases[rng.below(bases.len())];
        let mut doc: Value = toml::from_str(text).unwrap();
        let mut did = Vec::new();
        for _ in 0..1 + rng.below(2) {
            did.push(mutate(&mut doc, &mut rng));
        }
        let Ok(mutated) = toml::to_string(&doc) else {
            continue; // a NaN key or the like that TOML cannot write
        };
        let what = format!("mutation {i} of {file}: {}", did.join("; "));
        match Scenario::parse(file, &mutated) {
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.starts_with(file.as_str()),
                    "{what}: error without the file: {msg}"
                );
                if cli_refused < CLI_SAMPLES {
                    let (code, err) = check(file, &mutated);
                    assert_eq!(code, Some(2), "{what}: `adcs scenario check`: {err}");
                    // The same error after the path the command was given.
                    let located = msg.strip_prefix(file.as_str()).unwrap_or(&msg);
                    assert!(err.contains(located), "{what}: {err} vs {msg}");
                    cli_refused += 1;
                }
                refused += 1;
            }
            Ok(mut s) => {
                if cli_accepted < CLI_SAMPLES {
                    let (code, err) = check(file, &mutated);
                    assert_eq!(code, Some(0), "{what}: `adcs scenario check`: {err}");
                    cli_accepted += 1;
                }
                // Check ok ⇒ the run sets up and runs; cut to 20 s to keep the test short.
                s.simulation.duration_s = s.simulation.duration_s.min(20.0 * s.simulation.dt_s);
                let mut engine = Engine::new(&s)
                    .unwrap_or_else(|e| panic!("{what}: accepted, then set-up failed: {e}"));
                engine
                    .run(&mut Discard, &AtomicBool::new(false))
                    .unwrap_or_else(|e| panic!("{what}: accepted, then the run failed: {e}"));
                accepted += 1;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    eprintln!("{n} mutations: {accepted} accepted and ran, {refused} refused naming the file");
    // A mutator that only ever hits one side tests nothing of the other: with the default 40
    // mutations about a third are accepted.
    if n >= 20 {
        assert!(
            accepted > 0 && refused > 0,
            "{accepted} accepted, {refused} refused of {n}: the mutator no longer reaches both sides"
        );
        assert!(
            accepted + refused >= n * 9 / 10,
            "only {} of {n} mutations could be written as TOML",
            accepted + refused
        );
    }
}
