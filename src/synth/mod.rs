//! The synthetic camera: a deterministic renderer of grey surveillance scenes with exact
//! ground truth.
//!
//! A scene is a street (or a distant car park) seen by a fixed camera, with pedestrians
//! and cars moving through it, static props they pass behind, clutter that moves but is
//! not a target, changing light, sensor noise and optional JPEG-like blockiness. The same
//! scene name and seed always give the same bytes; other seeds vary positions, speeds,
//! timings and looks.
//!
//! ```
//! use vigil::synth::{RenderOptions, Renderer};
//! let mut scene = Renderer::new("car-crossing", 7, &RenderOptions::default()).unwrap();
//! let (frame, truth) = scene.render(40).unwrap();
//! assert_eq!((frame.width(), frame.height()), (320, 240));
//! for row in &truth {
//!     assert_eq!(row.frame, 41); // ground truth frames are 1-based
//! }
//! ```
//!
//! Ground truth boxes are the extent of the pixels an object actually covers in that frame
//! (`left`, `top` 0-based and inclusive, `width`, `height` in pixels), with static props
//! and nearer objects removed and clipped to the image; `visibility` is the share of the
//! object's pixels (counted as if the image were unbounded and nothing were in front)
//! that is visible. Objects with nothing visible have no row.

pub mod actors;
pub mod background;
pub mod clutter;
pub mod raster;
pub mod rng;
pub mod scenes;
pub mod sensor;

use std::time::Duration;

use crate::frame::{Frame, PooledBuf, Timestamp};
use crate::mot::{CLASS_PERSON, CLASS_VEHICLE, GtRow, MotBox};

use actors::Placement;
use background::{Background, Shadow, depth_code};
use raster::{Prim, Pt, Sprite};
use scenes::{ActorDef, Body, SceneDef};
pub use scenes::{SCENES, SceneInfo};
use sensor::{Lighting, Sensor, SensorState};

/// Every scene: name, one-line description, nominal length.
pub fn scenes() -> &'static [SceneInfo] {
    SCENES
}

/// The scene names, in `vigil synth --list` order.
pub fn scene_names() -> impl Iterator<Item = &'static str> {
    SCENES.iter().map(|s| s.name)
}

/// The scene called `name`.
pub fn scene_info(name: &str) -> Option<&'static SceneInfo> {
    SCENES.iter().find(|s| s.name == name)
}

/// Why a scene cannot be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    #[error("unknown scene {name:?} (scenes: {known})")]
    UnknownScene { name: String, known: String },
    #[error("frame size {width}x{height} is too small (at least {MIN_WIDTH}x{MIN_HEIGHT})")]
    TooSmall { width: usize, height: usize },
    #[error("frame size {width}x{height} is too large (at most {MAX_SIDE} a side)")]
    TooLarge { width: usize, height: usize },
    #[error("frame rate {0} is not a positive number of frames per second")]
    BadFps(f64),
    #[error("frame {index} is past the end of the scene ({count} frames)")]
    PastEnd { index: usize, count: usize },
    #[error("output buffer of {len} bytes is too small for {width}x{height} with stride {stride}")]
    Buffer {
        len: usize,
        width: usize,
        height: usize,
        stride: usize,
    },
}

pub const MIN_WIDTH: usize = 32;
pub const MIN_HEIGHT: usize = 24;
pub const MAX_SIDE: usize = 8192;

/// How to render a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    pub width: usize,
    pub height: usize,
    /// Frames per second: motion is defined in seconds, so a higher rate gives more
    /// frames of the same scene.
    pub fps: f64,
    /// Number of frames; `None` for the scene's nominal length. Longer runs simply go on
    /// (everyone has left by then).
    pub frames: Option<usize>,
    /// Sensor noise (off only for tests that compare renders).
    pub noise: bool,
    /// Contact shadows under objects (not part of the object, as in real footage).
    pub shadows: bool,
    /// Force JPEG-like blockiness on or off; `None` leaves it to the scene.
    pub blockiness: Option<bool>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 320,
            height: 240,
            fps: 15.0,
            frames: None,
            noise: true,
            shadows: true,
            blockiness: None,
        }
    }
}

/// An actor's pose in one frame.
#[derive(Debug, Clone, Copy)]
struct Pose {
    foot: Pt,
    /// Gait phase (walkers) or wheel turn (cars), radians.
    phase: f32,
}

