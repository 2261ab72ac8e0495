//! What the capture and pipeline threads publish and the API reads: lock-free snapshots
//! (`ArcSwap`) and atomic counters, so a reader never holds up a writer.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Instant, SystemTime};

use arc_swap::ArcSwap;
use serde::Serialize;

use super::events::EventHub;
use crate::config::Config;
use crate::core::{FrameStats, Target};
use crate::frame::Frame;
use crate::source::SourceInfo;

/// The source's state as `/api/v1/status` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceState {
    /// Not opened yet.
    Starting,
    Streaming,
    /// Lost; being reopened with backoff.
    Reconnecting,
    /// Could not be opened and will not be retried (the input itself is wrong, or the
    /// daemon is stopping).
    Failed,
}

/// The source as the capture thread last saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceStatus {
    /// What was asked for (`/dev/video0`, `synthetic:crossing`).
    pub input: String,
    pub state: SourceState,
    pub since: SystemTime,
    pub last_error: Option<String>,
    /// What the source granted, once it opened.
    pub info: Option<SourceInfo>,
    /// How the current session's frames are numbered, once its first frame arrived.
    pub session_start: Option<SessionStart>,
}

/// The first frame of a streaming session: the daemon's frame number for it (`frame_seq` in
/// the API and events, which keeps increasing across reopens) and the source's own (for
/// V4L2 the driver's buffer sequence). Later frames of the session keep the same offset, so
/// a frame's source number is `frame_seq - frame_seq_at_start + source_seq_at_start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SessionStart {
    pub frame_seq: u64,
    pub source_seq: u64,
}

/// The pipeline's latest result: the frame it ran on and what the core made of it.
#[derive(Debug, Clone, Default)]
pub struct Latest {
    pub frame: Option<Arc<Frame>>,
    pub targets: Vec<Target>,
    pub stats: FrameStats,
    /// Wall-clock capture time of the frame.
    pub time: Option<SystemTime>,
    /// Bumps on every published frame (so watchers can tell a new result from an old one).
    pub generation: u64,
}

/// Rates and latencies, recomputed by the pipeline's tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PipelineStats {
    pub fps_captured: f64,
    pub fps_processed: f64,
    /// Capture timestamp -> result published, over the last frames.
    pub latency_p50_ms: f64,
    pub latency_p99_ms: f64,
}

/// Frame counters (monotonic, since start).
#[derive(Debug, Default)]
pub struct Counters {
    pub captured: AtomicU64,
    /// Dropped by vigil because the pipeline was behind.
    pub dropped: AtomicU64,
    pub corrupt: AtomicU64,
    /// Lost by the driver before vigil saw them (sequence number gaps).
    pub driver_gaps: AtomicU64,
    pub processed: AtomicU64,
    /// Processed frames that were the previous frame again, byte for byte (a driver or
    /// encoder repeat): the core skipped them.
    pub repeated: AtomicU64,
    /// Frames the core refused (size changed mid-stream).
    pub core_errors: AtomicU64,
    pub source_losses: AtomicU64,
    /// Status messages the capture thread could not queue (the pipeline was stuck).
    pub status_dropped: AtomicU64,
    /// Frames the track log (`vigil run --mot`) fell too far behind to write.
    pub track_log_dropped: AtomicU64,
}

impl Counters {
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }

    pub fn add(counter: &AtomicU64, n: u64) {
        counter.fetch_add(n, Ordering::Relaxed);
    }
}

/// Upper bounds (seconds) of the latency histogram's buckets (`+Inf` is implied).
pub const LATENCY_BUCKETS: [f64; 11] = [
    0.001, 0.002, 0.005, 0.01, 0.02, 0.033, 0.05, 0.1, 0.2, 0.5, 1.0,
];

/// A Prometheus-style cumulative histogram of capture -> published latency.
#[derive(Debug, Default)]
pub struct LatencyHistogram {
    /// Per bucket (not cumulative), plus one for above the last bound.
    buckets: [AtomicU64; LATENCY_BUCKETS.len() + 1],
    sum_ns: AtomicU64,
    count: AtomicU64,
}

impl LatencyHistogram {
    pub fn observe(&self, ns: u64) {
        let secs = ns as f64 / 1e9;
        let i = LATENCY_BUCKETS
            .iter()
            .position(|&b| secs <= b)
            .unwrap_or(LATENCY_BUCKETS.len());
        self.buckets[i].fetch_add(1, Ordering::Relaxed);
        self.sum_ns.fetch_add(ns, Ordering::Relaxed);
        self.count.fetch_add(1, Ordering::Relaxed);
    }

    /// Cumulative counts per bound (the last is `+Inf`), the sum in seconds, the count.
    pub fn snapshot(&self) -> (Vec<u64>, f64, u64) {
        let mut acc = 0;
        let cumulative = self
            .buckets
            .iter()
            .map(|b| {
                acc += b.load(Ordering::Relaxed);
                acc
            })
            .collect();
        (
            cumulative,
            self.sum_ns.load(Ordering::Relaxed) as f64 / 1e9,
            acc,
        )
    }
}

/// Client gauges for `/metrics`.
#[derive(Debug, Default)]
pub struct Clients {
    pub events_ws: AtomicU64,
    pub targets_ws: AtomicU64,
    pub mjpeg: AtomicU64,
}

/// Everything shared between the threads and the API.
pub struct Shared {
    pub started: Instant,
    pub started_wall: SystemTime,
    pub counters: Counters,
    pub latency: LatencyHistogram,
    pub clients: Clients,
    pub source: ArcSwap<SourceStatus>,
    pub latest: ArcSwap<Latest>,
    pub stats: ArcSwap<PipelineStats>,
    pub events: EventHub,
}

impl Shared {
    pub fn new(config: &Config, input: String) -> Shared {
        Shared {
            started: Instant::now(),
            started_wall: SystemTime::now(),
            counters: Counters::default(),
            latency: LatencyHistogram::default(),
            clients: Clients::default(),
            source: ArcSwap::from_pointee(SourceStatus {
                input,
                state: SourceState::Starting,
                since: SystemTime::now(),
                last_error: None,
                info: None,
                session_start: None,
            }),
            latest: ArcSwap::from_pointee(Latest::default()),
            stats: ArcSwap::from_pointee(PipelineStats::default()),
            events: EventHub::new(config.api.event_ring, config.api.ws_queue),
        }
    }

    /// Sets the source's state (from the capture thread), keeping what else is known.
    pub fn set_source(&self, state: SourceState, error: Option<String>, info: Option<SourceInfo>) {
        let old = self.source.load();
        self.source.store(Arc::new(SourceStatus {
            input: old.input.clone(),
            state,
            since: if old.state == state {
                old.since
            } else {
                SystemTime::now()
            },
            last_error: error.or_else(|| old.last_error.clone()),
            info: info.or_else(|| old.info.clone()),
            session_start: old.session_start,
        }));
    }

    /// Records the numbering of a session's first frame (from the capture thread).
    pub fn set_session_start(&self, start: SessionStart) {
        let old = self.source.load();
        self.source.store(Arc::new(SourceStatus {
            session_start: Some(start),
            ..SourceStatus::clone(&old)
        }));
    }
}

/// RFC 3339 with milliseconds, UTC.
pub fn rfc3339(t: SystemTime) -> String {
    humantime::format_rfc3339_millis(t).to_string()
}
