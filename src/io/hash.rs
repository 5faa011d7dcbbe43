//! Content hashes of files (the resume manifest's record of what a unit of work read and wrote).

use std::io::{self, Read};
use std::path::Path;

use crate::oc::hash::ContentHasher;

/// The [`ContentHasher`] hash of a file's bytes, read in 1 MiB pieces.
pub fn file_hash(path: &Path) -> io::Result<u64> {
    let mut f = std::fs::File::open(path).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    let mut h = ContentHasher::default();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finish())
}

/// The hash of a value's JSON text (configuration tables, lists of input hashes).
pub fn json_hash<T: serde::Serialize + ?Sized>(value: &T) -> u64 {
    crate::oc::hash::content_hash(&serde_json::to_vec(value).unwrap_or_default())
}
