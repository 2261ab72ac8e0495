//! `vigil eval --json` against py-motmetrics (tests/support/motmetrics_eval.py) on varied
//! sequences: hand-made ones for each effect, and random ones from a fixed seed.
//! Needs python3 with `motmetrics` (`.ci/ensure-deps test` installs it).

use std::path::{Path, PathBuf};
use std::process::Command;

use vigil::mot::{
    CLASS_PERSON, CLASS_VEHICLE, GtRow, MotBox, PredRow, write_gt_row, write_pred_row,
};

struct Case {
    name: String,
    gt: Vec<GtRow>,
    pred: Vec<PredRow>,
}

fn bx(left: f64, top: f64, width: f64, height: f64) -> MotBox {
    MotBox {
        left,
        top,
        width,
        height,
    }
}

fn gt(frame: u64, id: u64, bbox: MotBox, class: u32) -> GtRow {
    GtRow {
        frame,
        id,
        bbox,
        flag: 1,
        class,
        visibility: 1.0,
    }
}

fn pred(frame: u64, id: u64, bbox: MotBox, class: u32) -> PredRow {
    PredRow {
        frame,
        id,
        bbox,
        conf: 1.0,
        class,
    }
}

/// Two people and a car, tracked exactly.
fn perfect() -> Case {
    let mut g = Vec::new();
    for f in 1..=8u64 {
        let x = f as f64 * 3.0;
        g.push(gt(f, 1, bx(x, 10.0, 12.0, 30.0), CLASS_PERSON));
        g.push(gt(f, 2, bx(200.0 - x, 12.0, 11.0, 28.0), CLASS_PERSON));
        g.push(gt(
            f,
            3,
            bx(50.0 + 2.0 * x, 100.0, 60.0, 25.0),
            CLASS_VEHICLE,
        ));
    }
    let p = g
        .iter()
        .map(|r| pred(r.frame, r.id + 40, r.bbox, r.class))
        .collect();
    Case {
        name: "perfect".into(),
        gt: g,
        pred: p,
    }
}

/// Two people cross; the tracker swaps their ids where they meet, and one track is taken over
/// by a fresh id later.
fn id_switches() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=20u64 {
        let t = f as f64;
        let a = bx(10.0 + 5.0 * t, 50.0, 10.0, 24.0);
        let b = bx(110.0 - 5.0 * t, 52.0, 10.0, 24.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        g.push(gt(f, 2, b, CLASS_PERSON));
        let swapped = f > 10;
        let (ia, ib) = if swapped { (8, 7) } else { (7, 8) };
        let ib = if f > 15 { 9 } else { ib };
        p.push(pred(
            f,
            ia,
            bx(a.left + 0.5, a.top, 10.0, 24.0),
            CLASS_PERSON,
        ));
        p.push(pred(
            f,
            ib,
            bx(b.left, b.top + 0.75, 10.0, 24.0),
            CLASS_PERSON,
        ));
    }
    Case {
        name: "id_switches".into(),
        gt: g,
        pred: p,
    }
}

/// A second prediction fits the object better than its established track for a few frames:
/// CLEAR MOT keeps the established pairing while it stays valid (no switch), and switches only
/// once the old track drifts off.
fn competing_predictions() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=15u64 {
        let a = bx(50.0 + 2.0 * f as f64, 40.0, 20.0, 40.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        let drift = if f <= 10 {
            3.0
        } else {
            3.0 + 3.0 * (f - 10) as f64
        };
        p.push(pred(
            f,
            21,
            bx(a.left + drift, a.top, 20.0, 40.0),
            CLASS_PERSON,
        ));
        if f >= 5 {
            p.push(pred(
                f,
                22,
                bx(a.left + 0.5, a.top + 0.25, 20.0, 40.0),
                CLASS_PERSON,
            ));
        }
    }
    Case {
        name: "competing".into(),
        gt: g,
        pred: p,
    }
}

