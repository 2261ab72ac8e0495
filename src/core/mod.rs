//! The vision core: the method of Lipton, Fujiyoshi & Patil (1998), and vigil's extension
//! of it (three-frame differencing with an adaptive background, after Collins et al. 2000).
//!
//! Pure: frames in; live targets, events and per-frame stats out. No I/O, no threads, no
//! async, no clock reads (stage times come from a [`Stopwatch`] the caller supplies). Every
//! buffer is owned by the [`Core`] and reused, so a steady stream allocates nothing.
//!
//! Stages per frame: differencing (§2) -> motion regions (§2) -> tracking of classified
//! targets (§4), which claims the regions it explains -> temporal consistency of the rest
//! (§3), which promotes potential targets to tracked targets once classified.

pub mod classifier;
pub mod clutter;
pub mod config;
pub mod consistency;
pub mod difference;
pub mod mask;
pub mod morph;
pub mod regions;
mod simd;
pub mod template;
pub mod track;
pub mod train;
pub mod types;

pub use classifier::{ClassModel, ClassifierModel, Feature, Features, ModelError};
pub use config::{CoreConfig, Mode, Rect, Threshold};
pub use mask::{IgnoreMask, MaskError, parse_pgm_mask};
pub use regions::Region;
pub use types::*;

use crate::frame::Frame;
use consistency::{Potential, histogram_peak, keeps_history_entering, mutual_proximity};
use difference::BackgroundStep;
use template::Planes;
use track::{FBox, Track};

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
    #[error("frame {seq} is empty ({width}x{height})")]
    EmptyFrame {
        seq: u64,
        width: usize,
        height: usize,
    },
}

/// Rows sampled for the noise histogram (every 4th: the median needs no more).
const NOISE_ROW_STEP: usize = 4;
/// Rows sampled for the global brightness offset.
const OFFSET_ROW_STEP: usize = 8;
/// The frame size up to which those steps hold. A larger frame samples rows further
/// apart, as many times further as it has pixels (rounded up), so the two histograms take
/// about as many pixels at any size: their medians and the changed share need tens of
/// thousands, not millions, and at 1920x1080 every 4th and 8th row were 8 % of the core.
const SAMPLED_FRAME: usize = 640 * 480;

/// The row step of a global statistic sampled every `base`-th row up to
/// [`SAMPLED_FRAME`].
fn sample_row_step(base: usize, width: usize, height: usize) -> usize {
    base * (width * height).div_ceil(SAMPLED_FRAME).max(1)
}
/// Learning rate of ghost regions (* 4096): half a frame's worth, so a ghost is gone in a
/// few frames.
const GHOST_RATE: i32 = 2048;

/// Per-frame images, all `width * height`, owned and reused.
#[derive(Default)]
struct Buffers {
    width: usize,
    height: usize,
    /// The raw frames: paper mode differences them. Vigil mode reads the current one in
    /// place when its rows are packed (`raw_in_frame`) and copies it here otherwise.
    cur: Vec<u8>,
    prev1: Vec<u8>,
    prev2: Vec<u8>,
    /// The current raw frame is the caller's, not `cur`.
    raw_in_frame: bool,
    /// The same, smoothed (vigil mode differences these).
    scur: Vec<u8>,
    sprev1: Vec<u8>,
    sprev2: Vec<u8>,
    rows: Vec<u16>,
    /// Previous frames available (0, 1 or 2).
    history: usize,
    motion: Vec<u8>,
    /// Pixels moving by three-frame differencing (vigil mode).
    moving: Vec<u8>,
    /// Regions' learning classes for the background (vigil mode), 0 between frames.
    protect: Vec<u8>,
    /// Frames running each pixel has been foreground without moving (vigil mode).
    still: Vec<u8>,
    scratch: Vec<u8>,
    background: Vec<u16>,
    background_ready: bool,
    /// Frames the background has learnt since it was (re)started.
    background_frames: u32,
    /// The background was relearnt (after a light switch), not started.
    relearnt: bool,
    /// Tracked targets' boxes, where the background must not learn: painted into
    /// `protect` while it learns.
    frozen_rects: Vec<(usize, usize, usize, usize)>,
    /// 1 = detect, 0 = ignore.
    mask: Vec<u8>,
    masked: bool,
}

impl Buffers {
    /// Sets the tracked targets' boxes in `protect` to `value`.
    fn fill_frozen(&mut self, value: u8) {
        for &(x0, y0, x1, y1) in &self.frozen_rects {
            for row in self.protect.chunks_exact_mut(self.width).take(y1).skip(y0) {
                row[x0..x1].fill(value);
            }
        }
    }

    /// The current raw frame (`frame`, the one being processed) and its motion image, as
    /// template matching reads them.
    fn planes<'a>(&'a self, frame: &'a Frame) -> Planes<'a> {
        let image = if self.raw_in_frame {
            &frame.data()[..self.width * self.height]
        } else {
            &self.cur[..]
        };
        Planes {
            image,
            motion: &self.motion,
            width: self.width,
            height: self.height,
        }
    }
}

/// Tracks whose templates are allocated before the first frame is processed.
const TRACK_POOL: usize = 32;

/// The vision core's state for one camera.
pub struct Core {
    config: CoreConfig,
    model: ClassifierModel,
    ignore: Option<IgnoreMask>,
    buf: Buffers,
    labeller: regions::Labeller,
    regions: Vec<Region>,
    features: Vec<Features>,
    classes: Vec<TargetClass>,
    /// ID(x) of each region where it may vote in a class histogram.
    votes: Vec<Option<TargetClass>>,
    /// Tracks explaining each region this frame.
    claims: Vec<u8>,
    /// Per region, the classes of the tracks that claim it, a bit per class slot
    /// (`consistency::class_slot`).
    claim_classes: Vec<u8>,
    potentials: Vec<Potential>,
    next_potentials: Vec<Potential>,
    /// Where transient motion regions were dropped lately (vigil mode).
    clutter: clutter::ClutterMap,
    tracks: Vec<Track>,
    /// Reported targets lost inside the image lately, oldest first (rule 51).
    lost: Vec<Lost>,
    next_id: u64,
    sigma: Option<f32>,
    /// This frame's background learning rate (* 4096).
    learn_rate: i32,
    /// This frame's brightness offset of I against B (* 256).
    offset: i32,
    /// Per region, the columns its cast shadow adds on the left and on the right.
    shadows: Vec<(u16, u16)>,
    noise_hist: Box<[u32; 256]>,
    offset_hist: Box<[u32; 512]>,
    matches: Vec<u32>,
    nearest: Vec<u32>,
    spare_targets: Vec<Target>,
    spare_templates: Vec<template::Template>,
    /// Scratch: last frame's boxes of potential targets and tracks, each with whether it
    /// came into view fast then (rule 36).
    last_boxes: Vec<(FBox, bool)>,
    /// Per region: it came into view fast for its height (rule 36).
    fast: Vec<bool>,
    /// Scratch for the template searches of each track.
    searcher: Box<template::Searcher>,
    output: CoreOutput,
}

impl Core {
    pub fn new(config: CoreConfig, model: ClassifierModel) -> Self {
        Core {
            config,
            model,
            ignore: None,
            buf: Buffers::default(),
            labeller: regions::Labeller::default(),
            regions: Vec::new(),
            features: Vec::new(),
            classes: Vec::new(),
            votes: Vec::new(),
            claims: Vec::new(),
            claim_classes: Vec::new(),
            potentials: Vec::new(),
            next_potentials: Vec::new(),
            clutter: clutter::ClutterMap::default(),
            tracks: Vec::new(),
            lost: Vec::new(),
            next_id: 1,
            sigma: None,
            learn_rate: 0,
            offset: 0,
            shadows: Vec::new(),
            noise_hist: Box::new([0; 256]),
            offset_hist: Box::new([0; 512]),
            matches: Vec::new(),
            nearest: Vec::new(),
            spare_targets: Vec::new(),
            spare_templates: Vec::new(),
            last_boxes: Vec::new(),
            fast: Vec::new(),
            searcher: Box::default(),
            output: CoreOutput::default(),
        }
    }

    pub fn config(&self) -> &CoreConfig {
        &self.config
    }

    pub fn model(&self) -> &ClassifierModel {
        &self.model
    }

    /// Live reload (SIGHUP): new parameters and class models; tracks and potential targets
    /// are kept, and so are the previous frames and the background unless the mode or the
    /// smoothing changes. Such a change forgets them, as a camera reconnect does: each mode
    /// keeps only the frames it differences, so the other mode's are stale.
    pub fn reconfigure(&mut self, config: CoreConfig, model: ClassifierModel) {
        let masks_changed = config.regions.ignore != self.config.regions.ignore;
        // Counts kept while stale learning was off (not kept) or at another length are
        // not this setting's.
        if config.background.stale_frames != self.config.background.stale_frames {
            self.buf.still.fill(0);
        }
        if config.mode != self.config.mode
            || config.background.smooth != self.config.background.smooth
        {
            self.reset_previous_frame();
        }
        self.config = config;
        self.model = model;
        if masks_changed {
            self.rebuild_mask();
        }
    }

    /// Sets (or with `None` clears) the PGM ignore mask; the config's rectangles apply too.
    pub fn set_ignore_mask(&mut self, mask: Option<IgnoreMask>) {
        self.ignore = mask;
        self.rebuild_mask();
    }

    fn rebuild_mask(&mut self) {
        let (w, h) = (self.buf.width, self.buf.height);
        if w > 0 {
            self.buf.masked = mask::build_mask(
                &mut self.buf.mask,
                w,
                h,
                self.ignore.as_ref(),
                &self.config.regions.ignore,
            );
        }
    }

    /// Forgets the previous frame (after a camera reconnect) so the next frame makes no
    /// motion against a stale one. Tracks are kept; the background is relearnt.
    pub fn reset_previous_frame(&mut self) {
        self.buf.history = 0;
        self.buf.background_ready = false;
    }

    /// The motion image of the last frame (0 or 1 per pixel, packed), after clean-up.
    pub fn motion_image(&self) -> &[u8] {
        &self.buf.motion
    }

    /// The motion regions of the last frame, with their features and ID(x).
    pub fn regions(&self) -> impl Iterator<Item = (&Region, &Features, TargetClass)> {
        self.regions
            .iter()
            .zip(&self.features)
            .zip(&self.classes)
            .map(|((r, f), c)| (r, f, *c))
    }

    /// Processes one frame.
    pub fn process(
        &mut self,
        frame: &Frame,
        clock: &dyn Stopwatch,
    ) -> Result<&CoreOutput, CoreError> {
        let t0 = clock.now_ns();
        self.check_size(frame)?;
        self.recycle_output();
        self.load_frame(frame);
        let seq = frame.seq();
        if self.is_repeat() {
            self.repeat(seq);
            let total = clock.now_ns().saturating_sub(t0);
            self.output.stats.times = StageTimes {
                total_ns: total,
                ..StageTimes::default()
            };
            return Ok(&self.output);
        }
        self.output.stats = FrameStats {
            seq,
            ..FrameStats::default()
        };

        let ran = self.difference(seq);
        let t1 = clock.now_ns();
        self.find_regions(ran);
        let t2 = clock.now_ns();
        if ran {
            // The clutter map ages a frame before tracks are confirmed against it, so a
            // tentative track and a newly promoted one see the same warm-up.
            if self.config.mode == Mode::Vigil {
                self.clutter.decay(self.config.classify.clutter_keep());
            }
            self.track(seq, frame);
        }
        let t3 = clock.now_ns();
        if ran {
            self.consistency(seq, frame);
        }
        let t4 = clock.now_ns();
        self.collect_frozen_rects();
        self.rotate();
        self.fill_output();
        let s = &mut self.output.stats;
        s.regions = self.regions.len() as u32;
        s.potential_targets = self.potentials.len() as u32;
        s.times = StageTimes {
            difference_ns: t1.saturating_sub(t0),
            regions_ns: t2.saturating_sub(t1),
            track_ns: t3.saturating_sub(t2),
            classify_ns: t4.saturating_sub(t3),
            total_ns: clock.now_ns().saturating_sub(t0),
        };
        Ok(&self.output)
    }

