//! Target templates and their matching (§4): a grey template sampled on a grid of at most
//! `max_side` samples a side, with a weight per sample saying how much it is target rather
//! than background, matched by weighted normalised cross-correlation.
//!
//! The IIR update (§4, "R_n = αM_n + (1−α)R_{n−1}" in the garbled text) is read as a
//! per-pixel filter gated by the motion image: where M_n is set the template moves towards
//! the image, R_n = α I_n + (1 − α) R_{n−1}; where it is clear the template keeps its value
//! (so a target that stops keeps its template: "if the image is stable for some time, the
//! template also remains stable"). The weight W of a sample follows the same filter on
//! M_n itself, W_n = W_{n−1} + α M_n (1 − W_{n−1}), and decays only where motion cropping
//! says the sample is background the target has just uncovered.

use super::simd;

/// Weight below which a sample does not take part in matching.
const MIN_WEIGHT: f32 = 0.05;
/// Below this weighted variance (grey levels²) a patch has no structure for NCC.
const MIN_VARIANCE: f32 = 4.0;

/// A template: `cols x rows` samples, `step` image pixels apart, covering a box of
/// `width x height` pixels whose top-left pixel is sample (0, 0).
#[derive(Debug, Clone, Default)]
pub struct Template {
    pub step: u32,
    pub cols: u32,
    pub rows: u32,
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
    pub weights: Vec<f32>,
}

/// A greyscale image and its motion image, both packed `width x height`.
#[derive(Clone, Copy)]
pub struct Planes<'a> {
    pub image: &'a [u8],
    pub motion: &'a [u8],
    pub width: usize,
    pub height: usize,
}

/// The strip of a box that motion cropping removes: `dx` columns on the left (moving right,
/// `dx > 0`) or the right (`dx < 0`), likewise rows for `dy`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Crop {
    pub dx: i32,
    pub dy: i32,
}

impl Crop {
    /// The trailing strip for velocity `(vx, vy)` px/frame.
    pub fn from_velocity(vx: f32, vy: f32) -> Self {
        Crop {
            dx: vx.round() as i32,
            dy: vy.round() as i32,
        }
    }

    /// True when pixel `(x, y)` of a `w x h` box is in the trailing strip.
    fn covers(&self, x: i32, y: i32, w: i32, h: i32) -> bool {
        (self.dx > 0 && x < self.dx)
            || (self.dx < 0 && x >= w + self.dx)
            || (self.dy > 0 && y < self.dy)
            || (self.dy < 0 && y >= h + self.dy)
    }
}

impl Template {
    /// An empty template whose buffers hold any training at `max_side` without growing:
    /// [`Template::train`] samples at most `max_side` x `max_side` values.
    pub fn with_capacity(max_side: u32) -> Self {
        let n = (max_side.max(1) as usize).pow(2);
        Template {
            values: Vec::with_capacity(n),
            weights: Vec::with_capacity(n),
            ..Template::default()
        }
    }

    #[allow(clippy::too_many_arguments)]
    /// Trains the template on the `width x height` box at `(left, top)`: values from the
    /// image, weights from the motion image (1 where set), trailing strip cropped.
    pub fn train(
        &mut self,
        p: Planes,
        left: i32,
        top: i32,
        width: u32,
        height: u32,
        max_side: u32,
        crop: Crop,
    ) {
        let width = width.max(1);
        let height = height.max(1);
        self.step = width.max(height).div_ceil(max_side.max(1)).max(1);
        self.cols = width.div_ceil(self.step);
        self.rows = height.div_ceil(self.step);
        self.width = width;
        self.height = height;
        let n = (self.cols * self.rows) as usize;
        self.values.clear();
        self.values.resize(n, 0.0);
        self.weights.clear();
        self.weights.resize(n, 0.0);
        for j in 0..self.rows {
            for i in 0..self.cols {
                let (bx, by) = ((i * self.step) as i32, (j * self.step) as i32);
                let (x, y) = (left + bx, top + by);
                let k = (j * self.cols + i) as usize;
                if let Some(idx) = index(p, x, y) {
                    self.values[k] = f32::from(p.image[idx]);
                    let m = p.motion[idx] != 0 && !crop.covers(bx, by, width as i32, height as i32);
                    self.weights[k] = if m { 1.0 } else { 0.0 };
                }
            }
        }
    }

    /// Sum of weights (how much of the template is target).
    pub fn support(&self) -> f32 {
        self.weights.iter().sum()
    }

    /// The weighted mean absolute grey difference between the template placed with its
    /// top-left at `(left, top)` and the image, over its samples in the template's pixel
    /// rows `rows.0..rows.1` that are target (weight at least [`MIN_WEIGHT`]) and inside
    /// the image; `None` when there are none.
    pub fn mean_error(&self, p: Planes, left: i32, top: i32, rows: (u32, u32)) -> Option<f32> {
        let (mut sum, mut sw) = (0.0f32, 0.0f32);
        for j in 0..self.rows {
            let by = j * self.step;
            if by < rows.0 || by >= rows.1 {
                continue;
            }
            for i in 0..self.cols {
                let k = (j * self.cols + i) as usize;
                let w = self.weights[k];
                let Some(idx) = index(p, left + (i * self.step) as i32, top + by as i32) else {
                    continue;
                };
                if w >= MIN_WEIGHT {
                    sum += w * (self.values[k] - f32::from(p.image[idx])).abs();
                    sw += w;
                }
            }
        }
        (sw > 0.0).then(|| sum / sw)
    }

