//! Speed of the vision core per stage and whole, at four frame sizes, on a moving-shape
//! scene with 8 tracked targets (5 people, 3 cars, scaled to the frame, bouncing so they
//! stay in view). Frames are rendered before timing. Stage times are the core's own (its
//! Stopwatch), summed over the measured frames, so every stage is timed in the real
//! pipeline with real tracks.

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use vigil::core::template::Planes;
use vigil::core::{CoreConfig, StageTimes, TargetClass, difference, morph};

mod scene;

use scene::{Clock, scene, static_off, thread_cpu_ns, warm_core};

const SIZES: [(usize, usize); 4] = [(320, 240), (640, 480), (1280, 720), (1920, 1080)];

fn bench_core(c: &mut Criterion) {
    // The default beside itself without the cut of static sides, so the cut's cost is
    // measured side by side in one run.
    for (mode, config) in [
        ("vigil", CoreConfig::default()),
        ("vigil-static-off", static_off()),
        ("paper", CoreConfig::paper()),
    ] {
        let mut group = c.benchmark_group(format!("core-{mode}"));
        group.sample_size(20);
        for &(w, h) in &SIZES {
            let frames = scene(w, h);
            let size = format!("{w}x{h}");
            group.throughput(Throughput::Elements(1));
            let mut core = warm_core(&config, &frames);
            eprintln!(
                "{mode} {size}: {} targets tracked",
                core.output().targets.len()
            );
            let clock = Clock(Instant::now());
            let mut i = 0usize;
            group.bench_function(BenchmarkId::new("whole", &size), |b| {
                b.iter(|| {
                    let out = core.process(&frames[i % frames.len()], &clock).unwrap();
                    i += 1;
                    out.targets.len()
                })
            });
            // The same, timed by this thread's CPU time (the scheduler's own count), so
            // the time other work on the machine takes the CPU away is not counted: on a
            // shared machine this is the steadier A/B measure.
            group.bench_function(BenchmarkId::new("cpu", &size), |b| {
                b.iter_custom(|iters| {
                    let start = thread_cpu_ns();
                    for _ in 0..iters {
                        let out = core.process(&frames[i % frames.len()], &clock).unwrap();
                        std::hint::black_box(out.targets.len());
                        i += 1;
                    }
                    Duration::from_nanos(thread_cpu_ns() - start)
                })
            });
            type Pick = fn(&StageTimes) -> u64;
            let stages: [(&str, Pick); 4] = [
                ("difference", |t| t.difference_ns),
                ("regions", |t| t.regions_ns),
                ("track", |t| t.track_ns),
                ("classify", |t| t.classify_ns),
            ];
            for (name, pick) in stages {
                // Each stage from the same warm state as the whole core (a long run can
                // change how many targets are tracked).
                let mut core = warm_core(&config, &frames);
                let mut i = 0usize;
                group.bench_function(BenchmarkId::new(name, &size), |b| {
                    b.iter_custom(|iters| {
                        let mut ns = 0;
                        for _ in 0..iters {
                            let out = core.process(&frames[i % frames.len()], &clock).unwrap();
                            ns += pick(&out.stats.times);
                            i += 1;
                        }
                        Duration::from_nanos(ns)
                    })
                });
            }
        }
        group.finish();
    }
}

/// Each fast kernel beside its reference, in the same run (the machine is shared, so
/// ratios are only meaningful side by side), on the scene's real images: frames, the
/// background, the motion image of a warm vigil core, and templates trained on a person
/// and a car of the scene.
fn bench_kernels(c: &mut Criterion) {
    for &(w, h) in &[(640, 480), (1920, 1080)] {
        let size = format!("{w}x{h}");
        let frames = scene(w, h);
        let core = warm_core(&CoreConfig::default(), &frames);
        let motion = core.motion_image().to_vec();
        let n = w * h;
        let (f0, f1, f2) = (frames[2].data(), frames[1].data(), frames[0].data());
        let mut bg = vec![0u16; n];
        difference::init_background(frames[5].data(), &mut bg);
        let mut group = c.benchmark_group(format!("kernel-{size}"));
        group.sample_size(20);
        let mut rows = vec![0u16; n];
        let mut out = vec![0u8; n];
        group.bench_function("box_smooth/reference", |b| {
            b.iter(|| difference::box_smooth_reference(f0, &mut out, w, &mut rows))
        });
        group.bench_function("box_smooth/fast", |b| {
            b.iter(|| difference::box_smooth_rows(f0, &mut out, w, &mut rows))
        });
        let step = difference::BackgroundStep {
            level: 6,
            fg_level: 8 * 256,
            offset: 0,
            rate: 41,
        };
        let (mut m, mut mv) = (vec![0u8; n], vec![0u8; n]);
        group.bench_function("three_frame/reference", |b| {
            b.iter(|| {
                difference::three_frame_foreground_reference(f0, f1, f2, &bg, &mut m, &mut mv, step)
            })
        });
        group.bench_function("three_frame/fast", |b| {
            b.iter(|| difference::three_frame_foreground(f0, f1, f2, &bg, &mut m, &mut mv, step))
        });
        let protect = vec![0u8; n];
        let mut bg2 = bg.clone();
        group.bench_function("learn_background/reference", |b| {
            b.iter(|| difference::learn_background_reference(f0, &mv, &protect, &mut bg2, 41, 2048))
        });
        group.bench_function("learn_background/fast", |b| {
            b.iter(|| difference::learn_background(f0, &mv, &protect, &mut bg2, 41, 2048))
        });
        let (mut still, mut marks) = (vec![0u8; n], vec![difference::PROTECT; n]);
        group.bench_function("mark_stale/reference", |b| {
            b.iter(|| difference::mark_stale_reference(&m, &mv, &mut still, &mut marks, 25))
        });
        group.bench_function("mark_stale/fast", |b| {
            b.iter(|| difference::mark_stale(&m, &mv, &mut still, &mut marks, 25))
        });
        let mut scratch = vec![0u8; n];
        let mut img = motion.clone();
        // The default clean-up: a closing of the configured size.
        let close = CoreConfig::default().regions.close_iterations;
        group.bench_function("clean_up/reference", |b| {
            b.iter(|| {
                img.copy_from_slice(&motion);
                morph::clean_up_reference(&mut img, &mut scratch, w, 0, close)
            })
        });
        group.bench_function("clean_up/fast", |b| {
            b.iter(|| {
                img.copy_from_slice(&motion);
                morph::clean_up(&mut img, &mut scratch, w, 0, close)
            })
        });
        let planes = Planes {
            image: frames[0].data(),
            motion: &motion,
            width: w,
            height: h,
        };
        for class in [TargetClass::Human, TargetClass::Vehicle] {
            let Some(t) = core.tracks().iter().find(|t| t.class == class) else {
                continue;
            };
            let class = format!("{class:?}").to_lowercase();
            let tpl = &t.template;
            let (l, tp) = (t.tpl_left + 1, t.tpl_top - 1);
            group.bench_function(format!("search-{class}/reference"), |b| {
                b.iter(|| tpl.search_reference(planes, l, tp, 2))
            });
            group.bench_function(format!("search-{class}/fast"), |b| {
                b.iter(|| tpl.search(planes, l, tp, 2))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_core, bench_kernels);
criterion_main!(benches);
