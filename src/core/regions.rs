//! Motion regions (§2): 8-connected components of the motion image, found as runs of set
//! pixels joined across rows with union-find, with area, bounding box, centroid and
//! perimeter gathered on the way.
//!
//! Perimeter is the crack length: the number of pixel edges between the region and
//! everything else (holes included). A run of length L contributes 2 + 2L edges, less 2 for
//! every pixel it shares (4-adjacent) with a run in the row above. An isolated pixel has
//! perimeter 4, a k x k square 4k (dispersedness 16).

/// A motion region R_n(i).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Region {
    /// Bounding box, `x1` and `y1` exclusive.
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
    pub area: u32,
    pub perimeter: u32,
    pub cx: f32,
    pub cy: f32,
    /// Pixels of the region set in the support image given to [`Labeller::label`]
    /// (vigil mode: pixels moving by three-frame differencing).
    pub support: u32,
}

#[cfg(test)]
impl Region {
    /// A filled rectangle `[x0, x1) x [y0, y1)` with `support` moving pixels (for tests).
    pub(crate) fn filled(x0: u32, y0: u32, x1: u32, y1: u32, support: u32) -> Region {
        Region {
            x0,
            y0,
            x1,
            y1,
            area: (x1 - x0) * (y1 - y0),
            perimeter: 2 * (x1 - x0 + y1 - y0),
            cx: (x0 + x1) as f32 / 2.0,
            cy: (y0 + y1) as f32 / 2.0,
            support,
        }
    }
}

/// Sets `[x0, x1) x [y0, y1)` of a `w`-wide motion image (for tests).
#[cfg(test)]
pub(crate) fn fill(img: &mut [u8], w: usize, (x0, y0, x1, y1): (usize, usize, usize, usize)) {
    for y in y0..y1 {
        img[y * w + x0..y * w + x1].fill(1);
    }
}

impl Region {
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// True when the point `(x, y)` lies in the region's box.
    pub fn holds_point(&self, (x, y): (f32, f32)) -> bool {
        x >= self.x0 as f32 && x < self.x1 as f32 && y >= self.y0 as f32 && y < self.y1 as f32
    }

    /// Whether the left or the right border of an image `width` wide cuts it, not both.
    pub fn cut_by_one_side(&self, width: u32) -> bool {
        (self.x0 == 0) != (self.x1 >= width)
    }

    /// True when enough of the region is moving by three-frame differencing (vigil mode):
    /// a target, not a ghost or a stopped object.
    pub fn is_moving(&self) -> bool {
        self.support >= (self.area / 50).max(3)
    }

    /// The share of the region's pixels moving by three-frame differencing (vigil mode;
    /// 0 in paper mode, which has no support image).
    pub fn moving_share(&self) -> f32 {
        self.support as f32 / self.area.max(1) as f32
    }

    /// Perimeter^2 / area (§3.2).
    pub fn dispersedness(&self) -> f32 {
        (self.perimeter as f32).powi(2) / self.area.max(1) as f32
    }
}

#[derive(Debug, Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
    /// 2 + 2L less 2 per pixel shared with the row above.
    edges: i32,
    support: u32,
}

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    area: u64,
    sum_x2: u64,
    sum_y: u64,
    edges: i64,
    support: u64,
    /// Index in the output, or `u32::MAX` when below the minimum area.
    out: u32,
}

impl Acc {
    /// Adds the run `x0..x1` of row `y` (runs come in raster order), with the crack
    /// `edges` it adds and its `support` pixels.
    fn add_run(&mut self, y: u32, x0: u32, x1: u32, edges: i64, support: u64) {
        let len = u64::from(x1 - x0);
        self.x0 = self.x0.min(x0);
        self.x1 = self.x1.max(x1);
        self.y0 = self.y0.min(y);
        self.y1 = y + 1;
        self.area += len;
        // Sum of x over the run, doubled to stay integral: (x0 + x1 - 1) * len.
        self.sum_x2 += (u64::from(x0) + u64::from(x1) - 1) * len;
        self.sum_y += u64::from(y) * len;
        self.edges += edges;
        self.support += support;
    }

    /// The motion region these sums describe (the centroid's x is kept doubled in
    /// `sum_x2`, so run midpoints stay integers).
    fn region(&self) -> Region {
        Region {
            x0: self.x0,
            y0: self.y0,
            x1: self.x1,
            y1: self.y1,
            area: self.area as u32,
            perimeter: self.edges.max(0) as u32,
            cx: (self.sum_x2 as f64 / (2.0 * self.area as f64)) as f32,
            cy: (self.sum_y as f64 / self.area as f64) as f32,
            support: self.support as u32,
        }
    }
}

/// The runs of each labelled region, so that work on one region reads its runs only: run
/// indices grouped by region (in raster order within each), and where each group starts.
#[derive(Debug, Default)]
struct RunIndex {
    order: Vec<u32>,
    start: Vec<u32>,
}

impl RunIndex {
    /// Groups the runs by output region (`out` per run's accumulator; `u32::MAX` for
    /// none), a counting sort that keeps raster order.
    fn build(&mut self, slot: &[u32], acc: &[Acc], regions: usize) {
        self.start.clear();
        self.start.resize(regions + 1, 0);
        for &k in slot {
            let o = acc[k as usize].out;
            if o != u32::MAX {
                self.start[o as usize + 1] += 1;
            }
        }
        for o in 0..regions {
            self.start[o + 1] += self.start[o];
        }
        self.order.clear();
        self.order.resize(self.start[regions] as usize, 0);
        let mut next = std::mem::take(&mut self.start);
        for (i, &k) in slot.iter().enumerate() {
            let o = acc[k as usize].out;
            if o != u32::MAX {
                self.order[next[o as usize] as usize] = i as u32;
                next[o as usize] += 1;
            }
        }
        // `next[o]` is now where group o ends, which is where group o + 1 starts.
        for o in (1..=regions).rev() {
            next[o] = next[o - 1];
        }
        next[0] = 0;
        self.start = next;
    }

    /// The run indices of output region `o`.
    fn of(&self, o: u32) -> &[u32] {
        let o = o as usize;
        &self.order[self.start[o] as usize..self.start[o + 1] as usize]
    }
}

