//! The daemon end to end: the real binary on a free port, the synthetic camera, real HTTP
//! (ureq) and websocket (tokio-tungstenite) clients on 127.0.0.1.

use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

use vigil::mot::MotBox;
use vigil::synth::{RenderOptions, Renderer};

const W: usize = 320;
const H: usize = 240;
const FPS: u32 = 15;
const SEED: u64 = 1;

/// A running `vigil run`, killed if a test fails before stopping it.
struct Vigil {
    child: Child,
    base: String,
    _dir: tempfile::TempDir,
}

impl Vigil {
    /// Starts the daemon on `source` at 320x240, 15 fps, with `extra` config lines.
    fn start(source: &str, extra: &str) -> Vigil {
        Vigil::start_with(source, extra, &[])
    }

    /// As `start`, with more `vigil run` arguments.
    fn start_with(source: &str, extra: &str, args: &[&str]) -> Vigil {
        let dir = tempfile::tempdir().unwrap();
        let config = dir.path().join("vigil.toml");
        let (top, api) = extra.split_once("[api]").unwrap_or((extra, ""));
        std::fs::write(
            &config,
            format!(
                "[source]\nwidth = {W}\nheight = {H}\nfps = {FPS}\nseed = {SEED}\n{top}\n[api]\n{api}\n"
            ),
        )
        .unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_vigil"))
            .args([
                "run",
                "--config",
                config.to_str().unwrap(),
                "--source",
                source,
            ])
            .args(["--listen", "127.0.0.1:0"])
            .args(args)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(dir.path().join("vigil.log")).unwrap())
            .spawn()
            .expect("start vigil");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|s| s.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        Vigil {
            child,
            base: format!("http://{addr}"),
            _dir: dir,
        }
    }

    /// What the daemon has logged so far (warnings and errors).
    fn log_text(&self) -> String {
        std::fs::read_to_string(self._dir.path().join("vigil.log")).unwrap_or_default()
    }

    /// Waits until the log holds every one of `needles`.
    fn wait_log(&self, needles: &[&str], timeout: Duration) {
        let until = Instant::now() + timeout;
        loop {
            let log = self.log_text();
            if needles.iter().all(|n| log.contains(n)) {
                return;
            }
            assert!(
                Instant::now() < until,
                "no log line with {needles:?}; log:\n{log}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn config_path(&self) -> std::path::PathBuf {
        self._dir.path().join("vigil.toml")
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    }

    fn ws_url(&self, path: &str) -> String {
        format!("{}{path}", self.base.replace("http://", "ws://"))
    }

    fn get(&self, path: &str) -> (u16, Value) {
        get_with(&format!("{}{path}", self.base), None)
    }

    fn status(&self) -> Value {
        self.get("/api/v1/status").1
    }

    /// Polls `f` on the status until it holds, or fails after `timeout`.
    fn wait_status(&self, what: &str, timeout: Duration, f: impl Fn(&Value) -> bool) -> Value {
        let until = Instant::now() + timeout;
        loop {
            let s = self.status();
            if f(&s) {
                return s;
            }
            assert!(
                Instant::now() < until,
                "timed out waiting for {what}; status {s}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn events(&self, since: u64) -> Vec<Value> {
        let (code, body) = self.get(&format!("/api/v1/events?since={since}&limit=1000"));
        assert_eq!(code, 200, "{body}");
        body["events"].as_array().unwrap().clone()
    }

    fn rss_kb(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap()
    }

    /// SIGTERM; the exit status and how long it took.
    fn terminate(&mut self) -> (std::process::ExitStatus, Duration) {
        let t0 = Instant::now();
        self.signal("-TERM");
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return (status, t0.elapsed());
            }
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "vigil ignored SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Vigil {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn get_with(url: &str, token: Option<&str>) -> (u16, Value) {
    let mut req = ureq::get(url).timeout(Duration::from_secs(10));
    if let Some(t) = token {
        req = req.set("Authorization", &format!("Bearer {t}"));
    }
    let resp = match req.call() {
        Ok(r) => r,
        Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("GET {url}: {e}"),
    };
    let code = resp.status();
    let text = resp.into_string().unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

/// Ground truth of the scene's frame `index` (0-based, within one pass of the scene).
fn truth(scene: &str, index: u64) -> Vec<(MotBox, u32)> {
    let options = RenderOptions {
        width: W,
        height: H,
        fps: f64::from(FPS),
        ..RenderOptions::default()
    };
    let mut r = Renderer::new(scene, SEED, &options).unwrap();
    let (_, rows) = r.render(index as usize).unwrap();
    rows.into_iter().map(|row| (row.bbox, row.class)).collect()
}

fn target_box(t: &Value) -> MotBox {
    let b = &t["bbox"];
    MotBox {
        left: b["left"].as_f64().unwrap(),
        top: b["top"].as_f64().unwrap(),
        width: b["width"].as_f64().unwrap(),
        height: b["height"].as_f64().unwrap(),
    }
}

/// The ground-truth object a reported target overlaps most: its class, IoU and whether
/// it is wholly in view (a car half out of the frame is not yet car-shaped).
fn best_match(scene: &str, index: u64, t: &Value) -> Option<(u32, f64, bool)> {
    let b = target_box(t);
    truth(scene, index)
        .into_iter()
        .map(|(g, class)| {
            let inside = g.left > 2.0
                && g.top > 2.0
                && g.left + g.width < W as f64 - 2.0
                && g.top + g.height < H as f64 - 2.0;
            (class, g.iou(&b), inside)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

fn mot_class(name: &str) -> u32 {
    match name {
        "human" => 1,
        "vehicle" => 3,
        other => panic!("class {other:?}"),
    }
}

#[test]
fn targets_show_the_scene_objects_with_their_classes() {
    let scene = "car-crossing";
    let v = Vigil::start(&format!("synthetic:{scene}"), "");
    let until = Instant::now() + Duration::from_secs(40);
    let mut checked = 0;
    while checked < 5 {
        assert!(Instant::now() < until, "no targets; status {}", v.status());
        let (code, body) = v.get("/api/v1/targets");
        assert_eq!(code, 200);
        assert_eq!(body["v"], 1);
        let targets = body["targets"].as_array().unwrap();
        if let (Some(seq), false) = (body["frame_seq"].as_u64(), targets.is_empty()) {
            assert!(targets.len() <= 1, "one car in the scene: {body}");
            let t = &targets[0];
            let (class, iou, inside) = best_match(scene, seq, t).expect("the car is in view");
            assert!(iou > 0.3, "target box far from the car (IoU {iou:.2}): {t}");
            if inside {
                assert_eq!(mot_class(t["class"].as_str().unwrap()), class, "{t}");
                checked += 1;
            }
            let id = t["id"].as_u64().unwrap();
            let (code, one) = v.get(&format!("/api/v1/targets/{id}"));
            // The target may have gone between the two requests.
            assert!(code == 200 || code == 404, "{one}");
            if code == 200 {
                assert_eq!(one["target"]["id"], id);
            }
            humantime::parse_rfc3339(body["time"].as_str().unwrap()).expect("RFC 3339 time");
        }
        std::thread::sleep(Duration::from_millis(150));
    }
}

async fn ws_collect(url: &str, until_seq: u64, timeout: Duration) -> Vec<Value> {
    let (mut ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
    let mut out = Vec::new();
    let deadline = tokio::time::Instant::now() + timeout;
    while out
        .last()
        .is_none_or(|e: &Value| e["seq"].as_u64() < Some(until_seq))
    {
        let msg = tokio::time::timeout_at(deadline, ws.next())
            .await
            .unwrap_or_else(|_| panic!("only {} events by the deadline", out.len()))
            .expect("stream open")
            .unwrap();
        if let Message::Text(t) = msg {
            out.push(serde_json::from_str(&t).unwrap());
        }
    }
    let _ = ws.close(None).await;
    out
}

fn seqs(events: &[Value]) -> Vec<u64> {
    events.iter().map(|e| e["seq"].as_u64().unwrap()).collect()
}

/// Per target id, its event types in order: each starts with target.new and nothing
/// follows target.lost.
fn assert_lifecycles(events: &[Value]) {
    let mut per: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    for e in events {
        if let Some(id) = e["target"]["id"].as_u64() {
            per.entry(id)
                .or_default()
                .push(e["type"].as_str().unwrap().to_string());
        }
    }
    assert!(!per.is_empty(), "no target events");
    for (id, types) in per {
        assert_eq!(types[0], "target.new", "target {id}: {types:?}");
        if let Some(i) = types.iter().position(|t| t == "target.lost") {
            assert_eq!(i, types.len() - 1, "target {id}: {types:?}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_clients_get_every_event_in_order_and_resume_with_since() {
    let v = Vigil::start("synthetic:mixed-traffic", "");
    let url = v.ws_url("/api/v1/events/ws?since=0");
    let want = 12;
    let (a, b) = tokio::join!(
        ws_collect(&url, want, Duration::from_secs(60)),
        ws_collect(&url, want, Duration::from_secs(60)),
    );
    let expected: Vec<u64> = (1..=want).collect();
    assert_eq!(seqs(&a)[..want as usize], expected[..], "no gap, from 1");
    assert_eq!(
        a[..want as usize],
        b[..want as usize],
        "both clients see the same events"
    );
    assert_lifecycles(&a);
    for e in &a {
        assert_eq!(e["v"], 1);
        humantime::parse_rfc3339(e["time"].as_str().unwrap()).unwrap();
    }

    // A client that went away after `want` comes back with since=want: it gets exactly
    // what it missed, then the live events, each once.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let missed = v.events(want);
    assert!(
        !missed.is_empty(),
        "events happened while the client was away"
    );
    let last = missed.last().unwrap()["seq"].as_u64().unwrap() + 2;
    let resumed = ws_collect(
        &v.ws_url(&format!("/api/v1/events/ws?since={want}")),
        last,
        Duration::from_secs(60),
    )
    .await;
    let expected: Vec<u64> = (want + 1..=last).collect();
    assert_eq!(seqs(&resumed)[..expected.len()], expected[..]);
    assert_eq!(
        resumed[..missed.len()],
        missed[..],
        "replay is the ring's events"
    );
    let all = v.events(0);
    assert_eq!(seqs(&all), (1..=all.len() as u64).collect::<Vec<_>>());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_never_reads_costs_bounded_memory_and_slows_nothing() {
    let v = Vigil::start("synthetic:mixed-traffic", "[api]\nws_queue = 4\n");
    v.wait_status("streaming", Duration::from_secs(20), |s| {
        s["source"]["state"] == "streaming" && s["frames"]["processed"].as_u64() > Some(15)
    });
    // Connected and replaying from the start, but never read from.
    let (sleeper, _) = tokio_tungstenite::connect_async(v.ws_url("/api/v1/events/ws?since=0"))
        .await
        .unwrap();
    let rss0 = v.rss_kb();
    let before = v.status();
    let next0 = before["next_event_seq"].as_u64().unwrap();
    // A reading client still gets live events promptly.
    let live = ws_collect(
        &v.ws_url("/api/v1/events/ws"),
        next0 + 5,
        Duration::from_secs(60),
    )
    .await;
    assert_eq!(seqs(&live)[0], next0, "goes live at the next event");
    let after = v.status();
    let processed = after["frames"]["processed"].as_u64().unwrap()
        - before["frames"]["processed"].as_u64().unwrap();
    assert!(processed > 30, "the pipeline went on: {processed} frames");
    let rss1 = v.rss_kb();
    assert!(
        rss1 < rss0 + 16 * 1024,
        "memory grew from {rss0} kB to {rss1} kB with a client that never reads"
    );
    // When it finally reads, its stream accounts for every event: each either arrives or
    // is counted in a `lagged` message.
    let (_, mut rx) = sleeper.split();
    let mut expect = 1;
    let end = v.status()["next_event_seq"].as_u64().unwrap() - 1;
    while expect <= end {
        let msg = tokio::time::timeout(Duration::from_secs(30), rx.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        let Message::Text(t) = msg else { continue };
        let e: Value = serde_json::from_str(&t).unwrap();
        if e["type"] == "lagged" {
            expect += e["missed"].as_u64().unwrap();
        } else {
            assert_eq!(e["seq"].as_u64(), Some(expect), "{e}");
            expect += 1;
        }
    }
}

/// A strict reader of the Prometheus text format (0.0.4): every line is a HELP, a TYPE or
/// a sample of a declared family; names, labels and values are well-formed; histograms
/// are cumulative and end in +Inf = _count.
fn parse_prometheus(text: &str) -> HashMap<String, f64> {
    fn is_name(s: &str) -> bool {
        let mut c = s.chars();
        c.next()
            .is_some_and(|f| f.is_ascii_alphabetic() || f == '_' || f == ':')
            && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == ':')
    }
    fn value(s: &str) -> f64 {
        match s {
            "+Inf" => f64::INFINITY,
            "-Inf" => f64::NEG_INFINITY,
            "NaN" => f64::NAN,
            _ => s.parse().unwrap_or_else(|_| panic!("bad value {s:?}")),
        }
    }
    let mut types: HashMap<String, String> = HashMap::new();
    let mut samples = HashMap::new();
    assert!(text.ends_with('\n'), "ends with a newline");
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# ") {
            let mut parts = rest.splitn(3, ' ');
            let (kw, name) = (parts.next().unwrap(), parts.next().unwrap());
            assert!(is_name(name), "{line}");
            match kw {
                "HELP" => assert!(parts.next().is_some_and(|h| !h.is_empty()), "{line}"),
                "TYPE" => {
                    let t = parts.next().unwrap();
                    assert!(
                        ["counter", "gauge", "histogram", "summary", "untyped"].contains(&t),
                        "{line}"
                    );
                    assert!(
                        types.insert(name.into(), t.into()).is_none(),
                        "dup TYPE {name}"
                    );
                }
                _ => panic!("unknown comment {line:?}"),
            }
            continue;
        }
        assert!(!line.is_empty() && !line.starts_with('#'), "{line:?}");
        let (series, v) = line.rsplit_once(' ').unwrap();
        let name = series.split('{').next().unwrap();
        assert!(is_name(name), "{line}");
        if let Some(labels) = series.strip_prefix(name).filter(|l| !l.is_empty()) {
            let inner = labels
                .strip_prefix('{')
                .and_then(|l| l.strip_suffix('}'))
                .unwrap();
            for pair in inner.split("\",").map(|p| p.trim_end_matches('"')) {
                let (k, val) = pair.split_once("=\"").unwrap_or_else(|| panic!("{line}"));
                assert!(is_name(k), "{line}");
                assert!(!val.contains('\n'), "{line}");
            }
        }
        let family = ["_bucket", "_sum", "_count"]
            .iter()
            .find_map(|s| {
                name.strip_suffix(s)
                    .filter(|f| types.get(*f).is_some_and(|t| t == "histogram"))
            })
            .unwrap_or(name);
        assert!(types.contains_key(family), "sample before its TYPE: {line}");
        assert!(
            samples.insert(series.to_string(), value(v)).is_none(),
            "dup {series}"
        );
    }
    for (family, _) in types.iter().filter(|(_, t)| *t == "histogram") {
        let mut buckets: Vec<(f64, f64)> = samples
            .iter()
            .filter_map(|(k, v)| {
                let le = k.strip_prefix(&format!("{family}_bucket{{le=\""))?;
                Some((value(le.trim_end_matches("\"}")), *v))
            })
            .collect();
        buckets.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!(
            buckets.windows(2).all(|w| w[0].1 <= w[1].1),
            "{family} cumulative"
        );
        assert_eq!(buckets.last().unwrap().0, f64::INFINITY);
        assert_eq!(
            buckets.last().unwrap().1,
            samples[&format!("{family}_count")]
        );
    }
    samples
}

#[test]
fn metrics_are_prometheus_text_and_bad_requests_get_json_errors() {
    let v = Vigil::start("synthetic:mixed-traffic", "");
    v.wait_status("frames", Duration::from_secs(20), |s| {
        s["frames"]["processed"].as_u64() > Some(10)
    });
    let resp = ureq::get(&format!("{}/metrics", v.base)).call().unwrap();
    assert!(resp.content_type().starts_with("text/plain"));
    let m = parse_prometheus(&resp.into_string().unwrap());
    assert!(m["vigil_frames_captured_total"] > 10.0);
    assert!(m["vigil_latency_seconds_count"] > 10.0);
    assert_eq!(m["vigil_source_up"], 1.0);
    assert!(m.contains_key("vigil_targets{class=\"human\"}"));
    assert!(m.contains_key("vigil_clients{endpoint=\"events_ws\"}"));

    for (path, code, error) in [
        ("/nope", 404, "not_found"),
        ("/api/v1/events?since=abc", 400, "bad_request"),
        ("/api/v1/events?limit=0", 400, "bad_request"),
        ("/api/v1/events?colour=red", 400, "bad_request"),
        ("/api/v1/targets/xyz", 400, "bad_request"),
        ("/api/v1/targets/999999999", 404, "not_found"),
        ("/api/v1/events/ws", 400, "bad_request"),
        ("/api/v1/events/ws?since=-1", 400, "bad_request"),
    ] {
        let (got, body) = v.get(path);
        assert_eq!(got, code, "{path}: {body}");
        assert_eq!(body["error"], error, "{path}: {body}");
        assert_eq!(body["v"], 1, "{path}: {body}");
        assert!(
            body["message"].as_str().is_some_and(|m| !m.is_empty()),
            "{body}"
        );
    }
    let resp = ureq::post(&format!("{}/api/v1/status", v.base)).call();
    let Err(ureq::Error::Status(405, r)) = resp else {
        panic!("POST status: {resp:?}")
    };
    let body: Value = serde_json::from_str(&r.into_string().unwrap()).unwrap();
    assert_eq!(body["error"], "method_not_allowed");

    let (code, _) = v.get("/healthz");
    assert_eq!(code, 200);
    let (code, ready) = v.get("/readyz");
    assert_eq!(code, 200, "{ready}");
    let snap = ureq::get(&format!("{}/api/v1/snapshot.jpg", v.base))
        .call()
        .unwrap();
    assert_eq!(snap.content_type(), "image/jpeg");
    let mut jpeg = Vec::new();
    std::io::Read::read_to_end(&mut snap.into_reader(), &mut jpeg).unwrap();
    let decoded = zune_jpeg::JpegDecoder::new(&jpeg).decode().unwrap();
    assert!(decoded.len() >= W * H);
}

#[test]
fn a_token_guards_everything_but_healthz() {
    let v = Vigil::start("synthetic:car-crossing", "[api]\ntoken = \"s3cret\"\n");
    let url = |p: &str| format!("{}{p}", v.base);
    for path in [
        "/api/v1/status",
        "/metrics",
        "/readyz",
        "/nope",
        "/api/v1/events",
    ] {
        let (code, body) = get_with(&url(path), None);
        assert_eq!(code, 401, "{path}");
        assert_eq!(body["error"], "unauthorized");
        let (code, _) = get_with(&url(path), Some("wrong"));
        assert_eq!(code, 401, "{path}");
    }
    assert_eq!(get_with(&url("/healthz"), None).0, 200);
    assert_eq!(get_with(&url("/api/v1/status"), Some("s3cret")).0, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_closes_websockets_and_exits_0_within_2_s() {
    let mut v = Vigil::start("synthetic:mixed-traffic", "");
    v.wait_status("streaming", Duration::from_secs(20), |s| {
        s["source"]["state"] == "streaming"
    });
    let (mut ws, _) = tokio_tungstenite::connect_async(v.ws_url("/api/v1/events/ws"))
        .await
        .unwrap();
    let (mut targets_ws, _) = tokio_tungstenite::connect_async(v.ws_url("/api/v1/targets/ws"))
        .await
        .unwrap();
    let reader = tokio::spawn(async move {
        while let Some(Ok(msg)) = ws.next().await {
            if let Message::Close(frame) = msg {
                return frame.map(|f| u16::from(f.code));
            }
        }
        None
    });
    let first = tokio::time::timeout(Duration::from_secs(20), targets_ws.next())
        .await
        .unwrap()
        .unwrap()
        .unwrap();
    let Message::Text(t) = first else {
        panic!("{first:?}")
    };
    assert_eq!(
        serde_json::from_str::<Value>(&t).unwrap()["type"],
        "targets"
    );
    let (status, took) = tokio::task::block_in_place(|| v.terminate());
    assert_eq!(status.code(), Some(0), "exit status");
    assert!(took < Duration::from_secs(2), "exit took {took:?}");
    let close = tokio::time::timeout(Duration::from_secs(2), reader)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(close, Some(1001), "a close frame (going away)");
}

#[test]
fn a_faulty_source_reconnects_and_makes_no_false_target() {
    let scene = "pedestrian-crossing";
    let v = Vigil::start(
        &format!("faulty:error@40,stall@80+600,disconnect@120+1500:synthetic:{scene}"),
        "timeout_ms = 500\n",
    );
    v.wait_status("reconnecting", Duration::from_secs(40), |s| {
        s["source"]["state"] == "reconnecting"
    });
    let s = v.wait_status("three recoveries", Duration::from_secs(40), |s| {
        s["source_losses"] == 3 && s["source"]["state"] == "streaming"
    });
    assert!(s["source"]["last_error"].as_str().is_some(), "{s}");
    // Let the scene run on after the last reconnect.
    std::thread::sleep(Duration::from_secs(4));
    let events = v.events(0);
    let kinds: Vec<&str> = events.iter().map(|e| e["type"].as_str().unwrap()).collect();
    assert_eq!(
        kinds.iter().filter(|k| **k == "source.lost").count(),
        3,
        "{kinds:?}"
    );
    assert_eq!(
        kinds.iter().filter(|k| **k == "source.restored").count(),
        3,
        "{kinds:?}"
    );
    // Each reopen restarts the scene, so a frame's index in the scene is its seq minus the
    // first seq of its session, and every later session replays what the first one showed.
    // A target is false when it matches neither the pedestrian nor a target the core found
    // at about the same scene index in the first session (before any fault): a frame
    // differenced across a reconnect would make such a ghost.
    let mut session = 0;
    let mut session_start = 0;
    let mut first_session: Vec<(u64, MotBox)> = Vec::new();
    let mut later = 0;
    for e in &events {
        match e["type"].as_str().unwrap() {
            "source.restored" => {
                session += 1;
                session_start = e["first_frame_seq"].as_u64().unwrap();
            }
            "target.new" => {
                let index = e["frame_seq"].as_u64().unwrap() - session_start;
                let b = target_box(&e["target"]);
                if session == 0 {
                    first_session.push((index, b));
                    continue;
                }
                later += 1;
                // On the pedestrian: overlapping it, or (entering, half out of the frame)
                // centred on the visible part of its box.
                let (cx, cy) = (b.left + b.width / 2.0, b.top + b.height / 2.0);
                let pedestrian = truth(scene, index).iter().any(|(g, class)| {
                    *class == 1
                        && (g.iou(&b) > 0.2
                            || (cx >= g.left - 4.0
                                && cx <= g.left + g.width + 4.0
                                && cy >= g.top - 4.0
                                && cy <= g.top + g.height + 4.0))
                });
                let seen_before = first_session
                    .iter()
                    .any(|(i, fb)| i.abs_diff(index) <= 8 && fb.iou(&b) > 0.3);
                assert!(
                    pedestrian || seen_before,
                    "false target after reconnect {session} at scene frame {index}: {e}"
                );
            }
            _ => {}
        }
    }
    assert!(later >= 1, "targets found after reconnecting: {kinds:?}");
}

#[test]
fn sighup_applies_core_changes_live_and_refuses_a_bad_file() {
    let v = Vigil::start("synthetic:car-crossing", "");
    v.wait_status("auto threshold", Duration::from_secs(20), |s| {
        s["frames"]["processed"].as_u64() > Some(5) && s["threshold"].as_f64() < Some(30.0)
    });
    let path = v.config_path();
    let original = std::fs::read_to_string(&path).unwrap();
    // A bad file changes nothing (and the daemon keeps running).
    std::fs::write(
        &path,
        format!("{original}\n[core.difference]\nthreshold = \"high\"\n"),
    )
    .unwrap();
    v.signal("-HUP");
    v.wait_log(
        &[
            "config not reloaded",
            "core.difference.threshold",
            "a number of grey levels, or \"auto\"",
        ],
        Duration::from_secs(5),
    );
    assert!(v.status()["threshold"].as_f64() < Some(30.0));
    // A fixed threshold applies to the next frames, without a restart.
    let good = original.replace(
        "[api]",
        "[core.difference]\nthreshold = 42.0\n[api]\njpeg_quality = 50",
    );
    std::fs::write(&path, good).unwrap();
    v.signal("-HUP");
    v.wait_status("threshold 42", Duration::from_secs(10), |s| {
        s["threshold"].as_f64() == Some(42.0)
    });
    assert_eq!(v.status()["source"]["state"], "streaming");
    // What cannot change live is named, and kept.
    v.wait_log(
        &["needs a restart", "key=api.jpeg_quality"],
        Duration::from_secs(5),
    );
    assert!(
        !v.log_text().contains("key=core.difference.threshold"),
        "a live change is not called one that needs a restart"
    );
}

/// `vigil run --mot` writes, for each frame it processed, the rows `vigil replay --mot`
/// writes for that frame: the same core on the same frames, through the daemon.
#[test]
fn run_writes_the_mot_rows_replay_writes_for_the_same_clip() {
    let dir = tempfile::tempdir().unwrap();
    let clip_dir = dir.path().join("clip");
    // 30 fps: the 150 frames take 5 s to play.
    let synth = Command::new(env!("CARGO_BIN_EXE_vigil"))
        .args([
            "synth",
            "--scene",
            "car-crossing",
            "--seed",
            "7",
            "--frames",
            "150",
        ])
        .args(["--fps", "30", "--out", clip_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(synth.status.success(), "{synth:?}");
    let clip = clip_dir.join("clip.y4m");
    let replayed = dir.path().join("replay.txt");
    let replay = Command::new(env!("CARGO_BIN_EXE_vigil"))
        .args([
            "replay",
            clip.to_str().unwrap(),
            "--mot",
            replayed.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(replay.status.success(), "{replay:?}");

    let logged = dir.path().join("run.txt");
    let mut v = Vigil::start_with(
        clip.to_str().unwrap(),
        "[capture]\nqueue = 64\n",
        &["--mot", logged.to_str().unwrap()],
    );
    // The file loops: wait until the first play is over (the second has begun).
    let s = v.wait_status("a whole play of the clip", Duration::from_secs(30), |s| {
        s["frame_seq"].as_u64() >= Some(155)
    });
    let (status, _) = v.terminate();
    assert!(status.success());
    assert_eq!(s["frames"]["track_log_dropped"], 0, "{s}");
    let dropped = s["frames"]["dropped"].as_u64().unwrap();
    let rows = |text: &str| -> BTreeMap<u64, Vec<String>> {
        let mut by_frame: BTreeMap<u64, Vec<String>> = BTreeMap::new();
        for line in text.lines() {
            let frame: u64 = line.split(',').next().unwrap().parse().unwrap();
            if frame <= 150 {
                by_frame.entry(frame).or_default().push(line.to_string());
            }
        }
        by_frame
    };
    let want = rows(&std::fs::read_to_string(&replayed).unwrap());
    let got = rows(&std::fs::read_to_string(&logged).unwrap());
    assert!(
        want.len() > 30,
        "the replay reports the car on many frames: {}",
        want.len()
    );
    // With a 64-frame queue the pipeline would have to fall 2 s behind to drop one.
    assert_eq!(dropped, 0, "{s}");
    assert_eq!(got, want, "the same rows as replay, frame by frame");
}

#[test]
fn repeated_camera_frames_are_counted_and_lose_nothing() {
    // A clip whose every 4th frame comes twice, as from a camera that repeats a frame when
    // its sensor is late: 40 frames, 10 repeats, 50 per play (the file loops).
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("repeats.y4m");
    let mut renderer =
        Renderer::new("pedestrian-crossing", SEED, &RenderOptions::default()).unwrap();
    let mut y4m = format!("YUV4MPEG2 W{W} H{H} F30:1 Ip A1:1 Cmono\n").into_bytes();
    for i in 0..40 {
        let (frame, _) = renderer.render(i).unwrap();
        for _ in 0..if i % 4 == 0 { 2 } else { 1 } {
            y4m.extend_from_slice(b"FRAME\n");
            y4m.extend_from_slice(frame.data());
        }
    }
    std::fs::write(&clip, y4m).unwrap();
    let v = Vigil::start(clip.to_str().unwrap(), "[capture]\nqueue = 64\n");
    let s = v.wait_status("a whole play of the clip", Duration::from_secs(30), |s| {
        s["frame_seq"].as_u64() >= Some(55)
    });
    let frames = &s["frames"];
    let (processed, repeated) = (
        frames["processed"].as_u64().unwrap(),
        frames["repeated"].as_u64().unwrap(),
    );
    assert_eq!(frames["dropped"], 0, "{s}");
    // Every repeat of the first play, and of the second no more than one in 5 frames.
    assert!(
        repeated >= 10 && repeated <= 10 + (processed - 50) / 5 + 1,
        "{s}"
    );
    let text = ureq::get(&format!("{}/metrics", v.base))
        .call()
        .unwrap()
        .into_string()
        .unwrap();
    let metrics = parse_prometheus(&text);
    assert!(metrics["vigil_frames_repeated_total"] >= 10.0, "{text}");
}