    /// True when the frame just loaded is the previous one again, byte for byte, as the
    /// mode differences it (vigil mode: smoothed). Drivers and encoders repeat a frame when
    /// the sensor is late (long exposure in low light, a frame-rate conversion); a repeat
    /// shows nothing moving, so differencing it would make every target look stopped and
    /// every potential target a ghost to be learnt. A frame whose smoothing is the last
    /// one's shows vigil's detector nothing new either. The comparison stops at the first
    /// differing byte, in the first row of any frame with sensor noise.
    fn is_repeat(&self) -> bool {
        let b = &self.buf;
        let same = match self.config.mode {
            Mode::Paper => b.cur == b.prev1,
            Mode::Vigil => b.scur == b.sprev1,
        };
        b.history > 0 && same
    }

    /// A repeated frame is no new frame: no stage runs and nothing is learnt or aged; the
    /// output is the last frame's targets and stats again, under the new sequence number,
    /// flagged `repeated`, with no events.
    fn repeat(&mut self, seq: u64) {
        self.output.stats.seq = seq;
        self.output.stats.repeated = true;
        self.fill_output();
    }

    fn check_size(&mut self, frame: &Frame) -> Result<(), CoreError> {
        let (w, h) = (frame.width(), frame.height());
        if w == 0 || h == 0 || frame.data().len() < w * h.min(1) {
            return Err(CoreError::EmptyFrame {
                seq: frame.seq(),
                width: w,
                height: h,
            });
        }
        if self.buf.width == 0 {
            self.allocate(w, h);
        } else if (w, h) != (self.buf.width, self.buf.height) {
            return Err(CoreError::SizeChanged {
                seq: frame.seq(),
                width: w,
                height: h,
                expected_width: self.buf.width,
                expected_height: self.buf.height,
            });
        }
        Ok(())
    }

    fn allocate(&mut self, w: usize, h: usize) {
        let n = w * h;
        self.clutter = clutter::ClutterMap::new(w, h);
        let b = &mut self.buf;
        b.width = w;
        b.height = h;
        for v in [
            &mut b.cur,
            &mut b.prev1,
            &mut b.prev2,
            &mut b.scur,
            &mut b.sprev1,
            &mut b.sprev2,
            &mut b.motion,
            &mut b.moving,
            &mut b.protect,
            &mut b.still,
            &mut b.scratch,
        ] {
            v.clear();
            v.resize(n, 0);
        }
        b.background.clear();
        b.background.resize(n, 0);
        self.rebuild_mask();
        // Tracks come and go (paper mode makes many short ones): their templates are
        // taken from a pool made here, so a new track does not allocate while no more than
        // `TRACK_POOL` live at once.
        let side = self.config.tracking.template_max_side;
        self.tracks.reserve(TRACK_POOL);
        self.spare_templates.reserve(TRACK_POOL);
        while self.tracks.len() + self.spare_templates.len() < TRACK_POOL {
            self.spare_templates
                .push(template::Template::with_capacity(side));
        }
    }

    /// Takes the frame in: paper mode copies it (it keeps raw frames to difference), vigil
    /// mode smooths it (into the frames it differences) and reads it in place for
    /// tracking when its rows are packed. At 1920x1080 a copy is a tenth of the core's
    /// time: the frame does not fit in the cache, so it is memory traffic, not work.
    fn load_frame(&mut self, frame: &Frame) {
        let vigil = self.config.mode == Mode::Vigil;
        let b = &mut self.buf;
        let (w, n) = (b.width, b.width * b.height);
        b.raw_in_frame = vigil && frame.stride() == w;
        if !b.raw_in_frame {
            for (y, dst) in b.cur.chunks_exact_mut(w).enumerate() {
                dst.copy_from_slice(frame.row(y));
            }
        }
        if !vigil {
            return;
        }
        let raw = if b.raw_in_frame {
            &frame.data()[..n]
        } else {
            &b.cur[..]
        };
        if self.config.background.smooth {
            difference::box_smooth(raw, &mut b.scur, w, &mut b.rows);
        } else {
            b.scur.copy_from_slice(raw);
        }
    }

    /// Moves the target snapshots of the last output back to the spare pool.
    fn recycle_output(&mut self) {
        let out = &mut self.output;
        self.spare_targets.append(&mut out.targets);
        for e in out.events.drain(..) {
            if let Some(t) = e.target {
                self.spare_targets.push(t);
            }
        }
    }

    /// Stage 1: the motion image. Returns false when the frame makes no motion regions (no
    /// previous frame, or the global change guard fired).
    fn difference(&mut self, seq: u64) -> bool {
        let cfg = &self.config.difference;
        let vigil = self.config.mode == Mode::Vigil;
        let b = &mut self.buf;
        // vigil differences smoothed frames, the paper raw ones.
        let (dc, dp1, dp2) = if vigil {
            (&b.scur, &b.sprev1, &b.sprev2)
        } else {
            (&b.cur, &b.prev1, &b.prev2)
        };
        if !b.background_ready {
            difference::init_background(dc, &mut b.background);
            b.still.fill(0);
            b.background_ready = true;
            b.background_frames = 1;
            b.relearnt = false;
        }
        if b.history == 0 {
            b.motion.fill(0);
            return false;
        }
        let step = sample_row_step(NOISE_ROW_STEP, b.width, b.height);
        difference::diff_histogram(dc, dp1, b.width, step, &mut self.noise_hist);
        let estimate = difference::sigma_from_histogram(&self.noise_hist);
        let t = match cfg.threshold {
            Threshold::Fixed(t) => t,
            Threshold::Auto(_) => {
                let sigma = self.sigma.unwrap_or(estimate);
                (cfg.k * sigma).max(cfg.threshold_floor)
            }
        };
        let changed = difference::share_at_or_above(&self.noise_hist, t);
        let stats = &mut self.output.stats;
        stats.threshold = t;
        if changed > cfg.global_change_share {
            stats.global_change = true;
            stats.noise_sigma = self.sigma.unwrap_or(estimate);
            self.output.events.push(Event {
                kind: EventKind::LightingChange {
                    changed_share: changed,
                },
                frame_seq: seq,
                target: None,
            });
            difference::reset_background(dc, &mut b.background);
            b.still.fill(0);
            b.background_frames = 1;
            b.relearnt = true;
            b.motion.fill(0);
            return false;
        }
        let s = cfg.sigma_smoothing;
        let sigma = self
            .sigma
            .map_or(estimate, |old| old + s * (estimate - old));
        self.sigma = Some(sigma);
        stats.noise_sigma = sigma;
        let level = difference::threshold_level(t);
        match self.config.mode {
            Mode::Paper => difference::two_frame(dc, dp1, level, &mut b.motion),
            Mode::Vigil => {
                let bc = &self.config.background;
                // The difference image's sigma is the sensor's times sqrt(2); I - B has the
                // sensor's (the background is an average).
                let tb = (bc.k * sigma / std::f32::consts::SQRT_2).max(bc.threshold_floor);
                let offset = if bc.compensate_offset {
                    difference::background_offset(
                        dc,
                        &b.background,
                        b.width,
                        sample_row_step(OFFSET_ROW_STEP, b.width, b.height),
                        &mut self.offset_hist,
                    )
                } else {
                    0.0
                };
                let prev2 = if b.history >= 2 { dp2 } else { dp1 };
                // A fresh background is the running mean of the frames so far, so targets
                // present in the first frame leave ghosts for a few frames, not for 1/rate.
                b.background_frames = b.background_frames.saturating_add(1);
                let rate = bc.learning_rate.max(1.0 / b.background_frames as f32);
                let step = BackgroundStep {
                    level,
                    fg_level: (tb * difference::BG_ONE as f32) as i32,
                    offset: (offset * difference::BG_ONE as f32) as i32,
                    rate: (rate * 4096.0).round().max(1.0) as i32,
                };
                self.learn_rate = step.rate;
                self.offset = step.offset;
                difference::three_frame_foreground(
                    dc,
                    dp1,
                    prev2,
                    &b.background,
                    &mut b.motion,
                    &mut b.moving,
                    step,
                );
            }
        }
        if b.masked {
            for (m, &k) in b.motion.iter_mut().zip(&b.mask) {
                *m &= k;
            }
        }
        true
    }

    /// Stage 2: clean-up, connected components, features and ID(x) per region.
    fn find_regions(&mut self, ran: bool) {
        self.regions.clear();
        self.features.clear();
        self.classes.clear();
        self.votes.clear();
        self.shadows.clear();
        let b = &mut self.buf;
        if !ran {
            return;
        }
        let rc = &self.config.regions;
        self.output.stats.motion_pixels = morph::clean_up(
            &mut b.motion,
            &mut b.scratch,
            b.width,
            rc.open_iterations,
            rc.close_iterations,
        );
        let vigil = self.config.mode == Mode::Vigil;
        let support = vigil.then_some(&b.moving[..]);
        self.labeller
            .label(&b.motion, b.width, rc.min_area, support, &mut self.regions);
        if vigil {
            // The background learns from the regions as labelled; the splits change
            // what the core sees, and only the static sides cut change what it learns.
            self.protect_regions();
            self.split_groups();
            self.split_static_sides();
            self.learn_background();
            let rc = &self.config.regions;
            let (gap, rows) = (rc.join_gap, rc.join_max_rows);
            if gap > 0.0 {
                // Rule 33: a walker behind a car stands on it in the image.
                let aspect = self.config.classify.entry_vehicle_aspect;
                let tracks = &self.tracks;
                let walkers = || {
                    let walker = |t: &&Track| t.reported && t.class == TargetClass::Human;
                    tracks.iter().filter(walker).map(|t| &t.bbox)
                };
                let apart = |upper: &Region, lower: &Region| {
                    (rc.join_spares_walkers && walker_over_vehicle(upper, lower, walkers(), aspect))
                        || (rc.join_spares_vehicles && vehicle_over_walker(upper, lower, aspect))
                };
                join_stacked(&mut self.regions, gap, rows, apart);
            }
        }
        let b = &self.buf;
        let frame_pixels = b.width * b.height;
        let (w, h) = (b.width as u32, b.height as u32);
        let cc = &self.config.classify;
        let rules = VoteRules {
            vehicle_aspect: cc.entry_vehicle_aspect,
            vehicle_rows: (cc.entry_vehicle_min_height * h as f32).ceil() as u32,
            person_aspect: cc.entry_person_aspect,
            wide_aspect: cc.wide_vehicle_aspect,
            wide_min_area: 100.0 * cc.wide_vehicle_min_area,
        };
        for r in &self.regions {
            let f = Features::of_region(r, frame_pixels);
            let class = self.model.classify(&f);
            self.features.push(f);
            self.classes.push(class);
            let vote = if vigil {
                border_vote(r, &f, class, (w, h), &rules)
            } else {
                Some(class)
            };
            self.votes.push(vote);
        }
        self.fast.clear();
        self.fast.resize(self.regions.len(), false);
        if vigil && cc.entry_vehicle_growth > 0.0 {
            self.vote_fast_entries();
        }
        if vigil && self.config.background.shadow_ratio < 1.0 {
            self.find_shadows();
        } else {
            self.shadows.resize(self.regions.len(), (0, 0));
        }
        self.claims.clear();
        self.claims.resize(self.regions.len(), 0);
        self.claim_classes.clear();
        self.claim_classes.resize(self.regions.len(), 0);
    }

    /// Rule 36: a region coming into view at a side votes vehicle, whatever its shape, when
    /// its inner edge moved inward by `classify.entry_vehicle_growth` x its height or more
    /// since the last frame, and so did its last place's (vigil mode). Its last place is
    /// the box of the potential target or track cut by the same side over the same rows:
    /// no walker keeps entering as fast for its height as a car does, and a car half in
    /// view stands like a person (rule 5).
    fn vote_fast_entries(&mut self) {
        let cc = &self.config.classify;
        let growth = cc.entry_vehicle_growth;
        let size = (self.buf.width as u32, self.buf.height as u32);
        let rows = (cc.entry_growth_min_height * size.1 as f32).ceil() as u32;
        let potentials = self.potentials.iter();
        let tracks = self.tracks.iter().filter(|t| !t.lost);
        self.last_boxes.clear();
        self.last_boxes.extend(
            potentials
                .map(|p| (FBox::of_region(&p.region), p.entering_fast))
                .chain(tracks.map(|t| (t.bbox, t.entering_fast))),
        );
        let all = || self.last_boxes.iter().map(|(b, _)| b);
        // A walker's stride can move its box's inner edge that far in one frame; a car
        // keeps coming: the vote needs a box that came in fast on the last frame too.
        let fast_then = || self.last_boxes.iter().filter(|(_, f)| *f).map(|(b, _)| b);
        let votes = self.votes.iter_mut().zip(self.fast.iter_mut());
        for (r, (vote, fast)) in self.regions.iter().zip(votes) {
            *fast = enters_fast(r, all(), size, growth, rows);
            if vote.is_none() && *fast && enters_fast(r, fast_then(), size, growth, rows) {
                *vote = Some(TargetClass::Vehicle);
            }
        }
    }

