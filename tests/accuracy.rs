//! The accuracy bars of the vision core (vigil mode, built-in model), on synthetic scenes
//! and seeds that neither the model (`vigil train` on seeds 1-3) nor the parameters were
//! tuned on: seeds 201 and 202. These are the project's targets; the numbers measured
//! are in docs/core.md.

mod accuracy_support;

use std::collections::BTreeSet;

use accuracy_support::{SCENES, SceneRun, run_scene};
use vigil::core::{ClassifierModel, CoreConfig};
use vigil::mot::CLASS_VEHICLE;

const HELD_OUT: [u64; 2] = [201, 202];

fn runs(scene: &str) -> Vec<SceneRun> {
    HELD_OUT
        .iter()
        .map(|&seed| {
            run_scene(
                scene,
                seed,
                &CoreConfig::default(),
                &ClassifierModel::builtin(),
            )
        })
        .collect()
}

#[test]
fn every_scene_reaches_mota_and_idf1() {
    let mut failures = Vec::new();
    for scene in SCENES.iter().filter(|s| **s != "clutter") {
        let r = runs(scene);
        let mota = r.iter().map(|r| r.counts.summary().mota).sum::<f64>() / r.len() as f64;
        let idf1 = r.iter().map(|r| r.counts.summary().idf1).sum::<f64>() / r.len() as f64;
        println!("{scene:22} MOTA {mota:.3} IDF1 {idf1:.3}");
        if !(mota >= 0.85 && idf1 >= 0.85) {
            failures.push(format!("{scene}: MOTA {mota:.3}, IDF1 {idf1:.3}"));
        }
    }
    assert!(failures.is_empty(), "below MOTA/IDF1 0.85: {failures:?}");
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
        "person {:.3} vehicle {:.3}",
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

#[test]
fn clutter_makes_no_target() {
    for r in runs("clutter") {
        assert!(
            r.pred.is_empty(),
            "{} target boxes reported on clutter",
            r.pred.len()
        );
    }
}

#[test]
fn light_switch_makes_no_false_target() {
    for r in runs("light-switch") {
        assert_eq!(r.counts.fp, 0, "false boxes on light-switch");
    }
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
        assert!(
            covered * 10 >= car.len() * 8,
            "the car is tracked on {covered} of {} frames",
            car.len()
        );
    }
}
