//! Small literal sequences with hand-counted scores.

use super::*;
use crate::mot::{CLASS_PERSON, CLASS_VEHICLE, MotBox};

fn b(left: f64, top: f64, width: f64, height: f64) -> MotBox {
    MotBox {
        left,
        top,
        width,
        height,
    }
}

fn gt(frame: u64, id: u64, bbox: MotBox) -> GtRow {
    GtRow {
        frame,
        id,
        bbox,
        flag: 1,
        class: CLASS_PERSON,
        visibility: 1.0,
    }
}

fn pred(frame: u64, id: u64, bbox: MotBox) -> PredRow {
    PredRow {
        frame,
        id,
        bbox,
        conf: 1.0,
        class: CLASS_PERSON,
    }
}

fn run(g: &[GtRow], p: &[PredRow]) -> Counts {
    evaluate(g, p, &EvalOptions::default()).unwrap()
}

#[test]
fn perfect_tracking_scores_one() {
    let boxes = [b(0.0, 0.0, 10.0, 20.0), b(50.0, 0.0, 10.0, 20.0)];
    let g: Vec<GtRow> = (1..=5)
        .flat_map(|f| (0..2).map(move |i| gt(f, i as u64 + 1, boxes[i])))
        .collect();
    let p: Vec<PredRow> = g.iter().map(|r| pred(r.frame, r.id + 10, r.bbox)).collect();
    let c = run(&g, &p);
    let s = c.summary();
    assert_eq!((c.tp, c.fp, c.fn_, c.idsw, c.frag), (10, 0, 0, 0, 0));
    assert_eq!((s.mota, s.motp, s.idf1), (1.0, 1.0, 1.0));
    assert_eq!(c.mostly_tracked, 2);
    assert_eq!(s.classification.person_accuracy, 1.0);
}

#[test]
fn id_switch_is_counted_once_and_costs_identity() {
    let a = b(0.0, 0.0, 10.0, 10.0);
    let g: Vec<GtRow> = (1..=4).map(|f| gt(f, 1, a)).collect();
    // Prediction 7 for two frames, then prediction 8 for two.
    let p: Vec<PredRow> = (1..=4)
        .map(|f| pred(f, if f <= 2 { 7 } else { 8 }, a))
        .collect();
    let c = run(&g, &p);
    assert_eq!((c.tp, c.idsw, c.idtp, c.idfn, c.idfp), (4, 1, 2, 2, 2));
    assert_eq!(c.summary().mota, 0.75);
    assert_eq!(c.summary().idf1, 0.5);
}

#[test]
fn kept_correspondence_beats_a_better_newcomer() {
    // Frame 2 has a prediction that overlaps better, but the frame-1 pairing is still valid.
    let g = vec![
        gt(1, 1, b(0.0, 0.0, 10.0, 10.0)),
        gt(2, 1, b(0.0, 0.0, 10.0, 10.0)),
    ];
    let p = vec![
        pred(1, 5, b(0.0, 0.0, 10.0, 10.0)),
        pred(2, 5, b(2.0, 0.0, 10.0, 10.0)),
        pred(2, 6, b(0.0, 0.0, 10.0, 10.0)),
    ];
    let c = run(&g, &p);
    assert_eq!((c.tp, c.fp, c.idsw), (2, 1, 0));
    assert!((c.iou_sum - (1.0 + 80.0 / 120.0)).abs() < 1e-12);
}

#[test]
fn fragmentation_and_mostly_lost() {
    let a = b(0.0, 0.0, 10.0, 10.0);
    let g: Vec<GtRow> = (1..=6).map(|f| gt(f, 1, a)).collect();
    // Tracked in frames 1, 3, 5: two gaps between tracked frames.
    let p: Vec<PredRow> = [1, 3, 5].iter().map(|&f| pred(f, 2, a)).collect();
    let c = run(&g, &p);
    assert_eq!((c.frag, c.fn_, c.partially_tracked), (2, 3, 1));
    let lost = run(&g, &p[..1]);
    assert_eq!((lost.frag, lost.mostly_lost), (0, 1));
}

#[test]
fn threshold_is_inclusive() {
    // IoU exactly 0.5: 10x10 against 10x20 containing it.
    let g = vec![gt(1, 1, b(0.0, 0.0, 10.0, 10.0))];
    let p = vec![pred(1, 1, b(0.0, 0.0, 10.0, 20.0))];
    assert_eq!(run(&g, &p).tp, 1);
    let p = vec![pred(1, 1, b(0.0, 0.0, 10.0, 20.5))];
    assert_eq!(run(&g, &p).tp, 0);
}

