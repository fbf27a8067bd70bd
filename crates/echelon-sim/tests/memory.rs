//! Memory stays independent of the horizon: a run that records every K-th step and keeps the
//! online metrics allocates nothing per step (counted with a global allocator that this test
//! binary installs).

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// A counting global allocator is `unsafe impl GlobalAlloc`, forwarding to the system's.
#![allow(unsafe_code)]

use echelon_model::formation::{FormationPattern, GeneratedFormation, GraphPattern};
use echelon_scenario::scenario::RecordParams;
use echelon_scenario::scenario::{FormationSpec, Scenario};
use echelon_sim::engine::{Observer, Parallelism, Simulation};
use echelon_sim::metrics::MetricsObserver;
use echelon_sim::record::CsvRecorder;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// The system allocator, counting allocations and the peak of live bytes.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Relaxed);
        let live = LIVE.fetch_add(layout.size(), Relaxed) + layout.size();
        PEAK.fetch_max(live, Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Relaxed);
        // SAFETY: `ptr` came from `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The counters are global: the tests measure one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// (allocations, peak live bytes above the start) during `run` of a 40-follower chain over
/// `horizon` seconds, recording every 10th step and keeping the metrics.
fn run_footprint(horizon: f64) -> (usize, usize) {
    run_footprint_with(horizon, Parallelism::Serial)
}

/// [`run_footprint`] with the agents stepped as `parallelism` says.
fn run_footprint_with(horizon: f64, parallelism: Parallelism) -> (usize, usize) {
    let mut s = Scenario::paper();
    s.formation = FormationSpec::Generated(GeneratedFormation {
        pattern: FormationPattern::Grid,
        graph: GraphPattern::Nearest,
        count: 40,
        ..GeneratedFormation::default()
    });
    s.time.horizon = horizon;
    let mut sim = Simulation::new(&s.clone().validated().unwrap())
        .unwrap()
        .with_parallelism(parallelism);
    let mut metrics = MetricsObserver::new(&s);
    let mut csv = CsvRecorder::new(
        std::io::sink(),
        RecordParams {
            every: 10,
            agents: vec![],
            ..RecordParams::default()
        },
    );
    let (allocations, live) = (ALLOCATIONS.load(Relaxed), LIVE.load(Relaxed));
    PEAK.store(live, Relaxed);
    {
        let mut obs: [&mut dyn Observer; 2] = [&mut metrics, &mut csv];
        sim.run(&mut obs);
    }
    let used = (
        ALLOCATIONS.load(Relaxed) - allocations,
        PEAK.load(Relaxed) - live,
    );
    assert!(csv.rows() > 0);
    used
}

#[test]
fn a_run_allocates_nothing_per_step() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (short_allocs, short_peak) = run_footprint(1.0);
    let (long_allocs, long_peak) = run_footprint(8.0);
    // 800 steps × 40 agents: one allocation per agent-step would be 32 000. What is allocated
    // is the first frame's set-up (metrics accumulators, recorder buffers) and the growth of a
    // reused text buffer when a later step formats to more characters.
    assert!(short_allocs < 64, "{short_allocs} allocations in 100 steps");
    assert!(
        long_allocs <= short_allocs + 16,
        "{long_allocs} allocations in 800 steps vs {short_allocs} in 100"
    );
    assert!(
        long_peak <= short_peak + short_peak / 4,
        "peak {long_peak} B over 800 steps vs {short_peak} B over 100"
    );
}

/// Stepped by the persistent workers of a parallel run on two threads: what the run
/// allocates (its threads, once) does not grow with the number of steps either.
#[test]
fn a_parallel_run_allocates_nothing_per_step() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let (short, _) = run_footprint_with(1.0, Parallelism::Parallel);
        let (long, _) = run_footprint_with(8.0, Parallelism::Parallel);
        assert!(
            long <= short + 16,
            "{long} allocations in 800 steps vs {short} in 100"
        );
    });
}
