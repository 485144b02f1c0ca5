//! Matching a run's planes and cameras to the ground truth's: the similarity between
//! their frames, the planes a view shows, one-to-one plane matches and pose errors.

use super::*;

/// Similarity from the prediction's world to the ground truth's, and its scale.
pub fn gt_from_prediction(
    predicted: &[Pose],
    truth: &[Pose],
    poses_given: bool,
) -> Result<(Pose, f64)> {
    if predicted.len() != truth.len() || predicted.is_empty() {
        return Err(Error::Invalid(format!(
            "eval: {} predicted and {} ground-truth cameras",
            predicted.len(),
            truth.len()
        )));
    }
    if poses_given {
        return Ok((Pose::IDENTITY, 1.0));
    }
    let reference = (0..predicted.len())
        .min_by(|&a, &b| {
            let cost = |p: &Pose| p.rotation_angle_deg_to(&Pose::IDENTITY) + p.translation.length();
            cost(&predicted[a]).total_cmp(&cost(&predicted[b]))
        })
        .unwrap_or(0);
    let mut ratios = Vec::new();
    for i in 0..predicted.len() {
        for j in i + 1..predicted.len() {
            let p = predicted[i].translation.distance(predicted[j].translation);
            let g = truth[i].translation.distance(truth[j].translation);
            if p > 1e-12 {
                ratios.push(g / p);
            }
        }
    }
    if ratios.is_empty() {
        return Err(Error::Degenerate(
            "eval: predicted cameras share one centre; the scale cannot be recovered".into(),
        ));
    }
    let scale = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let pred_inv = predicted[reference].inverse();
    // x_gt = R_g (s · R_pᵀ (x − t_p)) + t_g
    let rotation = truth[reference].rotation * pred_inv.rotation;
    let translation = truth[reference].transform_point(pred_inv.translation * scale);
    Ok((Pose::new(rotation, translation), scale))
}

/// The similarity from the prediction's world to the ground truth's fitted to every
/// camera at once, for captures too wide for one camera's rotation ([`gt_from_prediction`]
/// takes one; a degree of its error moves a wall 10 m away by 17 cm): rotation the mean
/// of the cameras' `R_gt · R_predᵀ` (quaternions), scale the mean ratio of camera
/// distances, translation the mean of `t_gt − s · R · t_pred`.
pub fn gt_from_prediction_all_cameras(
    predicted: &[Pose],
    truth: &[Pose],
    poses_given: bool,
) -> Result<(Pose, f64)> {
    // Its checks and its scale.
    let (_, scale) = gt_from_prediction(predicted, truth, poses_given)?;
    if poses_given {
        return Ok((Pose::IDENTITY, 1.0));
    }
    let first = glam::DQuat::from_mat3(&(truth[0].rotation * predicted[0].rotation.transpose()));
    let mut sum = glam::DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    for (p, g) in predicted.iter().zip(truth) {
        let mut q = glam::DQuat::from_mat3(&(g.rotation * p.rotation.transpose()));
        if q.dot(first) < 0.0 {
            q = -q;
        }
        sum += q;
    }
    let rotation = glam::DMat3::from_quat(sum.normalize());
    let translation = predicted
        .iter()
        .zip(truth)
        .map(|(p, g)| g.translation - rotation * p.translation * scale)
        .sum::<glam::DVec3>()
        / predicted.len() as f64;
    Ok((Pose::new(rotation, translation), scale))
}

pub(super) fn plane_to_gt(plane: &Plane, gt_from_pred: &Pose, scale: f64) -> Plane {
    let normal = gt_from_pred.transform_vector(plane.normal);
    Plane {
        normal,
        offset: scale * plane.offset - normal.dot(gt_from_pred.translation),
    }
}

/// The number of one-to-one plane matches under `(angle_deg, distance)`.
pub fn count_plane_matches(
    predicted: &[Plane],
    truth: &[Plane],
    angle_deg: f64,
    distance: f64,
) -> usize {
    plane_matches(predicted, truth, angle_deg, distance).len()
}

