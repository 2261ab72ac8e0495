//! Conversion of camera pixel formats (GREY, YUYV, NV12, YU12, MJPG) to the grey frame.
//!
//! vigil works on luma only, so every conversion here extracts or decodes the Y channel and
//! throws colour away as early as it can: YUYV keeps every other byte, NV12 and YU12 keep
//! their first plane, MJPG is decoded straight to luma. These are pure functions over byte
//! slices, so they are tested on literal buffers and on real driver buffers in
//! `testdata/v4l2/`.

use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

/// The camera pixel formats vigil converts, in the order `format = "auto"` prefers them:
/// GREY needs no work, YUYV and the 4:2:0 formats need a strided copy, MJPG a decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PixelFormat {
    Grey,
    Yuyv,
    Nv12,
    Yu12,
    Mjpg,
}

impl PixelFormat {
    /// Every supported format, most preferred first.
    pub const PREFERENCE: [PixelFormat; 5] = [
        PixelFormat::Grey,
        PixelFormat::Yuyv,
        PixelFormat::Nv12,
        PixelFormat::Yu12,
        PixelFormat::Mjpg,
    ];

    /// The V4L2 fourcc (`V4L2_PIX_FMT_*`).
    pub const fn fourcc(self) -> [u8; 4] {
        match self {
            PixelFormat::Grey => *b"GREY",
            PixelFormat::Yuyv => *b"YUYV",
            PixelFormat::Nv12 => *b"NV12",
            PixelFormat::Yu12 => *b"YU12",
            PixelFormat::Mjpg => *b"MJPG",
        }
    }

    /// The format with this fourcc, if vigil supports it.
    pub fn from_fourcc(fourcc: [u8; 4]) -> Option<Self> {
        PixelFormat::PREFERENCE
            .into_iter()
            .find(|f| f.fourcc() == fourcc)
    }

    /// The fourcc as text (`"YUYV"`).
    pub fn name(self) -> &'static str {
        match self {
            PixelFormat::Grey => "GREY",
            PixelFormat::Yuyv => "YUYV",
            PixelFormat::Nv12 => "NV12",
            PixelFormat::Yu12 => "YU12",
            PixelFormat::Mjpg => "MJPG",
        }
    }

    /// Bytes per luma sample in the first plane (YUYV interleaves chroma with luma).
    const fn luma_step(self) -> usize {
        match self {
            PixelFormat::Yuyv => 2,
            _ => 1,
        }
    }
}

/// The geometry of one captured buffer, as the driver granted it (`VIDIOC_S_FMT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub format: PixelFormat,
    pub width: usize,
    pub height: usize,
    /// Bytes from one row of the first plane to the next. Drivers pad rows (vivid pads to
    /// its own alignment when asked for odd widths), so this can exceed `width * step`.
    /// 0, as some drivers report for compressed formats, means tightly packed.
    pub bytesperline: usize,
}

impl Layout {
    /// Row pitch of the first plane, with the tightly packed default when the driver says 0.
    pub fn row_pitch(&self) -> usize {
        self.bytesperline.max(self.width * self.format.luma_step())
    }

    /// Bytes of the buffer a raw format's luma occupies: the last row need not be padded.
    pub fn luma_bytes(&self) -> usize {
        if self.height == 0 {
            return 0;
        }
        self.row_pitch() * (self.height - 1) + self.width * self.format.luma_step()
    }
}

/// Why a buffer could not be converted. The frame is skipped; the stream goes on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConvertError {
    #[error("{format} buffer of {got} bytes is too short for {width}x{height} (needs {needed})")]
    Short {
        format: &'static str,
        width: usize,
        height: usize,
        got: usize,
        needed: usize,
    },
    #[error("output of {got} bytes is too small for {width}x{height}")]
    Output {
        width: usize,
        height: usize,
        got: usize,
    },
    #[error("corrupt JPEG: {0}")]
    Jpeg(String),
    #[error("JPEG is {got_w}x{got_h}, the negotiated size is {width}x{height}")]
    JpegSize {
        width: usize,
        height: usize,
        got_w: usize,
        got_h: usize,
    },
}

