//! The daemon's cost besides the vision core, and the latency from capture to a websocket
//! client, on a 640x480 30 fps synthetic stream.
//!
//! - `daemon/core_only`: `Core::process` on each frame of the clip, nothing else.
//! - `daemon/frame_through_daemon`: the same frames through the running daemon (capture
//!   thread copy into a pooled buffer, bounded channel, pipeline thread, core, publishing,
//!   events), in lock step: the source hands over frame k+1 when frame k is published.
//!   The difference to `core_only` is the daemon's wall time per frame (an upper bound on
//!   its CPU time: it includes the two thread hand-offs); at 30 fps its share of one core
//!   is that difference * 30 / 1 s.
//! - `latency`: the real binary's pipeline on the synthetic camera in real time, with an
//!   events websocket client; prints p50/p99 of (message received - frame captured).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant, SystemTime};

use criterion::{Criterion, criterion_group, criterion_main};
use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;

use vigil::api::{ApiOptions, AppState};
use vigil::config::Config;
use vigil::core::{Core, NoStopwatch};
use vigil::daemon::{Daemon, Shared, SourceFactory};
use vigil::frame::{Frame, FramePool, Timestamp};
use vigil::source::synthetic::{SyntheticSource, SyntheticSpec};
use vigil::source::{FrameSource, Rational, SourceError, SourceInfo};

const W: usize = 640;
const H: usize = 480;
const FRAMES: usize = 150;

fn clip() -> (Vec<Vec<u8>>, SourceInfo) {
    let mut src = SyntheticSource::new(&SyntheticSpec {
        scene: "mixed-traffic".into(),
        seed: 1,
        width: W,
        height: H,
        fps: Rational::new(30, 1),
        realtime: false,
        looping: true,
    })
    .unwrap();
    let info = src.info().clone();
    let frames = (0..FRAMES)
        .map(|_| src.next_frame().unwrap().unwrap().to_packed())
        .collect();
    (frames, info)
}

/// Serves the clip in lock step with the pipeline, up to `allowed` frames.
struct LockStep {
    frames: Arc<Vec<Vec<u8>>>,
    info: SourceInfo,
    pool: FramePool,
    served: u64,
    allowed: Arc<AtomicU64>,
    shared: Arc<OnceLock<Arc<Shared>>>,
}

impl FrameSource for LockStep {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        loop {
            let processed = self
                .shared
                .get()
                .map_or(0, |s| s.counters.processed.load(Ordering::Acquire));
            if self.served < self.allowed.load(Ordering::Acquire) && processed >= self.served {
                break;
            }
            // Sleep, not spin: on a small machine a spinning thread takes the pipeline's
            // core. The sleep's slack (~60 us) counts as daemon overhead: an upper bound.
            std::thread::sleep(Duration::from_micros(20));
        }
        let data = &self.frames[self.served as usize % self.frames.len()];
        let mut buf = self.pool.take(data.len());
        buf.as_mut_slice().copy_from_slice(data);
        let frame = Frame::new(buf, W, H, W, self.served, Timestamp::now())?;
        self.served += 1;
        Ok(Some(frame))
    }
}

struct LockStepFactory(Option<LockStep>);

impl SourceFactory for LockStepFactory {
    fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
        self.0
            .take()
            .map(|s| Box::new(s) as Box<dyn FrameSource>)
            .ok_or_else(|| SourceError::Config("opened once".into()))
    }

    fn describe(&self) -> String {
        "lockstep".into()
    }
}

