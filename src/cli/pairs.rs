//! `roomlayout pairs`: the oracle's pair predictions of a room as a pairs.npz.

use std::path::PathBuf;

use anyhow::Context;
use rayon::prelude::*;
use roomlayout::infer::PointmapNetwork;
use roomlayout::infer::oracle::Oracle;
use roomlayout::io::pairs_npz::{PairsFile, write_pairs_npz};

use super::console::Console;
use super::options::PipelineArgs;

/// The arguments of `pairs`.
#[derive(clap::Args, Debug)]
pub(super) struct PairsArgs {
    /// A Structured3D room folder (or a scene/root holding one room).
    room: PathBuf,
    /// The file to write.
    #[arg(long, default_value = "pairs.npz")]
    out: PathBuf,
    /// Also write the network-resolution focal lengths (a network does not know them).
    #[arg(long)]
    with_focal: bool,
    /// Also write the oracle detector's regions as NonCuboid's boxes
    /// (plane_detection.json, photo pixels) to this file.
    #[arg(long)]
    detections: Option<PathBuf>,
    #[command(flatten)]
    pipeline: PipelineArgs,
}

/// The oracle's predictions of every pair of the graph as a pairs.npz (and its regions
/// as NonCuboid's boxes, when asked).
pub(super) fn pairs(args: PairsArgs, console: Console) -> anyhow::Result<()> {
    let options = &args.pipeline.options_for("pairs")?;
    // The pairs are `--graph`'s, as `run` would use them (one option for both: a second
    // `graph` here clashed with it and made clap refuse every `pairs` command line).
    let (room_path, out, graph) = (args.room.as_path(), args.out.as_path(), options.pairs);
    let (with_focal, detections) = (args.with_focal, args.detections.as_deref());
    let room = roomlayout::io::structured3d::read_single_room(room_path)?;
    let oracle = Oracle::new(&room, options.oracle.clone())?;
    let choice = roomlayout::pipeline::choose_pair_graph(&room, graph)?;
    console.note(&choice);
    let pairs = choice
        .pairs
        .par_iter()
        .map(|&(i, j)| oracle.predict(&room, i, j))
        .collect::<roomlayout::Result<Vec<_>>>()?;
    let file = PairsFile {
        view_count: room.views.len(),
        pairs,
        focal_px: with_focal.then(|| oracle.views.iter().map(|v| v.intrinsics.fx).collect()),
        gt_world_from_cam: Some(oracle.views.iter().map(|v| v.world_from_cam).collect()),
    };
    write_pairs_npz(out, &file)?;
    if let Some(path) = detections {
        let regions = (0..room.views.len())
            .map(|v| oracle.detect_masks(v))
            .collect::<roomlayout::Result<Vec<_>>>()?;
        // The cache's boxes are in the authors' photo pixels (1280×720, REFERENCE.md),
        // whatever the room's own photo size: the reader maps them from there.
        let photo_per_network_px = roomlayout::model::REFERENCE_PHOTO_SIZE.0 as f64
            / oracle.views[0].intrinsics.width.max(1) as f64;
        let value =
            roomlayout::io::reference_cache::detections_json(&regions, photo_per_network_px);
        let bytes = serde_json::to_vec(&value).context("serialising the detections")?;
        roomlayout::io::write_atomic(path, &bytes)?;
        console.say(format!("detections written to {}", path.display()));
    }
    console.say(format!(
        "{}: {} views, {} pairs ({}) written to {}",
        room.name,
        file.view_count,
        file.pairs.len(),
        options.oracle.describe(),
        out.display()
    ));
    Ok(())
}
