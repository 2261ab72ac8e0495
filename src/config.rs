//! The daemon's typed configuration (`config/vigil.toml`).
//!
//! Every section is a serde struct with `deny_unknown_fields` and defaults for every key, so
//! an empty file is a valid config. serde stops at the first error, and a user fixing a
//! config wants all of them at once, so [`Config::from_toml_str`] first parses the file to a
//! `toml::Value` and tries each key the file sets on its own against the defaults
//! ([`key_errors`]): every unknown key and every value of the wrong type is reported with
//! its full path. Checks across keys (ranges, addresses) come after, in [`Config::validate`].

use std::fmt;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::core::{ClassifierModel, CoreConfig, IgnoreMask, parse_pgm_mask};
use crate::source::v4l2::FormatRequest;

/// The longest wait between two attempts to reopen a failed source (issue 4: "retries at
/// least every 2 s, forever").
pub const MAX_RECONNECT_MS: u64 = 2000;

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub source: SourceConfig,
    pub capture: CaptureConfig,
    pub api: ApiConfig,
    pub classifier: ClassifierConfig,
    pub mask: MaskConfig,
    pub core: CoreConfig,
}

/// Where frames come from and what to ask the camera for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SourceConfig {
    /// `/dev/videoN`, `/dev/v4l/by-id/...`, `synthetic[:SCENE]`, `FILE.y4m` or
    /// `faulty:PLAN:INNER` (see [`crate::daemon::fault`]).
    pub input: String,
    pub format: FormatRequest,
    pub width: u32,
    pub height: u32,
    /// Frames per second to ask for; 0 keeps the driver's (or the file's) rate.
    pub fps: u32,
    /// Processing size after capture; 0 keeps the capture size.
    pub process_width: u32,
    pub process_height: u32,
    /// A camera that delivers nothing for this long is treated as lost and reopened.
    pub timeout_ms: u64,
    /// mmap buffers queued with the V4L2 driver.
    pub buffers: u32,
    /// Seed of the synthetic camera's first loop.
    pub seed: u64,
}

impl Default for SourceConfig {
    fn default() -> Self {
        SourceConfig {
            input: "/dev/video0".into(),
            format: FormatRequest::Auto,
            width: 640,
            height: 480,
            fps: 30,
            process_width: 0,
            process_height: 0,
            timeout_ms: 2000,
            buffers: 4,
            seed: 1,
        }
    }
}

/// The capture thread and its queue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CaptureConfig {
    /// Frames the capture -> pipeline channel holds; when full, the oldest is dropped.
    pub queue: usize,
    /// First wait before reopening a failed source; doubles up to `reconnect_max_ms`.
    pub reconnect_min_ms: u64,
    pub reconnect_max_ms: u64,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        CaptureConfig {
            queue: 2,
            reconnect_min_ms: 100,
            reconnect_max_ms: MAX_RECONNECT_MS,
        }
    }
}

/// The HTTP/JSON and websocket API.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ApiConfig {
    pub listen: String,
    /// Bearer token required on every endpoint but `/healthz`; empty: no token.
    pub token: String,
    /// File holding the token (first line), instead of `token`; empty: none.
    pub token_file: String,
    /// Events kept in memory for `/api/v1/events` and websocket replay.
    pub event_ring: usize,
    /// Events queued per websocket client before it is told it lagged.
    pub ws_queue: usize,
    /// Seconds between websocket pings.
    pub ws_ping_s: u64,
    /// Highest rate of `/api/v1/targets/ws` messages per client.
    pub targets_ws_hz: f64,
    /// Highest frame rate of `/api/v1/stream.mjpeg`.
    pub mjpeg_fps: f64,
    /// JPEG quality of snapshots and the MJPEG stream (1-100).
    pub jpeg_quality: u8,
}

impl Default for ApiConfig {
    fn default() -> Self {
        ApiConfig {
            listen: "127.0.0.1:8080".into(),
            token: String::new(),
            token_file: String::new(),
            event_ring: 1024,
            ws_queue: 256,
            ws_ping_s: 15,
            targets_ws_hz: 10.0,
            mjpeg_fps: 5.0,
            jpeg_quality: 80,
        }
    }
}

