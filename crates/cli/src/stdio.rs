//! Standard output and standard error that never panic: [`outln!`](crate::outln) and
//! [`errln!`](crate::errln) write a line and, at the first error (a closed pipe, a full
//! disk), stop writing to that stream for the rest of the process, quietly.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// One of the two output streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Standard output.
    Out,
    /// Standard error.
    Err,
}

static OUT_CLOSED: AtomicBool = AtomicBool::new(false);
static ERR_CLOSED: AtomicBool = AtomicBool::new(false);

fn closed(s: Stream) -> &'static AtomicBool {
    match s {
        Stream::Out => &OUT_CLOSED,
        Stream::Err => &ERR_CLOSED,
    }
}

/// Writes `args` and a newline to `s` (flushed); returns false once the stream has failed.
pub fn write_line(s: Stream, args: std::fmt::Arguments) -> bool {
    let flag = closed(s);
    if flag.load(Ordering::Relaxed) {
        return false;
    }
    let ok = match s {
        Stream::Out => {
            let mut w = std::io::stdout().lock();
            writeln!(w, "{args}").and_then(|()| w.flush()).is_ok()
        }
        Stream::Err => {
            let mut w = std::io::stderr().lock();
            writeln!(w, "{args}").and_then(|()| w.flush()).is_ok()
        }
    };
    if !ok {
        flag.store(true, Ordering::Relaxed);
    }
    ok
}

/// True while `s` has not failed.
pub fn is_open(s: Stream) -> bool {
    !closed(s).load(Ordering::Relaxed)
}

/// `println!` that never panics ([`write_line`] to standard output).
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::stdio::write_line($crate::stdio::Stream::Out, format_args!($($arg)*))
    };
}

/// `eprintln!` that never panics ([`write_line`] to standard error).
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::stdio::write_line($crate::stdio::Stream::Err, format_args!($($arg)*))
    };
}
