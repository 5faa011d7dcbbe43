//! The one rule that turns identity text from a customer's log (customer, vehicle, log id, pool
//! names) into a path component. Every stage that builds an output path from such text uses
//! [`component`]; nothing else may join untrusted text onto `--out`.
//!
//! The rule escapes, it does not merely replace, so two different identities never map to the same
//! folder (the mapping is injective up to the hash suffix of over-long names):
//! - ASCII letters, digits, `-`, `_` and `.` are kept, except a leading `.` and a trailing `.`;
//! - every other byte of the UTF-8 text (separators, `%`, spaces, NUL and control characters,
//!   non-ASCII) becomes `%XX` (upper-case hex), as does a leading or trailing `.`, so `.` and `..`
//!   and hidden names cannot occur;
//! - a Windows-reserved device name (`CON`, `PRN`, `AUX`, `NUL`, `COM1`-`COM9`, `LPT1`-`LPT9`, in
//!   any case, with or without an extension) gets its first character escaped;
//! - the empty text becomes `%` (a lone `%` cannot come from escaping anything else);
//! - a result longer than [`MAX_COMPONENT_BYTES`] is cut to 100 bytes and `~` plus the 16 hex
//!   digits of a 64-bit FNV-1a hash of the original text is appended (`~` is otherwise escaped, so
//!   a cut name never equals an uncut one).
//!
//! Ordinary identities (`nordic-gravel`, `NG-T01`, `ng-t01-20240506`) are unchanged.

use std::path::{Path, PathBuf};

/// Longest component this rule produces, bytes (well under the 255 of common file systems, leaving
/// room for suffixes such as `.m12.oc.mcap` and temporary-file prefixes).
pub const MAX_COMPONENT_BYTES: usize = 120;

const CUT_BYTES: usize = 100;

fn kept(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.'
}

fn reserved(s: &str) -> bool {
    let stem = s.split('.').next().unwrap_or("").to_ascii_uppercase();
    matches!(stem.as_str(), "CON" | "PRN" | "AUX" | "NUL")
        || ((stem.starts_with("COM") || stem.starts_with("LPT")) && stem.len() == 4 && matches!(stem.as_bytes()[3], b'1'..=b'9'))
}

pub use crate::oc::hash::fnv1a64;

