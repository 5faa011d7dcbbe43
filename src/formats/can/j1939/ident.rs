//! Identity the truck reports itself: Vehicle Identification (PGN 65260, SPN 237 VIN) and Component
//! Identification (PGN 65259: SPN 586 make, 587 model, 588 serial number, 233 unit number), J1939-71.
//!
//! Both are ASCII fields each closed by `*`, usually longer than 8 bytes and so sent by the transport protocol
//! ([`super::TpReassembler`]); a short one may come in a single frame. Field values are untrusted: control and
//! non-ASCII bytes end a field, and padding (spaces, NUL, 0xFF) is trimmed.
//!
//! VIN rule ([`parse_vin`]): the field up to its first `*`; if it starts with 17 ISO 3779 characters (digits and
//! capitals without I, O, Q) those 17 are the VIN (a real CSS Electronics log sends 17 such characters followed
//! by binary bytes before the `*`); otherwise the whole trimmed field if it is 1..=[`MAX_VIN_LEN`] ASCII letters
//! and digits. A value of one repeated character (`00000000000000000`, a placeholder) is not a VIN.

use std::collections::BTreeMap;

use super::{TpMessage, TpReassembler, TpStats};
use crate::oc::CanFrame;

/// Vehicle Identification.
pub const PGN_VI: u32 = 65260;
/// Component Identification.
pub const PGN_CI: u32 = 65259;
/// The longest non-ISO VIN accepted.
pub const MAX_VIN_LEN: usize = 32;
/// Distinct VINs remembered per log (a hostile log cannot grow the table beyond this).
pub const MAX_VINS: usize = 16;

/// The bytes of a field: up to `*`, cut at the first control or non-ASCII byte, padding trimmed.
fn field(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == b'*' || !(0x20..0x7F).contains(&b)).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).trim().to_string()
}

fn iso3779(c: u8) -> bool {
    c.is_ascii_digit() || (c.is_ascii_uppercase() && !matches!(c, b'I' | b'O' | b'Q'))
}

/// The VIN in a PGN 65260 payload, by the rule in the module documentation; `None` if there is none.
pub fn parse_vin(data: &[u8]) -> Option<String> {
    let raw = data.split(|&b| b == b'*').next().unwrap_or(&[]);
    let vin = if raw.len() >= 17 && raw[..17].iter().all(|&c| iso3779(c)) {
        String::from_utf8_lossy(&raw[..17]).into_owned()
    } else {
        let f = field(raw);
        let ok = (1..=MAX_VIN_LEN).contains(&f.len())
            && f.bytes().all(|c| c.is_ascii_alphanumeric())
            && f.len() == raw.iter().filter(|&&b| !matches!(b, b' ' | 0 | 0xFF)).count();
        if !ok {
            return None;
        }
        f
    };
    let first = vin.as_bytes().first()?;
    (!vin.bytes().all(|c| c == *first)).then_some(vin)
}

/// Component Identification of one ECU (PGN 65259); empty fields are `None`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ComponentId {
    /// SPN 586, make.
    pub make: Option<String>,
    /// SPN 587, model.
    pub model: Option<String>,
    /// SPN 588, serial number.
    pub serial: Option<String>,
    /// SPN 233, unit number (power unit).
    pub unit: Option<String>,
}

/// The fields of a PGN 65259 payload (`make*model*serial*unit*`); `None` when no field has text.
pub fn parse_component_id(data: &[u8]) -> Option<ComponentId> {
    let mut parts = data.split(|&b| b == b'*').map(|p| Some(field(p)).filter(|s| !s.is_empty() && s.len() <= 200));
    let mut next = || parts.next().flatten();
    let c = ComponentId { make: next(), model: next(), serial: next(), unit: next() };
    (c != ComponentId::default()).then_some(c)
}

/// What a log's bus said about the vehicle, collected while decoding.
#[derive(Clone, Debug, Default)]
pub struct VehicleIdentification {
    tp: TpReassembler,
    /// VIN -> (times seen, order of first sighting).
    vins: BTreeMap<String, (u64, usize)>,
    /// Component identification by source address (the latest one sent).
    pub components: BTreeMap<u8, ComponentId>,
}

impl VehicleIdentification {
    /// Feeds one logged frame (any PGN; only TP and PGNs 65260 / 65259 are looked at).
    pub fn push(&mut self, frame: &CanFrame) {
        if !frame.extended {
            return;
        }
        let id = super::J1939Id::from_raw(frame.id);
        let len = usize::from(frame.len).min(8);
        match id.pgn {
            PGN_VI | PGN_CI => {
                if let Some(d) = frame.data.get(..len) {
                    self.message(id.pgn, id.source, d);
                }
            }
            super::PGN_TP_CM | super::PGN_TP_DT => {
                if let Some(TpMessage { pgn, source, data, .. }) = self.tp.push(frame) {
                    self.message(pgn, source, &data);
                }
            }
            _ => {}
        }
    }

    fn message(&mut self, pgn: u32, source: u8, data: &[u8]) {
        match pgn {
            PGN_VI => {
                if let Some(v) = parse_vin(data) {
                    let order = self.vins.len();
                    if let Some(e) = self.vins.get_mut(&v) {
                        e.0 += 1;
                    } else if order < MAX_VINS {
                        self.vins.insert(v, (1, order));
                    }
                }
            }
            PGN_CI => {
                if let Some(c) = parse_component_id(data) {
                    self.components.insert(source, c);
                }
            }
            _ => {}
        }
    }

    /// The VIN sent most often (ties: the first seen), `None` if no valid VIN was seen.
    pub fn vin(&self) -> Option<&str> {
        self.vins.iter().max_by_key(|(_, (n, order))| (*n, std::cmp::Reverse(*order))).map(|(v, _)| v.as_str())
    }

    /// All distinct VINs seen, in order of first sighting (more than one hints at merged logs or a gateway).
    pub fn vins(&self) -> Vec<&str> {
        let mut v: Vec<_> = self.vins.iter().collect();
        v.sort_by_key(|(_, (_, order))| *order);
        v.into_iter().map(|(s, _)| s.as_str()).collect()
    }

    /// The transport-protocol counters.
    pub fn tp_stats(&self) -> TpStats {
        self.tp.stats
    }
}