    /// Weighted NCC of the template with the image patch whose top-left is `(left, top)`.
    /// Samples outside the image do not count. Patches without structure (a uniformly
    /// shaded car) are scored on their mean difference instead, so they still match.
    /// The scalar reference of [`Template::search`]'s fast path.
    pub fn score(&self, p: Planes, left: i32, top: i32) -> f32 {
        let mut sums = Sums::default();
        for j in 0..self.rows {
            let y = top + (j * self.step) as i32;
            if y < 0 || y >= p.height as i32 {
                continue;
            }
            let row = &p.image[y as usize * p.width..][..p.width];
            let trow = &self.values[(j * self.cols) as usize..][..self.cols as usize];
            let wrow = &self.weights[(j * self.cols) as usize..][..self.cols as usize];
            for i in 0..self.cols as usize {
                let w = wrow[i];
                let x = left + (i as u32 * self.step) as i32;
                if w < MIN_WEIGHT || x < 0 || x >= p.width as i32 {
                    continue;
                }
                let t = trow[i];
                let v = f32::from(row[x as usize]);
                sums.sw += w;
                sums.st += w * t;
                sums.si += w * v;
                sums.stt += w * t * t;
                sums.sii += w * v * v;
                sums.sti += w * t * v;
            }
        }
        sums.ncc()
    }

    /// The best-scoring top-left within `radius` samples of `(left, top)`: a coarse search
    /// at half the sample step, then a 1-pixel refinement.
    ///
    /// Scores up to [`MAX_LANES`] neighbouring positions of a search row at once, each lane
    /// summing its samples in the reference's order, so the result is bit for bit that of
    /// [`Template::search_reference`] (no floating-point reassociation).
    pub fn search(&self, p: Planes, left: i32, top: i32, radius: u32) -> (f32, i32, i32) {
        self.search_with(p, left, top, radius, simd::best())
    }

    /// [`Template::search`] with the lane kernel chosen by the caller (tests run both).
    fn search_with(
        &self,
        p: Planes,
        left: i32,
        top: i32,
        radius: u32,
        level: simd::Level,
    ) -> (f32, i32, i32) {
        let mut searcher = Searcher::new();
        searcher
            .begin_with(self, p, level)
            .search(left, top, radius)
    }

    /// [`Template::search`] by one [`Template::score`] per position: the reference.
    pub fn search_reference(&self, p: Planes, left: i32, top: i32, radius: u32) -> (f32, i32, i32) {
        let coarse = (self.step as i32 / 2).max(1);
        let reach = radius as i32 * self.step as i32;
        let mut best = (f32::NEG_INFINITY, left, top);
        let mut dy = -reach;
        while dy <= reach {
            let mut dx = -reach;
            while dx <= reach {
                let s = self.score(p, left + dx, top + dy);
                if s > best.0 {
                    best = (s, left + dx, top + dy);
                }
                dx += coarse;
            }
            dy += coarse;
        }
        if coarse > 1 {
            let (_, bx, by) = best;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let s = self.score(p, bx + dx, by + dy);
                    if s > best.0 {
                        best = (s, bx + dx, by + dy);
                    }
                }
            }
        }
        best
    }

    /// Scores of the `lanes` positions `(left + k * stride, top)`. When every lane's patch
    /// is inside the image columns, the lanes share the template-only sums and run in
    /// step (independent sums: no add waits on the one before); otherwise each lane is
    /// scored by the reference. `row` is scratch for one image row's pixels.
    fn score_lanes(
        &self,
        p: Planes,
        (samples, left, top, stride, lanes): (&Samples, i32, i32, i32, usize),
        row: &mut Gathered,
        level: simd::Level,
    ) -> [f32; MAX_LANES] {
        let mut out = [0f32; MAX_LANES];
        let last = left + (lanes as i32 - 1) * stride;
        let right = last + ((self.cols - 1) * self.step) as i32;
        let layout = if stride == 1 {
            &samples.fine
        } else {
            &samples.coarse
        };
        if left < 0 || right >= p.width as i32 || layout.len * layout.stride > MAX_ROW_BYTES {
            for (k, o) in out[..lanes].iter_mut().enumerate() {
                *o = self.score(p, left + k as i32 * stride, top);
            }
            return out;
        }
        let job = LaneJob {
            samples,
            layout,
            p,
            left: left as usize,
            top,
            step: self.step as i32,
            rows: self.rows as usize,
        };
        // Lanes come in vectors of 4 (SSE2); the spare lanes of the last vector score
        // positions that are ignored (their pixels past the row end read as 0).
        match lanes.div_ceil(4) {
            1 => job.run::<4>(level, row, &mut out),
            2 => job.run::<8>(level, row, &mut out),
            3 => job.run::<12>(level, row, &mut out),
            _ => job.run::<16>(level, row, &mut out),
        }
        out
    }

    /// The IIR update at top-left `(left, top)` (see the module text): gated by the motion
    /// image, with the trailing strip `crop` losing weight.
    pub fn update(&mut self, p: Planes, left: i32, top: i32, alpha: f32, crop: Crop) {
        for j in 0..self.rows {
            for i in 0..self.cols {
                let (bx, by) = ((i * self.step) as i32, (j * self.step) as i32);
                let Some(idx) = index(p, left + bx, top + by) else {
                    continue;
                };
                let k = (j * self.cols + i) as usize;
                if crop.covers(bx, by, self.width as i32, self.height as i32) {
                    self.weights[k] *= 1.0 - alpha;
                } else if p.motion[idx] != 0 {
                    let v = f32::from(p.image[idx]);
                    self.values[k] += alpha * (v - self.values[k]);
                    self.weights[k] += alpha * (1.0 - self.weights[k]);
                }
            }
        }
    }
}

