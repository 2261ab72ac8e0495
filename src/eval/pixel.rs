//! Pixel-level scores of a binary motion image against CDnet ground-truth masks
//! (changedetection.net, Wang et al. 2014), as the CDnet benchmark computes them.
//!
//! A CDnet mask holds one code per pixel: 0 static, 50 shadow, 85 outside the region of
//! interest, 170 unknown (motion blur at object borders), 255 moving. Shadow counts as
//! negative (a detector that marks shadow as motion is wrong there); outside-ROI and
//! unknown pixels are ignored. TP, FP, FN and TN are summed over every evaluated frame and
//! the ratios are computed from the sums (CDnet's per-video figures), not averaged per frame.

use std::fmt;
use std::io::Cursor;

/// Ground truth: a pixel that does not move.
pub const CDNET_STATIC: u8 = 0;
/// Ground truth: a pixel in a moving object's hard shadow (counts as not moving).
pub const CDNET_SHADOW: u8 = 50;
/// Ground truth: a pixel outside the region of interest (ignored).
pub const CDNET_OUTSIDE_ROI: u8 = 85;
/// Ground truth: a pixel whose motion is unknown (ignored).
pub const CDNET_UNKNOWN: u8 = 170;
/// Ground truth: a moving pixel.
pub const CDNET_MOVING: u8 = 255;

/// Errors of pixel scoring: a motion image and a mask that do not fit, or a mask that is
/// not a CDnet mask.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PixelError {
    #[error("motion image has {motion} pixels, the ground-truth mask {mask}")]
    SizeMismatch { motion: usize, mask: usize },
    #[error("ground-truth mask: pixel {index} has code {code}, not 0, 50, 85, 170 or 255")]
    UnknownCode { index: usize, code: u8 },
    #[error("ground-truth PNG: {0}")]
    Png(String),
    #[error("ground-truth PNG: pixel {index} is not grey (channels differ)")]
    NotGrey { index: usize },
}

/// Pixel counts over the evaluated frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct PixelCounts {
    pub tp: u64,
    pub fp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub tn: u64,
    /// Frames added.
    pub frames: u64,
}

impl PixelCounts {
    /// Adds one frame: `motion` is nonzero where the detector sees motion, `mask` a CDnet
    /// mask of the same size.
    pub fn add_frame(&mut self, motion: &[u8], mask: &[u8]) -> Result<(), PixelError> {
        if motion.len() != mask.len() {
            return Err(PixelError::SizeMismatch {
                motion: motion.len(),
                mask: mask.len(),
            });
        }
        let mut frame = PixelCounts::default();
        for (index, (&m, &g)) in motion.iter().zip(mask).enumerate() {
            let detected = m != 0;
            match (g, detected) {
                (CDNET_MOVING, true) => frame.tp += 1,
                (CDNET_MOVING, false) => frame.fn_ += 1,
                (CDNET_STATIC | CDNET_SHADOW, true) => frame.fp += 1,
                (CDNET_STATIC | CDNET_SHADOW, false) => frame.tn += 1,
                (CDNET_OUTSIDE_ROI | CDNET_UNKNOWN, _) => {}
                (code, _) => return Err(PixelError::UnknownCode { index, code }),
            }
        }
        frame.frames = 1;
        self.merge(&frame);
        Ok(())
    }

    /// Adds another set of counts (another frame range or video).
    pub fn merge(&mut self, other: &PixelCounts) {
        self.tp += other.tp;
        self.fp += other.fp;
        self.fn_ += other.fn_;
        self.tn += other.tn;
        self.frames += other.frames;
    }

    /// TP / (TP + FP); NaN without any detection.
    pub fn precision(&self) -> f64 {
        ratio(self.tp, self.tp + self.fp)
    }

    /// TP / (TP + FN); NaN without any moving pixel.
    pub fn recall(&self) -> f64 {
        ratio(self.tp, self.tp + self.fn_)
    }

    /// 2 TP / (2 TP + FP + FN), the harmonic mean of precision and recall.
    pub fn f_measure(&self) -> f64 {
        ratio(2 * self.tp, 2 * self.tp + self.fp + self.fn_)
    }

    /// The counts and their ratios, for printing and JSON.
    pub fn summary(&self) -> PixelSummary {
        PixelSummary {
            counts: *self,
            precision: self.precision(),
            recall: self.recall(),
            f_measure: self.f_measure(),
        }
    }
}

fn ratio(num: u64, den: u64) -> f64 {
    if den == 0 {
        f64::NAN
    } else {
        num as f64 / den as f64
    }
}

/// Pixel counts with their ratios (NaN, JSON `null`, where undefined).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PixelSummary {
    #[serde(flatten)]
    pub counts: PixelCounts,
    pub precision: f64,
    pub recall: f64,
    pub f_measure: f64,
}

impl fmt::Display for PixelSummary {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.counts;
        writeln!(
            out,
            "Motion image against CDnet masks ({} frames)",
            c.frames
        )?;
        writeln!(out, "  TP {}  FP {}  FN {}  TN {}", c.tp, c.fp, c.fn_, c.tn)?;
        writeln!(out, "  precision {:.4}", self.precision)?;
        writeln!(out, "  recall    {:.4}", self.recall)?;
        writeln!(out, "  F-measure {:.4}", self.f_measure)
    }
}

