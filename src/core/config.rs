//! Every parameter of the core: the `[core]` section of `config/vigil.toml`.
//!
//! Sizes that depend on the camera are given as shares of the frame width (gates, travel),
//! so one config works at 320x240 and at 1920x1080; only `regions.min_area` is in pixels,
//! because the paper's limit (targets under 5x5 pixels are temporally unstable) is one of
//! pixels on target, not of scene geometry.

use serde::{Deserialize, Serialize};

/// Which pipeline runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The paper as written: two-frame differencing, motion regions straight from the
    /// difference image, no background model.
    Paper,
    /// vigil's default: three-frame differencing gating an adaptive background model
    /// (Collins et al. 2000), so regions cover whole objects and a stopped car stays in
    /// the motion image; plus motion support and minimum travel rules.
    #[default]
    Vigil,
}

/// `"auto"` in TOML.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Auto {
    Auto,
}

/// The differencing threshold T: a fixed number of grey levels, or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number of grey levels, or \"auto\"")]
pub enum Threshold {
    Fixed(f32),
    Auto(Auto),
}

impl Default for Threshold {
    fn default() -> Self {
        Threshold::Auto(Auto::Auto)
    }
}

/// An ignore zone in pixels (e.g. an on-screen clock): no motion is detected inside it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    pub left: u32,
    pub top: u32,
    pub width: u32,
    pub height: u32,
}

/// Temporal differencing (§2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DifferenceConfig {
    /// Threshold T on the frame difference, in grey levels, or "auto" for T = k * sigma,
    /// sigma being the noise of the difference image estimated each frame from its median
    /// absolute value (sigma = 1.4826 * median |I(n) - I(n-1)|) and smoothed over time.
    pub threshold: Threshold,
    /// k in T = k * sigma (auto threshold).
    pub k: f32,
    /// Lowest T the auto threshold may choose (grey levels). Compressed video has blocky,
    /// spatially correlated noise that the median underestimates, so k * sigma alone is too
    /// low there. (vigil mode differences smoothed frames, whose noise is a third: its
    /// default floor is 4; paper mode's is 8.)
    pub threshold_floor: f32,
    /// Weight of each frame's sigma estimate in its running average (0-1; 1 = no smoothing).
    pub sigma_smoothing: f32,
    /// Global change guard: when more than this share of the frame changes at once (light
    /// switch, IR cut filter, auto-exposure), the frame makes no motion regions, tracks hold
    /// their state and a lighting.change event is sent (0-1; 1 disables the guard).
    pub global_change_share: f32,
}

impl Default for DifferenceConfig {
    fn default() -> Self {
        DifferenceConfig {
            threshold: Threshold::default(),
            k: 3.0,
            threshold_floor: 4.0,
            sigma_smoothing: 0.1,
            global_change_share: 0.35,
        }
    }
}

/// The adaptive background model (vigil mode only; Collins et al. 2000).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackgroundConfig {
    /// Smooth frames with a 3x3 box filter before differencing: noise drops threefold, so
    /// thresholds can be low enough for low-contrast targets.
    pub smooth: bool,
    /// Learning rate of the background, per frame (0-1). Pixels that three-frame
    /// differencing marks as moving are not learnt.
    pub learning_rate: f32,
    /// k in T_b = k * sensor sigma, the threshold on |I(n) - B(n)|.
    pub k: f32,
    /// Lowest background threshold T_b (grey levels).
    pub threshold_floor: f32,
    /// Do not learn the background inside the boxes of tracked targets, so a target that
    /// stops (a parked car) stays in the motion image instead of fading into the background.
    pub freeze_tracked: bool,
    /// A tracked target not seen moving (no moving region matched) for longer than this
    /// (frames), unless it has stopped and is matched well where it stands, is learnt into
    /// the background after all (0 = freeze for as long as it is tracked).
    pub max_freeze_frames: u32,
    /// A foreground pixel that has not moved (three-frame differencing) for this many
    /// frames running is learnt at once, even inside a region with motion in it (0-255;
    /// 0 disables; docs/core.md, rule 30). A ghost joined to moving targets (people in
    /// view when the background was started, a trail behind dense traffic) is otherwise
    /// never learnt, since the region it belongs to moves. A target's own uniform middle
    /// is still for as long as it takes to cross it; tracked targets' boxes are kept out.
    pub stale_frames: u32,
    /// Remove a global brightness offset (the median of I - B) before thresholding, so a
    /// slow illumination change is not motion.
    pub compensate_offset: bool,
    /// Cast shadows: a foreground pixel darker than the background by a factor between
    /// this and 1 (I - offset in [ratio * B, B)) looks like shadow on the ground. The box
    /// a target is tracked and reported with is that of its region's pixels that do not
    /// (a contact shadow widens a walker's box to twice its width). Classification still
    /// sees the whole region. 1 disables.
    pub shadow_ratio: f32,
}

impl Default for BackgroundConfig {
    fn default() -> Self {
        BackgroundConfig {
            smooth: true,
            learning_rate: 0.04,
            k: 4.0,
            threshold_floor: 5.0,
            freeze_tracked: true,
            max_freeze_frames: 45,
            stale_frames: 25,
            compensate_offset: true,
            shadow_ratio: 0.8,
        }
    }
}

