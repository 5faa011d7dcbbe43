//! The sample generator's runner: loads the VECTO library from the data folder and writes the
//! generated logs through `mcapio::rawlog`.

use std::path::Path;

use anyhow::Result;

/// Loads the VECTO cycles and trucks the generator needs.
pub fn load_library(data: &Path) -> Result<crate::samplegen::CycleLibrary> {
    let base = data.join("vecto");
    let lib = crate::samplegen::CycleLibrary::load(&mut |rel| {
        std::fs::read(base.join(rel)).map(|b| String::from_utf8_lossy(&b).into_owned()).map_err(|e| format!("{}: {e}", base.join(rel).display()))
    })?;
    Ok(lib)
}

/// Generates one log spec into an MCAP file; returns the truth.
pub fn write_generated(
    spec: &crate::samplegen::LogSpec,
    lib: &crate::samplegen::CycleLibrary,
    dest: &Path,
    gnss: crate::mcapio::rawlog::GnssEncoding,
) -> Result<crate::samplegen::LogTruth> {
    let mut w = crate::mcapio::rawlog::RawLogWriter::create(dest, &spec.customer, &spec.vehicle, &spec.log_id, gnss)?;
    let mut err = None;
    let truth = crate::samplegen::generate(spec, lib, &mut |item| {
        if err.is_none()
            && let Err(e) = w.item(&item)
        {
            err = Some(e);
        }
    })?;
    if let Some(e) = err {
        return Err(e.into());
    }
    w.finish()?;
    Ok(truth)
}

/// GNSS encoding used per customer in the sample fleet: `baltic-freight`'s loggers write
/// protobuf `foxglove.LocationFix`, everyone else ROS 2 `NavSatFix`.
pub fn sample_gnss_encoding(customer: &str) -> crate::mcapio::rawlog::GnssEncoding {
    if customer == "baltic-freight" { crate::mcapio::rawlog::GnssEncoding::LocationFix } else { crate::mcapio::rawlog::GnssEncoding::NavSatFix }
}
