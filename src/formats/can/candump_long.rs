//! candump's default ("long") output format, as printed on the console with a `-t` option:
//!
//! ```text
//! (1436509052.249713)  can0  18FEDF00   [8]  8A A0 28 FF FF FF FF FF     -ta (absolute, Unix seconds)
//! (2015-07-10 06:17:32.249713)  can0  123   [2]  11 22                  -tA (absolute, date and time)
//! (000.005001)  can0  18FEDF00   [8]  8A A0 28 FF FF FF FF FF            -td (delta to the previous line)
//! (012.345678)  can0  18FEDF00   [8]  8A A0 28 FF FF FF FF FF            -tz (since the first line)
//! ```
//!
//! (layout of can-utils `lib.c` `sprint_long_canframe` and `candump.c`). Pure: text in, [`CanFrame`]s out.
//!
//! Accepted around the frame: `TX`/`RX` and the `-`/`B`/`E` flag columns of `candump -x`, the ASCII column of
//! `candump -a` (`'..."3DUfw.'`), the `ERRORFRAME` marker and the indented detail lines of `candump -e`.
//! Skipped (`Ok(None)`), but still counted for `-td` time: remote frames (`remote request`) and error frames
//! (id with `CAN_ERR_FLAG`). Rejected with an error naming the line: CAN FD frames (two-digit length `[08]`,
//! `[64]`), a length that differs from the number of data bytes, bad hex, and anything else.
//!
//! Not accepted: candump output without `-t`, which carries no time at all (nothing could anchor it); the binary
//! (`-b`), swapped (`-S`) and colour (`-c`) views.
//!
//! `-tA` prints the logger's *local* time without a zone; it is read as UTC (record with `TZ=UTC candump -tA`,
//! or prefer `-ta`/`-L`). Relative stamps (`-td`, `-tz`) are anchored at a start time given by the caller
//! (`opcycle convert --start`); the first line's stamp of both is 0 as candump prints it.

use super::error::{CanTextError, snippet};
use crate::oc::CanFrame;

/// Linux SocketCAN error-frame flag in a candump id (`CAN_ERR_FLAG`).
const CAN_ERR_FLAG: u32 = 0x2000_0000;

/// Which `-t` option candump ran with, i.e. how to read the `(...)` stamp.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CandumpTimestamps {
    /// `-ta`: Unix seconds, `(1436509052.249713)`.
    Absolute,
    /// `-tA`: date and time, `(2015-07-10 06:17:32.249713)`, read as UTC.
    AbsoluteDate,
    /// `-td`: seconds since the previous printed frame (0 for the first).
    Delta,
    /// `-tz`: seconds since the first printed frame.
    Zero,
}

impl CandumpTimestamps {
    /// True for the relative forms (`-td`, `-tz`) that need a start time.
    pub fn is_relative(self) -> bool {
        matches!(self, CandumpTimestamps::Delta | CandumpTimestamps::Zero)
    }

    /// The candump option, for messages (`-ta`, `-tA`, `-td`, `-tz`).
    pub fn option(self) -> &'static str {
        match self {
            CandumpTimestamps::Absolute => "-ta",
            CandumpTimestamps::AbsoluteDate => "-tA",
            CandumpTimestamps::Delta => "-td",
            CandumpTimestamps::Zero => "-tz",
        }
    }
}

/// What the first frame line of a text says about its candump long format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LongSniff {
    /// The stamp form identifies the option (`-ta`: 10-digit seconds; `-tA`: a date).
    Known(CandumpTimestamps),
    /// A relative stamp (`-td` or `-tz`: candump prints both as `%03u.%06u`); the caller must be told which.
    Relative,
    /// The long format without any stamp (candump without `-t`).
    NoTimestamp,
}

/// Recognises candump's long format from one line, or `None` if the line is not in it.
///
/// The shape test is `[stamp] iface id ... [n]` with `id` 3 or 8 hex digits and `[n]` present.
pub fn sniff_long(line: &str) -> Option<LongSniff> {
    let t = line.trim();
    let (stamp, rest) = match t.strip_prefix('(') {
        Some(s) => {
            let (inner, rest) = s.split_once(')')?;
            (Some(inner), rest)
        }
        None => (None, t),
    };
    let mut tok = rest.split_whitespace();
    let _iface = tok.next()?;
    let mut id = tok.next()?;
    if matches!(id, "TX" | "RX") {
        id = tok.find(|x| !matches!(*x, "-" | "B" | "E"))?;
    }
    let hex_id = matches!(id.len(), 3 | 8) && id.bytes().all(|b| b.is_ascii_hexdigit());
    let dlc = tok.next()?;
    if !(hex_id && dlc.starts_with('[') && dlc.ends_with(']')) {
        return None;
    }
    Some(match stamp {
        None => LongSniff::NoTimestamp,
        Some(s) if s.contains('-') => LongSniff::Known(CandumpTimestamps::AbsoluteDate),
        Some(s) if s.split('.').next().is_some_and(|i| i.len() == 10) => LongSniff::Known(CandumpTimestamps::Absolute),
        Some(_) => LongSniff::Relative,
    })
}

