//! Workspace discretisation (thesis §2.4.1, eq. 2.39–2.41).
//!
//! The prism whose diagonal joins the start and goal tool points γ4^i, γ4^f (edges parallel to
//! the world axes) is divided into `Pts_x × Pts_y × Pts_z` points with
//! `Pts_a = 1 + ceil(|γ4^f_a − γ4^i_a| / D)` and `Δ_a = (γ4^f_a − γ4^i_a) / (Pts_a − 1)`
//! (eq. 2.39–2.41). `D` is below the smallest obstacle size and the smallest link diameter
//! ([`increment_for`]). Around the prism the grid carries `margin` extra cells per side so
//! that paths can leave the prism to get around obstacles; a flat dimension (start and goal
//! at the same coordinate, e.g. Example 1's equal heights) has `Pts = 1` and the increment
//! `D` is then used for its margin cells. When no path exists the planner enlarges the grid
//! by `k` cells per side ([`Grid::extended`]) and starts again, as the thesis does.
//!
//! Grid points are addressed by an id (`u32`, row-major over the cell indices) or by their
//! integer cell index `[i32; 3]`: the start is cell (0, 0, 0), the goal cell
//! (Pts_x − 1, Pts_y − 1, Pts_z − 1); the increments are signed so that "toward the goal"
//! is +1 along every non-flat axis.

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::{Point3, Vector3};
use pumaga_core::{Error, Model, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the discretisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkspaceParams {
    /// The increment D (metres); `None`: `increment_factor` × min(smallest obstacle size,
    /// smallest link diameter).
    pub increment: Option<f64>,
    /// Factor applied to the smallest size when `increment` is `None` (D must be below it).
    pub increment_factor: f64,
    /// Extra cells around the prism on every side.
    pub margin: usize,
    /// Cells added per side by each extension when no path can be built.
    pub extension_cells: usize,
    /// Number of extensions tried before giving up.
    pub max_extensions: usize,
    /// Upper bound on the number of grid points (refuses absurd grids).
    pub max_points: usize,
}

impl Default for WorkspaceParams {
    fn default() -> Self {
        WorkspaceParams {
            increment: None,
            increment_factor: 0.9,
            margin: 2,
            extension_cells: 2,
            max_extensions: 3,
            max_points: 2_000_000,
        }
    }
}

impl WorkspaceParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.increment {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::invalid("workspace.increment", d, "must be positive"));
            }
        }
        if !(self.increment_factor > 0.0 && self.increment_factor <= 1.0) {
            return Err(Error::invalid(
                "workspace.increment_factor",
                self.increment_factor,
                "must lie in (0, 1]",
            ));
        }
        if self.max_points == 0 {
            return Err(Error::invalid(
                "workspace.max_points",
                0,
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// Characteristic size of an obstacle for the choice of D: the diameter of a sphere or a
/// cylisphere, the shortest edge of a plate (its thickness is a modelling allowance, not a
/// size that a path could slip through), the shortest side of a box, the bounding-sphere
/// diameter of hulls and meshes.
pub fn obstacle_size(o: &Obstacle) -> f64 {
    match o {
        Obstacle::Sphere(s) => 2.0 * s.radius,
        Obstacle::Capsule(c) => 2.0 * c.radius,
        Obstacle::Plate(p) => {
            let c = p.corners();
            let a = (c[1] - c[0]).norm();
            let b = (c[3] - c[0]).norm();
            a.min(b)
        }
        Obstacle::Box(b) => 2.0 * b.half_extents.min(),
        _ => 2.0 * o.bounding_sphere().radius,
    }
}

/// The increment D: `factor` × min(smallest obstacle size ([`obstacle_size`]), smallest link
/// diameter (2 × capsule radius of the model's segments)) (§2.4.1).
pub fn increment_for(model: &Model, scene: &Scene, factor: f64) -> f64 {
    let link = model
        .segments
        .iter()
        .map(|s| 2.0 * s.radius)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let obs = scene
        .obstacles()
        .iter()
        .map(obstacle_size)
        .fold(f64::INFINITY, f64::min);
    let m = link.min(obs);
    let m = if m.is_finite() { m } else { 0.1 };
    factor * m
}

/// The discretised workspace: the prism of eq. 2.39–2.41 plus margin cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// World position of cell (0, 0, 0) = γ4^i (on a flat axis, midway to γ4^f).
    origin: Point3<f64>,
    /// Signed increments Δ (eq. 2.39–2.41); D for a flat axis.
    delta: [f64; 3],
    /// Pts_x, Pts_y, Pts_z of the prism.
    pts: [usize; 3],
    /// Margin cells per side along each axis.
    margin: [usize; 3],
    /// Number of cells along each axis (pts + 2 margin).
    dims: [usize; 3],
    increment: f64,
}

impl Grid {
    /// The grid between the tool points `start` and `goal` with increment `d` and `margin`
    /// cells per side. Errors: non-finite input, `d ≤ 0`, or more than `max_points` points.
    pub fn new(
        start: Point3<f64>,
        goal: Point3<f64>,
        d: f64,
        margin: usize,
        max_points: usize,
    ) -> Result<Grid> {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::invalid("workspace.increment", d, "must be positive"));
        }
        if !start.iter().chain(goal.iter()).all(|v| v.is_finite()) {
            return Err(Error::invalid(
                "tool points",
                format!("{start:?} {goal:?}"),
                "must be finite",
            ));
        }
        let mut delta = [0.0; 3];
        let mut pts = [1usize; 3];
        let mut origin = start;
        for a in 0..3 {
            let span = goal[a] - start[a];
            // An axis spanning less than D/2 is flat: eq. 2.39 would give two layers closer
            // than D (Example 1: 1.75 mm apart). It gets a single layer midway between the
            // two tool points, spaced by D into the margins; C^i and C^f themselves sit
            // within D/4 of that layer (they are the exact end configurations).
            if span.abs() < 0.5 * d {
                pts[a] = 1;
                delta[a] = d;
                origin[a] = 0.5 * (start[a] + goal[a]);
            } else {
                pts[a] = 1 + (span.abs() / d).ceil() as usize;
                delta[a] = span / (pts[a] - 1) as f64;
            }
        }
        let g = Grid {
            origin,
            delta,
            pts,
            margin: [margin; 3],
            dims: [0; 3],
            increment: d,
        };
        g.with_margin([margin; 3], max_points)
    }

    fn with_margin(mut self, margin: [usize; 3], max_points: usize) -> Result<Grid> {
        self.margin = margin;
        self.dims = [0, 1, 2].map(|a| self.pts[a] + 2 * margin[a]);
        let total = self.dims.iter().map(|&x| x as f64).product::<f64>();
        if total > max_points as f64 || total > u32::MAX as f64 {
            return Err(Error::invalid(
                "workspace.max_points",
                format!("{:?} cells", self.dims),
                format!("more than max_points = {max_points} grid points: increase the increment"),
            ));
        }
        Ok(self)
    }

    /// The same prism with `k` more margin cells per side (the thesis' enlargement).
    pub fn extended(&self, k: usize, max_points: usize) -> Result<Grid> {
        let m = [self.margin[0] + k, self.margin[1] + k, self.margin[2] + k];
        self.clone().with_margin(m, max_points)
    }

    /// Pts_x, Pts_y, Pts_z of the prism (eq. 2.39–2.41).
    pub fn prism_points(&self) -> [usize; 3] {
        self.pts
    }

    /// Signed increments (Δx, Δy, Δz).
    pub fn delta(&self) -> [f64; 3] {
        self.delta
    }

    /// The increment D.
    pub fn increment(&self) -> f64 {
        self.increment
    }

    /// Margin cells per side along each axis.
    pub fn margin(&self) -> [usize; 3] {
        self.margin
    }

    /// Cells along each axis, margins included.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Total number of grid points.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Always false (a grid has at least one point).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Id of the cell with integer index `c`, if inside the grid.
    pub fn id(&self, c: [i32; 3]) -> Option<u32> {
        let mut u = [0usize; 3];
        for a in 0..3 {
            let v = c[a] + self.margin[a] as i32;
            if v < 0 || v as usize >= self.dims[a] {
                return None;
            }
            u[a] = v as usize;
        }
        Some(((u[0] * self.dims[1] + u[1]) * self.dims[2] + u[2]) as u32)
    }

    /// Integer cell index of grid point `id`.
    pub fn cell(&self, id: u32) -> [i32; 3] {
        let id = id as usize;
        let z = id % self.dims[2];
        let y = (id / self.dims[2]) % self.dims[1];
        let x = id / (self.dims[1] * self.dims[2]);
        [
            x as i32 - self.margin[0] as i32,
            y as i32 - self.margin[1] as i32,
            z as i32 - self.margin[2] as i32,
        ]
    }

    /// World position of the cell index `c`.
    pub fn position_of_cell(&self, c: [i32; 3]) -> Point3<f64> {
        self.origin
            + Vector3::new(
                c[0] as f64 * self.delta[0],
                c[1] as f64 * self.delta[1],
                c[2] as f64 * self.delta[2],
            )
    }

    /// World position of grid point `id`.
    pub fn position(&self, id: u32) -> Point3<f64> {
        self.position_of_cell(self.cell(id))
    }

    /// Cell index of the goal.
    pub fn goal_cell(&self) -> [i32; 3] {
        [
            self.pts[0] as i32 - 1,
            self.pts[1] as i32 - 1,
            self.pts[2] as i32 - 1,
        ]
    }

    /// Id of the start point (γ4^i).
    pub fn start_id(&self) -> u32 {
        self.id([0, 0, 0]).expect("start inside")
    }

    /// Id of the goal point (γ4^f).
    pub fn goal_id(&self) -> u32 {
        self.id(self.goal_cell()).expect("goal inside")
    }

    /// Progress of cell `c` along the prism diagonal: the projection of its position onto
    /// the segment from the start to the goal grid point, in [0, 1] (0 at the start, 1 at the
    /// goal); used to interpolate the tool orientation.
    pub fn progress(&self, c: [i32; 3]) -> f64 {
        let a = self.position_of_cell([0, 0, 0]);
        let b = self.position_of_cell(self.goal_cell());
        let ab = b - a;
        let l2 = ab.norm_squared();
        if l2 == 0.0 {
            return 1.0;
        }
        ((self.position_of_cell(c) - a).dot(&ab) / l2).clamp(0.0, 1.0)
    }

    /// Pushes the neighbours of grid point `id` (the 26-neighbourhood, one increment along
    /// each axis at most, clipped to the grid) onto `out` as `(id, goal_ward)`; `goal_ward`
    /// marks the thesis' directions X, Y, Z, XY, XZ, YZ, XYZ toward the goal (every changed
    /// coordinate moves toward the goal coordinate). Fixed order.
    pub fn neighbours(&self, id: u32, out: &mut Vec<(u32, bool)>) {
        let c = self.cell(id);
        let g = self.goal_cell();
        let sign = [
            (g[0] - c[0]).signum(),
            (g[1] - c[1]).signum(),
            (g[2] - c[2]).signum(),
        ];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if dx == 0 && dy == 0 && dz == 0 {
                        continue;
                    }
                    let d = [dx, dy, dz];
                    let Some(n) = self.id([c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    let goal_ward = (0..3).all(|a| d[a] == 0 || d[a] == sign[a]);
                    out.push((n, goal_ward));
                }
            }
        }
    }

    /// True when the step a → b is one of the goal-ward directions of [`Grid::neighbours`].
    pub fn is_goal_ward(&self, a: u32, b: u32) -> bool {
        let (ca, cb, g) = (self.cell(a), self.cell(b), self.goal_cell());
        (0..3).all(|k| {
            let d = cb[k] - ca[k];
            d == 0 || d == (g[k] - ca[k]).signum()
        })
    }

    /// True when the cells `a` and `b` are distinct neighbours (Chebyshev distance 1).
    pub fn adjacent(&self, a: u32, b: u32) -> bool {
        let (ca, cb) = (self.cell(a), self.cell(b));
        a != b && (0..3).all(|k| (ca[k] - cb[k]).abs() <= 1)
    }
}
