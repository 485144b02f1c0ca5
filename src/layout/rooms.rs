//! Several rooms in one capture: which photos were taken in the same room.
//!
//! Rooms share no floor region and no wall face, and a wall stands between any two of them.
//! Two views are linked when they see the same floor (their floor points, projected along
//! gravity onto cells of the merge distance, share at least [`SHARED_FLOOR_FRACTION`] of
//! the smaller view's cells) or the same face of a wall (two wall segments whose normals
//! agree within the Manhattan tolerance, whose planes are within the merge distance of
//! each other and whose extents overlap by [`SHARED_WALL_MERGE_DISTANCES`] merge
//! distances). The two faces of a partition wall have opposite normals, so a wall seen
//! from both sides links nothing. Groups of linked views are then joined where nothing
//! shows a wall between them: unless the segment between their closest cameras crosses a
//! wall segment some view saw, the groups are one room whose photos happened not to
//! overlap. Two views that see the two faces of one wall are never linked directly.
//! Everything here is network-visible: f1's regions, the aligned pointmaps and
//! g1's planes.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use super::Thresholds;
use crate::model::{AlignedScene, ViewDetections, ViewPlanes};

/// Two views see the same floor when they share this fraction of the smaller view's floor
/// cells.
pub const SHARED_FLOOR_FRACTION: f64 = 0.2;
/// Two wall segments are one wall face when their extents overlap by this many merge
/// distances (metric: 0.5 m).
pub const SHARED_WALL_MERGE_DISTANCES: f64 = 2.5;
/// Two views see the same floor only when they share at least this many cells (metric:
/// 0.48 m²), so that a strip along a partition wall, where floor points of both rooms
/// come close, does not join two rooms.
pub const MIN_SHARED_FLOOR_CELLS: usize = 12;
/// A floor cell counts for a view when at least this many of its floor points fall in it.
const MIN_POINTS_PER_CELL: usize = 3;

/// The views of each room, each list ascending, rooms ordered by their first view (so the
/// room holding view 0 comes first). One list of every view when the photos show one room.
pub fn group_views(
    scene: &AlignedScene,
    detections: &[ViewDetections],
    views: &[ViewPlanes],
    up: DVec3,
    thresholds: &Thresholds,
) -> Vec<Vec<usize>> {
    let view_count = scene.points_world.len();
    if view_count <= 1 {
        return vec![(0..view_count).collect()];
    }
    let up = up.normalize_or(DVec3::Z);
    let across = up.any_orthonormal_vector();
    let along = up.cross(across);
    let flat = |p: DVec3| DVec2::new(p.dot(across), p.dot(along));
    let cell_size = thresholds.merge_proximity.max(1e-9);
    let floor_cells: Vec<Vec<(i64, i64)>> = (0..view_count)
        .map(|v| floor_cells(scene, detections, views, v, &flat, cell_size))
        .collect();
    let mut parent: Vec<usize> = (0..view_count).collect();
    for i in 0..view_count {
        for j in i + 1..view_count {
            let shared = share_floor(&floor_cells[i], &floor_cells[j])
                || wall_faces(views, i, j, up, thresholds, Face::Same);
            if shared && !wall_faces(views, i, j, up, thresholds, Face::Opposite) {
                union(&mut parent, i, j);
            }
        }
    }
    let mut groups = components(&mut parent);
    // Join groups that no seen wall separates.
    let walls: Vec<[DVec2; 2]> = views
        .iter()
        .flat_map(|v| v.walls.iter())
        .map(|w| {
            let (a, b) = (flat(w.ends[0]), flat(w.ends[1]));
            let direction = (b - a).normalize_or_zero();
            [a - direction * cell_size, b + direction * cell_size]
        })
        .collect();
    let camera = |v: usize| {
        views
            .iter()
            .find(|p| p.view == v)
            .map(|p| p.camera_centre)
            .or_else(|| scene.world_from_cam.get(v).map(|pose| pose.translation))
            .map(flat)
            .unwrap_or(DVec2::ZERO)
    };
    loop {
        let mut joined = false;
        'search: for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let (p, q) = closest_cameras(&groups[a], &groups[b], &camera);
                if !walls.iter().any(|w| segments_cross(p, q, w[0], w[1])) {
                    let moved = std::mem::take(&mut groups[b]);
                    groups[a].extend(moved);
                    groups[a].sort_unstable();
                    groups.remove(b);
                    joined = true;
                    break 'search;
                }
            }
        }
        if !joined {
            break;
        }
    }
    groups.sort_by_key(|g| g.first().copied());
    groups
}

/// The cells (of `cell_size`, on the plane across gravity) holding at least
/// [`MIN_POINTS_PER_CELL`] of view `v`'s confident floor points.
fn floor_cells(
    scene: &AlignedScene,
    detections: &[ViewDetections],
    views: &[ViewPlanes],
    v: usize,
    flat: &impl Fn(DVec3) -> DVec2,
    cell_size: f64,
) -> Vec<(i64, i64)> {
    let (Some(planes), Some(found), Some(points)) = (
        views.iter().find(|p| p.view == v),
        detections.get(v),
        scene.points_world.get(v),
    ) else {
        return Vec::new();
    };
    let mut counts: HashMap<(i64, i64), usize> = HashMap::new();
    for floor in &planes.floors {
        let Some(region) = found.regions.iter().find(|r| r.id == floor.region.region) else {
            continue;
        };
        for &pixel in &region.pixels {
            let i = pixel as usize;
            if i >= points.len() || !points.is_valid(i) {
                continue;
            }
            let p = points.points[i];
            let xy = flat(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)) / cell_size;
            *counts
                .entry((xy.x.floor() as i64, xy.y.floor() as i64))
                .or_default() += 1;
        }
    }
    let mut cells: Vec<(i64, i64)> = counts
        .into_iter()
        .filter(|&(_, n)| n >= MIN_POINTS_PER_CELL)
        .map(|(c, _)| c)
        .collect();
    cells.sort_unstable();
    cells
}

