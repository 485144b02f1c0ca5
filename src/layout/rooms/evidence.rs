//! The evidence the grouping weighs: the faces and floor cells views share, whether a
//! group's walls close around it, and the walk between two groups' cameras.

use super::*;

/// A group's walls close around its cameras when, seen from their mean position on the
/// plan, the wall faces turned towards it cover at least this many degrees.
pub const CLOSED_COVERAGE_DEG: f64 = 180.0;

/// Whether the walls the views of `group` saw close around them
/// ([`CLOSED_COVERAGE_DEG`]).
pub(super) fn encloses(
    group: &[usize],
    faces: &[(WallRef, Face)],
    camera: &impl Fn(usize) -> DVec2,
) -> bool {
    if group.is_empty() {
        return false;
    }
    let centre = group.iter().map(|&v| camera(v)).sum::<DVec2>() / group.len() as f64;
    let mut intervals: Vec<(f64, f64)> = Vec::new();
    for (wall, face) in faces {
        if group.binary_search(&wall.view).is_err() || face.normal.dot(centre - face.ends[0]) <= 0.0
        {
            continue;
        }
        let angle = |p: DVec2| (p - centre).y.atan2((p - centre).x);
        let (a, b) = (angle(face.ends[0]), angle(face.ends[1]));
        // The shorter way round from a to b is the wall's span as seen from the centre.
        let mut span = b - a;
        while span <= -std::f64::consts::PI {
            span += std::f64::consts::TAU;
        }
        while span > std::f64::consts::PI {
            span -= std::f64::consts::TAU;
        }
        // Normalised into [0, 2π), split where it wraps.
        let start = if span >= 0.0 { a } else { a + span }.rem_euclid(std::f64::consts::TAU);
        let stop = start + span.abs();
        if stop > std::f64::consts::TAU {
            intervals.push((start, std::f64::consts::TAU));
            intervals.push((0.0, stop - std::f64::consts::TAU));
        } else {
            intervals.push((start, stop));
        }
    }
    intervals.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut covered = 0.0;
    let mut reach = f64::NEG_INFINITY;
    for (start, stop) in intervals {
        if stop <= reach {
            continue;
        }
        covered += stop - start.max(reach);
        reach = stop;
    }
    covered.to_degrees() >= CLOSED_COVERAGE_DEG
}

/// Walks the plan segment `p`–`q` through the seen wall `faces`: where it leaves a room
/// (crosses a face from its front) and where it enters one (from behind). Crossings of
/// one direction within `merge` of each other are one (a wall several views saw). Every
/// leaving must be followed by an entering, further than `thickness` along or through a
/// face not parallel to the one it left by (within `cos_parallel`: a room's own notch or
/// corner): the passages; else the barrier between the two ends.
pub(super) fn walk(
    p: DVec2,
    q: DVec2,
    faces: &[(WallRef, Face)],
    merge: f64,
    thickness: f64,
    cos_parallel: f64,
) -> Result<Vec<Passage>, Barrier> {
    let direction = q - p;
    let length = direction.length();
    if length <= 1e-12 {
        return Ok(Vec::new());
    }
    // (distance along p–q, leaving?, wall), sorted.
    let mut crossings: Vec<(f64, bool, WallRef)> = faces
        .iter()
        .filter_map(|(wall, face)| {
            let [a, b] = face.extended(merge);
            let t = crossing_parameter(p, q, a, b)?;
            let leaving = face.normal.dot(direction) < 0.0;
            Some((t * length, leaving, *wall))
        })
        .collect();
    crossings.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut merged: Vec<(f64, bool, WallRef)> = Vec::new();
    for c in crossings {
        match merged.last() {
            Some(last) if last.1 == c.1 && c.0 - last.0 <= merge => {}
            _ => merged.push(c),
        }
    }
    let mut passages = Vec::new();
    let mut k = 0;
    while k < merged.len() {
        let (at, leaving, wall) = merged[k];
        if !leaving {
            // Entering a room the segment never left: p is not inside the room of `wall`.
            return Err(Barrier::WallWithNothingBehind(wall));
        }
        match merged.get(k + 1) {
            Some(&(next, false, enters)) => {
                let passage = Passage {
                    leaves: wall,
                    enters,
                    gap: next - at,
                    at,
                };
                // A wall's two faces are parallel; two walls meeting at a room's corner,
                // which the segment may cut close to, are not.
                let normal = |w: WallRef| {
                    faces
                        .iter()
                        .find(|(f, _)| *f == w)
                        .map_or(DVec2::ZERO, |(_, face)| face.normal)
                };
                let parallel = -normal(wall).dot(normal(enters)) >= cos_parallel;
                if passage.gap <= thickness && parallel {
                    return Err(Barrier::Partition(passage));
                }
                passages.push(passage);
                k += 2;
            }
            _ => return Err(Barrier::WallWithNothingBehind(wall)),
        }
    }
    Ok(passages)
}

