//! A DBC (Vector CAN database) parser sufficient for J1939 DBC files, and signal decoding.
//!
//! Read: `BO_` messages (bit 31 of the id is the extended-frame flag), their `SG_` signals (start bit, length,
//! byte order `@1` Intel / `@0` Motorola, sign, `(factor,offset)`, `[min|max]`, `"unit"`), and the
//! `BA_ "SPN" SG_ <id> <signal> <spn>;` attribute of J1939 DBCs (SAE J1939-71 SPN numbers).
//!
//! Skipped on purpose: multiplexed signals (`m<n>` / `m<n>M`; the multiplexor `M` itself is kept as a plain
//! signal), the `VECTOR__INDEPENDENT_SIG_MSG` pseudo-message, `SIG_VALTYPE_` (IEEE float signals are decoded
//! as integers), and every other section (`CM_`, `BA_DEF_`, `VAL_`, ...), including multi-line strings.

use super::error::DbcError;
use super::j1939::J1939Id;

/// A parsed DBC file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Dbc {
    /// Messages in file order.
    pub messages: Vec<DbcMessage>,
}

/// One `BO_` message.
#[derive(Clone, Debug, PartialEq)]
pub struct DbcMessage {
    /// CAN identifier without the extended flag (29 bits when `extended`).
    pub id: u32,
    /// True when bit 31 of the DBC id was set (29-bit frame).
    pub extended: bool,
    /// Message name, e.g. `EEC1`.
    pub name: String,
    /// Declared payload length, bytes.
    pub dlc: u8,
    /// Signals, in file order (multiplexed ones excluded).
    pub signals: Vec<DbcSignal>,
    /// Number of multiplexed signals skipped in this message.
    pub multiplexed_skipped: usize,
}

/// One `SG_` signal.
#[derive(Clone, Debug, PartialEq)]
pub struct DbcSignal {
    /// Signal name.
    pub name: String,
    /// Start bit as written in the DBC: LSB position for Intel, MSB position (sawtooth numbering) for Motorola.
    pub start_bit: u16,
    /// Length, bits (1..=64).
    pub size: u16,
    /// True for Intel (`@1`, little-endian), false for Motorola (`@0`, big-endian).
    pub little_endian: bool,
    /// True for a two's-complement signed raw value (`-`).
    pub signed: bool,
    /// Physical value = raw * factor + offset.
    pub factor: f64,
    /// Physical value = raw * factor + offset.
    pub offset: f64,
    /// Declared physical minimum.
    pub min: f64,
    /// Declared physical maximum.
    pub max: f64,
    /// Unit text, e.g. `km/h`.
    pub unit: String,
    /// J1939 SPN from a `BA_ "SPN" SG_ ...` attribute, if present.
    pub spn: Option<u32>,
}

impl DbcSignal {
    /// The raw (unscaled, unsigned) bits of the signal, `None` if they do not fit into `data`.
    pub fn raw_bits(&self, data: &[u8]) -> Option<u64> {
        let size = usize::from(self.size);
        if size == 0 || size > 64 {
            return None;
        }
        let bit = |pos: usize| -> Option<u64> { data.get(pos / 8).map(|b| u64::from((b >> (pos % 8)) & 1)) };
        let mut v: u64 = 0;
        if self.little_endian {
            let start = usize::from(self.start_bit);
            for i in (0..size).rev() {
                v = (v << 1) | bit(start + i)?;
            }
        } else {
            // Motorola: start bit is the MSB; walk down within a byte, then to bit 7 of the next byte.
            let mut pos = usize::from(self.start_bit);
            for i in 0..size {
                v = (v << 1) | bit(pos)?;
                if i + 1 < size {
                    pos = if pos % 8 == 0 { pos + 15 } else { pos - 1 };
                }
            }
        }
        Some(v)
    }

    /// The physical value `raw * factor + offset` (raw sign-extended when `signed`), `None` if the signal's
    /// bits do not fit into `data`.
    pub fn decode(&self, data: &[u8]) -> Option<f64> {
        let raw = self.raw_bits(data)?;
        let size = u32::from(self.size);
        let value = if self.signed && size < 64 && (raw >> (size - 1)) & 1 == 1 {
            (raw | (u64::MAX << size)) as i64 as f64
        } else if self.signed {
            raw as i64 as f64
        } else {
            raw as f64
        };
        Some(value * self.factor + self.offset)
    }
}

impl DbcMessage {
    /// J1939 PGN of an extended message (priority and source address ignored); `None` for 11-bit messages.
    pub fn pgn(&self) -> Option<u32> {
        self.extended.then(|| J1939Id::from_raw(self.id).pgn)
    }

    /// The signal named `name`.
    pub fn signal(&self, name: &str) -> Option<&DbcSignal> {
        self.signals.iter().find(|s| s.name == name)
    }
}