/// Every (predicted, truth) pair within `(angle_deg, distance)`, with its normalised cost
/// (angle over `angle_deg` plus offset gap over `distance`), in input order.
pub fn plane_candidates(
    predicted: &[Plane],
    truth: &[Plane],
    angle_deg: f64,
    distance: f64,
) -> Vec<(f64, usize, usize)> {
    let mut candidates = Vec::new();
    for (p, a) in predicted.iter().enumerate() {
        for (g, b) in truth.iter().enumerate() {
            let angle = a.unoriented_angle_deg_to(b);
            let aligned = if a.normal.dot(b.normal) < 0.0 {
                a.flipped()
            } else {
                *a
            };
            let gap = (aligned.offset - b.offset).abs();
            if angle < angle_deg && gap < distance {
                candidates.push((angle / angle_deg + gap / distance, p, g));
            }
        }
    }
    candidates
}

/// One-to-one plane matches under `(angle_deg, distance)`, as (predicted, truth) indices,
/// best (smallest normalised cost) first.
pub fn plane_matches(
    predicted: &[Plane],
    truth: &[Plane],
    angle_deg: f64,
    distance: f64,
) -> Vec<(usize, usize)> {
    let mut candidates = plane_candidates(predicted, truth, angle_deg, distance);
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_p, mut used_g) = (vec![false; predicted.len()], vec![false; truth.len()]);
    let mut matches = Vec::new();
    for (_, p, g) in candidates {
        if !used_p[p] && !used_g[g] {
            used_p[p] = true;
            used_g[g] = true;
            matches.push((p, g));
        }
    }
    matches
}

/// Relative pose errors over all view pairs.
pub fn pose_errors(predicted: &[Pose], truth: &[Pose]) -> Vec<PairPoseError> {
    let mut out = Vec::new();
    for i in 0..predicted.len() {
        for j in i + 1..predicted.len() {
            let rel = |p: &[Pose]| p[i].inverse().compose(&p[j]);
            let (a, b) = (rel(predicted), rel(truth));
            let rotation_deg = a.rotation_angle_deg_to(&b);
            let (ta, tb) = (
                a.translation.normalize_or_zero(),
                b.translation.normalize_or_zero(),
            );
            let translation_deg = ta.dot(tb).clamp(-1.0, 1.0).acos().to_degrees();
            out.push(PairPoseError {
                rotation_deg,
                translation_deg,
            });
        }
    }
    out
}

/// RRA@15, RTA@15 and mAA@30 of pair errors.
pub fn pose_accuracy(errors: &[PairPoseError]) -> (f64, f64, f64) {
    if errors.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let n = errors.len() as f64;
    let rra = errors.iter().filter(|e| e.rotation_deg < 15.0).count() as f64 / n;
    let rta = errors.iter().filter(|e| e.translation_deg < 15.0).count() as f64 / n;
    let maa = (1..=30)
        .map(|t| {
            errors
                .iter()
                .filter(|e| e.rotation_deg.max(e.translation_deg) < t as f64)
                .count() as f64
                / n
        })
        .sum::<f64>()
        / 30.0;
    (rra, rta, maa)
}

/// Room plane ids covering at least [`MIN_REGION_PIXELS`] pixels of some view, however
/// thin, sorted.
pub(super) fn shown_plane_ids(truth_views: &[OracleView]) -> Vec<u32> {
    let mut shown: Vec<u32> = Vec::new();
    for view in truth_views {
        let mut counts = vec![0usize; view.kinds.len()];
        for &l in &view.labels {
            if let Some(c) = counts.get_mut(l as usize) {
                *c += 1;
            }
        }
        for (k, &c) in counts.iter().enumerate() {
            if c >= MIN_REGION_PIXELS
                && let Some(id) = view.plane_ids[k]
            {
                shown.push(id);
            }
        }
    }
    shown.sort_unstable();
    shown.dedup();
    shown
}

