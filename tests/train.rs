//! `vigil train`, the real binary: fits a model from clips with ground truth, prints the
//! fit, writes a model the core loads and the Figure 4 scatter.

mod core_shapes;

use std::process::Command;

use core_shapes::{Shape, clip};
use vigil::core::{ClassifierModel, TargetClass};

#[test]
fn train_fits_a_model_from_clips() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = [
        vec![
            Shape::person(10.0, 150.0, 1.5),
            Shape::car(300.0, 60.0, -2.5),
        ],
        vec![
            Shape::person(300.0, 100.0, -1.2),
            Shape::car(0.0, 170.0, 3.0),
        ],
    ];
    let mut args: Vec<std::ffi::OsString> = vec!["train".into()];
    for (i, shapes) in scenes.iter().enumerate() {
        let (y4m, gt) = clip(320, 240, shapes, 80);
        let (c, g) = (
            dir.path().join(format!("c{i}.y4m")),
            dir.path().join(format!("g{i}.txt")),
        );
        std::fs::write(&c, y4m).unwrap();
        std::fs::write(&g, gt).unwrap();
        args.extend([
            "--clip".into(),
            c.into_os_string(),
            "--gt".into(),
            g.into_os_string(),
        ]);
    }
    let (model, svg) = (
        dir.path().join("classifier.toml"),
        dir.path().join("scatter.svg"),
    );
    args.extend([
        "--out".into(),
        model.clone().into_os_string(),
        "--svg".into(),
        svg.clone().into_os_string(),
    ]);
    args.extend(["--features".into(), "log_area,aspect".into()]);
    let out = Command::new(env!("CARGO_BIN_EXE_vigil"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("human: n = ") && stdout.contains("covariance"),
        "{stdout}"
    );
    let m = ClassifierModel::from_toml_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let human = m
        .classes
        .iter()
        .find(|c| c.class == TargetClass::Human)
        .unwrap();
    let vehicle = m
        .classes
        .iter()
        .find(|c| c.class == TargetClass::Vehicle)
        .unwrap();
    assert!(human.n > 20 && vehicle.n > 20, "{} {}", human.n, vehicle.n);
    // People stand (aspect = height / width > 1), cars lie.
    assert!(
        human.mean[1] > 1.5 && vehicle.mean[1] < 1.0,
        "{:?} {:?}",
        human.mean,
        vehicle.mean
    );
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.matches("<circle").count() == (human.n + vehicle.n) as usize
    );
    assert!(
        svg.contains("<path") && svg.contains("vehicle (n = "),
        "class ellipses are drawn"
    );
}

#[test]
fn train_needs_one_gt_per_clip() {
    let out = Command::new(env!("CARGO_BIN_EXE_vigil"))
        .args([
            "train", "--clip", "a.y4m", "--clip", "b.y4m", "--gt", "a.txt", "--out", "m.toml",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 --clip but 1 --gt"));
}
