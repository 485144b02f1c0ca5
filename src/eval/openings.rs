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
    shown_and_unshown(truth_views, openings).0
}

/// `openings` split into those some photo shows ([`visible_openings`]) and the others
/// (which a layout may still hold where a photo shows a sliver of them: such a match is
/// neither required nor counted against it, see [`score_openings`]).
pub fn shown_and_unshown(
    truth_views: &[crate::infer::oracle::OracleView],
    openings: &[TruthOpening],
) -> (Vec<TruthOpening>, Vec<TruthOpening>) {
    openings.iter().copied().partition(|o| {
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
    /// The layout's doors and windows that match only an annotated opening too little of
    /// which the photos show to be required: neither matched nor in `predicted_openings`.
    #[serde(default)]
    pub on_unshown: usize,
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
            on_unshown: self.on_unshown + other.on_unshown,
        }
    }
}

/// Scores `predicted` (world frame of the prediction) against the annotated openings
/// `shown` in the walls of `planes`, after the prediction-to-truth similarity
/// (`gt_from_pred`, `scale`) of the plane metrics.
/// A prediction and an annotated opening match when they are of the same kind, the
/// prediction lies on the annotated one's wall (its bottom side within the headline
/// distance, 0.15 m, of the wall's plane and within its angle, 10°, of its direction) and
/// their extents along that wall overlap by at least [`OPENING_MIN_OVERLAP`]; one to one,
/// largest overlap first. A prediction left unmatched that lies on one of `unshown` (the
/// room's annotated openings too little of which a photo shows to be required: of the
/// same kind, on its wall, at least half of the prediction's extent within it) is an
/// opening that is there: it is neither matched nor counted as predicted
/// ([`OpeningScore::on_unshown`]), as COCO neither counts nor rewards a detection on a
/// crowd region.
pub fn score_openings(
    planes: &[RoomPlane],
    shown: &[TruthOpening],
    unshown: &[TruthOpening],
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
    let mut candidates: Vec<(f64, usize, usize, f64)> = Vec::new();
    for (p, prediction) in predicted.iter().enumerate() {
        for (g, gt) in shown.iter().enumerate() {
            if let Some((overlap, width_error)) =
                opening_match(planes, prediction, gt, Overlap::OverUnion)
            {
                candidates.push((overlap, p, g, width_error));
            }
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut used_p, mut used_g) = (vec![false; predicted.len()], vec![false; shown.len()]);
    let (mut matched, mut error_sum) = (0, 0.0);
    for (_, p, g, width_error) in candidates {
        if !used_p[p] && !used_g[g] {
            used_p[p] = true;
            used_g[g] = true;
            matched += 1;
            error_sum += width_error;
        }
    }
    let on_unshown = predicted
        .iter()
        .zip(&used_p)
        .filter(|(prediction, used)| {
            !**used
                && unshown.iter().any(|gt| {
                    opening_match(planes, prediction, gt, Overlap::OverPrediction).is_some()
                })
        })
        .count();
    OpeningScore {
        gt_openings: shown.len(),
        predicted_openings: predicted.len() - on_unshown,
        matched,
        mean_width_error_m: (matched > 0).then(|| error_sum / matched as f64),
        on_unshown,
    }
}

/// What an overlap of extents along a wall is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Overlap {
    /// The union of both extents (a required opening: the prediction must cover it).
    OverUnion,
    /// The prediction's extent (an opening the photos show too little of to require: the
    /// prediction need only lie on it, as COCO scores a detection on a crowd region).
    OverPrediction,
}

