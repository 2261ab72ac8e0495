//! The core on real footage in ../shared/data (see its README): MOTA/IDF1 and class
//! accuracy on tud-campus and pets09-s3mf1, vehicle accuracy on cdnet-highway and the CDnet
//! pixel F-measure of the motion image there (frames 470-1700, codes 85 and 170 ignored).
//! Skipped, with a message, where the data or ffmpeg is absent. The data is never copied
//! into the repository: clips are converted into a temporary folder.
//!
//! The issue sets no numeric bar on real footage; these tests aim at people and vehicles
//! being found at all (recall above `RECALL_TARGET`). The core does not reach that yet, so
//! each clip is held to a regression floor on MOTA (the level measured last, less a
//! margin) and the recall is printed next to its target (docs/core.md has the table).

use std::path::{Path, PathBuf};
use std::process::Command;

use vigil::core::{ClassifierModel, Core, CoreConfig, NoStopwatch};
use vigil::eval::{EvalOptions, evaluate};
use vigil::mot::{PredRow, parse_gt};
use vigil::source::FrameSource;
use vigil::source::y4m::{Y4mOptions, Y4mSource};

fn data() -> Option<PathBuf> {
    // VIGIL_DATA points elsewhere (a worktree whose parent has no shared/ folder).
    let dir = std::env::var_os("VIGIL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    if !dir.join("README.md").exists() {
        println!("skipped: {} is absent", dir.display());
        return None;
    }
    if Command::new("ffmpeg").arg("-version").output().is_err() {
        println!("skipped: ffmpeg is not installed");
        return None;
    }
    Some(dir)
}

fn to_y4m(data: &Path, clip: &str, out: &Path) {
    let status = Command::new(data.join("to-y4m"))
        .arg(clip)
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success(), "to-y4m {clip}");
}

/// Runs the core over the clip; calls `each` with the core after every frame.
fn replay(y4m: &Path, mut each: impl FnMut(u64, &Core)) -> Vec<PredRow> {
    let mut source = Y4mSource::open(y4m, Y4mOptions::default()).unwrap();
    let mut core = Core::new(CoreConfig::default(), ClassifierModel::builtin());
    let mut pred = Vec::new();
    while let Some(frame) = source.next_frame().unwrap() {
        let out = core.process(&frame, &NoStopwatch).unwrap();
        for t in &out.targets {
            pred.push(PredRow::from_target(frame.seq() + 1, t));
        }
        each(frame.seq() + 1, &core);
    }
    pred
}

fn score(data: &Path, clip: &str) -> vigil::eval::Summary {
    let dir = tempfile::tempdir().unwrap();
    let y4m = dir.path().join("clip.y4m");
    to_y4m(data, clip, &y4m);
    let pred = replay(&y4m, |_, _| {});
    let gt_text = std::fs::read_to_string(data.join(clip).join("gt.txt")).unwrap();
    let gt = parse_gt(&gt_text, "gt.txt").unwrap();
    let s = evaluate(&gt, &pred, &EvalOptions::default())
        .unwrap()
        .summary();
    println!(
        "{clip}: MOTA {:.3} IDF1 {:.3} precision {:.3} recall {:.3} person {:.3} vehicle {:.3}",
        s.mota,
        s.idf1,
        s.precision,
        s.recall,
        s.classification.person_accuracy,
        s.classification.vehicle_accuracy
    );
    s
}

/// Recall the real clips aim at: targets are found at all. Not met yet.
const RECALL_TARGET: f64 = 0.05;

/// Checks a clip's MOTA against its regression floor and prints recall against the target.
fn hold_floor(clip: &str, s: &vigil::eval::Summary, mota_floor: f64) {
    let met = if s.recall > RECALL_TARGET {
        "met"
    } else {
        "not met yet"
    };
    println!(
        "{clip}: recall {:.3} (target > {RECALL_TARGET}: {met}), MOTA {:.3} (floor {mota_floor})",
        s.recall, s.mota
    );
    assert!(
        s.mota >= mota_floor,
        "{clip}: MOTA {:.3} below its floor {mota_floor}",
        s.mota
    );
}

#[test]
fn tud_campus_and_pets09_tracking() {
    let Some(data) = data() else { return };
    // Measured MOTA -0.159 and -0.042 (no person matched: every box is a false positive).
    // tud-campus was -0.103 before the foliage rule's limit went from 12 to 24 frames: a
    // static region cut by the border, voted vehicle, is now reported for 21 frames before
    // the rule drops it (57 false boxes instead of 37); the same change took cdnet-highway
    // from -0.115 to -0.005 and distant-targets from 0.479 to 0.534 (docs/core.md, rule 10).
    // pets09-s3mf1 went from -0.042 to -0.076 with the split between heads (rule 19): the
    // group's merged region is reported as one person for 47 frames instead of 26, and to
    // -0.137 with the part search and growth (rules 24-25): the same one track holds the
    // group for 85 frames (its box too large to pair) instead of losing it at frame 62.
    // Rule 30 (stale foreground learnt) took pets09-s3mf1 from -0.148 to -0.087: the trail
    // behind the group is learnt, so fewer false boxes (92 -> 54).
    for (clip, mota_floor) in [("tud-campus", -0.19), ("pets09-s3mf1", -0.12)] {
        let s = score(&data, clip);
        hold_floor(clip, &s, mota_floor);
    }
}

fn read_png(path: &Path) -> Vec<u8> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    buf[..info.buffer_size()]
        .iter()
        .step_by(channels)
        .copied()
        .collect()
}

#[test]
fn cdnet_highway_motion_image_and_vehicles() {
    let Some(data) = data() else { return };
    let s = score(&data, "cdnet-highway");
    let dir = tempfile::tempdir().unwrap();
    let y4m = dir.path().join("clip.y4m");
    to_y4m(&data, "cdnet-highway", &y4m);
    let gt_dir = data.join("cdnet-highway/groundtruth");
    let (mut tp, mut fp, mut fn_) = (0u64, 0u64, 0u64);
    replay(&y4m, |frame, core| {
        if !(470..=1700).contains(&frame) {
            return;
        }
        let gt = read_png(&gt_dir.join(format!("gt{frame:06}.png")));
        for (&m, &g) in core.motion_image().iter().zip(&gt) {
            match (g, m != 0) {
                (85 | 170, _) => {}
                (255, true) => tp += 1,
                (255, false) => fn_ += 1,
                (_, true) => fp += 1,
                _ => {}
            }
        }
    });
    let precision = tp as f64 / (tp + fp).max(1) as f64;
    let recall = tp as f64 / (tp + fn_).max(1) as f64;
    let f = 2.0 * precision * recall / (precision + recall).max(1e-12);
    println!(
        "cdnet-highway motion image: precision {precision:.3} recall {recall:.3} F-measure {f:.3}"
    );
    // Measured F-measure 0.665, MOTA 0.010 (0.664 and -0.000 with rule 22 at IoU 0.5;
    // 0.633 and -0.009 before rule 30, which learns the stale foreground behind dense
    // traffic).
    assert!(f > 0.64, "F-measure {f:.3}");
    hold_floor("cdnet-highway", &s, -0.05);
}
