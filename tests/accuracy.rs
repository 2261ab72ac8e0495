//! The accuracy bars of the vision core (vigil mode, built-in model), on synthetic scenes
//! and seeds that neither the model (`vigil train` on seeds 1-3) nor the parameters were
//! tuned on: seeds 201 and 202 (201-210 for clutter and light-switch). The bars are the project's targets; where the core
//! does not meet one yet, the test holds it to a regression floor (the level measured
//! last, less a small margin), prints the measured value next to the bar, and docs/core.md
//! says the bar is not met. Raise a floor whenever the core gets better.

mod accuracy_support;

use std::collections::BTreeSet;

use accuracy_support::{SCENES, SceneRun, run_scene};
use vigil::core::{ClassifierModel, CoreConfig};
use vigil::mot::{CLASS_VEHICLE, GtRow, PredRow};

const HELD_OUT: [u64; 2] = [201, 202];

/// The bar on every scene: mean MOTA and IDF1 at least this.
const MOTA_IDF1_BAR: f64 = 0.85;

/// Per scene, the MOTA and IDF1 floors the core must hold (mean over the held-out seeds)
/// while it is below the bar: the measured value less 0.03, capped at the bar (an IDF1
/// above the bar on a scene whose MOTA is below it is held to the bar; pedestrian-crossing,
/// car-crossing, car-stops, pedestrians-occlusion, behind-pole, illumination-drift and
/// light-switch, over the bar on both, are held to the bar on both).
const FLOORS: [(&str, f64, f64); 10] = [
    ("pedestrian-crossing", 0.85, 0.85),
    ("car-crossing", 0.85, 0.85),
    ("mixed-traffic", 0.75, 0.83),
    ("car-stops", 0.85, 0.85),
    ("pedestrians-occlusion", 0.85, 0.85),
    ("behind-pole", 0.85, 0.85),
    ("group", 0.50, 0.62),
    ("illumination-drift", 0.85, 0.85),
    ("distant-targets", 0.67, 0.80),
    ("light-switch", 0.85, 0.85),
];

/// The bars "no target on clutter" and "the light switch makes no target" are checked on
/// more held-out seeds than the others (the scenes are short).
const TARGET_BAR_SEEDS: std::ops::RangeInclusive<u64> = 201..=210;

/// False positive boxes on light-switch (boxes on the pedestrian at IoU under 0.5),
/// summed over the held-out seeds: the core must not make more than this (measured 7,
/// plus a margin; 30 before a ghost stopped being a candidate region, rule 23).
const LIGHT_SWITCH_FP_CEILING: u64 = 20;

/// The bar: the stopped car is matched (IoU 0.5) on at least this share of its frames.
const STOPPED_CAR_BAR: f64 = 0.8;

fn runs(scene: &str) -> Vec<SceneRun> {
    HELD_OUT
        .iter()
        .map(|&seed| run_default(scene, seed))
        .collect()
}

/// One scene at one seed with the default config and the built-in model.
fn run_default(scene: &str, seed: u64) -> SceneRun {
    run_scene(
        scene,
        seed,
        &CoreConfig::default(),
        &ClassifierModel::builtin(),
    )
}

#[test]
fn every_scene_reaches_mota_and_idf1() {
    let mut failures = Vec::new();
    let mut below_bar = Vec::new();
    for (scene, mota_floor, idf1_floor) in FLOORS {
        let r = runs(scene);
        let mota = r.iter().map(|r| r.counts.summary().mota).sum::<f64>() / r.len() as f64;
        let idf1 = r.iter().map(|r| r.counts.summary().idf1).sum::<f64>() / r.len() as f64;
        println!(
            "{scene:22} MOTA {mota:.3} IDF1 {idf1:.3} (bar {MOTA_IDF1_BAR}, \
             floor {mota_floor:.2} / {idf1_floor:.2})"
        );
        if mota < MOTA_IDF1_BAR || idf1 < MOTA_IDF1_BAR {
            below_bar.push(scene);
        }
        if !(mota >= mota_floor && idf1 >= idf1_floor) {
            failures.push(format!(
                "{scene}: MOTA {mota:.3} (floor {mota_floor}), IDF1 {idf1:.3} (floor {idf1_floor})"
            ));
        }
    }
    println!("bar MOTA/IDF1 >= {MOTA_IDF1_BAR} not met yet on: {below_bar:?}");
    assert!(
        failures.is_empty(),
        "below the regression floor: {failures:?}"
    );
}

