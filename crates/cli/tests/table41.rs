//! The Table 4.1 comparison (thesis §4.1.6): SQP against the GA solver of the §4.1
//! adjacency sub-problem on Example 1's environments.

use pumaga_ga::trajectory::TrajectoryAdjacencyParams;
use std::path::PathBuf;

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/thesis")
}

/// The full Table 4.1 of the report (seeds 0–4), printed: `cargo test -p pumaga-cli --test table41
/// -- --ignored --nocapture print_table_4_1`.
#[test]
#[ignore]
fn print_table_4_1() {
    let t0 = std::time::Instant::now();
    let rows = pumaga_cli::table41::table_4_1(&scenarios(), &[0, 1, 2, 3, 4]).unwrap();
    println!(
        "{}\nwhole table {:.1} s",
        pumaga_cli::table41::table_4_1_markdown(&rows),
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn table_4_1_counts_are_consistent() {
    let envs = pumaga_cli::table41::environments(&scenarios()).unwrap();
    assert_eq!(envs.len(), 6);
    assert_eq!(envs[5].1.scene.len(), 2);
    let rows = pumaga_cli::table41::table_4_1_on(
        &envs[..1],
        &[0],
        6,
        &TrajectoryAdjacencyParams::default(),
    )
    .unwrap();
    let r = &rows[0];
    assert_eq!(r.problems, 6);
    assert!(
        r.ga.converged <= 6
            && r.sqp.converged <= 6
            && r.common <= r.ga.converged.min(r.sqp.converged)
    );
    assert!(r.ga.converged > 0, "the walk needs GA successes");
    assert!(r.ga.mean_t_pk > 0.0 && r.ga.mean_time > 0.0);
    let md = pumaga_cli::table41::table_4_1_markdown(&rows);
    assert!(md.contains("one sphere") && md.contains("1.4491"), "{md}");
}