fn share_floor(a: &[(i64, i64)], b: &[(i64, i64)]) -> bool {
    let smaller = a.len().min(b.len());
    if smaller == 0 {
        return false;
    }
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    let common = short
        .iter()
        .filter(|c| long.binary_search(c).is_ok())
        .count();
    common >= MIN_SHARED_FLOOR_CELLS && common as f64 >= SHARED_FLOOR_FRACTION * smaller as f64
}

/// Which faces of one wall [`wall_faces`] looks for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Face {
    /// The same face: the views are in one room.
    Same,
    /// Its two faces, a wall thickness apart: the views are on either side of it.
    Opposite,
}

/// Whether views `i` and `j` see the same face of a wall, or its two opposite faces (no
/// two photos of one room can: they are in neighbouring rooms).
fn wall_faces(
    views: &[ViewPlanes],
    i: usize,
    j: usize,
    up: DVec3,
    t: &Thresholds,
    face: Face,
) -> bool {
    let (Some(a), Some(b)) = (
        views.iter().find(|p| p.view == i),
        views.iter().find(|p| p.view == j),
    ) else {
        return false;
    };
    let cos_tolerance = t.manhattan_tolerance_deg.to_radians().cos();
    a.walls.iter().any(|wa| {
        b.walls.iter().any(|wb| {
            let (na, nb) = (wa.fit.plane.normal, wb.fit.plane.normal);
            let sign = if face == Face::Same { 1.0 } else { -1.0 };
            if sign * na.dot(nb) < cos_tolerance {
                return false;
            }
            // The same face lies within the merge distance; the other face of a partition
            // wall behind this one, within two (a wall is 10–25 cm thick).
            let middle_b = (wb.ends[0] + wb.ends[1]) / 2.0;
            let offset = wa.fit.plane.signed_distance(middle_b);
            let near = match face {
                Face::Same => offset.abs() <= t.merge_proximity,
                Face::Opposite => offset < 0.0 && offset >= -2.0 * t.merge_proximity,
            };
            if !near {
                return false;
            }
            // Overlap of the extents along a's horizontal direction.
            let direction = up.cross(na).normalize_or_zero();
            let extent = |ends: &[DVec3; 2]| {
                let (s, e) = (ends[0].dot(direction), ends[1].dot(direction));
                (s.min(e), s.max(e))
            };
            let ((a0, a1), (b0, b1)) = (extent(&wa.ends), extent(&wb.ends));
            a1.min(b1) - a0.max(b0) >= SHARED_WALL_MERGE_DISTANCES * t.merge_proximity
        })
    })
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

fn components(parent: &mut [usize]) -> Vec<Vec<usize>> {
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for v in 0..parent.len() {
        let root = find(parent, v);
        by_root.entry(root).or_default().push(v);
    }
    by_root.into_values().collect()
}

/// The closest pair of cameras, one of each group (floor-plane coordinates).
fn closest_cameras(a: &[usize], b: &[usize], camera: &impl Fn(usize) -> DVec2) -> (DVec2, DVec2) {
    let mut best = (DVec2::ZERO, DVec2::ZERO, f64::INFINITY);
    for &i in a {
        for &j in b {
            let (p, q) = (camera(i), camera(j));
            let d = p.distance_squared(q);
            if d < best.2 {
                best = (p, q, d);
            }
        }
    }
    (best.0, best.1)
}

/// Whether the segments p–q and a–b cross (properly, or touching).
fn segments_cross(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> bool {
    let cross = |o: DVec2, u: DVec2, v: DVec2| (u - o).perp_dot(v - o);
    let (d1, d2) = (cross(a, b, p), cross(a, b, q));
    let (d3, d4) = (cross(p, q, a), cross(p, q, b));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0 && (d1 != 0.0 || d2 != 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_segments_are_told_from_parallel_and_distant_ones() {
        let (a, b) = (DVec2::new(0.0, -1.0), DVec2::new(0.0, 1.0));
        assert!(segments_cross(
            DVec2::new(-1.0, 0.0),
            DVec2::new(1.0, 0.0),
            a,
            b
        ));
        assert!(!segments_cross(
            DVec2::new(-1.0, 2.0),
            DVec2::new(1.0, 2.0),
            a,
            b
        ));
        assert!(!segments_cross(
            DVec2::new(0.5, -1.0),
            DVec2::new(0.5, 1.0),
            a,
            b
        ));
    }

    #[test]
    fn floors_sharing_a_fifth_of_the_smaller_are_one_floor() {
        let a: Vec<(i64, i64)> = (0..100).map(|x| (x, 0)).collect();
        let b: Vec<(i64, i64)> = (80..200).map(|x| (x, 0)).collect();
        assert!(share_floor(&a, &b)); // 20 of 100
        let c: Vec<(i64, i64)> = (90..200).map(|x| (x, 0)).collect();
        assert!(!share_floor(&a, &c)); // 10 of 100
        assert!(!share_floor(&a, &[]));
        // A fifth of a small floor, but too few cells: a strip along a partition wall.
        let small: Vec<(i64, i64)> = (0..20).map(|x| (x, 0)).collect();
        let strip: Vec<(i64, i64)> = (15..60).map(|x| (x, 0)).collect();
        assert!(!share_floor(&small, &strip)); // 5 of 20
    }
}
