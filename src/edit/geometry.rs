//! Geometry edits on the walls made from the clusters ([`Draft`]): moved, turned, ends
//! put in place, drawn, deleted, and the floor and ceiling heights. They act before the
//! corners are found ([`crate::layout::assemble::assemble_draft`]), so a moved wall's
//! neighbours follow it. Scale edits are checked here against the walls of their moment
//! and measured on the finished layout ([`super::scale`]).

use glam::DVec2;

use crate::layout::assemble::{Draft, DraftWall};
use crate::model::{Clusters, Edit, Surface, WallRef};
use crate::{Error, Result};

fn finite(value: f64, what: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::Invalid(format!(
            "edit: {what} must be a finite number, got {value}"
        )))
    }
}

/// Applies the geometry edits among `edits`, in order, to the draft's walls and heights
/// (cluster and kind edits are skipped: they act on g2's clusters and g1's regions).
/// Scale edits are checked (a positive length, walls that exist at that moment) but
/// change nothing here. An edit that does not apply is the error, naming why.
pub fn apply_geometry_edits(draft: &mut Draft, clusters: &Clusters, edits: &[Edit]) -> Result<()> {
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
            // Openings go in the finished walls (super::openings).
            Edit::AddOpening { .. }
            | Edit::MoveOpening { .. }
            | Edit::SetOpeningHeights { .. }
            | Edit::SetOpeningKind { .. }
            | Edit::FlipSwing { .. }
            | Edit::DeleteOpening { .. } => {}
            Edit::MoveWall { wall, offset } => {
                let w = draft.find(clusters, *wall)?;
                draft.walls[w].position += finite(*offset, "a wall's offset")?;
                draft.walls[w].edited = true;
            }
            Edit::RotateWall { wall, angle_rad } => {
                let angle = finite(*angle_rad, "a wall's angle")?;
                let w = draft.find(clusters, *wall)?;
                let wall = &mut draft.walls[w];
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
                let w = draft.find(clusters, *wall)?;
                set_end(&mut draft.walls[w], *end, along, &edit_wall_name(edit))?;
                draft.walls[w].edited = true;
                match with {
                    // Free of its corner: the end stays where it is put.
                    None => draft.walls[w].pinned[*end] = true,
                    // The corner moves: the other wall is shifted parallel to itself
                    // through the new end, and its nearer end put there, so the two
                    // meet there again when corners are found.
                    Some(other) => {
                        let o = draft.find(clusters, *other)?;
                        let corner = draft.walls[w].point(along);
                        if o == w || draft.walls[o].intersection(&draft.walls[w]).is_none() {
                            return Err(Error::Invalid(format!(
                                "edit: {} cannot share a corner with {}",
                                other.describe(),
                                edit_wall_name(edit)
                            )));
                        }
                        let moved = &mut draft.walls[o];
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
                if draft.walls.iter().any(|w| w.drawn == Some(*id)) {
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
                let others: Vec<DVec2> = draft
                    .walls
                    .iter()
                    .map(|w| (w.end(0) + w.end(1)) / 2.0)
                    .collect();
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
                let wall = DraftWall::drawn(*id, first_drawn_cluster + id, a, b, sign).ok_or_else(
                    || Error::Invalid("edit: a drawn wall needs two different ends".into()),
                )?;
                draft.walls.push(wall);
            }
            Edit::DeleteWall { wall } => {
                let w = draft.find(clusters, *wall)?;
                draft.walls.remove(w);
            }
            Edit::SetHeight { surface, y } => {
                let y = finite(*y, "a height")?;
                match surface {
                    Surface::Floor => draft.floor_y = Some(y),
                    Surface::Ceiling => draft.ceiling_y = Some(y),
                }
                if let (Some(f), Some(c)) = (draft.floor_y, draft.ceiling_y)
                    && c <= f
                {
                    return Err(Error::Invalid(format!(
                        "edit: the ceiling ({c:.3}) would be at or under the floor ({f:.3})"
                    )));
                }
            }
            Edit::SetKnownLength { wall, length_m } => {
                positive(*length_m, "a known length")?;
                draft.find(clusters, *wall)?;
            }
            Edit::SetKnownDistance { from, to, length_m } => {
                positive(*length_m, "a known distance")?;
                for e in [from, to] {
                    if e.end > 1 {
                        return Err(Error::Invalid(format!(
                            "edit: a wall has ends 0 and 1, not {}",
                            e.end
                        )));
                    }
                    draft.find(clusters, e.wall)?;
                }
                if from == to {
                    return Err(Error::Invalid(
                        "edit: a known distance needs two different wall ends".into(),
                    ));
                }
            }
            Edit::SetCameraHeight { height_m, .. } => {
                positive(*height_m, "a camera's height")?;
            }
        }
    }
    Ok(())
}

/// Puts end `end` of `wall` at `along`; an error naming `name` when that leaves it with
/// no length or turned round.
fn set_end(wall: &mut DraftWall, end: usize, along: f64, name: &str) -> Result<()> {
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
