//! Persistent step workers: threads that live for a whole run and step chunks of agents each
//! step, instead of being woken from rayon's pool every step.
//!
//! Measured before this (docs/performance.md, "Swarm scale"), handing every step to rayon
//! cost about 15 % of a 1000-agent step on two threads: its workers sleep between steps and
//! each step wakes them. Here the workers wait for the next step spinning briefly, then park;
//! they claim chunks from a shared word, so a thread that is descheduled (a busy core)
//! leaves its chunks to the others instead of holding the step up, and the caller claims
//! chunks too. The caller claims from the front of a step's chunks and the (odd) workers from
//! the back: each thread then steps about the same agents every step, whose controllers and
//! weights stay in its core's cache (measured: 1.17× less wall time on two threads at 1000
//! agents than claiming in one order, docs/performance.md). Which thread steps a chunk never changes a result: every agent writes only
//! its own data (engine docs), so the outcome is the serial loop's for any thread count.
//!
//! No crate offers a scoped pool whose per-call work borrows the caller's stack and whose
//! wait spins before it parks (rayon's `broadcast` wakes sleeping workers the same way its
//! `par_iter` does), hence this module. It holds the workspace's second `unsafe`: the
//! lifetime of the per-step closure is erased to hand it to the workers. Soundness rests on
//! one protocol, checked by the tests below: a worker calls the closure only for a chunk it
//! claimed in the closure's own round (the round and the unclaimed chunks are one atomic
//! word), and
//! [`StepWorkers::for_each`] returns only after every claimed chunk of its round is done.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// How long a waiting thread spins before it parks: long enough to catch the next step of
/// a busy run (a 1000-agent step is ~0.2 ms per thread), short enough not to starve a
/// process sharing the core.
const SPIN: Duration = Duration::from_micros(50);

/// The per-round closure with its lifetime erased (see the module's soundness note).
#[derive(Clone, Copy)]
struct Job {
    f: *const (dyn Fn(usize) + Sync),
    chunks: usize,
}

// SAFETY: the closure is `Sync`, so calling it from several threads is allowed; the pointer
// is only dereferenced while the round that published it is running (module note).
#[allow(unsafe_code)]
unsafe impl Send for Job {}

/// What the caller and the workers share.
struct Shared {
    /// The round (high 32 bits) and its unclaimed chunks `front..back` (16 bits each, see
    /// [`pack`]).
    claim: AtomicU64,
    /// The round's closure (valid while the round runs).
    job: Mutex<Option<Job>>,
    /// Chunks of the current round done.
    done: AtomicUsize,
    /// The payload of a closure that panicked on a worker, re-raised on the caller.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    /// Set to end the workers.
    stop: AtomicBool,
    /// Workers parked waiting for a round, and the condition they wait on.
    parked: AtomicUsize,
    round_lock: Mutex<()>,
    round_started: Condvar,
    /// Whether the caller is parked waiting for the round's end, and its condition.
    caller_parked: AtomicBool,
    end_lock: Mutex<()>,
    round_ended: Condvar,
}

/// The most chunks one round can have (the width of `front` and `back` in [`pack`]).
const MAX_CHUNKS: usize = 0xffff;

/// The claim word of round `round` with chunks `front..back` unclaimed.
fn pack(round: u64, front: usize, back: usize) -> u64 {
    (round << 32) | ((front as u64) << 16) | back as u64
}

