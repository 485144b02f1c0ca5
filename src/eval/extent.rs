//! Extent-aware measures beside the paper's infinite-plane precision/recall: how far each
//! matched wall's two ends are from the annotated corners in the bird's-eye plane, and the
//! bird's-eye footprint IoU. Both in the ground truth's world frame (metres), after the
//! same scale alignment as the plane metrics.

use geo::{Area, BooleanOps, Coord, LineString, Polygon};
use glam::{DVec2, DVec3};

use crate::geom::Pose;
use crate::model::{Layout, PlaneKind, RoomGroundTruth, WallEnds};

/// Ends of consecutive walls closer than this (metres) are one corner of the footprint.
const CORNER_JOIN_M: f64 = 0.05;

/// The bird's-eye basis of the ground truth's world: two unit vectors across `up`.
fn birdseye_basis(up: DVec3) -> (DVec3, DVec3) {
    let up = up.normalize_or(DVec3::Z);
    let helper = if up.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let e1 = up.cross(helper).normalize_or(DVec3::X);
    (e1, up.cross(e1))
}

fn to_2d(p: DVec3, basis: (DVec3, DVec3)) -> DVec2 {
    DVec2::new(p.dot(basis.0), p.dot(basis.1))
}

/// The annotated footprint: the walls' floor segments chained end to end into one closed
/// polygon (bird's-eye, metres); `None` when they do not close into one.
pub fn ground_truth_footprint(walls: &[WallEnds], up: DVec3) -> Option<Vec<DVec2>> {
    let basis = birdseye_basis(up);
    let segments: Vec<[DVec2; 2]> = walls
        .iter()
        .map(|w| [to_2d(w.ends[0], basis), to_2d(w.ends[1], basis)])
        .collect();
    if segments.len() < 3 {
        return None;
    }
    let mut used = vec![false; segments.len()];
    used[0] = true;
    let start = segments[0][0];
    let mut outline = vec![start];
    let mut current = segments[0][1];
    for _ in 1..segments.len() {
        outline.push(current);
        let (next, flip) = segments.iter().enumerate().find_map(|(k, s)| {
            if used[k] {
                None
            } else if s[0].distance(current) < CORNER_JOIN_M {
                Some((k, false))
            } else if s[1].distance(current) < CORNER_JOIN_M {
                Some((k, true))
            } else {
                None
            }
        })?;
        used[next] = true;
        current = segments[next][if flip { 0 } else { 1 }];
    }
    (current.distance(start) < CORNER_JOIN_M).then_some(outline)
}

fn polygon(points: &[DVec2]) -> Polygon<f64> {
    Polygon::new(
        LineString::from(
            points
                .iter()
                .map(|p| Coord { x: p.x, y: p.y })
                .collect::<Vec<_>>(),
        ),
        Vec::new(),
    )
}

/// IoU of two bird's-eye polygons (0 when either has no area).
pub fn polygon_iou(a: &[DVec2], b: &[DVec2]) -> f64 {
    if a.len() < 3 || b.len() < 3 {
        return 0.0;
    }
    let (pa, pb) = (polygon(a), polygon(b));
    let union = pa.union(&pb).unsigned_area();
    if union.is_nan() || union <= 0.0 {
        return 0.0;
    }
    pa.intersection(&pb).unsigned_area() / union
}

/// The layout's footprint (its floor polygon) in the ground truth's bird's-eye plane.
pub fn predicted_footprint(
    layout: &Layout,
    gt_from_pred: &Pose,
    scale: f64,
    up: DVec3,
) -> Vec<DVec2> {
    let basis = birdseye_basis(up);
    layout
        .planes
        .iter()
        .find(|p| p.kind == PlaneKind::Floor && p.polygon.len() >= 3)
        .map(|floor| {
            floor
                .polygon
                .iter()
                .map(|&p| to_2d(gt_from_pred.transform_point(p * scale), basis))
                .collect()
        })
        .unwrap_or_default()
}

