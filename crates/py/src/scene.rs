//! `pumaga.Scene`: obstacles and collision queries of a robot against them.

use crate::convert::{
    arg_err, array1, array2, configs, detached, dict_items, guard, matrix, point3, rename_field,
    to_py_err, type_err, vec3, DictReader,
};
use crate::robot::Robot;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::geometry::{BoxObstacle, Capsule, Obstacle, Plate, Scene as CoreScene, Sphere};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Point3, Translation3};
use pumaga_core::robot_file::{rotation_from_rpy, rpy_from_rotation};
use pumaga_core::{Error, Pose};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Default half thickness e_p of a plate, m (the thesis scenarios use 0.01 m).
pub const DEFAULT_HALF_THICKNESS: f64 = 0.01;

/// A set of obstacles (thesis §2.5: spheres, cylispheres, plates; plus boxes, convex hulls
/// and triangle meshes). Immutable. Obstacle indices follow the order spheres, capsules,
/// plates, boxes, meshes, convex hulls, each in the order given.
#[pyclass(module = "pumaga", frozen)]
pub struct Scene {
    pub(crate) scene: CoreScene,
}

fn p3(v: &[f64]) -> Point3<f64> {
    Point3::new(v[0], v[1], v[2])
}

fn sphere_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    let push = |out: &mut Vec<Obstacle>, i: usize, s: Sphere| -> PyResult<()> {
        let o = Obstacle::Sphere(s);
        o.validate(&format!("spheres[{i}]")).map_err(to_py_err)?;
        out.push(o);
        Ok(())
    };
    if let Some(ds) = dict_items(obj).map_err(|e| arg_err("spheres", e))? {
        for (i, d) in ds.iter().enumerate() {
            let r = DictReader {
                dict: d,
                field: format!("spheres[{i}]"),
            };
            r.only(&["center", "radius"])?;
            let center = point3(&r.req("center")?, &r.name("center"))?;
            let radius = r.f64("radius", None)?;
            push(out, i, Sphere { center, radius })?;
        }
    } else {
        let (n, m) = matrix(obj, "spheres", None, 4)?;
        for i in 0..n {
            let row = &m[4 * i..4 * i + 4];
            push(
                out,
                i,
                Sphere {
                    center: p3(row),
                    radius: row[3],
                },
            )?;
        }
    }
    Ok(())
}

fn capsule_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    let push = |out: &mut Vec<Obstacle>, i: usize, c: Capsule| -> PyResult<()> {
        let o = Obstacle::Capsule(c);
        o.validate(&format!("capsules[{i}]")).map_err(to_py_err)?;
        out.push(o);
        Ok(())
    };
    if let Some(ds) = dict_items(obj).map_err(|e| arg_err("capsules", e))? {
        for (i, d) in ds.iter().enumerate() {
            let r = DictReader {
                dict: d,
                field: format!("capsules[{i}]"),
            };
            r.only(&["a", "b", "radius"])?;
            let a = point3(&r.req("a")?, &r.name("a"))?;
            let b = point3(&r.req("b")?, &r.name("b"))?;
            let radius = r.f64("radius", None)?;
            push(out, i, Capsule { a, b, radius })?;
        }
    } else {
        let (n, m) = matrix(obj, "capsules", None, 7)?;
        for i in 0..n {
            let row = &m[7 * i..7 * i + 7];
            push(
                out,
                i,
                Capsule {
                    a: p3(&row[0..3]),
                    b: p3(&row[3..6]),
                    radius: row[6],
                },
            )?;
        }
    }
    Ok(())
}

/// `cylinders`: dicts with the end-face centres "a", "b" (m) and "radius" (m).
fn cylinder_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    for (i, d) in required_dicts(obj, "cylinders")?.iter().enumerate() {
        let f = format!("cylinders[{i}]");
        let r = DictReader {
            dict: d,
            field: f.clone(),
        };
        r.only(&["a", "b", "radius"])?;
        let a = point3(&r.req("a")?, &r.name("a"))?;
        let b = point3(&r.req("b")?, &r.name("b"))?;
        let radius = r.f64("radius", None)?;
        let length = (b - a).norm();
        if length.is_nan() || length <= 0.0 {
            return Err(arg_err(
                &r.name("b"),
                "equals `a`: the end faces of a cylinder must differ",
            ));
        }
        let c = Obstacle::cylinder(
            Point3::from((a.coords + b.coords) / 2.0),
            (b - a) / length,
            radius,
            length,
        )
        .map_err(|e| to_py_err(rename_field(e, "cylinder", &f)))?;
        out.push(c);
    }
    Ok(())
}

