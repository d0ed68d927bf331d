//! A checked linear parse of an MCAP file (<https://mcap.dev/spec>): every CRC the file carries
//! is verified, every length is capped by the bytes that are actually there, and the messages of
//! an unfinished chunk (a killed writer) are recovered.
//!
//! What a damaged file gives:
//!
//! - a chunk whose `uncompressed_crc`, or an attachment whose `crc`, does not match: an error
//!   naming the chunk (its index and byte offset);
//! - a finished file (its `DataEnd` record present) whose `data_section_crc` does not match: an
//!   error — this also catches a flipped bit in the header, metadata or channel records, which
//!   carry no CRC of their own;
//! - a file that ends with the MCAP magic but whose records run past its end or never reach
//!   `DataEnd`: an error (a finished file that was corrupted, not one that was cut);
//! - a file without the closing magic that stops mid-record: `truncated`, with every complete
//!   record before the cut and the complete messages of an unfinished chunk.
//!
//! No length read from the file is used to reserve memory: a length larger than the bytes that
//! follow it is a truncation or an error, and a chunk's decompressed size is capped at
//! [`MAX_CHUNK_BYTES`].

use std::collections::BTreeMap;
use std::io::Read;

/// The MCAP magic that opens and closes a file.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Opcode and record length, bytes.
const RECORD_PREFIX: usize = 9;
/// The largest decompressed chunk accepted, bytes (exo's writer closes chunks at 8 MiB).
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

mod op {
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const ATTACHMENT: u8 = 0x09;
    pub const METADATA: u8 = 0x0C;
    pub const DATA_END: u8 = 0x0F;
    pub const FOOTER: u8 = 0x02;
}

/// One record of the data section that a reader of exo recordings needs.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A schema: id, name, encoding (`protobuf`, `jsonschema`) and data.
    Schema {
        /// Schema id.
        id: u16,
        /// Schema name (`exo.JointState`, `foxglove.FrameTransforms`).
        name: String,
        /// Schema encoding.
        encoding: String,
        /// Schema data (a serialized FileDescriptorSet for protobuf).
        data: Vec<u8>,
    },
    /// A channel: id, topic, its schema and its message encoding.
    Channel {
        /// Channel id.
        id: u16,
        /// Topic name.
        topic: String,
        /// Schema id (0: none).
        schema: u16,
        /// Message encoding (`protobuf`, `json`).
        encoding: String,
    },
    /// A message: channel id, log time (ns) and payload.
    Message {
        /// Channel id.
        channel: u16,
        /// Log time, ns.
        log_time: u64,
        /// Payload.
        data: Vec<u8>,
    },
    /// A metadata record.
    Metadata {
        /// Record name.
        name: String,
        /// Its entries.
        entries: BTreeMap<String, String>,
    },
    /// An attachment: name, media type, data.
    Attachment {
        /// File name.
        name: String,
        /// Media type.
        media_type: String,
        /// Content.
        data: Vec<u8>,
    },
}

/// The records of a file, in order, and how the file ends.
#[derive(Debug, Default)]
pub struct Parsed {
    /// The records, in file order (a chunk's records in place of the chunk).
    pub items: Vec<Item>,
    /// True when the file stops before its `DataEnd` record (the writer did not finish it).
    pub truncated: bool,
    /// True when the messages of an unfinished chunk were recovered (no CRC covers them yet).
    pub recovered_unfinished_chunk: bool,
}

/// A little-endian cursor over a slice that never reads past its end.
struct Cur<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cur<'a> {
    fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    fn left(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }
    fn take(&mut self, n: u64) -> Option<&'a [u8]> {
        let n = usize::try_from(n).ok().filter(|&n| n <= self.left())?;
        let s = self.buf.get(self.pos..self.pos + n)?;
        self.pos += n;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1)?.first().copied()
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()?;
        String::from_utf8(self.take(u64::from(n))?.to_vec()).ok()
    }
    fn map(&mut self) -> Option<BTreeMap<String, String>> {
        let n = self.u32()?;
        let mut inner = Cur::new(self.take(u64::from(n))?);
        let mut m = BTreeMap::new();
        while inner.left() > 0 {
            let k = inner.string()?;
            let v = inner.string()?;
            m.insert(k, v);
        }
        Some(m)
    }
}

