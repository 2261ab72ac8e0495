//! The synthetic camera's per-frame cost: it feeds the daemon live (640x480 at 30 fps) and
//! the benchmarks (up to 1920x1080), so a frame must render well inside its period.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use vigil::synth::{RenderOptions, Renderer};

fn render(c: &mut Criterion) {
    let mut group = c.benchmark_group("synth_render_frame");
    for (scene, w, h) in [
        ("mixed-traffic", 320, 240),
        ("mixed-traffic", 640, 480),
        ("mixed-traffic", 1920, 1080),
        ("clutter", 640, 480),
    ] {
        let opts = RenderOptions {
            width: w,
            height: h,
            ..RenderOptions::default()
        };
        let mut r = Renderer::new(scene, 1, &opts).expect("scene renders");
        let mut out = vec![0u8; w * h];
        let mut truth = Vec::new();
        let n = r.frame_count();
        let mut i = 0;
        group.bench_function(BenchmarkId::new(scene, format!("{w}x{h}")), |b| {
            b.iter(|| {
                truth.clear();
                r.render_into(i, &mut out, w, &mut truth).expect("in range");
                i = (i + 7) % n;
            })
        });
    }
    group.finish();
}

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("synth_build_scene");
    group.sample_size(10);
    for (w, h) in [(640, 480), (1920, 1080)] {
        let opts = RenderOptions {
            width: w,
            height: h,
            ..RenderOptions::default()
        };
        group.bench_function(format!("mixed-traffic/{w}x{h}"), |b| {
            b.iter(|| Renderer::new("mixed-traffic", 1, &opts).expect("scene builds"))
        });
    }
    group.finish();
}

criterion_group!(benches, render, build);
criterion_main!(benches);