fn required_dicts<'py>(obj: &Bound<'py, PyAny>, field: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    match dict_items(obj).map_err(|e| arg_err(field, e))? {
        Some(ds) => Ok(ds),
        None => {
            // An empty list is allowed.
            if obj.len().ok() == Some(0) {
                Ok(Vec::new())
            } else {
                Err(type_err(field, "expected a list of dicts"))
            }
        }
    }
}

fn plate_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    for (i, d) in required_dicts(obj, "plates")?.iter().enumerate() {
        let f = format!("plates[{i}]");
        let r = DictReader {
            dict: d,
            field: f.clone(),
        };
        r.only(&["corners", "points", "half_thickness"])?;
        let e = r.f64("half_thickness", Some(DEFAULT_HALF_THICKNESS))?;
        let plate = match (r.get("corners")?, r.get("points")?) {
            (Some(c), None) => {
                let (_, m) = matrix(&c, &r.name("corners"), Some(4), 3)?;
                let cs = [p3(&m[0..3]), p3(&m[3..6]), p3(&m[6..9]), p3(&m[9..12])];
                Plate::from_corners(cs, e)
            }
            (None, Some(p)) => {
                let (_, m) = matrix(&p, &r.name("points"), Some(3), 3)?;
                Plate::from_three_points(p3(&m[0..3]), p3(&m[3..6]), p3(&m[6..9]), e)
            }
            _ => {
                return Err(arg_err(
                    &f,
                    "give exactly one of \"corners\" (4, 3) in cyclic order or \"points\" \
                     (3, 3) = P1, P2, P3 with P4 = P2 + P3 - P1",
                ))
            }
        }
        .map_err(|e| to_py_err(rename_field(e, "plate", &f)))?;
        out.push(Obstacle::Plate(plate));
    }
    Ok(())
}

fn box_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    for (i, d) in required_dicts(obj, "boxes")?.iter().enumerate() {
        let f = format!("boxes[{i}]");
        let r = DictReader {
            dict: d,
            field: f.clone(),
        };
        r.only(&["center", "half_extents", "rpy"])?;
        let c = vec3(&r.req("center")?, &r.name("center"))?;
        let h = vec3(&r.req("half_extents")?, &r.name("half_extents"))?;
        let rpy = match r.get("rpy")? {
            Some(v) => vec3(&v, &r.name("rpy"))?,
            None => Default::default(),
        };
        let b = BoxObstacle {
            pose: Pose::from_parts(Translation3::from(c), rotation_from_rpy(&rpy)),
            half_extents: h,
        };
        // Field names of the Python API: center rather than pose.translation.
        b.validate(&f).map_err(|e| {
            to_py_err(rename_field(
                e,
                &format!("{f}.pose.translation"),
                &r.name("center"),
            ))
        })?;
        out.push(Obstacle::Box(b));
    }
    Ok(())
}

fn mesh_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    for (i, d) in required_dicts(obj, "meshes")?.iter().enumerate() {
        let f = format!("meshes[{i}]");
        let r = DictReader {
            dict: d,
            field: f.clone(),
        };
        r.only(&["vertices", "triangles"])?;
        let (nv, v) = matrix(&r.req("vertices")?, &r.name("vertices"), None, 3)?;
        let tf = r.name("triangles");
        let (nt, t) = matrix(&r.req("triangles")?, &tf, None, 3)?;
        let mut tris = Vec::with_capacity(nt);
        for k in 0..nt {
            let mut tri = [0u32; 3];
            for c in 0..3 {
                let x = t[3 * k + c];
                if x < 0.0 || x.fract() != 0.0 || x > u32::MAX as f64 {
                    return Err(arg_err(
                        &format!("{tf}[{k}][{c}]"),
                        format!("{x} must be a non-negative integer vertex index"),
                    ));
                }
                tri[c] = x as u32;
            }
            tris.push(tri);
        }
        let verts = (0..nv).map(|k| p3(&v[3 * k..3 * k + 3])).collect();
        let o = Obstacle::mesh(verts, tris).map_err(|e| to_py_err(rename_field(e, "mesh", &f)))?;
        out.push(o);
    }
    Ok(())
}

