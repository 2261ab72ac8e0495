//! The capture thread: reads frames from the source and hands them to the pipeline
//! without ever blocking on it; reopens a failed source with capped backoff.
//!
//! Queue policy (frames, `capture.queue` deep): when the pipeline is behind and the queue
//! is full, the *oldest* queued frame is dropped and the new one queued, so the pipeline
//! always works on the freshest picture and the latency stays bounded by the queue depth
//! (dropping the newest instead would make a slow pipeline report ever older frames).
//! Dropped frames are counted; they show as gaps in the frame sequence numbers, which the
//! core's differencing tolerates.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};

use crossbeam_channel::{Receiver, Sender, TrySendError};

use super::source::SourceFactory;
use super::state::{Counters, SessionStart, Shared, SourceState};
use crate::config::CaptureConfig;
use crate::frame::Frame;
use crate::source::{FrameSource, SourceError, SourceInfo};

/// Depth of the capture -> pipeline status queue. Status messages come at most once per
/// reconnect attempt (backoff >= 1 ms, in practice >= 100 ms), so it only fills if the
/// pipeline is stuck; then messages are dropped and counted.
pub const STATUS_QUEUE: usize = 16;

/// A frame and the source session it came from: a new session (after a reopen) tells the
/// pipeline to forget its previous frame.
#[derive(Debug)]
pub struct CapturedFrame {
    pub frame: Frame,
    pub session: u64,
}

/// What the capture thread tells the pipeline besides frames.
#[derive(Debug, Clone)]
pub enum StatusMsg {
    Lost {
        error: String,
        time: SystemTime,
    },
    Restored {
        info: SourceInfo,
        downtime: Duration,
        /// The daemon's sequence number of the first frame from the reopened source.
        first_seq: u64,
        time: SystemTime,
    },
}

/// The capture thread's state.
pub struct Capture {
    pub factory: Box<dyn SourceFactory>,
    pub frames: Sender<CapturedFrame>,
    /// A receiver on the same channel, to drop the oldest frame when it is full.
    pub frames_drain: Receiver<CapturedFrame>,
    pub status: Sender<StatusMsg>,
    pub shared: Arc<Shared>,
    pub config: CaptureConfig,
    pub stop: Arc<AtomicBool>,
}

/// Why a streaming session ended.
enum End {
    Stopped,
    Lost(String),
}

impl Capture {
    pub fn run(mut self) {
        let input = self.factory.describe();
        let mut backoff = self.min_backoff();
        let mut session = 0u64;
        let mut lost_at: Option<Instant> = None;
        let mut next_seq = 0u64;
        while !self.stopping() {
            let mut source = match self.factory.open() {
                Ok(source) => source,
                // A device that streamed before and now looks wrong is retried: a
                // v4l2loopback node whose writer went away stops offering capture until a
                // writer comes back.
                Err(SourceError::Config(message)) if session == 0 => {
                    tracing::error!(%input, %message, "source cannot be opened; not retrying");
                    self.shared
                        .set_source(SourceState::Failed, Some(message), None);
                    return;
                }
                Err(e) => {
                    let error = e.to_string();
                    tracing::warn!(%input, %error, retry_ms = backoff.as_millis() as u64, "source did not open");
                    self.shared
                        .set_source(SourceState::Reconnecting, Some(error), None);
                    self.sleep(backoff);
                    backoff = (backoff * 2).min(self.max_backoff());
                    continue;
                }
            };
            backoff = self.min_backoff();
            session += 1;
            let info = source.info().clone();
            tracing::info!(%input, kind = ?info.kind, detail = %info.detail, format = %info.format,
                width = info.width, height = info.height,
                fps = %info.fps.map_or("-".into(), |f| f.to_string()), "source streaming");
            self.shared
                .set_source(SourceState::Streaming, None, Some(info.clone()));
            if let Some(at) = lost_at.take() {
                self.tell(StatusMsg::Restored {
                    info,
                    downtime: at.elapsed(),
                    first_seq: next_seq,
                    time: SystemTime::now(),
                });
            }
            match self.stream(source.as_mut(), session, &mut next_seq) {
                End::Stopped => return,
                End::Lost(error) => {
                    tracing::warn!(%input, %error, "source lost; reopening");
                    drop(source);
                    Counters::add(&self.shared.counters.source_losses, 1);
                    lost_at = Some(Instant::now());
                    self.shared
                        .set_source(SourceState::Reconnecting, Some(error.clone()), None);
                    self.tell(StatusMsg::Lost {
                        error,
                        time: SystemTime::now(),
                    });
                }
            }
        }
    }

