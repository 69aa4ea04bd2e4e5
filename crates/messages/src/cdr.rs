//! ROS 2 CDR encoding of the bus messages, for recordings (MCAP `message_encoding = "cdr"`,
//! schema encoding `ros2msg`).
//!
//! # What is encoded
//! A message is written as an XCDR1 stream ("plain CDR", the encoding ROS 2 uses; DDS-XTypes
//! 1.3 §7.4.3.4, RTPS 2.5 §10): a 4-byte encapsulation header `00 01 00 00` (representation
//! identifier `CDR_LE` = 0x0001, big-endian on the wire, then two option bytes), then every field
//! in declaration order. A primitive of `n` bytes starts at an offset, counted from the first byte
//! after the header, that is a multiple of `n` (zero bytes fill the gap); a fixed-size array
//! (`float64[3]`) is its elements in order with no length prefix. The schema
//! ([`CdrMessage::ros2msg`]) is the ROS 2 `.msg` text of the same field list the layout hash is
//! computed from ([`crate::BusMessage::LAYOUT`]): `u64 → uint64`, `i64 → int64`,
//! `u32 → uint32`, `f64 → float64`, `u8 → uint8`, `[T; N] → T[N]`.
//!
//! # Why this is a copy
//! Every bus message is `#[repr(C)]` with natural alignment and no implicit padding (tested in
//! the crate root), so each field already sits at an offset that is a multiple of its size: the
//! CDR alignment rule never inserts a byte, and the stream is the header followed by the struct's
//! bytes in little-endian order (a test checks it against a hand-built stream). The encoder still
//! applies the rule, so it stays a correct CDR writer if a message ever gains a misaligned field.
//!
//! # Byte order
//! The encoder writes little-endian on every host (`to_le_bytes` per field): a recording made on a
//! big-endian host is byte-identical to one made on a little-endian host (there the encoding is a
//! byte swap instead of a copy). The decoder reads `CDR_LE` and `CDR_BE` (`00 00`) streams.
//!
//! # Field names
//! ROS 2 field names must start with a letter; our explicit padding fields (`_pad`, `_pad2`) are
//! named without the leading underscore in the schema (`pad`, `pad2`). They are always zero.
//!
//! # Limits
//! Decoding is strict: the stream must be exactly header + fields (our messages are multiples of
//! 8 bytes long, so no trailing RTPS padding occurs); XCDR2 and parameter-list encodings are
//! refused. Floats keep every bit, NaN payloads included.

use thiserror::Error;

/// Encapsulation header of a little-endian plain-CDR stream (`CDR_LE`, options 0).
pub const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation header of a big-endian plain-CDR stream (`CDR_BE`, options 0).
pub const HEADER_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// A CDR stream could not be decoded into a message.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdrError {
    /// The stream is shorter than the header, or does not start with a plain-CDR header.
    #[error("not a plain CDR stream (encapsulation header {0:02x?})")]
    Header(Vec<u8>),
    /// The stream ends before the last field.
    #[error("CDR stream of {len} bytes is too short for {type_name} (needs {needed})")]
    Short {
        /// Message type.
        type_name: &'static str,
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// Bytes remain after the last field.
    #[error("CDR stream of {len} bytes is too long for {type_name} ({needed} expected)")]
    Long {
        /// Message type.
        type_name: &'static str,
        /// Bytes given.
        len: usize,
        /// Bytes expected.
        needed: usize,
    },
}

/// Appends aligned primitives to a buffer.
pub struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
    origin: usize,
}

impl<'a> CdrWriter<'a> {
    /// Appends the little-endian header to `buf`; offsets count from the byte after it.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.extend_from_slice(&HEADER_LE);
        let origin = buf.len();
        Self { buf, origin }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - self.origin).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    fn put<const N: usize>(&mut self, bytes: [u8; N]) {
        self.align(N);
        self.buf.extend_from_slice(&bytes);
    }
}

/// Reads aligned primitives from a stream.
pub struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
    type_name: &'static str,
    needed: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the header of `stream` and reads a message of `needed` bytes after it.
    ///
    /// # Errors
    /// Not a plain-CDR header, or not exactly `4 + needed` bytes.
    pub fn new(stream: &'a [u8], type_name: &'static str, needed: usize) -> Result<Self, CdrError> {
        let little = match stream.get(..4) {
            Some(h) if h == HEADER_LE => true,
            Some(h) if h == HEADER_BE => false,
            h => return Err(CdrError::Header(h.unwrap_or(stream).to_vec())),
        };
        let data = &stream[4..];
        if data.len() < needed {
            return Err(CdrError::Short {
                type_name,
                len: stream.len(),
                needed: needed + 4,
            });
        }
        if data.len() > needed {
            return Err(CdrError::Long {
                type_name,
                len: stream.len(),
                needed: needed + 4,
            });
        }
        Ok(Self {
            data,
            pos: 0,
            little,
            type_name,
            needed,
        })
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        self.pos = self.pos.next_multiple_of(N);
        let bytes = self
            .data
            .get(self.pos..self.pos + N)
            .ok_or(CdrError::Short {
                type_name: self.type_name,
                len: self.data.len() + 4,
                needed: self.needed + 4,
            })?;
        self.pos += N;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        if !self.little {
            out.reverse();
        }
        Ok(out)
    }
}

