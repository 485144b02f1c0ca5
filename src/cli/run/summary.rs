//! What `run` says of its result: each camera's focal length and where it came from, the
//! scores against ground truth, the time by stage and the peak memory, as text and JSON.

use std::time::Instant;

use roomlayout::eval::{PlaneThreshold, ViewMetrics, evaluate_room, evaluate_rooms, mean};
use roomlayout::model::{PoseSource, RoomInput};
use roomlayout::pipeline::Stage;
use serde_json::json;

use crate::cli::console::Console;

/// Prints where each camera's focal length came from (one line when none had a prior),
/// and returns each view as JSON: its name, photo size, focal length in photo pixels,
/// where that came from, and the focal length its EXIF gave (`null` when none).
pub(super) fn focal_sources(
    room: &RoomInput,
    scene: &roomlayout::model::AlignedScene,
    console: &Console,
) -> anyhow::Result<Vec<serde_json::Value>> {
    use roomlayout::model::{FocalPriorKind, FocalSource};
    let exif = |v: usize| {
        room.views[v]
            .focal_prior
            .filter(|p| p.kind != FocalPriorKind::Given)
    };
    let mut views = Vec::new();
    let mut lines = Vec::new();
    let intrinsics = roomlayout::io::export::photo_intrinsics(room, scene)?;
    for (v, (view, photo)) in room.views.iter().zip(&intrinsics).enumerate() {
        let (width, height) = view.image.dimensions();
        let source = scene
            .focal_sources
            .get(v)
            .copied()
            .unwrap_or(FocalSource::Estimated);
        let unused = match (source, exif(v)) {
            (FocalSource::Estimated, Some(p)) => format!(
                " (its EXIF says {:.1} px, not used: --focal exif uses it)",
                p.focal_px
            ),
            _ => String::new(),
        };
        lines.push(format!(
            "focal of {}: {:.1} px, {}{unused}",
            view.name,
            photo.fx,
            source.describe()
        ));
        views.push(json!({
            "name": view.name,
            "file": view.file,
            "width_px": width,
            "height_px": height,
            "focal_px": photo.fx,
            "focal_source": source,
            "exif_focal_px": exif(v).map(|p| p.focal_px),
        }));
    }
    let all = |wanted: FocalSource| scene.focal_sources.iter().all(|s| *s == wanted);
    let no_exif = (0..room.views.len()).all(|v| exif(v).is_none());
    if no_exif && all(FocalSource::Estimated) {
        console.say(
            "focal lengths: estimated from the pointmaps (no photo had one in its EXIF; --focal gives one)",
        );
        for line in &lines {
            console.detail(format!("  {line}"));
        }
    } else if !all(FocalSource::Given) || console.verbose() {
        for line in &lines {
            console.say(line);
        }
    }
    Ok(views)
}

