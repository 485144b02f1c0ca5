//! `roomlayout score`: a layout made by any tool scored against a room's ground truth.

use std::path::PathBuf;

use anyhow::{Context, bail};
use roomlayout::eval::PlaneThreshold;
use roomlayout::geom::{Plane, Pose};
use serde_json::json;

use super::console::{Console, JsonTarget};

/// The arguments of `score`.
#[derive(clap::Args, Debug)]
pub(super) struct ScoreArgs {
    /// The Structured3D room folder.
    room: PathBuf,
    /// The layout to score.
    layout: PathBuf,
    /// The layout's cameras are the room's own (no similarity is solved).
    #[arg(long)]
    poses_given: bool,
    /// Write the counts and figures as JSON to FILE, or to stdout with `-` (the text
    /// then goes to stderr).
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
}

/// Another tool's planes scored as `eval` scores ours.
pub(super) fn score(args: ScoreArgs, console: Console) -> anyhow::Result<()> {
    let console = console.for_json(args.json.as_ref());
    let (room_path, layout_path) = (args.room.as_path(), args.layout.as_path());
    let (poses_given, json_path) = (args.poses_given, args.json.as_ref());
    let room = roomlayout::io::structured3d::read_single_room(room_path)?;
    let text = std::fs::read_to_string(layout_path)
        .with_context(|| format!("reading {}", layout_path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", layout_path.display()))?;
    let cameras = value["cameras"]
        .as_array()
        .with_context(|| format!("{}: expected a `cameras` list", layout_path.display()))?;
    let poses = cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            serde_json::from_value::<Pose>(c["world_from_cam"].clone()).with_context(|| {
                format!(
                    "{}: cameras[{i}].world_from_cam is not a row-major 4×4 rigid transform",
                    layout_path.display()
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if poses.len() != room.views.len() {
        bail!(
            "{}: {} cameras, but the room {} has {} views",
            layout_path.display(),
            poses.len(),
            room.name,
            room.views.len()
        );
    }
    let planes = value["planes"]
        .as_array()
        .with_context(|| format!("{}: expected a `planes` list", layout_path.display()))?
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let normal: [f64; 3] =
                serde_json::from_value(p["normal"].clone()).with_context(|| {
                    format!(
                        "{}: planes[{i}].normal is not three numbers",
                        layout_path.display()
                    )
                })?;
            let offset = p["offset"].as_f64().with_context(|| {
                format!(
                    "{}: planes[{i}].offset is not a number",
                    layout_path.display()
                )
            })?;
            Plane::new(glam::DVec3::from_array(normal), offset)
                .with_context(|| format!("{}: planes[{i}]", layout_path.display()))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Doors and windows, where the layout lists them (`openings[]` with `kind` and four
    // world `corners`, as roomlayout's layout.json has them).
    let openings = match value.get("openings").and_then(|o| o.as_array()) {
        None => Vec::new(),
        Some(list) => list
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let kind: roomlayout::model::OpeningKind =
                    serde_json::from_value(o["kind"].clone()).with_context(|| {
                        format!(
                            "{}: openings[{i}].kind is not door, window or opening",
                            layout_path.display()
                        )
                    })?;
                let corners: [[f64; 3]; 4] = serde_json::from_value(o["corners"].clone())
                    .with_context(|| {
                        format!(
                            "{}: openings[{i}].corners is not four points",
                            layout_path.display()
                        )
                    })?;
                Ok((kind, corners.map(glam::DVec3::from_array)))
            })
            .collect::<anyhow::Result<Vec<_>>>()?,
    };
    let s = roomlayout::eval::score_planes(&room, &planes, &openings, &poses, poses_given)?;
    let mut precision = serde_json::Map::new();
    let mut recall = serde_json::Map::new();
    console.say(format!(
        "{}: {} predicted planes, {} ground-truth planes",
        layout_path.display(),
        s.predicted_planes,
        s.gt_planes
    ));
    for threshold in PlaneThreshold::ALL {
        let key = threshold.key();
        let tp = s.true_positives.at(threshold) as f64;
        let (p, r) = (
            tp / s.predicted_planes.max(1) as f64,
            tp / s.gt_planes.max(1) as f64,
        );
        console.say(format!("{key:<14} precision {p:.4} recall {r:.4}"));
        precision.insert(key.to_string(), json!(p));
        recall.insert(key.to_string(), json!(r));
    }
    if s.openings.gt_openings + s.openings.predicted_openings > 0 {
        console.say(format!(
            "openings       precision {:.4} recall {:.4} ({} of {} annotated matched{})",
            s.openings.precision(),
            s.openings.recall(),
            s.openings.matched,
            s.openings.gt_openings,
            s.openings
                .mean_width_error_m
                .map_or(String::new(), |e| format!(", width error {e:.3} m"))
        ));
    }
    if let Some(target) = json_path {
        let mut report = serde_json::to_value(&s).context("serialising the score")?;
        report["plane_precision"] = precision.into();
        report["plane_recall"] = recall.into();
        report["opening_precision"] = json!(s.openings.precision());
        report["opening_recall"] = json!(s.openings.recall());
        target.write(&report, "score", &console)?;
    }
    Ok(())
}
