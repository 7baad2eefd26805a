//! Opt-in phase profile of a planner run (`PUMAGA_PROFILE=1` in the environment): per phase,
//! the wall time and the CPU time of the calling thread, and for parallel regions the CPU
//! time of every task (thread CPU clocks, so that the figures do not depend on what else the
//! machine runs). From the task times the report derives the serial work, the parallel work
//! and the makespan of the parallel regions on 2 threads (greedy longest-task-first), hence
//! the 2-thread / 1-thread ratio that Amdahl's law allows. Off by default: then every call
//! is one relaxed atomic load.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// (member of the team that ran a task, its thread CPU time in seconds).
pub type TaskTime = (usize, f64);

static STATE: AtomicU8 = AtomicU8::new(0); // 0 unknown, 1 off, 2 on

/// True when `PUMAGA_PROFILE` is set (to anything but "0" or "").
pub fn enabled() -> bool {
    match STATE.load(Ordering::Relaxed) {
        1 => false,
        2 => true,
        _ => {
            let on = std::env::var("PUMAGA_PROFILE").is_ok_and(|v| !v.is_empty() && v != "0");
            STATE.store(if on { 2 } else { 1 }, Ordering::Relaxed);
            on
        }
    }
}

#[cfg(unix)]
fn clock(id: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec to write to; the clock ids used are always supported.
    unsafe { libc::clock_gettime(id, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU time of the calling thread, seconds (0 where the platform has no such clock).
pub fn thread_cpu() -> f64 {
    #[cfg(unix)]
    return clock(libc::CLOCK_THREAD_CPUTIME_ID);
    #[cfg(not(unix))]
    return 0.0;
}

/// CPU time of the whole process (all threads), seconds (0 where the platform has no such
/// clock).
pub fn process_cpu() -> f64 {
    #[cfg(unix)]
    return clock(libc::CLOCK_PROCESS_CPUTIME_ID);
    #[cfg(not(unix))]
    return 0.0;
}

#[derive(Default, Clone)]
struct Entry {
    name: &'static str,
    calls: u64,
    wall: f64,
    /// CPU time of the thread that ran the phase (the serial work when `tasks == 0`).
    cpu: f64,
    /// Parallel regions: number of tasks and their summed CPU time.
    tasks: u64,
    task_cpu: f64,
    /// Parallel regions: the largest CPU time one thread spent in the region (the region's
    /// critical path when the threads ran at the same time), summed over the regions.
    critical: f64,
    /// Parallel regions: makespan of the tasks on 2 threads (longest first onto the least
    /// loaded), summed over the regions.
    makespan2: f64,
}

static ENTRIES: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

fn with_entry(name: &'static str, f: impl FnOnce(&mut Entry)) {
    let mut v = ENTRIES.lock().unwrap_or_else(|e| e.into_inner());
    let i = match v.iter().position(|e| e.name == name) {
        Some(i) => i,
        None => {
            v.push(Entry {
                name,
                ..Entry::default()
            });
            v.len() - 1
        }
    };
    f(&mut v[i]);
}

/// A serial phase: measures from creation to drop (wall and calling-thread CPU).
pub struct Span {
    name: &'static str,
    wall: Instant,
    cpu: f64,
}

/// Starts a serial phase (`None` when profiling is off).
pub fn span(name: &'static str) -> Option<Span> {
    enabled().then(|| Span {
        name,
        wall: Instant::now(),
        cpu: thread_cpu(),
    })
}

impl Drop for Span {
    fn drop(&mut self) {
        let (wall, cpu) = (self.wall.elapsed().as_secs_f64(), thread_cpu() - self.cpu);
        with_entry(self.name, |e| {
            e.calls += 1;
            e.wall += wall;
            e.cpu += cpu;
        });
    }
}

/// Makespan of tasks of CPU times `t` on `k` threads, longest first onto the least loaded.
pub fn makespan(t: &[f64], k: usize) -> f64 {
    let mut t = t.to_vec();
    t.sort_by(|a, b| b.total_cmp(a));
    let mut load = vec![0.0f64; k.max(1)];
    for x in t {
        let i = (0..load.len())
            .min_by(|&a, &b| load[a].total_cmp(&load[b]))
            .unwrap_or(0);
        load[i] += x;
    }
    load.into_iter().fold(0.0, f64::max)
}

/// A parallel region that ran `tasks` (`(thread index, CPU seconds)` of each task, or of
/// each batch of tasks that one thread ran in a row) in `wall` seconds.
pub fn region(name: &'static str, wall: f64, tasks: &[TaskTime]) {
    if !enabled() {
        return;
    }
    let times: Vec<f64> = tasks.iter().map(|t| t.1).collect();
    let m2 = makespan(&times, 2);
    let mut per_thread: Vec<f64> = Vec::new();
    for &(i, t) in tasks {
        if per_thread.len() <= i {
            per_thread.resize(i + 1, 0.0);
        }
        per_thread[i] += t;
    }
    let crit = per_thread.into_iter().fold(0.0, f64::max);
    with_entry(name, |e| {
        e.calls += 1;
        e.wall += wall;
        e.tasks += tasks.len() as u64;
        e.task_cpu += times.iter().sum::<f64>();
        e.critical += crit;
        e.makespan2 += m2;
    });
}

/// The index of the calling thread in the current rayon pool (0 outside a pool).
pub fn thread_index() -> usize {
    rayon::current_thread_index().unwrap_or(0)
}

static COUNTERS: Mutex<Vec<(&'static str, u64)>> = Mutex::new(Vec::new());

/// Adds `n` to the counter `name` (printed by [`report`]).
pub fn count(name: &'static str, n: u64) {
    if !enabled() {
        return;
    }
    let mut v = COUNTERS.lock().unwrap_or_else(|e| e.into_inner());
    match v.iter_mut().find(|c| c.0 == name) {
        Some(c) => c.1 += n,
        None => v.push((name, n)),
    }
}

/// Prints the phases recorded since the last report to standard error and clears them:
/// `process_cpu_at_start` is the process CPU time when the planner was entered (process
/// start, scenario loading, thread pool), the rest is measured inside.
pub fn report(title: &str, process_cpu_at_start: f64) {
    if !enabled() {
        return;
    }
    let v = std::mem::take(&mut *ENTRIES.lock().unwrap_or_else(|e| e.into_inner()));
    let mut serial = process_cpu_at_start;
    let (mut par, mut par2, mut crit) = (0.0, 0.0, 0.0);
    eprintln!("profile {title} (threads {})", rayon::current_num_threads());
    eprintln!(
        "  {:<28} {:>6} {:>9} {:>9} {:>7} {:>9} {:>9} {:>9}",
        "phase", "calls", "wall ms", "cpu ms", "tasks", "task ms", "crit ms", "lpt2 ms"
    );
    eprintln!(
        "  {:<28} {:>6} {:>9} {:>9.2}",
        "before planner (process)",
        1,
        "",
        1e3 * process_cpu_at_start
    );
    for e in &v {
        if e.tasks == 0 {
            serial += e.cpu;
            eprintln!(
                "  {:<28} {:>6} {:>9.2} {:>9.2}",
                e.name,
                e.calls,
                1e3 * e.wall,
                1e3 * e.cpu
            );
        } else {
            par += e.task_cpu;
            par2 += e.makespan2;
            crit += e.critical;
            eprintln!(
                "  {:<28} {:>6} {:>9.2} {:>9} {:>7} {:>9.2} {:>9.2} {:>9.2}",
                e.name,
                e.calls,
                1e3 * e.wall,
                "",
                e.tasks,
                1e3 * e.task_cpu,
                1e3 * e.critical,
                1e3 * e.makespan2
            );
        }
    }
    for (name, n) in std::mem::take(&mut *COUNTERS.lock().unwrap_or_else(|e| e.into_inner())) {
        eprintln!("  count {name:<44} {n}");
    }
    let t1 = serial + par;
    eprintln!(
        "  work: serial {:.2} ms + parallel {:.2} ms = {:.2} ms (serial fraction {:.3}); \
         critical path {:.2} ms (ratio {:.3}); 2 threads (lpt) {:.2} ms (ratio {:.3}); \
         process cpu now {:.2} ms",
        1e3 * serial,
        1e3 * par,
        1e3 * t1,
        serial / t1,
        1e3 * (serial + crit),
        (serial + crit) / t1,
        1e3 * (serial + par2),
        (serial + par2) / t1,
        1e3 * process_cpu()
    );
}