/// The unclaimed chunks `front..back` of a claim word.
fn unpack_unclaimed(claim: u64) -> (usize, usize) {
    (((claim >> 16) & 0xffff) as usize, (claim & 0xffff) as usize)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panicking closure poisons nothing we rely on: the data behind the locks is plain.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Shared {
    /// Claims and runs chunks of round `round` until none is left; returns how many it ran.
    /// A thread claims from the front of the unclaimed chunks, or (`from_back`) from their
    /// end: with two threads each then steps mostly the same agents step after step, and their
    /// state stays in its own core's cache instead of moving between cores every step.
    ///
    /// The job is read once: it was published before the round, and it is replaced only
    /// after the round ends, which cannot happen while a chunk of it is unclaimed. A job
    /// read late belongs to a later round, and then the claim below fails on the round.
    fn work(&self, round: u64, from_back: bool) -> usize {
        let mut ran = 0;
        let Some(job) = *lock(&self.job) else {
            return ran;
        };
        loop {
            let current = self.claim.load(Ordering::Acquire);
            if current >> 32 != round {
                return ran;
            }
            let (front, back) = unpack_unclaimed(current);
            if front >= back {
                return ran;
            }
            let (chunk, claimed) = if from_back {
                (back - 1, pack(round, front, back - 1))
            } else {
                (front, pack(round, front + 1, back))
            };
            if self
                .claim
                .compare_exchange_weak(current, claimed, Ordering::AcqRel, Ordering::Acquire)
                .is_err()
            {
                continue;
            }
            // SAFETY: chunk `chunk` of round `round` is claimed and not yet done, so the
            // caller is still inside `for_each` of this round and the closure is alive.
            #[allow(unsafe_code)]
            let call = || unsafe { (*job.f)(chunk) };
            // A panic must not leave its chunk undone (the caller would wait for ever): it is
            // kept and raised again by the caller once the round ends.
            if let Err(payload) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)) {
                lock(&self.panic).get_or_insert(payload);
            }
            ran += 1;
            let finished = self.done.fetch_add(1, Ordering::SeqCst) + 1;
            if finished == job.chunks && self.caller_parked.load(Ordering::SeqCst) {
                let _g = lock(&self.end_lock);
                self.round_ended.notify_one();
            }
        }
    }

    /// A worker's life: wait for a round, work on it, until stopped. Odd workers claim from
    /// the back (the caller claims from the front).
    fn serve(&self, worker: usize) {
        let mut seen = 0u64;
        loop {
            let round = match self.next_round(seen) {
                Some(r) => r,
                None => return,
            };
            seen = round;
            self.work(round, worker % 2 == 1);
        }
    }

    /// Waits (spinning, then parked) for a round after `seen`; `None` once stopped.
    fn next_round(&self, seen: u64) -> Option<u64> {
        let fresh = |s: &Self| {
            let r = s.claim.load(Ordering::SeqCst) >> 32;
            (r != seen).then_some(r)
        };
        let start = Instant::now();
        let mut spins = 0u32;
        // The clock is read every 64 spins: reading it is dearer than a look at the round.
        while !spins.is_multiple_of(64) || start.elapsed() < SPIN {
            if self.stop.load(Ordering::Acquire) {
                return None;
            }
            if let Some(r) = fresh(self) {
                return Some(r);
            }
            spins = spins.wrapping_add(1);
            std::hint::spin_loop();
        }
        let mut guard = lock(&self.round_lock);
        // Announced before the last look, so that a round published after the look sees a
        // parked worker and wakes it (the caller publishes, then reads `parked`).
        self.parked.fetch_add(1, Ordering::SeqCst);
        let round = loop {
            if self.stop.load(Ordering::SeqCst) {
                break None;
            }
            if let Some(r) = fresh(self) {
                break Some(r);
            }
            guard = self
                .round_started
                .wait(guard)
                .unwrap_or_else(PoisonError::into_inner);
        };
        self.parked.fetch_sub(1, Ordering::SeqCst);
        round
    }

    fn wake_workers(&self) {
        if self.parked.load(Ordering::SeqCst) > 0 {
            let _g = lock(&self.round_lock);
            self.round_started.notify_all();
        }
    }
}

/// A set of persistent worker threads for one run (see the module docs).
pub(super) struct StepWorkers<'scope> {
    shared: &'scope Shared,
    /// The last round started (a cell: rounds are started by the caller alone, one at a
    /// time, which also keeps the workers' handle on the caller's thread).
    round: std::cell::Cell<u64>,
    threads: usize,
    /// Whether a step uses the workers or the caller alone.
    pub(super) adaptive: Adaptive,
}