/// Scratch for the searches of one template in one image (a track's candidate regions,
/// R_n(0) and its predicted position, whose windows overlap): the template's weighted
/// samples, the image rows gathered for them, and the score of every position already
/// scored. A position's score depends on the template, the image and the position only
/// (every lane and the reference agree bit for bit), so a score found in the table is
/// the one scoring again would give, and every search keeps the reference's result.
pub struct Searcher {
    samples: Samples,
    gathered: Gathered,
    memo: Memo,
}

impl Default for Searcher {
    fn default() -> Self {
        Self::new()
    }
}

impl Searcher {
    pub fn new() -> Self {
        Searcher {
            samples: Samples::empty(),
            gathered: Gathered::new(),
            memo: Memo::new(),
        }
    }

    /// Starts the searches of `t` in `p`: what the last template cached is forgotten.
    pub fn begin<'a>(&'a mut self, t: &'a Template, p: Planes<'a>) -> Search<'a> {
        self.begin_with(t, p, simd::best())
    }

    fn begin_with<'a>(
        &'a mut self,
        t: &'a Template,
        p: Planes<'a>,
        level: simd::Level,
    ) -> Search<'a> {
        let coarse = (t.step as i32 / 2).max(1);
        let fast = self.samples.fill(t, coarse as usize);
        self.gathered.reset();
        self.memo.reset();
        Search {
            t,
            p,
            s: self,
            level,
            fast,
            coarse,
        }
    }
}

/// Searches of one template in one image, sharing a [`Searcher`]'s scratch.
pub struct Search<'a> {
    t: &'a Template,
    p: Planes<'a>,
    s: &'a mut Searcher,
    level: simd::Level,
    /// The template fits the lane kernel (else every search is the reference's).
    fast: bool,
    coarse: i32,
}

impl Search<'_> {
    /// [`Template::search`] from `(left, top)`.
    pub fn search(&mut self, left: i32, top: i32, radius: u32) -> (f32, i32, i32) {
        if !self.fast {
            return self.t.search_reference(self.p, left, top, radius);
        }
        let coarse = self.coarse;
        let reach = radius as i32 * self.t.step as i32;
        let mut best = (f32::NEG_INFINITY, left, top);
        let mut dy = -reach;
        while dy <= reach {
            let mut dx = -reach;
            while dx <= reach {
                let lanes = (((reach - dx) / coarse + 1) as usize).min(MAX_LANES);
                let (x, y) = (left + dx, top + dy);
                let scores = self.lane_scores(x, y, coarse, lanes);
                for (k, &s) in scores[..lanes].iter().enumerate() {
                    if s > best.0 {
                        best = (s, x + k as i32 * coarse, y);
                    }
                }
                dx += coarse * lanes as i32;
            }
            dy += coarse;
        }
        if coarse > 1 {
            // The eight neighbours, a row of three positions at a time (the centre, already
            // scored, is skipped), in the reference's order.
            let (_, bx, by) = best;
            for dy in -1..=1 {
                let scores = self.lane_scores(bx - 1, by + dy, 1, 3);
                for (k, dx) in (-1..=1).enumerate() {
                    if (dx != 0 || dy != 0) && scores[k] > best.0 {
                        best = (scores[k], bx + dx, by + dy);
                    }
                }
            }
        }
        best
    }

    /// Scores of the `lanes` positions `(left + k * stride, top)`: those in the table from
    /// it, the span from the first to the last that is not by one lane job.
    fn lane_scores(&mut self, left: i32, top: i32, stride: i32, lanes: usize) -> [f32; MAX_LANES] {
        let mut out = [0f32; MAX_LANES];
        let mut todo: Option<(usize, usize)> = None;
        for (k, o) in out[..lanes].iter_mut().enumerate() {
            match self.s.memo.get(left + k as i32 * stride, top) {
                Some(s) => *o = s,
                None => todo = Some((todo.map_or(k, |t| t.0), k)),
            }
        }
        if let Some((a, b)) = todo {
            let x = left + a as i32 * stride;
            let job = (&self.s.samples, x, top, stride, b - a + 1);
            let scores = self
                .t
                .score_lanes(self.p, job, &mut self.s.gathered, self.level);
            for k in a..=b {
                out[k] = scores[k - a];
                self.s.memo.put(left + k as i32 * stride, top, out[k]);
            }
        }
        out
    }
}

/// Side of [`Memo`]'s direct-mapped table (positions 32 apart share a slot).
const MEMO_SIDE: usize = 32;

/// Scores by position, direct-mapped: a slot holds the last position stored in it, so a
/// clash only costs scoring again. Entries of an older generation are empty.
struct Memo {
    generation: u32,
    slots: [(u32, i32, i32, f32); MEMO_SIDE * MEMO_SIDE],
}

impl Memo {
    fn new() -> Self {
        Memo {
            generation: 1,
            slots: [(0, 0, 0, 0.0); MEMO_SIDE * MEMO_SIDE],
        }
    }

