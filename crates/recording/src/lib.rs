//! Recordings of runs: writing them, reading them back, replaying them bit for bit.
//!
//! - [`format`](mod@format): every constant of the file format (chunking, compression, metadata keys);
//! - [`recorder`]: the MCAP writer of a run ([`Recorder`], on its own thread [`RecorderThread`]);
//! - [`views`]: the Foxglove views written beside the bus messages;
//! - [`mcap_read`]: the checked streaming reader (every CRC, a file cut short read up to its
//!   last whole chunk);
//! - [`replay`]: re-running one node on its recorded inputs and comparing every output.

pub mod format;
pub mod mcap_read;
pub mod recorder;
pub mod replay;
pub mod views;

pub use recorder::{Fanout, Recorder, RecorderThread};
