//! Tests of the `plot` module: every function writes a PNG of the documented size, the
//! pictures show what they should (colours of start, goal and tool path in both views, round
//! spheres = equal axis scaling), SVG output, drawing without text, and bad input gives an
//! error (never a panic) and writes no file.

use std::path::{Path, PathBuf};

use pumaga_cli::plot::{self, Samples};
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::{Error, Pose};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::ClampedSpline;
use pumaga_ga::Limits;

fn out_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga_plot_{}_{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario(name: &str) -> pumaga_ga::scenario::Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/thesis")
        .join(name);
    load_scenario(p).unwrap()
}

/// Joint-linear path start → goal with `n` configurations.
fn linear_path(start: &[f64], goal: &[f64], n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            start
                .iter()
                .zip(goal)
                .map(|(a, b)| a + s * (b - a))
                .collect()
        })
        .collect()
}

/// Decodes a PNG and checks its size.
fn read_png(path: &Path, size: (u32, u32)) -> image::RgbImage {
    let bytes = std::fs::read(path).unwrap();
    assert!(bytes.len() > 1000, "{} is nearly empty", path.display());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .unwrap()
        .to_rgb8();
    assert_eq!(img.dimensions(), size);
    img
}

/// Number of pixels in columns `x0..x1`, rows `y0..` satisfying `f`.
fn count(img: &image::RgbImage, x0: u32, x1: u32, y0: u32, f: impl Fn([u8; 3]) -> bool) -> usize {
    let mut n = 0;
    for y in y0..img.height() {
        for x in x0..x1 {
            let p = img.get_pixel(x, y).0;
            if f(p) {
                n += 1;
            }
        }
    }
    n
}

fn greenish(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    g > r + 60 && g > b + 40
}
fn reddish(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    r > g + 100 && r > b + 100
}
fn bluish(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    b > r + 100 && b > g + 80
}
/// The obstacle colour (200, 110, 20).
fn orange(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    (r - 200).abs() < 25 && (g - 110).abs() < 25 && b < 60
}

fn samples_example1() -> (pumaga_ga::scenario::Scenario, Samples) {
    let sc = scenario("example1_sphere3.toml");
    let p = &sc.problem;
    let path = linear_path(&p.start, &p.goal, 9);
    let knots = [&path[0], &path[3], &path[6], &path[8]];
    let spline = ClampedSpline::new(&knots, &[0.5, 0.4, 0.5]).unwrap();
    let s = Samples::from_spline(&p.model, &spline, 120).unwrap();
    (sc, s)
}

#[test]
fn samples_from_spline_are_consistent() {
    let (sc, s) = samples_example1();
    assert_eq!(s.validate().unwrap(), 6);
    assert_eq!(s.t.len(), 120);
    assert!((s.t[119] - 1.4).abs() < 1e-12);
    // Power is τ·q̇ joint by joint; the spline starts and ends at rest at the knots.
    for k in 0..s.t.len() {
        for i in 0..6 {
            assert!((s.power[k][i] - s.tau[k][i] * s.qd[k][i]).abs() < 1e-9);
        }
    }
    for i in 0..6 {
        assert!(s.qd[0][i].abs() < 1e-12 && s.qd[119][i].abs() < 1e-12);
        assert!((s.q[0][i] - sc.problem.start[i]).abs() < 1e-12);
        assert!((s.q[119][i] - sc.problem.goal[i]).abs() < 1e-12);
    }
    // At the first sample the arm is at rest: τ = M(q) q̈ + g(q) (eq. 2.29 with q̇ = 0).
    let model = &sc.problem.model;
    let mut d = pumaga_core::dynamics::Data::new(model);
    let mut g = vec![0.0; 6];
    pumaga_core::dynamics::gravity_torques(model, &mut d, &s.q[0], &mut g).unwrap();
    let mut m = pumaga_core::nalgebra::DMatrix::zeros(6, 6);
    pumaga_core::dynamics::mass_matrix(model, &mut d, &s.q[0], &mut m).unwrap();
    let qdd = pumaga_core::nalgebra::DVector::from_column_slice(&s.qdd[0]);
    let mq = &m * qdd;
    for i in 0..6 {
        let want = mq[i] + g[i];
        assert!((s.tau[0][i] - want).abs() < 1e-8 * (1.0 + want.abs()));
    }
    assert!(
        s.qdd[0].iter().any(|a| a.abs() > 0.1),
        "the test needs q̈ ≠ 0"
    );
}