/// Converts one captured buffer to packed luma (`width * height` bytes in `dst`).
/// `src` is the buffer's used bytes (`bytesused`), not the whole mmap area.
pub fn to_luma(layout: &Layout, src: &[u8], dst: &mut [u8]) -> Result<(), ConvertError> {
    check_output(layout, dst)?;
    match layout.format {
        PixelFormat::Grey | PixelFormat::Nv12 | PixelFormat::Yu12 => {
            // NV12 and YU12 (I420) both start with the full-resolution Y plane, rows
            // `bytesperline` apart; the chroma planes after it are not read.
            copy_luma_plane(layout, src, dst)
        }
        PixelFormat::Yuyv => yuyv_luma(layout, src, dst),
        PixelFormat::Mjpg => mjpg_luma(layout, src, dst),
    }
}

fn check_output(layout: &Layout, dst: &[u8]) -> Result<(), ConvertError> {
    if dst.len() < layout.width * layout.height {
        return Err(ConvertError::Output {
            width: layout.width,
            height: layout.height,
            got: dst.len(),
        });
    }
    Ok(())
}

fn check_short(layout: &Layout, src: &[u8]) -> Result<(), ConvertError> {
    let needed = layout.luma_bytes();
    if src.len() < needed {
        return Err(ConvertError::Short {
            format: layout.format.name(),
            width: layout.width,
            height: layout.height,
            got: src.len(),
            needed,
        });
    }
    Ok(())
}

/// GREY, or the Y plane of NV12/YU12: a row-by-row copy that drops the row padding.
fn copy_luma_plane(layout: &Layout, src: &[u8], dst: &mut [u8]) -> Result<(), ConvertError> {
    check_short(layout, src)?;
    let (w, pitch) = (layout.width, layout.row_pitch());
    for (y, out) in dst.chunks_exact_mut(w).take(layout.height).enumerate() {
        out.copy_from_slice(&src[y * pitch..y * pitch + w]);
    }
    Ok(())
}

/// YUYV (Y0 U Y1 V): luma is every even byte.
fn yuyv_luma(layout: &Layout, src: &[u8], dst: &mut [u8]) -> Result<(), ConvertError> {
    check_short(layout, src)?;
    let (w, pitch) = (layout.width, layout.row_pitch());
    for (y, out) in dst.chunks_exact_mut(w).take(layout.height).enumerate() {
        let row = &src[y * pitch..y * pitch + 2 * w];
        for (o, pair) in out.iter_mut().zip(row.chunks_exact(2)) {
            *o = pair[0];
        }
    }
    Ok(())
}

/// MJPG: decode to luma only. Strict mode plus an EOI check turn a truncated or damaged
/// frame into an error instead of a half-grey image.
fn mjpg_luma(layout: &Layout, src: &[u8], dst: &mut [u8]) -> Result<(), ConvertError> {
    if src.len() < 4 || src[..2] != [0xFF, 0xD8] {
        return Err(ConvertError::Jpeg(format!(
            "{} bytes without a JPEG start marker",
            src.len()
        )));
    }
    if !has_eoi(src) {
        return Err(ConvertError::Jpeg(format!(
            "no end-of-image marker in {} bytes (truncated frame)",
            src.len()
        )));
    }
    if needs_avi1_marker(src) {
        let mut patched = Vec::with_capacity(src.len() + AVI1_APP0.len());
        patched.extend_from_slice(&src[..2]);
        patched.extend_from_slice(&AVI1_APP0);
        patched.extend_from_slice(&src[2..]);
        return decode_luma(layout, &patched, dst);
    }
    decode_luma(layout, src, dst)
}

/// An APP0 segment with the AVI1 tag, as AVI MJPEG frames carry it.
const AVI1_APP0: [u8; 9] = [0xFF, 0xE0, 0x00, 0x07, b'A', b'V', b'I', b'1', 0];

