//! The final layout {P, L, J, W} from (possibly edited) clusters.
//!
//! Each wall cluster becomes one plane: the class direction, the members' length-weighted
//! mean position, the union of their extents, and the normal facing the members' cameras.
//! Two walls meet at a corner when a view showed them meeting, or when an end of each lies
//! within twice the merge proximity of their lines' intersection; each end takes its
//! nearest such corner. Walls are ordered by following corners around the room (open
//! chains, where a wall was never seen, are ordered by angle around the walls' centre).
//! Floor and ceiling bound the walls; their polygons join the walls' ends in that order.
//!
//! Geometry edits ([`Edit::MoveWall`] and the rest; [`assemble_edited`]) act on the walls
//! once they are made from the clusters, before corners are found, so the corners with a
//! moved or turned wall's neighbours follow it. An edit that would leave a wall of zero
//! length, a wall crossing another, or the ceiling at or under the floor is refused.

mod edits;
mod order;

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use super::Thresholds;
use crate::geom::Plane;
use crate::model::{
    Clusters, Edit, Layout, LayoutJunction, LayoutLine, LayoutPlane, PlaneKind, RegionRef, Scale,
    ViewPlanes, WallEnd, WallGeometry, WallRef,
};

/// What a scale edit measured.
#[derive(Clone, Copy, Debug)]
enum Known {
    /// A wall's length.
    Wall(WallRef),
    /// The distance between two wall ends.
    Distance(WallEnd, WallEnd),
    /// A camera's height over the floor.
    CameraHeight(usize),
}
use crate::{Error, Result};
use edits::{apply_geometry_edits, check_edited_walls, find_wall};
use order::{close_open_ends, wall_order};

struct Wall {
    cluster: usize,
    direction: DVec2,
    position: f64,
    extent: (f64, f64),
    members: Vec<usize>,
    sign: f64,
    /// Corner (layout x-z) and the other wall, per end (0 = extent.0, 1 = extent.1).
    corners: [Option<(DVec2, usize, f64)>; 2],
    /// The id of a wall drawn by hand.
    drawn: Option<usize>,
    /// Ends put in place by hand free of any corner ([`Edit::MoveWallEnd`] without
    /// `with`): they take no corner.
    pinned: [bool; 2],
    /// Whether a geometry edit touched it (then it may not cross another wall).
    edited: bool,
}

impl Wall {
    fn normal_2d(&self) -> DVec2 {
        DVec2::new(-self.direction.y, self.direction.x)
    }
    fn point(&self, along: f64) -> DVec2 {
        self.direction * along + self.normal_2d() * self.position
    }
    fn end(&self, e: usize) -> DVec2 {
        self.point(if e == 0 { self.extent.0 } else { self.extent.1 })
    }
}

fn line_intersection(a: &Wall, b: &Wall) -> Option<DVec2> {
    // m_a·x = p_a, m_b·x = p_b.
    let (ma, mb) = (a.normal_2d(), b.normal_2d());
    let det = ma.x * mb.y - ma.y * mb.x;
    if det.abs() < 20f64.to_radians().sin() {
        return None;
    }
    Some(DVec2::new(
        (a.position * mb.y - ma.y * b.position) / det,
        (ma.x * b.position - a.position * mb.x) / det,
    ))
}

/// Assembles the layout from g1's views and g2's (possibly edited) clusters.
pub fn assemble(
    views: &[ViewPlanes],
    clusters: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
) -> Result<Layout> {
    assemble_edited(views, clusters, scale, thresholds, &[])
}

