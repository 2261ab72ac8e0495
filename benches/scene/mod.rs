//! The speed benches' scene, shared by `core` and `ab`: 5 people and 3 cars drawn as moving
//! shapes, scaled to the frame and bouncing so they stay in view, rendered before timing;
//! and a core warmed on it.

use std::time::Instant;

use vigil::core::{ClassifierModel, Core, CoreConfig, Stopwatch};
use vigil::frame::Frame;

#[path = "../../tests/core_shapes/mod.rs"]
mod core_shapes;

pub use core_shapes::{Shape, render};

pub struct Clock(pub Instant);

impl Stopwatch for Clock {
    fn now_ns(&self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

/// Frames per leg of the scene's loop. Long enough for the targets to cross much of the
/// frame: on short legs the uniform cars come back over the same ground every second and
/// their bodies are learnt into the background, a load no real scene gives.
const FRAMES: u32 = 96;

pub fn scene(w: usize, h: usize) -> Vec<Frame> {
    let shapes = Shape::street(w);
    // Forward then backward, so cycling the frames is smooth motion (every target turns
    // back at once, every 96 frames).
    let order = (0..FRAMES).chain((0..FRAMES).rev());
    order
        .enumerate()
        .map(|(i, n)| Frame::from_vec(w, h, render(w, h, &shapes, n, 3, 0), i as u64).unwrap())
        .collect()
}

/// CPU time of the calling thread so far (ns): `CLOCK_THREAD_CPUTIME_ID`, which the kernel
/// brings up to date when read, so it is exact for a single frame too.
pub fn thread_cpu_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

pub fn model() -> ClassifierModel {
    ClassifierModel::from_toml_str(
        r#"
features = ["log_area", "aspect"]
reject_distance = 4.0
[[class]]
class = "human"
mean = [-1.0, 2.6]
covariance = [[0.5, 0.0], [0.0, 0.5]]
[[class]]
class = "vehicle"
mean = [0.4, 0.47]
covariance = [[0.5, 0.0], [0.0, 0.03]]
"#,
    )
    .unwrap()
}

/// The default core without the cut of static sides (docs/core.md, rule 16), whose cost
/// both benches measure beside the default.
pub fn static_off() -> CoreConfig {
    let mut config = CoreConfig::default();
    config.regions.static_min_width = 0;
    config
}

/// A core that has run the scene long enough to track its targets.
pub fn warm_core(config: &CoreConfig, frames: &[Frame]) -> Core {
    let mut core = Core::new(config.clone(), model());
    let clock = Clock(Instant::now());
    for _ in 0..3 {
        for f in frames {
            core.process(f, &clock).unwrap();
        }
    }
    core
}
