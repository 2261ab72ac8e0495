//! Y4M against the real ffmpeg and ffprobe, and [`Y4mSource`] as the daemon will use it
//! (looping, real-time pacing). Needs ffmpeg and ffprobe (`.ci/ensure-deps test`).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use vigil::frame::Frame;
use vigil::source::y4m::{Colourspace, Y4mOptions, Y4mReader, Y4mSource, Y4mWriter};
use vigil::source::{FrameSource, Rational, SourceKind};

fn run(cmd: &mut Command) -> Vec<u8> {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?} (ffmpeg: .ci/ensure-deps test): {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn ffmpeg(args: &[&str]) -> Vec<u8> {
    run(Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-y"])
        .args(args))
}

/// A moving gradient: different in every frame and every pixel row.
fn test_frame(w: usize, h: usize, seq: u64) -> Frame {
    let data = (0..w * h)
        .map(|i| ((i % w) * 3 + (i / w) * 7 + seq as usize * 11) as u8)
        .collect();
    Frame::from_vec(w, h, data, seq).unwrap()
}

fn write_clip(path: &Path, w: usize, h: usize, frames: u64, fps: Rational, cs: Colourspace) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut writer = Y4mWriter::new(file, w, h, fps, cs).unwrap();
    for seq in 0..frames {
        writer.write_frame(&test_frame(w, h, seq)).unwrap();
    }
    writer.flush().unwrap();
}

/// All frames' luma as vigil reads it, concatenated.
fn vigil_luma(path: &Path) -> Vec<u8> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = Y4mReader::new(file, path.display().to_string()).unwrap();
    let mut out = Vec::new();
    while let Some(f) = reader.read_frame().unwrap() {
        out.extend(f.to_packed());
    }
    out
}

#[test]
fn ffprobe_counts_the_frames_vigil_writes() {
    let dir = tempfile::tempdir().unwrap();
    for cs in [Colourspace::Mono, Colourspace::C420jpeg, Colourspace::C444] {
        let clip = dir.path().join(format!("{cs}.y4m"));
        write_clip(&clip, 64, 48, 7, Rational::new(15, 1), cs);
        let out = run(Command::new("ffprobe")
            .args([
                "-v",
                "error",
                "-count_frames",
                "-select_streams",
                "v:0",
                "-show_entries",
                "stream=nb_read_frames,width,height,r_frame_rate",
                "-of",
                "default=noprint_wrappers=1",
            ])
            .arg(&clip));
        let text = String::from_utf8(out).unwrap();
        for want in [
            "width=64",
            "height=48",
            "r_frame_rate=15/1",
            "nb_read_frames=7",
        ] {
            assert!(
                text.lines().any(|l| l == want),
                "{cs}: no {want} in\n{text}"
            );
        }
    }
}

#[test]
fn ffmpeg_decodes_vigils_luma_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.y4m");
    write_clip(&clip, 32, 24, 3, Rational::new(15, 1), Colourspace::Mono);
    let raw = ffmpeg(&[
        "-i",
        clip.to_str().unwrap(),
        "-f",
        "rawvideo",
        "-pix_fmt",
        "gray",
        "-",
    ]);
    let want: Vec<u8> = (0..3)
        .flat_map(|s| test_frame(32, 24, s).to_packed())
        .collect();
    assert_eq!(raw, want);
}

const TESTSRC: &str = "testsrc2=size=64x48:rate=15";

/// ffmpeg writes `-pix_fmt gray` as `Cmono XCOLORRANGE=FULL`; vigil reads the same bytes as
/// ffmpeg's own raw grey output of that clip.
#[test]
fn reads_ffmpeg_gray_clips() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("gray.y4m");
    let clip_s = clip.to_str().unwrap();
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        TESTSRC,
        "-frames:v",
        "10",
        "-pix_fmt",
        "gray",
        "-f",
        "yuv4mpegpipe",
        clip_s,
    ]);
    let header = std::fs::read(&clip).unwrap();
    assert!(header.starts_with(b"YUV4MPEG2 W64 H48 F15:1 Ip A1:1 Cmono XCOLORRANGE=FULL\n"));
    let raw = ffmpeg(&["-i", clip_s, "-f", "rawvideo", "-pix_fmt", "gray", "-"]);
    assert_eq!(raw.len(), 10 * 64 * 48);
    assert_eq!(vigil_luma(&clip), raw);
}

/// Colour clips: vigil takes the stored Y plane (ffmpeg's `extractplanes=y`). ffmpeg's
/// `-pix_fmt gray` conversion of these limited-range clips is *not* the Y plane: it stretches
/// 16-235 to 0-255, which vigil does not do (see src/source/y4m.rs).
#[test]
fn reads_ffmpeg_colour_clips() {
    let dir = tempfile::tempdir().unwrap();
    // testsrc2 rounds its size to even; scaling makes the odd sizes (chroma rounds up).
    // `-strict -1` lets ffmpeg write C444alpha, which it calls unofficial.
    for (pix_fmt, (w, h), tag) in [
        ("yuv420p", (64, 48), "C420jpeg"),
        ("yuv420p", (63, 47), "C420jpeg"),
        ("yuv422p", (63, 47), "C422"),
        ("yuv444p", (64, 48), "C444"),
        ("yuva444p", (64, 48), "C444alpha"),
    ] {
        let clip = dir.path().join(format!("{pix_fmt}_{w}x{h}.y4m"));
        let clip_s = clip.to_str().unwrap();
        let scale = format!("scale={w}:{h}");
        #[rustfmt::skip]
        ffmpeg(&[
            "-f", "lavfi", "-i", TESTSRC, "-frames:v", "10", "-vf", &scale,
            "-pix_fmt", pix_fmt, "-strict", "-1", "-f", "yuv4mpegpipe", clip_s,
        ]);
        let text = std::fs::read(&clip).unwrap();
        let first_line = String::from_utf8_lossy(text.split(|b| *b == b'\n').next().unwrap());
        let want = format!("YUV4MPEG2 W{w} H{h} F15:1 ");
        assert!(
            first_line.starts_with(&want) && first_line.contains(&format!(" {tag}")),
            "{pix_fmt}: {first_line}"
        );
        #[rustfmt::skip]
        let y = ffmpeg(&[
            "-i", clip_s, "-vf", "extractplanes=y", "-f", "rawvideo", "-pix_fmt", "gray", "-",
        ]);
        assert_eq!(y.len(), 10 * w * h, "{pix_fmt} {w}x{h}");
        assert_eq!(vigil_luma(&clip), y, "{pix_fmt} {w}x{h}");
    }
}

