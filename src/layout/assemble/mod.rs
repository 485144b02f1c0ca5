//! The final layout {P, L, J, W} from (possibly edited) clusters, in two phases.
//!
//! [`draft`] makes one wall a cluster: the class direction, the members' length-weighted
//! mean position, the union of their extents, and the normal facing the members' cameras,
//! with the floor and ceiling heights. [`assemble_draft`] then finds the corners: two
//! walls meet when a view showed them meeting, or when an end of each lies within twice
//! the merge proximity of their lines' intersection; each end takes its nearest such
//! corner. Walls are ordered by following corners around the room (open chains, where a
//! wall was never seen, are ordered by angle around the walls' centre). Floor and ceiling
//! bound the walls; their polygons join the walls' ends in that order.
//!
//! Hand geometry edits act on the [`Draft`] between the two phases ([`crate::edit`]), so
//! the corners with a moved or turned wall's neighbours follow it. A wall an edit touched
//! that ends with no length or crossing another wall is refused here.

mod order;

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use super::Thresholds;
use crate::geom::Plane;
use crate::model::{
    Clusters, Layout, LayoutJunction, LayoutLine, LayoutPlane, PlaneKind, RegionRef, Scale,
    ViewPlanes, WallGeometry, WallRef, WallSegment,
};
use crate::{Error, Result};
use order::{close_open_ends, segments_cross, wall_order};

/// One wall of a [`Draft`]: a line in the layout x-z plane (run units) with an extent
/// along it, before corners are found.
#[derive(Clone, Debug)]
pub struct DraftWall {
    /// The wall cluster it came from (for a drawn wall, a number past every cluster's).
    pub cluster: usize,
    /// Unit direction along the wall (layout x-z).
    pub direction: DVec2,
    /// Position along the normal `(-direction.y, direction.x)`, run units.
    pub position: f64,
    /// Extent along `direction` (run units), `extent.0 < extent.1` once assembled.
    pub extent: (f64, f64),
    /// Indices in `Clusters::segments` of its members (none for a drawn wall).
    pub members: Vec<usize>,
    /// +1 or −1: the side of the line the room is on, relative to the normal.
    pub sign: f64,
    /// Corner (layout x-z), the other wall and the corner's score, per end (0 = extent.0,
    /// 1 = extent.1); found by [`assemble_draft`].
    corners: [Option<(DVec2, usize, f64)>; 2],
    /// The id of a wall drawn by hand.
    pub drawn: Option<usize>,
    /// Ends put in place by hand free of any corner: they take no corner.
    pub pinned: [bool; 2],
    /// Whether a hand edit touched it (then it may not cross another wall).
    pub edited: bool,
}

impl DraftWall {
    /// A wall drawn by hand with id `id` from `from` to `to` (layout x-z, run units), the
    /// room on the side `sign` of its normal; `None` when the two ends coincide.
    pub fn drawn(id: usize, cluster: usize, from: DVec2, to: DVec2, sign: f64) -> Option<Self> {
        let direction = (to - from).try_normalize()?;
        let normal = DVec2::new(-direction.y, direction.x);
        Some(DraftWall {
            cluster,
            direction,
            position: from.dot(normal),
            extent: (from.dot(direction), to.dot(direction)),
            members: Vec::new(),
            sign,
            corners: [None, None],
            drawn: Some(id),
            pinned: [false, false],
            edited: true,
        })
    }

    /// The unit normal of the wall's line, `(-direction.y, direction.x)`.
    pub fn normal_2d(&self) -> DVec2 {
        DVec2::new(-self.direction.y, self.direction.x)
    }

    /// The point of the wall's line at `along` (run units along `direction`).
    pub fn point(&self, along: f64) -> DVec2 {
        self.direction * along + self.normal_2d() * self.position
    }

    /// End `e` (0 at `extent.0`, 1 at `extent.1`), layout x-z.
    pub fn end(&self, e: usize) -> DVec2 {
        self.point(if e == 0 { self.extent.0 } else { self.extent.1 })
    }

    /// Where the two walls' lines cross (layout x-z); `None` when they are within 20° of
    /// parallel.
    pub fn intersection(&self, other: &DraftWall) -> Option<DVec2> {
        // m_a·x = p_a, m_b·x = p_b.
        let (ma, mb) = (self.normal_2d(), other.normal_2d());
        let det = ma.x * mb.y - ma.y * mb.x;
        if det.abs() < 20f64.to_radians().sin() {
            return None;
        }
        Some(DVec2::new(
            (self.position * mb.y - ma.y * other.position) / det,
            (ma.x * other.position - self.position * mb.x) / det,
        ))
    }
}

/// The walls made from the clusters and the floor and ceiling heights (layout y, run
/// units), before corners: what hand geometry edits change.
#[derive(Clone, Debug)]
pub struct Draft {
    /// One wall a cluster, in cluster order, then the walls drawn by hand.
    pub walls: Vec<DraftWall>,
    /// Floor height (layout y): the floor cluster's, else the lowest wall point seen.
    pub floor_y: Option<f64>,
    /// Ceiling height (layout y): the ceiling cluster's, else the highest wall point seen.
    pub ceiling_y: Option<f64>,
}

