//! Robot-file parser, JSON: any text gives a model or an `Error`, never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pumaga_core::robot_file::parse_robot_json(text, "fuzz.json");
    }
});
