//! Morphological clean-up of the motion image (§2): 3x3 erosion and dilation, done as a
//! horizontal then a vertical 3-tap pass (the 3x3 square is separable). Images hold 0 or 1;
//! pixels outside the image take the value of the nearest edge pixel.
//!
//! [`clean_up`] packs the image 64 pixels to a word and works on the words (a 3-tap pass
//! is two shifts and two ands or ors); the byte-wise [`erode`] and [`dilate`] are the
//! reference it is tested against ([`clean_up_reference`]).

use super::simd;

fn horizontal<const MAX: bool>(src: &[u8], dst: &mut [u8], width: usize) {
    for (s, d) in src.chunks_exact(width).zip(dst.chunks_exact_mut(width)) {
        if width == 1 {
            d[0] = s[0];
            continue;
        }
        let op = |a: u8, b: u8| if MAX { a.max(b) } else { a.min(b) };
        d[0] = op(s[0], s[1]);
        d[width - 1] = op(s[width - 2], s[width - 1]);
        for ((o, w), (c, e)) in d[1..width - 1]
            .iter_mut()
            .zip(&s[..width - 2])
            .zip(s[1..width - 1].iter().zip(&s[2..]))
        {
            *o = op(op(*w, *c), *e);
        }
    }
}

fn vertical<const MAX: bool>(src: &[u8], dst: &mut [u8], width: usize) {
    let height = src.len() / width;
    let op = |a: u8, b: u8| if MAX { a.max(b) } else { a.min(b) };
    for y in 0..height {
        let up = &src[y.saturating_sub(1) * width..][..width];
        let mid = &src[y * width..][..width];
        let down = &src[(y + 1).min(height - 1) * width..][..width];
        let out = &mut dst[y * width..][..width];
        for (o, ((&a, &b), &c)) in out.iter_mut().zip(up.iter().zip(mid).zip(down)) {
            *o = op(op(a, b), c);
        }
    }
}

/// 3x3 erosion of `img` in place (`scratch` is the same size).
pub fn erode(img: &mut [u8], scratch: &mut [u8], width: usize) {
    horizontal::<false>(img, scratch, width);
    vertical::<false>(scratch, img, width);
}

/// 3x3 dilation of `img` in place.
pub fn dilate(img: &mut [u8], scratch: &mut [u8], width: usize) {
    horizontal::<true>(img, scratch, width);
    vertical::<true>(scratch, img, width);
}

/// An opening of size `open` (`open` erosions, then as many dilations: the opening by a
/// (2 open + 1)-pixel square), then a closing of size `close` (`close` dilations, then as
/// many erosions), byte by byte: the reference of [`clean_up`]. This is what OpenCV's
/// `morphologyEx` does with `iterations`; repeating a 3x3 closing instead would change
/// nothing after the first, since a closing is idempotent.
pub fn clean_up_reference(img: &mut [u8], scratch: &mut [u8], width: usize, open: u32, close: u32) {
    for dilation in passes(open, close) {
        if dilation {
            dilate(img, scratch, width);
        } else {
            erode(img, scratch, width);
        }
    }
}

/// The 3x3 passes of an opening of size `open` then a closing of size `close`, in order:
/// `true` a dilation, `false` an erosion.
fn passes(open: u32, close: u32) -> impl Iterator<Item = bool> {
    let run = |n: u32, dilation: bool| std::iter::repeat_n(dilation, n as usize);
    run(open, false)
        .chain(run(open, true))
        .chain(run(close, true))
        .chain(run(close, false))
}

/// An opening of size `open`, then a closing of size `close`, on the image packed 64
/// pixels to a word (kept in `scratch`, which must hold two packed copies; narrower images
/// than that take the reference). The result is [`clean_up_reference`]'s. Returns the
/// pixels set after it, counted on the packed words when it packed them (a 64th of the
/// bytes [`count_set`] would read).
pub fn clean_up(img: &mut [u8], scratch: &mut [u8], width: usize, open: u32, close: u32) -> u32 {
    if open + close == 0 || width == 0 {
        return count_set(img);
    }
    let height = img.len() / width;
    let bytes = height * width.div_ceil(64) * 8;
    if scratch.len() < 2 * bytes {
        clean_up_reference(img, scratch, width, open, close);
        return count_set(img);
    }
    let (packed, rest) = scratch.split_at_mut(bytes);
    let spare = &mut rest[..bytes];
    pack(img, width, packed);
    for dilation in passes(open, close) {
        if dilation {
            packed_pass::<true>(packed, spare, width);
        } else {
            packed_pass::<false>(packed, spare, width);
        }
    }
    unpack(packed, width, img);
    // The bits past each row's end are clear, so every set bit is a pixel.
    (0..bytes / 8).map(|i| word(packed, i).count_ones()).sum()
}

