//! The ROS 2 message types opcycle reads and writes: schema texts (`ros2msg`) and CDR codecs.
//!
//! Rerun 0.41 shows `Float64MultiArray` as plotted Scalars, `NavSatFix` on the map and
//! `rcl_interfaces/Log` in the text log (design notes section 3); `can_msgs/Frame` carries raw CAN.

use super::cdr::{CdrError, CdrReader, CdrWriter};
use crate::oc::{CanFrame, GnssFix};

const SEP: &str = "================================================================================\n";

const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";

/// Schema name of `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY: &str = "std_msgs/msg/Float64MultiArray";
/// Schema name of `sensor_msgs/msg/NavSatFix`.
pub const NAV_SAT_FIX: &str = "sensor_msgs/msg/NavSatFix";
/// Schema name of `rcl_interfaces/msg/Log`.
pub const LOG: &str = "rcl_interfaces/msg/Log";
/// Schema name of `can_msgs/msg/Frame`.
pub const CAN_FRAME: &str = "can_msgs/msg/Frame";

/// The `ros2msg` schema text for one of the names above.
pub fn schema_text(name: &str) -> Option<String> {
    Some(match name {
        FLOAT64_MULTI_ARRAY => format!(
            "MultiArrayLayout layout\nfloat64[] data\n{SEP}MSG: std_msgs/MultiArrayLayout\n\
             MultiArrayDimension[] dim\nuint32 data_offset\n{SEP}MSG: std_msgs/MultiArrayDimension\n\
             string label\nuint32 size\nuint32 stride\n"
        ),
        NAV_SAT_FIX => format!(
            "std_msgs/Header header\nNavSatStatus status\nfloat64 latitude\nfloat64 longitude\n\
             float64 altitude\nfloat64[9] position_covariance\nuint8 COVARIANCE_TYPE_UNKNOWN=0\n\
             uint8 COVARIANCE_TYPE_APPROXIMATED=1\nuint8 COVARIANCE_TYPE_DIAGONAL_KNOWN=2\n\
             uint8 COVARIANCE_TYPE_KNOWN=3\nuint8 position_covariance_type\n{SEP}{HEADER}{SEP}{TIME}{SEP}\
             MSG: sensor_msgs/NavSatStatus\nint8 STATUS_NO_FIX=-1\nint8 STATUS_FIX=0\nint8 STATUS_SBAS_FIX=1\n\
             int8 STATUS_GBAS_FIX=2\nint8 status\nuint16 SERVICE_GPS=1\nuint16 SERVICE_GLONASS=2\n\
             uint16 SERVICE_COMPASS=4\nuint16 SERVICE_GALILEO=8\nuint16 service\n"
        ),
        LOG => format!(
            "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n\
             builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n\
             string function\nuint32 line\n{SEP}{TIME}"
        ),
        CAN_FRAME => format!(
            "std_msgs/Header header\nuint32 id\nbool is_rtr\nbool is_extended\nbool is_error\n\
             uint8 dlc\nuint8[8] data\n{SEP}{HEADER}{SEP}{TIME}"
        ),
        _ => return None,
    })
}

/// Encodes a `Float64MultiArray` with no layout dimensions.
pub fn encode_f64_array(values: &[f64]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.u32(0); // layout.dim: empty sequence
    w.u32(0); // layout.data_offset
    w.u32(values.len() as u32);
    for &v in values {
        w.f64(v);
    }
    w.finish()
}

/// Decodes a `Float64MultiArray`'s data (layout dimensions are read and ignored).
pub fn decode_f64_array(buf: &[u8]) -> Result<Vec<f64>, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let ndim = r.seq_len(12)?;
    for _ in 0..ndim {
        r.string()?;
        r.u32()?;
        r.u32()?;
    }
    r.u32()?;
    let n = r.seq_len(8)?;
    (0..n).map(|_| r.f64()).collect()
}

/// Encodes a `NavSatFix` (status FIX when valid, NO_FIX otherwise; diagonal covariance when known).
pub fn encode_nav_sat_fix(fix: &GnssFix, frame_id: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(fix.t_ns);
    w.string(frame_id);
    w.i8(if fix.valid { 0 } else { -1 });
    w.u16(1);
    w.f64(fix.lat_deg);
    w.f64(fix.lon_deg);
    w.f64(fix.alt_m);
    let var = fix.horiz_std_m * fix.horiz_std_m;
    let known = var.is_finite();
    for i in 0..9 {
        let v = if known && (i == 0 || i == 4) {
            var
        } else if known && i == 8 {
            4.0 * var
        } else {
            0.0
        };
        w.f64(v);
    }
    w.u8(if known { 2 } else { 0 });
    w.finish()
}

