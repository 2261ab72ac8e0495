//! The cost of a core option, side by side: the default core and the same core with one
//! option changed run the bench scene (`scene/mod.rs`) interleaved frame by frame on one
//! thread (frame n on one core, then on the other, the order swapped every frame), each
//! frame timed by the thread's CPU time. A burst of load from elsewhere on the shared
//! machine falls on both alike, so the ratio is steadier than two criterion runs minutes
//! apart. Prints, per size, each side's per-frame CPU time (median over loops of the scene)
//! and the median and range of the per-loop ratios.
//!
//! `cargo bench --bench ab` (other arguments are ignored). Run by `cargo test`, which passes
//! no `--bench`, it checks that it runs: one loop at 320x240.

use std::time::Instant;

use vigil::core::{Core, CoreConfig};
use vigil::frame::Frame;

mod scene;

use scene::{Clock, scene, static_off, thread_cpu_ns, warm_core};

const SIZES: [(usize, usize); 2] = [(640, 480), (1920, 1080)];
/// The size and loops of the check under `cargo test`.
const CHECK: ((usize, usize), usize) = ((320, 240), 1);
/// Loops of the scene per size.
const LOOPS: usize = 12;

/// The options compared with the default, each with its name.
fn variants() -> Vec<(&'static str, CoreConfig)> {
    vec![
        ("static-off", static_off()),
        ("part-off", part_off()),
        ("border-off", border_off()),
        ("stale-off", stale_off()),
    ]
}

/// The default core without the learning of stale foreground (rule 30 of docs/core.md).
fn stale_off() -> CoreConfig {
    let mut config = CoreConfig::default();
    config.background.stale_frames = 0;
    config
}

/// The default core without the part search and growth (rules 24-25 of docs/core.md).
fn part_off() -> CoreConfig {
    let mut config = CoreConfig::default();
    config.tracking.part_search = false;
    config.tracking.part_growth = 0.0;
    config
}

/// The default core without the exit rule and the cover search (rules 27-28 of
/// docs/core.md).
fn border_off() -> CoreConfig {
    let mut config = CoreConfig::default();
    config.tracking.exit_turn = 0.0;
    config.tracking.cover_search = false;
    config
}

/// One frame on one core: (CPU ns, targets).
fn timed(core: &mut Core, frame: &Frame, clock: &Clock) -> (u64, usize) {
    let start = thread_cpu_ns();
    let targets = core.process(frame, clock).unwrap().targets.len();
    (thread_cpu_ns() - start, targets)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let bench = std::env::args().any(|a| a == "--bench");
    let (sizes, n_loops) = if bench {
        (&SIZES[..], LOOPS)
    } else {
        (std::slice::from_ref(&CHECK.0), CHECK.1)
    };
    for (name, config) in variants() {
        for &(w, h) in sizes {
            let frames = scene(w, h);
            let clock = Clock(Instant::now());
            let mut a = warm_core(&CoreConfig::default(), &frames);
            let mut b = warm_core(&config, &frames);
            // Per loop and side: CPU ns and targets, summed over the loop's frames.
            let mut loops = vec![[(0u64, 0usize); 2]; n_loops];
            for (n, frame) in (0..n_loops).flat_map(|l| frames.iter().map(move |f| (l, f))) {
                let sides = loops.get_mut(n).unwrap();
                let (first, second) = if frame.seq() % 2 == 0 { (0, 1) } else { (1, 0) };
                for side in [first, second] {
                    let core = if side == 0 { &mut a } else { &mut b };
                    let (ns, t) = timed(core, frame, &clock);
                    sides[side].0 += ns;
                    sides[side].1 += t;
                }
            }
            let per_frame = |side: usize| {
                let mut ms: Vec<f64> = loops
                    .iter()
                    .map(|l| l[side].0 as f64 / 1e6 / frames.len() as f64)
                    .collect();
                let targets = loops.iter().map(|l| l[side].1).sum::<usize>() as f64
                    / (n_loops * frames.len()) as f64;
                (median(&mut ms), targets)
            };
            let (ca, ta) = per_frame(0);
            let (cb, tb) = per_frame(1);
            let mut ratios: Vec<f64> = loops
                .iter()
                .map(|l| l[1].0 as f64 / l[0].0 as f64)
                .collect();
            let (lo, hi) = (
                ratios.iter().copied().fold(f64::INFINITY, f64::min),
                ratios.iter().copied().fold(0.0, f64::max),
            );
            let ratio = median(&mut ratios);
            println!(
                "{w}x{h}: default {ca:.3} ms ({ta:.1} targets) | \
                 {name} {cb:.3} ms ({tb:.1} targets) | \
                 {name}/default CPU ratio {ratio:.3} (loops {lo:.3}-{hi:.3})"
            );
        }
    }
}