/// [`assemble`], with the geometry edits among `edits` applied in order (cluster edits
/// are skipped: they are applied to `clusters` already, [`crate::edit::apply_all`]).
pub fn assemble_edited(
    views: &[ViewPlanes],
    clusters: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
    edits: &[Edit],
) -> Result<Layout> {
    // The scale is what the last scale edit made it when it was given: the edits after
    // it (a floor moved, a wall lengthened) keep it, and their lengths change instead.
    let fixed_scale = match edits.iter().rposition(Edit::sets_scale) {
        Some(k) if k + 1 < edits.len() => {
            assemble_edited(views, clusters, scale, thresholds, &edits[..=k])?.metres_per_unit
        }
        _ => None,
    };
    let world_from_layout = clusters.world_from_layout;
    let layout_from_world = world_from_layout.inverse();
    let up = world_from_layout.rotation.y_axis;
    let wall_of = |view: usize, wall: usize| {
        views
            .iter()
            .find(|v| v.view == view)
            .and_then(|v| v.walls.get(wall))
            .ok_or_else(|| {
                Error::Invalid(format!("assemble: view {view} has no wall segment {wall}"))
            })
    };
    // Heights (layout y).
    let height_of = |plane: &Option<Plane>| {
        plane.map(|p| {
            let n = layout_from_world.transform_vector(p.normal);
            let d = p.transformed(&layout_from_world).offset;
            -d / n.y
        })
    };
    let floor_y = height_of(&clusters.floor);
    let ceiling_y = height_of(&clusters.ceiling);
    let origin_height = world_from_layout.translation.dot(up);
    let mut low = f64::INFINITY;
    let mut high = f64::NEG_INFINITY;
    // Walls from clusters.
    let mut by_cluster: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, s) in clusters.segments.iter().enumerate() {
        by_cluster.entry(s.cluster).or_default().push(i);
    }
    let mut walls: Vec<Wall> = Vec::new();
    for (&cluster, members) in &by_cluster {
        let longest = members
            .iter()
            .copied()
            .max_by(|&a, &b| {
                clusters.segments[a]
                    .length()
                    .total_cmp(&clusters.segments[b].length())
            })
            .ok_or_else(|| Error::Invalid(format!("assemble: cluster {cluster} is empty")))?;
        let direction = clusters.segments[longest].direction;
        let normal = DVec2::new(-direction.y, direction.x);
        let (mut weighted, mut total) = (0.0, 0.0);
        let mut extent = (f64::INFINITY, f64::NEG_INFINITY);
        let mut sign = 0.0;
        for &m in members {
            let s = &clusters.segments[m];
            // Re-project the member's snapped ends on this wall's direction (members of a
            // hand-merged cluster may come from another class).
            let (a, b) = (s.rotated[0].dot(direction), s.rotated[1].dot(direction));
            extent = (extent.0.min(a.min(b)), extent.1.max(a.max(b)));
            let w = s.length().max(1e-9);
            weighted += w * (s.rotated[0] + s.rotated[1]).dot(normal) / 2.0;
            total += w;
            let segment = wall_of(s.region.view, s.wall)?;
            let n = layout_from_world.transform_vector(segment.fit.plane.normal);
            sign += DVec2::new(n.x, n.z).dot(normal) * segment.fit.weight;
            low = low.min(segment.height_range.0 - origin_height);
            high = high.max(segment.height_range.1 - origin_height);
        }
        walls.push(Wall {
            cluster,
            direction,
            position: weighted / total,
            extent,
            members: members.clone(),
            sign: if sign >= 0.0 { 1.0 } else { -1.0 },
            corners: [None, None],
            drawn: None,
            pinned: [false, false],
            edited: false,
        });
    }
    let mut floor_y = floor_y.or((low.is_finite()).then_some(low));
    let mut ceiling_y = ceiling_y.or((high.is_finite()).then_some(high));
    let known_length =
        apply_geometry_edits(&mut walls, clusters, &mut floor_y, &mut ceiling_y, edits)?;
    // Observed adjacency between clusters.
    let cluster_index: BTreeMap<usize, usize> = walls
        .iter()
        .enumerate()
        .map(|(i, w)| (w.cluster, i))
        .collect();
    let mut observed = vec![vec![false; walls.len()]; walls.len()];
    for s in &clusters.segments {
        let segment = wall_of(s.region.view, s.wall)?;
        for &(other, _) in &segment.adjacent {
            if let Some(t) = clusters
                .segments
                .iter()
                .find(|t| t.region.view == s.region.view && t.wall == other)
                && let (Some(&a), Some(&b)) =
                    (cluster_index.get(&s.cluster), cluster_index.get(&t.cluster))
                && a != b
            {
                observed[a][b] = true;
                observed[b][a] = true;
            }
        }
    }
    // Corners.
    let reach = 2.0 * thresholds.merge_proximity;
    for a in 0..walls.len() {
        for b in a + 1..walls.len() {
            let Some(x) = line_intersection(&walls[a], &walls[b]) else {
                continue;
            };
            let nearest_end = |w: &Wall| {
                let along = x.dot(w.direction);
                let (d0, d1) = ((along - w.extent.0).abs(), (along - w.extent.1).abs());
                if d0 <= d1 { (0, d0) } else { (1, d1) }
            };
            let (ea, da) = nearest_end(&walls[a]);
            let (eb, db) = nearest_end(&walls[b]);
            let near = da <= reach && db <= reach;
            if !(observed[a][b] && da.max(db) <= 4.0 * reach || near) {
                continue;
            }
            let score = da + db - if observed[a][b] { reach } else { 0.0 };
            for (w, e, other) in [(a, ea, b), (b, eb, a)] {
                if !walls[w].pinned[e] && walls[w].corners[e].is_none_or(|(_, _, s)| score < s) {
                    walls[w].corners[e] = Some((x, other, score));
                }
            }
        }
    }
    // A corner holds only if both walls chose it.
    for a in 0..walls.len() {
        for e in 0..2 {
            if let Some((_, b, _)) = walls[a].corners[e]
                && !walls[b]
                    .corners
                    .iter()
                    .any(|c| c.is_some_and(|(_, o, _)| o == a))
            {
                walls[a].corners[e] = None;
            }
        }
    }
    for w in &mut walls {
        for e in 0..2 {
            if let Some((x, _, _)) = w.corners[e] {
                let along = x.dot(w.direction);
                if e == 0 {
                    w.extent.0 = along;
                } else {
                    w.extent.1 = along;
                }
            }
        }
        if w.extent.0 > w.extent.1 {
            w.extent = (w.extent.1, w.extent.0);
            w.corners.swap(0, 1);
        }
    }
    // Sight lines: from each camera (layout x-z) to points along the segments it saw.
    let mut sight_lines: Vec<(DVec2, DVec2)> = Vec::new();
    for s in &clusters.segments {
        if let Some(view) = views.iter().find(|v| v.view == s.region.view) {
            let c = layout_from_world.transform_point(view.camera_centre);
            let camera = DVec2::new(c.x, c.z);
            for k in 0..5 {
                let t = (k as f64 + 0.5) / 5.0;
                sight_lines.push((camera, s.snapped[0] + (s.snapped[1] - s.snapped[0]) * t));
            }
        }
    }
    close_open_ends(&mut walls, &sight_lines, thresholds);
    check_edited_walls(&walls, thresholds)?;
    let metres_per_unit = match known_length {
        Some((known, length_m)) => {
            let end_point = |e: &WallEnd| -> Result<DVec2> {
                let w = find_wall(&walls, clusters, e.wall)?;
                Ok(walls[w].end(e.end))
            };
            let (length, what) = match known {
                Known::Wall(wall) => {
                    let w = find_wall(&walls, clusters, wall)?;
                    (walls[w].extent.1 - walls[w].extent.0, wall.describe())
                }
                Known::Distance(a, b) => (
                    end_point(&a)?.distance(end_point(&b)?),
                    format!("{} to {}", a.describe(), b.describe()),
                ),
                Known::CameraHeight(view) => {
                    let camera = views.iter().find(|v| v.view == view).ok_or_else(|| {
                        Error::Invalid(format!("edit: there is no view {view} with a camera"))
                    })?;
                    let floor = floor_y.ok_or_else(|| {
                        Error::Invalid(
                            "edit: a camera's height needs a floor, and no view saw one".into(),
                        )
                    })?;
                    (
                        layout_from_world.transform_point(camera.camera_centre).y - floor,
                        format!("the camera of view {view} over the floor"),
                    )
                }
            };
            if length <= 1e-9 {
                return Err(Error::Invalid(format!(
                    "edit: {what} has no length to measure ({length:.3} run units)"
                )));
            }
            Some(length_m / length)
        }
        None => (scale == Scale::Metric).then_some(1.0),
    };
    let order = wall_order(&walls);
    let mut layout = build_layout(clusters, scale, &walls, &order, floor_y, ceiling_y)?;
    layout.metres_per_unit = fixed_scale.or(metres_per_unit);
    Ok(layout)
}