/// Prints the room's scores against its ground truth (one room, or each of several) and
/// returns them as JSON.
pub(super) fn ground_truth_scores(
    room: &RoomInput,
    output: &roomlayout::pipeline::RunOutput,
    options: &roomlayout::model::RunOptions,
    console: &Console,
) -> anyhow::Result<serde_json::Value> {
    let poses_given = options.poses == PoseSource::GroundTruth;
    let truth_rooms = room.ground_truth.as_ref().map_or(0, |t| t.rooms.len());
    let rate = |tp: usize, of: usize| tp as f64 / of.max(1) as f64;
    if truth_rooms > 1 {
        let mut rooms = Vec::new();
        for score in evaluate_rooms(room, output, poses_given)? {
            let tp = score.score.true_positives.at(PlaneThreshold::HEADLINE);
            let (precision, recall) = (
                rate(tp, score.score.predicted_planes),
                rate(tp, score.score.gt_planes),
            );
            console.say(format!(
                "ground-truth room {}: {} — plane precision {precision:.3}, recall {recall:.3} (10°, 0.15 m)",
                score.truth_room,
                match score.run_room {
                    Some(k) => format!("room {} ({} views)", k + 1, score.views.len()),
                    None => "no room found".to_string(),
                },
            ));
            rooms.push(json!({
                "truth_room": score.truth_room,
                "run_room": score.run_room.map(|k| k + 1),
                "plane_precision": precision,
                "plane_recall": recall,
            }));
        }
        return Ok(json!({"thresholds": "10°, 0.15 m", "rooms": rooms}));
    }
    if room.ground_truth.is_none() {
        return Ok(serde_json::Value::Null);
    }
    let metrics = evaluate_room(room, output, poses_given)?;
    let tp = metrics.true_positives.at(PlaneThreshold::HEADLINE);
    let (precision, recall) = (
        rate(tp, metrics.predicted_planes),
        rate(tp, metrics.gt_planes),
    );
    let view_mean = |metric: fn(&ViewMetrics) -> f64| mean(metrics.views.iter().map(metric));
    console.say(format!(
        "against ground truth: plane precision {precision:.3}, recall {recall:.3} (10°, 0.15 m); re-IoU {:.4}, re-PE {:.4}, re-EE {:.2} px, re-RMSE {:.3} m",
        view_mean(|v| v.re_iou),
        view_mean(|v| v.re_pe),
        view_mean(|v| v.re_ee_px),
        view_mean(|v| v.re_rmse_m),
    ));
    let missed: Vec<String> = metrics
        .missed_planes
        .iter()
        .map(|(id, kind)| format!("{} {id}", kind.name()))
        .collect();
    let unmatched: Vec<String> = metrics
        .unmatched_planes
        .iter()
        .map(|&k| match output.layout.planes.get(k) {
            Some(p) => format!("{} {k}", p.kind.name()),
            None => format!("plane {k}"),
        })
        .collect();
    if !missed.is_empty() || !unmatched.is_empty() {
        let list = |items: &[String]| {
            if items.is_empty() {
                "none".to_string()
            } else {
                items.join(", ")
            }
        };
        console.say(format!(
            "  missed (ground-truth plane ids): {}; matching nothing (layout plane indices): {}",
            list(&missed),
            list(&unmatched),
        ));
    }
    let mut rotation_deg = json!(null);
    if let Some(errors) = metrics.pose_errors.as_ref().filter(|e| !e.is_empty()) {
        let mut rotation: Vec<f64> = errors.iter().map(|e| e.rotation_deg).collect();
        rotation.sort_by(f64::total_cmp);
        let at = |q: f64| rotation[((rotation.len() - 1) as f64 * q).round() as usize];
        let mean_deg = mean(rotation.iter().copied());
        console.say(format!(
            "cameras against ground truth, over all {} photo pairs: relative rotation error mean {mean_deg:.3}°, median {:.3}°, 95th percentile {:.3}°, max {:.3}°",
            rotation.len(),
            at(0.5),
            at(0.95),
            at(1.0)
        ));
        rotation_deg = json!({
            "pairs": rotation.len(),
            "mean": mean_deg,
            "median": at(0.5),
            "p95": at(0.95),
            "max": at(1.0),
        });
    }
    let finite = |x: f64| x.is_finite().then_some(x);
    Ok(json!({
        "thresholds": "10°, 0.15 m",
        "plane_precision": precision,
        "plane_recall": recall,
        "re_iou": finite(view_mean(|v| v.re_iou)),
        "re_pe": finite(view_mean(|v| v.re_pe)),
        "re_ee_px": finite(view_mean(|v| v.re_ee_px)),
        "re_rmse_m": finite(view_mean(|v| v.re_rmse_m)),
        "missed_planes": missed,
        "unmatched_planes": unmatched,
        "relative_rotation_error_deg": rotation_deg,
    }))
}

/// This process's peak resident memory so far (Linux's `VmHWM`), GiB; `None` where
/// `/proc/self/status` does not say.
pub(super) fn peak_memory_gib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / (1024.0 * 1024.0))
}

/// Each stage's name and seconds, from its first progress report to the next stage's
/// (the first from the run's start; the last to its end).
pub(super) fn stage_times(
    started: Instant,
    first_reports: &[(Stage, Instant)],
    finished: Instant,
) -> Vec<(&'static str, f64)> {
    first_reports
        .iter()
        .enumerate()
        .map(|(k, (stage, at))| {
            let from = if k == 0 { started } else { *at };
            let to = first_reports.get(k + 1).map_or(finished, |(_, next)| *next);
            (stage.name(), to.duration_since(from).as_secs_f64())
        })
        .collect()
}
