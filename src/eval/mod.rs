//! Evaluation as the paper reports it: 3D plane precision/recall, reprojection metrics
//! (re-IoU, re-PE, re-EE, re-RMSE) and relative pose accuracy (RRA, RTA, mAA).
//!
//! - Ground truth is the room's planes that cover at least
//!   [`MIN_REGION_PIXELS`](crate::infer::oracle::MIN_REGION_PIXELS) pixels of some view at
//!   the network resolution.
//! - A predicted plane matches a ground-truth plane when the unoriented angle between
//!   them is below the angle threshold and their offsets (normals aligned) differ by less
//!   than the distance threshold; pairs are matched one to one, best (smallest
//!   normalised cost) first.
//! - Arbitrary-scale runs are mapped to metres by the mean ratio of ground-truth to
//!   predicted camera distances over all view pairs, in the frame of the view whose
//!   predicted pose is closest to identity (REFERENCE.md); with given poses the frames
//!   agree already.
//! - Reprojection metrics are computed per view at the network resolution, the layout
//!   drawn with the run's camera: regions are matched greedily by IoU (≥ 0.3, one to one);
//!   re-IoU pools the matched intersections over the matched unions plus the unmatched
//!   regions' areas; re-PE = 1 − the fraction of ground-truth-labelled pixels whose
//!   predicted region is matched to their label; re-EE is half the symmetric chamfer
//!   distance between the two 1-pixel edge maps, ignoring a border of 10 photo pixels,
//!   reported in photo pixels; re-RMSE is the true-depth RMSE in metres (both depths
//!   clipped at 50 m) over pixels where both have a depth.

pub mod dataset;
pub mod extent;
mod matching;
pub mod openings;
pub mod report;
mod reprojection;

pub use matching::*;
pub use openings::{
    OPENING_MIN_OVERLAP, OpeningScore, PredictedOpening, predicted_openings, score_openings,
    truth_openings_in_run,
};

use reprojection::view_metrics;

use serde::Serialize;

use crate::geom::{Plane, Pose};
use crate::infer::oracle::{MIN_REGION_PIXELS, Oracle, OracleView};
use crate::model::OracleOptions;
use crate::model::RoomInput;
use crate::pipeline::RunOutput;
use crate::{Error, Result};

/// The paper's plane matching thresholds, by name: a predicted plane matches a
/// ground-truth plane when the angle between them is under the threshold's degrees and
/// their offsets differ by less than its metres.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlaneThreshold {
    /// 5° and 0.10 m.
    Deg5M010,
    /// 10° and 0.15 m: the headline figure (docs/evaluation.md), as in the paper.
    Deg10M015,
    /// 15° and 0.20 m.
    Deg15M020,
    /// 30° and 0.40 m.
    Deg30M040,
}

impl PlaneThreshold {
    /// Every threshold, strictest first (the order of [`TruePositives`] and the reports).
    pub const ALL: [PlaneThreshold; 4] = [
        PlaneThreshold::Deg5M010,
        PlaneThreshold::Deg10M015,
        PlaneThreshold::Deg15M020,
        PlaneThreshold::Deg30M040,
    ];

    /// The threshold of the headline figures, of the missed and unmatched planes, and of
    /// the walls whose extent is scored.
    pub const HEADLINE: PlaneThreshold = PlaneThreshold::Deg10M015;

    /// The largest angle of a match, degrees.
    pub fn angle_deg(self) -> f64 {
        match self {
            PlaneThreshold::Deg5M010 => 5.0,
            PlaneThreshold::Deg10M015 => 10.0,
            PlaneThreshold::Deg15M020 => 15.0,
            PlaneThreshold::Deg30M040 => 30.0,
        }
    }

    /// The largest offset difference of a match, metres.
    pub fn distance_m(self) -> f64 {
        match self {
            PlaneThreshold::Deg5M010 => 0.10,
            PlaneThreshold::Deg10M015 => 0.15,
            PlaneThreshold::Deg15M020 => 0.20,
            PlaneThreshold::Deg30M040 => 0.40,
        }
    }

