//! Per-run seeds and the campaign id.
//!
//! # Seed derivation
//! The seed of run `i` of a campaign with seed `S0` is the `(i + 1)`-th output of SplitMix64
//! (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014; the
//! reference C code is Vigna's `splitmix64.c`) started from state `S0`:
//!
//! ```text
//! z = S0 + (i + 1)·0x9E3779B97F4A7C15   (mod 2⁶⁴)
//! z = (z ⊕ (z ≫ 30))·0xBF58476D1CE4E5B9
//! z = (z ⊕ (z ≫ 27))·0x94D049BB133111EB
//! seed_i = z ⊕ (z ≫ 31)
//! ```
//!
//! Because the state after `i + 1` steps is a closed form, the seed of any run is computed
//! directly from `(S0, i)`: it does not depend on the shard count, on which shard or thread ran
//! the run, or on the order runs were executed. Different indices give different seeds (the
//! finaliser is a bijection and the states differ).
//!
//! # Campaign id
//! 64-bit FNV-1a (Fowler, Noll, Vo; the IETF draft `draft-eastlake-fnv`) over the scenario text,
//! the campaign (dispersion) text, the binary version and `S0`, written as 16 hex digits. It is an
//! identifier, not a security hash.

/// The SplitMix64 increment (the golden ratio scaled to 2⁶⁴).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output finaliser (a bijection of `u64`).
pub fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed of run `index` of a campaign seeded with `campaign_seed` (see the module header).
pub fn run_seed(campaign_seed: u64, index: u64) -> u64 {
    splitmix64_mix(campaign_seed.wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// 64-bit FNV-1a of a byte string.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET_BASIS, |h, b| (h ^ u64::from(*b)).wrapping_mul(PRIME))
}

/// The campaign id: FNV-1a of the scenario text, the campaign text, the binary version and the
/// campaign seed, each part length-prefixed so that moving bytes between parts changes the id.
pub fn campaign_id(scenario_text: &str, campaign_text: &str, version: &str, seed: u64) -> String {
    let mut bytes = Vec::new();
    for part in [
        scenario_text.as_bytes(),
        campaign_text.as_bytes(),
        version.as_bytes(),
        &seed.to_le_bytes(),
    ] {
        bytes.extend_from_slice(&(part.len() as u64).to_le_bytes());
        bytes.extend_from_slice(part);
    }
    format!("{:016x}", fnv1a64(&bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference sequence of SplitMix64 from state 1234567, as published on Rosetta Code
    /// ("Pseudo-random numbers/Splitmix64") from the reference C implementation.
    #[test]
    fn run_seeds_are_the_reference_splitmix64_sequence() {
        let expected: [u64; 5] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for (i, e) in expected.iter().enumerate() {
            assert_eq!(run_seed(1234567, i as u64), *e, "index {i}");
        }
    }

    /// FNV-1a 64 test values of the FNV reference test suite (Landon Curt Noll's `test_fnv.c`).
    #[test]
    fn fnv1a64_matches_the_reference_test_values() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn campaign_id_changes_with_each_input() {
        let base = campaign_id("s", "c", "0.1.0", 1);
        assert_eq!(base, campaign_id("s", "c", "0.1.0", 1));
        for other in [
            campaign_id("s2", "c", "0.1.0", 1),
            campaign_id("s", "c2", "0.1.0", 1),
            campaign_id("s", "c", "0.1.1", 1),
            campaign_id("s", "c", "0.1.0", 2),
            campaign_id("sc", "", "0.1.0", 1),
        ] {
            assert_ne!(base, other);
        }
    }
}
