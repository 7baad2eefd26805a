//! `[planner]` tables: any text appended to a valid scenario gives planner parameters or an
//! `Error` naming the key, never a panic or a hang; accepted parameters respect every cap.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pumaga_ga::planner::Method;
use std::path::Path;

/// Thesis Example 1 with one sphere, without planner tables: the input supplies them.
const BASE: &str = "name = \"fuzz\"\nmethod = \"path\"\nseed = 0\n\
units = { angle = \"deg\", length = \"m\" }\n\
[robot]\nbuiltin = \"puma560\"\n\
[start]\nq = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]\n\
[goal]\nq = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]\n\
[[obstacles]]\ntype = \"sphere\"\ncenter = [-0.85, -0.40, 0.50]\nradius = 0.15\n";

fuzz_target!(|data: &[u8]| {
    let Ok(tables) = std::str::from_utf8(data) else {
        return;
    };
    let text = format!("{BASE}{tables}");
    let Ok(scenario) = pumaga_ga::scenario::parse_scenario(&text, "fuzz.toml", Path::new("."))
    else {
        return;
    };
    match scenario.planner_params() {
        Ok(p) => {
            for ga in [&p.path.ga, &p.path.joint.ga, &p.timing.ga, &p.trajectory.ga] {
                assert!(ga.population_size.saturating_mul(ga.islands) <= pumaga_ga::engine::MAX_INDIVIDUALS);
                assert!(ga.max_generations <= pumaga_ga::engine::MAX_GENERATIONS);
            }
        }
        Err(e) => {
            let m = scenario.locate(Method::Path, e).to_string();
            assert!(m.contains("fuzz.toml"), "{m}");
        }
    }
});