/// An object drawn in the current frame.
#[derive(Debug, Clone, Copy)]
struct Drawn {
    actor: usize,
    /// The object's pixels within the image: `x0..x1`, `y0..y1`.
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
    /// All of the object's pixels, visible or not.
    total: usize,
    /// Its ground-truth id, as written in the mask.
    id: u16,
}

/// A scene being rendered, frame by frame (in any order).
pub struct Renderer {
    info: &'static SceneInfo,
    seed: u64,
    width: usize,
    height: usize,
    fps: f64,
    frames: usize,
    def: SceneDef,
    background: Background,
    sensor: Sensor,
    /// Per actor, per frame: where it is (`None` when not in the scene).
    poses: Vec<Vec<Option<Pose>>>,
    hidden: Vec<u64>,
    shadows: bool,
    // Scratch reused from frame to frame.
    radiance: Vec<u8>,
    owner: Vec<u16>,
    sprite: Sprite,
    prims: Vec<Prim>,
    drawn: Vec<Drawn>,
    exposure: SensorState,
}

impl Renderer {
    /// The scene `name` with `seed`.
    pub fn new(name: &str, seed: u64, options: &RenderOptions) -> Result<Self, SynthError> {
        let (w, h) = (options.width, options.height);
        if w < MIN_WIDTH || h < MIN_HEIGHT {
            return Err(SynthError::TooSmall {
                width: w,
                height: h,
            });
        }
        if w > MAX_SIDE || h > MAX_SIDE {
            return Err(SynthError::TooLarge {
                width: w,
                height: h,
            });
        }
        if !(options.fps.is_finite() && options.fps > 0.0 && options.fps <= 1000.0) {
            return Err(SynthError::BadFps(options.fps));
        }
        let unknown = || SynthError::UnknownScene {
            name: name.to_string(),
            known: scene_names().collect::<Vec<_>>().join(", "),
        };
        let info = scene_info(name).ok_or_else(unknown)?;
        let def = scenes::build(name, seed, w, h).ok_or_else(unknown)?;
        let frames = options
            .frames
            .unwrap_or((info.seconds as f64 * options.fps).round() as usize);
        let background = Background::paint(&def.layout, &def.props);
        let mut sensor = def.sensor;
        if !options.noise {
            sensor.noise = 0.0;
        }
        match options.blockiness {
            Some(false) => sensor.block_step = None,
            Some(true) if sensor.block_step.is_none() => sensor.block_step = Some(6.0),
            _ => {}
        }
        let poses = def
            .actors
            .iter()
            .map(|a| poses(a, &def.layout.camera, frames, options.fps, seed))
            .collect();
        Ok(Renderer {
            info,
            seed,
            width: w,
            height: h,
            fps: options.fps,
            frames,
            def,
            background,
            sensor,
            poses,
            hidden: Vec::new(),
            shadows: options.shadows,
            radiance: vec![0; w * h],
            owner: vec![0; w * h],
            sprite: Sprite::default(),
            prims: Vec::with_capacity(64),
            drawn: Vec::with_capacity(16),
            exposure: SensorState::new(),
        })
    }

