//! File input and output of every pumaga crate: bounded reads of input files (regular
//! files only, at most [`MAX_INPUT_BYTES`]) and atomic writes (a new temporary file in the
//! target's folder, synced, then renamed over the target).

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest input file (scenario, robot file, URDF, SRDF, problem file) read, bytes: 16 MiB.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

fn io_error(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// What a non-regular file is, for error messages.
fn kind_name(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// Reads the text of the input file at `path`. Errors ([`Error::Io`] naming the path): a
/// missing or unreadable file, anything but a regular file (a FIFO, a device, a folder: they
/// are refused before they are opened, so that reading cannot block or never end), a file
/// larger than [`MAX_INPUT_BYTES`], text that is not UTF-8.
pub fn read_input(path: &Path) -> Result<String> {
    let check = |meta: &std::fs::Metadata| -> Result<()> {
        if !meta.is_file() {
            return Err(io_error(
                path,
                format!(
                    "{} (only regular files are read)",
                    kind_name(meta.file_type())
                ),
            ));
        }
        if meta.len() > MAX_INPUT_BYTES {
            return Err(too_large(path, meta.len()));
        }
        Ok(())
    };
    check(&std::fs::metadata(path).map_err(|e| io_error(path, e))?)?;
    let f = File::open(path).map_err(|e| io_error(path, e))?;
    check(&f.metadata().map_err(|e| io_error(path, e))?)?;
    let mut bytes = Vec::new();
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, e))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large(path, bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| io_error(path, format!("not UTF-8 text: {e}")))
}

fn too_large(path: &Path, len: u64) -> Error {
    io_error(
        path,
        format!(
            "{len} bytes, more than the {MAX_INPUT_BYTES} bytes (16 MiB) an input file may have"
        ),
    )
}

/// A fresh temporary name beside `path`: `.NAME.PID.N.tmp`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Writes `path` atomically: `write` fills a new temporary file in the same folder (created
/// exclusively, so no existing file or symlink is followed), which is flushed, synced and
/// renamed over `path` (a symlink at `path` is replaced, never written through). On any
/// error the temporary file is removed and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temp_path(path);
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| io_error(path, e))?;
    let outcome = (|| {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    outcome.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, e)
    })
}

/// [`write_atomic`] of `bytes`.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}
