//! `vigil replay`, the real binary: MOT rows, events, stats, stdin, config errors, bad input.

mod core_shapes;

use std::io::Write;
use std::process::{Command, Stdio};

use core_shapes::{Shape, clip};

fn vigil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vigil"))
}

fn shapes_clip(dir: &std::path::Path) -> std::path::PathBuf {
    let (y4m, _) = clip(
        320,
        240,
        &[
            Shape::person(10.0, 150.0, 1.5),
            Shape::car(300.0, 60.0, -2.5),
        ],
        60,
    );
    let path = dir.join("clip.y4m");
    std::fs::write(&path, y4m).unwrap();
    path
}

#[test]
fn replay_writes_mot_events_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let clip = shapes_clip(dir.path());
    let (mot, events) = (dir.path().join("pred.txt"), dir.path().join("events.jsonl"));
    let out = vigil()
        .arg("replay")
        .arg(&clip)
        .arg("--mot")
        .arg(&mot)
        .arg("--events")
        .arg(&events)
        .arg("--stats")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("frames: 60"), "{stdout}");
    assert!(
        stdout.contains("difference") && stdout.contains("track"),
        "{stdout}"
    );
    let rows = vigil::mot::parse_pred(&std::fs::read_to_string(&mot).unwrap(), "pred.txt").unwrap();
    assert!(rows.len() > 40, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.class == 1 || r.class == 3));
    assert!(rows.iter().all(|r| (1..=60).contains(&r.frame)));
    let text = std::fs::read_to_string(&events).unwrap();
    let kinds: Vec<String> = text
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["type"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert!(
        kinds.iter().filter(|k| *k == "target.new").count() >= 1,
        "{kinds:?}"
    );
}

#[test]
fn replay_reads_stdin_and_paper_mode_config() {
    let dir = tempfile::tempdir().unwrap();
    let clip = shapes_clip(dir.path());
    let config = dir.path().join("vigil.toml");
    std::fs::write(
        &config,
        "[core]\nmode = \"paper\"\n[core.tracking]\nlost_after = 5\n[api]\nlisten = \"127.0.0.1:9\"\n",
    )
    .unwrap();
    let mot = dir.path().join("pred.txt");
    let mut child = vigil()
        .args(["replay", "-", "--config"])
        .arg(&config)
        .arg("--mot")
        .arg(&mot)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(&clip).unwrap())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&mot).unwrap().lines().count() > 0);
}

/// The daemon's config file works for replay: `classifier.model` is read relative to the
/// config file's folder (here a copy of the shipped model, so the output is the built-in
/// model's), and a model file that is no model is an error that names it, not a panic.
#[test]
fn replay_reads_the_daemons_config_and_its_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let clip = shapes_clip(dir.path());
    let sub = dir.path().join("etc");
    std::fs::create_dir(&sub).unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/classifier.toml"),
        sub.join("camera.toml"),
    )
    .unwrap();
    let daemon = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/vigil.toml"))
        .unwrap()
        .replace("model = \"\"", "model = \"camera.toml\"");
    let config = sub.join("vigil.toml");
    std::fs::write(&config, daemon).unwrap();
    let replay = |config: Option<&std::path::Path>, mot: &std::path::Path| {
        let mut cmd = vigil();
        cmd.arg("replay").arg(&clip).arg("--mot").arg(mot);
        if let Some(c) = config {
            cmd.arg("--config").arg(c);
        }
        cmd.current_dir(dir.path()).output().unwrap()
    };
    let (mot, plain) = (dir.path().join("with.txt"), dir.path().join("without.txt"));
    let out = replay(Some(&config), &mot);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(replay(None, &plain).status.success());
    let with = std::fs::read_to_string(&mot).unwrap();
    assert!(with.lines().count() > 40, "{with}");
    assert_eq!(with, std::fs::read_to_string(&plain).unwrap());
    std::fs::write(
        sub.join("camera.toml"),
        "features = [\"aspect\"]\nreject_distance = 4.0\n",
    )
    .unwrap();
    let out = replay(Some(&config), &mot);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("classifier.model") && err.contains("camera.toml"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn replay_config_errors_name_every_key() {
    let dir = tempfile::tempdir().unwrap();
    let clip = shapes_clip(dir.path());
    let config = dir.path().join("bad.toml");
    std::fs::write(
        &config,
        "[core.tracking]\nalfa = 0.2\n[core]\nfoo = 1\n[classifier]\nfiles = \"x\"\n[api]\nlisten = \"x\"\n",
    )
    .unwrap();
    let out = vigil()
        .arg("replay")
        .arg(&clip)
        .arg("--config")
        .arg(&config)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("core.tracking.alfa: unknown field"), "{err}");
    assert!(err.contains("core.foo: unknown field"), "{err}");
    assert!(err.contains("classifier.files: unknown field"), "{err}");
    // The file is the daemon's: its other sections are checked as `vigil check-config` does.
    assert!(err.contains("api.listen"), "{err}");
    std::fs::write(&config, "[core.tracking]\nalpha = 7.0\n").unwrap();
    let out = vigil()
        .arg("replay")
        .arg(&clip)
        .arg("--config")
        .arg(&config)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("core.tracking.alpha: must be"));
}

#[test]
fn replay_reports_a_truncated_clip() {
    let dir = tempfile::tempdir().unwrap();
    let clip = shapes_clip(dir.path());
    let mut bytes = std::fs::read(&clip).unwrap();
    bytes.truncate(bytes.len() - 1000);
    std::fs::write(&clip, bytes).unwrap();
    let out = vigil().arg("replay").arg(&clip).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("frame 60") && err.contains("byte offset"),
        "{err}"
    );
}