/// Where the classifier's class models come from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClassifierConfig {
    /// A `classifier.toml` (as `vigil train` writes); empty: the built-in model.
    pub model: String,
}

/// An ignore mask image, on top of `core.regions.ignore`'s rectangles.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MaskConfig {
    /// A binary PGM (P5) the size of the processed frame: non-zero pixels are ignored;
    /// empty: none.
    pub file: String,
}

/// A config file that cannot be used: every problem in it, each naming its key path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ConfigError {
    /// The file (or `<command line>` for overrides).
    pub origin: String,
    pub problems: Vec<String>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "{}: {n} problem{}",
            self.origin,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            write!(f, "\n  {p}")?;
        }
        Ok(())
    }
}

impl Config {
    /// Reads and checks a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            origin: origin.clone(),
            problems: vec![format!("cannot read the config file: {e}")],
        })?;
        let mut config = Config::from_toml_str(&text, &origin)?;
        config.resolve_files(path.parent().unwrap_or(Path::new("")));
        Ok(config)
    }

    /// Makes the files the config names (`classifier.model`, `mask.file`,
    /// `api.token_file`) relative to `dir`, the config file's folder, where they are
    /// relative: `/etc/vigil/vigil.toml` saying `model = "classifier.toml"` means
    /// `/etc/vigil/classifier.toml` whatever folder the service or a command runs in.
    fn resolve_files(&mut self, dir: &Path) {
        for file in [
            &mut self.classifier.model,
            &mut self.mask.file,
            &mut self.api.token_file,
        ] {
            if !file.is_empty() && Path::new(file.as_str()).is_relative() {
                *file = dir.join(file.as_str()).display().to_string();
            }
        }
    }

    /// Parses and checks config text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let fail = |problems| ConfigError {
            origin: origin.to_string(),
            problems,
        };
        let value: toml::Table = toml::from_str(text).map_err(|e| {
            fail(vec![format!(
                "not valid TOML: {}",
                e.to_string().trim_end()
            )])
        })?;
        let bad = key_errors::<Config>(&value);
        // Check the values of the keys that parsed too, so one pass names every problem.
        let mut good = value;
        for (path, _) in &bad {
            remove_path(&mut good, path);
        }
        let mut problems: Vec<String> = bad
            .into_iter()
            .map(|(path, why)| format!("{}: {why}", path.join(".")))
            .collect();
        // The keys `[core]` leaves out take its mode's defaults, not vigil mode's.
        if let Some(core) = good.get_mut("core") {
            *core = CoreConfig::with_mode_defaults(core);
        }
        match toml::Value::Table(good).try_into::<Config>() {
            Ok(config) if problems.is_empty() => {
                problems = config.validate();
                if problems.is_empty() {
                    return Ok(config);
                }
            }
            Ok(config) => problems.extend(config.validate()),
            Err(e) => problems.push(e.message().trim_end().to_string()),
        }
        Err(fail(problems))
    }

    /// Every value that is well-typed but wrong, as `key.path: what is wrong`.
    pub fn validate(&self) -> Vec<String> {
        let mut p = Vec::new();
        let s = &self.source;
        if let Err(e) = crate::daemon::SourceSpec::parse(&s.input, s) {
            p.push(format!("source.input: {e}"));
        }
        for (key, v) in [("source.width", s.width), ("source.height", s.height)] {
            if v == 0 || v > 8192 {
                p.push(format!("{key}: {v} is not a frame size (1-8192)"));
            }
        }
        if s.fps > 1000 {
            p.push(format!("source.fps: {} is above 1000", s.fps));
        }
        if (s.process_width == 0) != (s.process_height == 0) {
            p.push(
                "source.process_width, source.process_height: set both or neither (0 = capture size)"
                    .into(),
            );
        }
        if s.process_width > s.width || s.process_height > s.height {
            p.push("source.process_width, source.process_height: processing size is larger than the capture size".into());
        }
        if !(100..=60_000).contains(&s.timeout_ms) {
            p.push(format!(
                "source.timeout_ms: {} is outside 100-60000",
                s.timeout_ms
            ));
        }
        if !(2..=32).contains(&s.buffers) {
            p.push(format!("source.buffers: {} is outside 2-32", s.buffers));
        }
        let c = &self.capture;
        if !(1..=64).contains(&c.queue) {
            p.push(format!("capture.queue: {} is outside 1-64", c.queue));
        }
        if c.reconnect_min_ms == 0 || c.reconnect_min_ms > c.reconnect_max_ms {
            p.push(format!(
                "capture.reconnect_min_ms: {} must be at least 1 and at most capture.reconnect_max_ms",
                c.reconnect_min_ms
            ));
        }
        if c.reconnect_max_ms > MAX_RECONNECT_MS {
            p.push(format!(
                "capture.reconnect_max_ms: {} is above {MAX_RECONNECT_MS} (a lost camera is retried at least every 2 s)",
                c.reconnect_max_ms
            ));
        }
        let a = &self.api;
        if let Err(e) = a.listen.parse::<SocketAddr>() {
            p.push(format!(
                "api.listen: {:?} is not an address:port ({e})",
                a.listen
            ));
        }
        if !a.token.is_empty() && !a.token_file.is_empty() {
            p.push("api.token, api.token_file: set one or neither".into());
        }
        if a.token
            .chars()
            .any(|ch| ch.is_whitespace() || ch.is_control())
        {
            p.push("api.token: must not contain whitespace".into());
        }
        if !(1..=1_000_000).contains(&a.event_ring) {
            p.push(format!(
                "api.event_ring: {} is outside 1-1000000",
                a.event_ring
            ));
        }
        if !(1..=65_536).contains(&a.ws_queue) {
            p.push(format!("api.ws_queue: {} is outside 1-65536", a.ws_queue));
        }
        if !(1..=3600).contains(&a.ws_ping_s) {
            p.push(format!("api.ws_ping_s: {} is outside 1-3600", a.ws_ping_s));
        }
        for (key, v) in [
            ("api.targets_ws_hz", a.targets_ws_hz),
            ("api.mjpeg_fps", a.mjpeg_fps),
        ] {
            if !(v > 0.0 && v <= 100.0) {
                p.push(format!("{key}: {v} is outside (0, 100]"));
            }
        }
        if !(1..=100).contains(&a.jpeg_quality) {
            p.push(format!(
                "api.jpeg_quality: {} is outside 1-100",
                a.jpeg_quality
            ));
        }
        p.extend(
            self.core
                .validate()
                .into_iter()
                .map(|e| format!("core.{e}")),
        );
        p
    }

    /// The bearer token, from `api.token` or `api.token_file` (`None`: no token required).
    pub fn api_token(&self) -> Result<Option<String>, ConfigError> {
        if !self.api.token.is_empty() {
            return Ok(Some(self.api.token.clone()));
        }
        if self.api.token_file.is_empty() {
            return Ok(None);
        }
        let path = &self.api.token_file;
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            origin: path.clone(),
            problems: vec![format!("api.token_file: cannot read {path}: {e}")],
        })?;
        let token = text.lines().next().unwrap_or("").trim().to_string();
        if token.is_empty() {
            return Err(ConfigError {
                origin: path.clone(),
                problems: vec![format!("api.token_file: {path} holds no token")],
            });
        }
        Ok(Some(token))
    }

    /// The classifier model: the file `classifier.model` names, or the built-in one of
    /// the core's mode ([`ClassifierModel::builtin_for`]).
    pub fn classifier_model(&self) -> Result<ClassifierModel, ConfigError> {
        if self.classifier.model.is_empty() {
            return Ok(ClassifierModel::builtin_for(self.core.mode));
        }
        let path = PathBuf::from(&self.classifier.model);
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| ConfigError {
            origin: origin.clone(),
            problems: vec![format!("classifier.model: cannot read {origin}: {e}")],
        })?;
        ClassifierModel::from_toml_str(&text).map_err(|e| ConfigError {
            problems: vec![format!(
                "classifier.model: {origin}: {}",
                e.to_string().trim_end()
            )],
            origin,
        })
    }

    /// The class models and the ignore mask the config names, or `None` with every
    /// problem with either pushed to `problems`.
    pub fn model_and_mask(
        &self,
        problems: &mut Vec<String>,
    ) -> Option<(ClassifierModel, Option<IgnoreMask>)> {
        let model = self
            .classifier_model()
            .map_err(|e| problems.extend(e.problems))
            .ok();
        let mask = self
            .ignore_mask()
            .map_err(|e| problems.extend(e.problems))
            .ok();
        model.zip(mask)
    }

    /// The ignore mask `mask.file` names, if any.
    pub fn ignore_mask(&self) -> Result<Option<IgnoreMask>, ConfigError> {
        if self.mask.file.is_empty() {
            return Ok(None);
        }
        let path = &self.mask.file;
        let fail = |why: String| ConfigError {
            origin: path.clone(),
            problems: vec![format!("mask.file: {why}")],
        };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read {path}: {e}")))?;
        parse_pgm_mask(&bytes)
            .map(Some)
            .map_err(|e| fail(format!("{path}: byte {}: {}", e.offset, e.message)))
    }

    /// Key paths whose values differ between `self` and `other` (leaves, dotted).
    pub fn changed_keys(&self, other: &Config) -> Vec<String> {
        let (Ok(a), Ok(b)) = (toml::Value::try_from(self), toml::Value::try_from(other)) else {
            return vec!["<config>".into()];
        };
        let mut out = Vec::new();
        diff_values(&a, &b, &mut Vec::new(), &mut out);
        out
    }
}

