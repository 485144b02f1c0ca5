//! `roomlayout align`: global alignment of a pairs.npz.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use roomlayout::align::global::{AlignOptions, align as align_pairs};
use roomlayout::eval::{mean, pose_accuracy, pose_errors};
use roomlayout::model::PairGraph;
use roomlayout::model::Scale;
use serde_json::json;

use super::console::{Console, JsonTarget};

/// The arguments of `align`.
#[derive(clap::Args, Debug)]
pub(super) struct AlignArgs {
    /// DUSt3R-style pair predictions (a pairs.npz: docs/formats.md).
    pairs: PathBuf,
    /// Pairs to use: complete, swin-K or oneref[-ID] (symmetrised); without it, every pair
    /// the file holds.
    #[arg(long, value_parser = PairGraph::parse)]
    graph: Option<PairGraph>,
    /// Maximum alternation rounds.
    #[arg(long, default_value_t = 40)]
    iters: usize,
    /// The network is metric: keep pair scales at 1.
    #[arg(long)]
    metric: bool,
    /// Keep the world points free instead of on each view's pinhole camera rays
    /// (DUSt3R's parametrisation, the default).
    #[arg(long)]
    free_points: bool,
    /// Adam iterations of the refinement in DUSt3R's parametrisation after the
    /// alternation (0 skips it).
    #[arg(long, default_value_t = 0)]
    refine_iterations: usize,
    /// Write the result as JSON to FILE, or to stdout with `-` (the text then goes to stderr).
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
}

/// Aligns the file's pairs of the chosen graph and prints the cameras (and, when the
/// file has them, the errors against its true cameras).
pub(super) fn align(args: AlignArgs, console: Console) -> anyhow::Result<()> {
    let console = console.for_json(args.json.as_ref());
    let options = AlignOptions {
        iterations: args.iters,
        pinhole: !args.free_points,
        refine_iterations: args.refine_iterations,
        scale: if args.metric {
            Scale::Metric
        } else {
            Scale::Arbitrary
        },
        ..AlignOptions::default()
    };
    let (path, graph, json_path) = (args.pairs.as_path(), args.graph, args.json.as_ref());
    let file = roomlayout::io::pairs_npz::read_pairs_npz(path)?;
    let pairs = match graph {
        None => file.pairs,
        Some(graph) => {
            let wanted = graph.pairs(file.view_count)?;
            let mut pairs = Vec::with_capacity(wanted.len());
            for (i, j) in &wanted {
                let pair = file
                    .pairs
                    .iter()
                    .find(|p| (p.first, p.second) == (*i, *j))
                    .with_context(|| {
                        format!(
                            "{}: the {graph} graph needs pair ({i}, {j}), which the file does not have",
                            path.display()
                        )
                    })?;
                pairs.push(pair.clone());
            }
            pairs
        }
    };
    let started = Instant::now();
    let alignment = align_pairs(&pairs, file.view_count, &options)
        .with_context(|| format!("aligning {}", path.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    console.say(format!(
        "{}: {} views, {} pairs; {} rounds, final loss {:.6}, {:.3} s",
        path.display(),
        file.view_count,
        pairs.len(),
        alignment.iterations,
        alignment.final_loss,
        seconds
    ));
    for (v, (pose, f)) in alignment
        .scene
        .world_from_cam
        .iter()
        .zip(&alignment.focal_px)
        .enumerate()
    {
        let known = file
            .focal_px
            .as_ref()
            .map_or(String::new(), |k| format!(" (file: {:.1})", k[v]));
        console.say(format!(
            "  view {v}: centre {:.4?}, focal {f:.1} px{known}",
            pose.translation.to_array()
        ));
    }
    let mut report = json!({
        "world_from_cam": alignment.scene.world_from_cam,
        "focal_px": alignment.focal_px,
        "seconds": seconds,
        "final_loss": alignment.final_loss,
        "iterations": alignment.iterations,
        "pair_scales": alignment.pair_scales,
    });
    if let Some(truth) = &file.gt_world_from_cam {
        let errors = pose_errors(&alignment.scene.world_from_cam, truth);
        let (rra, rta, maa) = pose_accuracy(&errors);
        let rot = mean(errors.iter().map(|e| e.rotation_deg));
        let trans = mean(errors.iter().map(|e| e.translation_deg));
        console.say(format!(
            "against gt_world_from_cam: RRA@15 {rra:.3}, RTA@15 {rta:.3}, mAA@30 {maa:.3}; mean rotation error {rot:.3}°, mean translation direction error {trans:.3}°"
        ));
        report["rra15"] = json!(rra);
        report["rta15"] = json!(rta);
        report["maa30"] = json!(maa);
        report["mean_rot_err_deg"] = json!(rot);
        report["mean_trans_err_deg"] = json!(trans);
    }
    if let Some(target) = json_path {
        target.write(&report, "result", &console)?;
    }
    Ok(())
}
