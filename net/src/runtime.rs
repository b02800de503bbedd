//! The tokio runtime every process of the project runs on: multi-threaded (zenoh
//! panics on a current-thread runtime) with a given number of workers.
//!
//! Why this exists: the agent (one worker, which also owns the timer), the coordinator's
//! commands (one or two), the benchmarks and the tests all need the same builder; one
//! function keeps the choice in one place.

/// A multi-threaded runtime with `workers` worker threads, every driver enabled.
pub fn runtime(workers: usize) -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(workers.max(1))
        .enable_all()
        .build()
}

/// Runs `future` to its end on a fresh [`runtime`] of `workers` threads.
pub fn block_on<F: std::future::Future>(workers: usize, future: F) -> std::io::Result<F::Output> {
    Ok(runtime(workers)?.block_on(future))
}
