//! The simulation's threads: the one place that knows whether rayon is there.
//!
//! Work is split into segments whose results do not depend on how many there are or in which
//! order they run (forces are summed in fixed point, see `pair_loop`), so a run is bit-identical
//! at any thread count, and without the `parallel` feature.

use crate::error::Error;

/// The fewest particles a thread is given in a per-particle pass: 30-100 microseconds of work,
/// about what a fork-join costs on a virtual machine (10-80 us measured on the 2-core
/// development VM). Below twice this, the light passes run on one thread: that was 8-12% faster
/// on two threads at 14,400 and 24,000 particles than shares of 2048 (docs/performance.md).
const MIN_SHARE: usize = 32768;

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
    /// waking a pool from outside each time.
    pub(crate) fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            return pool.install(work);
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
    /// never so short that waking a thread costs more than the work ([`MIN_SHARE`]).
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
