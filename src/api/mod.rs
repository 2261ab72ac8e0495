//! The HTTP/JSON and websocket API (axum). Every payload carries `"v": 1`; times are
//! RFC 3339. See docs/api.md.

mod error;
pub mod image;
mod metrics;
mod ws;

use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::body::Body;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, Request, State};
use axum::http::{HeaderMap, Method, Uri, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Json, Response};
use axum::routing::get;
use serde::Deserialize;
use serde_json::json;
use tokio::sync::watch;

pub use error::ApiError;

use crate::config::ApiConfig;
use crate::daemon::events::API_VERSION;
use crate::daemon::state::{Counters, Shared, SourceState, rfc3339};

/// Most events `/api/v1/events` returns at once.
pub const MAX_EVENTS_LIMIT: usize = 1000;

/// What the API serves from.
#[derive(Clone)]
pub struct AppState {
    pub shared: Arc<Shared>,
    pub options: Arc<ApiOptions>,
    /// Turns true when the daemon stops: websockets close, streams end.
    pub shutdown: watch::Receiver<bool>,
}

/// The API's settings.
#[derive(Debug, Clone)]
pub struct ApiOptions {
    pub token: Option<String>,
    pub ws_ping: Duration,
    pub targets_ws_period: Duration,
    pub mjpeg_period: Duration,
    pub jpeg_quality: u8,
}

impl ApiOptions {
    pub fn from_config(config: &ApiConfig, token: Option<String>) -> ApiOptions {
        ApiOptions {
            token,
            ws_ping: Duration::from_secs(config.ws_ping_s.max(1)),
            targets_ws_period: Duration::from_secs_f64(1.0 / config.targets_ws_hz.max(0.01)),
            mjpeg_period: Duration::from_secs_f64(1.0 / config.mjpeg_fps.max(0.01)),
            jpeg_quality: config.jpeg_quality.clamp(1, 100),
        }
    }
}

/// The whole API.
pub fn router(state: AppState) -> Router {
    Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics::metrics))
        .route("/api/v1/status", get(status))
        .route("/api/v1/targets", get(targets))
        .route("/api/v1/targets/ws", get(ws::targets_ws))
        .route("/api/v1/targets/{id}", get(target))
        .route("/api/v1/events", get(events))
        .route("/api/v1/events/ws", get(ws::events_ws))
        .route("/api/v1/snapshot.jpg", get(snapshot))
        .route("/api/v1/stream.mjpeg", get(ws::mjpeg))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(state.clone(), auth))
        .with_state(state)
}

/// Bearer token check on everything but `/healthz` (unknown routes included, so probing
/// without the token learns nothing).
async fn auth(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let Some(token) = state.options.token.as_deref() else {
        return next.run(req).await;
    };
    if req.uri().path() == "/healthz" || bearer_matches(req.headers(), token) {
        return next.run(req).await;
    }
    ApiError::Unauthorized.into_response()
}

fn bearer_matches(headers: &HeaderMap, token: &str) -> bool {
    let Some(given) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
    else {
        return false;
    };
    // Constant time in the token's content, so timing does not reveal a matching prefix.
    given.len() == token.len()
        && given
            .bytes()
            .zip(token.bytes())
            .fold(0u8, |acc, (a, b)| acc | (a ^ b))
            == 0
}

async fn not_found(uri: Uri) -> ApiError {
    ApiError::NotFound(format!("no endpoint {}", uri.path()))
}

async fn method_not_allowed(method: Method, uri: Uri) -> ApiError {
    ApiError::MethodNotAllowed {
        method: method.to_string(),
        path: uri.path().to_string(),
    }
}

async fn healthz() -> Json<serde_json::Value> {
    Json(json!({"v": API_VERSION, "status": "ok"}))
}

async fn readyz(State(state): State<AppState>) -> Result<Json<serde_json::Value>, ApiError> {
    let source = state.shared.source.load();
    if source.state == SourceState::Streaming {
        Ok(Json(json!({"v": API_VERSION, "ready": true})))
    } else {
        Err(ApiError::Unavailable(format!(
            "source {} is {}",
            source.input,
            serde_json::to_value(source.state)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        )))
    }
}