/// Line-by-line reader of candump's long format. Holds the `-td` clock and whether the previous line was an
/// error frame (whose `-e` detail lines follow, indented by a tab).
#[derive(Clone, Debug)]
pub struct CandumpLongParser {
    stamps: CandumpTimestamps,
    start_ns: u64,
    /// Sum of the `-td` deltas so far, ns.
    clock_ns: u64,
    after_error: bool,
}

impl CandumpLongParser {
    /// A parser for stamps of kind `stamps`; `start_ns` (ns since the Unix epoch) anchors relative stamps and is
    /// ignored for absolute ones.
    pub fn new(stamps: CandumpTimestamps, start_ns: u64) -> CandumpLongParser {
        CandumpLongParser { stamps, start_ns, clock_ns: 0, after_error: false }
    }

    /// Parses one line (`line_no` 1-based, for errors). `Ok(None)` for blank lines, `#` comments, remote and
    /// error frames and the detail lines of error frames.
    pub fn parse_line(&mut self, line: &str, line_no: usize) -> Result<Option<CanFrame>, CanTextError> {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            return Ok(None);
        }
        if self.after_error && line.starts_with('\t') {
            return Ok(None);
        }
        self.after_error = false;
        let bad = |what: &'static str| CanTextError::BadLine { line: line_no, what, text: snippet(t) };
        let Some(s) = t.strip_prefix('(') else {
            return Err(bad("expected `(time) interface id [len] data` (candump with a -t option)"));
        };
        let (stamp, rest) = s.split_once(')').ok_or_else(|| bad("timestamp has no closing `)`"))?;
        let bad_ts = || CanTextError::BadTimestamp { line: line_no, text: stamp.to_string() };
        let t_ns = self.time_of(stamp).ok_or_else(bad_ts)?;

        let mut tok = Tokens(rest);
        tok.next().ok_or_else(|| bad("no interface after the timestamp"))?;
        let mut id_text = tok.next().ok_or_else(|| bad("no CAN id"))?;
        if matches!(id_text, "TX" | "RX") {
            // `candump -x`: direction, then the BRS and ESI columns.
            for _ in 0..2 {
                if matches!(tok.peek(), Some("-" | "B" | "E")) {
                    tok.next();
                }
            }
            id_text = tok.next().ok_or_else(|| bad("no CAN id"))?;
        }
        let bad_id = || CanTextError::BadId { line: line_no, text: id_text.to_string() };
        if !id_text.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad_id());
        }
        let raw_id = u32::from_str_radix(id_text, 16).map_err(|_| bad_id())?;
        let (error_frame, extended) = match id_text.len() {
            3 if raw_id <= 0x7FF => (false, false),
            8 if raw_id & CAN_ERR_FLAG != 0 => (true, true),
            8 if raw_id <= 0x1FFF_FFFF => (false, true),
            _ => return Err(bad_id()),
        };
        let dlc_text = tok.next().ok_or_else(|| bad("no `[len]` after the id"))?;
        let digits = dlc_text
            .strip_prefix('[')
            .and_then(|d| d.strip_suffix(']'))
            .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
            .ok_or_else(|| bad("length must be `[n]`"))?;
        if digits.len() >= 2 {
            // sprint_long_canframe prints `[%02d]` for CAN FD and ` [%d] ` for classic frames.
            return Err(CanTextError::CanFdUnsupported { line: line_no });
        }
        let dlc: u8 = digits.parse().map_err(|_| bad("length must be `[n]`"))?;
        if dlc > 8 {
            return Err(bad("classic CAN length must be 0 to 8"));
        }
        if tok.rest().trim() == "remote request" {
            return Ok(None);
        }
        let mut data = [0u8; 8];
        let mut n = 0usize;
        while let Some(b) = tok.peek().and_then(hex_byte) {
            tok.next();
            if let Some(slot) = data.get_mut(n) {
                *slot = b;
            }
            n += 1;
        }
        if n != usize::from(dlc) {
            if tok.peek().is_some_and(|x| !x.starts_with('\'')) {
                return Err(CanTextError::BadHex { line: line_no, text: snippet(rest) });
            }
            return Err(CanTextError::DlcMismatch { line: line_no, dlc, bytes: n });
        }
        let tail = tok.rest().trim();
        if error_frame {
            if !(tail.is_empty() || tail == "ERRORFRAME") {
                return Err(bad("unexpected text after the error frame"));
            }
            self.after_error = true;
            return Ok(None);
        }
        let ascii_ok = tail.len() >= 2 && tail.starts_with('\'') && tail.ends_with('\'');
        if !(tail.is_empty() || ascii_ok) {
            return Err(CanTextError::BadHex { line: line_no, text: snippet(rest) });
        }
        Ok(Some(CanFrame { t_ns, id: raw_id, extended, len: dlc, data }))
    }

    /// The frame time, ns since the epoch, of a stamp's text; advances the `-td` clock. `None` if malformed or
    /// out of range.
    fn time_of(&mut self, stamp: &str) -> Option<u64> {
        match self.stamps {
            CandumpTimestamps::Absolute => plain_seconds_ns(stamp),
            CandumpTimestamps::AbsoluteDate => date_time_ns(stamp),
            CandumpTimestamps::Zero => self.start_ns.checked_add(plain_seconds_ns(stamp)?),
            CandumpTimestamps::Delta => {
                self.clock_ns = self.clock_ns.checked_add(plain_seconds_ns(stamp)?)?;
                self.start_ns.checked_add(self.clock_ns)
            }
        }
    }
}

