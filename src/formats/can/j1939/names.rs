//! Names and acronyms of common J1939 parameter groups (SAE J1939-71 / J1939DA), for logs and reports.

/// One known parameter group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PgnInfo {
    /// Parameter group number.
    pub pgn: u32,
    /// Acronym as in J1939DA, e.g. `"EEC1"`.
    pub acronym: &'static str,
    /// Parameter group label, e.g. `"Electronic Engine Controller 1"`.
    pub name: &'static str,
}

const fn p(pgn: u32, acronym: &'static str, name: &'static str) -> PgnInfo {
    PgnInfo { pgn, acronym, name }
}

/// Known parameter groups, sorted by PGN.
pub const KNOWN_PGNS: &[PgnInfo] = &[
    p(0, "TSC1", "Torque/Speed Control 1"),
    p(59392, "ACKM", "Acknowledgment"),
    p(59904, "RQST", "Request"),
    p(60160, "TP.DT", "Transport Protocol - Data Transfer"),
    p(60416, "TP.CM", "Transport Protocol - Connection Management"),
    p(60928, "AC", "Address Claimed"),
    p(61184, "PropA", "Proprietary A"),
    p(61440, "ERC1", "Electronic Retarder Controller 1"),
    p(61441, "EBC1", "Electronic Brake Controller 1"),
    p(61442, "ETC1", "Electronic Transmission Controller 1"),
    p(61443, "EEC2", "Electronic Engine Controller 2"),
    p(61444, "EEC1", "Electronic Engine Controller 1"),
    p(61445, "ETC2", "Electronic Transmission Controller 2"),
    p(61449, "VDC2", "Vehicle Dynamic Stability Control 2"),
    p(61454, "AT1IG1", "Aftertreatment 1 Intake Gas 1"),
    p(61455, "AT1OG1", "Aftertreatment 1 Outlet Gas 1"),
    p(64892, "DPFC1", "Diesel Particulate Filter Control 1"),
    p(64916, "EEC7", "Electronic Engine Controller 7"),
    p(64931, "EEC6", "Electronic Engine Controller 6"),
    p(64976, "IC2", "Inlet/Exhaust Conditions 2"),
    p(65088, "LCMD", "Lighting Command"),
    p(65089, "LD", "Lighting Data"),
    p(65102, "DC1", "Door Control 1"),
    p(65103, "VDC1", "Vehicle Dynamic Stability Control 1"),
    p(65110, "AT1T1I", "Aftertreatment 1 Diesel Exhaust Fluid Tank 1 Information"),
    p(65129, "ET3", "Engine Temperature 3"),
    p(65132, "TCO1", "Tachograph"),
    p(65136, "CVW", "Combination Vehicle Weight"),
    p(65188, "ET2", "Engine Temperature 2"),
    p(65198, "AIR1", "Air Supply Pressure"),
    p(65215, "EBC2", "Wheel Speed Information"),
    p(65217, "VDHR", "High Resolution Vehicle Distance"),
    p(65226, "DM1", "Active Diagnostic Trouble Codes"),
    p(65227, "DM2", "Previously Active Diagnostic Trouble Codes"),
    p(65243, "EFL/P2", "Engine Fluid Level/Pressure 2"),
    p(65245, "TC", "Turbocharger"),
    p(65247, "EEC3", "Electronic Engine Controller 3"),
    p(65248, "VD", "Vehicle Distance"),
    p(65252, "SHUTDN", "Shutdown"),
    p(65253, "HOURS", "Engine Hours, Revolutions"),
    p(65254, "TD", "Time/Date"),
    p(65257, "LFC", "Fuel Consumption (Liquid)"),
    p(65259, "CI", "Component Identification"),
    p(65260, "VI", "Vehicle Identification"),
    p(65262, "ET1", "Engine Temperature 1"),
    p(65263, "EFL/P1", "Engine Fluid Level/Pressure 1"),
    p(65265, "CCVS1", "Cruise Control/Vehicle Speed 1"),
    p(65266, "LFE1", "Fuel Economy (Liquid) 1"),
    p(65267, "VP", "Vehicle Position 1"),
    p(65269, "AMB", "Ambient Conditions"),
    p(65270, "IC1", "Inlet/Exhaust Conditions 1"),
    p(65271, "VEP1", "Vehicle Electrical Power 1"),
    p(65272, "TRF1", "Transmission Fluids 1"),
    p(65276, "DD", "Dash Display"),
];

/// The table entry of `pgn`, if known. Proprietary B (65280..=65535) is not in the table; see [`pgn_name`].
pub fn pgn_info(pgn: u32) -> Option<&'static PgnInfo> {
    KNOWN_PGNS.binary_search_by_key(&pgn, |i| i.pgn).ok().and_then(|i| KNOWN_PGNS.get(i))
}

/// Parameter group label of `pgn` (e.g. 61444 -> "Electronic Engine Controller 1"); PGNs 65280..=65535 are
/// "Proprietary B"; `None` when unknown.
pub fn pgn_name(pgn: u32) -> Option<&'static str> {
    match pgn {
        65280..=65535 => Some("Proprietary B"),
        _ => pgn_info(pgn).map(|i| i.name),
    }
}

/// Acronym of `pgn` (e.g. 61444 -> "EEC1"); `"PropB"` for 65280..=65535; `None` when unknown.
pub fn pgn_acronym(pgn: u32) -> Option<&'static str> {
    match pgn {
        65280..=65535 => Some("PropB"),
        _ => pgn_info(pgn).map(|i| i.acronym),
    }
}