fn hull_items(obj: &Bound<'_, PyAny>, out: &mut Vec<Obstacle>) -> PyResult<()> {
    for (i, d) in required_dicts(obj, "convex_hulls")?.iter().enumerate() {
        let f = format!("convex_hulls[{i}]");
        let r = DictReader {
            dict: d,
            field: f.clone(),
        };
        r.only(&["points"])?;
        let (n, v) = matrix(&r.req("points")?, &r.name("points"), None, 3)?;
        let pts: Vec<_> = (0..n).map(|k| p3(&v[3 * k..3 * k + 3])).collect();
        let o = Obstacle::convex_hull(&pts)
            .map_err(|e| to_py_err(rename_field(e, "convex_hull", &f)))?;
        out.push(o);
    }
    Ok(())
}

/// One obstacle as a dict (the same keys the constructor takes, plus "type").
pub fn obstacle_dict<'py>(py: Python<'py>, o: &Obstacle) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let pts = |ps: &[Point3<f64>]| array2(py, ps.len(), 3, |i, j| ps[i][j]);
    match o {
        Obstacle::Sphere(s) => {
            d.set_item("type", "sphere")?;
            d.set_item("center", array1(py, s.center.coords.as_slice()))?;
            d.set_item("radius", s.radius)?;
        }
        Obstacle::Capsule(c) => {
            d.set_item("type", "capsule")?;
            d.set_item("a", array1(py, c.a.coords.as_slice()))?;
            d.set_item("b", array1(py, c.b.coords.as_slice()))?;
            d.set_item("radius", c.radius)?;
        }
        Obstacle::Cylinder(c) => {
            let (a, b) = c.ends();
            d.set_item("type", "cylinder")?;
            d.set_item("a", array1(py, a.coords.as_slice()))?;
            d.set_item("b", array1(py, b.coords.as_slice()))?;
            d.set_item("radius", c.radius)?;
        }
        Obstacle::Plate(p) => {
            d.set_item("type", "plate")?;
            d.set_item("corners", pts(&p.corners()))?;
            d.set_item("half_thickness", p.half_thickness())?;
        }
        Obstacle::Box(b) => {
            d.set_item("type", "box")?;
            d.set_item("center", array1(py, b.pose.translation.vector.as_slice()))?;
            d.set_item("half_extents", array1(py, b.half_extents.as_slice()))?;
            d.set_item(
                "rpy",
                array1(py, rpy_from_rotation(&b.pose.rotation).as_slice()),
            )?;
            let m = b.pose.rotation.matrix();
            d.set_item("rotation", array2(py, 3, 3, |i, j| m[(i, j)]))?;
        }
        Obstacle::Mesh(m) => {
            let s = m.shape();
            d.set_item("type", "mesh")?;
            d.set_item("vertices", pts(s.vertices()))?;
            let t = s.indices();
            d.set_item("triangles", {
                let rows: Vec<Vec<u32>> = t.iter().map(|x| x.to_vec()).collect();
                numpy::PyArray2::from_vec2(py, &rows)?
            })?;
        }
        Obstacle::ConvexHull(h) => {
            d.set_item("type", "convex_hull")?;
            d.set_item("points", pts(h.shape().points()))?;
        }
    }
    Ok(d)
}

