//! `vigil check-config`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CheckConfigArgs {}

pub fn run(_args: CheckConfigArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`vigil check-config` is not built yet")
}
