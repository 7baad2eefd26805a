//! Plots of planning results, drawn with `plotters` into PNG files (or SVG when
//! the path ends in `.svg`):
//!
//! - [`plot_joint_profiles`]: position, velocity, acceleration, torque and power of each joint
//!   against time with the limits as dashed lines (thesis Graphs 3.9 and 3.10);
//! - [`plot_path_profile`]: joint values of an untimed path against configuration index;
//! - [`plot_convergence`]: best objective per generation of each island (thesis Graph 3.8);
//! - [`plot_scene_3d`]: the robot's capsules at start, goal and intermediate configurations,
//!   the obstacles and the tool path, from an oblique and a top viewpoint.
//!
//! Text uses a TrueType font read at run time (the `PUMAGA_PLOT_FONT` environment variable,
//! else DejaVu Sans / Liberation Sans / Arial in the usual system folders). Without a font
//! the plots are drawn without any text; a missing font never makes a plot fail.

use std::cell::Cell;
use std::error::Error as StdError;
use std::path::Path;
use std::sync::OnceLock;

use nalgebra::{Point3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::{kinematics, Error, Model, Result};

pub use pumaga_ga::sampling::Samples;
use pumaga_ga::Limits;

pub use scene::{plot_scene_3d, ScenePlot, ViewPixels};

/// Image size (width, height) in pixels of [`plot_joint_profiles`].
pub const JOINT_PROFILES_SIZE: (u32, u32) = (1100, 1500);
/// Image size of [`plot_path_profile`].
pub const PATH_PROFILE_SIZE: (u32, u32) = (1100, 600);
/// Image size of [`plot_convergence`].
pub const CONVERGENCE_SIZE: (u32, u32) = (1100, 600);
/// Image size of [`plot_scene_3d`] (two square views side by side).
pub const SCENE_SIZE: (u32, u32) = (1800, 950);

/// Environment variable naming the TrueType font file used for text.
pub const FONT_ENV: &str = "PUMAGA_PLOT_FONT";

/// Font files tried, in order, when [`FONT_ENV`] is not set.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

static FONT_OK: OnceLock<bool> = OnceLock::new();

thread_local! {
    static TEXT_OFF: Cell<bool> = const { Cell::new(false) };
}

/// Registers the font once per process (read from [`FONT_ENV`] or the first candidate that
/// parses); returns whether text can be drawn.
fn font_loaded() -> bool {
    *FONT_OK.get_or_init(|| {
        let candidates: Vec<String> = match std::env::var(FONT_ENV) {
            Ok(p) => vec![p],
            Err(_) => FONT_CANDIDATES.iter().map(|s| s.to_string()).collect(),
        };
        for c in candidates {
            let Ok(bytes) = std::fs::read(&c) else {
                continue;
            };
            // The font table of plotters needs 'static bytes; this happens once per process.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
        false
    })
}

/// True when plots on this thread will carry text (a font was found and text is not switched
/// off by [`without_text`]).
pub fn text_available() -> bool {
    !TEXT_OFF.with(|c| c.get()) && font_loaded()
}

/// Runs `f` with text switched off on this thread: the plots it draws have no titles, labels
/// or legend text (what happens anyway when no font is found).
pub fn without_text<R>(f: impl FnOnce() -> R) -> R {
    let old = TEXT_OFF.with(|c| c.replace(true));
    let r = f();
    TEXT_OFF.with(|c| c.set(old));
    r
}

type DrawResult = std::result::Result<(), Box<dyn StdError>>;
type DrawOutcome<T> = std::result::Result<T, Box<dyn StdError>>;

/// Creates the parent folder, picks the backend from the extension (`.svg` → SVG, anything
/// else → PNG), runs `$draw(&root)` and writes the file; plotting errors become `Error::Io`.
macro_rules! render {
    ($path:expr, $size:expr, $draw:expr) => {{
        let path: &Path = $path;
        let res: DrawResult = (|| {
            create_parent_dir(path)?;
            let svg = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
            if svg {
                let mut text = String::new();
                {
                    let root = SVGBackend::with_string(&mut text, $size).into_drawing_area();
                    root.fill(&WHITE)?;
                    $draw(&root)?;
                    root.present()?;
                }
                pumaga_core::fsio::write_atomic_bytes(path, text.as_bytes())?;
            } else {
                // Drawn into a white buffer, then encoded by `write_png`.
                let (w, h) = $size;
                let mut rgb = white_rgb($size);
                {
                    let root = BitMapBackend::with_buffer(&mut rgb, $size).into_drawing_area();
                    $draw(&root)?;
                    root.present()?;
                }
                write_png(path, &rgb, w, h)?;
            }
            Ok(())
        })();
        res.map_err(|e| plot_error(&path.display().to_string(), e))
    }};
}

/// Creates the folder `path` goes into (if it has one).
fn create_parent_dir(path: &Path) -> std::io::Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir),
        _ => Ok(()),
    }
}

