//! A team of the current rayon pool's threads for runs of many short parallel steps.
//!
//! The island GA steps every island once per generation and migrates between generations
//! (§3.2); the path relaxation moves every other configuration per half-sweep. Both are
//! hundreds of parallel regions of tens to hundreds of microseconds each. Forking each region
//! with rayon wakes a sleeping worker every time (a futex wake and, in a virtual machine, an
//! inter-processor interrupt), which costs about as much as the region holds. A [`Team`]
//! instead keeps its helpers for the whole loop: between regions they spin for a short while
//! (then sleep on a condition variable), and a region is handed out by one atomic word.
//!
//! The thread that calls [`with_team`] is member 0: it runs the loop (migration, termination
//! tests, progress callbacks stay on the calling thread) and claims items of every region like
//! the helpers do. With [`Team::run_beside`] it runs its own closure during a region instead
//! (the pipelined island run: one region for the whole run, the progress reports on member 0). The team has `rayon::current_num_threads()` members in all, so the thread
//! count the user chose is kept. Items are claimed dynamically, so which member runs which
//! item varies from run to run: work must not depend on it (each item its own state or a
//! per-member workspace, results written per item).
//!
//! A helper that never gets a thread (the pool busy elsewhere) costs nothing but its share:
//! the caller claims whatever is left, and [`Team::run`] waits only for items that were
//! claimed. With one thread there are no helpers and `run` is a plain loop.

use std::any::Any;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long a waiting member spins (yielding) before it sleeps: longer than the serial work
/// between two regions (migration, relaxation updates: microseconds to tens of them), much
/// shorter than a run.
const SPIN: Duration = Duration::from_micros(200);

/// The work of one region: `f(item, member)`.
type Work<'a> = dyn Fn(usize, usize) + Sync + 'a;

/// One region's work as published to the helpers (on the caller's stack during
/// [`Team::run_beside`]).
struct Job<'a> {
    work: &'a Work<'a>,
}

/// The claim word: region number (bits 40..64), item count (20..40), next item (0..20).
const ITEM_BITS: u32 = 20;
const ITEM_MASK: u64 = (1 << ITEM_BITS) - 1;
/// Most items one region can have.
pub const MAX_ITEMS: usize = ITEM_MASK as usize;

fn pack(region: u64, n: usize, next: usize) -> u64 {
    (region << (2 * ITEM_BITS)) | ((n as u64) << ITEM_BITS) | next as u64
}

fn unpack(w: u64) -> (usize, usize) {
    (
        ((w >> ITEM_BITS) & ITEM_MASK) as usize,
        (w & ITEM_MASK) as usize,
    )
}

struct Shared {
    claim: AtomicU64,
    /// The current region's job; valid while an item of the region is unfinished.
    job: AtomicPtr<Job<'static>>,
    /// Items of the current region finished (or panicked).
    done: AtomicUsize,
    finished: AtomicBool,
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

impl Shared {
    /// Waits until `ready()` (spinning, yielding, then sleeping until [`Shared::notify`]).
    fn wait_until(&self, ready: impl Fn() -> bool) {
        let t0 = Instant::now();
        let mut spins = 0u32;
        while !ready() {
            spins += 1;
            if spins.is_multiple_of(64) {
                if t0.elapsed() > SPIN {
                    let mut g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                    self.sleepers.fetch_add(1, Ordering::SeqCst);
                    while !ready() {
                        g = self.wake.wait(g).unwrap_or_else(|e| e.into_inner());
                    }
                    self.sleepers.fetch_sub(1, Ordering::SeqCst);
                    return;
                }
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
    }

    /// Wakes the sleeping members after a change they may wait for (the change is stored
    /// with `SeqCst` before, and `wait_until` re-reads it after announcing itself with
    /// `SeqCst`, so no wake-up is lost).
    fn notify(&self) {
        if self.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.wake.notify_all();
        }
    }

    /// Claims and runs items of the current region until none is left to claim; returns the
    /// claim word seen last (no item left in it).
    fn work_on(&self, member: usize) -> u64 {
        loop {
            let w = self.claim.load(Ordering::SeqCst);
            let (n, next) = unpack(w);
            if next >= n {
                return w;
            }
            if self
                .claim
                .compare_exchange_weak(w, w + 1, Ordering::SeqCst, Ordering::Relaxed)
                .is_err()
            {
                continue;
            }
            // SAFETY: the claim succeeded on the current region's word, so item `next` of
            // that region is unfinished until this member counts it below; `Team::run_beside`
            // keeps the region's job alive (and `job` pointing at it) until every item is
            // counted, and publishes `job` before the claim word (SeqCst).
            let job = unsafe { &*self.job.load(Ordering::SeqCst) };
            let r = catch_unwind(AssertUnwindSafe(|| (job.work)(next, member)));
            if let Err(p) = r {
                let mut slot = self.panic.lock().unwrap_or_else(|e| e.into_inner());
                slot.get_or_insert(p);
            }
            let finished = self.done.fetch_add(1, Ordering::SeqCst) + 1;
            if finished == n {
                self.notify();
            }
        }
    }

    fn helper(&self, member: usize) {
        let mut seen = 0;
        loop {
            self.wait_until(|| {
                self.finished.load(Ordering::SeqCst) || {
                    let w = self.claim.load(Ordering::SeqCst);
                    w != seen && {
                        let (n, next) = unpack(w);
                        next < n
                    }
                }
            });
            if self.finished.load(Ordering::SeqCst) {
                return;
            }
            seen = self.work_on(member);
        }
    }
}

/// Handle on a running team (see the module doc).
pub struct Team<'t> {
    shared: Option<&'t Shared>,
    members: usize,
    region: std::cell::Cell<u64>,
}

impl Team<'_> {
    /// Members of the team (the caller included).
    pub fn members(&self) -> usize {
        self.members
    }