simd::avx2_or_reference! {
    /// The sum of an image's bytes (the pixels set in a 0/1 image): 16-bit partial sums
    /// of 256 bytes (at most 65280, so they cannot overflow), which vectorise, then 32-bit.
    pub fn count_set = count_set_kernel(img: &[u8]) -> u32
}

#[inline(always)]
fn count_set_kernel(img: &[u8]) -> u32 {
    img.chunks(256)
        .map(|c| u32::from(c.iter().fold(0u16, |a, &m| a + u16::from(m))))
        .sum()
}

/// Word `i` of a packed image stored as bytes (little-endian, bit `b` = pixel `64 i + b`).
fn word(buf: &[u8], i: usize) -> u64 {
    u64::from_le_bytes(buf[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]))
}

fn set_word(buf: &mut [u8], i: usize, v: u64) {
    buf[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
}

/// Gathers bit 0 of each of 8 bytes (little-endian) into one byte: each byte's bit lands
/// in the top byte of the product, at its own place, with no carries between them.
const GATHER: u64 = 0x0102_0408_1020_4080;

/// Packs a 0/1 image, each row to whole words, the bits past the row's end clear.
fn pack(img: &[u8], width: usize, packed: &mut [u8]) {
    let words = width.div_ceil(64);
    for (row, out) in img
        .chunks_exact(width)
        .zip(packed.chunks_exact_mut(words * 8))
    {
        // Sixteen pixels at a time with SSE2 (every x86-64 has it), the rest 8 at a time.
        let done = pack_sixteens(row, out);
        let eights = row[8 * done..].chunks_exact(8);
        let tail = eights.remainder();
        let mut n = done;
        for (o, c) in out[done..].iter_mut().zip(eights) {
            let v = u64::from_le_bytes(c.try_into().unwrap_or([0; 8])) & 0x0101_0101_0101_0101;
            *o = (v.wrapping_mul(GATHER) >> 56) as u8;
            n += 1;
        }
        if n < out.len() {
            out[n] = tail
                .iter()
                .enumerate()
                .fold(0, |b, (i, &p)| b | (p & 1) << i);
            out[n + 1..].fill(0);
        }
    }
}

/// Each byte value's 8 bits spread to 8 bytes of 0 or 1 (little-endian).
const SPREAD: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut v = 0;
    while v < 256 {
        let mut b = 0;
        while b < 8 {
            t[v] |= ((v as u64 >> b) & 1) << (8 * b);
            b += 1;
        }
        v += 1;
    }
    t
};

fn unpack(packed: &[u8], width: usize, img: &mut [u8]) {
    let words = width.div_ceil(64);
    for (bits, row) in packed
        .chunks_exact(words * 8)
        .zip(img.chunks_exact_mut(width))
    {
        let done = unpack_sixteens(bits, row);
        let mut eights = row[8 * done..].chunks_exact_mut(8);
        for (c, &b) in eights.by_ref().zip(&bits[done..]) {
            c.copy_from_slice(&SPREAD[usize::from(b)].to_le_bytes());
        }
        let tail = eights.into_remainder();
        if !tail.is_empty() {
            let last = bits[width / 8];
            for (i, p) in tail.iter_mut().enumerate() {
                *p = (last >> i) & 1;
            }
        }
    }
}

/// Packs whole 16-pixel groups of `row` into `out` (two bytes each) with SSE2's byte
/// mask; returns the bytes written.
#[cfg(target_arch = "x86_64")]
fn pack_sixteens(row: &[u8], out: &mut [u8]) -> usize {
    use std::arch::x86_64::{_mm_loadu_si128, _mm_movemask_epi8, _mm_slli_epi16};
    let mut n = 0;
    for (c, o) in row.chunks_exact(16).zip(out.chunks_exact_mut(2)) {
        // SAFETY: `c` is 16 readable bytes; SSE2 is part of every x86-64.
        let bits = unsafe {
            let v = _mm_loadu_si128(c.as_ptr().cast());
            // Bit 0 of each byte to its bit 7, which the mask collects.
            _mm_movemask_epi8(_mm_slli_epi16::<7>(v)) as u16
        };
        o.copy_from_slice(&bits.to_le_bytes());
        n += 2;
    }
    n
}