impl Dbc {
    /// Parses DBC text. Errors carry the 1-based line number and what is wrong.
    pub fn parse(text: &str) -> Result<Dbc, DbcError> {
        let mut dbc = Dbc::default();
        let mut in_string = false;
        let mut current: Option<usize> = None; // index of the message SG_ lines attach to
        let mut skipping_message = false;
        let mut spn_attrs: Vec<(u32, String, u32)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line_no = i + 1;
            if in_string {
                // Inside a multi-line string of a skipped statement: an odd number of quotes closes it.
                in_string = !odd_quotes(line);
                continue;
            }
            let trimmed = line.trim();
            let keyword = trimmed.split_whitespace().next().unwrap_or("");
            match keyword {
                "BO_" => {
                    let msg = parse_message(trimmed, line_no)?;
                    skipping_message = msg.name == "VECTOR__INDEPENDENT_SIG_MSG";
                    if skipping_message {
                        current = None;
                    } else {
                        dbc.messages.push(msg);
                        current = Some(dbc.messages.len() - 1);
                    }
                }
                "SG_" => {
                    let parsed = parse_signal(trimmed, line_no)?;
                    if skipping_message {
                        continue;
                    }
                    let msg = current
                        .and_then(|c| dbc.messages.get_mut(c))
                        .ok_or_else(|| DbcError::DbcSignalOutsideMessage { line: line_no, signal: signal_name(trimmed) })?;
                    match parsed {
                        Some(sig) => msg.signals.push(sig),
                        None => msg.multiplexed_skipped += 1,
                    }
                }
                "" => {}
                _ => {
                    // Any other statement ends the current message's signal list.
                    current = None;
                    skipping_message = false;
                    if keyword == "BA_"
                        && let Some(a) = parse_spn_attribute(trimmed)
                    {
                        spn_attrs.push(a);
                    }
                    in_string = odd_quotes(line);
                }
            }
        }
        for (raw_id, sig_name, spn) in spn_attrs {
            let (id, extended) = split_id(raw_id);
            let sig = dbc
                .messages
                .iter_mut()
                .filter(|m| m.id == id && m.extended == extended)
                .flat_map(|m| m.signals.iter_mut())
                .find(|s| s.name == sig_name);
            if let Some(s) = sig {
                s.spn = Some(spn);
            }
        }
        Ok(dbc)
    }

    /// Parses DBC bytes: UTF-8 if valid, otherwise read as Latin-1 / Windows-1252-ish (each byte one char),
    /// which is what many DBC editors write (e.g. a degree sign in a unit).
    pub fn parse_bytes(bytes: &[u8]) -> Result<Dbc, DbcError> {
        match std::str::from_utf8(bytes) {
            Ok(s) => Dbc::parse(s),
            Err(_) => Dbc::parse(&bytes.iter().map(|&b| char::from(b)).collect::<String>()),
        }
    }

    /// Messages whose J1939 PGN is `pgn`, whatever priority and source address their DBC id carries.
    pub fn messages_for_pgn(&self, pgn: u32) -> impl Iterator<Item = &DbcMessage> + '_ {
        self.messages.iter().filter(move |m| m.pgn() == Some(pgn))
    }

    /// The message named `name`.
    pub fn message(&self, name: &str) -> Option<&DbcMessage> {
        self.messages.iter().find(|m| m.name == name)
    }
}

/// True when `line` has an odd number of unescaped double quotes.
fn odd_quotes(line: &str) -> bool {
    let mut odd = false;
    let mut escaped = false;
    for c in line.chars() {
        match c {
            '\\' if !escaped => escaped = true,
            '"' if !escaped => odd = !odd,
            _ => escaped = false,
        }
    }
    odd
}

/// Splits a DBC id into (id, extended).
fn split_id(raw: u32) -> (u32, bool) {
    if raw & 0x8000_0000 != 0 { (raw & 0x1FFF_FFFF, true) } else { (raw, false) }
}

fn syntax(line: usize, what: impl Into<String>) -> DbcError {
    DbcError::DbcSyntax { line, what: what.into() }
}

/// `BO_ <id> <name>: <dlc> <transmitter>`
fn parse_message(line: &str, line_no: usize) -> Result<DbcMessage, DbcError> {
    let rest = line.strip_prefix("BO_").unwrap_or(line).trim_start();
    let (head, tail) = rest.split_once(':').ok_or_else(|| syntax(line_no, format!("BO_ without ':' after the name in `{line}`")))?;
    let mut head_tokens = head.split_whitespace();
    let id_text = head_tokens.next().ok_or_else(|| syntax(line_no, "BO_ without an id"))?;
    let name = head_tokens.next().ok_or_else(|| syntax(line_no, "BO_ without a name"))?;
    if head_tokens.next().is_some() {
        return Err(syntax(line_no, format!("BO_ has extra text before ':' in `{line}`")));
    }
    let raw_id: u32 = id_text.parse().map_err(|_| syntax(line_no, format!("BO_ id `{id_text}` is not a decimal u32")))?;
    let dlc_text = tail.split_whitespace().next().ok_or_else(|| syntax(line_no, "BO_ without a DLC"))?;
    let dlc: u8 = dlc_text.parse().map_err(|_| syntax(line_no, format!("BO_ DLC `{dlc_text}` is not a number 0..=255")))?;
    let (id, extended) = split_id(raw_id);
    Ok(DbcMessage { id, extended, name: name.to_string(), dlc, signals: Vec::new(), multiplexed_skipped: 0 })
}