/// Webcam MJPEG often omits the Huffman tables (DHT) and relies on the standard ones
/// (ITU T.81 K.3, as the OpenDML AVI spec fixes them). zune-jpeg supplies the standard
/// tables only for frames tagged `AVI1`, so an untagged frame without DHT gets the tag.
fn needs_avi1_marker(src: &[u8]) -> bool {
    let mut i = 2;
    while i + 4 <= src.len() && src[i] == 0xFF {
        let marker = src[i + 1];
        let len = usize::from(u16::from_be_bytes([src[i + 2], src[i + 3]]));
        match marker {
            0xC4 => return false,
            0xE0 if src[i + 4..].starts_with(b"AVI1") => return false,
            0xDA => return true,
            _ => i += 2 + len,
        }
    }
    // Headers that end before a scan: not patched, the decoder reports what is wrong.
    false
}

fn decode_luma(layout: &Layout, src: &[u8], dst: &mut [u8]) -> Result<(), ConvertError> {
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::Luma)
        .set_strict_mode(true)
        .set_max_width(layout.width.max(1))
        .set_max_height(layout.height.max(1));
    let mut decoder = JpegDecoder::new_with_options(src, options);
    decoder
        .decode_headers()
        .map_err(|e| ConvertError::Jpeg(e.to_string()))?;
    let (got_w, got_h) = decoder.dimensions().unwrap_or((0, 0));
    if (got_w, got_h) != (layout.width, layout.height) {
        return Err(ConvertError::JpegSize {
            width: layout.width,
            height: layout.height,
            got_w,
            got_h,
        });
    }
    decoder
        .decode_into(&mut dst[..layout.width * layout.height])
        .map_err(|e| ConvertError::Jpeg(e.to_string()))
}

/// Whether an EOI marker (FF D9) ends the data. Some cameras pad the buffer after EOI, so
/// the marker is looked for in the tail, not only in the last two bytes.
fn has_eoi(src: &[u8]) -> bool {
    let tail = &src[src.len().saturating_sub(4096)..];
    tail.windows(2).rev().any(|w| w == [0xFF, 0xD9])
}

