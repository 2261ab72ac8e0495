//! The clutter map: where transient motion regions have been dropped lately.
//!
//! Temporal consistency (§3.1) drops a potential target that finds no region on the next
//! frame: trees, flicker and noise make such transients, targets rarely do. Swaying
//! foliage makes them over and over in the same place, and now and then one of its
//! fragments persists long enough, and drifts far enough with the sway, to be classified.
//! The map remembers, on a coarse grid, how many transients each cell saw recently
//! (exponentially forgotten), so a target born where clutter lives must prove itself by
//! going somewhere before it is announced.

use super::regions::Region;

/// Side of a cell of the map, in pixels.
pub const CELL: usize = 8;

/// A count below this is forgotten (one transient, ten half-lives on).
pub const FORGOTTEN: f32 = 1.0 / 1024.0;

/// Counts of transients per cell, decayed every frame.
#[derive(Debug, Clone, Default)]
pub struct ClutterMap {
    cols: usize,
    rows: usize,
    counts: Vec<f32>,
    /// Frames the map has seen (decays).
    frames: u32,
}

impl ClutterMap {
    /// An empty map for `width` x `height` images.
    pub fn new(width: usize, height: usize) -> Self {
        let (cols, rows) = (width.div_ceil(CELL), height.div_ceil(CELL));
        ClutterMap {
            cols,
            rows,
            counts: vec![0.0; cols * rows],
            frames: 0,
        }
    }

    /// Forgets: every count is multiplied by `keep` (0-1). A count under [`FORGOTTEN`] is
    /// 0: decayed for ever, counts would become subnormal floats, which the CPU multiplies
    /// a hundred times slower (a quiet 1080p map then cost more than a millisecond a frame).
    pub fn decay(&mut self, keep: f32) {
        self.frames = self.frames.saturating_add(1);
        for c in &mut self.counts {
            let v = *c * keep;
            *c = if v < FORGOTTEN { 0.0 } else { v };
        }
    }

    /// Frames the map has learnt from.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// A transient was dropped: one count to every cell its box covers, and to the cells
    /// around them: foliage is one contiguous zone, its transients pock it here and there,
    /// and a fragment that persists is as often on a cell no transient has hit yet.
    pub fn add(&mut self, r: &Region) {
        let Some((c0, r0, c1, r1)) = self.cells(r.x0, r.y0, r.x1, r.y1) else {
            return;
        };
        let (c0, r0) = (c0.saturating_sub(1), r0.saturating_sub(1));
        let (c1, r1) = ((c1 + 1).min(self.cols), (r1 + 1).min(self.rows));
        for row in r0..r1 {
            for c in &mut self.counts[row * self.cols + c0..row * self.cols + c1] {
                *c += 1.0;
            }
        }
    }

    /// The largest count over the cells the box `[x0, x1) x [y0, y1)` covers.
    pub fn level(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> f32 {
        let Some((c0, r0, c1, r1)) = self.cells(x0, y0, x1, y1) else {
            return 0.0;
        };
        (r0..r1)
            .flat_map(|row| &self.counts[row * self.cols + c0..row * self.cols + c1])
            .fold(0.0, |a, &b| a.max(b))
    }

    /// Cells `[c0, c1) x [r0, r1)` the box covers, clipped to the map.
    fn cells(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> Option<(usize, usize, usize, usize)> {
        let c0 = (x0 as usize / CELL).min(self.cols);
        let r0 = (y0 as usize / CELL).min(self.rows);
        let c1 = (x1 as usize).div_ceil(CELL).min(self.cols);
        let r1 = (y1 as usize).div_ceil(CELL).min(self.rows);
        (c1 > c0 && r1 > r0).then_some((c0, r0, c1, r1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(x0: u32, y0: u32, x1: u32, y1: u32) -> Region {
        Region::filled(x0, y0, x1, y1, 0)
    }

    #[test]
    fn transients_are_counted_around_where_they_were_and_forgotten() {
        let mut m = ClutterMap::new(64, 40);
        // Cells 1-2 x 0 (pixels 8-23 x 0-7), and their neighbours: cells 0-3 x 0-1.
        m.add(&region(9, 2, 20, 6));
        m.add(&region(9, 2, 20, 6));
        assert_eq!(m.level(10, 0, 12, 4), 2.0);
        assert_eq!(m.level(26, 10, 30, 14), 2.0);
        assert_eq!(m.level(0, 0, 3, 3), 2.0);
        // Cells two away are not counted.
        assert_eq!(m.level(33, 0, 40, 7), 0.0);
        assert_eq!(m.level(8, 16, 20, 23), 0.0);
        // A box that touches a counted cell takes its count.
        assert_eq!(m.level(30, 14, 40, 20), 2.0);
        m.decay(0.5);
        assert_eq!(m.level(10, 0, 12, 4), 1.0);
        assert_eq!(m.frames(), 1);
    }

    #[test]
    fn counts_decay_to_zero_not_to_subnormals() {
        let mut m = ClutterMap::new(16, 16);
        m.add(&region(0, 0, 4, 4));
        for _ in 0..20 {
            m.decay(0.5);
        }
        assert!(m.counts.iter().all(|&c| c == 0.0));
        m.add(&region(0, 0, 4, 4));
        m.decay(0.5);
        assert_eq!(m.level(0, 0, 4, 4), 0.5);
    }

    #[test]
    fn boxes_at_the_border_are_clipped() {
        // 5 x 4 cells; the last one (32-39 x 24-29) and its neighbours.
        let mut m = ClutterMap::new(38, 30);
        m.add(&region(35, 25, 38, 30));
        assert_eq!(m.level(37, 29, 38, 30), 1.0);
        assert_eq!(m.level(24, 16, 25, 17), 1.0);
        assert_eq!(m.level(0, 0, 4, 4), 0.0);
        assert_eq!(m.level(100, 100, 110, 110), 0.0);
    }
}
