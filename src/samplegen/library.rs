//! The parsed VECTO inputs the generator needs: cycles by name, trucks, driver limits.

use super::types::GenError;
use crate::formats::vecto::{VectoPoint, parse_vdri};
use crate::sim::{AccelLimits, TruckParams, VectoTruckTexts, parse_truck};
use std::collections::BTreeMap;

/// Truck models of the generator (VECTO 2014 generic vehicles).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TruckChoice {
    /// `40t_Long_Haul_Truck`: 4x2 tractor with semi-trailer, 12-speed AMT.
    Tractor40t,
    /// `12t_Delivery_Truck`: 4x2 rigid, 6-speed manual.
    Rigid12t,
}

impl TruckChoice {
    /// Folder and file stem under `data/vecto/vehicles/`.
    pub fn vecto_name(self) -> &'static str {
        match self {
            TruckChoice::Tractor40t => "40t_Long_Haul_Truck",
            TruckChoice::Rigid12t => "12t_Delivery_Truck",
        }
    }

    /// Wheelbase used for the steering-wheel angle (bicycle model), m (assumed).
    pub fn wheelbase_m(self) -> f64 {
        match self {
            TruckChoice::Tractor40t => 3.8,
            TruckChoice::Rigid12t => 4.5,
        }
    }
}

/// Cycle names the library loads with [`CycleLibrary::load`].
pub const CYCLE_NAMES: [&str; 3] = ["LongHaul", "RegionalDelivery", "UrbanDelivery"];

/// Parsed VECTO cycles (by name), trucks and driver acceleration limits.
#[derive(Clone, Debug)]
pub struct CycleLibrary {
    cycles: BTreeMap<String, Vec<VectoPoint>>,
    trucks: BTreeMap<TruckChoice, TruckParams>,
    accel: AccelLimits,
}

impl CycleLibrary {
    /// An empty library with the given driver limits.
    pub fn new(accel: AccelLimits) -> CycleLibrary {
        CycleLibrary { cycles: BTreeMap::new(), trucks: BTreeMap::new(), accel }
    }

    /// Adds (or replaces) a cycle.
    pub fn insert_cycle(&mut self, name: &str, points: Vec<VectoPoint>) {
        self.cycles.insert(name.to_string(), points);
    }

    /// Adds (or replaces) a truck.
    pub fn insert_truck(&mut self, choice: TruckChoice, params: TruckParams) {
        self.trucks.insert(choice, params);
    }

    /// A cycle by name.
    pub fn cycle(&self, name: &str) -> Option<&[VectoPoint]> {
        self.cycles.get(name).map(Vec::as_slice)
    }

    /// A truck.
    pub fn truck(&self, choice: TruckChoice) -> Option<&TruckParams> {
        self.trucks.get(&choice)
    }

    /// Driver acceleration limits.
    pub fn accel_limits(&self) -> &AccelLimits {
        &self.accel
    }

    /// Files [`CycleLibrary::load`] reads, relative to the `data/vecto/` folder of the shared data.
    pub fn required_files() -> Vec<String> {
        let mut v: Vec<String> = CYCLE_NAMES.iter().map(|c| format!("cycles/{c}.vdri")).collect();
        v.push("vehicles/Truck.vacc".into());
        for t in [TruckChoice::Tractor40t, TruckChoice::Rigid12t] {
            let n = t.vecto_name();
            for ext in ["vveh", "vgbx", "veng", "vmap", "vfld"] {
                v.push(format!("vehicles/{n}/{n}.{ext}"));
            }
        }
        v
    }

    /// Loads all cycles and both trucks. `read` returns the text of a file given its path relative to
    /// `data/vecto/` (see [`CycleLibrary::required_files`]); the library itself does no I/O.
    pub fn load(read: &mut dyn FnMut(&str) -> Result<String, String>) -> Result<CycleLibrary, GenError> {
        let mut get = |rel: &str| read(rel).map_err(|msg| GenError::Read { file: rel.to_string(), msg });
        let vacc_file = "vehicles/Truck.vacc";
        let accel = AccelLimits::parse(&get(vacc_file)?).map_err(|source| GenError::Truck { file: vacc_file.into(), source })?;
        let mut lib = CycleLibrary::new(accel);
        for c in CYCLE_NAMES {
            let f = format!("cycles/{c}.vdri");
            let pts = parse_vdri(&get(&f)?).map_err(|source| GenError::Cycle { file: f.clone(), source })?;
            lib.insert_cycle(c, pts);
        }
        for t in [TruckChoice::Tractor40t, TruckChoice::Rigid12t] {
            let n = t.vecto_name();
            let f = |ext: &str| format!("vehicles/{n}/{n}.{ext}");
            let (vveh, vgbx, veng, vmap, vfld) = (get(&f("vveh"))?, get(&f("vgbx"))?, get(&f("veng"))?, get(&f("vmap"))?, get(&f("vfld"))?);
            let texts = VectoTruckTexts { vveh: &vveh, vgbx: &vgbx, veng: &veng, vmap: &vmap, vfld: &vfld };
            let p = parse_truck(&texts).map_err(|source| GenError::Truck { file: format!("vehicles/{n}/"), source })?;
            lib.insert_truck(t, p);
        }
        Ok(lib)
    }
}
