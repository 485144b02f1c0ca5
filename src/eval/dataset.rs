//! A whole Structured3D-format dataset evaluated: every room run through the pipeline
//! and scored (rooms in parallel), rooms that fail or cannot be read counted with their
//! reason, everything pooled into one [`Report`]. The CLI's `eval`, the app and any
//! driver call this; it reads the rooms' files, the stages it calls do no I/O.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::report::{FailedRoom, Report, RoomOutcome, pool};
use super::{evaluate_room, ground_truth_plane_count};
use crate::io::structured3d::{find_rooms, read_room, split_multiview};
use crate::model::{PoseSource, RunOptions};
use crate::pipeline::{RunOutput, run as run_pipeline};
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
        self.to_json_with(
            &dataset.display().to_string(),
            options_json(options, self.poses_given),
            seconds,
        )
    }

    /// [`Self::to_json`] with the dataset's name and the options already as JSON (a
    /// merge of partial reports has them from the parts).
    pub fn to_json_with(
        &self,
        dataset: &str,
        options: serde_json::Value,
        seconds: f64,
    ) -> Result<serde_json::Value> {
        let mut report = serde_json::to_value(&self.report)
            .map_err(|e| Error::Invalid(format!("serialising the report: {e}")))?;
        report["dataset"] = json!(dataset);
        report["seconds"] = json!(seconds);
        report["options"] = options;
        Ok(report)
    }
}

/// Every `count`-th room of a dataset, from room `index` (`--shard K/N`: `index` K of
/// `count` N, 0 ≤ K < N), counted over the dataset's rooms in the order an unsharded
/// evaluation takes them (skipped rooms first, then the rest in order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 0 ≤ K < N.
    fn from_str(text: &str) -> std::result::Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("a shard is K/N (like 0/8), not {text:?}"))?;
        let parse = |t: &str, what: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("shard {text:?}: {what} {t:?} is not a whole number"))
        };
        let (index, count) = (parse(k, "K")?, parse(n, "N")?);
        if count == 0 || index >= count {
            return Err(format!(
                "shard {text:?}: K must be in 0..N (0 ≤ K < N, and N ≥ 1)"
            ));
        }
        Ok(Shard { index, count })
    }
}

/// One shard's evaluation as written by `eval --shard K/N --json`: every room's outcome
/// with its place in the unsharded order, so that [`merge_partials`] pools the shards
/// exactly as one evaluation would.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartialReport {
    /// Always `"roomlayout partial eval"`.
    pub kind: String,
    /// The dataset as given.
    pub dataset: String,
    /// Which shard.
    pub shard: Shard,
    /// Rooms in the whole dataset (skipped ones included).
    pub rooms_total: usize,
    /// Whether the cameras were given.
    pub poses_given: bool,
    /// The options that matter for the figures (as in the report).
    pub options: serde_json::Value,
    /// Seconds this shard took.
    pub seconds: f64,
    /// `(place in the unsharded order, outcome)` for each room of the shard.
    pub outcomes: Vec<(usize, RoomOutcome)>,
}

/// The `kind` of a partial report file.
pub const PARTIAL_KIND: &str = "roomlayout partial eval";

/// The options of a report, as `to_json` writes them.
fn options_json(options: &RunOptions, poses_given: bool) -> serde_json::Value {
    json!({
        "noise": options.oracle.noise,
        "noise_profile": options.oracle.profile,
        "oracle_errors": options.oracle.overrides,
        "seed": options.oracle.seed,
        "detector": options.detector,
        "poses": if poses_given { "gt" } else { "align" },
        "merge": format!("{:?}", options.merge).to_lowercase(),
    })
}

/// Evaluates the rooms of one shard of `dataset` (see [`evaluate_dataset`]).
pub fn evaluate_shard(
    dataset: &Path,
    options: &RunOptions,
    shard: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
    seconds: &dyn Fn() -> f64,
) -> Result<PartialReport> {
    let evaluation = evaluate_rooms(dataset, options, Some(shard), progress, cancel)?;
    Ok(PartialReport {
        kind: PARTIAL_KIND.into(),
        dataset: dataset.display().to_string(),
        shard,
        rooms_total: evaluation.rooms_total,
        poses_given: evaluation.poses_given,
        options: options_json(options, evaluation.poses_given),
        seconds: seconds(),
        outcomes: evaluation.placed,
    })
}

