//! The synthetic camera: determinism, exact ground truth, the shapes and sizes of what it
//! draws, every scene at several sizes, and `vigil synth` through the real binary.

use std::process::Command;

use vigil::mot::{CLASS_PERSON, CLASS_VEHICLE, GtRow, parse_gt};
use vigil::synth::{self, RenderOptions, Renderer};

fn options(width: usize, height: usize) -> RenderOptions {
    RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    }
}

/// Every frame of a scene, with its ground truth.
fn render_all(name: &str, seed: u64, opts: &RenderOptions) -> (Vec<Vec<u8>>, Vec<GtRow>) {
    let mut r = Renderer::new(name, seed, opts).unwrap();
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for i in 0..r.frame_count() {
        let mut data = vec![0; opts.width * opts.height];
        r.render_into(i, &mut data, opts.width, &mut truth).unwrap();
        frames.push(data);
    }
    (frames, truth)
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let opts = options(160, 120);
    for name in synth::scene_names() {
        let (a, ta) = render_all(name, 11, &opts);
        let (b, tb) = render_all(name, 11, &opts);
        assert!(a == b, "{name}: seed 11 rendered twice differs");
        assert_eq!(
            ta, tb,
            "{name}: ground truth differs between identical renders"
        );
        let (c, tc) = render_all(name, 12, &opts);
        assert!(a != c, "{name}: seeds 11 and 12 give the same frames");
        if name != "clutter" {
            assert_ne!(ta, tc, "{name}: seeds 11 and 12 give the same ground truth");
        }
    }
}

#[test]
fn frames_render_in_any_order() {
    let opts = options(160, 120);
    let mut fwd = Renderer::new("mixed-traffic", 2, &opts).unwrap();
    let mut rev = Renderer::new("mixed-traffic", 2, &opts).unwrap();
    let n = fwd.frame_count();
    let forward: Vec<_> = (0..n).step_by(37).map(|i| fwd.render(i).unwrap()).collect();
    for (k, i) in (0..n).step_by(37).enumerate().rev() {
        let (f, t) = rev.render(i).unwrap();
        assert_eq!(f.data(), forward[k].0.data(), "frame {i}");
        assert_eq!(t, forward[k].1, "frame {i}");
    }
}

/// The bounding box (left, top, right, bottom, inclusive) and count of `id` in the mask.
fn mask_extent(mask: &[u16], w: usize, id: u64) -> Option<(usize, usize, usize, usize, usize)> {
    let mut e: Option<(usize, usize, usize, usize, usize)> = None;
    for (i, &m) in mask.iter().enumerate() {
        if m as u64 == id {
            let (x, y) = (i % w, i / w);
            e = Some(match e {
                None => (x, y, x, y, 1),
                Some((a, b, c, d, n)) => (a.min(x), b.min(y), c.max(x), d.max(y), n + 1),
            });
        }
    }
    e
}

fn close(a: f64, b: usize) -> bool {
    (a - b as f64).abs() <= 1.0
}

#[test]
fn ground_truth_boxes_are_the_extent_of_the_visible_pixels() {
    let opts = options(320, 240);
    for name in synth::scene_names() {
        for seed in [1, 2] {
            let mut r = Renderer::new(name, seed, &opts).unwrap();
            let mut checked = 0;
            for i in 0..r.frame_count() {
                let mut data = vec![0; 320 * 240];
                let mut truth = Vec::new();
                r.render_into(i, &mut data, 320, &mut truth).unwrap();
                let mask = r.object_mask();
                let mut ids: Vec<u64> = mask
                    .iter()
                    .filter(|&&m| m != 0)
                    .map(|&m| m as u64)
                    .collect();
                ids.sort_unstable();
                ids.dedup();
                let mut listed: Vec<u64> = truth.iter().map(|t| t.id).collect();
                listed.sort_unstable();
                assert_eq!(
                    ids, listed,
                    "{name} seed {seed} frame {i}: objects seen vs listed"
                );
                for t in &truth {
                    assert_eq!(t.frame, i as u64 + 1);
                    assert_eq!(t.flag, 1);
                    let (x0, y0, x1, y1, n) = mask_extent(mask, 320, t.id).unwrap();
                    let b = &t.bbox;
                    assert!(
                        close(b.left, x0)
                            && close(b.top, y0)
                            && close(b.left + b.width - 1.0, x1)
                            && close(b.top + b.height - 1.0, y1),
                        "{name} seed {seed} frame {i} id {}: box {b:?} vs mask {x0},{y0}-{x1},{y1}",
                        t.id
                    );
                    assert!(b.left >= 0.0 && b.top >= 0.0);
                    assert!(b.left + b.width <= 320.0 && b.top + b.height <= 240.0);
                    assert!(t.visibility > 0.0 && t.visibility <= 1.0);
                    assert!(
                        (n as f64) <= b.width * b.height,
                        "{name}: more visible pixels than the box holds"
                    );
                    checked += 1;
                }
            }
            if name != "clutter" {
                assert!(checked > 20, "{name} seed {seed}: only {checked} boxes");
            }
        }
    }
}

