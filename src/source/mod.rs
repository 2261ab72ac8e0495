//! Frame sources: everything that produces frames, behind one trait so the daemon, `replay`
//! and the tests cannot tell a camera from a file or the synthetic camera.

pub mod convert;
pub mod synthetic;
pub mod v4l2;
pub mod y4m;

use std::fmt;

use crate::frame::{Frame, FrameError};

pub use y4m::{Y4mError, Y4mErrorKind};

/// A rational frame rate, as Y4M and V4L2 state it (e.g. 30000/1001).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rational {
    pub num: u32,
    pub den: u32,
}

impl Rational {
    pub const fn new(num: u32, den: u32) -> Self {
        Rational { num, den }
    }

    /// The value as a float (0 when the denominator is 0).
    pub fn as_f64(self) -> f64 {
        if self.den == 0 {
            0.0
        } else {
            f64::from(self.num) / f64::from(self.den)
        }
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

/// What kind of thing a source is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceKind {
    V4l2,
    Y4m,
    Synthetic,
}

/// What a source is: reported by `/api/v1/status` and logged at start.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SourceInfo {
    pub kind: SourceKind,
    /// Device path, file path (`-` for stdin) or `synthetic:SCENE`.
    pub name: String,
    /// Driver or container detail (V4L2 driver and card, Y4M colourspace, scene seed).
    pub detail: String,
    /// The pixel format frames arrive in before conversion to grey (`GREY`, `YUYV`, `C420jpeg`).
    pub format: String,
    pub width: usize,
    pub height: usize,
    /// Nominal frame rate, where the source states one.
    pub fps: Option<Rational>,
}

/// Errors a source reports. [`SourceError::is_frame_local`] tells the caller whether the
/// stream can go on (a corrupt frame is counted and skipped) or the source must be reopened.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error(transparent)]
    Y4m(#[from] Y4mError),
    /// One frame was unusable (a corrupt JPEG, a short buffer): skip it, keep streaming.
    #[error("corrupt frame {seq}: {reason}")]
    CorruptFrame { seq: u64, reason: String },
    /// The device failed or vanished: reopen it.
    #[error("device {device}: {message}")]
    Device {
        device: String,
        message: String,
        #[source]
        source: Option<std::io::Error>,
    },
    /// The device delivered nothing within the poll timeout.
    #[error("device {device}: no frame within {timeout_ms} ms")]
    Timeout { device: String, timeout_ms: u64 },
    #[error("bad frame geometry: {0}")]
    Frame(#[from] FrameError),
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Config(String),
}

impl SourceError {
    /// True when only the current frame is lost and the next `next_frame` may succeed
    /// without reopening the source.
    pub fn is_frame_local(&self) -> bool {
        matches!(
            self,
            SourceError::CorruptFrame { .. } | SourceError::Timeout { .. }
        )
    }
}

/// A producer of grey frames. `next_frame` blocks until a frame is there, the stream ends
/// (`Ok(None)`), or the source fails.
pub trait FrameSource: Send {
    /// What this source is.
    fn info(&self) -> &SourceInfo;

    /// The next frame, `Ok(None)` at the end of the stream.
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError>;
}

impl<S: FrameSource + ?Sized> FrameSource for Box<S> {
    fn info(&self) -> &SourceInfo {
        (**self).info()
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        (**self).next_frame()
    }
}
