//! Line parsers for text CAN exports (used by `opcycle convert`): `candump -L` logs and the CSV export of the
//! CSS Electronics CANedge tools. Pure: they take text and return [`CanFrame`]s; reading files is the caller's.
//!
//! Timestamps are parsed exactly (decimal digits, no float rounding; digits beyond nanoseconds are truncated).
//! Ordering is not checked: non-monotonic timestamps come out as they are written.

use super::error::{CanTextError, snippet};
use crate::oc::CanFrame;

/// The header line of the CSS Electronics CSV export.
pub const CSS_CSV_HEADER: &str = "timestamp_s,can_id,dlc,data_hex";

/// Linux SocketCAN error-frame flag in a candump id (`CAN_ERR_FLAG`).
const CAN_ERR_FLAG: u32 = 0x2000_0000;

/// Parses one line of a `candump -L` (can-utils log format) file, e.g.
/// `(1436509052.249713) can0 18FEF100#FFFFA00000FFFFFF`.
///
/// - `line_no` is the 1-based line number used in errors.
/// - 3 hex digits = 11-bit id, 8 hex digits = 29-bit id; the payload is 0..=8 bytes of hex, optionally with `.`
///   between bytes. The timestamp is Unix seconds, giving `t_ns` since the epoch.
/// - `Ok(None)`: blank line, `#` comment, remote frame (`123#R`, `123#R8`), or SocketCAN error frame (id with
///   `CAN_ERR_FLAG` 0x20000000 set).
/// - CAN FD frames (`id##<flags><data>`) are rejected with [`CanTextError::CanFdUnsupported`].
/// - One trailing direction token `T` or `R` (written by newer can-utils) is accepted and ignored.
pub fn parse_candump_line(line: &str, line_no: usize) -> Result<Option<CanFrame>, CanTextError> {
    let t = line.trim();
    if t.is_empty() || t.starts_with('#') {
        return Ok(None);
    }
    let bad = |what: &'static str| CanTextError::BadLine { line: line_no, what, text: snippet(t) };
    let mut tokens = t.split_whitespace();
    let (Some(ts), Some(_iface), Some(frame)) = (tokens.next(), tokens.next(), tokens.next()) else {
        return Err(bad("expected `(seconds) interface id#data`"));
    };
    match (tokens.next(), tokens.next()) {
        (None, _) | (Some("T" | "R"), None) => {}
        _ => return Err(bad("unexpected text after the frame")),
    }
    let ts_inner = ts.strip_prefix('(').and_then(|s| s.strip_suffix(')')).ok_or_else(|| bad("timestamp must be in parentheses"))?;
    let t_ns = parse_seconds_ns(ts_inner).ok_or_else(|| CanTextError::BadTimestamp { line: line_no, text: ts_inner.to_string() })?;
    let (id_text, payload) = frame.split_once('#').ok_or_else(|| bad("frame has no `#` between id and data"))?;
    if payload.starts_with('#') {
        return Err(CanTextError::CanFdUnsupported { line: line_no });
    }
    let bad_id = || CanTextError::BadId { line: line_no, text: id_text.to_string() };
    let raw_id = parse_hex_u32(id_text).ok_or_else(bad_id)?;
    let extended = match id_text.len() {
        3 if raw_id <= 0x7FF => false,
        8 if raw_id & CAN_ERR_FLAG != 0 => return Ok(None),
        8 if raw_id <= 0x1FFF_FFFF => true,
        _ => return Err(bad_id()),
    };
    if payload.starts_with(['R', 'r']) {
        return Ok(None);
    }
    let hex: String = payload.chars().filter(|&c| c != '.').collect();
    let (data, len) = parse_hex_payload(&hex).ok_or_else(|| CanTextError::BadHex { line: line_no, text: payload.to_string() })?;
    Ok(Some(CanFrame { t_ns, id: raw_id, extended, len, data }))
}