/// Motion regions (§2): clean-up, connected components, area filter, ignore zones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegionsConfig {
    /// Size of the opening on the motion image (this many 3x3 erosions, then as many
    /// dilations; 0 = none): removes noise specks up to 2 x this many pixels across.
    pub open_iterations: u32,
    /// Size of the closing after the opening (this many 3x3 dilations, then as many
    /// erosions): fills gaps in a target up to 2 x this many pixels wide.
    pub close_iterations: u32,
    /// Regions with fewer pixels are noise (the paper: under 5x5 pixels targets are
    /// temporally unstable).
    pub min_area: u32,
    /// Ignore zones in pixels, e.g. `[{ left = 0, top = 0, width = 320, height = 24 }]`
    /// for an on-screen clock. A PGM mask can be set as well (`mask.file`).
    pub ignore: Vec<Rect>,
    /// Join regions stacked one on the other (vigil mode): their columns overlap by half
    /// the narrower one's width and the rows between them are at most this share of the
    /// joined height. A walker whose trousers are close to the ground's grey comes out as
    /// an upper and a lower region otherwise (0 disables).
    pub join_gap: f32,
    /// ...and at most this many rows apart (at close range people are often one above
    /// the other in the image; a larger gap joined them on tud-campus).
    pub join_max_rows: u32,
    /// ...but a region a reported walker's track holds is not joined to a taller region
    /// under it that is no person by its shape (height over width under
    /// `classify.entry_vehicle_aspect`): the walker stands behind a car.
    pub join_spares_walkers: bool,
    /// ...and a region no person by its shape is not joined to a narrower region under it
    /// that is at least as tall as wide and as tall as it (rule 57): the walker stands in
    /// front of a car farther off.
    pub join_spares_vehicles: bool,
    /// Split a region into people at the dips of its vertical projection (vigil mode;
    /// Haritaoglu et al., W4, 2000): people walking side by side are one region, joined by
    /// their contact shadows and feet. Runs of columns whose foreground count is at least
    /// `split_tall` x the region's height are bodies; two neighbouring bodies are split
    /// where the lowest column between them is at most this share of the lower body's
    /// peak count. Only when every piece is classified a person and the region is not
    /// classified a vehicle (a car's bonnet and cabin are not split; 0 disables).
    pub split_dip: f32,
    /// ...a column is part of a body at this share of the region's height (0-1).
    pub split_tall: f32,
    /// ...regions fewer rows high stay whole.
    pub split_min_height: u32,
    /// Split a region into people between the heads on its top (vigil mode; W4 finds
    /// heads on the silhouette's outline): people walking one behind the other overlap, so
    /// no column is free of them, but each head stands up from the region's top. A head is
    /// a peak of the region's top whose prominence (its height above the lowest top
    /// between it and the nearest peak as high, or the region's side) is at least this
    /// share of the region's height; the cut is at the lowest top between two heads. Only
    /// when every piece is classified a person (or is a slab: `head_slab_aspect`) and the
    /// region is not classified a vehicle (0 disables).
    pub head_prominence: f32,
    /// ...two heads are at least this share of the region's height apart (columns); of
    /// two nearer, the higher is the head.
    pub head_min_gap: f32,
    /// ...regions fewer rows high stay whole.
    pub head_min_height: u32,
    /// ...a piece that ID(x) calls clutter is still a person when it is at least this
    /// many times as tall as wide: the slab between two heads of people one behind the
    /// other is a person partly hidden, thinner for its height than any lone walker
    /// (docs/core.md, rule 53; 0: every piece must be classified a person).
    pub head_slab_aspect: f32,
    /// ...of a region at least this many rows high: in a shorter one a head is a few
    /// pixels, and two walkers crossing, split into slabs as they pass, swap their tracks.
    pub head_slab_min_height: u32,
    /// Cut the static foreground from the sides of a moving region (vigil mode): columns
    /// at a side with no moving pixel, at least this many of them, that look more like the
    /// ground beyond them than like the moving piece. A walker in view when the background
    /// was first learnt leaves a ghost where it stood, joined to it until it has walked
    /// clear; the uniform back of a car, of which only the front moves, looks like the car
    /// and stays. The cut side is learnt as a ghost unless a track holds it. 0 turns it
    /// off (docs/core.md, rule 16).
    pub static_min_width: u32,
    /// ...and at least this share of the moving columns' span (0-1).
    pub static_min_share: f32,
    /// ...columns past the outermost moving pixel kept with the moving piece (the 3x3
    /// smoothing's halo).
    pub static_margin: u32,
    /// ...not before the background has learnt this many frames since it was started or
    /// relearnt (a light switch): until then it is mostly the running mean of the first
    /// frames, a target in view then is smeared into it, and a side's look is no guide.
    pub static_warmup: u32,
    /// ...and after a relearn (a light switch) this many: the tracks then already hold
    /// the targets in view, and their boxes are kept out of what the background learns, so
    /// what stands beside a moving target is soon its ghost (docs/core.md, rule 16).
    pub static_warmup_relearn: u32,
}

impl RegionsConfig {
    /// The split of regions into people side by side, as these keys set it.
    pub fn dip_split(&self) -> super::regions::DipSplit {
        super::regions::DipSplit {
            tall: self.split_tall,
            dip: self.split_dip,
            min_height: self.split_min_height,
        }
    }

    /// The split of regions into people one behind the other, as these keys set it.
    pub fn head_split(&self) -> super::regions::HeadSplit {
        super::regions::HeadSplit {
            prominence: self.head_prominence,
            min_gap: self.head_min_gap,
            min_height: self.head_min_height,
        }
    }

    /// The cut of static sides from moving regions, as these keys set it.
    pub fn static_split(&self) -> super::regions::StaticSplit {
        super::regions::StaticSplit {
            margin: self.static_margin,
            min_width: self.static_min_width,
            min_share: self.static_min_share,
        }
    }
}

impl Default for RegionsConfig {
    fn default() -> Self {
        RegionsConfig {
            open_iterations: 0,
            close_iterations: 1,
            min_area: 25,
            ignore: Vec::new(),
            join_gap: 0.25,
            join_max_rows: 6,
            join_spares_walkers: true,
            join_spares_vehicles: true,
            split_dip: 0.35,
            split_tall: 0.5,
            split_min_height: 12,
            head_prominence: 0.16,
            head_min_gap: 0.15,
            head_min_height: 24,
            head_slab_aspect: 2.5,
            head_slab_min_height: 40,
            static_min_width: 4,
            static_min_share: 0.25,
            static_margin: 1,
            static_warmup: 12,
            static_warmup_relearn: 6,
        }
    }
}

