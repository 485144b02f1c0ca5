//! Geometry edits on the walls made from the clusters: moved, turned, ends put in place,
//! drawn, deleted, heights and known lengths; and the check that an edited wall neither
//! loses its length nor crosses another.

use glam::DVec2;

use super::order::segments_cross;
use super::{Known, Thresholds, Wall, line_intersection};
use crate::model::{Clusters, Edit, Surface, WallRef};
use crate::{Error, Result};

pub(super) fn find_wall(walls: &[Wall], clusters: &Clusters, wall: WallRef) -> Result<usize> {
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
pub(super) fn apply_geometry_edits(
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
pub(super) fn check_edited_walls(walls: &[Wall], thresholds: &Thresholds) -> Result<()> {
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
