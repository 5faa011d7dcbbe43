//! Streaming, validating MCAP reader: one linear pass with bounded memory.
//!
//! Customer files are untrusted, so every chunk CRC, the data-section CRC and the summary CRC are
//! checked (the mcap crate 0.26 checks none by default: design notes section 2), and record
//! lengths are limited to the file size (or [`RECORD_LIMIT_FLOOR`] for decompressed chunks). Chunks are validated before any of their messages are
//! handed out, so a flipped bit never reaches the caller as data.
//!
//! Recovery: a file that ends early (a logger that died without writing the summary, or a copy
//! cut short) is read up to its last complete chunk and reported through
//! [`ReadStats::truncated`]; the caller turns that into a warning.

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use mcap::McapError;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::McapIoError;

/// One item of an MCAP file, as handed to the caller.
pub enum Item<'a> {
    /// A message on a channel.
    Message(Msg<'a>),
    /// A metadata record.
    Metadata {
        /// Record name.
        name: &'a str,
        /// Key/value pairs.
        map: &'a std::collections::BTreeMap<String, String>,
    },
}

/// A message with its channel's description.
pub struct Msg<'a> {
    /// Channel id (stable within one file: callers may cache per-channel decisions by it).
    pub channel_id: u16,
    /// Channel topic.
    pub topic: &'a str,
    /// Schema name (empty for schemaless channels).
    pub schema: &'a str,
    /// Schema encoding (`ros2msg`, `protobuf`, `jsonschema`, ...).
    pub schema_encoding: &'a str,
    /// Message encoding (`cdr`, `protobuf`, `json`, ...).
    pub encoding: &'a str,
    /// Log time, ns since the epoch.
    pub log_time: u64,
    /// Payload.
    pub data: &'a [u8],
}

/// What a read pass saw.
#[derive(Clone, Debug, Default)]
pub struct ReadStats {
    /// Messages handed out.
    pub messages: u64,
    /// Bytes read.
    pub bytes: u64,
    /// Set when the file ended early; says where.
    pub truncated: Option<String>,
}

/// Records (and decompressed chunks) may not exceed the file size or this floor, whichever is
/// larger: enough for any common chunk size, and a bound on what a tiny hostile file can allocate.
pub const RECORD_LIMIT_FLOOR: usize = 128 << 20;

struct ChannelInfo {
    topic: String,
    schema_id: u16,
    encoding: String,
}

