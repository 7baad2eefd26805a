//! Scenario parser: any text gives a scenario or an `Error`, never a panic or a hang.
//!
//! The scenario's relative robot paths resolve against a private temporary directory that
//! holds only copies of `robots/puma560.toml` (as `puma.toml`) and the UR5 primitives URDF
//! (as `ur5.urdf`), so the fuzzer can exercise `robot.file` / `robot.urdf` without reading
//! anything else: inputs naming an absolute path or a `..` component are skipped.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::{Component, Path, PathBuf};
use std::sync::OnceLock;

fn base_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("pumaga-fuzz-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        std::fs::copy(root.join("robots/puma560.toml"), d.join("puma.toml")).expect("copy");
        std::fs::copy(
            root.join("crates/core/tests/data/ur5_primitives.urdf"),
            d.join("ur5.urdf"),
        )
        .expect("copy");
        d
    })
}

/// True when a robot path could leave the base directory.
fn escapes(p: &str) -> bool {
    let p = Path::new(p);
    p.is_absolute()
        || p.components()
            .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(t) = toml::from_str::<toml::Table>(text) {
        if let Some(r) = t.get("robot").and_then(|r| r.as_table()) {
            for k in ["file", "urdf"] {
                if let Some(p) = r.get(k).and_then(|v| v.as_str()) {
                    if escapes(p) {
                        return;
                    }
                }
            }
        }
    }
    let _ = pumaga_ga::scenario::parse_scenario(text, "fuzz.toml", base_dir());
});