/// Missed frames, clutter the tracker reports, and a box in a frame with no ground truth.
fn false_positives_and_negatives() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=12u64 {
        let a = bx(20.0 + f as f64, 30.0, 14.0, 30.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        if f % 3 != 0 {
            p.push(pred(
                f,
                5,
                bx(a.left + 1.0, a.top, 14.0, 30.0),
                CLASS_PERSON,
            ));
        }
        if f % 4 == 1 {
            p.push(pred(f, 6, bx(150.0, 150.0, 20.0, 20.0), CLASS_VEHICLE));
        }
    }
    p.push(pred(30, 6, bx(150.0, 150.0, 20.0, 20.0), CLASS_VEHICLE));
    // Ground truth nobody tracks, and a box too far off to count.
    for f in 3..=6u64 {
        g.push(gt(f, 2, bx(200.0, 20.0, 40.0, 20.0), CLASS_VEHICLE));
        p.push(pred(f, 7, bx(215.0, 20.0, 40.0, 20.0), CLASS_VEHICLE));
    }
    Case {
        name: "fp_fn".into(),
        gt: g,
        pred: p,
    }
}

/// A track lost twice, re-found once with its old id and once with a new one; a ground-truth
/// object that leaves and comes back.
fn fragmented() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=30u64 {
        let a = bx(4.0 * f as f64, 60.0, 16.0, 34.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        let id = match f {
            1..=8 => Some(3),
            9..=11 => None,
            12..=18 => Some(3),
            19..=20 => None,
            _ => Some(4),
        };
        if let Some(id) = id {
            p.push(pred(
                f,
                id,
                bx(a.left - 1.0, a.top + 1.0, 16.0, 34.0),
                CLASS_PERSON,
            ));
        }
        if !(10..=14).contains(&f) {
            let b = bx(300.0, 100.0 + f as f64, 50.0, 20.0);
            g.push(gt(f, 2, b, CLASS_VEHICLE));
            if f % 7 != 0 {
                p.push(pred(f, 5, bx(b.left, b.top, 50.0, 21.0), CLASS_VEHICLE));
            }
        }
    }
    Case {
        name: "fragmented".into(),
        gt: g,
        pred: p,
    }
}

/// Don't-care boxes (flag 0): predictions on them vanish; a prediction between a don't-care
/// box and a real one; a don't-care box nothing predicts.
fn dont_care() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=10u64 {
        let a = bx(10.0 + f as f64, 10.0, 12.0, 30.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        p.push(pred(f, 11, a, CLASS_PERSON));
        let d = bx(100.0, 10.0, 20.0, 20.0);
        g.push(GtRow {
            flag: 0,
            ..gt(f, 2, d, 8)
        });
        if f % 2 == 0 {
            p.push(pred(f, 12, bx(101.0, 10.0, 20.0, 20.0), CLASS_PERSON));
        }
        // A prediction overlapping a real box (id 3, IoU 0.57) and a don't-care one (id 4,
        // IoU 0.78): the assignment gives it to the don't-care box, so it is dropped and the
        // real box is missed, until a better prediction for the real box comes (frame 6 on).
        let real = bx(200.0, 50.0, 20.0, 40.0);
        let dc = bx(208.0, 50.0, 20.0, 40.0);
        g.push(gt(f, 3, real, CLASS_PERSON));
        g.push(GtRow {
            flag: 0,
            ..gt(f, 4, dc, 7)
        });
        p.push(pred(f, 13, bx(205.5, 50.0, 20.0, 40.0), CLASS_PERSON));
        if f > 5 {
            p.push(pred(f, 14, bx(200.5, 50.0, 20.0, 40.0), CLASS_PERSON));
        }
        g.push(GtRow {
            flag: 0,
            ..gt(f, 5, bx(400.0, 10.0, 10.0, 10.0), 8)
        });
    }
    Case {
        name: "dont_care".into(),
        gt: g,
        pred: p,
    }
}

/// Boxes at, just above and just below IoU 0.5.
fn near_threshold() -> Case {
    let (mut g, mut p) = (Vec::new(), Vec::new());
    for f in 1..=6u64 {
        let a = bx(0.0, 0.0, 20.0, 20.0);
        g.push(gt(f, 1, a, CLASS_PERSON));
        // 20x40 containing 20x20: IoU exactly 0.5; then 0.5 ± a little.
        let h = match f % 3 {
            0 => 40.0,
            1 => 39.75,
            _ => 40.25,
        };
        p.push(pred(f, 2, bx(0.0, 0.0, 20.0, h), CLASS_PERSON));
        // Shifted by a third of the width: IoU = (2/3)/(4/3) = 0.5 exactly.
        let b = bx(100.0, 0.0, 24.0, 10.0);
        g.push(gt(f, 3, b, CLASS_VEHICLE));
        let dx = if f % 2 == 0 { 8.0 } else { 8.25 };
        p.push(pred(f, 4, bx(100.0 + dx, 0.0, 24.0, 10.0), CLASS_VEHICLE));
    }
    Case {
        name: "near_threshold".into(),
        gt: g,
        pred: p,
    }
}