    /// Reads frames until the source fails or the daemon stops. `next_seq` is the daemon's
    /// frame number, which keeps increasing across reopens (a reopened camera starts its
    /// own sequence again at 0).
    fn stream(&self, source: &mut dyn FrameSource, session: u64, next_seq: &mut u64) -> End {
        let counters = &self.shared.counters;
        // (first source seq of this session, daemon seq it maps to), and the last source seq.
        let mut base: Option<(u64, u64)> = None;
        let mut last: Option<u64> = None;
        loop {
            if self.stopping() {
                return End::Stopped;
            }
            let frame = match source.next_frame() {
                Ok(Some(frame)) => frame,
                Ok(None) => return End::Lost("end of stream".into()),
                Err(SourceError::CorruptFrame { seq, reason }) => {
                    tracing::debug!(seq, %reason, "corrupt frame skipped");
                    Counters::add(&counters.corrupt, 1);
                    continue;
                }
                // A stalled camera is treated as lost: reopening is what brings a wedged
                // UVC device back, and the pipeline must not difference across the stall.
                Err(e) => return End::Lost(e.to_string()),
            };
            Counters::add(&counters.captured, 1);
            let src_seq = frame.seq();
            match last {
                Some(prev) if src_seq > prev + 1 => {
                    Counters::add(&counters.driver_gaps, src_seq - prev - 1)
                }
                // The source restarted its numbering: map from here on.
                Some(prev) if src_seq <= prev => base = None,
                _ => {}
            }
            last = Some(src_seq);
            if base.is_none() {
                self.shared.set_session_start(SessionStart {
                    frame_seq: *next_seq,
                    source_seq: src_seq,
                });
            }
            let (first_src, first_daemon) = *base.get_or_insert((src_seq, *next_seq));
            let seq = first_daemon + (src_seq - first_src);
            *next_seq = seq + 1;
            match restamp(frame, seq) {
                Ok(frame) => self.send(CapturedFrame { frame, session }),
                Err(e) => {
                    tracing::debug!(error = %e, "frame skipped");
                    Counters::add(&counters.corrupt, 1);
                }
            }
        }
    }

    fn send(&self, frame: CapturedFrame) {
        let counters = &self.shared.counters;
        match self.frames.try_send(frame) {
            Ok(()) => {}
            Err(TrySendError::Full(frame)) => {
                // Drop the oldest (see the module comment), then queue the new frame; if the
                // pipeline freed nothing in between and it is still full, drop the new one.
                if self.frames_drain.try_recv().is_ok() {
                    Counters::add(&counters.dropped, 1);
                }
                if self.frames.try_send(frame).is_err() {
                    Counters::add(&counters.dropped, 1);
                }
            }
            Err(TrySendError::Disconnected(_)) => self.stop.store(true, Ordering::SeqCst),
        }
    }

    fn tell(&self, msg: StatusMsg) {
        if self.status.try_send(msg).is_err() {
            Counters::add(&self.shared.counters.status_dropped, 1);
        }
    }

    fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// Sleeps `d`, waking early when the daemon stops.
    fn sleep(&self, d: Duration) {
        let until = Instant::now() + d;
        while !self.stopping() {
            let now = Instant::now();
            if now >= until {
                break;
            }
            std::thread::sleep((until - now).min(Duration::from_millis(20)));
        }
    }

    fn min_backoff(&self) -> Duration {
        Duration::from_millis(self.config.reconnect_min_ms.max(1))
    }

    fn max_backoff(&self) -> Duration {
        Duration::from_millis(
            self.config
                .reconnect_max_ms
                .clamp(1, crate::config::MAX_RECONNECT_MS),
        )
    }
}

