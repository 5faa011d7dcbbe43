//! J1939 transport protocol (SAE J1939-21 5.10): reassembly of multi-packet messages from TP.CM (PGN 60416,
//! 0xEC00) and TP.DT (PGN 60160, 0xEB00) frames, as a passive listener on a logged bus.
//!
//! - TP.CM, byte 1 control: 32 = BAM (broadcast announce), 16 = RTS, 17 = CTS, 19 = end-of-message ack,
//!   255 = abort. BAM and RTS carry bytes 2-3 the message size (little-endian, 9..=1785 bytes), byte 4 the
//!   number of packets (= ceil(size / 7)), bytes 6-8 the PGN of the packed message (little-endian).
//! - TP.DT: byte 1 the sequence number 1..=255, bytes 2-8 seven data bytes (the last packet padded with 0xFF).
//!
//! A session is keyed by (sender, destination): a BAM goes to 0xFF (global), an RTS/CTS transfer to one
//! destination, whose data packets a logger also sees. The listener is deliberately lenient where a logged bus
//! differs from a live one, and strict where mixing would give wrong bytes:
//! - packets may arrive out of order (placed by sequence number) or twice (an identical repeat is ignored; a
//!   repeat with other bytes means two transfers were mixed, and the session is dropped);
//! - a lost packet leaves the session incomplete: it is dropped when a new TP.CM from the same sender to the
//!   same destination starts (J1939-21: a new announcement aborts the old one), on an abort, or when the next
//!   packet comes more than [`TP_TIMEOUT_NS`] after the previous one;
//! - sequence numbers 0 or beyond the announced count, packets without a session and malformed TP.CM are
//!   ignored and counted in [`TpStats`].
//!
//! Memory is bounded: one session per (sender, destination), at most [`MAX_SESSIONS`] at a time (the oldest is
//! evicted), each holding at most 1785 bytes.

use std::collections::HashMap;

use super::{J1939Id, PGN_TP_CM, PGN_TP_DT};
use crate::oc::CanFrame;

/// The largest TP message (255 packets of 7 bytes), bytes.
pub const TP_MAX_SIZE: usize = 1785;
/// The most sessions held at once; one more evicts the one with the oldest last packet.
pub const MAX_SESSIONS: usize = 64;
/// Receiver timeout between packets (J1939-21 T1 = 750 ms) with margin for logger time-stamping jitter.
pub const TP_TIMEOUT_NS: u64 = 1_000_000_000;

const CM_RTS: u8 = 16;
const CM_BAM: u8 = 32;
const CM_ABORT: u8 = 255;

/// A reassembled multi-packet message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TpMessage {
    /// Log time of the last packet, ns.
    pub t_ns: u64,
    /// Sender's source address.
    pub source: u8,
    /// Destination address (0xFF for BAM).
    pub destination: u8,
    /// PGN of the packed message.
    pub pgn: u32,
    /// The message bytes (exactly the announced size).
    pub data: Vec<u8>,
}

/// Counters of what the reassembler ignored or dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TpStats {
    /// Messages completed.
    pub completed: u64,
    /// Sessions dropped incomplete (replaced, aborted, timed out, evicted, or mixed).
    pub dropped: u64,
    /// TP.DT frames that fit no open session (no announcement seen, bad sequence number, after a timeout).
    pub orphan_packets: u64,
    /// TP.CM frames with an impossible size or packet count.
    pub bad_announcements: u64,
}

#[derive(Clone, Debug)]
struct Session {
    pgn: u32,
    size: usize,
    packets: u8,
    /// Bit k set when packet k+1 was received.
    have: [u64; 4],
    data: Vec<u8>,
    last_ns: u64,
}

impl Session {
    fn complete(&self) -> bool {
        (0..self.packets).all(|k| self.have[usize::from(k / 64)] >> (k % 64) & 1 == 1)
    }
}

/// Passive TP reassembler for one log.
#[derive(Clone, Debug, Default)]
pub struct TpReassembler {
    sessions: HashMap<(u8, u8), Session>,
    /// What was ignored or dropped.
    pub stats: TpStats,
}

impl TpReassembler {
    /// A reassembler with no open session.
    pub fn new() -> TpReassembler {
        TpReassembler::default()
    }

    /// Number of transfers in progress (at most [`MAX_SESSIONS`]).
    pub fn open_sessions(&self) -> usize {
        self.sessions.len()
    }

    /// Feeds one logged frame; returns a message when this frame completes one. Frames other than extended
    /// TP.CM / TP.DT are ignored.
    pub fn push(&mut self, frame: &CanFrame) -> Option<TpMessage> {
        if !frame.extended {
            return None;
        }
        let id = J1939Id::from_raw(frame.id);
        let dest = id.destination.unwrap_or(0xFF);
        let data = frame.data.get(..usize::from(frame.len).min(8))?;
        match id.pgn {
            PGN_TP_CM => {
                self.control(frame.t_ns, id.source, dest, data);
                None
            }
            PGN_TP_DT => self.packet(frame.t_ns, id.source, dest, data),
            _ => None,
        }
    }

    fn drop_session(&mut self, key: (u8, u8)) {
        if self.sessions.remove(&key).is_some() {
            self.stats.dropped += 1;
        }
    }

