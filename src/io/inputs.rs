//! Finding a command's input files: files as given, folders searched recursively.

use std::io;
use std::path::PathBuf;

/// The files under `inputs` whose names end with `suffix`: each input file as given (an error if
/// it does not exist), each folder searched recursively (hidden files such as another run's
/// temporary outputs skipped), sorted per folder, duplicates removed. Each file comes with the
/// folder it was found under (None for files given directly), for identity from the layout.
pub fn discover(inputs: &[PathBuf], suffix: &str) -> io::Result<Vec<(PathBuf, Option<PathBuf>)>> {
    let mut out = Vec::new();
    for inp in inputs {
        if inp.is_dir() {
            let mut stack = vec![inp.clone()];
            let mut found = Vec::new();
            while let Some(d) = stack.pop() {
                for entry in std::fs::read_dir(&d).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", d.display())))? {
                    let p = entry?.path();
                    let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    if p.is_dir() {
                        stack.push(p);
                    } else if name.ends_with(suffix) && !name.starts_with('.') {
                        found.push(p);
                    }
                }
            }
            found.sort();
            out.extend(found.into_iter().map(|p| (p, Some(inp.clone()))));
        } else if inp.exists() {
            out.push((inp.clone(), None));
        } else {
            return Err(io::Error::new(io::ErrorKind::NotFound, format!("{}: no such file or folder", inp.display())));
        }
    }
    let mut seen = std::collections::HashSet::new();
    out.retain(|(p, _)| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_sorted_unique_and_refuses_missing_paths() {
        let d = std::env::temp_dir().join(format!("opcycle-inputs-{}", std::process::id()));
        std::fs::create_dir_all(d.join("a/b")).unwrap();
        for f in ["a/b/2.oc.mcap", "a/1.oc.mcap", "a/.x.oc.mcap.tmp-1", "a/.h.oc.mcap", "a/c.mcap"] {
            std::fs::write(d.join(f), b"").unwrap();
        }
        let got = discover(&[d.join("a"), d.join("a/1.oc.mcap")], ".oc.mcap").unwrap();
        let names: Vec<_> = got.iter().map(|(p, _)| p.strip_prefix(&d).unwrap().to_path_buf()).collect();
        assert_eq!(names, vec![PathBuf::from("a/1.oc.mcap"), PathBuf::from("a/b/2.oc.mcap")]);
        assert!(discover(&[d.join("nope")], ".mcap").unwrap_err().to_string().contains("no such file"));
    }
}
