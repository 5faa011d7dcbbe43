//! Atomic file output for everything that is not MCAP (`mcapio::write` does the same for MCAP):
//! the content goes to a temporary file beside the destination, which is renamed into place only
//! when it is complete, so a crash or an error never leaves a half-written output.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

fn tmp_path(dest: &Path) -> PathBuf {
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    dest.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Creates `dest`'s folder, lets `write` fill a temporary file, then renames it to `dest`.
/// On any error the temporary file is removed and `dest` is left as it was.
pub fn write_atomic(dest: &Path, write: impl FnOnce(File) -> io::Result<()>) -> io::Result<()> {
    if let Some(d) = dest.parent() {
        std::fs::create_dir_all(d)?;
    }
    let tmp = tmp_path(dest);
    let res = File::create(&tmp).and_then(write).and_then(|()| std::fs::rename(&tmp, dest));
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// Writes `value` as pretty JSON (with a final newline) to `dest`, atomically.
pub fn write_json<T: serde::Serialize + ?Sized>(dest: &Path, value: &T) -> io::Result<()> {
    let mut text = serde_json::to_vec_pretty(value).map_err(io::Error::other)?;
    text.push(b'\n');
    write_atomic(dest, |mut f| {
        f.write_all(&text)?;
        f.sync_all()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_writes_leave_nothing() {
        let dir = std::env::temp_dir().join(format!("opcycle-atomic-{}", std::process::id()));
        let dest = dir.join("a/b.json");
        write_json(&dest, &[1, 2]).unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "[\n  1,\n  2\n]\n");
        let err = write_atomic(&dest, |_| Err(io::Error::other("boom")));
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "[\n  1,\n  2\n]\n", "old content kept");
        assert_eq!(std::fs::read_dir(dir.join("a")).unwrap().count(), 1, "no temp file left");
    }
}