/// `seconds[.fraction]` with decimal digits only (candump's `%u.%06u`) to ns; `None` otherwise.
fn plain_seconds_ns(s: &str) -> Option<u64> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit() || b == b'.') {
        return None;
    }
    super::cantext::parse_seconds_ns(s)
}

/// `YYYY-MM-DD HH:MM:SS[.ffffff]` (as UTC) to ns since the epoch; `None` if malformed, out of range or before
/// 1970.
fn date_time_ns(s: &str) -> Option<u64> {
    let (date, time) = s.split_once(' ')?;
    let num = |x: &str, lo: i64, hi: i64| -> Option<i64> {
        if x.is_empty() || x.len() > 4 || !x.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        x.parse().ok().filter(|v| (lo..=hi).contains(v))
    };
    let mut d = date.split('-');
    let (y, m, dd) = (d.next()?, d.next()?, d.next()?);
    if d.next().is_some() {
        return None;
    }
    let (y, m, dd) = (num(y, 1970, 9999)?, num(m, 1, 12)?, num(dd, 1, 31)?);
    let (hms, frac) = time.split_once('.').unwrap_or((time, "0"));
    let mut t = hms.split(':');
    let (hh, mm, ss) = (t.next()?, t.next()?, t.next()?);
    if t.next().is_some() {
        return None;
    }
    let (hh, mm, ss) = (num(hh, 0, 23)?, num(mm, 0, 59)?, num(ss, 0, 60)?);
    let days = crate::oc::time::days_from_civil(y, m as u8, dd as u8);
    let secs = u64::try_from(days * 86_400 + hh * 3600 + mm * 60 + ss).ok()?;
    let frac_ns = plain_seconds_ns(&format!("0.{frac}"))?;
    secs.checked_mul(1_000_000_000)?.checked_add(frac_ns)
}

/// Two hex digits to a byte.
fn hex_byte(s: &str) -> Option<u8> {
    if s.len() != 2 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u8::from_str_radix(s, 16).ok()
}

/// Whitespace-separated tokens that also give the untouched remainder (for the ASCII column, which may contain
/// spaces).
struct Tokens<'a>(&'a str);

impl<'a> Tokens<'a> {
    fn peek(&self) -> Option<&'a str> {
        self.0.split_whitespace().next()
    }

    fn next(&mut self) -> Option<&'a str> {
        let s = self.0.trim_start();
        let end = s.find(char::is_whitespace).unwrap_or(s.len());
        let (tok, rest) = s.split_at(end);
        self.0 = rest;
        (!tok.is_empty()).then_some(tok)
    }

    fn rest(&self) -> &'a str {
        self.0
    }
}

#[cfg(test)]
#[path = "candump_long_tests.rs"]
mod tests;
