//! V4L2 capture (crate `v4l`): format negotiation, mmap streaming, reconnect.

use std::path::PathBuf;
use std::time::Duration;

use super::{FrameSource, Rational, SourceError, SourceInfo};
use crate::frame::Frame;

/// Which pixel format to ask the driver for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum FormatRequest {
    /// GREY, then YUYV, then NV12/YU12, then MJPG: whichever the device offers first.
    #[default]
    #[serde(rename = "auto")]
    Auto,
    Grey,
    Yuyv,
    Nv12,
    Yu12,
    Mjpg,
}

/// How to open a V4L2 capture device.
#[derive(Debug, Clone, PartialEq)]
pub struct V4l2Options {
    /// `/dev/videoN` or a `/dev/v4l/by-id/...` link.
    pub device: PathBuf,
    pub format: FormatRequest,
    /// Requested capture size (the driver may grant another).
    pub width: u32,
    pub height: u32,
    /// Requested frame rate (the driver may grant another); `None` keeps the driver's.
    pub fps: Option<Rational>,
    /// Optional processing size: frames are scaled down to it after capture.
    pub process_size: Option<(usize, usize)>,
    /// How long to wait for a frame before reporting a stalled camera.
    pub timeout: Duration,
    /// mmap buffers to queue with the driver.
    pub buffers: u32,
}

/// A V4L2 camera.
pub struct V4l2Source {
    info: SourceInfo,
}

impl V4l2Source {
    pub fn open(options: &V4l2Options) -> Result<Self, SourceError> {
        Err(SourceError::Device {
            device: options.device.display().to_string(),
            message: "V4L2 capture is not built yet".into(),
            source: None,
        })
    }
}

impl FrameSource for V4l2Source {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        Ok(None)
    }
}