    fn reset(&mut self) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.slots.fill((0, 0, 0, 0.0));
            self.generation = 1;
        }
    }

    fn slot(x: i32, y: i32) -> usize {
        (y as u32 as usize % MEMO_SIDE) * MEMO_SIDE + x as u32 as usize % MEMO_SIDE
    }

    fn get(&self, x: i32, y: i32) -> Option<f32> {
        let (g, sx, sy, score) = self.slots[Self::slot(x, y)];
        (g == self.generation && sx == x && sy == y).then_some(score)
    }

    fn put(&mut self, x: i32, y: i32, score: f32) {
        self.slots[Self::slot(x, y)] = (self.generation, x, y, score);
    }
}

/// Most positions of a search row [`Template::search`] scores at once.
const MAX_LANES: usize = 16;
/// Most samples [`Samples`] holds (on the stack); bigger templates use the reference.
const MAX_SAMPLES: usize = 1024;
/// Most template rows [`Samples`] holds.
const MAX_ROWS: usize = 128;
/// Most pixels of one image row a lane job gathers (on the stack); wider templates use
/// the reference.
const MAX_ROW_BYTES: usize = 4096;
/// Rows [`Gathered`] keeps, and their most bytes.
const CACHE_ROWS: usize = 256;
const CACHE_ROW_BYTES: usize = 256;

/// Image rows as lane jobs gather them, for one search. The coarse pass meets each image
/// row from several search rows (`y = top + dy + j step`), so short gathered rows are kept
/// by row (direct-mapped) and gathered once.
struct Gathered {
    row: [u8; MAX_ROW_BYTES],
    cache: [u8; CACHE_ROWS * CACHE_ROW_BYTES],
    /// What each cache slot holds: row, left edge and stride, 0 when empty.
    tags: [u64; CACHE_ROWS],
}

impl Gathered {
    fn new() -> Self {
        Gathered {
            row: [0; MAX_ROW_BYTES],
            cache: [0; CACHE_ROWS * CACHE_ROW_BYTES],
            tags: [0; CACHE_ROWS],
        }
    }

    /// Forgets the rows gathered (for another template or image).
    fn reset(&mut self) {
        self.tags.fill(0);
    }

    /// Image row `y` (`row`) gathered from `left` by `layout`.
    fn get(&mut self, y: usize, left: usize, layout: &Layout, row: &[u8]) -> &[u8] {
        if layout.used_bytes() > CACHE_ROW_BYTES {
            layout.gather(row, left, &mut self.row);
            return &self.row;
        }
        let slot = y % CACHE_ROWS;
        let tag = 1 + (y as u64 | (left as u64) << 21 | (layout.stride as u64) << 42);
        let out = &mut self.cache[slot * CACHE_ROW_BYTES..][..CACHE_ROW_BYTES];
        if self.tags[slot] != tag {
            layout.gather(row, left, out);
            self.tags[slot] = tag;
        }
        out
    }
}

/// The weighted sums of one NCC.
#[derive(Default)]
struct Sums {
    sw: f32,
    st: f32,
    si: f32,
    stt: f32,
    sii: f32,
    sti: f32,
}

impl Sums {
    fn ncc(&self) -> f32 {
        let sw = self.sw;
        if sw < 1.0 {
            return -1.0;
        }
        let (mt, mi) = (self.st / sw, self.si / sw);
        let vt = self.stt / sw - mt * mt;
        let vi = self.sii / sw - mi * mi;
        if vt < MIN_VARIANCE || vi < MIN_VARIANCE {
            let s = (1.0 - (mt - mi).abs() / 16.0).clamp(-1.0, 1.0);
            let both_flat = vt < MIN_VARIANCE && vi < MIN_VARIANCE;
            return if both_flat { s } else { 0.5 * s };
        }
        ((self.sti / sw - mt * mi) / (vt * vi).sqrt()).clamp(-1.0, 1.0)
    }
}

/// A template sample that takes part in matching, with its template-only products
/// computed once per search (as the reference computes them: `(w * t) * t`).
#[derive(Clone, Copy, Default)]
struct Sample {
    /// Column offset in the image from the patch's left edge.
    x: u32,
    /// Where its lanes' pixels start in a row gathered with the coarse stride.
    coarse_at: u32,
    w: f32,
    wt: f32,
    wtt: f32,
}

/// How one image row's pixels are gathered for lanes `stride` pixels apart: `stride`
/// phases of `len` pixels each, phase `q` holding pixels `q, q + stride, q + 2 stride...`
/// from the patch's left edge, so a sample's lanes read `MAX_LANES` consecutive bytes.
#[derive(Clone, Copy)]
struct Layout {
    stride: usize,
    len: usize,
    /// Bit `q` set when some sample reads phase `q` (at most 64 phases; more uses the
    /// reference).
    phases: u64,
}

impl Layout {
    fn new(stride: usize, cols: u32, step: u32, samples: &[Sample]) -> Self {
        let span = (cols as usize - 1) * step as usize + stride * (MAX_LANES - 1);
        let mut phases = 0u64;
        for s in samples {
            phases |= 1 << (s.x as usize % stride).min(63);
        }
        Layout {
            stride,
            len: span / stride + 1,
            phases,
        }
    }

    /// Bytes of a gathered row up to the end of the last phase in use (an even step uses
    /// phase 0 only).
    fn used_bytes(&self) -> usize {
        (64 - self.phases.leading_zeros() as usize).max(1) * self.len
    }