/// A plotting failure as the crate's error.
fn plot_error(what: &str, e: Box<dyn StdError>) -> Error {
    Error::Io {
        path: what.to_string(),
        message: format!("plotting failed: {e}"),
    }
}

/// A white 8-bit RGB image of `(w, h)` pixels.
fn white_rgb((w, h): (u32, u32)) -> Vec<u8> {
    vec![255u8; w as usize * h as usize * 3]
}

/// Writes an 8-bit RGB image as PNG (atomically, [`pumaga_core::fsio::write_atomic`]): fast deflate after the Paeth filter, which on plots
/// (flat areas, thin lines) gives files within a few per cent of the adaptive filter's (that
/// tries all five filters on every row) in less time.
fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> DrawResult {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    pumaga_core::fsio::write_atomic(path, |file| {
        PngEncoder::new_with_quality(file, CompressionType::Fast, FilterType::Paeth)
            .write_image(rgb, w, h, image::ColorType::Rgb8)
            .map_err(std::io::Error::other)
    })?;
    Ok(())
}

/// Colour of joint `i` (a ten-colour qualitative palette, repeated).
pub fn joint_color(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

/// Finite (min, max) of the values, widened when degenerate; `None` when there is none.
fn range_of(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    Some(pad_range(lo, hi, 0.05))
}

fn pad_range(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let d = 0.5 * (1.0 + lo.abs()) * 0.1;
        return (lo - d, hi + d);
    }
    (lo - frac * span, hi + frac * span)
}

/// Number of decimals that tick labels of an axis spanning `span` need.
fn decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (1.0 - span.log10().floor()).clamp(0.0, 5.0) as usize
}

/// Tick label with `d` decimals, without a minus sign on zero.
fn fmt_tick(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A legend entry: text, line style, dashed.
type LegendEntry = (String, ShapeStyle, bool);

/// A strip of legend entries (coloured line sample + text) drawn left to right.
fn draw_legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    if !text_available() {
        return Ok(());
    }
    let (w, h) = area.dim_in_pixel();
    let y = h as i32 / 2;
    let style = font(18);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(t, _, _)| {
            area.estimate_text_size(t, &style)
                .map(|(w, _)| w as i32)
                .unwrap_or(8 * t.len() as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|w| w + 40 + 24).sum();
    let mut x = ((w as i32 - total) / 2).max(10);
    for ((text, st, dashed), tw) in entries.iter().zip(widths) {
        if *dashed {
            for k in 0..3 {
                let x0 = x + k * 12;
                area.draw(&PathElement::new(vec![(x0, y), (x0 + 7, y)], *st))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + 32, y)], *st))?;
        }
        area.draw(&Text::new(
            text.clone(),
            (x + 40, y),
            style.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
        ))?;
        x += tw + 40 + 24;
    }
    Ok(())
}

/// Title area on top of `area` (nothing without text); returns the rest.
fn with_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, Box<dyn StdError>>
where
    DB::ErrorType: 'static,
{
    if text_available() {
        Ok(area.titled(title, font(26))?)
    } else {
        Ok(area.clone())
    }
}

// ---------------------------------------------------------------------------------------
// Joint profiles (Graphs 3.9, 3.10)
// ---------------------------------------------------------------------------------------