impl<'scope> StepWorkers<'scope> {
    /// Runs `body` with `threads - 1` workers started in `scope` (the caller is the last
    /// thread); the workers end when `body` returns.
    pub(super) fn with<R>(threads: usize, body: impl FnOnce(&mut StepWorkers<'_>) -> R) -> R {
        let shared = Shared {
            claim: AtomicU64::new(0),
            job: Mutex::new(None),
            done: AtomicUsize::new(0),
            panic: Mutex::new(None),
            stop: AtomicBool::new(false),
            parked: AtomicUsize::new(0),
            round_lock: Mutex::new(()),
            round_started: Condvar::new(),
            caller_parked: AtomicBool::new(false),
            end_lock: Mutex::new(()),
            round_ended: Condvar::new(),
        };
        std::thread::scope(|scope| {
            for worker in 1..threads.max(1) {
                let shared = &shared;
                scope.spawn(move || shared.serve(worker));
            }
            let mut workers = StepWorkers {
                shared: &shared,
                round: std::cell::Cell::new(0),
                threads: threads.max(1),
                adaptive: Adaptive::new(),
            };
            // Stops the workers however `body` ends (a panic included), so the scope joins.
            struct Stop<'a>(&'a Shared);
            impl Drop for Stop<'_> {
                fn drop(&mut self) {
                    self.0.stop.store(true, Ordering::SeqCst);
                    let _g = lock(&self.0.round_lock);
                    self.0.round_started.notify_all();
                }
            }
            let _stop = Stop(&shared);
            body(&mut workers)
        })
    }

    /// The threads stepping (the workers and the caller).
    pub(super) fn threads(&self) -> usize {
        self.threads
    }

    /// Calls `f(c)` once for every chunk `c` in `0..chunks`, on the workers and the calling
    /// thread, and returns when every call has returned.
    pub(super) fn for_each(&self, chunks: usize, f: &(dyn Fn(usize) + Sync)) {
        if chunks == 0 {
            return;
        }
        if chunks > MAX_CHUNKS {
            // More than a claim word counts: the caller alone (never reached by the engine's
            // and observers' parts, at most MAX_PARTS).
            (0..chunks).for_each(f);
            return;
        }
        let s = self.shared;
        // The claim word holds 32 bits of the round: count modulo 2³² (a waiting worker only
        // looks for a round other than the last it saw).
        let round = (self.round.get() + 1) & 0xffff_ffff;
        self.round.set(round);
        // SAFETY (lifetime erasure): the pointer is used only for chunks of this round,
        // every one of which is done before this function returns (the wait below).
        #[allow(unsafe_code)]
        let f: *const (dyn Fn(usize) + Sync) = unsafe {
            std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static (dyn Fn(usize) + Sync)>(f)
        };
        *lock(&s.job) = Some(Job { f, chunks });
        s.done.store(0, Ordering::SeqCst);
        s.claim.store(pack(round, 0, chunks), Ordering::SeqCst);
        s.wake_workers();
        s.work(round, false);
        // Wait for the chunks other threads claimed: spin, then park.
        let start = Instant::now();
        let mut spins = 0u32;
        while s.done.load(Ordering::Acquire) < chunks {
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || start.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            let mut guard = lock(&s.end_lock);
            s.caller_parked.store(true, Ordering::SeqCst);
            while s.done.load(Ordering::SeqCst) < chunks {
                guard = s
                    .round_ended
                    .wait_timeout(guard, Duration::from_millis(1))
                    .unwrap_or_else(PoisonError::into_inner)
                    .0;
            }
            s.caller_parked.store(false, Ordering::SeqCst);
        }
        *lock(&s.job) = None;
        if let Some(payload) = lock(&s.panic).take() {
            std::panic::resume_unwind(payload);
        }
    }
}

/// The most parts a piece of work is cut into (each a slot on the stack, so that spreading
/// work allocates nothing).
pub const MAX_PARTS: usize = 64;

/// Spreads per-agent work over a parallel run's step workers: the engine's steps, and any
/// observer's (each [`super::Frame`] carries one). Outside a parallel run, or for a step the
/// run chose to take on one thread, the work runs on the calling thread, in order.
#[derive(Clone, Copy)]
pub struct Spread<'a> {
    workers: Option<&'a StepWorkers<'a>>,
}

impl std::fmt::Debug for Spread<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Spread({} threads)", self.threads())
    }
}

impl Spread<'static> {
    /// Work on the calling thread only.
    pub const SERIAL: Self = Spread { workers: None };
}

impl<'a> Spread<'a> {
    pub(super) fn on(workers: &'a StepWorkers<'a>) -> Self {
        Self {
            workers: Some(workers),
        }
    }

