//! Server-sent event streams over the stored events, resumable with `Last-Event-ID`.
//!
//! The database is the source of truth: a stream sends the stored events after the client's
//! last id, then waits for a wake-up from the [`EventHub`] (and, on PostgreSQL, reads again
//! every `--poll-ms`). A client that reconnects with `Last-Event-ID: N` gets exactly the
//! events after `N`, and a restart of the server loses none. A stream ends when its run or
//! session is finished and every event has been sent.
//!
//! Design: docs/design/server.md (event streams)

use crate::error::ApiError;
use crate::state::AppState;
use axum::http::HeaderMap;
use axum::response::sse::{Event as SseEvent, KeepAlive, Sse};
use futures_util::Stream;
use std::collections::VecDeque;
use std::convert::Infallible;
use store::{Event, EventStream};
use tokio::sync::broadcast;

/// One server-sent event as the OpenAPI document describes it (the body schema of the
/// `text/event-stream` responses, each event read as its fields). Only the documentation
/// uses this type: the streams are written by [`sse`].
#[derive(Clone, Debug, utoipa::ToSchema)]
pub struct ServerSentEvent {
    /// The event's number in its stream, from 1: what `Last-Event-ID` and `after` take.
    #[schema(pattern = "^[1-9][0-9]*$")]
    pub id: String,
    /// Its kind: `status`, `progress`, `plan_found` for planning runs; `stage`,
    /// `planner_progress`, `report_ready` for sessions (more may be added).
    #[schema(min_length = 1)]
    pub event: String,
    /// Its data, a JSON object as text.
    #[schema(pattern = "^\\{")]
    pub data: String,
}

/// How many events one read takes from the database.
const BATCH: u32 = 100;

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

    fn subscribe(&self) -> broadcast::Receiver<EventStream> {
        self.tx.subscribe()
    }
}

/// The event number to resume after: `Last-Event-ID` (what browsers send on reconnecting),
/// else the `after` query parameter, else 0 (from the start). Event numbers are from 1, so
/// a negative one is refused (`400 invalid_query`), as the document's `minimum: 0` says.
pub fn resume_point(headers: &HeaderMap, after: Option<i64>) -> Result<i64, ApiError> {
    let after = match after {
        Some(n) if n < 0 => {
            return Err(ApiError::BadRequest {
                code: "invalid_query",
                message: format!("after must be an event number (0 or more), found {n}"),
                details: serde_json::json!({"parameter": "after"}),
            });
        }
        other => other.unwrap_or(0),
    };
    match headers.get("last-event-id") {
        Some(v) => {
            // An empty one too is refused: a browser sends the header only when it has an
            // event id, and the document's integer has no empty form.
            let text = v.to_str().unwrap_or("").trim();
            text.parse::<i64>().ok().filter(|n| *n >= 0).ok_or_else(|| {
                ApiError::bad_request(
                    "invalid_last_event_id",
                    format!("Last-Event-ID must be an event number, found {text:?}"),
                )
            })
        }
        None => Ok(after),
    }
}

/// Whether the stream's owner is finished, so that nothing more will be appended.
async fn is_closed(state: &AppState, stream: EventStream) -> bool {
    match stream {
        EventStream::Run(id) => match state.store.get_run(id).await {
            Ok(run) => run.status.is_terminal(),
            Err(_) => true,
        },
        // A session in a terminal stage (accepted, cancelled, failed) takes no more events.
        EventStream::Session(id) => match state.store.get_session_summary(id).await {
            Ok(s) => s.status == crate::sessions::FINISHED,
            Err(_) => true,
        },
    }
}

struct Cursor {
    state: AppState,
    stream: EventStream,
    last: i64,
    buffer: VecDeque<Event>,
    wake: broadcast::Receiver<EventStream>,
}

fn to_sse(e: &Event) -> SseEvent {
    SseEvent::default()
        .id(e.seq.to_string())
        .event(e.kind.clone())
        .data(e.data.to_string())
}

/// The SSE response for `stream`, starting after event `after`. It ends when the stream's
/// owner is finished and every event has been sent, or when the server shuts down.
pub fn sse(
    state: AppState,
    stream: EventStream,
    after: i64,
) -> Sse<impl Stream<Item = Result<SseEvent, Infallible>>> {
    let cursor = Cursor {
        wake: state.hub.subscribe(),
        state,
        stream,
        last: after,
        buffer: VecDeque::new(),
    };
    let events = futures_util::stream::unfold(cursor, |mut c| async move {
        loop {
            if let Some(e) = c.buffer.pop_front() {
                c.last = e.seq;
                let sse = to_sse(&e);
                return Some((Ok(sse), c));
            }
            match c.state.store.events_after(c.stream, c.last, BATCH).await {
                Ok(batch) if !batch.is_empty() => {
                    c.buffer.extend(batch);
                    continue;
                }
                Ok(_) => {}
                Err(e) => {
                    tracing::warn!(error = %e, stream = %c.stream, "event stream read failed");
                    return None;
                }
            }
            if is_closed(&c.state, c.stream).await {
                // Appended between the read and the check?
                match c.state.store.events_after(c.stream, c.last, BATCH).await {
                    Ok(batch) if !batch.is_empty() => {
                        c.buffer.extend(batch);
                        continue;
                    }
                    _ => return None,
                }
            }
            let shutdown = c.state.shutdown.clone();
            tokio::select! {
                _ = shutdown.cancelled() => return None,
                _ = tokio::time::sleep(c.state.event_poll()) => {}
                _ = wait_for(&mut c.wake, c.stream) => {}
            }
        }
    });
    Sse::new(events).keep_alive(KeepAlive::default())
}

/// Waits until the hub says `stream` has news (or the hub lagged, which may hide it).
async fn wait_for(rx: &mut broadcast::Receiver<EventStream>, stream: EventStream) {
    loop {
        match rx.recv().await {
            Ok(s) if s == stream => return,
            Ok(_) => {}
            Err(broadcast::error::RecvError::Lagged(_)) => return,
            Err(broadcast::error::RecvError::Closed) => {
                std::future::pending::<()>().await;
            }
        }
    }
}
