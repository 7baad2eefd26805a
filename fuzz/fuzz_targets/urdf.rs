//! URDF importer: any text (and the chain ends it may name) gives a model or an `Error`.
//! The first byte selects the import options and whether the base / tip link are named
//! ("base_link" / "tool0", the names the UR5 seeds use), the rest is the URDF text.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pumaga_core::urdf::{parse_urdf, UrdfOptions};

fuzz_target!(|data: &[u8]| {
    let Some((&flags, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let options = UrdfOptions {
        skip_meshes: flags & 1 != 0,
        ..UrdfOptions::default()
    };
    let base = (flags & 2 != 0).then_some("base_link");
    let tip = (flags & 4 != 0).then_some("tool0");
    let _ = parse_urdf(text, base, tip, &options);
});