/// Whether `prediction` (ground-truth frame) matches the annotated `gt` in `planes`' walls
/// by [`score_openings`]' rule: `(overlap along the wall, |width error| m)` when it does.
fn opening_match(
    planes: &[RoomPlane],
    (kind, corners): &(OpeningKind, [DVec3; 4]),
    gt: &TruthOpening,
    measure: Overlap,
) -> Option<(f64, f64)> {
    let (angle, distance) = (
        PlaneThreshold::HEADLINE.angle_deg(),
        PlaneThreshold::HEADLINE.distance_m(),
    );
    if gt.kind != *kind {
        return None;
    }
    let wall = planes.iter().find(|w| w.id == gt.wall)?;
    let direction = (gt.ends[1] - gt.ends[0]).try_normalize()?;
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
        return None;
    }
    let along = |q: DVec3| (q - gt.ends[0]).dot(direction);
    let (a0, a1) = (along(corners[0]), along(corners[1]));
    let (a0, a1) = (a0.min(a1), a0.max(a1));
    let (g0, g1) = (0.0, gt.width_m());
    let intersection = (a1.min(g1) - a0.max(g0)).max(0.0);
    let against = match measure {
        Overlap::OverUnion => a1.max(g1) - a0.min(g0),
        Overlap::OverPrediction => a1 - a0,
    };
    let overlap = if against > 0.0 {
        intersection / against
    } else {
        0.0
    };
    (overlap >= OPENING_MIN_OVERLAP).then_some((overlap, ((a1 - a0) - gt.width_m()).abs()))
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
            on_unshown: 1,
        };
        let b = OpeningScore {
            gt_openings: 3,
            predicted_openings: 2,
            matched: 2,
            mean_width_error_m: Some(0.0),
            on_unshown: 0,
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

    /// A wall on y = 0 (normal +y into the room), 6 m long, with a window 1.5 m wide
    /// from x = 1 to x = 2.5 at 0.9–2.1 m.
    fn window_on_a_wall() -> (Vec<RoomPlane>, TruthOpening) {
        let wall = RoomPlane {
            id: 7,
            kind: crate::model::PlaneKind::Wall,
            plane: crate::geom::Plane::new(DVec3::Y, 0.0).unwrap(),
        };
        let window = TruthOpening {
            id: 1,
            kind: OpeningKind::Window,
            wall: 7,
            ends: [DVec3::new(1.0, 0.0, 0.0), DVec3::new(2.5, 0.0, 0.0)],
            sill_m: 0.9,
            head_m: 2.1,
        };
        (vec![wall], window)
    }

    fn window_from(x0: f64, x1: f64) -> PredictedOpening {
        let (sill, head) = (0.9, 2.1);
        (
            OpeningKind::Window,
            [
                DVec3::new(x0, 0.0, sill),
                DVec3::new(x1, 0.0, sill),
                DVec3::new(x1, 0.0, head),
                DVec3::new(x0, 0.0, head),
            ],
        )
    }

    #[test]
    fn a_prediction_on_an_opening_the_photos_barely_show_is_neither_hit_nor_invented() {
        let (planes, window) = window_on_a_wall();
        let id = Pose::IDENTITY;
        // The photos show only its first 0.4 m: a prediction of that part overlaps the
        // whole window by 0.27 of their union, short of a match if it were required.
        let part = [window_from(1.0, 1.4)];
        let required = score_openings(&planes, &[window], &[], &part, &id, 1.0);
        assert_eq!(
            (
                required.matched,
                required.predicted_openings,
                required.on_unshown
            ),
            (0, 1, 0)
        );
        // Not required: it lies on the window, so it is left out of both counts.
        let unshown = score_openings(&planes, &[], &[window], &part, &id, 1.0);
        assert_eq!(
            (
                unshown.gt_openings,
                unshown.predicted_openings,
                unshown.on_unshown
            ),
            (0, 0, 1)
        );
        assert_eq!(unshown.precision(), 1.0);
        // Half of it or more off the window, or a door there, is still invented.
        for wrong in [
            window_from(2.2, 3.0),
            (OpeningKind::Door, window_from(1.0, 1.4).1),
        ] {
            let score = score_openings(&planes, &[], &[window], &[wrong], &id, 1.0);
            assert_eq!(
                (score.predicted_openings, score.on_unshown),
                (1, 0),
                "{wrong:?}"
            );
        }
        // A required window and its full prediction match as before.
        let whole = score_openings(&planes, &[window], &[], &[window_from(1.0, 2.5)], &id, 1.0);
        assert_eq!((whole.matched, whole.mean_width_error_m), (1, Some(0.0)));
    }
}
