//! The pipeline thread: runs the vision core on each frame, publishes the result without
//! blocking (an `ArcSwap` store; readers never hold a lock), publishes events, measures
//! rates and latency, and feeds the systemd watchdog from its tick.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};

use crossbeam_channel::{Receiver, Select};

use super::capture::{CapturedFrame, StatusMsg};
use super::events::SourceEvent;
use super::state::{Counters, Latest, PipelineStats, Shared};
use super::tracklog::TrackSender;
use crate::core::{ClassifierModel, Core, CoreConfig, IgnoreMask, Stopwatch};
use crate::frame::Timestamp;

/// Depth of the control queue (reconfiguration on SIGHUP); a full queue refuses the message
/// and the caller says so.
pub const CONTROL_QUEUE: usize = 4;

/// How often the pipeline ticks when no frame arrives.
pub const TICK: Duration = Duration::from_millis(100);

/// Latency samples kept for the p50/p99.
const LATENCY_WINDOW: usize = 512;

/// Messages to the pipeline.
#[derive(Debug, Clone)]
pub enum Control {
    /// New thresholds, masks, classifier: applied between two frames.
    Reconfigure {
        config: CoreConfig,
        model: ClassifierModel,
        mask: Option<IgnoreMask>,
    },
}

/// The clock the core's stage times are measured with.
struct MonotonicStopwatch(Instant);

impl Stopwatch for MonotonicStopwatch {
    fn now_ns(&self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

pub struct Pipeline {
    core: Core,
    frames: Receiver<CapturedFrame>,
    status: Receiver<StatusMsg>,
    control: Receiver<Control>,
    shared: Arc<Shared>,
    watchdog: Option<Duration>,
    stop: Arc<AtomicBool>,
    session: u64,
    generation: u64,
    latencies: Vec<u64>,
    latency_next: usize,
    track_log: Option<TrackSender>,
}

/// The queues the pipeline reads.
pub struct Inputs {
    pub frames: Receiver<CapturedFrame>,
    pub status: Receiver<StatusMsg>,
    pub control: Receiver<Control>,
}

/// Rates over one tick window.
struct Window {
    at: Instant,
    captured: u64,
    processed: u64,
}

impl Pipeline {
    pub fn new(
        core: Core,
        inputs: Inputs,
        shared: Arc<Shared>,
        watchdog: Option<Duration>,
        stop: Arc<AtomicBool>,
        track_log: Option<TrackSender>,
    ) -> Pipeline {
        Pipeline {
            core,
            frames: inputs.frames,
            status: inputs.status,
            control: inputs.control,
            shared,
            watchdog,
            stop,
            session: 0,
            generation: 0,
            latencies: Vec::with_capacity(LATENCY_WINDOW),
            latency_next: 0,
            track_log,
        }
    }

    /// Runs until the daemon stops, the capture thread has ended and every queued frame is
    /// processed. A capture thread that gave up (a source that cannot be opened) does not
    /// end the pipeline: it keeps ticking, and the API keeps reporting the failure.
    pub fn run(mut self) {
        let (frames, status, control) = (
            self.frames.clone(),
            self.status.clone(),
            self.control.clone(),
        );
        let clock = MonotonicStopwatch(Instant::now());
        let mut window = Window {
            at: Instant::now(),
            captured: 0,
            processed: 0,
        };
        let mut last_watchdog = Instant::now();
        let mut frames_open = true;
        let mut status_open = true;
        let mut control_open = true;
        while frames_open || status_open || !self.stop.load(Ordering::SeqCst) {
            let mut sel = Select::new();
            let frames_i = frames_open.then(|| sel.recv(&frames));
            let status_i = status_open.then(|| sel.recv(&status));
            let control_i = control_open.then(|| sel.recv(&control));
            match sel.select_timeout(TICK) {
                Ok(op) if Some(op.index()) == frames_i => match op.recv(&frames) {
                    Ok(frame) => self.process(frame, &clock),
                    Err(_) => frames_open = false,
                },
                Ok(op) if Some(op.index()) == status_i => match op.recv(&status) {
                    Ok(msg) => self.on_status(msg),
                    Err(_) => status_open = false,
                },
                Ok(op) if Some(op.index()) == control_i => match op.recv(&control) {
                    Ok(msg) => self.on_control(msg),
                    Err(_) => control_open = false,
                },
                Ok(_) | Err(_) => {}
            }
            self.tick(&mut window, &mut last_watchdog);
        }
    }

    fn process(&mut self, captured: CapturedFrame, clock: &MonotonicStopwatch) {
        if captured.session != self.session {
            // A reopened source: its first frame must not be differenced against the last
            // frame of the old session (the scene may have changed), or it makes false motion.
            self.core.reset_previous_frame();
            self.session = captured.session;
        }
        let frame = captured.frame;
        let ts = frame.timestamp();
        let output = match self.core.process(&frame, clock) {
            Ok(output) => output,
            Err(e) => {
                // The size changed (a camera that came back with another format): start the
                // core afresh on the new size.
                tracing::warn!(error = %e, "core restarted");
                Counters::add(&self.shared.counters.core_errors, 1);
                self.core.reset_previous_frame();
                return;
            }
        };
        for event in &output.events {
            self.shared.events.publish_core(event, ts.wall);
        }
        if let Some(log) = &self.track_log {
            log.send(frame.seq(), &output.targets);
        }
        self.generation += 1;
        self.shared.latest.store(Arc::new(Latest {
            frame: Some(Arc::new(frame)),
            targets: output.targets.clone(),
            stats: output.stats,
            time: Some(ts.wall),
            generation: self.generation,
        }));
        Counters::add(&self.shared.counters.processed, 1);
        if output.stats.repeated {
            Counters::add(&self.shared.counters.repeated, 1);
        }
        let latency = Timestamp::now().mono.saturating_sub(ts.mono).as_nanos() as u64;
        self.shared.latency.observe(latency);
        if self.latencies.len() < LATENCY_WINDOW {
            self.latencies.push(latency);
        } else {
            self.latencies[self.latency_next] = latency;
        }
        self.latency_next = (self.latency_next + 1) % LATENCY_WINDOW;
    }

    fn on_status(&mut self, msg: StatusMsg) {
        let input = self.shared.source.load().input.clone();
        match msg {
            StatusMsg::Lost { error, time } => {
                self.shared
                    .events
                    .publish_source(&SourceEvent::Lost { input, error }, time);
            }
            StatusMsg::Restored {
                info,
                downtime,
                first_seq,
                time,
            } => {
                let downtime_ms = downtime.as_millis() as u64;
                let event = SourceEvent::restored(&input, downtime_ms, first_seq, &info);
                self.shared.events.publish_source(&event, time);
            }
        }
    }

    fn on_control(&mut self, msg: Control) {
        match msg {
            Control::Reconfigure {
                config,
                model,
                mask,
            } => {
                // Tracks, potential targets and the background survive a reload.
                self.core.reconfigure(config, model);
                self.core.set_ignore_mask(mask);
                tracing::info!("core reconfigured");
            }
        }
    }

    fn tick(&mut self, window: &mut Window, last_watchdog: &mut Instant) {
        let now = Instant::now();
        if let Some(interval) = self.watchdog {
            if now.duration_since(*last_watchdog) >= interval / 2 {
                let _ = sd_notify::notify(false, &[sd_notify::NotifyState::Watchdog]);
                *last_watchdog = now;
            }
        }
        let elapsed = now.duration_since(window.at);
        if elapsed < Duration::from_millis(500) {
            return;
        }
        let c = &self.shared.counters;
        let captured = Counters::get(&c.captured);
        let processed = Counters::get(&c.processed);
        let secs = elapsed.as_secs_f64();
        let mut sorted = self.latencies.clone();
        sorted.sort_unstable();
        self.shared.stats.store(Arc::new(PipelineStats {
            fps_captured: (captured - window.captured) as f64 / secs,
            fps_processed: (processed - window.processed) as f64 / secs,
            latency_p50_ms: percentile(&sorted, 0.50) / 1e6,
            latency_p99_ms: percentile(&sorted, 0.99) / 1e6,
        }));
        *window = Window {
            at: now,
            captured,
            processed,
        };
    }
}

/// The `q` quantile of sorted samples (nearest rank); 0 for none.
pub fn percentile(sorted: &[u64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1] as f64
}

/// Wall-clock time of the latest result (for the API), if any.
pub fn latest_time(latest: &Latest) -> Option<SystemTime> {
    latest.time
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::frame::Frame;

    #[test]
    fn percentile_is_nearest_rank() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&[7], 0.99), 7.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }
    const W: usize = 64;
    const H: usize = 48;

