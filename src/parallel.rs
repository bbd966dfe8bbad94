//! The simulation's threads: the one place that knows whether rayon is there.
//!
//! Work is split into segments whose results do not depend on how many there are or in which
//! order they run (forces are summed in fixed point, see `pair_loop`), so a run is bit-identical
//! at any thread count, and without the `parallel` feature. During a run the pool's other
//! threads spin for work instead of sleeping ([`KeepAwake`]), and the pair loop's shares follow
//! each thread's measured speed ([`Balance`]).

use crate::error::Error;

/// The fewest particles a thread is given in a per-particle pass (a few microseconds of work).
/// A fork-join costs about as much while the other threads are kept awake ([`KeepAwake`]), so
/// the light passes run on every thread from twice this many particles up; shares of 2048 and
/// 8192 are equally fast, and faster on two threads than shares of 32768, which leave these
/// passes on one thread (docs/performance.md).
const MIN_SHARE: usize = 2048;

/// The threads a simulation runs on: the caller's alone, or a pool of the simulation's own.
///
/// The pool is never shared with another simulation (a clone builds its own), because a run
/// keeps the pool's threads spinning for its work ([`KeepAwake`]), which is safe only while it
/// is the one run on the pool: a spinner that another run's thread picks up while waiting holds
/// that run's frame beneath it until the spinning run ends, and two runs doing so to each other
/// never end.
#[derive(Debug)]
pub(crate) struct Threads {
    #[cfg(feature = "parallel")]
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    count: usize,
}

/// A clone of a simulation runs on a pool of its own ([`Threads`]), of as many threads. Should
/// the operating system refuse the threads, the clone runs on its caller's thread alone, with the
/// same trajectory (a run does not depend on its thread count).
impl Clone for Threads {
    fn clone(&self) -> Self {
        Self::new(Some(self.count)).unwrap_or_else(|_| Self::serial())
    }
}

