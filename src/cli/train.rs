//! `vigil train`: fits the classifier's class models to the motion regions of clips that
//! match their ground truth, prints the fit, writes the model and (optionally) the
//! area/dispersedness scatter of the paper's Figure 4.

use std::collections::BTreeMap;
use std::fs;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};

use vigil::core::train::{MIN_IOU, MIN_VISIBILITY, Sample, collect_samples, fit, scatter_svg};
use vigil::core::{Core, Feature, Mode, NoStopwatch};
use vigil::mot::{GtRow, parse_gt};
use vigil::source::FrameSource;
use vigil::source::y4m::{Y4mOptions, Y4mSource};

#[derive(clap::Args)]
pub struct TrainArgs {
    /// A Y4M clip (repeat for several; each needs its --gt, in the same order).
    #[arg(long = "clip", required = true)]
    pub clips: Vec<PathBuf>,
    /// The clip's ground truth (MOTChallenge: frame,id,left,top,width,height,flag,class,...).
    #[arg(long = "gt", required = true)]
    pub gts: Vec<PathBuf>,
    /// Where to write the model (TOML).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the area/dispersedness scatter with the class ellipses (SVG).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Config whose `[core]` section sets the detection the regions come from (the mode
    /// matters: paper-mode regions are difference edges, vigil-mode regions whole objects).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Features, comma-separated (area, log_area, dispersedness, aspect). Default: the
    /// mode's built-in model's.
    #[arg(long, value_delimiter = ',')]
    pub features: Option<Vec<String>>,
    /// Mahalanobis distance beyond which a region is `other`.
    #[arg(long, default_value_t = 4.0)]
    pub reject_distance: f64,
}

fn parse_feature(name: &str) -> anyhow::Result<Feature> {
    Ok(match name.trim() {
        "area" => Feature::Area,
        "log_area" => Feature::LogArea,
        "dispersedness" => Feature::Dispersedness,
        "aspect" => Feature::Aspect,
        other => bail!("unknown feature {other:?} (area, log_area, dispersedness, aspect)"),
    })
}

/// Runs the core over `clip` and collects the samples of every frame.
fn clip_samples(
    core: &mut Core,
    clip: &std::path::Path,
    gt: &[GtRow],
    out: &mut Vec<Sample>,
) -> anyhow::Result<u64> {
    let mut by_frame: BTreeMap<u64, Vec<GtRow>> = BTreeMap::new();
    for g in gt {
        by_frame.entry(g.frame).or_default().push(*g);
    }
    let mut source = Y4mSource::open(clip, Y4mOptions::default())?;
    let (w, h) = (source.info().width, source.info().height);
    let mut frames = 0;
    let empty = Vec::new();
    while let Some(frame) = source.next_frame()? {
        core.process(&frame, &NoStopwatch)
            .with_context(|| format!("{}: frame {}", clip.display(), frame.seq() + 1))?;
        let rows = by_frame.get(&(frame.seq() + 1)).unwrap_or(&empty);
        collect_samples(core, rows, w, h, out);
        frames += 1;
    }
    Ok(frames)
}

pub fn run(args: TrainArgs) -> anyhow::Result<ExitCode> {
    if args.clips.len() != args.gts.len() {
        bail!(
            "{} --clip but {} --gt: give one ground truth per clip",
            args.clips.len(),
            args.gts.len()
        );
    }
    let setup = super::replay::load_setup(args.config.as_deref())?;
    let features = match &args.features {
        Some(names) => names
            .iter()
            .map(|n| parse_feature(n))
            .collect::<anyhow::Result<Vec<_>>>()?,
        None => setup.model.features.clone(),
    };
    let mut samples = Vec::new();
    for (clip, gt_path) in args.clips.iter().zip(&args.gts) {
        let text = fs::read_to_string(gt_path)
            .with_context(|| format!("cannot read {}", gt_path.display()))?;
        let gt = parse_gt(&text, &gt_path.display().to_string())?;
        // A fresh core per clip: one clip's background is not another's.
        let mut core = Core::new(setup.config.clone(), setup.model.clone());
        core.set_ignore_mask(setup.mask.clone());
        let before = samples.len();
        let frames = clip_samples(&mut core, clip, &gt, &mut samples)?;
        println!(
            "{}: {frames} frames, {} samples",
            clip.display(),
            samples.len() - before
        );
        if samples.len() == before {
            tracing::warn!(
                clip = %clip.display(),
                gt = %gt_path.display(),
                "no samples: no motion region away from the image border lay on a person or \
                 vehicle of the ground truth at least {:.0} % visible, at IoU >= {}",
                MIN_VISIBILITY * 100.0,
                MIN_IOU
            );
        }
    }
    let model =
        fit(&samples, &features, args.reject_distance).context("cannot fit the class models")?;
    let mode = match setup.config.mode {
        Mode::Paper => "paper",
        Mode::Vigil => "vigil",
    };
    println!("fit ({mode} mode regions), features {:?}:", model.features);
    for c in &model.classes {
        println!("  {}: n = {}", c.class.as_str(), c.n);
        println!(
            "    mean       {:?}",
            c.mean.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>()
        );
        for (i, row) in c.covariance.iter().enumerate() {
            let label = if i == 0 { "covariance" } else { "          " };
            println!(
                "    {label} {:?}",
                row.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>()
            );
        }
    }
    let header = format!(
        "# Class models fitted by `vigil train` to {} samples from {} clip(s), {mode} mode regions.\n",
        samples.len(),
        args.clips.len()
    );
    fs::write(&args.out, header + &model.to_toml_string())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if let Some(svg) = &args.svg {
        fs::write(svg, scatter_svg(&samples))
            .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