#[test]
fn floors_cover_every_scene_but_clutter() {
    let scenes: Vec<&str> = FLOORS.iter().map(|f| f.0).collect();
    let expected: Vec<&str> = SCENES.into_iter().filter(|s| *s != "clutter").collect();
    assert_eq!(scenes, expected);
    for (scene, mota, idf1) in FLOORS {
        assert!(
            mota <= MOTA_IDF1_BAR && idf1 <= MOTA_IDF1_BAR,
            "{scene}: a floor above the bar"
        );
    }
}

#[test]
fn people_and_vehicles_are_classified() {
    let mut all = vigil::eval::Counts::default();
    for scene in SCENES {
        for r in runs(scene) {
            all.merge(&r.counts);
        }
    }
    let c = all.summary().classification;
    println!(
        "person {:.3} vehicle {:.3} (bar 0.95)",
        c.person_accuracy, c.vehicle_accuracy
    );
    assert!(
        c.person_accuracy >= 0.95,
        "person accuracy {:.3}",
        c.person_accuracy
    );
    assert!(
        c.vehicle_accuracy >= 0.95,
        "vehicle accuracy {:.3}",
        c.vehicle_accuracy
    );
}

/// Target boxes reported on the clutter scene, per seed of `seeds`.
fn clutter_boxes(seeds: impl Iterator<Item = u64>, config: &CoreConfig) -> Vec<usize> {
    seeds
        .map(|seed| {
            run_scene("clutter", seed, config, &ClassifierModel::builtin())
                .pred
                .len()
        })
        .collect()
}

#[test]
fn clutter_makes_no_target() {
    let boxes = clutter_boxes(TARGET_BAR_SEEDS, &CoreConfig::default());
    println!("clutter: target boxes reported per seed {boxes:?} (bar 0)");
    assert!(
        boxes.iter().all(|&b| b == 0),
        "target boxes reported on clutter, seeds {TARGET_BAR_SEEDS:?}: {boxes:?}"
    );
    // The clutter map is what holds them back: without it foliage is reported.
    let mut off = CoreConfig::default();
    off.classify.clutter_level = 0.0;
    let without: usize = clutter_boxes(TARGET_BAR_SEEDS, &off).iter().sum();
    println!("clutter without the clutter map: {without} boxes");
    assert!(
        without > 0,
        "the clutter scene no longer tests the clutter map"
    );
}

/// Rule 56: on clutter seeds 656 and 829 a gust breaks a fragment off the crown's edge,
/// where the crown, one large region that persists, never dropped a transient; the map
/// must learn the crown from that persistent region, or the fragment is reported.
#[test]
fn a_crown_fragment_a_gust_breaks_off_is_not_reported() {
    let boxes = |config: &CoreConfig| clutter_boxes([656, 829].into_iter(), config);
    let with = boxes(&CoreConfig::default());
    assert_eq!(
        with,
        vec![0, 0],
        "crown fragments reported on seeds 656, 829"
    );
    let mut off = CoreConfig::default();
    off.classify.clutter_persistent_frames = 0;
    let without = boxes(&off);
    println!("crown fragments without rule 56: {without:?} boxes");
    assert!(
        without.iter().all(|&b| b > 0),
        "seeds 656 and 829 no longer test rule 56: {without:?}"
    );
}

/// Reported ids on `r` that are false targets: on most of their frames their box overlaps
/// no object at all (a box on the pedestrian that fits poorly is a false positive box,
/// not a target the scene made).
fn false_targets(r: &SceneRun) -> BTreeSet<u64> {
    let mut frames: std::collections::BTreeMap<u64, (usize, usize)> = Default::default();
    for p in &r.pred {
        let on_object =
            r.gt.iter()
                .any(|g| g.frame == p.frame && g.bbox.iou(&p.bbox) > 0.0);
        let e = frames.entry(p.id).or_default();
        e.0 += 1;
        e.1 += usize::from(!on_object);
    }
    frames
        .into_iter()
        .filter(|(_, (n, off))| 2 * off >= *n)
        .map(|(id, _)| id)
        .collect()
}

