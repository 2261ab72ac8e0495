//! A tracked target (§4): its template, box, velocity, class histogram and the rules that
//! keep or lose it.

use super::config::TrackingConfig;
use super::consistency::{Potential, class_slot, histogram_peak};
use super::regions::Region;
use super::template::{Crop, Planes, Searcher, Template};
use super::types::{BBox, EventKind, Motion, Point, TRAJECTORY_LEN, Target, TargetClass};

/// The best match of a track's template on this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Match {
    pub score: f32,
    /// Top-left of the template at the match.
    pub left: i32,
    pub top: i32,
    /// The motion region matched, or `None` for R_n(0) (the previous position).
    pub region: Option<usize>,
    /// The region was not matched but found around the template's match by
    /// [`regrowth_region`], or [`grows_to_whole`] holds: the track takes its box whatever
    /// its size.
    pub regrow: bool,
    /// The template matched inside the region by the part search (rule 24), away from
    /// its centre: the track takes the region's box only when the region votes its class
    /// (as every region [`grows_to_whole`] accepts does).
    pub inside: bool,
    /// Not a template match: the one region where the track must be (rule 43,
    /// [`lone_region`]), found when the template matched nowhere well. The track takes its
    /// box; the template is neither updated nor trained from it that frame.
    pub lone: bool,
    /// Not the track's own region: the vehicle's region that stood inside a person
    /// track's match (rule 46, [`Track::shed_region`]). The track takes its box whatever
    /// its size and starts its class histogram again.
    pub shed: bool,
    /// The region is the part still in view of a target leaving through a border (rule
    /// 47, [`part_in_view`]): the track takes its box whatever its size or vote.
    pub exit: bool,
}

/// Who else explains the region a track matched this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Claim {
    /// Another track claims the region too (an occlusion): its box is not this track's.
    pub shared: bool,
    /// A track of another class claims it (a car passing a walker): the template is not
    /// updated (rule 40 of docs/core.md, `tracking.hold_mixed_template`).
    pub hold_template: bool,
}

/// A box in floating-point pixels.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FBox {
    pub left: f32,
    pub top: f32,
    pub width: f32,
    pub height: f32,
}

impl FBox {
    pub fn of_region(r: &Region) -> Self {
        FBox {
            left: r.x0 as f32,
            top: r.y0 as f32,
            width: r.width() as f32,
            height: r.height() as f32,
        }
    }

    /// True when at least [`INSIDE_SHARE`] of this box lies in `o`.
    pub fn inside(&self, o: &FBox) -> bool {
        let inter = self.overlap(o);
        inter > 0.0 && inter >= INSIDE_SHARE * self.area()
    }

    /// The area this box and `o` share (0 when they do not meet).
    fn overlap(&self, o: &FBox) -> f32 {
        let ix = (self.left + self.width).min(o.left + o.width) - self.left.max(o.left);
        let iy = (self.top + self.height).min(o.top + o.height) - self.top.max(o.top);
        if ix <= 0.0 || iy <= 0.0 { 0.0 } else { ix * iy }
    }

    pub fn centre(&self) -> (f32, f32) {
        (self.left + self.width / 2.0, self.top + self.height / 2.0)
    }

    /// True when `(x, y)` is inside the box grown by `margin` pixels.
    pub fn contains(&self, x: f32, y: f32, margin: f32) -> bool {
        x >= self.left - margin
            && x < self.left + self.width + margin
            && y >= self.top - margin
            && y < self.top + self.height + margin
    }

    /// True when the box comes within `margin` px of a border of a `w` x `h` image.
    pub fn near_border(&self, w: f32, h: f32, margin: f32) -> bool {
        self.left <= margin
            || self.top <= margin
            || self.left + self.width >= w - margin
            || self.top + self.height >= h - margin
    }

    pub fn area(&self) -> f32 {
        self.width * self.height
    }

    pub fn iou(&self, o: &FBox) -> f32 {
        let inter = self.overlap(o);
        if inter == 0.0 {
            return 0.0;
        }
        inter / (self.area() + o.area() - inter)
    }

    /// Motion cropping (§4.0.1) of a region's box: the trailing `|v|` pixels are background
    /// the target has just uncovered.
    fn cropped(mut self, crop: Crop) -> Self {
        let dx = (crop.dx.unsigned_abs() as f32)
            .min(self.width - 1.0)
            .max(0.0);
        let dy = (crop.dy.unsigned_abs() as f32)
            .min(self.height - 1.0)
            .max(0.0);
        if crop.dx > 0 {
            self.left += dx;
        }
        if crop.dy > 0 {
            self.top += dy;
        }
        self.width -= dx;
        self.height -= dy;
        self
    }
}

/// A classified target being tracked.
#[derive(Debug, Clone)]
pub struct Track {
    pub id: u64,
    pub class: TargetClass,
    pub hist: [u32; 3],
    pub first_seq: u64,
    /// Frames since first seen as a potential target.
    pub age: u32,
    pub bbox: FBox,
    pub velocity: (f32, f32),
    pub template: Template,
    /// Top-left of the template in the image.
    pub tpl_left: i32,
    pub tpl_top: i32,
    pub since_good: u32,
    pub since_support: u32,
    /// Frames since a matched region was moving by three-frame differencing.
    pub since_moving: u32,
    pub still_frames: u32,
    pub motion: Motion,
    pub score: f32,
    trajectory: [Point; TRAJECTORY_LEN],
    traj_len: usize,
    traj_next: usize,
    dup_frames: u32,
    /// Frames running it has been the worse-fitting of two twins (rule 42).
    twin_count: u32,
    /// The target has been announced (target.new) and is reported while classified; a
    /// track born where clutter lives is tentative (not announced) until it leaves.
    pub reported: bool,
    /// A tentative track made while the clutter map was too young to tell, where it saw
    /// no clutter yet.
    pub young_map: bool,
    /// Its region came into view fast for its height on the last frame (rule 36).
    pub entering_fast: bool,
    pub lost: bool,
    /// This frame's match, between matching and updating.
    pub pending: Match,
    /// Pixels the reported box is shrunk by: the 3x3 smoothing before differencing
    /// spreads a target's motion region about a pixel beyond its edges, but not above a
    /// narrow top, and a contact shadow lies under its bottom.
    pub report_inset: Inset,
    /// The image the reported box is clipped to (width, height; 0 = not clipped).
    pub image_size: (f32, f32),
    /// Box centre when the track was made, and the farthest the centre has been from it
    /// since (px): swaying foliage that got past temporal consistency stays in place.
    origin: (f32, f32),
    pub reach: f32,
    /// Box centre every `min_reach_frames` frames tracked.
    checkpoint: (f32, f32),
    /// Frames tracked since the track was made.
    pub tracked: u32,
    /// Columns of the last matched region that are its cast shadow, left and right: the
    /// reported box leaves them out.
    pub shadow: (u16, u16),
    /// The largest box area the track has taken from a motion region, fading on every frame
    /// with a good match (`tracking.regrow_half_life`): the size a target shrunk by a split region may grow
    /// back to (vigil mode).
    pub peak_area: f32,
    /// The tallest box the track has taken from a motion region, fading as `peak_area`
    /// does: the height a walker's region shrunk to its legs keeps (rule 39).
    pub peak_height: f32,
    /// Frames running on which the track matched where it was and a region of its class
    /// stood inside the match ([`inner_region`]; vigil mode).
    pub inner_frames: u32,
    /// Frames running on which this person track matched where it was, moving at a
    /// car's pace, and a vehicle's region stood alone inside the match (rule 46).
    pub shed_frames: u32,
    /// The border the target was leaving through at the last frame, when a part of it
    /// was still in view there (rule 47, [`exit_side`], [`part_in_view`]); a frame with no
    /// such part left, it has gone.
    pub exiting: Option<Side>,
}

/// Pixels a reported box is shrunk by: at its left and right, top and bottom.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Inset {
    pub side: f32,
    pub top: f32,
    pub bottom: f32,
}

fn centre_of(t: &Template, left: i32, top: i32) -> (f32, f32) {
    (
        left as f32 + t.width as f32 / 2.0,
        top as f32 + t.height as f32 / 2.0,
    )
}

/// Rule 39: the box `b` of a walker's region, when it is shorter than `1 - keep` times
/// `tall` (the tallest the track has been lately) and its bottom is where `last`'s was
/// (within a tenth of `tall`, or 2 px), grown upward to `tall`: the region is the walker's
/// legs, its upper body too still to difference (a distant walker at half a pixel a frame),
/// and its feet are where the walker stands. Only when `last` was that tall itself: the
/// bottom of a box already short is no walker's feet (a walker whose legs went missing
/// against the ground has a box of its torso, and the next region, the torso again, was
/// grown upward over the wall above its head). `keep` 0 leaves every box as it is.
pub(crate) fn feet_kept(b: FBox, last: &FBox, tall: f32, keep: f32) -> FBox {
    let bottom = b.top + b.height;
    let feet = last.top + last.height;
    let least = (1.0 - keep) * tall;
    let (short, stood) = (b.height < least, last.height >= least);
    if keep > 0.0 && short && stood && (bottom - feet).abs() <= (0.1 * tall).max(2.0) {
        FBox {
            top: bottom - tall,
            height: tall,
            ..b
        }
    } else {
        b
    }
}

/// Best match of `t`'s template (§4, Fig. 6): each candidate motion region near the target,
/// and R_n(0), the patch at its previous position; in vigil mode also the position the
/// velocity predicts, and a region is preferred to R_n(0) unless clearly worse (motion
/// guides the match, so the template does not drift onto background).
pub fn best_match(
    t: &Track,
    p: Planes,
    regions: &[Region],
    tc: &TrackingConfig,
    vigil: bool,
    searcher: &mut Searcher,
) -> Match {
    let tpl = &t.template;
    // One scratch for the searches below: their windows overlap, and a position scored
    // by one is not scored again.
    let mut search = searcher.begin(tpl, p);
    let (cx, cy) = t.bbox.centre();
    let (vx, vy) = if vigil { t.velocity } else { (0.0, 0.0) };
    let (px, py) = (cx + vx, cy + vy);
    let diag = (t.bbox.width.powi(2) + t.bbox.height.powi(2)).sqrt();
    let speed = (t.velocity.0.powi(2) + t.velocity.1.powi(2)).sqrt();
    let gate = tc.candidate_gate * diag + speed + 2.0;
    let mut best_region = Match {
        score: f32::NEG_INFINITY,
        ..Match::default()
    };
    let near = |r: &Region| (r.cx - px).powi(2) + (r.cy - py).powi(2) <= gate * gate;
    // Where the velocity predicts the template: a start of the part search (rule 24) and
    // of the search beside R_n(0).
    let from = (
        t.tpl_left + vx.round() as i32,
        t.tpl_top + vy.round() as i32,
    );
    let part_search = vigil && tc.part_search && t.class == TargetClass::Human;
    let cover_search = vigil && tc.cover_search && t.class == TargetClass::Vehicle;
    let least = if vigil {
        least_moving_share(regions, near, tc.ghost_share)
    } else {
        0.0
    };
    // People only: a car's template rarely fits another car as well, and on the highway
    // clip cars seen head-on speed up in the image as they come closer, away from their
    // prediction.
    let person = vigil && t.class == TargetClass::Human;
    let weight = if person { tc.prediction_weight } else { 0.0 };
    let mut best_key = f32::NEG_INFINITY;
    for (i, r) in regions.iter().enumerate() {
        if !near(r) || r.moving_share() < least {
            continue;
        }
        let rc = FBox::of_region(r).centre();
        let left = (rc.0 - tpl.width as f32 / 2.0).round() as i32;
        let top = (rc.1 - tpl.height as f32 / 2.0).round() as i32;
        let (mut s, mut l, mut tp) = search.search(left, top, tc.search_radius);
        let mut inside = false;
        // Rule 24: a template of part of a walker is searched where that part is too;
        // rule 28: a car's template, where it covers a part of the car.
        let second = if part_search {
            Some(part_search_start(r, (tpl.width, tpl.height), from))
        } else if cover_search {
            Some(cover_search_start(r, (tpl.width, tpl.height), from))
        } else {
            None
        };
        if let Some(start) = second.filter(|&s| s != (left, top)) {
            let b = search.search(start.0, start.1, tc.search_radius);
            if b.0 > s {
                (s, l, tp) = b;
                inside = true;
            }
        }
        let key = candidate_key(s, (l, tp), from, gate, weight);
        if key > best_key {
            best_key = key;
            best_region = Match {
                score: s,
                left: l,
                top: tp,
                region: Some(i),
                inside,
                ..Match::default()
            };
        }
    }
    let (s0, l0, t0) = search.search(t.tpl_left, t.tpl_top, tc.search_radius);
    let mut r0 = Match {
        score: s0,
        left: l0,
        top: t0,
        ..Match::default()
    };
    if vigil && speed > 0.5 {
        let (s, l, tp) = search.search(from.0, from.1, tc.search_radius);
        if s > r0.score {
            r0 = Match {
                score: s,
                left: l,
                top: tp,
                ..Match::default()
            };
        }
    }
    let margin = if vigil { 0.1 } else { 0.0 };
    // Rule 50: a walker does not step back; a match that would take its template back
    // against its motion is on the background behind it.
    let moved = (r0.left - t.tpl_left, r0.top - t.tpl_top);
    let back = person && steps_back(moved, t.velocity, tc.step_back);
    if best_region.region.is_some()
        && (best_region.score >= r0.score - margin || back)
        && (!vigil || best_region.score >= tc.ncc_min)
    {
        best_region
    } else {
        r0
    }
}

