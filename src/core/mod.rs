//! The vision core: the method of Lipton, Fujiyoshi & Patil (1998).
//!
//! Pure: frames in; live targets, events and per-frame stats out. No I/O, no threads, no
//! async, no clock reads (stage times come from a [`Stopwatch`] the caller supplies).

pub mod types;

pub use types::*;

use crate::frame::Frame;

/// Measures elapsed time for the per-stage stats. The core never reads a clock itself; the
/// binary passes one that does, tests pass [`NoStopwatch`].
pub trait Stopwatch {
    /// Nanoseconds since an arbitrary fixed origin.
    fn now_ns(&self) -> u64;
}

/// A stopwatch that always reads zero: stage times come out as 0.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoStopwatch;

impl Stopwatch for NoStopwatch {
    fn now_ns(&self) -> u64 {
        0
    }
}

/// Errors the core reports for input it cannot process.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CoreError {
    #[error("frame {seq} is {width}x{height}, the stream is {expected_width}x{expected_height}")]
    SizeChanged {
        seq: u64,
        width: usize,
        height: usize,
        expected_width: usize,
        expected_height: usize,
    },
}

/// Every parameter of the core, as the `[core]` section of `config/vigil.toml`.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoreConfig {}

impl CoreConfig {
    /// Every invalid value, each as `key.path: what is wrong` (paths relative to `[core]`).
    pub fn validate(&self) -> Vec<String> {
        Vec::new()
    }
}

/// The classifier's class models (§3.2): data, loaded from `classifier.toml` by the caller
/// or built in.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ClassifierModel {}

impl ClassifierModel {
    /// The model shipped with vigil (`config/classifier.toml`, compiled in).
    pub fn builtin() -> Self {
        ClassifierModel::default()
    }
}

/// The vision core's state for one camera.
pub struct Core {
    output: CoreOutput,
    size: Option<(usize, usize)>,
}

impl Core {
    pub fn new(_config: CoreConfig, _model: ClassifierModel) -> Self {
        Core {
            output: CoreOutput::default(),
            size: None,
        }
    }

    /// Forgets the previous frame (after a camera reconnect) so the next frame makes no
    /// motion against a stale one. Tracks are kept.
    pub fn reset_previous_frame(&mut self) {
        self.size = None;
    }

    /// Processes one frame.
    pub fn process(
        &mut self,
        frame: &Frame,
        _clock: &dyn Stopwatch,
    ) -> Result<&CoreOutput, CoreError> {
        if let Some((w, h)) = self.size {
            if (w, h) != (frame.width(), frame.height()) {
                return Err(CoreError::SizeChanged {
                    seq: frame.seq(),
                    width: frame.width(),
                    height: frame.height(),
                    expected_width: w,
                    expected_height: h,
                });
            }
        }
        self.size = Some((frame.width(), frame.height()));
        self.output.events.clear();
        self.output.stats = FrameStats {
            seq: frame.seq(),
            ..FrameStats::default()
        };
        Ok(&self.output)
    }
}

impl Default for Core {
    fn default() -> Self {
        Core::new(CoreConfig::default(), ClassifierModel::builtin())
    }
}
