//! `vigil run --mot FILE`: the reported targets of every processed frame, written as
//! MOTChallenge rows by a thread of their own, so a slow disk never holds up the pipeline.
//!
//! Frame numbers are the daemon's `frame_seq` plus one (as in events and the API: they
//! keep increasing across reopens, and keep the source's gaps). For a Y4M file played once
//! they are the file's own 1-based frame numbers, the rows `vigil replay --mot` writes for
//! the same frames; for a camera, `/api/v1/status` `source.session_start` maps them to the
//! driver's buffer sequence.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crossbeam_channel::{Receiver, Sender, TrySendError};

use super::state::{Counters, Shared};
use crate::core::Target;
use crate::mot::push_target_rows;

/// Frames the log may fall behind the pipeline before it drops them (counted in
/// `frames.track_log_dropped`): a few seconds at camera rates.
pub const TRACK_LOG_QUEUE: usize = 256;

/// One processed frame's reported targets.
pub struct TrackRecord {
    pub seq: u64,
    pub targets: Vec<Target>,
}

/// An open track log, before its thread starts.
pub struct TrackLog {
    path: PathBuf,
    out: BufWriter<File>,
}

impl TrackLog {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> io::Result<TrackLog> {
        Ok(TrackLog {
            path: path.to_path_buf(),
            out: BufWriter::new(File::create(path)?),
        })
    }

    /// Splits the log into the pipeline's sending end and the writer, which runs on a
    /// thread of its own and ends (with the file flushed) when every sender is gone.
    pub fn connect(self, shared: Arc<Shared>) -> (TrackSender, TrackWriter) {
        let (tx, rx) = crossbeam_channel::bounded(TRACK_LOG_QUEUE);
        (TrackSender { tx, shared }, TrackWriter { log: self, rx })
    }

    fn drain(mut self, rx: &Receiver<TrackRecord>) {
        let mut text = String::new();
        let mut failed = false;
        while let Ok(record) = rx.recv() {
            text.clear();
            push_target_rows(&mut text, record.seq + 1, &record.targets);
            let mut result = self.out.write_all(text.as_bytes());
            // Flush whenever the queue is empty, so the file is current while the daemon
            // runs and not only at exit.
            if result.is_ok() && rx.is_empty() {
                result = self.out.flush();
            }
            if let Err(e) = result
                && !failed
            {
                // Logged once: a full disk would otherwise log every frame. The pipeline
                // goes on regardless.
                tracing::error!(path = %self.path.display(), error = %e, "track log: write failed");
                failed = true;
            }
        }
        if let Err(e) = self.out.flush() {
            tracing::error!(path = %self.path.display(), error = %e, "track log: final flush failed");
        }
    }
}

/// The writing end of the track log.
pub struct TrackWriter {
    log: TrackLog,
    rx: Receiver<TrackRecord>,
}

impl TrackWriter {
    /// Writes until every sender is gone, then flushes.
    pub fn run(self) {
        self.log.drain(&self.rx);
    }
}

/// The pipeline's end of the track log: never blocks.
pub struct TrackSender {
    tx: Sender<TrackRecord>,
    shared: Arc<Shared>,
}

impl TrackSender {
    /// Queues a frame's targets; when the writer is behind by a full queue the record is
    /// dropped and counted.
    pub fn send(&self, seq: u64, targets: &[Target]) {
        let record = TrackRecord {
            seq,
            targets: targets.to_vec(),
        };
        match self.tx.try_send(record) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                Counters::add(&self.shared.counters.track_log_dropped, 1);
            }
        }
    }
}
