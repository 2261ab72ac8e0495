//! Temporal consistency (§3.1, §3.3): the list of potential targets, matched frame to frame
//! to motion regions by the mutual proximity rule, each with a class histogram of ID(x).

use super::classifier::Features;
use super::regions::Region;
use super::types::TargetClass;

/// Histogram slot of a class.
pub fn class_slot(c: TargetClass) -> usize {
    match c {
        TargetClass::Human => 0,
        TargetClass::Vehicle => 1,
        TargetClass::Other => 2,
    }
}

const SLOT_CLASS: [TargetClass; 3] = [TargetClass::Human, TargetClass::Vehicle, TargetClass::Other];

/// The histogram's peak and its share of all votes. Ties go to the earlier slot.
pub fn histogram_peak(hist: &[u32; 3]) -> (TargetClass, f32) {
    let total: u32 = hist.iter().sum();
    let mut best = 0;
    for i in 1..3 {
        if hist[i] > hist[best] {
            best = i;
        }
    }
    let share = if total == 0 {
        0.0
    } else {
        hist[best] as f32 / total as f32
    };
    (SLOT_CLASS[best], share)
}

/// A potential target P_n(i): a motion region that has persisted, and its class votes.
#[derive(Debug, Clone)]
pub struct Potential {
    pub region: Region,
    pub features: Features,
    pub hist: [u32; 3],
    /// Frames the target has been seen on (1 on its first).
    pub age: u32,
    pub first_seq: u64,
    pub start: (f32, f32),
    /// Largest distance of the centroid from where it was first seen (px).
    pub travel: f32,
    /// Length of the centroid's path (px): with `travel`, tells walking from swaying.
    pub path: f32,
    /// Centroid change on the last frame (px/frame).
    pub velocity: (f32, f32),
    /// Columns the region's cast shadow adds on its left and right (vigil mode).
    pub shadow: (u16, u16),
    /// Frames on which its region had moving pixels (three-frame support).
    pub moving_frames: u32,
    /// Columns `[x0, x1)` of its region when first seen: where an entering target's
    /// inner edge started.
    pub start_cols: (u32, u32),
    /// Its region came into view fast for its height on the last frame (rule 36).
    pub entering_fast: bool,
}

impl Potential {
    /// A new potential target; `class` is ID(x) of its region, `None` when the region
    /// cannot vote (it is cut by the image border).
    pub fn new(region: Region, features: Features, class: Option<TargetClass>, seq: u64) -> Self {
        let mut hist = [0; 3];
        if let Some(c) = class {
            hist[class_slot(c)] = 1;
        }
        Potential {
            region,
            features,
            hist,
            age: 1,
            first_seq: seq,
            start: (region.cx, region.cy),
            travel: 0.0,
            path: 0.0,
            velocity: (0.0, 0.0),
            shadow: (0, 0),
            moving_frames: u32::from(region.is_moving()),
            start_cols: (region.x0, region.x1),
            entering_fast: false,
        }
    }

    /// Its region moved on at least half the frames it was seen on: the pieces of a ghost
    /// left where a walker stood persist, and now and then take a moving pixel from the
    /// walker beside them.
    pub fn mostly_moving(&self) -> bool {
        2 * self.moving_frames >= self.age
    }

    /// How far the inner edge of a region entering at a side of a `w` x `h` image has
    /// moved since it was first seen (px; rule 32 of docs/core.md): the right edge of one
    /// cut by the left border when first seen and now, the left edge of one cut so by the
    /// right. 0 for any other region, and for one also cut at the top or bottom (a car
    /// coming down a road seen from above grows from a corner, and its travel stays the
    /// centroid's).
    pub fn entry_travel(&self, w: u32, h: u32) -> f32 {
        let r = &self.region;
        let (x0, x1) = self.start_cols;
        if r.y0 == 0 || r.y1 >= h {
            0.0
        } else if r.x0 == 0 && x0 == 0 {
            r.x1 as f32 - x1 as f32
        } else if r.x1 >= w && x1 >= w {
            x0 as f32 - r.x0 as f32
        } else {
            0.0
        }
    }

    /// Whether its inner edge came into view by at least the width it was first seen with
    /// (rule 55): a car entering was first seen as a slice at the border; a tree's crown
    /// cut by the border when the camera starts is as wide on its first frame as later.
    pub fn came_in_past_first_width(&self, w: u32, h: u32) -> bool {
        let (x0, x1) = self.start_cols;
        self.entry_travel(w, h) >= (x1 - x0) as f32
    }

