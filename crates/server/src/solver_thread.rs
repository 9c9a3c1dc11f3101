//! Solver threads: the planner's work (a planning run, a session's automatic stage) runs on
//! a thread of its own at a lower OS scheduling priority than the rest of the server
//! (`hpom serve --solver-nice`, 10 by default), so request handling preempts it.
//!
//! The threads (`hpom-solver`) are kept for the next piece of work at the same nice value
//! (a priority can be lowered but, without privileges, not raised again); work never waits
//! for a thread, and one idle for [`IDLE_EXIT`] ends. The planner's own worker threads and
//! the outside planners it starts inherit the priority. On Linux the nice value is per
//! thread; elsewhere the work runs at the normal priority.
//!
//! Shorter CPU work of a request (a transition, a state's JSON) runs on tokio's blocking
//! threads instead ([`off_thread`]), never on the async workers.
//!
//! Design: docs/design/server.md (solver threads: why, and what reuse saved)

use crate::fault::ServiceError;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, mpsc};
use std::time::Duration;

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

/// How long a solver thread waits for more work before it ends.
pub const IDLE_EXIT: Duration = Duration::from_secs(30);

type Job = Box<dyn FnOnce() + Send>;

/// An idle solver thread: its nice value, its number and the sender of its own queue.
struct Idle {
    nice: i32,
    number: u64,
    jobs: mpsc::Sender<Job>,
}

/// The idle solver threads.
static IDLE: Mutex<Vec<Idle>> = Mutex::new(Vec::new());

/// The number of the next solver thread.
static NEXT: AtomicU64 = AtomicU64::new(0);

/// Starts `work` on a solver thread at nice value `nice` (0: the server's own priority) at
/// once, like `spawn_blocking`; the future waits for its result without blocking the async
/// workers.
pub fn run<T: Send + 'static>(
    nice: i32,
    work: impl FnOnce() -> T + Send + 'static,
) -> impl Future<Output = Result<T, SolverThreadError>> {
    let (tx, rx) = tokio::sync::oneshot::channel();
    let job: Job = Box::new(move || {
        let _ = tx.send(std::panic::catch_unwind(AssertUnwindSafe(work)));
    });
    let started = start(nice, job);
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

/// Hands `job` to an idle thread at `nice`, or to a new one.
fn start(nice: i32, job: Job) -> Result<(), SolverThreadError> {
    let mut job = job;
    loop {
        let idle = IDLE.lock().ok().and_then(|mut idle| {
            let k = idle.iter().rposition(|t| t.nice == nice)?;
            Some(idle.swap_remove(k).jobs)
        });
        let Some(worker) = idle else { break };
        match worker.send(job) {
            Ok(()) => return Ok(()),
            // That thread is gone (it cannot be: an idle thread leaves the list before it
            // stops listening); try the next one.
            Err(mpsc::SendError(back)) => job = back,
        }
    }
    let (tx, rx) = mpsc::channel::<Job>();
    let number = NEXT.fetch_add(1, Ordering::Relaxed);
    std::thread::Builder::new()
        .name("hpom-solver".into())
        .spawn(move || {
            lower_priority(nice);
            job();
            serve(nice, number, tx, rx);
        })
        .map(drop)
        .map_err(SolverThreadError::Spawn)
}

/// A solver thread's life after its first job: idle in the list, run what comes, end when
/// nothing came for [`IDLE_EXIT`].
fn serve(nice: i32, number: u64, tx: mpsc::Sender<Job>, rx: mpsc::Receiver<Job>) {
    loop {
        match IDLE.lock() {
            Ok(mut idle) => idle.push(Idle {
                nice,
                number,
                jobs: tx.clone(),
            }),
            Err(_) => return,
        }
        let job = match rx.recv_timeout(IDLE_EXIT) {
            Ok(job) => job,
            Err(_) => {
                // Leave the list, unless someone took this thread meanwhile: then its job is
                // on the way.
                let listed = IDLE.lock().ok().and_then(|mut idle| {
                    let k = idle.iter().position(|t| t.number == number)?;
                    idle.swap_remove(k);
                    Some(())
                });
                match listed {
                    Some(()) => return,
                    None => match rx.recv() {
                        Ok(job) => job,
                        Err(_) => return,
                    },
                }
            }
        };
        job();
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

/// Runs CPU work (a transition, (de)serialising a machine state) on a blocking thread, off
/// the async workers that answer requests.
pub async fn off_thread<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, ServiceError> + Send + 'static,
) -> Result<T, ServiceError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ServiceError::Internal(format!("a blocking task failed: {e}")))?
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

    /// A thread that finished its work takes the next work at its nice value (and keeps
    /// that nice value); work at another nice value gets another thread.
    #[cfg(target_os = "linux")]
    #[tokio::test]
    async fn an_idle_thread_takes_the_next_work_at_its_nice_value() {
        let tid = || rustix::thread::gettid().as_raw_nonzero().get();
        let first = run(13, tid).await.unwrap();
        // The result is sent before the thread lists itself as idle.
        let listed = || IDLE.lock().unwrap().iter().any(|t| t.nice == 13);
        let t0 = std::time::Instant::now();
        while !listed() {
            assert!(t0.elapsed() < Duration::from_secs(10), "never idle");
            std::thread::sleep(Duration::from_millis(1));
        }
        let (again, nice) = run(13, move || (tid(), current_nice())).await.unwrap();
        assert_eq!(again, first, "the idle thread was reused");
        assert!(nice >= 13, "nice {nice}");
        let other = run(14, tid).await.unwrap();
        assert_ne!(other, first, "another nice value, another thread");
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
