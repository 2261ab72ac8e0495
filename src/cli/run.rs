//! `vigil run`: the daemon.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::watch;

use vigil::api::{self, ApiOptions, AppState};
use vigil::config::{Config, ConfigError};
use vigil::core::{ClassifierModel, Core, IgnoreMask};
use vigil::daemon::state::Counters;
use vigil::daemon::{Control, Daemon, SourceSpec, TrackLog};

/// How long shutdown may take in all (the service manager gets an exit within 2 s).
const SHUTDOWN_BUDGET: Duration = Duration::from_millis(1500);

#[derive(clap::Args)]
pub struct RunArgs {
    /// Config file (the service uses /etc/vigil/vigil.toml); without one, the defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Source, overriding `source.input`: /dev/videoN, FILE.y4m, synthetic[:SCENE] or
    /// faulty:PLAN:INNER.
    #[arg(long)]
    source: Option<String>,
    /// Address to serve the API on, overriding `api.listen` (port 0 picks a free one).
    #[arg(long)]
    listen: Option<String>,
    /// Also write every processed frame's targets to FILE as MOTChallenge rows
    /// (frame,id,left,top,width,height,conf,class,-1,-1; frame = the daemon's frame_seq + 1,
    /// as in events and the API), as `vigil replay --mot` does.
    #[arg(long, value_name = "FILE")]
    mot: Option<PathBuf>,
}

/// A checked config and what it refers to, ready to run.
pub struct Prepared {
    pub config: Config,
    pub source: SourceSpec,
    pub token: Option<String>,
    pub model: ClassifierModel,
    pub mask: Option<IgnoreMask>,
    pub listen: SocketAddr,
}

/// Loads `path` (or the defaults), applies the command-line overrides and checks it all,
/// including what the config refers to (token file, classifier model, source syntax).
pub fn prepare(
    path: Option<&Path>,
    source: Option<&str>,
    listen: Option<&str>,
) -> Result<Prepared, ConfigError> {
    let origin = path.map_or("<defaults>".to_string(), |p| p.display().to_string());
    let mut config = match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    };
    if let Some(s) = source {
        config.source.input = s.to_string();
    }
    if let Some(l) = listen {
        config.api.listen = l.to_string();
    }
    let mut problems = config.validate();
    // validate() reports a bad source.input; here only the parsed form is wanted.
    let spec = SourceSpec::parse(&config.source.input, &config.source).ok();
    let token = config
        .api_token()
        .map_err(|e| problems.extend(e.problems))
        .ok()
        .flatten();
    let model_and_mask = config.model_and_mask(&mut problems);
    let listen_addr = config.api.listen.parse::<SocketAddr>().ok();
    match (spec, model_and_mask, listen_addr) {
        (Some(source), Some((model, mask)), Some(listen)) if problems.is_empty() => Ok(Prepared {
            config,
            source,
            token,
            model,
            mask,
            listen,
        }),
        _ => Err(ConfigError { origin, problems }),
    }
}

pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let prepared = prepare(
        args.config.as_deref(),
        args.source.as_deref(),
        args.listen.as_deref(),
    )?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("vigil-api")
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(serve(prepared, args))
}

/// The systemd watchdog interval, when the service manager set one.
fn watchdog_interval() -> Option<Duration> {
    let mut usec = 0;
    sd_notify::watchdog_enabled(false, &mut usec).then(|| Duration::from_micros(usec))
}

