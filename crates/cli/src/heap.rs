//! The process's heap in use, counted by the global allocator: what `hpom plan --memory`
//! and `hpom bench` hold the planner to.
//!
//! The allocator counts everything and never refuses an allocation: the planner's observer
//! compares the count with the limit every few hundred expansions and stops the search
//! cleanly (exit 3, "memory limit"). Underneath is mimalloc.
//!
//! Design: docs/design/planner-search.md (the memory limit and the allocator)

use cap::Cap;
use mimalloc::MiMalloc;

#[global_allocator]
static HEAP: Cap<MiMalloc> = Cap::new(MiMalloc, usize::MAX);

/// Bytes currently allocated on the heap by this process.
pub fn in_use() -> usize {
    HEAP.allocated()
}