/// Classification with temporal consistency (§3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClassifyConfig {
    /// t_class: frames a potential target must persist before its class histogram's peak
    /// classifies it.
    pub t_class: u32,
    /// Mutual proximity gate: a previous potential target and a current motion region match
    /// only when their centroids are closer than this share of the frame width (or than
    /// half the region's bounding-box diagonal, if larger).
    pub gate: f32,
    /// Minimum distance a potential target's centroid must travel, as a share of the frame
    /// width, before it is classified: swaying foliage persists but does not go anywhere
    /// (vigil mode only; 0 disables).
    pub min_travel: f32,
    /// A potential target need travel only this times the longest side of its region when
    /// that is less than `min_travel` (but at least `min_travel_floor`): a target moves by
    /// its own size, and a distant walker 12 px tall at half a pixel a frame was held back
    /// for many frames by a distance set by the frame's width (vigil mode only; 0 leaves
    /// `min_travel_floor`).
    pub min_travel_size: f32,
    /// The least distance, as a share of the frame width, `min_travel_size` may bring the
    /// travel a potential target needs down to: pixel jitter does not shrink with the
    /// target (vigil mode only; at `min_travel` or above, `min_travel` alone counts).
    pub min_travel_floor: f32,
    /// A potential target whose region is cut by the left or right border, and by neither
    /// the top nor the bottom, travels by its inner edge too: a target coming into view
    /// grows from the border, so its centroid moves at half its pace while its inner edge
    /// keeps it, and `min_travel` held its class back (vigil mode only).
    pub entry_edge_travel: bool,
    /// Least straightness (distance from the start over path length, 0-1) of a potential
    /// target when it is classified: swaying foliage goes back and forth (vigil mode only).
    pub min_straightness: f32,
    /// A motion region cut by the left or right image border (a target entering or
    /// leaving) votes vehicle when its visible height over width is below this: the cut
    /// only narrows a region, so one already this wide for its height is no person. Other
    /// cut regions do not vote (vigil mode only; 0 disables).
    pub entry_vehicle_aspect: f32,
    /// Rule 36: a region entering at a side votes vehicle when its inner edge came this
    /// many times its height inward since the last frame (0 disables).
    pub entry_vehicle_growth: f32,
    /// Rule 36: the least height of such a region, as a share of the frame's height.
    pub entry_growth_min_height: f32,
    /// ...and when it is at least this share of the image height tall: a walker's feet
    /// and contact shadow, cut off from its upper body as it enters, are as wide and flat
    /// as a car (12 rows at 240; vigil mode only).
    pub entry_vehicle_min_height: f32,
    /// ...and a region cut by the left or right border votes person when its visible
    /// height over width is at least this and ID(x) calls it a person: a walker coming
    /// into view is a tall slice from the first columns, so its history starts while it
    /// enters (vigil mode only; 0 disables).
    pub entry_person_aspect: f32,
    /// Rule 55: a potential target whose region comes into view fast (rule 36's evidence,
    /// two frames running), cut by one side border, not both, and whose histogram's peak
    /// is `vehicle` is classified once it has persisted this many frames rather than
    /// `t_class`, when the clutter map is past its warm-up or the region's inner edge came
    /// in by at least the width it was first seen with (vigil mode only; 0 disables, else
    /// at least 2).
    pub entry_vehicle_t_class: u32,
    /// A motion region in view that ID(x) calls clutter votes vehicle when its height over
    /// width is below this, it covers at least `wide_vehicle_min_area` of the frame and is
    /// at least `entry_vehicle_min_height` tall: a fast car's region is ragged (its
    /// dispersedness far beyond the vehicle model's), and no single person is so wide (a
    /// group walking abreast can be; vigil mode only; 0 disables).
    pub wide_vehicle_aspect: f32,
    /// ...the least share of the frame such a region covers (0-1).
    pub wide_vehicle_min_area: f32,
    /// A potential target whose motion region grows or shrinks by more than this factor
    /// from one frame to the next is another object now (two merged, or one split off):
    /// its class histogram, age and travel start again (vigil mode only; 0 disables).
    pub max_area_change: f32,
    /// Rule 44: a potential target coming into view (its region cut by one image border
    /// now and on the last frame, and larger now) keeps its history however fast its
    /// region grows: a car's nose 9 px into view doubles its area every frame, and
    /// restarting it there held its class back by a frame or two (vigil mode only).
    pub entering_keeps_history: bool,
    /// A potential target whose region's centroid moves further in a frame than this many
    /// times the larger side of its boxes (then and now) is another object: its history
    /// starts again (vigil mode only; 0 disables).
    pub max_jump: f32,
    /// The clutter map (vigil mode): a potential target classified where at least this
    /// many transient regions (potential targets dropped after a frame or a few, §3.1) were
    /// dropped lately becomes a tentative track, announced only once it has gone
    /// `clutter_reach` and out of the clutter. Swaying foliage drops transients over and
    /// over in the same place; targets rarely do (0 disables).
    pub clutter_level: f32,
    /// Frames after which a transient counts half in the clutter map (its memory).
    pub clutter_half_life: f32,
    /// Rule 56: a potential target that has persisted this many frames, was voted `other`
    /// on at least half of them, and goes nowhere (its straightness under
    /// `min_straightness`) counts in the clutter map every frame, as a transient does. A
    /// swaying crown's fragments merge into one large region that persists, so temporal
    /// consistency never drops it and the map never learnt where it lives; a fragment a
    /// gust breaks off its edge was then born where the map saw nothing. Traffic merged
    /// into one region persists too, but for fewer frames, and often unvoted (vigil mode
    /// only; 0 disables).
    pub clutter_persistent_frames: u32,
    /// Frames the clutter map learns before it can tell clutter from a quiet place: a
    /// target classified sooner is tentative.
    pub clutter_warmup: u32,
    /// Distance a tentative track must go from where it was made, as a share of the image
    /// width, before it is announced.
    pub clutter_reach: f32,
    /// Distance, as a share of the image width, a tentative track made during
    /// `clutter_warmup` where the young map saw no clutter must go before it is announced
    /// (once the warm-up is over and the map still sees none there). A target in view when
    /// the camera starts is no more likely foliage than one that comes later; its track
    /// waited only for the map (0: none).
    pub clutter_warmup_reach: f32,
    /// A vehicle promoted during `clutter_warmup` while coming into view fast (rule 36's
    /// evidence, two frames running) is announced at once where the young map saw no
    /// clutter (rule 38): a crown's fragments neither vote vehicle nor grow from a side
    /// border that fast, and a car crossing the view is gone before the warm-up ends.
    pub warmup_entering_vehicles: bool,
    /// Rule 45: a track made during the clutter map's warm-up, where the young map saw no
    /// clutter, is announced before the warm-up ends once it has gone
    /// `clutter_warmup_reach` from where it was made and each of its last this many steps
    /// moved at least `tracking.stop_speed` along their way: a walker in view from the
    /// first frame goes steadily, a fragment of foliage whose box jumped once does not
    /// (vigil mode only; 0 disables).
    pub warmup_steady_steps: usize,
}

impl ClassifyConfig {
    /// The clutter map's per-frame decay factor, from its half-life.
    pub fn clutter_keep(&self) -> f32 {
        0.5f32.powf(1.0 / self.clutter_half_life)
    }
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        ClassifyConfig {
            t_class: 4,
            gate: 0.08,
            min_travel: 0.02,
            min_travel_size: 0.1,
            min_travel_floor: 0.015,
            entry_edge_travel: true,
            min_straightness: 0.4,
            entry_vehicle_aspect: 0.75,
            entry_vehicle_growth: 0.1,
            entry_growth_min_height: 0.1,
            wide_vehicle_aspect: 0.6,
            wide_vehicle_min_area: 0.027,
            entry_vehicle_min_height: 0.05,
            entry_person_aspect: 2.0,
            entry_vehicle_t_class: 2,
            max_area_change: 2.0,
            entering_keeps_history: true,
            max_jump: 0.5,
            clutter_level: 2.0,
            clutter_half_life: 34.0,
            clutter_persistent_frames: 60,
            clutter_warmup: 15,
            clutter_reach: 0.03,
            clutter_warmup_reach: 0.015,
            warmup_entering_vehicles: true,
            warmup_steady_steps: 4,
        }
    }
}

