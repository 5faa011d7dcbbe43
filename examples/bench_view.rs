//! Bench: `opcycle view` on a folder of outputs (default `out`, or `BENCH_VIEW_DIR`: e.g. the whole
//! sample chain of the README), every figure beside a baseline measured in the same run:
//!
//! - baseline: the bare validating read of every file (`mcapio::dump::read_all`, in parallel), the
//!   least any viewer of these files must do;
//! - `opcycle view DIR --save` in process: read + build the scene + log it through the Rerun SDK into a
//!   `.rrd`; its ratio to the baseline is the cost of the recording itself.
//!
//! Run: `cargo run --release --features view --example bench_view` (needs the `view` feature).

use std::path::PathBuf;
use std::time::Instant;

use opcycle::view::run::{ViewArgs, run};
use rayon::prelude::*;

fn main() {
    let dir = PathBuf::from(std::env::var("BENCH_VIEW_DIR").unwrap_or_else(|_| "out".into()));
    let files = opcycle::io::inputs::discover(std::slice::from_ref(&dir), ".mcap").expect("the folder of outputs");
    assert!(!files.is_empty(), "no .mcap under {}", dir.display());
    let bytes: u64 = files.iter().map(|(p, _)| std::fs::metadata(p).map_or(0, |m| m.len())).sum();
    let t = Instant::now();
    let n: usize =
        files.par_iter().map(|(p, _)| opcycle::mcapio::dump::read_all(p).map_or(0, |d| d.series.values().map(Vec::len).sum::<usize>())).sum();
    let base = t.elapsed().as_secs_f64();
    let out = std::env::temp_dir().join(format!("bench-view-{}.rrd", std::process::id()));
    let t = Instant::now();
    run(&ViewArgs { inputs: vec![dir.clone()], save: Some(out.clone()), stage: vec![] }).expect("opcycle view");
    let view = t.elapsed().as_secs_f64();
    let rrd = std::fs::metadata(&out).map_or(0, |m| m.len());
    let _ = std::fs::remove_file(&out);
    println!(
        "{} files, {:.1} MB of MCAP, {n} numeric messages: bare read {base:.2} s; opcycle view --save {view:.2} s ({:.1} x the read), {:.1} MB .rrd",
        files.len(),
        bytes as f64 / 1e6,
        view / base,
        rrd as f64 / 1e6
    );
}
