//! A whole Structured3D-format dataset evaluated: every room run through the pipeline
//! and scored (rooms in parallel), rooms that fail or cannot be read counted with their
//! reason, everything pooled into one [`Report`]. The CLI's `eval`, the app and any
//! driver call this; it reads the rooms' files, the stages it calls do no I/O.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde_json::json;

use super::report::{FailedRoom, Report, RoomOutcome, pool};
use super::{evaluate_room, ground_truth_plane_count};
use crate::io::structured3d::{find_rooms, read_room, split_multiview};
use crate::model::{PoseSource, RunOptions};
use crate::pipeline::run as run_pipeline;
use crate::{Error, Result};

/// A dataset's evaluation: the pooled report and every room's outcome.
#[derive(Clone, Debug)]
pub struct DatasetEvaluation {
    /// Pooled figures (failed rooms counted with nothing found).
    pub report: Report,
    /// Per room, in the order skipped rooms first, then the dataset's rooms in order.
    pub outcomes: Vec<RoomOutcome>,
    /// Whether the cameras were given (the pose figures are then left out).
    pub poses_given: bool,
}

impl DatasetEvaluation {
    /// The report as JSON, with the dataset, the time taken and the options that matter
    /// for the figures (the `eval --json` file).
    pub fn to_json(
        &self,
        dataset: &Path,
        options: &RunOptions,
        seconds: f64,
    ) -> Result<serde_json::Value> {
        let mut report = serde_json::to_value(&self.report)
            .map_err(|e| Error::Invalid(format!("serialising the report: {e}")))?;
        report["dataset"] = json!(dataset.display().to_string());
        report["seconds"] = json!(seconds);
        report["options"] = json!({
            "noise": options.oracle.noise,
            "noise_profile": options.oracle.profile,
            "oracle_errors": options.oracle.overrides,
            "seed": options.oracle.seed,
            "detector": options.detector,
            "poses": if self.poses_given { "gt" } else { "align" },
            "merge": format!("{:?}", options.merge).to_lowercase(),
        });
        Ok(report)
    }
}

/// Evaluates every room under `dataset` (a root, a scene or a room) with `options`.
/// `progress(done, total)` is called as rooms finish (from worker threads). Rooms with
/// fewer than two views are skipped and rooms that fail are counted, each with its
/// reason; the dataset failing to list, holding no room, or `cancel` being set is an
/// error.
pub fn evaluate_dataset(
    dataset: &Path,
    options: &RunOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<DatasetEvaluation> {
    let (rooms, skipped) = split_multiview(find_rooms(dataset)?);
    if rooms.is_empty() && skipped.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: no rooms found",
            dataset.display()
        )));
    }
    let poses_given = options.poses == PoseSource::GroundTruth;
    let mut outcomes: Vec<RoomOutcome> = skipped
        .iter()
        .map(|s| {
            RoomOutcome::Failed(FailedRoom {
                room: s.room.clone(),
                reason: s.reason.clone(),
                gt_planes: None,
                views: None,
            })
        })
        .collect();
    let done = AtomicUsize::new(0);
    let evaluated: Vec<RoomOutcome> = rooms
        .par_iter()
        .map(|location| {
            let outcome = match read_room(location) {
                Err(e) => RoomOutcome::Failed(FailedRoom {
                    room: location.name(),
                    reason: e.to_string(),
                    gt_planes: None,
                    views: None,
                }),
                Ok(room) => match run_pipeline(&room, options, &|_, _| {}, cancel)
                    .and_then(|output| evaluate_room(&room, &output, poses_given))
                {
                    Ok(m) => RoomOutcome::Evaluated(m),
                    Err(e) => RoomOutcome::Failed(FailedRoom {
                        room: location.name(),
                        reason: e.to_string(),
                        gt_planes: ground_truth_plane_count(&room).ok(),
                        views: Some(room.views.len()),
                    }),
                },
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, rooms.len());
            outcome
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    outcomes.extend(evaluated);
    Ok(DatasetEvaluation {
        report: pool(&outcomes, poses_given),
        outcomes,
        poses_given,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Shape, SynthOptions, generate_scene};

    /// Unfurnished rectangular two-view rooms of `width × height` photos.
    fn small_rooms(width: u32, height: u32, focal_px: f64) -> SynthOptions {
        SynthOptions {
            views: 2..=2,
            width,
            height,
            focal_px,
            furniture: false,
            shapes: vec![Shape::Rectangle],
        }
    }

    /// Two small synthetic rooms and one room whose only view is broken: two rooms
    /// evaluated, the broken one counted as failed with its reason, progress per room.
    #[test]
    fn every_room_is_evaluated_or_counted_with_its_reason() {
        let dir = tempfile::tempdir().unwrap();
        let options = small_rooms(320, 180, 190.0);
        for index in 0..3 {
            generate_scene(7, index, &options)
                .unwrap()
                .write(dir.path())
                .unwrap();
        }
        // Break the third scene: its annotation is no JSON.
        let mut scenes: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        scenes.sort();
        std::fs::write(scenes[2].join("annotation_3d.json"), "not json").unwrap();

        let calls = std::sync::Mutex::new(Vec::new());
        let run = RunOptions {
            oracle: crate::model::OracleOptions::exact(0),
            ..RunOptions::default()
        };
        let evaluation = evaluate_dataset(
            dir.path(),
            &run,
            &|done, total| calls.lock().unwrap().push((done, total)),
            &AtomicBool::new(false),
        )
        .unwrap();
        assert_eq!(evaluation.report.rooms, 2);
        assert_eq!(evaluation.report.rooms_failed.len(), 1);
        let failed = &evaluation.report.rooms_failed[0];
        assert!(
            failed.room.starts_with("scene_00002") && failed.reason.contains("annotation_3d.json"),
            "{failed:?}"
        );
        assert_eq!(evaluation.outcomes.len(), 3);
        let mut calls = calls.into_inner().unwrap();
        calls.sort();
        assert_eq!(calls, vec![(1, 3), (2, 3), (3, 3)]);
        // Exact input: every visible plane of the two good rooms is found.
        assert!(evaluation.report.plane_recall_evaluated_only["10deg_0.15m"] > 0.9);
        let json = evaluation.to_json(dir.path(), &run, 1.5).unwrap();
        assert_eq!(json["rooms"], 2);
        assert_eq!(json["options"]["poses"], "align");
        assert_eq!(json["seconds"], 1.5);
    }

    #[test]
    fn a_folder_without_rooms_is_an_error_and_cancel_stops() {
        // An empty folder is no dataset: the listing's error, naming the folder.
        let dir = tempfile::tempdir().unwrap();
        let none = |_: usize, _: usize| {};
        let error = evaluate_dataset(
            dir.path(),
            &RunOptions::default(),
            &none,
            &AtomicBool::new(false),
        )
        .unwrap_err();
        let message = error.to_string();
        assert!(
            message.contains("not a Structured3D dataset")
                && message.contains(&dir.path().display().to_string()),
            "{message}"
        );
        let options = small_rooms(160, 96, 95.0);
        generate_scene(1, 0, &options)
            .unwrap()
            .write(dir.path())
            .unwrap();
        let cancelled = evaluate_dataset(
            dir.path(),
            &RunOptions::default(),
            &none,
            &AtomicBool::new(true),
        );
        assert!(matches!(cancelled, Err(Error::Cancelled)), "{cancelled:?}");
    }
}
