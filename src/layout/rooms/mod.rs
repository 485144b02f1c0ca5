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

mod evidence;
#[cfg(test)]
mod tests;

pub use evidence::CLOSED_COVERAGE_DEG;
use evidence::*;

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