/// Whether the part of segment `p`–`q` that `passage` spans, less `thickness` at both ends,
/// runs over at least [`MIN_FLOOR_CELLS_ON_PASSAGE`] of the `floor` cells (of side
/// `cell_size`) some photo saw: a room's own notch is outside it, where no floor is seen.
pub(super) fn floor_on_passage(
    p: DVec2,
    q: DVec2,
    passage: &Passage,
    floor: &std::collections::HashSet<(i64, i64)>,
    cell_size: f64,
    thickness: f64,
) -> bool {
    let length = p.distance(q);
    if length <= 1e-12 {
        return false;
    }
    let direction = (q - p) / length;
    let (start, end) = (passage.at + thickness, passage.at + passage.gap - thickness);
    let mut seen: Vec<(i64, i64)> = Vec::new();
    let mut t = start;
    while t <= end {
        let x = (p + direction * t) / cell_size;
        let cell = (x.x.floor() as i64, x.y.floor() as i64);
        if floor.contains(&cell) && !seen.contains(&cell) {
            seen.push(cell);
        }
        t += cell_size / 2.0;
    }
    seen.len() >= MIN_FLOOR_CELLS_ON_PASSAGE
}

/// A passage between two walls runs through another room when some photo saw floor in at
/// least this many of the cells on it.
pub(super) const MIN_FLOOR_CELLS_ON_PASSAGE: usize = 2;

