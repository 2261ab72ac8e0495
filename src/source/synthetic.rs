//! The synthetic camera as a [`super::FrameSource`].