/// Motion-guided template tracking (§4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingConfig {
    /// alpha of the IIR template update R(n) = alpha*I(n) + (1-alpha)*R(n-1), applied where
    /// the motion image is set (0-1).
    pub alpha: f32,
    /// A match is good when its normalised cross-correlation reaches this (-1 to 1).
    pub ncc_min: f32,
    /// Search window around each candidate position, in template samples (+-).
    pub search_radius: u32,
    /// Candidate motion regions are those whose centroid lies within this many box
    /// diagonals of the target's predicted centre (plus its speed and 2 px): a whole
    /// diagonal reached a walker passing the other way, whose region then won.
    pub candidate_gate: f32,
    /// Of the candidate regions, the one whose match scores best less this weight x the
    /// match's distance from where the velocity predicts the template, in gates, is a
    /// person's track's best region (vigil mode; 0: the score alone; docs/core.md, rule
    /// 31). Two walkers crossing make regions of the same look, and a template mixed with
    /// the other's during the crossing may score best on the other's region, behind it.
    pub prediction_weight: f32,
    /// A target without a good match for this many frames is lost.
    pub lost_after: u32,
    /// A target without motion support for this many frames is lost, so R(0) on static
    /// background cannot keep a track alive forever. Support is a matched motion region
    /// that moves (three-frame differencing), or, for a target that has stopped, a good
    /// match where it stands (vigil mode only; 0 disables).
    pub motion_support_frames: u32,
    /// A target that has not moved (no region of it moving by three-frame differencing)
    /// for this many frames is lost and its pixels learnt into the background: a parked
    /// car stops being a target (vigil mode only; 0 disables).
    pub max_still_frames: u32,
    /// Motion cropping (§4.0.1): drop the trailing strip the target has just uncovered from
    /// the template and the reported box, using the velocity from the centroid change.
    pub motion_crop: bool,
    /// Templates are sampled to at most this many samples on their longer side (cost of
    /// one correlation is bounded whatever the target's size).
    pub template_max_side: u32,
    /// Below this speed (px/frame) a target counts as standing still.
    pub stop_speed: f32,
    /// Frames below `stop_speed` before a target.stopped event.
    pub stop_frames: u32,
    /// Pixels the reported box is shrunk by at its left and right in vigil mode with
    /// smoothing: the 3x3 smoothing spreads a target's motion region about a pixel past its
    /// edges.
    pub report_inset: f32,
    /// Pixels the reported box is shrunk by at its top (vigil mode with smoothing): the top
    /// of an upright target is narrow (a head), which the smoothing dilutes rather than
    /// spreads, so it has no halo.
    pub report_inset_top: f32,
    /// Pixels the reported box is shrunk by at its bottom (vigil mode with smoothing): the
    /// halo, and the contact shadow under the feet or wheels.
    pub report_inset_bottom: f32,
    /// A target tracked for `min_reach_frames` whose centre has not got `min_reach` x the
    /// image width from where it was first tracked, and that has not stopped, is lost:
    /// fragments of swaying foliage stay in place. Checked again every `min_reach_frames`,
    /// against where the centre was at the check before (vigil mode only; 0 frames
    /// disables).
    pub min_reach_frames: u32,
    /// See `min_reach_frames` (share of the image width).
    pub min_reach: f32,
    /// A person who stops is kept by a good match where they stand, as a stopped vehicle
    /// is (vigil mode). Off by default: a ghost left where a walker was learnt into the
    /// background correlates with itself and kept person tracks on nothing; a person
    /// standing still is kept while their region has moving pixels.
    pub park_people: bool,
    /// A track whose template matched where it was (no region) takes the box of a moving
    /// region around that match that votes its class, whatever its size, if the region is
    /// at most this many times the largest box the track has had (vigil mode; 0
    /// disables): a walker split at the waist for a few frames grows back to whole.
    pub regrow_max: f32,
    /// Frames with a good match over which the memory of that largest box halves, so a
    /// track that was once merged with a neighbour does not grow over it later.
    pub regrow_half_life: f32,
    /// A track whose template matched where it was (no region) takes the box of the
    /// largest moving region inside that match that votes its class and covers at least
    /// this share of it (vigil mode; 0 disables): a track trained on a walker and the
    /// walker's ghost shrinks to the walker once the two have parted.
    pub shrink_min_share: f32,
    /// ...once that has held for this many frames running (at least 1).
    pub shrink_frames: u32,
    /// A track that matched where it was (no region) claims the region under its
    /// template's centre (vigil mode): a target whose region merged with it (two walkers
    /// crossing) then shares that region and keeps its own box instead of taking the
    /// merged one.
    pub coasting_claims: bool,
    /// A track that matched a region whose box is at least its template's size, with the
    /// template's best place off the box's centre by more than this share of the
    /// template's side, is trained again on the region's box (vigil mode; 0 disables):
    /// a template that learnt the pole a walker passed behind stays on the pole while the
    /// box follows the walker, and a search from the pole climbs it once the walker's
    /// region is too hidden to match.
    pub reanchor_offset: f32,
    /// A track whose template matched where it was (no region) takes the box of a moving
    /// region of its class that overlaps the matched box at this IoU or more, is within
    /// 1.5 times its area and is the only region centred in it (vigil mode; 0 disables):
    /// a template that slid a few pixels off its walker follows the walker again.
    pub slide_min_iou: f32,
    /// A candidate motion region of which less than this share of the most-moving
    /// candidate's share of pixels is moving is no candidate (vigil mode; 0 disables):
    /// the ghost a light switch leaves where a walker stood looks like the walker's
    /// template, but only the walker moves.
    pub ghost_share: f32,
    /// A human track's template is also searched inside each candidate region larger
    /// than it, where the velocity predicts it (vigil mode): a track born on a piece of a
    /// walker (its torso) follows the walker's whole region.
    pub part_search: bool,
    /// A human track whose template matched inside a moving region that votes person,
    /// holds the match, has no other track in it and is 2.5 to this many times the track's
    /// box takes the region's box (vigil mode; 0 disables): the piece grows to the walker.
    /// A vehicle track that matched no region grows so, up to this many times its box,
    /// to a moving region wider than tall that votes vehicle (rule 37); one that matched
    /// such a region, holding the match's centre and half its area, takes its box (rule 41).
    pub part_growth: f32,
    /// A vehicle track's template is also searched, in each candidate region shorter
    /// than it along a side, where it covers the region nearest where the velocity
    /// predicts it (vigil mode): a car leaving the image, whose region is only its part
    /// still in view, is matched on that region.
    pub cover_search: bool,
    /// A track leaving through an image border (moving out, over a tenth of its box
    /// beyond it) whose match would move its template back inward by more than this many
    /// px is lost: it has left (vigil mode; 0 disables). The template's pixels outside
    /// the image do not score, and whatever moves at the border (a car entering) then
    /// outscores the last of them.
    pub exit_turn: f32,
    /// A person track whose region is shorter than `1 - keep_height` times the tallest
    /// box the track has taken from a region lately (fading as `regrow_half_life` says),
    /// with its bottom where the track's box, itself not that short, had its bottom,
    /// keeps its feet and that height (rule 39; vigil mode; 0 disables): a slow, distant
    /// walker's upper body barely changes from one frame to the next, and its region is
    /// often its legs alone.
    pub keep_height: f32,
    /// Rule 58: a person track whose matched region is the top of the template's box,
    /// [`HIDDEN_MIN_RATIO`](super::track::HIDDEN_MIN_RATIO) of the track's box or more
    /// (smaller than a region it otherwise takes), takes the region's box when the
    /// template's rows under the region differ from the image there by more than
    /// [`HIDDEN_ERROR_FACTOR`](super::track::HIDDEN_ERROR_FACTOR) times its rows in the
    /// region, plus [`HIDDEN_ERROR_MARGIN`](super::track::HIDDEN_ERROR_MARGIN) grey
    /// levels (vigil mode): the walker's lower part is hidden behind something standing
    /// in front of it (a parked car), and its box is its part in view.
    pub hidden_lower_part: bool,
    /// A track whose matched region a track of another class claims too (a car passing
    /// a walker) does not update its template that frame (rule 40; vigil mode): the IIR
    /// update would mix the car into the walker's template, and the walker's track would
    /// follow the car out of the merge.
    pub hold_mixed_template: bool,
    /// Two tracks of one class whose boxes are centred in one motion region no more than
    /// `twin_max_growth` times the larger box, and that move alike, are twins on one
    /// target; after this many frames running, the one whose box fits the region worse
    /// is dropped (rule 42; vigil mode; 0 disables). Two walkers crossing make one
    /// region, and the track whose template took in both can come out of the crossing on
    /// the other walker's back: neither takes the region's box while both claim it.
    pub twin_frames: u32,
    /// How much larger than the larger of two twins' boxes their region's box may be
    /// (rule 42; at least 1): two targets side by side make a region about twice a box.
    pub twin_max_growth: f32,
    /// A track whose template matched nowhere at `ncc_min` this frame takes the one moving
    /// region that votes its class, overlaps the box its velocity predicts at this IoU or
    /// more, and is 0.6 to 1.6 times its box, unless another track's box holds the
    /// region's centre; its template is held that frame (rule 43; vigil mode; 0 disables).
    /// A walker's stride changes its look faster than the template follows.
    pub lone_region_iou: f32,
    /// A person track whose template matched where it was, while a moving region that
    /// votes vehicle stood alone inside the matched box on this many frames running and
    /// the track moved at `shed_speed` x its box height a frame or more, takes that
    /// region's box and starts its class histogram again from those frames (rule 46;
    /// vigil mode; 0 disables). A car that came into view beside a walker was one region
    /// with the walker, voted person, and its track kept the pair's box after the two
    /// parted.
    pub shed_frames: u32,
    /// How fast, in its box's heights a frame, a person track must move for rule 46 (at
    /// least 0): a walker's legs, wider than tall, vote vehicle too, but a walker moves
    /// about 0.05 x its height a frame at 15 frames/s and a car several times that.
    pub shed_speed: f32,
    /// A track leaving through the left or right border (its box reaching it, its
    /// velocity mostly out through it, its centre come that way since it was first
    /// tracked) takes the moving region at that border inside its box, the target's part
    /// still in view, whatever the region votes or the template scores, and is lost on
    /// the first frame after that with no such part left (rule 47; vigil mode). A car's
    /// part still in view is too narrow for its height and votes `other`; the track kept
    /// the whole car's box, drifting out of view, and was lost while a third of the car
    /// was in view. Not the top or the bottom: a road's far end is a band of traffic that
    /// moves on every frame, and a track leaving there never ended.
    pub exit_regions: bool,
    /// A track coming into view at the left or right border (its box reaching it, its
    /// velocity pointing inward) whose template matched no region takes the moving region
    /// cut by that border that holds its match's centre and is larger than its box: the
    /// part of the target now in view, whatever it votes (rule 54; vigil mode).
    pub entry_regions: bool,
    /// A person track moving over 0.5 px a frame whose best match where it was (R_n(0))
    /// or where its velocity puts it would move its template back, against that velocity,
    /// by more than this many px takes its best region's match instead, when that scores
    /// `ncc_min` (rule 50; vigil mode; 0 disables). A walker's template holds the
    /// background around a figure a few px wide, and behind it a wall's pattern can
    /// match as well as the walker: the template stepped back onto it, away from the
    /// walker, and the track lost the walker for frames at a time.
    pub step_back: f32,
    /// A reported target lost inside the image is kept this many frames (rule 51; vigil
    /// mode; 0 disables): a potential target of its class promoted where it would be by
    /// now, at its pace, takes its id back, and its `target.lost` is sent only when the
    /// frames are over with no such target. A walker passing behind another, or a car
    /// behind a bus, was lost for a few frames and came back under a new id.
    pub relink_frames: u32,
    /// ...where it would be: within this many times its box's longer side, plus half a
    /// px per frame since it was lost, of where its last velocity puts it (box sides).
    pub relink_gate: f32,
    /// A potential target that would take a lost target's id back (rule 51) is
    /// classified after this many frames, not `t_class`, and need not travel
    /// `min_travel`: it is that target seen again (rule 52; 0 disables).
    pub relink_t_class: u32,
}

