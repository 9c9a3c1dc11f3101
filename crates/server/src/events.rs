//! Server-sent event streams over the stored events, resumable with `Last-Event-ID`.
//!
//! The database is the source of truth: a stream sends the stored events after the client's
//! last id, then waits for a wake-up from the [`EventHub`] (and, on PostgreSQL, reads again
//! every `--poll-ms`). A client that reconnects with `Last-Event-ID: N` gets exactly the
//! events after `N`, and a restart of the server loses none. A stream ends when its run or
//! session is finished and every event has been sent.
//!
//! Design: docs/design/server.md (event streams)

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