/// A small deterministic generator (SplitMix64), so the random cases are the same every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }

    /// A multiple of 0.25 in [-q/4, q/4]: quarter pixels keep every coordinate exact in
    /// binary floating point in both tools.
    fn quarter(&mut self, q: u64) -> f64 {
        (self.below(2 * q + 1) as f64 - q as f64) / 4.0
    }
}

/// Objects moving across 40 frames; a noisy tracker that drops boxes, jitters them, changes
/// ids, swaps them, reports clutter and mislabels classes; one don't-care object.
fn random(seed: u64) -> Case {
    let mut rng = Rng(seed);
    let (mut g, mut p) = (Vec::new(), Vec::new());
    let objects = 5 + rng.below(4);
    let mut next_pred_id = 100;
    for id in 1..=objects {
        let start = 1 + rng.below(20);
        let end = (start + 5 + rng.below(30)).min(40);
        let class = if rng.chance(50) {
            CLASS_PERSON
        } else {
            CLASS_VEHICLE
        };
        let (w, h) = if class == CLASS_PERSON {
            (8.0 + rng.below(8) as f64, 20.0 + rng.below(20) as f64)
        } else {
            (30.0 + rng.below(30) as f64, 15.0 + rng.below(10) as f64)
        };
        let (x0, y0) = (rng.below(200) as f64, rng.below(150) as f64);
        let (vx, vy) = (rng.quarter(12), rng.quarter(4));
        let flag = u32::from(id != objects);
        let mut pred_id = next_pred_id;
        next_pred_id += 1;
        for f in start..=end {
            let t = (f - start) as f64;
            let b = bx(x0 + vx * t, y0 + vy * t, w, h);
            g.push(GtRow {
                flag,
                ..gt(f, id, b, class)
            });
            if rng.chance(12) {
                continue;
            }
            if rng.chance(4) {
                pred_id = next_pred_id;
                next_pred_id += 1;
            }
            let label = if rng.chance(10) {
                CLASS_PERSON + CLASS_VEHICLE - class
            } else {
                class
            };
            let jittered = bx(
                b.left + rng.quarter(8),
                b.top + rng.quarter(8),
                w + rng.quarter(6),
                h + rng.quarter(6),
            );
            p.push(pred(f, pred_id, jittered, label));
            if rng.chance(10) {
                // A duplicate detection of the same object competes with the track.
                let ghost = bx(b.left + rng.quarter(10), b.top + rng.quarter(10), w, h);
                p.push(pred(f, 500 + id, ghost, label));
            }
        }
    }
    for f in 1..=40 {
        if rng.chance(15) {
            let b = bx(rng.below(250) as f64, rng.below(200) as f64, 20.0, 20.0);
            p.push(pred(f, 900 + rng.below(3), b, CLASS_VEHICLE));
        }
    }
    // A tracker may report the same id twice in a frame only by mistake; keep ids unique.
    p.sort_by_key(|r| (r.frame, r.id));
    p.dedup_by_key(|r| (r.frame, r.id));
    Case {
        name: format!("random_{seed}"),
        gt: g,
        pred: p,
    }
}

fn write_case(dir: &Path, case: &Case) -> (PathBuf, PathBuf) {
    let (mut gt_text, mut pred_text) = (String::new(), String::new());
    for r in &case.gt {
        write_gt_row(&mut gt_text, r);
    }
    for r in &case.pred {
        write_pred_row(&mut pred_text, r);
    }
    let gt_path = dir.join(format!("{}_gt.txt", case.name));
    let pred_path = dir.join(format!("{}_pred.txt", case.name));
    std::fs::write(&gt_path, gt_text).unwrap();
    std::fs::write(&pred_path, pred_text).unwrap();
    (gt_path, pred_path)
}