    /// Runs `body` with a spread over `threads` threads (persistent workers that end when it
    /// returns): what a parallel run gives its observers, for work outside a run.
    pub fn with_threads<R>(threads: usize, body: impl FnOnce(Spread<'_>) -> R) -> R {
        StepWorkers::with(threads, |w| body(Spread::on(w)))
    }

    /// How many threads share the work.
    pub fn threads(&self) -> usize {
        self.workers.map_or(1, |w| w.threads)
    }

    /// Calls `f(i, part)` for every part (the first [`MAX_PARTS`] of `parts`, the rest
    /// dropped unused: cut the work into at most that many), each exactly once, on whichever
    /// thread is free. What a part computes it writes through what it borrows: the parts are
    /// not given back, so that no array of them is copied each step (giving them back cost
    /// about 3 % of a 1 000-agent step on two threads, docs/performance.md).
    pub fn parts<P: Send>(
        &self,
        parts: impl IntoIterator<Item = P>,
        f: impl Fn(usize, &mut P) + Sync,
    ) {
        let mut slots: [Option<Mutex<P>>; MAX_PARTS] = std::array::from_fn(|_| None);
        let mut count = 0;
        for (slot, part) in slots.iter_mut().zip(parts) {
            *slot = Some(Mutex::new(part));
            count += 1;
        }
        let run = |i: usize| {
            if let Some(part) = &slots[i] {
                f(i, &mut lock(part));
            }
        };
        match self.workers {
            Some(w) if count > 1 => w.for_each(count, &run),
            _ => (0..count).for_each(run),
        }
    }
}

/// Chooses, step by step, between stepping on every thread and on the caller alone, by
/// timing both. A window of probe steps of each kind now and then gives an estimate of each
/// kind's mean step time; every thread is chosen only where its estimate is clearly lower
/// ([`Adaptive::PARALLEL_MARGIN`]). The chosen kind's own steps are then timed in blocks
/// ([`Adaptive::BLOCK`]), and each block's mean replaces its estimate, so a choice that its
/// own steps contradict is dropped for the rest of the period. Both kinds of estimate leave out
/// what a few steps cost once, not every step: the first step of each probe burst (the switch
/// from the other kind, when the worker wakes and the agents' state moves between the cores'
/// caches) and a block's few slowest steps ([`Block`]; a pause of the whole machine, 4 ms on
/// the virtual machine of docs/performance.md, made one block of 64 every-thread steps look
/// slower than the caller alone, which then held for the rest of the run).
/// Either choice gives the same results (the module note); this only keeps a second thread
/// from costing time when another process holds its core, where waiting for a chunk that a
/// descheduled thread holds is dearer than the chunks it would have stepped.
///
/// Why the blocks: beside a busy core a probe window flatters every thread. A worker woken
/// from parking is run at once (the scheduler credits it the time it slept), so for the few
/// milliseconds of a window both threads step at full speed; over a longer stretch the busy
/// process takes its share of the core, and steps wait for the chunks of a descheduled worker
/// (measured: probes at 80–100 µs a step, held steps at 200–220 µs, the caller alone at
/// 165 µs; 1 000 agents, fast).
#[derive(Debug, Clone)]
pub(super) struct Adaptive {
    /// Steps into the current period.
    step: u32,
    /// The period's length: four times longer each period (up to [`Adaptive::LONGEST`]),
    /// since the blocks watch the choice in force; only a change for the better of the kind
    /// not chosen waits for the next window, and a period whose choice a block overturned
    /// ends [`Adaptive::reprobe`] steps after it.
    period: u32,
    /// How soon after a block overturns the choice the next window comes \[steps\]: from
    /// [`Adaptive::SHORTEST`], four times longer each time in a row that it happens (beside a
    /// busy core, where every window flatters every thread), back to the shortest after a
    /// period without. The other kind's estimate is as old as the last window, and a slow
    /// stretch of the whole machine can overturn a choice that is right once it passes
    /// (measured, quiet machine: a 4 ms pause and 100 steps at 2–4 times the cost held the
    /// caller alone for 800 steps, at 0.1 ms a step more).
    reprobe: u32,
    /// Whether a block overturned the choice in this period.
    overturned: bool,
    /// Steps of the run's start still to take on every thread before the first window
    /// ([`Adaptive::WARM_UP`]).
    warm_up: u32,
    /// Summed step times of the window's probes (serial, parallel) \[s\].
    probes: [f64; 2],
    /// How many probe steps of each kind (serial, parallel) the window has taken.
    probed: [u32; 2],
    /// The latest mean step time of each kind (serial, parallel) \[s\]: from the last window,
    /// or for the kind held since, from its last block.
    estimate: [f64; 2],
    /// The held kind's current block of steps.
    block: Block,
    /// The choice for the rest of the period.
    parallel: bool,
}

impl Adaptive {
    /// Probe steps of each kind per window.
    const PROBES: u32 = 24;
    /// The window's probes come in bursts of this many steps of one kind, in the order
    /// serial, parallel, parallel, serial: a palindrome, so that a step time that drifts
    /// steadily through the window (the run's start, where steps cost up to 1.5 times more)
    /// weighs on both kinds alike. Long bursts, because each change to every thread wakes a
    /// parked worker.
    const BURST: u32 = Self::PROBES / 2;
    /// The window's length in steps.
    const WINDOW: u32 = 2 * Self::PROBES;
    /// Probe steps of each kind a window records: all but the first of each burst.
    const RECORDED: u32 = Self::PROBES - Self::PROBES / Self::BURST;
    /// Every thread is chosen only when its estimate is less than this fraction of the caller's
    /// alone. Beside a busy core the two are about equally fast on average, and a window of
    /// probes that happened to favour every thread then held for a whole period of slower
    /// steps (measured: 1 000 agents, a busy loop on one core, in 2 of 6 runs every thread was
    /// chosen for a third of the steps at 0.36–0.39 ms against 0.33–0.35 ms alone). On a quiet
    /// machine every thread takes about half the time.
    const PARALLEL_MARGIN: f64 = 0.9;
    /// Held steps per block.
    const BLOCK: u32 = 64;
    /// Steps the run starts with on every thread, untimed, before the first window: the
    /// worker's first steps bring its share of the swarm into its core's cache (measured: the
    /// first ten parallel steps of a 1 000-agent run at 330–400 µs, then 210 µs, against 260 µs
    /// for the caller alone), which made 2 of 18 quiet runs choose the caller alone for their
    /// first period.
    const WARM_UP: u32 = 12;
    /// The shortest and longest periods \[steps\].
    const SHORTEST: u32 = 256;
    const LONGEST: u32 = 4096;