    /// Cuts the static foreground from the sides of moving regions (vigil mode;
    /// `regions.static_min_width`, off by default): ghosts joined to a moving target.
    fn split_static_sides(&mut self) {
        let rc = &self.config.regions;
        let b = &self.buf;
        // While the background is still the running mean of its first frames, a target in
        // view then is smeared into it and the appearance test is not to be trusted.
        let warmup = if b.relearnt {
            rc.static_warmup_relearn
        } else {
            rc.static_warmup
        };
        if rc.static_min_width == 0 || b.background_frames < warmup {
            return;
        }
        let (rule, min_area) = (rc.static_split(), rc.min_area);
        self.labeller
            .split_static_sides(&mut self.regions, &b.moving, &rule, min_area, &b.scur);
    }

    /// Splits regions that hold several people side by side (vigil mode;
    /// `regions.split_dip`), then those that hold people one behind the other
    /// (`regions.head_prominence`): before static sides are cut (a walker beside its own
    /// ghost is split at the dip between them) and before stacked regions are joined
    /// (pieces share no columns, so they are never joined back; a piece may be joined to
    /// its own legs).
    fn split_groups(&mut self) {
        let rc = &self.config.regions;
        let b = &self.buf;
        let frame_pixels = b.width * b.height;
        let model = &self.model;
        let people = |r: &Region, pieces: &[Region], slab: SlabRule| {
            splits_into_people(model, frame_pixels, r, pieces, slab)
        };
        if rc.split_dip > 0.0 {
            let rule = rc.dip_split();
            self.labeller
                .split_at_dips(&mut self.regions, Some(&b.moving), &rule, |r, p| {
                    people(r, p, SlabRule::NONE)
                });
        }
        // While the background is young, a walker in view when it was started or relearnt
        // stands beside its own ghost, and the ghost has a head too.
        if rc.head_prominence > 0.0 && b.background_frames >= rc.static_warmup {
            let rule = rc.head_split();
            // People one behind the other walk together: every piece moves. A region a
            // vehicle's track stands on is that vehicle, whatever its shape says (a car
            // leaving at a side, cut by the border, is as tall as wide, its cabin a head).
            let tracks = &self.tracks;
            let vehicle = |r: &Region| {
                let on = |t: &Track| t.class == TargetClass::Vehicle && t.contains(r.cx, r.cy, 0.0);
                tracks.iter().any(on)
            };
            let slab = SlabRule {
                aspect: rc.head_slab_aspect,
                min_height: rc.head_slab_min_height,
            };
            let walking = |r: &Region, pieces: &[Region]| {
                !vehicle(r) && pieces.iter().all(Region::is_moving) && people(r, pieces, slab)
            };
            self.labeller
                .split_at_heads(&mut self.regions, Some(&b.moving), &rule, walking);
        }
    }

    /// The columns each region's cast shadow adds to its box (vigil mode;
    /// `background.shadow_ratio`). Only the reported box leaves them out: tracking,
    /// gating and classification see the whole region.
    fn find_shadows(&mut self) {
        let b = &self.buf;
        let shadow = ShadowTest {
            ratio: (self.config.background.shadow_ratio * 256.0) as i32,
            offset: self.offset,
        };
        for r in &self.regions {
            let trim = body_box(r, &b.scur, &b.background, &b.motion, b.width, shadow)
                .map_or((0, 0), |(x0, _, x1, _)| {
                    ((x0 - r.x0) as u16, (r.x1 - x1) as u16)
                });
            self.shadows.push(trim);
        }
    }

    /// Marks what the background must not learn this frame, from the regions as labelled
    /// (vigil mode): regions with motion in them, and ghosts (no motion) to learn at once.
    fn protect_regions(&mut self) {
        let b = &mut self.buf;
        let regions = &self.regions;
        self.labeller.paint(&mut b.protect, b.width, |i| {
            if regions[i].is_moving() {
                difference::PROTECT
            } else {
                difference::GHOST
            }
        });
    }

    /// The background learns this frame (vigil mode; Collins et al. 2000): not where
    /// pixels move, not in regions with motion in them (the whole target, not just its
    /// moving edges), not in tracked targets' boxes; ghost regions (foreground without
    /// motion, no track on them) and foreground pixels still for `stale_frames` at once.
    fn learn_background(&mut self) {
        let b = &mut self.buf;
        // The static side of a moving region is a ghost, or a stopped target a track
        // holds (frozen, so not learnt).
        self.labeller
            .paint_static_sides(&mut b.protect, b.width, difference::GHOST);
        // Rule 30: what has stood still in the foreground for long is a ghost too.
        let frames = self.config.background.stale_frames.min(255) as u8;
        if frames > 0 {
            difference::mark_stale(&b.motion, &b.moving, &mut b.still, &mut b.protect, frames);
        }
        b.fill_frozen(difference::PROTECT);
        difference::learn_background(
            &b.scur,
            &b.moving,
            &b.protect,
            &mut b.background,
            self.learn_rate,
            GHOST_RATE,
        );
        self.labeller.unpaint(&mut b.protect, b.width);
        b.fill_frozen(difference::LEARN);
    }

    /// Stage 3: motion-guided template tracking of classified targets (§4).
    fn track(&mut self, seq: u64, frame: &Frame) {
        let vigil = self.config.mode == Mode::Vigil;
        let tc = self.config.tracking.clone();
        // Match every track first, then update: a region two tracks both explain (an
        // occlusion) is known to be shared before either uses it for its box.
        let size = (self.buf.width, self.buf.height);
        let mut i = 0;
        while i < self.tracks.len() {
            let t = &self.tracks[i];
            let planes = self.buf.planes(frame);
            let mut m = track::best_match(t, planes, &self.regions, &tc, vigil, &mut self.searcher);
            let at = t.template_box(&m);
            // Rule 27: a target leaving through a border has left; the match that would
            // turn it back there is on whatever else moves at the border. A lost track is
            // not applied below and claims no region.
            let exit = vigil && m.score >= tc.ncc_min;
            let moved = (m.left - t.tpl_left, m.top - t.tpl_top);
            let (v, came) = (t.velocity, t.came());
            if exit && track::turns_back_at_border(&t.bbox, v, came, moved, size, tc.exit_turn) {
                self.tracks[i].lost = true;
                i += 1;
                continue;
            }
            // Rule 47: the part still in view of a target leaving through a border is
            // its region, whatever it votes or the template scores; when no such part is
            // left, the target has gone.
            let mut exiting = None;
            if vigil && tc.exit_regions {
                let (regions, tracks) = (&self.regions, &self.tracks);
                let side = track::exit_side(t, size);
                let part = side.and_then(|side| track::part_in_view(&t.bbox, side, regions, size));
                // Not a part centred in another track's box (a walker at the border the
                // car leaves by): the track goes on as before, still leaving.
                let free = part.filter(|&r| !centred_in_another(tracks, i, &regions[r]));
                match (free, part) {
                    (Some(r), _) if m.score >= tc.ncc_min => m.region = Some(r),
                    (Some(r), _) => m = track::lone_match(t, r, &regions[r], tc.ncc_min),
                    (None, None) if t.exiting.is_some() => {
                        self.tracks[i].lost = true;
                        i += 1;
                        continue;
                    }
                    _ => {}
                }
                m.exit = free.is_some();
                exiting = side.filter(|_| part.is_some());
            }
            if let (true, Some(r)) = (vigil && tc.part_growth > 0.0, m.region) {
                let reg = &self.regions[r];
                let vote = self.votes[r];
                let theirs = |(k, o): (usize, &Track)| k != i && reg.holds_point(o.bbox.centre());
                m.regrow = track::grows_to_whole(&at, &t.bbox, t.class, reg, vote, tc.part_growth)
                    && !self.tracks.iter().enumerate().any(theirs);
            }
            if vigil && tc.regrow_max > 0.0 && m.region.is_none() && m.score >= tc.ncc_min {
                let (regions, votes) = (&self.regions, &self.votes);
                m.region = track::regrowth_region(
                    &at,
                    t.class,
                    t.peak_area,
                    regions,
                    votes,
                    tc.regrow_max,
                );
                m.regrow = m.region.is_some();
            }
            // Rule 37: a car's track made while the car came into view grows to the car,
            // unless the region holds another track's centre (two cars passing).
            let car = self.tracks[i].class == TargetClass::Vehicle;
            let growth = tc.part_growth;
            if vigil && car && growth > 0.0 && m.region.is_none() && m.score >= tc.ncc_min {
                let (regions, votes) = (&self.regions, &self.votes);
                let theirs = |r: usize| centred_in_another(&self.tracks, i, &regions[r]);
                let bbox = &self.tracks[i].bbox;
                let width = self.buf.width;
                m.region = track::vehicle_whole(&at, bbox, regions, votes, growth, width)
                    .filter(|&r| !theirs(r));
                m.regrow = m.region.is_some();
            }
            // Rule 54: a target coming into view at a side is its part in view.
            if vigil && tc.entry_regions && m.region.is_none() && m.score >= tc.ncc_min {
                let (regions, width) = (&self.regions, self.buf.width);
                let theirs = |r: usize| centred_in_another(&self.tracks, i, &regions[r]);
                m.region = track::entry_region(&self.tracks[i], &at, regions, width)
                    .filter(|&r| !theirs(r));
                m.regrow = m.region.is_some();
            }
            if vigil && m.region.is_none() && m.score >= tc.ncc_min {
                m.region = self.tracks[i].shrink_region(&at, &self.regions, &self.votes, &tc);
                if m.region.is_none() {
                    m.region = self.tracks[i].shed_region(&at, &self.regions, &self.votes, &tc);
                    m.shed = m.region.is_some();
                } else {
                    self.tracks[i].shed_frames = 0; // rule 46 counts frames running
                }
            } else {
                self.tracks[i].inner_frames = 0;
                self.tracks[i].shed_frames = 0;
            }
            if vigil && tc.slide_min_iou > 0.0 && m.region.is_none() && m.score >= tc.ncc_min {
                let (class, regions, votes) = (self.tracks[i].class, &self.regions, &self.votes);
                // Not a region centred in another track's box: after two walkers cross,
                // each template may overlap the other's region.
                let theirs = |r: usize| centred_in_another(&self.tracks, i, &regions[r]);
                m.region = track::slid_region(&at, class, regions, votes, tc.slide_min_iou)
                    .filter(|&r| !theirs(r));
            }
            // Rule 43: a template that matched nowhere well follows its lone region.
            if vigil && tc.lone_region_iou > 0.0 && m.score < tc.ncc_min {
                let t = &self.tracks[i];
                let lone = track::lone_region(t, &self.regions, &self.votes, tc.lone_region_iou)
                    .filter(|&r| !centred_in_another(&self.tracks, i, &self.regions[r]));
                if let Some(r) = lone {
                    m = track::lone_match(t, r, &self.regions[r], tc.ncc_min);
                }
            }
            // A track that matched where it was (R_n(0)) is still inside the region there,
            // even when that region is another target's: two walkers crossing make one
            // region, and the one that matched it must not take the pair's box as its own.
            let under = m.region.or_else(|| {
                (vigil && tc.coasting_claims)
                    .then(|| track::region_at(at.centre(), &self.regions))
                    .flatten()
            });
            if let Some(r) = under {
                self.claims[r] = self.claims[r].saturating_add(1);
                self.claim_classes[r] |= 1 << consistency::class_slot(self.tracks[i].class);
            }
            self.tracks[i].exiting = exiting;
            self.tracks[i].pending = m;
            i += 1;
        }
        let (w, h) = (self.buf.width, self.buf.height);
        for i in 0..self.tracks.len() {
            if self.tracks[i].lost {
                continue; // left the image (rule 27)
            }
            let m = self.tracks[i].pending;
            let shared = m.region.is_some_and(|r| self.claims[r] > 1);
            let planes = self.buf.planes(frame);
            // The matched region, when this track alone claims it: only then are its vote,
            // its entry speed and its shadow the track's.
            let own = m.region.filter(|_| !shared);
            let class_of = own.and_then(|r| self.votes[r]);
            let region = m.region.map(|r| self.regions[r]);
            // Rule 40: a region that tracks of two classes claim (a car passing a walker)
            // is not one target's look; neither template learns it.
            let mixed = m
                .region
                .is_some_and(|r| self.claim_classes[r].count_ones() > 1);
            let claim = track::Claim {
                shared,
                hold_template: vigil && tc.hold_mixed_template && mixed,
            };
            let ev = self.tracks[i].apply(planes, m, region, claim, class_of, &tc, vigil);
            self.tracks[i].entering_fast = own.is_some_and(|r| self.fast[r]);
            if let Some(r) = own {
                self.tracks[i].shadow = self.shadows[r];
            }
            self.confirm(i, seq);
            let t = &self.tracks[i];
            if t.reported {
                for kind in ev.into_iter().flatten() {
                    let e = target_event(&mut self.spare_targets, kind, seq, t);
                    self.output.events.push(e);
                }
            }
        }
        // Regions whose centre lies inside a track's box belong to it (a target split in
        // two by the differencing must not start a second potential target).
        for (r, c) in self.regions.iter().zip(self.claims.iter_mut()) {
            if *c == 0 && self.tracks.iter().any(|t| t.contains(r.cx, r.cy, 2.0)) {
                *c = 1;
            }
        }
        if vigil {
            track::drop_duplicates(&mut self.tracks);
            track::drop_twins(&mut self.tracks, &self.regions, &tc);
        }
        for t in &mut self.tracks {
            if !t.lost && t.leaves(w, h) {
                t.lost = true;
            }
        }
        let relink = self.relinks();
        for t in &self.tracks {
            if t.lost && t.reported {
                let e = target_event(&mut self.spare_targets, EventKind::TargetLost, seq, t);
                // Rule 51: lost inside the image, it may come back; left it, it is gone.
                if relink && !t.bbox.near_border(w as f32, h as f32, BORDER_PX) {
                    self.lost.push(Lost::new(t, seq, e));
                } else {
                    self.output.events.push(e);
                }
            }
        }
        if self.lost.len() > MAX_LOST {
            let over = self.lost.len() - MAX_LOST;
            let events = self.lost.drain(..over).map(|l| l.event);
            self.output.events.extend(events);
        }
        // Lost tracks give their template buffers back for the next new track.
        let mut k = 0;
        while k < self.tracks.len() {
            if self.tracks[k].lost {
                let t = self.tracks.remove(k);
                self.spare_templates.push(t.template);
            } else {
                k += 1;
            }
        }
    }