/// Reads `path` linearly and calls `f` for every message and metadata record, in file order.
///
/// `f` may stop the pass by returning `Err`; that error is returned as `Ok(Err(..))`-free: it is
/// passed through as the outer `Err` of type `E` via [`ReadError::Callback`].
pub fn for_each<E>(path: &Path, mut f: impl FnMut(Item<'_>) -> Result<(), E>) -> Result<ReadStats, ReadError<E>> {
    let io_err = |source| ReadError::Mcap(McapIoError::Io { path: path.to_path_buf(), source });
    let mut file = File::open(path).map_err(io_err)?;
    let file_len = file.metadata().map_err(io_err)?.len() as usize;
    let mut magic = [0u8; 8];
    let n = read_full(&mut file, &mut magic).map_err(io_err)?;
    if n < 8 || magic != mcap::MAGIC {
        return Err(ReadError::Mcap(McapIoError::NotMcap { path: path.to_path_buf() }));
    }
    drop(file);
    let mut file = File::open(path).map_err(io_err)?;
    let opts = LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_record_length_limit(file_len.max(RECORD_LIMIT_FLOOR));
    let mut reader = LinearReader::new_with_options(opts);
    let mut schemas: HashMap<u16, (String, String)> = HashMap::new();
    let mut channels: HashMap<u16, ChannelInfo> = HashMap::new();
    let mut stats = ReadStats::default();
    let mut last_time: Option<u64> = None;
    let empty = (String::new(), String::new());
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            Err(McapError::UnexpectedEof) if stats.bytes > 8 => {
                stats.truncated = Some(format!(
                    "file ends inside a record after {} bytes (no summary: did the logger die?); \
                     read {} messages up to the last complete chunk{}",
                    stats.bytes,
                    stats.messages,
                    last_time.map(|t| format!(", last log time {:.3} s", t as f64 * 1e-9)).unwrap_or_default()
                ));
                return Ok(stats);
            }
            Err(e) => return Err(corrupt(path, &stats, last_time, e)),
        };
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need);
                let n = read_full(&mut file, buf).map_err(io_err)?;
                stats.bytes += n as u64;
                reader.notify_read(n);
            }
            LinearReadEvent::Record { data, opcode } => {
                // Attachments are never used, and mcap 0.26's `parse_record` panics on an attachment
                // record too short for its CRC (found by the `mcap_bytes` fuzz target): skip them unparsed.
                if opcode == mcap::records::op::ATTACHMENT {
                    continue;
                }
                let record = mcap::parse_record(opcode, data).map_err(|e| corrupt(path, &stats, last_time, e))?;
                match record {
                    Record::Schema { header, .. } => {
                        schemas.insert(header.id, (header.name, header.encoding));
                    }
                    Record::Channel(c) => {
                        channels.insert(c.id, ChannelInfo { topic: c.topic, schema_id: c.schema_id, encoding: c.message_encoding });
                    }
                    Record::Message { header, data } => {
                        let Some(ch) = channels.get(&header.channel_id) else {
                            return Err(corrupt(path, &stats, last_time, McapError::UnknownChannel(header.sequence, header.channel_id)));
                        };
                        let (schema, schema_encoding) = schemas.get(&ch.schema_id).unwrap_or(&empty);
                        stats.messages += 1;
                        last_time = Some(header.log_time);
                        f(Item::Message(Msg {
                            channel_id: header.channel_id,
                            topic: &ch.topic,
                            schema,
                            schema_encoding,
                            encoding: &ch.encoding,
                            log_time: header.log_time,
                            data: &data,
                        }))
                        .map_err(ReadError::Callback)?;
                    }
                    Record::Metadata(m) => {
                        f(Item::Metadata { name: &m.name, map: &m.metadata }).map_err(ReadError::Callback)?;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(stats)
}

fn read_full(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn corrupt<E>(path: &Path, stats: &ReadStats, last_time_ns: Option<u64>, e: McapError) -> ReadError<E> {
    ReadError::Mcap(McapIoError::Corrupt { path: path.to_path_buf(), offset: stats.bytes, last_time_ns, detail: e.to_string() })
}

/// An error of a read pass: the file's, or the callback's.
#[derive(Debug)]
pub enum ReadError<E> {
    /// The MCAP file could not be read.
    Mcap(McapIoError),
    /// The callback stopped the pass.
    Callback(E),
}

/// The key/value pairs of the last metadata record named `name`, or `None` when the file has none.
///
/// A file with a summary section is answered from its metadata index (a few small reads of a
/// memory map); a file without one (a logger that died) is read linearly, metadata records only.
/// Used before the real pass, e.g. to learn every input's identity before anything is written.
pub fn metadata_named(path: &Path, name: &str) -> Result<Option<std::collections::BTreeMap<String, String>>, McapIoError> {
    let io_err = |source| McapIoError::Io { path: path.to_path_buf(), source };
    let file = File::open(path).map_err(io_err)?;
    // SAFETY: the map is only read; a file truncated by another process meanwhile could fault, as
    // with any memory-mapped reader; inputs are not written while a run reads them.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(io_err)?;
    if map.len() < 8 || &map[..8] != mcap::MAGIC {
        return Err(McapIoError::NotMcap { path: path.to_path_buf() });
    }
    // A summary without any metadata index may come from a writer that does not index metadata:
    // then only a linear pass can tell.
    if let Ok(Some(summary)) = mcap::read::Summary::read(&map)
        && !summary.metadata_indexes.is_empty()
    {
        let mut found = None;
        let mut indexes: Vec<_> = summary.metadata_indexes.iter().filter(|m| m.name == name).collect();
        indexes.sort_by_key(|m| m.offset);
        if let Some(last) = indexes.last() {
            match mcap::read::metadata(&map, last) {
                Ok(m) => found = Some(m.metadata),
                Err(_) => return linear_metadata(path, name),
            }
        }
        return Ok(found);
    }
    linear_metadata(path, name)
}

fn linear_metadata(path: &Path, name: &str) -> Result<Option<std::collections::BTreeMap<String, String>>, McapIoError> {
    let mut found = None;
    let res = for_each(path, |item| -> Result<(), ()> {
        if let Item::Metadata { name: n, map } = item
            && n == name
        {
            found = Some(map.clone());
        }
        Ok(())
    });
    match res {
        Ok(_) => Ok(found),
        Err(ReadError::Mcap(e)) => Err(e),
        Err(ReadError::Callback(())) => Ok(found),
    }
}
