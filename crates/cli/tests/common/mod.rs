//! Helpers shared by the command-line tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A path plan that would run for hours without a signal or a budget (the grid GA after the
/// front end, a million generations).
pub const ENDLESS: &str =
    "[planner.path]\ngrid = true\n[planner.path.ga]\nmax_generations = 1000000\npopulation_size = 40\n";

/// Thesis Example 1 without obstacles (a plan of well under a second) written to
/// `<dir>/<name>.toml` with `method` and `seed`, then `tables` (TOML tables) appended.
pub fn example1_scenario(dir: &Path, name: &str, seed: u64, method: &str, tables: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = format!(
        "name = \"{name}\"\nmethod = \"{method}\"\nseed = {seed}\n\
         units = {{ angle = \"deg\", length = \"m\" }}\n\
         [robot]\nbuiltin = \"puma560\"\n\
         [start]\nq = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]\n\
         [goal]\nq = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]\n{tables}"
    );
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    f
}
