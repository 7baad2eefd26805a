//! The 3-D scene plot: the robot's capsules at start, goal and intermediate configurations,
//! the obstacles as wireframes and the tool path, from an oblique and a top viewpoint.

use super::*;

/// A polyline in world coordinates with its style.
struct Stroke {
    pts: Vec<Point3<f64>>,
    style: ShapeStyle,
}

/// A filled polygon in world coordinates.
struct Fill {
    pts: Vec<Point3<f64>>,
    color: RGBAColor,
}

const OBSTACLE_COLOR: RGBColor = RGBColor(200, 110, 20);
const TOOL_COLOR: RGBColor = RGBColor(20, 60, 220);
const START_COLOR: RGBColor = RGBColor(0, 160, 60);
const GOAL_COLOR: RGBColor = RGBColor(210, 20, 20);

/// A circle of radius `r` around `c` in the plane spanned by the unit vectors `u`, `v`
/// (closed polyline of `n + 1` points), restricted to the angles [a0, a1].
fn arc(
    c: &Point3<f64>,
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    r: f64,
    a0: f64,
    a1: f64,
    n: usize,
) -> Vec<Point3<f64>> {
    (0..=n)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f64 / n as f64;
            c + r * (a.cos() * u + a.sin() * v)
        })
        .collect()
}

/// Two unit vectors perpendicular to `d` and to each other.
fn perpendiculars(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let d = d.normalize();
    let helper = if d.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = d.cross(&helper).normalize();
    (u, d.cross(&u))
}

/// Wireframe of an obstacle.
fn obstacle_wireframe(o: &Obstacle, strokes: &mut Vec<Stroke>, fills: &mut Vec<Fill>) {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let style = OBSTACLE_COLOR.stroke_width(1);
    let bold = OBSTACLE_COLOR.stroke_width(2);
    let (ex, ey, ez) = (Vector3::x(), Vector3::y(), Vector3::z());
    match o {
        Obstacle::Sphere(s) => {
            let c = s.center;
            let r = s.radius;
            // Latitude circles and meridians.
            for k in 1..6 {
                let lat = -FRAC_PI_2 + PI * k as f64 / 6.0;
                let cc = c + r * lat.sin() * ez;
                let st = if k == 3 { bold } else { style };
                strokes.push(Stroke {
                    pts: arc(&cc, &ex, &ey, r * lat.cos(), 0.0, TAU, 48),
                    style: st,
                });
            }
            for k in 0..6 {
                let a = PI * k as f64 / 6.0;
                let u = a.cos() * ex + a.sin() * ey;
                strokes.push(Stroke {
                    pts: arc(&c, &u, &ez, r, 0.0, TAU, 48),
                    style,
                });
            }
        }
        Obstacle::Cylinder(cyl) => {
            // Rings along the axis (the end faces bold) and eight generators.
            let (a, b) = cyl.ends();
            let d = b - a;
            let (u, v) = perpendiculars(&cyl.axis);
            for k in 0..=4 {
                let c = a + d * (k as f64 / 4.0);
                strokes.push(Stroke {
                    pts: arc(&c, &u, &v, cyl.radius, 0.0, TAU, 40),
                    style: if k == 0 || k == 4 { bold } else { style },
                });
            }
            for k in 0..8 {
                let t = TAU * k as f64 / 8.0;
                let dir = t.cos() * u + t.sin() * v;
                strokes.push(Stroke {
                    pts: vec![a + cyl.radius * dir, b + cyl.radius * dir],
                    style,
                });
            }
        }
        Obstacle::Capsule(cap) => {
            let d = cap.b - cap.a;
            let len = d.norm();
            let r = cap.radius;
            let (u, v) = if len > 1e-12 {
                perpendiculars(&d)
            } else {
                (ex, ey)
            };
            let w = if len > 1e-12 { d / len } else { ez };
            for k in 0..=4 {
                let c = cap.a + d * (k as f64 / 4.0);
                strokes.push(Stroke {
                    pts: arc(&c, &u, &v, r, 0.0, TAU, 40),
                    style: if k == 0 || k == 4 { bold } else { style },
                });
            }
            for k in 0..8 {
                let a = TAU * k as f64 / 8.0;
                let dir = a.cos() * u + a.sin() * v;
                strokes.push(Stroke {
                    pts: vec![cap.a + r * dir, cap.b + r * dir],
                    style,
                });
                // Hemispherical caps: meridian arcs.
                strokes.push(Stroke {
                    pts: arc(&cap.b, &dir, &w, r, 0.0, FRAC_PI_2, 12),
                    style,
                });
                strokes.push(Stroke {
                    pts: arc(&cap.a, &dir, &(-w), r, 0.0, FRAC_PI_2, 12),
                    style,
                });
            }
        }
        Obstacle::Plate(p) => {
            let c = p.corners();
            let mut outline = c.to_vec();
            outline.push(c[0]);
            fills.push(Fill {
                pts: c.to_vec(),
                color: OBSTACLE_COLOR.mix(0.25),
            });
            strokes.push(Stroke {
                pts: outline,
                style: OBSTACLE_COLOR.stroke_width(2),
            });
        }
        Obstacle::Box(b) => {
            let h = b.half_extents;
            let corner = |i: usize| -> Point3<f64> {
                let s = |bit: usize| if i & bit != 0 { 1.0 } else { -1.0 };
                b.pose * Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
            };
            for i in 0..8 {
                for bit in [1, 2, 4] {
                    if i & bit == 0 {
                        strokes.push(Stroke {
                            pts: vec![corner(i), corner(i | bit)],
                            style: bold,
                        });
                    }
                }
            }
        }
        Obstacle::ConvexHull(h) => {
            let pts = h.shape().points();
            for e in h.shape().edges() {
                let (a, b) = (e.vertices[0] as usize, e.vertices[1] as usize);
                if a < pts.len() && b < pts.len() {
                    strokes.push(Stroke {
                        pts: vec![pts[a], pts[b]],
                        style,
                    });
                }
            }
        }
        Obstacle::Mesh(m) => {
            let v = m.shape().vertices();
            for t in m.shape().indices() {
                let p: Vec<Point3<f64>> = t
                    .iter()
                    .chain(std::iter::once(&t[0]))
                    .filter_map(|&i| v.get(i as usize).copied())
                    .collect();
                strokes.push(Stroke { pts: p, style });
            }
        }
    }
}