/// The least speed, px per frame, at which a track's step back is judged (rule 50): a
/// slower track's velocity points anywhere its box jitters.
const STEP_BACK_SPEED: f32 = 0.5;

/// True when a move of `moved` px takes a template back against velocity `v` by more
/// than `limit` px (rule 50 of docs/core.md; `tracking.step_back`, 0 disables), for a track
/// moving over [`STEP_BACK_SPEED`]: the move's component along the velocity.
fn steps_back(moved: (i32, i32), v: (f32, f32), limit: f32) -> bool {
    let speed = v.0.hypot(v.1);
    let along = (moved.0 as f32 * v.0 + moved.1 as f32 * v.1) / speed.max(f32::EPSILON);
    limit > 0.0 && speed > STEP_BACK_SPEED && along < -limit
}

/// What a region's match at `at` (the template's top left, score `score`) is worth when
/// a person's track chooses its best region (rule 31 of docs/core.md;
/// `tracking.prediction_weight`): its score less `weight` x its distance from `from`,
/// where the velocity predicts the template, in gates. Two walkers crossing at the same height make regions of the same
/// look; on mixed-traffic seed 202 one's template, mixed with the other's during the
/// crossing, scored 0.69 on the other's region 23 px back against its motion and won,
/// and both tracks then followed one walker. A match the velocity predicts loses nothing.
fn candidate_key(score: f32, at: (i32, i32), from: (i32, i32), gate: f32, weight: f32) -> f32 {
    let (dx, dy) = ((at.0 - from.0) as f32, (at.1 - from.1) as f32);
    score - weight * (dx * dx + dy * dy).sqrt() / gate.max(1.0)
}

/// The least speed along an axis, px per frame, at which a track leaves through a border.
const EXIT_SPEED: f32 = 0.5;
/// The least share of a leaving track's box beyond the border: a walker's feet touching
/// the bottom of the image while the box jitters is not leaving.
const EXIT_SHARE: f32 = 0.1;

/// True when a match that moves a track's template by `moved` turns the track back at an
/// image border it is leaving through (rule 27 of docs/core.md; `tracking.exit_turn`, 0
/// disables): moving out along an axis (velocity `v`, over half a pixel per frame), its
/// box `b` over a tenth of its side beyond that border, the match moves the template back
/// inward by more than `turn` px. Positions outside the image do
/// not score, so a template leaving the image is matched on its last pixels in view, and
/// whatever moves at the border then outscores them: on mixed-traffic seed 201 a walker's
/// track leaving at the left took the region of a car entering there and rode it across
/// the image for 19 frames, claiming it, so the car was never tracked.
///
/// Through the top or the bottom the box's centre must also have come that way by half
/// the box's height since the track was first tracked (`came`, the centre less the
/// first one; rule 48): a walker crossing near the camera, whose region lost its upper
/// body for a few frames, had its box slide down past the bottom of the image with the
/// template, and was lost there though it had walked across, not down.
pub fn turns_back_at_border(
    b: &FBox,
    v: (f32, f32),
    came: (f32, f32),
    moved: (i32, i32),
    size: (usize, usize),
    turn: f32,
) -> bool {
    let (vx, vy) = v;
    let (dx, dy) = (moved.0 as f32, moved.1 as f32);
    let (w, h) = (size.0 as f32, size.1 as f32);
    let beyond = |out: f32, side: f32| out > EXIT_SHARE * side;
    let came_down = came.1 > 0.5 * b.height;
    let came_up = came.1 < -0.5 * b.height;
    turn > 0.0
        && ((vx < -EXIT_SPEED && beyond(-b.left, b.width) && dx > turn)
            || (vx > EXIT_SPEED && beyond(b.left + b.width - w, b.width) && dx < -turn)
            || (vy < -EXIT_SPEED && beyond(-b.top, b.height) && dy > turn && came_up)
            || (vy > EXIT_SPEED
                && beyond(b.top + b.height - h, b.height)
                && dy < -turn
                && came_down))
}

/// A side border of the image, one a target leaves through (rule 47).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// Whether a span `left..right` reaches this border of an image `width` wide (or
    /// goes past it).
    fn reached(self, left: f32, right: f32, width: usize) -> bool {
        match self {
            Side::Left => left <= 0.0,
            Side::Right => right >= width as f32,
        }
    }
}

/// The side border track `t` is leaving through (rule 47 of docs/core.md;
/// `tracking.exit_regions`): its box reaches or passes that border, its velocity points
/// out through it, more across than up or down, and its centre has come that way from
/// where it was first tracked by half its box or more; or it was leaving through that
/// border at the last frame and its box still reaches it. Not the top or the bottom: on
/// cdnet-highway cars leave through the top, where the road narrows into a band of far
/// cars that moves on every frame, so a track leaving there always found a part in view
/// and was reported on it for 104 frames. The test of direction keeps out a walker's box
/// that bobs as it strides.
pub fn exit_side(t: &Track, size: (usize, usize)) -> Option<Side> {
    let (b, v) = (&t.bbox, t.velocity);
    let reaches = |side: Side| side.reached(b.left, b.left + b.width, size.0);
    // Once leaving, a track keeps leaving through that border while its box reaches it:
    // the box of a walker half out of view may jump to its legs, and its velocity with it.
    if let Some(side) = t.exiting.filter(|&s| reaches(s)) {
        return Some(side);
    }
    if v.0.abs() < v.1.abs() {
        return None;
    }
    let side = if v.0 > EXIT_SPEED {
        Side::Right
    } else if v.0 < -EXIT_SPEED {
        Side::Left
    } else {
        return None;
    };
    // And it has come that way since it was first tracked: a walker coming into view in
    // a group may move back out for a frame as the group's region changes.
    let dx = t.came().0;
    let come = match side {
        Side::Left => dx < -0.5 * b.width,
        Side::Right => dx > 0.5 * b.width,
    };
    (come && reaches(side)).then_some(side)
}

/// The part still in view of a target leaving through `side` with box `b` (rule 47): the
/// moving region reaching that border with the most of its box inside `b`, at least half.
/// A car's part in view is too narrow for its height and votes `other`, so rule 24 does
/// not give a match inside it the region's box; on car-crossing seed 201 the track kept
/// the whole car's box, past the border, and was lost while a third of the car was
/// still in view. A walker's template, mostly beyond the border, matches where it was
/// better than on the walker's last pixels in view.
pub fn part_in_view(
    b: &FBox,
    side: Side,
    regions: &[Region],
    size: (usize, usize),
) -> Option<usize> {
    let reaches = |r: &Region| side.reached(r.x0 as f32, r.x1 as f32, size.0);
    regions
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_moving() && reaches(r))
        .map(|(i, r)| {
            let rb = FBox::of_region(r);
            (i, rb.overlap(b) / rb.area().max(1.0))
        })
        .filter(|&(_, share)| share >= 0.5)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// Where a second search of candidate region `r` for a template of `size` starts (rule 24
/// of docs/core.md; `tracking.part_search`): along each side the region is longer than
/// the template, the place inside it nearest `from` (where the velocity predicts the
/// template); along the others, centred. A walker in view when the background is first
/// learnt stands in its own ghost, and a track may be born on a piece of it (its torso);
/// once the walker is whole, the search centred on the walker's region never reaches the
/// torso, R_n(0) wins, the track stays behind on background and, its box inside the
/// walker's region, claims the region, so the walker is neither tracked nor a potential
/// target.
fn part_search_start(r: &Region, size: (u32, u32), from: (i32, i32)) -> (i32, i32) {
    nested_start(r, size, from, true)
}

/// Where a second search of candidate region `r` for a vehicle's template of `size`
/// starts (rule 28 of docs/core.md; `tracking.cover_search`): along each side the region
/// is no longer than the template, the place nearest `from` (where the velocity predicts
/// the template) at which the template still covers the region; along the others,
/// centred. A car leaving the image is a region as wide as its part still in view, and
/// a search centred on that region puts the template's middle on it, too far from where
/// the car's template lies (half of it beyond the border) for the search radius to reach:
/// R_n(0) won, the box went on at the car's speed without its region and was lost two
/// frames early (car-crossing seed 202).
fn cover_search_start(r: &Region, size: (u32, u32), from: (i32, i32)) -> (i32, i32) {
    nested_start(r, size, from, false)
}

/// The start both second searches share: along each side where the region is longer than
/// the template (`longer`) or no longer (`!longer`), the place nearest `from` at which one
/// of the two holds the other along that side (positions from `lo` to `hi - side`, either
/// way round); along the other sides, the template centred on the region.
fn nested_start(r: &Region, size: (u32, u32), from: (i32, i32), longer: bool) -> (i32, i32) {
    let c = FBox::of_region(r).centre();
    let along = |lo: u32, hi: u32, side: u32, centre: f32, at: i32| {
        if (hi - lo > side) == longer {
            let (a, b) = (lo as i32, hi as i32 - side as i32);
            at.clamp(a.min(b), a.max(b))
        } else {
            (centre - side as f32 / 2.0).round() as i32
        }
    };
    (
        along(r.x0, r.x1, size.0, c.0, from.0),
        along(r.y0, r.y1, size.1, c.1, from.1),
    )
}

/// The least moving share ([`Region::moving_share`]) a candidate region needs (rule 23 of
/// docs/core.md; `tracking.ghost_share`, 0 disables): `ghost_share` times the highest
/// share among the candidates `near` selects. After a light switch the background is
/// learnt again with a walker in it, and the ghost left where the walker stood looks like
/// the walker's template (the template learnt it while the two were one region); the
/// ghost hardly moves, the walker beside it does. A candidate alone keeps its chance: a
/// target that stops is still matched.
pub fn least_moving_share(
    regions: &[Region],
    near: impl Fn(&Region) -> bool,
    ghost_share: f32,
) -> f32 {
    let most = regions
        .iter()
        .filter(|r| near(r))
        .map(Region::moving_share)
        .fold(0.0, f32::max);
    ghost_share * most
}

/// True when a template of size `tpl` whose best place is centred at `at` sits off the
/// region box `b` it matched by more than `offset` times its side (0 disables), and `b` is
/// at least the template's size (`tracking.reanchor_offset`): the template has learnt
/// something beside the target, a pole it passed behind. A smaller box is part of the
/// target (a walker split at the waist), and the template is expected off its centre.
pub fn off_box(at: (f32, f32), tpl: (f32, f32), b: &FBox, offset: f32) -> bool {
    let (cx, cy) = b.centre();
    offset > 0.0
        && b.area() >= tpl.0 * tpl.1
        && ((at.0 - cx).abs() > offset * tpl.0 || (at.1 - cy).abs() > offset * tpl.1)
}

/// The first region whose box holds the point `(x, y)`.
pub fn region_at(at: (f32, f32), regions: &[Region]) -> Option<usize> {
    regions.iter().position(|r| r.holds_point(at))
}

/// How much smaller or larger than the track's box a lone region's box may be (rule 43).
const LONE_MIN_RATIO: f32 = 0.6;
const LONE_MAX_RATIO: f32 = 1.6;

/// Rule 43 (`tracking.lone_region_iou`): the region a track whose template matched
/// nowhere well this frame must be on. It is the one moving region that votes the track's
/// class, overlaps the box the track's velocity predicts at IoU `min_iou` or more, and is
/// 0.6 to 1.6 times the box; `None` when no region or more than one is. A walker with a
/// long stride changes its look from one frame to the next more than the template's IIR
/// update follows (light-switch seed 104: a 40 x 72 template scored 0.19-0.47 on four
/// frames running while the walker's own region lay where the track predicted it), and the
/// track coasted unreported and fell behind.
pub fn lone_region(
    t: &Track,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    min_iou: f32,
) -> Option<usize> {
    let predicted = FBox {
        left: t.bbox.left + t.velocity.0,
        top: t.bbox.top + t.velocity.1,
        ..t.bbox
    };
    let fits = |(r, reg): &(usize, &Region)| {
        let b = FBox::of_region(reg);
        let ratio = b.area() / t.bbox.area().max(1.0);
        reg.is_moving()
            && votes[*r] == Some(t.class)
            && b.iou(&predicted) >= min_iou
            && (LONE_MIN_RATIO..=LONE_MAX_RATIO).contains(&ratio)
    };
    let mut found = regions.iter().enumerate().filter(fits);
    match (found.next(), found.next()) {
        (Some((r, _)), None) => Some(r),
        _ => None,
    }
}