/// Every key `table` sets that `T` does not accept, each as `key.path: reason`.
///
/// Each key is tried on its own: the defaults of `T` (serialised to TOML) with just that key
/// set to the file's value. Tables the defaults also have are walked into, so a bad key deep
/// in one section does not hide a bad key in another. `T` must take defaults for every key
/// (`#[serde(default)]`) and refuse unknown ones (`deny_unknown_fields`).
pub fn key_errors<T: Serialize + DeserializeOwned + Default>(
    table: &toml::Table,
) -> Vec<(Vec<String>, String)> {
    let Ok(toml::Value::Table(defaults)) = toml::Value::try_from(T::default()) else {
        return vec![(
            vec!["<config>".into()],
            "the defaults cannot be written as TOML".into(),
        )];
    };
    let mut errors = Vec::new();
    walk_keys::<T>(&defaults, table, &mut Vec::new(), &mut errors);
    errors
}

fn walk_keys<T: DeserializeOwned>(
    defaults: &toml::Table,
    table: &toml::Table,
    path: &mut Vec<String>,
    errors: &mut Vec<(Vec<String>, String)>,
) {
    for (key, value) in table {
        path.push(key.clone());
        let default_is_table = matches!(lookup(defaults, path), Some(toml::Value::Table(_)));
        match value {
            toml::Value::Table(sub) if default_is_table => {
                walk_keys::<T>(defaults, sub, path, errors)
            }
            _ => {
                let mut trial = defaults.clone();
                set_path(&mut trial, path, value.clone());
                if let Err(e) = toml::Value::Table(trial).try_into::<T>() {
                    errors.push((path.clone(), e.message().trim_end().to_string()));
                }
            }
        }
        path.pop();
    }
}

