//! The process's heap in use, counted by the global allocator: what `hpom plan --memory`
//! and `hpom bench` hold the planner to.
//!
//! The planner itself (a pure crate) only estimates the bytes of the states it stores; the
//! allocator counts everything (the grounded task, heuristics' tables, queues, states), so
//! the limit a user sets is the one that holds. The allocator never refuses an allocation:
//! the planner's observer compares the count with the limit every few hundred expansions
//! and stops the search cleanly (exit 3, "memory limit"), instead of aborting the process.

use cap::Cap;
use std::alloc::System;

#[global_allocator]
static HEAP: Cap<System> = Cap::new(System, usize::MAX);

/// Bytes currently allocated on the heap by this process.
pub fn in_use() -> usize {
    HEAP.allocated()
}
