//! `vigil probe`: what a V4L2 device offers, what it grants, and whether it streams.
//!
//! Lists the device's formats, negotiates like the daemon does, captures N frames through
//! the same source and prints one JSON object: granted format, size and rate, the rate
//! measured from the driver's buffer timestamps, corrupt frames and sequence gaps.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use vigil::frame::Frame;
use vigil::source::v4l2::{self, FormatRequest, V4l2Options, V4l2Source};
use vigil::source::{FrameSource, Rational, SourceError};

#[derive(clap::Args)]
pub struct ProbeArgs {
    /// The device: /dev/videoN or a /dev/v4l/by-id/... link.
    pub device: PathBuf,
    /// Pixel format to negotiate: auto, GREY, YUYV, NV12, YU12 or MJPG.
    #[arg(long, default_value = "auto")]
    pub format: FormatRequest,
    /// Requested width (the driver may grant another).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Requested height (the driver may grant another).
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Requested frame rate, in frames per second.
    #[arg(long)]
    pub fps: Option<u32>,
    /// Frames to capture (0: only list formats and negotiate).
    #[arg(long, default_value_t = 30)]
    pub frames: u64,
    /// Give up when no frame arrives for this long (e.g. `2s`, `500ms`).
    #[arg(long, default_value = "5s", value_parser = humantime::parse_duration)]
    pub timeout: Duration,
    /// Scale frames down to WxH after capture, as the daemon's processing size does.
    #[arg(long, value_parser = parse_size)]
    pub process_size: Option<(usize, usize)>,
    /// Write the last captured grey frame to FILE as a binary PGM.
    #[arg(long)]
    pub save_frame: Option<PathBuf>,
}

/// The counts of one capture run.
#[derive(Default, serde::Serialize)]
struct Capture {
    frames: u64,
    corrupt: u64,
    /// Frames the driver's sequence numbers skipped (dropped before vigil saw them).
    sequence_gaps: u64,
    first_seq: Option<u64>,
    last_seq: Option<u64>,
    /// Frames per second from the first to the last buffer timestamp.
    measured_fps: Option<f64>,
    /// Seconds of wall time from the first `next_frame` call to the last frame.
    seconds: f64,
    mean_luma: Option<f64>,
    errors: Vec<String>,
}

pub fn run(args: ProbeArgs) -> anyhow::Result<ExitCode> {
    // The source's errors name the device already.
    let description = v4l2::describe(&args.device)?;
    let options = V4l2Options {
        format: args.format,
        width: args.width,
        height: args.height,
        fps: args.fps.map(|f| Rational::new(f, 1)),
        process_size: args.process_size,
        timeout: args.timeout,
        ..V4l2Options::new(&args.device)
    };
    let mut source =
        V4l2Source::open(&options).with_context(|| format!("opening {}", args.device.display()))?;
    let capture = capture(&mut source, args.frames, args.save_frame.as_deref())?;
    let report = serde_json::json!({
        "device": description,
        "granted": source.info(),
        "bytesperline": source.layout().bytesperline,
        "requested": {
            "format": format!("{:?}", args.format).to_uppercase(),
            "width": args.width,
            "height": args.height,
            "fps": args.fps,
        },
        "capture": capture,
    });
    let mut out = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut out, &report)?;
    writeln!(out)?;
    Ok(if capture.frames >= args.frames {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Captures `want` good frames; corrupt frames are counted and skipped, a timeout or a
/// device failure ends the run.
fn capture(source: &mut V4l2Source, want: u64, save: Option<&Path>) -> anyhow::Result<Capture> {
    let mut c = Capture::default();
    let start = Instant::now();
    let mut first_mono = None;
    let mut last: Option<Frame> = None;
    // Corrupt frames do not count towards `want`; the cap keeps a driver that corrupts
    // every frame from looping forever.
    let mut attempts = 0u64;
    while c.frames < want && attempts < want * 2 + 10 {
        attempts += 1;
        match source.next_frame() {
            Ok(Some(frame)) => {
                if let Some(prev) = c.last_seq {
                    c.sequence_gaps += frame.seq().saturating_sub(prev + 1);
                }
                c.first_seq.get_or_insert(frame.seq());
                c.last_seq = Some(frame.seq());
                let mono = frame.timestamp().mono;
                let first = *first_mono.get_or_insert(mono);
                if c.frames > 0 && mono > first {
                    c.measured_fps = Some(c.frames as f64 / (mono - first).as_secs_f64());
                }
                c.frames += 1;
                c.seconds = start.elapsed().as_secs_f64();
                last = Some(frame);
            }
            Ok(None) => break,
            Err(SourceError::CorruptFrame { seq, reason }) => {
                c.corrupt += 1;
                c.errors.push(format!("frame {seq}: {reason}"));
            }
            Err(e) => {
                c.errors.push(e.to_string());
                break;
            }
        }
    }
    if let Some(frame) = &last {
        let sum: u64 = frame.to_packed().iter().map(|&v| u64::from(v)).sum();
        c.mean_luma = Some(sum as f64 / (frame.width() * frame.height()) as f64);
        if let Some(path) = save {
            write_pgm(path, frame)?;
        }
    } else if save.is_some() {
        bail!("no frame was captured, so there is nothing to save");
    }
    Ok(c)
}

fn write_pgm(path: &Path, frame: &Frame) -> anyhow::Result<()> {
    let mut data = format!("P5\n{} {}\n255\n", frame.width(), frame.height()).into_bytes();
    data.extend_from_slice(&frame.to_packed());
    std::fs::write(path, data).with_context(|| format!("writing {}", path.display()))
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.parse::<usize>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT with positive numbers"))
    };
    Ok((parse(w)?, parse(h)?))
}
