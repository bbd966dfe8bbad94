//! The simulation's threads: the one place that knows whether rayon is there.
//!
//! Work is split into segments whose results do not depend on how many there are or in which
//! order they run (forces are summed in fixed point, see `pair_loop`), so a run is bit-identical
//! at any thread count, and without the `parallel` feature.

use crate::error::Error;

/// The fewest particles a thread is given in a per-particle pass (a few microseconds of work).
/// A fork-join costs about as much while the other threads are kept awake ([`KeepAwake`]);
/// measured on the 2-core development VM at 14,400 (2D) and 24,000 (3D) particles, shares of
/// 2048 and 8192 were equally fast and 5-10% faster on two threads than 32768, which leaves
/// the light passes on one thread (docs/performance.md).
const MIN_SHARE: usize = 2048;

/// The threads a simulation runs on.
#[derive(Debug, Clone)]
pub(crate) struct Threads {
    #[cfg(feature = "parallel")]
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    count: usize,
}

impl Threads {
    /// `requested` threads, or by default as many as rayon's global pool has (which honours
    /// `RAYON_NUM_THREADS`), in a pool of the simulation's own.
    pub(crate) fn new(requested: Option<usize>) -> Result<Self, Error> {
        if requested == Some(0) {
            return Err(Error::Threads("the thread count must be at least 1".into()));
        }
        #[cfg(feature = "parallel")]
        {
            match requested {
                None => Ok(Self {
                    pool: None,
                    count: rayon::current_num_threads(),
                }),
                // One thread runs on the caller's: handing work to a pool of one only adds
                // the latency of waking it.
                Some(1) => Ok(Self {
                    pool: None,
                    count: 1,
                }),
                // Rayon silently caps a pool at its maximum, which would leave the segment
                // count (and its buffers) at the request: `usize::MAX` panicked.
                Some(count) if count > rayon::max_num_threads() => Err(Error::Threads(format!(
                    "{count} threads requested, rayon supports at most {}",
                    rayon::max_num_threads()
                ))),
                Some(count) => {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(count)
                        .build()
                        .map_err(|e| Error::Threads(e.to_string()))?;
                    Ok(Self {
                        pool: Some(std::sync::Arc::new(pool)),
                        count,
                    })
                }
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            match requested {
                None | Some(1) => Ok(Self { count: 1 }),
                Some(_) => Err(Error::Threads(
                    "more than one thread needs the crate's `parallel` feature".into(),
                )),
            }
        }
    }

    /// Runs `work` on the threads, so that the parallel sections inside it start without
    /// waking a pool from outside each time: the other threads wait for work by spinning
    /// ([`KeepAwake`]) until `work` returns.
    pub(crate) fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            let hot = move || {
                let _awake = KeepAwake::start();
                work()
            };
            return match &self.pool {
                Some(pool) => pool.install(hot),
                None => rayon::scope(move |_| hot()),
            };
        }
        work()
    }

    /// The calling thread alone.
    pub(crate) fn serial() -> Self {
        Self {
            #[cfg(feature = "parallel")]
            pool: None,
            count: 1,
        }
    }

    /// The number of threads.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// Calls `work(item)` for every item, in parallel where possible.
    pub(crate) fn for_each<A: Send>(&self, items: &mut [A], work: impl Fn(&mut A) + Sync) {
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            use rayon::prelude::*;
            let work = &work;
            let mut run = move || items.par_iter_mut().for_each(work);
            match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
            return;
        }
        items.iter_mut().for_each(work);
    }

    /// Calls `work(a, b)` for every pair of items of `a` and `b`, in parallel where possible.
    pub(crate) fn zip_for_each<A, B>(&self, a: &[A], b: &mut [B], work: impl Fn(&A, &mut B) + Sync)
    where
        A: Sync,
        B: Send,
    {
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            use rayon::prelude::*;
            let work = &work;
            let mut run = move || {
                a.par_iter()
                    .zip(b.par_iter_mut())
                    .for_each(|(x, y)| work(x, y))
            };
            match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
            return;
        }
        a.iter().zip(b.iter_mut()).for_each(|(x, y)| work(x, y));
    }

    /// The length of the runs that a pass over `len` particles is cut into: one run per
    /// thread, so that each thread goes over the same particles in every pass of a step (the
    /// pair loop's segments are cut at the same shares) and finds them in its own cache, but
    /// never so short that handing the work over costs more than the work ([`MIN_SHARE`]).
    pub(crate) fn share(&self, len: usize) -> usize {
        len.div_ceil(self.count).max(MIN_SHARE)
    }

    /// Calls `work(first, chunk)` for consecutive chunks of `items` of [`share`](Self::share)
    /// items each (`first` is the index of the chunk's first item), in parallel where possible.
    pub(crate) fn chunks_for_each<A: Send>(
        &self,
        items: &mut [A],
        work: impl Fn(usize, &mut [A]) + Sync,
    ) {
        let chunk = self.share(items.len());
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            use rayon::prelude::*;
            let work = &work;
            let mut run = move || {
                items
                    .par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(k, c)| work(k * chunk, c))
            };
            match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
            return;
        }
        items
            .chunks_mut(chunk)
            .enumerate()
            .for_each(|(k, c)| work(k * chunk, c));
    }

    /// Runs `a` and `b`, in parallel where possible.
    pub(crate) fn join<A: Send, B: Send>(
        &self,
        a: impl FnOnce() -> A + Send,
        b: impl FnOnce() -> B + Send,
    ) -> (A, B) {
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            let run = move || rayon::join(a, b);
            return match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            };
        }
        (a(), b())
    }

    /// `reduce` of `map(range)` over consecutive ranges of `0..len` of [`share`](Self::share)
    /// indices, in parallel where possible. `reduce` must be associative and commutative
    /// and exact (a maximum, a minimum) for the result not to depend on the threads.
    pub(crate) fn map_reduce<R: Send>(
        &self,
        len: usize,
        map: impl Fn(std::ops::Range<usize>) -> R + Sync,
        reduce: impl Fn(R, R) -> R + Sync,
        identity: impl Fn() -> R + Sync,
    ) -> R {
        let chunk = self.share(len);
        let range = |c: usize| c * chunk..((c + 1) * chunk).min(len);
        let chunks = len.div_ceil(chunk);
        #[cfg(feature = "parallel")]
        if self.count > 1 {
            use rayon::prelude::*;
            let (map, reduce, identity) = (&map, &reduce, &identity);
            let run = move || {
                (0..chunks)
                    .into_par_iter()
                    .map(|c| map(range(c)))
                    .reduce(identity, reduce)
            };
            return match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            };
        }
        (0..chunks).map(|c| map(range(c))).fold(identity(), reduce)
    }
}

