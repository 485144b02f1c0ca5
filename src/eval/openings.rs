//! Doors and windows scored against a room's annotated ones: matched by wall, then by
//! overlap along the wall; precision, recall and the mean width error.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geom::Pose;
use crate::model::{OpeningKind, RoomPlane, TruthOpening};

use super::PlaneThreshold;

/// Two openings overlap enough to match when the intersection of their extents along
/// the wall over their union is at least this.
pub const OPENING_MIN_OVERLAP: f64 = 0.5;

/// The annotated openings some photo shows: a point of its face (its centre or a point a
/// quarter in from a side, at mid-height) projects into a view onto its host wall's
/// label. An opening in a wall no photo shows, or hidden behind another wall, is neither
/// required of a layout nor counted against it, as planes no view sees are not.
pub fn visible_openings(
    truth_views: &[crate::infer::oracle::OracleView],
    openings: &[TruthOpening],
) -> Vec<TruthOpening> {
    openings
        .iter()
        .filter(|o| {
            let middle = (o.sill_m + o.head_m) / 2.0;
            [0.25, 0.5, 0.75].iter().any(|&t| {
                let point = o.ends[0] + (o.ends[1] - o.ends[0]) * t + DVec3::Z * middle;
                truth_views.iter().any(|view| {
                    let cam = view.world_from_cam.inverse().transform_point(point);
                    let Some(pixel) = view.intrinsics.project(cam) else {
                        return false;
                    };
                    if !view.intrinsics.contains(pixel) {
                        return false;
                    }
                    let (column, row) = (pixel.x as usize, pixel.y as usize);
                    let index = row * view.intrinsics.width as usize + column;
                    view.labels
                        .get(index)
                        .and_then(|&label| view.plane_ids.get(label as usize).copied().flatten())
                        == Some(o.wall)
                })
            })
        })
        .copied()
        .collect()
}

/// The annotated openings of `truth` some photo of the run shows ([`visible_openings`]),
/// with the plane metrics' similarity from the run's frame to the ground truth's
/// (`gt_from_pred`, its scale).
fn shown_in_run(
    room: &crate::model::RoomInput,
    output: &crate::pipeline::RunOutput,
    poses_given: bool,
    truth: &crate::model::RoomGroundTruth,
) -> crate::Result<(Vec<TruthOpening>, Pose, f64)> {
    let truth_views = super::run_truth_views(room, output)?;
    let visible = visible_openings(&truth_views, &truth.openings);
    let true_poses: Vec<Pose> = truth_views.iter().map(|v| v.world_from_cam).collect();
    let (gt_from_pred, scale) =
        super::gt_from_prediction(&output.scene.world_from_cam, &true_poses, poses_given)?;
    Ok((visible, gt_from_pred, scale))
}

/// A room's annotated doors and windows that some photo shows ([`visible_openings`]),
/// mapped into the run's world frame and unit by the plane metrics' similarity, as
/// [`PredictedOpening`]s: what the window draws as ground truth over the run's own.
/// Empty for a room with no ground truth or no openings.
pub fn truth_openings_in_run(
    room: &crate::model::RoomInput,
    output: &crate::pipeline::RunOutput,
    poses_given: bool,
) -> crate::Result<Vec<PredictedOpening>> {
    let Some(truth) = room.ground_truth.as_ref() else {
        return Ok(Vec::new());
    };
    if truth.openings.is_empty() {
        return Ok(Vec::new());
    }
    let (visible, gt_from_pred, scale) = shown_in_run(room, output, poses_given, truth)?;
    let pred_from_gt = gt_from_pred.inverse();
    let to_pred = |p: DVec3| pred_from_gt.transform_point(p) / scale;
    Ok(visible
        .iter()
        .map(|o| {
            let [a, b] = o.ends;
            let (sill, head) = (truth.world_up * o.sill_m, truth.world_up * o.head_m);
            (
                o.kind,
                [a + sill, b + sill, b + head, a + head].map(to_pred),
            )
        })
        .collect())
}

/// The openings of a layout as [`score_openings`] takes them.
pub fn predicted_openings(layout: &crate::model::Layout) -> Vec<PredictedOpening> {
    layout
        .openings
        .iter()
        .map(|o| (o.opening.kind, o.corners))
        .collect()
}

/// An opening to score: its kind and its corners (world frame of the prediction, its
/// unit: bottom at side 0, bottom at side 1, top at side 1, top at side 0).
pub type PredictedOpening = (OpeningKind, [DVec3; 4]);

/// How a layout's openings compare with the annotated ones.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OpeningScore {
    /// Annotated doors and windows of the room.
    pub gt_openings: usize,
    /// The layout's doors and windows (plain openings have no annotated counterpart and
    /// are not counted).
    pub predicted_openings: usize,
    /// One-to-one matches of the same kind.
    pub matched: usize,
    /// Mean |predicted − annotated| width of the matches, metres; `None` without one.
    pub mean_width_error_m: Option<f64>,
}