async fn status(State(state): State<AppState>) -> Json<serde_json::Value> {
    let shared = &state.shared;
    let source = shared.source.load();
    let latest = shared.latest.load();
    let stats = shared.stats.load();
    let c = &shared.counters;
    let info = source.info.as_ref();
    Json(json!({
        "v": API_VERSION,
        "version": env!("CARGO_PKG_VERSION"),
        "started": rfc3339(shared.started_wall),
        "uptime_s": shared.started.elapsed().as_secs_f64(),
        "source": {
            "input": source.input,
            "kind": info.map(|i| i.kind),
            "device": info.map(|i| i.name.clone()),
            "driver": info.map(|i| i.detail.clone()),
            "format": info.map(|i| i.format.clone()),
            "width": info.map(|i| i.width),
            "height": info.map(|i| i.height),
            "fps": info.and_then(|i| i.fps).map(|f| f.as_f64()),
            "state": source.state,
            "since": rfc3339(source.since),
            "last_error": source.last_error,
            "session_start": source.session_start,
        },
        "fps_captured": stats.fps_captured,
        "fps_processed": stats.fps_processed,
        "frames": {
            "captured": Counters::get(&c.captured),
            "processed": Counters::get(&c.processed),
            "repeated": Counters::get(&c.repeated),
            "dropped": Counters::get(&c.dropped),
            "corrupt": Counters::get(&c.corrupt),
            "driver_gaps": Counters::get(&c.driver_gaps),
            "track_log_dropped": Counters::get(&c.track_log_dropped),
        },
        "source_losses": Counters::get(&c.source_losses),
        "latency_ms": {"p50": stats.latency_p50_ms, "p99": stats.latency_p99_ms},
        "threshold": latest.stats.threshold,
        "noise_sigma": latest.stats.noise_sigma,
        "frame_seq": latest.frame.as_ref().map(|f| f.seq()),
        "targets": latest.targets.len(),
        "next_event_seq": shared.events.next_seq(),
    }))
}

async fn targets(State(state): State<AppState>) -> Json<serde_json::Value> {
    let latest = state.shared.latest.load();
    Json(json!({
        "v": API_VERSION,
        "time": latest.time.map(rfc3339),
        "frame_seq": latest.frame.as_ref().map(|f| f.seq()),
        "targets": latest.targets,
    }))
}

async fn target(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let id: u64 = id
        .parse()
        .map_err(|_| ApiError::BadRequest(format!("{id:?} is not a target id")))?;
    let latest = state.shared.latest.load();
    let target = latest
        .targets
        .iter()
        .find(|t| t.id == id)
        .ok_or_else(|| ApiError::NotFound(format!("no live target {id}")))?;
    Ok(Json(json!({
        "v": API_VERSION,
        "time": latest.time.map(rfc3339),
        "frame_seq": latest.frame.as_ref().map(|f| f.seq()),
        "target": target,
    })))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EventsQuery {
    #[serde(default)]
    since: u64,
    limit: Option<usize>,
}

async fn events(
    State(state): State<AppState>,
    query: Result<Query<EventsQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query?;
    let limit = q.limit.unwrap_or(100);
    if !(1..=MAX_EVENTS_LIMIT).contains(&limit) {
        return Err(ApiError::BadRequest(format!(
            "limit {limit} is outside 1-{MAX_EVENTS_LIMIT}"
        )));
    }
    let events = state.shared.events.since(q.since, limit);
    let next_since = events.last().map_or(q.since, |e| e.seq);
    // The events are JSON already (serialised once when published): splice them in.
    let mut body = format!(r#"{{"v":{API_VERSION},"next_since":{next_since},"events":["#);
    for (i, e) in events.iter().enumerate() {
        if i > 0 {
            body.push(',');
        }
        body.push_str(&e.json);
    }
    body.push_str("]}");
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

async fn snapshot(State(state): State<AppState>) -> Result<Response, ApiError> {
    let jpeg = annotated_jpeg(&state, None)
        .await?
        .ok_or_else(|| ApiError::Unavailable("no frame processed yet".into()))?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/jpeg"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        Body::from(jpeg.1),
    )
        .into_response())
}

/// The latest frame as an annotated JPEG and its generation; `None` when there is no
/// frame yet or it is still `after` (the generation the caller already has).
async fn annotated_jpeg(
    state: &AppState,
    after: Option<u64>,
) -> Result<Option<(u64, Vec<u8>)>, ApiError> {
    let latest = state.shared.latest.load_full();
    if latest.frame.is_none() || after == Some(latest.generation) {
        return Ok(None);
    }
    let quality = state.options.jpeg_quality;
    tokio::task::spawn_blocking(move || {
        let frame = latest.frame.as_ref()?;
        Some(image::snapshot(frame, &latest.targets, quality).map(|j| (latest.generation, j)))
    })
    .await
    .map_err(|e| ApiError::Internal(format!("encoder task failed: {e}")))?
    .transpose()
    .map_err(ApiError::Internal)
}