    /// Stage 4: temporal consistency of the regions no track explains (§3.1), and
    /// classification of potential targets that persisted for t_class (§3.3).
    fn consistency(&mut self, seq: u64, frame: &Frame) {
        self.expire_lost(seq);
        let cc = &self.config.classify;
        let w = self.buf.width as f32;
        let gate_px = cc.gate * w;
        let free = |j: usize, claims: &[u8]| claims[j] == 0;
        let regions = &self.regions;
        let claims = &self.claims;
        mutual_proximity(
            |i| (self.potentials[i].region.cx, self.potentials[i].region.cy),
            self.potentials.len(),
            |j| (regions[j].cx, regions[j].cy),
            |j| {
                if !free(j, claims) {
                    return 0.0;
                }
                let r = &regions[j];
                let diag = ((r.width() as f32).powi(2) + (r.height() as f32).powi(2)).sqrt();
                gate_px.max(0.5 * diag)
            },
            regions.len(),
            &mut self.matches,
            &mut self.nearest,
        );
        let vigil = self.config.mode == Mode::Vigil;
        let min_travel = if vigil { cc.min_travel * w } else { 0.0 };
        let (travel_size, travel_floor) = (cc.min_travel_size, cc.min_travel_floor * w);
        let t_class = cc.t_class;
        let min_straightness = cc.min_straightness;
        let edge_travel = vigil && cc.entry_edge_travel;
        let (wu, hu) = (self.buf.width as u32, self.buf.height as u32);
        let max_area_change = if vigil { cc.max_area_change } else { 0.0 };
        let max_jump = if vigil { cc.max_jump } else { 0.0 };
        let entering_keeps = vigil && cc.entering_keeps_history;
        self.next_potentials.clear();
        // Matched potential targets persist; unmatched ones were transient and are dropped.
        for (i, p) in self.potentials.drain(..).enumerate() {
            let j = self.matches[i];
            if j != u32::MAX {
                let j = j as usize;
                let mut p = p;
                let (r, vote) = (self.regions[j], self.votes[j]);
                let entering = entering_keeps && keeps_history_entering(&p, &r, vote, wu, hu);
                p.extend(
                    r,
                    self.features[j],
                    vote,
                    if entering { 0.0 } else { max_area_change },
                    max_jump,
                    seq,
                );
                p.shadow = self.shadows[j];
                p.entering_fast = self.fast[j];
                self.claims[j] = 1;
                self.next_potentials.push(p);
            } else if vigil {
                // A fragment of a tracked target that vanishes is not clutter; one beside
                // a tentative track is (the track may be foliage itself).
                if !of_reported_track(&p.region, &self.tracks) {
                    self.clutter.add(&p.region);
                }
            }
        }
        // Unmatched free regions are new potential targets.
        for j in 0..self.regions.len() {
            if self.claims[j] == 0 {
                let mut p = Potential::new(self.regions[j], self.features[j], self.votes[j], seq);
                p.shadow = self.shadows[j];
                p.entering_fast = self.fast[j];
                self.next_potentials.push(p);
            }
        }
        std::mem::swap(&mut self.potentials, &mut self.next_potentials);
        if vigil && cc.clutter_persistent_frames > 0 {
            let (potentials, tracks) = (&self.potentials, &self.tracks);
            let frames = cc.clutter_persistent_frames;
            learn_persistent_clutter(
                &mut self.clutter,
                potentials,
                tracks,
                frames,
                min_straightness,
            );
        }
        let relink = self.relinks();
        let relink_t_class = self.config.tracking.relink_t_class;
        let entry_t_class = if vigil { cc.entry_vehicle_t_class } else { 0 };
        let warm = self.clutter.frames() >= cc.clutter_warmup;
        // Potential targets that have persisted for t_class are classified by their
        // histogram's peak; `other` (clutter) stays a potential target, never reported.
        let mut k = 0;
        while k < self.potentials.len() {
            let p = &self.potentials[k];
            let (class, share) = histogram_peak(&p.hist);
            let votes: u32 = p.hist.iter().sum();
            // Rule 52: a potential target that would take a lost target's id back (rule
            // 51) is that target seen again: it is classified sooner and need not travel.
            let lost = if relink && class != TargetClass::Other {
                self.relink_index(p, class, seq)
            } else {
                None
            };
            let back = relink_t_class > 0 && lost.is_some();
            // Rule 55: a car coming into view fast is classified on its second such frame,
            // at one side (on tud-campus a region across the whole width, the scene
            // changing at once, "entered" at both and was reported a vehicle).
            let entering_car = entry_t_class > 0
                && p.entering_fast
                && class == TargetClass::Vehicle
                && p.age >= entry_t_class
                && p.region.cut_by_one_side(wu)
                && (warm || p.came_in_past_first_width(wu, hu));
            let ready = (p.age >= t_class && votes >= t_class.div_ceil(2))
                || (back && p.age >= relink_t_class)
                || entering_car;
            // A ghost split off a target (or a stopped object nobody tracks) persists but
            // does not move: in vigil mode the region must be moving when promoted, and
            // must have moved on most of its frames.
            let moving = !vigil || (p.region.is_moving() && p.mostly_moving());
            // Foliage sways: it travels, but back and forth.
            let straight = !vigil || p.straightness() >= min_straightness;
            let moving = moving && straight;
            // Rule 32: a target coming into view travels by its inner edge.
            let entry = if edge_travel {
                p.entry_travel(wu, hu)
            } else {
                0.0
            };
            let travel = p.travel.max(entry);
            // Rule 34: a small target travels by its size.
            let needed = p.travel_needed(min_travel, travel_size, travel_floor);
            if ready && moving && class != TargetClass::Other && (travel >= needed || back) {
                let p = self.potentials.swap_remove(k);
                let back = lost.map(|i| self.lost.remove(i));
                self.promote(p, class, share, back, seq, frame);
            } else {
                k += 1;
            }
        }
    }

    /// Rule 51: targets lost more than `tracking.relink_frames` ago that no new target
    /// took back are lost for good; their `target.lost` goes out now.
    fn expire_lost(&mut self, seq: u64) {
        let frames = u64::from(self.config.tracking.relink_frames);
        let mut k = 0;
        while k < self.lost.len() {
            let l = &self.lost[k];
            // A source that starts again (a clip looped, a camera reopened) may number its
            // frames anew: a target lost on a later number than this frame's is gone too.
            if l.seq > seq || seq - l.seq > frames {
                let l = self.lost.remove(k);
                self.output.events.push(l.event);
            } else {
                k += 1;
            }
        }
    }

    /// True when lost targets are held for rule 51 (vigil mode, `relink_frames` > 0).
    fn relinks(&self) -> bool {
        self.config.mode == Mode::Vigil && self.config.tracking.relink_frames > 0
    }

