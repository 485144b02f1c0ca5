//! `roomlayout info`: what a path holds.

use std::path::PathBuf;

use anyhow::bail;
use roomlayout::io::structured3d;

/// The arguments of `info`.
#[derive(clap::Args, Debug)]
pub(super) struct InfoArgs {
    /// A Structured3D dataset root, scene or room folder.
    path: PathBuf,
}

/// Prints the scenes, rooms, views, image sizes and planes by kind under the path; an
/// error when a room could not be read.
pub(super) fn info(args: InfoArgs) -> anyhow::Result<()> {
    let path = args.path;
    let summary = structured3d::inspect(&path)?;
    print!("{}", summary.report());
    let failed = summary.failed().count();
    if failed > 0 {
        bail!(
            "{failed} room(s) under {} could not be read (listed above)",
            path.display()
        );
    }
    Ok(())
}