/// Box-filter downscale of packed luma `src` (`sw x sh`) to packed `dst` (`dw x dh`): each
/// output pixel is the rounded mean of the source pixels its area covers (rows and columns
/// split by integer division, so a 2:1 scale averages exact 2x2 blocks).
pub fn box_downscale(src: &[u8], sw: usize, sh: usize, dst: &mut [u8], dw: usize, dh: usize) {
    assert!(
        dw > 0 && dh > 0 && dw <= sw && dh <= sh,
        "box_downscale only shrinks"
    );
    assert!(src.len() >= sw * sh && dst.len() >= dw * dh);
    let cols: Vec<(usize, usize)> = (0..dw).map(|x| (x * sw / dw, (x + 1) * sw / dw)).collect();
    let mut sums = vec![0u32; dw];
    for y in 0..dh {
        let (y0, y1) = (y * sh / dh, (y + 1) * sh / dh);
        sums.iter_mut().for_each(|s| *s = 0);
        for row in src[y0 * sw..y1 * sw].chunks_exact(sw) {
            for (sum, &(x0, x1)) in sums.iter_mut().zip(&cols) {
                *sum += row[x0..x1].iter().map(|&v| u32::from(v)).sum::<u32>();
            }
        }
        let out = &mut dst[y * dw..(y + 1) * dw];
        for ((o, &sum), &(x0, x1)) in out.iter_mut().zip(&sums).zip(&cols) {
            let n = ((x1 - x0) * (y1 - y0)) as u32;
            *o = ((sum + n / 2) / n) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(format: PixelFormat, width: usize, height: usize, bpl: usize) -> Layout {
        Layout {
            format,
            width,
            height,
            bytesperline: bpl,
        }
    }

    #[test]
    fn grey_drops_row_padding() {
        // 3x2 with rows padded to 4 bytes; the padding byte (99) must not leak in.
        let src = [1, 2, 3, 99, 4, 5, 6];
        let mut dst = [0; 6];
        to_luma(&layout(PixelFormat::Grey, 3, 2, 4), &src, &mut dst).unwrap();
        assert_eq!(dst, [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn yuyv_takes_even_bytes() {
        let src = [10, 128, 11, 129, 20, 130, 21, 131];
        let mut dst = [0; 4];
        to_luma(&layout(PixelFormat::Yuyv, 2, 2, 4), &src, &mut dst).unwrap();
        assert_eq!(dst, [10, 11, 20, 21]);
    }

    #[test]
    fn yuyv_respects_bytesperline() {
        // 2x2 YUYV rows padded from 4 to 6 bytes.
        let src = [10, 128, 11, 129, 0, 0, 20, 130, 21, 131];
        let mut dst = [0; 4];
        to_luma(&layout(PixelFormat::Yuyv, 2, 2, 6), &src, &mut dst).unwrap();
        assert_eq!(dst, [10, 11, 20, 21]);
    }

    #[test]
    fn nv12_and_yu12_read_the_y_plane() {
        // 2x2: Y plane then chroma (NV12: interleaved UV; YU12: U plane then V plane).
        let nv12 = [1, 2, 3, 4, 200, 201];
        let yu12 = [1, 2, 3, 4, 200, 201];
        for (format, src) in [(PixelFormat::Nv12, &nv12), (PixelFormat::Yu12, &yu12)] {
            let mut dst = [0; 4];
            to_luma(&layout(format, 2, 2, 2), src, &mut dst).unwrap();
            assert_eq!(dst, [1, 2, 3, 4], "{format:?}");
        }
    }

    #[test]
    fn zero_bytesperline_means_packed() {
        let mut dst = [0; 4];
        to_luma(&layout(PixelFormat::Grey, 2, 2, 0), &[1, 2, 3, 4], &mut dst).unwrap();
        assert_eq!(dst, [1, 2, 3, 4]);
    }

    #[test]
    fn short_buffer_is_an_error() {
        let mut dst = [0; 4];
        let err = to_luma(&layout(PixelFormat::Yuyv, 2, 2, 4), &[0; 7], &mut dst).unwrap_err();
        assert_eq!(
            err,
            ConvertError::Short {
                format: "YUYV",
                width: 2,
                height: 2,
                got: 7,
                needed: 8
            }
        );
        // An empty buffer (bytesused 0) is short too.
        assert!(to_luma(&layout(PixelFormat::Grey, 2, 2, 2), &[], &mut dst).is_err());
    }

    #[test]
    fn small_output_is_an_error() {
        let mut dst = [0; 3];
        assert!(matches!(
            to_luma(&layout(PixelFormat::Grey, 2, 2, 2), &[0; 4], &mut dst),
            Err(ConvertError::Output { .. })
        ));
    }

    #[test]
    fn non_jpeg_is_corrupt() {
        let mut dst = [0; 4];
        let l = layout(PixelFormat::Mjpg, 2, 2, 0);
        assert!(matches!(
            to_luma(&l, &[0; 100], &mut dst),
            Err(ConvertError::Jpeg(_))
        ));
        assert!(matches!(
            to_luma(&l, &[0xFF, 0xD8, 0xFF, 0xE0, 0, 0], &mut dst),
            Err(ConvertError::Jpeg(_))
        ));
        assert!(matches!(
            to_luma(&l, &[], &mut dst),
            Err(ConvertError::Jpeg(_))
        ));
    }

    #[test]
    fn fourcc_round_trips() {
        for f in PixelFormat::PREFERENCE {
            assert_eq!(PixelFormat::from_fourcc(f.fourcc()), Some(f));
            assert_eq!(f.name().as_bytes(), f.fourcc());
        }
        assert_eq!(PixelFormat::from_fourcc(*b"UYVY"), None);
    }

    #[test]
    fn box_downscale_averages_blocks() {
        let src = [0, 2, 10, 20, 4, 6, 30, 40];
        let mut dst = [0; 2];
        box_downscale(&src, 4, 2, &mut dst, 2, 1);
        assert_eq!(dst, [3, 25]);
    }

    #[test]
    fn box_downscale_uneven_ratio_covers_every_pixel() {
        // 3 -> 2 columns: areas [0,1) and [1,3).
        let src = [10, 20, 40];
        let mut dst = [0; 2];
        box_downscale(&src, 3, 1, &mut dst, 2, 1);
        assert_eq!(dst, [10, 30]);
    }

    #[test]
    fn box_downscale_identity() {
        let src: Vec<u8> = (0..12).collect();
        let mut dst = vec![0; 12];
        box_downscale(&src, 4, 3, &mut dst, 4, 3);
        assert_eq!(dst, src);
    }
}