/// The path component for identity text `s` (see the module documentation for the rule).
pub fn component(s: &str) -> String {
    if s.is_empty() {
        return "%".into();
    }
    let bytes = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    for (i, &b) in bytes.iter().enumerate() {
        let edge_dot = b == b'.' && (i == 0 || i + 1 == bytes.len());
        let escape_reserved = i == 0 && reserved(s);
        if kept(b) && !edge_dot && !escape_reserved {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    if out.len() > MAX_COMPONENT_BYTES {
        // Cut at a token boundary (a kept byte or a whole `%XX` escape), at most CUT_BYTES long.
        let ob = out.as_bytes();
        let mut cut = 0;
        while cut < ob.len() {
            let next = if ob[cut] == b'%' { cut + 3 } else { cut + 1 };
            if next > CUT_BYTES {
                break;
            }
            cut = next;
        }
        out.truncate(cut);
        out.push_str(&format!("~{:016x}", fnv1a64(bytes)));
    }
    out
}

/// `<out>/<customer>/<vehicle>` with both identities through [`component`].
pub fn vehicle_dir(out: &Path, customer: &str, vehicle: &str) -> PathBuf {
    out.join(component(customer)).join(component(vehicle))
}

/// `<out>/<customer>` through [`component`].
pub fn customer_dir(out: &Path, customer: &str) -> PathBuf {
    out.join(component(customer))
}

/// The output file of one mission: `<out>/<customer>/<vehicle>/<log>.m<index><suffix>`, every
/// identity through [`component`] (`suffix` is the stage's fixed extension, e.g. `.oc.mcap`).
pub fn mission_file(out: &Path, id: &crate::oc::MissionId, suffix: &str) -> PathBuf {
    vehicle_dir(out, &id.customer, &id.vehicle).join(format!("{}.m{}{suffix}", component(&id.log), id.index))
}

/// Checks a name given on the command line or in a pipeline that becomes a file name (a pool, an
/// sOC name): it must be its own [`component`], so it is used as typed.
pub fn check_file_name(what: &str, name: &str) -> Result<(), String> {
    if name.is_empty() || component(name) != name {
        return Err(format!("{what} {name:?}: use letters, digits, '.', '_' or '-', not starting or ending with '.' (it becomes a file name)"));
    }
    Ok(())
}

/// True when `path` is `root` or lies below it, judged on the path text alone (no `..`, no root
/// or prefix component after `root`). Every runner checks its destinations with it.
pub fn is_within(root: &Path, path: &Path) -> bool {
    match path.strip_prefix(root) {
        Ok(rest) => rest.components().all(|c| matches!(c, std::path::Component::Normal(_))),
        Err(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn ordinary_identities_are_unchanged() {
        for s in ["nordic-gravel", "NG-T01", "ng-t01-20240506", "ng-t01-20240506.m0", "a_b", "V1.2"] {
            assert_eq!(component(s), s);
        }
    }

    #[test]
    fn hostile_identities_become_single_safe_components() {
        let cases = [
            ("..", "%2E%2E"),
            (".", "%2E"),
            ("../../../../escaped", "%2E.%2F..%2F..%2F..%2Fescaped"),
            ("/etc/passwd", "%2Fetc%2Fpasswd"),
            ("a\\b", "a%5Cb"),
            ("C:\\x", "C%3A%5Cx"),
            ("nul\0byte", "nul%00byte"),
            ("tab\tnewline\n", "tab%09newline%0A"),
            ("CON", "%43ON"),
            ("con.txt", "%63on.txt"),
            ("LPT9", "%4CPT9"),
            ("COM0", "COM0"),
            ("", "%"),
            ("50%", "50%25"),
            (" ", "%20"),
            ("trailing.", "trailing%2E"),
            (".hidden", "%2Ehidden"),
            ("åäö", "%C3%A5%C3%A4%C3%B6"),
            ("a~b", "a%7Eb"),
        ];
        for (s, want) in cases {
            let c = component(s);
            assert_eq!(c, want, "{s:?}");
            assert!(!c.contains('/') && !c.contains('\\') && !c.contains('\0') && c != "." && c != "..");
            let root = Path::new("/out");
            assert!(is_within(root, &root.join(&c)), "{s:?} -> {c:?}");
        }
    }

    #[test]
    fn long_names_are_cut_with_a_hash_and_stay_distinct() {
        let a = "x".repeat(500);
        let b = format!("{}y", "x".repeat(499));
        let (ca, cb) = (component(&a), component(&b));
        assert!(ca.len() <= MAX_COMPONENT_BYTES && cb.len() <= MAX_COMPONENT_BYTES, "{} {}", ca.len(), cb.len());
        assert_ne!(ca, cb);
        assert!(ca.starts_with(&"x".repeat(CUT_BYTES)) && ca.contains('~'));
        // A cut never splits an escape: every `%` is followed by two hex digits before the `~`.
        let s = "/".repeat(300);
        let c = component(&s);
        let head = c.split('~').next().unwrap();
        assert_eq!(head.len() % 3, 0, "{c}");
        assert!(head.as_bytes().chunks(3).all(|ch| ch == b"%2F"));
    }

    #[test]
    fn the_rule_is_injective_on_many_random_strings() {
        // 200,000 random strings over an alphabet of the dangerous and the plain characters, all
        // lengths 0-8: no two different strings may give the same component.
        let alphabet: Vec<char> = "./\\%~ aZ9-_\0\n:C".chars().collect();
        let mut seen: HashMap<String, String> = HashMap::new();
        let mut x: u64 = 0x1234_5678_9abc_def0;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let len = (x % 9) as usize;
            let s: String = (0..len).map(|k| alphabet[((x >> (k * 4 + 8)) % alphabet.len() as u64) as usize]).collect();
            let c = component(&s);
            if let Some(prev) = seen.insert(c.clone(), s.clone()) {
                assert_eq!(prev, s, "{prev:?} and {s:?} both map to {c:?}");
            }
        }
        assert!(seen.len() > 10_000, "only {} distinct strings drawn", seen.len());
    }

    #[test]
    fn within_checks_the_text_of_the_path() {
        let root = Path::new("/tmp/out");
        assert!(is_within(root, Path::new("/tmp/out/a/b.json")));
        assert!(!is_within(root, Path::new("/tmp/out/../b.json")));
        assert!(!is_within(root, Path::new("/tmp/other/b.json")));
    }
}
