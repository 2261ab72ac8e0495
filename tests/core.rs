//! The vision core on small moving-shape scenes: detection, classification, tracking
//! through a stop, the global change guard, masks, reconfiguration, bad input.

mod core_shapes;

use core_shapes::{Shape, frame, render, shape_model};
use vigil::core::{
    ClassifierModel, Core, CoreConfig, CoreError, EventKind, Mode, NoStopwatch, Rect, TargetClass,
};
use vigil::frame::Frame;

const W: usize = 320;
const H: usize = 240;

fn vigil_core() -> Core {
    Core::new(CoreConfig::default(), shape_model())
}

/// Runs `frames` frames; returns per frame the (id, class, bbox) of every target.
fn run(
    core: &mut Core,
    shapes: &[Shape],
    frames: u32,
) -> Vec<Vec<(u64, TargetClass, vigil::core::BBox)>> {
    (0..frames)
        .map(|n| {
            let out = core.process(&frame(W, H, shapes, n), &NoStopwatch).unwrap();
            out.targets
                .iter()
                .map(|t| (t.id, t.class, t.bbox))
                .collect()
        })
        .collect()
}

fn iou(a: vigil::core::BBox, x: f32, y: f32, w: u32, h: u32) -> f32 {
    let ix = ((a.left + a.width as i32) as f32).min(x + w as f32) - (a.left as f32).max(x);
    let iy = ((a.top + a.height as i32) as f32).min(y + h as f32) - (a.top as f32).max(y);
    if ix <= 0.0 || iy <= 0.0 {
        return 0.0;
    }
    let inter = ix * iy;
    inter / ((a.width * a.height) as f32 + (w * h) as f32 - inter)
}

#[test]
fn person_and_car_are_found_classified_and_boxed() {
    let shapes = [
        Shape::person(10.0, 150.0, 1.5),
        Shape::car(300.0, 60.0, -2.5),
    ];
    let mut core = vigil_core();
    let frames = run(&mut core, &shapes, 100);
    let mut good = 0;
    for (n, targets) in frames.iter().enumerate().skip(15) {
        for (k, s) in shapes.iter().enumerate() {
            let (x, y) = s.position(n as u32, W, H);
            let want = if k == 0 {
                TargetClass::Human
            } else {
                TargetClass::Vehicle
            };
            if targets
                .iter()
                .any(|&(_, c, b)| c == want && iou(b, x, y, s.w, s.h) > 0.6)
            {
                good += 1;
            }
        }
    }
    assert!(
        good >= 2 * 85 * 95 / 100,
        "{good} of {} boxes found with the right class",
        2 * 85
    );
    let ids: std::collections::BTreeSet<u64> = frames.iter().flatten().map(|t| t.0).collect();
    assert_eq!(ids.len(), 2, "one id per shape: {ids:?}");
}

#[test]
fn paper_mode_finds_the_moving_person() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    // The paper's two features, fitted by eye to the shape's difference regions.
    let model = ClassifierModel::from_toml_str(
        "features = [\"area\", \"dispersedness\"]\nreject_distance = 4.0\n\
         [[class]]\nclass = \"human\"\nmean = [0.33, 19.0]\ncovariance = [[0.01, 0.0], [0.0, 25.0]]\n\
         [[class]]\nclass = \"vehicle\"\nmean = [1.5, 30.0]\ncovariance = [[0.25, 0.0], [0.0, 100.0]]\n",
    )
    .unwrap();
    let mut core = Core::new(CoreConfig::paper(), model);
    let frames = run(&mut core, &shapes, 60);
    let seen = frames.iter().filter(|t| !t.is_empty()).count();
    assert!(
        seen > 30,
        "paper mode reports the person on {seen} of 60 frames"
    );
    assert!(frames.iter().flatten().all(|t| t.1 == TargetClass::Human));
    assert_eq!(core.config().mode, Mode::Paper);
}

