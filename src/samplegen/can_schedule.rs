//! Which J1939 messages the generator sends, from which source address, how often.
//!
//! Rates follow SAE J1939-71's default transmission rates and what the real truck logs in
//! `data/can/css/` show (EEC1 every 10 ms, EEC2 50 ms, CCVS1/LFE1/ETC2/EBC1 100 ms, EEC3
//! 250 ms, AMB/VDHR/ET1 1 s). Deviations: EEC1 every 20 ms (J1939-71: engine-speed dependent; the CSS
//! log has 10 ms) and VDC2 every 100 ms (real: 10 ms) to keep the sample logs small; VP every 5 s
//! (J1939-71 default); CVW is "on request" in J1939-71, sent here every 1 s while the key is on, as
//! telematics loggers that request it see it. The [`CanProfile::Bench`] profile adds messages at their
//! real rates (ETC1 10 ms, HRW 20 ms, TCO1 50 ms, EBC2/ERC1 100 ms, IC1 500 ms, LFC/VEP1/DD 1 s) and six
//! proprietary-B messages every 10 ms (manufacturer traffic, as on real buses) to reach about
//! 3.3 million frames per hour.

use super::j1939_encode::{pgn, sa};

/// Message set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CanProfile {
    /// The signals ingest needs plus a few unrelated PGNs: about 128 frames/s (0.46 M per hour).
    Sample,
    /// Sample plus a busy bus: about 920 frames/s (3.3 M per hour).
    Bench,
}

/// One periodic message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MessageDef {
    /// Acronym.
    pub name: &'static str,
    /// PGN.
    pub pgn: u32,
    /// Priority.
    pub priority: u8,
    /// Source address.
    pub source: u8,
    /// Period, ms.
    pub period_ms: u32,
}

const fn m(name: &'static str, pgn: u32, priority: u8, source: u8, period_ms: u32) -> MessageDef {
    MessageDef { name, pgn, priority, source, period_ms }
}

/// Proprietary-B PGNs of the bench profile.
pub(crate) const PROP_B: [(u32, u8); 6] = [
    (0xFF10, sa::ENGINE),
    (0xFF20, sa::TRANSMISSION),
    (0xFF30, sa::BRAKES),
    (0xFF40, sa::BODY),
    (0xFF50, sa::MANAGEMENT),
    (0xFF60, sa::INSTRUMENT_CLUSTER),
];

/// The message table of a profile.
pub fn message_table(profile: CanProfile) -> Vec<MessageDef> {
    let mut v = vec![
        m("EEC1", pgn::EEC1, 3, sa::ENGINE, 20),
        m("EEC2", pgn::EEC2, 3, sa::ENGINE, 50),
        m("EEC3", pgn::EEC3, 6, sa::ENGINE, 250),
        m("CCVS1", pgn::CCVS1, 6, sa::ENGINE, 100),
        m("LFE1", pgn::LFE1, 6, sa::ENGINE, 100),
        m("ETC2", pgn::ETC2, 6, sa::TRANSMISSION, 100),
        m("VDC2", pgn::VDC2, 6, sa::BRAKES, 100),
        m("EBC1", pgn::EBC1, 6, sa::BRAKES, 100),
        m("AMB", pgn::AMB, 6, sa::ENGINE, 1000),
        m("VDHR", pgn::VDHR, 6, sa::INSTRUMENT_CLUSTER, 1000),
        m("ET1", pgn::ET1, 6, sa::ENGINE, 1000),
        m("CVW", pgn::CVW, 6, sa::BRAKES, 1000),
        m("VP", pgn::VP, 6, sa::NAVIGATION, 5000),
    ];
    if profile == CanProfile::Bench {
        v.extend([
            m("ETC1", pgn::ETC1, 3, sa::TRANSMISSION, 10),
            m("HRW", pgn::HRW, 2, sa::BRAKES, 20),
            m("TCO1", pgn::TCO1, 3, sa::TACHOGRAPH, 50),
            m("EBC2", pgn::EBC2, 6, sa::BRAKES, 100),
            m("ERC1", pgn::ERC1, 6, sa::RETARDER, 100),
            m("IC1", pgn::IC1, 6, sa::ENGINE, 500),
            m("LFC", pgn::LFC, 6, sa::ENGINE, 1000),
            m("VEP1", pgn::VEP1, 6, sa::ENGINE, 1000),
            m("DD", pgn::DD, 6, sa::INSTRUMENT_CLUSTER, 1000),
        ]);
        for (p, s) in PROP_B {
            v.push(m("PROPB", p, 6, s, 10));
        }
    }
    v
}

/// Frames per second of a profile.
pub fn frames_per_s(profile: CanProfile) -> f64 {
    message_table(profile).iter().map(|d| 1000.0 / f64::from(d.period_ms)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates() {
        assert!((frames_per_s(CanProfile::Sample) - 128.2).abs() < 0.01);
        assert!(frames_per_s(CanProfile::Bench) * 3600.0 >= 3.0e6);
    }
}