impl OpeningScore {
    /// `matched / predicted_openings` (1 when nothing is predicted and nothing annotated,
    /// 0 when nothing is predicted but something is).
    pub fn precision(&self) -> f64 {
        match (self.predicted_openings, self.gt_openings) {
            (0, 0) => 1.0,
            (0, _) => 0.0,
            (p, _) => self.matched as f64 / p as f64,
        }
    }

    /// `matched / gt_openings` (1 when nothing is annotated).
    pub fn recall(&self) -> f64 {
        match self.gt_openings {
            0 => 1.0,
            g => self.matched as f64 / g as f64,
        }
    }

    /// The sum of two rooms' counts, the width error weighted by matches.
    pub fn pooled(&self, other: &OpeningScore) -> OpeningScore {
        let matched = self.matched + other.matched;
        let error_sum = self.mean_width_error_m.unwrap_or(0.0) * self.matched as f64
            + other.mean_width_error_m.unwrap_or(0.0) * other.matched as f64;
        OpeningScore {
            gt_openings: self.gt_openings + other.gt_openings,
            predicted_openings: self.predicted_openings + other.predicted_openings,
            matched,
            mean_width_error_m: (matched > 0).then(|| error_sum / matched as f64),
        }
    }
}

/// Scores `predicted` (world frame of the prediction) against the annotated openings
/// `truth` in the walls of `planes`, after
/// the prediction-to-truth similarity (`gt_from_pred`, `scale`) of the plane metrics.
/// A prediction and an annotated opening match when they are of the same kind, the
/// prediction lies on the annotated one's wall (its bottom side within the headline
/// distance, 0.15 m, of the wall's plane and within its angle, 10°, of its direction) and
/// their extents along that wall overlap by at least [`OPENING_MIN_OVERLAP`]; one to one,
/// largest overlap first.
pub fn score_openings(
    planes: &[RoomPlane],
    truth: &[TruthOpening],
    predicted: &[PredictedOpening],
    gt_from_pred: &Pose,
    scale: f64,
) -> OpeningScore {
    let predicted: Vec<(OpeningKind, [DVec3; 4])> = predicted
        .iter()
        .filter(|(kind, _)| *kind != OpeningKind::Opening)
        .map(|(kind, corners)| {
            (
                *kind,
                corners.map(|c| gt_from_pred.transform_point(c * scale)),
            )
        })
        .collect();
    let (angle, distance) = (
        PlaneThreshold::HEADLINE.angle_deg(),
        PlaneThreshold::HEADLINE.distance_m(),
    );
    let mut candidates: Vec<(f64, usize, usize, f64)> = Vec::new();
    for (p, (kind, corners)) in predicted.iter().enumerate() {
        for (g, gt) in truth.iter().enumerate() {
            if gt.kind != *kind {
                continue;
            }
            let Some(wall) = planes.iter().find(|w| w.id == gt.wall) else {
                continue;
            };
            let Some(direction) = (gt.ends[1] - gt.ends[0]).try_normalize() else {
                continue;
            };
            let side = corners[1] - corners[0];
            let turned = side
                .normalize_or_zero()
                .dot(direction)
                .abs()
                .clamp(0.0, 1.0)
                .acos()
                .to_degrees();
            let off = wall
                .plane
                .signed_distance(corners[0])
                .abs()
                .max(wall.plane.signed_distance(corners[1]).abs());
            if turned >= angle || off >= distance {
                continue;
            }
            let along = |q: DVec3| (q - gt.ends[0]).dot(direction);
            let (a0, a1) = (along(corners[0]), along(corners[1]));
            let (a0, a1) = (a0.min(a1), a0.max(a1));
            let (g0, g1) = (0.0, gt.width_m());
            let intersection = (a1.min(g1) - a0.max(g0)).max(0.0);
            let union = a1.max(g1) - a0.min(g0);
            let overlap = if union > 0.0 {
                intersection / union
            } else {
                0.0
            };
            if overlap >= OPENING_MIN_OVERLAP {
                candidates.push((overlap, p, g, ((a1 - a0) - gt.width_m()).abs()));
            }
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut used_p, mut used_g) = (vec![false; predicted.len()], vec![false; truth.len()]);
    let (mut matched, mut error_sum) = (0, 0.0);
    for (_, p, g, width_error) in candidates {
        if !used_p[p] && !used_g[g] {
            used_p[p] = true;
            used_g[g] = true;
            matched += 1;
            error_sum += width_error;
        }
    }
    OpeningScore {
        gt_openings: truth.len(),
        predicted_openings: predicted.len(),
        matched,
        mean_width_error_m: (matched > 0).then(|| error_sum / matched as f64),
    }
}

/// The room's annotated doors and windows as opening edits on `output`'s layout: each
/// one put in the layout wall that pairs with its host wall (within 10°/0.15 m, the
/// nearest by mean end error, as the wall-end measure pairs them), at its sides projected
/// on that wall and its sill and head, all mapped into the run's frame and unit by the
/// plane metrics' similarity. Only the openings some photo shows ([`visible_openings`]).
/// One whose wall the layout lacks is left out (it then counts as missed); one reaching
/// past its wall's end is cut at it.
pub fn annotated_opening_edits(
    room: &crate::model::RoomInput,
    output: &crate::pipeline::RunOutput,
    poses_given: bool,
) -> crate::Result<Vec<crate::model::Edit>> {
    use crate::model::{Edit, Opening, wall_ref_of};
    let Some(truth) = room.ground_truth.as_ref() else {
        return Ok(Vec::new());
    };
    let (visible, gt_from_pred, scale) = shown_in_run(room, output, poses_given, truth)?;
    let pred_from_gt = gt_from_pred.inverse();
    let to_pred = |p: DVec3| pred_from_gt.transform_point(p) / scale;
    let layout = &output.layout;
    let layout_from_world = layout.world_from_layout.inverse();
    let (angle, distance) = (
        PlaneThreshold::HEADLINE.angle_deg(),
        PlaneThreshold::HEADLINE.distance_m(),
    );
    let mut edits = Vec::new();
    for (k, gt) in visible.iter().enumerate() {
        let Some(host) = truth.planes.iter().find(|p| p.id == gt.wall) else {
            continue;
        };
        let Some(host_ends) = truth.wall_ends.iter().find(|w| w.id == gt.wall) else {
            continue;
        };
        // The layout wall within the thresholds of the host whose ends are nearest.
        let best = layout
            .planes
            .iter()
            .filter(|p| p.wall.is_some())
            .filter_map(|p| {
                let mapped = super::plane_to_gt(&p.plane, &gt_from_pred, scale);
                let aligned = if mapped.normal.dot(host.plane.normal) < 0.0 {
                    mapped.flipped()
                } else {
                    mapped
                };
                let ok = mapped.unoriented_angle_deg_to(&host.plane) < angle
                    && (aligned.offset - host.plane.offset).abs() < distance;
                let errors = super::extent::wall_end_errors(
                    &p.polygon,
                    host_ends,
                    &gt_from_pred,
                    scale,
                    truth.world_up,
                )?;
                ok.then_some((errors[0] + errors[1], p))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, plane)) = best else {
            continue;
        };
        let (Some(wall), Some(wall_ref)) = (plane.wall, wall_ref_of(plane)) else {
            continue;
        };
        let along = |p: DVec3| {
            let q = layout_from_world.transform_point(to_pred(p));
            glam::DVec2::new(q.x, q.z).dot(wall.direction) - wall.extent.0
        };
        let (a, b) = (along(gt.ends[0]), along(gt.ends[1]));
        // Clamped to the wall: a wall whose end no photo shows is shorter than its
        // annotation, and the opening's overlap then says how much of it is placed.
        let length = wall.extent.1 - wall.extent.0;
        let (a, b) = (a.min(b).max(0.0), a.max(b).min(length));
        if b - a <= 1e-6 {
            continue;
        }
        edits.push(Edit::AddOpening {
            opening: Opening {
                id: k,
                wall: wall_ref,
                kind: gt.kind,
                along: [a, b],
                sill: gt.sill_m / scale,
                head: (gt.head_m / scale).min(wall.height.1 - wall.height.0),
                swing: None,
            },
        });
    }
    Ok(edits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_pool_by_counts_and_the_width_error_by_matches() {
        let a = OpeningScore {
            gt_openings: 2,
            predicted_openings: 2,
            matched: 1,
            mean_width_error_m: Some(0.3),
        };
        let b = OpeningScore {
            gt_openings: 3,
            predicted_openings: 2,
            matched: 2,
            mean_width_error_m: Some(0.0),
        };
        let pooled = a.pooled(&b).pooled(&OpeningScore::default());
        assert_eq!(
            (
                pooled.gt_openings,
                pooled.predicted_openings,
                pooled.matched
            ),
            (5, 4, 3)
        );
        assert!((pooled.mean_width_error_m.unwrap() - 0.1).abs() < 1e-12);
        assert!((pooled.precision() - 0.75).abs() < 1e-12);
        assert!((pooled.recall() - 0.6).abs() < 1e-12);
        // Nothing annotated and nothing predicted is perfect; something annotated and
        // nothing predicted finds nothing.
        assert_eq!(OpeningScore::default().precision(), 1.0);
        let missed = OpeningScore {
            gt_openings: 2,
            ..OpeningScore::default()
        };
        assert_eq!((missed.precision(), missed.recall()), (0.0, 0.0));
        assert_eq!(missed.mean_width_error_m, None);
    }
}
