//! The Puma 560 of the thesis at Example 1's start configuration (Table 3.1): forward
//! kinematics of every significant and interesting point, all closed-form IK branches of
//! its tool pose, gravity torques, the mass matrix and the clearance to Example 1's three
//! spheres.
//!
//! Run: `cargo run --release -p pumaga-core --example puma560`

use pumaga_core::collision;
use pumaga_core::dynamics;
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::ik::PumaIk;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{DMatrix, Point3};
use pumaga_core::robots::puma560;

fn main() -> Result<(), pumaga_core::Error> {
    let deg = std::f64::consts::PI / 180.0;
    let model = puma560();
    let q: Vec<f64> = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]
        .iter()
        .map(|d| d * deg)
        .collect();
    println!("Puma 560 at Example 1's start configuration (deg): 59.09 -145.38 13.03 1.13 31.68 0");

    let mut kd = Data::new(&model);
    kinematics::forward(&model, &mut kd, &q)?;
    println!("\nSignificant and interesting points (m, frame 0):");
    for (p, w) in model.points.iter().zip(&kd.points) {
        println!("  {:>3}  ({:+.5}, {:+.5}, {:+.5})", p.name, w.x, w.y, w.z);
    }

    let ik = PumaIk::new(&model)?;
    let branches = ik.branches(&kd.tool, &q)?;
    println!("\nClosed-form IK of that tool pose, all eight branches (deg):");
    for b in branches.branches.iter() {
        let d: Vec<String> = b.q.iter().map(|v| format!("{:8.2}", v / deg)).collect();
        println!(
            "  branch {}: {}  {}",
            b.index,
            d.join(" "),
            if b.within_limits {
                "within limits"
            } else {
                "outside limits"
            }
        );
    }
    let sols = ik.solve(&kd.tool, &q)?;
    let err: f64 = sols
        .best()
        .iter()
        .zip(&q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("  nearest valid branch differs from q by {err:.2e} rad");

    let mut dd = dynamics::Data::new(&model);
    let mut tau = vec![0.0; 6];
    dynamics::gravity_torques(&model, &mut dd, &q, &mut tau)?;
    println!(
        "\nGravity torques (N·m): {}",
        tau.iter()
            .map(|t| format!("{t:.5}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!("  (DESIGN.md check value: 0, 76.551, 19.621, -0.00153, 0.19701, 0)");
    let mut mm = DMatrix::zeros(6, 6);
    dynamics::mass_matrix(&model, &mut dd, &q, &mut mm)?;
    println!("Mass matrix (kg·m²):{mm:.4}");

    let scene = Scene::new(vec![
        Obstacle::sphere(Point3::new(-0.85, -0.40, 0.50), 0.15)?,
        Obstacle::sphere(Point3::new(-0.75, 0.00, 0.50), 0.15)?,
        Obstacle::sphere(Point3::new(-0.60, 0.20, 0.30), 0.15)?,
    ])?;
    let c = collision::clearance(&model, &kd, &scene);
    println!(
        "Clearance to Example 1's three spheres: {:.4} m (segment {}, sphere {})",
        c.distance, c.segment, c.obstacle
    );
    Ok(())
}
