//! Solver threads: the planner's work (a planning run, a session's automatic stage) runs on
//! a thread of its own at a lower OS scheduling priority than the rest of the server.
//!
//! Why: the server runs as many solvers as there are cores, and a solve uses its core to the
//! end of its time limit. At the same priority, the scheduler shares each core between a
//! solver and the threads that answer requests (and, on one machine, the database's own
//! processes), so a GET waits behind a search for whole time slices: that was most of the
//! GET p99 under load. At nice 10 a solver thread has about a tenth of the weight of a
//! nice-0 thread, so request handling preempts it as soon as it wakes, while the solvers
//! still get every cycle nobody else wants: the throughput of solving is the same on an
//! otherwise idle machine.
//!
//! Each piece of work gets a new thread (`hpom-solver`): a thread's priority can be lowered
//! but, without privileges, not raised again, so a thread of the shared blocking pool must
//! not be lowered. Starting a thread costs tens of microseconds; a stage costs milliseconds
//! or more. The planner's own worker threads (`--threads`) and the outside planners it
//! starts inherit the priority.
//!
//! On Linux, the nice value is per thread (`setpriority(PRIO_PROCESS, tid, n)`, through
//! rustix's safe wrappers); elsewhere the work runs at the normal priority.

use std::panic::AssertUnwindSafe;

/// The default nice value of solver threads (`--solver-nice`).
pub const DEFAULT_NICE: i32 = 10;

/// Why solver work gave no result.
#[derive(Debug, thiserror::Error)]
pub enum SolverThreadError {
    /// The OS refused to start a thread.
    #[error("cannot start a solver thread: {0}")]
    Spawn(std::io::Error),
    /// The work panicked.
    #[error("the solver thread panicked: {0}")]
    Panicked(String),
}

/// Starts `work` on a new thread at nice value `nice` (0: the server's own priority) at
/// once, like `spawn_blocking`; the future waits for its result without blocking the async
/// workers.
pub fn run<T: Send + 'static>(
    nice: i32,
    work: impl FnOnce() -> T + Send + 'static,
) -> impl Future<Output = Result<T, SolverThreadError>> {
    let (tx, rx) = tokio::sync::oneshot::channel();
    let started = std::thread::Builder::new()
        .name("hpom-solver".into())
        .spawn(move || {
            lower_priority(nice);
            let _ = tx.send(std::panic::catch_unwind(AssertUnwindSafe(work)));
        })
        .map_err(SolverThreadError::Spawn);
    async move {
        started?;
        match rx.await {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(panic)) => Err(SolverThreadError::Panicked(panic_message(&panic))),
            // The thread ended without sending: only an abort could do that, and then the
            // process is gone too; report it rather than hang.
            Err(_) => Err(SolverThreadError::Panicked("no result".into())),
        }
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a non-text panic".into())
}

/// Lowers the calling thread's priority to nice value `nice` (best effort: a refusal leaves
/// the work at the normal priority, which is only slower for the others).
fn lower_priority(nice: i32) {
    if nice <= 0 {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        let tid = rustix::thread::gettid();
        if let Err(e) = rustix::process::setpriority_process(Some(tid), nice) {
            tracing::debug!(error = %e, "cannot lower the solver thread's priority");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    fn current_nice() -> i32 {
        rustix::process::getpriority_process(Some(rustix::thread::gettid())).unwrap()
    }

    #[cfg(target_os = "linux")]
    #[tokio::test]
    async fn work_runs_lowered_and_the_caller_is_not() {
        let before = current_nice();
        let inside = run(7, current_nice).await.unwrap();
        assert!(inside >= 7, "nice {inside}");
        assert_eq!(
            current_nice(),
            before,
            "the caller's thread keeps its priority"
        );
        assert_eq!(run(0, current_nice).await.unwrap(), before);
    }

    /// Like `spawn_blocking`, the work starts without the future being polled: a caller may
    /// wait for the work's progress messages before it awaits the result.
    #[tokio::test]
    async fn work_starts_at_once() {
        let (tx, rx) = std::sync::mpsc::channel();
        let pending = run(DEFAULT_NICE, move || tx.send(()).unwrap());
        rx.recv_timeout(std::time::Duration::from_secs(10)).unwrap();
        pending.await.unwrap();
    }

    #[tokio::test]
    async fn a_panic_is_an_error_not_a_crash() {
        let e = run(DEFAULT_NICE, || -> u32 { panic!("boom") })
            .await
            .unwrap_err();
        assert!(e.to_string().contains("boom"), "{e}");
    }
}