/// The match a track takes on its lone region `r` (rule 43): the template centred on the
/// region's box, scored at `score` (the least good score), so the track takes the box.
pub fn lone_match(t: &Track, r: usize, region: &Region, score: f32) -> Match {
    let (cx, cy) = FBox::of_region(region).centre();
    Match {
        score,
        left: (cx - t.template.width as f32 / 2.0).round() as i32,
        top: (cy - t.template.height as f32 / 2.0).round() as i32,
        region: Some(r),
        lone: true,
        ..Match::default()
    }
}

/// How much smaller or larger than the track's box a matched region's box may be and
/// still be taken as the target's box (vigil mode): a target changes less in a frame, a
/// merge or a split more. Rules 17 and 25 let a track grow past it.
const REGION_MIN_RATIO: f32 = 0.4;
const REGION_MAX_RATIO: f32 = 2.5;

/// Rule 58: the least share of a person track's box that the region of its part in view
/// over a hidden lower part may be (`tracking.hidden_lower_part`).
pub const HIDDEN_MIN_RATIO: f32 = 0.2;
/// ...the template's rows under that region differ from the image by more than this many
/// times its rows in it...
pub const HIDDEN_ERROR_FACTOR: f32 = 2.0;
/// ...plus this many grey levels (a little noise on a still, plain background is no
/// occluder).
pub const HIDDEN_ERROR_MARGIN: f32 = 8.0;
/// ...and the region's top is within this many pixels of the template's, its bottom at
/// least this many rows above the template's bottom and below its top.
const HIDDEN_ROWS: f32 = 4.0;

/// Pixels a region's box may fall short of the template's matched box, a side, and still
/// count as holding it (the halo of the smoothing comes and goes).
const REGROW_MARGIN: f32 = 2.0;

/// The motion region a track whose template matched R_n(0) (no region) should take the
/// box of (vigil mode): a moving region that holds the template's matched box `at` (within
/// [`REGROW_MARGIN`]), votes the track's class, and is at most `max_growth` x the track's
/// `peak_area`. A walker whose clothing is near the background's grey at the waist comes
/// out, for a few frames, as an upper and a lower region; the track takes the upper one,
/// its template is re-trained on it, and once the walker's region is whole again it is
/// more than 2.5 times the track's box, so it was never taken back, and the track
/// reported half a person for the rest of its life. The `peak_area` bound keeps a track
/// from growing over its neighbours in a merged region.
pub fn regrowth_region(
    at: &FBox,
    class: TargetClass,
    peak_area: f32,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    max_growth: f32,
) -> Option<usize> {
    holding_region(
        at,
        Some(class),
        max_growth * peak_area,
        regions,
        votes,
        |_| true,
    )
}

/// How much taller than a car's track a part of the car in view, cut by a side of the
/// image, may be (rule 49): a car coming into view grows in width, not in height, and its
/// contact shadow adds a few rows; a side-cut region much taller than the car is the car
/// merged with a walker (mixed-traffic seed 301: a 97 x 94 region over a 35 px car).
const CUT_PART_MAX_HEIGHT: f32 = 1.25;

/// Rule 37: the region a vehicle track whose template matched no region grows to: a
/// moving region that votes vehicle, is wider than tall, holds the template's matched box
/// `at` and is at most `max_growth` x the track's box `bbox`. Rule 49: failing one, a
/// region cut by the left or right border of an image `width` wide that votes nothing
/// (rule 5: a car half in view stands like a person), is otherwise the same and is no
/// more than [`CUT_PART_MAX_HEIGHT`] x the box's height: the part of the car in view. On
/// car-stops seed 127 a car came into view at the left border under its contact shadow,
/// its region 47 rows for the car's 40, too tall to vote vehicle; its track kept the 40 px
/// box it was made with while the car drove on into view, so it had no region, no motion
/// support from frame 45 and, once the car had stopped half in view, no frozen box over
/// the car's part outside it. That part was learnt into the background, the box jumped to
/// what was left and never counted as stopped, and the track was lost at frame 64; the car
/// was missed for 95 frames, until it drove off under a second id.
pub fn vehicle_whole(
    at: &FBox,
    bbox: &FBox,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    max_growth: f32,
    width: usize,
) -> Option<usize> {
    let max_area = max_growth * bbox.area();
    let wide = |r: &Region| r.width() > r.height();
    let car = Some(TargetClass::Vehicle);
    let part_in_view = |r: &Region| {
        let side_cut = r.x0 == 0 || r.x1 as usize >= width;
        side_cut && wide(r) && (r.height() as f32) <= CUT_PART_MAX_HEIGHT * bbox.height
    };
    holding_region(at, car, max_area, regions, votes, wide)
        .or_else(|| holding_region(at, None, max_area, regions, votes, part_in_view))
}

/// Rule 54 (`tracking.entry_regions`): the region a track coming into view at a side
/// takes when its template matched no region. The track is reported (a tentative track,
/// made in clutter, is not grown so: on clutter seed 623 one on a tree's crown at the
/// right border took the crown's region, 168 px wide, and came out of the clutter with
/// it, 34 false boxes); its box reaches, within [`ENTRY_MARGIN`], the left or right
/// border of an image `width` wide, and its velocity points inward from that border (over
/// [`EXIT_SPEED`]). The region moves, is cut by the same border, holds the centre of the
/// template's matched box `at` and is larger than the track's box. It is the part of the
/// target now in view, whatever it votes: a car's front half in view stands like a
/// person, so it votes `person` or nothing, and the region search, centred on it, does
/// not find the template of the car's first slice at its inner edge. On car-stops seed
/// 104, with rule 55, a car's track made from its first 28 columns in view kept that box,
/// slid inward with its template and was lost while the car stood half in view.
pub fn entry_region(t: &Track, at: &FBox, regions: &[Region], width: usize) -> Option<usize> {
    if !t.reported {
        return None;
    }
    let (b, v) = (&t.bbox, t.velocity);
    let side = if v.0 > EXIT_SPEED {
        Side::Left
    } else if v.0 < -EXIT_SPEED {
        Side::Right
    } else {
        return None;
    };
    if !side.reached(
        b.left - ENTRY_MARGIN,
        b.left + b.width + ENTRY_MARGIN,
        width,
    ) {
        return None;
    }
    let centre = at.centre();
    regions.iter().position(|r| {
        let cut = side.reached(r.x0 as f32, r.x1 as f32, width);
        r.is_moving() && cut && r.holds_point(centre) && FBox::of_region(r).area() > b.area()
    })
}

/// How near a side border, in px, a track's box reaches it for rule 54.
const ENTRY_MARGIN: f32 = 0.5;

/// The first moving region whose vote is `vote` (`None`: it votes nothing), is at most
/// `max_area`, holds `at` and is `shaped` so.
fn holding_region(
    at: &FBox,
    vote: Option<TargetClass>,
    max_area: f32,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    shaped: impl Fn(&Region) -> bool,
) -> Option<usize> {
    regions.iter().zip(votes).position(|(r, &v)| {
        let b = FBox::of_region(r);
        r.is_moving() && v == vote && shaped(r) && b.area() <= max_area && holds(&b, at)
    })
}

/// Whether box `b` holds box `at`, within [`REGROW_MARGIN`] a side.
fn holds(b: &FBox, at: &FBox) -> bool {
    let m = REGROW_MARGIN;
    b.left <= at.left + m
        && b.top <= at.top + m
        && b.left + b.width >= at.left + at.width - m
        && b.top + b.height >= at.top + at.height - m
}

/// Whether a track whose template matched region `r` (its vote `vote`) at `at` takes the
/// region's box whatever its size (`tracking.part_growth`, 0 disables): the region is
/// moving, votes the track's class and is [`REGION_MIN_RATIO`] to `max_growth` x the
/// track's box `bbox`. The caller checks that no other track stands in the region.
///
/// A person (rule 25 of docs/core.md): the region stands taller than wide (a walker does;
/// the blob a change of light leaves round a walker need not) and holds the match. A
/// track born on a piece of a walker (its torso, while the rest was a ghost's) and matched
/// inside the walker's region by rule 24 otherwise reports the piece for the rest of its
/// life.
///
/// A vehicle (rule 41): the region stands wider than tall, holds the match's centre and
/// half its area. A track born as a person on a car's front while the car came into view
/// beside a walker kept its person-sized box after its votes made it a vehicle: the car's
/// region, lower than the box, never held it whole.
pub fn grows_to_whole(
    at: &FBox,
    bbox: &FBox,
    class: TargetClass,
    r: &Region,
    vote: Option<TargetClass>,
    max_growth: f32,
) -> bool {
    let b = FBox::of_region(r);
    let ratio = b.area() / bbox.area().max(1.0);
    let sized =
        r.is_moving() && vote == Some(class) && (REGION_MIN_RATIO..=max_growth).contains(&ratio);
    match class {
        TargetClass::Human => sized && r.height() > r.width() && holds(&b, at),
        TargetClass::Vehicle => {
            sized
                && r.width() > r.height()
                && r.holds_point(at.centre())
                && b.overlap(at) >= 0.5 * at.area()
        }
        TargetClass::Other => false,
    }
}

/// Share of the matched box's height a region inside it must span to be shrunk to: a
/// walker and its ghost lie side by side at the same height, while a walker split at the
/// waist leaves a region of half the height, which rule 17 (regrowth) is for.
const INNER_MIN_HEIGHT: f32 = 0.85;

/// A count of frames running: one more when `now` holds, else 0.
fn running(count: u32, now: bool) -> u32 {
    if now { count + 1 } else { 0 }
}

/// `b` lies inside `at`, within [`REGROW_MARGIN`] pixels a side.
fn within(b: &FBox, at: &FBox) -> bool {
    let m = REGROW_MARGIN;
    b.left >= at.left - m
        && b.top >= at.top - m
        && b.left + b.width <= at.left + at.width + m
        && b.top + b.height <= at.top + at.height + m
}

/// The motion region a track whose template matched R_n(0) (no region) should shrink to
/// (vigil mode): the largest moving region that votes the track's class, lies inside the
/// template's matched box `at` (within [`REGROW_MARGIN`]), covers at least `min_share` of
/// it and spans [`INNER_MIN_HEIGHT`] of its height. A walker present when the background
/// starts is first a region with its own ghost, and its track's template is trained on
/// both; once the walker has moved off the ghost, the template centred on the walker's
/// region no longer matches as well as at its old place, so the track went on without a
/// region, kept the pair's box and lost its motion support while its walker's region
/// stood inside that box. The caller shrinks a track at once when that region is alone in
/// the match ([`alone_in`]), or else after it has held for a few frames running
/// (`tracking.shrink_frames`).
pub fn inner_region(
    at: &FBox,
    class: TargetClass,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    min_share: f32,
) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (i, (r, &vote)) in regions.iter().zip(votes).enumerate() {
        let b = FBox::of_region(r);
        let area = b.area();
        if r.is_moving()
            && vote == Some(class)
            && within(&b, at)
            && area >= min_share * at.area()
            && b.height >= INNER_MIN_HEIGHT * at.height
            && best.is_none_or(|(_, a)| area > a)
        {
            best = Some((i, area));
        }
    }
    best.map(|(i, _)| i)
}

/// The moving region that votes vehicle and lies inside the matched box `at` (within 2
/// pixels a side), when it is the only region centred there ([`alone_in`]): a car's part
/// of a box a person track took from a car and a walker in one region (rule 46). It may
/// be any size: the car is a third of that box.
pub fn vehicle_inside(
    at: &FBox,
    regions: &[Region],
    votes: &[Option<TargetClass>],
) -> Option<usize> {
    regions
        .iter()
        .zip(votes)
        .position(|(r, &vote)| {
            r.is_moving() && vote == Some(TargetClass::Vehicle) && within(&FBox::of_region(r), at)
        })
        .filter(|&i| alone_in(at, i, regions))
}

/// How much larger or smaller than the matched box a region may be and still be taken for
/// the target the template slid off ([`slid_region`]): a walker's box changes by less in
/// a frame, a merge with a neighbour by more.
const SLIDE_MAX_RATIO: f32 = 1.5;