#[test]
fn joint_profiles_png() {
    let (sc, s) = samples_example1();
    let dir = out_dir("profiles");
    let f = dir.join("profiles.png");
    plot::plot_joint_profiles(&s, &sc.problem.limits, &f).unwrap();
    let img = read_png(&f, plot::JOINT_PROFILES_SIZE);
    // Every joint's colour is drawn.
    for i in 0..6 {
        let c = plot::joint_color(i);
        let c = [c.0, c.1, c.2];
        assert!(count(&img, 0, img.width(), 0, |p| p == c) > 30, "joint {i}");
    }
    // The torque limits are drawn: the picture differs from one without limits.
    let g = dir.join("nolimits.png");
    plot::plot_joint_profiles(&s, &Limits::default(), &g).unwrap();
    let img2 = read_png(&g, plot::JOINT_PROFILES_SIZE);
    assert_ne!(img, img2);
}

#[test]
fn path_profile_png() {
    let sc = scenario("example1_sphere3.toml");
    let path = linear_path(&sc.problem.start, &sc.problem.goal, 30);
    let dir = out_dir("path");
    let f = dir.join("path.png");
    plot::plot_path_profile(&path, &f).unwrap();
    read_png(&f, plot::PATH_PROFILE_SIZE);
    // A single configuration is a valid (degenerate) path.
    plot::plot_path_profile(&path[..1], dir.join("one.png")).unwrap();
    read_png(&dir.join("one.png"), plot::PATH_PROFILE_SIZE);
}

#[test]
fn convergence_png_with_infeasible_generations() {
    let history: Vec<Vec<f64>> = (0..50)
        .map(|g| {
            (0..3)
                .map(|i| {
                    if i == 2 && g < 5 {
                        f64::INFINITY
                    } else {
                        5.0 + i as f64 + 10.0 / (1.0 + g as f64)
                    }
                })
                .collect()
        })
        .collect();
    let dir = out_dir("conv");
    let f = dir.join("conv.png");
    plot::plot_convergence(&history, &f, "d_s [m]").unwrap();
    let img = read_png(&f, plot::CONVERGENCE_SIZE);
    // The black best-of-all line is there.
    assert!(count(&img, 0, img.width(), 0, |p| p == [0, 0, 0]) > 100);
    // One generation, one island.
    plot::plot_convergence(&[vec![1.0]], dir.join("one.png"), "J").unwrap();
    read_png(&dir.join("one.png"), plot::CONVERGENCE_SIZE);
}

#[test]
fn scene_png_shows_start_goal_and_tool_path_in_both_views() {
    let sc = scenario("example1_sphere3.toml");
    let p = &sc.problem;
    let path = linear_path(&p.start, &p.goal, 20);
    let dir = out_dir("scene");
    let f = dir.join("scene.png");
    plot::plot_scene_3d(&p.model, &p.scene, &path, &f).unwrap();
    let img = read_png(&f, plot::SCENE_SIZE);
    let half = img.width() / 2;
    // Below the title and legend strip.
    let top = 110;
    for (x0, x1, view) in [(0, half, "oblique"), (half, img.width(), "top")] {
        assert!(
            count(&img, x0, x1, top, greenish) > 500,
            "start in {view} view"
        );
        assert!(
            count(&img, x0, x1, top, reddish) > 500,
            "goal in {view} view"
        );
        assert!(
            count(&img, x0, x1, top, bluish) > 100,
            "tool path in {view} view"
        );
        assert!(
            count(&img, x0, x1, top, orange) > 100,
            "obstacles in {view} view"
        );
    }
}

#[test]
fn scene_top_view_keeps_spheres_round() {
    // A far sphere makes the scene's extent very unequal along x, y and z: with equal axis
    // scaling its equator is still a circle in the top view.
    let model = puma560();
    let scene = Scene::new(vec![
        Obstacle::sphere(Point3::new(1.6, -0.3, 0.2), 0.25).unwrap()
    ])
    .unwrap();
    let q0 = vec![0.0, -1.2, 0.3, 0.0, 0.5, 0.0];
    let q1 = vec![0.6, -1.0, 0.5, 0.0, 0.3, 0.0];
    let dir = out_dir("round");
    let f = dir.join("round.png");
    plot::plot_scene_3d(&model, &scene, &linear_path(&q0, &q1, 5), &f).unwrap();
    let img = read_png(&f, plot::SCENE_SIZE);
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (u32::MAX, 0, u32::MAX, 0);
    for y in 110..img.height() {
        for x in img.width() / 2..img.width() {
            if orange(img.get_pixel(x, y).0) {
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
            }
        }
    }
    assert!(xmax > xmin + 20, "sphere not found in the top view");
    let (w, h) = ((xmax - xmin) as i64, (ymax - ymin) as i64);
    assert!((w - h).abs() <= 3, "sphere drawn {w} × {h} px");
}