async fn serve(prepared: Prepared, args: RunArgs) -> anyhow::Result<ExitCode> {
    let Prepared {
        mut config,
        source,
        token,
        model,
        mask,
        listen,
    } = prepared;
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .with_context(|| format!("cannot listen on {listen}"))?;
    let bound = listener.local_addr().context("listening socket")?;
    let mut core = Core::new(config.core.clone(), model);
    core.set_ignore_mask(mask);
    let track_log = args
        .mot
        .as_deref()
        .map(|p| TrackLog::create(p).with_context(|| format!("cannot create {}", p.display())))
        .transpose()?;
    let mut daemon = Daemon::start_with_track_log(
        &config,
        source.into_factory(),
        core,
        watchdog_interval(),
        track_log,
    )?;
    let (stop_tx, stop_rx) = watch::channel(false);
    let app = api::router(AppState {
        shared: daemon.shared.clone(),
        options: std::sync::Arc::new(ApiOptions::from_config(&config.api, token)),
        shutdown: stop_rx.clone(),
    });
    let mut server_stop = stop_rx.clone();
    let server = tokio::spawn(
        axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                let _ = server_stop.wait_for(|s| *s).await;
            })
            .into_future(),
    );
    // The one line a user (and `make demo`, and the tests) need: where the API is.
    println!("vigil: API on http://{bound}/ (try http://{bound}/api/v1/status)");
    tracing::info!(%bound, input = %config.source.input, "vigil running");
    let _ = sd_notify::notify(false, &[sd_notify::NotifyState::Ready]);

    let mut term = signal(SignalKind::terminate()).context("SIGTERM handler")?;
    let mut int = signal(SignalKind::interrupt()).context("SIGINT handler")?;
    let mut hup = signal(SignalKind::hangup()).context("SIGHUP handler")?;
    loop {
        tokio::select! {
            _ = term.recv() => break,
            _ = int.recv() => break,
            _ = hup.recv() => reload(&args, &mut config, &daemon),
        }
    }

    tracing::info!("stopping");
    let _ = sd_notify::notify(false, &[sd_notify::NotifyState::Stopping]);
    // Capture stops and the pipeline finishes its frame; then websockets get their close
    // frame and the server drains. Whatever is still stuck after the budget (a camera in
    // a driver call) is abandoned: the process exits anyway.
    let threads_clean = tokio::task::block_in_place(|| daemon.shutdown(SHUTDOWN_BUDGET / 2));
    let _ = stop_tx.send(true);
    // Upgraded websockets are not connections graceful shutdown waits for: wait for their
    // sessions to send the close frame and end, or the runtime's end would cut them off.
    let streams_closed = async {
        let c = &daemon.shared.clients;
        while Counters::get(&c.events_ws) + Counters::get(&c.targets_ws) + Counters::get(&c.mjpeg)
            > 0
        {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    };
    let server_clean = tokio::time::timeout(SHUTDOWN_BUDGET / 2, async {
        let _ = server.await;
        streams_closed.await;
    })
    .await
    .is_ok();
    if !threads_clean || !server_clean {
        tracing::warn!(threads_clean, server_clean, "shutdown budget ran out");
    }
    Ok(ExitCode::SUCCESS)
}

/// SIGHUP: reread the config file; apply what can change live (the `[core]` section, the
/// classifier and the mask), say which other changes need a restart. A bad file changes nothing.
fn reload(args: &RunArgs, current: &mut Config, daemon: &Daemon) {
    let Some(path) = args.config.as_deref() else {
        tracing::warn!("SIGHUP: no --config file to reload");
        return;
    };
    let new = match prepare(Some(path), args.source.as_deref(), args.listen.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            tracing::error!("SIGHUP: config not reloaded: {e}");
            return;
        }
    };
    let changed = current.changed_keys(&new.config);
    let (live, restart): (Vec<_>, Vec<_>) = changed.into_iter().partition(|k| {
        ["core.", "classifier.", "mask."]
            .iter()
            .any(|p| k.starts_with(p))
    });
    for key in &restart {
        tracing::warn!(key = %key, "SIGHUP: this change needs a restart; kept the running value");
    }
    // The classifier and mask files may have changed even when their paths did not:
    // always reapply.
    let applied = daemon.control(Control::Reconfigure {
        config: new.config.core.clone(),
        model: new.model,
        mask: new.mask,
    });
    if applied {
        tracing::info!(changed = ?live, "SIGHUP: core and classifier reloaded");
        current.core = new.config.core;
        current.classifier = new.config.classifier;
        current.mask = new.config.mask;
    } else {
        tracing::error!("SIGHUP: the pipeline did not take the new config (busy); try again");
    }
}