/// A field type of a bus message: how it is written, read and named in a `.msg` schema.
pub trait CdrField: Sized {
    /// Bytes the field takes in the stream when it starts aligned.
    const SIZE: usize;
    /// The ROS 2 type of the field (`float64`, `uint32[16]`).
    fn ros_type() -> String;
    /// Appends the field.
    fn write(&self, w: &mut CdrWriter<'_>);
    /// Reads the field.
    ///
    /// # Errors
    /// The stream ends early.
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;
}

macro_rules! primitive {
    ($($t:ty => $ros:literal),* $(,)?) => {$(
        impl CdrField for $t {
            const SIZE: usize = core::mem::size_of::<$t>();
            fn ros_type() -> String {
                $ros.to_string()
            }
            fn write(&self, w: &mut CdrWriter<'_>) {
                w.put(self.to_le_bytes());
            }
            fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
                // The reader has put the bytes in little-endian order.
                Ok(<$t>::from_le_bytes(r.take()?))
            }
        }
    )*};
}

primitive!(u8 => "uint8", u32 => "uint32", u64 => "uint64", i64 => "int64", f64 => "float64");

impl<T: CdrField + Copy + Default, const N: usize> CdrField for [T; N] {
    const SIZE: usize = N * T::SIZE;
    fn ros_type() -> String {
        format!("{}[{N}]", T::ros_type())
    }
    fn write(&self, w: &mut CdrWriter<'_>) {
        for x in self {
            x.write(w);
        }
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let mut out = [T::default(); N];
        for x in &mut out {
            *x = T::read(r)?;
        }
        Ok(out)
    }
}

/// A bus message with its CDR encoding (implemented for every message by the crate's
/// `bus_message!` macro).
pub trait CdrMessage: crate::BusMessage {
    /// Bytes after the header (equal to `size_of::<Self>()`: no implicit padding).
    const CDR_SIZE: usize;
    /// Appends the CDR stream of `self` (header included) to `out`.
    fn encode_cdr(&self, out: &mut Vec<u8>);
    /// Reads a message from its CDR stream.
    ///
    /// # Errors
    /// Not a plain-CDR stream of exactly this message's size.
    fn decode_cdr(stream: &[u8]) -> Result<Self, CdrError>;
    /// The ROS 2 `.msg` schema: one `TYPE name` line per field, in order.
    fn ros2msg() -> String;
}

