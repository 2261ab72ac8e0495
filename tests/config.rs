//! The shipped config and the config errors, through the real binary.

use std::collections::BTreeSet;
use std::process::Command;

use vigil::config::Config;

const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/vigil.toml");

fn leaves(v: &toml::Value, prefix: String, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(v, p, out);
            }
        }
        _ => {
            out.insert(prefix);
        }
    }
}

#[test]
fn shipped_config_is_the_defaults_and_sets_every_key() {
    let shipped = Config::load(SHIPPED.as_ref()).expect("config/vigil.toml is valid");
    assert_eq!(
        shipped,
        Config::default(),
        "config/vigil.toml documents the defaults"
    );
    let text = std::fs::read_to_string(SHIPPED).unwrap();
    let mut in_file = BTreeSet::new();
    leaves(&toml::from_str(&text).unwrap(), String::new(), &mut in_file);
    let mut all = BTreeSet::new();
    leaves(
        &toml::Value::try_from(Config::default()).unwrap(),
        String::new(),
        &mut all,
    );
    let missing: Vec<_> = all.difference(&in_file).collect();
    assert!(
        missing.is_empty(),
        "keys not documented in config/vigil.toml: {missing:?}"
    );
}

fn vigil(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vigil"))
        .args(args)
        .output()
        .expect("run vigil")
}

#[test]
fn check_config_accepts_the_shipped_file() {
    let out = vigil(&["check-config", SHIPPED]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains(": ok"));
}

#[test]
fn check_config_names_every_wrong_key_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        r#"
frobnicate = true
[source]
input = "camera-one"
widht = 640
fps = "fast"
[api]
listen = "localhost"
jpeg_quality = 101
[core.difference]
k = "three"
thresold = 9
[core.tracking]
alpha = 2.0
[core.background]
stale_frames = 300
[core.classify]
min_travel_size = -1.0
min_travel_floor = 2.0
"#,
    )
    .unwrap();
    let out = vigil(&["check-config", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml"), "{err}");
    for key in [
        "frobnicate:",
        "source.input:",
        "source.widht:",
        "source.fps:",
        "api.listen:",
        "api.jpeg_quality:",
        "core.difference.k:",
        "core.difference.thresold:",
        "core.tracking.alpha:",
        "core.background.stale_frames:",
        "core.classify.min_travel_size:",
        "core.classify.min_travel_floor:",
    ] {
        assert!(err.contains(key), "{key} not named in:\n{err}");
    }
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = vigil(&["check-config", "/nonexistent/vigil.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/vigil.toml") && err.contains("cannot read"),
        "{err}"
    );
    let out = vigil(&["run", "--config", "/nonexistent/vigil.toml"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/vigil.toml"));
}

/// A model file is checked when the config is: check-config names a malformed one (it used
/// to pass, and the daemon then panicked on its first motion region), and finds a relative
/// one beside the config file, not in the folder it runs in.
#[test]
fn check_config_checks_the_model_file_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("vigil.toml");
    std::fs::write(&config, "[classifier]\nmodel = \"camera.toml\"\n").unwrap();
    let model = dir.path().join("camera.toml");
    // Well-formed TOML of the right shape, but its mean has two values for one feature.
    let bad = "features = [\"aspect\"]\nreject_distance = 4.0\n\
               [[class]]\nclass = \"human\"\nmean = [1.0, 2.0]\ncovariance = [[1.0]]\n";
    std::fs::write(&model, bad).unwrap();
    let path = config.to_str().unwrap();
    let out = vigil(&["check-config", path]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("classifier.model") && err.contains("mean must have 1 values"),
        "{err}"
    );
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/classifier.toml"),
        &model,
    )
    .unwrap();
    let out = vigil(&["check-config", path]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
