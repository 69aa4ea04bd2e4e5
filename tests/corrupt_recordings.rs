//! Fuzz-style test of every recording reader (issue 17): seeded single-byte flips and cuts of a
//! fixture recording. Each reader (the library's `Recording::read` behind `adcs export`, the
//! streaming replay behind `adcs replay`, and the `adcs export`/`adcs report` commands) must
//! either give the original values or a clear error naming the byte range — never an abort, a
//! panic or silently different values. A cut file (a run killed mid-way) must read up to the cut.
//!
//! `ADCS_FUZZ_ITERATIONS=N` runs N flips instead of the default few (see docs/testing.md):
//! `ADCS_FUZZ_ITERATIONS=2000 cargo test --release --test corrupt_recordings`.

mod common;

use adcs_recording::replay::{NodeSel, Recording, replay_file};
use common::{adcs, describe};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn iterations(default: u64) -> u64 {
    std::env::var("ADCS_FUZZ_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// xorshift64*: the flips are the same run after run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adcs-corrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A located error: it names the file and a byte range (or says the file is not MCAP).
fn assert_located(err: &str, path: &Path, what: &str) {
    assert!(
        err.contains(&path.display().to_string())
            && (err.contains("bytes ") || err.contains("not an MCAP file")),
        "{what}: the error does not name the file and byte range: {err}"
    );
}

#[test]
fn flipped_bytes_give_the_original_values_or_a_located_error() {
    let original_path = fixture("roll30.mcap");
    let original = std::fs::read(&original_path).unwrap();
    let reference = Recording::read(&original_path).unwrap();
    assert!(reference.truncated.is_none());
    let (reference_replay, _) = replay_file(&original_path, None, &NodeSel::Mtq, false).unwrap();
    assert!(reference_replay.messages > 0 && reference_replay.first.is_none());
    let path = scratch("flipped.mcap");
    let mut rng = Rng(0x5eed_0017);
    let n = iterations(60);
    let (mut same, mut refused) = (0u64, 0u64);
    for i in 0..n {
        let mut bytes = original.clone();
        let at = rng.below(bytes.len() as u64) as usize;
        let bit = 1u8 << rng.below(8);
        bytes[at] ^= bit;
        std::fs::write(&path, &bytes).unwrap();
        let what = format!("flip {i}: byte {at} ^ {bit:#04x}");
        match Recording::read(&path) {
            Err(e) => {
                assert_located(&e, &path, &what);
                refused += 1;
            }
            Ok(rec) => {
                assert!(
                    rec.truncated.is_none(),
                    "{what}: a damaged complete file read as cut short: {:?}",
                    rec.truncated
                );
                assert_eq!(rec.metadata, reference.metadata, "{what}: metadata differ");
                assert_eq!(
                    rec.messages.len(),
                    reference.messages.len(),
                    "{what}: message count"
                );
                for (a, b) in rec.messages.iter().zip(&reference.messages) {
                    assert!(a == b, "{what}: a message differs silently: {a:?} vs {b:?}");
                }
                same += 1;
            }
        }
        // The streaming replay: the same verdict (a few of the flips: it replays every step).
        if i % 10 == 0 {
            match replay_file(&path, None, &NodeSel::Mtq, false) {
                Err(e) => assert_located(&e, &path, &what),
                Ok((report, truncated)) => {
                    assert!(truncated.is_none(), "{what}");
                    assert_eq!(report, reference_replay, "{what}: replay differs silently");
                }
            }
        }
    }
    let _ = std::fs::remove_file(&path);
    eprintln!("{n} flips: {same} read the original values, {refused} refused with a located error");
    assert_eq!(same + refused, n);
}

/// The example (byte 289263 of detumble.mcap, bit 2) aborted with a 2.5 PB allocation.
/// Every command now ends with an error (exit 2) naming the byte range, or the original values.
#[test]
fn the_commands_refuse_a_damaged_chunk_without_aborting() {
    let original = std::fs::read(fixture("detumble.mcap")).unwrap();
    let mut rng = Rng(0xdead_beef);
    let mut flips: Vec<(usize, u8)> = vec![(289_263, 4)];
    for _ in 0..iterations(3).min(50) {
        flips.push((rng.below(original.len() as u64) as usize, 1 << rng.below(8)));
    }
    let path = scratch("detumble-flipped.mcap");
    let p = path.to_string_lossy().to_string();
    let clean = adcs(&[
        "export",
        &fixture("detumble.mcap").to_string_lossy(),
        "--topic",
        "/attitude",
    ]);
    assert!(clean.status.success());
    for (at, bit) in flips {
        let mut bytes = original.clone();
        let last = bytes.len() - 1;
        bytes[at.min(last)] ^= bit;
        std::fs::write(&path, &bytes).unwrap();
        for args in [
            vec!["export", p.as_str(), "--topic", "/attitude"],
            vec!["replay", p.as_str(), "--node", "modes", "--check"],
            vec!["report", p.as_str(), "--out", "/dev/null/none"],
        ] {
            let out = adcs(&args);
            let code = out.status.code();
            assert!(
                code.is_some(),
                "killed by a signal: {}",
                describe(&args, &out)
            );
            assert!(
                !String::from_utf8_lossy(&out.stderr).contains("panicked"),
                "{}",
                describe(&args, &out)
            );
            if args[0] == "export" && code == Some(0) {
                assert_eq!(out.stdout, clean.stdout, "{}", describe(&args, &out));
            }
            if code == Some(2) && args[0] != "report" {
                let err = String::from_utf8_lossy(&out.stderr);
                assert_located(&err, &path, &describe(&args, &out));
            }
        }
    }
    let _ = std::fs::remove_file(&path);
}

/// A file cut anywhere (a run killed mid-way: no summary, no footer) reads up to the cut: a
/// prefix of the original messages, and the reason it ended.
#[test]
fn a_cut_recording_reads_up_to_the_cut() {
    let original_path = fixture("wheel_removal.mcap");
    let original = std::fs::read(&original_path).unwrap();
    let reference = Recording::read(&original_path).unwrap();
    let path = scratch("cut.mcap");
    let mut rng = Rng(0xc0ffee);
    for i in 0..iterations(12) {
        let cut = 8 + rng.below(original.len() as u64 - 16) as usize;
        std::fs::write(&path, &original[..cut]).unwrap();
        let rec = Recording::read(&path)
            .unwrap_or_else(|e| panic!("cut {i} at byte {cut}: a cut file must read: {e}"));
        assert!(rec.truncated.is_some(), "cut {i} at byte {cut}");
        assert!(rec.messages.len() <= reference.messages.len());
        assert!(
            rec.messages
                .iter()
                .zip(&reference.messages)
                .all(|(a, b)| a == b),
            "cut {i} at byte {cut}: not a prefix of the original"
        );
    }
    let _ = std::fs::remove_file(&path);
}