/// Reusable buffers for labelling (no allocation once they have grown).
#[derive(Debug, Default)]
pub struct Labeller {
    runs: Vec<Run>,
    parent: Vec<u32>,
    acc: Vec<Acc>,
    /// Accumulator index of each run.
    slot: Vec<u32>,
    /// Width of the last labelled image.
    width: usize,
    /// For each output region, the index of the region [`Labeller::label`] gave that it
    /// is (or is a piece of: splits append pieces, each the labelled region's pixels in
    /// its columns).
    origin: Vec<u32>,
    /// The static sides the last [`Labeller::split_static_sides`] cut: (labelled region,
    /// first column, end column).
    static_sides: Vec<(u32, u32, u32)>,
    /// Scratch: the outer edge of a static side, (row, column) per row.
    edge: Vec<(u32, u32)>,
    /// The runs of each output region of the last [`Labeller::label`].
    index: RunIndex,
    /// Splitting scratch: a region's column counts (image width long), its cut columns,
    /// its pieces, and the clipped runs of a piece's previous and current row.
    cols: Vec<u32>,
    cuts: Vec<u32>,
    pieces: Vec<Region>,
    prev_row: Vec<(u32, u32)>,
    cur_row: Vec<(u32, u32)>,
    /// Splitting scratch: the heads found on a region's top, (column, height) each.
    heads: Vec<(usize, u32)>,
}

/// Grey levels by which a static side must look more like the ground outside it than like
/// the moving piece to be cut (sensor noise on the means of a few dozen pixels is well
/// under this).
const GROUND_MARGIN: f32 = 3.0;

/// The split of a moving region from the static foreground at its sides
/// ([`Labeller::split_static_sides`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSplit {
    /// Columns past the outermost moving pixel kept with the moving piece.
    pub margin: u32,
    /// A static side narrower than this many columns stays.
    pub min_width: u32,
    /// Nor one narrower than this share of the moving columns' span (0-1).
    pub min_share: f32,
}

/// The split of a motion region into people at the dips of its vertical projection
/// (Haritaoglu, Harwood & Davis, W4, 2000): people walking side by side, joined by their
/// contact shadows or their feet, make one region whose column counts (foreground pixels
/// per column) are tall where a body stands and low between bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DipSplit {
    /// A column is part of a body when its count is at least this share of the region's
    /// height (0-1).
    pub tall: f32,
    /// Two bodies are split where the lowest column between them is at most this share of
    /// the lower of the two bodies' peak counts (0-1).
    pub dip: f32,
    /// Regions fewer rows high are left whole.
    pub min_height: u32,
}

/// The split of a motion region into people at their heads (W4 finds heads on the
/// silhouette's outline): people walking one behind the other overlap, so no column is
/// free of them, but each head stands up from the region's top. Per column, the height of
/// the region's topmost pixel above its bottom row; a head is a peak of that profile whose
/// prominence (its height above the lowest top between it and the nearest peak at least
/// as high, or the region's side) is at least `prominence` x the region's height. The
/// region is cut between neighbouring heads, at the lowest top between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadSplit {
    /// A head's prominence is at least this share of the region's height (0-1).
    pub prominence: f32,
    /// Two heads are at least this share of the region's height apart, in columns; of two
    /// nearer, the higher is the head.
    pub min_gap: f32,
    /// Regions fewer rows high are left whole.
    pub min_height: u32,
}

/// The lowest value of `cols` before the first for which `higher` holds (starting from
/// `peak`), or 0 when there is none: the saddle between a peak of a profile and the next
/// higher one on that side, or the ground beyond the profile's end.
fn saddle<'a>(cols: impl Iterator<Item = &'a u32>, peak: u32, higher: impl Fn(u32) -> bool) -> u32 {
    let mut low = peak;
    for &h in cols {
        if higher(h) {
            return low;
        }
        low = low.min(h);
    }
    0
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi as usize] = lo;
    }
}

/// Eight bytes of `row` from `x` as one little-endian word (byte `x` lowest).
fn word_at(row: &[u8], x: usize) -> u64 {
    u64::from_le_bytes(row[x..x + 8].try_into().unwrap_or([0; 8]))
}

/// Index of the first non-zero byte at or after `x`, or `row.len()`: 32 then 8 bytes at
/// a time, the byte found by the word's lowest set bit.
fn next_set(row: &[u8], mut x: usize) -> usize {
    while x + 32 <= row.len() {
        let any =
            word_at(row, x) | word_at(row, x + 8) | word_at(row, x + 16) | word_at(row, x + 24);
        if any != 0 {
            break;
        }
        x += 32;
    }
    while x + 8 <= row.len() {
        let v = word_at(row, x);
        if v != 0 {
            return x + v.trailing_zeros() as usize / 8;
        }
        x += 8;
    }
    while x < row.len() && row[x] == 0 {
        x += 1;
    }
    x
}

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;

/// Index of the first zero byte at or after `x`, or `row.len()`: 8 bytes at a time. In
/// `(v - 1s) & !v & highs` the lowest set bit is the first zero byte's (a borrow only
/// marks bytes above a zero byte, never below).
fn next_clear(row: &[u8], mut x: usize) -> usize {
    while x + 8 <= row.len() {
        let v = word_at(row, x);
        let zero = v.wrapping_sub(ONES) & !v & HIGHS;
        if zero != 0 {
            return x + zero.trailing_zeros() as usize / 8;
        }
        x += 8;
    }
    while x < row.len() && row[x] != 0 {
        x += 1;
    }
    x
}

impl Labeller {
    /// The 8-connected components of `img` (`width` wide, 0 = clear) with at least
    /// `min_area` pixels, into `out` (cleared first), in raster order of their first pixel.
    /// With `support`, each region counts its pixels set there too.
    pub fn label(
        &mut self,
        img: &[u8],
        width: usize,
        min_area: u32,
        support: Option<&[u8]>,
        out: &mut Vec<Region>,
    ) {
        out.clear();
        self.runs.clear();
        self.parent.clear();
        self.static_sides.clear();
        self.width = width;
        if self.cols.len() < width {
            self.cols.resize(width, 0);
        }
        let mut prev_start = 0usize;
        let mut prev_end = 0usize;
        for (y, row) in img.chunks_exact(width).enumerate() {
            let row_start = self.runs.len();
            let mut x = next_set(row, 0);
            let mut p = prev_start;
            while x < row.len() {
                let end = next_clear(row, x);
                let me = self.runs.len() as u32;
                self.parent.push(me);
                let mut edges = 2 + 2 * (end - x) as i32;
                // Runs of the row above touching this one (8-connected: overlapping or
                // diagonal). Both run lists are sorted, so the scan resumes where it left.
                while p < prev_end && (self.runs[p].x1 as usize) < x {
                    p += 1;
                }
                let mut q = p;
                while q < prev_end && (self.runs[q].x0 as usize) <= end {
                    let r = self.runs[q];
                    let shared =
                        (end.min(r.x1 as usize) as i64 - x.max(r.x0 as usize) as i64).max(0);
                    edges -= 2 * shared as i32;
                    union(&mut self.parent, me, q as u32);
                    q += 1;
                }
                let support = support.map_or(0, |s| {
                    s[y * width + x..y * width + end]
                        .iter()
                        .map(|&v| u32::from(v != 0))
                        .sum()
                });
                self.runs.push(Run {
                    y: y as u32,
                    x0: x as u32,
                    x1: end as u32,
                    edges,
                    support,
                });
                x = next_set(row, end);
            }
            prev_start = row_start;
            prev_end = self.runs.len();
        }
        self.gather(min_area, out);
    }