/// Decodes a `NavSatFix`; `t_ns` is the header stamp (callers may prefer the log time).
pub fn decode_nav_sat_fix(buf: &[u8]) -> Result<GnssFix, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let t_ns = r.time()?;
    r.string()?;
    let status = r.i8()?;
    r.u16()?;
    let lat_deg = r.f64()?;
    let lon_deg = r.f64()?;
    let alt_m = r.f64()?;
    let mut cov = [0.0; 9];
    for c in cov.iter_mut() {
        *c = r.f64()?;
    }
    let cov_type = r.u8()?;
    let horiz_std_m = if cov_type > 0 && cov[0] >= 0.0 && cov[4] >= 0.0 { (0.5 * (cov[0] + cov[4])).sqrt() } else { f64::NAN };
    Ok(GnssFix { t_ns, lat_deg, lon_deg, alt_m, valid: status >= 0, horiz_std_m })
}

/// Log levels of `rcl_interfaces/Log`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum LogLevel {
    /// DEBUG = 10.
    Debug = 10,
    /// INFO = 20.
    Info = 20,
    /// WARN = 30.
    Warn = 30,
    /// ERROR = 40.
    Error = 40,
}

/// A decoded `rcl_interfaces/Log` message.
#[derive(Clone, Debug, PartialEq)]
pub struct LogMsg {
    /// Stamp, ns since the epoch.
    pub t_ns: u64,
    /// Level byte.
    pub level: u8,
    /// Logger name (opcycle puts the event kind here).
    pub name: String,
    /// Message text.
    pub msg: String,
}

/// Encodes a `rcl_interfaces/Log`.
pub fn encode_log(t_ns: u64, level: LogLevel, name: &str, msg: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(t_ns);
    w.u8(level as u8);
    w.string(name);
    w.string(msg);
    w.string("");
    w.string("");
    w.u32(0);
    w.finish()
}

/// Decodes a `rcl_interfaces/Log`.
pub fn decode_log(buf: &[u8]) -> Result<LogMsg, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let t_ns = r.time()?;
    let level = r.u8()?;
    let name = r.string()?.to_string();
    let msg = r.string()?.to_string();
    Ok(LogMsg { t_ns, level, name, msg })
}

/// Encodes a `can_msgs/Frame`.
pub fn encode_can_frame(f: &CanFrame) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(f.t_ns);
    w.string("can0");
    w.u32(f.id);
    w.u8(0);
    w.u8(f.extended as u8);
    w.u8(0);
    w.u8(f.len);
    w.bytes(&f.data);
    w.finish()
}

/// A decoded `can_msgs/Frame` plus its flags.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RosCanFrame {
    /// The frame (time = header stamp).
    pub frame: CanFrame,
    /// Remote transmission request.
    pub is_rtr: bool,
    /// Error frame.
    pub is_error: bool,
}

/// Decodes a `can_msgs/Frame`.
pub fn decode_can_frame(buf: &[u8]) -> Result<RosCanFrame, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let t_ns = r.time()?;
    r.string()?;
    let id = r.u32()?;
    let is_rtr = r.u8()? != 0;
    let extended = r.u8()? != 0;
    let is_error = r.u8()? != 0;
    let len = r.u8()?.min(8);
    let mut data = [0u8; 8];
    data.copy_from_slice(r.bytes(8)?);
    Ok(RosCanFrame { frame: CanFrame { t_ns, id, extended, len, data }, is_rtr, is_error })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let v = [1.5, -2.0, f64::NAN];
        let d = decode_f64_array(&encode_f64_array(&v)).unwrap();
        assert_eq!(d[..2], v[..2]);
        assert!(d[2].is_nan());
        let fix = GnssFix { t_ns: 1_700_000_000_123, lat_deg: 57.7, lon_deg: 12.0, alt_m: 55.0, valid: true, horiz_std_m: 2.0 };
        let g = decode_nav_sat_fix(&encode_nav_sat_fix(&fix, "gnss")).unwrap();
        assert_eq!(g.t_ns, fix.t_ns);
        assert_eq!(g.lat_deg, 57.7);
        assert!((g.horiz_std_m - 2.0).abs() < 1e-12);
        let l = decode_log(&encode_log(5, LogLevel::Warn, "gnss_jump", "hello")).unwrap();
        assert_eq!((l.level, l.name.as_str(), l.msg.as_str()), (30, "gnss_jump", "hello"));
        let f = CanFrame { t_ns: 9, id: 0x18FEF100, extended: true, len: 8, data: [1, 2, 3, 4, 5, 6, 7, 8] };
        assert_eq!(decode_can_frame(&encode_can_frame(&f)).unwrap().frame, f);
    }

    #[test]
    fn truncated_payloads_are_errors() {
        let f = CanFrame { t_ns: 9, id: 1, extended: true, len: 8, data: [0; 8] };
        let b = encode_can_frame(&f);
        for n in 0..b.len() {
            assert!(decode_can_frame(&b[..n]).is_err(), "prefix {n}");
        }
        let b = encode_nav_sat_fix(&GnssFix { t_ns: 1, lat_deg: 0.0, lon_deg: 0.0, alt_m: 0.0, valid: true, horiz_std_m: 1.0 }, "x");
        for n in 0..b.len() {
            assert!(decode_nav_sat_fix(&b[..n]).is_err(), "prefix {n}");
        }
    }
}