#[test]
fn stopped_car_keeps_its_id() {
    let mut car = Shape::car(300.0, 100.0, -2.0);
    car.stop = Some((40, 100));
    let mut core = vigil_core();
    let frames = run(&mut core, &[car], 140);
    let ids: std::collections::BTreeSet<u64> = frames[20..].iter().flatten().map(|t| t.0).collect();
    assert_eq!(ids.len(), 1, "{ids:?}");
    let during = frames[45..100].iter().filter(|t| !t.is_empty()).count();
    assert!(during >= 50, "reported on {during} of 55 stopped frames");
}

#[test]
fn light_switch_makes_no_target() {
    let mut core = vigil_core();
    let mut lighting = 0;
    for n in 0..60u32 {
        let b = if n >= 30 { 60 } else { 0 };
        let f = Frame::from_vec(W, H, render(W, H, &[], n, 3, b), u64::from(n)).unwrap();
        let out = core.process(&f, &NoStopwatch).unwrap();
        assert!(out.targets.is_empty(), "frame {n}: {:?}", out.targets);
        lighting += out
            .events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::LightingChange { .. }))
            .count();
        if n == 30 {
            assert!(out.stats.global_change);
        }
    }
    assert_eq!(lighting, 1);
}

/// A camera that repeats frames (a driver or encoder filling in for a late sensor, here
/// every third frame twice) changes nothing: a repeat is flagged and gives the last
/// frame's targets again with no events, and every other frame gives what the clip
/// without repeats gives. Differenced, a repeat shows nothing moving, and the walker, not
/// yet a target, would be learnt into the background as a ghost.
#[test]
fn repeated_frames_are_skipped() {
    let shapes = [
        Shape::person(10.0, 150.0, 1.5),
        Shape::car(300.0, 60.0, -2.5),
    ];
    let clean: Vec<Vec<_>> = run(&mut vigil_core(), &shapes, 100)
        .into_iter()
        .map(|t| t.into_iter().map(|(id, _, b)| (id, b)).collect())
        .collect();
    let both = clean.iter().filter(|t| t.len() == 2).count();
    assert!(both >= 70, "both shapes tracked on {both} frames");
    let mut core = vigil_core();
    let mut seq = 0u64;
    for (n, want) in clean.iter().enumerate() {
        let copies = if n % 3 == 0 { 2 } else { 1 };
        for copy in 0..copies {
            let f = Frame::from_vec(W, H, render(W, H, &shapes, n as u32, 3, 0), seq).unwrap();
            seq += 1;
            let out = core.process(&f, &NoStopwatch).unwrap();
            assert_eq!(out.stats.seq, f.seq());
            assert_eq!(out.stats.repeated, copy == 1, "frame {n} copy {copy}");
            if copy == 1 {
                assert!(out.events.is_empty(), "frame {n}: {:?}", out.events);
            }
            let got: Vec<_> = out.targets.iter().map(|t| (t.id, t.bbox)).collect();
            assert_eq!(&got, want, "frame {n} copy {copy}");
        }
    }
}

#[test]
fn reset_previous_frame_keeps_tracks_and_makes_no_motion() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    let mut core = vigil_core();
    run(&mut core, &shapes, 40);
    assert_eq!(core.tracks().len(), 1);
    core.reset_previous_frame();
    let out = core
        .process(&frame(W, H, &shapes, 40), &NoStopwatch)
        .unwrap();
    assert_eq!(out.stats.motion_pixels, 0);
    assert_eq!(out.targets.len(), 1);
}

#[test]
fn ignore_rectangle_hides_motion() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    let mut config = CoreConfig::default();
    config.regions.ignore.push(Rect {
        left: 0,
        top: 140,
        width: 320,
        height: 50,
    });
    let mut core = Core::new(config, shape_model());
    let frames = run(&mut core, &shapes, 40);
    assert!(frames.iter().all(|t| t.is_empty()));
    assert_eq!(core.regions().count(), 0);
}

#[test]
fn reconfigure_keeps_tracks() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    let mut core = vigil_core();
    run(&mut core, &shapes, 30);
    let id = core.tracks()[0].id;
    let mut config = CoreConfig::default();
    config.tracking.lost_after = 20;
    core.reconfigure(config, shape_model());
    let out = core
        .process(&frame(W, H, &shapes, 30), &NoStopwatch)
        .unwrap();
    assert_eq!(out.targets[0].id, id);
}

