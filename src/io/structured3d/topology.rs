//! What the annotation's topology gives beside the room's planes: each wall's floor
//! corners and the doors and windows in the walls, from the junctions of the lines each
//! plane holds (`planeLineMatrix`, `lineJunctionMatrix`), or from the junctions on a
//! plane where those matrices do not fit the annotation's lists.

use glam::DVec3;

use super::files::Annotation3d;
use crate::geom::Plane;
use crate::model::{OpeningKind, PlaneKind, RoomPlane, TruthOpening, WallEnds};

/// Junctions (metres) closer than this to a plane lie on it.
const ON_PLANE_M: f64 = 0.02;

/// An annotation's incidence matrices: planes × lines (`planeLineMatrix`) and lines ×
/// junctions (`lineJunctionMatrix`).
type Incidence = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The annotation's junctions (world, metres) and its incidence matrices where both fit
/// its lists of planes, lines and junctions.
fn junctions_and_topology(annotation: &Annotation3d) -> (Vec<DVec3>, Option<Incidence>) {
    let junctions: Vec<DVec3> = annotation
        .junctions
        .iter()
        .map(|j| DVec3::from_array(j.coordinate) / 1000.0)
        .collect();
    let matrix = |value: &serde_json::Value, rows: usize, cols: usize| -> Option<Vec<Vec<f64>>> {
        let m: Vec<Vec<f64>> = serde_json::from_value(value.clone()).ok()?;
        (m.len() == rows && m.iter().all(|r| r.len() == cols)).then_some(m)
    };
    let topology = matrix(
        &annotation.plane_line_matrix,
        annotation.planes.len(),
        annotation.lines.len(),
    )
    .zip(matrix(
        &annotation.line_junction_matrix,
        annotation.lines.len(),
        junctions.len(),
    ));
    (junctions, topology)
}

/// Each wall's floor corners. From the annotation's topology where its matrices fit
/// (`planeLineMatrix` planes × lines, `lineJunctionMatrix` lines × junctions): the two
/// junctions of the line the wall shares with a floor. Otherwise from geometry: the
/// junctions on both the wall and a floor, used only when there are exactly two (coplanar
/// walls share a plane equation, so more would be ambiguous). Walls without two ends are
/// left out.
pub(super) fn wall_ends(annotation: &Annotation3d, planes: &[RoomPlane]) -> Vec<WallEnds> {
    let (junctions, topology) = junctions_and_topology(annotation);
    let position = |id: u32| annotation.planes.iter().position(|p| p.id == id);
    let floors: Vec<&RoomPlane> = planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Floor)
        .collect();
    planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .filter_map(|wall| {
            let ends: Vec<DVec3> = match &topology {
                Some((plane_line, line_junction)) => {
                    let w = position(wall.id)?;
                    let floor_rows: Vec<usize> =
                        floors.iter().filter_map(|f| position(f.id)).collect();
                    let line = (0..annotation.lines.len()).find(|&l| {
                        plane_line[w][l] != 0.0
                            && floor_rows.iter().any(|&f| plane_line[f][l] != 0.0)
                    })?;
                    (0..junctions.len())
                        .filter(|&j| line_junction[line][j] != 0.0)
                        .map(|j| junctions[j])
                        .collect()
                }
                None => junctions
                    .iter()
                    .copied()
                    .filter(|&j| {
                        wall.plane.signed_distance(j).abs() < ON_PLANE_M
                            && floors
                                .iter()
                                .any(|f| f.plane.signed_distance(j).abs() < ON_PLANE_M)
                    })
                    .collect(),
            };
            match ends.as_slice() {
                [a, b] if a.is_finite() && b.is_finite() && a.distance(*b) > ON_PLANE_M => {
                    Some(WallEnds {
                        id: wall.id,
                        ends: [*a, *b],
                    })
                }
                _ => None,
            }
        })
        .collect()
}

/// The most a door's or window's points lie from its host wall's plane, on average
/// (metres): the wall's thickness, as Structured3D's openings are boxes through the wall.
const OPENING_MAX_DEPTH_M: f64 = 0.5;

