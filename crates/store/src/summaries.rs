//! The sessions' rows as last written, kept by a store that is its database's only writer
//! ([`crate::Store::with_summary_cache`]: the one server of a SQLite file), which answers
//! session reads from memory.
//!
//! Invariants: an entry is put only after its transaction committed; a newer revision always
//! wins; lease columns are not part of a summary. PostgreSQL stores never cache.
//!
//! Design: docs/design/storage.md (the session summary cache)

use crate::SessionId;
use crate::sessions::SessionSummary;
use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;

/// How many sessions' rows a cache keeps by default (about 4 KB each for the CE-4 day).
pub const DEFAULT_CAPACITY: usize = 4096;

/// Session rows by id, at most `capacity` of them (the oldest put goes first).
#[derive(Debug)]
pub struct Summaries {
    inner: Mutex<Inner>,
    capacity: usize,
}

#[derive(Debug, Default)]
struct Inner {
    map: HashMap<SessionId, SessionSummary>,
    /// The kept ids in the order they were first put.
    order: VecDeque<SessionId>,
}

impl Summaries {
    /// An empty cache of at most `capacity` rows (at least one).
    pub fn new(capacity: usize) -> Self {
        Summaries {
            inner: Mutex::default(),
            capacity: capacity.max(1),
        }
    }

    /// The row of `id`, if kept.
    pub fn get(&self, id: SessionId) -> Option<SessionSummary> {
        self.inner.lock().ok()?.map.get(&id).cloned()
    }

    /// Keeps `row` unless a newer revision of it is kept already.
    pub fn put(&self, row: &SessionSummary) {
        let Ok(mut m) = self.inner.lock() else {
            return;
        };
        let m = &mut *m;
        match m.map.get_mut(&row.id) {
            Some(kept) if kept.revision >= row.revision => {}
            Some(kept) => *kept = row.clone(),
            None => {
                m.map.insert(row.id, row.clone());
                m.order.push_back(row.id);
            }
        }
        while m.map.len() > self.capacity {
            match m.order.pop_front() {
                Some(old) => {
                    m.map.remove(&old);
                }
                None => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{JobId, JsonText, Timestamp};

    fn row(id: SessionId, revision: i64) -> SessionSummary {
        SessionSummary {
            id,
            job: JobId::new(),
            stage: crate::Stage::Solving,
            status: crate::SessionStatus::Running,
            revision,
            iteration: 1,
            summary: JsonText::from_value(&serde_json::json!({"r": revision})),
            last_error: None,
            created_at: Timestamp(0),
            updated_at: Timestamp(revision),
        }
    }

    #[test]
    fn newer_revisions_win_and_the_oldest_entry_goes_first() {
        let c = Summaries::new(2);
        let (a, b, d) = (SessionId::new(), SessionId::new(), SessionId::new());
        c.put(&row(a, 3));
        c.put(&row(a, 2));
        assert_eq!(
            c.get(a).map(|r| r.revision),
            Some(3),
            "an older row never wins"
        );
        c.put(&row(a, 4));
        assert_eq!(c.get(a).map(|r| r.revision), Some(4));
        c.put(&row(b, 1));
        c.put(&row(d, 1));
        assert_eq!(c.get(a), None, "the first put goes when full");
        assert_eq!(c.get(b).map(|r| r.revision), Some(1));
        assert_eq!(c.get(d).map(|r| r.revision), Some(1));
    }
}