#[pymethods]
impl Scene {
    /// Builds a scene. Every argument is optional:
    ///
    /// - `spheres`: (n, 4) array of [x, y, z, r], or list of {"center", "radius"};
    /// - `capsules` (cylispheres): (n, 7) array of [ax, ay, az, bx, by, bz, r], or list of
    ///   {"a", "b", "radius"};
    /// - `plates`: list of {"corners": (4, 3) in cyclic order} or {"points": (3, 3) P1, P2,
    ///   P3 with P4 = P2 + P3 − P1}, plus "half_thickness" (default 0.01 m);
    /// - `boxes`: list of {"center", "half_extents", "rpy" (default 0)};
    /// - `meshes`: list of {"vertices": (n, 3), "triangles": (m, 3) vertex indices};
    /// - `convex_hulls`: list of {"points": (n, 3)};
    /// - `cylinders` (flat end caps): list of {"a", "b" (end-face centres), "radius"}.
    ///
    /// Bad input raises ValueError naming the argument (e.g. `plates[1].corners[2]`).
    #[new]
    #[pyo3(signature = (spheres=None, capsules=None, plates=None, boxes=None, meshes=None,
                        convex_hulls=None, cylinders=None))]
    fn py_new(
        spheres: Option<&Bound<'_, PyAny>>,
        capsules: Option<&Bound<'_, PyAny>>,
        plates: Option<&Bound<'_, PyAny>>,
        boxes: Option<&Bound<'_, PyAny>>,
        meshes: Option<&Bound<'_, PyAny>>,
        convex_hulls: Option<&Bound<'_, PyAny>>,
        cylinders: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let mut obs = Vec::new();
            type Reader = fn(&Bound<'_, PyAny>, &mut Vec<Obstacle>) -> PyResult<()>;
            let groups: [(Option<&Bound<'_, PyAny>>, Reader); 7] = [
                (spheres, sphere_items),
                (capsules, capsule_items),
                (plates, plate_items),
                (boxes, box_items),
                (meshes, mesh_items),
                (convex_hulls, hull_items),
                (cylinders, cylinder_items),
            ];
            for (arg, read) in groups {
                if let Some(a) = arg.filter(|a| !a.is_none()) {
                    read(a, &mut obs)?;
                }
            }
            Ok(Scene {
                scene: CoreScene::new(obs).map_err(to_py_err)?,
            })
        })
    }

    /// The obstacles as a list of dicts with a "type" key ("sphere", "capsule", "plate",
    /// "box", "mesh", "convex_hull") and the geometry (plates always as "corners").
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        guard(|| {
            let l = PyList::empty(py);
            for o in self.scene.obstacles() {
                l.append(obstacle_dict(py, o)?)?;
            }
            Ok(l)
        })
    }

    /// Smallest clearance (m) between the robot's capsules and the obstacles at `q`:
    /// surface-to-surface distance, negative when penetrating, inf for an empty scene. For a
    /// batch `q` (N, dof) an array (N,).
    fn clearance<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, Robot>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let r = robot.get();
            let qs = configs(q, "q", r.model.dof())?;
            let out = detached(py, || {
                let mut d = Data::new(&r.model);
                (0..qs.rows)
                    .map(|i| {
                        kinematics::forward(&r.model, &mut d, qs.row(i))?;
                        Ok(collision::clearance(&r.model, &d, &self.scene).distance)
                    })
                    .collect::<Result<Vec<f64>, pumaga_core::Error>>()
            })?;
            if qs.batch {
                Ok(array1(py, &out).into_any())
            } else {
                Ok(out[0].into_pyobject(py)?.into_any())
            }
        })
    }

    /// The closest (robot capsule, obstacle) pair at `q`: dict with "distance" (as
    /// `clearance`), "segment" (index into `robot.segments`), "segment_points" (its two point
    /// names), "obstacle" (index into `obstacles`), "on_robot" (witness point on the capsule
    /// axis) and "on_obstacle" (on the obstacle surface). For an empty scene distance is
    /// inf and the other entries are None.
    fn closest<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, Robot>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let r = robot.get();
            let d = r.forward(q)?;
            let c = collision::clearance(&r.model, &d, &self.scene);
            let out = PyDict::new(py);
            out.set_item("distance", c.distance)?;
            if c.segment == usize::MAX {
                for k in [
                    "segment",
                    "segment_points",
                    "obstacle",
                    "on_robot",
                    "on_obstacle",
                ] {
                    out.set_item(k, py.None())?;
                }
            } else {
                let s = &r.model.segments[c.segment];
                let p = &r.model.points;
                out.set_item("segment", c.segment)?;
                out.set_item("segment_points", (p[s.a].name.clone(), p[s.b].name.clone()))?;
                out.set_item("obstacle", c.obstacle)?;
                out.set_item("on_robot", array1(py, c.on_robot.coords.as_slice()))?;
                out.set_item("on_obstacle", array1(py, c.on_obstacle.coords.as_slice()))?;
            }
            Ok(out)
        })
    }

    /// Conservative check of the joint-linear motion from `qa` to `qb`: True guarantees that
    /// no capsule comes within `tolerance` (m) of an obstacle anywhere along the motion (not
    /// only at samples; conservative advancement) and, with `self_collision`, that no
    /// self-collision pair of the model touches. Releases the GIL.
    #[pyo3(signature = (robot, qa, qb, tolerance=1e-6, self_collision=true))]
    fn motion_is_free(
        &self,
        py: Python<'_>,
        robot: &Bound<'_, Robot>,
        qa: &Bound<'_, PyAny>,
        qb: &Bound<'_, PyAny>,
        tolerance: f64,
        self_collision: bool,
    ) -> PyResult<bool> {
        guard(|| {
            Ok(self
                .motion(py, robot, qa, qb, tolerance, self_collision)?
                .free)
        })
    }

    /// As `motion_is_free`, with details: dict with "free", "steps" (configurations
    /// evaluated), "min_clearance" (m), "blocked_at" (path parameter s in [0, 1] where it
    /// stopped, or None) and "step_limit".
    #[pyo3(signature = (robot, qa, qb, tolerance=1e-6, self_collision=true))]
    fn check_motion<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, Robot>,
        qa: &Bound<'py, PyAny>,
        qb: &Bound<'py, PyAny>,
        tolerance: f64,
        self_collision: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let c = self.motion(py, robot, qa, qb, tolerance, self_collision)?;
            let out = PyDict::new(py);
            out.set_item("free", c.free)?;
            out.set_item("steps", c.steps)?;
            out.set_item("min_clearance", c.min_clearance)?;
            out.set_item("blocked_at", c.blocked_at)?;
            out.set_item("step_limit", c.step_limit)?;
            Ok(out)
        })
    }

    fn __len__(&self) -> usize {
        self.scene.len()
    }

    /// Pickle support (an exact binary state; see `pickle.rs`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce_scene(py, self)
    }

    fn __repr__(&self) -> String {
        let mut counts = std::collections::BTreeMap::new();
        for o in self.scene.obstacles() {
            let k = match o {
                Obstacle::Sphere(_) => "spheres",
                Obstacle::Capsule(_) => "capsules",
                Obstacle::Cylinder(_) => "cylinders",
                Obstacle::Plate(_) => "plates",
                Obstacle::Box(_) => "boxes",
                Obstacle::Mesh(_) => "meshes",
                Obstacle::ConvexHull(_) => "convex_hulls",
            };
            *counts.entry(k).or_insert(0usize) += 1;
        }
        let parts: Vec<String> = counts.iter().map(|(k, v)| format!("{k}={v}")).collect();
        format!("Scene({})", parts.join(", "))
    }
}

impl Scene {
    fn motion(
        &self,
        py: Python<'_>,
        robot: &Bound<'_, Robot>,
        qa: &Bound<'_, PyAny>,
        qb: &Bound<'_, PyAny>,
        tolerance: f64,
        self_collision: bool,
    ) -> PyResult<collision::MotionCheck> {
        let r: &Robot = robot.get();
        let qa = r.config(qa, "qa")?;
        let qb = r.config(qb, "qb")?;
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(arg_err(
                "tolerance",
                format!("{tolerance} must be finite and ≥ 0"),
            ));
        }
        let opts = MotionOptions {
            tolerance,
            self_collision: self_collision && !r.model.self_collision_pairs.is_empty(),
            ..MotionOptions::default()
        };
        let scene = &self.scene;
        detached(py, move || -> Result<_, Error> {
            let mut d = Data::new(&r.model);
            collision::motion_is_free(&r.model, &mut d, scene, &r.bound, &qa, &qb, &opts)
        })
    }
}