impl TrackingConfig {
    /// The fading factor of a track's largest box per frame with a good match, from its
    /// half-life.
    pub fn regrow_keep(&self) -> f32 {
        0.5f32.powf(1.0 / self.regrow_half_life)
    }
}

impl Default for TrackingConfig {
    fn default() -> Self {
        TrackingConfig {
            alpha: 0.25,
            ncc_min: 0.5,
            search_radius: 2,
            candidate_gate: 0.7,
            prediction_weight: 0.4,
            lost_after: 8,
            motion_support_frames: 20,
            max_still_frames: 150,
            motion_crop: true,
            template_max_side: 24,
            stop_speed: 0.3,
            stop_frames: 10,
            report_inset: 1.0,
            report_inset_top: 0.0,
            report_inset_bottom: 2.0,
            min_reach_frames: 24,
            min_reach: 0.02,
            park_people: false,
            regrow_max: 1.2,
            regrow_half_life: 34.0,
            shrink_min_share: 0.4,
            shrink_frames: 3,
            coasting_claims: true,
            reanchor_offset: 0.15,
            slide_min_iou: 0.3,
            ghost_share: 0.33,
            part_search: true,
            part_growth: 6.0,
            cover_search: true,
            exit_turn: 2.0,
            keep_height: 0.15,
            hidden_lower_part: true,
            hold_mixed_template: true,
            twin_frames: 5,
            twin_max_growth: 1.3,
            lone_region_iou: 0.5,
            shed_frames: 3,
            shed_speed: 0.1,
            exit_regions: true,
            entry_regions: true,
            step_back: 2.0,
            relink_frames: 15,
            relink_gate: 2.0,
            relink_t_class: 3,
        }
    }
}

/// Every parameter of the core, as the `[core]` section of `config/vigil.toml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoreConfig {
    /// "vigil" (default: three-frame differencing with a background model) or "paper"
    /// (the 1998 method as written).
    pub mode: Mode,
    /// Temporal differencing (§2).
    pub difference: DifferenceConfig,
    /// Adaptive background (vigil mode).
    pub background: BackgroundConfig,
    /// Motion regions (§2).
    pub regions: RegionsConfig,
    /// Classification with temporal consistency (§3).
    pub classify: ClassifyConfig,
    /// Template tracking (§4).
    pub tracking: TrackingConfig,
}

impl CoreConfig {
    /// The paper's method as written: two-frame differencing, no background model, no
    /// motion-support or travel rules.
    pub fn paper() -> Self {
        CoreConfig {
            mode: Mode::Paper,
            difference: DifferenceConfig {
                threshold_floor: 8.0,
                ..DifferenceConfig::default()
            },
            // t_class 6: vigil mode's 4 was tuned with its own rules; paper mode keeps the
            // value its side-by-side rows were measured with.
            classify: ClassifyConfig {
                t_class: 6,
                min_travel: 0.0,
                ..ClassifyConfig::default()
            },
            // candidate_gate 1.0: vigil mode's 0.7 was tuned with rule 22; paper mode keeps
            // the gate its rows were measured with.
            tracking: TrackingConfig {
                motion_support_frames: 0,
                candidate_gate: 1.0,
                ..TrackingConfig::default()
            },
            ..CoreConfig::default()
        }
    }