/// Where segment p–q crosses segment a–b (properly, or touching), as the fraction along
/// p–q.
pub(super) fn crossing_parameter(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> Option<f64> {
    let (r, s) = (q - p, b - a);
    let denominator = r.perp_dot(s);
    if denominator.abs() < 1e-12 {
        return None;
    }
    let t = (a - p).perp_dot(s) / denominator;
    let u = (a - p).perp_dot(r) / denominator;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then_some(t)
}

/// A wall face on the floor plan: its ends and its normal towards the camera that saw it.
pub(super) struct Face {
    pub(super) ends: [DVec2; 2],
    /// Unit direction from the first end to the second.
    pub(super) direction: DVec2,
    /// Unit normal on the plan, towards the camera.
    pub(super) normal: DVec2,
}

impl Face {
    pub(super) fn of(
        wall: &crate::model::WallSegment,
        camera: DVec3,
        flat: &impl Fn(DVec3) -> DVec2,
    ) -> Option<Face> {
        let ends = [flat(wall.ends[0]), flat(wall.ends[1])];
        let direction = (ends[1] - ends[0]).try_normalize()?;
        // `flat` drops the normal's component along gravity.
        let mut normal = flat(wall.fit.plane.normal).try_normalize()?;
        if normal.dot(flat(camera) - ends[0]) < 0.0 {
            normal = -normal;
        }
        Some(Face {
            ends,
            direction,
            normal,
        })
    }

    /// The face extended by `by` at both ends.
    pub(super) fn extended(&self, by: f64) -> [DVec2; 2] {
        [
            self.ends[0] - self.direction * by,
            self.ends[1] + self.direction * by,
        ]
    }
}

/// The cells (of `cell_size`, on the plane across gravity) holding at least
/// [`MIN_POINTS_PER_CELL`] of view `v`'s confident floor points.
pub(super) fn floor_cells(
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

/// The number of floor cells two views share, when it is at least
/// [`MIN_SHARED_FLOOR_CELLS`] and [`SHARED_FLOOR_FRACTION`] of the smaller view's.
pub(super) fn shared_floor(a: &[(i64, i64)], b: &[(i64, i64)]) -> Option<usize> {
    let smaller = a.len().min(b.len());
    if smaller == 0 {
        return None;
    }
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    let common = short
        .iter()
        .filter(|c| long.binary_search(c).is_ok())
        .count();
    (common >= MIN_SHARED_FLOOR_CELLS && common as f64 >= SHARED_FLOOR_FRACTION * smaller as f64)
        .then_some(common)
}

/// Overlap along `direction` of two walls' extents (negative: the gap).
pub(super) fn overlap_along(a: &[DVec3; 2], b: &[DVec3; 2], direction: DVec3) -> f64 {
    let extent = |ends: &[DVec3; 2]| {
        let (s, e) = (ends[0].dot(direction), ends[1].dot(direction));
        (s.min(e), s.max(e))
    };
    let ((a0, a1), (b0, b1)) = (extent(a), extent(b));
    a1.min(b1) - a0.max(b0)
}

/// The first pair of walls of views `a` and `b` that are the same face of one wall:
/// normals within the Manhattan tolerance, planes within the merge distance, extents
/// overlapping by [`SHARED_WALL_MERGE_DISTANCES`] merge distances.
pub(super) fn same_face(
    a: &ViewPlanes,
    b: &ViewPlanes,
    up: DVec3,
    t: &Thresholds,
) -> Option<LinkEvidence> {
    let cos_tolerance = t.manhattan_tolerance_deg.to_radians().cos();
    a.walls.iter().enumerate().find_map(|(ka, wa)| {
        b.walls.iter().enumerate().find_map(|(kb, wb)| {
            let (na, nb) = (wa.fit.plane.normal, wb.fit.plane.normal);
            if na.dot(nb) < cos_tolerance {
                return None;
            }
            let middle_b = (wb.ends[0] + wb.ends[1]) / 2.0;
            if wa.fit.plane.signed_distance(middle_b).abs() > t.merge_proximity {
                return None;
            }
            let overlap = overlap_along(&wa.ends, &wb.ends, up.cross(na).normalize_or_zero());
            (overlap >= SHARED_WALL_MERGE_DISTANCES * t.merge_proximity).then_some(
                LinkEvidence::WallFace {
                    wall_a: ka,
                    wall_b: kb,
                    overlap,
                },
            )
        })
    })
}

/// A wall of view `b` that is the other face of wall `k` of view `a`: normals opposite
/// within the Manhattan tolerance, its plane behind `a`'s by at most a wall's thickness
/// ([`WALL_THICKNESS_MERGE_DISTANCES`]), extents overlapping by
/// [`SHARED_WALL_MERGE_DISTANCES`] merge distances.
pub(super) fn opposite_face(
    a: &ViewPlanes,
    k: usize,
    b: &ViewPlanes,
    up: DVec3,
    t: &Thresholds,
) -> Option<usize> {
    let wa = a.walls.get(k)?;
    let cos_tolerance = t.manhattan_tolerance_deg.to_radians().cos();
    // The face's normal towards the camera that saw it.
    let mut na = wa.fit.plane.normal;
    let mut offset_sign = 1.0;
    if wa.fit.plane.signed_distance(a.camera_centre) < 0.0 {
        na = -na;
        offset_sign = -1.0;
    }
    b.walls.iter().position(|wb| {
        let mut nb = wb.fit.plane.normal;
        if wb.fit.plane.signed_distance(b.camera_centre) < 0.0 {
            nb = -nb;
        }
        if -na.dot(nb) < cos_tolerance {
            return false;
        }
        let middle_b = (wb.ends[0] + wb.ends[1]) / 2.0;
        let behind = -offset_sign * wa.fit.plane.signed_distance(middle_b);
        if !(behind > 0.0 && behind <= WALL_THICKNESS_MERGE_DISTANCES * t.merge_proximity) {
            return false;
        }
        overlap_along(&wa.ends, &wb.ends, up.cross(na).normalize_or_zero())
            >= SHARED_WALL_MERGE_DISTANCES * t.merge_proximity
    })
}

pub(super) fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

pub(super) fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

pub(super) fn components(parent: &mut [usize]) -> Vec<Vec<usize>> {
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for v in 0..parent.len() {
        let root = find(parent, v);
        by_root.entry(root).or_default().push(v);
    }
    by_root.into_values().collect()
}

/// The closest pair of cameras, one of each group (their views).
pub(super) fn closest_cameras(
    a: &[usize],
    b: &[usize],
    camera: &impl Fn(usize) -> DVec2,
) -> (usize, usize) {
    let mut best = (
        a.first().copied().unwrap_or(0),
        b.first().copied().unwrap_or(0),
        f64::INFINITY,
    );
    for &i in a {
        for &j in b {
            let d = camera(i).distance_squared(camera(j));
            if d < best.2 {
                best = (i, j, d);
            }
        }
    }
    (best.0, best.1)
}