    /// The mean probe step of one kind in this window \[s\].
    fn mean(&self, parallel: bool) -> f64 {
        let k = usize::from(parallel);
        self.probes[k] / f64::from(self.probed[k].max(1))
    }

    /// Whether estimates `[serial, parallel]` choose every thread.
    fn choose(estimate: [f64; 2]) -> bool {
        estimate[1] < Self::PARALLEL_MARGIN * estimate[0]
    }

    /// Starts parallel: [`Adaptive::WARM_UP`] steps, then the first window.
    pub(super) fn new() -> Self {
        Self {
            step: 0,
            period: Self::SHORTEST,
            reprobe: Self::SHORTEST,
            overturned: false,
            warm_up: Self::WARM_UP,
            probes: [0.0; 2],
            probed: [0; 2],
            estimate: [0.0; 2],
            block: Block::default(),
            parallel: true,
        }
    }

    /// Whether the next step runs on every thread.
    pub(super) fn parallel(&self) -> bool {
        if self.warm_up > 0 {
            true
        } else if self.step < Self::WINDOW {
            // Bursts serial, parallel, parallel, serial (see BURST).
            matches!(self.step / Self::BURST, 1 | 2)
        } else {
            self.parallel
        }
    }

    /// Records how long the step just taken lasted (`parallel` as [`Adaptive::parallel`] said).
    pub(super) fn record(&mut self, parallel: bool, seconds: f64) {
        if self.warm_up > 0 {
            self.warm_up -= 1;
            return;
        }
        let k = usize::from(parallel);
        if self.step < Self::WINDOW {
            // A burst's first step pays for the switch (see the type's docs): not recorded.
            if !self.step.is_multiple_of(Self::BURST) {
                self.probes[k] += seconds;
                self.probed[k] += 1;
            }
            // The parallel probes already took longer than the margin allows for all of them
            // (the serial probes' mean standing for those not yet taken), or are clearly
            // slower on average after two (one unlucky step decides nothing): parallel cannot
            // win, so the window ends here. Beside a busy core a parallel step can wait
            // milliseconds for a descheduled thread's chunk, and a full window of them would
            // cost more than the steps it decides.
            let allowed = Self::PARALLEL_MARGIN * self.mean(false) * f64::from(Self::RECORDED);
            let too_long = self.probes[1] > allowed;
            let clearly_slower = self.probed[1] >= 2 && self.mean(true) > 1.5 * self.mean(false);
            if parallel && (too_long || clearly_slower) {
                self.step = Self::WINDOW - 1;
            }
            self.step += 1;
            if self.step == Self::WINDOW {
                self.estimate = [self.mean(false), self.mean(true)];
                self.parallel = Self::choose(self.estimate);
                self.block = Block::default();
            }
        } else {
            self.step += 1;
            self.block.push(seconds);
            if self.block.count == Self::BLOCK {
                self.estimate[k] = self.block.trimmed_mean();
                let choice = Self::choose(self.estimate);
                if choice != self.parallel && !self.overturned {
                    self.overturned = true;
                    self.period = self.period.min(self.step + self.reprobe);
                    self.reprobe = (self.reprobe * 4).min(Self::LONGEST);
                }
                self.parallel = choice;
                self.block = Block::default();
            }
        }
        if self.step >= self.period {
            self.step = 0;
            self.period = (self.period * 4).min(Self::LONGEST);
            if !self.overturned {
                self.reprobe = Self::SHORTEST;
            }
            self.overturned = false;
            self.probes = [0.0; 2];
            self.probed = [0; 2];
        }
    }
}

/// A block of held steps: their summed times and the [`Block::TRIM`] slowest of them, which
/// its mean leaves out.
#[derive(Debug, Clone, Copy, Default)]
struct Block {
    /// Summed step times \[s\].
    sum: f64,
    /// Steps in the block.
    count: u32,
    /// The slowest step times so far, slowest first (0 where fewer were taken).
    slowest: [f64; Block::TRIM],
}

impl Block {
    /// Slowest steps a block's mean leaves out: a few pauses of the machine in 64 steps are
    /// left out, while a held kind that is slow at every few steps (every thread beside a busy
    /// core) still shows.
    const TRIM: usize = 4;

    /// Adds a step of `seconds`.
    fn push(&mut self, seconds: f64) {
        self.sum += seconds;
        self.count += 1;
        let mut v = seconds;
        for s in &mut self.slowest {
            if v > *s {
                core::mem::swap(&mut v, s);
            }
        }
    }

