//! Opening edits: doors, windows and plain openings put in the assembled layout's walls,
//! moved, re-kinded, flipped and deleted ([`Edit::AddOpening`] and the rest).
//!
//! They act last, on the finished walls, so an opening is placed on its wall as the wall
//! ends up after every geometry edit. An opening whose wall an edit deleted is left out
//! of the layout (the window says so, and undo brings it back with its wall); every other
//! opening must fit its wall: within its length and between its floor and ceiling, and
//! clear of the wall's other openings.

use glam::{DVec2, DVec3};

use crate::model::{DoorSwing, Edit, Layout, LayoutOpening, Opening, OpeningKind};
use crate::{Error, Result};

/// Slack (run units) of the checks that an opening fits its wall.
const FIT_SLACK: f64 = 1e-9;

fn opening_mut(openings: &mut [Opening], id: usize) -> Result<&mut Opening> {
    openings
        .iter_mut()
        .find(|o| o.id == id)
        .ok_or_else(|| Error::Invalid(format!("edit: there is no opening {id}")))
}

fn finite(values: &[f64], what: &str) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::Invalid(format!(
            "edit: {what} must be finite numbers, got {v}"
        ))),
        None => Ok(()),
    }
}

/// The openings the edits of `edits` leave, in the order they were added.
pub fn openings_of(edits: &[Edit]) -> Result<Vec<Opening>> {
    let mut openings: Vec<Opening> = Vec::new();
    for edit in edits {
        match edit {
            Edit::AddOpening { opening } => {
                if openings.iter().any(|o| o.id == opening.id) {
                    return Err(Error::Invalid(format!(
                        "edit: an opening with id {} exists already",
                        opening.id
                    )));
                }
                finite(
                    &[
                        opening.along[0],
                        opening.along[1],
                        opening.sill,
                        opening.head,
                    ],
                    "an opening's sides and heights",
                )?;
                let mut opening = *opening;
                // A door always has a swing; the others never do.
                opening.swing = match opening.kind {
                    OpeningKind::Door => Some(opening.swing.unwrap_or(DoorSwing::DEFAULT)),
                    _ => None,
                };
                openings.push(opening);
            }
            Edit::MoveOpening { id, along } => {
                finite(along, "an opening's sides")?;
                opening_mut(&mut openings, *id)?.along = *along;
            }
            Edit::SetOpeningHeights { id, sill, head } => {
                finite(&[*sill, *head], "an opening's heights")?;
                let opening = opening_mut(&mut openings, *id)?;
                opening.sill = *sill;
                opening.head = *head;
            }
            Edit::SetOpeningKind { id, kind } => {
                let opening = opening_mut(&mut openings, *id)?;
                if opening.kind == *kind {
                    return Err(Error::Invalid(format!(
                        "edit: opening {id} is a {} already",
                        kind.name()
                    )));
                }
                opening.kind = *kind;
                opening.swing = (*kind == OpeningKind::Door).then_some(DoorSwing::DEFAULT);
            }
            Edit::FlipSwing { id } => {
                let opening = opening_mut(&mut openings, *id)?;
                let Some(swing) = opening.swing else {
                    return Err(Error::Invalid(format!(
                        "edit: {} has no swing to flip (only a door has)",
                        opening.describe()
                    )));
                };
                opening.swing = Some(swing.flipped());
            }
            Edit::DeleteOpening { id } => {
                let index = openings
                    .iter()
                    .position(|o| o.id == *id)
                    .ok_or_else(|| Error::Invalid(format!("edit: there is no opening {id}")))?;
                openings.remove(index);
            }
            _ => {}
        }
    }
    Ok(openings)
}

/// Puts the openings of `edits` in `layout`'s walls ([`Layout::openings`]). An opening
/// whose wall is not in the layout (deleted by an edit) is left out; one that does not
/// fit its wall (sides outside it or not in order, heights outside floor to ceiling or
/// not in order) or overlaps another opening of its wall is the error, naming both.
pub fn place_openings(layout: &mut Layout, edits: &[Edit]) -> Result<()> {
    let mut placed: Vec<LayoutOpening> = Vec::new();
    for opening in openings_of(edits)? {
        let Some(plane) = layout.find_wall(opening.wall) else {
            continue;
        };
        let Some(wall) = layout.planes[plane].wall else {
            continue;
        };
        let name = opening.describe();
        let length = wall.extent.1 - wall.extent.0;
        if opening.along[0] >= opening.along[1] {
            return Err(Error::Invalid(format!(
                "edit: {name} would have no width ({:.3} to {:.3} along its wall)",
                opening.along[0], opening.along[1]
            )));
        }
        if opening.along[0] < -FIT_SLACK || opening.along[1] > length + FIT_SLACK {
            return Err(Error::Invalid(format!(
                "edit: {name} ({:.3} to {:.3} along the wall) does not fit {}, {length:.3} long",
                opening.along[0],
                opening.along[1],
                opening.wall.describe()
            )));
        }
        let wall_height = wall.height.1 - wall.height.0;
        if opening.sill < -FIT_SLACK
            || opening.head <= opening.sill
            || opening.head > wall_height + FIT_SLACK
        {
            return Err(Error::Invalid(format!(
                "edit: {name} ({:.3} to {:.3} over the floor) must lie between the floor and the ceiling ({wall_height:.3}), its head above its sill",
                opening.sill, opening.head
            )));
        }
        if let Some(other) = placed.iter().find(|o| {
            o.plane == plane
                && o.opening.along[0] < opening.along[1] - FIT_SLACK
                && opening.along[0] < o.opening.along[1] - FIT_SLACK
        }) {
            return Err(Error::Invalid(format!(
                "edit: {name} would overlap {} in {}",
                other.opening.describe(),
                opening.wall.describe()
            )));
        }
        let normal = DVec2::new(-wall.direction.y, wall.direction.x);
        let at = |along: f64, height: f64| {
            let p = wall.direction * (wall.extent.0 + along) + normal * wall.position;
            layout
                .world_from_layout
                .transform_point(DVec3::new(p.x, wall.height.0 + height, p.y))
        };
        let corners = [
            at(opening.along[0], opening.sill),
            at(opening.along[1], opening.sill),
            at(opening.along[1], opening.head),
            at(opening.along[0], opening.head),
        ];
        placed.push(LayoutOpening {
            opening,
            plane,
            corners,
        });
    }
    layout.openings = placed;
    Ok(())
}