    /// Every invalid value, each as `key.path: what is wrong` (paths relative to `[core]`).
    pub fn validate(&self) -> Vec<String> {
        let mut errs = Vec::new();
        let mut check = |ok: bool, key: &str, what: &str| {
            if !ok {
                errs.push(format!("{key}: {what}"));
            }
        };
        let unit = |v: f32| (0.0..=1.0).contains(&v);
        let d = &self.difference;
        if let Threshold::Fixed(t) = d.threshold {
            check(
                t.is_finite() && t > 0.0 && t < 256.0,
                "difference.threshold",
                "must be \"auto\" or a number of grey levels above 0 and below 256",
            );
        }
        check(
            d.k.is_finite() && d.k > 0.0,
            "difference.k",
            "must be above 0",
        );
        check(
            d.threshold_floor.is_finite() && (0.0..256.0).contains(&d.threshold_floor),
            "difference.threshold_floor",
            "must be 0 to 255",
        );
        check(
            unit(d.sigma_smoothing) && d.sigma_smoothing > 0.0,
            "difference.sigma_smoothing",
            "must be above 0 and at most 1",
        );
        check(
            unit(d.global_change_share) && d.global_change_share > 0.0,
            "difference.global_change_share",
            "must be above 0 and at most 1",
        );
        let b = &self.background;
        check(
            unit(b.learning_rate) && b.learning_rate > 0.0,
            "background.learning_rate",
            "must be above 0 and at most 1",
        );
        check(
            b.k.is_finite() && b.k > 0.0,
            "background.k",
            "must be above 0",
        );
        check(
            b.threshold_floor.is_finite() && (0.0..256.0).contains(&b.threshold_floor),
            "background.threshold_floor",
            "must be 0 to 255",
        );
        check(
            b.stale_frames <= 255,
            "background.stale_frames",
            "must be 0 to 255",
        );
        check(
            unit(b.shadow_ratio),
            "background.shadow_ratio",
            "must be 0 to 1",
        );
        let r = &self.regions;
        check(
            r.open_iterations <= 8,
            "regions.open_iterations",
            "must be 0 to 8",
        );
        check(
            r.close_iterations <= 8,
            "regions.close_iterations",
            "must be 0 to 8",
        );
        check(
            r.min_area >= 1,
            "regions.min_area",
            "must be at least 1 pixel",
        );
        check(unit(r.join_gap), "regions.join_gap", "must be 0 to 1");
        check(unit(r.split_dip), "regions.split_dip", "must be 0 to 1");
        check(unit(r.split_tall), "regions.split_tall", "must be 0 to 1");
        check(
            unit(r.head_prominence),
            "regions.head_prominence",
            "must be 0 to 1",
        );
        check(
            unit(r.head_min_gap),
            "regions.head_min_gap",
            "must be 0 to 1",
        );
        check(
            r.head_slab_aspect >= 0.0,
            "regions.head_slab_aspect",
            "must be 0 or more",
        );
        check(
            unit(r.static_min_share),
            "regions.static_min_share",
            "must be 0 to 1",
        );
        for (i, z) in r.ignore.iter().enumerate() {
            check(
                z.width > 0 && z.height > 0,
                &format!("regions.ignore[{i}]"),
                "width and height must be above 0",
            );
        }
        let c = &self.classify;
        check(
            c.t_class >= 1,
            "classify.t_class",
            "must be at least 1 frame",
        );
        check(
            c.gate.is_finite() && c.gate > 0.0 && c.gate <= 1.0,
            "classify.gate",
            "must be above 0 and at most 1 (share of the frame width)",
        );
        check(
            unit(c.min_travel),
            "classify.min_travel",
            "must be 0 to 1 (share of the frame width)",
        );
        check(
            c.min_travel_size.is_finite() && c.min_travel_size >= 0.0,
            "classify.min_travel_size",
            "must be 0 or more (share of the region's longest side)",
        );
        check(
            unit(c.min_travel_floor),
            "classify.min_travel_floor",
            "must be 0 to 1 (share of the frame width)",
        );
        check(
            c.clutter_level.is_finite() && c.clutter_level >= 0.0,
            "classify.clutter_level",
            "must be at least 0 (0 disables)",
        );
        check(
            c.clutter_half_life.is_finite() && c.clutter_half_life >= 1.0,
            "classify.clutter_half_life",
            "must be at least 1 frame",
        );
        check(
            unit(c.clutter_reach),
            "classify.clutter_reach",
            "must be 0 to 1 (share of the image width)",
        );
        check(
            unit(c.clutter_warmup_reach),
            "classify.clutter_warmup_reach",
            "must be 0 to 1 (share of the image width)",
        );
        let t = &self.tracking;
        check(
            unit(t.alpha) && t.alpha > 0.0,
            "tracking.alpha",
            "must be above 0 and at most 1",
        );
        check(
            t.ncc_min.is_finite() && (-1.0..=1.0).contains(&t.ncc_min),
            "tracking.ncc_min",
            "must be -1 to 1",
        );
        check(
            t.search_radius <= 16,
            "tracking.search_radius",
            "must be 0 to 16",
        );
        check(
            t.candidate_gate.is_finite() && t.candidate_gate > 0.0,
            "tracking.candidate_gate",
            "must be above 0",
        );
        check(
            t.prediction_weight.is_finite() && t.prediction_weight >= 0.0,
            "tracking.prediction_weight",
            "must be 0 or above",
        );
        check(
            t.lost_after >= 1,
            "tracking.lost_after",
            "must be at least 1 frame",
        );
        check(
            (4..=128).contains(&t.template_max_side),
            "tracking.template_max_side",
            "must be 4 to 128",
        );
        check(
            t.stop_speed.is_finite() && t.stop_speed >= 0.0,
            "tracking.stop_speed",
            "must be at least 0",
        );
        check(
            unit(self.classify.min_straightness),
            "classify.min_straightness",
            "must be 0 to 1",
        );
        let g = self.classify.entry_vehicle_growth;
        check(
            g.is_finite() && (0.0..=2.0).contains(&g),
            "classify.entry_vehicle_growth",
            "must be 0 to 2 (share of the region's height per frame; 0 disables)",
        );
        check(
            unit(self.classify.entry_growth_min_height),
            "classify.entry_growth_min_height",
            "must be 0 to 1",
        );
        let e = self.classify.entry_vehicle_t_class;
        check(
            e != 1 && e <= 255,
            "classify.entry_vehicle_t_class",
            "must be 0 (off) or 2 to 255 (a region enters fast on its second frame at the earliest)",
        );
        let a = self.classify.entry_vehicle_aspect;
        check(
            a.is_finite() && (0.0..=2.0).contains(&a),
            "classify.entry_vehicle_aspect",
            "must be 0 to 2 (height over width; 0 disables)",
        );
        check(
            unit(self.classify.entry_vehicle_min_height),
            "classify.entry_vehicle_min_height",
            "must be 0 to 1 (a share of the image height)",
        );
        let a = self.classify.wide_vehicle_aspect;
        check(
            a.is_finite() && (0.0..=1.0).contains(&a),
            "classify.wide_vehicle_aspect",
            "must be 0 to 1 (height over width; 0 disables)",
        );
        check(
            unit(self.classify.wide_vehicle_min_area),
            "classify.wide_vehicle_min_area",
            "must be 0 to 1 (a share of the frame)",
        );
        let a = self.classify.entry_person_aspect;
        check(
            a == 0.0 || (a.is_finite() && a >= 1.0),
            "classify.entry_person_aspect",
            "must be 0 or at least 1 (height over width; 0 disables)",
        );
        let m = self.classify.max_area_change;
        check(
            m == 0.0 || (m.is_finite() && m > 1.0),
            "classify.max_area_change",
            "must be above 1 (a factor), or 0 to disable",
        );
        let j = self.classify.max_jump;
        check(
            j.is_finite() && j >= 0.0,
            "classify.max_jump",
            "must be 0 or more (a factor of the box's larger side; 0 disables)",
        );
        check(
            unit(t.min_reach),
            "tracking.min_reach",
            "must be 0 to 1 (a share of the image width)",
        );
        let g = t.regrow_max;
        check(
            g == 0.0 || (g.is_finite() && g >= 1.0),
            "tracking.regrow_max",
            "must be at least 1 (a factor), or 0 to disable",
        );
        check(
            unit(t.shrink_min_share),
            "tracking.shrink_min_share",
            "must be 0 to 1 (a share of the track's box), 0 disables",
        );
        check(
            t.shrink_frames >= 1,
            "tracking.shrink_frames",
            "must be at least 1 frame",
        );
        check(
            unit(t.slide_min_iou),
            "tracking.slide_min_iou",
            "must be 0 to 1 (an IoU), 0 disables",
        );
        check(
            unit(t.ghost_share),
            "tracking.ghost_share",
            "must be 0 to 1",
        );
        check(
            t.part_growth == 0.0 || (2.5..=100.0).contains(&t.part_growth),
            "tracking.part_growth",
            "must be 0 (off) or 2.5 to 100 (times the track's box)",
        );
        check(
            unit(t.keep_height) && t.keep_height < 1.0,
            "tracking.keep_height",
            "must be 0 (off) to below 1 (a share of the track's height)",
        );
        check(
            unit(t.lone_region_iou),
            "tracking.lone_region_iou",
            "must be 0 to 1 (an IoU), 0 disables",
        );
        check(
            t.shed_speed.is_finite() && t.shed_speed >= 0.0,
            "tracking.shed_speed",
            "must be 0 or more (box heights a frame)",
        );
        check(
            t.twin_max_growth.is_finite() && t.twin_max_growth >= 1.0,
            "tracking.twin_max_growth",
            "must be at least 1 (times the larger twin's box)",
        );
        check(
            t.exit_turn.is_finite() && t.exit_turn >= 0.0,
            "tracking.exit_turn",
            "must be 0 or more px (0 disables)",
        );
        check(
            t.step_back.is_finite() && t.step_back >= 0.0,
            "tracking.step_back",
            "must be 0 or more px (0 disables)",
        );
        check(
            t.relink_frames <= 1000,
            "tracking.relink_frames",
            "must be 0-1000 frames (0 disables)",
        );
        check(
            t.relink_gate.is_finite() && t.relink_gate > 0.0,
            "tracking.relink_gate",
            "must be more than 0 box sides",
        );
        check(
            t.relink_t_class <= 255,
            "tracking.relink_t_class",
            "must be 0-255 frames (0 disables)",
        );
        check(
            unit(t.reanchor_offset),
            "tracking.reanchor_offset",
            "must be 0 to 1 (a share of the template's side), 0 disables",
        );
        let h = t.regrow_half_life;
        check(
            h.is_finite() && h > 0.0,
            "tracking.regrow_half_life",
            "must be above 0 frames",
        );
        for (inset, key) in [
            (t.report_inset, "tracking.report_inset"),
            (t.report_inset_top, "tracking.report_inset_top"),
            (t.report_inset_bottom, "tracking.report_inset_bottom"),
        ] {
            check(
                inset.is_finite() && (0.0..=4.0).contains(&inset),
                key,
                "must be 0 to 4 pixels",
            );
        }
        errs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(CoreConfig::default().validate().is_empty());
        assert!(CoreConfig::paper().validate().is_empty());
    }

