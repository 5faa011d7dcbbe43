//! The one JSON comparison of the tests: same structure, keys, strings, booleans and integers; floats
//! to a relative tolerance. A difference panics naming its path (`$.road.topography.phi`).
#![allow(dead_code)]

use serde_json::Value;

/// One ulp of float parsing: serde_json's default float parser may be one ulp off what was written.
pub const PARSE_ULP: f64 = 1e-15;

/// Asserts `a` and `b` are the same document, floats within `rel` relative (and `abs` absolute, for
/// values near 0); `what` names the document in the message.
pub fn assert_same(a: &Value, b: &Value, rel: f64, abs: f64, what: &str) {
    same_at(a, b, rel, abs, &format!("{what}: $"));
}

fn same_at(a: &Value, b: &Value, rel: f64, abs: f64, at: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{at}: keys");
            for (k, v) in x {
                same_at(v, &y[k], rel, abs, &format!("{at}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: length");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                same_at(u, v, rel, abs, &format!("{at}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (u, v) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((u - v).abs() <= rel * u.abs().max(v.abs()) + abs, "{at}: {u} vs {v}");
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}
