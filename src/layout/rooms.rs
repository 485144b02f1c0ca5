//! Several rooms in one capture: which photos were taken in the same room.
//!
//! Rooms share no floor region and no wall face, and a wall stands between any two of them.
//! Two views are **linked** when they see the same floor (their floor points, projected
//! along gravity onto cells of the merge distance, share at least [`SHARED_FLOOR_FRACTION`]
//! of the smaller view's cells) or the same face of a wall (two wall segments whose normals
//! agree within the Manhattan tolerance, whose planes are within the merge distance of each
//! other and whose extents overlap by [`SHARED_WALL_MERGE_DISTANCES`] merge distances), and
//! never when they see the two faces of one wall (opposite normals, a wall's thickness
//! apart). Groups of linked views are then **joined** unless a wall stands between them:
//! the segment between their closest cameras, walked on the floor plan, leaves a room
//! through every seen wall it crosses from the front (the side of the camera that saw it)
//! and enters one through every seen wall it crosses from the back. A single room's own
//! shape makes it leave and enter again through walls metres apart (the notch of a U, the
//! outer corner of an L): the groups are one room. Two rooms are apart where it leaves and
//! enters within a wall's thickness ([`WALL_THICKNESS_MERGE_DISTANCES`]: the two faces of a
//! partition), or leaves through a wall and is not seen to enter anywhere (the other face
//! of the partition unseen). Everything here is network-visible: f1's regions, the aligned
//! pointmaps and g1's planes. [`RoomGrouping`] keeps every link, join and separation, so
//! that a run can say why its photos were grouped as they were.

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
/// A wall's thickness at most, in merge distances (metric: 0.4 m; walls are 10–25 cm): the
/// two faces of one wall lie at most this far apart, a room's own notches further.
pub const WALL_THICKNESS_MERGE_DISTANCES: f64 = 2.0;
/// [`RoomGrouping::explain`] lists at most this many reasons a room (a walk-through of 200
/// photos has thousands of links).
const MAX_REASONS_PER_ROOM: usize = 8;

/// A wall segment of one view: `wall` indexes that view's `walls`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WallRef {
    /// The view.
    pub view: usize,
    /// Index into its walls.
    pub wall: usize,
}

/// Why two views are in one room.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkEvidence {
    /// They see the same floor: this many shared floor cells.
    Floor {
        /// Shared cells (of the merge distance's side).
        shared_cells: usize,
    },
    /// They see the same face of a wall: wall `wall_a` of the first, `wall_b` of the
    /// second (indices into their views' `walls`), overlapping by `overlap` along it.
    WallFace {
        /// Index into the first view's walls.
        wall_a: usize,
        /// Index into the second view's walls.
        wall_b: usize,
        /// Overlap along the wall, world units.
        overlap: f64,
    },
}

/// A direct link between two views.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewLink {
    /// The two views, ascending.
    pub views: [usize; 2],
    /// What they share.
    pub evidence: LinkEvidence,
}

/// Where the segment between two cameras leaves a room and enters one again, through two
/// seen walls, and how far apart along it (world units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passage {
    /// The wall it leaves through (crossed from its camera's side).
    pub leaves: WallRef,
    /// The wall it enters through (crossed from behind).
    pub enters: WallRef,
    /// Distance between the two crossings along the segment.
    pub gap: f64,
    /// Where it leaves: the distance from the segment's first camera.
    pub at: f64,
}

/// Two groups of linked views joined into one room.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupJoin {
    /// The two groups' views, each ascending.
    pub groups: [Vec<usize>; 2],
    /// Their closest cameras (one view of each).
    pub closest: [usize; 2],
    /// Where the segment between them leaves and enters the room (its notches; empty when
    /// it crosses no seen wall).
    pub passages: Vec<Passage>,
}

/// What stands between two rooms.
#[derive(Clone, Debug, PartialEq)]
pub enum Barrier {
    /// The two faces of one wall, a wall's thickness apart.
    Partition(Passage),
    /// A wall the segment leaves through, with no wall seen where it would enter.
    WallWithNothingBehind(WallRef),
    /// The segment leaves a room and enters one further on, but some photo saw floor
    /// between: it runs through another room (whose walls it crossed unseen).
    ThroughAnotherRoom(Passage),
    /// Both groups' walls close around their cameras, and the segment between them leaves
    /// and enters through these walls: two rooms.
    ClosedRooms(Vec<Passage>),
    /// The two rooms' photos see the two faces of one wall (view `a`'s wall and view `b`'s).
    OppositeFaces {
        /// The face seen from the first room.
        a: WallRef,
        /// The face seen from the second room.
        b: WallRef,
    },
}

