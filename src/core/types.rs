//! What the core reports: live targets, events and per-frame stats. These types are the
//! contract between the core and everything around it (replay, the daemon, the API), and
//! their JSON form is the API's.

use serde::Serialize;

/// A target's class (§3.2). `Other` is the paper's background clutter: never reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetClass {
    Human,
    Vehicle,
    Other,
}

impl TargetClass {
    /// The MOTChallenge class number (MOT17: 1 = pedestrian, 3 = car; 0 for anything else).
    pub fn mot_class(self) -> u32 {
        match self {
            TargetClass::Human => 1,
            TargetClass::Vehicle => 3,
            TargetClass::Other => 0,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            TargetClass::Human => "human",
            TargetClass::Vehicle => "vehicle",
            TargetClass::Other => "other",
        }
    }
}

/// An axis-aligned box in pixels: `left, top` inclusive, `width x height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct BBox {
    pub left: i32,
    pub top: i32,
    pub width: u32,
    pub height: u32,
}

/// A point in pixels (sub-pixel).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Point {
    pub x: f32,
    pub y: f32,
}

/// Whether a target moved over its last few frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    Moving,
    Stationary,
}

/// Most recent trajectory points kept per target.
pub const TRAJECTORY_LEN: usize = 32;

/// A classified, tracked target as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    pub id: u64,
    pub class: TargetClass,
    /// The class histogram peak's share of all classifications (0-1).
    pub confidence: f32,
    pub bbox: BBox,
    pub centroid: Point,
    /// Image velocity in pixels per frame, from the centroid change (§4.0.1).
    pub velocity: Point,
    /// Frames since the target was first seen as a potential target.
    pub age: u32,
    /// Sequence number of the frame the target was first seen on.
    pub first_seq: u64,
    pub motion: Motion,
    /// Recent centroids, oldest first, at most [`TRAJECTORY_LEN`].
    pub trajectory: Vec<Point>,
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum EventKind {
    /// A target was classified for the first time (as human or vehicle).
    #[serde(rename = "target.new")]
    TargetNew,
    #[serde(rename = "target.class_changed")]
    TargetClassChanged { from: TargetClass, to: TargetClass },
    #[serde(rename = "target.stopped")]
    TargetStopped,
    #[serde(rename = "target.moving")]
    TargetMoving,
    #[serde(rename = "target.lost")]
    TargetLost,
    /// Most of the frame changed at once (light switch, IR cut, auto-exposure).
    #[serde(rename = "lighting.change")]
    LightingChange {
        /// Share of the frame that changed (0-1).
        changed_share: f32,
    },
}

/// One event, on the frame it happened.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    #[serde(flatten)]
    pub kind: EventKind,
    /// Sequence number of the frame.
    pub frame_seq: u64,
    /// The target as it was at the event, for target events.
    pub target: Option<Target>,
}

/// Nanoseconds spent per stage on one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StageTimes {
    pub difference_ns: u64,
    pub regions_ns: u64,
    pub classify_ns: u64,
    pub track_ns: u64,
    pub total_ns: u64,
}

/// Per-frame statistics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FrameStats {
    pub seq: u64,
    /// Pixels set in the motion image.
    pub motion_pixels: u32,
    /// Motion regions after clean-up and the minimum-area filter.
    pub regions: u32,
    /// The differencing threshold T used on this frame.
    pub threshold: f32,
    /// Estimated sensor noise sigma (grey levels).
    pub noise_sigma: f32,
    /// True when the global change guard fired on this frame.
    pub global_change: bool,
    /// True when this frame was the previous one again, byte for byte (a driver or
    /// encoder repeat): the core skipped it, and the other stats are the last frame's.
    pub repeated: bool,
    pub potential_targets: u32,
    pub times: StageTimes,
}

/// The core's output for one frame.
#[derive(Debug, Clone, Default)]
pub struct CoreOutput {
    /// Reported targets (classified human or vehicle).
    pub targets: Vec<Target>,
    /// Events on this frame, in order.
    pub events: Vec<Event>,
    pub stats: FrameStats,
}