    fn gather(&mut self, min_area: u32, out: &mut Vec<Region>) {
        self.acc.clear();
        self.slot.clear();
        self.slot.resize(self.runs.len(), 0);
        for i in 0..self.runs.len() {
            // A set's root is its lowest run index (unions link the higher root to the
            // lower), so a root is met before the rest of its set, in raster order.
            let root = find(&mut self.parent, i as u32) as usize;
            let r = self.runs[i];
            if root == i {
                self.slot[i] = self.acc.len() as u32;
                self.acc.push(Acc {
                    x0: r.x0,
                    y0: r.y,
                    x1: r.x1,
                    y1: r.y + 1,
                    ..Acc::default()
                });
            }
            let k = self.slot[root];
            self.slot[i] = k;
            self.acc[k as usize].add_run(r.y, r.x0, r.x1, i64::from(r.edges), u64::from(r.support));
        }
        for a in &mut self.acc {
            a.out = u32::MAX;
            if a.area >= u64::from(min_area) {
                a.out = out.len() as u32;
                out.push(a.region());
            }
        }
        self.origin.clear();
        self.origin.extend(0..out.len() as u32);
        self.index.build(&self.slot, &self.acc, out.len());
    }

    /// The cut columns of output region `o` (`r`) by `rule`, into `self.cuts` (empty when
    /// it stays whole). Bodies are runs of tall columns; two neighbouring bodies are
    /// separate when the lowest column between them is at most `rule.dip` x the lower
    /// peak, and the cut is the middle of the columns between them that low (each body
    /// keeps its half of the shadow band, as a lone walker has its own). Bodies that are
    /// not separate are one body from then on, its peak the higher.
    fn find_cuts(&mut self, o: u32, r: &Region, rule: &DipSplit) {
        self.cuts.clear();
        let (x0, w) = (r.x0 as usize, r.width() as usize);
        let cols = &mut self.cols[..w];
        cols.fill(0);
        for &i in self.index.of(o) {
            let run = &self.runs[i as usize];
            // The region may be a piece of the labelled one: only its columns count.
            let (a, b) = (run.x0.max(r.x0) as usize, run.x1.min(r.x1) as usize);
            if a < b {
                for c in &mut cols[a - x0..b - x0] {
                    *c += 1;
                }
            }
        }
        let tall = (rule.tall * r.height() as f32).ceil().max(1.0) as u32;
        // The body left of the current gap: its peak, and where it ended.
        let mut body: Option<(u32, usize)> = None;
        let mut c = 0;
        while c < w {
            if cols[c] < tall {
                c += 1;
                continue;
            }
            let start = c;
            let mut peak = 0;
            while c < w && cols[c] >= tall {
                peak = peak.max(cols[c]);
                c += 1;
            }
            if let Some((left_peak, left_end)) = body {
                let low = (rule.dip * left_peak.min(peak) as f32) as u32;
                let gap = &cols[left_end..start];
                if gap.iter().any(|&v| v <= low) {
                    let first = gap.iter().position(|&v| v <= low).unwrap_or(0);
                    let last = gap.iter().rposition(|&v| v <= low).unwrap_or(0);
                    self.cuts
                        .push((x0 + left_end + (first + last).div_ceil(2)) as u32);
                    body = Some((peak, c));
                } else {
                    body = Some((left_peak.max(peak), c));
                }
            } else {
                body = Some((peak, c));
            }
        }
    }

    /// The cut columns of output region `o` (`r`) between the heads on its top by `rule`,
    /// into `self.cuts` (empty when it has one head or none).
    fn find_head_cuts(&mut self, o: u32, r: &Region, rule: &HeadSplit) {
        self.cuts.clear();
        self.heads.clear();
        let (x0, w) = (r.x0 as usize, r.width() as usize);
        let tops = &mut self.cols[..w];
        tops.fill(u32::MAX);
        for &i in self.index.of(o) {
            let run = &self.runs[i as usize];
            let (a, b) = (run.x0.max(r.x0) as usize, run.x1.min(r.x1) as usize);
            if a < b {
                for t in &mut tops[a - x0..b - x0] {
                    *t = (*t).min(run.y);
                }
            }
        }
        // The profile: the height of each column's top above the region's bottom row.
        for t in tops.iter_mut() {
            *t = if *t == u32::MAX { 0 } else { r.y1 - *t };
        }
        let profile = &self.cols[..w];
        let height = r.height() as f32;
        let prominence = (rule.prominence * height).max(1.0);
        let gap = (rule.min_gap * height) as usize;
        let mut c = 0;
        while c < w {
            let (start, v) = (c, profile[c]);
            while c < w && profile[c] == v {
                c += 1;
            }
            let peak = (start == 0 || profile[start - 1] < v) && (c == w || profile[c] < v);
            if v == 0 || !peak {
                continue;
            }
            // The lowest top on each side before a peak at least as high (on the left) or
            // higher (on the right: of two equal peaks, the right one is the lesser), or
            // the ground past the region's side.
            let left = saddle(profile[..start].iter().rev(), v, |h| h >= v);
            let right = saddle(profile[c..].iter(), v, |h| h > v);
            if (v - left.max(right)) as f32 >= prominence {
                let centre = (start + c - 1) / 2;
                match self.heads.last_mut() {
                    Some(last) if centre - last.0 < gap => {
                        if v > last.1 {
                            *last = (centre, v);
                        }
                    }
                    _ => self.heads.push((centre, v)),
                }
            }
        }
        for pair in self.heads.windows(2) {
            let (a, b) = (pair[0].0, pair[1].0);
            let between = &profile[a + 1..b];
            let low = between.iter().copied().min().unwrap_or(0);
            let first = between.iter().position(|&h| h == low).unwrap_or(0);
            let last = between.iter().rposition(|&h| h == low).unwrap_or(0);
            self.cuts
                .push((x0 + a + 1 + (first + last).div_ceil(2)) as u32);
        }
    }

