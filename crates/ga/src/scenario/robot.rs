//! The `[robot]` table of a scenario: a built-in robot, a robot file or a URDF.

use super::schema::RobotSpec;
use pumaga_core::urdf::UrdfOptions;
use pumaga_core::{Error, Model, Result};
use std::path::{Path, PathBuf};

pub(super) fn load_robot(r: &RobotSpec, base_dir: &Path) -> Result<Model> {
    let n = [r.builtin.is_some(), r.file.is_some(), r.urdf.is_some()]
        .iter()
        .filter(|x| **x)
        .count();
    if n != 1 {
        return Err(Error::invalid(
            "robot",
            format!("{n} sources"),
            "give exactly one of `builtin`, `file` or `urdf`",
        ));
    }
    if r.urdf.is_none() {
        for (k, present) in [
            ("robot.base_link", r.base_link.is_some()),
            ("robot.tip_link", r.tip_link.is_some()),
            ("robot.srdf", r.srdf.is_some()),
            ("robot.skip_meshes", r.skip_meshes.is_some()),
        ] {
            if present {
                return Err(Error::invalid(k, "given", "only allowed with `robot.urdf`"));
            }
        }
    }
    let resolve = |p: &str| -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base_dir.join(p)
        }
    };
    let model = if let Some(name) = &r.builtin {
        pumaga_core::robots::builtin(name).ok_or_else(|| {
            Error::invalid(
                "robot.builtin",
                format!("{name:?}"),
                "unknown built-in robot (known: \"puma560\")",
            )
        })?
    } else if let Some(f) = &r.file {
        let p = resolve(f);
        pumaga_core::robot_file::load_robot_file(&p).map_err(|e| Error::Parse {
            file: String::new(),
            message: format!("robot.file = {f:?}: {e}"),
        })?
    } else {
        let f = r.urdf.as_deref().unwrap_or_default();
        let p = resolve(f);
        // Without an SRDF a URDF robot gets the default self-collision pairs, unless the
        // scenario switches self-collision off.
        let opts = UrdfOptions {
            skip_meshes: r.skip_meshes.unwrap_or(false),
            default_self_collision: r.self_collision != Some(false),
            ..UrdfOptions::default()
        };
        let (base, tip) = (r.base_link.as_deref(), r.tip_link.as_deref());
        match &r.srdf {
            None => pumaga_core::urdf::load_urdf(&p, base, tip, &opts),
            Some(s) => pumaga_core::urdf::load_urdf_with_srdf(&p, resolve(s), base, tip, &opts),
        }
        .map_err(|e| Error::Parse {
            file: String::new(),
            message: format!("robot.urdf = {f:?}: {e}"),
        })?
    };
    let mut model = model;
    if r.self_collision == Some(false) {
        model.self_collision_pairs.clear();
    }
    Ok(model)
}
