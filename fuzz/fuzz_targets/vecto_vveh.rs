//! VECTO vehicle files (`.vveh` JSON) through `parse_truck`, with the other files of the generic 12 t truck.
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::sim::{VectoTruckTexts, parse_truck};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/12t_Delivery_Truck/12t_Delivery_Truck");

fn fixture(ext: &str) -> String {
    std::fs::read_to_string(format!("{DIR}.{ext}")).expect("fixture")
}

fuzz_target!(|data: &[u8]| {
    use std::sync::OnceLock;
    static OTHERS: OnceLock<[String; 4]> = OnceLock::new();
    let [vgbx, veng, vmap, vfld] = OTHERS.get_or_init(|| [fixture("vgbx"), fixture("veng"), fixture("vmap"), fixture("vfld")]);
    let Ok(vveh) = std::str::from_utf8(data) else { return };
    let texts = VectoTruckTexts { vveh, vgbx, veng, vmap, vfld };
    if let Ok(t) = parse_truck(&texts) {
        let _ = format!("{t:?}");
    }
});