fn json_of(cmd: &mut Command, what: &str) -> serde_json::Value {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{what} printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// py-motmetrics' scores for `pairs` of (gt, pred) files: the one pair's, or the combined.
fn motmetrics(pairs: &[(PathBuf, PathBuf)], iou: f64) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/motmetrics_eval.py");
    let mut cmd = Command::new("python3");
    cmd.arg(script).arg("--iou").arg(iou.to_string());
    for (gt, pred) in pairs {
        cmd.arg(gt).arg(pred);
    }
    let out = json_of(
        &mut cmd,
        "python3 tests/support/motmetrics_eval.py (needs motmetrics: .ci/ensure-deps test)",
    );
    if pairs.len() > 1 {
        out["combined"].clone()
    } else {
        out
    }
}

/// `vigil eval --json`'s scores for the same.
fn vigil_eval(pairs: &[(PathBuf, PathBuf)], iou: f64) -> serde_json::Value {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vigil"));
    cmd.args(["eval", "--json", "--iou"]).arg(iou.to_string());
    for (gt, pred) in pairs {
        cmd.arg("--gt").arg(gt).arg("--pred").arg(pred);
    }
    let out = json_of(&mut cmd, "vigil eval");
    if pairs.len() > 1 {
        out["combined"].clone()
    } else {
        out
    }
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

fn compare(name: &str, pairs: &[(PathBuf, PathBuf)], iou: f64) {
    let mm = motmetrics(pairs, iou);
    let ours = vigil_eval(pairs, iou);
    let expected: [(&str, f64); 19] = [
        ("mota", num(&mm, "mota")),
        // py-motmetrics' motp is the mean distance 1 − IoU; vigil's is the mean IoU.
        ("motp", 1.0 - num(&mm, "motp")),
        ("idf1", num(&mm, "idf1")),
        ("idp", num(&mm, "idp")),
        ("idr", num(&mm, "idr")),
        ("idsw", num(&mm, "num_switches")),
        ("fp", num(&mm, "num_false_positives")),
        ("fn", num(&mm, "num_misses")),
        ("frag", num(&mm, "num_fragmentations")),
        ("precision", num(&mm, "precision")),
        ("recall", num(&mm, "recall")),
        ("gt_tracks", num(&mm, "num_unique_objects")),
        ("mostly_tracked", num(&mm, "mostly_tracked")),
        ("partially_tracked", num(&mm, "partially_tracked")),
        ("mostly_lost", num(&mm, "mostly_lost")),
        ("gt", num(&mm, "num_objects")),
        ("pred", num(&mm, "num_predictions")),
        ("tp", num(&mm, "num_detections")),
        ("ignored_pred", num(&mm, "ignored_predictions")),
    ];
    for (key, want) in expected {
        let got = num(&ours, key);
        assert!(
            (got - want).abs() < 1e-6,
            "{name}: {key} is {got} in vigil, {want} in py-motmetrics\nvigil: {ours}\nmotmetrics: {mm}"
        );
    }
}

fn hand_made() -> Vec<Case> {
    vec![
        perfect(),
        id_switches(),
        competing_predictions(),
        false_positives_and_negatives(),
        fragmented(),
        dont_care(),
        near_threshold(),
    ]
}

#[test]
fn hand_made_cases_agree_with_motmetrics() {
    let dir = tempfile::tempdir().unwrap();
    for case in hand_made() {
        compare(&case.name, &[write_case(dir.path(), &case)], 0.5);
    }
}

#[test]
fn random_cases_agree_with_motmetrics() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 1..=6 {
        let case = random(seed);
        compare(&case.name, &[write_case(dir.path(), &case)], 0.5);
    }
}

#[test]
fn other_thresholds_agree_with_motmetrics() {
    let dir = tempfile::tempdir().unwrap();
    for (seed, iou) in [(7, 0.3), (8, 0.7)] {
        let case = random(seed);
        compare(&case.name, &[write_case(dir.path(), &case)], iou);
    }
}

#[test]
fn combined_sequences_agree_with_motmetrics_overall() {
    let dir = tempfile::tempdir().unwrap();
    let mut cases = hand_made();
    cases.push(random(9));
    let pairs: Vec<_> = cases.iter().map(|c| write_case(dir.path(), c)).collect();
    compare("combined", &pairs, 0.5);
}
