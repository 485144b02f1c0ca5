//! `roomlayout info`: what a path holds.

use std::path::PathBuf;

use anyhow::bail;
use roomlayout::io::structured3d;

use super::console::{Console, JsonTarget};

/// The arguments of `info`.
#[derive(clap::Args, Debug)]
pub(super) struct InfoArgs {
    /// A Structured3D dataset root, scene or room folder.
    path: PathBuf,
    /// Also write what it holds as JSON to FILE, or to stdout with `-` (the text then
    /// goes to stderr).
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
}

/// Prints the scenes, rooms, views, image sizes and planes by kind under the path; an
/// error when a room could not be read (after the JSON is written).
pub(super) fn info(args: InfoArgs, console: Console) -> anyhow::Result<()> {
    let console = console.for_json(args.json.as_ref());
    let path = args.path;
    let summary = structured3d::inspect(&path)?;
    console.say(summary.report().trim_end());
    if let Some(target) = &args.json {
        target.write(&summary.to_json(), "summary", &console)?;
    }
    let failed = summary.failed().count();
    if failed > 0 {
        bail!(
            "{failed} room(s) under {} could not be read (listed above)",
            path.display()
        );
    }
    Ok(())
}