/// The signal name of an `SG_` line, for error messages.
fn signal_name(line: &str) -> String {
    line.split_whitespace().nth(1).unwrap_or("?").trim_end_matches(':').to_string()
}

/// `SG_ <name> [M|m<n>] : <start>|<size>@<order><sign> (<factor>,<offset>) [<min>|<max>] "<unit>" <rx>`.
/// Returns `Ok(None)` for a multiplexed signal.
fn parse_signal(line: &str, line_no: usize) -> Result<Option<DbcSignal>, DbcError> {
    let rest = line.strip_prefix("SG_").unwrap_or(line).trim_start();
    let (head, tail) = rest.split_once(':').ok_or_else(|| syntax(line_no, format!("SG_ without ':' in `{line}`")))?;
    let mut head_tokens = head.split_whitespace();
    let name = head_tokens.next().ok_or_else(|| syntax(line_no, "SG_ without a name"))?;
    if let Some(mux) = head_tokens.next() {
        if mux.starts_with('m') {
            return Ok(None);
        }
        if mux != "M" {
            return Err(syntax(line_no, format!("SG_ `{name}`: unknown multiplexer token `{mux}`")));
        }
    }
    let err = |what: &str| syntax(line_no, format!("SG_ `{name}`: {what} in `{}`", tail.trim()));
    let q1 = tail.find('"').ok_or_else(|| err("missing \"unit\""))?;
    let after = tail.get(q1 + 1..).unwrap_or("");
    let q2 = after.find('"').ok_or_else(|| err("unterminated \"unit\""))?;
    let unit = after.get(..q2).unwrap_or("").to_string();
    let spec: String = tail.get(..q1).unwrap_or("").chars().filter(|c| !c.is_whitespace()).collect();
    // spec: start|size@O S(factor,offset)[min|max]
    let (start, rest) = spec.split_once('|').ok_or_else(|| err("expected start|size"))?;
    let (size, rest) = rest.split_once('@').ok_or_else(|| err("expected size@order"))?;
    let mut chars = rest.chars();
    let little_endian = match chars.next() {
        Some('1') => true,
        Some('0') => false,
        _ => return Err(err("byte order must be @0 or @1")),
    };
    let signed = match chars.next() {
        Some('+') => false,
        Some('-') => true,
        _ => return Err(err("sign must be + or -")),
    };
    let rest = chars.as_str();
    let inner = rest.strip_prefix('(').and_then(|r| r.split_once(')')).ok_or_else(|| err("expected (factor,offset)"))?;
    let (fo, rest) = inner;
    let (factor, offset) = fo.split_once(',').ok_or_else(|| err("expected (factor,offset)"))?;
    let (min, max) =
        rest.strip_prefix('[').and_then(|r| r.strip_suffix(']')).and_then(|r| r.split_once('|')).ok_or_else(|| err("expected [min|max]"))?;
    let num = |t: &str, what: &str| -> Result<f64, DbcError> {
        t.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| err(&format!("{what} `{t}` is not a finite number")))
    };
    let start_bit: u16 = start.parse().map_err(|_| err(&format!("start bit `{start}` is not a number")))?;
    let size: u16 = size.parse().map_err(|_| err(&format!("size `{size}` is not a number")))?;
    if size == 0 || size > 64 {
        return Err(err(&format!("size {size} is outside 1..=64")));
    }
    if start_bit >= 512 {
        return Err(err(&format!("start bit {start_bit} is beyond a 64-byte frame")));
    }
    Ok(Some(DbcSignal {
        name: name.to_string(),
        start_bit,
        size,
        little_endian,
        signed,
        factor: num(factor, "factor")?,
        offset: num(offset, "offset")?,
        min: num(min, "min")?,
        max: num(max, "max")?,
        unit,
        spn: None,
    }))
}

/// `BA_ "SPN" SG_ <id> <signal> <spn>;` -> (raw id, signal, spn); `None` for any other attribute.
fn parse_spn_attribute(line: &str) -> Option<(u32, String, u32)> {
    let mut t = line.trim_end_matches(';').split_whitespace();
    if t.next()? != "BA_" || t.next()? != "\"SPN\"" || t.next()? != "SG_" {
        return None;
    }
    let id = t.next()?.parse().ok()?;
    let name = t.next()?.to_string();
    let spn = t.next()?.trim_end_matches(';').parse().ok()?;
    Some((id, name, spn))
}

#[cfg(test)]
#[path = "dbc_tests.rs"]
mod tests;
