//! Ignore masks (§2 practice: an on-screen clock, a flag, a road outside the area of
//! interest). A mask is a PGM image where black (0) means "ignore" and anything else
//! means "detect"; it is scaled to the frame by nearest neighbour, so one mask drawn on a
//! snapshot serves every resolution of the camera.

use super::config::Rect;

/// A detection mask: `width x height`, 1 = detect, 0 = ignore.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IgnoreMask {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// Why bytes are not a PGM mask; `offset` is the byte where the problem is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("PGM mask, byte offset {offset}: {message}")]
pub struct MaskError {
    pub offset: usize,
    pub message: String,
}

fn err(offset: usize, message: impl Into<String>) -> MaskError {
    MaskError {
        offset,
        message: message.into(),
    }
}

/// Skips whitespace and `#` comments; returns the next token and the offset after it.
fn token(bytes: &[u8], mut at: usize) -> Result<(usize, &[u8], usize), MaskError> {
    loop {
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        if at < bytes.len() && bytes[at] == b'#' {
            while at < bytes.len() && bytes[at] != b'\n' {
                at += 1;
            }
            continue;
        }
        break;
    }
    let start = at;
    while at < bytes.len() && !bytes[at].is_ascii_whitespace() && bytes[at] != b'#' {
        at += 1;
    }
    if start == at {
        return Err(err(start, "header ends early"));
    }
    Ok((start, &bytes[start..at], at))
}

fn number(bytes: &[u8], at: usize, what: &str) -> Result<(usize, usize), MaskError> {
    let (start, tok, next) = token(bytes, at)?;
    let v = std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .ok_or_else(|| err(start, format!("{what} is not a number")))?;
    Ok((v, next))
}

/// Parses a binary (`P5`) or ASCII (`P2`) PGM with at most 8 bits per sample.
pub fn parse_pgm_mask(bytes: &[u8]) -> Result<IgnoreMask, MaskError> {
    let binary = match bytes.get(..2) {
        Some(b"P5") => true,
        Some(b"P2") => false,
        _ => return Err(err(0, "not a PGM file (magic must be P5 or P2)")),
    };
    let (width, at) = number(bytes, 2, "width")?;
    let (height, at) = number(bytes, at, "height")?;
    let (maxval, at) = number(bytes, at, "maxval")?;
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(err(2, format!("size {width}x{height} is out of range")));
    }
    if maxval == 0 || maxval > 255 {
        return Err(err(
            at,
            format!("maxval {maxval}: only 8-bit masks (1 to 255) are read"),
        ));
    }
    let n = width * height;
    let mut data = Vec::with_capacity(n);
    if binary {
        let start = at + 1; // exactly one whitespace byte after maxval
        let pixels = bytes.get(start..start + n).ok_or_else(|| {
            err(
                bytes.len(),
                format!("pixel data is short: {n} bytes needed"),
            )
        })?;
        data.extend(pixels.iter().map(|&p| u8::from(p != 0)));
    } else {
        let mut at = at;
        for _ in 0..n {
            let (v, next) = number(bytes, at, "pixel")?;
            data.push(u8::from(v != 0));
            at = next;
        }
    }
    Ok(IgnoreMask {
        width,
        height,
        data,
    })
}

/// Fills `out` (`width * height`) with the combined detection mask: the PGM mask scaled
/// to the frame (if any) with the ignore rectangles cleared. Returns false when nothing is
/// masked (the caller can skip applying it).
pub fn build_mask(
    out: &mut Vec<u8>,
    width: usize,
    height: usize,
    mask: Option<&IgnoreMask>,
    rects: &[Rect],
) -> bool {
    out.clear();
    out.resize(width * height, 1);
    if let Some(m) = mask {
        for y in 0..height {
            let my = y * m.height / height;
            for x in 0..width {
                out[y * width + x] = m.data[my * m.width + x * m.width / width];
            }
        }
    }
    for r in rects {
        let (x0, y0) = ((r.left as usize).min(width), (r.top as usize).min(height));
        let x1 = (r.left as usize + r.width as usize).min(width);
        let y1 = (r.top as usize + r.height as usize).min(height);
        for y in y0..y1 {
            out[y * width + x0..y * width + x1].fill(0);
        }
    }
    out.contains(&0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_ascii_pgm() {
        let mut p5 = b"P5\n# clock\n3 2\n255\n".to_vec();
        p5.extend_from_slice(&[0, 255, 7, 255, 0, 255]);
        let m = parse_pgm_mask(&p5).unwrap();
        assert_eq!((m.width, m.height), (3, 2));
        assert_eq!(m.data, vec![0, 1, 1, 1, 0, 1]);
        let a = parse_pgm_mask(b"P2 3 2 1\n0 1 1\n1 0 1\n").unwrap();
        assert_eq!(a, m);
    }

    #[test]
    fn bad_pgm_names_the_offset() {
        assert_eq!(parse_pgm_mask(b"P6 1 1 255 x").unwrap_err().offset, 0);
        let e = parse_pgm_mask(b"P5 4 4 255\n\x00\x00").unwrap_err();
        assert!(e.message.contains("short"), "{e}");
        let e = parse_pgm_mask(b"P2 2 x 255").unwrap_err();
        assert_eq!(e.offset, 5);
        assert!(
            parse_pgm_mask(b"P5 2 2 65535\n")
                .unwrap_err()
                .message
                .contains("8-bit")
        );
        assert!(parse_pgm_mask(b"P2 2 1 1\n1").is_err());
    }

    #[test]
    fn mask_scales_and_rects_clear() {
        let m = IgnoreMask {
            width: 2,
            height: 1,
            data: vec![0, 1],
        };
        let mut out = Vec::new();
        assert!(build_mask(&mut out, 4, 2, Some(&m), &[]));
        assert_eq!(out, vec![0, 0, 1, 1, 0, 0, 1, 1]);
        let r = Rect {
            left: 3,
            top: 1,
            width: 10,
            height: 10,
        };
        assert!(build_mask(&mut out, 4, 2, None, &[r]));
        assert_eq!(out, vec![1, 1, 1, 1, 1, 1, 1, 0]);
        assert!(!build_mask(&mut out, 4, 2, None, &[]));
    }
}