    pub fn info(&self) -> &'static SceneInfo {
        self.info
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn fps(&self) -> f64 {
        self.fps
    }

    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Pixels per metre of an object standing on row `foot_y` (the camera's perspective).
    pub fn pixels_per_metre(&self, foot_y: f32) -> f32 {
        self.def.layout.camera.ppm(foot_y)
    }

    /// Leaves object `id` out of every later render (to compare renders in tests).
    pub fn hide(&mut self, id: u64) {
        self.hidden.push(id);
    }

    /// Per pixel of the last render, the ground-truth id of the object seen there (0 for
    /// background): the mask the ground truth boxes are measured on.
    pub fn object_mask(&self) -> &[u16] {
        &self.owner
    }

    /// Renders frame `index` (0-based) into `out` (rows `stride` bytes apart) and appends
    /// its ground truth to `truth` (frame numbers 1-based, as MOTChallenge counts).
    pub fn render_into(
        &mut self,
        index: usize,
        out: &mut [u8],
        stride: usize,
        truth: &mut Vec<GtRow>,
    ) -> Result<(), SynthError> {
        let (w, h) = (self.width, self.height);
        if index >= self.frames {
            return Err(SynthError::PastEnd {
                index,
                count: self.frames,
            });
        }
        if stride < w || out.len() < stride * (h - 1) + w {
            return Err(SynthError::Buffer {
                len: out.len(),
                width: w,
                height: h,
                stride,
            });
        }
        let t = (index as f64 / self.fps) as f32;
        self.clear_owner();
        self.radiance.copy_from_slice(&self.background.grey);
        for crown in &self.def.crowns {
            crown.draw(t, &mut self.radiance, w, h);
        }
        for flicker in &self.def.flickers {
            flicker.draw(t, &mut self.radiance, w, h);
        }
        self.draw_actors(index);
        for d in &self.drawn {
            let id = self.def.actors[d.actor].id;
            if let Some(row) = truth_row(&self.owner, w, d, id, index) {
                truth.push(GtRow {
                    class: match self.def.actors[d.actor].body {
                        Body::Walker(_) => CLASS_PERSON,
                        Body::Car(_) => CLASS_VEHICLE,
                    },
                    ..row
                });
            }
        }
        let gain = self.def.lighting.gain(t);
        let frame_seed = rng::hash2(self.seed, index as u64 + 0x1000);
        self.exposure.expose(
            &self.sensor,
            gain,
            frame_seed,
            &self.radiance,
            w,
            h,
            out,
            stride,
        );
        Ok(())
    }

    /// Frame `index` as a [`Frame`] (stamped `index / fps` into the stream) and its
    /// ground truth. Allocates; for a stream of frames use [`Renderer::render_into`].
    pub fn render(&mut self, index: usize) -> Result<(Frame, Vec<GtRow>), SynthError> {
        let mut data = vec![0u8; self.width * self.height];
        let mut truth = Vec::new();
        self.render_into(index, &mut data, self.width, &mut truth)?;
        let ts = Timestamp::from_stream_offset(Duration::from_secs_f64(index as f64 / self.fps));
        let frame = Frame::new(
            PooledBuf::unpooled(data),
            self.width,
            self.height,
            self.width,
            index as u64,
            ts,
        )
        .map_err(|_| SynthError::Buffer {
            len: 0,
            width: self.width,
            height: self.height,
            stride: self.width,
        })?;
        Ok((frame, truth))
    }

    /// The lighting gain at frame `index` (1 is the scene's normal light).
    pub fn gain(&self, index: usize) -> f32 {
        self.def.lighting.gain((index as f64 / self.fps) as f32)
    }

    fn clear_owner(&mut self) {
        for d in &self.drawn {
            for y in d.y0..d.y1 {
                self.owner[y * self.width + d.x0..y * self.width + d.x1].fill(0);
            }
        }
        self.drawn.clear();
    }

    /// Paints the actors present in frame `index`, farthest first, recording in `owner`
    /// which one is seen in each pixel.
    fn draw_actors(&mut self, index: usize) {
        let (w, h) = (self.width, self.height);
        let mut order: [(f32, usize); 64] = [(0.0, 0); 64];
        let mut n = 0;
        for (i, poses) in self.poses.iter().enumerate() {
            if let Some(p) = poses[index] {
                if n < order.len() && !self.hidden.contains(&self.def.actors[i].id) {
                    order[n] = (p.foot.y, i);
                    n += 1;
                }
            }
        }
        let order = &mut order[..n];
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if self.shadows {
            for &(_, i) in order.iter() {
                let pose = self.poses[i][index].expect("listed because present");
                self.shadow(i, pose);
            }
        }
        for &(_, i) in order.iter() {
            let actor = &self.def.actors[i];
            let pose = self.poses[i][index].expect("listed because present");
            let at = Placement {
                foot: pose.foot,
                ppm: self.def.layout.camera.ppm(pose.foot.y),
                dir: actor.dir,
            };
            self.prims.clear();
            match &actor.body {
                Body::Walker(wk) => wk.prims(&at, pose.phase, &mut self.prims),
                Body::Car(car) => car.prims(&at, pose.phase, &mut self.prims),
            }
            self.sprite.paint(&self.prims, at.foot, at.ppm);
            let s = &self.sprite;
            let code = depth_code(pose.foot.y);
            let id = actor.id as u16;
            let mut total = 0;
            let x0 = s.x0.clamp(0, w as i32) as usize;
            let x1 = (s.x0 + s.w as i32).clamp(0, w as i32) as usize;
            let y0 = s.y0.clamp(0, h as i32) as usize;
            let y1 = (s.y0 + s.h as i32).clamp(0, h as i32) as usize;
            for y in y0..y1 {
                let sy = (y as i32 - s.y0) as usize;
                for x in x0..x1 {
                    let si = sy * s.w + (x as i32 - s.x0) as usize;
                    if s.cov[si] {
                        let j = y * w + x;
                        let occ = self.background.occluder[j];
                        if occ == 0 || code >= occ {
                            self.radiance[j] = s.val[si];
                            self.owner[j] = id;
                        }
                    }
                }
            }
            total += s.area();
            self.drawn.push(Drawn {
                actor: i,
                x0,
                y0,
                x1,
                y1,
                total,
                id,
            });
        }
        soften_edges(&mut self.radiance, &self.owner, w, h, &self.drawn);
    }

    /// Darkens the ground under actor `i` (a soft contact shadow, not part of the object).
    fn shadow(&mut self, i: usize, pose: Pose) {
        let ppm = self.def.layout.camera.ppm(pose.foot.y);
        let (rx, ry, depth) = match &self.def.actors[i].body {
            Body::Walker(wk) => (0.32 * wk.height * ppm, 0.12 * ppm, 0.75),
            Body::Car(car) => (0.52 * car.length * ppm, 0.32 * ppm, 0.55),
        };
        let code = depth_code(pose.foot.y);
        let shadow = Shadow {
            cx: pose.foot.x,
            cy: pose.foot.y - 0.3 * ry,
            rx,
            ry,
            depth,
        };
        let (radiance, occluder) = (&mut self.radiance, &self.background.occluder);
        shadow.apply(self.width, self.height, |j, f| {
            if occluder[j] == 0 || code >= occluder[j] {
                radiance[j] = (radiance[j] as f32 * f) as u8;
            }
        });
    }
}

/// The optics: a camera never shows a hard one-pixel edge. Pixels on an object's outline
/// are blended half-way with their neighbours across the edge, inside the object's own
/// pixels only, so the mask (and the ground truth) stay exact.
fn soften_edges(radiance: &mut [u8], owner: &[u16], w: usize, h: usize, drawn: &[Drawn]) {
    for d in drawn {
        for y in d.y0..d.y1 {
            for x in d.x0..d.x1 {
                let j = y * w + x;
                let id = owner[j];
                if id != d.id {
                    continue;
                }
                let (mut sum, mut n, mut edge) = (0u32, 0u32, false);
                for (dx, dy) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)] {
                    let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                        continue;
                    }
                    let k = ny as usize * w + nx as usize;
                    if owner[k] != id {
                        edge = true;
                        sum += radiance[k] as u32;
                        n += 1;
                    }
                }
                if edge {
                    let across = sum / n.max(1);
                    radiance[j] = ((2 * radiance[j] as u32 + across) / 3) as u8;
                }
            }
        }
    }
}