/// Parses one line of the CSS Electronics CSV export (`timestamp_s,can_id,dlc,data_hex`), e.g.
/// `1.084600,0CF00400,8,F0FF7D0000FFFFFF`.
///
/// - `timestamp_s` is seconds since the start of the log; `t0_ns` (the log start, ns since the Unix epoch, or 0
///   when unknown) is added to give `t_ns`.
/// - `can_id` is hex without prefix or flag bits: 1..=3 digits = 11-bit id (as the files write them, e.g. `065`),
///   4..=8 digits = 29-bit id.
/// - `dlc` is decimal 0..=8 and must equal the number of bytes in `data_hex`.
/// - `Ok(None)` for blank lines, `#` comments and the header line.
pub fn parse_css_csv_line(line: &str, line_no: usize, t0_ns: u64) -> Result<Option<CanFrame>, CanTextError> {
    let t = line.trim();
    if t.is_empty() || t.starts_with('#') || t == CSS_CSV_HEADER {
        return Ok(None);
    }
    let bad = |what: &'static str| CanTextError::BadLine { line: line_no, what, text: snippet(t) };
    let fields: Vec<&str> = t.split(',').map(str::trim).collect();
    let [ts, id_text, dlc_text, hex] = fields.as_slice() else {
        return Err(bad("expected 4 comma-separated fields timestamp_s,can_id,dlc,data_hex"));
    };
    let bad_ts = || CanTextError::BadTimestamp { line: line_no, text: ts.to_string() };
    let t_ns = parse_seconds_ns(ts).and_then(|d| d.checked_add(t0_ns)).ok_or_else(bad_ts)?;
    let bad_id = || CanTextError::BadId { line: line_no, text: id_text.to_string() };
    let raw_id = parse_hex_u32(id_text).ok_or_else(bad_id)?;
    let extended = match id_text.len() {
        1..=3 if raw_id <= 0x7FF => false,
        4..=8 if raw_id <= 0x1FFF_FFFF => true,
        _ => return Err(bad_id()),
    };
    let dlc: u8 = dlc_text.parse().ok().filter(|d| *d <= 8).ok_or_else(|| bad("dlc is not a number 0..=8"))?;
    let (data, len) = parse_hex_payload(hex).ok_or_else(|| CanTextError::BadHex { line: line_no, text: hex.to_string() })?;
    if len != dlc {
        return Err(CanTextError::DlcMismatch { line: line_no, dlc, bytes: usize::from(len) });
    }
    Ok(Some(CanFrame { t_ns, id: raw_id, extended, len, data }))
}

/// All frames of a `candump -L` text, skipping what [`parse_candump_line`] skips; lines are numbered from 1.
pub fn candump_frames(text: &str) -> impl Iterator<Item = Result<CanFrame, CanTextError>> + '_ {
    text.lines().enumerate().filter_map(|(i, l)| parse_candump_line(l, i + 1).transpose())
}

/// All frames of a CSS CSV export, skipping what [`parse_css_csv_line`] skips; lines are numbered from 1.
pub fn css_csv_frames(text: &str, t0_ns: u64) -> impl Iterator<Item = Result<CanFrame, CanTextError>> + '_ {
    text.lines().enumerate().filter_map(move |(i, l)| parse_css_csv_line(l, i + 1, t0_ns).transpose())
}

/// Hex digits (no prefix, no sign) to u32.
fn parse_hex_u32(s: &str) -> Option<u32> {
    if s.is_empty() || s.len() > 8 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u32::from_str_radix(s, 16).ok()
}

/// An even number of hex digits (0..=16) to a zero-padded 8-byte payload and its length.
fn parse_hex_payload(s: &str) -> Option<([u8; 8], u8)> {
    let bytes = s.as_bytes();
    if !bytes.len().is_multiple_of(2) || bytes.len() > 16 {
        return None;
    }
    let mut data = [0u8; 8];
    for (slot, pair) in data.iter_mut().zip(bytes.chunks_exact(2)) {
        let hi = char::from(*pair.first()?).to_digit(16)?;
        let lo = char::from(*pair.get(1)?).to_digit(16)?;
        *slot = u8::try_from(hi * 16 + lo).ok()?;
    }
    Some((data, u8::try_from(bytes.len() / 2).ok()?))
}

/// Non-negative decimal seconds (`123`, `123.456789`, or exponent notation) to nanoseconds.
///
/// Plain decimals are converted exactly, truncating digits beyond 1 ns; exponent notation goes through f64.
/// `None` for negative, non-finite, malformed or out-of-range (beyond u64 nanoseconds) input.
pub fn parse_seconds_ns(s: &str) -> Option<u64> {
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    let digits = |x: &str| x.bytes().all(|b| b.is_ascii_digit());
    if !(int.is_empty() && frac.is_empty()) && digits(int) && digits(frac) {
        let secs: u64 = if int.is_empty() { 0 } else { int.parse().ok()? };
        let mut frac_ns: u64 = 0;
        for i in 0..9 {
            let d = frac.as_bytes().get(i).map_or(0, |b| u64::from(b - b'0'));
            frac_ns = frac_ns * 10 + d;
        }
        return secs.checked_mul(1_000_000_000)?.checked_add(frac_ns);
    }
    if !s.contains(['e', 'E']) {
        return None;
    }
    let v: f64 = s.parse().ok()?;
    let ns = (v * 1e9).round();
    // 1.8e19 is just below u64::MAX (1.8446744e19), so the cast cannot saturate.
    (v.is_finite() && v >= 0.0 && ns < 1.8e19).then_some(ns as u64)
}

#[cfg(test)]
#[path = "cantext_tests.rs"]
mod tests;
