//! The `plan` command line: any argument list (NUL-separated, any bytes) is accepted or
//! refused with a message, never a panic; accepted arguments pass or fail `check` quietly.
#![no_main]
use clap::Parser;
use libfuzzer_sys::fuzz_target;
use pumaga_cli::args::PlanArgs;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;

fuzz_target!(|data: &[u8]| {
    let argv = std::iter::once(OsString::from("plan"))
        .chain(data.split(|&b| b == 0).map(|a| OsString::from_vec(a.to_vec())));
    match PlanArgs::try_parse_from(argv) {
        Ok(args) => {
            if let Err(m) = args.check() {
                assert!(m.starts_with("--"), "{m}");
            }
        }
        Err(e) => {
            let _ = e.render().to_string();
        }
    }
});
