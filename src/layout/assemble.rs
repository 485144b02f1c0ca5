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

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use super::Thresholds;
use crate::geom::Plane;
use crate::model::{
    Clusters, Edit, Layout, LayoutJunction, LayoutLine, LayoutPlane, PlaneKind, RegionRef, Scale,
    Surface, ViewPlanes, WallEnd, WallGeometry, WallRef,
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
fn find_wall(walls: &[Wall], clusters: &Clusters, wall: WallRef) -> Result<usize> {
    let found = match wall {
        WallRef::Region(region) => walls.iter().position(|w| {
            w.members
                .iter()
                .any(|&m| clusters.segments[m].region == region)
        }),
        WallRef::Drawn(id) => walls.iter().position(|w| w.drawn == Some(id)),
    };
    found.ok_or_else(|| {
        Error::Invalid(format!(
            "edit: {} is not in the layout (any more)",
            wall.describe()
        ))
    })
}

fn finite(value: f64, what: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::Invalid(format!(
            "edit: {what} must be a finite number, got {value}"
        )))
    }
}

/// Applies the geometry edits to the walls made from the clusters and to the floor and
/// ceiling heights (layout y); returns the last known length (wall, metres), measured
/// once the corners are set.
fn apply_geometry_edits(
    walls: &mut Vec<Wall>,
    clusters: &Clusters,
    floor_y: &mut Option<f64>,
    ceiling_y: &mut Option<f64>,
    edits: &[Edit],
) -> Result<Option<(Known, f64)>> {
    let mut known = None;
    let positive = |value: f64, what: &str| {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Error::Invalid(format!(
                "edit: {what} must be a positive number of metres, got {value}"
            )))
        }
    };
    let first_drawn_cluster = clusters
        .segments
        .iter()
        .map(|s| s.cluster + 1)
        .max()
        .unwrap_or(0);
    for edit in edits {
        match edit {
            Edit::Merge { .. }
            | Edit::Split { .. }
            | Edit::Move { .. }
            | Edit::NotWall { .. }
            | Edit::SetKind { .. } => {}
            Edit::MoveWall { wall, offset } => {
                let w = find_wall(walls, clusters, *wall)?;
                walls[w].position += finite(*offset, "a wall's offset")?;
                walls[w].edited = true;
            }
            Edit::RotateWall { wall, angle_rad } => {
                let angle = finite(*angle_rad, "a wall's angle")?;
                let w = find_wall(walls, clusters, *wall)?;
                let wall = &mut walls[w];
                let centre = (wall.end(0) + wall.end(1)) / 2.0;
                let half = (wall.extent.1 - wall.extent.0) / 2.0;
                let direction = DVec2::from_angle(angle).rotate(wall.direction);
                let normal = DVec2::new(-direction.y, direction.x);
                let along = centre.dot(direction);
                wall.direction = direction;
                wall.position = centre.dot(normal);
                wall.extent = (along - half, along + half);
                wall.edited = true;
            }
            Edit::MoveWallEnd {
                wall,
                end,
                along,
                with,
            } => {
                let along = finite(*along, "a wall end's position")?;
                if *end > 1 {
                    return Err(Error::Invalid(format!(
                        "edit: a wall has ends 0 and 1, not {end}"
                    )));
                }
                let w = find_wall(walls, clusters, *wall)?;
                set_end(&mut walls[w], *end, along, &edit_wall_name(edit))?;
                walls[w].edited = true;
                match with {
                    // Free of its corner: the end stays where it is put.
                    None => walls[w].pinned[*end] = true,
                    // The corner moves: the other wall is shifted parallel to itself
                    // through the new end, and its nearer end put there, so the two
                    // meet there again when corners are found.
                    Some(other) => {
                        let o = find_wall(walls, clusters, *other)?;
                        let corner = walls[w].point(along);
                        if o == w || line_intersection(&walls[o], &walls[w]).is_none() {
                            return Err(Error::Invalid(format!(
                                "edit: {} cannot share a corner with {}",
                                other.describe(),
                                edit_wall_name(edit)
                            )));
                        }
                        let moved = &mut walls[o];
                        moved.position = corner.dot(moved.normal_2d());
                        let at = corner.dot(moved.direction);
                        let nearer =
                            usize::from((at - moved.extent.1).abs() < (at - moved.extent.0).abs());
                        set_end(moved, nearer, at, &other.describe())?;
                        moved.edited = true;
                    }
                }
            }
            Edit::AddWall { id, from, to } => {
                if walls.iter().any(|w| w.drawn == Some(*id)) {
                    return Err(Error::Invalid(format!(
                        "edit: a wall drawn with id {id} exists already"
                    )));
                }
                let a = DVec2::new(
                    finite(from[0], "a wall's end")?,
                    finite(from[1], "a wall's end")?,
                );
                let b = DVec2::new(
                    finite(to[0], "a wall's end")?,
                    finite(to[1], "a wall's end")?,
                );
                let Some(direction) = (b - a).try_normalize() else {
                    return Err(Error::Invalid(
                        "edit: a drawn wall needs two different ends".into(),
                    ));
                };
                let normal = DVec2::new(-direction.y, direction.x);
                // The normal faces the room: towards the other walls' centre.
                let others: Vec<DVec2> =
                    walls.iter().map(|w| (w.end(0) + w.end(1)) / 2.0).collect();
                let centre = if others.is_empty() {
                    (a + b) / 2.0 + normal
                } else {
                    others.iter().sum::<DVec2>() / others.len() as f64
                };
                let sign = if (centre - a).dot(normal) >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                walls.push(Wall {
                    cluster: first_drawn_cluster + id,
                    direction,
                    position: a.dot(normal),
                    extent: (a.dot(direction), b.dot(direction)),
                    members: Vec::new(),
                    sign,
                    corners: [None, None],
                    drawn: Some(*id),
                    pinned: [false, false],
                    edited: true,
                });
            }
            Edit::DeleteWall { wall } => {
                let w = find_wall(walls, clusters, *wall)?;
                walls.remove(w);
            }
            Edit::SetHeight { surface, y } => {
                let y = finite(*y, "a height")?;
                match surface {
                    Surface::Floor => *floor_y = Some(y),
                    Surface::Ceiling => *ceiling_y = Some(y),
                }
                if let (Some(f), Some(c)) = (*floor_y, *ceiling_y)
                    && c <= f
                {
                    return Err(Error::Invalid(format!(
                        "edit: the ceiling ({c:.3}) would be at or under the floor ({f:.3})"
                    )));
                }
            }
            Edit::SetKnownLength { wall, length_m } => {
                let length_m = positive(*length_m, "a known length")?;
                find_wall(walls, clusters, *wall)?;
                known = Some((Known::Wall(*wall), length_m));
            }
            Edit::SetKnownDistance { from, to, length_m } => {
                let length_m = positive(*length_m, "a known distance")?;
                for e in [from, to] {
                    if e.end > 1 {
                        return Err(Error::Invalid(format!(
                            "edit: a wall has ends 0 and 1, not {}",
                            e.end
                        )));
                    }
                    find_wall(walls, clusters, e.wall)?;
                }
                if from == to {
                    return Err(Error::Invalid(
                        "edit: a known distance needs two different wall ends".into(),
                    ));
                }
                known = Some((Known::Distance(*from, *to), length_m));
            }
            Edit::SetCameraHeight { view, height_m } => {
                let height_m = positive(*height_m, "a camera's height")?;
                known = Some((Known::CameraHeight(*view), height_m));
            }
        }
    }
    Ok(known)
}