    /// The pieces of output region `o` between `self.cuts`, into `self.pieces`: each the
    /// region's pixels in its columns, with its own area, box, centroid, crack perimeter
    /// (as if it were a component of its own) and support.
    fn cut_pieces(&mut self, o: u32, r: &Region, support: Option<&[u8]>) {
        self.pieces.clear();
        let width = self.width;
        for p in 0..=self.cuts.len() {
            let lo = if p == 0 { r.x0 } else { self.cuts[p - 1] };
            let hi = self.cuts.get(p).copied().unwrap_or(r.x1);
            let mut a = Acc {
                x0: u32::MAX,
                y0: u32::MAX,
                ..Acc::default()
            };
            self.prev_row.clear();
            self.cur_row.clear();
            let mut row_y = u32::MAX;
            for &i in self.index.of(o) {
                let run = &self.runs[i as usize];
                let (x0, x1) = (run.x0.max(lo), run.x1.min(hi));
                if x0 >= x1 {
                    continue;
                }
                if run.y != row_y {
                    // Runs come in raster order: a new row; the last one is the row above
                    // only when it is adjacent.
                    std::mem::swap(&mut self.prev_row, &mut self.cur_row);
                    if row_y.wrapping_add(1) != run.y {
                        self.prev_row.clear();
                    }
                    self.cur_row.clear();
                    row_y = run.y;
                }
                let shared: i64 = self
                    .prev_row
                    .iter()
                    .map(|&(p0, p1)| (i64::from(x1.min(p1)) - i64::from(x0.max(p0))).max(0))
                    .sum();
                self.cur_row.push((x0, x1));
                let pixels = support.map_or(0, |s| {
                    let row = run.y as usize * width;
                    s[row + x0 as usize..row + x1 as usize]
                        .iter()
                        .map(|&v| u64::from(v != 0))
                        .sum()
                });
                let edges = 2 + 2 * i64::from(x1 - x0) - 2 * shared;
                a.add_run(run.y, x0, x1, edges, pixels);
            }
            if a.area == 0 {
                continue;
            }
            self.pieces.push(a.region());
        }
    }

    /// Splits the regions of the last [`Labeller::label`] (`out`, as it returned them or
    /// as an earlier split left them) at the dips of their vertical projections by `rule`.
    /// A region is split only when `accept(region, pieces)` agrees (the caller checks that
    /// the pieces are people and the region is not a vehicle); its first piece takes its
    /// place and the others are appended. `support` is the image given to `label`.
    /// [`Labeller::paint`] still paints the regions as labelled.
    pub fn split_at_dips(
        &mut self,
        out: &mut Vec<Region>,
        support: Option<&[u8]>,
        rule: &DipSplit,
        accept: impl FnMut(&Region, &[Region]) -> bool,
    ) {
        let find = |l: &mut Self, o: u32, r: &Region| l.find_cuts(o, r, rule);
        self.split_by(out, support, rule.min_height, find, accept);
    }

    /// Splits the regions of the last [`Labeller::label`] (`out`, as it returned them or
    /// as an earlier split left them) between the heads on their tops by `rule`, as
    /// [`Labeller::split_at_dips`] does at dips.
    pub fn split_at_heads(
        &mut self,
        out: &mut Vec<Region>,
        support: Option<&[u8]>,
        rule: &HeadSplit,
        accept: impl FnMut(&Region, &[Region]) -> bool,
    ) {
        let find = |l: &mut Self, o: u32, r: &Region| l.find_head_cuts(o, r, rule);
        self.split_by(out, support, rule.min_height, find, accept);
    }

    /// Splits each region of `out` at least `min_height` rows high at the cuts `find`
    /// leaves in `self.cuts` (given the labelled region it comes from, and it), when
    /// `accept(region, pieces)` agrees: its first piece takes its place and the others
    /// are appended.
    fn split_by(
        &mut self,
        out: &mut Vec<Region>,
        support: Option<&[u8]>,
        min_height: u32,
        mut find: impl FnMut(&mut Self, u32, &Region),
        mut accept: impl FnMut(&Region, &[Region]) -> bool,
    ) {
        for o in 0..out.len().min(self.origin.len()) {
            let r = out[o];
            if r.height() < min_height || r.width() < 3 {
                continue;
            }
            let from = self.origin[o];
            find(self, from, &r);
            if self.cuts.is_empty() {
                continue;
            }
            self.cut_pieces(from, &r, support);
            if self.pieces.len() < 2 || !accept(&r, &self.pieces) {
                continue;
            }
            out[o] = self.pieces[0];
            out.extend_from_slice(&self.pieces[1..]);
            self.origin.resize(out.len(), from);
        }
    }

    /// Cuts from each moving region of the last [`Labeller::label`] (`out`, as it returned
    /// them or as [`Labeller::split_at_dips`] left them) the columns at either side where
    /// nothing moves (`support`, the image given to `label`): more than `margin` columns
    /// past the outermost moving pixel, at least `rule.min_width` columns and
    /// `rule.min_share` x the moving columns' span wide, and looking in `image` more like
    /// the ground beyond them than like the moving piece. A walker present when the
    /// background was first learnt leaves a ghost where it stood, joined to it until it
    /// has walked clear. The moving piece takes the region's place, static pieces of at
    /// least `min_area` pixels are appended.
    pub fn split_static_sides(
        &mut self,
        out: &mut Vec<Region>,
        support: &[u8],
        rule: &StaticSplit,
        min_area: u32,
        image: &[u8],
    ) {
        for o in 0..out.len().min(self.origin.len()) {
            let r = out[o];
            if !r.is_moving() {
                continue;
            }
            let from = self.origin[o];
            self.static_cuts(from, &r, support, rule, image);
            if self.cuts.is_empty() {
                continue;
            }
            self.cut_pieces(from, &r, Some(support));
            let mut moving = None;
            for p in &self.pieces {
                if p.support > 0 && moving.is_none() {
                    moving = Some(*p);
                } else if p.support == 0 && p.area >= min_area {
                    out.push(*p);
                    self.origin.push(from);
                }
            }
            if let Some(m) = moving {
                out[o] = m;
            }
        }
    }

