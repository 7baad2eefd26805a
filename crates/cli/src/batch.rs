//! Several scenarios in one `plan` run: the inputs (files, and folders standing for the
//! `*.toml` files directly in them, in name order), their result folder names, and the line
//! each gets in `summary.jsonl`.

use crate::args::PlanArgs;
use pumaga_ga::PlanResult;
use std::path::{Path, PathBuf};

/// One input of a batch: a scenario file and the name of its folder under `--out`, or a
/// folder argument that cannot be used (its message).
pub enum Input {
    File { path: PathBuf, dir: String },
    Bad { path: PathBuf, error: String },
}

/// The inputs of a batch in order: files as given, folders replaced by the `*.toml` files
/// directly in them sorted by name; then the result folders named (see [`dir_names`]).
pub fn expand(paths: &[PathBuf]) -> Vec<Input> {
    let mut files = Vec::new();
    let mut bad = Vec::new();
    for (k, p) in paths.iter().enumerate() {
        if !p.is_dir() {
            files.push((k, p.clone()));
            continue;
        }
        let entries = std::fs::read_dir(p).and_then(|rd| {
            rd.map(|e| e.map(|e| e.path()))
                .collect::<std::io::Result<Vec<PathBuf>>>()
        });
        match entries {
            Ok(mut found) => {
                found.retain(|f| f.extension().is_some_and(|x| x == "toml") && !f.is_dir());
                found.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
                if found.is_empty() {
                    bad.push((
                        k,
                        p.clone(),
                        "no *.toml file directly in this folder".into(),
                    ));
                }
                files.extend(found.into_iter().map(|f| (k, f)));
            }
            Err(e) => bad.push((k, p.clone(), format!("cannot read the folder: {e}"))),
        }
    }
    let names = dir_names(files.iter().map(|(_, f)| f.as_path()));
    let mut inputs: Vec<(usize, Input)> = (files.into_iter().zip(names))
        .map(|((k, path), dir)| (k, Input::File { path, dir }))
        .chain(
            bad.into_iter()
                .map(|(k, path, error)| (k, Input::Bad { path, error })),
        )
        .collect();
    // Stable: the files of one argument keep their order.
    inputs.sort_by_key(|(k, _)| *k);
    inputs.into_iter().map(|(_, i)| i).collect()
}

/// The result folder names of `files`, in order: the file stem; a stem seen again gets `-2`,
/// `-3`, ...: the first such name that is neither another file's stem nor taken already.
pub fn dir_names<'a>(files: impl Iterator<Item = &'a Path> + Clone) -> Vec<String> {
    let stem = |f: &Path| {
        f.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty() && s != "." && s != "..")
            .unwrap_or_else(|| "scenario".into())
    };
    let stems: std::collections::HashSet<String> = files.clone().map(stem).collect();
    let mut taken = std::collections::HashSet::new();
    files
        .map(|f| {
            let s = stem(f);
            let mut name = s.clone();
            let mut k = 2;
            while taken.contains(&name) || (name != s && stems.contains(&name)) {
                name = format!("{s}-{k}");
                k += 1;
            }
            taken.insert(name.clone());
            name
        })
        .collect()
}

/// A scenario's line of summary.jsonl, and its exit code.
pub struct Line {
    pub json: serde_json::Value,
    pub code: u8,
}

impl Line {
    pub fn error(cli: &PlanArgs, path: &Path, out: Option<&Path>, code: u8, error: &str) -> Line {
        Line {
            json: serde_json::json!({
                "scenario": path.display().to_string(),
                "out": out.map(|o| o.display().to_string()),
                "method": cli.method,
                "seed": cli.seed,
                "threads": null,
                "solved": false,
                "interrupted": false,
                "reason": null,
                "error": error,
                "exit_code": code,
                "d_s": null,
                "d_e": null,
                "t_e": null,
                "t_c": null,
            }),
            code,
        }
    }

    pub fn planned(path: &Path, out: &Path, result: &PlanResult, code: u8) -> Line {
        let m = &result.metrics;
        Line {
            json: serde_json::json!({
                "scenario": path.display().to_string(),
                "out": out.display().to_string(),
                "method": result.method.name(),
                "seed": result.seed,
                "threads": result.threads,
                "solved": result.solved,
                "interrupted": result.interrupted,
                "reason": result.reason,
                "error": null,
                "exit_code": code,
                "d_s": m.d_s,
                "d_e": m.d_e,
                "t_e": m.t_e,
                "t_c": m.t_c,
            }),
            code,
        }
    }

    /// The line's short human form: the status and the key metrics.
    pub fn describe(&self) -> String {
        let j = &self.json;
        if let Some(e) = j["error"].as_str() {
            return format!("bad input (exit {}): {e}", self.code);
        }
        let mut s = if j["interrupted"] == true {
            "interrupted".to_string()
        } else if j["solved"] == true {
            "solved".to_string()
        } else {
            format!("no solution: {}", j["reason"].as_str().unwrap_or("-"))
        };
        if let Some(d) = j["d_s"].as_f64() {
            s += &format!("  d_s {d:.4} m");
        }
        if let Some(t) = j["t_e"].as_f64() {
            s += &format!("  t_e {t:.4} s");
        }
        if let Some(t) = j["t_c"].as_f64() {
            s += &format!("  t_c {t:.3} s");
        }
        s
    }
}