/// A ground-truth plane counts as visible where a view shows it at least this many pixels
/// (network resolution) away from its boundary with other planes and from the image's
/// edge: a sliver only a few pixels wide, along a corner or the image's edge, is where a
/// network's confidence is low (its surface kinks there) and its points fix no orientation.
pub const VISIBLE_INTERIOR_PX: u8 = 3;

/// Room plane ids covering at least [`MIN_REGION_PIXELS`] pixels of some view at least
/// [`VISIBLE_INTERIOR_PX`] from the plane's boundary and the image's edge, sorted.
pub(super) fn visible_plane_ids(truth_views: &[OracleView]) -> Vec<u32> {
    let mut visible: Vec<u32> = Vec::new();
    for view in truth_views {
        let (width, height) = (
            view.intrinsics.width as usize,
            view.intrinsics.height as usize,
        );
        let mut counts = vec![0usize; view.kinds.len()];
        for (i, &l) in view.labels.iter().enumerate() {
            let (x, y) = (i % width.max(1), i / width.max(1));
            let from_edge = x
                .min(y)
                .min(width - 1 - x)
                .min(height.saturating_sub(1 + y));
            let interior = view
                .boundary_distance_px
                .get(i)
                .is_some_and(|&d| d >= VISIBLE_INTERIOR_PX)
                && from_edge >= VISIBLE_INTERIOR_PX as usize;
            if interior && let Some(c) = counts.get_mut(l as usize) {
                *c += 1;
            }
        }
        for (k, &c) in counts.iter().enumerate() {
            if c >= MIN_REGION_PIXELS
                && let Some(id) = view.plane_ids[k]
            {
                visible.push(id);
            }
        }
    }
    visible.sort_unstable();
    visible.dedup();
    visible
}

/// How many ground-truth planes of `room` count (as in [`evaluate_room`]), for a room whose
/// run failed and counts with nothing found.
pub fn ground_truth_plane_count(room: &RoomInput) -> Result<usize> {
    Ok(visible_plane_ids(&Oracle::new(room, OracleOptions::exact(0))?.views).len())
}

/// Plane precision/recall counts of a layout made elsewhere (any tool's planes and
/// cameras, world frame), scored exactly as [`evaluate_room`] scores ours.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaneScore {
    /// Ground-truth planes visible in some view.
    pub gt_planes: usize,
    /// Predicted planes.
    pub predicted_planes: usize,
    /// True positives at each [`PlaneThreshold`].
    pub true_positives: TruePositives,
    /// The layout's doors and windows against the annotated ones.
    pub openings: super::openings::OpeningScore,
}

/// Scores `planes` and `openings` (world frame of `world_from_cam`, in its unit) against
/// `room`'s visible ground-truth planes and its annotated doors and windows, after the
/// same camera-based similarity as [`evaluate_room`] (none when `poses_given`).
pub fn score_planes(
    room: &RoomInput,
    planes: &[Plane],
    openings: &[super::openings::PredictedOpening],
    world_from_cam: &[Pose],
    poses_given: bool,
) -> Result<PlaneScore> {
    let truth_views = Oracle::new(room, OracleOptions::exact(0))?.views;
    let compared = compare_planes(room, &truth_views, planes, world_from_cam, poses_given)?;
    Ok(PlaneScore {
        gt_planes: compared.gt_planes.len(),
        predicted_planes: compared.counted.len(),
        true_positives: compared.true_positives(),
        openings: {
            let (shown, unshown) =
                super::openings::shown_and_unshown(&truth_views, &compared.gt.openings);
            super::openings::score_openings(
                &compared.gt.planes,
                &shown,
                &unshown,
                openings,
                &compared.gt_from_pred,
                compared.scale,
            )
        },
    })
}

