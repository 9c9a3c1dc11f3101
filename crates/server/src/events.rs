//! Server-sent event streams over the stored events, resumable with `Last-Event-ID`.
//!
//! The database is the source of truth: a stream reads the stored events after the client's
//! last id, sends them, and when it has caught up waits for a wake-up from the [`EventHub`]
//! (an in-process broadcast of "stream X has new events") before reading again; on
//! PostgreSQL, where other servers append events this one hears nothing of, it also reads
//! again every poll interval (`hpom serve --poll-ms`, 250 ms by default). A client that
//! reconnects with `Last-Event-ID: N` therefore gets exactly the events after `N`, whether
//! they were appended before, during or after its absence, and a restart of the server loses
//! none of them. The same function serves planning runs and sessions; a stream ends when
//! its run or session is finished and every event has been sent.

use store::EventStream;
use tokio::sync::broadcast;

/// Wakes event streams: a broadcast of the streams that have new events.
#[derive(Clone)]
pub struct EventHub {
    tx: broadcast::Sender<EventStream>,
}

impl Default for EventHub {
    fn default() -> Self {
        Self::new()
    }
}

impl EventHub {
    /// A hub with no listeners.
    pub fn new() -> Self {
        let (tx, _) = broadcast::channel(1024);
        EventHub { tx }
    }

    /// Says that `stream` has new events (after they are committed).
    pub fn notify(&self, stream: EventStream) {
        // No receivers is fine: nobody is watching.
        let _ = self.tx.send(stream);
    }

    /// A receiver of the streams that have news from now on.
    pub fn subscribe(&self) -> broadcast::Receiver<EventStream> {
        self.tx.subscribe()
    }
}