/// A frame whose rows are padded (a driver's stride wider than the image) is the same
/// image as one packed tight: vigil mode, which reads packed frames in place for
/// tracking and copies padded ones, and paper mode give the same targets from both.
#[test]
fn padded_rows_give_what_packed_rows_give() {
    let shapes = [
        Shape::person(10.0, 150.0, 1.5),
        Shape::car(300.0, 60.0, -2.5),
    ];
    for mode in [Mode::Vigil, Mode::Paper] {
        let config = CoreConfig {
            mode,
            ..CoreConfig::default()
        };
        let model = if mode == Mode::Paper {
            ClassifierModel::builtin_paper()
        } else {
            shape_model()
        };
        let mut packed = Core::new(config.clone(), model.clone());
        let mut padded = Core::new(config, model);
        let stride = W + 24;
        let mut tracked = 0;
        for n in 0..80 {
            let img = render(W, H, &shapes, n, 3, 0);
            let mut buf = vec![0xA5u8; stride * H];
            for (y, row) in img.chunks_exact(W).enumerate() {
                buf[y * stride..][..W].copy_from_slice(row);
            }
            let ts = vigil::frame::Timestamp::from_stream_offset(std::time::Duration::ZERO);
            let pooled = vigil::frame::PooledBuf::unpooled(buf);
            let f = Frame::new(pooled, W, H, stride, u64::from(n), ts).unwrap();
            let a = packed
                .process(&frame(W, H, &shapes, n), &NoStopwatch)
                .unwrap();
            let a: Vec<_> = a.targets.iter().map(|t| (t.id, t.class, t.bbox)).collect();
            let b = padded.process(&f, &NoStopwatch).unwrap();
            let b: Vec<_> = b.targets.iter().map(|t| (t.id, t.class, t.bbox)).collect();
            assert_eq!(a, b, "{mode:?} frame {n}");
            tracked += a.len();
        }
        assert!(tracked > 60, "{mode:?}: {tracked} target-frames");
    }
}

/// Each mode keeps the frames it differences (paper mode raw, vigil mode smoothed), so a
/// change of mode forgets the previous frames, as a camera reconnect does: the first
/// frame after it makes no motion against a stale frame, and tracks are kept.
#[test]
fn a_change_of_mode_forgets_the_previous_frames() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    let mut core = vigil_core();
    run(&mut core, &shapes, 30);
    assert_eq!(core.tracks().len(), 1);
    for (mode, n) in [(Mode::Paper, 30), (Mode::Vigil, 31)] {
        let config = CoreConfig {
            mode,
            ..CoreConfig::default()
        };
        core.reconfigure(config, shape_model());
        let out = core
            .process(&frame(W, H, &shapes, n), &NoStopwatch)
            .unwrap();
        assert_eq!(out.stats.motion_pixels, 0, "{mode:?}");
        assert_eq!(out.targets.len(), 1, "{mode:?}");
        let out = core
            .process(&frame(W, H, &shapes, n + 10), &NoStopwatch)
            .unwrap();
        assert!(out.stats.motion_pixels > 0, "{mode:?}");
    }
}

#[test]
fn another_frame_size_is_an_error() {
    let mut core = vigil_core();
    core.process(&frame(W, H, &[], 0), &NoStopwatch).unwrap();
    let small = Frame::from_vec(160, 120, vec![0; 160 * 120], 1).unwrap();
    let err = core.process(&small, &NoStopwatch).unwrap_err();
    assert_eq!(
        err,
        CoreError::SizeChanged {
            seq: 1,
            width: 160,
            height: 120,
            expected_width: 320,
            expected_height: 240
        }
    );
    assert!(err.to_string().contains("160x120"));
    // The stream goes on at its own size.
    core.process(&frame(W, H, &[], 2), &NoStopwatch).unwrap();
}

