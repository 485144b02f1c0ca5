//! Pooling rooms into one report, counting what could not be measured: a room that failed
//! counts in the pooled precision and recall with nothing found (the figures over the
//! evaluated rooms alone are kept beside, labelled); view metrics that came out NaN are
//! counted per metric instead of silently skipped.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{
    PairPoseError, PlaneThreshold, RoomMetrics, TruePositives, ViewMetrics, pose_accuracy,
};

/// A room that could not be evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct FailedRoom {
    /// Room name.
    pub room: String,
    /// Why it has no metrics (unreadable, fewer than two views, a failed run).
    pub reason: String,
    /// Its visible ground-truth planes, when the room could be read.
    pub gt_planes: Option<usize>,
    /// Its view count, when the room could be read.
    pub views: Option<usize>,
}

/// What one room gave.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum RoomOutcome {
    /// Run and scored.
    Evaluated(RoomMetrics),
    /// Could not be run or scored.
    Failed(FailedRoom),
}

/// Mean, median, 90th percentile and count of a set of values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Mean (null when there is no value).
    pub mean: Option<f64>,
    /// Median (null when there is no value).
    pub median: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// How many values.
    pub count: usize,
}

impl Summary {
    /// Summary of the finite `values` (the caller counts any others).
    pub fn of(values: &[f64]) -> Summary {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| (!v.is_empty()).then(|| v[((v.len() - 1) as f64 * q).round() as usize]);
        Summary {
            mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
            median: at(0.5),
            p90: at(0.9),
            count: v.len(),
        }
    }
}

/// The pooled figures of a set of rooms.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Rooms run and scored.
    pub rooms: usize,
    /// Rooms that failed, with the reason.
    pub rooms_failed: Vec<FailedRoom>,
    /// Failed rooms whose ground truth could not be read (not in the recall's denominator).
    pub rooms_failed_unknown_gt: usize,
    /// Plane precision per threshold key, failed rooms counted with nothing found.
    pub plane_precision: BTreeMap<String, f64>,
    /// Plane recall per threshold key, failed rooms counted with nothing found.
    pub plane_recall: BTreeMap<String, f64>,
    /// Plane precision over the evaluated rooms alone.
    pub plane_precision_evaluated_only: BTreeMap<String, f64>,
    /// Plane recall over the evaluated rooms alone.
    pub plane_recall_evaluated_only: BTreeMap<String, f64>,
    /// Mean re-IoU over the views where it is a number.
    pub re_iou: f64,
    /// Mean re-PE.
    pub re_pe: f64,
    /// Mean re-EE, photo pixels.
    pub re_ee: f64,
    /// Mean re-RMSE, metres.
    pub re_rmse: f64,
    /// Views scored.
    pub views_evaluated: usize,
    /// Per view metric (`re_iou`, `re_pe`, `re_ee`, `re_rmse`), how many views gave NaN.
    pub nan_views: BTreeMap<String, usize>,
    /// Bird's-eye distance of each matched wall's ends to the annotated corners, metres.
    pub wall_end_error_m: Summary,
    /// Bird's-eye footprint IoU per room.
    pub footprint_iou: Summary,
    /// Evaluated rooms whose annotation gives no closed footprint.
    pub rooms_without_footprint: usize,
    /// RRA@15 over all view pairs (a failed room's pairs count as wrong); null with given poses.
    pub rra15: Option<f64>,
    /// RTA@15, likewise.
    pub rta15: Option<f64>,
    /// mAA@30, likewise.
    pub maa30: Option<f64>,
    /// View pairs of failed rooms counted as wrong in the pose figures.
    pub pose_pairs_failed: usize,
    /// Each evaluated room's own counts and extent figures.
    pub per_room: Vec<RoomSummary>,
    /// Doors and windows, pooled over the evaluated rooms.
    pub openings: crate::eval::OpeningScore,
    /// `openings`' precision (matched over predicted).
    pub opening_precision: f64,
    /// `openings`' recall (matched over annotated).
    pub opening_recall: f64,
}