    #[test]
    fn threshold_reads_auto_or_number() {
        let c: CoreConfig = toml::from_str("[difference]\nthreshold = 12.5\n").unwrap();
        assert_eq!(c.difference.threshold, Threshold::Fixed(12.5));
        let c: CoreConfig = toml::from_str("[difference]\nthreshold = \"auto\"\n").unwrap();
        assert_eq!(c.difference.threshold, Threshold::default());
        assert!(toml::from_str::<CoreConfig>("[difference]\nthreshold = \"x\"\n").is_err());
    }

    #[test]
    fn unknown_key_is_an_error() {
        let err = toml::from_str::<CoreConfig>("[tracking]\nalfa = 0.2\n").unwrap_err();
        assert!(err.to_string().contains("alfa"), "{err}");
    }

    #[test]
    fn validate_names_every_bad_key() {
        let mut c = CoreConfig::default();
        c.difference.k = -1.0;
        c.tracking.alpha = 2.0;
        c.regions.ignore.push(Rect::default());
        let errs = c.validate();
        assert_eq!(errs.len(), 3, "{errs:?}");
        assert!(errs[0].starts_with("difference.k: "));
        assert!(errs[1].starts_with("regions.ignore[0]: "));
        assert!(errs[2].starts_with("tracking.alpha: "));
    }

    #[test]
    fn entry_vehicle_min_height_is_a_share_of_the_image() {
        let mut c = CoreConfig::default();
        c.classify.entry_vehicle_min_height = 1.5;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("classify.entry_vehicle_min_height: "));
        c.classify.entry_vehicle_min_height = 0.0;
        assert!(c.validate().is_empty());
    }

    #[test]
    fn entry_vehicle_t_class_is_0_or_at_least_2() {
        let mut c = CoreConfig::default();
        for (t, ok) in [(0, true), (1, false), (2, true), (255, true), (256, false)] {
            c.classify.entry_vehicle_t_class = t;
            let errs = c.validate();
            assert_eq!(errs.is_empty(), ok, "{t}: {errs:?}");
            if !ok {
                assert!(errs[0].starts_with("classify.entry_vehicle_t_class: "));
            }
        }
    }

    #[test]
    fn head_split_keys_are_checked() {
        let mut c = CoreConfig::default();
        c.regions.head_prominence = 1.5;
        c.regions.head_min_gap = -0.1;
        c.regions.head_slab_aspect = -1.0;
        let errs = c.validate();
        assert_eq!(errs.len(), 3, "{errs:?}");
        assert!(errs[0].starts_with("regions.head_prominence: "));
        assert!(errs[1].starts_with("regions.head_min_gap: "));
        assert!(errs[2].starts_with("regions.head_slab_aspect: "));
        c.regions.head_prominence = 0.0;
        c.regions.head_min_gap = 0.0;
        c.regions.head_slab_aspect = 0.0;
        assert!(c.validate().is_empty());
        let rule = CoreConfig::default().regions.head_split();
        assert_eq!(
            (rule.prominence, rule.min_gap, rule.min_height),
            (0.16, 0.15, 24)
        );
    }

    #[test]
    fn regrowth_keys_are_checked() {
        let mut c = CoreConfig::default();
        c.tracking.regrow_max = 0.5;
        c.tracking.regrow_half_life = 0.0;
        let errs = c.validate();
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(errs[0].starts_with("tracking.regrow_max: "));
        assert!(errs[1].starts_with("tracking.regrow_half_life: "));
        c.tracking.regrow_max = 0.0;
        c.tracking.regrow_half_life = 34.0;
        assert!(c.validate().is_empty());
        // The largest box's memory halves in regrow_half_life frames.
        let keep = c.tracking.regrow_keep();
        assert!((keep.powf(34.0) - 0.5).abs() < 1e-4, "{keep}");
    }

    #[test]
    fn shrink_share_is_a_share_of_the_box() {
        let mut c = CoreConfig::default();
        for bad in [-0.1, 1.5, f32::NAN] {
            c.tracking.shrink_min_share = bad;
            let errs = c.validate();
            assert_eq!(errs.len(), 1, "{errs:?}");
            assert!(errs[0].starts_with("tracking.shrink_min_share: "));
        }
        c.tracking.shrink_min_share = 0.0;
        assert!(c.validate().is_empty());
        c.classify.max_jump = -1.0;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("classify.max_jump: "));
        c.classify.max_jump = 0.0;
        c.tracking.shrink_frames = 0;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.shrink_frames: "));
        c.tracking.shrink_frames = 3;
        c.tracking.reanchor_offset = 1.5;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.reanchor_offset: "));
        c.tracking.reanchor_offset = 0.15;
        c.tracking.slide_min_iou = -0.5;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.slide_min_iou: "));
        c.tracking.slide_min_iou = 0.5;
        c.tracking.ghost_share = 1.5;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.ghost_share: "));
        c.tracking.ghost_share = 0.33;
        c.tracking.part_growth = 2.0;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.part_growth: "));
        c.tracking.part_growth = 0.0;
        c.tracking.exit_turn = -1.0;
        let errs = c.validate();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("tracking.exit_turn: "));
        c.tracking.exit_turn = 0.0;
        c.classify.wide_vehicle_aspect = 1.5;
        c.classify.wide_vehicle_min_area = -0.1;
        let errs = c.validate();
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(errs[0].starts_with("classify.wide_vehicle_aspect: "));
        assert!(errs[1].starts_with("classify.wide_vehicle_min_area: "));
        c.classify.wide_vehicle_aspect = 0.0;
        c.classify.wide_vehicle_min_area = 0.0;
        assert!(c.validate().is_empty());
    }
}

