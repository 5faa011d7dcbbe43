//! Atomic file output for everything that is not MCAP (`mcapio::write` does the same for MCAP):
//! the content goes to a temporary file beside the destination, which is renamed into place only
//! when it is complete, so a crash or an error never leaves a half-written output.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use std::collections::BTreeSet;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporary files in flight in this process (removed on Ctrl-C, see [`install_interrupt_cleanup`]).
static LIVE: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
static NEXT: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary path beside `dest`, unique per writer (process id and a counter), so two
/// writers never share one even when they aim at the same destination. It is registered as live
/// until [`release_temp`]; the caller creates the file.
pub fn temp_path(dest: &Path) -> PathBuf {
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dest.with_file_name(format!(".{name}.tmp-{}-{}", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed)));
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).insert(tmp.clone());
    tmp
}

/// Marks a temporary path as no longer live (renamed into place or removed).
pub fn release_temp(tmp: &Path) {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).remove(tmp);
}

/// Renames `tmp` to `dest` and releases it.
pub fn commit_temp(tmp: &Path, dest: &Path) -> io::Result<()> {
    let r = std::fs::rename(tmp, dest);
    if r.is_ok() {
        release_temp(tmp);
    }
    r
}

/// Removes `tmp` (if it exists) and releases it.
pub fn discard_temp(tmp: &Path) {
    let _ = std::fs::remove_file(tmp);
    release_temp(tmp);
}

/// On SIGINT, SIGTERM or SIGHUP: removes every live temporary file and exits with 130 (128 + 2),
/// so an interrupted run leaves only complete outputs. Installed once by the binary's `main`.
pub fn install_interrupt_cleanup() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            // Holding the lock keeps writers from registering new temporary files meanwhile.
            let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
            for p in live.iter() {
                let _ = std::fs::remove_file(p);
            }
            eprintln!("interrupted (signal {sig}): removed {} temporary file(s); finished outputs are complete", live.len());
            std::process::exit(130);
        }
    });
    Ok(())
}

/// Creates `dest`'s folder, lets `write` fill a temporary file, then renames it to `dest`.
/// On any error the temporary file is removed and `dest` is left as it was.
pub fn write_atomic(dest: &Path, write: impl FnOnce(File) -> io::Result<()>) -> io::Result<()> {
    if let Some(d) = dest.parent() {
        std::fs::create_dir_all(d)?;
    }
    let tmp = temp_path(dest);
    let res = File::create(&tmp).and_then(write).and_then(|()| commit_temp(&tmp, dest));
    if res.is_err() {
        discard_temp(&tmp);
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