#[test]
fn light_switch_makes_no_target() {
    for seed in TARGET_BAR_SEEDS {
        let config = CoreConfig::default();
        let r = run_scene("light-switch", seed, &config, &ClassifierModel::builtin());
        let ids = false_targets(&r);
        println!("light-switch seed {seed}: false targets {ids:?} (bar none)");
        assert!(
            ids.is_empty(),
            "false targets on light-switch seed {seed}: {ids:?}"
        );
    }
}

#[test]
fn light_switch_boxes_fit_the_pedestrian() {
    let fps: Vec<u64> = runs("light-switch").iter().map(|r| r.counts.fp).collect();
    let total: u64 = fps.iter().sum();
    println!(
        "light-switch: {total} false positive boxes (per seed {fps:?}; \
         ceiling {LIGHT_SWITCH_FP_CEILING})"
    );
    assert!(
        total <= LIGHT_SWITCH_FP_CEILING,
        "{total} false boxes on light-switch (ceiling {LIGHT_SWITCH_FP_CEILING})"
    );
}

#[test]
fn stopped_car_keeps_its_id() {
    for r in runs("car-stops") {
        let car: Vec<_> = r.gt.iter().filter(|g| g.class == CLASS_VEHICLE).collect();
        assert!(!car.is_empty());
        let ids: BTreeSet<u64> = r
            .pred
            .iter()
            .filter(|p| {
                car.iter()
                    .any(|g| g.frame == p.frame && g.bbox.iou(&p.bbox) >= 0.5)
            })
            .map(|p| p.id)
            .collect();
        let covered = car
            .iter()
            .filter(|g| {
                r.pred
                    .iter()
                    .any(|p| p.frame == g.frame && g.bbox.iou(&p.bbox) >= 0.5)
            })
            .count();
        assert_eq!(ids.len(), 1, "the car was tracked under ids {ids:?}");
        let share = covered as f64 / car.len() as f64;
        println!(
            "car-stops: the car is matched on {covered} of {} frames ({share:.2}; bar {STOPPED_CAR_BAR})",
            car.len()
        );
        assert!(
            share >= STOPPED_CAR_BAR,
            "the car is matched on {covered} of {} frames",
            car.len()
        );
    }
}

/// On distant-targets seed 201 a car on the far road passes behind walker 4 (ground-truth
/// id) on frames 183-186, their regions one. The id on the walker before (frame 180) is
/// still on it after: on at least 75 of frames 200-300 (83 measured) at IoU 0.3, the walker
/// being 4-7 px wide. Without rule 40
/// (`tracking.hold_mixed_template`) the walker's template learnt the car, its track
/// followed the car out of the merge, and the walker was boxed with the walker beside it.
#[test]
fn a_walker_a_car_passes_keeps_its_track() {
    let on_walker = |hold: bool| {
        let mut config = CoreConfig::default();
        config.tracking.hold_mixed_template = hold;
        let r = run_scene("distant-targets", 201, &config, &ClassifierModel::builtin());
        let walker = |f: u64| {
            r.gt.iter()
                .find(|g| g.frame == f && g.id == 4)
                .map(|g| g.bbox)
        };
        let id_at = |f: u64, least: f64| {
            let w = walker(f)?;
            let p = r.pred.iter().filter(|p| p.frame == f);
            p.filter(|p| p.bbox.iou(&w) >= least).map(|p| p.id).next()
        };
        let id = id_at(180, 0.5).expect("the walker is tracked before the car passes");
        (200..=300).filter(|&f| id_at(f, 0.3) == Some(id)).count()
    };
    let (with, without) = (on_walker(true), on_walker(false));
    println!(
        "distant-targets 201: walker 4 keeps its id on {with} of 101 frames ({without} without rule 40)"
    );
    assert!(with >= 75, "kept on {with} of 101 frames");
    assert!(
        without < 40,
        "without rule 40, kept on {without} of 101 frames"
    );
}