    /// The mean step time without the slowest [`Block::TRIM`] (which must have been taken).
    fn trimmed_mean(&self) -> f64 {
        let kept = self.count.saturating_sub(Self::TRIM as u32).max(1);
        (self.sum - self.slowest.iter().sum::<f64>()) / f64::from(kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    /// A fresh rule past its warm-up, whose steps are on every thread and untimed (they are
    /// given absurd times here, which would upset every choice below if they counted).
    fn warmed() -> Adaptive {
        let mut a = Adaptive::new();
        for _ in 0..Adaptive::WARM_UP {
            assert!(a.parallel(), "a warm-up step on the caller alone");
            a.record(true, 1e9);
        }
        a
    }

    /// Every chunk of every round runs exactly once, whatever the number of threads (more
    /// threads than cores included, where workers are descheduled mid-round), and a round's
    /// closure may borrow the caller's stack.
    #[test]
    fn every_chunk_runs_once_per_round() {
        for threads in [1, 2, 3, 8] {
            StepWorkers::with(threads, |w| {
                for round in 0..300u32 {
                    let chunks = (round as usize % 17) + 1;
                    let counts: Vec<AtomicU32> = (0..chunks).map(|_| AtomicU32::new(0)).collect();
                    let local = round; // on the caller's stack
                    w.for_each(chunks, &|c| {
                        counts[c].fetch_add(local + 1, Ordering::Relaxed);
                    });
                    for (c, n) in counts.iter().enumerate() {
                        assert_eq!(
                            n.load(Ordering::Relaxed),
                            round + 1,
                            "chunk {c}, {threads} threads"
                        );
                    }
                }
            });
        }
    }

    /// With two threads the caller's chunks are a prefix of the round and the worker's the rest
    /// (they claim from opposite ends), so each keeps stepping about the same agents; chunks
    /// are slow enough here that the worker gets some whenever it is awake.
    #[test]
    fn two_threads_claim_from_opposite_ends() {
        let caller = std::thread::current().id();
        StepWorkers::with(2, |w| {
            let mut worker_ran = 0;
            for _ in 0..50 {
                let chunks = 16;
                let by_caller: Vec<AtomicBool> =
                    (0..chunks).map(|_| AtomicBool::new(false)).collect();
                w.for_each(chunks, &|c| {
                    by_caller[c].store(std::thread::current().id() == caller, Ordering::Relaxed);
                    std::thread::sleep(Duration::from_micros(200));
                });
                let mine: Vec<bool> = by_caller
                    .iter()
                    .map(|b| b.load(Ordering::Relaxed))
                    .collect();
                let split = mine.iter().take_while(|&&m| m).count();
                assert!(
                    mine[split..].iter().all(|&m| !m),
                    "the caller's chunks are not a prefix: {mine:?}"
                );
                worker_ran += chunks - split;
            }
            assert!(worker_ran > 0, "the worker never claimed a chunk");
        });
    }

    /// Rounds keep working across the claim word's 32-bit wrap (after 2³² rounds, e.g. a
    /// run of a few hundred million steps with observers spreading work).
    #[test]
    fn rounds_run_across_the_32_bit_wrap() {
        // On its own thread, so that a round that never completes fails the test instead of
        // hanging it.
        let (done, finished) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            StepWorkers::with(2, |w| {
                w.round.set(u64::from(u32::MAX) - 3);
                for _ in 0..8 {
                    let sum = AtomicUsize::new(0);
                    w.for_each(10, &|c| {
                        sum.fetch_add(c + 1, Ordering::Relaxed);
                    });
                    assert_eq!(sum.load(Ordering::Relaxed), 55, "round {}", w.round.get());
                }
                assert!(w.round.get() < 8, "the round wrapped");
            });
            done.send(()).unwrap();
        });
        assert!(
            finished.recv_timeout(Duration::from_secs(20)).is_ok(),
            "rounds across the wrap did not complete"
        );
    }

    /// The claim word keeps the round and both ends apart.
    #[test]
    fn claim_words_pack_and_unpack() {
        for (round, front, back) in [
            (0u64, 0, 0),
            (1, 0, 64),
            (7, 3, 9),
            (u32::MAX as u64, MAX_CHUNKS, MAX_CHUNKS),
        ] {
            let word = pack(round, front, back);
            assert_eq!(word >> 32, round);
            assert_eq!(unpack_unclaimed(word), (front, back));
        }
    }