    /// Runs `work(item, member)` for every item in `0..n` on the team's members and returns
    /// when all are done. `member` is in `0..self.members()`, distinct for calls running at
    /// the same time (index of a per-member workspace). A panic of `work` is resumed here
    /// once every claimed item is done. Panics if `n > MAX_ITEMS`.
    pub fn run(&self, n: usize, work: &(dyn Fn(usize, usize) + Sync)) {
        self.run_beside(n, work, || ());
    }

    /// As [`Team::run`], but the calling thread (member 0) first runs `caller` while the
    /// helpers claim the items; then it claims the items no helper has claimed (helpers that
    /// did not show up) and waits for the claimed ones. `caller` need not be `Send` or `Sync`
    /// (it may hold the caller's `FnMut` callbacks). A panic of `caller` or of `work` is
    /// resumed once every claimed item is done.
    pub fn run_beside<R>(
        &self,
        n: usize,
        work: &(dyn Fn(usize, usize) + Sync),
        caller: impl FnOnce() -> R,
    ) -> R {
        assert!(
            n <= MAX_ITEMS,
            "team region of {n} items (at most {MAX_ITEMS})"
        );
        let Some(s) = self.shared else {
            let r = caller();
            (0..n).for_each(|i| work(i, 0));
            return r;
        };
        if n == 0 {
            return caller();
        }
        let job = Job { work };
        let region = self.region.get() + 1;
        self.region.set(region);
        s.done.store(0, Ordering::SeqCst);
        // Erasing the lifetime is sound because `job` outlives every use: see `work_on`.
        s.job
            .store(&job as *const Job as *mut Job<'static>, Ordering::SeqCst);
        s.claim.store(pack(region, n, 0), Ordering::SeqCst);
        s.notify();
        // Even if `caller` unwinds, `job` must stay alive until every claimed item is done.
        let r = catch_unwind(AssertUnwindSafe(caller));
        s.work_on(0);
        s.wait_until(|| s.done.load(Ordering::SeqCst) == n);
        let r = r.unwrap_or_else(|p| resume_unwind(p));
        if let Some(p) = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take() {
            resume_unwind(p);
        }
        r
    }
}

/// Waits inside an item of a region until `ready()` (spinning, yielding every 64 tries): for
/// items that wait for other items of the same region, which are running on other members.
pub(crate) fn spin_until(mut ready: impl FnMut() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(64) {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Runs its closure when dropped during a panic: an item that unwinds tells the items waiting
/// for it (with [`spin_until`]) to give up, and the panic is resumed by [`Team::run`].
pub(crate) struct OnUnwind<F: Fn()>(pub F);

impl<F: Fn()> Drop for OnUnwind<F> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            (self.0)();
        }
    }
}

/// Ends the helpers' loops when the caller's body returns or unwinds.
struct Finish<'a>(&'a Shared);

impl Drop for Finish<'_> {
    fn drop(&mut self) {
        self.0.finished.store(true, Ordering::SeqCst);
        self.0.notify();
    }
}