/// The schema name of a field: ROS 2 names start with a letter, so a leading `_` is dropped.
pub fn ros_field_name(field: &str) -> &str {
    field.trim_start_matches('_')
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        AttitudeBus, DipoleCommand, Membership, ModeState, SensorFrame, Truth, WheelAnnounce,
        WheelCommand, WheelStatus, WheelTelemetry,
    };

    /// A hand-built stream (from the CDR rules, not from the encoder) of a `WheelCommand`:
    /// header, u64 step, u32 wheel_id, u32 valid, f64 torque, all little-endian.
    #[test]
    fn a_wheel_command_is_the_header_then_its_fields_little_endian() {
        let cmd = WheelCommand {
            step: 0x0102_0304_0506_0708,
            wheel_id: 3,
            valid: 1,
            torque_cmd_nm: -1.5e-3,
        };
        let mut expected = vec![0x00, 0x01, 0x00, 0x00];
        expected.extend_from_slice(&[8, 7, 6, 5, 4, 3, 2, 1]);
        expected.extend_from_slice(&[3, 0, 0, 0]);
        expected.extend_from_slice(&[1, 0, 0, 0]);
        expected.extend_from_slice(&(-1.5e-3f64).to_bits().to_le_bytes());
        let mut out = Vec::new();
        cmd.encode_cdr(&mut out);
        assert_eq!(out, expected);
        assert_eq!(WheelCommand::decode_cdr(&out), Ok(cmd));
        // The same stream big-endian: every primitive reversed, header 00 00.
        let mut be = vec![0x00, 0x00, 0x00, 0x00];
        be.extend_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8]);
        be.extend_from_slice(&[0, 0, 0, 3]);
        be.extend_from_slice(&[0, 0, 0, 1]);
        be.extend_from_slice(&(-1.5e-3f64).to_bits().to_be_bytes());
        assert_eq!(WheelCommand::decode_cdr(&be), Ok(cmd));
    }

    /// The CDR alignment rule never inserts a byte in our messages: the stream is as long as the
    /// struct, and each field sits where `#[repr(C)]` puts it.
    #[test]
    fn every_stream_is_the_header_plus_the_struct_size() {
        fn check<T: CdrMessage + Default>() {
            let mut out = Vec::new();
            T::default().encode_cdr(&mut out);
            assert_eq!(out.len(), 4 + core::mem::size_of::<T>(), "{}", T::TYPE_NAME);
            assert_eq!(T::CDR_SIZE, core::mem::size_of::<T>(), "{}", T::TYPE_NAME);
        }
        check::<SensorFrame>();
        check::<AttitudeBus>();
        check::<WheelTelemetry>();
        check::<WheelCommand>();
        check::<WheelStatus>();
        check::<WheelAnnounce>();
        check::<DipoleCommand>();
        check::<ModeState>();
        check::<Truth>();
        check::<Membership>();
    }

    #[test]
    fn messages_round_trip_bit_for_bit() {
        let t = Truth {
            step: 9,
            t_ns: -5,
            q_true_bi: [0.1, -0.0, f64::from_bits(0x7ff8_dead_beef_0001), 1.0],
            wheel_speeds_rad_s: [f64::MIN_POSITIVE / 3.0; 16],
            wheel_ids: [7; 16],
            eclipse: 1,
            ..Default::default()
        };
        let mut out = Vec::new();
        t.encode_cdr(&mut out);
        let back = Truth::decode_cdr(&out).unwrap();
        assert_eq!(
            back.q_true_bi.map(f64::to_bits),
            t.q_true_bi.map(f64::to_bits)
        );
        assert_eq!(back.wheel_speeds_rad_s, t.wheel_speeds_rad_s);
        assert_eq!(back.wheel_ids, t.wheel_ids);
        assert_eq!((back.step, back.t_ns, back.eclipse), (9, -5, 1));
        let m = Membership {
            name: crate::encode_name("rw2").unwrap(),
            ..Default::default()
        };
        out.clear();
        m.encode_cdr(&mut out);
        assert_eq!(Membership::decode_cdr(&out), Ok(m));
    }

    #[test]
    fn bad_streams_are_refused() {
        let mut out = Vec::new();
        WheelCommand::default().encode_cdr(&mut out);
        assert!(matches!(
            WheelCommand::decode_cdr(&out[..out.len() - 1]),
            Err(CdrError::Short { needed: 28, .. })
        ));
        let mut long = out.clone();
        long.push(0);
        assert!(matches!(
            WheelCommand::decode_cdr(&long),
            Err(CdrError::Long { .. })
        ));
        let mut xcdr2 = out.clone();
        xcdr2[1] = 0x07;
        assert!(matches!(
            WheelCommand::decode_cdr(&xcdr2),
            Err(CdrError::Header(_))
        ));
        assert!(matches!(
            WheelCommand::decode_cdr(&[0, 1]),
            Err(CdrError::Header(_))
        ));
        // A stream of another message of another size.
        assert!(WheelStatus::decode_cdr(&out).is_err());
    }

    /// The schema, written out by hand from the struct and the ROS 2 type table.
    #[test]
    fn the_schema_lists_every_field_with_its_ros_type() {
        assert_eq!(
            WheelCommand::ros2msg(),
            "uint64 step\nuint32 wheel_id\nuint32 valid\nfloat64 torque_cmd_nm\n"
        );
        assert_eq!(
            DipoleCommand::ros2msg(),
            "uint64 step\nfloat64[3] dipole_am2\nuint32 active\nuint32 valid\n"
        );
        let m = Membership::ros2msg();
        assert!(
            m.contains("uint8[24] name\n") && m.ends_with("uint32 pad\n"),
            "{m}"
        );
        let t = Truth::ros2msg();
        assert!(t.contains("float64[16] wheel_speeds_rad_s\nuint32[16] wheel_ids\n"));
        assert!(t.starts_with("uint64 step\nint64 t_ns\nfloat64[4] q_true_bi\n"));
    }

    /// ROS 2 field names (ROS 2 design "Interface definition": lower case letters, digits and
    /// underscores, starting with a letter, no trailing or doubled underscore), unique in each
    /// message.
    #[test]
    fn schema_field_names_are_valid_ros2_names() {
        fn valid(n: &str) -> bool {
            n.starts_with(|c: char| c.is_ascii_lowercase())
                && n.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && !n.ends_with('_')
                && !n.contains("__")
        }
        for text in [
            SensorFrame::ros2msg(),
            AttitudeBus::ros2msg(),
            WheelTelemetry::ros2msg(),
            WheelCommand::ros2msg(),
            WheelStatus::ros2msg(),
            WheelAnnounce::ros2msg(),
            DipoleCommand::ros2msg(),
            ModeState::ros2msg(),
            Truth::ros2msg(),
            Membership::ros2msg(),
        ] {
            let names: Vec<&str> = text.lines().map(|l| l.split_once(' ').unwrap().1).collect();
            for n in &names {
                assert!(valid(n), "{n}");
            }
            let mut sorted = names.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "{text}");
        }
    }
}
