//! The process's heap in use, counted by the global allocator: what `hpom plan --memory`
//! and `hpom bench` hold the planner to.
//!
//! The planner itself (a pure crate) only estimates the bytes of the states it stores; the
//! allocator counts everything (the grounded task, heuristics' tables, queues, states), so
//! the limit a user sets is the one that holds. The allocator never refuses an allocation:
//! the planner's observer compares the count with the limit every few hundred expansions
//! and stops the search cleanly (exit 3, "memory limit"), instead of aborting the process.

//!
//! Underneath is mimalloc rather than the system's allocator: the service's transitions build
//! and drop large JSON trees on several threads, and glibc's malloc took about 30 % of the
//! server's CPU under the load benchmark (`cargo bench -p cli --bench load`).

use cap::Cap;
use mimalloc::MiMalloc;

#[global_allocator]
static HEAP: Cap<MiMalloc> = Cap::new(MiMalloc, usize::MAX);

/// Bytes currently allocated on the heap by this process.
pub fn in_use() -> usize {
    HEAP.allocated()
}
