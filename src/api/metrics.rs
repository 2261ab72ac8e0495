//! `/metrics` in the Prometheus text exposition format (version 0.0.4).

use std::fmt::Write;
use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;

use super::AppState;
use crate::core::TargetClass;
use crate::daemon::state::{Counters, LATENCY_BUCKETS, SourceState};

struct Out(String);

impl Out {
    fn family(&mut self, name: &str, kind: &str, help: &str) {
        let _ = writeln!(self.0, "# HELP {name} {help}\n# TYPE {name} {kind}");
    }

    fn sample(&mut self, name: &str, labels: &str, value: f64) {
        if labels.is_empty() {
            let _ = writeln!(self.0, "{name} {value}");
        } else {
            let _ = writeln!(self.0, "{name}{{{labels}}} {value}");
        }
    }

    fn single(&mut self, name: &str, kind: &str, help: &str, value: f64) {
        self.family(name, kind, help);
        self.sample(name, "", value);
    }
}

/// Escapes a label value (backslash, quote, newline).
fn label(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

pub(super) async fn metrics(State(state): State<AppState>) -> impl IntoResponse {
    let s = &state.shared;
    let c = &s.counters;
    let mut out = Out(String::with_capacity(4096));
    for (name, help, counter) in [
        (
            "vigil_frames_captured_total",
            "Frames read from the source.",
            &c.captured,
        ),
        (
            "vigil_frames_processed_total",
            "Frames the vision core processed.",
            &c.processed,
        ),
        (
            "vigil_frames_repeated_total",
            "Processed frames that repeated the previous one byte for byte (skipped by the core).",
            &c.repeated,
        ),
        (
            "vigil_frames_dropped_total",
            "Frames dropped because the pipeline was behind.",
            &c.dropped,
        ),
        (
            "vigil_frames_corrupt_total",
            "Frames skipped as corrupt.",
            &c.corrupt,
        ),
        (
            "vigil_frames_driver_gaps_total",
            "Frames the driver lost (sequence gaps).",
            &c.driver_gaps,
        ),
        (
            "vigil_source_losses_total",
            "Times the source was lost and reopened.",
            &c.source_losses,
        ),
    ] {
        out.single(name, "counter", help, Counters::get(counter) as f64);
    }
    let stats = s.stats.load();
    out.single(
        "vigil_fps_captured",
        "gauge",
        "Frames captured per second.",
        stats.fps_captured,
    );
    out.single(
        "vigil_fps_processed",
        "gauge",
        "Frames processed per second.",
        stats.fps_processed,
    );
    let source = s.source.load();
    out.single(
        "vigil_source_up",
        "gauge",
        "1 while the source is streaming.",
        f64::from(u8::from(source.state == SourceState::Streaming)),
    );
    out.single(
        "vigil_uptime_seconds",
        "gauge",
        "Seconds since the daemon started.",
        s.started.elapsed().as_secs_f64(),
    );

    let (cumulative, sum, count) = s.latency.snapshot();
    out.family(
        "vigil_latency_seconds",
        "histogram",
        "Capture timestamp to result published.",
    );
    for (i, n) in cumulative.iter().enumerate() {
        let le = LATENCY_BUCKETS
            .get(i)
            .map_or("+Inf".to_string(), |b| b.to_string());
        out.sample(
            "vigil_latency_seconds_bucket",
            &format!("le=\"{le}\""),
            *n as f64,
        );
    }
    out.sample("vigil_latency_seconds_sum", "", sum);
    out.sample("vigil_latency_seconds_count", "", count as f64);

    let latest = s.latest.load();
    out.family("vigil_targets", "gauge", "Live targets by class.");
    for class in [TargetClass::Human, TargetClass::Vehicle] {
        let n = latest.targets.iter().filter(|t| t.class == class).count();
        out.sample(
            "vigil_targets",
            &format!("class=\"{}\"", class.as_str()),
            n as f64,
        );
    }

    out.family(
        "vigil_events_total",
        "counter",
        "Events published, by type.",
    );
    for (kind, n) in s.events.counts_by_type() {
        out.sample(
            "vigil_events_total",
            &format!("type=\"{}\"", label(&kind)),
            n as f64,
        );
    }

    out.family(
        "vigil_clients",
        "gauge",
        "Connected streaming clients, by endpoint.",
    );
    for (endpoint, gauge) in [
        ("events_ws", &s.clients.events_ws),
        ("targets_ws", &s.clients.targets_ws),
        ("mjpeg", &s.clients.mjpeg),
    ] {
        out.sample(
            "vigil_clients",
            &format!("endpoint=\"{endpoint}\""),
            gauge.load(Ordering::Relaxed) as f64,
        );
    }
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        out.0,
    )
}
