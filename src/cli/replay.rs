//! `vigil replay`: runs the vision core over every frame of a Y4M clip (or standard input),
//! writing MOTChallenge rows, events as JSON lines and per-stage times.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;

use vigil::config::{Config, ConfigError};
use vigil::core::{ClassifierModel, Core, CoreConfig, StageTimes, Stopwatch};
use vigil::mot::push_target_rows;
use vigil::source::FrameSource;
use vigil::source::y4m::{Y4mOptions, Y4mSource};

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// Y4M clip to run, or `-` for standard input.
    pub input: PathBuf,
    /// The daemon's config file (`config/vigil.toml`): `[core]` configures the core,
    /// `classifier.model` names class models, `mask.file` an ignore mask; the other
    /// sections are checked and otherwise left to the daemon.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write tracker output in MOTChallenge form: frame,id,left,top,width,height,conf,class,-1,-1.
    #[arg(long)]
    pub mot: Option<PathBuf>,
    /// Write events as JSON lines.
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Print frames, frames per second and time per stage.
    #[arg(long)]
    pub stats: bool,
}

/// The wall clock, for stage times.
pub struct MonotonicClock(Instant);

impl Stopwatch for MonotonicClock {
    fn now_ns(&self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

/// What replay reads from a config file: the core's parameters, class models and an
/// optional PGM ignore mask.
pub struct ReplaySetup {
    pub config: CoreConfig,
    pub model: ClassifierModel,
    pub mask: Option<vigil::core::IgnoreMask>,
}

/// Reads the config file the daemon reads (`config/vigil.toml`; every section is checked,
/// and every problem reported at once) and takes from it `[core]`, the class models
/// `classifier.model` names and the ignore mask `mask.file` names. Without a file, the
/// defaults and the built-in model of the default mode.
pub fn load_setup(path: Option<&Path>) -> anyhow::Result<ReplaySetup> {
    let config = match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    };
    let mut problems = Vec::new();
    match config.model_and_mask(&mut problems) {
        Some((model, mask)) => Ok(ReplaySetup {
            config: config.core,
            model,
            mask,
        }),
        None => Err(ConfigError {
            origin: path.map_or("<defaults>".into(), |p| p.display().to_string()),
            problems,
        }
        .into()),
    }
}

fn create(path: &Path) -> anyhow::Result<BufWriter<fs::File>> {
    Ok(BufWriter::new(fs::File::create(path).with_context(
        || format!("cannot create {}", path.display()),
    )?))
}

pub fn run(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let setup = load_setup(args.config.as_deref())?;
    let mut source = Y4mSource::open(&args.input, Y4mOptions::default())?;
    let mut core = Core::new(setup.config, setup.model);
    core.set_ignore_mask(setup.mask);
    let mut mot = args.mot.as_deref().map(create).transpose()?;
    let mut events = args.events.as_deref().map(create).transpose()?;
    let clock = MonotonicClock(Instant::now());
    let started = Instant::now();
    let mut frames = 0u64;
    let mut sum = StageTimes::default();
    let mut line = String::new();
    while let Some(frame) = source.next_frame()? {
        let out = core
            .process(&frame, &clock)
            .with_context(|| format!("{}: frame {}", args.input.display(), frame.seq() + 1))?;
        frames += 1;
        let t = out.stats.times;
        sum.difference_ns += t.difference_ns;
        sum.regions_ns += t.regions_ns;
        sum.classify_ns += t.classify_ns;
        sum.track_ns += t.track_ns;
        sum.total_ns += t.total_ns;
        if let Some(w) = mot.as_mut() {
            line.clear();
            push_target_rows(&mut line, out.stats.seq + 1, &out.targets);
            w.write_all(line.as_bytes())?;
        }
        if let Some(w) = events.as_mut() {
            for e in &out.events {
                serde_json::to_writer(&mut *w, e)?;
                w.write_all(b"\n")?;
            }
        }
    }
    if let Some(mut w) = mot {
        w.flush()?;
    }
    if let Some(mut w) = events {
        w.flush()?;
    }
    if args.stats {
        let secs = started.elapsed().as_secs_f64();
        let per = |ns: u64| ns as f64 / frames.max(1) as f64 / 1e3;
        println!("frames: {frames}");
        println!(
            "wall: {secs:.3} s, {:.1} frames/s (including decoding)",
            frames as f64 / secs.max(1e-9)
        );
        println!(
            "core: {:.1} frames/s; per frame: difference {:.1} us, regions {:.1} us, track {:.1} us, classify {:.1} us, total {:.1} us",
            1e6 / per(sum.total_ns).max(1e-9),
            per(sum.difference_ns),
            per(sum.regions_ns),
            per(sum.track_ns),
            per(sum.classify_ns),
            per(sum.total_ns)
        );
    }
    Ok(ExitCode::SUCCESS)
}
