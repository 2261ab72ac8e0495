//! The V4L2 conversions on real driver buffers: one buffer of each format, saved from vivid
//! (GREY, YUYV, NV12, YU12) and v4l2loopback (MJPG) by `tests/v4l2-vm/guest/capture-testdata.sh`.
//! The expected luma of each is ffmpeg's (`-vf extractplanes=y`), an independent decoder,
//! stored next to the buffer as `NAME.luma` and regenerated with `VIGIL_REGEN_GOLDEN=1`.

use std::path::{Path, PathBuf};
use std::process::Command;

use vigil::source::convert::{ConvertError, Layout, PixelFormat, to_luma};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("testdata/v4l2")
}

fn regen() -> bool {
    std::env::var_os("VIGIL_REGEN_GOLDEN").is_some_and(|v| v == "1")
}

/// A saved buffer and the layout the driver reported for it (the `.json` sidecar).
struct Buffer {
    name: &'static str,
    layout: Layout,
    data: Vec<u8>,
}

fn load(name: &'static str) -> Buffer {
    let meta: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir().join(format!("{name}.json"))).expect("sidecar"),
    )
    .expect("sidecar is JSON");
    let fourcc = meta["format"].as_str().expect("format").as_bytes();
    let layout = Layout {
        format: PixelFormat::from_fourcc(fourcc.try_into().expect("4 bytes")).expect("supported"),
        width: meta["width"].as_u64().expect("width") as usize,
        height: meta["height"].as_u64().expect("height") as usize,
        bytesperline: meta["bytesperline"].as_u64().expect("bytesperline") as usize,
    };
    let data = std::fs::read(dir().join(format!("{name}.raw"))).expect("buffer");
    assert_eq!(
        data.len() as u64,
        meta["bytes"].as_u64().unwrap(),
        "{name}: bytesused"
    );
    Buffer { name, layout, data }
}

/// ffmpeg's input arguments for a raw buffer: the padded row width goes in as the picture
/// width and is cropped off again, so ffmpeg sees the driver's exact bytes.
fn ffmpeg_input(layout: &Layout) -> Vec<String> {
    let (pix, step) = match layout.format {
        PixelFormat::Grey => ("gray", 1),
        PixelFormat::Yuyv => ("yuyv422", 2),
        PixelFormat::Nv12 => ("nv12", 1),
        PixelFormat::Yu12 => ("yuv420p", 1),
        PixelFormat::Mjpg => return vec!["-f".into(), "mjpeg".into()],
    };
    let padded = layout.bytesperline.max(layout.width * step) / step;
    vec![
        "-f".into(),
        "rawvideo".into(),
        "-pix_fmt".into(),
        pix.into(),
        "-s".into(),
        format!("{padded}x{}", layout.height),
    ]
}

/// ffmpeg's luma plane of `input`, cropped to the picture.
fn ffmpeg_luma(layout: &Layout, input: &Path, output: &Path) {
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y"])
        .args(ffmpeg_input(layout))
        .arg("-i")
        .arg(input)
        .args(["-frames:v", "1", "-vf"])
        .arg(format!(
            "crop={}:{}:0:0,{}extractplanes=y",
            layout.width,
            layout.height,
            // extractplanes takes only planar input. Packed YUYV and semi-planar NV12 go
            // through yuv444p, which keeps luma as it is (both are limited range); GREY and
            // full-range JPEG must not, or swscale would rescale their range.
            match layout.format {
                PixelFormat::Yuyv | PixelFormat::Nv12 => "format=yuv444p,",
                _ => "",
            }
        ))
        .args(["-f", "rawvideo", "-pix_fmt", "gray"])
        .arg(output)
        .status()
        .expect("ffmpeg runs (install it: apt-get install ffmpeg)");
    assert!(status.success(), "ffmpeg failed on {}", input.display());
}

/// The golden luma for `name`, regenerated from `input` with ffmpeg when asked.
fn golden(name: &str, layout: &Layout, input: &Path) -> Vec<u8> {
    let path = dir().join(format!("{name}.luma"));
    if regen() {
        ffmpeg_luma(layout, input, &path);
    }
    let data = std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; regenerate with VIGIL_REGEN_GOLDEN=1",
            path.display()
        )
    });
    assert_eq!(data.len(), layout.width * layout.height, "{name}.luma size");
    data
}

fn convert(b: &Buffer, data: &[u8]) -> Result<Vec<u8>, ConvertError> {
    let mut out = vec![0; b.layout.width * b.layout.height];
    to_luma(&b.layout, data, &mut out).map(|()| out)
}

fn check_exact(name: &'static str) {
    let b = load(name);
    let expected = golden(name, &b.layout, &dir().join(format!("{name}.raw")));
    let got = convert(&b, &b.data).unwrap_or_else(|e| panic!("{name}: {e}"));
    let first_diff = got.iter().zip(&expected).position(|(a, b)| a != b);
    assert_eq!(first_diff, None, "{}: luma differs from ffmpeg's", b.name);
    // The picture has content (vivid's eight colour bars), so equality is not trivially met.
    let distinct = {
        let mut seen = [false; 256];
        got.iter().for_each(|&v| seen[v as usize] = true);
        seen.iter().filter(|&&s| s).count()
    };
    assert!(distinct >= 8, "{name}: only {distinct} grey levels");
}

#[test]
fn vivid_grey_matches_ffmpeg() {
    check_exact("vivid-grey-320x180");
}

