//! The daemon: capture thread, pipeline thread, shared state, service integration.
//!
//! ```text
//!  FrameSource --(capture thread)--> frames: bounded crossbeam channel (drop oldest)
//!        \--> status: bounded channel (source.lost / source.restored)
//!                        pipeline thread: Core::process, publishes via ArcSwap,
//!                        events into a bounded ring + tokio broadcast, watchdog tick
//!  API (tokio + axum) reads the ArcSwaps and subscribes to the broadcast.
//! ```

pub mod capture;
pub mod events;
pub mod fault;
pub mod pipeline;
pub mod source;
pub mod state;
pub mod tracklog;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::config::Config;
use crate::core::Core;

pub use capture::CapturedFrame;
pub use events::{EventHub, EventRecord};
pub use pipeline::Control;
pub use source::{SourceFactory, SourceSpec};
pub use state::{Latest, PipelineStats, Shared, SourceState, SourceStatus};
pub use tracklog::TrackLog;

/// Errors starting the daemon.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error("bad source {input:?}: {message}")]
    Source { input: String, message: String },
    #[error("cannot start the {what} thread: {source}")]
    Thread {
        what: &'static str,
        #[source]
        source: std::io::Error,
    },
}

/// The running capture and pipeline threads, and what the API reads.
pub struct Daemon {
    pub shared: Arc<Shared>,
    control: crossbeam_channel::Sender<Control>,
    stop: Arc<AtomicBool>,
    capture: Option<JoinHandle<()>>,
    pipeline: Option<JoinHandle<()>>,
    track_log: Option<JoinHandle<()>>,
}

impl Daemon {
    /// Starts capture from `factory` and the pipeline with `config`'s core. `watchdog` is
    /// the systemd watchdog interval, when there is one.
    pub fn start(
        config: &Config,
        factory: Box<dyn SourceFactory>,
        core: Core,
        watchdog: Option<Duration>,
    ) -> Result<Daemon, DaemonError> {
        Daemon::start_with_track_log(config, factory, core, watchdog, None)
    }

    /// As [`Daemon::start`], also writing every processed frame's targets to `track_log`.
    pub fn start_with_track_log(
        config: &Config,
        factory: Box<dyn SourceFactory>,
        core: Core,
        watchdog: Option<Duration>,
        track_log: Option<TrackLog>,
    ) -> Result<Daemon, DaemonError> {
        let shared = Arc::new(Shared::new(config, factory.describe()));
        let stop = Arc::new(AtomicBool::new(false));
        let (frames_tx, frames_rx) = crossbeam_channel::bounded(config.capture.queue);
        let (status_tx, status_rx) = crossbeam_channel::bounded(capture::STATUS_QUEUE);
        let (control_tx, control_rx) = crossbeam_channel::bounded(pipeline::CONTROL_QUEUE);
        let (track_sender, track_writer) = match track_log {
            Some(log) => {
                let (tx, writer) = log.connect(Arc::clone(&shared));
                (Some(tx), Some(writer))
            }
            None => (None, None),
        };
        let track_log = track_writer
            .map(|w| spawn("vigil-tracklog", "track log", move || w.run()))
            .transpose()?;
        let capture = capture::Capture {
            factory,
            frames: frames_tx,
            frames_drain: frames_rx.clone(),
            status: status_tx,
            shared: Arc::clone(&shared),
            config: config.capture.clone(),
            stop: Arc::clone(&stop),
        };
        let capture = spawn("vigil-capture", "capture", move || capture.run())?;
        let pipeline = pipeline::Pipeline::new(
            core,
            pipeline::Inputs {
                frames: frames_rx,
                status: status_rx,
                control: control_rx,
            },
            Arc::clone(&shared),
            watchdog,
            Arc::clone(&stop),
            track_sender,
        );
        let pipeline = spawn("vigil-pipeline", "pipeline", move || pipeline.run())?;
        Ok(Daemon {
            shared,
            control: control_tx,
            stop,
            capture: Some(capture),
            pipeline: Some(pipeline),
            track_log,
        })
    }

    /// Hands a control message to the pipeline (false if its queue is full or it ended).
    pub fn control(&self, msg: Control) -> bool {
        self.control.try_send(msg).is_ok()
    }

    /// Stops capture and lets the pipeline finish the frame it is on. Waits at most
    /// `deadline` for both threads; returns false if one was still running (a camera
    /// stuck in a driver call), which the caller may then abandon.
    pub fn shutdown(&mut self, deadline: Duration) -> bool {
        self.stop.store(true, Ordering::SeqCst);
        let until = Instant::now() + deadline;
        let mut clean = true;
        // Capture first: when it ends it drops the frame sender and the pipeline drains out;
        // the pipeline's end drops the track log's sender, and the log flushes and ends.
        for handle in [
            self.capture.take(),
            self.pipeline.take(),
            self.track_log.take(),
        ]
        .into_iter()
        .flatten()
        {
            while !handle.is_finished() && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(5));
            }
            if handle.is_finished() {
                let _ = handle.join();
            } else {
                clean = false;
            }
        }
        clean
    }
}

/// Starts a named daemon thread.
fn spawn(
    name: &str,
    what: &'static str,
    f: impl FnOnce() + Send + 'static,
) -> Result<JoinHandle<()>, DaemonError> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(f)
        .map_err(|source| DaemonError::Thread { what, source })
}

impl Drop for Daemon {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}