/// Draws the five stacked panels of a timed trajectory — position, velocity, acceleration,
/// torque and power against time, one colour per joint — with the velocity, acceleration,
/// torque and power limits of `limits` as dashed ±limit lines in the joint's colour (thesis
/// Graphs 3.9 and 3.10). Writes a PNG (SVG for a `.svg` path) of [`JOINT_PROFILES_SIZE`].
pub fn plot_joint_profiles(
    samples: &Samples,
    limits: &Limits,
    path: impl AsRef<Path>,
) -> Result<()> {
    let dof = samples.validate()?;
    limits.validate(dof)?;
    render!(path.as_ref(), JOINT_PROFILES_SIZE, |root| draw_profiles(
        root, samples, limits, dof
    ))
}

fn draw_profiles<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Samples,
    limits: &Limits,
    dof: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let text = text_available();
    let body = with_title(
        root,
        &format!("Joint profiles ({dof} joints, {:.3} s)", s.t[s.t.len() - 1]),
    )?;
    let (legend, body) = body.split_vertically(if text { 40 } else { 0 });
    let mut entries: Vec<LegendEntry> = (0..dof)
        .map(|i| {
            (
                format!("joint {}", i + 1),
                joint_color(i).stroke_width(3),
                false,
            )
        })
        .collect();
    entries.push(("± limit".into(), BLACK.stroke_width(2), true));
    draw_legend_strip(&legend, &entries)?;

    type Panel<'a> = (&'a str, &'a Vec<Vec<f64>>, Option<&'a Vec<f64>>);
    let panels: [Panel; 5] = [
        ("position [rad]", &s.q, None),
        ("velocity [rad/s]", &s.qd, limits.velocity.as_ref()),
        (
            "acceleration [rad/s²]",
            &s.qdd,
            limits.acceleration.as_ref(),
        ),
        ("torque [N·m]", &s.tau, limits.torque.as_ref()),
        ("power [W]", &s.power, limits.power.as_ref()),
    ];
    let areas = body.split_evenly((5, 1));
    let (t0, t1) = (s.t[0], s.t[s.t.len() - 1]);
    let (t0, t1) = if t1 > t0 {
        (t0, t1)
    } else {
        pad_range(t0, t1, 0.0)
    };
    for (k, ((label, rows, lim), area)) in panels.iter().zip(&areas).enumerate() {
        let data = rows.iter().flat_map(|r| r.iter().copied());
        let lim_vals = lim.iter().flat_map(|l| l.iter().flat_map(|&v| [v, -v]));
        let (lo, hi) = range_of(data.chain(lim_vals)).unwrap_or((-1.0, 1.0));
        let last = k == panels.len() - 1;
        let mut cb = ChartBuilder::on(area);
        cb.margin(8).margin_right(25);
        if text {
            cb.x_label_area_size(if last { 45 } else { 25 })
                .y_label_area_size(85);
        }
        let mut chart = cb.build_cartesian_2d(t0..t1, lo..hi)?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(238, 238, 238))
            .max_light_lines(2);
        let (dy, dx) = (decimals(hi - lo), decimals(t1 - t0));
        let fy = move |v: &f64| fmt_tick(*v, dy);
        let fx = move |v: &f64| fmt_tick(*v, dx);
        if text {
            mesh.y_desc(*label)
                .label_style(font(15))
                .axis_desc_style(font(17))
                .y_label_formatter(&fy)
                .x_label_formatter(&fx)
                .x_labels(12);
            if last {
                mesh.x_desc("time [s]");
            }
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw()?;
        if !text {
            chart.draw_series(std::iter::once(Rectangle::new([(t0, lo), (t1, hi)], BLACK)))?;
        }
        if let Some(l) = lim {
            // Joints with equal limits share one line: their dashes alternate (phase-shifted)
            // so that every colour stays visible.
            let px = chart.plotting_area().dim_in_pixel().0.max(1) as f64;
            let dash = 10.0;
            for (i, &v) in l.iter().enumerate() {
                let same: Vec<usize> = (0..l.len())
                    .filter(|&j| (l[j] - v).abs() <= 1e-9 * v.abs().max(1.0))
                    .collect();
                let m = same.len();
                let rank = same.iter().position(|&j| j == i).unwrap_or(0);
                let gap = if m > 1 { dash * (m - 1) as f64 } else { 6.0 };
                let start = t0 + (t1 - t0) * rank as f64 * dash / px;
                for sign in [1.0, -1.0] {
                    chart.draw_series(DashedLineSeries::new(
                        [(start, sign * v), (t1, sign * v)],
                        dash as u32,
                        gap as u32,
                        joint_color(i).stroke_width(2),
                    ))?;
                }
            }
        }
        for i in 0..dof {
            chart.draw_series(LineSeries::new(
                s.t.iter().zip(rows.iter()).map(|(&t, r)| (t, r[i])),
                joint_color(i).stroke_width(2),
            ))?;
        }
    }
    Ok(())
}