/// Pixels that change when an object is left out of the render lie inside its box (plus
/// the one-pixel blur of the optics), and fill much of it: the box is where the object's
/// rendered pixels really are, not just where the mask says.
#[test]
fn leaving_an_object_out_changes_only_its_box() {
    let opts = RenderOptions {
        noise: false,
        shadows: false,
        blockiness: Some(false),
        ..options(320, 240)
    };
    for name in [
        "mixed-traffic",
        "behind-pole",
        "pedestrians-occlusion",
        "group",
        "car-stops",
    ] {
        let mut full = Renderer::new(name, 4, &opts).unwrap();
        for i in (0..full.frame_count()).step_by(9) {
            let (with, truth) = full.render(i).unwrap();
            for t in truth
                .iter()
                .filter(|t| t.bbox.width * t.bbox.height >= 30.0)
            {
                let mut without = Renderer::new(name, 4, &opts).unwrap();
                without.hide(t.id);
                let (f, _) = without.render(i).unwrap();
                let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
                for (k, (a, b)) in with.data().iter().zip(f.data()).enumerate() {
                    if a != b {
                        let (x, y) = (k % 320, k / 320);
                        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                    }
                }
                let b = &t.bbox;
                assert!(
                    x0 != usize::MAX,
                    "{name} frame {i} id {}: no pixel changed",
                    t.id
                );
                assert!(
                    x0 as f64 >= b.left - 1.0
                        && y0 as f64 >= b.top - 1.0
                        && x1 as f64 <= b.left + b.width
                        && y1 as f64 <= b.top + b.height,
                    "{name} frame {i} id {}: changes {x0},{y0}-{x1},{y1} outside box {b:?}",
                    t.id
                );
                let changed = ((x1 - x0 + 1) * (y1 - y0 + 1)) as f64;
                assert!(
                    changed >= 0.5 * b.width * b.height,
                    "{name} frame {i} id {}",
                    t.id
                );
            }
        }
    }
}

#[test]
fn clutter_has_no_ground_truth_but_moves() {
    let (frames, truth) = render_all("clutter", 3, &options(320, 240));
    assert!(truth.is_empty(), "{} rows", truth.len());
    // The tree and the lamp do change the picture (beyond noise) from frame to frame.
    let (a, b) = (&frames[0], &frames[frames.len() / 2]);
    let big = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.abs_diff(**y) > 25)
        .count();
    assert!(big > 50, "only {big} pixels changed a lot");
}

/// All rows of fully visible objects whose box does not touch the image border.
fn whole(truth: &[GtRow], w: f64, h: f64) -> Vec<GtRow> {
    truth
        .iter()
        .filter(|t| {
            let b = &t.bbox;
            t.visibility > 0.999
                && b.left > 0.0
                && b.top > 0.0
                && b.left + b.width < w
                && b.top + b.height < h
        })
        .copied()
        .collect()
}

#[test]
fn people_are_tall_cars_are_wide_and_cars_are_bigger_at_the_same_depth() {
    for name in synth::scene_names() {
        let mut person_max = 0f64;
        let mut car_min = f64::MAX;
        for seed in 1..4 {
            let opts = options(320, 240);
            let r = Renderer::new(name, seed, &opts).unwrap();
            let (_, truth) = render_all(name, seed, &opts);
            for t in whole(&truth, 320.0, 240.0) {
                let b = &t.bbox;
                let ppm = r.pixels_per_metre((b.top + b.height) as f32) as f64;
                let area = b.width * b.height / (ppm * ppm);
                match t.class {
                    CLASS_PERSON => {
                        assert!(b.height > b.width, "{name} seed {seed}: person {b:?}");
                        person_max = person_max.max(area);
                    }
                    CLASS_VEHICLE => {
                        assert!(b.width > b.height, "{name} seed {seed}: car {b:?}");
                        car_min = car_min.min(area);
                    }
                    c => panic!("{name}: class {c}"),
                }
            }
        }
        if person_max > 0.0 && car_min < f64::MAX {
            assert!(
                car_min > person_max,
                "{name}: car {car_min} m2 vs person {person_max} m2"
            );
        }
    }
}