#[cfg(not(target_arch = "x86_64"))]
fn pack_sixteens(_row: &[u8], _out: &mut [u8]) -> usize {
    0
}

/// Unpacks whole 16-pixel groups into `row` with SSE2: each pixel's bit selected by a
/// per-byte mask; returns the packed bytes read.
#[cfg(target_arch = "x86_64")]
fn unpack_sixteens(bits: &[u8], row: &mut [u8]) -> usize {
    use std::arch::x86_64::{
        _mm_and_si128, _mm_cmpeq_epi8, _mm_set_epi8, _mm_set1_epi8, _mm_setr_epi8, _mm_storeu_si128,
    };
    let mut n = 0;
    for (c, b) in row.chunks_exact_mut(16).zip(bits.chunks_exact(2)) {
        let (lo, hi) = (b[0] as i8, b[1] as i8);
        // SAFETY: `c` is 16 writable bytes; SSE2 is part of every x86-64.
        unsafe {
            let select = _mm_setr_epi8(1, 2, 4, 8, 16, 32, 64, -128, 1, 2, 4, 8, 16, 32, 64, -128);
            let v = _mm_set_epi8(
                hi, hi, hi, hi, hi, hi, hi, hi, lo, lo, lo, lo, lo, lo, lo, lo,
            );
            let set = _mm_cmpeq_epi8(_mm_and_si128(v, select), select);
            _mm_storeu_si128(c.as_mut_ptr().cast(), _mm_and_si128(set, _mm_set1_epi8(1)));
        }
        n += 2;
    }
    n
}

#[cfg(not(target_arch = "x86_64"))]
fn unpack_sixteens(_bits: &[u8], _row: &mut [u8]) -> usize {
    0
}