/// Two rooms kept apart, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Separation {
    /// The two rooms (indices into [`RoomGrouping::rooms`]).
    pub rooms: [usize; 2],
    /// Their closest cameras (one view of each).
    pub closest: [usize; 2],
    /// What stands between them.
    pub barrier: Barrier,
}

/// Which photos were taken in which room, and why.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RoomGrouping {
    /// The views of each room, each list ascending, rooms ordered by their first view (so
    /// the room holding view 0 comes first). One list of every view for one room.
    pub rooms: Vec<Vec<usize>>,
    /// The direct links between views.
    pub links: Vec<ViewLink>,
    /// The groups of linked views joined into one room.
    pub joins: Vec<GroupJoin>,
    /// Between every two rooms, what keeps them apart.
    pub separations: Vec<Separation>,
}

impl RoomGrouping {
    /// Every view in one room (nothing to explain): for captures of one view.
    pub fn one_room(view_count: usize) -> Self {
        RoomGrouping {
            rooms: vec![(0..view_count).collect()],
            ..Default::default()
        }
    }

    /// Why the views were grouped as they were, one line per room and one per pair of
    /// rooms; `name(view)` gives a view's name.
    pub fn explain(&self, name: &dyn Fn(usize) -> String) -> Vec<String> {
        let wall = |w: &WallRef| format!("{}'s wall {}", name(w.view), w.wall);
        let list = |g: &[usize]| g.iter().map(|&v| name(v)).collect::<Vec<_>>().join(", ");
        let mut lines = Vec::new();
        for (k, room) in self.rooms.iter().enumerate() {
            let inside = |v: usize| room.binary_search(&v).is_ok();
            let mut reasons: Vec<String> = self
                .links
                .iter()
                .filter(|l| inside(l.views[0]))
                .map(|l| {
                    let (a, b) = (name(l.views[0]), name(l.views[1]));
                    match &l.evidence {
                        LinkEvidence::Floor { shared_cells } => {
                            format!("{a} and {b} see the same floor ({shared_cells} cells)")
                        }
                        LinkEvidence::WallFace {
                            wall_a,
                            wall_b,
                            overlap,
                        } => format!(
                            "{a} and {b} see the same wall face ({a}'s wall {wall_a}, {b}'s wall {wall_b}, overlapping by {overlap:.2})"
                        ),
                    }
                })
                .collect();
            if reasons.len() > MAX_REASONS_PER_ROOM {
                let more = reasons.len() - MAX_REASONS_PER_ROOM;
                reasons.truncate(MAX_REASONS_PER_ROOM);
                reasons.push(format!("and {more} more links"));
            }
            reasons.extend(self.joins.iter().filter(|j| inside(j.closest[0])).map(|j| {
                let how = if j.passages.is_empty() {
                    "no seen wall between them".to_string()
                } else {
                    let notches: Vec<String> = j
                        .passages
                        .iter()
                        .map(|p| {
                            if p.gap.is_finite() {
                                format!("{} and {}, {:.2} apart", wall(&p.leaves), wall(&p.enters), p.gap)
                            } else {
                                format!("{}, behind which nothing is seen", wall(&p.leaves))
                            }
                        })
                        .collect();
                    format!(
                        "no partition between them, only walls of a room whose photos do not close it in ({})",
                        notches.join("; ")
                    )
                };
                format!(
                    "views {} joined with {} (closest cameras {} and {}): {how}",
                    list(&j.groups[0]),
                    list(&j.groups[1]),
                    name(j.closest[0]),
                    name(j.closest[1])
                )
            }));
            if reasons.is_empty() {
                reasons.push("one photo".into());
            }
            lines.push(format!(
                "room {} (views {}): {}",
                k + 1,
                list(room),
                reasons.join("; ")
            ));
        }
        for s in &self.separations {
            let why = match &s.barrier {
                Barrier::Partition(p) => format!(
                    "a partition: {} and {}, {:.2} apart",
                    wall(&p.leaves),
                    wall(&p.enters),
                    p.gap
                ),
                Barrier::WallWithNothingBehind(w) => {
                    format!("{} with no wall seen behind it", wall(w))
                }
                Barrier::ClosedRooms(passages) => format!(
                    "each is closed in by the walls its photos saw, and the segment between them crosses {}",
                    passages
                        .iter()
                        .map(|p| format!("{} and {}", wall(&p.leaves), wall(&p.enters)))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
                Barrier::ThroughAnotherRoom(p) => format!(
                    "between {} and {} ({:.2} apart) lies floor a photo saw: another room",
                    wall(&p.leaves),
                    wall(&p.enters),
                    p.gap
                ),
                Barrier::OppositeFaces { a, b } => {
                    format!("the two faces of one wall ({} and {})", wall(a), wall(b))
                }
            };
            lines.push(format!(
                "room {} and room {} apart (closest cameras {} and {}): {why}",
                s.rooms[0] + 1,
                s.rooms[1] + 1,
                name(s.closest[0]),
                name(s.closest[1])
            ));
        }
        lines
    }
}

/// The views of each room, and why ([`RoomGrouping`]). One room of every view when the
/// photos show one room.
pub fn group_views(
    scene: &AlignedScene,
    detections: &[ViewDetections],
    views: &[ViewPlanes],
    up: DVec3,
    thresholds: &Thresholds,
) -> RoomGrouping {
    let view_count = scene.points_world.len();
    if view_count <= 1 {
        return RoomGrouping::one_room(view_count);
    }
    let up = up.normalize_or(DVec3::Z);
    let across = up.any_orthonormal_vector();
    let along = up.cross(across);
    let flat = |p: DVec3| DVec2::new(p.dot(across), p.dot(along));
    let cell_size = thresholds.merge_proximity.max(1e-9);
    let floor_cells: Vec<Vec<(i64, i64)>> = (0..view_count)
        .map(|v| floor_cells(scene, detections, views, v, &flat, cell_size))
        .collect();
    let planes_of = |v: usize| views.iter().find(|p| p.view == v);
    let opposite = |i: usize, j: usize| -> Option<(WallRef, WallRef)> {
        let (a, b) = (planes_of(i)?, planes_of(j)?);
        (0..a.walls.len()).find_map(|k| {
            let l = opposite_face(a, k, b, up, thresholds)?;
            Some((WallRef { view: i, wall: k }, WallRef { view: j, wall: l }))
        })
    };
    // Links.
    let mut links = Vec::new();
    let mut parent: Vec<usize> = (0..view_count).collect();
    for i in 0..view_count {
        for j in i + 1..view_count {
            let shared = shared_floor(&floor_cells[i], &floor_cells[j])
                .map(|shared_cells| LinkEvidence::Floor { shared_cells })
                .or_else(|| {
                    let (a, b) = (planes_of(i)?, planes_of(j)?);
                    same_face(a, b, up, thresholds)
                });
            if let Some(evidence) = shared
                && opposite(i, j).is_none()
            {
                links.push(ViewLink {
                    views: [i, j],
                    evidence,
                });
                union(&mut parent, i, j);
            }
        }
    }
    let mut groups = components(&mut parent);
    // Every seen wall face on the plan, facing the camera that saw it.
    let faces: Vec<(WallRef, Face)> = views
        .iter()
        .flat_map(|v| {
            v.walls.iter().enumerate().filter_map(move |(k, w)| {
                let face = Face::of(w, v.camera_centre, &flat)?;
                Some((
                    WallRef {
                        view: v.view,
                        wall: k,
                    },
                    face,
                ))
            })
        })
        .collect();
    let camera = |v: usize| {
        planes_of(v)
            .map(|p| p.camera_centre)
            .or_else(|| scene.world_from_cam.get(v).map(|pose| pose.translation))
            .map(flat)
            .unwrap_or(DVec2::ZERO)
    };
    let thickness = WALL_THICKNESS_MERGE_DISTANCES * thresholds.merge_proximity;
    let all_floor: std::collections::HashSet<(i64, i64)> =
        floor_cells.iter().flatten().copied().collect();
    // What stands between two groups, or how the segment between them passes.
    let between = |a: &[usize], b: &[usize]| -> (usize, usize, Result<Vec<Passage>, Barrier>) {
        let (p, q) = closest_cameras(a, b, &camera);
        for &i in a {
            for &j in b {
                if let Some((x, y)) = opposite(i, j) {
                    return (p, q, Err(Barrier::OppositeFaces { a: x, b: y }));
                }
            }
        }
        let cos_parallel = thresholds.manhattan_tolerance_deg.to_radians().cos();
        let walked = walk(
            camera(p),
            camera(q),
            &faces,
            cell_size,
            thickness,
            cos_parallel,
        )
        .and_then(|passages| {
            match passages.iter().find(|passage| {
                floor_on_passage(
                    camera(p),
                    camera(q),
                    passage,
                    &all_floor,
                    cell_size,
                    thickness,
                )
            }) {
                Some(&passage) => Err(Barrier::ThroughAnotherRoom(passage)),
                None => Ok(passages),
            }
        });
        // A group whose walls do not close around its cameras is part of a room: only a
        // partition keeps it apart from its neighbour. Two groups closed in walls are two
        // rooms wherever a seen wall stands between them.
        let closed = |g: &[usize]| encloses(g, &faces, &camera);
        let walked = match walked {
            Ok(passages) if !passages.is_empty() && closed(a) && closed(b) => {
                Err(Barrier::ClosedRooms(passages))
            }
            Err(Barrier::WallWithNothingBehind(w)) if !(closed(a) && closed(b)) => {
                Ok(vec![Passage {
                    leaves: w,
                    enters: w,
                    gap: f64::INFINITY,
                    at: 0.0,
                }])
            }
            other => other,
        };
        (p, q, walked)
    };
    let mut joins = Vec::new();
    loop {
        let mut joined = false;
        'search: for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let (p, q, walked) = between(&groups[a], &groups[b]);
                if let Ok(passages) = walked {
                    let moved = std::mem::take(&mut groups[b]);
                    joins.push(GroupJoin {
                        groups: [groups[a].clone(), moved.clone()],
                        closest: [p, q],
                        passages,
                    });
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
    let mut separations = Vec::new();
    for a in 0..groups.len() {
        for b in a + 1..groups.len() {
            if let (p, q, Err(barrier)) = between(&groups[a], &groups[b]) {
                separations.push(Separation {
                    rooms: [a, b],
                    closest: [p, q],
                    barrier,
                });
            }
        }
    }
    RoomGrouping {
        rooms: groups,
        links,
        joins,
        separations,
    }
}

/// A group's walls close around its cameras when, seen from their mean position on the
/// plan, the wall faces turned towards it cover at least this many degrees.
pub const CLOSED_COVERAGE_DEG: f64 = 180.0;

/// Whether the walls the views of `group` saw close around them
/// ([`CLOSED_COVERAGE_DEG`]).
fn encloses(group: &[usize], faces: &[(WallRef, Face)], camera: &impl Fn(usize) -> DVec2) -> bool {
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
fn walk(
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
fn floor_on_passage(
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
const MIN_FLOOR_CELLS_ON_PASSAGE: usize = 2;

/// Where segment p–q crosses segment a–b (properly, or touching), as the fraction along
/// p–q.
fn crossing_parameter(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> Option<f64> {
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
struct Face {
    ends: [DVec2; 2],
    /// Unit direction from the first end to the second.
    direction: DVec2,
    /// Unit normal on the plan, towards the camera.
    normal: DVec2,
}

impl Face {
    fn of(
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
    fn extended(&self, by: f64) -> [DVec2; 2] {
        [
            self.ends[0] - self.direction * by,
            self.ends[1] + self.direction * by,
        ]
    }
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

/// The number of floor cells two views share, when it is at least
/// [`MIN_SHARED_FLOOR_CELLS`] and [`SHARED_FLOOR_FRACTION`] of the smaller view's.
fn shared_floor(a: &[(i64, i64)], b: &[(i64, i64)]) -> Option<usize> {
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
fn overlap_along(a: &[DVec3; 2], b: &[DVec3; 2], direction: DVec3) -> f64 {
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
fn same_face(a: &ViewPlanes, b: &ViewPlanes, up: DVec3, t: &Thresholds) -> Option<LinkEvidence> {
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
fn opposite_face(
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

/// The closest pair of cameras, one of each group (their views).
fn closest_cameras(a: &[usize], b: &[usize], camera: &impl Fn(usize) -> DVec2) -> (usize, usize) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_segments_are_told_from_parallel_and_distant_ones() {
        let (a, b) = (DVec2::new(0.0, -1.0), DVec2::new(0.0, 1.0));
        let at = crossing_parameter(DVec2::new(-1.0, 0.0), DVec2::new(3.0, 0.0), a, b);
        assert!(at.is_some_and(|t| (t - 0.25).abs() < 1e-12), "{at:?}");
        assert_eq!(
            crossing_parameter(DVec2::new(-1.0, 2.0), DVec2::new(1.0, 2.0), a, b),
            None
        );
        assert_eq!(
            crossing_parameter(DVec2::new(0.5, -1.0), DVec2::new(0.5, 1.0), a, b),
            None
        );
    }

    /// A face from `a` to `b` facing `towards` (a point on its front side), seen by `view`.
    fn face(view: usize, a: (f64, f64), b: (f64, f64), towards: (f64, f64)) -> (WallRef, Face) {
        let (a, b, towards) = (DVec2::from(a), DVec2::from(b), DVec2::from(towards));
        let direction = (b - a).normalize();
        let mut normal = direction.perp();
        if normal.dot(towards - a) < 0.0 {
            normal = -normal;
        }
        (
            WallRef { view, wall: 0 },
            Face {
                ends: [a, b],
                direction,
                normal,
            },
        )
    }

    #[test]
    fn a_walk_tells_a_partition_from_a_notch_and_a_corner() {
        let cos_parallel = 10f64.to_radians().cos();
        let (p, q) = (DVec2::new(-2.0, 0.0), DVec2::new(2.0, 0.0));
        // Two faces of one wall 0.2 apart between the cameras: two rooms.
        let partition = [
            face(0, (-0.1, -2.0), (-0.1, 2.0), (-2.0, 0.0)),
            face(1, (0.1, -2.0), (0.1, 2.0), (2.0, 0.0)),
        ];
        assert!(matches!(
            walk(p, q, &partition, 0.2, 0.4, cos_parallel),
            Err(Barrier::Partition(passage)) if (passage.gap - 0.2).abs() < 1e-9
        ));
        // The two walls of a U's notch, 2 m apart: one room, through its notch.
        let notch = [
            face(0, (-1.0, -2.0), (-1.0, 2.0), (-2.0, 0.0)),
            face(1, (1.0, -2.0), (1.0, 2.0), (2.0, 0.0)),
        ];
        let passages = walk(p, q, &notch, 0.2, 0.4, cos_parallel).unwrap();
        assert_eq!(passages.len(), 1);
        assert!((passages[0].gap - 2.0).abs() < 1e-9);
        // An L's outer corner cut close: two perpendicular walls 0.2 apart along the walk.
        let corner = [
            face(0, (-0.1, -2.0), (-0.1, 0.05), (-2.0, 0.0)),
            face(1, (-0.1, 0.05), (2.0, 0.05), (2.0, 1.0)),
        ];
        let (p2, q2) = (DVec2::new(-2.0, -0.5), DVec2::new(1.0, 1.0));
        assert!(walk(p2, q2, &corner, 0.05, 0.4, cos_parallel).is_ok());
        // Leaving through a wall with nothing seen behind it.
        let lone = [face(0, (0.0, -2.0), (0.0, 2.0), (-2.0, 0.0))];
        assert!(matches!(
            walk(p, q, &lone, 0.2, 0.4, cos_parallel),
            Err(Barrier::WallWithNothingBehind(_))
        ));
        // Nothing between: one room.
        assert_eq!(walk(p, q, &[], 0.2, 0.4, cos_parallel).unwrap(), Vec::new());
    }

    #[test]
    fn floors_sharing_a_fifth_of_the_smaller_are_one_floor() {
        let a: Vec<(i64, i64)> = (0..100).map(|x| (x, 0)).collect();
        let b: Vec<(i64, i64)> = (80..200).map(|x| (x, 0)).collect();
        assert_eq!(shared_floor(&a, &b), Some(20)); // 20 of 100
        let c: Vec<(i64, i64)> = (90..200).map(|x| (x, 0)).collect();
        assert_eq!(shared_floor(&a, &c), None); // 10 of 100
        assert_eq!(shared_floor(&a, &[]), None);
        // A fifth of a small floor, but too few cells: a strip along a partition wall.
        let small: Vec<(i64, i64)> = (0..20).map(|x| (x, 0)).collect();
        let strip: Vec<(i64, i64)> = (15..60).map(|x| (x, 0)).collect();
        assert_eq!(shared_floor(&small, &strip), None); // 5 of 20
    }
}
