//! The worker threads of a command (`--threads N`).

use super::exit::CliError;
use clap::Args;

/// `--threads`: how many threads step the agents (results are bit-identical for any number).
#[derive(Args, Debug, Clone, Default)]
pub struct ThreadsArg {
    /// Worker threads (default: one per core; a run steps its agents on at most one per
    /// core). Results are bit-identical for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl ThreadsArg {
    /// Runs `f` on a pool of `--threads` threads, or on the global pool when not given; a pool
    /// that cannot start is a command-line error.
    pub fn install<T: Send>(&self, f: impl FnOnce() -> T + Send) -> Result<T, CliError> {
        match self.threads {
            None => Ok(f()),
            Some(0) => Err(CliError::Input("--threads: must be at least 1".into())),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|pool| pool.install(f))
                .map_err(|e| {
                    CliError::Input(format!("--threads {n}: cannot start the thread pool: {e}"))
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Zero threads is refused; a given number is the pool's size.
    #[test]
    fn thread_counts_are_checked_and_used() {
        assert!(ThreadsArg { threads: Some(0) }.install(|| ()).is_err());
        assert_eq!(
            ThreadsArg { threads: Some(2) }
                .install(rayon::current_num_threads)
                .unwrap(),
            2
        );
    }
}
