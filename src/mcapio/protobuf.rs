//! Protobuf `foxglove.LocationFix`: a hand-written wire-format codec and its schema.
//!
//! Only the fields opcycle uses are modelled: latitude (1), longitude (2), altitude (3),
//! position_covariance (4, packed), timestamp (6, `google.protobuf.Timestamp`), frame_id (7).
//! The schema written is a `FileDescriptorSet` holding that subset plus `google.protobuf.Timestamp`,
//! wire-compatible with Foxglove's full schema.

use crate::oc::GnssFix;

/// Schema name of the Foxglove location fix.
pub const LOCATION_FIX: &str = "foxglove.LocationFix";

/// Why a protobuf payload could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtobufError {
    /// The payload ended inside a field.
    #[error("protobuf payload truncated at byte {0}")]
    Truncated(usize),
    /// A varint was longer than 10 bytes.
    #[error("protobuf varint too long at byte {0}")]
    BadVarint(usize),
    /// A wire type this decoder does not know (groups are not supported).
    #[error("protobuf wire type {wire_type} of field {field} is not supported")]
    WireType {
        /// Field number.
        field: u64,
        /// Wire type.
        wire_type: u64,
    },
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(b);
            break;
        }
        out.push(b | 0x80);
    }
}

fn put_key(out: &mut Vec<u8>, field: u64, wire: u64) {
    put_varint(out, (field << 3) | wire);
}