/// The same pixels under the daemon's sequence number.
fn restamp(frame: Frame, seq: u64) -> Result<Frame, crate::frame::FrameError> {
    let (w, h, s, ts) = (
        frame.width(),
        frame.height(),
        frame.stride(),
        frame.timestamp(),
    );
    Frame::new(frame.into_buf(), w, h, s, seq, ts)
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;
    use crate::config::Config;
    use crate::source::{Rational, SourceKind};

    /// What one `open` of the scripted source does.
    enum Open {
        /// Opens, delivers this many frames, then ends.
        Frames(u64),
        /// Refuses with a configuration error (a node that is not a capture device).
        NotCapture,
    }

    struct Frames {
        info: SourceInfo,
        left: u64,
        seq: u64,
    }

    impl FrameSource for Frames {
        fn info(&self) -> &SourceInfo {
            &self.info
        }
        fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
            if self.left == 0 {
                return Ok(None);
            }
            self.left -= 1;
            self.seq += 1;
            Ok(Some(Frame::from_vec(2, 2, vec![0; 4], self.seq)?))
        }
    }

    struct Scripted(VecDeque<Open>);

    impl SourceFactory for Scripted {
        fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
            match self.0.pop_front() {
                Some(Open::Frames(n)) => Ok(Box::new(Frames {
                    info: SourceInfo {
                        kind: SourceKind::Synthetic,
                        name: "scripted".into(),
                        detail: String::new(),
                        format: "GREY".into(),
                        width: 2,
                        height: 2,
                        fps: Some(Rational::new(30, 1)),
                    },
                    left: n,
                    seq: 0,
                })),
                Some(Open::NotCapture) => Err(SourceError::Config("not a capture device".into())),
                // The script is over: the device is gone for good.
                None => Err(SourceError::Io {
                    what: "scripted".into(),
                    source: std::io::ErrorKind::NotFound.into(),
                }),
            }
        }
        fn describe(&self) -> String {
            "scripted".into()
        }
    }

    /// Runs a capture thread on `script` until `done` holds of the shared state (or 5 s),
    /// draining frames as a pipeline would; returns the shared state.
    fn capture(script: Vec<Open>, done: impl Fn(&Shared) -> bool) -> Arc<Shared> {
        let shared = Arc::new(Shared::new(&Config::default(), "scripted".into()));
        let stop = Arc::new(AtomicBool::new(false));
        let (frames, frames_rx) = crossbeam_channel::bounded(64);
        let (status, _status_rx) = crossbeam_channel::bounded(STATUS_QUEUE);
        let capture = Capture {
            factory: Box::new(Scripted(script.into())),
            frames,
            frames_drain: frames_rx.clone(),
            status,
            shared: Arc::clone(&shared),
            config: CaptureConfig {
                queue: 64,
                reconnect_min_ms: 1,
                reconnect_max_ms: 4,
            },
            stop: Arc::clone(&stop),
        };
        let thread = std::thread::spawn(move || capture.run());
        let until = Instant::now() + Duration::from_secs(5);
        while !done(&shared) && Instant::now() < until {
            while frames_rx.try_recv().is_ok() {}
            std::thread::sleep(Duration::from_millis(2));
        }
        stop.store(true, Ordering::SeqCst);
        thread.join().unwrap();
        shared
    }

    #[test]
    fn a_node_that_never_was_a_capture_device_is_not_retried() {
        let shared = capture(vec![Open::NotCapture, Open::Frames(3)], |s| {
            s.source.load().state == SourceState::Failed
        });
        assert_eq!(shared.source.load().state, SourceState::Failed);
        assert_eq!(Counters::get(&shared.counters.captured), 0);
    }

    #[test]
    fn a_device_that_streamed_before_is_retried_when_it_looks_wrong() {
        // A v4l2loopback node whose writer left offers no capture until a writer returns.
        let shared = capture(
            vec![
                Open::Frames(3),
                Open::NotCapture,
                Open::NotCapture,
                Open::Frames(3),
            ],
            |s| Counters::get(&s.counters.captured) == 6,
        );
        assert_eq!(Counters::get(&shared.counters.captured), 6);
        assert_ne!(shared.source.load().state, SourceState::Failed);
        let start = shared.source.load().session_start.expect("a session start");
        // The second session's first frame: source seq 1, daemon frame 3 (after 0, 1, 2).
        assert_eq!((start.frame_seq, start.source_seq), (3, 1));
    }
}