    /// Its key in the reports' JSON and tables: `10deg_0.15m`.
    pub fn key(self) -> &'static str {
        match self {
            PlaneThreshold::Deg5M010 => "5deg_0.10m",
            PlaneThreshold::Deg10M015 => "10deg_0.15m",
            PlaneThreshold::Deg15M020 => "15deg_0.20m",
            PlaneThreshold::Deg30M040 => "30deg_0.40m",
        }
    }
}

/// Planes matched one to one at each [`PlaneThreshold`] (in JSON, an array in the order
/// of [`PlaneThreshold::ALL`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct TruePositives(pub [usize; 4]);

impl TruePositives {
    /// The count at each threshold, from `count`.
    pub fn counted(count: impl FnMut(PlaneThreshold) -> usize) -> TruePositives {
        TruePositives(PlaneThreshold::ALL.map(count))
    }

    /// The count at `threshold`.
    pub fn at(&self, threshold: PlaneThreshold) -> usize {
        self.0[threshold as usize]
    }
}

/// One view's reprojection metrics, the layout drawn with the run's camera against the
/// ground truth's labels and depth; NaN where one cannot be measured (in JSON `null`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewMetrics {
    /// re-IoU: matched intersections over matched unions plus the unmatched regions, 0–1.
    pub re_iou: f64,
    /// re-PE: the fraction of labelled pixels whose region is not matched to their label.
    pub re_pe: f64,
    /// re-EE: half the symmetric chamfer distance of the edge maps, photo pixels.
    pub re_ee_px: f64,
    /// re-RMSE: the depth error where both have a depth, metres.
    pub re_rmse_m: f64,
}

impl ViewMetrics {
    /// The reports' names of the four, in the order of [`ViewMetrics::values`].
    pub const NAMES: [&'static str; 4] = ["re_iou", "re_pe", "re_ee", "re_rmse"];

    /// re-IoU, re-PE, re-EE, re-RMSE.
    pub fn values(&self) -> [f64; 4] {
        [self.re_iou, self.re_pe, self.re_ee_px, self.re_rmse_m]
    }

    /// The metrics from [`ViewMetrics::values`]' order.
    pub fn from_values([re_iou, re_pe, re_ee_px, re_rmse_m]: [f64; 4]) -> ViewMetrics {
        ViewMetrics {
            re_iou,
            re_pe,
            re_ee_px,
            re_rmse_m,
        }
    }
}

/// Relative pose errors of one view pair.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct PairPoseError {
    /// Relative rotation error, degrees.
    pub rotation_deg: f64,
    /// Angle between relative translation directions, degrees.
    pub translation_deg: f64,
}

/// Metrics of one room (also in a shard's partial report, where NaN view metrics are
/// written as `null`).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct RoomMetrics {
    /// Room name.
    pub room: String,
    /// Ground-truth planes visible in some view.
    pub gt_planes: usize,
    /// Predicted planes.
    pub predicted_planes: usize,
    /// True positives at each [`PlaneThreshold`].
    pub true_positives: TruePositives,
    /// Per view: re-IoU, re-PE, re-EE (photo px), re-RMSE (m); in JSON each view is the
    /// array of the four.
    #[serde(with = "nan_as_null")]
    pub views: Vec<ViewMetrics>,
    /// Per view pair, when poses were estimated.
    pub pose_errors: Option<Vec<PairPoseError>>,
    /// For every wall matched at 10°/0.15 m whose annotated corners are known: the
    /// bird's-eye distances of its two ends to them, metres ([`extent`]).
    pub wall_end_errors_m: Vec<f64>,
    /// Bird's-eye IoU of the layout's floor polygon with the annotated footprint; `None`
    /// when the annotation's walls do not close into one.
    pub footprint_iou: Option<f64>,
    /// The visible ground-truth planes no layout plane matches at 10°/0.15 m, as
    /// `(annotation plane id, kind)`: the walls a run lost.
    #[serde(default)]
    pub missed_planes: Vec<(u32, crate::model::PlaneKind)>,
    /// The layout planes (indices into its `planes`) that match no visible ground-truth
    /// plane at 10°/0.15 m: the planes a run invented or put in the wrong place.
    #[serde(default)]
    pub unmatched_planes: Vec<usize>,
    /// The layout's doors and windows against the annotated ones (none predicted unless
    /// placed by edits, or from the annotation with `openings_from_annotation`).
    #[serde(default)]
    pub openings: OpeningScore,
}