/// Pools partial reports into the evaluation one unsharded run gives: the same rooms in
/// the same order, pooled by the same code. The parts must be of one dataset and one set
/// of options, and hold every room exactly once (a shard missing or given twice is the
/// error, naming it).
pub fn merge_partials(parts: &[(std::path::PathBuf, PartialReport)]) -> Result<DatasetEvaluation> {
    let Some((first_path, first)) = parts.first() else {
        return Err(Error::Invalid(
            "eval --merge-shards: no partial reports given".into(),
        ));
    };
    let mut placed: Vec<Option<RoomOutcome>> = vec![None; first.rooms_total];
    let mut shards = std::collections::BTreeSet::new();
    for (path, part) in parts {
        let name = path.display();
        if part.kind != PARTIAL_KIND {
            return Err(Error::format(
                path,
                format!(
                    "is not a partial eval report (kind {:?}, expected {PARTIAL_KIND:?})",
                    part.kind
                ),
            ));
        }
        if (
            part.dataset.as_str(),
            part.rooms_total,
            part.poses_given,
            &part.options,
        ) != (
            first.dataset.as_str(),
            first.rooms_total,
            first.poses_given,
            &first.options,
        ) {
            return Err(Error::Invalid(format!(
                "eval --merge-shards: {name} is of dataset {} ({} rooms) with options {}, but {} is of {} ({} rooms) with {}",
                part.dataset,
                part.rooms_total,
                part.options,
                first_path.display(),
                first.dataset,
                first.rooms_total,
                first.options
            )));
        }
        if part.shard.count != first.shard.count || !shards.insert(part.shard.index) {
            return Err(Error::Invalid(format!(
                "eval --merge-shards: {name} is shard {}/{}, which is given twice or does not fit shards of {}",
                part.shard.index, part.shard.count, first.shard.count
            )));
        }
        for (place, outcome) in &part.outcomes {
            let slot = placed.get_mut(*place).ok_or_else(|| {
                Error::format(
                    path,
                    format!("names room {place} of a dataset of {}", part.rooms_total),
                )
            })?;
            if slot.replace(outcome.clone()).is_some() {
                return Err(Error::format(path, format!("holds room {place} again")));
            }
        }
    }
    let missing: Vec<usize> = (0..first.shard.count)
        .filter(|k| !shards.contains(k))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Invalid(format!(
            "eval --merge-shards: shard(s) {missing:?} of {} are missing",
            first.shard.count
        )));
    }
    let outcomes = placed
        .into_iter()
        .enumerate()
        .map(|(i, o)| {
            o.ok_or_else(|| Error::Invalid(format!("eval --merge-shards: no shard holds room {i}")))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(DatasetEvaluation {
        report: pool(&outcomes, first.poses_given),
        outcomes,
        poses_given: first.poses_given,
    })
}

/// Every room's outcome with its place in the unsharded order.
struct Evaluated {
    placed: Vec<(usize, RoomOutcome)>,
    rooms_total: usize,
    poses_given: bool,
}

/// `output` with the room's annotated openings put in its layout's walls when `options`
/// ask for it (`openings_from_annotation`), or every opening its sensor depth suggests
/// (`openings_from_depth`), else as it is.
fn with_annotated_openings(
    room: &crate::model::RoomInput,
    mut output: RunOutput,
    options: &RunOptions,
    poses_given: bool,
) -> Result<RunOutput> {
    let offered = if options.openings_from_annotation {
        super::openings::annotated_opening_edits(room, &output, poses_given)?
    } else if options.openings_from_depth {
        let depths = crate::edit::suggest_openings::view_depths(room)?;
        crate::edit::suggest_openings::suggest_openings(&output.layout, &output.views, &depths)
            .into_iter()
            .map(|s| crate::model::Edit::AddOpening { opening: s.opening })
            .collect()
    } else {
        return Ok(output);
    };
    // One at a time: an opening the layout's wall cannot hold (its sill over the layout's
    // ceiling) is refused alone and counts as missed, instead of failing the room.
    let mut kept = Vec::new();
    for edit in offered {
        kept.push(edit);
        if crate::pipeline::edited_run(&output, &kept, &mut None).is_err() {
            kept.pop();
        }
    }
    let (clusters, layout) = crate::pipeline::edited_run(&output, &kept, &mut None)?;
    output.clusters = clusters;
    output.layout = layout;
    Ok(output)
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
    let evaluated = evaluate_rooms(dataset, options, None, progress, cancel)?;
    let outcomes: Vec<RoomOutcome> = evaluated.placed.into_iter().map(|(_, o)| o).collect();
    Ok(DatasetEvaluation {
        report: pool(&outcomes, evaluated.poses_given),
        outcomes,
        poses_given: evaluated.poses_given,
    })
}

/// The rooms of `dataset` (of one shard, when given) run and scored, each with its place
/// in the unsharded order: skipped rooms first, then the dataset's rooms in order.
fn evaluate_rooms(
    dataset: &Path,
    options: &RunOptions,
    shard: Option<Shard>,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Evaluated> {
    let (rooms, skipped) = split_multiview(find_rooms(dataset)?);
    if rooms.is_empty() && skipped.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: no rooms found",
            dataset.display()
        )));
    }
    let rooms_total = skipped.len() + rooms.len();
    let mine = |place: usize| shard.is_none_or(|s| place % s.count == s.index);
    let poses_given = options.poses == PoseSource::GroundTruth;
    let mut placed: Vec<(usize, RoomOutcome)> = skipped
        .iter()
        .enumerate()
        .filter(|(place, _)| mine(*place))
        .map(|(place, s)| {
            // A room with one view still has ground truth: it counts in the pooled
            // recall with nothing found (none when it cannot be read: no views at all).
            let room = read_room(&s.location).ok();
            (
                place,
                RoomOutcome::Failed(FailedRoom {
                    room: s.location.name(),
                    reason: s.reason.clone(),
                    gt_planes: room.as_ref().and_then(|r| ground_truth_plane_count(r).ok()),
                    views: room.as_ref().map(|r| r.views.len()),
                }),
            )
        })
        .collect();
    let todo: Vec<(usize, &_)> = rooms
        .iter()
        .enumerate()
        .map(|(i, r)| (skipped.len() + i, r))
        .filter(|(place, _)| mine(*place))
        .collect();
    let done = AtomicUsize::new(0);
    let evaluated: Vec<(usize, RoomOutcome)> = todo
        .par_iter()
        .map(|&(place, location)| {
            let outcome = match read_room(location) {
                Err(e) => RoomOutcome::Failed(FailedRoom {
                    room: location.name(),
                    reason: e.to_string(),
                    gt_planes: None,
                    views: None,
                }),
                Ok(room) => match run_pipeline(&room, options, &|_, _| {}, cancel)
                    .and_then(|output| with_annotated_openings(&room, output, options, poses_given))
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
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, todo.len());
            (place, outcome)
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    placed.extend(evaluated);
    Ok(Evaluated {
        placed,
        rooms_total,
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

    /// `count` small rooms of seed `seed` written under `dir`, scene `broken`'s annotation
    /// made no JSON.
    fn write_rooms(dir: &Path, seed: u64, count: usize, options: &SynthOptions, broken: usize) {
        for index in 0..count {
            generate_scene(seed, index, options)
                .unwrap()
                .write(dir)
                .unwrap();
        }
        let mut scenes: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        scenes.sort();
        std::fs::write(scenes[broken].join("annotation_3d.json"), "not json").unwrap();
    }

    /// Two small synthetic rooms and one room whose only view is broken: two rooms
    /// evaluated, the broken one counted as failed with its reason, progress per room.
    #[test]
    fn every_room_is_evaluated_or_counted_with_its_reason() {
        let dir = tempfile::tempdir().unwrap();
        // The third scene broken: its annotation is no JSON.
        write_rooms(dir.path(), 7, 3, &small_rooms(320, 180, 190.0), 2);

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

    /// 20 rooms (one broken) evaluated whole, and as 3 shards written to JSON, read back
    /// and merged: the merged report equals the unsharded one key by key (seconds aside);
    /// a shard missing, given twice or of other options is refused by name.
    #[test]
    fn sharded_and_merged_equals_unsharded_on_20_rooms() {
        let dir = tempfile::tempdir().unwrap();
        write_rooms(dir.path(), 11, 20, &small_rooms(160, 90, 95.0), 5);
        // The oracle at its default (realistic) noise: NaN view metrics and failures too.
        let run = RunOptions::default();
        let none = |_: usize, _: usize| {};
        let cancel = AtomicBool::new(false);
        let whole = evaluate_dataset(dir.path(), &run, &none, &cancel).unwrap();
        assert_eq!(whole.outcomes.len(), 20);
        let parts: Vec<(std::path::PathBuf, PartialReport)> = (0..3)
            .map(|k| {
                let shard = Shard { index: k, count: 3 };
                let part =
                    evaluate_shard(dir.path(), &run, shard, &none, &cancel, &|| 1.0).unwrap();
                assert_eq!(part.outcomes.len(), if k < 2 { 7 } else { 6 });
                // Through its file, as a cluster's tasks hand it on.
                let path = dir.path().join(format!("part_{k}.json"));
                let bytes = serde_json::to_vec(&part).unwrap();
                (path.clone(), crate::io::parse_json(&path, &bytes).unwrap())
            })
            .collect();
        let merged = merge_partials(&parts).unwrap();
        let name = dir.path().display().to_string();
        let json = |e: &DatasetEvaluation| {
            e.to_json_with(&name, options_json(&run, e.poses_given), 0.0)
                .unwrap()
        };
        assert_eq!(
            json(&merged),
            json(&whole),
            "merged equals unsharded, key by key"
        );
        let outcomes = |e: &DatasetEvaluation| serde_json::to_value(&e.outcomes).unwrap();
        assert_eq!(outcomes(&merged), outcomes(&whole));
        assert_eq!(
            merged.report.rooms_failed.len(),
            whole.report.rooms_failed.len()
        );
        assert!(
            whole
                .report
                .rooms_failed
                .iter()
                .any(|f| f.reason.contains("annotation_3d.json"))
        );
        // A shard missing, twice, or with other options: refused.
        let e = merge_partials(&parts[..2]).unwrap_err().to_string();
        assert!(e.contains("shard(s) [2] of 3 are missing"), "{e}");
        let twice = vec![parts[0].clone(), parts[1].clone(), parts[1].clone()];
        let e = merge_partials(&twice).unwrap_err().to_string();
        assert!(
            e.contains("part_1.json is shard 1/3, which is given twice"),
            "{e}"
        );
        let mut other = parts.clone();
        other[2].1.options["seed"] = json!(99);
        let e = merge_partials(&other).unwrap_err().to_string();
        assert!(
            e.contains("part_2.json is of dataset") && e.contains("with options"),
            "{e}"
        );
        // K/N parsing.
        assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
        for bad in ["5/5", "1/0", "x/3", "3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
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