    /// Rule 51: the lost target a potential target of `class` continues, if any, as an
    /// index into the lost targets: of those lost lately of that class, whose box is
    /// between a third and three times its box's area, the one whose last velocity puts it
    /// nearest, within the gate.
    fn relink_index(&self, p: &Potential, class: TargetClass, seq: u64) -> Option<usize> {
        let tc = &self.config.tracking;
        let b = FBox::of_region(&p.region);
        let at = b.centre();
        let mut best: Option<(usize, f32)> = None;
        for (k, l) in self.lost.iter().enumerate() {
            let ratio = b.area() / l.bbox.area().max(1.0);
            if l.class != class || !(1.0 / 3.0..=3.0).contains(&ratio) {
                continue;
            }
            let dt = seq.saturating_sub(l.seq) as f32;
            let (cx, cy) = l.bbox.centre();
            let (ex, ey) = (cx + l.velocity.0 * dt, cy + l.velocity.1 * dt);
            let d = (ex - at.0).hypot(ey - at.1);
            let gate = tc.relink_gate * l.bbox.width.max(l.bbox.height) + RELINK_DRIFT * dt;
            if d <= gate && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((k, d));
            }
        }
        best.map(|(k, _)| k)
    }

    /// Makes a track of a potential target; `back`, the lost target it continues (rule 51),
    /// gives it its id.
    fn promote(
        &mut self,
        p: Potential,
        class: TargetClass,
        _share: f32,
        back: Option<Lost>,
        seq: u64,
        frame: &Frame,
    ) {
        let vigil = self.config.mode == Mode::Vigil;
        let id = match &back {
            Some(l) => l.id,
            None => {
                self.next_id += 1;
                self.next_id - 1
            }
        };
        let crop = self.config.tracking.motion_crop && self.config.mode == Mode::Paper;
        let template = self.spare_templates.pop().unwrap_or_default();
        let mut t = Track::new(
            id,
            class,
            &p,
            self.buf.planes(frame),
            &self.config.tracking,
            crop,
            template,
        );
        t.shadow = p.shadow;
        if vigil {
            let r = &p.region;
            let cc = &self.config.classify;
            let quiet = !self.clutter_seen(r.x0, r.y0, r.x1, r.y1);
            // Rule 38: a car coming into view fast need not wait for the warm-up.
            let entering_car = cc.warmup_entering_vehicles
                && class == TargetClass::Vehicle
                && p.entering_fast
                && quiet;
            t.reported = entering_car || !self.in_clutter(r.x0, r.y0, r.x1, r.y1);
            t.young_map = !t.reported && quiet;
        }
        if vigil && self.config.background.smooth {
            let tc = &self.config.tracking;
            t.report_inset = track::Inset {
                side: tc.report_inset,
                top: tc.report_inset_top,
                bottom: tc.report_inset_bottom,
            };
        }
        if vigil {
            t.image_size = (self.buf.width as f32, self.buf.height as f32);
        }
        if let Some(l) = back {
            // The target goes on: announced and reported as before, with its first frame.
            t.reported = true;
            t.young_map = false;
            t.first_seq = l.first_seq;
            if let Some(target) = l.event.target {
                self.spare_targets.push(target);
            }
        } else if t.reported {
            let e = target_event(&mut self.spare_targets, EventKind::TargetNew, seq, &t);
            self.output.events.push(e);
        }
        self.tracks.push(t);
    }

    /// True when a box `[x0, x1) x [y0, y1)` lies where clutter lives (vigil mode): the
    /// clutter map counts `classify.clutter_level` transients there, or the map is still
    /// too young (`classify.clutter_warmup`) to tell.
    fn in_clutter(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> bool {
        let cc = &self.config.classify;
        cc.clutter_level > 0.0
            && (self.clutter.frames() < cc.clutter_warmup || self.clutter_seen(x0, y0, x1, y1))
    }

    /// True when the clutter map counts `classify.clutter_level` transients or more over
    /// the box `[x0, x1) x [y0, y1)`, young or not.
    fn clutter_seen(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> bool {
        self.clutter.level(x0, y0, x1, y1) >= self.config.classify.clutter_level
    }

    /// A tentative track (born in clutter) is announced once it has gone somewhere
    /// (`classify.clutter_reach` x image width from where it was made) and out of the
    /// clutter: a fragment of foliage sways in place, and one whose template slides to a
    /// neighbouring fragment is still in the crown.
    fn confirm(&mut self, i: usize, seq: u64) {
        let (w, h) = (self.buf.width, self.buf.height);
        let t = &self.tracks[i];
        let cc = &self.config.classify;
        let reach = if t.young_map {
            cc.clutter_warmup_reach.min(cc.clutter_reach)
        } else {
            cc.clutter_reach
        };
        if t.reported || t.lost || t.reach < reach * w as f32 {
            return;
        }
        let Some((x0, y0, x1, y1)) = t.pixel_box(w, h, 0) else {
            return;
        };
        let (x0, y0, x1, y1) = (x0 as u32, y0 as u32, x1 as u32, y1 as u32);
        // Rule 45: while the map is still warming up, a track made then that goes steadily
        // need not wait for the warm-up's end where the young map saw no clutter.
        let steady = t.young_map
            && t.goes_steadily(
                cc.clutter_warmup_reach * w as f32,
                cc.warmup_steady_steps,
                self.config.tracking.stop_speed,
            )
            && !self.clutter_seen(x0, y0, x1, y1);
        if !steady && self.in_clutter(x0, y0, x1, y1) {
            return;
        }
        let t = &mut self.tracks[i];
        t.reported = true;
        let e = target_event(&mut self.spare_targets, EventKind::TargetNew, seq, t);
        self.output.events.push(e);
    }

    /// The background must not learn tracked targets (vigil mode): their boxes, for the
    /// next frame's learning.
    fn collect_frozen_rects(&mut self) {
        let b = &mut self.buf;
        b.frozen_rects.clear();
        let bc = &self.config.background;
        if self.config.mode != Mode::Vigil || !bc.freeze_tracked {
            return;
        }
        for t in &self.tracks {
            // A target not seen moving for a while, and not standing where it is matched
            // well (a parked car), is left to the background: a frozen box whose content
            // drifts from the background (light changing) would otherwise stay foreground
            // and keep a stale track alive.
            let parked = t.motion == Motion::Stationary
                && t.since_good == 0
                && t.may_park(&self.config.tracking);
            if bc.max_freeze_frames > 0 && t.since_moving > bc.max_freeze_frames && !parked {
                continue;
            }
            if let Some(rect) = t.pixel_box(b.width, b.height, 2) {
                b.frozen_rects.push(rect);
            }
        }
    }

    fn rotate(&mut self) {
        let b = &mut self.buf;
        std::mem::swap(&mut b.prev2, &mut b.prev1);
        std::mem::swap(&mut b.prev1, &mut b.cur);
        std::mem::swap(&mut b.sprev2, &mut b.sprev1);
        std::mem::swap(&mut b.sprev1, &mut b.scur);
        b.history = (b.history + 1).min(2);
    }

    fn fill_output(&mut self) {
        let vigil = self.config.mode == Mode::Vigil;
        for t in &self.tracks {
            if t.reportable(vigil) {
                let target = snapshot(&mut self.spare_targets, t);
                self.output.targets.push(target);
            }
        }
    }

    /// The output of the last frame processed.
    pub fn output(&self) -> &CoreOutput {
        &self.output
    }

    /// Live tracks (for tests and tools).
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }
}

/// True when region `r`'s centre lies in the box of a track other than `tracks[i]`.
fn centred_in_another(tracks: &[Track], i: usize, r: &Region) -> bool {
    let mut others = tracks.iter().enumerate().filter(|&(k, _)| k != i);
    others.any(|(_, o)| o.contains(r.cx, r.cy, 0.0))
}

/// True when region `r`, cut by the left or right border of a `w` x `h` image and by
/// neither the top nor the bottom, at least `rows` tall, has its inner edge `growth` x its
/// height or more further in than one of the boxes `last` cut by the same side and
/// sharing half its rows (rule 36).
fn enters_fast<'a>(
    r: &Region,
    last: impl IntoIterator<Item = &'a FBox>,
    (w, h): (u32, u32),
    growth: f32,
    rows: u32,
) -> bool {
    if r.y0 == 0 || r.y1 >= h || r.height() < rows {
        return false;
    }
    let (x0, x1) = (r.x0 as f32, r.x1 as f32);
    let need = growth * r.height() as f32;
    last.into_iter().any(|b| {
        let shared = (b.top + b.height).min(r.y1 as f32) - b.top.max(r.y0 as f32);
        let inward = if r.x0 == 0 && b.left < 1.0 {
            x1 - (b.left + b.width)
        } else if r.x1 >= w && b.left + b.width > w as f32 - 1.0 {
            b.left - x0
        } else {
            return false;
        };
        2.0 * shared >= r.height() as f32 && inward >= need && inward < r.width() as f32
    })
}

/// The regions whose vote is not ID(x)'s own: side-cut regions (`classify.entry_*`; below
/// `vehicle_aspect` height over width and at least `vehicle_rows` high a vehicle, at least
/// `person_aspect` a person) and wide, large regions in view (`classify.wide_vehicle_*`;
/// `wide_min_area` in percent of the frame, as [`Features::area`]).
struct VoteRules {
    vehicle_aspect: f32,
    vehicle_rows: u32,
    person_aspect: f32,
    wide_aspect: f32,
    wide_min_area: f32,
}

/// The vote of a region's ID(x) in vigil mode. A region in view that ID(x) calls clutter
/// votes vehicle when it is wide (under `classify.wide_vehicle_aspect` height over width),
/// large (`classify.wide_vehicle_min_area` of the frame) and at least
/// `classify.entry_vehicle_min_height` tall (rule 29 of docs/core.md): a fast car's
/// region is ragged with its leading and trailing edges, its dispersedness far beyond the
/// vehicle model's, yet no single person is that wide (a group walking abreast can be,
/// and votes vehicle if ID(x) calls it clutter: docs/core.md says so). A region cut by
/// the image border has the shape of neither class (a car half in view stands like a
/// person) and does not vote, unless a side cut has left it too wide for a person
/// (`classify.entry_vehicle_aspect`): the cut only narrows a region, so a car entering
/// votes before it is wholly in view, even while ID(x) calls its odd shape clutter, unless
/// the region is also cut at the top or bottom (a tree's crown in a corner of the view). A
/// side-cut region at least `classify.entry_person_aspect` times as tall as wide that
/// ID(x) calls a person votes person: a walker entering is such a slice from its first
/// columns (a car's first columns are as tall as the car but small, and ID(x) mostly
/// calls them clutter; once wider the car votes vehicle). A flat side-cut region under
/// `classify.entry_vehicle_min_height` does not vote vehicle: a walker's feet and shadow,
/// cut off from its upper body as it enters, are one.
fn border_vote(
    r: &Region,
    f: &Features,
    class: TargetClass,
    (w, h): (u32, u32),
    rules: &VoteRules,
) -> Option<TargetClass> {
    let side_cut = r.x0 == 0 || r.x1 >= w;
    if !side_cut && r.y0 > 0 && r.y1 < h {
        let wide = f.aspect < rules.wide_aspect
            && f.area >= rules.wide_min_area
            && r.height() >= rules.vehicle_rows;
        if class == TargetClass::Other && wide {
            Some(TargetClass::Vehicle)
        } else {
            Some(class)
        }
    } else if side_cut
        && f.aspect < rules.vehicle_aspect
        && r.height() >= rules.vehicle_rows
        && (class != TargetClass::Other || (r.y0 > 0 && r.y1 < h))
    {
        Some(TargetClass::Vehicle)
    } else if side_cut
        && rules.person_aspect > 0.0
        && f.aspect >= rules.person_aspect
        && class == TargetClass::Human
    {
        Some(TargetClass::Human)
    } else {
        None
    }
}

/// Joins motion regions stacked one on the other: a target whose middle is close to the
/// background grey (a walker's trousers against the road) comes out as an upper and a
/// lower region, tracked as two targets, neither with the target's box. Two regions are
/// joined when their columns overlap by half the narrower one's width and the rows
/// between them are at most `gap` x the joined height and `max_rows` (at least 2), or
/// they overlap by at most a quarter of the shorter one's height, unless `apart(upper,
/// lower)` says the two are different targets.
fn join_stacked(
    regions: &mut Vec<Region>,
    gap: f32,
    max_rows: u32,
    apart: impl Fn(&Region, &Region) -> bool,
) {
    let mut i = 0;
    while i < regions.len() {
        let mut joined = false;
        for j in i + 1..regions.len() {
            let (a, b) = (regions[i], regions[j]);
            let ox = a.x1.min(b.x1) as i64 - a.x0.max(b.x0) as i64;
            let narrow = a.width().min(b.width()) as i64;
            if 2 * ox < narrow {
                continue;
            }
            let (y0, y1) = (a.y0.min(b.y0), a.y1.max(b.y1));
            let between = a.y0.max(b.y0) as i64 - a.y1.min(b.y1) as i64;
            let max_gap = (gap * (y1 - y0) as f32).min(max_rows as f32).max(2.0) as i64;
            let max_overlap = (a.height().min(b.height()) / 4) as i64;
            if between > max_gap || between < -max_overlap {
                continue;
            }
            let (upper, lower) = if a.y0 <= b.y0 { (&a, &b) } else { (&b, &a) };
            if apart(upper, lower) {
                continue;
            }
            let area = a.area + b.area;
            let (wa, wb) = (a.area as f32, b.area as f32);
            regions[i] = Region {
                x0: a.x0.min(b.x0),
                y0,
                x1: a.x1.max(b.x1),
                y1,
                area,
                perimeter: a.perimeter + b.perimeter,
                cx: (a.cx * wa + b.cx * wb) / (wa + wb),
                cy: (a.cy * wa + b.cy * wb) / (wa + wb),
                support: a.support + b.support,
            };
            regions.swap_remove(j);
            joined = true;
            break;
        }
        if !joined {
            i += 1;
        }
    }
}

/// A walker seen above a car, behind it, is not the car's upper part (vigil mode,
/// `regions.join_spares_walkers`): `upper` holds the centre of a reported walker's box that
/// does not hold `lower`'s, and `lower` is no person by its shape (its height over width
/// under `aspect`, `classify.entry_vehicle_aspect`) and is taller than `upper`. A car
/// passing in front of a walker farther off was joined to the walker's region, which the
/// walker's track claimed, and the car's potential target, with no free region to match,
/// was dropped until the two parted.
fn walker_over_vehicle<'a>(
    upper: &Region,
    lower: &Region,
    mut walkers: impl Iterator<Item = &'a FBox>,
    aspect: f32,
) -> bool {
    let holds = |b: &FBox, r: &Region| b.contains(r.cx, r.cy, 0.0);
    vehicle_shaped(lower, aspect)
        && lower.height() > upper.height()
        && walkers.any(|b| holds(b, upper) && !holds(b, lower))
}