/// A view metric that is NaN (not measurable) is `null` in JSON and NaN again when read.
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::ViewMetrics;

    pub fn serialize<S: Serializer>(views: &[ViewMetrics], s: S) -> Result<S::Ok, S::Error> {
        let out: Vec<[Option<f64>; 4]> = views
            .iter()
            .map(|v| v.values().map(|x| x.is_finite().then_some(x)))
            .collect();
        out.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<ViewMetrics>, D::Error> {
        let read: Vec<[Option<f64>; 4]> = Vec::deserialize(d)?;
        Ok(read
            .into_iter()
            .map(|v| ViewMetrics::from_values(v.map(|x| x.unwrap_or(f64::NAN))))
            .collect())
    }
}

/// The run's re-rendered ground truth when it has one, else rendered here.
fn run_truth_views<'a>(
    room: &RoomInput,
    output: &'a RunOutput,
) -> Result<std::borrow::Cow<'a, [OracleView]>> {
    Ok(match &output.ground_truth {
        Some(views) => std::borrow::Cow::Borrowed(views.as_slice()),
        None => std::borrow::Cow::Owned(Oracle::new(room, OracleOptions::exact(0))?.views),
    })
}

/// Evaluates one room's run against its ground truth.
pub fn evaluate_room(
    room: &RoomInput,
    output: &RunOutput,
    poses_given: bool,
) -> Result<RoomMetrics> {
    let truth_views = run_truth_views(room, output)?;
    let truth_views: &[OracleView] = &truth_views;
    let layout_planes: Vec<Plane> = output.layout.planes.iter().map(|p| p.plane).collect();
    let compared = compare_planes(
        room,
        truth_views,
        &layout_planes,
        &output.scene.world_from_cam,
        poses_given,
    )?;
    let true_positives = compared.true_positives();
    let (angle, distance) = (
        PlaneThreshold::HEADLINE.angle_deg(),
        PlaneThreshold::HEADLINE.distance_m(),
    );
    let matched: Vec<(usize, u32)> =
        plane_matches(&compared.predicted, &compared.gt_planes, angle, distance)
            .into_iter()
            .map(|(p, g)| (p, compared.gt_visible[g].id))
            .collect();
    let missed_planes = compared
        .gt_visible
        .iter()
        .filter(|p| !matched.iter().any(|&(_, id)| id == p.id))
        .map(|p| (p.id, p.kind))
        .collect();
    let unmatched_planes = compared
        .counted
        .iter()
        .copied()
        .filter(|&k| !matched.iter().any(|&(p, _)| p == k))
        .collect();
    let (gt_from_pred, scale) = (compared.gt_from_pred, compared.scale);
    let candidates: Vec<(usize, u32)> =
        plane_candidates(&compared.predicted, &compared.gt_planes, angle, distance)
            .into_iter()
            .map(|(_, p, g)| (p, compared.gt_visible[g].id))
            .collect();
    let (wall_end_errors_m, footprint_iou) = extent::room_extent(
        &output.layout,
        compared.gt,
        &candidates,
        &gt_from_pred,
        scale,
    );
    let views = truth_views
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let photo_scale = view.intrinsics.width as f64
                / room.views[v]
                    .intrinsics
                    .map_or(view.intrinsics.width as f64, |k| k.width as f64);
            view_metrics(
                view,
                &output.layout,
                &output.scene.world_from_cam[v],
                &output.scene.intrinsics[v],
                scale,
                photo_scale,
            )
        })
        .collect();
    let (shown, unshown) = openings::shown_and_unshown(truth_views, &compared.gt.openings);
    let openings = score_openings(
        &compared.gt.planes,
        &shown,
        &unshown,
        &predicted_openings(&output.layout),
        &gt_from_pred,
        scale,
    );
    Ok(RoomMetrics {
        openings,
        room: room.name.clone(),
        gt_planes: compared.gt_planes.len(),
        predicted_planes: compared.counted.len(),
        true_positives,
        views,
        pose_errors: (!poses_given).then(|| {
            let true_poses: Vec<Pose> = truth_views.iter().map(|v| v.world_from_cam).collect();
            pose_errors(&output.scene.world_from_cam, &true_poses)
        }),
        wall_end_errors_m,
        footprint_iou,
        missed_planes,
        unmatched_planes,
    })
}

