//! `vigil replay`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct ReplayArgs {}

pub fn run(_args: ReplayArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`vigil replay` is not built yet")
}