/// Mixed-traffic seed 106: a car on the far road (ground-truth id 1, 61 frames) passes
/// behind walkers near the camera, whose heads stand just under it in the image. Rule 57
/// (`regions.join_spares_vehicles`) keeps the car's region and the walkers' apart; without
/// it rule 12 joined them, the car had no region of its own and was boxed on 18 frames
/// (44 with the rule, counted at IoU 0.5).
#[test]
fn a_car_behind_walkers_keeps_its_own_region() {
    let car_frames = |spare: bool| {
        let mut config = CoreConfig::default();
        config.regions.join_spares_vehicles = spare;
        let r = run_scene("mixed-traffic", 106, &config, &ClassifierModel::builtin());
        matched_ids(&r, |g| g.id == 1).0
    };
    let (with, without) = (car_frames(true), car_frames(false));
    println!(
        "mixed-traffic 106: the far car matched on {with} of 61 frames ({without} without rule 57)"
    );
    assert!(with >= 40, "matched on {with} of 61 frames");
    assert!(
        without <= 25,
        "without rule 57, matched on {without} of 61 frames"
    );
}

/// On behind-pole seed 101 the walker passes behind a parked car on frames 162-217, its
/// lower half hidden. With rule 58 (`tracking.hidden_lower_part`) its track takes the
/// region of its upper half, the box of its part in view, once the template's legs no
/// longer look like what stands there. Without it the track kept the whole walker's box
/// over the car and missed IoU 0.5 on most of those frames.
#[test]
fn a_walker_behind_a_parked_car_is_boxed_by_its_part_in_view() {
    let hidden_frames = |hidden: bool| {
        let mut config = CoreConfig::default();
        config.tracking.hidden_lower_part = hidden;
        let r = run_scene("behind-pole", 101, &config, &ClassifierModel::builtin());
        frames_matched(&r, 162..=217)
    };
    let (with, without) = (hidden_frames(true), hidden_frames(false));
    println!(
        "behind-pole 101: the walker behind the car matched on {with} of 56 frames ({without} without rule 58)"
    );
    assert!(with >= 50, "matched on {with} of 56 frames");
    assert!(
        without <= 20,
        "without rule 58, matched on {without} of 56 frames"
    );
}

/// Of `frames`, those on which a reported box pairs at IoU 0.5 with the run's first
/// ground-truth object there (a scene with one car or one walker).
fn frames_matched(r: &SceneRun, frames: std::ops::RangeInclusive<u64>) -> usize {
    frames
        .filter(|&f| {
            let car = r.gt.iter().find(|g| g.frame == f).map(|g| g.bbox);
            let preds = r.pred.iter().filter(|p| p.frame == f);
            car.is_some_and(|c| preds.clone().any(|p| p.bbox.iou(&c) >= 0.5))
        })
        .count()
}

/// On car-crossing seed 201 the car leaves through the right border on frames 35-40. With
/// rule 47 (`tracking.exit_regions`) its track takes the part still in view each frame, so
/// the car is matched at IoU 0.5 on every one of them, and the track is gone once the car
/// is (no box after frame 40). Without it the track kept the whole car's box past the
/// border and was lost at frame 39, with a third of the car still in view.
#[test]
fn a_car_leaving_is_tracked_until_it_has_gone() {
    let leaving = |exit: bool| {
        let mut config = CoreConfig::default();
        config.tracking.exit_regions = exit;
        let r = run_scene("car-crossing", 201, &config, &ClassifierModel::builtin());
        let matched = frames_matched(&r, 35..=40);
        let after = r.pred.iter().filter(|p| p.frame > 40).count();
        (matched, after)
    };
    let (with, without) = (leaving(true), leaving(false));
    println!(
        "car-crossing 201: frames 35-40 matched, boxes after: {with:?} ({without:?} without rule 47)"
    );
    assert_eq!(with, (6, 0));
    assert!(without.0 < 6, "without rule 47: {without:?}");
}