#[test]
fn events_announce_and_lose_targets() {
    let shapes = [Shape::person(250.0, 150.0, 2.0)];
    let mut core = vigil_core();
    let (mut new, mut lost) = (0, 0);
    for n in 0..80 {
        let out = core
            .process(&frame(W, H, &shapes, n), &NoStopwatch)
            .unwrap();
        for e in &out.events {
            match e.kind {
                EventKind::TargetNew => new += 1,
                EventKind::TargetLost => lost += 1,
                _ => {}
            }
            if let Some(t) = &e.target {
                assert!(t.trajectory.len() <= vigil::core::TRAJECTORY_LEN);
            }
        }
    }
    assert_eq!((new, lost), (1, 1), "the person walks out of the frame");
}

/// The frames (0-based) on which `target.new` fired, and the first frame a target was
/// reported on.
fn announcements(core: &mut Core, shapes: &[Shape], frames: u32) -> (Vec<u32>, Option<u32>) {
    let (mut new, mut first) = (Vec::new(), None);
    for n in 0..frames {
        let out = core.process(&frame(W, H, shapes, n), &NoStopwatch).unwrap();
        if out.events.iter().any(|e| e.kind == EventKind::TargetNew) {
            new.push(n);
        }
        if !out.targets.is_empty() {
            first.get_or_insert(n);
        }
    }
    (new, first)
}

#[test]
fn a_target_classified_before_the_clutter_map_knows_the_scene_is_tentative() {
    let shapes = [Shape::person(10.0, 150.0, 1.5)];
    let mut off = CoreConfig::default();
    off.classify.clutter_level = 0.0;
    let (new, first) = announcements(&mut Core::new(off, shape_model()), &shapes, 60);
    assert_eq!(new.len(), 1);
    assert!(new[0] < 20, "announced on frame {}", new[0]);
    assert_eq!(first, Some(new[0]));
    // The map learns for 40 frames: the walker, classified long before, is tentative
    // (neither announced nor reported) until then, when rule 45 is off.
    let mut config = CoreConfig::default();
    config.classify.clutter_warmup = 40;
    config.classify.warmup_steady_steps = 0;
    let mut core = Core::new(config.clone(), shape_model());
    let (new, first_late) = announcements(&mut core, &shapes, 60);
    assert_eq!(new.len(), 1, "one announcement: {new:?}");
    assert!((38..=45).contains(&new[0]), "announced on frame {}", new[0]);
    assert_eq!(
        first_late,
        Some(new[0]),
        "reported from its announcement on"
    );
    assert!(first.is_some_and(|f| f < new[0]));
    // Rule 45: the walker goes steadily where the young map saw no clutter, so it is
    // announced during the warm-up, once it has gone clutter_warmup_reach.
    config.classify.warmup_steady_steps = 4;
    let mut core = Core::new(config, shape_model());
    let (steady, first_steady) = announcements(&mut core, &shapes, 60);
    assert_eq!(steady.len(), 1, "one announcement: {steady:?}");
    assert!(steady[0] < 20, "announced on frame {}", steady[0]);
    assert_eq!(first_steady, Some(steady[0]));
    assert!(first.is_some_and(|f| f <= steady[0]));
}

/// A scene whose background was learnt with an object in it that is gone from frame 1 on
/// (its ghost, rows 100-140), with a bright bar moving down the ghost's lower half,
/// rows 120-140, again and again: one region, with motion in it.
fn ghost_scene(n: u32) -> Frame {
    let mut img = vec![100u8; W * H];
    let fill = |img: &mut [u8], (x0, y0, x1, y1): (usize, usize, usize, usize), v: u8| {
        for row in img.chunks_exact_mut(W).take(y1).skip(y0) {
            row[x0..x1].fill(v);
        }
    };
    if n == 0 {
        fill(&mut img, (100, 100, 140, 140), 40);
    } else {
        // Down and back to the top again, so it moves on every frame.
        let y = 120 + (n as usize * 2) % 16;
        fill(&mut img, (100, y, 140, y + 6), 200);
    }
    Frame::from_vec(W, H, img, u64::from(n)).unwrap()
}

/// Motion pixels of the last frame in rows 100-115 of the ghost (never crossed by the bar).
fn ghost_motion_after(config: CoreConfig, frames: u32) -> usize {
    let mut core = Core::new(config, shape_model());
    for n in 0..frames {
        core.process(&ghost_scene(n), &NoStopwatch).unwrap();
    }
    let m = core.motion_image();
    (100..115)
        .map(|y| {
            m[y * W + 100..y * W + 140]
                .iter()
                .filter(|&&v| v != 0)
                .count()
        })
        .sum()
}

