//! `vigil score-motion`: runs the vision core over a Y4M clip and scores its motion image,
//! frame by frame, against CDnet ground-truth masks (pixel precision, recall, F-measure).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};

use vigil::core::{Core, NoStopwatch};
use vigil::eval::pixel::{PixelCounts, decode_mask_png, parse_temporal_roi};
use vigil::source::FrameSource;
use vigil::source::y4m::{Y4mOptions, Y4mSource};

use super::replay::load_setup;

#[derive(clap::Args)]
pub struct ScoreMotionArgs {
    /// Y4M clip to run (frame N, 1-based, is CDnet's gtNNNNNN.png).
    pub input: PathBuf,
    /// CDnet video folder: `groundtruth/gt000001.png`... and `temporalROI.txt`.
    #[arg(long)]
    pub cdnet: PathBuf,
    /// TOML file whose `[core]` section configures the core, as for `vigil replay`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// First evaluated frame (1-based); default: from `temporalROI.txt`, else 1.
    #[arg(long)]
    pub first: Option<u64>,
    /// Last evaluated frame (1-based); default: from `temporalROI.txt`, else the clip's last.
    #[arg(long)]
    pub last: Option<u64>,
    /// Print JSON: tp, fp, fn, tn, frames (evaluated), precision, recall, f_measure,
    /// frames_run.
    #[arg(long)]
    pub json: bool,
    /// Also write the motion image (0/255) of every Nth evaluated frame as
    /// DIR/motion-NNNNNN.pgm, to see what the core sees.
    #[arg(long, value_name = "DIR")]
    pub motion_out: Option<PathBuf>,
    /// With --motion-out: every how many evaluated frames (N >= 1).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
}

/// The evaluated frame range: flags first, then `temporalROI.txt`, then the whole clip.
fn frame_range(args: &ScoreMotionArgs) -> anyhow::Result<(u64, Option<u64>)> {
    let roi_path = args.cdnet.join("temporalROI.txt");
    let roi = match fs::read_to_string(&roi_path) {
        Ok(text) => Some(parse_temporal_roi(&text).with_context(|| {
            format!(
                "{}: expected two frame numbers, first <= last",
                roi_path.display()
            )
        })?),
        Err(_) => None,
    };
    let first = args.first.or(roi.map(|r| r.0)).unwrap_or(1);
    let last = args.last.or(roi.map(|r| r.1));
    if first == 0 || last.is_some_and(|l| l < first) {
        bail!("frame range {first}..{last:?} is empty (frames are 1-based)");
    }
    Ok((first, last))
}

fn read_mask(dir: &Path, frame: u64, width: usize, height: usize) -> anyhow::Result<Vec<u8>> {
    let path = dir.join("groundtruth").join(format!("gt{frame:06}.png"));
    let bytes = fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let img = decode_mask_png(&bytes).with_context(|| path.display().to_string())?;
    if (img.width, img.height) != (width, height) {
        bail!(
            "{}: mask is {}x{}, the clip {width}x{height}",
            path.display(),
            img.width,
            img.height
        );
    }
    Ok(img.data)
}

fn write_pgm(
    dir: &Path,
    frame: u64,
    width: usize,
    height: usize,
    motion: &[u8],
) -> anyhow::Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(format!("motion-{frame:06}.pgm"));
    let mut bytes = format!("P5\n{width} {height}\n255\n").into_bytes();
    bytes.extend(motion.iter().map(|&m| if m != 0 { 255 } else { 0 }));
    fs::write(&path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

pub fn run(args: ScoreMotionArgs) -> anyhow::Result<ExitCode> {
    let (first, last) = frame_range(&args)?;
    let setup = load_setup(args.config.as_deref())?;
    let mut source = Y4mSource::open(&args.input, Y4mOptions::default())?;
    let mut core = Core::new(setup.config, setup.model);
    core.set_ignore_mask(setup.mask);
    let mut counts = PixelCounts::default();
    let mut frames_run = 0u64;
    while let Some(frame) = source.next_frame()? {
        let n = frame.seq() + 1;
        if last.is_some_and(|l| n > l) {
            break;
        }
        core.process(&frame, &NoStopwatch)
            .with_context(|| format!("{}: frame {n}", args.input.display()))?;
        frames_run += 1;
        if n >= first {
            let mask = read_mask(&args.cdnet, n, frame.width(), frame.height())?;
            counts
                .add_frame(core.motion_image(), &mask)
                .with_context(|| format!("frame {n}"))?;
            if let Some(dir) = args
                .motion_out
                .as_deref()
                .filter(|_| (n - first) % args.every == 0)
            {
                write_pgm(dir, n, frame.width(), frame.height(), core.motion_image())?;
            }
        }
    }
    if let Some(l) = last.filter(|&l| frames_run < l) {
        bail!(
            "{} has {frames_run} frames; the evaluated range ends at frame {l}",
            args.input.display()
        );
    }
    if counts.frames == 0 {
        bail!(
            "no frame of {} is in the evaluated range",
            args.input.display()
        );
    }
    let summary = counts.summary();
    if args.json {
        let mut v = serde_json::to_value(summary)?;
        v["frames_run"] = frames_run.into();
        v["first"] = first.into();
        v["last"] = (first + counts.frames - 1).into();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: frames {first}-{} of {frames_run}",
            args.input.display(),
            first + counts.frames - 1
        );
        print!("{summary}");
    }
    Ok(ExitCode::SUCCESS)
}
