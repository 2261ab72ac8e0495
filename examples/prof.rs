#![allow(dead_code)]
use std::time::Instant;
use vigil::core::CoreConfig;
#[path = "../benches/scene/mod.rs"]
mod scene;
use scene::{Clock, scene, thread_cpu_ns, warm_core};
fn main() {
    let w: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(640);
    let h = w * 3 / 4;
    let h = if w == 1920 { 1080 } else { h };
    let loops: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(20);
    let frames = scene(w, h);
    let clock = Clock(Instant::now());
    let mut core = warm_core(&CoreConfig::default(), &frames);
    let mut per = vec![];
    for _ in 0..loops {
        let t0 = thread_cpu_ns();
        for f in &frames {
            core.process(f, &clock).unwrap();
        }
        per.push((thread_cpu_ns() - t0) as f64 / 1e6 / frames.len() as f64);
    }
    per.sort_by(f64::total_cmp);
    println!(
        "{w}x{h}: median {:.3} ms/frame cpu (min {:.3})",
        per[per.len() / 2],
        per[0]
    );
}
