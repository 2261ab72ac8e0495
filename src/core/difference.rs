//! Temporal differencing (§2) and, for vigil mode, the adaptive background model of
//! Collins et al. (2000).
//!
//! Images are packed 8-bit planes of `width * height` pixels; motion images hold 0 or 1.
//! The per-pixel loops are written so the compiler vectorises them (no branches, no
//! indexing that defeats bounds-check elimination); the hottest are built for AVX2 too
//! and chosen at run time, each beside its scalar reference.

use super::simd;

/// Histogram of |I(n) - I(n-1)| over every `row_step`-th row.
pub fn diff_histogram(
    cur: &[u8],
    prev: &[u8],
    width: usize,
    row_step: usize,
    hist: &mut [u32; 256],
) {
    diff_histogram_with(cur, prev, width, row_step, hist, simd::best());
}

/// Levels below this are counted by vector compares where a whole block of pixels has
/// them (most of a quiet frame: sensor noise), with AVX2.
const SMALL_LEVELS: usize = 8;

fn diff_histogram_with(
    cur: &[u8],
    prev: &[u8],
    width: usize,
    row_step: usize,
    hist: &mut [u32; 256],
    level: simd::Level,
) {
    // Four partial histograms, so consecutive pixels of the same level (most of a quiet
    // frame) do not wait on each other's increment.
    let mut part = [[0u32; 256]; 4];
    let mut small = [0u32; SMALL_LEVELS];
    for (c, p) in cur
        .chunks_exact(width)
        .zip(prev.chunks_exact(width))
        .step_by(row_step.max(1))
    {
        let done = match level {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Level::Avx2` is only reported when the CPU has AVX2.
            simd::Level::Avx2 => unsafe { small_levels_avx2(c, p, &mut part[0], &mut small) },
            simd::Level::Base => 0,
        };
        let (c, p) = (&c[done..], &p[done..]);
        let (c4, p4) = (c.chunks_exact(4), p.chunks_exact(4));
        for (&a, &b) in c4.remainder().iter().zip(p4.remainder()) {
            part[0][usize::from(a.abs_diff(b))] += 1;
        }
        for (a, b) in c4.zip(p4) {
            for k in 0..4 {
                part[k][usize::from(a[k].abs_diff(b[k]))] += 1;
            }
        }
    }
    for (v, h) in hist.iter_mut().enumerate() {
        *h = part.iter().map(|q| q[v]).sum::<u32>() + small.get(v).copied().unwrap_or(0);
    }
}

/// Counts |c - p| over whole 32-pixel blocks of a row: a block whose levels are all below
/// [`SMALL_LEVELS`] adds to byte counters per level (one compare and one subtract per
/// level), any other block goes to `hist` pixel by pixel. Returns the pixels done.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn small_levels_avx2(
    c: &[u8],
    p: &[u8],
    hist: &mut [u32; 256],
    small: &mut [u32; SMALL_LEVELS],
) -> usize {
    use std::arch::x86_64::*;
    let zero = _mm256_setzero_si256();
    let top = _mm256_set1_epi8(SMALL_LEVELS as i8 - 1);
    let mut counts = [zero; SMALL_LEVELS];
    // Byte counters hold at most 255 blocks.
    let flush = |counts: &mut [__m256i; SMALL_LEVELS], small: &mut [u32; SMALL_LEVELS]| {
        for (k, n) in counts.iter_mut().enumerate() {
            let sums = _mm256_sad_epu8(*n, zero);
            let mut lanes = [0u64; 4];
            // SAFETY: `lanes` is 32 writable bytes.
            unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), sums) };
            small[k] += lanes.iter().sum::<u64>() as u32;
            *n = zero;
        }
    };
    let mut pending = 0;
    let mut done = 0;
    for (a, b) in c.chunks_exact(32).zip(p.chunks_exact(32)) {
        // SAFETY: `a` and `b` are 32 readable bytes each.
        let (va, vb) = unsafe {
            (
                _mm256_loadu_si256(a.as_ptr().cast()),
                _mm256_loadu_si256(b.as_ptr().cast()),
            )
        };
        let d = _mm256_or_si256(_mm256_subs_epu8(va, vb), _mm256_subs_epu8(vb, va));
        let all_small = _mm256_cmpeq_epi8(_mm256_min_epu8(d, top), d);
        if _mm256_movemask_epi8(all_small) == -1 {
            let mut level = zero;
            for n in counts.iter_mut() {
                // A match is -1: subtracting it counts one.
                *n = _mm256_sub_epi8(*n, _mm256_cmpeq_epi8(d, level));
                level = _mm256_add_epi8(level, _mm256_set1_epi8(1));
            }
            pending += 1;
            if pending == 255 {
                flush(&mut counts, small);
                pending = 0;
            }
        } else {
            for (&x, &y) in a.iter().zip(b) {
                hist[usize::from(x.abs_diff(y))] += 1;
            }
        }
        done += 32;
    }
    flush(&mut counts, small);
    done
}

/// The median of a histogram of non-negative integers, interpolated inside its bin (bin
/// `v` taken to cover `[v - 0.5, v + 0.5)`, bin 0 `[0, 0.5)`), so small noise levels are not
/// rounded to 0 or 1.
pub fn histogram_median(hist: &[u32]) -> f32 {
    let total: u64 = hist.iter().map(|&c| u64::from(c)).sum();
    if total == 0 {
        return 0.0;
    }
    let half = total as f64 / 2.0;
    let mut below = 0.0f64;
    for (v, &c) in hist.iter().enumerate() {
        let c = f64::from(c);
        if below + c >= half && c > 0.0 {
            let (lo, width) = if v == 0 {
                (0.0, 0.5)
            } else {
                (v as f64 - 0.5, 1.0)
            };
            return (lo + width * (half - below) / c) as f32;
        }
        below += c;
    }
    (hist.len() - 1) as f32
}

/// Robust sigma of the difference image from the median of its absolute value: for
/// zero-mean Gaussian noise, median |x| = 0.6745 sigma.
pub fn sigma_from_histogram(hist: &[u32; 256]) -> f32 {
    1.4826 * histogram_median(hist)
}

/// Share of the histogram's pixels at or above `t`.
pub fn share_at_or_above(hist: &[u32; 256], t: f32) -> f32 {
    let total: u64 = hist.iter().map(|&c| u64::from(c)).sum();
    if total == 0 {
        return 0.0;
    }
    let first = (t.ceil().max(0.0) as usize).min(256);
    let above: u64 = hist[first..].iter().map(|&c| u64::from(c)).sum();
    above as f32 / total as f32
}

/// The smallest integer difference that counts as motion for threshold `t` (Δ >= T).
pub fn threshold_level(t: f32) -> u8 {
    t.ceil().clamp(1.0, 255.0) as u8
}

/// Two-frame differencing (the paper): `motion = |cur - prev| >= level`.
pub fn two_frame(cur: &[u8], prev: &[u8], level: u8, motion: &mut [u8]) {
    for ((m, &a), &b) in motion.iter_mut().zip(cur).zip(prev) {
        *m = u8::from(a.abs_diff(b) >= level);
    }
}

/// Fixed-point scale of the background (8.8).
pub const BG_ONE: i32 = 256;

/// The background at full precision: grey level * 256.
pub fn init_background(frame: &[u8], bg: &mut [u16]) {
    for (b, &c) in bg.iter_mut().zip(frame) {
        *b = u16::from(c) << 8;
    }
}

/// Median of `I - B` (grey levels, -255 to 255) over every `row_step`-th row: the global
/// brightness offset of the frame against the background.
pub fn background_offset(
    cur: &[u8],
    bg: &[u16],
    width: usize,
    row_step: usize,
    hist: &mut [u32; 512],
) -> f32 {
    // Four partial histograms, so neighbouring pixels of the same difference (most of a
    // frame) do not wait on each other's increment; counts are integers, so the sum is
    // the reference's histogram exactly.
    let mut part = [[0u32; 512]; 4];
    for (c, b) in cur
        .chunks_exact(width)
        .zip(bg.chunks_exact(width))
        .step_by(row_step.max(1))
    {
        let (c4, b4) = (c.chunks_exact(4), b.chunks_exact(4));
        for (&a, &bb) in c4.remainder().iter().zip(b4.remainder()) {
            part[0][offset_bin(a, bb)] += 1;
        }
        for (a, bb) in c4.zip(b4) {
            for k in 0..4 {
                part[k][offset_bin(a[k], bb[k])] += 1;
            }
        }
    }
    for (v, h) in hist.iter_mut().enumerate() {
        *h = part[0][v] + part[1][v] + part[2][v] + part[3][v];
    }
    histogram_signed_median(hist)
}

/// The bin of `I - B` (rounded to grey levels) in [`background_offset`]'s histogram.
#[inline(always)]
fn offset_bin(a: u8, bb: u16) -> usize {
    (i32::from(a) - ((i32::from(bb) + 128) >> 8) + 256) as usize
}

/// [`background_offset`] with one histogram, pixel by pixel: the reference.
pub fn background_offset_reference(
    cur: &[u8],
    bg: &[u16],
    width: usize,
    row_step: usize,
    hist: &mut [u32; 512],
) -> f32 {
    hist.fill(0);
    for (c, b) in cur
        .chunks_exact(width)
        .zip(bg.chunks_exact(width))
        .step_by(row_step.max(1))
    {
        for (&a, &bb) in c.iter().zip(b) {
            let d = i32::from(a) - ((i32::from(bb) + 128) >> 8);
            hist[(d + 256) as usize] += 1;
        }
    }
    histogram_signed_median(hist)
}

fn histogram_signed_median(hist: &[u32; 512]) -> f32 {
    let total: u64 = hist.iter().map(|&c| u64::from(c)).sum();
    let half = total / 2;
    let mut below = 0u64;
    for (v, &c) in hist.iter().enumerate() {
        below += u64::from(c);
        if below > half {
            return v as f32 - 256.0;
        }
    }
    0.0
}

/// Parameters of one background step, in fixed point.
#[derive(Debug, Clone, Copy)]
pub struct BackgroundStep {
    /// Three-frame differencing level (Δ >= level in both differences = moving).
    pub level: u8,
    /// Background difference threshold * 256.
    pub fg_level: i32,
    /// Global offset * 256, subtracted from I - B.
    pub offset: i32,
    /// Learning rate * 4096.
    pub rate: i32,
}

/// One frame of vigil's detector (Collins et al. 2000), first half: a pixel is *moving*
/// when it differs from both of the two previous frames (three-frame differencing: only
/// the object's current position, not where it has just been); the motion image is the
/// background difference `|I - B - offset| >= T_b`, which recovers the whole object.
///
/// The scalar reference of [`three_frame_foreground`].
pub fn three_frame_foreground_reference(
    cur: &[u8],
    prev1: &[u8],
    prev2: &[u8],
    bg: &[u16],
    motion: &mut [u8],
    moving: &mut [u8],
    step: BackgroundStep,
) {
    let n = cur.len();
    let (prev1, prev2, bg, motion, moving) = (
        &prev1[..n],
        &prev2[..n],
        &bg[..n],
        &mut motion[..n],
        &mut moving[..n],
    );
    for i in 0..n {
        let c = cur[i];
        moving[i] = u8::from(c.abs_diff(prev1[i]) >= step.level)
            & u8::from(c.abs_diff(prev2[i]) >= step.level);
        let d = (i32::from(c) << 8) - i32::from(bg[i]);
        motion[i] = u8::from((d - step.offset).abs() >= step.fg_level);
    }
}

/// What the background may learn at a pixel, from the `protect` image.
pub const LEARN: u8 = 0;
/// A foreground region with motion in it, or a tracked target's box: not learnt.
pub const PROTECT: u8 = 1;
/// A foreground region with no motion in it and no track on it: a ghost (where a target
/// stood when the background was learnt), learnt at once.
pub const GHOST: u8 = 2;

/// Second half: the background learns `B += rate (I - B)` at pixels that are not moving
/// and not `PROTECT`ed; `GHOST` pixels learn at `ghost_rate`. Rates are * 4096.
///
/// The scalar reference of [`learn_background`].
pub fn learn_background_reference(
    cur: &[u8],
    moving: &[u8],
    protect: &[u8],
    bg: &mut [u16],
    rate: i32,
    ghost_rate: i32,
) {
    let n = cur.len();
    let (moving, protect, bg) = (&moving[..n], &protect[..n], &mut bg[..n]);
    for i in 0..n {
        let b = i32::from(bg[i]);
        let d = (i32::from(cur[i]) << 8) - b;
        let p = protect[i];
        let r = if p == GHOST { ghost_rate } else { rate };
        let learn = i32::from((moving[i] == 0) & (p != PROTECT));
        bg[i] = (b + ((d * r) >> 12) * learn) as u16;
    }
}

simd::avx2_or_reference! {
    /// One frame of vigil's detector, first half (see
    /// [`three_frame_foreground_reference`]), vectorised: row by row over zipped slices (no
    /// bounds checks), AVX2 when the CPU has it. Bit for bit the reference (proptest).
    pub fn three_frame_foreground = three_frame_foreground_kernel(
        cur: &[u8],
        prev1: &[u8],
        prev2: &[u8],
        bg: &[u16],
        motion: &mut [u8],
        moving: &mut [u8],
        step: BackgroundStep,
    )
}

#[inline(always)]
fn three_frame_foreground_kernel(
    cur: &[u8],
    prev1: &[u8],
    prev2: &[u8],
    bg: &[u16],
    motion: &mut [u8],
    moving: &mut [u8],
    step: BackgroundStep,
) {
    let (level, offset, fg) = (step.level, step.offset, step.fg_level);
    let frames = cur.iter().zip(prev1).zip(prev2);
    let outputs = motion.iter_mut().zip(moving.iter_mut()).zip(bg);
    for (((&c, &p1), &p2), ((m, mv), &b)) in frames.zip(outputs) {
        *mv = u8::from(c.abs_diff(p1) >= level) & u8::from(c.abs_diff(p2) >= level);
        let d = (i32::from(c) << 8) - i32::from(b);
        *m = u8::from((d - offset).abs() >= fg);
    }
}

simd::avx2_or_reference! {
    /// Second half (see [`learn_background_reference`]), vectorised: zipped slices, the
    /// learn/no-learn choice a mask rather than a multiply, AVX2 when the CPU has it. Bit
    /// for bit the reference (proptest).
    pub fn learn_background = learn_background_kernel(
        cur: &[u8],
        moving: &[u8],
        protect: &[u8],
        bg: &mut [u16],
        rate: i32,
        ghost_rate: i32,
    )
}

#[inline(always)]
fn learn_background_kernel(
    cur: &[u8],
    moving: &[u8],
    protect: &[u8],
    bg: &mut [u16],
    rate: i32,
    ghost_rate: i32,
) {
    let masks = moving.iter().zip(protect);
    for ((b, &c), (&mv, &p)) in bg.iter_mut().zip(cur).zip(masks) {
        let old = i32::from(*b);
        let d = (i32::from(c) << 8) - old;
        let r = if p == GHOST { ghost_rate } else { rate };
        let learn = (mv == 0) & (p != PROTECT);
        let keep = -i32::from(learn);
        *b = (old + (((d * r) >> 12) & keep)) as u16;
    }
}

/// Counts in `still`, per pixel, the frames running it has been foreground (`motion`)
/// without moving (`moving`), and marks the `PROTECT`ed pixels still for at least
/// `frames` as `GHOST` (rule 30 of docs/core.md; `frames` 0 marks none). A region with
/// motion in it is protected whole, so a ghost joined to it was never learnt; a pixel
/// foreground and still that long is background the model missed, or a target standing
/// (which its track's box protects, painted after this).
///
/// The scalar reference of [`mark_stale`].
pub fn mark_stale_reference(
    motion: &[u8],
    moving: &[u8],
    still: &mut [u8],
    protect: &mut [u8],
    frames: u8,
) {
    let n = motion.len();
    let (moving, still, protect) = (&moving[..n], &mut still[..n], &mut protect[..n]);
    let pixels = motion.iter().zip(moving).zip(still.iter_mut().zip(protect));
    for ((&m, &mv), (s, p)) in pixels {
        *s = if m != 0 && mv == 0 {
            s.saturating_add(1)
        } else {
            0
        };
        if frames > 0 && *s >= frames && *p == PROTECT {
            *p = GHOST;
        }
    }
}

simd::avx2_or_reference! {
    /// Rule 30's count and marks (see [`mark_stale_reference`]), vectorised: zipped slices,
    /// every choice a mask (GHOST is PROTECT + 1), AVX2 when the CPU has it. Bit for bit
    /// the reference (proptest).
    pub fn mark_stale = mark_stale_kernel(
        motion: &[u8],
        moving: &[u8],
        still: &mut [u8],
        protect: &mut [u8],
        frames: u8,
    )
}

#[inline(always)]
fn mark_stale_kernel(
    motion: &[u8],
    moving: &[u8],
    still: &mut [u8],
    protect: &mut [u8],
    frames: u8,
) {
    const _: () = assert!(GHOST == PROTECT + 1);
    // frames 0 marks nothing: no count reaches 256.
    let (at, none) = (frames.max(1), u8::from(frames == 0));
    let pixels = motion.iter().zip(moving).zip(still.iter_mut().zip(protect));
    for ((&m, &mv), (s, p)) in pixels {
        let keep = u8::from(m != 0) & u8::from(mv == 0);
        *s = s.saturating_add(1) * keep;
        let mark = u8::from(*s >= at) & u8::from(*p == PROTECT) & (none ^ 1);
        *p += mark;
    }
}

/// The background learns the whole frame at once (after a global change such as a light
/// switch the old background is useless).
pub fn reset_background(frame: &[u8], bg: &mut [u16]) {
    init_background(frame, bg);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_frame_marks_changed_pixels() {
        let prev = [10u8, 10, 10, 10];
        let cur = [10u8, 20, 5, 200];
        let mut m = [9u8; 4];
        two_frame(&cur, &prev, 6, &mut m);
        assert_eq!(m, [0, 1, 0, 1]);
        two_frame(&cur, &prev, 5, &mut m);
        assert_eq!(m, [0, 1, 1, 1]);
    }

    #[test]
    fn median_and_sigma() {
        let mut h = [0u32; 256];
        h[0] = 10;
        h[1] = 10;
        h[2] = 10;
        // Half is 15, reached halfway through bin 1.
        assert!((histogram_median(&h) - 1.0).abs() < 1e-6);
        assert!((sigma_from_histogram(&h) - 1.4826).abs() < 1e-4);
        assert_eq!(histogram_median(&[0u32; 256]), 0.0);
        assert!((share_at_or_above(&h, 1.5) - 1.0 / 3.0).abs() < 1e-6);
        assert!((share_at_or_above(&h, 1.0) - 2.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn sigma_of_gaussian_noise_is_recovered() {
        // Deterministic pseudo-Gaussian noise (sum of uniforms) with sigma 4 per frame: the
        // difference of two frames has sigma 4 * sqrt(2).
        let mut state = 12345u64;
        let mut noise = || {
            let mut s = 0.0;
            for _ in 0..12 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                s += (state >> 11) as f64 / (1u64 << 53) as f64;
            }
            (s - 6.0) * 4.0
        };
        let n = 100 * 100;
        let a: Vec<u8> = (0..n).map(|_| (128.0 + noise()).round() as u8).collect();
        let b: Vec<u8> = (0..n).map(|_| (128.0 + noise()).round() as u8).collect();
        let mut h = [0u32; 256];
        diff_histogram(&a, &b, 100, 1, &mut h);
        let sigma = sigma_from_histogram(&h);
        let expected = 4.0 * 2f32.sqrt();
        assert!(
            (sigma - expected).abs() < 0.3,
            "sigma {sigma}, expected {expected}"
        );
    }

    #[test]
    fn foreground_still_for_long_is_marked_a_ghost() {
        // Pixel 0 foreground and still, 1 foreground and moving, 2 background, 3 still
        // but already a ghost, 4 still and not protected (learnt anyway).
        let motion = [1u8, 1, 0, 1, 1];
        let moving = [0u8, 1, 0, 0, 0];
        let mut still = [0u8; 5];
        let mut protect = [PROTECT, PROTECT, PROTECT, GHOST, LEARN];
        for frame in 1..=3u8 {
            let mut p = protect;
            mark_stale(&motion, &moving, &mut still, &mut p, 3);
            assert_eq!(still, [frame, 0, 0, frame, frame]);
            let marked = if frame == 3 { GHOST } else { PROTECT };
            assert_eq!(p, [marked, PROTECT, PROTECT, GHOST, LEARN], "frame {frame}");
        }
        // A pixel that moves starts its count again.
        mark_stale(
            &[1, 1, 0, 1, 1],
            &[1, 0, 0, 0, 0],
            &mut still,
            &mut protect,
            3,
        );
        assert_eq!(still, [0, 1, 0, 4, 4]);
        assert_eq!(protect[0], PROTECT);
        // 0 frames turns the marking off, not the count.
        let mut p = [PROTECT; 5];
        mark_stale(&motion, &moving, &mut still, &mut p, 0);
        assert_eq!(p, [PROTECT; 5]);
        assert_eq!(still, [1, 0, 0, 5, 5]);
        // The count saturates.
        let mut s = [254u8];
        for _ in 0..3 {
            mark_stale(&[1], &[0], &mut s, &mut [PROTECT], 255);
        }
        assert_eq!(s, [255]);
    }

    #[test]
    fn background_keeps_moving_and_protected_pixels() {
        // Pixel 0 static, 1 moving (differs from both previous frames), 2 static and
        // protected (a tracked target's box), 3 static but far from the background, 4
        // protected and foreground, 5 a ghost.
        let cur = [100u8, 200, 100, 180, 180, 180];
        let p1 = [100u8, 100, 100, 180, 180, 180];
        let p2 = [100u8, 50, 100, 180, 180, 180];
        let protect = [LEARN, LEARN, PROTECT, LEARN, PROTECT, GHOST];
        let mut bg = [90u16 << 8, 100 << 8, 90 << 8, 100 << 8, 100 << 8, 100 << 8];
        let (mut m, mut mv) = ([0u8; 6], [0u8; 6]);
        let step = BackgroundStep {
            level: 10,
            fg_level: 20 << 8,
            offset: 0,
            rate: 2048,
        };
        three_frame_foreground(&cur, &p1, &p2, &bg, &mut m, &mut mv, step);
        assert_eq!(m, [0, 1, 0, 1, 1, 1]);
        assert_eq!(mv, [0, 1, 0, 0, 0, 0]);
        learn_background(&cur, &mv, &protect, &mut bg, 2048, 4096);
        assert_eq!(bg[0], 95 << 8, "learns half way");
        assert_eq!(bg[1], 100 << 8, "moving pixel not learnt");
        assert_eq!(bg[2], 90 << 8, "tracked pixel not learnt");
        assert_eq!(bg[3], 140 << 8);
        assert_eq!(bg[4], 100 << 8, "protected pixel not learnt");
        assert_eq!(bg[5], 180 << 8, "ghost learnt at once");
    }

    proptest::proptest! {
        #[test]
        fn diff_histogram_counts_every_sampled_pixel(w in 1usize..200, h in 1usize..12, step in 1usize..4, a in proptest::collection::vec(0u8..=255, 2400), noise in proptest::collection::vec(-9i16..=9, 2400), big in 0usize..2400) {
            // Mostly small differences (sensor noise), with one large one somewhere.
            let mut b: Vec<u8> = a.iter().zip(&noise).map(|(&v, &d)| (i16::from(v) + d).clamp(0, 255) as u8).collect();
            b[big] = a[big].wrapping_add(128);
            let (a, b) = (&a[..w * h], &b[..w * h]);
            let mut want = [0u32; 256];
            for y in (0..h).step_by(step) {
                for x in 0..w {
                    want[usize::from(a[y * w + x].abs_diff(b[y * w + x]))] += 1;
                }
            }
            for level in simd::all() {
                let mut got = [0u32; 256];
                diff_histogram_with(a, b, w, step, &mut got, level);
                proptest::prop_assert_eq!(got, want, "{:?}", level);
            }
        }
    }

    proptest::proptest! {
        /// The vectorised foreground and learning passes are their references, bit for
        /// bit, at every offset, threshold and rate (lengths not a multiple of any vector).
        #[test]
        fn vectorised_passes_match_reference(
            n in 1usize..300,
            px in proptest::collection::vec(0u8..=255, 900),
            bg in proptest::collection::vec(0u16..=u16::MAX, 300),
            flags in proptest::collection::vec(0u8..3, 900),
            level in 1u8..=255,
            fg_level in 0i32..70000,
            offset in -70000i32..70000,
            rate in 1i32..=4096,
            ghost_rate in 1i32..=4096,
        ) {
            let (cur, p1, p2) = (&px[..n], &px[300..300 + n], &px[600..600 + n]);
            let step = BackgroundStep { level, fg_level, offset, rate };
            let (mut m1, mut mv1, mut m2, mut mv2) = (vec![9; n], vec![9; n], vec![9; n], vec![9; n]);
            three_frame_foreground(cur, p1, p2, &bg[..n], &mut m1, &mut mv1, step);
            three_frame_foreground_reference(cur, p1, p2, &bg[..n], &mut m2, &mut mv2, step);
            proptest::prop_assert_eq!(&m1, &m2);
            proptest::prop_assert_eq!(&mv1, &mv2);
            let moving: Vec<u8> = flags[..n].iter().map(|&f| u8::from(f == 1)).collect();
            let protect = &flags[600..600 + n];
            let (mut b1, mut b2) = (bg[..n].to_vec(), bg[..n].to_vec());
            learn_background(cur, &moving, protect, &mut b1, rate, ghost_rate);
            learn_background_reference(cur, &moving, protect, &mut b2, rate, ghost_rate);
            proptest::prop_assert_eq!(b1, b2);
        }

        /// The vectorised stale marking is its reference, bit for bit, at every length
        /// (counts near saturation included).
        #[test]
        fn vectorised_stale_marks_match_reference(
            n in 1usize..300,
            flags in proptest::collection::vec(0u8..3, 900),
            counts in proptest::collection::vec(
                proptest::prop_oneof![0u8..=255, 250u8..=255],
                300,
            ),
            frames in 0u8..=255,
        ) {
            let motion: Vec<u8> = flags[..n].iter().map(|&f| u8::from(f != 0)).collect();
            let moving: Vec<u8> = flags[300..300 + n].iter().map(|&f| u8::from(f == 1)).collect();
            let protect = &flags[600..600 + n];
            let (mut s1, mut s2) = (counts[..n].to_vec(), counts[..n].to_vec());
            let (mut p1, mut p2) = (protect.to_vec(), protect.to_vec());
            mark_stale(&motion, &moving, &mut s1, &mut p1, frames);
            mark_stale_reference(&motion, &moving, &mut s2, &mut p2, frames);
            proptest::prop_assert_eq!(s1, s2);
            proptest::prop_assert_eq!(p1, p2);
        }
    }

    #[test]
    fn offset_is_the_median_difference() {
        let cur = [110u8, 112, 109, 250, 111];
        let bg: Vec<u16> = [100u16; 5].iter().map(|v| v << 8).collect();
        let mut h = [0u32; 512];
        assert_eq!(background_offset(&cur, &bg, 5, 1, &mut h), 11.0);
    }

    proptest::proptest! {
        /// The four-histogram offset is the reference's, histogram and median, at any
        /// width (not a multiple of 4 too) and row step.
        #[test]
        fn offset_matches_reference(
            w in 1usize..60,
            h in 1usize..20,
            step in 1usize..10,
            px in proptest::collection::vec(0u8..=255, 1200),
            bg in proptest::collection::vec(0u16..=u16::MAX, 1200),
        ) {
            let n = w * h;
            let (mut h1, mut h2) = ([7u32; 512], [3u32; 512]);
            let fast = background_offset(&px[..n], &bg[..n], w, step, &mut h1);
            let reference = background_offset_reference(&px[..n], &bg[..n], w, step, &mut h2);
            proptest::prop_assert_eq!(fast.to_bits(), reference.to_bits());
            proptest::prop_assert_eq!(h1, h2);
        }
    }
}

/// 3x3 box smoothing (vigil mode): averages sensor noise down by a factor of 3 before
/// differencing, so a low-contrast target clears a threshold the noise does not. The
/// border rows are copied and the border columns averaged along the column only.
/// `rows` is scratch.
pub fn box_smooth(src: &[u8], dst: &mut [u8], width: usize, rows: &mut Vec<u16>) {
    // Every element of `rows` is written before it is read: it is only sized here.
    if rows.len() != 3 * width {
        rows.clear();
        rows.resize(3 * width, 0);
    }
    box_smooth_rows(src, dst, width, rows);
}

simd::avx2_or_reference! {
    /// [`box_smooth`] with `rows` at least `3 * width` long: AVX2 when the CPU has it
    /// (16-bit lanes), the same source otherwise. Bit for bit [`box_smooth_reference`]
    /// (proptest): the same sums, kept for three rows at a time instead of the whole image.
    pub fn box_smooth_rows = box_smooth_kernel(src: &[u8], dst: &mut [u8], width: usize, rows: &mut [u16])
}

/// Horizontal 3-sums of one row (the border pixels count three times).
#[inline(always)]
fn row_sums(s: &[u8], r: &mut [u16]) {
    let width = s.len();
    r[0] = 3 * u16::from(s[0]);
    r[width - 1] = 3 * u16::from(s[width - 1]);
    for ((o, a), (b, c)) in r[1..width - 1]
        .iter_mut()
        .zip(&s[..width - 2])
        .zip(s[1..width - 1].iter().zip(&s[2..]))
    {
        *o = u16::from(*a) + u16::from(*b) + u16::from(*c);
    }
}

/// One smoothed row from the 3-sums of the rows above, at and below it.
#[inline(always)]
fn smooth_row(up: &[u16], mid: &[u16], down: &[u16], out: &mut [u8]) {
    for (o, ((&a, &b), &c)) in out.iter_mut().zip(up.iter().zip(mid).zip(down)) {
        // (sum + 4) / 9 in fixed point: 7282 / 65536 = 1 / 9.0. The sum (at most
        // 9 * 255 + 4) fits 16 bits, so this is a 16-bit high multiply (SSE2 pmulhuw).
        let sum = a + b + c + 4;
        *o = ((u32::from(sum) * 7282) >> 16) as u8;
    }
}

/// [`box_smooth`] in two passes, the horizontal 3-sums of the whole image into `rows`
/// (`src.len()` long) and then the vertical ones: the reference.
pub fn box_smooth_reference(src: &[u8], dst: &mut [u8], width: usize, rows: &mut [u16]) {
    let height = src.len() / width;
    if width < 3 || height < 3 {
        dst.copy_from_slice(src);
        return;
    }
    for (s, r) in src.chunks_exact(width).zip(rows.chunks_exact_mut(width)) {
        row_sums(s, r);
    }
    dst[..width].copy_from_slice(&src[..width]);
    dst[(height - 1) * width..].copy_from_slice(&src[(height - 1) * width..]);
    for y in 1..height - 1 {
        let (up, mid, down) = (
            &rows[(y - 1) * width..][..width],
            &rows[y * width..][..width],
            &rows[(y + 1) * width..][..width],
        );
        smooth_row(up, mid, down, &mut dst[y * width..][..width]);
    }
}

/// The row sums go to a ring of three rows (row `y` in slot `y % 3`), made one row ahead
/// of the output: the image is read once and written once, and the sums stay in the
/// first-level cache instead of making a 16-bit copy of the image.
#[inline(always)]
fn box_smooth_kernel(src: &[u8], dst: &mut [u8], width: usize, rows: &mut [u16]) {
    let height = src.len() / width;
    if width < 3 || height < 3 {
        dst.copy_from_slice(src);
        return;
    }
    let ring = &mut rows[..3 * width];
    let slot = |y: usize| (y % 3) * width;
    for y in 0..2 {
        row_sums(&src[y * width..][..width], &mut ring[slot(y)..][..width]);
    }
    dst[..width].copy_from_slice(&src[..width]);
    dst[(height - 1) * width..].copy_from_slice(&src[(height - 1) * width..]);
    for y in 1..height - 1 {
        let next = y + 1;
        row_sums(
            &src[next * width..][..width],
            &mut ring[slot(next)..][..width],
        );
        let (up, mid, down) = (
            &ring[slot(y - 1)..][..width],
            &ring[slot(y)..][..width],
            &ring[slot(y + 1)..][..width],
        );
        smooth_row(up, mid, down, &mut dst[y * width..][..width]);
    }
}

#[cfg(test)]
mod smooth_tests {
    use super::*;

    #[test]
    fn box_smooth_averages_the_interior() {
        let mut src = vec![9u8; 25];
        src[12] = 90;
        let mut dst = vec![0u8; 25];
        let mut rows = Vec::new();
        box_smooth(&src, &mut dst, 5, &mut rows);
        // (8 * 9 + 90) / 9 = 18 at the centre and its neighbours.
        assert_eq!(dst[12], 18);
        assert_eq!(dst[6], 18);
        assert_eq!(dst[0], 9);
    }

    proptest::proptest! {
        #[test]
        fn matches_naive_mean(w in 1usize..40, h in 1usize..12, px in proptest::collection::vec(0u8..=255, 480)) {
            let src = &px[..w * h];
            let mut dst = vec![0u8; w * h];
            let mut rows = Vec::new();
            box_smooth(src, &mut dst, w, &mut rows);
            let mut plain = vec![0u8; w * h];
            box_smooth_reference(src, &mut plain, w, &mut vec![0u16; w * h]);
            proptest::prop_assert_eq!(&plain, &dst);
            for y in 1..h - 1 {
                for x in 1..w - 1 {
                    let mut s = 0u32;
                    for dy in 0..3 { for dx in 0..3 { s += u32::from(src[(y + dy - 1) * w + x + dx - 1]); } }
                    proptest::prop_assert_eq!(u32::from(dst[y * w + x]), (s + 4) / 9);
                }
            }
        }
    }
}