/// The doors and windows (`semantics` of type `door` or `window`) in the walls of
/// `planes`. An opening's points are the junctions of its planes (through the topology
/// matrices where they fit, else the junctions on its planes); its host is the wall
/// with known floor corners whose plane they lie nearest (median distance under
/// [`OPENING_MAX_DEPTH_M`]) and whose extent holds their middle. Its sides are the
/// points' extremes along that wall, its sill and head their lowest and highest over the
/// wall's floor corners. Openings of other rooms' walls are left out.
pub(super) fn openings(
    annotation: &Annotation3d,
    planes: &[RoomPlane],
    ends: &[WallEnds],
) -> Vec<TruthOpening> {
    let (junctions, topology) = junctions_and_topology(annotation);
    let walls: Vec<(&RoomPlane, &WallEnds)> = planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .filter_map(|p| Some((p, ends.iter().find(|e| e.id == p.id)?)))
        .collect();
    annotation
        .semantics
        .iter()
        .filter_map(|semantic| {
            let kind = match semantic.kind.as_str() {
                "door" => OpeningKind::Door,
                "window" => OpeningKind::Window,
                _ => return None,
            };
            let mut points: Vec<DVec3> = Vec::new();
            for &plane_id in &semantic.plane_ids {
                let Some(row) = annotation.planes.iter().position(|p| p.id == plane_id) else {
                    continue;
                };
                match &topology {
                    Some((plane_line, line_junction)) => {
                        for (l, &on) in plane_line[row].iter().enumerate() {
                            if on != 0.0 {
                                points.extend(
                                    (0..junctions.len())
                                        .filter(|&j| line_junction[l][j] != 0.0)
                                        .map(|j| junctions[j]),
                                );
                            }
                        }
                    }
                    None => {
                        let record = &annotation.planes[row];
                        let Ok(plane) =
                            Plane::new(DVec3::from_array(record.normal), record.offset / 1000.0)
                        else {
                            continue;
                        };
                        points.extend(
                            junctions
                                .iter()
                                .copied()
                                .filter(|&j| plane.signed_distance(j).abs() < ON_PLANE_M),
                        );
                    }
                }
            }
            points.retain(|p| p.is_finite());
            if points.len() < 2 {
                return None;
            }
            let centre = points.iter().sum::<DVec3>() / points.len() as f64;
            let (wall, wall_ends) = walls
                .iter()
                .filter_map(|&(wall, wall_ends)| {
                    let direction = (wall_ends.ends[1] - wall_ends.ends[0]).normalize_or_zero();
                    let along = (centre - wall_ends.ends[0]).dot(direction);
                    let length = wall_ends.ends[0].distance(wall_ends.ends[1]);
                    if !(0.0..=length).contains(&along) {
                        return None;
                    }
                    let mut distances: Vec<f64> = points
                        .iter()
                        .map(|&p| wall.plane.signed_distance(p).abs())
                        .collect();
                    distances.sort_by(f64::total_cmp);
                    let median = distances[distances.len() / 2];
                    (median < OPENING_MAX_DEPTH_M).then_some((median, wall, wall_ends))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, wall, wall_ends)| (wall, wall_ends))?;
            let direction = (wall_ends.ends[1] - wall_ends.ends[0]).normalize_or_zero();
            let floor_z = (wall_ends.ends[0].z + wall_ends.ends[1].z) / 2.0;
            let along: Vec<f64> = points
                .iter()
                .map(|&p| (p - wall_ends.ends[0]).dot(direction))
                .collect();
            let (lo, hi) = along
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
                    (lo.min(a), hi.max(a))
                });
            let (low, high) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.z), hi.max(p.z))
                });
            (hi - lo > ON_PLANE_M && high - low > ON_PLANE_M).then(|| TruthOpening {
                id: u32::try_from(semantic.id).unwrap_or(u32::MAX),
                kind,
                wall: wall.id,
                ends: [
                    wall_ends.ends[0] + direction * lo,
                    wall_ends.ends[0] + direction * hi,
                ],
                sill_m: (low - floor_z).max(0.0),
                head_m: high - floor_z,
            })
        })
        .collect()
}