/// Keys of `value` that `reference` (a default config serialised to TOML) does not have,
/// as dotted paths under `prefix`. Arrays of tables are checked element by element
/// against `element`, when given.
pub fn unknown_keys(
    value: &toml::Value,
    reference: &toml::Value,
    prefix: &str,
    out: &mut Vec<String>,
) {
    let (Some(v), Some(r)) = (value.as_table(), reference.as_table()) else {
        return;
    };
    for (k, sub) in v {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match r.get(k) {
            None => out.push(format!("{path}: unknown key")),
            Some(rsub) => unknown_keys(sub, rsub, &path, out),
        }
    }
}

/// Writes every key of `top` over `base`, table into table: what `top` leaves out keeps
/// `base`'s value. (A `base` that is not a table is replaced whole.)
fn overlay(base: &mut toml::Value, top: &toml::Value) {
    match (base.as_table_mut(), top.as_table()) {
        (Some(b), Some(t)) => {
            for (k, v) in t {
                match b.get_mut(k) {
                    Some(sub) => overlay(sub, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        _ => *base = top.clone(),
    }
}

impl CoreConfig {
    /// A `[core]` table written over its mode's defaults: what it leaves out takes them
    /// (`mode = "paper"` alone becomes [`CoreConfig::paper`]; serde alone would fill every
    /// left-out key from `CoreConfig::default()`, vigil mode's).
    pub fn with_mode_defaults(value: &toml::Value) -> toml::Value {
        let defaults = match value.get("mode").and_then(toml::Value::as_str) {
            Some("paper") => CoreConfig::paper(),
            _ => CoreConfig::default(),
        };
        let mut merged = toml::Value::try_from(defaults).unwrap_or(toml::Value::Boolean(false));
        overlay(&mut merged, value);
        merged
    }

    /// Reads the `[core]` table: every unknown key (named by its path, e.g.
    /// `core.tracking.alfa`), every type error and every invalid value, all at once.
    /// Keys the table leaves out take the defaults of its mode: `mode = "paper"` alone
    /// is [`CoreConfig::paper`], not vigil mode's tuning with the paper's differencing.
    pub fn from_toml_value(value: &toml::Value) -> Result<Self, Vec<String>> {
        // Both modes' defaults have every key, so either names the unknown ones.
        let reference =
            toml::Value::try_from(CoreConfig::default()).unwrap_or(toml::Value::Boolean(false));
        let mut errs = Vec::new();
        unknown_keys(value, &reference, "core", &mut errs);
        if !errs.is_empty() {
            return Err(errs);
        }
        let config: CoreConfig = CoreConfig::with_mode_defaults(value)
            .try_into()
            .map_err(|e: toml::de::Error| vec![format!("core: {}", e.message())])?;
        let bad: Vec<String> = config
            .validate()
            .into_iter()
            .map(|e| format!("core.{e}"))
            .collect();
        if bad.is_empty() { Ok(config) } else { Err(bad) }
    }
}

#[cfg(test)]
mod load_tests {
    use super::*;

    #[test]
    fn unknown_keys_are_named_by_path() {
        let v: toml::Value =
            toml::from_str("mode = \"paper\"\nfoo = 1\n[tracking]\nalfa = 0.2\n").unwrap();
        let errs = CoreConfig::from_toml_value(&v).unwrap_err();
        assert_eq!(
            errs,
            vec!["core.foo: unknown key", "core.tracking.alfa: unknown key"]
        );
    }

    #[test]
    fn bad_values_are_all_listed() {
        let v: toml::Value = toml::from_str("[tracking]\nalpha = 3.0\nncc_min = 5.0\n").unwrap();
        let errs = CoreConfig::from_toml_value(&v).unwrap_err();
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(errs[0].starts_with("core.tracking.alpha"));
        let v: toml::Value = toml::from_str("mode = \"fast\"\n").unwrap();
        let errs = CoreConfig::from_toml_value(&v).unwrap_err();
        assert!(errs[0].contains("fast"), "{errs:?}");
        let v: toml::Value = toml::from_str("mode = \"paper\"\n").unwrap();
        assert_eq!(CoreConfig::from_toml_value(&v).unwrap().mode, Mode::Paper);
    }

    #[test]
    fn left_out_keys_take_their_modes_defaults() {
        let v: toml::Value = toml::from_str("mode = \"paper\"\n").unwrap();
        assert_eq!(
            CoreConfig::from_toml_value(&v).unwrap(),
            CoreConfig::paper()
        );
        let v: toml::Value = toml::from_str("mode = \"paper\"\n[classify]\nt_class = 9\n").unwrap();
        let c = CoreConfig::from_toml_value(&v).unwrap();
        assert_eq!(c.classify.t_class, 9);
        // The keys around the one given keep paper mode's values.
        assert_eq!(c.tracking, CoreConfig::paper().tracking);
        assert_eq!(c.difference, CoreConfig::paper().difference);
        for text in ["", "mode = \"vigil\"\n"] {
            let v: toml::Value = toml::from_str(text).unwrap();
            assert_eq!(
                CoreConfig::from_toml_value(&v).unwrap(),
                CoreConfig::default()
            );
        }
        // Paper mode's own values fail validation the same as anyone else's.
        let v: toml::Value = toml::from_str("mode = \"paper\"\n[tracking]\nalpha = 2.0\n").unwrap();
        let errs = CoreConfig::from_toml_value(&v).unwrap_err();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("core.tracking.alpha"), "{errs:?}");
    }
}