    /// A still scene: grey, with a bright 12x12 square at column `x`.
    fn scene(x: usize, seq: u64) -> Frame {
        let mut px = vec![90u8; W * H];
        for row in px.chunks_exact_mut(W).skip(18).take(12) {
            row[x..x + 12].fill(200);
        }
        Frame::from_vec(W, H, px, seq).unwrap()
    }

    /// Runs a pipeline over `frames` (with their session numbers) and returns the motion
    /// pixels of the last frame it processed.
    fn last_motion(frames: Vec<(Frame, u64)>) -> u32 {
        let shared = Arc::new(Shared::new(&Config::default(), "test".into()));
        let (frames_tx, frames_rx) = crossbeam_channel::bounded(64);
        let (_status_tx, status_rx) = crossbeam_channel::bounded(1);
        let (_control_tx, control_rx) = crossbeam_channel::bounded(1);
        let stop = Arc::new(AtomicBool::new(true));
        let inputs = Inputs {
            frames: frames_rx,
            status: status_rx,
            control: control_rx,
        };
        let n = frames.len() as u64;
        for (frame, session) in frames {
            frames_tx.send(CapturedFrame { frame, session }).unwrap();
        }
        // With the frame sender gone and `stop` set, run() returns once all are processed.
        drop(frames_tx);
        drop(_status_tx);
        Pipeline::new(
            Core::default(),
            inputs,
            Arc::clone(&shared),
            None,
            stop,
            None,
        )
        .run();
        assert_eq!(Counters::get(&shared.counters.processed), n);
        shared.latest.load().stats.motion_pixels
    }

    #[test]
    fn a_new_session_is_not_differenced_against_the_last_one() {
        // The square jumps from x = 8 to x = 40 between two frames: within one session that
        // is motion; across a reopened camera it is a new picture and must make none.
        let before = (0..20).map(|seq| (scene(8, seq), 1));
        let same_session: Vec<_> = before.clone().chain([(scene(40, 20), 1)]).collect();
        let new_session: Vec<_> = before.chain([(scene(40, 20), 2)]).collect();
        assert!(
            last_motion(same_session) > 100,
            "the jump is motion in one session"
        );
        assert_eq!(last_motion(new_session), 0, "no motion across a reopen");
    }
}