/// Draws the robot (its capsule segments as thick lines of the capsule's diameter, joints as
/// dots) at the first configuration (start, green), the last (goal, red) and up to five
/// intermediate ones (grey, fading towards the start), the obstacles as wireframes (plates as
/// translucent quads), and the tool point over all configurations (blue), in an oblique and
/// a top view side by side, both with equal scaling of the three axes (metres). Writes a PNG
/// (SVG for `.svg`) of [`SCENE_SIZE`]. Errors when `configs` is empty or a configuration has
/// the wrong length or non-finite values.
pub fn plot_scene_3d(
    model: &Model,
    scene: &Scene,
    configs: &[Vec<f64>],
    path: impl AsRef<Path>,
) -> Result<()> {
    let plot = ScenePlot::new(model, scene, configs)?;
    let path = path.as_ref();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        let (model, robot, cube) = (plot.model, &plot.robot, &plot.cube);
        return render!(path, SCENE_SIZE, |root| draw_scene(
            root, model, robot, cube
        ));
    }
    plot.write_png(path, || plot.draw_top_view())
}

/// The figure of [`plot_scene_3d`], prepared for drawing in two parts: the top view (the
/// right half) on its own, so that another thread can draw it, and the rest with the PNG
/// file ([`ScenePlot::write_png`]). [`plot_scene_3d`] draws its PNG this way too, so the
/// file does not depend on the thread that drew the top view.
pub struct ScenePlot<'m> {
    model: &'m Model,
    robot: RobotDrawing,
    cube: Cube,
}

/// The top view of a [`ScenePlot`], drawn (RGB, 8 bits, `w` × `h` pixels).
pub struct ViewPixels {
    rgb: Vec<u8>,
    w: u32,
    h: u32,
}