/// Rule 57: a walker seen in front of a car farther off stands below it in the image and
/// is not the car's lower part (vigil mode, `regions.join_spares_vehicles`): `upper` is no
/// person by its shape (its height over width under `aspect`,
/// `classify.entry_vehicle_aspect`), and `lower` is narrower, at least as tall as wide,
/// and at least as tall as `upper` (the walker is nearer; a short piece under a swaying
/// crown is foliage). A walker's own pieces are the other way round: a head or torso that
/// is wide is narrower than the legs under it, and legs that are wide are under a taller
/// torso.
fn vehicle_over_walker(upper: &Region, lower: &Region, aspect: f32) -> bool {
    let walker_shaped = lower.width() < upper.width() && lower.height() >= lower.width();
    vehicle_shaped(upper, aspect) && walker_shaped && lower.height() >= upper.height()
}

/// True when `r` is no person by its shape: its height under `aspect` x its width
/// (`classify.entry_vehicle_aspect`), as the stacked-join guards of rules 33 and 57 test it.
fn vehicle_shaped(r: &Region, aspect: f32) -> bool {
    (r.height() as f32) < aspect * r.width() as f32
}

/// Rule 56: clutter that persists counts in the clutter `map` each frame, as a dropped
/// transient does, unless it is a fragment of a reported track. A crown swaying in one
/// large region is never dropped, so without this the map never learnt where it lives,
/// and a fragment a gust broke off the crown's edge was reported (clutter seeds 656, 829).
fn learn_persistent_clutter(
    map: &mut clutter::ClutterMap,
    potentials: &[Potential],
    tracks: &[Track],
    frames: u32,
    min_straightness: f32,
) {
    for p in potentials {
        if p.persists_as_clutter(frames, min_straightness) && !of_reported_track(&p.region, tracks)
        {
            map.add(&p.region);
        }
    }
}

/// True when region `r` is centred in, or within 8 px of, a reported track's box: a
/// fragment of a target, not clutter.
fn of_reported_track(r: &Region, tracks: &[Track]) -> bool {
    tracks
        .iter()
        .any(|t| t.reported && t.contains(r.cx, r.cy, 8.0))
}

/// A region is split only into people: every piece is classified a person, and the region
/// itself is not classified a vehicle (a car whose bonnet is near the road's grey has a dip
/// between its cabin and its front, and its pieces may stand like people). Pieces that are
/// not people (a fragment of foliage) keep the region whole: a piece of clutter that looks
/// like a person would start a false target. A piece that ID(x) calls clutter is a person
/// still when it is a slab by `slab` (rule 53): the slab cut between the heads of people
/// one behind the other is a person partly hidden.
fn splits_into_people(
    model: &ClassifierModel,
    frame_pixels: usize,
    r: &Region,
    pieces: &[Region],
    slab: SlabRule,
) -> bool {
    let class = |r: &Region| {
        let f = Features::of_region(r, frame_pixels);
        model.classify(&f)
    };
    let slabs = slab.aspect > 0.0 && r.height() >= slab.min_height;
    let slab = |p: &Region| slabs && p.height() as f32 >= slab.aspect * p.width() as f32;
    let person = |p: &Region| match class(p) {
        TargetClass::Human => true,
        TargetClass::Other => slab(p),
        TargetClass::Vehicle => false,
    };
    class(r) != TargetClass::Vehicle && pieces.iter().all(person)
}

/// Which pieces of a split region are people although ID(x) calls them clutter (rule 53):
/// those at least `aspect` times as tall as wide (0: none), of a region at least
/// `min_height` rows high.
#[derive(Debug, Clone, Copy)]
struct SlabRule {
    aspect: f32,
    min_height: u32,
}

impl SlabRule {
    /// No piece is a slab: every one must be classified a person.
    const NONE: SlabRule = SlabRule {
        aspect: 0.0,
        min_height: 0,
    };
}

/// Regions fewer rows high keep their shadow: a distant walker's foot and its shadow
/// band are a pixel or two each, and cannot be told apart (chosen on seeds 101-106).
const SHADOW_MIN_HEIGHT: usize = 16;

/// Which foreground pixels look like cast shadow: `I - offset` in `[ratio * B, B)`
/// (fixed point: `ratio` and `offset` * 256, B 8.8).
#[derive(Debug, Clone, Copy)]
struct ShadowTest {
    ratio: i32,
    offset: i32,
}

impl ShadowTest {
    fn is_shadow(&self, cur: u8, bg: u16) -> bool {
        let i = (i32::from(cur) << 8) - self.offset;
        let b = i32::from(bg);
        i < b && i * 256 >= self.ratio * b
    }
}

/// `r`'s box `(x0, y0, x1, y1)` less its cast shadow: a contact shadow lies on the
/// ground at the target's foot, a band wider than the target and a few pixels high. Side
/// columns are trimmed while their foreground lies in the bottom third of the box only
/// and holds fewer than 2 pixels that are not shadow. A dark target's body, which may
/// pass the ratio test, reaches higher, so it stays. `None` when nothing is trimmed.
///
/// Each column's test depends on that column alone, so only the columns from each side
/// up to the first that is not shadow are visited (mostly one a side), and a column stops
/// at its first pixel that decides it; [`body_box_reference`] scans the whole box.
fn body_box(
    r: &Region,
    cur: &[u8],
    bg: &[u16],
    motion: &[u8],
    width: usize,
    shadow: ShadowTest,
) -> Option<(u32, u32, u32, u32)> {
    let (x0, x1) = (r.x0 as usize, r.x1 as usize);
    let (y0, y1) = (r.y0 as usize, r.y1 as usize);
    let (w, h) = (x1 - x0, y1 - y0);
    if h < SHADOW_MIN_HEIGHT {
        return None;
    }
    let foot = 2 * h / 3;
    let shadow_col = |c: usize| {
        let mut body = 0u32;
        for dy in 0..h {
            let i = (y0 + dy) * width + x0 + c;
            if motion[i] != 0 {
                // Foreground above the bottom third: the body.
                if dy < foot {
                    return false;
                }
                body += u32::from(!shadow.is_shadow(cur[i], bg[i]));
                if body >= 2 {
                    return false;
                }
            }
        }
        true
    };
    let left = (0..w).find(|&c| !shadow_col(c))?;
    let right = (left..w).rev().find(|&c| !shadow_col(c))? + 1;
    trimmed_box(x0, y0, y1, w, left, right)
}

/// The box of columns `left..right` of the `w` columns from `x0`, keeping one trimmed
/// column a side; `None` when nothing is trimmed.
fn trimmed_box(
    x0: usize,
    y0: usize,
    y1: usize,
    w: usize,
    left: usize,
    right: usize,
) -> Option<(u32, u32, u32, u32)> {
    if left == 0 && right == w {
        return None;
    }
    // A trimmed side keeps one shadow column: the reported box is inset by the smoothing
    // halo, which the trimmed side no longer has.
    let (left, right) = (left.saturating_sub(1), (right + 1).min(w));
    Some((
        (x0 + left) as u32,
        y0 as u32,
        (x0 + right) as u32,
        y1 as u32,
    ))
}

/// [`body_box`] by a scan of the whole box, per column the topmost foreground row and the
/// pixels that are not shadow: the reference.
#[cfg(test)]
fn body_box_reference(
    r: &Region,
    cur: &[u8],
    bg: &[u16],
    motion: &[u8],
    width: usize,
    shadow: ShadowTest,
) -> Option<(u32, u32, u32, u32)> {
    let (x0, x1) = (r.x0 as usize, r.x1 as usize);
    let (y0, y1) = (r.y0 as usize, r.y1 as usize);
    let (w, h) = (x1 - x0, y1 - y0);
    if h < SHADOW_MIN_HEIGHT {
        return None;
    }
    // Per column: the topmost foreground row in fg (h when none), the pixels that are not
    // shadow in body.
    let mut fg = vec![h as u16; w];
    let mut body = vec![0u16; w];
    for y in y0..y1 {
        let row = y * width;
        for x in x0..x1 {
            let i = row + x;
            if motion[i] != 0 {
                let c = x - x0;
                fg[c] = fg[c].min((y - y0) as u16);
                body[c] += u16::from(!shadow.is_shadow(cur[i], bg[i]));
            }
        }
    }
    let foot = (2 * h / 3) as u16;
    let shadow_col = |c: usize| fg[c] >= foot && body[c] < 2;
    let left = (0..w).find(|&c| !shadow_col(c))?;
    let right = (0..w).rev().find(|&c| !shadow_col(c))? + 1;
    trimmed_box(x0, y0, y1, w, left, right)
}

/// A reported target lost inside the image (rule 51): what a new target must agree with
/// to take its id back, and its `target.lost`, held until it is lost for good.
struct Lost {
    id: u64,
    class: TargetClass,
    bbox: FBox,
    velocity: (f32, f32),
    first_seq: u64,
    /// Frame it was lost on.
    seq: u64,
    event: Event,
}

impl Lost {
    fn new(t: &Track, seq: u64, event: Event) -> Self {
        Lost {
            id: t.id,
            class: t.class,
            bbox: t.bbox,
            velocity: t.velocity,
            first_seq: t.first_seq,
            seq,
            event,
        }
    }
}

/// Lost targets kept at most for rule 51; past that the oldest is lost for good at once.
const MAX_LOST: usize = 32;
/// A lost target's box this near a border (px) left the image and is not kept (rule 51).
const BORDER_PX: f32 = 2.0;
/// Px per frame since a target was lost that rule 51's gate widens by: its pace changes.
const RELINK_DRIFT: f32 = 0.5;

/// The track as a reported [`Target`], reusing a spare target's trajectory buffer.
fn snapshot(spare: &mut Vec<Target>, t: &Track) -> Target {
    let mut target = spare.pop().unwrap_or_else(|| Target {
        id: 0,
        class: TargetClass::Other,
        confidence: 0.0,
        bbox: BBox::default(),
        centroid: Point::default(),
        velocity: Point::default(),
        age: 0,
        first_seq: 0,
        motion: Motion::Moving,
        trajectory: Vec::with_capacity(TRAJECTORY_LEN),
    });
    t.write_target(&mut target);
    target
}

/// An event of frame `seq` about the track.
fn target_event(spare: &mut Vec<Target>, kind: EventKind, seq: u64, t: &Track) -> Event {
    Event {
        kind,
        frame_seq: seq,
        target: Some(snapshot(spare, t)),
    }
}

impl Default for Core {
    fn default() -> Self {
        Core::new(CoreConfig::default(), ClassifierModel::builtin())
    }
}

#[cfg(test)]
mod tests {
    use super::regions::fill;
    use super::*;

    /// A lost walker's box, 10 x 24 at (100, 100), going 1 px a frame to the right.
    fn lost_walker(seq: u64) -> Lost {
        Lost {
            id: 7,
            class: TargetClass::Human,
            bbox: FBox {
                left: 100.0,
                top: 100.0,
                width: 10.0,
                height: 24.0,
            },
            velocity: (1.0, 0.0),
            first_seq: 3,
            seq,
            event: Event {
                kind: EventKind::TargetLost,
                frame_seq: seq,
                target: None,
            },
        }
    }

    fn potential_at(x0: u32, y0: u32, x1: u32, y1: u32) -> Potential {
        let r = Region::filled(x0, y0, x1, y1, 10);
        Potential::new(r, Features::default(), Some(TargetClass::Human), 0)
    }

    /// Rule 51: a potential target where the lost one would be by now, of its class and
    /// about its size, takes its id back; one elsewhere, of another class or far another
    /// size does not.
    #[test]
    fn a_new_target_where_a_lost_one_would_be_takes_its_id() {
        let mut core = Core::default();
        let human = TargetClass::Human;
        // Lost on frame 50; on frame 60 it would be at x 110-120.
        core.lost.push(lost_walker(50));
        let vehicle = TargetClass::Vehicle;
        assert_eq!(
            core.relink_index(&potential_at(111, 100, 121, 124), vehicle, 60),
            None
        );
        assert_eq!(
            core.relink_index(&potential_at(111, 100, 113, 104), human, 60),
            None
        );
        // 2 x 24 (the gate) + 0.5 x 10 = 53 px: 60 px further on is someone else.
        assert_eq!(
            core.relink_index(&potential_at(171, 100, 181, 124), human, 60),
            None
        );
        let back = core.relink_index(&potential_at(111, 100, 121, 124), human, 60);
        assert_eq!(
            back.map(|i| (core.lost[i].id, core.lost[i].first_seq)),
            Some((7, 3))
        );
    }

