//! What several of the engine's integration tests share.

/// Runs `f` inside a rayon pool of `threads` threads (the engine's workers are that many).
pub fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