    /// After each pair of probes every thread is chosen where it was clearly faster and the
    /// caller alone otherwise (0.95 of the caller's time is not enough, 0.85 is), and a choice
    /// that holds is probed less and less often.
    #[test]
    fn the_faster_stepping_is_chosen() {
        for (serial, parallel, want) in [
            (2.0, 1.0, true),
            (1.0, 1.5, false),
            (1.0, 0.95, false),
            (1.0, 0.85, true),
        ] {
            let mut a = warmed();
            let mut chosen = Vec::new();
            let mut probes = 0;
            for _ in 0..10_000 {
                let p = a.parallel();
                let probing = a.step < Adaptive::WINDOW;
                if probing {
                    probes += 1;
                } else {
                    chosen.push(p);
                }
                a.record(p, if p { parallel } else { serial });
            }
            assert!(
                chosen.iter().all(|&c| c == want),
                "serial {serial} s, parallel {parallel} s"
            );
            // Periods grow to the longest: far fewer probes than one pair per 64 steps.
            assert!(probes < 10_000 / 256 * 48 / 2, "{probes} probe steps");
        }
    }

    /// When parallel steps are clearly slower, a probe window stops after two recorded ones
    /// (three steps: a burst's first is not recorded); when they are a little slower, once the
    /// recorded ones have taken longer than the serial ones would.
    #[test]
    fn slow_parallel_probes_end_their_window_early() {
        let (serial, parallel) = (1.0, 10.0);
        let mut a = warmed();
        let mut parallel_probes_in_window = 0;
        for _ in 0..20_000 {
            let probing = a.step < Adaptive::WINDOW;
            let p = a.parallel();
            if probing && p {
                parallel_probes_in_window += 1;
                assert!(
                    parallel_probes_in_window <= 3,
                    "{parallel_probes_in_window}"
                );
            }
            if !probing {
                assert!(!p, "parallel chosen although slower");
                parallel_probes_in_window = 0;
            }
            a.record(p, if p { parallel } else { serial });
        }
        // 1.25 times slower: not clearly, so the window runs until the recorded parallel
        // probes' total passes what the margin allows (0.9 · 22 s: the 16th recorded probe,
        // the 18th parallel step).
        let mut a = warmed();
        let mut taken = 0;
        while a.step < Adaptive::WINDOW && taken < 100 {
            let p = a.parallel();
            taken += u32::from(p);
            a.record(p, if p { 1.25 } else { 1.0 });
        }
        assert_eq!(taken, 18);
        assert!(!a.parallel());
    }

    /// Probes that flatter every thread (0.5 s a step) are overruled by the held steps
    /// themselves (1.5 s against 1.0 s alone): after one block every period runs on the caller
    /// alone, and the measured estimate keeps it there.
    #[test]
    fn a_choice_its_own_steps_contradict_is_dropped() {
        let mut a = warmed();
        let mut held_parallel_in_period = 0;
        let mut periods = 0;
        for _ in 0..20_000 {
            let probing = a.step < Adaptive::WINDOW;
            if a.step == 0 {
                held_parallel_in_period = 0;
                periods += 1;
            }
            let p = a.parallel();
            if !probing && p {
                held_parallel_in_period += 1;
                assert!(
                    held_parallel_in_period <= Adaptive::BLOCK,
                    "{held_parallel_in_period} held parallel steps in period {periods}"
                );
            }
            let t = match (p, probing) {
                (false, _) => 1.0,
                (true, true) => 0.5,
                (true, false) => 1.5,
            };
            a.record(p, t);
        }
        assert!(periods >= 5, "{periods} periods");
        // And the other way round: the caller alone chosen by its probes but slow when held
        // (2.0 s against 1.0 s for every thread) gives way to every thread after one block.
        let mut a = warmed();
        let mut held_serial = 0;
        for _ in 0..5_000 {
            let probing = a.step < Adaptive::WINDOW;
            let p = a.parallel();
            held_serial += u32::from(!probing && !p);
            let t = match (p, probing) {
                (true, _) => 1.0,
                (false, true) => 0.5,
                (false, false) => 2.0,
            };
            a.record(p, t);
        }
        assert!(
            held_serial <= 4 * Adaptive::BLOCK,
            "{held_serial} held serial steps"
        );
    }

    /// A few pauses in a block (4 steps of 100 s among 0.5 s ones, against 1.0 s alone) leave
    /// every thread chosen; a pause every 8 steps does not.
    #[test]
    fn a_few_pauses_in_a_block_change_nothing() {
        for (pause_every, want) in [(16, true), (8, false)] {
            let mut a = warmed();
            let mut held = 0u32;
            let mut wrong = 0u32;
            for _ in 0..10_000 {
                let probing = a.step < Adaptive::WINDOW;
                let p = a.parallel();
                let t = if !p {
                    1.0
                } else if !probing && held.is_multiple_of(pause_every) {
                    100.0
                } else {
                    0.5
                };
                if !probing {
                    held += 1;
                    // The first block of each period decides; count the choices after it.
                    if a.step >= Adaptive::WINDOW + Adaptive::BLOCK {
                        wrong += u32::from(p != want);
                    }
                }
                a.record(p, t);
            }
            assert_eq!(wrong, 0, "a pause every {pause_every} steps");
        }
    }