    /// How far it must travel before it is classified (px; rule 34 of docs/core.md):
    /// `most`, or `size_share` x the longest side of its region if that is less, but not
    /// less than `least`. A target moves by its own size, so a distant walker 12 px tall
    /// at half a pixel a frame needs a third of the frames a width-based distance asks of
    /// it; pixel jitter does not shrink with the target, hence the floor.
    pub fn travel_needed(&self, most: f32, size_share: f32, least: f32) -> f32 {
        let r = &self.region;
        let side = r.width().max(r.height()) as f32;
        most.min((size_share * side).max(least))
    }

    /// Distance from where it was first seen over the length of the path it took there
    /// (1 for a straight walk; swaying foliage goes back and forth and scores low).
    pub fn straightness(&self) -> f32 {
        let net = (self.region.cx - self.start.0).hypot(self.region.cy - self.start.1);
        if self.path <= 0.0 {
            0.0
        } else {
            net / self.path
        }
    }

    /// True when it is clutter that persists (rule 56 of docs/core.md): it has been seen
    /// `frames` frames or more, ID(x) called it `other` on at least half of them, and it
    /// goes nowhere (straightness under `min_straightness`). A swaying crown is one such
    /// region, frame after frame.
    pub fn persists_as_clutter(&self, frames: u32, min_straightness: f32) -> bool {
        let other = self.hist[class_slot(TargetClass::Other)];
        self.age >= frames.max(1) && 2 * other >= self.age && self.straightness() < min_straightness
    }

    /// The potential target persisted into `region`. When the region's area changed by
    /// more than `max_area_change` times (either way; 0 disables), it is another object
    /// now (two merged, or one split off), and its history starts again from this region:
    /// otherwise a person standing still is promoted, and given the merged box, the moment
    /// a passing car's region swallows it (its centroid jumps, so it seems to travel).
    /// Likewise when its centroid moved further than `max_jump` times the larger side of
    /// the two boxes (0 disables): a target moves less than half its size in a frame, while
    /// the flickering fragments of a crown are matched from one leaf to the next and so
    /// seem to travel.
    pub fn extend(
        &mut self,
        region: Region,
        features: Features,
        class: Option<TargetClass>,
        max_area_change: f32,
        max_jump: f32,
        seq: u64,
    ) {
        let ratio = region.area.max(1) as f32 / self.region.area.max(1) as f32;
        let merged =
            max_area_change > 0.0 && (ratio > max_area_change || ratio * max_area_change < 1.0);
        let side = |r: &Region| r.width().max(r.height()) as f32;
        let jump = (region.cx - self.region.cx).hypot(region.cy - self.region.cy);
        let jumped = max_jump > 0.0 && jump > max_jump * side(&region).max(side(&self.region));
        if merged || jumped {
            *self = Potential::new(region, features, class, seq);
            return;
        }
        self.velocity = (region.cx - self.region.cx, region.cy - self.region.cy);
        self.path += self.velocity.0.hypot(self.velocity.1);
        self.region = region;
        self.features = features;
        if let Some(c) = class {
            self.hist[class_slot(c)] += 1;
        }
        self.age += 1;
        self.moving_frames += u32::from(region.is_moving());
        let d = ((region.cx - self.start.0).powi(2) + (region.cy - self.start.1).powi(2)).sqrt();
        self.travel = self.travel.max(d);
    }
}

/// True when `prev` and `cur` are both cut by one image border of a `width` x `height`
/// frame and `cur` is the larger: a target coming into view through that border, whose
/// region grows by what crossed it however fast that is (rule 44 of docs/core.md).
fn comes_into_view(prev: &Region, cur: &Region, width: u32, height: u32) -> bool {
    let one_border = (prev.x0 == 0 && cur.x0 == 0)
        || (prev.y0 == 0 && cur.y0 == 0)
        || (prev.x1 == width && cur.x1 == width)
        || (prev.y1 == height && cur.y1 == height);
    one_border && cur.area > prev.area
}