    /// Rule 51: a lost target's `target.lost` goes out once `relink_frames` have passed
    /// with no target taking its id back, not before.
    #[test]
    fn a_lost_target_is_announced_lost_when_its_frames_are_over() {
        let mut core = Core::default();
        let frames = u64::from(core.config.tracking.relink_frames);
        core.lost.push(lost_walker(50));
        core.expire_lost(50 + frames);
        assert!(core.output.events.is_empty());
        assert_eq!(core.lost.len(), 1);
        core.expire_lost(51 + frames);
        assert_eq!(core.output.events.len(), 1);
        assert_eq!(core.output.events[0].kind, EventKind::TargetLost);
        assert!(core.lost.is_empty());
        // Frames numbered anew (a looped clip): lost on frame 50, gone on frame 10.
        core.lost.push(lost_walker(50));
        core.lost.push(lost_walker(10));
        core.expire_lost(10);
        assert_eq!(core.lost.len(), 1);
        assert_eq!(core.lost[0].seq, 10);
        assert_eq!(core.output.events.len(), 2);
    }

    /// Up to 640x480 every 4th and 8th row are sampled, as before; larger frames sample
    /// rows further apart and so about as many pixels (at least half as many).
    #[test]
    fn global_statistics_sample_about_as_many_pixels_at_any_size() {
        for (w, h) in [(160, 120), (320, 240), (640, 480)] {
            assert_eq!(sample_row_step(NOISE_ROW_STEP, w, h), NOISE_ROW_STEP);
            assert_eq!(sample_row_step(OFFSET_ROW_STEP, w, h), OFFSET_ROW_STEP);
        }
        let sampled = |base: usize, w: usize, h: usize| h.div_ceil(sample_row_step(base, w, h)) * w;
        for base in [NOISE_ROW_STEP, OFFSET_ROW_STEP] {
            let vga = sampled(base, 640, 480);
            for (w, h) in [(768, 576), (1280, 720), (1920, 1080), (3840, 2160)] {
                let n = sampled(base, w, h);
                assert!(
                    n <= vga + w && 2 * n >= vga,
                    "{w}x{h} step {base}: {n} of {vga}"
                );
            }
        }
    }

    fn region(x0: u32, y0: u32, x1: u32, y1: u32) -> Region {
        let area = (x1 - x0) * (y1 - y0);
        Region::filled(x0, y0, x1, y1, area / 2)
    }

    #[test]
    fn border_cut_regions_vote_only_when_too_wide_or_tall_enough() {
        let size = (320, 240);
        let vote = |r: Region, class| {
            let f = Features::of_region(&r, 320 * 240);
            let rules = VoteRules {
                vehicle_aspect: 0.75,
                vehicle_rows: 12,
                person_aspect: 2.0,
                wide_aspect: 0.0,
                wide_min_area: 2.7,
            };
            border_vote(&r, &f, class, size, &rules)
        };
        use TargetClass::{Human, Other, Vehicle};
        // Wholly in view: its own class.
        assert_eq!(vote(region(10, 10, 20, 40), Human), Some(Human));
        // Half a car at the left border, 40 wide and 20 tall: a vehicle, whatever ID(x).
        assert_eq!(vote(region(0, 100, 40, 120), Human), Some(Vehicle));
        assert_eq!(vote(region(280, 100, 320, 120), Vehicle), Some(Vehicle));
        // A walker's first columns at a side border, over twice as tall as wide, that
        // ID(x) calls a person: a person; called a vehicle or clutter: no vote.
        assert_eq!(vote(region(0, 100, 8, 130), Human), Some(Human));
        assert_eq!(vote(region(312, 100, 320, 130), Human), Some(Human));
        assert_eq!(vote(region(0, 100, 8, 130), Vehicle), None);
        assert_eq!(vote(region(0, 100, 8, 130), Other), None);
        // Taller than wide but under twice: no vote.
        assert_eq!(vote(region(0, 100, 20, 130), Human), None);
        // Cut at the top: a tall slice proves nothing either.
        assert_eq!(vote(region(100, 0, 108, 30), Human), None);
        // Wide but flat, under 12 rows (a walker's feet and shadow cut off from its upper
        // body as it enters): no vote.
        assert_eq!(vote(region(0, 210, 25, 218), Vehicle), None);
        assert_eq!(vote(region(0, 206, 25, 218), Vehicle), Some(Vehicle));
        // Wide but clutter to ID(x) (a car's front entering, its shape odd): a vehicle
        // still; in a corner, also cut at the top (a tree's crown): no vote.
        assert_eq!(vote(region(0, 100, 40, 120), Other), Some(Vehicle));
        assert_eq!(vote(region(280, 0, 320, 20), Other), None);
        // Cut at the top or bottom: the cut shortens it, so wide proves nothing.
        assert_eq!(vote(region(100, 0, 140, 20), Human), None);
        assert_eq!(vote(region(100, 220, 140, 240), Vehicle), None);
        // 0 disables the rule.
        let r = region(0, 100, 40, 120);
        let f = Features::of_region(&r, 320 * 240);
        let off = |vehicle_aspect, person_aspect| VoteRules {
            vehicle_aspect,
            vehicle_rows: 12,
            person_aspect,
            wide_aspect: 0.0,
            wide_min_area: 2.7,
        };
        assert_eq!(border_vote(&r, &f, Human, size, &off(0.0, 2.0)), None);
        let r = region(0, 100, 8, 130);
        let f = Features::of_region(&r, 320 * 240);
        assert_eq!(border_vote(&r, &f, Human, size, &off(0.75, 0.0)), None);
    }

    #[test]
    fn a_wide_large_region_in_view_votes_vehicle_though_clutter_to_id_x() {
        let vote = |r: Region, class, wide_aspect| {
            let f = Features::of_region(&r, 320 * 240);
            let rules = VoteRules {
                vehicle_aspect: 0.75,
                vehicle_rows: 12,
                person_aspect: 2.0,
                wide_aspect,
                wide_min_area: 2.7,
            };
            border_vote(&r, &f, class, (320, 240), &rules)
        };
        use TargetClass::{Human, Other, Vehicle};
        // A fast car in view (mixed-traffic seed 201): 150 x 64, ragged, clutter to ID(x).
        let car = region(52, 115, 202, 179);
        assert_eq!(vote(car, Other, 0.6), Some(Vehicle));
        // ID(x)'s own word stands when it has one; with the rule off, clutter stays.
        assert_eq!(vote(car, Human, 0.6), Some(Human));
        assert_eq!(vote(car, Other, 0.0), Some(Other));
        // Not as tall as wide x 0.6 (three walkers side by side, 60 x 80): clutter.
        assert_eq!(vote(region(100, 100, 160, 180), Other, 0.6), Some(Other));
        // Wide but small (a distant car, 30 x 12: 0.5 % of the frame), or flat (a strip
        // of light 250 x 10, 3.3 % of the frame but 10 rows tall): clutter.
        assert_eq!(vote(region(100, 100, 130, 112), Other, 0.6), Some(Other));
        assert_eq!(vote(region(30, 100, 280, 110), Other, 0.6), Some(Other));
    }

    #[test]
    fn a_region_entering_fast_for_its_height_votes_vehicle() {
        let fbox = |x0: f32, y0: f32, x1: f32, y1: f32| FBox {
            left: x0,
            top: y0,
            width: x1 - x0,
            height: y1 - y0,
        };
        let fast = |r: Region, last: &[FBox]| enters_fast(&r, last, (320, 240), 0.1, 24);
        // Car-crossing seed 201, frames 13 -> 14: the car's region 0..40 x 125..177, then
        // 0..56 x 113..178 (16 px inward, 0.25 x its 65 rows).
        let was = [fbox(0.0, 125.0, 40.0, 177.0)];
        assert!(fast(region(0, 113, 56, 178), &was));
        // A walker 65 rows tall entering at 3 px a frame (0.05 x its height) does not.
        assert!(!fast(
            region(0, 113, 19, 178),
            &[fbox(0.0, 113.0, 16.0, 178.0)]
        ));
        // The same at the right border.
        let right = [fbox(280.0, 125.0, 320.0, 177.0)];
        assert!(fast(region(264, 113, 320, 178), &right));
        // No box cut by the same side over the same rows, or none before: no vote.
        assert!(!fast(region(0, 113, 56, 178), &right));
        assert!(!fast(
            region(0, 113, 56, 178),
            &[fbox(0.0, 20.0, 40.0, 60.0)]
        ));
        assert!(!fast(region(0, 113, 56, 178), &[]));
        // Cut at the top too (foliage in a corner), under 24 rows (a distant car beside
        // a walker), or its last box further in than its inner edge: no vote.
        assert!(!fast(region(0, 0, 56, 65), &[fbox(0.0, 0.0, 40.0, 60.0)]));
        assert!(!fast(
            region(0, 113, 56, 130),
            &[fbox(0.0, 113.0, 40.0, 130.0)]
        ));
        assert!(!fast(
            region(0, 113, 56, 178),
            &[fbox(0.0, 113.0, 60.0, 178.0)]
        ));
    }

    #[test]
    fn stacked_regions_are_joined() {
        // An upper body 10..20 x 0..30 and legs 11..19 x 33..60: 3 rows apart (under
        // 0.25 x 60). A second walker beside them (30..40) and one far above stay apart.
        let mut rs = vec![
            region(10, 0, 20, 30),
            region(30, 0, 40, 60),
            region(11, 33, 19, 60),
            region(12, 100, 18, 130),
        ];
        join_stacked(&mut rs, 0.25, 6, |_, _| false);
        assert_eq!(rs.len(), 3);
        let j = rs[0];
        assert_eq!((j.x0, j.y0, j.x1, j.y1), (10, 0, 20, 60));
        assert_eq!(j.area, 300 + 216);
        assert_eq!(j.perimeter, 80 + 70);
        assert_eq!(j.support, 150 + 108);
        let cy = (15.0 * 300.0 + 46.5 * 216.0) / 516.0;
        assert!((j.cy - cy).abs() < 1e-4);
        assert!(rs.iter().any(|r| r.x0 == 30));
        assert!(rs.iter().any(|r| r.y0 == 100));
    }

    #[test]
    fn a_walker_over_a_car_is_not_joined_to_it() {
        // A walker 14x20 at 20..34 x 40..60 and, 4 rows under it, a car 100x36.
        let (walker, car) = (region(20, 40, 34, 60), region(10, 64, 110, 100));
        let tracked = FBox {
            left: 19.0,
            top: 39.0,
            width: 16.0,
            height: 22.0,
        };
        let aspect = 0.75;
        let apart =
            |lower: &Region, b: FBox| walker_over_vehicle(&walker, lower, [b].iter(), aspect);
        assert!(apart(&car, tracked));
        let mut rs = vec![walker, car];
        join_stacked(&mut rs, 0.25, 6, |u, l| {
            walker_over_vehicle(u, l, [tracked].iter(), aspect)
        });
        assert_eq!(rs.len(), 2);
        // No walker tracked there: one region, as rule 12 joins it.
        join_stacked(&mut rs, 0.25, 6, |u, l| {
            walker_over_vehicle(u, l, [].iter(), aspect)
        });
        assert_eq!(rs.len(), 1);
        // A walker's own legs under its body: as tall as wide, not vehicle-shaped.
        assert!(!apart(&region(18, 64, 36, 90), tracked));
        // A wide region lower than the walker is no car in front of it (a striding
        // walker's feet, a shadow).
        assert!(!apart(&region(14, 64, 44, 76), tracked));
        // A track whose box holds both pieces is on both: one target.
        let both = FBox {
            height: 70.0,
            width: 100.0,
            left: 10.0,
            ..tracked
        };
        assert!(!apart(&car, both));
    }