impl<'m> ScenePlot<'m> {
    /// Prepares the figure of `configs` (errors as [`plot_scene_3d`]).
    pub fn new(model: &'m Model, scene: &Scene, configs: &[Vec<f64>]) -> Result<Self> {
        if configs.is_empty() {
            return Err(Error::invalid(
                "configs",
                0,
                "need at least one configuration",
            ));
        }
        let mut data = kinematics::Data::new(model);
        // World points of every configuration, and the tool point.
        let mut frames: Vec<Vec<Point3<f64>>> = Vec::with_capacity(configs.len());
        let mut tool: Vec<Point3<f64>> = Vec::with_capacity(configs.len());
        for (k, q) in configs.iter().enumerate() {
            pumaga_core::error::check_vector(&format!("configs[{k}]"), q, model.dof())?;
            kinematics::forward(model, &mut data, q)?;
            frames.push(data.points.clone());
            tool.push(kinematics::tool_point(&data));
        }
        let n = configs.len();
        // Which configurations to draw: intermediates first (back), then start and goal.
        let mut shown: Vec<(usize, RGBAColor, f64)> = Vec::new();
        if n > 2 {
            let m = (n - 2).min(5);
            for j in 0..m {
                let k = 1 + ((j + 1) * (n - 1)) / (m + 1);
                let k = k.clamp(1, n - 2);
                if shown.iter().any(|s| s.0 == k) {
                    continue;
                }
                // Fading: light near the start, darker towards the goal.
                let f = (j + 1) as f64 / (m + 1) as f64;
                let g = (200.0 - 90.0 * f) as u8;
                shown.push((k, RGBColor(g, g, g).mix(0.55), 0.8));
            }
        }
        shown.push((0, START_COLOR.mix(0.85), 1.0));
        if n > 1 {
            shown.push((n - 1, GOAL_COLOR.mix(0.85), 1.0));
        }

        let mut strokes = Vec::new();
        let mut fills = Vec::new();
        for o in scene.obstacles() {
            obstacle_wireframe(o, &mut strokes, &mut fills);
        }

        // Bounding cube of everything drawn (the base origin included).
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        let mut grow = |p: &Point3<f64>, r: f64| {
            for a in 0..3 {
                if p[a].is_finite() {
                    lo[a] = lo[a].min(p[a] - r);
                    hi[a] = hi[a].max(p[a] + r);
                }
            }
        };
        grow(&Point3::from(model.base.translation.vector), 0.0);
        for pts in &frames {
            for seg in &model.segments {
                grow(&pts[seg.a], seg.radius);
                grow(&pts[seg.b], seg.radius);
            }
            for p in pts {
                grow(p, 0.0);
            }
        }
        for p in &tool {
            grow(p, 0.0);
        }
        for s in &strokes {
            for p in &s.pts {
                grow(p, 0.0);
            }
        }
        for f in &fills {
            for p in &f.pts {
                grow(p, 0.0);
            }
        }
        let center = (lo + hi) / 2.0;
        let half = ((hi - lo).max() / 2.0).max(0.05) * 1.08;
        let cube = Cube {
            lo: center - Vector3::repeat(half),
            hi: center + Vector3::repeat(half),
        };
        Ok(ScenePlot {
            model,
            robot: RobotDrawing {
                frames,
                tool,
                shown,
                strokes,
                fills,
            },
            cube,
        })
    }