#[test]
fn a_ghost_joined_to_motion_is_learnt_once_it_has_stood_still_long() {
    let mut off = CoreConfig::default();
    off.background.stale_frames = 0;
    // Without rule 30 the region moves, so the whole of it is kept from the background.
    assert_eq!(ghost_motion_after(off, 60), 40 * 15);
    let mut on = CoreConfig::default();
    on.background.stale_frames = 25;
    // Not yet after 20 frames; gone after 40.
    assert_eq!(ghost_motion_after(on.clone(), 20), 40 * 15);
    assert_eq!(ghost_motion_after(on, 40), 0);
}

#[test]
fn a_track_made_while_the_clutter_map_is_young_need_not_go_far() {
    // A slow walker entering, classified on frame `made` with the map off. With the map
    // learning for 8 frames more, its track is tentative; once the map knows the place it
    // needs to have gone `clutter_warmup_reach` (0.015 x 320 = 4.8 px), not the
    // `clutter_reach` (9.6 px) of a track made where the map saw clutter.
    let shapes = [Shape::person(-12.0, 150.0, 0.7)];
    let mut off = CoreConfig::default();
    off.classify.clutter_level = 0.0;
    let (made, _) = announcements(&mut Core::new(off, shape_model()), &shapes, 100);
    assert_eq!(made.len(), 1, "{made:?}");
    let young = |reach: f32| {
        let mut config = CoreConfig::default();
        config.classify.clutter_warmup = made[0] + 8;
        config.classify.clutter_warmup_reach = reach;
        announcements(&mut Core::new(config, shape_model()), &shapes, 100)
    };
    let (new, first) = young(CoreConfig::default().classify.clutter_warmup_reach);
    let (new_far, _) = young(CoreConfig::default().classify.clutter_reach);
    assert_eq!((new.len(), new_far.len()), (1, 1), "{new:?} {new_far:?}");
    assert!(new[0] >= made[0] + 8, "not before the map knows: {new:?}");
    assert_eq!(first, Some(new[0]), "reported from its announcement on");
    assert!(
        new[0] + 3 <= new_far[0],
        "announced on frame {} against {}",
        new[0],
        new_far[0]
    );
}

/// A car 96 x 40 entering at the left at 8 px a frame (0.2 x its height a frame).
fn entering_car() -> Shape {
    let mut car = Shape::car(-100.0, 150.0, 8.0);
    (car.w, car.h) = (96, 40);
    car
}

/// The car's targets over `frames` frames, with `set` applied to the default config.
fn entering_car_targets(
    frames: u32,
    set: impl Fn(&mut CoreConfig),
) -> Vec<Vec<(u64, TargetClass, vigil::core::BBox)>> {
    let mut config = CoreConfig::default();
    config.classify.entry_person_aspect = 0.0;
    set(&mut config);
    let mut core = Core::new(config, shape_model());
    run(&mut core, &[entering_car()], frames)
}

fn first_announced(frames: &[Vec<(u64, TargetClass, vigil::core::BBox)>]) -> Option<usize> {
    frames.iter().position(|f| !f.is_empty())
}

#[test]
fn a_car_coming_into_view_fast_is_classified_before_it_is_wholly_in_view() {
    // Cut by the border, the car stands like a person until it is 54 px in. With rule 36
    // it votes vehicle from its growth and is announced sooner, as a vehicle, with the
    // car's box.
    let car = entering_car();
    let with = |growth: f32| {
        entering_car_targets(20, |c| {
            // The shape model calls the car's first slices people; real cars' are clutter.
            c.classify.clutter_level = 0.0;
            c.classify.entry_vehicle_growth = growth;
        })
    };
    let (fast, slow) = (with(0.1), with(0.0));
    let (f, s) = (
        first_announced(&fast).unwrap(),
        first_announced(&slow).unwrap(),
    );
    assert!(f < s, "announced on frame {f} against {s}");
    // Before it is wholly in view (frame 13), and a vehicle from the first.
    assert!(f < 13, "announced on frame {f}");
    assert!(
        fast[f..]
            .iter()
            .all(|t| t.len() == 1 && t[0].1 == TargetClass::Vehicle)
    );
    // Wholly in view, its box is the car's.
    for (n, targets) in fast.iter().enumerate().skip(14) {
        let (x, y) = car.position(n as u32, W, H);
        let v = iou(targets[0].2, x, y, car.w, car.h);
        assert!(v >= 0.7, "frame {n}: IoU {v:.2}, {:?}", targets[0].2);
    }
}