/// One room of a capture of several, scored against its own ground truth.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoomScore {
    /// The ground-truth room (its id).
    pub truth_room: String,
    /// The run's room matched to it (index into [`RunOutput::rooms`]): the one most of
    /// whose views were taken there; `None` when no run room was (then nothing is found).
    pub run_room: Option<usize>,
    /// The run room's views, ascending.
    pub views: Vec<usize>,
    /// Its planes against the ground-truth room's visible ones ([`score_planes`]).
    pub score: PlaneScore,
}

/// Scores every room of a run over a flat's photos against its own ground truth: each
/// run room is matched to the ground-truth room where most of its views were taken, and
/// its layout's planes are scored against that room's visible planes alone. The run is
/// one reconstruction, so its world is mapped to the ground truth's once, with the
/// similarity fitted to all its cameras ([`gt_from_prediction_all_cameras`]). A ground-truth room no run room matches counts with nothing found; when two
/// run rooms match one ground-truth room, the one with more views counts.
pub fn evaluate_rooms(
    room: &RoomInput,
    output: &RunOutput,
    poses_given: bool,
) -> Result<Vec<RoomScore>> {
    let truth = room
        .ground_truth
        .as_ref()
        .ok_or_else(|| Error::Invalid(format!("eval: room {} has no ground truth", room.name)))?;
    let room_of_view = room.truth_room_of_views();
    let runs = output.rooms();
    // Per ground-truth room, the run room with most views there.
    let mut best: std::collections::BTreeMap<&str, (usize, usize)> = Default::default();
    for (k, (views, _, _)) in runs.iter().enumerate() {
        let mut votes: std::collections::BTreeMap<&str, usize> = Default::default();
        for &v in views.iter() {
            if let Some(Some(id)) = room_of_view.get(v) {
                *votes.entry(id).or_default() += 1;
            }
        }
        if let Some((id, count)) = votes
            .into_iter()
            .max_by_key(|&(id, n)| (n, std::cmp::Reverse(id)))
            && best.get(id).is_none_or(|&(_, n)| count > n)
        {
            best.insert(id, (k, count));
        }
    }
    let truth_views = run_truth_views(room, output)?;
    let truth_views: &[OracleView] = &truth_views;
    let true_poses: Vec<Pose> = truth_views.iter().map(|v| v.world_from_cam).collect();
    let (gt_from_pred, scale) =
        gt_from_prediction_all_cameras(&output.scene.world_from_cam, &true_poses, poses_given)?;
    let mut scores = Vec::with_capacity(truth.rooms.len());
    for truth_room in &truth.rooms {
        let in_room: Vec<OracleView> = truth_views
            .iter()
            .zip(&room_of_view)
            .filter(|(_, id)| **id == Some(truth_room.id.as_str()))
            .map(|(v, _)| v.clone())
            .collect();
        if in_room.is_empty() {
            continue;
        }
        let visible = visible_plane_ids(&in_room);
        let in_truth_room: Vec<crate::model::RoomPlane> = truth
            .planes
            .iter()
            .filter(|p| truth_room.plane_ids.contains(&p.id))
            .cloned()
            .collect();
        let slivers = sliver_planes(&in_truth_room, &in_room);
        let gt_planes: Vec<Plane> = truth
            .planes
            .iter()
            .filter(|p| truth_room.plane_ids.contains(&p.id) && visible.contains(&p.id))
            .map(|p| p.plane)
            .collect();
        let (truth_openings, unshown_openings) = openings::shown_and_unshown(
            &in_room,
            &truth
                .openings
                .iter()
                .filter(|o| truth_room.plane_ids.contains(&o.wall))
                .copied()
                .collect::<Vec<_>>(),
        );
        let mut openings = OpeningScore::default();
        let (run_room, views, predicted) = match best.get(truth_room.id.as_str()) {
            Some(&(k, _)) => {
                let (views, _, layout) = runs[k];
                let predicted: Vec<Plane> = layout
                    .planes
                    .iter()
                    .map(|p| plane_to_gt(&p.plane, &gt_from_pred, scale))
                    .collect();
                let counted: Vec<Plane> = counted_predictions(&predicted, &gt_planes, &slivers)
                    .into_iter()
                    .map(|k| predicted[k])
                    .collect();
                openings = score_openings(
                    &in_truth_room,
                    &truth_openings,
                    &unshown_openings,
                    &openings::predicted_openings(layout),
                    &gt_from_pred,
                    scale,
                );
                (Some(k), views.to_vec(), counted)
            }
            None => (None, Vec::new(), Vec::new()),
        };
        scores.push(RoomScore {
            truth_room: truth_room.id.clone(),
            run_room,
            views,
            score: PlaneScore {
                gt_planes: gt_planes.len(),
                predicted_planes: predicted.len(),
                true_positives: TruePositives::counted(|t| {
                    count_plane_matches(&predicted, &gt_planes, t.angle_deg(), t.distance_m())
                }),
                openings: if run_room.is_some() {
                    openings
                } else {
                    OpeningScore {
                        gt_openings: truth_openings.len(),
                        ..OpeningScore::default()
                    }
                },
            },
        });
    }
    Ok(scores)
}