/// One evaluated room in a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoomSummary {
    /// Room name.
    pub room: String,
    /// Ground-truth planes visible in some view.
    pub gt_planes: usize,
    /// Predicted planes.
    pub predicted_planes: usize,
    /// True positives at each [`PlaneThreshold`].
    pub true_positives: TruePositives,
    /// Mean bird's-eye end error of its matched walls, metres.
    pub wall_end_error_m: Option<f64>,
    /// Its footprint IoU.
    pub footprint_iou: Option<f64>,
    /// Ground-truth planes no layout plane matches at 10°/0.15 m: `(id, kind)`.
    pub missed_planes: Vec<(u32, crate::model::PlaneKind)>,
    /// Layout planes (indices) matching no ground-truth plane at 10°/0.15 m.
    pub unmatched_planes: Vec<usize>,
    /// Its doors and windows: annotated (shown), in the layout, matched.
    pub openings: crate::eval::OpeningScore,
}

/// Pools `outcomes`; `poses_given` leaves the pose figures out.
pub fn pool(outcomes: &[RoomOutcome], poses_given: bool) -> Report {
    let metrics: Vec<&RoomMetrics> = outcomes
        .iter()
        .filter_map(|o| match o {
            RoomOutcome::Evaluated(m) => Some(m),
            RoomOutcome::Failed(_) => None,
        })
        .collect();
    let failed: Vec<FailedRoom> = outcomes
        .iter()
        .filter_map(|o| match o {
            RoomOutcome::Failed(f) => Some(f.clone()),
            RoomOutcome::Evaluated(_) => None,
        })
        .collect();
    let predicted: usize = metrics.iter().map(|m| m.predicted_planes).sum();
    let truth: usize = metrics.iter().map(|m| m.gt_planes).sum();
    let failed_truth: usize = failed.iter().filter_map(|f| f.gt_planes).sum();
    let mut precision = BTreeMap::new();
    let mut recall = BTreeMap::new();
    let mut precision_only = BTreeMap::new();
    let mut recall_only = BTreeMap::new();
    for threshold in PlaneThreshold::ALL {
        let key = threshold.key();
        let tp = metrics
            .iter()
            .map(|m| m.true_positives.at(threshold))
            .sum::<usize>() as f64;
        let p = tp / predicted.max(1) as f64;
        precision.insert(key.to_string(), p);
        precision_only.insert(key.to_string(), p);
        recall.insert(key.to_string(), tp / (truth + failed_truth).max(1) as f64);
        recall_only.insert(key.to_string(), tp / truth.max(1) as f64);
    }
    let mut means = [0.0; 4];
    let mut nan_views = BTreeMap::new();
    for (i, name) in ViewMetrics::NAMES.iter().enumerate() {
        let values: Vec<f64> = metrics
            .iter()
            .flat_map(|m| m.views.iter().map(move |v| v.values()[i]))
            .collect();
        means[i] = super::mean(values.iter().copied());
        nan_views.insert(
            name.to_string(),
            values.iter().filter(|v| !v.is_finite()).count(),
        );
    }
    let end_errors: Vec<f64> = metrics
        .iter()
        .flat_map(|m| m.wall_end_errors_m.iter().copied())
        .collect();
    let footprints: Vec<f64> = metrics.iter().filter_map(|m| m.footprint_iou).collect();
    let pose_pairs_failed: usize = failed
        .iter()
        .filter_map(|f| f.views)
        .map(|n| n * n.saturating_sub(1) / 2)
        .sum();
    let (rra15, rta15, maa30) = if poses_given {
        (None, None, None)
    } else {
        let mut errors: Vec<PairPoseError> = metrics
            .iter()
            .flat_map(|m| m.pose_errors.clone().unwrap_or_default())
            .collect();
        errors.extend(std::iter::repeat_n(
            PairPoseError {
                rotation_deg: 180.0,
                translation_deg: 180.0,
            },
            pose_pairs_failed,
        ));
        let (a, b, c) = pose_accuracy(&errors);
        (Some(a), Some(b), Some(c))
    };
    let openings = metrics
        .iter()
        .fold(crate::eval::OpeningScore::default(), |pooled, m| {
            pooled.pooled(&m.openings)
        });
    Report {
        opening_precision: openings.precision(),
        opening_recall: openings.recall(),
        openings,
        rooms: metrics.len(),
        rooms_failed_unknown_gt: failed.iter().filter(|f| f.gt_planes.is_none()).count(),
        rooms_failed: failed,
        plane_precision: precision,
        plane_recall: recall,
        plane_precision_evaluated_only: precision_only,
        plane_recall_evaluated_only: recall_only,
        re_iou: means[0],
        re_pe: means[1],
        re_ee: means[2],
        re_rmse: means[3],
        views_evaluated: metrics.iter().map(|m| m.views.len()).sum(),
        nan_views,
        wall_end_error_m: Summary::of(&end_errors),
        footprint_iou: Summary::of(&footprints),
        rooms_without_footprint: metrics.iter().filter(|m| m.footprint_iou.is_none()).count(),
        rra15,
        rta15,
        maa30,
        pose_pairs_failed,
        per_room: metrics
            .iter()
            .map(|m| RoomSummary {
                room: m.room.clone(),
                gt_planes: m.gt_planes,
                predicted_planes: m.predicted_planes,
                true_positives: m.true_positives,
                wall_end_error_m: Summary::of(&m.wall_end_errors_m).mean,
                footprint_iou: m.footprint_iou,
                missed_planes: m.missed_planes.clone(),
                unmatched_planes: m.unmatched_planes.clone(),
                openings: m.openings.clone(),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room(
        name: &str,
        gt: usize,
        predicted: usize,
        tp: usize,
        views: Vec<[f64; 4]>,
    ) -> RoomOutcome {
        RoomOutcome::Evaluated(RoomMetrics {
            room: name.into(),
            gt_planes: gt,
            predicted_planes: predicted,
            true_positives: TruePositives([tp; 4]),
            views: views.into_iter().map(ViewMetrics::from_values).collect(),
            pose_errors: Some(vec![PairPoseError {
                rotation_deg: 1.0,
                translation_deg: 1.0,
            }]),
            wall_end_errors_m: vec![0.1, 0.3],
            footprint_iou: Some(0.8),
            missed_planes: Vec::new(),
            unmatched_planes: Vec::new(),
            openings: crate::eval::OpeningScore::default(),
        })
    }

    #[test]
    fn failed_rooms_count_with_nothing_found_and_nans_are_counted() {
        let outcomes = vec![
            room(
                "a",
                6,
                5,
                4,
                vec![[0.9, 0.1, 2.0, 0.3], [f64::NAN, 0.2, 4.0, f64::NAN]],
            ),
            RoomOutcome::Failed(FailedRoom {
                room: "b".into(),
                reason: "no wall".into(),
                gt_planes: Some(4),
                views: Some(3),
            }),
            RoomOutcome::Failed(FailedRoom {
                room: "c".into(),
                reason: "unreadable".into(),
                gt_planes: None,
                views: None,
            }),
        ];
        let r = pool(&outcomes, false);
        let key = "10deg_0.15m";
        assert_eq!(r.rooms, 1);
        assert_eq!(r.rooms_failed.len(), 2);
        assert_eq!(r.rooms_failed_unknown_gt, 1);
        assert!((r.plane_precision[key] - 0.8).abs() < 1e-12);
        assert!((r.plane_recall[key] - 0.4).abs() < 1e-12, "4 of 6 + 4");
        assert!((r.plane_recall_evaluated_only[key] - 4.0 / 6.0).abs() < 1e-12);
        assert_eq!(r.nan_views["re_iou"], 1);
        assert_eq!(r.nan_views["re_rmse"], 1);
        assert_eq!(r.nan_views["re_pe"], 0);
        assert!((r.re_iou - 0.9).abs() < 1e-12);
        assert_eq!(r.views_evaluated, 2);
        // 1 good pair + 3 pairs of the failed 3-view room.
        assert_eq!(r.pose_pairs_failed, 3);
        assert!((r.rra15.unwrap() - 0.25).abs() < 1e-12);
        assert_eq!(r.wall_end_error_m.count, 2);
        assert!((r.wall_end_error_m.mean.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(r.footprint_iou.count, 1);
        assert!(pool(&outcomes, true).rra15.is_none());
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["rooms_failed"][0]["gt_planes"], 4);
        assert!(json["plane_recall_evaluated_only"][key].is_number());
    }

    #[test]
    fn summary_by_hand() {
        let s = Summary::of(&[3.0, 1.0, f64::NAN, 2.0]);
        assert_eq!((s.mean, s.median, s.count), (Some(2.0), Some(2.0), 3));
        assert_eq!(Summary::of(&[]).mean, None);
    }
}