/// One 3x3 dilation (`MAX`) or erosion of a packed image in place, through `spare`.
/// Outside the image a dilation sees 0 and an erosion 1: the same as the nearest edge
/// pixel, which is in the neighbourhood already.
fn packed_pass<const MAX: bool>(img: &mut [u8], spare: &mut [u8], width: usize) {
    let words = width.div_ceil(64);
    let op = |a: u64, b: u64| if MAX { a | b } else { a & b };
    let outside = if MAX { 0 } else { u64::MAX };
    let tail_bits = width - (words - 1) * 64;
    let valid = if tail_bits == 64 {
        u64::MAX
    } else {
        (1u64 << tail_bits) - 1
    };
    // Horizontal, img -> spare; the bits past the row's end read as outside.
    for (src, dst) in img
        .chunks_exact(words * 8)
        .zip(spare.chunks_exact_mut(words * 8))
    {
        let get = |i: usize| {
            if i >= words {
                outside
            } else if i == words - 1 {
                word(src, i) | (outside & !valid)
            } else {
                word(src, i)
            }
        };
        let mut prev = outside;
        let mut cur = get(0);
        for i in 0..words {
            let next = get(i + 1);
            let left = (cur << 1) | (prev >> 63);
            let right = (cur >> 1) | (next << 63);
            let mut v = op(op(cur, left), right);
            if i == words - 1 {
                v &= valid;
            }
            set_word(dst, i, v);
            (prev, cur) = (cur, next);
        }
    }
    // Vertical, spare -> img, rows clamped to the image.
    let height = img.len() / (words * 8);
    let row = |y: usize| &spare[y * words * 8..][..words * 8];
    for y in 0..height {
        let (up, mid, down) = (
            row(y.saturating_sub(1)),
            row(y),
            row((y + 1).min(height - 1)),
        );
        let out = &mut img[y * words * 8..][..words * 8];
        for (o, ((a, b), c)) in out.chunks_exact_mut(8).zip(
            up.chunks_exact(8)
                .zip(mid.chunks_exact(8))
                .zip(down.chunks_exact(8)),
        ) {
            let v = |x: &[u8]| u64::from_le_bytes(x.try_into().unwrap_or([0; 8]));
            o.copy_from_slice(&op(op(v(a), v(b)), v(c)).to_le_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: the min or max over the 3x3 neighbourhood, clamped to the image.
    fn naive(img: &[u8], w: usize, max: bool) -> Vec<u8> {
        let h = img.len() / w;
        let mut out = vec![0; img.len()];
        for y in 0..h {
            for x in 0..w {
                let mut v = if max { 0 } else { 1 };
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
                        let xx = (x as i64 + dx).clamp(0, w as i64 - 1) as usize;
                        let p = img[yy * w + xx];
                        v = if max { v.max(p) } else { v.min(p) };
                    }
                }
                out[y * w + x] = v;
            }
        }
        out
    }

    #[test]
    fn erode_and_dilate_small_literal() {
        #[rustfmt::skip]
        let img = vec![
            0, 0, 0, 0, 0,
            0, 1, 1, 1, 0,
            0, 1, 1, 1, 0,
            0, 1, 1, 1, 0,
            0, 0, 0, 0, 1,
        ];
        let mut e = img.clone();
        let mut s = vec![0; 25];
        erode(&mut e, &mut s, 5);
        let mut expected = vec![0; 25];
        expected[12] = 1;
        assert_eq!(e, expected);
        let mut d = img.clone();
        dilate(&mut d, &mut s, 5);
        assert!(d.iter().all(|&v| v == 1));
    }

    /// A closing of size n bridges gaps of up to 2n pixels: two blocks 4 pixels apart stay
    /// apart after a size-1 closing, however often repeated (a closing is idempotent), and
    /// are joined by a size-2 one.
    #[test]
    fn closing_size_is_the_gap_it_bridges() {
        let (w, h) = (20, 9);
        let mut img = vec![0u8; w * h];
        for y in 3..6 {
            for x in (5..8).chain(12..15) {
                img[y * w + x] = 1;
            }
        }
        let closed = |n: u32, times: usize| {
            let mut out = img.clone();
            let mut s = vec![0; out.len()];
            for _ in 0..times {
                clean_up_reference(&mut out, &mut s, w, 0, n);
            }
            out
        };
        let gap = |m: &[u8]| (8..12).filter(|&x| m[4 * w + x] == 0).count();
        assert_eq!(gap(&closed(1, 1)), 4);
        assert_eq!(closed(1, 3), closed(1, 1));
        assert_eq!(gap(&closed(2, 1)), 0);
        // Away from the image border a closing adds nothing but the bridge.
        let added: usize = (0..w * h).filter(|&i| closed(2, 1)[i] > img[i]).count();
        assert_eq!(added, 3 * 4);
    }

    proptest::proptest! {
        /// The packed clean-up is the byte-wise one, across word boundaries and for
        /// images too narrow to pack, and counts the pixels it leaves set.
        #[test]
        fn packed_matches_reference(w in 1usize..200, h in 1usize..9, open in 0u32..3, close in 0u32..3, density in 0.1f64..0.9, seed in proptest::collection::vec(0.0f64..1.0, 1600)) {
            let img: Vec<u8> = seed[..w * h].iter().map(|&r| u8::from(r < density)).collect();
            let (mut fast, mut slow) = (img.clone(), img.clone());
            let mut s = vec![0; w * h];
            let set = clean_up(&mut fast, &mut s, w, open, close);
            clean_up_reference(&mut slow, &mut s, w, open, close);
            proptest::prop_assert_eq!(set, slow.iter().map(|&m| u32::from(m)).sum::<u32>());
            proptest::prop_assert_eq!(fast, slow);
        }

        #[test]
        fn count_set_is_the_sum(px in proptest::collection::vec(0u8..=255, 0..3000)) {
            let want: u32 = px.iter().map(|&m| u32::from(m)).sum();
            proptest::prop_assert_eq!(count_set(&px), want);
        }

        #[test]
        fn matches_naive(w in 1usize..12, h in 1usize..12, seed in proptest::collection::vec(0u8..2, 144)) {
            let img: Vec<u8> = seed[..w * h].to_vec();
            let mut s = vec![0; w * h];
            let mut e = img.clone();
            erode(&mut e, &mut s, w);
            proptest::prop_assert_eq!(&e, &naive(&img, w, false));
            let mut d = img.clone();
            dilate(&mut d, &mut s, w);
            proptest::prop_assert_eq!(&d, &naive(&img, w, true));
        }
    }
}
