//! The output folder of `plan` as one transaction: opened (created, checked and locked)
//! before planning, the previous run's files removed, every file written atomically
//! ([`pumaga_core::fsio::write_atomic`]) and `result.json` last, so that its presence marks a
//! complete set.
//!
//! The lock is an advisory lock ([`std::fs::File::try_lock`]) on `.pumaga.lock` in the
//! folder: a second `plan` on the same folder is refused while the first runs, and the
//! operating system releases the lock when a process ends, however it ends.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file whose presence marks a complete set of outputs; written last.
pub const RESULT: &str = "result.json";

/// The summary of a run of several scenarios (one JSON line each); written last.
pub const SUMMARY: &str = "summary.jsonl";

/// Every file `plan` writes ([`RESULT`] first); only these are ever removed.
pub const OUTPUTS: [&str; 7] = [
    RESULT,
    SUMMARY,
    "trajectory.csv",
    "trajectory.yaml",
    "scene.png",
    "profiles.png",
    "convergence.png",
];

/// The lock file of an output folder.
pub const LOCK: &str = ".pumaga.lock";

/// An output folder opened for one run (locked until dropped).
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    lock: File,
}

impl OutDir {
    /// Creates `dir` if needed, locks it and removes the files of an earlier run
    /// ([`OUTPUTS`], `result.json` first). Errors name `--out` and the folder: not a folder,
    /// not writable, locked by another run (with its pid), a stale file that cannot be removed.
    pub fn open(dir: &Path) -> Result<OutDir, String> {
        let err = |m: String| format!("--out {}: {m}", dir.display());
        if dir.exists() && !dir.is_dir() {
            return Err(err("exists and is not a folder".into()));
        }
        std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
        let lock_path = dir.join(LOCK);
        let mut attempts = 0;
        let lock = loop {
            attempts += 1;
            let f = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&lock_path)
                .map_err(|e| err(format!("cannot create {LOCK}: {e}")))?;
            match f.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let pid = std::fs::read_to_string(&lock_path).unwrap_or_default();
                    return Err(err(format!(
                        "another plan (pid {}) is writing to this folder; wait for it or \
                         use another --out",
                        pid.trim()
                    )));
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    return Err(err(format!("cannot lock {LOCK}: {e}")))
                }
            }
            // The previous holder removes the file before it unlocks: a lock taken on a
            // removed file is retried on the new one.
            if same_file(&f, &lock_path) || attempts >= 10 {
                break f;
            }
        };
        let out = OutDir {
            dir: dir.to_path_buf(),
            lock,
        };
        {
            let mut f = &out.lock;
            let _ = f.set_len(0);
            let _ = write!(f, "{}", std::process::id());
        }
        for name in OUTPUTS {
            out.remove(name)?;
        }
        Ok(out)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of `name` in the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Removes `name` from the folder if it is there (a symlink is removed, not its target).
    pub fn remove(&self, name: &str) -> Result<(), String> {
        let p = self.path(name);
        match std::fs::remove_file(&p) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(format!(
                "{}: cannot remove an earlier run's file: {e}",
                p.display()
            )),
        }
    }

    /// Writes `bytes` to `name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), String> {
        pumaga_core::fsio::write_atomic_bytes(&self.path(name), bytes).map_err(|e| e.to_string())
    }
}

impl Drop for OutDir {
    /// Removes the lock file while still holding the lock (the lock itself is released when
    /// the file is closed).
    fn drop(&mut self) {
        if cfg!(unix) {
            let _ = std::fs::remove_file(self.dir.join(LOCK));
        }
    }
}

/// True when the open file `f` is the file at `path` (on platforms without inode numbers:
/// always).
fn same_file(f: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (f.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (f, path);
        true
    }
}