/// Car-stops seed 104: a car comes into view at the left from frame 40 and stops half in
/// view. Rule 55 (`classify.entry_vehicle_t_class`) makes its track on frame 42 from the
/// car's first 28 columns. Rule 54 (`tracking.entry_regions`) grows that track with the
/// car's part in view, which stands like a person and votes so; without it the track
/// kept its first box, slid inward with its template and was lost at frame 63, while
/// the car stood in view. Counted: frames 42-62 with the car matched at IoU 0.5.
#[test]
fn a_car_classified_as_it_comes_into_view_grows_with_its_part_in_view() {
    let entering = |regions: bool| {
        let mut config = CoreConfig::default();
        config.tracking.entry_regions = regions;
        let r = run_scene("car-stops", 104, &config, &ClassifierModel::builtin());
        frames_matched(&r, 42..=62)
    };
    let (with, without) = (entering(true), entering(false));
    println!("car-stops 104: frames 42-62 matched {with} ({without} without rule 54)");
    assert!(with >= 19, "matched on {with} of 21 frames");
    assert!(
        without <= 5,
        "without rule 54, matched on {without} of 21 frames"
    );
}

/// Pedestrian-crossing seed 109: a walker crossing right to left near the camera, its feet
/// and contact shadow on the bottom rows of the image. For three frames its region was its
/// legs, the box slid down with the template to 9 px below the image, and rule 27 took the
/// walker for leaving through the bottom: the track was lost mid-image and a second id
/// took the walker from frame 81. Rule 48 asks a track leaving through the top or the
/// bottom to have come that way by half its height; this one had come 10 px down in 60
/// frames. Every box on the walker is one id now.
#[test]
fn a_walker_crossing_near_the_bottom_keeps_its_id() {
    let r = run_default("pedestrian-crossing", 109);
    let (matched, ids) = matched_ids(&r, |_| true);
    println!("pedestrian-crossing 109: {matched} boxes on the walker, ids {ids:?}");
    assert_eq!(ids.len(), 1, "ids on the walker: {ids:?}");
    assert!(matched >= 70, "{matched} boxes on the walker");
}

/// Pedestrians-occlusion seed 102: the first walker passes behind the second and its track
/// is lost for a few frames; a new track took it up under a second id (76 boxes under the
/// first, 106 under the second). With rule 51 the new track, made where the lost one's
/// velocity put it, takes its id back: every box on the walker is one id.
#[test]
fn a_walker_lost_behind_another_gets_its_id_back() {
    let without = |c: &mut CoreConfig| c.tracking.relink_frames = 0;
    keeps_one_id("pedestrians-occlusion", 102, 1, 150, without);
}

/// Distant-targets seed 202 (held out): a walker 11 px tall is lost for a few frames and
/// its new potential target, going 0.5 px a frame, took t_class and `min_travel` to be
/// promoted: by then rule 51's 15 frames were over and it came back under a second id (133
/// boxes under one, 91 under the other). Rule 52 promotes a potential target that would
/// take a lost target's id back after 3 frames, however far it has gone: one id on all of
/// the walker's boxes.
#[test]
fn a_slow_walker_lost_for_a_moment_gets_its_id_back() {
    let without = |c: &mut CoreConfig| c.tracking.relink_t_class = 0;
    keeps_one_id("distant-targets", 202, 6, 220, without);
}

/// Ground-truth object `id` of a scene is matched on at least `boxes` frames under one
/// id with the default config, and under more than one with `without` applied (the rule
/// under test turned off).
fn keeps_one_id(scene: &str, seed: u64, id: u64, boxes: usize, without: impl Fn(&mut CoreConfig)) {
    let (matched, ids) = one_object_ids(scene, seed, id, |_| {});
    assert_eq!(ids.len(), 1, "ids on object {id}: {ids:?}");
    assert!(matched >= boxes, "{matched} boxes on object {id}");
    let (_, ids) = one_object_ids(scene, seed, id, without);
    assert!(
        ids.len() > 1,
        "with the rule off, object {id} has ids {ids:?}"
    );
}