/// The motion region a track whose template matched R_n(0) (no region) and slid off its
/// target should take the box of (vigil mode; rule 22 of docs/core.md): a moving region
/// that votes the track's class, overlaps the template's matched box `at` at IoU
/// `min_iou` or more, is within [`SLIDE_MAX_RATIO`] of its area either way, and is the
/// only region centred in it. A template that learnt a strip of background above a
/// walker coming down the image matches there better than on the walker's region, where
/// the search is centred; R_n(0) won, the track kept its box a few pixels off the walker
/// while the walker's region stood under it, and the box climbed off the walker.
pub fn slid_region(
    at: &FBox,
    class: TargetClass,
    regions: &[Region],
    votes: &[Option<TargetClass>],
    min_iou: f32,
) -> Option<usize> {
    let i = regions.iter().zip(votes).position(|(r, &vote)| {
        let b = FBox::of_region(r);
        let ratio = b.area() / at.area().max(1.0);
        r.is_moving()
            && vote == Some(class)
            && ratio * SLIDE_MAX_RATIO >= 1.0
            && ratio <= SLIDE_MAX_RATIO
            && b.iou(at) >= min_iou
    })?;
    alone_in(at, i, regions).then_some(i)
}

/// Whether `i` is the only region whose centre lies in `at`.
pub fn alone_in(at: &FBox, i: usize, regions: &[Region]) -> bool {
    let (x1, y1) = (at.left + at.width, at.top + at.height);
    let centred = |r: &Region| r.cx >= at.left && r.cx < x1 && r.cy >= at.top && r.cy < y1;
    regions
        .iter()
        .enumerate()
        .all(|(j, r)| j == i || !centred(r))
}

impl Track {
    /// The region this track, whose template matched R_n(0) at `at` with a good score,
    /// shrinks to (rule 20 of docs/core.md; `tracking.shrink_min_share` 0 disables): the
    /// [`inner_region`], at once when it is [`alone_in`] the match, else once one has
    /// stood inside for `tracking.shrink_frames` frames running. A uniform car is for a
    /// frame its front and its still middle as two regions, and its front must not be
    /// taken for the car.
    pub fn shrink_region(
        &mut self,
        at: &FBox,
        regions: &[Region],
        votes: &[Option<TargetClass>],
        tc: &TrackingConfig,
    ) -> Option<usize> {
        let inner = (tc.shrink_min_share > 0.0)
            .then(|| inner_region(at, self.class, regions, votes, tc.shrink_min_share))
            .flatten();
        self.inner_frames = running(self.inner_frames, inner.is_some());
        let alone = inner.is_some_and(|r| alone_in(at, r, regions));
        inner.filter(|_| alone || self.inner_frames >= tc.shrink_frames)
    }

    /// The region a person track whose template matched R_n(0) at `at` sheds to (rule 46
    /// of docs/core.md; `tracking.shed_frames` 0 disables): the [`vehicle_inside`] the
    /// match, once one has stood there for `shed_frames` frames running while the track
    /// moved at `shed_speed` x its box height a frame or more. The track was made on a car
    /// and a walker joined in one region, and follows the car.
    pub fn shed_region(
        &mut self,
        at: &FBox,
        regions: &[Region],
        votes: &[Option<TargetClass>],
        tc: &TrackingConfig,
    ) -> Option<usize> {
        let fast = self.velocity.0.hypot(self.velocity.1) >= tc.shed_speed * self.bbox.height;
        let inside = (tc.shed_frames > 0 && self.class == TargetClass::Human && fast)
            .then(|| vehicle_inside(at, regions, votes))
            .flatten();
        self.shed_frames = running(self.shed_frames, inside.is_some());
        inside.filter(|_| self.shed_frames >= tc.shed_frames)
    }

    /// The template's box at a match.
    pub fn template_box(&self, m: &Match) -> FBox {
        FBox {
            left: m.left as f32,
            top: m.top as f32,
            width: self.template.width as f32,
            height: self.template.height as f32,
        }
    }

    /// A new track from a potential target just classified: the template is trained on
    /// its motion region (§4: "classified motion regions are used as training templates").
    pub fn new(
        id: u64,
        class: TargetClass,
        p: &Potential,
        planes: Planes,
        tc: &TrackingConfig,
        crop: bool,
        mut template: Template,
    ) -> Self {
        let c = if crop {
            Crop::from_velocity(p.velocity.0, p.velocity.1)
        } else {
            Crop::default()
        };
        let bbox = FBox::of_region(&p.region).cropped(c);
        let (l, t) = (bbox.left as i32, bbox.top as i32);
        template.train(
            planes,
            l,
            t,
            bbox.width as u32,
            bbox.height as u32,
            tc.template_max_side,
            Crop::default(),
        );
        let mut track = Track {
            id,
            class,
            hist: p.hist,
            first_seq: p.first_seq,
            age: p.age,
            bbox,
            velocity: p.velocity,
            template,
            tpl_left: l,
            tpl_top: t,
            since_good: 0,
            since_support: 0,
            since_moving: 0,
            still_frames: 0,
            motion: Motion::Moving,
            score: 1.0,
            trajectory: [Point::default(); TRAJECTORY_LEN],
            traj_len: 0,
            traj_next: 0,
            dup_frames: 0,
            twin_count: 0,
            reported: true,
            young_map: false,
            entering_fast: false,
            lost: false,
            pending: Match::default(),
            report_inset: Inset::default(),
            image_size: (0.0, 0.0),
            origin: bbox.centre(),
            reach: 0.0,
            checkpoint: bbox.centre(),
            tracked: 0,
            shadow: (0, 0),
            peak_area: bbox.area(),
            peak_height: bbox.height,
            inner_frames: 0,
            shed_frames: 0,
            exiting: None,
        };
        track.push_trajectory();
        track
    }

    /// How far the box's centre has come from where the target was first tracked (px).
    pub fn came(&self) -> (f32, f32) {
        let (cx, cy) = self.bbox.centre();
        (cx - self.origin.0, cy - self.origin.1)
    }

    /// True when the centre is now at least `reach` px from where the target was first
    /// tracked and each of its last `steps` steps moved at least `min` px along the net
    /// direction of those steps: a target going somewhere, not a fragment of foliage whose
    /// box jumped once to a neighbouring clump and sat there (rule 45 of docs/core.md).
    pub fn goes_steadily(&self, reach: f32, steps: usize, min: f32) -> bool {
        if steps == 0 || self.traj_len <= steps {
            return false;
        }
        let back =
            |k: usize| self.trajectory[(self.traj_next + TRAJECTORY_LEN - 1 - k) % TRAJECTORY_LEN];
        let (first, last) = (back(steps), back(0));
        let (nx, ny) = (last.x - first.x, last.y - first.y);
        let net = nx.hypot(ny);
        let along = |k: usize| {
            let (p, q) = (back(k + 1), back(k));
            ((q.x - p.x) * nx + (q.y - p.y) * ny) / net
        };
        let (dx, dy) = self.came();
        dx.hypot(dy) >= reach && net > 0.0 && (0..steps).all(|k| along(k) >= min)
    }

    /// Rule 58: true when motion region `r`, matched with the template's top-left at `m`,
    /// is the template's top and the template's rows under it no longer look like the
    /// image there (`HIDDEN_ERROR_FACTOR`, `HIDDEN_ERROR_MARGIN`): the target's lower
    /// part is behind something standing in front of it. Its legs merely close to the
    /// ground's grey still look like the template's legs.
    fn lower_part_hidden(&self, p: Planes, m: &Match, r: &Region) -> bool {
        let t = &self.template;
        let cut = r.y1 as f32 - m.top as f32;
        let top_kept = (r.y0 as f32 - m.top as f32).abs() <= HIDDEN_ROWS;
        if !top_kept || cut < HIDDEN_ROWS || cut > t.height as f32 - HIDDEN_ROWS {
            return false;
        }
        let cut = cut as u32;
        let seen = t.mean_error(p, m.left, m.top, (0, cut));
        let below = t.mean_error(p, m.left, m.top, (cut, t.height));
        matches!((seen, below), (Some(seen), Some(below))
            if below > HIDDEN_ERROR_FACTOR * seen + HIDDEN_ERROR_MARGIN)
    }

    fn push_trajectory(&mut self) {
        let (x, y) = self.bbox.centre();
        self.trajectory[self.traj_next] = Point { x, y };
        self.traj_next = (self.traj_next + 1) % TRAJECTORY_LEN;
        self.traj_len = (self.traj_len + 1).min(TRAJECTORY_LEN);
    }

