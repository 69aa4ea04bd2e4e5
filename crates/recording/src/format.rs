//! The file format of a recording, every constant in one place: how it is chunked and compressed
//! (the writer, [`crate::recorder`]) and the metadata keys its readers look up
//! ([`crate::replay`], `adcs report`, `adcs export`, the Python reader).
//!
//! The recording periods a scenario may set are `adcs_scenario::recording`.

/// Uncompressed bytes per chunk, at most (a chunk also closes every [`CHUNK_STEPS`]).
pub const CHUNK_BYTES: u64 = 1 << 20;
/// A chunk is closed, and the file flushed to the operating system, after every this many
/// steps whose bus messages are recorded: a recorder killed with `kill -9` (or a machine that
/// loses the process) leaves a file readable up to its last closed chunk, so at most this many
/// recorded steps are lost. Counted in steps, not wall time, so that the same scenario gives
/// the same bytes on every transport and at every speed.
pub const CHUNK_STEPS: u64 = 30;
/// Chunk compression.
pub const COMPRESSION: mcap::Compression = mcap::Compression::Zstd;
/// zstd level 1: on our recordings both smaller (−6 %) and faster (−30 % time) than the
/// library's default level 3; lz4 is +21 % larger for no gain in speed (`docs/recordings.md`).
pub const COMPRESSION_LEVEL: u32 = 1;
/// zstd worker threads (0: compress on the recording thread).
pub const COMPRESSION_THREADS: u32 = 0;

/// Metadata key (record `run`) of the number of steps between two recorded bus-message steps.
pub const META_BUS_EVERY_STEPS: &str = "bus_every_steps";
/// Channel metadata key of a bus channel's layout hash (16 lower-case hex digits).
pub const LAYOUT_HASH_KEY: &str = "layout_hash";
/// Channel metadata key of a bus channel's versioned type name (`adcs::Truth::v1`); the schema
/// is named the ROS 2 way (`adcs/msg/Truth`). Recordings made before this key existed name the
/// schema by the versioned type name and have no key.
pub const TYPE_NAME_KEY: &str = "type_name";

/// Metadata key holding the scenario text of the run.
pub const META_SCENARIO_TOML: &str = "scenario_toml";
/// Metadata key holding the scenario's file name (label).
pub const META_SCENARIO: &str = "scenario";
/// Metadata key holding the effective seed.
pub const META_SEED: &str = "seed";