/// The ground-truth row of object `id` drawn as `d`: the extent of its visible pixels.
fn truth_row(owner: &[u16], w: usize, d: &Drawn, id: u64, index: usize) -> Option<GtRow> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    let mut visible = 0usize;
    for y in d.y0..d.y1 {
        for x in d.x0..d.x1 {
            if owner[y * w + x] as u64 == id {
                visible += 1;
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    (visible > 0).then(|| GtRow {
        frame: index as u64 + 1,
        id,
        bbox: MotBox {
            left: x0 as f64,
            top: y0 as f64,
            width: (x1 - x0 + 1) as f64,
            height: (y1 - y0 + 1) as f64,
        },
        flag: 1,
        class: CLASS_PERSON,
        visibility: (visible as f64 / d.total.max(1) as f64).min(1.0),
    })
}

/// Where an actor is in each of `frames` frames, with its gait phase accumulated from the
/// distance walked (so feet do not slide) or its wheel turn from the distance driven.
fn poses(
    actor: &ActorDef,
    camera: &background::Camera,
    frames: usize,
    fps: f64,
    seed: u64,
) -> Vec<Option<Pose>> {
    let start = (rng::hash2(seed, actor.id) >> 40) as f32 / (1u64 << 24) as f32;
    let per_metre = match &actor.body {
        Body::Walker(w) => std::f32::consts::TAU / w.cycle,
        Body::Car(_) => 1.0 / 0.31,
    };
    let mut phase = start * std::f32::consts::TAU;
    let mut last: Option<Pt> = None;
    (0..frames)
        .map(|i| {
            let p = actor.path.at((i as f64 / fps) as f32)?;
            if let Some(q) = last {
                let ppm = camera.ppm(0.5 * (p.y + q.y));
                let along = (p.x - q.x) / ppm;
                let depth = camera.ground_depth(p.y) - camera.ground_depth(q.y);
                phase += per_metre * along.hypot(depth);
            }
            last = Some(p);
            Some(Pose { foot: p, phase })
        })
        .collect()
}

/// The scene's light over time, for tools that report it.
pub fn lighting_of(renderer: &Renderer) -> Lighting {
    renderer.def.lighting
}