/// Keeps the other threads of the current pool looking for work while it lives, instead of
/// falling asleep between the parallel sections of a step.
///
/// Rayon puts an idle thread to sleep after a few microseconds, and waking it costs 10-80 us
/// on a virtual machine, where a sleeping virtual CPU is also handed back to the host and
/// returns with a cold cache. Between the passes of a step a thread idles for longer than
/// that, so without this every pass paid a wake-up. The price is the spinning: a thread that
/// finds no work yields to the operating system, so other programs still get the core, but it
/// shows as busy for the length of a run (as OpenMP's active wait policy does).
#[cfg(feature = "parallel")]
struct KeepAwake {
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

#[cfg(feature = "parallel")]
impl KeepAwake {
    fn start() -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let done = std::sync::Arc::new(AtomicBool::new(false));
        let caller = rayon::current_thread_index();
        let flag = done.clone();
        rayon::spawn_broadcast(move |context| {
            // The caller runs `work`; a copy it picks up while waiting inside `work` must not
            // spin there.
            if Some(context.index()) == caller {
                return;
            }
            // Each `yield_now` runs one pending job of the pool (a part of a parallel section)
            // if there is one.
            while !flag.load(Ordering::Acquire) {
                if rayon::yield_now() != Some(rayon::Yield::Executed) {
                    std::thread::yield_now();
                }
            }
        });
        Self { done }
    }
}

#[cfg(feature = "parallel")]
impl Drop for KeepAwake {
    fn drop(&mut self) {
        self.done.store(true, std::sync::atomic::Ordering::Release);
    }
}