/// For one matched wall: the bird's-eye distances (metres) of the predicted wall's two
/// ends to the annotated ones, ends paired along the annotated wall's direction. The
/// predicted ends are the extremes of its polygon along that direction.
pub fn wall_end_errors(
    predicted_polygon_world: &[DVec3],
    truth: &WallEnds,
    gt_from_pred: &Pose,
    scale: f64,
    up: DVec3,
) -> Option<[f64; 2]> {
    let basis = birdseye_basis(up);
    let (g0, g1) = (to_2d(truth.ends[0], basis), to_2d(truth.ends[1], basis));
    let along = (g1 - g0).normalize_or_zero();
    if along == DVec2::ZERO {
        return None;
    }
    let points: Vec<DVec2> = predicted_polygon_world
        .iter()
        .map(|&p| to_2d(gt_from_pred.transform_point(p * scale), basis))
        .collect();
    let lo = points
        .iter()
        .copied()
        .min_by(|a, b| a.dot(along).total_cmp(&b.dot(along)))?;
    let hi = points
        .iter()
        .copied()
        .max_by(|a, b| a.dot(along).total_cmp(&b.dot(along)))?;
    Some([lo.distance(g0), hi.distance(g1)])
}

/// The extent measures of one room: the two end errors of every wall paired with an
/// annotated wall, and the footprint IoU (`None` when the annotation's walls do not close
/// into a footprint).
///
/// `candidates` are the (layout plane, ground-truth plane id) pairs within 10°/0.15 m.
/// Walls are paired one to one among them by their mean end error, lowest first, so that
/// two coplanar walls (the end walls of a U's arms, the walls either side of a recess),
/// which the infinite-plane match cannot tell apart, are paired by where they are.
pub fn room_extent(
    layout: &Layout,
    truth: &RoomGroundTruth,
    candidates: &[(usize, u32)],
    gt_from_pred: &Pose,
    scale: f64,
) -> (Vec<f64>, Option<f64>) {
    let mut paired: Vec<(f64, usize, u32, [f64; 2])> = Vec::new();
    for &(predicted, gt_id) in candidates {
        let Some(plane) = layout.planes.get(predicted) else {
            continue;
        };
        if plane.kind != PlaneKind::Wall {
            continue;
        }
        if let Some(ends) = truth.wall_ends.iter().find(|w| w.id == gt_id)
            && let Some(e) =
                wall_end_errors(&plane.polygon, ends, gt_from_pred, scale, truth.world_up)
        {
            paired.push(((e[0] + e[1]) / 2.0, predicted, gt_id, e));
        }
    }
    paired.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_predicted, mut used_truth) = (Vec::new(), Vec::new());
    let mut errors = Vec::new();
    for (_, predicted, gt_id, e) in paired {
        if !used_predicted.contains(&predicted) && !used_truth.contains(&gt_id) {
            used_predicted.push(predicted);
            used_truth.push(gt_id);
            errors.extend(e);
        }
    }
    let footprint = ground_truth_footprint(&truth.wall_ends, truth.world_up).map(|gt| {
        polygon_iou(
            &predicted_footprint(layout, gt_from_pred, scale, truth.world_up),
            &gt,
        )
    });
    (errors, footprint)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LayoutPlane;

    fn square(size: f64) -> Vec<WallEnds> {
        let c = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(size, 0.0, 0.0),
            DVec3::new(size, size, 0.0),
            DVec3::new(0.0, size, 0.0),
        ];
        // Deliberately out of order and with one wall reversed.
        vec![
            WallEnds {
                id: 0,
                ends: [c[0], c[1]],
            },
            WallEnds {
                id: 2,
                ends: [c[3], c[2]],
            },
            WallEnds {
                id: 1,
                ends: [c[1], c[2]],
            },
            WallEnds {
                id: 3,
                ends: [c[3], c[0]],
            },
        ]
    }

    #[test]
    fn footprint_chains_walls_and_iou_is_by_hand() {
        let gt = ground_truth_footprint(&square(4.0), DVec3::Z).unwrap();
        assert_eq!(gt.len(), 4);
        assert!((polygon_iou(&gt, &gt) - 1.0).abs() < 1e-9);
        // A 4×2 half of the room: IoU 0.5.
        let basis = birdseye_basis(DVec3::Z);
        let half: Vec<DVec2> = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(4.0, 2.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
        ]
        .iter()
        .map(|&p| to_2d(p, basis))
        .collect();
        assert!((polygon_iou(&half, &gt) - 0.5).abs() < 1e-9);
        assert_eq!(polygon_iou(&[], &gt), 0.0);
        // An open chain is no footprint.
        let mut open = square(4.0);
        open.pop();
        assert!(ground_truth_footprint(&open, DVec3::Z).is_none());
    }

    #[test]
    fn coplanar_walls_are_paired_by_where_they_are() {
        // Two annotated walls on the plane y = 0 (the end walls of a U's arms), x 0–1 and
        // x 3–4, and two predicted walls on the same plane, listed the other way round.
        // The infinite-plane match cannot tell them apart; the pairing by end error must.
        let truth = RoomGroundTruth {
            planes: Vec::new(),
            world_up: DVec3::Z,
            wall_ends: vec![
                WallEnds {
                    id: 10,
                    ends: [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0)],
                },
                WallEnds {
                    id: 11,
                    ends: [DVec3::new(3.0, 0.0, 0.0), DVec3::new(4.0, 0.0, 0.0)],
                },
            ],
            rooms: Vec::new(),
            openings: Vec::new(),
        };
        let wall = |id: usize, x0: f64, x1: f64| LayoutPlane {
            id,
            kind: PlaneKind::Wall,
            plane: crate::geom::Plane {
                normal: DVec3::Y,
                offset: 0.0,
            },
            polygon: vec![
                DVec3::new(x0, 0.0, 0.0),
                DVec3::new(x1, 0.0, 0.0),
                DVec3::new(x1, 0.0, 2.5),
                DVec3::new(x0, 0.0, 2.5),
            ],
            members: Vec::new(),
            wall: None,
        };
        let layout = Layout {
            scale: crate::model::Scale::Metric,
            metres_per_unit: Some(1.0),
            world_from_layout: Pose::IDENTITY,
            floor_y: None,
            ceiling_y: None,
            planes: vec![wall(0, 3.0, 4.0), wall(1, 0.05, 1.0)],
            lines: Vec::new(),
            junctions: Vec::new(),
            plane_adjacency: Vec::new(),
            line_adjacency: Vec::new(),
            wall_order: vec![0, 1],
            openings: Vec::new(),
        };
        let candidates = [(0, 10), (0, 11), (1, 10), (1, 11)];
        let (errors, _) = room_extent(&layout, &truth, &candidates, &Pose::IDENTITY, 1.0);
        let mut errors = errors;
        errors.sort_by(f64::total_cmp);
        assert_eq!(errors.len(), 4);
        assert!(errors[..3].iter().all(|e| e.abs() < 1e-9), "{errors:?}");
        assert!((errors[3] - 0.05).abs() < 1e-9, "{errors:?}");
    }

    #[test]
    fn wall_end_errors_pair_ends_along_the_wall() {
        let truth = WallEnds {
            id: 0,
            ends: [DVec3::new(0.0, 0.0, 0.0), DVec3::new(4.0, 0.0, 0.0)],
        };
        // A wall quad from x = 0.5 to 4.0 (listed backwards), 2.5 m high.
        let quad = [
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(0.5, 0.0, 0.0),
            DVec3::new(0.5, 0.0, 2.5),
            DVec3::new(4.0, 0.0, 2.5),
        ];
        let e = wall_end_errors(&quad, &truth, &Pose::IDENTITY, 1.0, DVec3::Z).unwrap();
        assert!((e[0] - 0.5).abs() < 1e-9 && e[1].abs() < 1e-9, "{e:?}");
        // Scale 2 on a half-size prediction gives the same.
        let half: Vec<DVec3> = quad.iter().map(|p| *p / 2.0).collect();
        let e2 = wall_end_errors(&half, &truth, &Pose::IDENTITY, 2.0, DVec3::Z).unwrap();
        assert!((e2[0] - e[0]).abs() < 1e-9 && (e2[1] - e[1]).abs() < 1e-9);
    }
}