    /// Where a sample at column offset `x` starts in the gathered row.
    fn at(&self, x: usize) -> usize {
        (x % self.stride) * self.len + x / self.stride
    }

    /// Gathers the phases in use of `row` from `left` into `out` (pixels past the row end
    /// read as 0: only spare lanes reach them). Strides 2 to 8 (the coarse pass of a
    /// template whose step is up to 17 pixels) are deinterleaved with the stride known to
    /// the compiler, bit for bit [`Layout::gather_reference`], which copies stride 1 and
    /// steps through wider strides.
    fn gather(&self, row: &[u8], left: usize, out: &mut [u8]) {
        let row = &row[left..];
        match self.stride {
            2 => self.deinterleave::<2>(row, out),
            3 => self.deinterleave::<3>(row, out),
            4 => self.deinterleave::<4>(row, out),
            5 => self.deinterleave::<5>(row, out),
            6 => self.deinterleave::<6>(row, out),
            7 => self.deinterleave::<7>(row, out),
            8 => self.deinterleave::<8>(row, out),
            _ => self.gather_reference(row, out),
        }
    }

    /// [`Layout::gather`] for stride `S`: whole groups of `S` pixels split into the
    /// phases, then the last partial group and zeros.
    #[inline(always)]
    fn deinterleave<const S: usize>(&self, row: &[u8], out: &mut [u8]) {
        let len = self.len;
        let whole = (row.len() / S).min(len);
        let groups = row[..whole * S].chunks_exact(S);
        if self.phases == (1 << S) - 1 {
            // Every phase in use (an odd step): one pass over the row.
            let mut phases = out[..S * len].chunks_exact_mut(len);
            let ph: [&mut [u8]; S] = std::array::from_fn(|_| phases.next().unwrap_or_default());
            for (n, g) in groups.enumerate() {
                for q in 0..S {
                    ph[q][n] = g[q];
                }
            }
        } else {
            for q in (0..S).filter(|&q| self.phases & (1 << q) != 0) {
                let dst = &mut out[q * len..][..whole];
                for (d, g) in dst.iter_mut().zip(groups.clone()) {
                    *d = g[q];
                }
            }
        }
        for q in (0..S).filter(|&q| self.phases & (1 << q) != 0) {
            for n in whole..len {
                out[q * len + n] = row.get(n * S + q).copied().unwrap_or(0);
            }
        }
    }

    /// [`Layout::gather`] from `row`'s patch edge, phase by phase with a stepping
    /// iterator: the reference, and the path for stride 1 and strides over 8.
    fn gather_reference(&self, row: &[u8], out: &mut [u8]) {
        if self.stride == 1 {
            let n = self.len.min(row.len());
            out[..n].copy_from_slice(&row[..n]);
            out[n..self.len].fill(0);
            return;
        }
        for q in 0..self.stride {
            if self.phases & (1 << q.min(63)) == 0 {
                continue;
            }
            let dst = &mut out[q * self.len..][..self.len];
            let src = row.get(q..).unwrap_or(&[]);
            let mut n = 0;
            for (d, &v) in dst.iter_mut().zip(src.iter().step_by(self.stride)) {
                *d = v;
                n += 1;
            }
            dst[n..].fill(0);
        }
    }
}

/// The weighted samples of a template, row by row.
struct Samples {
    list: [Sample; MAX_SAMPLES],
    /// Samples of row `j` are `list[row_start[j]..row_start[j + 1]]`.
    row_start: [u16; MAX_ROWS + 1],
    /// Gathering for the coarse search and for the 1-pixel refinement.
    coarse: Layout,
    fine: Layout,
    /// Sums of `w`, `w t` and `w t t` over every sample, in order.
    totals: (f32, f32, f32),
}

impl Samples {
    fn empty() -> Self {
        Samples {
            list: [Sample::default(); MAX_SAMPLES],
            row_start: [0; MAX_ROWS + 1],
            coarse: Layout::new(1, 1, 1, &[]),
            fine: Layout::new(1, 1, 1, &[]),
            totals: (0.0, 0.0, 0.0),
        }
    }

    /// Takes `t`'s samples for a coarse step of `coarse` pixels; false when the template
    /// is too big for the lane kernel.
    fn fill(&mut self, t: &Template, coarse: usize) -> bool {
        if (t.cols * t.rows) as usize > MAX_SAMPLES || t.rows as usize > MAX_ROWS || coarse > 64 {
            return false;
        }
        let s = self;
        s.row_start[0] = 0;
        s.totals = (0.0, 0.0, 0.0);
        let mut n = 0;
        let cols = t.cols as usize;
        for j in 0..t.rows as usize {
            let trow = &t.values[j * cols..][..cols];
            let wrow = &t.weights[j * cols..][..cols];
            for (i, (&v, &w)) in trow.iter().zip(wrow).enumerate() {
                if w >= MIN_WEIGHT {
                    let wt = w * v;
                    s.list[n] = Sample {
                        x: (i * t.step as usize) as u32,
                        coarse_at: 0,
                        w,
                        wt,
                        wtt: wt * v,
                    };
                    n += 1;
                }
            }
            s.row_start[j + 1] = n as u16;
        }
        s.coarse = Layout::new(coarse, t.cols, t.step, &s.list[..n]);
        s.fine = Layout::new(1, t.cols, t.step, &s.list[..n]);
        for sample in &mut s.list[..n] {
            sample.coarse_at = s.coarse.at(sample.x as usize) as u32;
            s.totals.0 += sample.w;
            s.totals.1 += sample.wt;
            s.totals.2 += sample.wtt;
        }
        true
    }

