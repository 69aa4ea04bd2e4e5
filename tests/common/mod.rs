//! Helpers shared by the end-to-end tests: run the real `adcs` binary and describe a failure
//! with the command, exit code, stdout and stderr.

#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `adcs` with arguments and collects its output.
pub fn adcs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adcs"))
        .args(args)
        .output()
        .expect("the adcs binary runs")
}

/// The command, exit code, stdout and stderr, for assertion messages.
pub fn describe(args: &[&str], out: &Output) -> String {
    format!(
        "adcs {}\nexit: {:?}\n--- stdout\n{}\n--- stderr\n{}",
        args.join(" "),
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs `adcs` and asserts success, printing everything on failure.
pub fn run(args: &[&str]) -> Output {
    let out = adcs(args);
    assert!(out.status.success(), "{}", describe(args, &out));
    out
}

/// A fresh, empty per-process output directory.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adcs-run-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Path of a scenario file of the repository.
pub fn scenario(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file)
        .to_string_lossy()
        .to_string()
}

/// A copy of a scenario of `scenarios/` shortened to `duration_s`, without the timeline events
/// after it.
pub fn shortened(file: &str, duration_s: f64, dir: &Path) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(file),
    )
    .unwrap();
    // Plain text edits (the root package has no TOML dev-dependency): the duration line, and
    // the `[[timeline]]` blocks past the new end.
    let (head, events) = text.split_at(text.find("[[timeline]]").unwrap_or(text.len()));
    let mut out: String = head
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("duration_s") {
                format!("duration_s = {duration_s:?}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert!(out.contains(&format!("duration_s = {duration_s:?}")));
    for block in events
        .split("[[timeline]]")
        .filter(|b| !b.trim().is_empty())
    {
        let t_s: f64 = block
            .lines()
            .find_map(|l| l.trim().strip_prefix("t_s = "))
            .and_then(|v| v.parse().ok())
            .expect("every timeline event has t_s");
        if t_s <= duration_s {
            out.push_str("[[timeline]]");
            out.push_str(block);
        }
    }
    let path = dir.join(file);
    std::fs::write(&path, out).unwrap();
    path.to_string_lossy().to_string()
}
