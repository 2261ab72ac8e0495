//! The synthetic camera as a [`super::FrameSource`].

use super::{FrameSource, Rational, SourceError, SourceInfo};
use crate::frame::Frame;

/// What to render: a scene, a seed, a size and a rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSpec {
    /// Scene name, as `vigil synth --list` prints them.
    pub scene: String,
    pub seed: u64,
    pub width: usize,
    pub height: usize,
    pub fps: Rational,
    /// Sleep so frames come at `fps`, stamped with the real clock (for the daemon).
    pub realtime: bool,
    /// After the scene's last frame, start it again (with the next seed) instead of ending.
    pub looping: bool,
}

/// The synthetic camera.
pub struct SyntheticSource {
    info: SourceInfo,
}

impl SyntheticSource {
    pub fn new(spec: &SyntheticSpec) -> Result<Self, SourceError> {
        Err(SourceError::Config(format!(
            "synthetic scene {:?}: the synthetic camera is not built yet",
            spec.scene
        )))
    }
}

impl FrameSource for SyntheticSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        Ok(None)
    }
}