/// Draws an untimed path: each joint's value against the configuration index (markers at the
/// configurations, one colour per joint). Writes a PNG (SVG for `.svg`) of
/// [`PATH_PROFILE_SIZE`]. Needs at least one configuration, all of the same length.
pub fn plot_path_profile(q_list: &[Vec<f64>], path: impl AsRef<Path>) -> Result<()> {
    if q_list.is_empty() {
        return Err(Error::invalid(
            "q_list",
            0,
            "need at least one configuration",
        ));
    }
    let dof = q_list[0].len();
    if dof == 0 {
        return Err(Error::invalid("q_list[0]", "[]", "need at least one joint"));
    }
    for (k, q) in q_list.iter().enumerate() {
        pumaga_core::error::check_vector(&format!("q_list[{k}]"), q, dof)?;
    }
    render!(path.as_ref(), PATH_PROFILE_SIZE, |root| draw_path_profile(
        root, q_list, dof
    ))
}

fn draw_path_profile<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    q_list: &[Vec<f64>],
    dof: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let text = text_available();
    let body = with_title(
        root,
        &format!("Path: joint values at {} configurations", q_list.len()),
    )?;
    let (legend, body) = body.split_vertically(if text { 40 } else { 0 });
    let entries: Vec<LegendEntry> = (0..dof)
        .map(|i| {
            (
                format!("joint {}", i + 1),
                joint_color(i).stroke_width(3),
                false,
            )
        })
        .collect();
    draw_legend_strip(&legend, &entries)?;
    let n = q_list.len();
    let (x0, x1) = pad_range(0.0, (n - 1) as f64, 0.02);
    let (lo, hi) = range_of(q_list.iter().flat_map(|q| q.iter().copied())).unwrap_or((-1.0, 1.0));
    let mut cb = ChartBuilder::on(&body);
    cb.margin(10).margin_right(25);
    if text {
        cb.x_label_area_size(50).y_label_area_size(80);
    }
    let mut chart = cb.build_cartesian_2d(x0..x1, lo..hi)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(2);
    let dy = decimals(hi - lo);
    let fy = move |v: &f64| fmt_tick(*v, dy);
    if text {
        mesh.x_desc("configuration index")
            .y_desc("joint value [rad]")
            .label_style(font(15))
            .axis_desc_style(font(17))
            .y_label_formatter(&fy)
            .x_label_formatter(&|v| format!("{v:.0}"));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    if !text {
        chart.draw_series(std::iter::once(Rectangle::new([(x0, lo), (x1, hi)], BLACK)))?;
    }
    let marker = if n <= 60 { 4 } else { 0 };
    for i in 0..dof {
        let c = joint_color(i);
        chart.draw_series(LineSeries::new(
            q_list.iter().enumerate().map(|(k, q)| (k as f64, q[i])),
            c.stroke_width(2),
        ))?;
        if marker > 0 {
            chart.draw_series(
                q_list
                    .iter()
                    .enumerate()
                    .map(|(k, q)| Circle::new((k as f64, q[i]), marker, c.filled())),
            )?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Convergence (Graph 3.8)
// ---------------------------------------------------------------------------------------

/// Draws the best objective per generation of each island (`history[generation][island]`,
/// as in [`pumaga_ga::PlanResult::history`]; thesis Graph 3.8), one colour per island, and the
/// best over all islands in black. Non-finite values (infeasible, `+∞`) are left out.
/// `ylabel` names the objective (with its unit). Writes a PNG (SVG for `.svg`) of
/// [`CONVERGENCE_SIZE`]. Errors on an empty history, rows of different lengths or no finite
/// value at all.
pub fn plot_convergence(history: &[Vec<f64>], path: impl AsRef<Path>, ylabel: &str) -> Result<()> {
    if history.is_empty() {
        return Err(Error::invalid("history", 0, "need at least one generation"));
    }
    let islands = history[0].len();
    if islands == 0 {
        return Err(Error::invalid(
            "history[0]",
            "[]",
            "need at least one island",
        ));
    }
    for (g, row) in history.iter().enumerate() {
        if row.len() != islands {
            return Err(Error::WrongLength {
                field: format!("history[{g}]"),
                expected: islands,
                got: row.len(),
            });
        }
        if let Some((i, v)) = row.iter().enumerate().find(|(_, v)| v.is_nan()) {
            return Err(Error::invalid(format!("history[{g}][{i}]"), v, "is NaN"));
        }
    }
    if !history.iter().flatten().any(|v| v.is_finite()) {
        return Err(Error::invalid(
            "history",
            "",
            "no finite objective value to plot",
        ));
    }
    render!(path.as_ref(), CONVERGENCE_SIZE, |root| draw_convergence(
        root, history, islands, ylabel
    ))
}

fn draw_convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    history: &[Vec<f64>],
    islands: usize,
    ylabel: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let text = text_available();
    let best: Vec<f64> = history
        .iter()
        .map(|r| r.iter().copied().fold(f64::INFINITY, f64::min))
        .collect();
    let final_best = best
        .iter()
        .rev()
        .find(|v| v.is_finite())
        .copied()
        .unwrap_or(f64::NAN);
    let body = with_title(
        root,
        &format!(
            "GA convergence: {islands} island(s), {} generations, best {final_best:.4}",
            history.len()
        ),
    )?;
    let (legend, body) = body.split_vertically(if text { 40 } else { 0 });
    let mut entries: Vec<LegendEntry> = Vec::new();
    if islands <= 12 {
        entries.extend((0..islands).map(|i| {
            (
                format!("island {}", i + 1),
                joint_color(i).stroke_width(2),
                false,
            )
        }));
    } else {
        entries.push((
            format!("islands 1–{islands}"),
            joint_color(0).stroke_width(2),
            false,
        ));
    }
    entries.push(("best of all".into(), BLACK.stroke_width(2), true));
    draw_legend_strip(&legend, &entries)?;

    let g = history.len();
    let (x0, x1) = if g > 1 {
        (0.0, (g - 1) as f64)
    } else {
        (-0.5, 0.5)
    };
    let (lo, hi) = range_of(history.iter().flatten().copied()).unwrap_or((0.0, 1.0));
    let mut cb = ChartBuilder::on(&body);
    cb.margin(10).margin_right(25);
    if text {
        cb.x_label_area_size(50).y_label_area_size(85);
    }
    let mut chart = cb.build_cartesian_2d(x0..x1, lo..hi)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(2);
    let dy = decimals(hi - lo);
    let fy = move |v: &f64| fmt_tick(*v, dy);
    if text {
        mesh.x_desc("generation")
            .y_desc(ylabel)
            .label_style(font(15))
            .axis_desc_style(font(17))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&fy);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    if !text {
        chart.draw_series(std::iter::once(Rectangle::new([(x0, lo), (x1, hi)], BLACK)))?;
    }
    // Runs of finite values (infeasible generations break the line).
    let runs = |vals: Vec<f64>| -> Vec<Vec<(f64, f64)>> {
        let mut out = vec![Vec::new()];
        for (k, v) in vals.into_iter().enumerate() {
            if v.is_finite() {
                out.last_mut().unwrap().push((k as f64, v));
            } else if !out.last().unwrap().is_empty() {
                out.push(Vec::new());
            }
        }
        out.retain(|r| !r.is_empty());
        out
    };
    for i in 0..islands {
        for run in runs(history.iter().map(|r| r[i]).collect()) {
            let c = joint_color(i);
            if run.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(run[0], 3, c.filled())))?;
            } else {
                chart.draw_series(LineSeries::new(run, c.stroke_width(2)))?;
            }
        }
    }
    // The best of all islands: black dashes on top, so that the best island shows through.
    for run in runs(best) {
        if run.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(run[0], 4, BLACK.filled())))?;
        } else {
            chart.draw_series(DashedLineSeries::new(run, 8, 6, BLACK.stroke_width(2)))?;
        }
    }
    Ok(())
}

// After the `render!` macro, which the scene plot uses.
mod scene;