/// A decoded ground-truth mask.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GreyImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// Decodes an 8-bit PNG mask. CDnet ships its masks as grey or as a palette of greys;
/// both decode to the grey code per pixel; a colour that is not grey is an error.
pub fn decode_mask_png(bytes: &[u8]) -> Result<GreyImage, PixelError> {
    let png_err = |e: png::DecodingError| PixelError::Png(e.to_string());
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(png_err)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(png_err)?;
    let (width, height) = (info.width as usize, info.height as usize);
    let channels = info.color_type.samples();
    // Alpha, if any, is the last channel and says nothing about the code.
    let colours = match info.color_type {
        png::ColorType::GrayscaleAlpha | png::ColorType::Rgba => channels - 1,
        _ => channels,
    };
    let mut data = Vec::with_capacity(width * height);
    for (index, px) in buf[..width * height * channels]
        .chunks_exact(channels)
        .enumerate()
    {
        if px[1..colours].iter().any(|&c| c != px[0]) {
            return Err(PixelError::NotGrey { index });
        }
        data.push(px[0]);
    }
    Ok(GreyImage {
        width,
        height,
        data,
    })
}

/// Parses CDnet's `temporalROI.txt`: the first and last evaluated frame (1-based).
pub fn parse_temporal_roi(text: &str) -> Option<(u64, u64)> {
    let mut it = text.split_whitespace().map(str::parse::<u64>);
    let first = it.next()?.ok()?;
    let last = it.next()?.ok()?;
    (first >= 1 && first <= last).then_some((first, last))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_code_as_cdnet_does() {
        // moving, static, shadow, outside ROI, unknown; each detected and not.
        let mask = [255, 255, 0, 0, 50, 50, 85, 85, 170, 170];
        let motion = [1, 0, 1, 0, 1, 0, 1, 0, 1, 0];
        let mut c = PixelCounts::default();
        c.add_frame(&motion, &mask).unwrap();
        assert_eq!(
            c,
            PixelCounts {
                tp: 1,
                fp: 2,
                fn_: 1,
                tn: 2,
                frames: 1
            }
        );
    }

    #[test]
    fn ratios_come_from_summed_counts() {
        let mut c = PixelCounts::default();
        // Frame 1: 3 TP, 1 FP. Frame 2: 1 FN, 3 TN.
        c.add_frame(&[1, 1, 1, 1], &[255, 255, 255, 0]).unwrap();
        c.add_frame(&[0, 0, 0, 0], &[255, 0, 0, 0]).unwrap();
        assert_eq!((c.tp, c.fp, c.fn_, c.tn, c.frames), (3, 1, 1, 3, 2));
        assert_eq!(c.precision(), 0.75);
        assert_eq!(c.recall(), 0.75);
        assert_eq!(c.f_measure(), 0.75);
        // Any nonzero value is motion (the core's image is 0/1, a PGM's 0/255).
        let mut d = PixelCounts::default();
        d.add_frame(&[255, 7, 0], &[255, 255, 255]).unwrap();
        assert_eq!((d.tp, d.fn_), (2, 1));
        let f = d.f_measure();
        assert!((f - 0.8).abs() < 1e-12, "{f}");
    }

    #[test]
    fn undefined_ratios_are_nan() {
        let mut c = PixelCounts::default();
        c.add_frame(&[0, 0], &[0, 85]).unwrap();
        assert!(c.precision().is_nan());
        assert!(c.recall().is_nan());
        assert!(c.f_measure().is_nan());
        let json = serde_json::to_value(c.summary()).unwrap();
        assert_eq!(json["f_measure"], serde_json::Value::Null);
        assert_eq!(json["tn"], 1);
        assert_eq!(json["fn"], 0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut c = PixelCounts::default();
        assert_eq!(
            c.add_frame(&[0, 0, 0], &[0, 0]),
            Err(PixelError::SizeMismatch { motion: 3, mask: 2 })
        );
        assert_eq!(
            c.add_frame(&[0, 0, 0], &[0, 0, 128]),
            Err(PixelError::UnknownCode {
                index: 2,
                code: 128
            })
        );
        // A failed frame adds nothing.
        assert_eq!(c, PixelCounts::default());
        assert!(matches!(
            decode_mask_png(b"not a png"),
            Err(PixelError::Png(_))
        ));
    }

    fn encode(
        colour: png::ColorType,
        w: u32,
        h: u32,
        data: &[u8],
        palette: Option<Vec<u8>>,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, w, h);
            enc.set_color(colour);
            enc.set_depth(png::BitDepth::Eight);
            if let Some(p) = palette {
                enc.set_palette(p);
            }
            let mut writer = enc.write_header().unwrap();
            writer.write_image_data(data).unwrap();
        }
        out
    }

    #[test]
    fn decodes_grey_and_palette_masks() {
        let codes = [0, 50, 85, 170, 255, 0];
        let grey = encode(png::ColorType::Grayscale, 3, 2, &codes, None);
        let img = decode_mask_png(&grey).unwrap();
        assert_eq!((img.width, img.height), (3, 2));
        assert_eq!(img.data, codes);
        // CDnet's masks are palette images whose entry i is the grey (i, i, i).
        let palette: Vec<u8> = (0..=255u8).flat_map(|i| [i, i, i]).collect();
        let indexed = encode(png::ColorType::Indexed, 3, 2, &codes, Some(palette));
        assert_eq!(decode_mask_png(&indexed).unwrap().data, codes);
        let rgb = encode(png::ColorType::Rgb, 1, 1, &[10, 20, 30], None);
        assert_eq!(decode_mask_png(&rgb), Err(PixelError::NotGrey { index: 0 }));
    }

    #[test]
    fn temporal_roi() {
        assert_eq!(parse_temporal_roi("470 1700"), Some((470, 1700)));
        assert_eq!(parse_temporal_roi("470 1700\n"), Some((470, 1700)));
        assert_eq!(parse_temporal_roi("1700 470"), None);
        assert_eq!(parse_temporal_roi("0 5"), None);
        assert_eq!(parse_temporal_roi("470"), None);
        assert_eq!(parse_temporal_roi("a b"), None);
    }
}
