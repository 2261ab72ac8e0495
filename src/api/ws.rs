//! Streaming endpoints: the events and targets websockets and the MJPEG stream.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use axum::body::{Body, Bytes};
use axum::extract::rejection::QueryRejection;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade, close_code};
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use futures_util::{SinkExt, StreamExt};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::broadcast::error::RecvError;

use super::{ApiError, AppState, annotated_jpeg};
use crate::daemon::events::{API_VERSION, EventRecord};
use crate::daemon::state::{Shared, rfc3339};

/// Counts a client in a gauge for as long as it is connected.
struct ClientGuard {
    shared: Arc<Shared>,
    gauge: fn(&Shared) -> &AtomicU64,
}

impl ClientGuard {
    fn new(shared: &Arc<Shared>, gauge: fn(&Shared) -> &AtomicU64) -> ClientGuard {
        gauge(shared).fetch_add(1, Ordering::Relaxed);
        ClientGuard {
            shared: Arc::clone(shared),
            gauge,
        }
    }
}

impl Drop for ClientGuard {
    fn drop(&mut self) {
        (self.gauge)(&self.shared).fetch_sub(1, Ordering::Relaxed);
    }
}

/// Resolves once the daemon is stopping (or the stop signal is gone).
async fn stopped(shutdown: &mut tokio::sync::watch::Receiver<bool>) {
    let _ = shutdown.wait_for(|stop| *stop).await;
}

fn going_away() -> Message {
    Message::Close(Some(CloseFrame {
        code: close_code::AWAY,
        reason: "vigil is stopping".into(),
    }))
}

fn text(s: impl Into<String>) -> Message {
    Message::Text(s.into().into())
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SinceQuery {
    since: Option<u64>,
}

pub(super) async fn events_ws(
    State(state): State<AppState>,
    query: Result<Query<SinceQuery>, QueryRejection>,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query?;
    let ws = ws?;
    Ok(ws.on_upgrade(move |socket| events_session(state, socket, q.since)))
}

/// One events client: replay from `since`, then live. Its queue is its broadcast receiver
/// (bounded, shared buffer); when it falls behind it is told how many it missed.
async fn events_session(state: AppState, socket: WebSocket, since: Option<u64>) {
    let _guard = ClientGuard::new(&state.shared, |s| &s.clients.events_ws);
    let mut shutdown = state.shutdown.clone();
    let sub = state.shared.events.subscribe(since);
    let (mut tx, mut rx) = socket.split();
    let mut last_sent = since.unwrap_or(0);
    if sub.missed > 0 && tx.send(lagged(sub.missed)).await.is_err() {
        return;
    }
    for record in &sub.replay {
        if tx.send(text(record.json.clone())).await.is_err() {
            return;
        }
        last_sent = record.seq;
    }
    let mut live = sub.live;
    let mut ping = tokio::time::interval(state.options.ws_ping);
    ping.tick().await;
    let mut last_heard = Instant::now();
    loop {
        tokio::select! {
            _ = stopped(&mut shutdown) => {
                let _ = tx.send(going_away()).await;
                return;
            }
            msg = rx.next() => match msg {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => last_heard = Instant::now(),
            },
            _ = ping.tick() => {
                // A client that answered no ping for two periods is gone.
                if last_heard.elapsed() > state.options.ws_ping * 2 + state.options.ws_ping / 2 {
                    let _ = tx.send(Message::Close(None)).await;
                    return;
                }
                if tx.send(Message::Ping(Bytes::new())).await.is_err() {
                    return;
                }
            }
            event = live.recv() => match event {
                Ok(record) => {
                    if !send_after(&mut tx, &record, &mut last_sent).await {
                        return;
                    }
                }
                Err(RecvError::Lagged(n)) => {
                    if tx.send(lagged(n)).await.is_err() {
                        return;
                    }
                }
                Err(RecvError::Closed) => {
                    let _ = tx.send(going_away()).await;
                    return;
                }
            },
        }
    }
}

/// Sends `record` unless it was replayed already; false when the client is gone.
async fn send_after(
    tx: &mut futures_util::stream::SplitSink<WebSocket, Message>,
    record: &EventRecord,
    last_sent: &mut u64,
) -> bool {
    if record.seq <= *last_sent {
        return true;
    }
    *last_sent = record.seq;
    tx.send(text(record.json.clone())).await.is_ok()
}

fn lagged(missed: u64) -> Message {
    text(json!({"v": API_VERSION, "type": "lagged", "missed": missed}).to_string())
}

pub(super) async fn targets_ws(
    State(state): State<AppState>,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let ws = ws?;
    Ok(ws.on_upgrade(move |socket| targets_session(state, socket)))
}

/// One targets client: at most `targets_ws_hz` messages a second, each the latest state
/// (nothing queues: a slow client simply sees fewer updates).
async fn targets_session(state: AppState, socket: WebSocket) {
    let _guard = ClientGuard::new(&state.shared, |s| &s.clients.targets_ws);
    let mut shutdown = state.shutdown.clone();
    let (mut tx, mut rx) = socket.split();
    let mut tick = tokio::time::interval(state.options.targets_ws_period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut sent_generation = None;
    loop {
        tokio::select! {
            _ = stopped(&mut shutdown) => {
                let _ = tx.send(going_away()).await;
                return;
            }
            msg = rx.next() => match msg {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
            _ = tick.tick() => {
                let latest = state.shared.latest.load_full();
                if latest.frame.is_none() || sent_generation == Some(latest.generation) {
                    continue;
                }
                sent_generation = Some(latest.generation);
                let msg = json!({
                    "v": API_VERSION,
                    "type": "targets",
                    "time": latest.time.map(rfc3339),
                    "frame_seq": latest.frame.as_ref().map(|f| f.seq()),
                    "targets": latest.targets,
                });
                if tx.send(text(msg.to_string())).await.is_err() {
                    return;
                }
            }
        }
    }
}

const BOUNDARY: &str = "vigilframe";

/// Multipart MJPEG of annotated frames at most `mjpeg_fps`. Frames are encoded only for
/// connected clients, and only when a new result is there.
pub(super) async fn mjpeg(State(state): State<AppState>) -> Response {
    let guard = ClientGuard::new(&state.shared, |s| &s.clients.mjpeg);
    let mut tick = tokio::time::interval(state.options.mjpeg_period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let stream = futures_util::stream::unfold(
        (state, tick, None::<u64>, guard),
        |(state, mut tick, sent, guard)| async move {
            let mut shutdown = state.shutdown.clone();
            loop {
                tokio::select! {
                    _ = stopped(&mut shutdown) => return None,
                    _ = tick.tick() => {}
                }
                match annotated_jpeg(&state, sent).await {
                    Ok(Some((generation, jpeg))) => {
                        let mut part = format!(
                            "--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n",
                            jpeg.len()
                        )
                        .into_bytes();
                        part.extend_from_slice(&jpeg);
                        part.extend_from_slice(b"\r\n");
                        let chunk: Result<Bytes, std::io::Error> = Ok(Bytes::from(part));
                        return Some((chunk, (state, tick, Some(generation), guard)));
                    }
                    Ok(None) => continue,
                    Err(e) => {
                        tracing::warn!(error = %e, "MJPEG frame not encoded");
                        continue;
                    }
                }
            }
        },
    );
    (
        [
            (
                header::CONTENT_TYPE,
                format!("multipart/x-mixed-replace; boundary={BOUNDARY}"),
            ),
            (header::CACHE_CONTROL, "no-store".to_string()),
        ],
        Body::from_stream(stream),
    )
        .into_response()
}