#[test]
fn a_car_coming_into_view_fast_is_classified_on_its_second_fast_frame() {
    // Rule 55: entering fast two frames running, the car need not persist for t_class; it
    // is announced a frame sooner, as a vehicle, and its box grows with its part in view.
    let with = |entry_t_class: u32| {
        entering_car_targets(24, |c| {
            c.classify.clutter_level = 0.0;
            c.classify.entry_vehicle_t_class = entry_t_class;
        })
    };
    let (early, late) = (with(2), with(0));
    let (e, l) = (
        first_announced(&early).unwrap(),
        first_announced(&late).unwrap(),
    );
    assert_eq!((e, l), (3, 4), "announced on frame {e} against {l}");
    assert!(
        early[e..]
            .iter()
            .all(|t| t.len() == 1 && t[0].1 == TargetClass::Vehicle)
    );
    // The car enters 8 px a frame: its box reaches the border and gains 8 px a frame.
    for (n, targets) in early.iter().enumerate().take(12).skip(e) {
        let b = targets[0].2;
        assert_eq!((b.left, b.width), (1, 19 + 8 * (n as u32 - 3)), "frame {n}");
    }
    // As late as the default t_class: the same track from then on.
    assert_eq!(early[l..], late[l..]);
}

#[test]
fn a_car_coming_into_view_fast_is_announced_during_the_clutter_warm_up() {
    // The same car entering while the clutter map is still learning (a warm-up of 40
    // frames, longer than its pass). Rule 38 announces it as soon as it is classified; the
    // warm-up alone holds it back until it is over.
    let with = |at_once: bool| {
        entering_car_targets(30, |c| {
            c.classify.clutter_warmup = 40;
            c.classify.warmup_entering_vehicles = at_once;
            // Rule 45 would announce it too, once it has gone steadily.
            c.classify.warmup_steady_steps = 0;
        })
    };
    let (at_once, held) = (with(true), with(false));
    let f = first_announced(&at_once).expect("announced");
    assert!(f < 13, "announced on frame {f}");
    assert!(at_once[f].iter().all(|t| t.1 == TargetClass::Vehicle));
    assert_eq!(first_announced(&held), None, "held back by the warm-up");
}

/// A clip looped (or a camera reopened) numbers its frames from the start again: targets
/// lost just before the frame numbers go back are held for rule 51 under later numbers
/// than the frames that follow. Eight shapes that bounce, three times over the same 192
/// frames, each time from frame 0, at 1280x720 (where the benches' scene first lost a
/// target so): the core goes on and every `target.lost` goes out once.
#[test]
fn frames_numbered_anew_are_processed() {
    let (w, h) = (1280, 720);
    let shapes = Shape::street(w);
    let order: Vec<u32> = (0..96).chain((0..96).rev()).collect();
    let mut core = vigil_core();
    let mut lost = std::collections::BTreeMap::<u64, u32>::new();
    for _ in 0..3 {
        for (seq, &n) in order.iter().enumerate() {
            let f = Frame::from_vec(w, h, render(w, h, &shapes, n, 3, 0), seq as u64).unwrap();
            let out = core.process(&f, &NoStopwatch).unwrap();
            for e in &out.events {
                if e.kind == EventKind::TargetLost {
                    *lost.entry(e.target.as_ref().unwrap().id).or_default() += 1;
                }
            }
        }
    }
    assert!(
        lost.values().all(|&n| n == 1),
        "target.lost per id: {lost:?}"
    );
}
