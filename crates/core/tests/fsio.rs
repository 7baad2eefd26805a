//! Input files are read only when they are regular files within the size cap; output files
//! are written atomically, never through a symlink, and leave nothing behind on failure.

use pumaga_core::fsio::{read_input, write_atomic, write_atomic_bytes, MAX_INPUT_BYTES};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga-fsio-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn only_regular_files_within_the_cap_are_read() {
    let dir = tempdir("read");
    let ok = dir.join("ok.toml");
    std::fs::write(&ok, "x = 1\n").unwrap();
    assert_eq!(read_input(&ok).unwrap(), "x = 1\n");
    let big = dir.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(MAX_INPUT_BYTES + 1).unwrap();
    let e = read_input(&big).unwrap_err().to_string();
    assert!(e.contains("big.toml") && e.contains("16 MiB"), "{e}");
    let e = read_input(&dir).unwrap_err().to_string();
    assert!(e.contains("a folder"), "{e}");
    let e = read_input(&dir.join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
    let bad = dir.join("latin1.toml");
    std::fs::write(&bad, [b'x', 0xff, b'\n']).unwrap();
    assert!(read_input(&bad).unwrap_err().to_string().contains("UTF-8"));
}

/// Reading a device or a FIFO would never end or block: both are refused at once.
#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_at_once() {
    let dir = tempdir("fifo");
    let fifo = dir.join("fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let t0 = Instant::now();
    let e = read_input(&fifo).unwrap_err().to_string();
    assert!(e.contains("a FIFO"), "{e}");
    let e = read_input(std::path::Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/dev/zero") && e.contains("a device"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(1));
}

#[test]
fn atomic_writes_replace_the_file_and_leave_no_temporary() {
    let dir = tempdir("write");
    let p = dir.join("result.json");
    write_atomic_bytes(&p, b"one").unwrap();
    write_atomic_bytes(&p, b"two").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"two");
    // A failing writer leaves the old file and no temporary file.
    let e = write_atomic(&p, |w| {
        use std::io::Write;
        w.write_all(b"partial")?;
        Err(std::io::Error::other("disk full"))
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("result.json") && e.contains("disk full"), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), b"two");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["result.json"]);
    // A missing folder is an error naming the file.
    let e = write_atomic_bytes(&dir.join("no/such/x.csv"), b"x").unwrap_err();
    assert!(e.to_string().contains("x.csv"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_symlink_target_is_replaced_not_written_through() {
    let dir = tempdir("symlink");
    let target = dir.join("precious");
    std::fs::write(&target, "precious").unwrap();
    let link = dir.join("result.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    write_atomic_bytes(&link, b"new").unwrap();
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_file());
    assert_eq!(std::fs::read(&link).unwrap(), b"new");
}
