//! vigil on real V4L2 drivers: vivid (the kernel's virtual camera) and v4l2loopback fed
//! from a file. These need the devices, so they are ignored in `cargo test` and run by
//! `make test-v4l2` (tests/v4l2-vm/run.sh), which boots a VM with both drivers loaded and
//! runs this binary there with `--ignored`.
//!
//! The guest's devices: vivid's /dev/video0 (capture), video1 (output), vbi0, radio0 and
//! more; v4l2loopback's /dev/video9, fed by `tests/v4l2-vm/feeder.c`.

use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const VIVID: &str = "/dev/video0";
const LOOPBACK: &str = "/dev/video9";
const IGNORE: &str = "needs vivid and v4l2loopback: run `make test-v4l2`";

/// The binary under test: the harness passes the release build in `VIGIL_BIN` (what a
/// camera box runs); cargo's own build otherwise.
fn vigil() -> Command {
    Command::new(
        std::env::var_os("VIGIL_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_vigil").into()),
    )
}

fn env_path(name: &str) -> PathBuf {
    PathBuf::from(std::env::var_os(name).unwrap_or_else(|| panic!("{name} is unset: {IGNORE}")))
}

fn out_dir() -> PathBuf {
    env_path("VIGIL_VM_OUT")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

// --- vigil probe -------------------------------------------------------------------------

fn probe(args: &[&str]) -> Output {
    vigil()
        .arg("probe")
        .args(args)
        .output()
        .expect("vigil probe runs")
}

fn probe_json(args: &[&str]) -> Value {
    let out = probe(args);
    assert!(
        out.status.success(),
        "vigil probe {args:?} failed: {}\n{}",
        text(&out.stderr),
        text(&out.stdout)
    );
    serde_json::from_slice(&out.stdout).expect("probe prints JSON")
}

/// Probes `device` for `frames` frames of `format` at 640x480 and checks what it reports.
fn check_probe(device: &str, format: &str, fps: u32, frames: u64) -> f64 {
    let fps_arg = fps.to_string();
    let frames_arg = frames.to_string();
    let r = probe_json(&[
        device,
        "--format",
        format,
        "--fps",
        &fps_arg,
        "--frames",
        &frames_arg,
    ]);
    let g = &r["granted"];
    assert_eq!(g["format"], format, "{device}: granted format: {r:#}");
    assert_eq!(
        (g["width"].as_u64(), g["height"].as_u64()),
        (Some(640), Some(480))
    );
    assert_eq!(g["kind"], "v4l2");
    let c = &r["capture"];
    assert_eq!(c["frames"], frames, "{device} {format}: {r:#}");
    // v4l2loopback may hand out one buffer nobody wrote when the stream starts (bytesused =
    // the whole buffer, no JPEG in it): the first frame only, which vigil rightly skips.
    let unwritten_first = device == LOOPBACK
        && c["corrupt"] == 1
        && c["errors"][0]
            .as_str()
            .is_some_and(|e| e.starts_with("frame 0:") && e.contains("no end-of-image"));
    assert!(
        c["corrupt"] == 0 || unwritten_first,
        "{device} {format}: {r:#}"
    );
    let measured = c["measured_fps"].as_f64().expect("a measured rate");
    println!(
        "probe {device} {format}: granted {}x{} at {} fps, measured {measured:.2} fps, {} gaps, \
         bytesperline {}",
        g["width"], g["height"], g["fps"], c["sequence_gaps"], r["bytesperline"]
    );
    measured
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn probe_negotiates_every_vivid_format() {
    let r = probe_json(&[VIVID, "--frames", "0"]);
    assert_eq!(r["device"]["driver"], "vivid");
    let supported: Vec<&str> = r["device"]["supported"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for f in ["GREY", "YUYV", "NV12", "YU12"] {
        assert!(supported.contains(&f), "vivid offers {f}: {supported:?}");
    }
    // auto prefers GREY, which vivid offers.
    assert_eq!(r["granted"]["format"], "GREY");
    for f in ["GREY", "YUYV", "NV12", "YU12"] {
        let fps = check_probe(VIVID, f, 25, 25);
        // vivid paces by its own clock; under emulation it may fall behind, never ahead.
        assert!(fps > 5.0 && fps < 27.5, "{f}: measured {fps} fps");
    }
}

/// The feeder as a child: it fills the loopback until dropped.
struct Feeder {
    child: Child,
    out: BufReader<std::process::ChildStdout>,
}

impl Feeder {
    /// Loops `file` (from the harness's feeds) at 640x480 and `fps`.
    fn start(format: &str, file: &str, fps: u32) -> Feeder {
        Feeder::spawn(
            format,
            &env_path("VIGIL_VM_FEEDS").join(file),
            (640, 480),
            fps,
            &[],
        )
    }

    fn spawn(
        format: &str,
        path: &std::path::Path,
        (width, height): (u32, u32),
        fps: u32,
        extra: &[&str],
    ) -> Feeder {
        let mut child = Command::new(env_path("VIGIL_VM_FEEDER"))
            .args([LOOPBACK, format, &width.to_string(), &height.to_string()])
            .arg(fps.to_string())
            .arg(path)
            .args(extra)
            .stdout(Stdio::piped())
            .spawn()
            .expect("feeder starts");
        let mut feeder = Feeder {
            out: BufReader::new(child.stdout.take().unwrap()),
            child,
        };
        let line = feeder.line();
        assert!(line.starts_with("feeding"), "feeder: {line:?}");
        feeder
    }

    /// The feeder's next line of output.
    fn line(&mut self) -> String {
        let mut line = String::new();
        self.out.read_line(&mut line).expect("feeder reports");
        line
    }
}

impl Drop for Feeder {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn probe_reads_mjpg_and_yuyv_from_the_loopback() {
    for (format, file) in [("MJPG", "bars-640x480.mjpg"), ("YUYV", "bars-640x480.yuyv")] {
        let _feeder = Feeder::start(format, file, 30);
        let r = probe_json(&[LOOPBACK, "--frames", "0"]);
        assert_eq!(r["device"]["driver"], "v4l2 loopback");
        assert_eq!(r["device"]["supported"], serde_json::json!([format]));
        let fps = check_probe(LOOPBACK, format, 30, 30);
        assert!(fps > 5.0 && fps < 33.0, "{format}: measured {fps} fps");
    }
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn wrong_devices_give_clear_errors() {
    let cases: [(&str, &[&str]); 4] = [
        ("/dev/vbi0", &["not a video capture device", "VBI capture"]),
        ("/dev/radio0", &["not a video capture device", "radio"]),
        (
            "/dev/video1",
            &["not a video capture device", "video output"],
        ),
        ("/dev/video77", &["no such device", "/dev/video77"]),
    ];
    for (device, needles) in cases {
        let out = probe(&[device]);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{device} must fail");
        for n in needles {
            assert!(err.contains(n), "{device}: {n:?} not in: {err}");
        }
        println!("{device}: {}", err.trim());
    }
    // Unreadable: an unprivileged user on the root-only node (no udev in the guest, so
    // devtmpfs leaves it 0600 root).
    let out = vigil()
        .args(["probe", VIVID])
        .uid(65534)
        .gid(65534)
        .output()
        .expect("vigil runs as nobody");
    let err = text(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("permission denied"), "{err}");
    assert!(
        err.contains("video"),
        "the error names the group to join: {err}"
    );
    println!("{VIVID} as nobody: {}", err.trim());
}

// --- vigil run -----------------------------------------------------------------------------

/// The daemon as a child on 127.0.0.1:`port`, killed when dropped.
struct Daemon {
    child: Option<Child>,
    port: u16,
    log: PathBuf,
}

impl Daemon {
    /// `source_toml` is the `[source]` table's body; `extra_toml` any further tables.
    fn start(name: &str, port: u16, source_toml: &str, extra_toml: &str) -> Daemon {
        Daemon::start_with(name, port, source_toml, extra_toml, &[])
    }

    /// As `start`, with more `vigil run` arguments.
    fn start_with(
        name: &str,
        port: u16,
        source_toml: &str,
        extra_toml: &str,
        args: &[&str],
    ) -> Daemon {
        let dir = out_dir();
        let config = dir.join(format!("{name}.toml"));
        std::fs::write(&config, format!("[source]\n{source_toml}\n{extra_toml}\n")).unwrap();
        let log = dir.join(format!("{name}.log"));
        let child = vigil()
            .args(["run", "--config"])
            .arg(&config)
            .args(["--listen", &format!("127.0.0.1:{port}")])
            // Corrupt frames are logged at debug: the checks want their reasons.
            .args(["--log-level", "info,vigil::daemon::capture=debug"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("vigil run starts");
        Daemon {
            child: Some(child),
            port,
            log,
        }
    }

    fn get(&self, path: &str) -> Option<Value> {
        ureq::get(&format!("http://127.0.0.1:{}{path}", self.port))
            .timeout(Duration::from_secs(5))
            .call()
            .ok()?
            .into_json()
            .ok()
    }

    fn status(&self) -> Value {
        self.get("/api/v1/status")
            .unwrap_or_else(|| panic!("no status; log:\n{}", self.log_text()))
    }

    /// Polls the status until `ok` holds, for at most `within`.
    fn wait_status(&self, what: &str, within: Duration, ok: impl Fn(&Value) -> bool) -> Value {
        let start = Instant::now();
        loop {
            if let Some(s) = self.get("/api/v1/status") {
                if ok(&s) {
                    return s;
                }
                if start.elapsed() > within {
                    panic!(
                        "{what}: not within {within:?}: {s:#}\nlog:\n{}",
                        self.log_text()
                    );
                }
            } else if start.elapsed() > within {
                panic!(
                    "{what}: no API within {within:?}; log:\n{}",
                    self.log_text()
                );
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn events(&self) -> Vec<Value> {
        self.get("/api/v1/events?since=0&limit=1000")
            .and_then(|v| v["events"].as_array().cloned())
            .unwrap_or_default()
    }

    fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// SIGTERM, and the exit status.
    fn stop(mut self) -> std::process::ExitStatus {
        let mut child = self.child.take().unwrap();
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                return status;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!(
                    "vigil did not exit after SIGTERM; log:\n{}",
                    self.log_text()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn streaming(s: &Value) -> bool {
    s["source"]["state"] == "streaming" && s["frames"]["processed"].as_u64().unwrap_or(0) > 0
}

/// Under emulation the first frames come slowly: boot-time caches, page faults.
const START: Duration = Duration::from_secs(60);

/// Runs the daemon on `device` in `format` and checks status and throughput.
fn check_daemon_format(port: u16, device: &str, format: &str, fps: u32) {
    let d = Daemon::start(
        &format!("run-{format}-{port}"),
        port,
        &format!(
            "input = \"{device}\"\nformat = \"{format}\"\nwidth = 640\nheight = 480\nfps = {fps}"
        ),
        // A deeper queue than the default 2 absorbs the emulated guest's scheduling
        // hiccups (a stalled vCPU for a few hundred ms), which no camera box has.
        "[capture]\nqueue = 8",
    );
    let s = d.wait_status(&format!("{device} {format} streaming"), START, streaming);
    let src = &s["source"];
    assert_eq!(src["format"], format, "{s:#}");
    assert_eq!(
        (src["width"].as_u64(), src["height"].as_u64()),
        (Some(640), Some(480))
    );
    assert_eq!(src["fps"].as_f64(), Some(f64::from(fps)), "{s:#}");
    assert!(
        src["driver"].as_str().unwrap_or("").contains("driver"),
        "{s:#}"
    );
    // Measure over a window after start-up.
    let before = d.status();
    std::thread::sleep(Duration::from_secs(4));
    let after = d.status();
    let delta =
        |k: &str| after["frames"][k].as_u64().unwrap() - before["frames"][k].as_u64().unwrap();
    let (captured, processed, dropped) = (delta("captured"), delta("processed"), delta("dropped"));
    let secs = after["uptime_s"].as_f64().unwrap() - before["uptime_s"].as_f64().unwrap();
    println!(
        "run {device} {format}: {:.2} fps captured, {:.2} fps processed over {secs:.1} s \
         (status fps {} / {}), dropped {dropped} (since start {}), corrupt since start {}, driver gaps {}",
        captured as f64 / secs,
        processed as f64 / secs,
        after["fps_captured"],
        after["fps_processed"],
        after["frames"]["dropped"],
        after["frames"]["corrupt"],
        after["frames"]["driver_gaps"],
    );
    assert!(captured > 0, "{after:#}");
    let log = d.log_text();
    let warnings: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("WARN") || l.contains("corrupt"))
        .take(5)
        .collect();
    // Within the window: v4l2loopback may hand out one buffer nobody wrote when the stream
    // starts (bytesused = the whole buffer, no JPEG in it), which vigil rightly skips.
    assert_eq!(delta("corrupt"), 0, "{after:#}\n{}", warnings.join("\n"));
    assert_eq!(
        after["frames"]["dropped"], 0,
        "every frame is processed: {after:#}"
    );
    // Frames in flight at the two samples: at most the queue's few.
    assert!(
        captured.abs_diff(processed) <= 3,
        "captured {captured}, processed {processed}"
    );
    assert!(d.stop().success(), "vigil exits cleanly on SIGTERM");
}

/// The daemon's rate in the checks: every frame must be processed, and under emulation
/// (10-30x slower than the host) the vision core kept up with 10 fps at 640x480 on an idle
/// 2-core host, not 25; 5 fps leaves room for a busy host. `vigil probe` measures the
/// capture path alone at the drivers' full rates.
const RUN_FPS: u32 = 5;

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn daemon_streams_every_vivid_format() {
    for (i, f) in ["GREY", "YUYV", "NV12", "YU12"].into_iter().enumerate() {
        check_daemon_format(18100 + i as u16, VIVID, f, RUN_FPS);
    }
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn daemon_streams_mjpg_from_the_loopback() {
    let _feeder = Feeder::start("MJPG", "bars-640x480.mjpg", RUN_FPS);
    check_daemon_format(18110, LOOPBACK, "MJPG", RUN_FPS);
}

/// `vigil eval --json` of a prediction file against the known clip's ground truth.
fn eval_known(pred: &std::path::Path) -> Value {
    let out = vigil()
        .args(["eval", "--json", "--gt"])
        .arg(env_path("VIGIL_VM_KNOWN").join("gt.txt"))
        .arg("--pred")
        .arg(pred)
        .output()
        .expect("vigil eval runs");
    assert!(out.status.success(), "vigil eval: {}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("eval prints JSON")
}

/// The rates the known clip is played at, raw and as MJPG: far below the clip's own 15 fps,
/// because the guest's emulated CPU (10-30x slower than the host) decodes and tracks slower
/// than a camera box; the core sees the same frames at any rate.
const KNOWN_FPS_RAW: u32 = 5;
const KNOWN_FPS_MJPG: u32 = 3;

/// The known clip (a synthetic scene with ground truth, 320x240, made at 15 fps) played into the
/// loopback in `format`: the daemon's `--mot` log, renumbered from capture sequence to clip
/// frame, must score within 0.1 MOTA of `vigil replay` on the clip itself.
fn check_known_clip(port: u16, format: &str, file: &str, fps: u32) {
    let known = env_path("VIGIL_VM_KNOWN");
    // Looped (LOOPS 0) with the first frame held: the daemon is stopped before the feeder,
    // as a camera outlives the daemon, and the frames after the first play are ignored.
    let mut feeder = Feeder::spawn(format, &known.join(file), (320, 240), fps, &["0", "1"]);
    let log = out_dir().join(format!("known-{format}.mot"));
    let d = Daemon::start_with(
        &format!("known-{format}"),
        port,
        &format!(
            "input = \"{LOOPBACK}\"\nformat = \"{format}\"\nwidth = 320\nheight = 240\nfps = {fps}"
        ),
        // The deep queue absorbs the emulated guest's scheduling hiccups (see above).
        "[capture]\nqueue = 64",
        &["--mot", log.to_str().unwrap()],
    );
    let s = d.wait_status(&format!("{format} streaming"), START, streaming);
    // Daemon frame_seq F + k is the driver's buffer sequence S + k within the session.
    let start = s["source"]["session_start"].clone();
    let (f0, s0) = (
        start["frame_seq"]
            .as_u64()
            .expect("session_start.frame_seq"),
        start["source_seq"]
            .as_u64()
            .expect("session_start.source_seq"),
    );
    // The daemon is reading the held first frame: play the clip.
    let _ = Command::new("kill")
        .args(["-USR1", &feeder.child.id().to_string()])
        .status();
    let line = feeder.line();
    let first_seq: u64 = line
        .trim()
        .strip_prefix("clip from sequence ")
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("feeder: {line:?}"));
    let clip_frames = 450;
    // The daemon's frame_seq of the clip's last frame, and a little more for the queue.
    let last = f0 + (first_seq - s0) + clip_frames - 1;
    let play = Duration::from_secs(clip_frames / u64::from(fps) + 60);
    let s = d.wait_status("the whole clip", play, |s| {
        s["frame_seq"].as_u64() > Some(last + 15)
    });
    assert_eq!(
        s["source"]["session_start"], start,
        "one session for the whole clip: {s:#}"
    );
    assert_eq!(d.stop().code(), Some(0));
    drop(feeder);
    let frames = &s["frames"];
    // A MOT row's frame is frame_seq + 1, which was driver sequence frame_seq - f0 + s0; clip
    // frame i (1-based) was driver sequence first_seq + i - 1.
    let mut renumbered = String::new();
    let mut rows = 0;
    for row in std::fs::read_to_string(&log)
        .expect("the --mot log")
        .lines()
    {
        let (frame, rest) = row.split_once(',').expect("a MOT row");
        let frame_seq = frame.parse::<u64>().expect("a frame number") - 1;
        let Some(clip_frame) = (frame_seq + s0 + 1).checked_sub(f0 + first_seq) else {
            continue; // the held first frame, before the clip played
        };
        if (1..=clip_frames).contains(&clip_frame) {
            renumbered.push_str(&format!("{clip_frame},{rest}\n"));
            rows += 1;
        }
    }
    let renumbered_path = out_dir().join(format!("known-{format}.clip.mot"));
    std::fs::write(&renumbered_path, renumbered).unwrap();
    let run = eval_known(&renumbered_path);
    let replay = eval_known(&known.join("replay.txt"));
    let (run_mota, replay_mota) = (
        run["mota"].as_f64().unwrap(),
        replay["mota"].as_f64().unwrap(),
    );
    println!(
        "known clip {format}: MOTA {run_mota:.3} through the loopback vs {replay_mota:.3} replayed \
         (IDF1 {:.3} vs {:.3}); {rows} rows; captured {}, processed {}, dropped {}, corrupt {}, \
         driver gaps {}; clip from sequence {first_seq}",
        run["idf1"].as_f64().unwrap_or(f64::NAN),
        replay["idf1"].as_f64().unwrap_or(f64::NAN),
        frames["captured"],
        frames["processed"],
        frames["dropped"],
        frames["corrupt"],
        frames["driver_gaps"],
    );
    assert!(rows > 0, "the daemon reported targets on the clip");
    assert!(
        (run_mota - replay_mota).abs() <= 0.1,
        "{format}: MOTA {run_mota:.3} through the loopback, {replay_mota:.3} replayed"
    );
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn known_clip_scores_as_replay_through_the_loopback() {
    check_known_clip(18150, "YUYV", "clip.yuyv", KNOWN_FPS_RAW);
    check_known_clip(18151, "MJPG", "clip.mjpg", KNOWN_FPS_MJPG);
}

fn v4l2_ctl(device: &str, control: &str) {
    let out = Command::new("v4l2-ctl")
        .args(["-d", device, "-c", &format!("{control}=1")])
        .output()
        .expect("v4l2-ctl runs");
    assert!(
        out.status.success(),
        "v4l2-ctl -c {control}: {}",
        text(&out.stderr)
    );
}

fn event_types(events: &[Value]) -> Vec<String> {
    events
        .iter()
        .map(|e| e["type"].as_str().unwrap_or("?").to_string())
        .collect()
}

/// vivid's `disconnect` acts like pulling a USB camera: every open handle fails with
/// ENODEV, and the node works again once the last handle is closed, so the device "comes
/// back" the moment vigil lets go of it. vivid's picture is the same before and after.
#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn daemon_reconnects_after_vivid_disconnect() {
    let d = Daemon::start(
        "disconnect",
        18120,
        "input = \"/dev/video0\"\nformat = \"YUYV\"\nwidth = 640\nheight = 480\nfps = 25",
        // vivid prints its OSD text (a clock and frame counters that change every frame)
        // over the top of the picture: an on-screen clock, which is what ignore zones are
        // for. The colour bars below it are static, so any target is a false one.
        "[core.regions]\nignore = [{ left = 0, top = 0, width = 640, height = 192 }]",
    );
    d.wait_status("streaming", START, streaming);
    let before = d.status();
    v4l2_ctl(VIVID, "disconnect");
    let t0 = Instant::now();
    // Either state may be seen first: the loss is noticed and repaired quickly.
    d.wait_status("loss noticed", Duration::from_secs(10), |s| {
        s["source_losses"].as_u64() > before["source_losses"].as_u64()
    });
    let s = d.wait_status("streaming again", Duration::from_secs(10), |s| {
        s["source"]["state"] == "streaming"
            && s["frames"]["processed"].as_u64() > before["frames"]["processed"].as_u64()
    });
    let back = t0.elapsed();
    // The status may say streaming a moment before the event is in the ring.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut events = d.events();
    while !event_types(&events).iter().any(|t| t == "source.restored") && Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(100));
        events = d.events();
    }
    let types = event_types(&events);
    let lost = types.iter().position(|t| t == "source.lost");
    let restored = types.iter().position(|t| t == "source.restored");
    assert!(
        lost.is_some() && restored > lost,
        "source.lost then source.restored: {types:?}"
    );
    let downtime = events[restored.unwrap()]["downtime_ms"].as_u64().unwrap();
    println!(
        "disconnect: source.lost -> source.restored downtime {downtime} ms; API saw streaming \
         again {:.2} s after the disconnect; error: {}",
        back.as_secs_f64(),
        events[lost.unwrap()]["error"]
    );
    assert!(
        downtime < 2000,
        "restored within 2 s of the device coming back: {downtime} ms"
    );
    // No false target from the reconnect: the pipeline resets its previous frame.
    std::thread::sleep(Duration::from_secs(2));
    let targets = d.get("/api/v1/targets").unwrap();
    assert_eq!(
        targets["targets"].as_array().map(Vec::len),
        Some(0),
        "vivid's static pattern has no targets: {targets:#}"
    );
    assert!(
        !types.iter().any(|t| t.starts_with("target.")),
        "no target events: {types:?}"
    );
    assert_eq!(s["source"]["state"], "streaming");
    assert!(d.stop().success());
}

/// Each of vivid's error injections while streaming: logged, counted, recovered.
#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn daemon_recovers_from_injected_driver_faults() {
    let d = Daemon::start(
        "faults",
        18130,
        "input = \"/dev/video0\"\nformat = \"GREY\"\nwidth = 640\nheight = 480\nfps = 25",
        "",
    );
    d.wait_status("streaming", START, streaming);
    for control in [
        "inject_v4l2_buf_flag_error",
        "inject_vidioc_qbuf_error",
        "inject_fatal_streaming_error",
        "inject_vidioc_streamon_error",
        "inject_vidioc_reqbufs_error",
    ] {
        let before = d.status();
        let (losses, corrupt) = (
            before["source_losses"].as_u64().unwrap(),
            before["frames"]["corrupt"].as_u64().unwrap(),
        );
        v4l2_ctl(VIVID, control);
        // streamon and reqbufs errors fire at the next (re)open: force one with a
        // disconnect so the injected error is met.
        if control.contains("streamon") || control.contains("reqbufs") {
            v4l2_ctl(VIVID, "disconnect");
        }
        let t0 = Instant::now();
        let s = d.wait_status(control, Duration::from_secs(20), |s| {
            let counted = s["source_losses"].as_u64().unwrap() > losses
                || s["frames"]["corrupt"].as_u64().unwrap() > corrupt;
            counted
                && s["source"]["state"] == "streaming"
                && s["frames"]["processed"].as_u64() > before["frames"]["processed"].as_u64()
        });
        println!(
            "{control}: recovered in {:.2} s; losses {} -> {}, corrupt {} -> {}; last error {}",
            t0.elapsed().as_secs_f64(),
            losses,
            s["source_losses"],
            corrupt,
            s["frames"]["corrupt"],
            s["source"]["last_error"]
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let log = d.log_text();
    assert!(!log.contains("panicked"), "no panic:\n{log}");
    assert!(d.stop().success());
}

#[test]
#[ignore = "needs vivid and v4l2loopback: run `make test-v4l2`"]
fn daemon_retries_a_missing_device_and_says_so() {
    let d = Daemon::start("missing", 18140, "input = \"/dev/video42\"", "");
    let s = d.wait_status("reconnecting", START, |s| {
        s["source"]["state"] == "reconnecting" && !s["source"]["last_error"].is_null()
    });
    let err = s["source"]["last_error"].as_str().unwrap().to_string();
    assert!(
        err.contains("/dev/video42") && err.contains("no such device"),
        "{err}"
    );
    // Still retrying a few seconds later, API up, nothing processed.
    std::thread::sleep(Duration::from_secs(5));
    let s = d.status();
    assert_eq!(s["source"]["state"], "reconnecting", "{s:#}");
    assert_eq!(s["frames"]["processed"], 0);
    println!("missing device: state reconnecting, last error {err:?}");
    assert!(d.stop().success());
}

// --- under systemd -------------------------------------------------------------------------

/// Runs `cmd` with sh; its stdout, or a panic with its stderr.
fn sh(cmd: &str) -> String {
    let out = Command::new("sh")
        .args(["-c", cmd])
        .output()
        .expect("sh runs");
    assert!(
        out.status.success(),
        "{cmd}: {}{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// `systemctl show vigil -p NAME --value`.
fn unit_property(name: &str) -> String {
    sh(&format!("systemctl show vigil -p {name} --value"))
        .trim()
        .to_string()
}

/// Polls a unit property until `ok` holds of it, for at most `within`.
fn wait_unit(name: &str, within: Duration, ok: impl Fn(&str) -> bool) -> String {
    let start = Instant::now();
    loop {
        let value = unit_property(name);
        if ok(&value) {
            return value;
        }
        assert!(
            start.elapsed() < within,
            "vigil.service {name}={value} after {within:?}; journal:\n{}",
            sh("journalctl -u vigil --no-pager -n 40 || true")
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

const SERVICE_PORT: u16 = 18160;

/// GET `/api/v1/status` of the service, if it answers.
fn service_status() -> Option<Value> {
    ureq::get(&format!("http://127.0.0.1:{SERVICE_PORT}/api/v1/status"))
        .timeout(Duration::from_secs(5))
        .call()
        .ok()?
        .into_json()
        .ok()
}

/// Polls the service's API until its source streams, for at most `START`.
fn wait_service_streaming(failure: &str) {
    let start = Instant::now();
    while service_status().is_none_or(|s| s["source"]["state"] != "streaming") {
        assert!(start.elapsed() < START, "{failure}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The unit file as shipped, installed the way README's "Running vigil as a service" says,
/// on vivid: `systemctl start` returns once vigil has sent READY=1, stop is clean, and a hung
/// pipeline (the whole process stopped with SIGSTOP, so no WATCHDOG=1 comes) is killed and
/// restarted by the watchdog. The watchdog period is shortened to 4 s by a drop-in so the
/// check takes seconds, not the shipped 10 s.
#[test]
#[ignore = "needs systemd as PID 1 in the VM: run `make test-v4l2`"]
fn service_runs_under_systemd() {
    let pid1 = std::fs::read_to_string("/proc/1/comm").unwrap_or_default();
    assert_eq!(pid1.trim(), "systemd", "PID 1 is not systemd");
    let root = env_path("VIGIL_VM_ROOT");
    let bin = std::env::var("VIGIL_BIN").expect("VIGIL_BIN");
    // Without udev rules in the guest's boot, give the nodes the group and mode udev gives.
    sh("chgrp video /dev/video* && chmod 0660 /dev/video*");
    sh(&format!("install -m 0755 {bin} /usr/local/bin/vigil"));
    sh("id vigil >/dev/null 2>&1 || \
        useradd --system --no-create-home --shell /usr/sbin/nologin --groups video vigil");
    sh("install -d -m 0750 -o root -g vigil /etc/vigil");
    let config = format!(
        "[source]\ninput = \"{VIVID}\"\nformat = \"YUYV\"\nwidth = 320\nheight = 240\nfps = 10\n\
         [api]\nlisten = \"127.0.0.1:{SERVICE_PORT}\"\n"
    );
    std::fs::write(out_dir().join("service.toml"), &config).unwrap();
    sh(&format!(
        "install -m 0640 -o root -g vigil {}/service.toml /etc/vigil/vigil.toml",
        out_dir().display()
    ));
    sh(&format!(
        "install -m 0644 {}/systemd/vigil.service /etc/systemd/system/vigil.service",
        root.display()
    ));
    sh("mkdir -p /etc/systemd/system/vigil.service.d && \
        printf '[Service]\\nWatchdogSec=4\\n' >/etc/systemd/system/vigil.service.d/vm.conf");
    sh("systemctl daemon-reload");

    // Type=notify: start returns when vigil says READY=1 (after the API listens).
    let t0 = Instant::now();
    sh("systemctl start vigil");
    let started = t0.elapsed();
    assert_eq!(unit_property("ActiveState"), "active");
    assert_eq!(unit_property("Type"), "notify");
    let status = service_status().expect("the API answers as soon as start returns");
    let pid = unit_property("MainPID");
    println!(
        "systemctl start: active after {:.1} s (READY=1); source {}",
        started.as_secs_f64(),
        status["source"]["state"]
    );
    wait_service_streaming("vivid never streamed under the service");
    // Fed by the pipeline: no watchdog kill over three periods.
    std::thread::sleep(Duration::from_secs(12));
    assert_eq!(unit_property("NRestarts"), "0");
    assert_eq!(unit_property("MainPID"), pid, "the same process all along");
    assert!(service_status().is_some());

    // A clean stop: SIGTERM, exit 0, well inside TimeoutStopSec.
    let t0 = Instant::now();
    sh("systemctl stop vigil");
    let stopped = t0.elapsed();
    assert_eq!(unit_property("ActiveState"), "inactive");
    assert_eq!(unit_property("Result"), "success");
    assert_eq!(unit_property("ExecMainStatus"), "0");
    assert!(service_status().is_none(), "the API is gone");
    println!(
        "systemctl stop: inactive after {:.2} s, exit status 0",
        stopped.as_secs_f64()
    );

    // Hung: no WATCHDOG=1 for WatchdogSec, so systemd kills it (SIGABRT) and restarts it.
    sh("systemctl start vigil");
    let pid = unit_property("MainPID");
    let t0 = Instant::now();
    sh(&format!("kill -STOP {pid}"));
    wait_unit("NRestarts", Duration::from_secs(30), |n| n == "1");
    let restarted = t0.elapsed();
    wait_unit("ActiveState", Duration::from_secs(30), |s| s == "active");
    let new_pid = unit_property("MainPID");
    assert_ne!(new_pid, pid, "a new process");
    let journal = sh("journalctl -u vigil --no-pager || true");
    assert!(
        journal.contains("Watchdog timeout"),
        "systemd says why it restarted it:\n{journal}"
    );
    wait_service_streaming("the restarted service never streamed");
    println!(
        "hung pipeline: watchdog restart {:.1} s after SIGSTOP (WatchdogSec=4, RestartSec=2), \
         streaming again as pid {new_pid}",
        restarted.as_secs_f64()
    );
    sh("systemctl stop vigil");
}
