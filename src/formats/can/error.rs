//! Error type of the pure CAN decoding layer (DBC parsing and CAN text exports).
//!
//! One enum for the layer; [`DbcError`] and [`CanTextError`] are aliases naming the use. Every variant carries
//! the 1-based line number of the offending input and enough text to fix it.

use thiserror::Error;

/// An error while parsing a DBC file or a CAN text export (`candump -L`, CSS CSV).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CanError {
    /// A DBC statement could not be parsed.
    #[error("DBC line {line}: {what}; fix the statement or remove it")]
    DbcSyntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong, quoting the offending text.
        what: String,
    },
    /// An `SG_` line appeared before any `BO_` message.
    #[error("DBC line {line}: signal `{signal}` is not inside a BO_ message; move it below its BO_ line")]
    DbcSignalOutsideMessage {
        /// 1-based line number.
        line: usize,
        /// Signal name.
        signal: String,
    },
    /// A line of a CAN text export does not have the expected shape.
    #[error("CAN text line {line}: {what} in `{text}`")]
    BadLine {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: &'static str,
        /// The offending line (trimmed, at most 120 characters).
        text: String,
    },
    /// A timestamp is not a finite, non-negative decimal number of seconds that fits into u64 nanoseconds.
    #[error("CAN text line {line}: timestamp `{text}` is not a non-negative finite number of seconds")]
    BadTimestamp {
        /// 1-based line number.
        line: usize,
        /// The timestamp text.
        text: String,
    },
    /// A CAN identifier is not hex, or too large for its frame type.
    #[error("CAN text line {line}: CAN id `{text}` is not a valid 11-bit (3 hex digits) or 29-bit (8 hex digits) id")]
    BadId {
        /// 1-based line number.
        line: usize,
        /// The id text.
        text: String,
    },
    /// The payload is not an even number of hex digits, or longer than 8 bytes.
    #[error("CAN text line {line}: payload `{text}` is not 0 to 8 bytes of hex")]
    BadHex {
        /// 1-based line number.
        line: usize,
        /// The payload text.
        text: String,
    },
    /// The declared DLC differs from the number of payload bytes.
    #[error("CAN text line {line}: dlc {dlc} but {bytes} payload bytes")]
    DlcMismatch {
        /// 1-based line number.
        line: usize,
        /// Declared data length code.
        dlc: u8,
        /// Number of bytes actually given.
        bytes: usize,
    },
    /// A CAN FD frame (`##` in candump format); classic [`crate::oc::CanFrame`] holds at most 8 bytes.
    #[error("CAN text line {line}: CAN FD frames (`##`) are not supported; filter them out before converting")]
    CanFdUnsupported {
        /// 1-based line number.
        line: usize,
    },
}

/// Errors of [`crate::formats::can::dbc::Dbc::parse`].
pub type DbcError = CanError;

/// Errors of the CAN text export parsers in [`crate::formats::can::cantext`].
pub type CanTextError = CanError;

/// Shortens a line for inclusion in an error message.
pub(crate) fn snippet(text: &str) -> String {
    let t = text.trim();
    match t.char_indices().nth(120) {
        Some((i, _)) => format!("{}...", &t[..i]),
        None => t.to_string(),
    }
}
