//! `roomlayout view`: the desktop viewer/editor.

use std::path::PathBuf;

use super::console::Console;
use super::options::PipelineArgs;

/// The arguments of `view`.
#[derive(clap::Args, Debug)]
pub(super) struct ViewArgs {
    /// An image folder, a Structured3D room or scene, a pairs.npz, a reference cache or a session.
    path: Option<PathBuf>,
    #[command(flatten)]
    pipeline: PipelineArgs,
}

/// Opens the viewer on the path, or on the built-in demo room.
#[cfg(feature = "gui")]
pub(super) fn view(args: ViewArgs, console: Console) -> anyhow::Result<()> {
    let options = args.pipeline.options_for("view")?;
    super::options::report_runtime(&options, &console)?;
    roomlayout::app::run_viewer(args.path, options)
}

/// This build has no viewer.
#[cfg(not(feature = "gui"))]
pub(super) fn view(_args: ViewArgs, _console: Console) -> anyhow::Result<()> {
    anyhow::bail!("this build has no viewer: rebuild with the default `gui` feature")
}
