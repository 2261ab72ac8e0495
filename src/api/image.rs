//! Annotated JPEGs for `/api/v1/snapshot.jpg` and `/api/v1/stream.mjpeg`: the grey frame
//! with each target's box and a label (`HUMAN 3`, `VEHICLE 7`) drawn in.

use crate::core::{Target, TargetClass};
use crate::frame::Frame;

/// 3x5 glyphs, one row per byte (bit 2 = left column), for the letters labels use.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'C' => [7, 4, 4, 4, 7],
        'E' => [7, 4, 6, 4, 7],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'R' => [6, 5, 6, 5, 5],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        _ => [0; 5],
    }
}

/// A packed copy of `frame` with the targets drawn in.
pub fn annotate(frame: &Frame, targets: &[Target]) -> Vec<u8> {
    let (w, h) = (frame.width(), frame.height());
    let mut img = frame.to_packed();
    for t in targets {
        let shade = match t.class {
            TargetClass::Human => 255,
            TargetClass::Vehicle => 230,
            TargetClass::Other => 128,
        };
        let (x0, y0) = (i64::from(t.bbox.left), i64::from(t.bbox.top));
        let (x1, y1) = (
            x0 + i64::from(t.bbox.width) - 1,
            y0 + i64::from(t.bbox.height) - 1,
        );
        for x in x0..=x1 {
            put(&mut img, w, h, x, y0, shade);
            put(&mut img, w, h, x, y1, shade);
        }
        for y in y0..=y1 {
            put(&mut img, w, h, x0, y, shade);
            put(&mut img, w, h, x1, y, shade);
        }
        let label = format!("{} {}", t.class.as_str().to_uppercase(), t.id);
        // Above the box when it fits, else inside its top edge.
        let ly = if y0 >= 12 { y0 - 12 } else { y0 + 2 };
        draw_text(&mut img, w, h, x0, ly, &label);
    }
    img
}

fn put(img: &mut [u8], w: usize, h: usize, x: i64, y: i64, v: u8) {
    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
        img[y as usize * w + x as usize] = v;
    }
}

/// Text at 2x scale, white on a black backing so it reads on any background.
fn draw_text(img: &mut [u8], w: usize, h: usize, x: i64, y: i64, text: &str) {
    let n = text.chars().count() as i64;
    for dy in -1..11 {
        for dx in -1..n * 8 {
            put(img, w, h, x + dx, y + dy, 0);
        }
    }
    for (i, c) in text.chars().enumerate() {
        let g = glyph(c);
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let px = x + i as i64 * 8 + col * 2 + sx;
                        let py = y + row as i64 * 2 + sy;
                        put(img, w, h, px, py, 255);
                    }
                }
            }
        }
    }
}

/// A grey JPEG of `width x height` packed pixels.
pub fn encode_jpeg(
    pixels: &[u8],
    width: usize,
    height: usize,
    quality: u8,
) -> Result<Vec<u8>, String> {
    let (w, h) = (
        u16::try_from(width).map_err(|_| "frame too wide for JPEG")?,
        u16::try_from(height).map_err(|_| "frame too tall for JPEG")?,
    );
    let mut out = Vec::with_capacity(width * height / 4);
    jpeg_encoder::Encoder::new(&mut out, quality)
        .encode(pixels, w, h, jpeg_encoder::ColorType::Luma)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// The annotated JPEG of `frame`.
pub fn snapshot(frame: &Frame, targets: &[Target], quality: u8) -> Result<Vec<u8>, String> {
    encode_jpeg(
        &annotate(frame, targets),
        frame.width(),
        frame.height(),
        quality,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{BBox, Motion, Point};

    fn target() -> Target {
        Target {
            id: 3,
            class: TargetClass::Human,
            confidence: 1.0,
            bbox: BBox {
                left: 20,
                top: 20,
                width: 10,
                height: 20,
            },
            centroid: Point::default(),
            velocity: Point::default(),
            age: 1,
            first_seq: 0,
            motion: Motion::Moving,
            trajectory: vec![],
        }
    }

    #[test]
    fn draws_box_and_label_and_encodes() {
        let frame = Frame::from_vec(64, 48, vec![100; 64 * 48], 0).unwrap();
        let img = annotate(&frame, &[target()]);
        assert_eq!(img[20 * 64 + 25], 255, "top edge");
        assert_eq!(img[39 * 64 + 29], 255, "bottom right corner");
        assert_eq!(img[30 * 64 + 25], 100, "inside untouched");
        assert!(
            img[8 * 64..19 * 64].contains(&0),
            "label backing above the box"
        );
        let jpeg = snapshot(&frame, &[target()], 80).unwrap();
        assert_eq!(&jpeg[..2], &[0xFF, 0xD8]);
        let decoded = zune_jpeg::JpegDecoder::new(&jpeg).decode().unwrap();
        assert_eq!(decoded.len(), 64 * 48);
    }

    #[test]
    fn boxes_off_the_frame_are_clipped() {
        let frame = Frame::from_vec(16, 16, vec![0; 256], 0).unwrap();
        let mut t = target();
        t.bbox = BBox {
            left: -30,
            top: 10,
            width: 100,
            height: 100,
        };
        assert_eq!(annotate(&frame, &[t]).len(), 256);
    }
}