/// Parses the records of a chunk's (or the file's) record stream into `out`. With `partial`,
/// an incomplete last record ends the stream quietly (an unfinished chunk); otherwise it is
/// `Err` with the offset of the bad record.
fn records(buf: &[u8], partial: bool, out: &mut Vec<Item>) -> Result<(), usize> {
    let mut c = Cur::new(buf);
    while c.left() > 0 {
        let start = c.pos;
        let (Some(opcode), Some(len)) = (c.u8(), c.u64()) else {
            return if partial { Ok(()) } else { Err(start) };
        };
        let Some(body) = c.take(len) else {
            return if partial { Ok(()) } else { Err(start) };
        };
        match parse_small(opcode, body) {
            Ok(Some(item)) => out.push(item),
            Ok(None) => {}
            Err(()) => return Err(start),
        }
    }
    Ok(())
}

/// Parses a schema, channel, message or metadata record (`Ok(None)`: a record exo does not need).
fn parse_small(opcode: u8, body: &[u8]) -> Result<Option<Item>, ()> {
    let mut c = Cur::new(body);
    let item = match opcode {
        op::CHANNEL => {
            let id = c.u16().ok_or(())?;
            let schema = c.u16().ok_or(())?;
            let topic = c.string().ok_or(())?;
            let encoding = c.string().ok_or(())?;
            let _meta = c.map().ok_or(())?;
            Some(Item::Channel { id, topic, schema, encoding })
        }
        op::MESSAGE => {
            let channel = c.u16().ok_or(())?;
            let _seq = c.u32().ok_or(())?;
            let log_time = c.u64().ok_or(())?;
            let _publish = c.u64().ok_or(())?;
            let data = c.take(c.left() as u64).ok_or(())?.to_vec();
            Some(Item::Message { channel, log_time, data })
        }
        op::METADATA => {
            let name = c.string().ok_or(())?;
            let entries = c.map().ok_or(())?;
            Some(Item::Metadata { name, entries })
        }
        op::SCHEMA => {
            let id = c.u16().ok_or(())?;
            let name = c.string().ok_or(())?;
            let encoding = c.string().ok_or(())?;
            let n = c.u32().ok_or(())?;
            let data = c.take(u64::from(n)).ok_or(())?.to_vec();
            Some(Item::Schema { id, name, encoding, data })
        }
        _ => None,
    };
    Ok(item)
}

/// Decompresses `data` (compression `compression`) to at most `limit` bytes; with `partial`, a
/// stream that ends early gives what it produced.
fn decompress(compression: &str, data: &[u8], limit: u64, partial: bool) -> Result<Vec<u8>, String> {
    match compression {
        "" => Ok(data
            .get(..usize::try_from(limit).unwrap_or(usize::MAX).min(data.len()))
            .unwrap_or(data)
            .to_vec()),
        "zstd" => {
            let dec = zstd::stream::read::Decoder::new(data).map_err(|e| e.to_string())?;
            let mut out = Vec::new();
            let r = dec.take(limit).read_to_end(&mut out);
            match r {
                Ok(_) => Ok(out),
                Err(_) if partial => Ok(out),
                Err(e) => Err(format!("its zstd data does not decompress ({e})")),
            }
        }
        other => Err(format!("its compression {other:?} is not supported (exo writes zstd)")),
    }
}