#[test]
fn scene_drawn_in_two_parts_on_two_threads_is_the_same_file() {
    let sc = scenario("example1_sphere1.toml");
    let p = &sc.problem;
    let path = linear_path(&p.start, &p.goal, 12);
    let dir = out_dir("scene_parts");
    let (one, two) = (dir.join("one.png"), dir.join("two.png"));
    plot::plot_scene_3d(&p.model, &p.scene, &path, &one).unwrap();
    let scene = plot::ScenePlot::new(&p.model, &p.scene, &path).unwrap();
    std::thread::scope(|s| {
        let top = s.spawn(|| scene.draw_top_view());
        scene
            .write_png(&two, || top.join().expect("top view thread"))
            .unwrap();
    });
    let a = std::fs::read(&one).unwrap();
    let b = std::fs::read(&two).unwrap();
    assert!(
        a == b,
        "the scene depends on the thread that drew its top view"
    );
    // And the top view is really there: the right half is not blank.
    let img = read_png(&two, plot::SCENE_SIZE);
    let half = img.width() / 2;
    assert!(count(&img, half, img.width(), 110, greenish) > 500);
}

#[test]
fn scene_with_every_obstacle_type_and_svg() {
    let model = puma560();
    let pose = Pose::from_parts(
        Translation3::new(0.5, 0.4, 0.3),
        UnitQuaternion::from_euler_angles(0.2, 0.3, 0.4).to_rotation_matrix(),
    );
    let cube: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                -0.5 + 0.2 * (i & 1) as f64,
                0.5 + 0.2 * ((i >> 1) & 1) as f64,
                0.2 + 0.2 * ((i >> 2) & 1) as f64,
            )
        })
        .collect();
    let scene = Scene::new(vec![
        Obstacle::sphere(Point3::new(0.6, 0.0, 0.5), 0.1).unwrap(),
        Obstacle::capsule(
            Point3::new(0.4, -0.5, 0.0),
            Point3::new(0.4, -0.5, 0.6),
            0.08,
        )
        .unwrap(),
        Obstacle::plate_from_three_points(
            Point3::new(-0.6, -0.6, -0.3),
            Point3::new(0.6, -0.6, -0.3),
            Point3::new(0.6, 0.6, -0.3),
            0.01,
        )
        .unwrap(),
        Obstacle::cuboid(pose, Vector3::new(0.1, 0.05, 0.08)).unwrap(),
        Obstacle::convex_hull(&cube).unwrap(),
        Obstacle::mesh(
            vec![
                Point3::new(-0.3, -0.8, 0.0),
                Point3::new(0.0, -0.8, 0.3),
                Point3::new(0.3, -0.8, 0.0),
            ],
            vec![[0, 1, 2]],
        )
        .unwrap(),
    ])
    .unwrap();
    let q0 = vec![0.0; 6];
    let q1 = vec![1.0, -0.5, 0.5, 0.3, 0.2, 0.1];
    let dir = out_dir("all");
    let f = dir.join("all.png");
    plot::plot_scene_3d(&model, &scene, &linear_path(&q0, &q1, 4), &f).unwrap();
    let img = read_png(&f, plot::SCENE_SIZE);
    assert!(count(&img, 0, img.width() / 2, 110, orange) > 300);
    // A single configuration (start only) is drawn too.
    plot::plot_scene_3d(
        &model,
        &scene,
        std::slice::from_ref(&q0),
        dir.join("single.png"),
    )
    .unwrap();
    read_png(&dir.join("single.png"), plot::SCENE_SIZE);
    // SVG by extension.
    let svg = dir.join("all.svg");
    plot::plot_scene_3d(&model, &scene, &linear_path(&q0, &q1, 4), &svg).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.len() > 1000);
    // Parent folders are created.
    let nested = dir.join("a/b/c.png");
    plot::plot_path_profile(&[q0, q1], &nested).unwrap();
    read_png(&nested, plot::PATH_PROFILE_SIZE);
}