/// Puts end `end` of `wall` at `along`; an error naming `name` when that leaves it with
/// no length or turned round.
fn set_end(wall: &mut Wall, end: usize, along: f64, name: &str) -> Result<()> {
    if end == 0 {
        wall.extent.0 = along;
    } else {
        wall.extent.1 = along;
    }
    if wall.extent.0 >= wall.extent.1 {
        return Err(Error::Invalid(format!(
            "edit: end {end} of {name} at {along:.3} would leave it with no length (or turned round)"
        )));
    }
    Ok(())
}

fn edit_wall_name(edit: &Edit) -> String {
    match edit {
        Edit::MoveWall { wall, .. }
        | Edit::RotateWall { wall, .. }
        | Edit::MoveWallEnd { wall, .. }
        | Edit::DeleteWall { wall }
        | Edit::SetKnownLength { wall, .. } => wall.describe(),
        Edit::AddWall { id, .. } => WallRef::Drawn(*id).describe(),
        _ => "the wall".into(),
    }
}

/// Refuses a layout where a wall a geometry edit touched has (almost) no length or
/// crosses another wall (beyond the intersection margin from their ends).
fn check_edited_walls(walls: &[Wall], thresholds: &Thresholds) -> Result<()> {
    let slack = thresholds.intersection_margin;
    let name = |w: &Wall| match w.drawn {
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

/// Whether the 2D segments `p0–p1` and `q0–q1` cross (strictly, beyond `slack` from
/// their ends).
fn segments_cross(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2, slack: f64) -> bool {
    let d = p1 - p0;
    let e = q1 - q0;
    let denominator = d.perp_dot(e);
    if denominator.abs() < 1e-12 {
        return false;
    }
    let t = (q0 - p0).perp_dot(e) / denominator;
    let u = (q0 - p0).perp_dot(d) / denominator;
    let (lp, lq) = (d.length().max(1e-12), e.length().max(1e-12));
    t * lp > slack && (1.0 - t) * lp > slack && u * lq > slack && (1.0 - u) * lq > slack
}

/// Closes the room where views left it open: two open wall ends whose walls, extended
/// forward, meet without crossing another wall or a camera's line of sight to a wall it
/// saw are joined at that corner (nearest pairs first). Parallel open ends stay open,
/// since joining them would invent a wall.
fn close_open_ends(walls: &mut [Wall], sight_lines: &[(DVec2, DVec2)], thresholds: &Thresholds) {
    let slack = thresholds.intersection_margin;
    let mut candidates = Vec::new();
    for a in 0..walls.len() {
        for b in a + 1..walls.len() {
            let Some(x) = line_intersection(&walls[a], &walls[b]) else {
                continue;
            };
            // The extension needed at each wall's end towards x (only forward: beyond
            // the end, never cutting the wall short by more than the slack).
            let extension = |w: &Wall| -> Option<(usize, f64)> {
                let along = x.dot(w.direction);
                if along >= w.extent.1 - slack && w.corners[1].is_none() && !w.pinned[1] {
                    Some((1, along - w.extent.1))
                } else if along <= w.extent.0 + slack && w.corners[0].is_none() && !w.pinned[0] {
                    Some((0, w.extent.0 - along))
                } else {
                    None
                }
            };
            let (Some((ea, la)), Some((eb, lb))) = (extension(&walls[a]), extension(&walls[b]))
            else {
                continue;
            };
            candidates.push((la.max(0.0) + lb.max(0.0), a, ea, b, eb, x));
        }
    }
    candidates.sort_by(|p, q| p.0.total_cmp(&q.0));
    for (_, a, ea, b, eb, x) in candidates {
        if walls[a].corners[ea].is_some() || walls[b].corners[eb].is_some() {
            continue;
        }
        let blocked = [(a, ea), (b, eb)].iter().any(|&(w, e)| {
            let start = walls[w].end(e);
            walls.iter().enumerate().any(|(o, other)| {
                o != a && o != b && segments_cross(start, x, other.end(0), other.end(1), slack)
            }) || sight_lines
                .iter()
                .any(|&(c, p)| segments_cross(start, x, c, p, slack))
        });
        if blocked {
            continue;
        }
        for (w, e, other) in [(a, ea, b), (b, eb, a)] {
            walls[w].corners[e] = Some((x, other, f64::INFINITY));
            let along = x.dot(walls[w].direction);
            if e == 0 {
                walls[w].extent.0 = along;
            } else {
                walls[w].extent.1 = along;
            }
        }
    }
}

/// Walls in order around the room: follow corners; chains ordered by angle.
fn wall_order(walls: &[Wall]) -> Vec<usize> {
    let centre = walls
        .iter()
        .map(|w| (w.end(0) + w.end(1)) / 2.0)
        .sum::<DVec2>()
        / walls.len().max(1) as f64;
    let mut used = vec![false; walls.len()];
    let mut chains: Vec<Vec<usize>> = Vec::new();
    // Start from walls with an open end first, so open chains are walked end to end.
    let mut starts: Vec<usize> = (0..walls.len())
        .filter(|&w| walls[w].corners.iter().any(|c| c.is_none()))
        .collect();
    starts.extend((0..walls.len()).filter(|&w| walls[w].corners.iter().all(|c| c.is_some())));
    for start in starts {
        if used[start] {
            continue;
        }
        let mut chain = vec![start];
        used[start] = true;
        let mut current = start;
        loop {
            let next = walls[current]
                .corners
                .iter()
                .flatten()
                .map(|&(_, o, _)| o)
                .find(|&o| !used[o]);
            match next {
                Some(n) => {
                    used[n] = true;
                    chain.push(n);
                    current = n;
                }
                None => break,
            }
        }
        chains.push(chain);
    }
    // Orient every chain counter-clockwise around the centre, then order chains by angle.
    let angle = |p: DVec2| (p - centre).y.atan2((p - centre).x);
    for chain in &mut chains {
        if chain.len() >= 2 {
            let (a, b) = (walls[chain[0]].end(0), walls[chain[chain.len() - 1]].end(1));
            let turn = (a - centre).perp_dot(b - centre);
            if turn < 0.0 {
                chain.reverse();
            }
        }
    }
    chains.sort_by(|a, b| {
        let mid = |c: &Vec<usize>| angle((walls[c[0]].end(0) + walls[c[0]].end(1)) / 2.0);
        mid(a).total_cmp(&mid(b))
    });
    chains.into_iter().flatten().collect()
}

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