/// The index in `walls` of the wall `wall` names.
fn build_layout(
    clusters: &Clusters,
    scale: Scale,
    walls: &[Wall],
    order: &[usize],
    floor_y: Option<f64>,
    ceiling_y: Option<f64>,
) -> Result<Layout> {
    let world_from_layout = clusters.world_from_layout;
    let to_world = |p: DVec2, y: f64| world_from_layout.transform_point(DVec3::new(p.x, y, p.y));
    let mut planes: Vec<LayoutPlane> = Vec::new();
    let (bottom, top) = (floor_y.unwrap_or(0.0), ceiling_y.unwrap_or(0.0));
    // The floor and ceiling polygons: the outline through the walls' ends in order, as
    // `Layout::measurements` measures it.
    let ends: Vec<[DVec2; 2]> = order
        .iter()
        .map(|&w| [walls[w].end(0), walls[w].end(1)])
        .collect();
    let outline = crate::model::outline_of_walls(&ends).corners;
    let floor_index = clusters.floor.map(|plane| {
        planes.push(LayoutPlane {
            id: planes.len(),
            kind: PlaneKind::Floor,
            plane,
            polygon: outline.iter().map(|p| to_world(*p, bottom)).collect(),
            members: clusters.floor_members.clone(),
            wall: None,
        });
        planes.len() - 1
    });
    let ceiling_index = clusters.ceiling.map(|plane| {
        planes.push(LayoutPlane {
            id: planes.len(),
            kind: PlaneKind::Ceiling,
            plane,
            polygon: outline.iter().rev().map(|p| to_world(*p, top)).collect(),
            members: clusters.ceiling_members.clone(),
            wall: None,
        });
        planes.len() - 1
    });
    let mut wall_plane = vec![usize::MAX; walls.len()];
    let mut wall_order = Vec::new();
    for &w in order {
        let wall = &walls[w];
        let normal_2d = wall.normal_2d() * wall.sign;
        let normal = world_from_layout.transform_vector(DVec3::new(normal_2d.x, 0.0, normal_2d.y));
        let point = to_world(wall.point(wall.extent.0), bottom);
        let plane = Plane::from_point_normal(point, normal)?;
        let members: Vec<RegionRef> = wall
            .members
            .iter()
            .map(|&m| clusters.segments[m].region)
            .collect();
        let (a, b) = (wall.end(0), wall.end(1));
        wall_plane[w] = planes.len();
        wall_order.push(planes.len());
        planes.push(LayoutPlane {
            id: planes.len(),
            kind: PlaneKind::Wall,
            plane,
            polygon: vec![
                to_world(a, bottom),
                to_world(b, bottom),
                to_world(b, top),
                to_world(a, top),
            ],
            members,
            wall: Some(WallGeometry {
                direction: wall.direction,
                position: wall.position,
                extent: wall.extent,
                height: (bottom, top),
                cluster: wall.cluster,
                drawn: wall.drawn,
            }),
        });
    }
    // Lines: wall/floor, wall/ceiling, and wall/wall at corners.
    let mut lines: Vec<LayoutLine> = Vec::new();
    for &w in order {
        let wall = &walls[w];
        let (a, b) = (wall.end(0), wall.end(1));
        if let (Some(f), Some(y)) = (floor_index, floor_y) {
            lines.push(LayoutLine {
                planes: [wall_plane[w], f],
                endpoints: [to_world(a, y), to_world(b, y)],
            });
        }
        if let (Some(c), Some(y)) = (ceiling_index, ceiling_y) {
            lines.push(LayoutLine {
                planes: [wall_plane[w], c],
                endpoints: [to_world(a, y), to_world(b, y)],
            });
        }
        for corner in wall.corners.iter().flatten() {
            let (x, other, _) = *corner;
            if other > w {
                lines.push(LayoutLine {
                    planes: [wall_plane[w], wall_plane[other]],
                    endpoints: [to_world(x, bottom), to_world(x, top)],
                });
            }
        }
    }
    // Junctions: line ends, merged where they coincide.
    let mut junctions: Vec<LayoutJunction> = Vec::new();
    let tolerance = 1e-6 * (1.0 + (top - bottom).abs());
    for (l, line) in lines.iter().enumerate() {
        for p in line.endpoints {
            let j = match junctions
                .iter()
                .position(|j| j.point.distance(p) <= tolerance)
            {
                Some(j) => j,
                None => {
                    junctions.push(LayoutJunction {
                        point: p,
                        planes: Vec::new(),
                        lines: Vec::new(),
                    });
                    junctions.len() - 1
                }
            };
            let junction = &mut junctions[j];
            junction.lines.push(l);
            for plane in line.planes {
                if !junction.planes.contains(&plane) {
                    junction.planes.push(plane);
                }
            }
        }
    }
    for j in &mut junctions {
        j.planes.sort_unstable();
        j.lines.sort_unstable();
        j.lines.dedup();
    }
    let mut plane_adjacency = vec![vec![0u8; planes.len()]; planes.len()];
    for line in &lines {
        let [a, b] = line.planes;
        plane_adjacency[a][b] = 1;
        plane_adjacency[b][a] = 1;
    }
    let mut line_adjacency = vec![vec![0u8; lines.len()]; lines.len()];
    for j in &junctions {
        for &a in &j.lines {
            for &b in &j.lines {
                if a != b {
                    line_adjacency[a][b] = 1;
                }
            }
        }
    }
    Ok(Layout {
        scale,
        metres_per_unit: (scale == Scale::Metric).then_some(1.0),
        world_from_layout,
        floor_y,
        ceiling_y,
        planes,
        lines,
        junctions,
        plane_adjacency,
        line_adjacency,
        wall_order,
    })
}