    /// The cut columns of moving region `o` (`r`) by `rule`, into `self.cuts`.
    fn static_cuts(
        &mut self,
        o: u32,
        r: &Region,
        support: &[u8],
        rule: &StaticSplit,
        image: &[u8],
    ) {
        self.cuts.clear();
        let (x0, w) = (r.x0 as usize, r.width() as usize);
        let cols = &mut self.cols[..w];
        cols.fill(0);
        let width = self.width;
        for &i in self.index.of(o) {
            let run = &self.runs[i as usize];
            if run.support == 0 {
                continue;
            }
            let (a, b) = (run.x0.max(r.x0) as usize, run.x1.min(r.x1) as usize);
            let row = run.y as usize * width;
            for x in a..b {
                cols[x - x0] += u32::from(support[row + x] != 0);
            }
        }
        let (Some(first), Some(last)) = (
            cols.iter().position(|&c| c > 0),
            cols.iter().rposition(|&c| c > 0),
        ) else {
            return;
        };
        let span = (last + 1 - first) as f32;
        let wide = |n: usize| n >= rule.min_width as usize && n as f32 >= rule.min_share * span;
        let m = rule.margin as usize;
        let left = first.saturating_sub(m);
        let right = (last + 1 + m).min(w);
        let (cut_left, cut_right) = (wide(left), wide(w - right));
        let (moving_lo, moving_hi) = ((x0 + left) as u32, (x0 + right) as u32);
        if !(cut_left || cut_right) {
            return;
        }
        let Some(piece) = self.mean_in(o, (moving_lo, moving_hi), image) else {
            return;
        };
        if cut_left && self.looks_like_ground(o, (r.x0, moving_lo), piece, true, image) {
            self.cuts.push(moving_lo);
            self.static_sides.push((o, r.x0, moving_lo));
        }
        if cut_right && self.looks_like_ground(o, (moving_hi, r.x1), piece, false, image) {
            self.cuts.push(moving_hi);
            self.static_sides.push((o, moving_hi, r.x1));
        }
    }

    /// True when the image in region `o`'s columns `side` looks like the image just
    /// outside the region beyond that side (`left`: its left side), more than like the
    /// moving piece (its mean grey `piece`): a ghost shows the ground it stands on, while the
    /// uniform back of a car, which the differencing sees only the front of moving, looks
    /// like the car. A side at the image border, with nothing outside to compare with,
    /// is not cut.
    fn looks_like_ground(
        &mut self,
        o: u32,
        side: (u32, u32),
        piece: f32,
        left: bool,
        image: &[u8],
    ) -> bool {
        let Some(inside) = self.mean_in(o, side, image) else {
            return false;
        };
        self.outer_edge(o, side.0, side.1, left);
        let width = self.width;
        let (mut sum, mut n) = (0u64, 0u64);
        for &(y, x) in &self.edge {
            for d in 2..4u32 {
                let out = if left { x.checked_sub(d) } else { Some(x + d) };
                if let Some(out) = out.filter(|&c| (c as usize) < width) {
                    sum += u64::from(image[y as usize * width + out as usize]);
                    n += 1;
                }
            }
        }
        if n == 0 {
            return false;
        }
        let outside = sum as f32 / n as f32;
        (inside - outside).abs() + GROUND_MARGIN < (inside - piece).abs()
    }

    /// The mean of `image` over labelled region `o`'s pixels in columns `cols`.
    fn mean_in(&self, o: u32, cols: (u32, u32), image: &[u8]) -> Option<f32> {
        let (mut sum, mut n) = (0u64, 0u64);
        for &i in self.index.of(o) {
            let run = &self.runs[i as usize];
            let (a, b) = (run.x0.max(cols.0), run.x1.min(cols.1));
            if a >= b {
                continue;
            }
            let row = run.y as usize * self.width;
            sum += image[row + a as usize..row + b as usize]
                .iter()
                .map(|&v| u64::from(v))
                .sum::<u64>();
            n += u64::from(b - a);
        }
        (n > 0).then(|| sum as f32 / n as f32)
    }

    /// The outer edge of labelled region `o`'s pixels in columns `lo..hi`, into
    /// `self.edge`: per row, (row, column) of its leftmost pixel (`left`) or rightmost.
    fn outer_edge(&mut self, o: u32, lo: u32, hi: u32, left: bool) {
        self.edge.clear();
        for &i in self.index.of(o) {
            let run = &self.runs[i as usize];
            let (a, b) = (run.x0.max(lo), run.x1.min(hi));
            if a >= b {
                continue;
            }
            match self.edge.last_mut() {
                Some(e) if e.0 == run.y => {
                    if !left {
                        e.1 = b - 1;
                    }
                }
                _ => self.edge.push((run.y, if left { a } else { b - 1 })),
            }
        }
    }

    /// Paints the pixels of every output region of the last [`Labeller::label`] with
    /// `value(region index)` (0 leaves a region's pixels alone).
    pub fn paint(&self, img: &mut [u8], width: usize, value: impl Fn(usize) -> u8) {
        for (r, &k) in self.runs.iter().zip(&self.slot) {
            let o = self.acc[k as usize].out;
            if o == u32::MAX {
                continue;
            }
            let v = value(o as usize);
            if v != 0 {
                let y = r.y as usize;
                img[y * width + r.x0 as usize..y * width + r.x1 as usize].fill(v);
            }
        }
    }

    /// Paints the pixels of the static sides the last [`Labeller::split_static_sides`]
    /// cut with `value` (over what [`Labeller::paint`] painted there).
    pub fn paint_static_sides(&self, img: &mut [u8], width: usize, value: u8) {
        for &(o, lo, hi) in &self.static_sides {
            for &i in self.index.of(o) {
                let r = &self.runs[i as usize];
                let (a, b) = (r.x0.max(lo), r.x1.min(hi));
                if a < b {
                    let y = r.y as usize * width;
                    img[y + a as usize..y + b as usize].fill(value);
                }
            }
        }
    }

