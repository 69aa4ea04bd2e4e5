//! A checked, streaming MCAP reader: one chunk in memory at a time, every length bounded before
//! anything is allocated, every CRC the file carries checked.
//!
//! # Why not the `mcap` crate's readers
//! `mcap::MessageStream` needs the whole file in memory (a 36-h full-rate recording is hundreds
//! of MB, and the values read from it several GB), checks no chunk CRC by default, and trusts
//! a chunk's `uncompressed_size`: one flipped bit there made it ask for 2.5 PB and abort
//! (issue 17). This reader walks the records itself, with the file on disk:
//! - a record's length is bounded by the bytes left in the file before its body is read;
//! - a chunk's uncompressed size is bounded by [`MAX_CHUNK_UNCOMPRESSED`], its data is
//!   decompressed into a buffer of exactly that size, and its `uncompressed_crc` (written by
//!   [`crate::Recorder`]) is checked before any of its messages is passed on;
//! - the data-section CRC (`DataEnd`) covers every byte before it, the records outside chunks
//!   included (the run metadata, the message indexes); the summary-section CRC (`Footer`)
//!   covers the rest. A mismatch is an error naming the byte range.
//!
//! A file that does not end with the MCAP magic was cut short (a run killed mid-way, or a
//! recorder killed with `kill -9`, which cannot write its summary): it is read up to its last
//! complete record, the chunk the writer was still filling is left out, and the reason, naming
//! the byte where the readable part ends, is returned in [`ReadEnd::truncated`] (the readers
//! behind `adcs export|replay|report` print it as a warning and go on: exit 0 if what is
//! readable is enough for the command). A complete chunk whose CRC does not match is damage,
//! an error, in a cut file too: the writer patches a chunk's header only after its data is
//! written, so a cut never leaves one. In a file that does end with the magic, a record
//! overrunning the file is damage, an error.
//! Errors name the byte range of the damaged record or chunk.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// Largest uncompressed chunk accepted \[bytes\]. The recorder closes a chunk every
/// [`crate::format::CHUNK_BYTES`] (1 MiB); other writers' defaults are of the same order.
pub const MAX_CHUNK_UNCOMPRESSED: u64 = 256 << 20;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Opcode (1 byte) and length (8 bytes) of every record.
const RECORD_HEADER: u64 = 9;

/// How a read ended.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadEnd {
    /// Why reading stopped before the end of the file (a recording cut short), if it did.
    pub truncated: Option<String>,
    /// Messages passed on.
    pub messages: u64,
    /// Chunks whose CRC was checked.
    pub chunks_checked: u64,
    /// Whether the data-section CRC was present and checked.
    pub data_crc_checked: bool,
    /// Of a file cut short ([`Self::truncated`]): the byte offset where its readable part ends
    /// (the end of its last complete record); 0 otherwise.
    pub readable_to: u64,
}

/// What the reader passes on, in file order.
pub enum Event<'a> {
    /// A metadata record (`name`, key → value).
    Metadata(&'a str, &'a BTreeMap<String, String>),
    /// A message: its channel, log time \[Unix ns\] and data.
    Message(&'a mcap::Channel<'static>, u64, &'a [u8]),
}

/// A little-endian cursor over one record's body that fails, naming `what`, instead of reading
/// past its end.
struct Fields<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    fn new(data: &'a [u8]) -> Self {
        Self { data, at: 0 }
    }
    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = (self.data.len() - self.at) as u64;
        if n > left {
            return Err(format!(
                "{what}: needs {n} bytes at offset {}, the record has {left} left",
                self.at
            ));
        }
        let out = &self.data[self.at..self.at + n as usize];
        self.at += n as usize;
        Ok(out)
    }
    fn u16(&mut self, what: &str) -> Result<u16, String> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)?;
        let b = self.take(u64::from(n), what)?;
        String::from_utf8(b.to_vec()).map_err(|_| format!("{what}: not UTF-8"))
    }
    fn string_map(&mut self, what: &str) -> Result<BTreeMap<String, String>, String> {
        let n = self.u32(what)?;
        let mut inner = Fields::new(self.take(u64::from(n), what)?);
        let mut out = BTreeMap::new();
        while inner.at < inner.data.len() {
            let k = inner.string(what)?;
            let v = inner.string(what)?;
            out.insert(k, v);
        }
        Ok(out)
    }
    fn rest(&mut self) -> &'a [u8] {
        let out = &self.data[self.at..];
        self.at = self.data.len();
        out
    }
}