    /// Size of the top view in the figure: the layout of the title and legend, computed on
    /// a drawing that keeps nothing.
    fn top_view_size(&self) -> DrawOutcome<(u32, u32)> {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, SCENE_SIZE).into_drawing_area();
        let views = draw_scene_header(&root, self.model, &self.robot)?;
        Ok(views[1].dim_in_pixel())
    }

    /// Draws the top view alone (may run on another thread than [`ScenePlot::write_png`]).
    pub fn draw_top_view(&self) -> Result<ViewPixels> {
        let res: DrawOutcome<ViewPixels> = (|| {
            let (w, h) = self.top_view_size()?;
            let mut rgb = white_rgb((w, h));
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw_scene_view(&root, self.model, &self.robot, &self.cube, 1)?;
                root.present()?;
            }
            Ok(ViewPixels { rgb, w, h })
        })();
        res.map_err(|e| plot_error("scene top view", e))
    }

    /// Draws the title, legend and oblique view, places the top view that `top` returns
    /// and writes the figure to `path` as PNG.
    pub fn write_png(&self, path: &Path, top: impl FnOnce() -> Result<ViewPixels>) -> Result<()> {
        let res: DrawResult = (|| {
            create_parent_dir(path)?;
            let (w, h) = SCENE_SIZE;
            let mut rgb = white_rgb(SCENE_SIZE);
            // Where the top view goes, and its size.
            let ((x, y), size) = {
                let root = BitMapBackend::with_buffer(&mut rgb, SCENE_SIZE).into_drawing_area();
                let views = draw_scene_header(&root, self.model, &self.robot)?;
                draw_scene_view(&views[0], self.model, &self.robot, &self.cube, 0)?;
                root.present()?;
                (views[1].get_base_pixel(), views[1].dim_in_pixel())
            };
            let v = top()?;
            let (x, y) = (x.max(0) as usize, y.max(0) as usize);
            if (v.w, v.h) != size || x + v.w as usize > w as usize || y + v.h as usize > h as usize
            {
                return Err("top view does not fit the figure".into());
            }
            let row = v.w as usize * 3;
            for (j, src) in v.rgb.chunks_exact(row).enumerate() {
                let at = ((y + j) * w as usize + x) * 3;
                rgb[at..at + row].copy_from_slice(src);
            }
            write_png(path, &rgb, w, h)
        })();
        res.map_err(|e| plot_error(&path.display().to_string(), e))
    }
}

struct Cube {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

struct RobotDrawing {
    frames: Vec<Vec<Point3<f64>>>,
    tool: Vec<Point3<f64>>,
    /// (configuration index, colour, width factor).
    shown: Vec<(usize, RGBAColor, f64)>,
    strokes: Vec<Stroke>,
    fills: Vec<Fill>,
}

fn draw_scene<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    model: &Model,
    r: &RobotDrawing,
    cube: &Cube,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let views = draw_scene_header(root, model, r)?;
    for (k, area) in views.iter().enumerate() {
        draw_scene_view(area, model, r, cube, k)?;
    }
    Ok(())
}

/// (title, yaw, pitch, scale) of the scene's two views in plotters' projection (its Y axis
/// is vertical).
const SCENE_VIEWS: [(&str, f64, f64, f64); 2] = [
    ("oblique view", 0.75, 0.45, 0.8),
    ("top view (from +z)", 0.0, std::f64::consts::FRAC_PI_2, 0.95),
];

/// View `k` of [`SCENE_VIEWS`] in `area`.
fn draw_scene_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    model: &Model,
    r: &RobotDrawing,
    cube: &Cube,
    k: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (title, yaw, pitch, scale) = SCENE_VIEWS[k];
    draw_view(area, model, r, cube, title, yaw, pitch, scale, k == 1)
}

/// The scene's title and legend; returns the areas of its two views.
fn draw_scene_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    model: &Model,
    r: &RobotDrawing,
) -> DrawOutcome<Vec<DrawingArea<DB, Shift>>>
where
    DB::ErrorType: 'static,
{
    let text = text_available();
    let body = with_title(
        root,
        &format!(
            "{}: {} configurations (start green, goal red), tool path blue",
            model.name,
            r.frames.len()
        ),
    )?;
    let (legend, body) = body.split_vertically(if text { 40 } else { 0 });
    let mut entries = vec![
        ("start".to_string(), START_COLOR.stroke_width(6), false),
        ("goal".to_string(), GOAL_COLOR.stroke_width(6), false),
    ];
    if r.shown.len() > 2 {
        entries.push((
            "intermediate".to_string(),
            RGBColor(150, 150, 150).stroke_width(6),
            false,
        ));
    }
    entries.push(("tool path".to_string(), TOOL_COLOR.stroke_width(3), false));
    if !r.strokes.is_empty() {
        entries.push((
            "obstacles".to_string(),
            OBSTACLE_COLOR.stroke_width(2),
            false,
        ));
    }
    draw_legend_strip(&legend, &entries)?;
    Ok(body.split_evenly((1, 2)))
}