    fn control(&mut self, t_ns: u64, source: u8, dest: u8, d: &[u8]) {
        let Some(&ctrl) = d.first() else {
            self.stats.bad_announcements += 1;
            return;
        };
        match ctrl {
            CM_BAM | CM_RTS => {
                // A new announcement from this sender to this destination ends any transfer between them.
                self.drop_session((source, dest));
                let [_, s0, s1, n, _, p0, p1, p2] = match <[u8; 8]>::try_from(d) {
                    Ok(a) => a,
                    Err(_) => {
                        self.stats.bad_announcements += 1;
                        return;
                    }
                };
                let size = usize::from(u16::from_le_bytes([s0, s1]));
                let pgn = u32::from_le_bytes([p0, p1, p2, 0]) & 0x3_FFFF;
                if size == 0 || size > TP_MAX_SIZE || usize::from(n) != size.div_ceil(7) {
                    self.stats.bad_announcements += 1;
                    return;
                }
                if self.sessions.len() >= MAX_SESSIONS {
                    let oldest = self.sessions.iter().min_by_key(|(k, s)| (s.last_ns, **k)).map(|(k, _)| *k);
                    if let Some(k) = oldest {
                        self.drop_session(k);
                    }
                }
                self.sessions
                    .insert((source, dest), Session { pgn, size, packets: n, have: [0; 4], data: vec![0xFF; usize::from(n) * 7], last_ns: t_ns });
            }
            CM_ABORT => {
                // Either side may abort an RTS/CTS transfer.
                self.drop_session((source, dest));
                self.drop_session((dest, source));
            }
            _ => {} // CTS, end-of-message ack: nothing to reassemble.
        }
    }

    fn packet(&mut self, t_ns: u64, source: u8, dest: u8, d: &[u8]) -> Option<TpMessage> {
        let key = (source, dest);
        let verdict = match self.sessions.get_mut(&key) {
            None => Packet::Orphan,
            Some(s) if t_ns.saturating_sub(s.last_ns) > TP_TIMEOUT_NS => Packet::TimedOut,
            Some(s) => place(s, t_ns, d),
        };
        match verdict {
            Packet::Orphan => self.stats.orphan_packets += 1,
            Packet::TimedOut => {
                self.drop_session(key);
                self.stats.orphan_packets += 1;
            }
            Packet::Mixed => self.drop_session(key),
            Packet::Stored => {}
            Packet::Complete => {
                let s = self.sessions.remove(&key)?;
                self.stats.completed += 1;
                let mut data = s.data;
                data.truncate(s.size);
                return Some(TpMessage { t_ns: s.last_ns, source, destination: dest, pgn: s.pgn, data });
            }
        }
        None
    }
}

/// What one TP.DT frame did to its session.
enum Packet {
    Orphan,
    TimedOut,
    Mixed,
    Stored,
    Complete,
}

/// Stores a TP.DT payload `d` (sequence number first) in session `s`.
fn place(s: &mut Session, t_ns: u64, d: &[u8]) -> Packet {
    let (Some(&seq), Some(payload)) = (d.first(), d.get(1..)) else {
        return Packet::Orphan;
    };
    if seq == 0 || seq > s.packets || payload.is_empty() {
        return Packet::Orphan;
    }
    let k = seq - 1;
    let off = usize::from(k) * 7;
    let n = payload.len().min(7);
    let (Some(slot), Some(payload)) = (s.data.get_mut(off..off + n), payload.get(..n)) else {
        return Packet::Orphan;
    };
    let (word, bit) = (usize::from(k / 64), k % 64);
    if s.have[word] >> bit & 1 == 1 {
        return if slot == payload { Packet::Stored } else { Packet::Mixed };
    }
    slot.copy_from_slice(payload);
    s.have[word] |= 1 << bit;
    s.last_ns = s.last_ns.max(t_ns);
    if s.complete() { Packet::Complete } else { Packet::Stored }
}

/// Encodes `data` (1..=1785 bytes) of parameter group `pgn` as a BAM from `source`: the TP.CM frame, then the
/// TP.DT frames, each `dt_ns` apart starting at `t_ns` (for tests and synthetic logs).
pub fn encode_bam(pgn: u32, source: u8, data: &[u8], t_ns: u64, dt_ns: u64) -> Vec<CanFrame> {
    assert!(!data.is_empty() && data.len() <= TP_MAX_SIZE, "BAM carries 1..=1785 bytes");
    let n = data.len().div_ceil(7);
    let id = |pgn: u32| J1939Id { priority: 7, pgn, source, destination: Some(0xFF) }.to_raw();
    let size = (data.len() as u16).to_le_bytes();
    let p = pgn.to_le_bytes();
    let mut out =
        vec![CanFrame { t_ns, id: id(PGN_TP_CM), extended: true, len: 8, data: [CM_BAM, size[0], size[1], n as u8, 0xFF, p[0], p[1], p[2]] }];
    for (k, chunk) in data.chunks(7).enumerate() {
        let mut d = [0xFF; 8];
        d[0] = (k + 1) as u8;
        d[1..=chunk.len()].copy_from_slice(chunk);
        out.push(CanFrame { t_ns: t_ns + (k as u64 + 1) * dt_ns, id: id(PGN_TP_DT), extended: true, len: 8, data: d });
    }
    out
}