fn lookup<'a>(table: &'a toml::Table, path: &[String]) -> Option<&'a toml::Value> {
    let (first, rest) = path.split_first()?;
    let value = table.get(first)?;
    match (rest.is_empty(), value) {
        (true, v) => Some(v),
        (false, toml::Value::Table(t)) => lookup(t, rest),
        (false, _) => None,
    }
}

fn remove_path(table: &mut toml::Table, path: &[String]) {
    match path {
        [] => {}
        [last] => {
            table.remove(last);
        }
        [first, rest @ ..] => {
            if let Some(toml::Value::Table(t)) = table.get_mut(first) {
                remove_path(t, rest);
            }
        }
    }
}

fn set_path(table: &mut toml::Table, path: &[String], value: toml::Value) {
    let Some((first, rest)) = path.split_first() else {
        return;
    };
    if rest.is_empty() {
        table.insert(first.clone(), value);
        return;
    }
    let entry = table
        .entry(first.clone())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if !entry.is_table() {
        *entry = toml::Value::Table(toml::Table::new());
    }
    if let toml::Value::Table(t) = entry {
        set_path(t, rest, value);
    }
}

fn diff_values(a: &toml::Value, b: &toml::Value, path: &mut Vec<String>, out: &mut Vec<String>) {
    match (a, b) {
        (toml::Value::Table(ta), toml::Value::Table(tb)) => {
            let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                path.push(k.clone());
                match (ta.get(k), tb.get(k)) {
                    (Some(va), Some(vb)) => diff_values(va, vb, path, out),
                    _ => out.push(path.join(".")),
                }
                path.pop();
            }
        }
        _ if a != b => out.push(path.join(".")),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_defaults() {
        assert_eq!(Config::from_toml_str("", "t").unwrap(), Config::default());
    }

    #[test]
    fn every_bad_key_is_named() {
        let text = r#"
            colour = 1
            [source]
            width = "wide"
            widht = 3
            format = "RGB3"
            [api]
            listen = "nowhere"
            port = 80
        "#;
        let err = Config::from_toml_str(text, "t.toml").unwrap_err();
        let joined = err.problems.join("\n");
        for key in [
            "colour",
            "source.width",
            "source.widht",
            "source.format",
            "api.port",
            "api.listen",
        ] {
            assert!(
                err.problems
                    .iter()
                    .any(|p| p.starts_with(&format!("{key}:"))),
                "{key} missing from\n{joined}"
            );
        }
        assert_eq!(err.problems.len(), 6, "{joined}");
    }

    #[test]
    fn bad_values_are_all_named() {
        let text =
            "[api]\nlisten = \"nowhere\"\njpeg_quality = 0\n[capture]\nreconnect_max_ms = 5000\n";
        let err = Config::from_toml_str(text, "t.toml").unwrap_err();
        let joined = err.problems.join("\n");
        for key in ["api.listen", "api.jpeg_quality", "capture.reconnect_max_ms"] {
            assert!(joined.contains(&format!("{key}:")), "{key} in {joined}");
        }
    }

    #[test]
    fn syntax_errors_say_where() {
        let err = Config::from_toml_str("[source\n", "t.toml").unwrap_err();
        assert!(err.to_string().contains("t.toml"), "{err}");
        assert!(err.problems[0].contains("line 1"), "{err}");
    }

    #[test]
    fn model_and_mask_files_are_relative_to_the_config_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/config/classifier.toml"),
            dir.path().join("m.toml"),
        )
        .unwrap();
        let path = dir.path().join("vigil.toml");
        std::fs::write(
            &path,
            "[classifier]\nmodel = \"m.toml\"\n[mask]\nfile = \"/abs/mask.pgm\"\n",
        )
        .unwrap();
        let c = Config::load(&path).unwrap();
        assert_eq!(
            c.classifier.model,
            dir.path().join("m.toml").display().to_string()
        );
        assert_eq!(c.mask.file, "/abs/mask.pgm");
        // The file's model is checked and usable, the same as the built-in one it copies.
        assert_eq!(c.classifier_model().unwrap(), ClassifierModel::builtin());
    }

    #[test]
    fn paper_mode_defaults_to_the_paper_model() {
        let c = Config::from_toml_str("[core]\nmode = \"paper\"\n", "t").unwrap();
        assert_eq!(
            c.classifier_model().unwrap(),
            ClassifierModel::builtin_paper()
        );
        // And the keys it leaves out take paper mode's defaults, not vigil mode's.
        assert_eq!(c.core, CoreConfig::paper());
        let text = "[core]\nmode = \"paper\"\n[core.classify]\nt_class = 9\n";
        let c = Config::from_toml_str(text, "t").unwrap();
        assert_eq!(c.core.classify.t_class, 9);
        assert_eq!(c.core.tracking, CoreConfig::paper().tracking);
        assert_eq!(c.core.difference, CoreConfig::paper().difference);
        // A bad value in a paper-mode table is still reported.
        let text = "[core]\nmode = \"paper\"\n[core.tracking]\nncc_min = 7.0\n";
        let e = Config::from_toml_str(text, "t").unwrap_err();
        assert!(e.to_string().contains("core.tracking.ncc_min"), "{e}");
        let c = Config::default();
        assert_eq!(c.classifier_model().unwrap(), ClassifierModel::builtin());
    }

    #[test]
    fn changed_keys_lists_leaves() {
        let a = Config::default();
        let mut b = a.clone();
        b.api.listen = "127.0.0.1:9".into();
        b.source.width = 320;
        assert_eq!(a.changed_keys(&b), vec!["api.listen", "source.width"]);
    }
}