/// True when potential target `p` keeps its history into region `cur`, whose vote is
/// `vote`, however fast the region grew (rule 44): it comes into view through a border,
/// and neither it nor its history has looked like a person. A car's nose is no person;
/// a walker's slice is, and a walker's track trained from the slice in view, a frame or
/// two sooner, kept the slice's box (light-switch seed 146), so its history starts again
/// as before.
pub fn keeps_history_entering(
    p: &Potential,
    cur: &Region,
    vote: Option<TargetClass>,
    width: u32,
    height: u32,
) -> bool {
    let person = vote == Some(TargetClass::Human) || p.hist[class_slot(TargetClass::Human)] > 0;
    !person && comes_into_view(&p.region, cur, width, height)
}

/// The mutual proximity rule: previous point `i` and current point `j` match when each is
/// the other's nearest and they are closer than `gate[j]`. `matches[i]` is the index of
/// `i`'s current match or `u32::MAX`; `nearest` is scratch.
pub fn mutual_proximity(
    prev: impl Fn(usize) -> (f32, f32),
    n_prev: usize,
    cur: impl Fn(usize) -> (f32, f32),
    gate: impl Fn(usize) -> f32,
    n_cur: usize,
    matches: &mut Vec<u32>,
    nearest: &mut Vec<u32>,
) {
    const NONE: u32 = u32::MAX;
    let d2 = |a: (f32, f32), b: (f32, f32)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2);
    matches.clear();
    matches.resize(n_prev, NONE);
    nearest.clear();
    nearest.resize(n_cur, NONE);
    for (j, near) in nearest.iter_mut().enumerate() {
        let (c, g) = (cur(j), gate(j));
        let mut best = g * g;
        for i in 0..n_prev {
            let d = d2(prev(i), c);
            if d < best {
                best = d;
                *near = i as u32;
            }
        }
    }
    for (i, m) in matches.iter_mut().enumerate() {
        let p = prev(i);
        let mut best = (f32::INFINITY, NONE);
        for j in 0..n_cur {
            let d = d2(p, cur(j));
            if d < best.0 {
                best = (d, j as u32);
            }
        }
        if best.1 != NONE && nearest[best.1 as usize] == i as u32 {
            *m = best.1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_and_share() {
        assert_eq!(histogram_peak(&[1, 3, 0]), (TargetClass::Vehicle, 0.75));
        assert_eq!(histogram_peak(&[0, 0, 2]).0, TargetClass::Other);
        assert_eq!(histogram_peak(&[2, 2, 0]).0, TargetClass::Human);
    }

    fn region(x0: u32, x1: u32) -> Region {
        let area = (x1 - x0) * 20;
        Region {
            x0,
            y0: 0,
            x1,
            y1: 20,
            area,
            perimeter: 2 * (x1 - x0 + 20),
            cx: (x0 + x1) as f32 / 2.0,
            cy: 10.0,
            support: area,
        }
    }

    #[test]
    fn a_merge_starts_the_history_again() {
        let f = Features::default();
        let human = Some(TargetClass::Human);
        let mut p = Potential::new(region(0, 10), f, human, 1);
        p.extend(region(1, 11), f, human, 2.0, 0.0, 2);
        assert_eq!((p.age, p.hist, p.first_seq), (2, [2, 0, 0], 1));
        assert!(p.travel > 0.9);
        // A passing car swallows the region: 10 wide to 30, three times the area.
        p.extend(region(1, 31), f, Some(TargetClass::Vehicle), 2.0, 0.0, 3);
        assert_eq!((p.age, p.hist, p.first_seq), (1, [0, 1, 0], 3));
        assert_eq!((p.travel, p.path), (0.0, 0.0));
        // Twice the area is still the same object; 0 disables the rule.
        let mut q = Potential::new(region(0, 10), f, human, 1);
        q.extend(region(0, 20), f, human, 2.0, 0.0, 2);
        q.extend(region(0, 60), f, human, 0.0, 0.0, 3);
        assert_eq!((q.age, q.first_seq), (3, 1));
    }

    #[test]
    fn clutter_that_sways_in_place_persists_as_clutter() {
        let f = Features::default();
        let other = Some(TargetClass::Other);
        // A crown's region swaying 2 px to and fro: straightness 0 every other frame.
        let mut crown = Potential::new(region(0, 10), f, other, 1);
        for (k, x) in [2, 0, 2].into_iter().enumerate() {
            crown.extend(region(x, x + 10), f, other, 2.0, 0.5, 2 + k as u64);
        }
        assert!(!crown.persists_as_clutter(5, 0.4), "seen 4 frames, not 5");
        crown.extend(region(0, 10), f, other, 2.0, 0.5, 5);
        assert!(crown.persists_as_clutter(5, 0.4));
        // A region voted other that goes somewhere (a car ID(x) misjudges) does not.
        let mut going = Potential::new(region(0, 10), f, other, 1);
        for k in 1..5 {
            going.extend(region(2 * k, 2 * k + 10), f, other, 2.0, 0.5, 1 + k as u64);
        }
        assert!(!going.persists_as_clutter(5, 0.4));
        // Nor does a person swaying in place: only clutter counts as clutter.
        let human = Some(TargetClass::Human);
        let mut person = Potential::new(region(0, 10), f, human, 1);
        for (k, x) in [2, 0, 2, 0].into_iter().enumerate() {
            person.extend(region(x, x + 10), f, human, 2.0, 0.5, 2 + k as u64);
        }
        assert!(!person.persists_as_clutter(5, 0.4));
        // Nor a region that mostly casts no vote (traffic merged across a border).
        let mut unvoted = Potential::new(region(0, 10), f, other, 1);
        for (k, x) in [2, 0, 2, 0].into_iter().enumerate() {
            unvoted.extend(region(x, x + 10), f, None, 2.0, 0.5, 2 + k as u64);
        }
        assert!(!unvoted.persists_as_clutter(5, 0.4));
    }

    #[test]
    fn a_jump_starts_the_history_again() {
        let f = Features::default();
        let human = Some(TargetClass::Human);
        // Regions 10 x 20 (larger side 20): 9 pixels on is a walk, 11 a jump.
        let mut p = Potential::new(region(0, 10), f, human, 1);
        p.extend(region(9, 19), f, human, 2.0, 0.5, 2);
        assert_eq!((p.age, p.first_seq), (2, 1));
        p.extend(region(20, 30), f, human, 2.0, 0.5, 3);
        assert_eq!((p.age, p.first_seq, p.travel), (1, 3, 0.0));
        // 0 disables.
        p.extend(region(40, 50), f, human, 2.0, 0.0, 4);
        assert_eq!((p.age, p.first_seq), (2, 3));
    }

    #[test]
    fn a_region_growing_through_a_border_comes_into_view() {
        // Car-crossing seed 201, frames 11-12: the car's nose at the left border, 9 x 29 px,
        // then 25 x 32 (its region's area 182 -> 670 px, 3.7 times).
        let at = |x0, y0, x1, y1| Region::filled(x0, y0, x1, y1, 0);
        let (nose, more) = (at(0, 144, 9, 173), at(0, 144, 25, 176));
        assert!(comes_into_view(&nose, &more, 320, 240));
        // Shrinking at the border is leaving, not entering.
        assert!(!comes_into_view(&more, &nose, 320, 240));
        // Off the border now, or cut by another border than before: not entering there.
        assert!(!comes_into_view(&nose, &at(2, 144, 27, 176), 320, 240));
        assert!(!comes_into_view(&nose, &at(295, 144, 320, 176), 320, 240));
        // The same at the other three borders.
        assert!(comes_into_view(
            &at(300, 100, 320, 120),
            &at(280, 100, 320, 122),
            320,
            240
        ));
        assert!(comes_into_view(
            &at(100, 0, 110, 9),
            &at(100, 0, 112, 30),
            320,
            240
        ));
        assert!(comes_into_view(
            &at(100, 230, 110, 240),
            &at(100, 210, 112, 240),
            320,
            240
        ));
        // A potential target that has voted person, or whose region votes person now,
        // starts again (light-switch seed 146: a walker's slice at the right border).
        let f = Features::default();
        let car = Potential::new(nose, f, None, 1);
        assert!(keeps_history_entering(&car, &more, None, 320, 240));
        let vehicle = Some(TargetClass::Vehicle);
        assert!(keeps_history_entering(&car, &more, vehicle, 320, 240));
        let human = Some(TargetClass::Human);
        assert!(!keeps_history_entering(&car, &more, human, 320, 240));
        let walker = Potential::new(nose, f, human, 1);
        assert!(!keeps_history_entering(&walker, &more, None, 320, 240));
        assert!(!keeps_history_entering(
            &car,
            &at(2, 144, 27, 176),
            None,
            320,
            240
        ));
    }

    /// Columns `[x0, x1)`, rows `[y0, y1)`, filled and moving.
    fn rect(x0: u32, x1: u32, y0: u32, y1: u32) -> Region {
        Region::filled(x0, y0, x1, y1, (x1 - x0) * (y1 - y0))
    }

    #[test]
    fn a_small_target_travels_by_its_size() {
        let f = Features::default();
        let p = |x1, y1| Potential::new(rect(10, x1, 10, y1), f, None, 1);
        // 6 x 12 px: a tenth of 12 is under the floor of 5 px.
        assert_eq!(p(16, 22).travel_needed(6.4, 0.1, 5.0), 5.0);
        // 20 x 58 px: 5.8 px, between the floor and the most.
        assert!((p(30, 68).travel_needed(6.4, 0.1, 5.0) - 5.8).abs() < 1e-5);
        // 150 x 60 px, a car: the most.
        assert_eq!(p(160, 70).travel_needed(6.4, 0.1, 5.0), 6.4);
        // A size share of 0 leaves the floor; a floor above the most leaves the most.
        assert_eq!(p(30, 68).travel_needed(6.4, 0.0, 5.0), 5.0);
        assert_eq!(p(30, 68).travel_needed(6.4, 0.0, 9.0), 6.4);
    }

    #[test]
    fn an_entering_region_travels_by_its_inner_edge() {
        let f = Features::default();
        let human = Some(TargetClass::Human);
        let (w, h) = (100, 50);
        // A walker coming in at the left border: 3, 5, 7 columns in view. Its centroid
        // moves 2 px, its inner edge 4.
        let mut p = Potential::new(rect(0, 3, 10, 30), f, human, 1);
        p.extend(rect(0, 5, 10, 30), f, human, 2.0, 0.5, 2);
        p.extend(rect(0, 7, 10, 30), f, human, 2.0, 0.5, 3);
        assert_eq!(p.age, 3);
        assert!((p.travel - 2.0).abs() < 1e-6);
        assert_eq!(p.entry_travel(w, h), 4.0);
        // At the right border: 97..100 to 93..100.
        let mut q = Potential::new(rect(97, 100, 10, 30), f, human, 1);
        q.extend(rect(95, 100, 10, 30), f, human, 2.0, 0.5, 2);
        q.extend(rect(93, 100, 10, 30), f, human, 2.0, 0.5, 3);
        assert_eq!(q.entry_travel(w, h), 4.0);
        // Wholly in view now: the centroid's travel alone counts.
        q.extend(rect(92, 99, 10, 30), f, human, 2.0, 0.5, 4);
        assert_eq!(q.entry_travel(w, h), 0.0);
        // Also cut at the top (coming down a road from a corner), or in view from its
        // first frame and only touching the border later: 0.
        let mut c = Potential::new(rect(0, 3, 0, 20), f, human, 1);
        c.extend(rect(0, 7, 0, 20), f, human, 2.0, 0.5, 2);
        assert_eq!(c.entry_travel(w, h), 0.0);
        let mut d = Potential::new(rect(2, 8, 10, 30), f, human, 1);
        d.extend(rect(0, 7, 10, 30), f, human, 2.0, 0.5, 2);
        assert_eq!(d.entry_travel(w, h), 0.0);
    }

    #[test]
    fn mutual_proximity_rule() {
        // prev 0 at 0, prev 1 at 10; cur 0 at 1, cur 1 at 4, cur 2 at 50.
        let prev = [(0.0, 0.0), (10.0, 0.0)];
        let cur = [(1.0, 0.0), (4.0, 0.0), (50.0, 0.0)];
        let (mut m, mut n) = (Vec::new(), Vec::new());
        mutual_proximity(|i| prev[i], 2, |j| cur[j], |_| 20.0, 3, &mut m, &mut n);
        // prev 0 and cur 0 are each other's nearest; prev 1's nearest is cur 1 (6 away),
        // but cur 1's nearest is prev 0 (4 away): not mutual. cur 2 is beyond the gate.
        assert_eq!(m, vec![0, u32::MAX]);
        mutual_proximity(|i| prev[i], 2, |j| cur[j], |_| 0.5, 3, &mut m, &mut n);
        assert_eq!(m, vec![u32::MAX, u32::MAX]);
    }
}