/// Mean of the finite values (NaN when there are none), for reports.
pub fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn plane_matching_is_one_to_one_and_unoriented() {
        let truth = vec![
            Plane::new(DVec3::X, -2.0).unwrap(),
            Plane::new(DVec3::Z, 0.0).unwrap(),
        ];
        // A flipped copy of the first, a slightly off floor, and a duplicate.
        let predicted = vec![
            truth[0].flipped(),
            Plane::new(DVec3::new(0.0, 0.1, 1.0), 0.05).unwrap(),
            truth[0],
        ];
        assert_eq!(count_plane_matches(&predicted, &truth, 10.0, 0.15), 2);
        assert_eq!(count_plane_matches(&predicted, &truth, 5.0, 0.01), 1);
    }

    #[test]
    fn pose_accuracy_by_hand() {
        let errors = [
            PairPoseError {
                rotation_deg: 0.5,
                translation_deg: 2.0,
            },
            PairPoseError {
                rotation_deg: 20.0,
                translation_deg: 1.0,
            },
        ];
        let (rra, rta, maa) = pose_accuracy(&errors);
        assert_eq!((rra, rta), (0.5, 1.0));
        // max(rot, trans): pair 1 is 2° (counts for thresholds 3..=30: 28 of 30), pair 2
        // is 20° (21..=30: 10 of 30).
        assert!((maa - 38.0 / 60.0).abs() < 1e-12);
    }
}
