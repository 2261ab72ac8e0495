//! The real binary on the real clips of `../shared/data` (beside the repository; override with
//! `VIGIL_DATA`). Where the folder is absent (a fresh clone) every test here says so and
//! passes without running: the footage may not be copied into the repository.
//!
//! What is asserted: every frame runs, the output is well formed and scores, and the CDnet
//! pixel F-measure of the motion image on cdnet-highway (frames 470-1000, to stay quick) is
//! no lower than measured when these floors were set, minus a margin, in both modes, with
//! vigil's mode ahead of the paper's. `make eval-real` gives the full numbers.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn vigil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vigil"))
}

fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("VIGIL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    if dir.join("to-y4m").is_file() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: no real footage at {} (set VIGIL_DATA to the folder with to-y4m)",
            dir.display()
        );
        None
    }
}

/// Converted clips, shared by the tests of this file (converted once per run).
fn scratch() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().unwrap()).path()
}

fn y4m(data: &Path, clip: &str) -> PathBuf {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let out = scratch().join(format!("{clip}.y4m"));
    if !out.exists() {
        let status = Command::new(data.join("to-y4m"))
            .arg(clip)
            .arg(&out)
            .status()
            .expect("to-y4m runs (needs ffmpeg)");
        assert!(status.success(), "to-y4m {clip} failed");
    }
    out
}

fn config(mode: &str) -> PathBuf {
    let path = scratch().join(format!("{mode}.toml"));
    std::fs::write(&path, format!("[core]\nmode = \"{mode}\"\n")).unwrap();
    path
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}",
        cmd,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Replays `clip` in vigil's default mode and checks it runs every frame, writes sound MOT
/// rows (some, if `reports`) and scores against the clip's ground truth.
fn replay_and_score(clip: &str, frames: u64, reports: bool) {
    let Some(data) = data_dir() else { return };
    let input = y4m(&data, clip);
    let pred = scratch().join(format!("{clip}-pred.txt"));
    let stats = run_ok(
        vigil()
            .arg("replay")
            .arg(&input)
            .arg("--mot")
            .arg(&pred)
            .arg("--stats"),
    );
    assert!(stats.contains(&format!("frames: {frames}\n")), "{stats}");
    let text = std::fs::read_to_string(&pred).unwrap();
    let rows = vigil::mot::parse_pred(&text, "pred.txt").unwrap();
    assert!(!reports || !rows.is_empty(), "no target reported on {clip}");
    assert!(rows.iter().all(|r| (1..=frames).contains(&r.frame)));
    assert!(rows.iter().all(|r| r.class == 1 || r.class == 3));
    let gt_path = data.join(clip).join("gt.txt");
    let gt = vigil::mot::parse_gt(&std::fs::read_to_string(&gt_path).unwrap(), "gt.txt").unwrap();
    let scored_gt = gt.iter().filter(|r| r.flag != 0).count() as u64;
    let json = run_ok(
        vigil()
            .args(["eval", "--json", "--gt"])
            .arg(&gt_path)
            .arg("--pred")
            .arg(&pred),
    );
    let s: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(s["gt"], scored_gt, "{json}");
    assert_eq!(
        s["tp"].as_u64().unwrap() + s["fn"].as_u64().unwrap(),
        scored_gt
    );
    let mota = s["mota"].as_f64().expect("MOTA is a number");
    assert!(mota <= 1.0, "{json}");
}

#[test]
fn tud_campus_replays_every_frame_and_scores() {
    // vigil mode reports no target on this clip yet (docs/results.md says why; its one
    // false target went with t_class 5): only the run and the scoring are checked.
    replay_and_score("tud-campus", 71, false);
}

#[test]
fn pets09_replays_every_frame_and_scores() {
    // vigil mode reports no target on this clip yet: the walking group it reported as one
    // box too large to pair (57 boxes, none matched) is split between the walkers' heads
    // since rule 53, and no piece is promoted in the clip's 107 frames (docs/results.md).
    // Only the run and the scoring are checked.
    replay_and_score("pets09-s3mf1", 107, false);
}

/// F-measure of `mode`'s motion image on cdnet-highway frames 470-1000.
fn highway_f(mode: &str) -> Option<f64> {
    let data = data_dir()?;
    let input = y4m(&data, "cdnet-highway");
    let json = run_ok(
        vigil()
            .arg("score-motion")
            .arg(&input)
            .arg("--cdnet")
            .arg(data.join("cdnet-highway"))
            .arg("--config")
            .arg(config(mode))
            .args(["--last", "1000", "--json"]),
    );
    let s: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(s["frames_run"], 1000, "{json}");
    assert_eq!(s["frames"], 531, "{json}");
    assert_eq!(
        (s["first"].as_u64(), s["last"].as_u64()),
        (Some(470), Some(1000))
    );
    let f = s["f_measure"].as_f64().expect("F-measure is a number");
    eprintln!("cdnet-highway 470-1000, {mode} mode: F = {f:.4}");
    Some(f)
}

// Floors: measured F on frames 470-1000 (paper 0.464, vigil 0.628) minus about 0.05.
#[test]
fn highway_motion_f_measure_holds_its_floor() {
    if data_dir().is_none() {
        return;
    }
    let (paper, vigil_f) = std::thread::scope(|s| {
        let paper = s.spawn(|| highway_f("paper").unwrap());
        let vigil_f = highway_f("vigil").unwrap();
        (paper.join().unwrap(), vigil_f)
    });
    assert!(paper >= 0.40, "paper mode F {paper:.4} < 0.40");
    assert!(vigil_f >= 0.58, "vigil mode F {vigil_f:.4} < 0.58");
    assert!(
        vigil_f > paper,
        "vigil mode F {vigil_f:.4} <= paper {paper:.4}"
    );
}
