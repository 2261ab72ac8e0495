//! `vigil check-config`.

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CheckConfigArgs {
    /// The config file to check.
    file: PathBuf,
}

/// Checks the file as `vigil run --config FILE` would, and reports every problem at once.
pub fn run(args: CheckConfigArgs) -> anyhow::Result<ExitCode> {
    let prepared = super::run::prepare(Some(&args.file), None, None)?;
    println!(
        "{}: ok (source {}, API on {})",
        args.file.display(),
        prepared.config.source.input,
        prepared.listen
    );
    Ok(ExitCode::SUCCESS)
}