#[test]
fn vivid_grey_with_padded_rows_matches_ffmpeg() {
    let b = load("vivid-grey-320x180-bpl384");
    assert_eq!(b.layout.bytesperline, 384, "the driver granted padded rows");
    check_exact("vivid-grey-320x180-bpl384");
}

#[test]
fn vivid_yuyv_matches_ffmpeg() {
    check_exact("vivid-yuyv-320x180");
}

#[test]
fn vivid_nv12_matches_ffmpeg() {
    check_exact("vivid-nv12-320x180");
}

#[test]
fn vivid_yu12_matches_ffmpeg() {
    check_exact("vivid-yu12-320x180");
}

/// JPEG decoders may differ by a rounding step in the IDCT; anything beyond that is a bug.
fn assert_close(name: &str, got: &[u8], expected: &[u8]) {
    let diffs: Vec<u32> = got
        .iter()
        .zip(expected)
        .map(|(&a, &b)| u32::from(a.abs_diff(b)))
        .collect();
    let max = diffs.iter().copied().max().unwrap_or(0);
    let mean = diffs.iter().sum::<u32>() as f64 / diffs.len() as f64;
    assert!(
        max <= 3 && mean < 0.5,
        "{name}: luma differs from ffmpeg's: max {max}, mean {mean:.3}"
    );
}

const MJPG: &str = "loopback-mjpg-320x240";

#[test]
fn loopback_mjpg_matches_ffmpeg() {
    let b = load(MJPG);
    let expected = golden(MJPG, &b.layout, &dir().join(format!("{MJPG}.raw")));
    let got = convert(&b, &b.data).expect("decodes");
    assert_close(MJPG, &got, &expected);
}

#[test]
fn truncated_mjpg_is_corrupt() {
    let b = load(MJPG);
    for cut in [b.data.len() / 2, b.data.len() - 2, 600, 3] {
        let err = convert(&b, &b.data[..cut]).expect_err("a truncated JPEG is an error");
        assert!(
            matches!(err, ConvertError::Jpeg(_)),
            "cut at {cut}: {err:?}"
        );
    }
}

#[test]
fn damaged_mjpg_headers_are_corrupt() {
    let b = load(MJPG);
    // A frame whose SOF says another size (a camera switching modes mid-stream).
    let sof = find_marker(&b.data, 0xC0).expect("baseline SOF");
    let mut resized = b.data.clone();
    resized[sof + 5..sof + 7].copy_from_slice(&100u16.to_be_bytes());
    assert!(matches!(
        convert(&b, &resized),
        Err(ConvertError::JpegSize { got_h: 100, .. })
    ));
    // Start-of-image overwritten.
    let mut no_soi = b.data.clone();
    no_soi[1] = 0;
    assert!(matches!(convert(&b, &no_soi), Err(ConvertError::Jpeg(_))));
    // The quantisation table segment destroyed.
    let dqt = find_marker(&b.data, 0xDB).expect("DQT");
    let mut no_dqt = b.data.clone();
    no_dqt[dqt + 1] = 0x01;
    assert!(convert(&b, &no_dqt).is_err());
}

/// Webcams often send MJPEG without Huffman tables, relying on the standard ones (T.81
/// K.3). The real frame is re-encoded by ffmpeg with the standard tables (`-huffman
/// default`), its DHT segments are cut out, and the result must decode to ffmpeg's luma of
/// the complete file.
#[test]
fn mjpg_without_huffman_tables_uses_the_standard_ones() {
    let b = load(MJPG);
    let std_tables = dir().join(format!("{MJPG}-stdhuff.jpg"));
    if regen() {
        let status = Command::new("ffmpeg")
            .args(["-v", "error", "-y", "-f", "mjpeg", "-i"])
            .arg(dir().join(format!("{MJPG}.raw")))
            .args([
                "-frames:v",
                "1",
                "-c:v",
                "mjpeg",
                "-huffman",
                "default",
                "-q:v",
                "3",
            ])
            .args(["-f", "mjpeg"])
            .arg(&std_tables)
            .status()
            .expect("ffmpeg runs");
        assert!(status.success());
    }
    let full = std::fs::read(&std_tables).expect("stdhuff JPEG; VIGIL_REGEN_GOLDEN=1");
    let expected = golden(&format!("{MJPG}-stdhuff"), &b.layout, &std_tables);
    let stripped = strip_segments(&full, 0xC4);
    assert!(
        find_marker(&stripped, 0xC4).is_none() && stripped.len() < full.len(),
        "DHT removed"
    );
    let got = convert(&b, &stripped).expect("decodes with the standard tables");
    assert_close("MJPG without DHT", &got, &expected);
}

/// Offset of the first marker segment `FF code` before the scan.
fn find_marker(data: &[u8], code: u8) -> Option<usize> {
    let mut i = 2;
    while i + 4 <= data.len() && data[i] == 0xFF {
        if data[i + 1] == code {
            return Some(i);
        }
        if data[i + 1] == 0xDA {
            return None;
        }
        i += 2 + usize::from(u16::from_be_bytes([data[i + 2], data[i + 3]]));
    }
    None
}

/// `data` without its header segments `FF code`.
fn strip_segments(data: &[u8], code: u8) -> Vec<u8> {
    let mut out = data[..2].to_vec();
    let mut i = 2;
    while i + 4 <= data.len() && data[i] == 0xFF && data[i + 1] != 0xDA {
        let len = 2 + usize::from(u16::from_be_bytes([data[i + 2], data[i + 3]]));
        if data[i + 1] != code {
            out.extend_from_slice(&data[i..i + len]);
        }
        i += len;
    }
    out.extend_from_slice(&data[i..]);
    out
}