/// A run's planes beside the ground truth's visible ones, in the ground truth's frame.
pub(super) struct ComparedPlanes<'a> {
    /// The room's ground truth.
    pub(super) gt: &'a crate::model::RoomGroundTruth,
    /// The visible ground-truth planes.
    pub(super) gt_visible: Vec<&'a crate::model::RoomPlane>,
    /// Their planes, in the same order.
    pub(super) gt_planes: Vec<Plane>,
    /// The predicted planes mapped by `gt_from_pred` and `scale`.
    pub(super) predicted: Vec<Plane>,
    /// The indices of the predicted planes that count: all but those matching, at
    /// 10°/0.15 m, no visible plane but a plane the views show only as slivers (neither
    /// required of a run nor counted against it).
    pub(super) counted: Vec<usize>,
    /// The prediction-to-ground-truth similarity ([`gt_from_prediction`]).
    pub(super) gt_from_pred: Pose,
    /// Its scale.
    pub(super) scale: f64,
}

impl ComparedPlanes<'_> {
    /// The predicted planes that count ([`Self::counted`]).
    pub(super) fn counted_planes(&self) -> Vec<Plane> {
        self.counted.iter().map(|&k| self.predicted[k]).collect()
    }

    /// The counted planes matched to the visible ones at each threshold.
    pub(super) fn true_positives(&self) -> TruePositives {
        let counted = self.counted_planes();
        TruePositives::counted(|t| {
            count_plane_matches(&counted, &self.gt_planes, t.angle_deg(), t.distance_m())
        })
    }
}

/// The planes of `truth` some view shows only as slivers: at least [`MIN_REGION_PIXELS`]
/// pixels, but not [`visible_plane_ids`]'s.
pub(super) fn sliver_planes(
    truth: &[crate::model::RoomPlane],
    truth_views: &[OracleView],
) -> Vec<Plane> {
    let (visible, shown) = (visible_plane_ids(truth_views), shown_plane_ids(truth_views));
    truth
        .iter()
        .filter(|p| !visible.contains(&p.id) && shown.contains(&p.id))
        .map(|p| p.plane)
        .collect()
}

/// The indices of `predicted` that count in precision: all but those that match no
/// plane of `visible` at 10°/0.15 m and match one of `slivers` (a plane the views show
/// only as a sliver: neither required of a run nor counted against it).
pub(super) fn counted_predictions(
    predicted: &[Plane],
    visible: &[Plane],
    slivers: &[Plane],
) -> Vec<usize> {
    let (angle, distance) = (
        PlaneThreshold::HEADLINE.angle_deg(),
        PlaneThreshold::HEADLINE.distance_m(),
    );
    let matched = plane_matches(predicted, visible, angle, distance);
    (0..predicted.len())
        .filter(|&k| {
            matched.iter().any(|&(p, _)| p == k)
                || plane_matches(&predicted[k..=k], slivers, angle, distance).is_empty()
        })
        .collect()
}

/// Maps `planes` (world of `world_from_cam`) into the ground truth's frame with the
/// camera-based similarity and lists the ground-truth planes some view sees.
pub(super) fn compare_planes<'a>(
    room: &'a RoomInput,
    truth_views: &[OracleView],
    planes: &[Plane],
    world_from_cam: &[Pose],
    poses_given: bool,
) -> Result<ComparedPlanes<'a>> {
    let gt = room
        .ground_truth
        .as_ref()
        .ok_or_else(|| Error::Invalid(format!("eval: room {} has no ground truth", room.name)))?;
    let visible = visible_plane_ids(truth_views);
    let slivers = sliver_planes(&gt.planes, truth_views);
    let gt_visible: Vec<&crate::model::RoomPlane> = gt
        .planes
        .iter()
        .filter(|p| visible.contains(&p.id))
        .collect();
    let gt_planes: Vec<Plane> = gt_visible.iter().map(|p| p.plane).collect();
    let true_poses: Vec<Pose> = truth_views.iter().map(|v| v.world_from_cam).collect();
    let (gt_from_pred, scale) = gt_from_prediction(world_from_cam, &true_poses, poses_given)?;
    let predicted: Vec<Plane> = planes
        .iter()
        .map(|p| plane_to_gt(p, &gt_from_pred, scale))
        .collect();
    let counted = counted_predictions(&predicted, &gt_planes, &slivers);
    Ok(ComparedPlanes {
        gt,
        gt_visible,
        gt_planes,
        predicted,
        counted,
        gt_from_pred,
        scale,
    })
}