impl Draft {
    /// The index in `walls` of the wall `wall` names (a detected wall by a member region,
    /// a drawn one by its id); the error says it is not in the layout.
    pub fn find(&self, clusters: &Clusters, wall: WallRef) -> Result<usize> {
        let found = match wall {
            WallRef::Region(region) => self.walls.iter().position(|w| {
                w.members
                    .iter()
                    .any(|&m| clusters.segments[m].region == region)
            }),
            WallRef::Drawn(id) => self.walls.iter().position(|w| w.drawn == Some(id)),
        };
        found.ok_or_else(|| {
            Error::Invalid(format!(
                "edit: {} is not in the layout (any more)",
                wall.describe()
            ))
        })
    }
}

fn wall_of(views: &[ViewPlanes], view: usize, wall: usize) -> Result<&WallSegment> {
    views
        .iter()
        .find(|v| v.view == view)
        .and_then(|v| v.walls.get(wall))
        .ok_or_else(|| Error::Invalid(format!("assemble: view {view} has no wall segment {wall}")))
}

/// Assembles the layout from g1's views and g2's (possibly edited) clusters, with no
/// geometry edits: [`assemble_draft`] of [`draft`].
pub fn assemble(
    views: &[ViewPlanes],
    clusters: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
) -> Result<Layout> {
    let draft = draft(views, clusters)?;
    assemble_draft(views, clusters, scale, thresholds, draft)
}

/// The first phase: one wall a cluster and the floor and ceiling heights.
pub fn draft(views: &[ViewPlanes], clusters: &Clusters) -> Result<Draft> {
    let world_from_layout = clusters.world_from_layout;
    let layout_from_world = world_from_layout.inverse();
    let up = world_from_layout.rotation.y_axis;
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
    let mut by_cluster: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, s) in clusters.segments.iter().enumerate() {
        by_cluster.entry(s.cluster).or_default().push(i);
    }
    let mut walls: Vec<DraftWall> = Vec::new();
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
            let segment = wall_of(views, s.region.view, s.wall)?;
            let n = layout_from_world.transform_vector(segment.fit.plane.normal);
            sign += DVec2::new(n.x, n.z).dot(normal) * segment.fit.weight;
            low = low.min(segment.height_range.0 - origin_height);
            high = high.max(segment.height_range.1 - origin_height);
        }
        walls.push(DraftWall {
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
    Ok(Draft {
        walls,
        floor_y: floor_y.or((low.is_finite()).then_some(low)),
        ceiling_y: ceiling_y.or((high.is_finite()).then_some(high)),
    })
}

/// The second phase: the corners of the draft's walls (seen or near), the room closed
/// where the views left it open, the walls' order, and the layout's planes, lines and
/// junctions. `metres_per_unit` is 1 for a metric run, else `None` (a scale edit sets it,
/// [`crate::edit`]). A wall an edit touched that has no length or crosses another is the
/// error.
pub fn assemble_draft(
    views: &[ViewPlanes],
    clusters: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
    draft: Draft,
) -> Result<Layout> {
    let Draft {
        mut walls,
        floor_y,
        ceiling_y,
    } = draft;
    let layout_from_world = clusters.world_from_layout.inverse();
    // Observed adjacency between clusters.
    let cluster_index: BTreeMap<usize, usize> = walls
        .iter()
        .enumerate()
        .map(|(i, w)| (w.cluster, i))
        .collect();
    let mut observed = vec![vec![false; walls.len()]; walls.len()];
    for s in &clusters.segments {
        let segment = wall_of(views, s.region.view, s.wall)?;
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
            let Some(x) = walls[a].intersection(&walls[b]) else {
                continue;
            };
            let nearest_end = |w: &DraftWall| {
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
    let order = wall_order(&walls);
    build_layout(clusters, scale, &walls, &order, floor_y, ceiling_y)
}

/// Refuses a layout where a wall a hand edit touched has (almost) no length or crosses
/// another wall (beyond the intersection margin from their ends).
fn check_edited_walls(walls: &[DraftWall], thresholds: &Thresholds) -> Result<()> {
    let slack = thresholds.intersection_margin;
    let name = |w: &DraftWall| match w.drawn {
        Some(id) => WallRef::Drawn(id).describe(),
        None => format!("wall cluster {}", w.cluster),
    };
    for (a, wall) in walls.iter().enumerate() {
        if !wall.edited {
            continue;
        }
        if wall.extent.1 - wall.extent.0 <= 1e-6 {
            return Err(Error::Invalid(format!(
                "edit: {} would have no length",
                name(wall)
            )));
        }
        for (b, other) in walls.iter().enumerate() {
            if a != b && segments_cross(wall.end(0), wall.end(1), other.end(0), other.end(1), slack)
            {
                return Err(Error::Invalid(format!(
                    "edit: {} would cross {}",
                    name(wall),
                    name(other)
                )));
            }
        }
    }
    Ok(())
}

fn build_layout(
    clusters: &Clusters,
    scale: Scale,
    walls: &[DraftWall],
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
        openings: Vec::new(),
    })
}
