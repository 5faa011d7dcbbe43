//! Writes the vehicle TOMLs of `opcycle sim` under `pipelines/vehicles/` from the real data in
//! `data/{vecto,fastsim}` (or `$OPCYCLE_DATA`):
//! `cargo run --release --example make_vehicles [-- OUT_DIR]`.
//!
//! Every assumption is written into each file's `source` text (see `opcycle::sim::vehbuild`).

use opcycle::sim::vehbuild::{VectoBuild, from_fastsim, from_vecto, scale_engine};
use opcycle::sim::vehspec::VehicleSpec;
use std::path::{Path, PathBuf};

fn read(p: &Path) -> String {
    let b = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e} (set OPCYCLE_DATA)", p.display()));
    String::from_utf8_lossy(&b).into_owned()
}

fn write(out: &Path, v: &VehicleSpec) {
    v.validate().unwrap_or_else(|e| panic!("{}: {e}", v.name));
    let body = toml::to_string(v).expect("serialise");
    let text = format!(
        "# Vehicle for `opcycle sim`, written by `cargo run --release --example make_vehicles`.\n# Do not edit by hand: change the builder (src/sim/vehbuild.rs) and rerun.\n{body}"
    );
    let p = out.join(format!("{}.toml", v.name));
    std::fs::write(&p, text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    println!("wrote {}", p.display());
}

fn main() {
    let data = opcycle::io::data::data_dir();
    let out = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/vehicles")));
    std::fs::create_dir_all(&out).expect("create out dir");
    let vd = data.join("vecto/vehicles");
    let vacc = read(&vd.join("Truck.vacc"));
    let lh = vd.join("40t_Long_Haul_Truck");
    let f = |d: &Path, n: &str| read(&d.join(n));
    let (axle40, ind40, dir40) = (f(&lh, "Axle.vtlm"), f(&lh, "Indirect_Gear.vtlm"), f(&lh, "Direct_Gear.vtlm"));
    let vrlm40 = f(&lh, "Retarder.vrlm");
    let t40 = {
        let (a, b, c, d, e) = (
            f(&lh, "40t_Long_Haul_Truck.vveh"),
            f(&lh, "40t_Long_Haul_Truck.vgbx"),
            f(&lh, "40t_Long_Haul_Truck.veng"),
            f(&lh, "40t_Long_Haul_Truck.vmap"),
            f(&lh, "40t_Long_Haul_Truck.vfld"),
        );
        from_vecto(&VectoBuild {
            name: "vecto_40t_long_haul",
            origin: "VECTO generic 40 t long-haul truck (European Commission, EUPL-1.1; CLIMA-VECTO/vecto-sim generic vehicles, data/vecto/vehicles/40t_Long_Haul_Truck)",
            vveh: &a,
            vgbx: &b,
            veng: &c,
            vmap: &d,
            vfld: &e,
            vacc: &vacc,
            axle_vtlm: &axle40,
            indirect_vtlm: &ind40,
            direct_vtlm: &dir40,
            body_kg: 7500.0,
            reference_payload_kg: 19_300.0,
            load_shares: &[0.20, 0.25, 0.55],
            trailer_inertia_kgm2: 6.0 * 14.9,
            rdyn_fallback_m: 0.4882675,
            aux_power_w: 6000.0,
            retarder_nm: 3000.0,
            retarder_vrlm: Some(&vrlm40),
            max_gross_override_kg: None,
            notes: "Trailer: a generic 3-axle semi-trailer of 7,500 kg with 6 wheels of the tractor's 14.9 kg m^2 and the tractor's mean RRC; reference payload 19,300 kg and axle shares 20/25/55 % as VECTO's class-5 long-haul segment (recalled, not re-checked); retarder 3,000 Nm: a typical secondary retarder (assumption).",
        })
        .expect("40t")
    };
    write(&out, &t40);
    let dt = vd.join("12t_Delivery_Truck");
    let t12 = {
        let (a, b, c, d, e) = (
            f(&dt, "12t_Delivery_Truck.vveh"),
            f(&dt, "12t_Delivery_Truck.vgbx"),
            f(&dt, "12t_Delivery_Truck.veng"),
            f(&dt, "12t_Delivery_Truck.vmap"),
            f(&dt, "12t_Delivery_Truck.vfld"),
        );
        let (ax, ind, dir) = (f(&dt, "Axle.vtlm"), f(&dt, "Indirect_Gear.vtlm"), f(&dt, "Direct_Gear.vtlm"));
        from_vecto(&VectoBuild {
            name: "vecto_12t_delivery",
            origin: "VECTO generic 12 t delivery truck (European Commission, EUPL-1.1; data/vecto/vehicles/12t_Delivery_Truck)",
            vveh: &a,
            vgbx: &b,
            veng: &c,
            vmap: &d,
            vfld: &e,
            vacc: &vacc,
            axle_vtlm: &ax,
            indirect_vtlm: &ind,
            direct_vtlm: &dir,
            body_kg: 1600.0,
            reference_payload_kg: 3300.0,
            load_shares: &[0.45, 0.55],
            trailer_inertia_kgm2: 0.0,
            rdyn_fallback_m: 0.4069297,
            aux_power_w: 4000.0,
            retarder_nm: 0.0,
            retarder_vrlm: None,
            max_gross_override_kg: None,
            notes: "Box body 1,600 kg; reference payload 3,300 kg (about 75 % of the largest 4,450 kg, the share the 40 t truck's reference load has); axle shares 45/55 %; no retarder (the .vveh says None).",
        })
        .expect("12t")
    };
    write(&out, &t12);
    let c5 = vd.join("Class5_Tractor_4x2");
    let tc5 = {
        let (a, b, c, d, e) =
            (f(&c5, "Class5_Tractor.vveh"), f(&c5, "AMT_12.vgbx"), f(&c5, "Engine_325kW_12.7l.veng"), f(&c5, "325kW.vmap"), f(&c5, "325kW.vfld"));
        from_vecto(&VectoBuild {
            name: "vecto_class5_tractor",
            origin: "VECTO declaration-mode Class-5 4x2 tractor with the 325 kW 12.7 l engine and a 12-speed AMT (European Commission, EUPL-1.1; data/vecto/vehicles/Class5_Tractor_4x2)",
            vveh: &a,
            vgbx: &b,
            veng: &c,
            vmap: &d,
            vfld: &e,
            vacc: &vacc,
            axle_vtlm: &axle40,
            indirect_vtlm: &ind40,
            direct_vtlm: &dir40,
            body_kg: 7500.0,
            reference_payload_kg: 19_300.0,
            load_shares: &[0.20, 0.25, 0.55],
            trailer_inertia_kgm2: 6.0 * 14.9,
            rdyn_fallback_m: 0.4882675,
            aux_power_w: 6000.0,
            retarder_nm: 3000.0,
            retarder_vrlm: Some(&vrlm40),
            max_gross_override_kg: Some(40_000.0),
            notes: "Maximum gross combination mass 40,000 kg (the EU limit for a 5-axle combination; the .vveh's MassMax 18 t is the tractor's own rating). The folder has no loss maps (Gear_N.vtlm, Axle_4x2_Tractor.vtlm are absent): the 40 t generic truck's maps are used; no rdyn (declaration files give the tyre): 0.4882675 m, the 40 t truck's 315/70 R22.5; C_d A from `CdA`. Trailer, payload, shares and retarder as the 40 t truck; its `Default.vrlm` is absent: the 40 t truck's Retarder.vrlm is used.",
        })
        .expect("class5")
    };
    write(&out, &tc5);
    let fs = read(&data.join("fastsim/Line_Haul_Conv.yaml"));
    write(&out, &from_fastsim(&fs, &t40).expect("fastsim"));
    // The engine pair (case study: FH16 750 vs FH13 540). Volvo's published ratings: D16 750 hp,
    // 3,550 Nm; D13 540 hp, 2,600 Nm. The generic engine peaks at 2,300 Nm.
    let t_max = t40.engine.full_load.iter().map(|r| r[1]).fold(0.0, f64::max);
    write(
        &out,
        &scale_engine(
            &t40,
            "pair_large_engine_3550nm",
            3550.0 / t_max,
            250.0,
            "Larger engine of the pair (like the FH16 750: 3,550 Nm); +250 kg curb mass is an assumed extra mass of the 16 l engine.",
        ),
    );
    write(&out, &scale_engine(&t40, "pair_small_engine_2600nm", 2600.0 / t_max, 0.0, "Smaller engine of the pair (like the FH13 540: 2,600 Nm)."));
}
