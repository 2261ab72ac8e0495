//! The `vigil` command: the daemon and its offline tools.

mod cli;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tracing_subscriber::EnvFilter;

/// vigil: real-time moving target detection, classification and tracking for fixed cameras.
#[derive(Parser)]
#[command(name = "vigil", version, about, long_about = None)]
struct Cli {
    /// Log filter when RUST_LOG is unset (error, warn, info, debug, trace, or a full
    /// tracing filter such as `vigil=debug`).
    #[arg(long, global = true, default_value = "info")]
    log_level: String,
    /// Log as JSON lines (for journald or a log shipper) instead of text.
    #[arg(long, global = true)]
    log_json: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a synthetic camera scene to DIR/clip.y4m with ground truth in DIR/gt.txt.
    Synth(cli::synth::SynthArgs),
    /// Run the vision core over every frame of a Y4M clip, offline.
    Replay(cli::replay::ReplayArgs),
    /// Score tracker output against ground truth (MOTA, MOTP, IDF1, class accuracy).
    Eval(cli::eval::EvalArgs),
    /// Fit the classifier's class models to clips with ground truth.
    Train(cli::train::TrainArgs),
    /// Score the core's motion image against CDnet pixel masks (precision, recall, F).
    ScoreMotion(cli::score_motion::ScoreMotionArgs),
    /// Run the daemon: capture, vision core, HTTP/JSON and websocket API.
    Run(cli::run::RunArgs),
    /// Check a config file and report every error in it.
    CheckConfig(cli::check_config::CheckConfigArgs),
    /// List a V4L2 device's formats, negotiate one, capture frames and report as JSON.
    Probe(cli::probe::ProbeArgs),
}

fn init_logging(level: &str, json: bool) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    // Colours only on a terminal: a log file or a pipe gets plain text.
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    if json {
        builder.json().init();
    } else {
        builder.init();
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(&cli.log_level, cli.log_json);
    let result = match cli.command {
        Command::Synth(args) => cli::synth::run(args),
        Command::Replay(args) => cli::replay::run(args),
        Command::Eval(args) => cli::eval::run(args),
        Command::Train(args) => cli::train::run(args),
        Command::ScoreMotion(args) => cli::score_motion::run(args),
        Command::Run(args) => cli::run::run(args),
        Command::CheckConfig(args) => cli::check_config::run(args),
        Command::Probe(args) => cli::probe::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("vigil: error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
