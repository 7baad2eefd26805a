//! Demo of the `plot` module on real data: thesis Example 1 (3 spheres) with a joint-linear
//! start → goal path (it may collide: only a demo), a fake GA history and a clamped spline
//! through a few configurations with RNEA torques. Writes PNGs (and one SVG) to
//! `target/plot_demo/` (`target/plot_demo/<name>/` for another scenario file).
//!
//! Run: `cargo run -p pumaga-ga --example plot_demo [scenario.toml]`

use pumaga_cli::plot::{self, Samples};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::ClampedSpline;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let arg = std::env::args().nth(1).map(PathBuf::from);
    let file = arg
        .clone()
        .unwrap_or_else(|| root.join("scenarios/thesis/example1_sphere3.toml"));
    // Another scenario's pictures go to a folder named after it.
    let mut out = root.join("target/plot_demo");
    if let Some(stem) = arg.as_ref().and_then(|a| a.file_stem()) {
        out = out.join(stem);
    }
    std::fs::create_dir_all(&out)?;
    let sc = load_scenario(&file)?;
    let p = &sc.problem;
    println!("scenario: {} ({} obstacles)", sc.name, p.scene.len());
    println!("text available: {}", plot::text_available());

    // Joint-linear path start → goal.
    let n = 25;
    let path: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            p.start
                .iter()
                .zip(&p.goal)
                .map(|(a, b)| a + s * (b - a))
                .collect()
        })
        .collect();
    plot::plot_path_profile(&path, out.join("path_profile.png"))?;
    plot::plot_scene_3d(&p.model, &p.scene, &path, out.join("scene.png"))?;
    plot::plot_scene_3d(&p.model, &p.scene, &path, out.join("scene.svg"))?;

    // Fake GA history: 4 islands converging to different levels, one infeasible at first.
    let history: Vec<Vec<f64>> = (0..200)
        .map(|g| {
            let g = g as f64;
            (0..4)
                .map(|i| {
                    let i = i as f64;
                    if i == 3.0 && g < 15.0 {
                        f64::INFINITY
                    } else {
                        4.16 + 0.05 * i + (2.0 + i) * (-g / (25.0 + 10.0 * i)).exp()
                    }
                })
                .collect()
        })
        .collect();
    plot::plot_convergence(&history, out.join("convergence.png"), "path length d_s [m]")?;

    // Clamped spline through 5 configurations of the path with RNEA torques.
    let knots: Vec<&Vec<f64>> = [0, 6, 12, 18, 24].iter().map(|&k| &path[k]).collect();
    let spline = ClampedSpline::new(&knots, &[0.5, 0.4, 0.4, 0.5])?;
    let samples = Samples::from_spline(&p.model, &spline, 300)?;
    plot::plot_joint_profiles(&samples, &p.limits, out.join("joint_profiles.png"))?;
    plot::without_text(|| {
        plot::plot_convergence(&history, out.join("convergence_notext.png"), "")
    })?;
    println!("wrote {}", out.display());
    Ok(())
}