/// Parses the file in `buf`; errors start with "path: " and name what is corrupt.
pub fn parse(path: &str, buf: &[u8]) -> Result<Parsed, String> {
    if buf.get(..MAGIC.len()) != Some(MAGIC.as_slice()) {
        return Err(format!("path: {path} is not an MCAP file (it does not start with the MCAP magic)"));
    }
    // A file that ends with the magic was finished: running off its end is corruption.
    let finished = buf.len() >= 2 * MAGIC.len() && buf.ends_with(MAGIC);
    let corrupt = |what: String| format!("path: {path} is corrupt: {what}");
    let mut out = Parsed::default();
    let mut c = Cur { buf, pos: MAGIC.len() };
    let mut chunk_index = 0usize;
    loop {
        let start = c.pos;
        let (Some(opcode), Some(len)) = (c.u8(), c.u64()) else {
            if finished {
                return Err(corrupt(format!("its records end at byte {start} without a DataEnd record")));
            }
            out.truncated = true;
            return Ok(out);
        };
        let body = c.take(len);
        match opcode {
            op::CHUNK => {
                let unfinished = body.is_none();
                if unfinished && finished {
                    return Err(corrupt(format!(
                        "chunk {chunk_index} at byte {start} claims {len} bytes, more than the {} left in the file",
                        buf.len().saturating_sub(start + RECORD_PREFIX)
                    )));
                }
                let body = body.unwrap_or_else(|| buf.get(start + RECORD_PREFIX..).unwrap_or_default());
                let chunk = read_chunk(body, unfinished, &mut out.items)
                    .map_err(|e| corrupt(format!("chunk {chunk_index} at byte {start}: {e}")))?;
                chunk_index += 1;
                if unfinished {
                    out.truncated = true;
                    out.recovered_unfinished_chunk = chunk;
                    return Ok(out);
                }
            }
            _ if body.is_none() => {
                if finished {
                    return Err(corrupt(format!(
                        "the record at byte {start} (opcode {opcode:#04x}) claims {len} bytes, more than the {} left in the file",
                        buf.len().saturating_sub(start + RECORD_PREFIX)
                    )));
                }
                out.truncated = true;
                return Ok(out);
            }
            op::DATA_END => {
                let saved = body
                    .and_then(|b| Cur::new(b).u32())
                    .ok_or_else(|| corrupt(format!("the DataEnd record at byte {start} is too short")))?;
                let computed = crc32fast::hash(buf.get(..start).unwrap_or_default());
                if saved != 0 && saved != computed {
                    return Err(corrupt(format!(
                        "its data section CRC does not match (stored {saved:#010x}, computed {computed:#010x})"
                    )));
                }
                return Ok(out);
            }
            op::FOOTER => {
                return Err(corrupt(format!(
                    "a Footer record at byte {start} comes before any DataEnd record"
                )));
            }
            op::ATTACHMENT => {
                let body = body.unwrap_or_default();
                out.items.push(
                    read_attachment(body)
                        .map_err(|e| corrupt(format!("the attachment at byte {start}: {e}")))?,
                );
            }
            _ => {
                let body = body.unwrap_or_default();
                match parse_small(opcode, body) {
                    Ok(Some(item)) => out.items.push(item),
                    Ok(None) => {}
                    Err(()) => {
                        return Err(corrupt(format!(
                            "the record at byte {start} (opcode {opcode:#04x}) does not parse"
                        )))
                    }
                }
            }
        }
    }
}

/// Reads a chunk's records into `out`; `unfinished`: the chunk was being written when the file
/// ended (no sizes or CRC yet), its complete records are kept. Returns whether any record came
/// from an unfinished chunk.
fn read_chunk(body: &[u8], unfinished: bool, out: &mut Vec<Item>) -> Result<bool, String> {
    let mut c = Cur::new(body);
    let short = || "its header is cut short".to_string();
    let _start_time = c.u64().ok_or_else(short)?;
    let _end_time = c.u64().ok_or_else(short)?;
    let size = c.u64().ok_or_else(short)?;
    let crc = c.u32().ok_or_else(short)?;
    let compression = c.string().ok_or_else(short)?;
    let compressed_size = c.u64().ok_or_else(short)?;
    if unfinished {
        let data = body.get(c.pos..).unwrap_or_default();
        let raw = decompress(&compression, data, MAX_CHUNK_BYTES, true)?;
        let before = out.len();
        // An unfinished chunk has no CRC yet; a record that does not parse ends it.
        let _ = records(&raw, true, out);
        return Ok(out.len() > before);
    }
    if size > MAX_CHUNK_BYTES {
        return Err(format!("it claims {size} bytes uncompressed, more than the {MAX_CHUNK_BYTES} accepted"));
    }
    let data = c.take(compressed_size).ok_or_else(|| {
        format!("it claims {compressed_size} compressed bytes, more than the {} in the record", c.left())
    })?;
    let raw = decompress(&compression, data, size, false)?;
    if raw.len() as u64 != size {
        return Err(format!("it decompresses to {} bytes, not the {size} its header gives", raw.len()));
    }
    if crc != 0 && crc32fast::hash(&raw) != crc {
        return Err("its CRC does not match its content".into());
    }
    records(&raw, false, out)
        .map_err(|at| format!("its record at byte {at} of the content does not parse"))?;
    Ok(false)
}

/// Reads an attachment record, checking its CRC.
fn read_attachment(body: &[u8]) -> Result<Item, String> {
    let mut c = Cur::new(body);
    let bad = || "it does not parse".to_string();
    let _log = c.u64().ok_or_else(bad)?;
    let _create = c.u64().ok_or_else(bad)?;
    let name = c.string().ok_or_else(bad)?;
    let media_type = c.string().ok_or_else(bad)?;
    let n = c.u64().ok_or_else(bad)?;
    let data = c.take(n).ok_or_else(bad)?.to_vec();
    let covered = c.pos;
    let crc = c.u32().ok_or_else(bad)?;
    if crc != 0 && crc32fast::hash(body.get(..covered).unwrap_or_default()) != crc {
        return Err("its CRC does not match its content".into());
    }
    Ok(Item::Attachment { name, media_type, data })
}