    /// Applies this frame's match: box, velocity, template, class histogram, motion state,
    /// loss. Returns the events it causes.
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &mut self,
        p: Planes,
        m: Match,
        region: Option<Region>,
        claim: Claim,
        class_of: Option<TargetClass>,
        tc: &TrackingConfig,
        vigil: bool,
    ) -> [Option<EventKind>; 2] {
        self.age += 1;
        self.score = m.score;
        let good = m.score >= tc.ncc_min;
        let old = self.bbox.centre();
        if good {
            self.since_good = 0;
            // A match the part search found inside a region of another class (a walker
            // beside a car leaving at the border) is not the region's box (rule 24). A
            // region rules 25 and 41 let the track grow to votes its class too.
            let own = class_of == Some(self.class);
            if m.shed {
                // Rule 46: the person's votes were the car's and the walker's together.
                self.hist = [0; 3];
                self.hist[class_slot(TargetClass::Vehicle)] = self.shed_frames;
                self.peak_area = 0.0;
                self.peak_height = 0.0;
            }
            let hidden = vigil && tc.hidden_lower_part && self.class == TargetClass::Human;
            let region_box = region
                .filter(|_| !claim.shared && (!m.inside || own || m.exit))
                .map(|r| (r, FBox::of_region(&r)))
                .filter(|(r, b)| {
                    let ratio = b.area() / self.bbox.area().max(1.0);
                    (REGION_MIN_RATIO..=REGION_MAX_RATIO).contains(&ratio)
                        || !vigil
                        || m.regrow
                        || m.shed
                        || m.exit
                        || (hidden && ratio >= HIDDEN_MIN_RATIO && self.lower_part_hidden(p, &m, r))
                })
                .map(|(_, b)| b);
            let crop = if tc.motion_crop {
                Crop::from_velocity(self.velocity.0, self.velocity.1)
            } else {
                Crop::default()
            };
            self.peak_area *= tc.regrow_keep();
            self.peak_height *= tc.regrow_keep();
            if let Some(b) = region_box {
                self.peak_area = self.peak_area.max(b.area());
                self.peak_height = self.peak_height.max(b.height);
            }
            let region_box = region_box.map(|b| {
                if vigil && self.class == TargetClass::Human && !m.shed && !m.exit {
                    feet_kept(b, &self.bbox, self.peak_height, tc.keep_height)
                } else {
                    b
                }
            });
            self.bbox = match region_box {
                Some(b) if vigil => b,
                Some(b) => b.cropped(crop),
                None => {
                    let (tx, ty) = centre_of(&self.template, m.left, m.top);
                    FBox {
                        left: tx - self.bbox.width / 2.0,
                        top: ty - self.bbox.height / 2.0,
                        ..self.bbox
                    }
                }
            };
            let new = self.bbox.centre();
            let d = (new.0 - old.0, new.1 - old.1);
            self.velocity = if vigil {
                (0.5 * (self.velocity.0 + d.0), 0.5 * (self.velocity.1 + d.1))
            } else {
                d
            };
            let (tw, th) = (self.template.width as f32, self.template.height as f32);
            let resized =
                (self.bbox.width - tw).abs() > 0.2 * tw || (self.bbox.height - th).abs() > 0.2 * th;
            let at = centre_of(&self.template, m.left, m.top);
            let displaced = off_box(at, (tw, th), &self.bbox, tc.reanchor_offset);
            // Rule 43: a lone region is where the target is, not what it looks like.
            if vigil && region_box.is_some() && (resized || displaced) && !m.lone {
                self.tpl_left = self.bbox.left as i32;
                self.tpl_top = self.bbox.top as i32;
                self.template.train(
                    p,
                    self.tpl_left,
                    self.tpl_top,
                    self.bbox.width as u32,
                    self.bbox.height as u32,
                    tc.template_max_side,
                    Crop::default(),
                );
            } else {
                self.tpl_left = m.left;
                self.tpl_top = m.top;
                let crop = if tc.motion_crop && !vigil {
                    Crop::from_velocity(self.velocity.0, self.velocity.1)
                } else {
                    Crop::default()
                };
                if !claim.hold_template && !m.lone {
                    self.template.update(p, m.left, m.top, tc.alpha, crop);
                }
            }
        } else {
            self.since_good += 1;
        }
        if vigil {
            // Motion support: a matched region that moves. A target that has stopped
            // (a car at a crossing) is supported by a good match where it stands, for up
            // to `max_still_frames`.
            let moving = region.is_some_and(|r| r.is_moving());
            self.since_moving = if moving { 0 } else { self.since_moving + 1 };
            let parked = self.motion == Motion::Stationary && good && self.may_park(tc);
            let supported = moving || parked;
            self.since_support = if supported { 0 } else { self.since_support + 1 };
        }
        self.push_trajectory();
        let mut events = [None, None];
        if let (Some(c), true) = (class_of, good) {
            self.hist[class_slot(c)] += 1;
            let (peak, _) = histogram_peak(&self.hist);
            if peak != self.class {
                events[0] = Some(EventKind::TargetClassChanged {
                    from: self.class,
                    to: peak,
                });
                self.class = peak;
            }
        }
        events[1] = self.update_motion(tc);
        let no_support =
            vigil && tc.motion_support_frames > 0 && self.since_support > tc.motion_support_frames;
        if self.since_good > tc.lost_after || no_support || (vigil && self.sways_in_place(tc)) {
            self.lost = true;
        }
        events
    }

    /// True when the target sways in place rather than going somewhere, checked every
    /// `min_reach_frames` frames tracked, unless it has stopped: at the first check, its
    /// centre has never got `min_reach` x image width from where it was first tracked; at
    /// each later one, it has not got that far from where it was at the check before. A
    /// fragment of foliage whose box jumps between leaf clumps may get that far once, at
    /// its first frames, and then jitter in place for as long as the tree sways.
    fn sways_in_place(&mut self, tc: &TrackingConfig) -> bool {
        self.tracked = self.tracked.saturating_add(1);
        let (dx, dy) = self.came();
        self.reach = self.reach.max(dx.hypot(dy));
        let n = tc.min_reach_frames;
        if n == 0 || self.tracked % n != 0 {
            return false;
        }
        let r = tc.min_reach * self.image_size.0;
        let (cx, cy) = self.bbox.centre();
        let (px, py) = std::mem::replace(&mut self.checkpoint, (cx, cy));
        let stuck = if self.tracked == n {
            self.reach < r
        } else {
            (cx - px).hypot(cy - py) < r
        };
        stuck && self.motion != Motion::Stationary
    }

    fn update_motion(&mut self, tc: &TrackingConfig) -> Option<EventKind> {
        let speed = (self.velocity.0.powi(2) + self.velocity.1.powi(2)).sqrt();
        if speed < tc.stop_speed {
            self.still_frames += 1;
        } else {
            self.still_frames = 0;
        }
        match self.motion {
            Motion::Moving if self.still_frames >= tc.stop_frames => {
                self.motion = Motion::Stationary;
                Some(EventKind::TargetStopped)
            }
            Motion::Stationary if speed > 2.0 * tc.stop_speed => {
                self.motion = Motion::Moving;
                Some(EventKind::TargetMoving)
            }
            _ => None,
        }
    }

    /// True when the target may be kept by a good match where it stands once it has
    /// stopped: a vehicle, or a person when `tracking.park_people` is set. A ghost (where a
    /// walker was when the background learnt it) correlates with itself and held person
    /// tracks on nothing.
    pub fn may_park(&self, tc: &TrackingConfig) -> bool {
        self.class == TargetClass::Vehicle || tc.park_people
    }

    /// True when `(x, y)` is inside the box grown by `margin` pixels.
    pub fn contains(&self, x: f32, y: f32, margin: f32) -> bool {
        self.bbox.contains(x, y, margin)
    }

    /// True when the target has left the image (under a quarter of its box is inside).
    pub fn leaves(&self, width: usize, height: usize) -> bool {
        let b = &self.bbox;
        let ix = (b.left + b.width).min(width as f32) - b.left.max(0.0);
        let iy = (b.top + b.height).min(height as f32) - b.top.max(0.0);
        ix <= 0.0 || iy <= 0.0 || ix * iy < 0.25 * b.area()
    }

    /// The box grown by `margin`, clipped to the image, as `x0, y0, x1, y1` (exclusive).
    pub fn pixel_box(
        &self,
        width: usize,
        height: usize,
        margin: i32,
    ) -> Option<(usize, usize, usize, usize)> {
        let b = &self.bbox;
        let x0 = (b.left.floor() as i32 - margin).clamp(0, width as i32) as usize;
        let y0 = (b.top.floor() as i32 - margin).clamp(0, height as i32) as usize;
        let x1 = ((b.left + b.width).ceil() as i32 + margin).clamp(0, width as i32) as usize;
        let y1 = ((b.top + b.height).ceil() as i32 + margin).clamp(0, height as i32) as usize;
        (x1 > x0 && y1 > y0).then_some((x0, y0, x1, y1))
    }

    /// Reported once announced (a tentative track born in clutter is not, until it proves
    /// itself), when classified human or vehicle (clutter never is); in vigil mode only
    /// while its matches are good (a target coasting on a poor match is not shown).
    pub fn reportable(&self, vigil: bool) -> bool {
        self.reported && self.class != TargetClass::Other && (!vigil || self.since_good <= 1)
    }

    /// The box as reported: less its shadow, shrunk by `report_inset` and clipped to the
    /// image (a target leaving the image is seen only in part).
    pub fn reported_box(&self) -> FBox {
        reported_box(&self.bbox, self.shadow, self.report_inset, self.image_size)
    }

    /// Writes the track into `t` (reusing its trajectory buffer).
    pub fn write_target(&self, t: &mut Target) {
        let (cx, cy) = self.bbox.centre();
        let (_, share) = histogram_peak(&self.hist);
        let b = &self.reported_box();
        t.id = self.id;
        t.class = self.class;
        t.confidence = share;
        t.bbox = BBox {
            left: b.left.round() as i32,
            top: b.top.round() as i32,
            width: b.width.round().max(1.0) as u32,
            height: b.height.round().max(1.0) as u32,
        };
        t.centroid = Point { x: cx, y: cy };
        t.velocity = Point {
            x: self.velocity.0,
            y: self.velocity.1,
        };
        t.age = self.age;
        t.first_seq = self.first_seq;
        t.motion = self.motion;
        t.trajectory.clear();
        let start = (self.traj_next + TRAJECTORY_LEN - self.traj_len) % TRAJECTORY_LEN;
        for k in 0..self.traj_len {
            t.trajectory
                .push(self.trajectory[(start + k) % TRAJECTORY_LEN]);
        }
    }
}

/// `b` less its side shadow columns (never more than a third of its width a side), shrunk
/// by `inset` (never more than a quarter of its width or height), clipped to an image of
/// `size` (0 = not clipped).
fn reported_box(b: &FBox, shadow: (u16, u16), inset: Inset, size: (f32, f32)) -> FBox {
    let sl = f32::from(shadow.0).min(b.width / 3.0);
    let sr = f32::from(shadow.1).min(b.width / 3.0);
    let k = inset.side.min(0.25 * b.width).min(0.25 * b.height);
    let kt = inset.top.min(0.25 * b.height);
    let kb = inset.bottom.min(0.25 * b.height);
    let (mut x0, mut y0) = (b.left + sl + k, b.top + kt);
    let (mut x1, mut y1) = (b.left + b.width - sr - k, b.top + b.height - kb);
    let (w, h) = size;
    if w > 0.0 && h > 0.0 {
        x0 = x0.clamp(0.0, w - 1.0);
        y0 = y0.clamp(0.0, h - 1.0);
        x1 = x1.clamp(x0 + 1.0, w);
        y1 = y1.clamp(y0 + 1.0, h);
    }
    FBox {
        left: x0,
        top: y0,
        width: x1 - x0,
        height: y1 - y0,
    }
}

/// Share of a track's box inside an older reported track's box that makes it a piece of
/// that target ([`drop_duplicates`]).
const INSIDE_SHARE: f32 = 0.9;

/// Two tracks on one object (a target split by differencing and classified twice): when
/// their boxes overlap (IoU > 0.5), or the younger's box lies inside the older's and the
/// older is reported (rule 26 of docs/core.md: a piece of a walker, such as its torso,
/// tracked beside the walker), and they move alike for 3 frames, the younger is dropped.
/// Crossing targets overlap too, but move differently.
pub fn drop_duplicates(tracks: &mut [Track]) {
    for i in 0..tracks.len() {
        let mut dup = false;
        for j in 0..tracks.len() {
            if i == j || tracks[j].lost || tracks[j].id > tracks[i].id {
                continue;
            }
            let (a, b) = (&tracks[i], &tracks[j]);
            if moves_alike(a, b)
                && (a.bbox.iou(&b.bbox) > 0.5 || (b.reported && a.bbox.inside(&b.bbox)))
            {
                dup = true;
            }
        }
        let t = &mut tracks[i];
        t.dup_frames = if dup { t.dup_frames + 1 } else { 0 };
        if t.dup_frames >= 3 {
            t.lost = true;
        }
    }
}

/// True when two tracks' velocities differ by under 1 px a frame: one target's pieces or
/// twins move alike, crossing targets do not.
fn moves_alike(a: &Track, b: &Track) -> bool {
    let dv = ((a.velocity.0 - b.velocity.0).powi(2) + (a.velocity.1 - b.velocity.1).powi(2)).sqrt();
    dv < 1.0
}

/// Rule 42 (`tracking.twin_frames`): two tracks of one class whose boxes are centred in
/// one motion region, a region no more than `twin_max_growth` times the larger box (one
/// target's, not two side by side), that move alike (within 1 px a frame), are twins on
/// one target. The one whose box fits the region worse (lower IoU; the younger on a tie)
/// is dropped once it has been so for `twin_frames` frames running. Two walkers crossing
/// make one region; the track whose template took in both may come out of it on the other
/// walker, where both tracks then claim one region, so neither takes the region's box and
/// their boxes, fixed in size, overlap under [`drop_duplicates`]'s IoU.
pub fn drop_twins(tracks: &mut [Track], regions: &[Region], tc: &TrackingConfig) {
    if tc.twin_frames == 0 {
        return;
    }
    for i in 0..tracks.len() {
        let twin = twin_of(tracks, i, regions, tc.twin_max_growth);
        let t = &mut tracks[i];
        t.twin_count = if twin { t.twin_count + 1 } else { 0 };
        if t.twin_count >= tc.twin_frames {
            t.lost = true;
        }
    }
}

