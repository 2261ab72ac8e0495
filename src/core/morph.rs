//! Morphological clean-up of the motion image (§2): 3x3 erosion and dilation, done as a
//! horizontal then a vertical 3-tap pass (the 3x3 square is separable). Images hold 0 or 1;
//! pixels outside the image take the value of the nearest edge pixel.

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

/// `open` openings then `close` closings.
pub fn clean_up(img: &mut [u8], scratch: &mut [u8], width: usize, open: u32, close: u32) {
    for _ in 0..open {
        erode(img, scratch, width);
        dilate(img, scratch, width);
    }
    for _ in 0..close {
        dilate(img, scratch, width);
        erode(img, scratch, width);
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

    proptest::proptest! {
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