#[test]
fn people_grow_toward_the_bottom_of_the_image() {
    let (mut far, mut near) = (Vec::new(), Vec::new());
    for seed in 1..12 {
        let (_, truth) = render_all("pedestrian-crossing", seed, &options(320, 240));
        for t in whole(&truth, 320.0, 240.0) {
            let bottom = t.bbox.top + t.bbox.height;
            if bottom < 0.46 * 240.0 {
                far.push(t.bbox.height);
            } else if bottom > 0.8 * 240.0 {
                near.push(t.bbox.height);
            }
        }
    }
    assert!(!far.is_empty() && !near.is_empty());
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&near) > 2.0 * mean(&far),
        "near {} far {}",
        mean(&near),
        mean(&far)
    );
}

#[test]
fn every_scene_renders_at_several_sizes() {
    for (w, h) in [(320, 240), (96, 72), (640, 360)] {
        for name in synth::scene_names() {
            let opts = RenderOptions {
                frames: Some(60),
                ..options(w, h)
            };
            let mut r = Renderer::new(name, 1, &opts).unwrap();
            for i in (0..60).step_by(7) {
                let (f, truth) = r.render(i).unwrap();
                assert_eq!((f.width(), f.height()), (w, h));
                for t in truth {
                    let b = t.bbox;
                    assert!(b.left + b.width <= w as f64 && b.top + b.height <= h as f64);
                }
            }
        }
    }
}

#[test]
fn bad_requests_are_errors() {
    assert!(Renderer::new("no-such-scene", 1, &RenderOptions::default()).is_err());
    assert!(Renderer::new("clutter", 1, &options(8, 8)).is_err());
    let bad_fps = RenderOptions {
        fps: 0.0,
        ..RenderOptions::default()
    };
    assert!(Renderer::new("clutter", 1, &bad_fps).is_err());
    let mut r = Renderer::new("clutter", 1, &RenderOptions::default()).unwrap();
    assert!(r.render(r.frame_count()).is_err());
    let mut small = vec![0u8; 10];
    assert!(r.render_into(0, &mut small, 320, &mut Vec::new()).is_err());
}

fn vigil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vigil"))
}

#[test]
fn vigil_synth_writes_a_clip_ffprobe_counts_and_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ped");
    let status = vigil()
        .args([
            "synth",
            "--scene",
            "pedestrian-crossing",
            "--seed",
            "5",
            "--frames",
            "40",
        ])
        .args(["--size", "176x144", "--png-every", "20", "--boxes", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(out.join("clip.y4m"))
        .output()
        .expect("ffprobe is installed (.ci/ensure-deps)");
    assert!(
        probe.status.success(),
        "{}",
        String::from_utf8_lossy(&probe.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "176,144,40");
    let text = std::fs::read_to_string(out.join("gt.txt")).unwrap();
    let rows = parse_gt(&text, "gt.txt").unwrap();
    assert!(
        rows.iter()
            .all(|r| (1..=40).contains(&r.frame) && r.class == CLASS_PERSON)
    );
    // The same rows the library gives.
    let opts = RenderOptions {
        frames: Some(40),
        ..options(176, 144)
    };
    let (_, truth) = render_all("pedestrian-crossing", 5, &opts);
    assert_eq!(rows.len(), truth.len());
    for (a, b) in rows.iter().zip(&truth) {
        assert_eq!((a.frame, a.id, a.bbox), (b.frame, b.id, b.bbox));
        assert!((a.visibility - b.visibility).abs() < 1e-3);
    }
    assert!(out.join("frame-000000.png").exists() && out.join("frame-000020.png").exists());
    assert!(!out.join("frame-000010.png").exists());
}

#[test]
fn vigil_synth_list_names_every_scene() {
    let out = vigil().args(["synth", "--list"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    let want: Vec<&str> = synth::scene_names().collect();
    assert_eq!(names, want);
    for name in [
        "pedestrian-crossing",
        "car-crossing",
        "mixed-traffic",
        "car-stops",
        "pedestrians-occlusion",
        "behind-pole",
        "group",
        "clutter",
        "illumination-drift",
        "distant-targets",
        "light-switch",
    ] {
        assert!(want.contains(&name), "{name} missing");
    }
    assert!(
        text.lines().all(|l| l.split_whitespace().count() > 2),
        "{text}"
    );
}

#[test]
fn vigil_synth_rejects_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec!["--scene", "nope"],
        vec!["--scene", "clutter", "--size", "abc"],
        vec!["--scene", "clutter", "--fps", "0"],
    ] {
        let out = vigil()
            .arg("synth")
            .args(&args)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
}
