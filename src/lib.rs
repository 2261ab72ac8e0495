//! vigil: a real-time camera surveillance daemon.
//!
//! The crate is laid out in rings around a pure vision core (see ARCHITECTURE.md):
//!
//! - [`frame`]: the grey frame every stage passes around, and the buffer pool behind it.
//! - [`source`]: everything that produces frames (V4L2 camera, Y4M file, synthetic camera),
//!   behind the one [`source::FrameSource`] trait.
//! - [`synth`]: the synthetic camera's scene renderer and its exact ground truth.
//! - [`core`]: the method of Lipton, Fujiyoshi & Patil (1998): temporal differencing,
//!   classification with temporal consistency, motion-guided template tracking. No I/O, no
//!   threads, no clock reads.
//! - [`mot`]: MOTChallenge text formats (ground truth and tracker output).
//! - [`eval`]: CLEAR MOT, IDF1 and classification accuracy against ground truth.
//! - [`config`]: the daemon's typed configuration (`config/vigil.toml`).
//! - [`daemon`]: capture thread, pipeline thread, shared state, service integration.
//! - [`api`]: the HTTP/JSON and websocket API (axum).

pub mod api;
pub mod config;
pub mod core;
pub mod daemon;
pub mod eval;
pub mod frame;
pub mod mot;
pub mod source;
pub mod synth;