fn put_bytes(out: &mut Vec<u8>, field: u64, b: &[u8]) {
    put_key(out, field, 2);
    put_varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

fn put_double(out: &mut Vec<u8>, field: u64, v: f64) {
    put_key(out, field, 1);
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_uint(out: &mut Vec<u8>, field: u64, v: u64) {
    put_key(out, field, 0);
    put_varint(out, v);
}

/// Encodes a `foxglove.LocationFix`.
pub fn encode_location_fix(fix: &GnssFix, frame_id: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(96);
    put_double(&mut out, 1, fix.lat_deg);
    put_double(&mut out, 2, fix.lon_deg);
    put_double(&mut out, 3, fix.alt_m);
    if fix.horiz_std_m.is_finite() {
        let var = fix.horiz_std_m * fix.horiz_std_m;
        let mut packed = Vec::with_capacity(72);
        for i in 0..9 {
            let v = match i {
                0 | 4 => var,
                8 => 4.0 * var,
                _ => 0.0,
            };
            packed.extend_from_slice(&f64::to_le_bytes(v));
        }
        put_bytes(&mut out, 4, &packed);
        put_uint(&mut out, 5, 2);
    }
    let mut ts = Vec::new();
    put_uint(&mut ts, 1, fix.t_ns / 1_000_000_000);
    put_uint(&mut ts, 2, fix.t_ns % 1_000_000_000);
    put_bytes(&mut out, 6, &ts);
    put_bytes(&mut out, 7, frame_id.as_bytes());
    out
}

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn varint(&mut self) -> Result<u64, ProtobufError> {
        let mut v = 0u64;
        for i in 0..10 {
            let byte = *self.b.get(self.pos).ok_or(ProtobufError::Truncated(self.pos))?;
            self.pos += 1;
            v |= u64::from(byte & 0x7f) << (7 * i);
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(ProtobufError::BadVarint(self.pos))
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], ProtobufError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len()).ok_or(ProtobufError::Truncated(self.pos))?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn f64(&mut self) -> Result<f64, ProtobufError> {
        let s = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(f64::from_le_bytes(a))
    }
}

/// Decodes a `foxglove.LocationFix`; unknown fields are skipped. `valid` is true when latitude
/// and longitude are finite and in range (the schema has no fix status).
pub fn decode_location_fix(buf: &[u8]) -> Result<GnssFix, ProtobufError> {
    let mut c = Cursor { b: buf, pos: 0 };
    let mut fix = GnssFix { t_ns: 0, lat_deg: f64::NAN, lon_deg: f64::NAN, alt_m: f64::NAN, valid: false, horiz_std_m: f64::NAN };
    while c.pos < buf.len() {
        let key = c.varint()?;
        let (field, wire) = (key >> 3, key & 7);
        match (field, wire) {
            (1, 1) => fix.lat_deg = c.f64()?,
            (2, 1) => fix.lon_deg = c.f64()?,
            (3, 1) => fix.alt_m = c.f64()?,
            (4, 2) => {
                let n = c.varint()? as usize;
                let body = c.take(n)?;
                if body.len() >= 40 {
                    let v0 = f64::from_le_bytes(body[0..8].try_into().unwrap_or([0; 8]));
                    let v4 = f64::from_le_bytes(body[32..40].try_into().unwrap_or([0; 8]));
                    if v0 >= 0.0 && v4 >= 0.0 {
                        fix.horiz_std_m = (0.5 * (v0 + v4)).sqrt();
                    }
                }
            }
            (6, 2) => {
                let n = c.varint()? as usize;
                let body = c.take(n)?;
                let mut t = Cursor { b: body, pos: 0 };
                let (mut s, mut ns) = (0u64, 0u64);
                while t.pos < body.len() {
                    let k = t.varint()?;
                    match (k >> 3, k & 7) {
                        (1, 0) => s = t.varint()?,
                        (2, 0) => ns = t.varint()?,
                        (f, w) => skip(&mut t, f, w)?,
                    }
                }
                fix.t_ns = s.saturating_mul(1_000_000_000).saturating_add(ns);
            }
            (f, w) => skip(&mut c, f, w)?,
        }
    }
    fix.valid = fix.lat_deg.is_finite() && fix.lon_deg.is_finite() && fix.lat_deg.abs() <= 90.0 && fix.lon_deg.abs() <= 180.0;
    Ok(fix)
}

fn skip(c: &mut Cursor<'_>, field: u64, wire: u64) -> Result<(), ProtobufError> {
    match wire {
        0 => {
            c.varint()?;
        }
        1 => {
            c.take(8)?;
        }
        2 => {
            let n = c.varint()? as usize;
            c.take(n)?;
        }
        5 => {
            c.take(4)?;
        }
        _ => return Err(ProtobufError::WireType { field, wire_type: wire }),
    }
    Ok(())
}

fn field_desc(name: &str, number: u64, repeated: bool, ty: u64, type_name: Option<&str>) -> Vec<u8> {
    let mut f = Vec::new();
    put_bytes(&mut f, 1, name.as_bytes());
    put_uint(&mut f, 3, number);
    put_uint(&mut f, 4, if repeated { 3 } else { 1 });
    put_uint(&mut f, 5, ty);
    if let Some(t) = type_name {
        put_bytes(&mut f, 6, t.as_bytes());
    }
    f
}

fn message_desc(name: &str, fields: &[Vec<u8>]) -> Vec<u8> {
    let mut m = Vec::new();
    put_bytes(&mut m, 1, name.as_bytes());
    for f in fields {
        put_bytes(&mut m, 2, f);
    }
    m
}

fn file_desc(name: &str, package: &str, deps: &[&str], msg: &[u8]) -> Vec<u8> {
    let mut f = Vec::new();
    put_bytes(&mut f, 1, name.as_bytes());
    put_bytes(&mut f, 2, package.as_bytes());
    for d in deps {
        put_bytes(&mut f, 3, d.as_bytes());
    }
    put_bytes(&mut f, 4, msg);
    put_bytes(&mut f, 12, b"proto3");
    f
}

/// The serialized `FileDescriptorSet` for [`LOCATION_FIX`] (MCAP schema encoding `protobuf`).
pub fn location_fix_descriptor_set() -> Vec<u8> {
    const DOUBLE: u64 = 1;
    const UINT64: u64 = 4;
    const STRING: u64 = 9;
    const MESSAGE: u64 = 11;
    const UINT32: u64 = 13;
    const INT32: u64 = 5;
    let ts = message_desc("Timestamp", &[field_desc("seconds", 1, false, UINT64, None), field_desc("nanos", 2, false, INT32, None)]);
    let ts_file = file_desc("google/protobuf/timestamp.proto", "google.protobuf", &[], &ts);
    let fix = message_desc(
        "LocationFix",
        &[
            field_desc("latitude", 1, false, DOUBLE, None),
            field_desc("longitude", 2, false, DOUBLE, None),
            field_desc("altitude", 3, false, DOUBLE, None),
            field_desc("position_covariance", 4, true, DOUBLE, None),
            field_desc("position_covariance_type", 5, false, UINT32, None),
            field_desc("timestamp", 6, false, MESSAGE, Some(".google.protobuf.Timestamp")),
            field_desc("frame_id", 7, false, STRING, None),
        ],
    );
    let fix_file = file_desc("foxglove/LocationFix.proto", "foxglove", &["google/protobuf/timestamp.proto"], &fix);
    let mut set = Vec::new();
    put_bytes(&mut set, 1, &ts_file);
    put_bytes(&mut set, 1, &fix_file);
    set
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_fix_round_trip_and_truncation() {
        let fix = GnssFix { t_ns: 1_650_000_000_500_000_000, lat_deg: 57.7, lon_deg: 11.97, alt_m: 40.0, valid: true, horiz_std_m: 2.5 };
        let b = encode_location_fix(&fix, "gnss");
        let d = decode_location_fix(&b).unwrap();
        assert_eq!(d.t_ns, fix.t_ns);
        assert_eq!((d.lat_deg, d.lon_deg, d.alt_m), (57.7, 11.97, 40.0));
        assert!((d.horiz_std_m - 2.5).abs() < 1e-12 && d.valid);
        for n in 1..b.len() {
            // Truncation either errors or (at a field boundary) loses fields; never panics.
            let _ = decode_location_fix(&b[..n]);
        }
        assert!(!location_fix_descriptor_set().is_empty());
    }
}