/// Runs `body` on the calling thread with a [`Team`] of the current rayon pool's threads
/// (`rayon::current_num_threads()` members, the caller included).
pub fn with_team<R>(body: impl FnOnce(&Team) -> R) -> R {
    let members = rayon::current_num_threads().max(1);
    if members == 1 {
        return body(&Team {
            shared: None,
            members: 1,
            region: std::cell::Cell::new(0),
        });
    }
    let shared = Shared {
        claim: AtomicU64::new(0),
        job: AtomicPtr::new(std::ptr::null_mut()),
        done: AtomicUsize::new(0),
        finished: AtomicBool::new(false),
        sleepers: AtomicUsize::new(0),
        lock: Mutex::new(()),
        wake: Condvar::new(),
        panic: Mutex::new(None),
    };
    rayon::in_place_scope(|scope| {
        let s = &shared;
        for member in 1..members {
            scope.spawn(move |_| s.helper(member));
        }
        let _finish = Finish(s);
        body(&Team {
            shared: Some(s),
            members,
            region: std::cell::Cell::new(0),
        })
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    /// A rayon pool of `n` threads.
    pub(crate) fn pool(n: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    }

    #[test]
    fn every_item_runs_once_per_region() {
        for threads in [1, 2, 4] {
            pool(threads).install(|| {
                with_team(|team| {
                    assert_eq!(team.members(), threads);
                    for n in [0, 1, 3, 17, 200] {
                        let hits: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
                        team.run(n, &|i, m| {
                            assert!(m < threads);
                            hits[i].fetch_add(1, Ordering::Relaxed);
                        });
                        assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
                    }
                })
            });
        }
    }

    #[test]
    fn members_share_the_work_and_never_overlap_on_one_index() {
        pool(2).install(|| {
            let busy: Vec<AtomicBool> = (0..2).map(|_| AtomicBool::new(false)).collect();
            let by_member: Vec<AtomicU32> = (0..2).map(|_| AtomicU32::new(0)).collect();
            with_team(|team| {
                for _ in 0..50 {
                    team.run(8, &|_, m| {
                        assert!(!busy[m].swap(true, Ordering::SeqCst), "member {m} reused");
                        let t = Instant::now();
                        while t.elapsed() < Duration::from_micros(50) {}
                        by_member[m].fetch_add(1, Ordering::Relaxed);
                        busy[m].store(false, Ordering::SeqCst);
                    });
                }
            });
            let total: u32 = by_member.iter().map(|c| c.load(Ordering::Relaxed)).sum();
            assert_eq!(total, 400);
        });
    }

    #[test]
    fn regions_after_a_long_pause_wake_the_sleeping_helpers() {
        pool(3).install(|| {
            with_team(|team| {
                for _ in 0..3 {
                    std::thread::sleep(Duration::from_millis(5));
                    let sum = AtomicUsize::new(0);
                    team.run(100, &|i, _| {
                        sum.fetch_add(i, Ordering::Relaxed);
                    });
                    assert_eq!(sum.load(Ordering::Relaxed), 4950);
                }
            })
        });
    }

    #[test]
    fn a_panicking_item_is_resumed_in_the_caller_and_the_team_ends() {
        let r = std::panic::catch_unwind(|| {
            pool(2).install(|| {
                with_team(|team| {
                    team.run(10, &|i, _| {
                        if i == 7 {
                            panic!("item 7");
                        }
                    })
                })
            })
        });
        let msg = r.unwrap_err();
        assert_eq!(msg.downcast_ref::<&str>(), Some(&"item 7"));
    }

    #[test]
    fn the_caller_runs_its_own_closure_beside_the_helpers() {
        for threads in [1, 2, 4] {
            pool(threads).install(|| {
                with_team(|team| {
                    let caller = std::thread::current().id();
                    let hits: Vec<AtomicU32> = (0..3).map(|_| AtomicU32::new(0)).collect();
                    // Not `Sync`: only the calling thread may touch it.
                    let local = std::cell::Cell::new(0);
                    let r = team.run_beside(
                        3,
                        &|i, m| {
                            assert!(m < threads);
                            hits[i].fetch_add(1, Ordering::Relaxed);
                        },
                        || {
                            assert_eq!(std::thread::current().id(), caller);
                            local.set(local.get() + 1);
                            7
                        },
                    );
                    assert_eq!(r, 7);
                    assert_eq!(local.get(), 1);
                    assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
                })
            });
        }
        let r = std::panic::catch_unwind(|| {
            pool(2)
                .install(|| with_team(|team| team.run_beside(2, &|_, _| {}, || panic!("caller"))))
        });
        assert_eq!(r.unwrap_err().downcast_ref::<&str>(), Some(&"caller"));
    }

    #[test]
    fn a_team_called_outside_any_pool_uses_the_global_pool_and_the_caller() {
        let members = std::thread::spawn(|| {
            with_team(|team| {
                let n = AtomicUsize::new(0);
                team.run(64, &|_, m| {
                    assert!(m < team_size());
                    n.fetch_add(1, Ordering::Relaxed);
                });
                assert_eq!(n.load(Ordering::Relaxed), 64);
                team.members()
            })
        })
        .join()
        .unwrap();
        assert_eq!(members, team_size());
    }

    fn team_size() -> usize {
        rayon::current_num_threads().max(1)
    }
}