    /// Clears the pixels of every region painted by [`Labeller::paint`] (all output
    /// regions) back to 0.
    pub fn unpaint(&self, img: &mut [u8], width: usize) {
        for (r, &k) in self.runs.iter().zip(&self.slot) {
            if self.acc[k as usize].out != u32::MAX {
                let y = r.y as usize;
                img[y * width + r.x0 as usize..y * width + r.x1 as usize].fill(0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regions(img: &[u8], w: usize, min_area: u32) -> Vec<Region> {
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(img, w, min_area, Some(img), &mut out);
        assert!(out.iter().all(|r| r.support == r.area));
        out
    }

    #[test]
    fn literal_frame_regions() {
        #[rustfmt::skip]
        let img = [
            1, 1, 0, 0, 0, 0,
            1, 1, 0, 0, 1, 0,
            0, 0, 1, 0, 1, 0,
            0, 0, 0, 0, 0, 0,
            1, 1, 1, 0, 0, 0,
        ];
        let r = regions(&img, 6, 1);
        assert_eq!(r.len(), 3, "{r:?}");
        // The 2x2 square and the diagonal pixel are 8-connected.
        assert_eq!(
            (r[0].x0, r[0].y0, r[0].x1, r[0].y1, r[0].area),
            (0, 0, 3, 3, 5)
        );
        assert_eq!(r[0].perimeter, 8 + 4);
        assert_eq!((r[1].area, r[1].perimeter), (2, 6));
        assert!((r[1].cx - 4.0).abs() < 1e-6 && (r[1].cy - 1.5).abs() < 1e-6);
        assert_eq!((r[2].area, r[2].perimeter, r[2].cx), (3, 8, 1.0));
        assert_eq!(regions(&img, 6, 3).len(), 2);
    }

    const CUT: StaticSplit = StaticSplit {
        margin: 1,
        min_width: 4,
        min_share: 0.25,
    };

    /// The default rule of `regions.head_prominence`, `head_min_gap`, `head_min_height`.
    const HEADS: HeadSplit = HeadSplit {
        prominence: 0.16,
        min_gap: 0.15,
        min_height: 24,
    };

    /// A near walker (rows 100-160) and, just behind it and to its right, a farther one
    /// (rows 80-140) whose legs touch the near one's torso: one region, and every column
    /// holds at least 22 rows of them, so there is no dip to cut at.
    fn one_behind_the_other(w: usize) -> Vec<u8> {
        let mut img = vec![0u8; w * 200];
        fill(&mut img, w, (105, 100, 111, 116)); // near head
        fill(&mut img, w, (102, 116, 114, 138)); // near torso
        fill(&mut img, w, (100, 138, 106, 160)); // near legs
        fill(&mut img, w, (108, 138, 114, 160));
        fill(&mut img, w, (119, 80, 125, 94)); // far head
        fill(&mut img, w, (116, 94, 128, 118)); // far torso
        fill(&mut img, w, (114, 118, 120, 140)); // far legs
        fill(&mut img, w, (124, 118, 130, 140));
        img
    }

    #[test]
    fn people_one_behind_the_other_are_split_between_their_heads() {
        let w = 160;
        let img = one_behind_the_other(w);
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(&img, w, 25, Some(&img), &mut out);
        assert_eq!(out.len(), 1);
        let whole = out[0];
        let dips = DipSplit {
            tall: 0.5,
            dip: 0.35,
            min_height: 12,
        };
        l.split_at_dips(&mut out, Some(&img), &dips, |_, _| true);
        assert_eq!(out, vec![whole], "no dip between them");
        l.split_at_heads(&mut out, Some(&img), &HEADS, |_, _| true);
        assert_eq!(out.len(), 2, "{out:?}");
        let (near, far) = (out[0], out[1]);
        // The lowest top between the heads: the far walker's left leg (columns 114-115,
        // top row 118); the cut is in the middle of those columns.
        assert_eq!((near.x0, near.y0, near.x1, near.y1), (100, 100, 115, 160));
        assert_eq!((far.x0, far.y0, far.x1, far.y1), (115, 80, 130, 140));
        assert_eq!(near.area + far.area, whole.area);
        assert_eq!(far.support, far.area);
        // A region too short for the rule, or a rule that wants more prominent heads,
        // leaves it whole.
        for rule in [
            HeadSplit {
                min_height: 81,
                ..HEADS
            },
            HeadSplit {
                prominence: 0.3,
                ..HEADS
            },
        ] {
            let mut out = Vec::new();
            l.label(&img, w, 25, Some(&img), &mut out);
            l.split_at_heads(&mut out, Some(&img), &rule, |_, _| true);
            assert_eq!(out, vec![whole], "{rule:?}");
        }
    }

    #[test]
    fn one_walker_has_one_head() {
        let w = 160;
        let mut img = vec![0u8; w * 200];
        fill(&mut img, w, (105, 100, 111, 110)); // head
        fill(&mut img, w, (102, 110, 114, 132)); // torso
        fill(&mut img, w, (114, 112, 117, 128)); // an arm swung forward
        fill(&mut img, w, (100, 132, 106, 160)); // legs in a stride
        fill(&mut img, w, (110, 132, 116, 160));
        fill(&mut img, w, (96, 156, 122, 160)); // the contact shadow
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(&img, w, 25, Some(&img), &mut out);
        let whole = out.clone();
        l.split_at_heads(&mut out, Some(&img), &HEADS, |_, _| true);
        assert_eq!(out, whole);
    }

    /// Two heads nearer than `min_gap` x the region's height are one: the higher.
    #[test]
    fn heads_nearer_than_the_gap_are_one() {
        let w = 160;
        let img = one_behind_the_other(w);
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(&img, w, 25, Some(&img), &mut out);
        let whole = out.clone();
        // The heads' centres are 14 columns apart; the region is 80 rows high.
        let rule = HeadSplit {
            min_gap: 0.19,
            ..HEADS
        };
        l.split_at_heads(&mut out, Some(&img), &rule, |_, _| true);
        assert_eq!(out, whole);
        let rule = HeadSplit {
            min_gap: 0.17,
            ..HEADS
        };
        l.split_at_heads(&mut out, Some(&img), &rule, |_, _| true);
        assert_eq!(out.len(), 2);
    }

    #[test]
    fn static_side_is_cut_from_a_moving_region() {
        // A walker (columns 2..6, moving, grey 200) joined by a bridge row to its ghost
        // (columns 6..14, foreground that does not move, showing the ground's grey 100).
        let (w, h) = (20, 6);
        let mut img = vec![0u8; w * h];
        let mut moving = vec![0u8; w * h];
        let mut image = vec![100u8; w * h];
        for y in 0..h {
            for x in 2..14 {
                img[y * w + x] = u8::from(!(6..9).contains(&x) || y == h - 1);
            }
            moving[y * w + 2] = 1;
            moving[y * w + 5] = 1;
            image[y * w + 2..y * w + 6].fill(200);
        }
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(&img, w, 1, Some(&moving), &mut out);
        assert_eq!(out.len(), 1);
        l.split_static_sides(&mut out, &moving, &CUT, 1, &image);
        // The moving piece keeps one column past its last moving pixel (column 6).
        assert_eq!(out.len(), 2, "{out:?}");
        assert_eq!((out[0].x0, out[0].x1, out[0].support), (2, 7, 12));
        assert_eq!((out[0].area, out[0].y0, out[0].y1), (4 * 6 + 1, 0, 6));
        assert_eq!((out[1].x0, out[1].x1, out[1].support), (7, 14, 0));
        assert_eq!(out[1].area, 2 + 5 * 6);
        // The static side is painted over what `paint` painted; the rest is left.
        let mut canvas = vec![0u8; w * h];
        l.paint(&mut canvas, w, |_| 1);
        l.paint_static_sides(&mut canvas, w, 2);
        for (i, (&c, &v)) in canvas.iter().zip(&img).enumerate() {
            let want = if v == 0 {
                0
            } else if i % w >= 7 {
                2
            } else {
                1
            };
            assert_eq!(c, want, "pixel {i}");
        }
        // A static side narrower than min_width, or than min_share x the moving span,
        // stays.
        for rule in [
            StaticSplit {
                min_width: 8,
                ..CUT
            },
            StaticSplit {
                min_share: 2.0,
                ..CUT
            },
        ] {
            l.label(&img, w, 1, Some(&moving), &mut out);
            l.split_static_sides(&mut out, &moving, &rule, 1, &image);
            assert_eq!(out.len(), 1);
            assert_eq!((out[0].x0, out[0].x1), (2, 14));
        }
        // So does one that looks like the moving piece, not the ground beyond it: the
        // uniform back of a car whose front alone moves.
        let mut car = image.clone();
        for y in 0..h {
            car[y * w + 2..y * w + 14].fill(200);
        }
        l.label(&img, w, 1, Some(&moving), &mut out);
        l.split_static_sides(&mut out, &moving, &CUT, 1, &car);
        assert_eq!((out.len(), out[0].x0, out[0].x1), (1, 2, 14));
        // A region with nothing moving is a ghost as a whole: it stays.
        let still = vec![0u8; w * h];
        l.label(&img, w, 1, Some(&still), &mut out);
        l.split_static_sides(&mut out, &still, &CUT, 1, &image);
        assert_eq!((out.len(), out[0].x0, out[0].x1), (1, 2, 14));
        // A static side under min_area is dropped, not appended.
        l.label(&img, w, 1, Some(&moving), &mut out);
        l.split_static_sides(&mut out, &moving, &CUT, 100, &image);
        assert_eq!((out.len(), out[0].x0, out[0].x1), (1, 2, 7));
    }

    #[test]
    fn paint_and_unpaint_regions() {
        let img = [1u8, 0, 1, 1, 0, 0, 0, 1];
        let mut l = Labeller::default();
        let mut out = Vec::new();
        l.label(&img, 4, 2, None, &mut out);
        assert_eq!(out.len(), 1, "the lone pixel is below the minimum area");
        assert_eq!(out[0].support, 0);
        let mut canvas = [0u8; 8];
        l.paint(&mut canvas, 4, |i| i as u8 + 5);
        assert_eq!(canvas, [0, 0, 5, 5, 0, 0, 0, 5]);
        l.unpaint(&mut canvas, 4);
        assert_eq!(canvas, [0; 8]);
    }

    #[test]
    fn square_and_ring() {
        let w = 10;
        let mut img = vec![0u8; 100];
        for y in 2..7 {
            for x in 2..7 {
                img[y * w + x] = 1;
            }
        }
        let r = regions(&img, w, 1);
        assert_eq!((r[0].area, r[0].perimeter), (25, 20));
        assert!((r[0].dispersedness() - 16.0).abs() < 1e-6);
        img[4 * w + 4] = 0; // a hole adds its 4 edges
        let r = regions(&img, w, 1);
        assert_eq!((r[0].area, r[0].perimeter), (24, 24));
    }

    /// Flood fill with 8-connectivity: the reference.
    fn naive(img: &[u8], w: usize) -> Vec<(u32, u32, u32, u32, u32, u32)> {
        let h = img.len() / w;
        let mut seen = vec![false; img.len()];
        let mut out = Vec::new();
        for start in 0..img.len() {
            if img[start] == 0 || seen[start] {
                continue;
            }
            let mut stack = vec![start];
            seen[start] = true;
            let (mut x0, mut y0, mut x1, mut y1, mut area, mut per) =
                (u32::MAX, u32::MAX, 0, 0, 0, 0);
            while let Some(i) = stack.pop() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                x0 = x0.min(x as u32);
                y0 = y0.min(y as u32);
                x1 = x1.max(x as u32 + 1);
                y1 = y1.max(y as u32 + 1);
                area += 1;
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let (xx, yy) = (x + dx, y + dy);
                    if xx < 0
                        || yy < 0
                        || xx >= w as i64
                        || yy >= h as i64
                        || img[yy as usize * w + xx as usize] == 0
                    {
                        per += 1;
                    }
                }
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (xx, yy) = (x + dx, y + dy);
                        if xx >= 0 && yy >= 0 && xx < w as i64 && yy < h as i64 {
                            let j = yy as usize * w + xx as usize;
                            if img[j] != 0 && !seen[j] {
                                seen[j] = true;
                                stack.push(j);
                            }
                        }
                    }
                }
            }
            out.push((x0, y0, x1, y1, area, per));
        }
        out
    }

