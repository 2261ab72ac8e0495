//! The synthetic camera as a [`super::FrameSource`]: frames of a [`crate::synth`] scene,
//! from a buffer pool, with the scene's ground truth for each frame at hand.

use std::time::{Duration, Instant};

use super::{FrameSource, Rational, SourceError, SourceInfo, SourceKind};
use crate::frame::{Frame, FramePool, Timestamp};
use crate::mot::GtRow;
use crate::synth::{RenderOptions, Renderer};

/// What to render: a scene, a seed, a size and a rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSpec {
    /// Scene name, as `vigil synth --list` prints them.
    pub scene: String,
    pub seed: u64,
    pub width: usize,
    pub height: usize,
    pub fps: Rational,
    /// Sleep so frames come at `fps`, stamped with the real clock (for the daemon).
    pub realtime: bool,
    /// After the scene's last frame, start it again (with the next seed) instead of ending.
    pub looping: bool,
}

/// The scene names the synthetic camera knows.
pub fn scene_names() -> impl Iterator<Item = &'static str> {
    crate::synth::scene_names()
}

/// The synthetic camera.
pub struct SyntheticSource {
    info: SourceInfo,
    spec: SyntheticSpec,
    renderer: Renderer,
    pool: FramePool,
    /// Frames delivered, across loops: the sequence number of the next frame.
    seq: u64,
    /// The next frame's index within the current pass of the scene.
    index: usize,
    /// The seed of the current pass (the spec's seed plus the passes so far).
    seed: u64,
    truth: Vec<GtRow>,
    /// Real-time pacing: when frame 0 was due, and the frame period.
    started: Option<Instant>,
    period: Duration,
}

impl SyntheticSource {
    pub fn new(spec: &SyntheticSpec) -> Result<Self, SourceError> {
        if spec.fps.num == 0 || spec.fps.den == 0 {
            return Err(SourceError::Config(format!(
                "synthetic scene {:?}: frame rate {} is not positive",
                spec.scene, spec.fps
            )));
        }
        let renderer = render(spec, spec.seed)?;
        Ok(SyntheticSource {
            info: SourceInfo {
                kind: SourceKind::Synthetic,
                name: format!("synthetic:{}", spec.scene),
                detail: format!("seed {}", spec.seed),
                format: "GREY".into(),
                width: spec.width,
                height: spec.height,
                fps: Some(spec.fps),
            },
            spec: spec.clone(),
            renderer,
            pool: FramePool::new(4),
            seq: 0,
            index: 0,
            seed: spec.seed,
            truth: Vec::new(),
            started: None,
            period: Duration::from_secs_f64(1.0 / spec.fps.as_f64()),
        })
    }

    /// Ground truth of the frame `next_frame` returned last. Frame numbers count from 1 at
    /// the start of each pass of the scene (see [`SyntheticSource::pass_seed`]).
    pub fn ground_truth(&self) -> &[GtRow] {
        &self.truth
    }

    /// The seed of the pass the last frame came from (the spec's seed, plus one per loop).
    pub fn pass_seed(&self) -> u64 {
        self.seed
    }

    /// The renderer of the current pass (scene length, perspective, object mask).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    fn pace(&mut self) {
        let started = *self.started.get_or_insert_with(Instant::now);
        let due = started + self.period.mul_f64(self.seq as f64);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else if now - due > self.period * 4 {
            // Far behind (the process was stopped): restart the schedule rather than
            // burst to catch up.
            self.started = Some(now - self.period.mul_f64(self.seq as f64));
        }
    }
}

fn render(spec: &SyntheticSpec, seed: u64) -> Result<Renderer, SourceError> {
    let options = RenderOptions {
        width: spec.width,
        height: spec.height,
        fps: spec.fps.as_f64(),
        ..RenderOptions::default()
    };
    Renderer::new(&spec.scene, seed, &options)
        .map_err(|e| SourceError::Config(format!("synthetic scene {:?}: {e}", spec.scene)))
}

/// `seq / fps` exactly, in integer arithmetic.
fn stream_offset(seq: u64, fps: Rational) -> Duration {
    Duration::from_nanos((seq as u128 * 1_000_000_000 * fps.den as u128 / fps.num as u128) as u64)
}