#[test]
fn dont_care_predictions_are_neither_tp_nor_fp() {
    let mut dc = gt(1, 2, b(100.0, 0.0, 10.0, 10.0));
    dc.flag = 0;
    let g = vec![gt(1, 1, b(0.0, 0.0, 10.0, 10.0)), dc];
    let p = vec![
        pred(1, 1, b(0.0, 0.0, 10.0, 10.0)),
        pred(1, 2, b(101.0, 0.0, 10.0, 10.0)),
        pred(1, 3, b(200.0, 0.0, 10.0, 10.0)),
    ];
    let c = run(&g, &p);
    assert_eq!((c.gt, c.pred, c.ignored_pred), (1, 2, 1));
    assert_eq!((c.tp, c.fp, c.fn_), (1, 1, 0));
    assert_eq!(c.gt_tracks, 1);
}

#[test]
fn majority_class_and_confusion() {
    let a = b(0.0, 0.0, 10.0, 10.0);
    let far = b(100.0, 0.0, 10.0, 10.0);
    let mut g: Vec<GtRow> = (1..=3).map(|f| gt(f, 1, a)).collect();
    g.extend((1..=3).map(|f| GtRow {
        class: CLASS_VEHICLE,
        ..gt(f, 2, far)
    }));
    g.push(GtRow {
        class: CLASS_VEHICLE,
        ..gt(1, 3, b(300.0, 0.0, 10.0, 10.0))
    });
    let classes = [CLASS_PERSON, CLASS_VEHICLE, CLASS_PERSON];
    let mut p: Vec<PredRow> = (1..=3)
        .map(|f| PredRow {
            class: classes[f as usize - 1],
            ..pred(f, 1, a)
        })
        .collect();
    p.extend((1..=3).map(|f| pred(f, 2, far)));
    let c = run(&g, &p);
    assert_eq!(
        c.confusion
            .get(CLASS_PERSON, Predicted::Class(CLASS_PERSON)),
        1
    );
    assert_eq!(
        c.confusion
            .get(CLASS_VEHICLE, Predicted::Class(CLASS_PERSON)),
        1
    );
    assert_eq!(c.confusion.get(CLASS_VEHICLE, Predicted::Unmatched), 1);
    let s = c.summary();
    assert_eq!(s.classification.person_accuracy, 1.0);
    assert_eq!(s.classification.vehicle_accuracy, 0.0);
    let t = &s.classification.confusion;
    assert_eq!(t.rows, ["person", "vehicle"]);
    assert_eq!(t.columns, ["person", "vehicle", "unmatched"]);
    assert_eq!(t.counts, [[1, 0, 0], [1, 0, 1]]);
}

#[test]
fn aggregate_sums_counts_before_ratios() {
    let a = b(0.0, 0.0, 10.0, 10.0);
    let one = run(&[gt(1, 1, a)], &[pred(1, 1, a)]);
    let g: Vec<GtRow> = (1..=3).map(|f| gt(f, 1, a)).collect();
    let missed = run(&g, &[]);
    let total = aggregate([&one, &missed]);
    assert_eq!((total.gt, total.tp, total.fn_), (4, 1, 3));
    // Summed: 1 - 3/4, not the mean of 1.0 and -0.0.
    assert_eq!(total.summary().mota, 0.25);
    assert_eq!(total.confusion.get(CLASS_PERSON, Predicted::Unmatched), 1);
}

#[test]
fn bad_input_is_an_error() {
    let a = b(0.0, 0.0, 10.0, 10.0);
    let dup = [gt(1, 1, a), gt(1, 1, a)];
    assert_eq!(
        evaluate(&dup, &[], &EvalOptions::default()).unwrap_err(),
        EvalError::DuplicateId {
            side: "ground truth",
            frame: 1,
            id: 1
        }
    );
    let nan = [pred(1, 1, b(f64::NAN, 0.0, 1.0, 1.0))];
    assert!(matches!(
        evaluate(&[], &nan, &EvalOptions::default()),
        Err(EvalError::NonFiniteBox { .. })
    ));
    assert!(evaluate(&[], &[], &EvalOptions { iou: 0.0 }).is_err());
}

#[test]
fn empty_input_gives_undefined_ratios() {
    let s = run(&[], &[]).summary();
    assert!(s.mota.is_nan() && s.idf1.is_nan());
    let json = serde_json::to_value(&s).unwrap();
    assert!(json["mota"].is_null());
}