#[allow(clippy::too_many_arguments)]
fn draw_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    model: &Model,
    r: &RobotDrawing,
    cube: &Cube,
    title: &str,
    yaw: f64,
    pitch: f64,
    scale: f64,
    top: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let text = text_available();
    // World (x, y, z) → plotters (X, Y, Z) = (x, z, −y): Y up, right-handed on screen.
    let map = |p: &Point3<f64>| (p.x, p.z, -p.y);
    let (lo, hi) = (cube.lo, cube.hi);
    let mut cb = ChartBuilder::on(area);
    cb.margin(20);
    if text {
        cb.caption(title, font(20));
    }
    let mut chart = cb.build_cartesian_3d(lo.x..hi.x, lo.z..hi.z, -hi.y..-lo.y)?;
    chart.with_projection(|mut pb| {
        pb.yaw = yaw;
        pb.pitch = pitch;
        pb.scale = scale;
        pb.into_matrix()
    });
    {
        let mut axes = chart.configure_axes();
        axes.light_grid_style(RGBColor(230, 230, 230))
            .bold_grid_style(RGBColor(200, 200, 200))
            .axis_panel_style(RGBColor(248, 248, 248))
            .max_light_lines(3);
        let neg = |v: &f64| fmt_tick(-v, 1);
        let pos = |v: &f64| fmt_tick(*v, 1);
        if text {
            axes.label_style(font(14))
                .x_formatter(&pos)
                .y_formatter(&pos)
                .z_formatter(&neg)
                .x_labels(6)
                .y_labels(if top { 0 } else { 6 })
                .z_labels(6);
        } else {
            axes.x_labels(0).y_labels(0).z_labels(0);
        }
        axes.draw()?;
    }
    if text {
        // Axis names next to the tick labels (placed for the two fixed viewpoints).
        let st = font(17);
        let l = hi.x - lo.x;
        let mid = (lo + hi) / 2.0;
        let names: Vec<(&str, Point3<f64>)> = if top {
            vec![
                ("x [m]", Point3::new(hi.x, hi.y + 0.07 * l, lo.z)),
                ("y [m]", Point3::new(lo.x - 0.14 * l, hi.y + 0.07 * l, lo.z)),
            ]
        } else {
            vec![
                // Beyond the tick labels, outward from the middle of the labelled edges.
                ("x [m]", Point3::new(mid.x, lo.y - 0.2 * l, lo.z)),
                ("y [m]", Point3::new(hi.x + 0.2 * l, mid.y, lo.z)),
                ("z [m]", Point3::new(lo.x, lo.y, hi.z)),
            ]
        };
        for (name, p) in names {
            chart.draw_series(std::iter::once(Text::new(name, map(&p), st.clone())))?;
        }
    }
    // Pixels per metre, to draw capsules with their real thickness.
    let (w, h) = area.dim_in_pixel();
    let px_per_m = 0.8 * (w.min(h) as f64) * scale / (hi.x - lo.x);

    for f in &r.fills {
        chart.draw_series(std::iter::once(Polygon::new(
            f.pts.iter().map(map).collect::<Vec<_>>(),
            f.color.filled(),
        )))?;
    }
    for s in &r.strokes {
        chart.draw_series(std::iter::once(PathElement::new(
            s.pts.iter().map(map).collect::<Vec<_>>(),
            s.style,
        )))?;
    }
    for &(k, color, wf) in &r.shown {
        let pts = &r.frames[k];
        for seg in &model.segments {
            let width = (2.0 * seg.radius * px_per_m * wf).clamp(2.0, 40.0) as u32;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![map(&pts[seg.a]), map(&pts[seg.b])],
                color.stroke_width(width),
            )))?;
        }
        for seg in &model.segments {
            for p in [seg.a, seg.b] {
                chart.draw_series(std::iter::once(Circle::new(
                    map(&pts[p]),
                    3,
                    BLACK.mix(0.6).filled(),
                )))?;
            }
        }
    }
    chart.draw_series(std::iter::once(PathElement::new(
        r.tool.iter().map(map).collect::<Vec<_>>(),
        TOOL_COLOR.stroke_width(3),
    )))?;
    if let (Some(a), Some(b)) = (r.tool.first(), r.tool.last()) {
        chart.draw_series([
            Circle::new(map(a), 6, START_COLOR.filled()),
            Circle::new(map(b), 6, GOAL_COLOR.filled()),
        ])?;
    }
    Ok(())
}