/// The boxes matched on ground-truth object `id` of a scene run with the default config
/// as `change` leaves it, and the predicted ids on them.
fn one_object_ids(
    scene: &str,
    seed: u64,
    id: u64,
    change: impl Fn(&mut CoreConfig),
) -> (usize, BTreeSet<u64>) {
    let mut config = CoreConfig::default();
    change(&mut config);
    let r = run_scene(scene, seed, &config, &ClassifierModel::builtin());
    let (matched, ids) = matched_ids(&r, |g| g.id == id);
    println!("{scene} {seed}: {matched} boxes on object {id}, ids {ids:?}");
    (matched, ids)
}

/// Car-stops seed 127: the car comes into view at the left border and stops there with a
/// third of it in view, for 95 frames, before it drives on. Its region, under its contact
/// shadow, is too tall for its width to vote vehicle while it is cut by the border, so
/// its track kept the box it was made with, had no motion support, and was lost at frame
/// 64 once its box, smaller than the car, let the rest be learnt into the background; the
/// car drove off under a second id. With rule 49 the track takes the part of the car in
/// view: every frame the car is at least 30 % in view, it is matched at IoU 0.5, by one id.
#[test]
fn a_car_stopped_half_in_view_keeps_its_track() {
    let r = run_default("car-stops", 127);
    let car = |g: &GtRow| g.class == CLASS_VEHICLE && g.visibility >= 0.3;
    let frames = r.gt.iter().filter(|g| car(g)).count();
    let (matched, ids) = matched_ids(&r, car);
    println!("car-stops 127: car matched on {matched} of {frames} frames, ids {ids:?}");
    assert!(frames > 100);
    assert_eq!(matched, frames);
    assert_eq!(ids.len(), 1, "ids on the car: {ids:?}");
}

/// Behind-pole seed 108 (a tuning seed): a walker 7-15 px wide walks left past a wall whose
/// pattern its template, mostly background, matches about as well as the walker. From
/// frame 106 the best match where the template was stepped it 4-6 px back, right, onto
/// the wall, while the walker's region went on left; the track sat there, reported on the
/// wall, until a new one took the walker, and this happened again along the wall. With
/// rule 50 (`tracking.step_back`) a person track that would step back against its motion
/// takes its region's match instead: fewer false boxes, fewer identity switches.
#[test]
fn a_walker_does_not_step_back_onto_the_wall_behind_it() {
    let run = |step_back: f32| {
        let mut config = CoreConfig::default();
        config.tracking.step_back = step_back;
        let c = run_scene("behind-pole", 108, &config, &ClassifierModel::builtin()).counts;
        (c.fp, c.idsw, c.summary().mota)
    };
    let (with, without) = (run(2.0), run(0.0));
    println!("behind-pole 108: false boxes, switches, MOTA {with:?} ({without:?} without rule 50)");
    assert!(with.0 + 30 <= without.0, "{with:?} against {without:?}");
    assert!(with.1 < without.1, "{with:?} against {without:?}");
}

/// Over the ground-truth rows `which` picks, on how many a reported box pairs at IoU 0.5,
/// and the ids of those boxes.
fn matched_ids(r: &SceneRun, which: impl Fn(&GtRow) -> bool) -> (usize, BTreeSet<u64>) {
    let on = |g: &GtRow| {
        let pair = |p: &&PredRow| p.frame == g.frame && p.bbox.iou(&g.bbox) >= 0.5;
        r.pred.iter().find(pair).map(|p| p.id)
    };
    let ids: Vec<u64> = r.gt.iter().filter(|g| which(g)).filter_map(on).collect();
    (ids.len(), ids.into_iter().collect())
}

/// Not a check: the diagnosis table (`tests/accuracy_support/diagnose.rs`), run on demand:
/// `VIGIL_SEEDS=101,102,103 cargo test --test accuracy -- --ignored --nocapture diagnose`.
#[test]
#[ignore = "a diagnosis tool that prints a table; run with --ignored"]
fn diagnose() {
    accuracy_support::diagnose::diagnose();
}