impl Threads {
    /// `requested` threads, or by default as many as rayon's current pool has (the global one
    /// honours `RAYON_NUM_THREADS`), in a pool of the simulation's own.
    pub(crate) fn new(requested: Option<usize>) -> Result<Self, Error> {
        if requested == Some(0) {
            return Err(Error::Threads("the thread count must be at least 1".into()));
        }
        #[cfg(feature = "parallel")]
        {
            match requested.unwrap_or_else(rayon::current_num_threads) {
                // One thread runs on the caller's: handing work to a pool of one only adds
                // the latency of waking it.
                1 => Ok(Self {
                    pool: None,
                    count: 1,
                }),
                // Rayon silently caps a pool at its maximum, which would leave the segment
                // count (and its buffers) at the request (`usize::MAX` would overflow them).
                count if count > rayon::max_num_threads() => Err(Error::Threads(format!(
                    "{count} threads requested, rayon supports at most {}",
                    rayon::max_num_threads()
                ))),
                count => {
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
        if let Some(pool) = &self.pool {
            return pool.install(move || {
                let _awake = KeepAwake::start();
                work()
            });
        }
        work()
    }

    /// The same threads, to run a simulation's work on while it is borrowed (not a clone's
    /// pool of its own).
    pub(crate) fn same(&self) -> Self {
        Self {
            #[cfg(feature = "parallel")]
            pool: self.pool.clone(),
            count: self.count,
        }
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
        if let Some(pool) = &self.pool {
            use rayon::prelude::*;
            let work = &work;
            let run = move || items.par_iter_mut().for_each(work);
            pool.install(run);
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
        if let Some(pool) = &self.pool {
            use rayon::prelude::*;
            let work = &work;
            let run = move || {
                a.par_iter()
                    .zip(b.par_iter_mut())
                    .for_each(|(x, y)| work(x, y))
            };
            pool.install(run);
            return;
        }
        a.iter().zip(b.iter_mut()).for_each(|(x, y)| work(x, y));
    }

    /// The length of the runs that a pass over `len` particles is cut into: one run per
    /// thread, so that each thread goes over the same particles in every pass of a step (the
    /// pair loop's segments are cut at the same shares) and finds them in its own cache, but
    /// never so short that handing the work over costs more than the work ([`MIN_SHARE`]).
    pub(crate) fn share(&self, len: usize) -> usize {
        self.share_of(len, MIN_SHARE)
    }

    /// One run per thread of `len` items, but at least `least` items.
    fn share_of(&self, len: usize, least: usize) -> usize {
        len.div_ceil(self.count).max(least)
    }

    /// Calls `work(first, chunk)` for consecutive chunks of `items` of [`share`](Self::share)
    /// items each (`first` is the index of the chunk's first item), in parallel where possible.
    pub(crate) fn chunks_for_each<A: Send>(
        &self,
        items: &mut [A],
        work: impl Fn(usize, &mut [A]) + Sync,
    ) {
        self.chunks_for_each_of(items, MIN_SHARE, work);
    }

    /// [`chunks_for_each`](Self::chunks_for_each) for a pass whose items are heavier than a
    /// particle of the light passes: one chunk per thread, but at least `least` items each.
    pub(crate) fn chunks_for_each_of<A: Send>(
        &self,
        items: &mut [A],
        least: usize,
        work: impl Fn(usize, &mut [A]) + Sync,
    ) {
        let chunk = self.share_of(items.len(), least);
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            use rayon::prelude::*;
            let work = &work;
            let run = move || {
                items
                    .par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(k, c)| work(k * chunk, c))
            };
            pool.install(run);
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
        if let Some(pool) = &self.pool {
            let run = move || rayon::join(a, b);
            return pool.install(run);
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
        self.map_reduce_of(len, MIN_SHARE, map, reduce, identity)
    }

    /// [`map_reduce`](Self::map_reduce) for items heavier than a particle of the light
    /// passes: one range per thread, but at least `least` items each.
    pub(crate) fn map_reduce_of<R: Send>(
        &self,
        len: usize,
        least: usize,
        map: impl Fn(std::ops::Range<usize>) -> R + Sync,
        reduce: impl Fn(R, R) -> R + Sync,
        identity: impl Fn() -> R + Sync,
    ) -> R {
        let chunk = self.share_of(len, least);
        let range = |c: usize| c * chunk..((c + 1) * chunk).min(len);
        let chunks = len.div_ceil(chunk);
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            use rayon::prelude::*;
            let (map, reduce, identity) = (&map, &reduce, &identity);
            let run = move || {
                (0..chunks)
                    .into_par_iter()
                    .map(|c| map(range(c)))
                    .reduce(identity, reduce)
            };
            return pool.install(run);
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
/// that, so without this every pass would pay a wake-up. The price is the spinning: a thread that
/// finds no work yields to the operating system, so other programs still get the core, but it
/// shows as busy for the length of a run (as OpenMP's active wait policy does).
#[cfg(feature = "parallel")]
struct KeepAwake {
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

#[cfg(feature = "parallel")]
impl KeepAwake {
    /// Sets the other threads of the pool spinning and returns once all of them are.
    ///
    /// The wait is what makes the spinning safe. A thread that took a part of the work before
    /// its spinner (it was looking for work as the run began), and then waited inside that part
    /// for another thread, would pick its spinner up there and spin on top of the part until the
    /// run ends, which it cannot while the part is unfinished: every thread spinning, none
    /// working. Once every other thread spins, parts of the work run only inside the spinners,
    /// above them.
    fn start() -> Self {
        use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
        let done = std::sync::Arc::new(AtomicBool::new(false));
        let spinning = std::sync::Arc::new(AtomicUsize::new(0));
        let caller = rayon::current_thread_index();
        let (flag, count) = (done.clone(), spinning.clone());
        rayon::spawn_broadcast(move |context| {
            // The caller runs `work`; a copy it picks up while waiting inside `work` must not
            // spin there.
            if Some(context.index()) == caller {
                return;
            }
            count.fetch_add(1, Ordering::AcqRel);
            // Each `yield_now` runs one pending job of the pool (a part of a parallel section)
            // if there is one.
            while !flag.load(Ordering::Acquire) {
                if rayon::yield_now() != Some(rayon::Yield::Executed) {
                    std::thread::yield_now();
                }
            }
        });
        // The caller must take no job while it waits: none exists yet but the spinners.
        let others = rayon::current_num_threads() - 1;
        while spinning.load(Ordering::Acquire) < others {
            std::thread::yield_now();
        }
        Self { done }
    }
}

#[cfg(feature = "parallel")]
impl Drop for KeepAwake {
    fn drop(&mut self) {
        self.done.store(true, std::sync::atomic::Ordering::Release);
    }
}

/// How the particles are shared among the threads in the pair loop and the list build: in
/// proportion to how fast each thread went through its share since the last rebuild.
///
/// Virtual CPUs are not equally fast: with both of two busy, one can run the `fluid` example
/// 20-25% slower than the other (docs/performance.md), so with an equal split the faster one
/// would wait for the slower at every step and two threads would give at most about 1.6 times
/// one. The forces do not depend on where the shares are cut (fixed-point sums), so neither
/// does the trajectory.
#[derive(Debug, Clone, Default)]
pub(crate) struct Balance {
    /// The fraction of the particles in each share; empty for equal shares.
    fractions: Vec<f64>,
    /// The particles per second of each share in the last measurement (kept to reuse).
    rates: Vec<f64>,
}

impl Balance {
    /// How far one update moves the fractions towards those the last measurement asks for:
    /// half way, so that one slow spell does not throw the split off.
    const RELAXATION: f64 = 0.5;
    /// The smallest share, as a fraction of an equal one; the largest is as much above.
    const LEAST: f64 = 0.5;

    /// The particle index where share `k` of `count` starts, out of `total`.
    pub(crate) fn start(&self, k: usize, count: usize, total: usize) -> usize {
        if self.fractions.len() != count {
            return k * total / count;
        }
        let before: f64 = self.fractions[..k].iter().sum();
        ((before * total as f64).round() as usize).min(total)
    }

    /// Moves the fractions towards those under which every share would have taken the same
    /// time, from each share's particle count and the seconds its thread spent on it. A
    /// measurement with an empty or untimed share is ignored.
    pub(crate) fn update(&mut self, measured: impl Iterator<Item = (usize, f64)>) {
        self.rates.clear();
        for (particles, seconds) in measured {
            if particles == 0 || seconds.is_nan() || seconds <= 0.0 {
                return;
            }
            self.rates.push(particles as f64 / seconds);
        }
        let count = self.rates.len();
        if count == 0 {
            return;
        }
        let equal = 1.0 / count as f64;
        if self.fractions.len() != count {
            self.fractions.clear();
            self.fractions.resize(count, equal);
        }
        let total_rate: f64 = self.rates.iter().sum();
        let (least, most) = (Self::LEAST * equal, (2.0 - Self::LEAST) * equal);
        for (fraction, rate) in self.fractions.iter_mut().zip(&self.rates) {
            let wanted = rate / total_rate;
            *fraction = (*fraction + Self::RELAXATION * (wanted - *fraction)).clamp(least, most);
        }
        let sum: f64 = self.fractions.iter().sum();
        for fraction in &mut self.fractions {
            *fraction /= sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Balance, Threads};

    /// Runs of a few parallel sections each, back to back: without the wait for the spinners
    /// in `KeepAwake::start`, every thread ended up spinning within a few thousand such runs at
    /// two to four threads (one in six sets of 10 000 at three). A hang fails the test at the
    /// watchdog, which the 30 000 runs beat by two orders of magnitude on a loaded machine.
    #[cfg(feature = "parallel")]
    #[test]
    fn back_to_back_runs_never_leave_every_thread_spinning() {
        let (finished, outcome) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut sums = Vec::new();
            for count in 2..=4 {
                let threads = Threads::new(Some(count)).expect("threads");
                let mut items = vec![[0_u64; 100]; 200];
                for run in 0..10_000 {
                    threads.install(|| {
                        for _ in 0..3 {
                            threads.for_each(&mut items, |item| {
                                item.iter_mut().for_each(|x| *x += run)
                            });
                        }
                    });
                }
                sums.push(items.iter().flatten().sum::<u64>());
            }
            finished.send(sums).expect("the test waits");
        });
        let sums = outcome
            .recv_timeout(std::time::Duration::from_secs(300))
            .expect("every thread spinning, none working");
        // Each of the 20 000 numbers gets 3 (0 + 1 + ... + 9 999) at every thread count.
        assert_eq!(sums, [20_000 * 3 * (9_999 * 10_000 / 2); 3]);
    }

    #[test]
    fn equal_shares_until_measured() {
        let balance = Balance::default();
        assert_eq!(
            (0..=3).map(|k| balance.start(k, 3, 10)).collect::<Vec<_>>(),
            [0, 3, 6, 10]
        );
    }

    #[test]
    fn shares_converge_to_equal_times() {
        // Thread 0 is 1.25 times slower than thread 1 per particle: equal times need
        // fractions 1/2.25 and 1.25/2.25.
        let mut balance = Balance::default();
        let total = 100_000;
        for _ in 0..40 {
            let cut = balance.start(1, 2, total);
            balance.update(
                [
                    (cut, 1.25 * cut as f64),
                    (total - cut, (total - cut) as f64),
                ]
                .into_iter(),
            );
        }
        let expected = (total as f64 / 2.25).round() as usize;
        assert!(balance.start(1, 2, total).abs_diff(expected) <= 1);
        assert_eq!(balance.start(2, 2, total), total);
    }

    #[test]
    fn shares_stay_within_limits_and_ignore_bad_measurements() {
        let mut balance = Balance::default();
        for _ in 0..40 {
            balance.update([(50, 1.0), (50, 1e-9)].into_iter());
        }
        // At most 1.5 times an equal share, after renormalising.
        assert_eq!(balance.start(1, 2, 1000), 250);
        let before = balance.start(1, 2, 1000);
        balance.update([(0, 1.0), (50, 1.0)].into_iter());
        balance.update([(50, 0.0), (50, 1.0)].into_iter());
        balance.update([(50, f64::NAN), (50, 1.0)].into_iter());
        assert_eq!(balance.start(1, 2, 1000), before);
    }
}