#[test]
fn source_describes_the_clip() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.y4m");
    write_clip(
        &clip,
        16,
        8,
        2,
        Rational::new(30000, 1001),
        Colourspace::C420jpeg,
    );
    let src = Y4mSource::open(&clip, Y4mOptions::default()).unwrap();
    let info = src.info();
    assert_eq!(info.kind, SourceKind::Y4m);
    assert_eq!((info.width, info.height), (16, 8));
    assert_eq!(info.fps, Some(Rational::new(30000, 1001)));
    assert_eq!(info.format, "C420jpeg");
    assert_eq!(info.name, clip.display().to_string());
}

#[test]
fn looping_restarts_with_increasing_seq() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.y4m");
    write_clip(&clip, 8, 4, 3, Rational::new(15, 1), Colourspace::Mono);
    let mut src = Y4mSource::open(
        &clip,
        Y4mOptions {
            looping: true,
            realtime: false,
        },
    )
    .unwrap();
    let mut last_mono = None;
    for seq in 0..8u64 {
        let f = src
            .next_frame()
            .unwrap()
            .expect("a looping source does not end");
        assert_eq!(f.seq(), seq);
        assert_eq!(
            f.to_packed(),
            test_frame(8, 4, seq % 3).to_packed(),
            "frame {seq}"
        );
        let mono = f.timestamp().mono;
        assert!(
            last_mono.is_none_or(|m| mono > m),
            "timestamps increase across loops"
        );
        last_mono = Some(mono);
    }
    let mut once = Y4mSource::open(&clip, Y4mOptions::default()).unwrap();
    for _ in 0..3 {
        assert!(once.next_frame().unwrap().is_some());
    }
    assert!(
        once.next_frame().unwrap().is_none(),
        "without looping the clip ends"
    );
}

#[test]
fn looping_an_empty_clip_ends() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("empty.y4m");
    write_clip(&clip, 8, 4, 0, Rational::new(15, 1), Colourspace::Mono);
    let options = Y4mOptions {
        looping: true,
        realtime: false,
    };
    let mut src = Y4mSource::open(&clip, options).unwrap();
    assert!(src.next_frame().unwrap().is_none());
}

/// Frames come no faster than the stream's rate. Only a lower bound is checked: a loaded
/// machine may deliver late, never early.
#[test]
fn realtime_pacing_is_never_early() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.y4m");
    write_clip(&clip, 8, 4, 4, Rational::new(50, 1), Colourspace::Mono);
    let options = Y4mOptions {
        realtime: true,
        looping: false,
    };
    let mut src = Y4mSource::open(&clip, options).unwrap();
    let period = Duration::from_millis(20);
    let start = Instant::now();
    for k in 0..4u32 {
        let f = src.next_frame().unwrap().unwrap();
        assert!(start.elapsed() >= period * k, "frame {k} came early");
        assert_eq!(f.seq(), u64::from(k));
    }
    assert!(src.next_frame().unwrap().is_none());
}

#[test]
fn source_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("cut.y4m");
    write_clip(&clip, 8, 4, 2, Rational::new(15, 1), Colourspace::Mono);
    let bytes = std::fs::read(&clip).unwrap();
    std::fs::write(&clip, &bytes[..bytes.len() - 5]).unwrap();
    let mut src = Y4mSource::open(&clip, Y4mOptions::default()).unwrap();
    assert!(src.next_frame().unwrap().is_some());
    let e = src.next_frame().unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: frame 2, byte offset", clip.display())),
        "{e}"
    );
    assert!(e.contains("truncated"), "{e}");

    let missing = dir.path().join("missing.y4m");
    let e = Y4mSource::open(&missing, Y4mOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("missing.y4m"), "{e}");
    let options = Y4mOptions {
        looping: true,
        realtime: false,
    };
    let e = Y4mSource::open(Path::new("-"), options).err().unwrap();
    assert!(e.to_string().contains("standard input cannot loop"), "{e}");
}

/// Deeper-than-8-bit clips from ffmpeg are refused with the offending header parameter.
#[test]
fn refuses_ffmpeg_high_bit_depth_clips() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("p10.y4m");
    #[rustfmt::skip]
    ffmpeg(&[
        "-f", "lavfi", "-i", TESTSRC, "-frames:v", "1", "-pix_fmt", "yuv420p10le",
        "-strict", "-1", "-f", "yuv4mpegpipe", clip.to_str().unwrap(),
    ]);
    let header = std::fs::read(&clip).unwrap();
    let c_at = header.windows(8).position(|w| w == b" C420p10").unwrap() + 1;
    let file = std::io::BufReader::new(std::fs::File::open(&clip).unwrap());
    let e = Y4mReader::new(file, "p10.y4m")
        .err()
        .expect("10-bit is refused");
    assert_eq!((e.frame, e.offset), (None, c_at as u64));
    assert!(
        e.to_string().contains("unsupported colourspace \"420p10\""),
        "{e}"
    );
}