fn overhead(c: &mut Criterion) {
    let (frames, info) = clip();
    let frames = Arc::new(frames);
    let mut group = c.benchmark_group("daemon");
    group.sample_size(20);

    let mut core = Core::default();
    let mut i = 0;
    let packed: Vec<Frame> = frames
        .iter()
        .enumerate()
        .map(|(k, f)| Frame::from_vec(W, H, f.clone(), k as u64).unwrap())
        .collect();
    group.bench_function("core_only", |b| {
        b.iter(|| {
            let _ = core.process(&packed[i % FRAMES], &NoStopwatch);
            i += 1;
        })
    });

    let allowed = Arc::new(AtomicU64::new(0));
    let shared_cell = Arc::new(OnceLock::new());
    let factory = LockStepFactory(Some(LockStep {
        frames: Arc::clone(&frames),
        info,
        pool: FramePool::new(8),
        served: 0,
        allowed: Arc::clone(&allowed),
        shared: Arc::clone(&shared_cell),
    }));
    let mut daemon = Daemon::start(&Config::default(), Box::new(factory), Core::default(), None)
        .expect("daemon");
    let _ = shared_cell.set(Arc::clone(&daemon.shared));
    // An events subscriber, as a connected client would be.
    let _sub = daemon.shared.events.subscribe(None);
    group.bench_function("frame_through_daemon", |b| {
        b.iter_custom(|iters| {
            let shared = &daemon.shared;
            let p0 = shared.counters.processed.load(Ordering::Acquire);
            let t0 = Instant::now();
            allowed.fetch_add(iters, Ordering::AcqRel);
            while shared.counters.processed.load(Ordering::Acquire) < p0 + iters {
                std::thread::sleep(Duration::from_micros(100));
            }
            t0.elapsed()
        })
    });
    group.finish();
    allowed.store(u64::MAX, Ordering::Release);
    daemon.shutdown(Duration::from_secs(2));
}

/// Capture -> events websocket message, on the synthetic camera in real time. Printed, not
/// timed by criterion: each sample is an event, and events come when targets do.
fn latency(_c: &mut Criterion) {
    let seconds: u64 = std::env::var("VIGIL_BENCH_LATENCY_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let mut config = Config::default();
    config.source.input = "synthetic:mixed-traffic".into();
    let spec = vigil::daemon::SourceSpec::parse(&config.source.input, &config.source).unwrap();
    let mut daemon =
        Daemon::start(&config, spec.into_factory(), Core::default(), None).expect("daemon");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let state = AppState {
        shared: Arc::clone(&daemon.shared),
        options: Arc::new(ApiOptions::from_config(&config.api, None)),
        shutdown: stop_rx,
    };
    let mut lat_ms: Vec<f64> = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        tokio::spawn(axum::serve(listener, vigil::api::router(state)).into_future());
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/api/v1/events/ws"))
            .await
            .unwrap();
        let mut out = Vec::new();
        let until = tokio::time::Instant::now() + Duration::from_secs(seconds);
        while let Ok(Some(Ok(msg))) = tokio::time::timeout_at(until, ws.next()).await {
            let received = SystemTime::now();
            let Message::Text(t) = msg else { continue };
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if let Some(time) = v["time"].as_str() {
                let captured = humantime::parse_rfc3339(time).unwrap();
                let ms = received
                    .duration_since(captured)
                    .unwrap_or_default()
                    .as_secs_f64()
                    * 1e3;
                out.push(ms);
            }
        }
        let _ = stop_tx.send(true);
        out
    });
    daemon.shutdown(Duration::from_secs(2));
    lat_ms.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        let i = ((q * lat_ms.len() as f64).ceil() as usize).clamp(1, lat_ms.len().max(1));
        lat_ms.get(i - 1).copied().unwrap_or(f64::NAN)
    };
    let s = daemon.shared.stats.load();
    eprintln!(
        "latency capture -> events websocket over {} events in {seconds} s: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms \
         (timestamps have 1 ms resolution); pipeline capture -> published p50 {:.1} ms p99 {:.1} ms; \
         fps captured {:.1} processed {:.1}",
        lat_ms.len(),
        pct(0.5),
        pct(0.99),
        lat_ms.last().copied().unwrap_or(f64::NAN),
        s.latency_p50_ms,
        s.latency_p99_ms,
        s.fps_captured,
        s.fps_processed,
    );
}

criterion_group!(benches, overhead, latency);
criterion_main!(benches);