    /// What a switch costs once (the first step of each parallel burst, 10 s against 0.5 s
    /// after it and 1.0 s alone) does not count against every thread; counted, it would have
    /// made every thread look slower (1.29 s a step).
    #[test]
    fn a_bursts_first_step_is_not_counted() {
        let mut a = warmed();
        while a.step < Adaptive::WINDOW {
            let p = a.parallel();
            let first = a.step.is_multiple_of(Adaptive::BURST);
            a.record(
                p,
                if !p {
                    1.0
                } else if first {
                    10.0
                } else {
                    0.5
                },
            );
        }
        assert!(a.parallel());
    }

    /// A slow stretch of the whole machine (both kinds 3 s a step for 150 steps) that overturns
    /// a right choice (every thread, 0.5 s against 1.0 s) is followed by a window soon after:
    /// every thread is chosen again within the re-probe delay, a window and a block, not at
    /// the end of a 4 096-step period.
    #[test]
    fn a_choice_overturned_by_a_slow_stretch_is_probed_again_soon() {
        let mut a = warmed();
        // Into a long period first.
        for _ in 0..2_000 {
            let p = a.parallel();
            a.record(p, if p { 0.5 } else { 1.0 });
        }
        let slow = 1_500..1_650;
        let mut serial_after = None;
        let mut parallel_again = None;
        for i in 0..3_000u32 {
            let p = a.parallel();
            if i > slow.end && !p && serial_after.is_none() {
                serial_after = Some(i);
            }
            if serial_after.is_some() && p && parallel_again.is_none() {
                parallel_again = Some(i);
            }
            let t = if slow.contains(&i) {
                3.0
            } else if p {
                0.5
            } else {
                1.0
            };
            a.record(p, t);
        }
        let (Some(serial), Some(again)) = (serial_after, parallel_again) else {
            panic!("the slow stretch never overturned the choice, or it never came back");
        };
        assert!(
            again - serial <= Adaptive::SHORTEST + Adaptive::WINDOW + Adaptive::BLOCK,
            "the caller alone held from step {serial} to {again}"
        );
    }

    /// Step times falling steadily through the window (a run's start) favour neither kind:
    /// every thread 0.95 times the caller's time is still not chosen (the margin), 0.85 times is.
    /// Probing all of one kind before the other would have chosen every thread in both cases.
    #[test]
    fn a_drift_through_the_window_favours_neither_kind() {
        for (ratio, want) in [(0.95, false), (0.85, true)] {
            let mut a = warmed();
            while a.step < Adaptive::WINDOW {
                let p = a.parallel();
                let drift = 2.0 - f64::from(a.step) / f64::from(Adaptive::WINDOW);
                a.record(p, drift * if p { ratio } else { 1.0 });
            }
            assert_eq!(a.parallel(), want, "ratio {ratio}");
        }
    }

    /// Rounds far apart in time (the workers park between them) still complete.
    #[test]
    fn parked_workers_wake_for_the_next_round() {
        StepWorkers::with(3, |w| {
            for _ in 0..5 {
                std::thread::sleep(Duration::from_millis(5));
                let sum = AtomicUsize::new(0);
                w.for_each(40, &|c| {
                    sum.fetch_add(c, Ordering::Relaxed);
                });
                assert_eq!(sum.load(Ordering::Relaxed), 40 * 39 / 2);
            }
        });
    }

    /// A chunk that panics on any thread ends the round with that panic on the caller, and
    /// the workers still stop (the scope joins).
    #[test]
    fn a_panicking_chunk_is_raised_on_the_caller() {
        let caught = std::panic::catch_unwind(|| {
            StepWorkers::with(2, |w| {
                w.for_each(64, &|c| {
                    if c == 37 {
                        panic!("chunk 37");
                    }
                });
            })
        });
        let payload = caught.expect_err("the panic reaches the caller");
        assert_eq!(payload.downcast_ref::<&str>(), Some(&"chunk 37"));
    }

    /// Slow chunks: the caller waits (parks) until the workers' chunks are done.
    #[test]
    fn the_caller_waits_for_slow_chunks() {
        StepWorkers::with(2, |w| {
            let done = AtomicUsize::new(0);
            w.for_each(4, &|_| {
                std::thread::sleep(Duration::from_millis(3));
                done.fetch_add(1, Ordering::SeqCst);
            });
            assert_eq!(done.load(Ordering::SeqCst), 4);
        });
    }
}