    fn row(&self, j: usize) -> &[Sample] {
        &self.list[usize::from(self.row_start[j])..usize::from(self.row_start[j + 1])]
    }
}

/// One call's worth of lane scoring: `N` positions `layout.stride` apart from
/// `(left, top)`, every patch inside the image columns.
struct LaneJob<'a> {
    samples: &'a Samples,
    layout: &'a Layout,
    p: Planes<'a>,
    left: usize,
    top: i32,
    step: i32,
    rows: usize,
}

impl LaneJob<'_> {
    fn run<const N: usize>(
        &self,
        level: simd::Level,
        row: &mut Gathered,
        out: &mut [f32; MAX_LANES],
    ) {
        match level {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Level::Avx2` is only chosen when the CPU reports AVX2.
            simd::Level::Avx2 => unsafe { self.run_avx2::<N>(row, out) },
            simd::Level::Base => self.lanes::<N>(row, out),
        }
    }

    /// The AVX2 lanes: the sums of [`LaneJob::lanes`] with 8 lanes to a vector, each
    /// vector lane doing the scalar lane's multiplies and adds in its order (no fused
    /// multiply-add), so the result is bit for bit the same.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2<const N: usize>(&self, gathered: &mut Gathered, out: &mut [f32; MAX_LANES]) {
        use std::arch::x86_64::*;
        let zero = _mm256_setzero_ps();
        let (mut si, mut sii, mut sti) = ([zero; 2], [zero; 2], [zero; 2]);
        // Lanes past `N` (to the vector's end) score positions that are ignored.
        let vectors = N.div_ceil(8);
        self.for_each_row(gathered, |samples, pixels, fine| {
            for s in samples {
                let at = if fine { s.x } else { s.coarse_at } as usize;
                // Every sample's lanes have MAX_LANES pixels in the row (see `Layout`).
                let px = &pixels[at..][..MAX_LANES];
                // SAFETY: `px` is 16 readable bytes.
                let bytes = unsafe { _mm_loadu_si128(px.as_ptr().cast()) };
                let (w, wt) = (_mm256_set1_ps(s.w), _mm256_set1_ps(s.wt));
                for h in 0..vectors {
                    let b = if h == 0 {
                        bytes
                    } else {
                        _mm_srli_si128::<8>(bytes)
                    };
                    let v = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b));
                    let wv = _mm256_mul_ps(w, v);
                    si[h] = _mm256_add_ps(si[h], wv);
                    sii[h] = _mm256_add_ps(sii[h], _mm256_mul_ps(wv, v));
                    sti[h] = _mm256_add_ps(sti[h], _mm256_mul_ps(wt, v));
                }
            }
        });
        let spill = |v: [__m256; 2]| {
            let mut a = [0f32; MAX_LANES];
            // SAFETY: `a` is 16 writable floats.
            unsafe {
                _mm256_storeu_ps(a.as_mut_ptr(), v[0]);
                _mm256_storeu_ps(a.as_mut_ptr().add(8), v[1]);
            }
            a
        };
        self.finish::<N>((&spill(si), &spill(sii), &spill(sti)), out);
    }

    /// The sums of every lane, each in the reference's sample order. Multiplies and adds
    /// stay separate (Rust never fuses them), so every lane is bit for bit the reference.
    fn lanes<const N: usize>(&self, gathered: &mut Gathered, out: &mut [f32; MAX_LANES]) {
        let (mut si, mut sii, mut sti) = ([0f32; MAX_LANES], [0f32; MAX_LANES], [0f32; MAX_LANES]);
        self.for_each_row(gathered, |samples, pixels, fine| {
            for s in samples {
                let at = if fine { s.x } else { s.coarse_at } as usize;
                let px = &pixels[at..][..N];
                for k in 0..N {
                    let v = f32::from(px[k]);
                    let wv = s.w * v;
                    si[k] += wv;
                    sii[k] += wv * v;
                    sti[k] += s.wt * v;
                }
            }
        });
        self.finish::<N>((&si, &sii, &sti), out);
    }

    /// Calls `f` with each template row in the image: its samples, the image row's pixels
    /// as the samples read them (the row itself for one-pixel lanes when every lane's
    /// pixels are in it, else gathered by the layout), and whether the lanes are one pixel
    /// apart.
    #[inline(always)]
    fn for_each_row(&self, gathered: &mut Gathered, mut f: impl FnMut(&[Sample], &[u8], bool)) {
        let p = self.p;
        let fine = self.layout.stride == 1;
        let direct = fine && self.left + self.layout.len <= p.width;
        for j in 0..self.rows {
            let Some(y) = self.in_image(j) else {
                continue;
            };
            let row = &p.image[y * p.width..][..p.width];
            let pixels: &[u8] = if direct {
                &row[self.left..]
            } else {
                gathered.get(y, self.left, self.layout, row)
            };
            f(self.samples.row(j), pixels, fine);
        }
    }

    /// Image row of template row `j`, if it is in the image.
    #[inline(always)]
    fn in_image(&self, j: usize) -> Option<usize> {
        let y = self.top + j as i32 * self.step;
        (y >= 0 && y < self.p.height as i32).then_some(y as usize)
    }

    /// Each lane's NCC from its image sums and the template-only sums, these in the same
    /// sample order (apart from the lanes, so no lane waits on their chain of adds): once
    /// per search when every row is in the image.
    #[inline(always)]
    fn finish<const N: usize>(
        &self,
        (si, sii, sti): (&[f32; MAX_LANES], &[f32; MAX_LANES], &[f32; MAX_LANES]),
        out: &mut [f32; MAX_LANES],
    ) {
        let (sw, st, stt) = if (0..self.rows).all(|j| self.in_image(j).is_some()) {
            self.samples.totals
        } else {
            let (mut sw, mut st, mut stt) = (0f32, 0f32, 0f32);
            for j in (0..self.rows).filter(|&j| self.in_image(j).is_some()) {
                for s in self.samples.row(j) {
                    sw += s.w;
                    st += s.wt;
                    stt += s.wtt;
                }
            }
            (sw, st, stt)
        };
        for k in 0..N {
            out[k] = Sums {
                sw,
                st,
                si: si[k],
                stt,
                sii: sii[k],
                sti: sti[k],
            }
            .ncc();
        }
    }
}

fn index(p: Planes, x: i32, y: i32) -> Option<usize> {
    (x >= 0 && y >= 0 && (x as usize) < p.width && (y as usize) < p.height)
        .then(|| y as usize * p.width + x as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The planes of a 40x30 `scene`.
    fn planes<'a>(image: &'a [u8], motion: &'a [u8]) -> Planes<'a> {
        Planes {
            image,
            motion,
            width: 40,
            height: 30,
        }
    }

    /// A 40x30 image with a textured 8x10 blob at (x, y).
    fn scene(x: i32, y: i32) -> (Vec<u8>, Vec<u8>) {
        let (w, h) = (40usize, 30usize);
        let mut img = vec![100u8; w * h];
        let mut mot = vec![0u8; w * h];
        for j in 0..10 {
            for i in 0..8 {
                let idx = (y + j) as usize * w + (x + i) as usize;
                img[idx] = (30 + 17 * ((i * 3 + j * 5) % 7)) as u8;
                mot[idx] = 1;
            }
        }
        (img, mot)
    }

    #[test]
    fn finds_the_moved_blob() {
        let (img, mot) = scene(10, 8);
        let p = planes(&img, &mot);
        let mut t = Template::default();
        t.train(p, 10, 8, 8, 10, 24, Crop::default());
        assert_eq!((t.step, t.cols, t.rows), (1, 8, 10));
        assert!((t.score(p, 10, 8) - 1.0).abs() < 1e-4);
        let (img2, mot2) = scene(12, 9);
        let p2 = planes(&img2, &mot2);
        let (s, x, y) = t.search(p2, 10, 8, 3);
        assert_eq!((x, y), (12, 9));
        assert!(s > 0.99);
    }

    #[test]
    fn mean_error_compares_the_template_rows_asked_for() {
        let (img, mot) = scene(10, 8);
        let p = planes(&img, &mot);
        let mut t = Template::default();
        t.train(p, 10, 8, 8, 10, 24, Crop::default());
        assert_eq!(t.mean_error(p, 10, 8, (0, 10)), Some(0.0));
        // Something plain, grey 200, stands in front of the blob's lower four rows.
        let mut hidden = img.clone();
        for y in 14..18 {
            hidden[y * 40 + 10..y * 40 + 18].fill(200);
        }
        let q = Planes {
            image: &hidden,
            ..p
        };
        assert_eq!(t.mean_error(q, 10, 8, (0, 6)), Some(0.0));
        let expected = (6..10)
            .flat_map(|j| (0..8).map(move |i| 200.0 - (30 + 17 * ((i * 3 + j * 5) % 7)) as f32))
            .sum::<f32>()
            / 32.0;
        let below = t.mean_error(q, 10, 8, (6, 10)).unwrap();
        assert!(
            (below - expected).abs() < 1e-3,
            "{below} against {expected}"
        );
        // Rows past the template, or samples that are not target, give nothing.
        assert_eq!(t.mean_error(q, 10, 8, (10, 20)), None);
        t.weights.fill(0.0);
        assert_eq!(t.mean_error(q, 10, 8, (0, 10)), None);
    }

    #[test]
    fn coarse_template_is_bounded_and_found() {
        let (img, mot) = scene(10, 8);
        let p = planes(&img, &mot);
        let mut t = Template::default();
        t.train(p, 10, 8, 8, 10, 4, Crop::default());
        assert_eq!((t.step, t.cols, t.rows), (3, 3, 4));
        let (_, x, y) = t.search(p, 8, 7, 2);
        assert_eq!((x, y), (10, 8));
    }

    #[test]
    fn motion_crop_clears_trailing_strip() {
        let (img, mot) = scene(10, 8);
        let p = planes(&img, &mot);
        let mut t = Template::default();
        t.train(p, 10, 8, 8, 10, 24, Crop { dx: 2, dy: 0 });
        assert_eq!(
            t.weights[0], 0.0,
            "left (trailing) column cropped when moving right"
        );
        assert_eq!(t.weights[7], 1.0);
        assert_eq!(t.support(), 60.0);
    }

    #[test]
    fn iir_update_is_gated_by_motion() {
        let (img, mut mot) = scene(10, 8);
        let p = planes(&img, &mot);
        let mut t = Template::default();
        t.train(p, 10, 8, 8, 10, 24, Crop::default());
        let mut img2 = img.clone();
        for v in &mut img2 {
            *v = v.saturating_add(40);
        }
        mot[8 * 40 + 10] = 0;
        let p2 = planes(&img2, &mot);
        let before = t.values[0];
        let before1 = t.values[1];
        t.update(p2, 10, 8, 0.25, Crop::default());
        assert_eq!(t.values[0], before, "no motion: the template holds");
        assert!(
            (t.values[1] - (before1 + 10.0)).abs() < 1e-4,
            "R = a I + (1 - a) R"
        );
    }

    proptest::proptest! {
        /// The lane-parallel search gives the reference's score and position bit for bit,
        /// near the image borders too, with fractional weights (after IIR updates), and
        /// on images taller than the gathered-row cache.
        #[test]
        fn search_matches_reference(
            w in 8usize..48,
            h in 8usize..150,
            px in proptest::collection::vec(0u8..=255, 48 * 150),
            mot in proptest::collection::vec(proptest::bool::weighted(0.7), 48 * 150),
            bw in 1u32..40,
            bh in 1u32..140,
            left in -8i32..48,
            top in -8i32..150,
            max_side in 4u32..12,
            radius in 0u32..4,
            alpha in 0.0f32..1.0,
            shift in -6i32..6,
        ) {
            let image: Vec<u8> = px[..w * h].to_vec();
            let motion: Vec<u8> = mot[..w * h].iter().map(|&m| u8::from(m)).collect();
            let p = Planes { image: &image, motion: &motion, width: w, height: h };
            let mut t = Template::default();
            t.train(p, left, top, bw, bh, max_side, Crop { dx: shift, dy: 0 });
            t.update(p, left + shift, top - shift, alpha, Crop { dx: 0, dy: shift });
            let reference = t.search_reference(p, left + shift, top, radius);
            for level in simd::all() {
                let fast = t.search_with(p, left + shift, top, radius, level);
                proptest::prop_assert_eq!(fast.0.to_bits(), reference.0.to_bits(), "{:?}", level);
                proptest::prop_assert_eq!((fast.1, fast.2), (reference.1, reference.2));
            }
        }
    }

    proptest::proptest! {
        /// Each stride's deinterleaving gathers what the stepping reference gathers, for
        /// every mix of phases in use, near the row's end too.
        #[test]
        fn gather_matches_reference(
            stride in 1usize..12,
            cols in 1u32..30,
            step in 1u32..20,
            xs in proptest::collection::vec(0u32..30, 1..30),
            row in proptest::collection::vec(0u8..=255, 1..700),
            left in 0usize..700,
        ) {
            let samples: Vec<Sample> = xs
                .iter()
                .map(|&i| Sample { x: (i % cols) * step, ..Sample::default() })
                .collect();
            let layout = Layout::new(stride, cols, step, &samples);
            let left = left % row.len();
            let (mut fast, mut reference) = (vec![7u8; 4096], vec![7u8; 4096]);
            layout.gather(&row, left, &mut fast);
            layout.gather_reference(&row[left..], &mut reference);
            for q in (0..stride).filter(|&q| layout.phases & (1 << q) != 0) {
                let phase = q * layout.len..(q + 1) * layout.len;
                proptest::prop_assert_eq!(&fast[phase.clone()], &reference[phase]);
            }
        }
    }

    proptest::proptest! {
        /// Searches sharing one [`Searcher`] (their windows overlapping, apart, or the
        /// same) each give the reference's score and position bit for bit, and the scratch
        /// of a template searched before does not leak into the next one's.
        #[test]
        fn shared_searches_match_reference(
            w in 8usize..48,
            h in 8usize..60,
            px in proptest::collection::vec(0u8..=255, 48 * 60),
            mot in proptest::collection::vec(proptest::bool::weighted(0.7), 48 * 60),
            bw in 1u32..40,
            bh in 1u32..50,
            left in -8i32..48,
            top in -8i32..60,
            max_side in 4u32..12,
            radius in 0u32..4,
            alpha in 0.0f32..1.0,
            starts in proptest::collection::vec((-6i32..6, -6i32..6), 1..5),
        ) {
            let image: Vec<u8> = px[..w * h].to_vec();
            let motion: Vec<u8> = mot[..w * h].iter().map(|&m| u8::from(m)).collect();
            let p = Planes { image: &image, motion: &motion, width: w, height: h };
            let mut t = Template::default();
            t.train(p, left, top, bw, bh, max_side, Crop::default());
            t.update(p, left + 1, top - 1, alpha, Crop::default());
            // A second template (another track) searched with the same scratch after.
            let mut t2 = Template::default();
            t2.train(p, left + 3, top + 2, bh.min(40), bw.min(50), max_side + 2, Crop::default());
            let mut searcher = Searcher::new();
            for level in simd::all() {
                for tpl in [&t, &t2, &t] {
                    let mut search = searcher.begin_with(tpl, p, level);
                    for &(dx, dy) in &starts {
                        let fast = search.search(left + dx, top + dy, radius);
                        let reference = tpl.search_reference(p, left + dx, top + dy, radius);
                        proptest::prop_assert_eq!(fast.0.to_bits(), reference.0.to_bits());
                        proptest::prop_assert_eq!((fast.1, fast.2), (reference.1, reference.2));
                    }
                }
            }
        }
    }
}
