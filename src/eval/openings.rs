//! Doors and windows scored against a room's annotated ones: matched by wall, then by
//! overlap along the wall; precision, recall and the mean width error.

use glam::DVec3;
use serde::Serialize;

use crate::geom::Pose;
use crate::model::{OpeningKind, RoomPlane, TruthOpening};

use super::PlaneThreshold;

/// Two openings overlap enough to match when the intersection of their extents along
/// the wall over their union is at least this.
pub const OPENING_MIN_OVERLAP: f64 = 0.5;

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
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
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
