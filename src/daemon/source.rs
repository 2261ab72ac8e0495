//! Which source to open, from `source.input` or `--source`, and the factory the capture
//! thread (re)opens it with.

use std::path::PathBuf;
use std::time::Duration;

use super::fault::{FaultPlan, FaultyFactory};
use crate::config::SourceConfig;
use crate::source::synthetic::{SyntheticSource, SyntheticSpec};
use crate::source::v4l2::{V4l2Options, V4l2Source};
use crate::source::y4m::{Y4mOptions, Y4mSource};
use crate::source::{FrameSource, Rational, SourceError};

/// The synthetic camera's scene when `synthetic` names none.
pub const DEFAULT_SCENE: &str = "mixed-traffic";

/// Opens (and after a failure reopens) a source.
pub trait SourceFactory: Send {
    fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError>;
    /// The input as the user named it.
    fn describe(&self) -> String;
}

/// A parsed `source.input`.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceSpec {
    V4l2(V4l2Options),
    /// A Y4M file, paced to its frame rate and looping.
    Y4m(PathBuf),
    /// The synthetic camera, in real time and looping.
    Synthetic(SyntheticSpec),
    /// Another source with injected faults (tests, and trying the reconnect logic).
    Faulty {
        plan: FaultPlan,
        inner: Box<SourceSpec>,
    },
}

impl SourceSpec {
    /// Parses `input` (`/dev/...`, `FILE.y4m`, `synthetic[:SCENE]`, `faulty:PLAN:INNER`);
    /// sizes, rates and V4L2 options come from `config`.
    pub fn parse(input: &str, config: &SourceConfig) -> Result<SourceSpec, String> {
        if let Some(rest) = input.strip_prefix("faulty:") {
            let (plan, inner) = rest
                .split_once(':')
                .ok_or("faulty: is faulty:PLAN:INNER, e.g. faulty:error@30:synthetic")?;
            return Ok(SourceSpec::Faulty {
                plan: FaultPlan::parse(plan)?,
                inner: Box::new(SourceSpec::parse(inner, config)?),
            });
        }
        let fps = if config.fps == 0 { 30 } else { config.fps };
        if input == "synthetic" || input.starts_with("synthetic:") {
            let scene = input
                .strip_prefix("synthetic:")
                .filter(|s| !s.is_empty())
                .unwrap_or(DEFAULT_SCENE);
            if crate::synth::scene_info(scene).is_none() {
                let names: Vec<_> = crate::synth::scene_names().collect();
                return Err(format!(
                    "no synthetic scene {scene:?} (scenes: {})",
                    names.join(", ")
                ));
            }
            return Ok(SourceSpec::Synthetic(SyntheticSpec {
                scene: scene.to_string(),
                seed: config.seed,
                width: config.width as usize,
                height: config.height as usize,
                fps: Rational::new(fps, 1),
                realtime: true,
                looping: true,
            }));
        }
        if input.starts_with("/dev/") {
            let process_size = (config.process_width > 0).then_some((
                config.process_width as usize,
                config.process_height as usize,
            ));
            return Ok(SourceSpec::V4l2(V4l2Options {
                device: PathBuf::from(input),
                format: config.format,
                width: config.width,
                height: config.height,
                fps: (config.fps > 0).then_some(Rational::new(config.fps, 1)),
                process_size,
                timeout: Duration::from_millis(config.timeout_ms),
                buffers: config.buffers,
            }));
        }
        if input.ends_with(".y4m") {
            return Ok(SourceSpec::Y4m(PathBuf::from(input)));
        }
        Err(format!(
            "{input:?} is not a device (/dev/...), a .y4m file, synthetic[:SCENE] or faulty:PLAN:INNER"
        ))
    }

    /// A factory that opens this source.
    pub fn into_factory(self) -> Box<dyn SourceFactory> {
        match self {
            SourceSpec::Faulty { plan, inner } => {
                Box::new(FaultyFactory::new(plan, inner.into_factory()))
            }
            other => Box::new(PlainFactory(other)),
        }
    }
}

struct PlainFactory(SourceSpec);

impl SourceFactory for PlainFactory {
    fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
        Ok(match &self.0 {
            SourceSpec::V4l2(options) => Box::new(V4l2Source::open(options)?),
            SourceSpec::Y4m(path) => Box::new(Y4mSource::open(
                path,
                Y4mOptions {
                    realtime: true,
                    looping: true,
                },
            )?),
            SourceSpec::Synthetic(spec) => Box::new(SyntheticSource::new(spec)?),
            SourceSpec::Faulty { .. } => {
                return Err(SourceError::Config(
                    "a faulty source needs FaultyFactory".into(),
                ));
            }
        })
    }

    fn describe(&self) -> String {
        describe(&self.0)
    }
}

pub(crate) fn describe(spec: &SourceSpec) -> String {
    match spec {
        SourceSpec::V4l2(o) => o.device.display().to_string(),
        SourceSpec::Y4m(p) => p.display().to_string(),
        SourceSpec::Synthetic(s) => format!("synthetic:{}", s.scene),
        SourceSpec::Faulty { plan, inner } => format!("faulty:{plan}:{}", describe(inner)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind() {
        let c = SourceConfig::default();
        assert!(matches!(
            SourceSpec::parse("/dev/video2", &c),
            Ok(SourceSpec::V4l2(o)) if o.device.as_os_str() == "/dev/video2"
        ));
        assert!(matches!(
            SourceSpec::parse("a/b.y4m", &c),
            Ok(SourceSpec::Y4m(_))
        ));
        assert!(matches!(
            SourceSpec::parse("synthetic", &c),
            Ok(SourceSpec::Synthetic(s)) if s.scene == DEFAULT_SCENE && s.realtime && s.looping
        ));
        assert!(matches!(
            SourceSpec::parse("synthetic:car-crossing", &c),
            Ok(SourceSpec::Synthetic(s)) if s.scene == "car-crossing"
        ));
        let f = SourceSpec::parse("faulty:error@3,stall@5+100:synthetic:car-crossing", &c).unwrap();
        assert_eq!(
            describe(&f),
            "faulty:error@3,stall@5+100:synthetic:car-crossing"
        );
        assert!(SourceSpec::parse("camera", &c).is_err());
        assert!(SourceSpec::parse("synthetic:nowhere", &c).is_err());
        assert!(SourceSpec::parse("faulty:boom@1:synthetic", &c).is_err());
    }
}
