//! Atomic MCAP writer: writes to a temporary file beside the destination and renames it into
//! place only after `finish()` succeeded, so a crash never leaves a half-written output.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;

use super::{McapIoError, protobuf, ros2};

/// An MCAP output in progress.
pub struct OutMcap {
    dest: PathBuf,
    tmp: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    schemas: HashMap<String, u16>,
    seq: u32,
    committed: bool,
}

/// Compression and chunking choice for an output.
#[derive(Clone, Copy, Debug)]
pub struct OutOptions {
    /// zstd-compress chunks.
    pub zstd: bool,
    /// Write message index records (16 bytes per message outside compression).
    pub message_indexes: bool,
    /// zstd level (the mcap crate's default is 3; 19 packs raw CAN logs about a quarter smaller).
    pub zstd_level: u32,
}

impl Default for OutOptions {
    fn default() -> Self {
        OutOptions { zstd: true, message_indexes: true, zstd_level: 3 }
    }
}

impl OutMcap {
    /// Starts writing `dest` (its folder is created).
    pub fn create(dest: &Path, opts: OutOptions) -> Result<OutMcap, McapIoError> {
        let werr = |detail: String| McapIoError::Write { path: dest.to_path_buf(), detail };
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent).map_err(|e| werr(e.to_string()))?;
        }
        let tmp = crate::io::atomic::temp_path(dest);
        let file = match File::create(&tmp) {
            Ok(f) => f,
            Err(e) => {
                crate::io::atomic::discard_temp(&tmp);
                return Err(werr(e.to_string()));
            }
        };
        let writer = mcap::WriteOptions::new()
            .compression(if opts.zstd { Some(mcap::Compression::Zstd) } else { None })
            .compression_threads(0)
            .compression_level(opts.zstd_level)
            .emit_message_indexes(opts.message_indexes)
            .profile("ros2")
            .library(concat!("opcycle/", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| {
                crate::io::atomic::discard_temp(&tmp);
                werr(e.to_string())
            })?;
        Ok(OutMcap { dest: dest.to_path_buf(), tmp, writer: Some(writer), schemas: HashMap::new(), seq: 0, committed: false })
    }

    fn err(&self, e: impl std::fmt::Display) -> McapIoError {
        McapIoError::Write { path: self.dest.clone(), detail: e.to_string() }
    }

    fn w(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, McapIoError> {
        let dest = self.dest.clone();
        self.writer.as_mut().ok_or(McapIoError::Write { path: dest, detail: "writer already finished".into() })
    }

    fn schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> Result<u16, McapIoError> {
        if let Some(&id) = self.schemas.get(name) {
            return Ok(id);
        }
        let id = self.w()?.add_schema(name, encoding, data).map_err(|e| self.err(e))?;
        self.schemas.insert(name.to_string(), id);
        Ok(id)
    }

    /// Adds a ROS 2 (CDR) channel for one of the schemas in [`ros2`].
    pub fn ros2_channel(&mut self, topic: &str, schema: &str) -> Result<u16, McapIoError> {
        let text = ros2::schema_text(schema).ok_or_else(|| self.err(format!("unknown ROS 2 schema {schema}")))?;
        let sid = self.schema(schema, "ros2msg", text.as_bytes())?;
        self.w()?.add_channel(sid, topic, "cdr", &BTreeMap::new()).map_err(|e| self.err(e))
    }

    /// Adds a protobuf `foxglove.LocationFix` channel.
    pub fn location_fix_channel(&mut self, topic: &str) -> Result<u16, McapIoError> {
        let sid = self.schema(protobuf::LOCATION_FIX, "protobuf", &protobuf::location_fix_descriptor_set())?;
        self.w()?.add_channel(sid, topic, "protobuf", &BTreeMap::new()).map_err(|e| self.err(e))
    }

    /// Adds a JSON channel whose schema is the given JSON Schema text.
    pub fn json_channel(&mut self, topic: &str, schema_name: &str, json_schema: &str) -> Result<u16, McapIoError> {
        let sid = self.schema(schema_name, "jsonschema", json_schema.as_bytes())?;
        self.w()?.add_channel(sid, topic, "json", &BTreeMap::new()).map_err(|e| self.err(e))
    }

    /// Writes one message (log time = publish time = `t_ns`).
    pub fn write(&mut self, channel: u16, t_ns: u64, data: &[u8]) -> Result<(), McapIoError> {
        self.seq = self.seq.wrapping_add(1);
        let header = MessageHeader { channel_id: channel, sequence: self.seq, log_time: t_ns, publish_time: t_ns };
        self.w()?.write_to_known_channel(&header, data).map_err(|e| self.err(e))
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, map: BTreeMap<String, String>) -> Result<(), McapIoError> {
        let m = mcap::records::Metadata { name: name.to_string(), metadata: map };
        self.w()?.write_metadata(&m).map_err(|e| self.err(e))
    }

    /// Finishes the file (summary, CRCs), flushes it and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf, McapIoError> {
        let mut w = self.writer.take().ok_or_else(|| self.err("writer already finished"))?;
        w.finish().map_err(|e| self.err(e))?;
        let buf = w.into_inner();
        let file = buf.into_inner().map_err(|e| self.err(e.error()))?;
        file.sync_all().map_err(|e| self.err(e))?;
        drop(file);
        crate::io::atomic::commit_temp(&self.tmp, &self.dest).map_err(|e| self.err(e))?;
        self.committed = true;
        Ok(self.dest.clone())
    }
}

impl Drop for OutMcap {
    fn drop(&mut self) {
        if !self.committed {
            // Abandoned or failed: never leave the temporary file behind. The writer's own Drop
            // may try to finish into the temp file; it is removed right after.
            drop(self.writer.take());
            crate::io::atomic::discard_temp(&self.tmp);
        }
    }
}