impl FrameSource for SyntheticSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        if self.index >= self.renderer.frame_count() {
            if !self.spec.looping {
                return Ok(None);
            }
            self.seed = self.seed.wrapping_add(1);
            self.renderer = render(&self.spec, self.seed)?;
            self.index = 0;
        }
        let (w, h) = (self.spec.width, self.spec.height);
        let mut buf = self.pool.take(w * h);
        self.truth.clear();
        self.renderer
            .render_into(self.index, buf.as_mut_slice(), w, &mut self.truth)
            .map_err(|e| {
                SourceError::Config(format!("synthetic scene {:?}: {e}", self.spec.scene))
            })?;
        let ts = if self.spec.realtime {
            self.pace();
            Timestamp::now()
        } else {
            Timestamp::from_stream_offset(stream_offset(self.seq, self.spec.fps))
        };
        let frame = Frame::new(buf, w, h, w, self.seq, ts)?;
        self.seq += 1;
        self.index += 1;
        Ok(Some(frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(scene: &str) -> SyntheticSpec {
        SyntheticSpec {
            scene: scene.into(),
            seed: 3,
            width: 64,
            height: 48,
            fps: Rational::new(15, 1),
            realtime: false,
            looping: false,
        }
    }

    #[test]
    fn frames_count_from_zero_with_stream_timestamps() {
        let mut src = SyntheticSource::new(&spec("car-crossing")).unwrap();
        assert_eq!(src.info().kind, SourceKind::Synthetic);
        assert_eq!(src.info().name, "synthetic:car-crossing");
        let mut n = 0u64;
        while let Some(f) = src.next_frame().unwrap() {
            assert_eq!(f.seq(), n);
            assert_eq!(
                f.timestamp(),
                Timestamp::from_stream_offset(stream_offset(n, Rational::new(15, 1)))
            );
            assert_eq!((f.width(), f.height()), (64, 48));
            n += 1;
        }
        assert_eq!(n, 150, "10 s at 15 fps");
        assert!(src.next_frame().unwrap().is_none());
    }

    #[test]
    fn looping_goes_on_with_the_next_seed() {
        let mut s = spec("car-crossing");
        s.looping = true;
        let mut src = SyntheticSource::new(&s).unwrap();
        for _ in 0..150 {
            src.next_frame().unwrap().unwrap();
        }
        assert_eq!(src.pass_seed(), 3);
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!(f.seq(), 150);
        assert_eq!(src.pass_seed(), 4);
    }

    #[test]
    fn steady_state_reuses_pooled_buffers() {
        let mut src = SyntheticSource::new(&spec("pedestrian-crossing")).unwrap();
        let first = src.next_frame().unwrap().unwrap();
        let ptr = first.data().as_ptr();
        drop(first);
        let second = src.next_frame().unwrap().unwrap();
        assert_eq!(second.data().as_ptr(), ptr);
    }

    #[test]
    fn realtime_paces_to_the_frame_rate_and_stamps_the_clock() {
        let mut s = spec("clutter");
        s.fps = Rational::new(200, 1);
        s.realtime = true;
        let mut src = SyntheticSource::new(&s).unwrap();
        let start = std::time::Instant::now();
        let mut last = Duration::ZERO;
        for _ in 0..10 {
            let f = src.next_frame().unwrap().unwrap();
            assert!(f.timestamp().mono > last, "monotonic clock stamps");
            last = f.timestamp().mono;
        }
        // Frame 0 is due at once, frame 9 nine periods (45 ms) later.
        assert!(
            start.elapsed() >= Duration::from_millis(44),
            "{:?}",
            start.elapsed()
        );
    }

    #[test]
    fn ground_truth_follows_each_frame() {
        let mut src = SyntheticSource::new(&spec("car-crossing")).unwrap();
        let mut seen = 0;
        while let Some(f) = src.next_frame().unwrap() {
            for row in src.ground_truth() {
                assert_eq!(row.frame, f.seq() + 1);
                seen += 1;
            }
        }
        assert!(seen > 5, "{seen} rows");
    }

    #[test]
    fn unknown_scene_names_the_known_ones() {
        let err = SyntheticSource::new(&spec("nope"))
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("nope") && err.contains("mixed-traffic"),
            "{err}"
        );
        let mut s = spec("clutter");
        s.fps = Rational::new(0, 1);
        assert!(SyntheticSource::new(&s).is_err());
    }
}