    #[test]
    fn a_walker_in_front_of_a_car_is_not_joined_to_it() {
        // A car 40x16 farther off at 100..140 x 80..96 and, 2 rows under it, the walker
        // in front of it, 8x22 (its head just under the car's wheels).
        let (car, walker) = (region(100, 80, 140, 96), region(110, 98, 118, 120));
        let aspect = 0.75;
        assert!(vehicle_over_walker(&car, &walker, aspect));
        let mut rs = vec![car, walker];
        join_stacked(&mut rs, 0.25, 6, |u, l| vehicle_over_walker(u, l, aspect));
        assert_eq!(rs.len(), 2);
        // Without the rule: one region, as rule 12 joins it.
        join_stacked(&mut rs, 0.25, 6, |_, _| false);
        assert_eq!(rs.len(), 1);
        // A walker's own pieces are joined: a wide torso over longer legs is narrower
        // than them...
        assert!(!vehicle_over_walker(
            &region(10, 0, 26, 12),
            &region(8, 14, 28, 40),
            aspect
        ));
        // ...and wide legs are under a taller torso, not standing as a person does.
        assert!(!vehicle_over_walker(
            &region(10, 0, 20, 30),
            &region(8, 33, 22, 40),
            aspect
        ));
        // A swaying crown over a short narrow piece of foliage or trunk: the piece is
        // shorter than the crown, so no walker in front of it (clutter seeds 520, 779).
        assert!(!vehicle_over_walker(
            &region(0, 0, 135, 86),
            &region(60, 88, 74, 107),
            aspect
        ));
    }

    /// The regions of `img` after splitting by the default rule and the classifier.
    fn split(img: &[u8], w: usize) -> Vec<Region> {
        let cfg = CoreConfig::default().regions;
        let rule = cfg.dip_split();
        let model = ClassifierModel::builtin();
        let mut l = regions::Labeller::default();
        let mut out = Vec::new();
        l.label(img, w, cfg.min_area, Some(img), &mut out);
        l.split_at_dips(&mut out, Some(img), &rule, |r, p| {
            splits_into_people(&model, img.len(), r, p, SlabRule::NONE)
        });
        out
    }

    /// A walker 60 rows high on a 320x240 frame, left edge `x`: head, torso, and legs
    /// apart in a stride, so the columns between the legs hold the torso only (under
    /// half the height: two bodies by the profile, but not a dip).
    fn walker(img: &mut [u8], w: usize, x: usize, y: usize) {
        fill(img, w, (x + 5, y, x + 11, y + 8)); // head
        fill(img, w, (x + 2, y + 8, x + 14, y + 30)); // torso
        fill(img, w, (x, y + 30, x + 6, y + 60)); // legs
        fill(img, w, (x + 10, y + 30, x + 16, y + 60));
    }

    #[test]
    fn two_walkers_joined_by_their_shadows_are_split() {
        let w = 320;
        let mut img = vec![0u8; w * 240];
        walker(&mut img, w, 100, 100);
        walker(&mut img, w, 130, 104);
        // The contact shadows: a band 4 rows high along both feet, joining them.
        fill(&mut img, w, (96, 160, 150, 164));
        let rs = split(&img, w);
        assert_eq!(rs.len(), 2, "{rs:?}");
        // Cut in the middle of the shadow between them (columns 116..130).
        let (a, b) = if rs[0].x0 < rs[1].x0 {
            (rs[0], rs[1])
        } else {
            (rs[1], rs[0])
        };
        assert_eq!((a.x0, a.y0, a.x1, a.y1), (96, 100, 123, 164));
        assert_eq!((b.x0, b.y0, b.x1, b.y1), (123, 104, 150, 164));
        let total = img.iter().map(|&v| u32::from(v)).sum::<u32>();
        assert_eq!(a.area + b.area, total);
        assert_eq!(a.support, a.area);
    }

    #[test]
    fn one_walker_is_not_split() {
        let w = 320;
        let mut img = vec![0u8; w * 240];
        walker(&mut img, w, 100, 100);
        fill(&mut img, w, (94, 156, 124, 160)); // its shadow
        // An arm swung forward.
        fill(&mut img, w, (114, 110, 117, 128));
        let rs = split(&img, w);
        assert_eq!(rs.len(), 1, "{rs:?}");
        assert_eq!((rs[0].x0, rs[0].x1), (94, 124));
        // Not by the classifier: the profile has no dip.
        let mut l = regions::Labeller::default();
        let mut out = Vec::new();
        l.label(&img, w, 25, None, &mut out);
        let cfg = CoreConfig::default().regions;
        let rule = cfg.dip_split();
        l.split_at_dips(&mut out, None, &rule, |_, _| true);
        assert_eq!(out.len(), 1);
    }

    /// Three walkers in stride, one behind the other: each 8 rows higher and 18 columns on
    /// from the one before, so their legs overlap and every column holds one of them.
    #[test]
    fn people_one_behind_the_other_are_split_with_the_slabs_between_their_heads() {
        let w = 320;
        let mut img = vec![0u8; w * 240];
        for (x, y) in [(100, 100), (118, 92), (136, 84)] {
            fill(&mut img, w, (x + 5, y, x + 11, y + 8)); // head
            fill(&mut img, w, (x + 2, y + 8, x + 14, y + 30)); // torso
            fill(&mut img, w, (x - 4, y + 30, x + 4, y + 60)); // legs in stride
            fill(&mut img, w, (x + 12, y + 30, x + 20, y + 60));
        }
        let model = ClassifierModel::builtin();
        let rule = CoreConfig::default().regions.head_split();
        let classify = |r: &Region| model.classify(&Features::of_region(r, img.len()));
        let split = |aspect: f32, min_height: u32| {
            let slab = SlabRule { aspect, min_height };
            let mut l = regions::Labeller::default();
            let mut out = Vec::new();
            let mut classes = Vec::new();
            l.label(&img, w, 25, Some(&img), &mut out);
            l.split_at_heads(&mut out, Some(&img), &rule, |r, p| {
                classes.extend(p.iter().map(classify));
                splits_into_people(&model, img.len(), r, p, slab)
            });
            let boxes: Vec<_> = out.iter().map(|r| (r.x0, r.y0, r.x1, r.y1)).collect();
            (boxes, classes)
        };
        // Cut at the lowest tops between the heads, in the overlapping legs: ID(x) calls
        // the near walker a person, the two slabs behind it (18 and 21 columns wide, 68
        // rows high) clutter.
        let (boxes, classes) = split(2.5, 40);
        assert_eq!(
            boxes,
            [
                (96, 100, 117, 160),
                (117, 92, 135, 160),
                (135, 84, 156, 152)
            ]
        );
        use TargetClass::{Human, Other};
        assert_eq!(classes, [Human, Other, Other]);
        // Without rule 53 the slabs keep the region whole; with a thinner bound the 21
        // columns of the far walker are too wide for a slab; a region of 76 rows is too
        // short for slabs of regions at least 80 high.
        let whole = [(96, 84, 156, 160)];
        assert_eq!(split(0.0, 0).0, whole);
        assert_eq!(split(4.0, 40).0, whole);
        assert_eq!(split(2.5, 80).0, whole);
        assert_eq!(split(2.5, 76).0, boxes);
    }

    /// A car whose bonnet is close to the road's grey: its cabin and its front are tall,
    /// the bonnet between them only a strip at the wheels. The dip is there; the region
    /// is a vehicle, so it stays whole.
    #[test]
    fn car_is_not_split() {
        let w = 320;
        let mut img = vec![0u8; w * 240];
        fill(&mut img, w, (60, 100, 120, 148)); // cabin and body
        fill(&mut img, w, (120, 143, 138, 148)); // wheels under the bonnet
        fill(&mut img, w, (138, 123, 160, 148)); // front
        let mut l = regions::Labeller::default();
        let mut whole = Vec::new();
        l.label(&img, w, 25, Some(&img), &mut whole);
        assert_eq!(whole.len(), 1);
        let mut cut = whole.clone();
        let cfg = CoreConfig::default().regions;
        let rule = cfg.dip_split();
        l.split_at_dips(&mut cut, Some(&img), &rule, |_, _| true);
        assert_eq!(cut.len(), 2, "the profile alone would cut it");
        let model = ClassifierModel::builtin();
        let f = Features::of_region(&whole[0], img.len());
        assert_eq!(model.classify(&f), TargetClass::Vehicle);
        assert_eq!(split(&img, w), whole);
    }

    /// A 3-wide body, 18 rows high, on a background of 100, with a shadow band (80, ratio
    /// 0.8) 2 rows high and 3 columns wider on each side at its foot.
    #[test]
    fn body_box_leaves_out_the_shadow_band() {
        let (w, h) = (12usize, 20usize);
        let mut cur = vec![100u8; w * h];
        let mut motion = vec![0u8; w * h];
        for y in 1..19 {
            for x in 5..8 {
                cur[y * w + x] = 30;
                motion[y * w + x] = 1;
            }
        }
        for y in 17..19 {
            for x in 2..11 {
                if !(5..8).contains(&x) {
                    cur[y * w + x] = 82;
                    motion[y * w + x] = 1;
                }
            }
        }
        let bg = vec![100u16 << 8; w * h];
        let r = Region {
            x0: 2,
            y0: 1,
            x1: 11,
            y1: 19,
            area: 0,
            perimeter: 0,
            cx: 0.0,
            cy: 0.0,
            support: 0,
        };
        let shadow = ShadowTest {
            ratio: (0.8 * 256.0) as i32,
            offset: 0,
        };
        // Trimmed to the body, keeping one shadow column each side (for the halo inset).
        let got = body_box(&r, &cur, &bg, &motion, w, shadow);
        assert_eq!(got, Some((4, 1, 9, 19)));
        // A darker band (ratio 0.6) is not shadow: the box stays.
        for y in 17..19 {
            for x in [2, 3, 4, 8, 9, 10] {
                cur[y * w + x] = 60;
            }
        }
        assert_eq!(body_box(&r, &cur, &bg, &motion, w, shadow), None);
    }

    /// A dark body (ratio 0.85 to the background, so every pixel passes the ratio test)
    /// is tall in every column: nothing is trimmed.
    #[test]
    fn dark_body_is_not_shadow() {
        let (w, h) = (8usize, 20usize);
        let cur = vec![85u8; w * h];
        let motion = vec![1u8; w * h];
        let bg = vec![100u16 << 8; w * h];
        let r = Region {
            x0: 0,
            y0: 0,
            x1: 8,
            y1: 20,
            area: 160,
            perimeter: 56,
            cx: 4.0,
            cy: 10.0,
            support: 0,
        };
        let shadow = ShadowTest {
            ratio: (0.8 * 256.0) as i32,
            offset: 0,
        };
        assert_eq!(body_box(&r, &cur, &bg, &motion, w, shadow), None);
    }

    proptest::proptest! {
        /// The column-by-column shadow trim is the whole-box scan's, on regions whose
        /// columns have foreground from random rows down, shadow and body pixels mixed.
        #[test]
        fn body_box_matches_reference(
            w in 1usize..24,
            h in 1usize..40,
            tops in proptest::collection::vec(0usize..48, 24),
            bits in proptest::collection::vec(proptest::bool::weighted(0.8), 24 * 40),
            kinds in proptest::collection::vec(0u8..4, 24 * 40),
            offset in -600i32..600,
        ) {
            // The region is the image less a one-pixel margin.
            let (iw, ih) = (w + 2, h + 2);
            let mut cur = vec![0u8; iw * ih];
            let mut motion = vec![0u8; iw * ih];
            let bg = vec![100u16 << 8; iw * ih];
            for y in 0..h {
                for (x, &top) in tops[..w].iter().enumerate() {
                    let i = (y + 1) * iw + x + 1;
                    let k = y * w + x;
                    motion[i] = u8::from(y >= top && bits[k]);
                    // Shadow (0.9 B), too dark (0.5 B), brighter, or the background.
                    cur[i] = [90, 50, 140, 100][usize::from(kinds[k])];
                }
            }
            let r = Region {
                x0: 1,
                y0: 1,
                x1: (w + 1) as u32,
                y1: (h + 1) as u32,
                area: 0,
                perimeter: 0,
                cx: 0.0,
                cy: 0.0,
                support: 0,
            };
            let shadow = ShadowTest { ratio: (0.8 * 256.0) as i32, offset };
            proptest::prop_assert_eq!(
                body_box(&r, &cur, &bg, &motion, iw, shadow),
                body_box_reference(&r, &cur, &bg, &motion, iw, shadow)
            );
        }
    }
}