fn opcode_name(op: u8) -> &'static str {
    match op {
        0x01 => "header",
        0x02 => "footer",
        0x03 => "schema",
        0x04 => "channel",
        0x05 => "message",
        0x06 => "chunk",
        0x07 => "message index",
        0x08 => "chunk index",
        0x09 => "attachment",
        0x0A => "attachment index",
        0x0B => "statistics",
        0x0C => "metadata",
        0x0D => "metadata index",
        0x0E => "summary offset",
        0x0F => "data end",
        _ => "unknown",
    }
}

/// Schemas and channels declared so far.
#[derive(Default)]
struct Declared {
    schemas: BTreeMap<u16, Arc<mcap::Schema<'static>>>,
    channels: BTreeMap<u16, Arc<mcap::Channel<'static>>>,
}

impl Declared {
    /// Handles one schema, channel or message record (inside a chunk or not); other records are
    /// ignored. `Ok(true)`: a message was passed on.
    fn record(
        &mut self,
        opcode: u8,
        body: &[u8],
        on: &mut dyn FnMut(Event<'_>) -> Result<(), String>,
    ) -> Result<bool, String> {
        let mut f = Fields::new(body);
        match opcode {
            mcap::records::op::SCHEMA => {
                let id = f.u16("schema id")?;
                let name = f.string("schema name")?;
                let encoding = f.string("schema encoding")?;
                let n = f.u32("schema data length")?;
                let data = f.take(u64::from(n), "schema data")?.to_vec();
                self.schemas.insert(
                    id,
                    Arc::new(mcap::Schema {
                        id,
                        name,
                        encoding,
                        data: Cow::Owned(data),
                    }),
                );
                Ok(false)
            }
            mcap::records::op::CHANNEL => {
                let id = f.u16("channel id")?;
                let schema_id = f.u16("channel schema id")?;
                let topic = f.string("channel topic")?;
                let message_encoding = f.string("channel message encoding")?;
                let metadata = f.string_map("channel metadata")?;
                let schema = if schema_id == 0 {
                    None
                } else {
                    Some(self.schemas.get(&schema_id).cloned().ok_or_else(|| {
                        format!("channel {topic:?} refers to schema {schema_id}, never declared")
                    })?)
                };
                self.channels.insert(
                    id,
                    Arc::new(mcap::Channel {
                        id,
                        topic,
                        schema,
                        message_encoding,
                        metadata,
                    }),
                );
                Ok(false)
            }
            mcap::records::op::MESSAGE => {
                let channel_id = f.u16("message channel id")?;
                let _sequence = f.u32("message sequence")?;
                let log_time = f.u64("message log time")?;
                let _publish_time = f.u64("message publish time")?;
                let data = f.rest();
                let channel = self.channels.get(&channel_id).ok_or_else(|| {
                    format!("a message on channel {channel_id}, which no channel record declared")
                })?;
                on(Event::Message(channel, log_time, data))?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }
}

/// The opened file: its length, whether it ends with the magic, and a reader at the current
/// position hashing what it reads.
struct Source {
    file: BufReader<File>,
    pos: u64,
    complete: bool,
    hasher: Option<crc32fast::Hasher>,
}

impl Source {
    fn read_exact_hashed(&mut self, buf: &mut [u8]) -> std::io::Result<()> {
        self.file.read_exact(buf)?;
        if let Some(h) = self.hasher.as_mut() {
            h.update(buf);
        }
        self.pos += buf.len() as u64;
        Ok(())
    }
}

/// Reads `path` from start to end, passing on its metadata and messages in file order (see
/// the module documentation). `on` may stop the read by returning an error, which is returned
/// as it is. Memory: one chunk (compressed and decompressed) and the schemas and channels.
///
/// # Errors
/// The file cannot be read, is not MCAP, is damaged (a CRC mismatch, a record that overruns its
/// chunk or the file), or `on` failed. The message names the byte range.
pub fn read_mcap(
    path: &Path,
    on: &mut dyn FnMut(Event<'_>) -> Result<(), String>,
) -> Result<ReadEnd, String> {
    // The caller's own error is returned as it is, not dressed as damage at a byte range.
    let mut failed: Option<String> = None;
    let read = read_records(path, &mut |event| {
        on(event).map_err(|e| {
            failed = Some(e);
            String::from("stopped by the reader")
        })
    });
    match failed {
        Some(e) => Err(e),
        None => read,
    }
}

fn read_records(
    path: &Path,
    on: &mut dyn FnMut(Event<'_>) -> Result<(), String>,
) -> Result<ReadEnd, String> {
    let io = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut file = File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let mut start = [0u8; 8];
    if len < 8 || file.read_exact(&mut start).is_err() || &start != MAGIC {
        return Err(format!(
            "{}: not an MCAP file (no MCAP magic in bytes 0..8)",
            path.display()
        ));
    }
    let mut end = [0u8; 8];
    let complete = len >= 16
        && file.seek(SeekFrom::Start(len - 8)).is_ok()
        && file.read_exact(&mut end).is_ok()
        && &end == MAGIC;
    file.seek(SeekFrom::Start(8)).map_err(io)?;
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(MAGIC);
    let mut src = Source {
        file: BufReader::with_capacity(1 << 16, file),
        pos: 8,
        complete,
        hasher: Some(hasher),
    };
    let data_end = if complete { len - 8 } else { len };
    let mut out = ReadEnd::default();
    let mut declared = Declared::default();
    let mut body: Vec<u8> = Vec::new();
    let mut chunk: Vec<u8> = Vec::new();
    let at = |pos: u64, end: u64, op: u8| {
        format!(
            "{}: bytes {pos}..{end} ({} record)",
            path.display(),
            opcode_name(op)
        )
    };
    loop {
        let record_at = src.pos;
        if record_at >= data_end {
            if complete {
                // Complete files end with a footer, which ends the loop below.
                return Err(format!(
                    "{}: bytes {record_at}..{len}: the file ends without a footer record",
                    path.display()
                ));
            }
            out.readable_to = record_at;
            out.truncated = Some(format!(
                "readable up to byte {record_at}, the end of the file, which has no data end \
                 record (a run cut short)"
            ));
            return Ok(out);
        }
        if data_end - record_at < RECORD_HEADER {
            let why = format!(
                "bytes {record_at}..{data_end}: {} bytes, too few for a record",
                data_end - record_at
            );
            if complete {
                return Err(format!("{}: {why}", path.display()));
            }
            out.readable_to = record_at;
            out.truncated = Some(format!(
                "readable up to byte {record_at}; {why} (a run cut short)"
            ));
            return Ok(out);
        }
        let mut header = [0u8; 9];
        src.file.read_exact(&mut header).map_err(io)?;
        src.pos += RECORD_HEADER;
        let opcode = header[0];
        // The data-section CRC stops before the data end record's header.
        if opcode != mcap::records::op::DATA_END
            && let Some(h) = src.hasher.as_mut()
        {
            h.update(&header);
        }
        let mut l = [0u8; 8];
        l.copy_from_slice(&header[1..]);
        let body_len = u64::from_le_bytes(l);
        let left = data_end - src.pos;
        if body_len > left {
            let why = format!(
                "bytes {record_at}..: a {} record (opcode 0x{opcode:02x}) of {body_len} bytes, \
                 and the file has {left} left",
                opcode_name(opcode)
            );
            if src.complete {
                return Err(format!("{}: {why}: the file is damaged", path.display()));
            }
            out.readable_to = record_at;
            // The writer opens a chunk with a placeholder header (length 2^64 - 1) and patches
            // it once the chunk's data is written: a file cut while a chunk was open shows it.
            let why = if opcode == mcap::records::op::CHUNK && body_len == u64::MAX {
                format!(
                    "bytes {record_at}..{len}: a chunk the writer was still filling (its header \
                     not yet written)"
                )
            } else {
                why
            };
            out.truncated = Some(format!(
                "readable up to byte {record_at}; {why} (a run cut short)"
            ));
            return Ok(out);
        }
        let record_end = src.pos + body_len;
        let here = |op: u8| at(record_at, record_end, op);
        if opcode == mcap::records::op::DATA_END {
            // The data-section CRC covers every byte before this record.
            let calculated = src.hasher.take().map(|h| h.finalize());
            body.resize(body_len as usize, 0);
            src.read_exact_hashed(&mut body).map_err(io)?;
            let saved = Fields::new(&body)
                .u32("data section crc")
                .map_err(|e| format!("{}: {e}", here(opcode)))?;
            if saved != 0 && Some(saved) != calculated {
                return Err(format!(
                    "{}: bytes 0..{record_at}: data section CRC mismatch (recorded {saved:08x}, \
                     computed {:08x}): the file is damaged outside its chunks (a record header, \
                     an index or the metadata)",
                    path.display(),
                    calculated.unwrap_or(0)
                ));
            }
            out.data_crc_checked = saved != 0;
            // The summary section starts here.
            src.hasher = Some(crc32fast::Hasher::new());
            continue;
        }
        if opcode == mcap::records::op::FOOTER {
            // The summary CRC covers the summary section and the footer up to its CRC field.
            let mut footer = [0u8; 20];
            if body_len != 20 {
                return Err(format!(
                    "{}: footer of {body_len} bytes, expected 20",
                    here(opcode)
                ));
            }
            src.file.read_exact(&mut footer).map_err(io)?;
            let mut f = Fields::new(&footer);
            let summary_start = f
                .u64("summary start")
                .map_err(|e| format!("{}: {e}", here(opcode)))?;
            let _offsets = f
                .u64("summary offset start")
                .map_err(|e| format!("{}: {e}", here(opcode)))?;
            let saved = f
                .u32("summary crc")
                .map_err(|e| format!("{}: {e}", here(opcode)))?;
            if let Some(mut h) = src.hasher.take()
                && saved != 0
                && summary_start != 0
            {
                h.update(&footer[..16]);
                let calculated = h.finalize();
                if calculated != saved {
                    return Err(format!(
                        "{}: bytes {summary_start}..{record_end}: summary section CRC mismatch \
                         (recorded {saved:08x}, computed {calculated:08x}): the file is damaged \
                         in its summary",
                        path.display()
                    ));
                }
            }
            return Ok(out);
        }
        body.resize(body_len as usize, 0);
        src.read_exact_hashed(&mut body).map_err(io)?;
        match opcode {
            mcap::records::op::CHUNK => {
                let n = read_chunk(&body, &mut chunk, &mut declared, on)
                    .map_err(|e| format!("{}: {e}", here(opcode)))?;
                out.messages += n;
                out.chunks_checked += 1;
            }
            mcap::records::op::METADATA => {
                let mut f = Fields::new(&body);
                let name = f
                    .string("metadata name")
                    .map_err(|e| format!("{}: {e}", here(opcode)))?;
                let map = f
                    .string_map("metadata map")
                    .map_err(|e| format!("{}: {e}", here(opcode)))?;
                on(Event::Metadata(&name, &map))?;
            }
            mcap::records::op::SCHEMA | mcap::records::op::CHANNEL | mcap::records::op::MESSAGE => {
                // Records outside chunks: in the summary they repeat what the chunks declared.
                let message = declared
                    .record(opcode, &body, on)
                    .map_err(|e| format!("{}: {e}", here(opcode)))?;
                out.messages += u64::from(message);
            }
            _ => {}
        }
    }
}

/// The first metadata record named `name`, found by walking the record headers (bodies other
/// than metadata are skipped, not read). It is checked only by a full [`read_mcap`] (the
/// data-section CRC), which every reader of a recording runs after this.
///
/// # Errors
/// The file cannot be read, is not MCAP, or its metadata record is malformed.
pub fn read_metadata(path: &Path, name: &str) -> Result<Option<BTreeMap<String, String>>, String> {
    let io = |e: std::io::Error| format!("{}: {e}", path.display());
    let file = File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let mut file = BufReader::new(file);
    let mut start = [0u8; 8];
    if len < 8 || file.read_exact(&mut start).is_err() || &start != MAGIC {
        return Err(format!(
            "{}: not an MCAP file (no MCAP magic in bytes 0..8)",
            path.display()
        ));
    }
    let mut pos = 8u64;
    let mut body = Vec::new();
    while len - pos >= RECORD_HEADER {
        let mut header = [0u8; 9];
        file.read_exact(&mut header).map_err(io)?;
        let mut l = [0u8; 8];
        l.copy_from_slice(&header[1..]);
        let body_len = u64::from_le_bytes(l);
        pos += RECORD_HEADER;
        if body_len > len - pos {
            // Damage or a cut: the full read says which.
            return Ok(None);
        }
        match header[0] {
            mcap::records::op::METADATA => {
                body.resize(body_len as usize, 0);
                file.read_exact(&mut body).map_err(io)?;
                let mut f = Fields::new(&body);
                let here = || format!("{}: bytes {}..{}", path.display(), pos - 9, pos + body_len);
                let found = f
                    .string("metadata name")
                    .map_err(|e| format!("{}: {e}", here()))?;
                if found == name {
                    return f
                        .string_map("metadata map")
                        .map(Some)
                        .map_err(|e| format!("{}: {e}", here()));
                }
            }
            mcap::records::op::DATA_END | mcap::records::op::FOOTER => return Ok(None),
            _ => {
                file.seek_relative(body_len as i64).map_err(io)?;
            }
        }
        pos += body_len;
    }
    Ok(None)
}

/// Decompresses and checks one chunk record's body, then passes on its records. Returns the
/// number of messages passed on.
fn read_chunk(
    body: &[u8],
    chunk: &mut Vec<u8>,
    declared: &mut Declared,
    on: &mut dyn FnMut(Event<'_>) -> Result<(), String>,
) -> Result<u64, String> {
    let mut f = Fields::new(body);
    let _start = f.u64("chunk start time")?;
    let _end = f.u64("chunk end time")?;
    let uncompressed_size = f.u64("chunk uncompressed size")?;
    let crc = f.u32("chunk uncompressed crc")?;
    let compression = f.string("chunk compression")?;
    let compressed_size = f.u64("chunk compressed size")?;
    let compressed = f.take(compressed_size, "chunk data")?;
    if uncompressed_size > MAX_CHUNK_UNCOMPRESSED {
        return Err(format!(
            "chunk uncompressed size {uncompressed_size} bytes: more than the \
             {MAX_CHUNK_UNCOMPRESSED} this reader accepts (the file is damaged)"
        ));
    }
    let records: &[u8] = match compression.as_str() {
        "" => compressed,
        "zstd" => {
            chunk.clear();
            chunk.resize(uncompressed_size as usize, 0);
            let n = zstd::bulk::decompress_to_buffer(compressed, chunk.as_mut_slice())
                .map_err(|e| format!("chunk data does not decompress (zstd: {e})"))?;
            if n as u64 != uncompressed_size {
                return Err(format!(
                    "chunk decompresses to {n} bytes, its header says {uncompressed_size}"
                ));
            }
            chunk.as_slice()
        }
        other => {
            return Err(format!(
                "chunk compression {other:?}: expected zstd or none (the recorder writes zstd)"
            ));
        }
    };
    if records.len() as u64 != uncompressed_size {
        return Err(format!(
            "chunk holds {} bytes, its header says {uncompressed_size}",
            records.len()
        ));
    }
    if crc != 0 {
        let calculated = crc32fast::hash(records);
        if calculated != crc {
            return Err(format!(
                "chunk CRC mismatch (recorded {crc:08x}, computed {calculated:08x}): the chunk \
                 is damaged"
            ));
        }
    }
    let mut inner = Fields::new(records);
    let mut messages = 0;
    while inner.at < records.len() {
        let offset = inner.at;
        let opcode = inner.take(1, "record opcode")?[0];
        let len = inner.u64("record length")?;
        let data = inner.take(len, "record body").map_err(|e| {
            format!(
                "inner {} record at offset {offset}: {e}",
                opcode_name(opcode)
            )
        })?;
        if declared
            .record(opcode, data, on)
            .map_err(|e| format!("inner record at offset {offset}: {e}"))?
        {
            messages += 1;
        }
    }
    Ok(messages)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/fixtures")
            .join(name)
    }

    #[test]
    fn a_fixture_reads_with_every_crc_checked() {
        let mut metadata = 0;
        let end = read_mcap(&fixture("roll30.mcap"), &mut |e| {
            if let Event::Metadata(..) = e {
                metadata += 1;
            }
            Ok(())
        })
        .unwrap();
        assert!(end.truncated.is_none());
        assert!(end.data_crc_checked);
        assert!(end.chunks_checked > 0);
        assert!(end.messages > 1000);
        assert_eq!(metadata, 1);
    }
}
