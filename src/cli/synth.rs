//! `vigil synth`: render a synthetic camera scene to DIR/clip.y4m with its ground truth in
//! DIR/gt.txt, optionally with PNG snapshots for people to look at.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use vigil::frame::{Frame, FramePool, Timestamp};
use vigil::mot::{CLASS_VEHICLE, GtRow, write_gt_row};
use vigil::source::Rational;
use vigil::source::y4m::{Colourspace, Y4mWriter};
use vigil::synth::{self, RenderOptions, Renderer};

#[derive(clap::Args)]
pub struct SynthArgs {
    /// Scene to render (see --list).
    #[arg(long, required_unless_present = "list")]
    scene: Option<String>,
    /// Seed: the same seed gives the same bytes; others vary positions, speeds, looks.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (created if missing).
    #[arg(long, required_unless_present = "list")]
    out: Option<PathBuf>,
    /// Number of frames (default: the scene's nominal length at --fps).
    #[arg(long)]
    frames: Option<usize>,
    /// Frame size, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240", value_parser = parse_size)]
    size: (usize, usize),
    /// Frame rate: an integer or a ratio such as 30000/1001.
    #[arg(long, default_value = "15", value_parser = parse_fps)]
    fps: Rational,
    /// Force JPEG-like blockiness on or off (default: as the scene has it).
    #[arg(long)]
    blockiness: Option<bool>,
    /// Also write every Nth frame as DIR/frame-NNNNNN.png (N >= 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    png_every: Option<u64>,
    /// Draw the ground-truth boxes on the PNGs (people green, vehicles red).
    #[arg(long, requires = "png_every")]
    boxes: bool,
    /// List the scenes and exit.
    #[arg(long)]
    list: bool,
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{s:?} is not WIDTHxHEIGHT"))
    };
    Ok((num(w)?, num(h)?))
}

fn parse_fps(s: &str) -> Result<Rational, String> {
    let bad = || format!("{s:?} is not a frame rate (an integer or NUM/DEN)");
    let (n, d) = s.split_once('/').unwrap_or((s, "1"));
    let num = n.trim().parse::<u32>().map_err(|_| bad())?;
    let den = d.trim().parse::<u32>().map_err(|_| bad())?;
    if num == 0 || den == 0 {
        return Err(bad());
    }
    Ok(Rational::new(num, den))
}

pub fn run(args: SynthArgs) -> anyhow::Result<ExitCode> {
    if args.list {
        let width = synth::scene_names().map(str::len).max().unwrap_or(0);
        for s in synth::scenes() {
            println!("{:width$}  {}", s.name, s.description);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (Some(scene), Some(out)) = (args.scene.as_deref(), args.out.as_deref()) else {
        bail!("--scene and --out are required unless --list is given");
    };
    let options = RenderOptions {
        width: args.size.0,
        height: args.size.1,
        fps: args.fps.as_f64(),
        frames: args.frames,
        blockiness: args.blockiness,
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(scene, args.seed, &options)
        .with_context(|| format!("cannot render scene {scene:?}"))?;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let clip_path = out.join("clip.y4m");
    let gt_path = out.join("gt.txt");
    let clip = File::create(&clip_path)
        .with_context(|| format!("cannot create {}", clip_path.display()))?;
    let (w, h) = (renderer.width(), renderer.height());
    let mut writer = Y4mWriter::new(BufWriter::new(clip), w, h, args.fps, Colourspace::Mono)
        .with_context(|| format!("cannot write {}", clip_path.display()))?;
    let mut gt = String::new();
    let mut truth = Vec::new();
    let pool = FramePool::new(2);
    for index in 0..renderer.frame_count() {
        truth.clear();
        let mut buf = pool.take(w * h);
        renderer.render_into(index, buf.as_mut_slice(), w, &mut truth)?;
        let frame = Frame::new(
            buf,
            w,
            h,
            w,
            index as u64,
            Timestamp::from_stream_offset(std::time::Duration::ZERO),
        )?;
        writer
            .write_frame(&frame)
            .with_context(|| format!("cannot write frame {index} to {}", clip_path.display()))?;
        for row in &truth {
            write_gt_row(&mut gt, row);
        }
        if let Some(n) = args.png_every {
            if index as u64 % n == 0 {
                let path = out.join(format!("frame-{index:06}.png"));
                let boxes = if args.boxes { &truth[..] } else { &[] };
                write_png(&path, frame.data(), w, h, boxes)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
    }
    writer
        .flush()
        .with_context(|| format!("cannot write {}", clip_path.display()))?;
    fs::write(&gt_path, gt).with_context(|| format!("cannot write {}", gt_path.display()))?;
    tracing::info!(
        scene,
        seed = args.seed,
        frames = renderer.frame_count(),
        width = w,
        height = h,
        "wrote {} and {}",
        clip_path.display(),
        gt_path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Writes a grey frame as an RGB PNG, with box outlines in colour.
fn write_png(path: &Path, grey: &[u8], w: usize, h: usize, boxes: &[GtRow]) -> anyhow::Result<()> {
    let mut rgb: Vec<u8> = grey.iter().flat_map(|&v| [v, v, v]).collect();
    for b in boxes {
        let colour = if b.class == CLASS_VEHICLE {
            [255, 40, 40]
        } else {
            [40, 255, 40]
        };
        let (x0, y0) = (b.bbox.left as usize, b.bbox.top as usize);
        let x1 = (x0 + b.bbox.width as usize).saturating_sub(1).min(w - 1);
        let y1 = (y0 + b.bbox.height as usize).saturating_sub(1).min(h - 1);
        let mut put =
            |x: usize, y: usize| rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&colour);
        for x in x0..=x1 {
            put(x, y0);
            put(x, y1);
        }
        for y in y0..=y1 {
            put(x0, y);
            put(x1, y);
        }
    }
    let file = BufWriter::new(File::create(path)?);
    let mut enc = png::Encoder::new(file, w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut png = enc.write_header()?;
    png.write_image_data(&rgb)?;
    png.finish()?;
    Ok(())
}