#[test]
fn plots_without_text_still_work() {
    let history = vec![vec![3.0, 4.0], vec![2.0, 3.5], vec![1.5, 3.0]];
    let dir = out_dir("notext");
    let a = dir.join("text.png");
    let b = dir.join("notext.png");
    plot::plot_convergence(&history, &a, "J").unwrap();
    plot::without_text(|| {
        assert!(!plot::text_available());
        plot::plot_convergence(&history, &b, "J").unwrap();
        let (sc, s) = samples_example1();
        plot::plot_joint_profiles(&s, &sc.problem.limits, dir.join("p.png")).unwrap();
        read_png(&dir.join("p.png"), plot::JOINT_PROFILES_SIZE);
        let path = linear_path(&sc.problem.start, &sc.problem.goal, 5);
        plot::plot_scene_3d(
            &sc.problem.model,
            &sc.problem.scene,
            &path,
            dir.join("s.png"),
        )
        .unwrap();
        read_png(&dir.join("s.png"), plot::SCENE_SIZE);
        plot::plot_path_profile(&path, dir.join("q.png")).unwrap();
        read_png(&dir.join("q.png"), plot::PATH_PROFILE_SIZE);
    });
    let ia = read_png(&a, plot::CONVERGENCE_SIZE);
    let ib = read_png(&b, plot::CONVERGENCE_SIZE);
    if plot::text_available() {
        assert_ne!(ia, ib, "text was not drawn");
    }
}

fn assert_invalid(r: pumaga_core::Result<()>, field: &str) {
    match r {
        Err(Error::InvalidInput { field: f, .. }) | Err(Error::WrongLength { field: f, .. }) => {
            assert!(f.starts_with(field), "error names {f}, expected {field}")
        }
        other => panic!("expected an input error naming {field}, got {other:?}"),
    }
}

#[test]
fn bad_input_is_an_error_and_writes_nothing() {
    let dir = out_dir("bad");
    let f = dir.join("x.png");
    // Convergence.
    assert_invalid(plot::plot_convergence(&[], &f, "J"), "history");
    assert_invalid(plot::plot_convergence(&[vec![]], &f, "J"), "history[0]");
    assert_invalid(
        plot::plot_convergence(&[vec![1.0, 2.0], vec![1.0]], &f, "J"),
        "history[1]",
    );
    assert_invalid(
        plot::plot_convergence(&vec![vec![f64::INFINITY]; 3], &f, "J"),
        "history",
    );
    assert_invalid(
        plot::plot_convergence(&[vec![1.0], vec![f64::NAN]], &f, "J"),
        "history[1][0]",
    );
    // Joint profiles.
    let (sc, s) = samples_example1();
    let lim = &sc.problem.limits;
    let mut m = s.clone();
    m.qd.pop();
    assert_invalid(plot::plot_joint_profiles(&m, lim, &f), "samples.qd");
    let mut m = s.clone();
    m.tau[7].pop();
    assert_invalid(plot::plot_joint_profiles(&m, lim, &f), "samples.tau[7]");
    let mut m = s.clone();
    m.power[3][2] = f64::NAN;
    assert!(plot::plot_joint_profiles(&m, lim, &f).is_err());
    let mut m = s.clone();
    m.t.swap(3, 4);
    assert_invalid(plot::plot_joint_profiles(&m, lim, &f), "samples.t");
    assert_invalid(
        plot::plot_joint_profiles(&Samples::default(), lim, &f),
        "samples.t",
    );
    let bad_lim = Limits {
        torque: Some(vec![1.0; 3]),
        ..Limits::default()
    };
    assert_invalid(plot::plot_joint_profiles(&s, &bad_lim, &f), "limits.torque");
    // Paths.
    assert_invalid(plot::plot_path_profile(&[], &f), "q_list");
    assert_invalid(
        plot::plot_path_profile(&[vec![0.0; 6], vec![0.0; 5]], &f),
        "q_list[1]",
    );
    let model = &sc.problem.model;
    let scene = &sc.problem.scene;
    assert_invalid(plot::plot_scene_3d(model, scene, &[], &f), "configs");
    assert_invalid(
        plot::plot_scene_3d(model, scene, &[vec![0.0; 6], vec![0.0; 4]], &f),
        "configs[1]",
    );
    assert!(plot::plot_scene_3d(model, scene, &[vec![f64::INFINITY; 6]], &f).is_err());
    assert_invalid(
        Samples::from_spline(
            model,
            &ClampedSpline::new(&[vec![0.0; 6], vec![1.0; 6]], &[1.0]).unwrap(),
            1,
        )
        .map(|_| ()),
        "n",
    );
    assert!(!f.exists(), "a file was written for bad input");
}

#[test]
fn unwritable_path_is_an_io_error() {
    let dir = out_dir("io");
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"x").unwrap();
    // A path below a regular file cannot be created.
    let r = plot::plot_path_profile(&[vec![0.0, 1.0]], blocker.join("x.png"));
    assert!(matches!(r, Err(Error::Io { .. })), "{r:?}");
}