/// True when track `i` is the worse-fitting of two twins (rule 42, [`drop_twins`]).
fn twin_of(tracks: &[Track], i: usize, regions: &[Region], max_growth: f32) -> bool {
    let a = &tracks[i];
    let Some(r) = (!a.lost)
        .then(|| region_at(a.bbox.centre(), regions))
        .flatten()
    else {
        return false;
    };
    let rb = FBox::of_region(&regions[r]);
    let fits = a.bbox.iou(&rb);
    tracks.iter().enumerate().any(|(j, b)| {
        let one = rb.area() <= max_growth * a.bbox.area().max(b.bbox.area());
        let other_fits = b.bbox.iou(&rb);
        let worse = fits < other_fits || (fits == other_fits && a.id > b.id);
        j != i
            && !b.lost
            && b.class == a.class
            && moves_alike(a, b)
            && one
            && worse
            && region_at(b.bbox.centre(), regions) == Some(r)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fbox(left: f32, top: f32, width: f32, height: f32) -> FBox {
        FBox {
            left,
            top,
            width,
            height,
        }
    }

    #[test]
    fn reported_box_leaves_out_shadow_and_insets() {
        let inset = Inset {
            side: 1.0,
            top: 0.0,
            bottom: 2.0,
        };
        // A walker's region 10 wide, 30 high, with 2 shadow columns at its left.
        let b = fbox(10.0, 20.0, 10.0, 30.0);
        assert_eq!(
            reported_box(&b, (2, 0), inset, (0.0, 0.0)),
            fbox(13.0, 20.0, 6.0, 28.0)
        );
        // A distant walker 4 x 6: no inset over a quarter of the box.
        let b = fbox(100.0, 50.0, 4.0, 6.0);
        assert_eq!(
            reported_box(&b, (0, 0), inset, (0.0, 0.0)),
            fbox(101.0, 50.0, 2.0, 4.5)
        );
        // The shadow never takes over a third a side; the box is clipped to the image.
        let b = fbox(-3.0, 230.0, 30.0, 20.0);
        let none = Inset::default();
        assert_eq!(
            reported_box(&b, (20, 20), none, (320.0, 240.0)),
            fbox(7.0, 230.0, 10.0, 10.0)
        );
    }

    fn region(x0: u32, y0: u32, x1: u32, y1: u32, support: u32) -> Region {
        Region::filled(x0, y0, x1, y1, support)
    }

    #[test]
    fn a_match_far_from_the_prediction_is_worth_less() {
        // Mixed-traffic seed 202, frame 126: the other walker's region matched at 0.69,
        // 23 px back from the prediction, with a gate of 23 px; say the track's own
        // walker's region matched at 0.60, one pixel on.
        let (from, gate) = ((128, 58), 23.0);
        let own = candidate_key(0.60, (129, 58), from, gate, 0.4);
        let other = candidate_key(0.69, (105, 58), from, gate, 0.4);
        assert!(own > other, "{own} {other}");
        assert_eq!(candidate_key(0.60, from, from, gate, 0.4), 0.60);
        // With the weight 0 the score alone decides.
        let other = candidate_key(0.69, (105, 58), from, gate, 0.0);
        assert!(candidate_key(0.60, (129, 58), from, gate, 0.0) < other);
    }

    #[test]
    fn a_walkers_legs_keep_the_walkers_height() {
        // Distant-targets seed 202, walker 6: a box 9 x 15 (rows 107-122), then its
        // region only the legs, 9 x 7 at rows 115-122.
        let last = fbox(165.0, 107.0, 9.0, 15.0);
        let legs = fbox(165.0, 115.0, 9.0, 7.0);
        let kept = feet_kept(legs, &last, 15.0, 0.2);
        assert_eq!((kept.top, kept.height, kept.width), (107.0, 15.0, 9.0));
        // A box only a little shorter, or off the feet (the head and torso of a walker
        // whose legs went missing), or with the rule off, is left as it is.
        let nearly = FBox {
            top: 110.0,
            height: 12.0,
            ..legs
        };
        assert_eq!(feet_kept(nearly, &last, 15.0, 0.2), nearly);
        let upper = FBox {
            top: 107.0,
            height: 7.0,
            ..legs
        };
        assert_eq!(feet_kept(upper, &last, 15.0, 0.2), upper);
        assert_eq!(feet_kept(legs, &last, 15.0, 0.0), legs);
        // Light-switch seed 102, frames 69-70: a walker 68 rows tall lost its legs against
        // the ground, its box the torso, 23 x 47 at rows 160-207; the next region, the
        // torso again, 22 x 42, ends within a tenth of the height of that box's bottom.
        // That bottom is the torso's, not the feet: the box is not grown upward over the
        // wall above the head.
        let torso_then = fbox(28.0, 160.0, 23.0, 47.0);
        let torso = fbox(32.0, 160.0, 22.0, 42.0);
        assert_eq!(feet_kept(torso, &torso_then, 68.0, 0.15), torso);
    }

    #[test]
    fn a_ghost_beside_a_moving_walker_is_no_candidate() {
        // The ghost: 10 % of it moving; the walker beside it: 60 %.
        let ghost = Region::filled(134, 75, 146, 102, 32);
        let walker = Region::filled(146, 76, 157, 102, 172);
        let regions = [ghost, walker];
        let least = least_moving_share(&regions, |_| true, 0.33);
        assert!(ghost.moving_share() < least, "{least}");
        assert!(walker.moving_share() >= least, "{least}");
        // Alone, the ghost (or a target that stopped) is still a candidate.
        let least = least_moving_share(&regions, |r| r.x0 == 134, 0.33);
        assert!(ghost.moving_share() >= least, "{least}");
        // Off, every region is.
        assert_eq!(least_moving_share(&regions, |_| true, 0.0), 0.0);
    }

    #[test]
    fn a_vehicle_track_grows_to_the_car_it_matched_inside() {
        use TargetClass::{Human, Vehicle};
        // Mixed-traffic seed 202, frame 80: a car's track made while the car came into
        // view, 48 x 39, its template matched at 146..194 inside the car's region,
        // 58..196 x 132..179, which votes vehicle.
        let bbox = FBox {
            left: 146.0,
            top: 139.0,
            width: 48.0,
            height: 39.0,
        };
        let car = region(58, 132, 196, 179, 1000);
        let grown = |r: Region, vote, growth| {
            vehicle_whole(&bbox, &bbox, &[r], &[Some(vote)], growth, 320).is_some()
        };
        assert!(grown(car, Vehicle, 6.0));
        // Larger than allowed (3.5 x the box), another class's, taller than wide, or
        // not holding the match: the box stays.
        assert!(!grown(car, Vehicle, 3.0));
        assert!(!grown(car, Human, 6.0));
        assert!(!grown(region(140, 60, 200, 180, 1000), Vehicle, 6.0));
        assert!(!grown(region(58, 132, 180, 179, 1000), Vehicle, 6.0));
        // A region without moving pixels (a ghost) is not the car.
        let mut ghost = car;
        ghost.support = 0;
        assert!(!grown(ghost, Vehicle, 6.0));
    }

    #[test]
    fn a_walker_does_not_step_back() {
        // Behind-pole seed 108, frame 106: a walker going left at 1.3 px a frame; the
        // best match where its template was moved it 4 px right, onto the wall behind.
        let v = (-1.3, 0.0);
        assert!(steps_back((4, 0), v, 2.0));
        // Forward, back by no more than 2 px, across the motion, too slow, or off: not.
        assert!(!steps_back((-4, 0), v, 2.0));
        assert!(!steps_back((2, 0), v, 2.0));
        assert!(!steps_back((0, 4), v, 2.0));
        assert!(!steps_back((4, 0), (-0.4, 0.0), 2.0));
        assert!(!steps_back((4, 0), v, 0.0));
        // Along a diagonal velocity, by the move's component along it.
        assert!(steps_back((3, 3), (-1.0, -1.0), 2.0));
        assert!(!steps_back((3, -3), (-1.0, -1.0), 2.0));
    }

    #[test]
    fn a_vehicle_track_grows_to_the_part_of_its_car_in_view() {
        // Car-stops seed 127, frame 45: a car's track 40 x 37 at the left border, its 34 x
        // 31 template matched at 11, 146, inside the car's region, 0..44 x 136..178, which
        // votes nothing (cut by the border, 42 rows for 44 columns).
        let bbox = fbox(0.0, 141.0, 40.0, 37.0);
        let at = fbox(11.0, 146.0, 34.0, 31.0);
        let part = region(0, 136, 44, 178, 800);
        let grown = |r: Region, vote: Option<TargetClass>| {
            vehicle_whole(&at, &bbox, &[r], &[vote], 6.0, 320) == Some(0)
        };
        assert!(grown(part, None));
        // The same at the right border.
        let (bbox_r, at_r) = (
            fbox(280.0, 141.0, 40.0, 37.0),
            fbox(275.0, 146.0, 34.0, 31.0),
        );
        let part_r = region(276, 136, 320, 178, 800);
        assert!(vehicle_whole(&at_r, &bbox_r, &[part_r], &[None], 6.0, 320).is_some());
        // Not cut by a side, a vote of another class, not holding the match, taller than
        // 1.25 x the box (the car merged with a walker), larger than the growth allows, or
        // a ghost: the box stays.
        assert!(!grown(region(2, 136, 46, 178, 800), None));
        assert!(!grown(part, Some(TargetClass::Human)));
        assert!(!grown(region(0, 136, 30, 178, 800), None));
        assert!(!grown(region(0, 120, 60, 178, 800), None));
        assert!(vehicle_whole(&at, &bbox, &[part], &[None], 1.2, 320).is_none());
        let mut ghost = part;
        ghost.support = 0;
        assert!(!grown(ghost, None));
    }

    #[test]
    fn a_track_leaving_through_a_border_does_not_turn_back_there() {
        // Mixed-traffic seed 201: a walker's 34 x 57 box, 17.5 px beyond the left border,
        // moving left at 3.7 px per frame; the match would move its template 24 px right,
        // onto the car entering there.
        let (size, v, across) = ((320, 240), (-3.7, 0.0), (-150.0, 0.0));
        let b = fbox(-17.5, 143.0, 34.0, 57.0);
        assert!(turns_back_at_border(&b, v, across, (24, 0), size, 2.0));
        // Moving on out, or back by no more than `turn`, or with the rule off: not.
        assert!(!turns_back_at_border(&b, v, across, (-4, 0), size, 2.0));
        assert!(!turns_back_at_border(&b, v, across, (2, 0), size, 2.0));
        assert!(!turns_back_at_border(&b, v, across, (24, 0), size, 0.0));
        // Not beyond the border by a tenth of its width, or not moving out: not leaving.
        let edge = fbox(-3.0, 143.0, 34.0, 57.0);
        assert!(!turns_back_at_border(&edge, v, across, (24, 0), size, 2.0));
        assert!(!turns_back_at_border(
            &b,
            (0.3, 0.0),
            across,
            (24, 0),
            size,
            2.0
        ));
        // The same at the other three borders; through the top and the bottom, for a
        // track that has come that way by half its height.
        let right = fbox(303.5, 143.0, 34.0, 57.0);
        let (v, came) = ((3.7, 0.0), (150.0, 0.0));
        assert!(turns_back_at_border(&right, v, came, (-24, 0), size, 2.0));
        let top = fbox(100.0, -10.0, 34.0, 57.0);
        let (v, came) = ((0.0, -2.0), (0.0, -40.0));
        assert!(turns_back_at_border(&top, v, came, (0, 5), size, 2.0));
        // A walker's feet touching the bottom while its box jitters is not leaving
        // (pedestrians-occlusion seed 201: 3 px of a 77 px box below the image).
        let (v, came) = ((0.0, 2.0), (0.0, 60.0));
        let feet = fbox(99.0, 166.0, 37.0, 77.0);
        assert!(!turns_back_at_border(&feet, v, came, (0, -4), size, 2.0));
        let bottom = fbox(99.0, 200.0, 37.0, 77.0);
        assert!(turns_back_at_border(&bottom, v, came, (0, -4), size, 2.0));
        // Rule 48, pedestrian-crossing seed 109: a walker crossing right to left near the
        // camera, whose region was its legs for three frames; its box slid down with the
        // template to 9 px below the image. Its centre is 10.5 px below where it was
        // first tracked, under half its 73 px height: it walked across, not down.
        let slid = fbox(72.5, 176.0, 43.0, 73.0);
        let (v, came) = ((-2.2, 5.9), (-208.5, 10.5));
        assert!(!turns_back_at_border(&slid, v, came, (0, -5), size, 2.0));
        assert!(turns_back_at_border(
            &slid,
            v,
            (-208.5, 40.0),
            (0, -5),
            size,
            2.0
        ));
        // And through the top the same, the other way.
        let risen = fbox(72.5, -9.0, 43.0, 73.0);
        let v = (-2.2, -5.9);
        assert!(!turns_back_at_border(
            &risen,
            v,
            (-208.5, -10.5),
            (0, 5),
            size,
            2.0
        ));
        assert!(turns_back_at_border(
            &risen,
            v,
            (-208.5, -40.0),
            (0, 5),
            size,
            2.0
        ));
    }

    #[test]
    fn a_torsos_template_is_searched_where_the_torso_is() {
        // A walker's region, 48 x 81 (mixed-traffic seed 201), and a template of its
        // torso, 17 x 45, predicted at (110, 152): the search starts there, not centred.
        let walker = region(100, 150, 148, 231, 700);
        assert_eq!(part_search_start(&walker, (17, 45), (110, 152)), (110, 152));
        // Predicted past the region's sides, the start is the nearest place inside it.
        assert_eq!(part_search_start(&walker, (17, 45), (90, 200)), (100, 186));
        assert_eq!(part_search_start(&walker, (17, 45), (140, 100)), (131, 150));
        // Along a side the region is no longer than the template: centred, as before.
        let narrow = region(100, 150, 110, 231, 300);
        assert_eq!(part_search_start(&narrow, (17, 45), (90, 160)), (97, 160));
    }

    #[test]
    fn a_cars_template_is_searched_where_it_covers_the_part_in_view() {
        // Car-crossing seed 202: the car's 81 x 38 template, predicted at (-33, 105), and
        // its region at the left border, 52 x 38, the part still in view. The start is
        // the place nearest the prediction where the template covers the region; the
        // centred search starts at (-14, 105), beyond the search's reach.
        let part = region(0, 105, 52, 143, 900);
        assert_eq!(cover_search_start(&part, (81, 38), (-33, 105)), (-29, 105));
        // Predicted where the template covers the region already: there.
        assert_eq!(cover_search_start(&part, (81, 38), (-10, 105)), (-10, 105));
        // Along a side the region is longer than the template: centred.
        let tall = region(0, 100, 52, 160, 900);
        assert_eq!(cover_search_start(&tall, (81, 38), (-33, 105)), (-29, 111));
    }

    #[test]
    fn a_piece_of_a_walker_grows_to_the_walkers_region() {
        use TargetClass::{Human, Vehicle};
        // The torso's box 17 x 45 and its match inside the walker's 48 x 81 region: 5.1x.
        let bbox = fbox(112.0, 152.0, 17.0, 45.0);
        let at = fbox(112.0, 153.0, 17.0, 45.0);
        let grows = |r: &Region, class, vote, max| grows_to_whole(&at, &bbox, class, r, vote, max);
        let walker = region(100, 150, 148, 231, 700);
        let grows_to = |r: Region| grows(&r, Human, Some(Human), 6.0);
        assert!(grows_to(walker));
        // Not past `max_growth`; a region near the box's size is the walker too.
        assert!(!grows(&walker, Human, Some(Human), 5.0));
        assert!(grows_to(region(108, 150, 136, 200, 500)));
        // Not a vehicle's track, nor a region that votes otherwise or none.
        assert!(!grows(&walker, Vehicle, Some(Human), 6.0));
        assert!(!grows(&walker, Human, Some(Vehicle), 6.0));
        assert!(!grows(&walker, Human, None, 6.0));
        // Not a region wider than tall (light changing round a walker), one that does
        // not hold the match, or one that does not move.
        assert!(!grows_to(region(90, 150, 160, 200, 700)));
        assert!(!grows_to(region(120, 150, 168, 231, 700)));
        assert!(!grows_to(region(100, 150, 148, 231, 0)));
    }

    #[test]
    fn a_cars_track_with_a_walkers_box_grows_to_the_car() {
        use TargetClass::{Human, Vehicle};
        // Distant-targets seed 102, frame 97: a track born as a person on a car's front,
        // a vehicle now by its votes, its box 8 x 11 inside the car's 28 x 9 region, whose
        // bottom is two rows above the box's: the region holds the match's centre and
        // most of it, not the whole of it (so rule 25's test would say no).
        let bbox = fbox(108.0, 89.0, 8.0, 11.0);
        let grows =
            |r: &Region, class, vote, max| grows_to_whole(&bbox, &bbox, class, r, vote, max);
        let car = region(104, 88, 132, 97, 200);
        let grows_to = |r: Region| grows(&r, Vehicle, Some(Vehicle), 6.0);
        assert!(grows_to(car));
        assert!(!holds(&FBox::of_region(&car), &bbox));
        // Not while the track is a person's, nor a region that votes otherwise.
        assert!(!grows(&car, Human, Some(Vehicle), 6.0));
        assert!(!grows(&car, Vehicle, Some(Human), 6.0));
        // Not past `max_growth` (2.9 x the box here), nor a region taller than wide, one
        // that does not hold the match's centre, or one without moving pixels.
        assert!(!grows(&car, Vehicle, Some(Vehicle), 2.5));
        assert!(!grows_to(region(104, 80, 116, 100, 200)));
        assert!(!grows_to(region(113, 88, 141, 97, 200)));
        assert!(!grows_to(region(104, 88, 132, 97, 0)));
    }

    /// A track of `class` on the box of `r`, moving at `velocity`.
    fn track_on(id: u64, class: TargetClass, r: Region, velocity: (f32, f32)) -> Track {
        use super::super::classifier::Features;
        let (image, motion) = (vec![0u8; 64 * 64], vec![0u8; 64 * 64]);
        let planes = Planes {
            image: &image,
            motion: &motion,
            width: 64,
            height: 64,
        };
        let f = Features::of_region(&r, 64 * 64);
        let mut p = Potential::new(r, f, Some(class), 1);
        p.velocity = velocity;
        let tc = TrackingConfig::default();
        Track::new(id, class, &p, planes, &tc, false, Template::default())
    }

    #[test]
    fn a_track_coming_into_view_takes_its_part_in_view() {
        use TargetClass::Vehicle;
        // Car-stops seed 104, frame 43: a car's track made on its first 28 columns in view
        // at the left (rows 141-176) matched 8 px on; the car's part in view is one region
        // 36 x 52 from the border, which the region search, centred on it, missed.
        let width = 320;
        let first = region(0, 141, 28, 176, 600);
        let at = fbox(8.0, 141.0, 28.0, 35.0);
        let part = region(0, 125, 36, 177, 888);
        let elsewhere = region(200, 100, 240, 140, 500);
        let mut car = track_on(1, Vehicle, first, (3.7, -0.5));
        assert_eq!(entry_region(&car, &at, &[elsewhere, part], width), Some(1));
        car.reported = false;
        assert_eq!(
            entry_region(&car, &at, &[elsewhere, part], width),
            None,
            "tentative"
        );
        // Not for a track going out, nor a region no larger than the box, one the border
        // does not cut, or one that does not move.
        let leaving = track_on(1, Vehicle, first, (-3.7, 0.0));
        assert_eq!(entry_region(&leaving, &at, &[part], width), None);
        let small = region(0, 141, 27, 176, 600);
        assert_eq!(entry_region(&car, &at, &[small], width), None);
        let uncut = region(1, 125, 37, 177, 888);
        assert_eq!(entry_region(&car, &at, &[uncut], width), None);
        let still = region(0, 125, 36, 177, 0);
        assert_eq!(entry_region(&car, &at, &[still], width), None);
        // At the right border, coming in leftwards, likewise.
        let first = region(292, 141, 320, 176, 600);
        let car = track_on(2, Vehicle, first, (-3.7, 0.0));
        let at = fbox(284.0, 141.0, 28.0, 35.0);
        let part = region(284, 125, 320, 177, 888);
        assert_eq!(entry_region(&car, &at, &[part], width), Some(0));
        let elsewhere_left = region(0, 125, 36, 177, 888);
        assert_eq!(entry_region(&car, &at, &[elsewhere_left], width), None);
    }

    #[test]
    fn a_person_track_moving_like_a_car_sheds_to_the_car() {
        use TargetClass::{Human, Vehicle};
        // Distant-targets seed 201, frames 37-39 (moved by -250, -75): a track made on a
        // car and a walker in one region, 21 x 26, goes 3.5 px a frame with the car; the
        // car's region, 20 x 10 at the top of the match, votes vehicle alone inside it,
        // and the walker's region has parted to the right.
        let tc = TrackingConfig::default();
        let pair = region(19, 5, 40, 31, 130);
        let at = FBox::of_region(&pair);
        let car = region(19, 5, 39, 15, 100);
        let walker = region(38, 14, 58, 31, 34);
        let (regions, votes) = ([car, walker], [Some(Vehicle), Some(Human)]);
        let mut t = track_on(1, Human, pair, (-3.5, 0.0));
        assert_eq!(t.shed_region(&at, &regions, &votes, &tc), None);
        assert_eq!(t.shed_region(&at, &regions, &votes, &tc), None);
        assert_eq!(t.shed_region(&at, &regions, &votes, &tc), Some(0));
        // The track takes the car's box and is a vehicle from then on.
        let (image, motion) = (vec![0u8; 64 * 64], vec![0u8; 64 * 64]);
        let planes = Planes {
            image: &image,
            motion: &motion,
            width: 64,
            height: 64,
        };
        let m = Match {
            score: 0.9,
            left: 19,
            top: 5,
            shed: true,
            ..Match::default()
        };
        let claim = Claim::default();
        let ev = t.apply(planes, m, Some(car), claim, Some(Vehicle), &tc, true);
        assert_eq!(t.class, Vehicle);
        assert_eq!(t.bbox, FBox::of_region(&car));
        assert!(matches!(
            ev[0],
            Some(EventKind::TargetClassChanged {
                from: Human,
                to: Vehicle
            })
        ));
        // Distant-targets seed 108 (moved by -50, -110): a walker's legs, 11 x 4, vote
        // vehicle inside its 13 x 11 box, but the walker goes 0.8 px a frame.
        let body = region(18, 11, 31, 22, 60);
        let legs = [region(20, 18, 31, 22, 30)];
        let mut w = track_on(2, Human, body, (0.8, 0.0));
        let at = FBox::of_region(&body);
        for _ in 0..5 {
            assert_eq!(w.shed_region(&at, &legs, &[Some(Vehicle)], &tc), None);
        }
        // At a car's pace it would shed; not when a frame without the car's region came
        // between, nor with another region centred in the match, a region without moving
        // pixels, a vehicle track, or the rule off.
        w.velocity = (3.5, 0.0);
        let times = |t: &mut Track, regions: &[Region], votes: &[Option<TargetClass>], tc| {
            (0..3)
                .map(|_| t.shed_region(&at, regions, votes, tc))
                .collect::<Vec<_>>()
        };
        let v = [Some(Vehicle)];
        assert_eq!(times(&mut w, &legs, &v, &tc), [None, None, Some(0)]);
        w.shed_frames = 1;
        assert_eq!(w.shed_region(&at, &[], &[], &tc), None);
        assert_eq!(times(&mut w, &legs, &v, &tc), [None, None, Some(0)]);
        let both = [legs[0], region(20, 11, 31, 17, 30)];
        let vv = [Some(Vehicle), Some(Human)];
        assert_eq!(times(&mut w, &both, &vv, &tc), [None; 3]);
        assert_eq!(
            times(&mut w, &[region(20, 18, 31, 22, 0)], &v, &tc),
            [None; 3]
        );
        let off = TrackingConfig {
            shed_frames: 0,
            ..TrackingConfig::default()
        };
        assert_eq!(times(&mut w, &legs, &v, &off), [None; 3]);
        w.class = Vehicle;
        assert_eq!(times(&mut w, &legs, &v, &tc), [None; 3]);
    }

    #[test]
    fn a_track_leaving_through_a_border_takes_its_part_in_view() {
        use TargetClass::{Human, Vehicle};
        let size = (320, 240);
        // Car-crossing seed 201, frame 36: the car's track, first tracked at the left
        // border, has the box it took at frame 35; the region is the car's last 75 px in
        // view, voting `other`.
        let mut car = track_on(1, Vehicle, region(0, 113, 56, 178, 1500), (15.5, 0.0));
        car.bbox = fbox(230.0, 113.0, 90.0, 66.0);
        let part = [region(245, 113, 320, 179, 1878)];
        assert_eq!(exit_side(&car, size), Some(Side::Right));
        assert_eq!(part_in_view(&car.bbox, Side::Right, &part, size), Some(0));
        // Not a region short of the border, one with no moving pixels, or one mostly
        // outside the box; of two, the one most inside it.
        let short = [region(245, 113, 318, 179, 1878)];
        assert_eq!(part_in_view(&car.bbox, Side::Right, &short, size), None);
        let still = [region(245, 113, 320, 179, 0)];
        assert_eq!(part_in_view(&car.bbox, Side::Right, &still, size), None);
        let below = [region(245, 160, 320, 239, 900)];
        assert_eq!(part_in_view(&car.bbox, Side::Right, &below, size), None);
        let two = [region(280, 150, 320, 239, 900), part[0]];
        assert_eq!(part_in_view(&car.bbox, Side::Right, &two, size), Some(1));
        // Not moving out, nor a box short of the border.
        car.velocity = (0.3, 0.0);
        assert_eq!(exit_side(&car, size), None);
        car.velocity = (15.5, 0.0);
        car.bbox.left = 220.0;
        assert_eq!(exit_side(&car, size), None);
        // Once leaving it keeps leaving while its box reaches the border, whatever its
        // velocity: illumination-drift seed 201, a walker's box jumped to its legs.
        car.bbox.left = 230.0;
        car.exiting = Some(Side::Right);
        car.velocity = (-1.5, 12.0);
        assert_eq!(exit_side(&car, size), Some(Side::Right));
        // A walker coming into view at the left whose box moves back out for a frame
        // has not come from the right: it is not leaving.
        let mut w = track_on(2, Human, region(0, 140, 24, 200, 300), (-1.0, 0.0));
        w.bbox = fbox(0.0, 140.0, 20.0, 60.0);
        assert_eq!(exit_side(&w, size), None);
        w.origin = (60.0, 170.0);
        assert_eq!(exit_side(&w, size), Some(Side::Left));
        // A track going more down than across is not leaving through a side; nor,
        // through the top or the bottom, is any track.
        w.velocity = (-1.0, 1.5);
        assert_eq!(exit_side(&w, size), None);
        let mut b = track_on(3, Vehicle, region(60, 180, 80, 240, 300), (0.0, 3.0));
        b.bbox = fbox(100.0, 180.0, 40.0, 60.0);
        b.origin = (120.0, 100.0);
        assert_eq!(exit_side(&b, size), None);
    }

    #[test]
    fn a_walker_goes_steadily_and_a_jumping_fragment_does_not() {
        // Moves the box's centre by `steps` and records each frame's place.
        let walk = |t: &mut Track, steps: &[(f32, f32)]| {
            for &(dx, dy) in steps {
                t.bbox.left += dx;
                t.bbox.top += dy;
                t.push_trajectory();
            }
        };
        let r = region(20, 30, 28, 52, 150);
        // Mixed-traffic seed 202: a walker in view from the first frame, 0.5-0.7 px a
        // frame; 4.8 px (clutter_warmup_reach at 320 px) is reached on the eighth step.
        let mut t = track_on(1, TargetClass::Human, r, (0.6, 0.0));
        walk(&mut t, &[(0.6, 0.0); 7]);
        assert!(!t.goes_steadily(4.8, 4, 0.3));
        walk(&mut t, &[(0.7, 0.1)]);
        assert!(t.goes_steadily(4.8, 4, 0.3));
        // 0 steps disables.
        assert!(!t.goes_steadily(4.8, 0, 0.3));
        // Clutter seed 354: a crown's fragment whose box jumped 9 px once, then sat.
        let mut f = track_on(2, TargetClass::Human, r, (0.0, 0.0));
        walk(
            &mut f,
            &[(-6.5, 6.5), (0.0, 0.0), (0.1, 0.0), (0.0, 0.0), (0.0, 0.1)],
        );
        assert!(!f.goes_steadily(4.8, 4, 0.3));
        // Back and forth goes nowhere steadily either, however far it got once.
        let mut b = track_on(3, TargetClass::Human, r, (0.0, 0.0));
        walk(
            &mut b,
            &[(3.0, 0.0), (3.0, 0.0), (-1.0, 0.0), (3.0, 0.0), (-1.0, 0.0)],
        );
        assert!(!b.goes_steadily(4.8, 4, 0.3));
    }

    #[test]
    fn a_track_whose_template_fails_takes_its_lone_region() {
        use TargetClass::{Human, Vehicle};
        // Light-switch seed 104, frame 79: the track's box 40 x 72 at (100, 138), moving
        // 3.5 px a frame; the walker's region 42 x 71 at (108, 139).
        let t = track_on(1, Human, region(100, 138, 140, 210, 500), (3.5, 0.0));
        let walker = region(108, 139, 150, 210, 700);
        let human = Some(Human);
        assert_eq!(lone_region(&t, &[walker], &[human], 0.5), Some(0));
        // Not a region of another class, a still one (a ghost), one too far from the
        // prediction or of another size, nor either of two that fit.
        assert_eq!(lone_region(&t, &[walker], &[Some(Vehicle)], 0.5), None);
        assert_eq!(lone_region(&t, &[walker], &[None], 0.5), None);
        let ghost = region(108, 139, 150, 210, 0);
        assert_eq!(lone_region(&t, &[ghost], &[human], 0.5), None);
        let far = region(130, 139, 172, 210, 700);
        assert_eq!(lone_region(&t, &[far], &[human], 0.5), None);
        let small = region(110, 160, 140, 210, 700);
        assert_eq!(lone_region(&t, &[small], &[human], 0.5), None);
        let twin = region(104, 140, 146, 211, 700);
        assert_eq!(lone_region(&t, &[walker, twin], &[human, human], 0.5), None);
        // The match centres the template on the region and is just good enough.
        let m = lone_match(&t, 0, &walker, 0.5);
        assert!(m.lone && m.region == Some(0) && m.score == 0.5);
        let at = t.template_box(&m).centre();
        let (cx, cy) = FBox::of_region(&walker).centre();
        assert!((at.0 - cx).abs() <= 1.0 && (at.1 - cy).abs() <= 1.0);
    }

    #[test]
    fn the_worse_fitting_of_two_twins_is_dropped() {
        use TargetClass::{Human, Vehicle};
        // Pedestrians-occlusion seed 102, frame 130: after two walkers crossed, track 1
        // (its box 12 x 33, from the pair's region) and track 2 (13 x 27) both follow
        // the walker in the 15 x 27 region; their boxes overlap at IoU 0.48.
        let walker = region(108, 77, 123, 104, 150);
        let older = track_on(1, Human, region(106, 70, 118, 103, 150), (-1.2, 0.0));
        let younger = track_on(2, Human, region(109, 74, 122, 101, 150), (-1.0, 0.0));
        assert!(older.bbox.iou(&younger.bbox) < 0.5);
        let tc = TrackingConfig::default();
        let run_with = |tc: &TrackingConfig, mut tracks: Vec<Track>, regions: &[Region], frames| {
            for _ in 0..frames {
                drop_twins(&mut tracks, regions, tc);
            }
            tracks.iter().map(|t| t.lost).collect::<Vec<_>>()
        };
        let run = |tracks, regions: &[Region], frames| run_with(&tc, tracks, regions, frames);
        let pair = vec![older.clone(), younger.clone()];
        // The older's box fits the region worse: it goes, after twin_frames frames.
        assert_eq!(
            run(pair.clone(), &[walker], tc.twin_frames - 1),
            [false, false]
        );
        assert_eq!(run(pair.clone(), &[walker], tc.twin_frames), [true, false]);
        // Not two walkers crossing (they move apart), not two side by side in a region
        // twice a box, not tracks of two classes, and not with the rule off.
        let mut crossing = pair.clone();
        crossing[1].velocity = (1.0, 0.0);
        assert_eq!(run(crossing, &[walker], 10), [false, false]);
        let wide = region(100, 70, 130, 104, 300);
        assert_eq!(run(pair.clone(), &[wide], 10), [false, false]);
        let mut car = pair.clone();
        car[0].class = Vehicle;
        assert_eq!(run(car, &[walker], 10), [false, false]);
        let off = TrackingConfig {
            twin_frames: 0,
            ..TrackingConfig::default()
        };
        assert_eq!(run_with(&off, pair, &[walker], 10), [false, false]);
    }

    #[test]
    fn a_box_nine_tenths_in_another_is_inside_it() {
        let walker = fbox(100.0, 150.0, 48.0, 81.0);
        assert!(fbox(112.0, 152.0, 17.0, 45.0).inside(&walker));
        // 2 of 17 columns out: 88 % in.
        assert!(!fbox(133.0, 152.0, 17.0, 45.0).inside(&walker));
        assert!(!fbox(200.0, 152.0, 17.0, 45.0).inside(&walker));
        assert!(!walker.inside(&fbox(112.0, 152.0, 17.0, 45.0)));
    }

    #[test]
    fn region_at_finds_the_region_holding_a_point() {
        let rs = [region(10, 10, 20, 30, 5), region(40, 10, 60, 30, 5)];
        assert_eq!(region_at((15.0, 20.0), &rs), Some(0));
        assert_eq!(region_at((40.0, 10.0), &rs), Some(1));
        // Boxes are half-open: x1 and y1 are outside.
        assert_eq!(region_at((20.0, 20.0), &rs), None);
        assert_eq!(region_at((50.0, 30.0), &rs), None);
        assert_eq!(region_at((30.0, 20.0), &[]), None);
    }

    #[test]
    fn a_track_whose_template_slid_off_its_walker_takes_the_walker_region() {
        use TargetClass::{Human, Vehicle};
        // The template matched R_n(0) at 25 x 42, 6 px above the walker's region, 24 x 44
        // (pedestrian-crossing seed 201): IoU 0.70.
        let at = fbox(169.0, 104.0, 25.0, 42.0);
        let walker = region(168, 110, 192, 154, 300);
        assert_eq!(
            slid_region(&at, Human, &[walker], &[Some(Human)], 0.5),
            Some(0)
        );
        let none =
            |rs: &[Region], votes: &[Option<TargetClass>]| slid_region(&at, Human, rs, votes, 0.5);
        // Not one of another class or none, one without moving pixels, one overlapping
        // under 0.5, one over 1.5 times the box (a merge) or under 1/1.5 of it.
        assert_eq!(none(&[walker], &[Some(Vehicle)]), None);
        assert_eq!(none(&[walker], &[None]), None);
        assert_eq!(none(&[region(168, 110, 192, 154, 0)], &[Some(Human)]), None);
        assert_eq!(
            none(&[region(168, 130, 192, 174, 300)], &[Some(Human)]),
            None
        );
        assert_eq!(
            none(&[region(160, 104, 200, 154, 300)], &[Some(Human)]),
            None
        );
        assert_eq!(
            none(&[region(172, 110, 190, 146, 300)], &[Some(Human)]),
            None
        );
        // Not when another region is centred in the match too (two walkers crossing).
        let other = region(185, 104, 195, 130, 100);
        let votes = [Some(Human), Some(Human)];
        assert_eq!(none(&[walker, other], &votes), None);
    }

    #[test]
    fn a_template_off_its_region_box_is_trained_again() {
        // A walker's region box, 12 x 24 centred at (107, 84); the template is 12 x 24.
        let b = fbox(101.0, 72.0, 12.0, 24.0);
        let tpl = (12.0, 24.0);
        // On the box, or within 0.15 of its side (1.8 px across, 3.6 px down): kept.
        assert!(!off_box((107.0, 84.0), tpl, &b, 0.15));
        assert!(!off_box((108.5, 87.0), tpl, &b, 0.15));
        // Its best place 5 px to the side and 4 up, on the pole: trained again.
        assert!(off_box((112.0, 80.0), tpl, &b, 0.15));
        assert!(off_box((107.0, 80.0), tpl, &b, 0.15));
        // Not on a box smaller than the template (part of the target), nor when disabled.
        let half = fbox(101.0, 84.0, 12.0, 12.0);
        assert!(!off_box((112.0, 80.0), tpl, &half, 0.15));
        assert!(!off_box((112.0, 80.0), tpl, &b, 0.0));
    }

    #[test]
    fn a_track_split_at_the_waist_regrows_to_the_whole_walker() {
        use TargetClass::{Human, Vehicle};
        // The track was a walker's whole 40 x 68 box; it took the upper half, 21 x 41,
        // when the walker's region split. The template matched there again.
        let peak = 40.0 * 68.0;
        let at = fbox(40.0, 162.0, 21.0, 41.0);
        let whole = region(37, 157, 77, 225, 400);
        assert_eq!(
            regrowth_region(&at, Human, peak, &[whole], &[Some(Human)], 1.2),
            Some(0)
        );
        // The first region that holds the match is taken; one beside it is not.
        let beside = region(100, 157, 140, 225, 400);
        assert_eq!(
            regrowth_region(
                &at,
                Human,
                peak,
                &[beside, whole],
                &[Some(Human), Some(Human)],
                1.2
            ),
            Some(1)
        );
        // Not a region of another class, one without moving pixels (a ghost), one that
        // does not hold the match (short of it by more than 2 pixels at the top), or one
        // larger than 1.2 x the largest box the track has had (a merge with a neighbour).
        let none = |r: Region, vote| regrowth_region(&at, Human, peak, &[r], &[vote], 1.2);
        assert_eq!(none(whole, Some(Vehicle)), None);
        assert_eq!(none(whole, None), None);
        assert_eq!(none(region(37, 157, 77, 225, 0), Some(Human)), None);
        assert_eq!(none(region(37, 165, 77, 225, 400), Some(Human)), None);
        assert_eq!(none(region(37, 157, 110, 225, 400), Some(Human)), None);
        // Within the margin the halo's coming and going is allowed for.
        assert_eq!(none(region(41, 163, 60, 225, 400), Some(Human)), Some(0));
        // 0 disables.
        assert_eq!(
            regrowth_region(&at, Human, peak, &[whole], &[Some(Human)], 0.0),
            None
        );
    }

    #[test]
    fn a_track_trained_on_a_walker_and_its_ghost_shrinks_to_the_walker() {
        use TargetClass::{Human, Vehicle};
        // The template, trained on a walker and the ghost where the walker stood when the
        // background started, 57 x 61, matched where it was; the walker's own region,
        // 35 x 61, lies inside it and the ghost's has been learnt away.
        let at = fbox(260.0, 139.0, 57.0, 61.0);
        let walker = region(258, 139, 293, 200, 500);
        assert_eq!(
            inner_region(&at, Human, &[walker], &[Some(Human)], 0.4),
            Some(0)
        );
        // Of two regions inside, the larger one; it is then not alone in the match, as
        // it is beside a region centred outside.
        let small = region(300, 150, 312, 200, 100);
        let votes = [Some(Human), Some(Human)];
        assert!(alone_in(&at, 0, &[walker]));
        assert!(!alone_in(&at, 1, &[small, walker]));
        assert!(alone_in(&at, 1, &[region(330, 150, 342, 200, 100), walker]));
        assert_eq!(
            inner_region(&at, Human, &[small, walker], &votes, 0.4),
            Some(1)
        );
        let none = |r: Region, vote| inner_region(&at, Human, &[r], &[vote], 0.4);
        // Not a region of another class or none, one without moving pixels, one reaching
        // out of the match by more than 2 pixels, one under 0.4 of the match's area (the
        // small one alone), or one under 0.85 of its height (a walker split at the waist:
        // rule 17 grows that back).
        assert_eq!(none(walker, Some(Vehicle)), None);
        assert_eq!(none(walker, None), None);
        assert_eq!(none(region(258, 139, 293, 200, 0), Some(Human)), None);
        assert_eq!(none(region(250, 139, 293, 200, 500), Some(Human)), None);
        assert_eq!(none(small, Some(Human)), None);
        assert_eq!(none(region(258, 139, 300, 180, 500), Some(Human)), None);
        // Within the margin the halo's coming and going is allowed for.
        assert_eq!(none(region(258, 137, 293, 202, 500), Some(Human)), Some(0));
        // A share of 1 takes no region smaller than the match.
        assert_eq!(
            inner_region(&at, Human, &[walker], &[Some(Human)], 1.0),
            None
        );
    }
}