    proptest::proptest! {
        /// The word-at-a-time scans find the byte a byte-by-byte scan finds, on sparse
        /// rows of any byte values.
        #[test]
        fn scans_match_bytewise(density in 0.0f64..1.0, seed in proptest::collection::vec((0.0f64..1.0, 1u8..=255), 0..100), from in 0usize..100) {
            let row: Vec<u8> = seed.iter().map(|&(r, v)| if r < density { v } else { 0 }).collect();
            let x = from.min(row.len());
            let set = (x..row.len()).find(|&i| row[i] != 0).unwrap_or(row.len());
            let clear = (x..row.len()).find(|&i| row[i] == 0).unwrap_or(row.len());
            proptest::prop_assert_eq!(next_set(&row, x), set);
            proptest::prop_assert_eq!(next_clear(&row, x), clear);
        }

        /// The static sides cut are the columns a naive scan finds: beyond the outermost
        /// moving pixel and the margin, when wide enough.
        #[test]
        fn static_cuts_match_a_column_scan(w in 4usize..40, h in 1usize..12, bits in proptest::collection::vec(proptest::bool::weighted(0.7), 480), moves in proptest::collection::vec(proptest::bool::weighted(0.1), 480), greys in proptest::collection::vec(0u8..=255, 480)) {
            let img: Vec<u8> = bits[..w * h].iter().map(|&b| u8::from(b)).collect();
            let moving: Vec<u8> = img.iter().zip(&moves).map(|(&v, &m)| v & u8::from(m)).collect();
            // Moving pixels bright, the rest random and dark: some sides look like the ground.
            let image: Vec<u8> = moving.iter().zip(&greys).map(|(&m, &g)| if m != 0 { 255 } else { g / 4 }).collect();
            let mut l = Labeller::default();
            let mut out = Vec::new();
            l.label(&img, w, 1, Some(&moving), &mut out);
            let before = out.clone();
            l.split_static_sides(&mut out, &moving, &CUT, 1, &image);
            let mut canvas = vec![0u8; w * h];
            let mut owner = vec![usize::MAX; w * h];
            l.paint(&mut canvas, w, |i| i as u8 + 1);
            for (o, &c) in owner.iter_mut().zip(&canvas) {
                if c > 0 {
                    *o = c as usize - 1;
                }
            }
            let mut sides = vec![0u8; w * h];
            l.paint_static_sides(&mut sides, w, 1);
            for (i, r) in before.iter().enumerate() {
                let cols: Vec<bool> = (r.x0..r.x1)
                    .map(|x| (0..h).any(|y| owner[y * w + x as usize] == i && moving[y * w + x as usize] != 0))
                    .collect();
                let first = cols.iter().position(|&c| c);
                let last = cols.iter().rposition(|&c| c);
                let mut want = vec![false; r.width() as usize];
                // Mean grey of region i's pixels in columns lo..hi (offsets in the box).
                let mean = |lo: usize, hi: usize| {
                    let px: Vec<f32> = (0..h)
                        .flat_map(|y| (lo..hi).map(move |c| (y, c)))
                        .filter(|&(y, c)| owner[y * w + r.x0 as usize + c] == i)
                        .map(|(y, c)| f32::from(image[y * w + r.x0 as usize + c]))
                        .collect();
                    (!px.is_empty()).then(|| px.iter().sum::<f32>() / px.len() as f32)
                };
                // The ground beyond a side: 2 and 3 pixels past its outermost pixel per row.
                let outside = |lo: usize, hi: usize, left: bool| {
                    let mut v = Vec::new();
                    for y in 0..h {
                        let xs: Vec<usize> = (lo..hi).filter(|&c| owner[y * w + r.x0 as usize + c] == i).map(|c| c + r.x0 as usize).collect();
                        let Some(&x) = (if left { xs.first() } else { xs.last() }) else { continue };
                        for d in 2..4 {
                            let o = if left { x.checked_sub(d) } else { Some(x + d) };
                            if let Some(o) = o.filter(|&o| o < w) {
                                v.push(f32::from(image[y * w + o]));
                            }
                        }
                    }
                    (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
                };
                if let (true, Some(f), Some(e)) = (r.is_moving(), first, last) {
                    let span = (e + 1 - f) as f32;
                    let wide = |n: usize| n >= 4 && n as f32 >= 0.25 * span;
                    let left = f.saturating_sub(1);
                    let right = (e + 2).min(cols.len());
                    let ground = |lo: usize, hi: usize, l: bool| match (mean(lo, hi), mean(left, right), outside(lo, hi, l)) {
                        (Some(s), Some(p), Some(o)) => (s - o).abs() + GROUND_MARGIN < (s - p).abs(),
                        _ => false,
                    };
                    if wide(left) && ground(0, left, true) {
                        want[..left].fill(true);
                    }
                    if wide(cols.len() - right) && ground(right, cols.len(), false) {
                        want[right..].fill(true);
                    }
                }
                for y in 0..h {
                    for (c, &cut) in want.iter().enumerate() {
                        let p = y * w + r.x0 as usize + c;
                        if owner[p] == i {
                            proptest::prop_assert_eq!(sides[p] == 1, cut, "region {} pixel {}", i, p);
                        }
                    }
                }
                // The moving piece takes the region's place: none of it is cut.
                if want.iter().any(|&c| c) {
                    let m = out[i];
                    proptest::prop_assert!(m.support == r.support && m.area < r.area);
                }
            }
        }

        /// A region's pieces between any cuts have the area, box, centroid, crack
        /// perimeter and support of its pixels in those columns labelled on their own.
        #[test]
        fn pieces_match_labelling_each_side(w in 4usize..40, h in 1usize..16, bits in proptest::collection::vec(proptest::bool::weighted(0.6), 640), cut in 1usize..39) {
            let img: Vec<u8> = bits[..w * h].iter().map(|&b| u8::from(b)).collect();
            let support: Vec<u8> = img.iter().enumerate().map(|(i, &v)| v & (i % 3 == 0) as u8).collect();
            let mut l = Labeller::default();
            let mut out = Vec::new();
            l.label(&img, w, 1, Some(&support), &mut out);
            let Some(o) = (0..out.len()).max_by_key(|&i| out[i].area) else { return Ok(()) };
            let r = out[o];
            let cut = r.x0 + (cut as u32 % r.width().max(1));
            l.cuts.clear();
            if cut > r.x0 {
                l.cuts.push(cut);
            }
            l.cut_pieces(o as u32, &r, Some(&support));
            let mut canvas = vec![0u8; w * h];
            l.paint(&mut canvas, w, |i| u8::from(i == o));
            let bounds = [r.x0, cut, r.x1];
            let mut k = 0;
            for side in bounds.windows(2) {
                let (lo, hi) = (side[0] as usize, side[1] as usize);
                if lo >= hi {
                    continue;
                }
                let part: Vec<u8> = canvas.iter().enumerate().map(|(i, &v)| if (lo..hi).contains(&(i % w)) { v } else { 0 }).collect();
                let mut m = Labeller::default();
                let mut parts = Vec::new();
                m.label(&part, w, 1, Some(&support), &mut parts);
                if parts.is_empty() {
                    continue;
                }
                let p = l.pieces[k];
                k += 1;
                let area: u32 = parts.iter().map(|q| q.area).sum();
                proptest::prop_assert_eq!(p.area, area);
                proptest::prop_assert_eq!(p.perimeter, parts.iter().map(|q| q.perimeter).sum::<u32>());
                proptest::prop_assert_eq!(p.support, parts.iter().map(|q| q.support).sum::<u32>());
                proptest::prop_assert_eq!(p.x0, parts.iter().map(|q| q.x0).min().unwrap());
                proptest::prop_assert_eq!(p.x1, parts.iter().map(|q| q.x1).max().unwrap());
                proptest::prop_assert_eq!(p.y0, parts.iter().map(|q| q.y0).min().unwrap());
                proptest::prop_assert_eq!(p.y1, parts.iter().map(|q| q.y1).max().unwrap());
                let cx: f32 = parts.iter().map(|q| q.cx * q.area as f32).sum::<f32>() / area as f32;
                proptest::prop_assert!((p.cx - cx).abs() < 1e-3);
            }
            proptest::prop_assert_eq!(k, l.pieces.len());
        }

        #[test]
        fn matches_flood_fill(w in 1usize..80, h in 1usize..20, bits in proptest::collection::vec(proptest::bool::weighted(0.4), 1600)) {
            let img: Vec<u8> = bits[..w * h].iter().map(|&b| u8::from(b)).collect();
            let mut got: Vec<_> = regions(&img, w, 1).iter().map(|r| (r.x0, r.y0, r.x1, r.y1, r.area, r.perimeter)).collect();
            let mut want = naive(&img, w);
            got.sort();
            want.sort();
            proptest::prop_assert_eq!(got, want);
        }
    }
}
