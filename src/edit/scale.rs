//! Scale edits: a wall's known length, a known distance between two wall ends, or a
//! camera's height over the floor, in metres, give the layout its metres per run unit.

use glam::DVec2;

use crate::model::{Edit, Layout, ViewPlanes, WallEnd, WallGeometry, WallRef};
use crate::{Error, Result};

/// The geometry of the wall `wall` names in `layout` ([`Layout::find_wall`]).
fn wall_in(layout: &Layout, wall: WallRef) -> Result<WallGeometry> {
    layout
        .find_wall(wall)
        .and_then(|i| layout.planes[i].wall)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "edit: {} is not in the layout (any more)",
                wall.describe()
            ))
        })
}

/// Metres per run unit that the scale edit `edit` gives `layout` (its lengths measured
/// after the corners are set; `views` give the cameras). A length of nothing to measure,
/// a wall not in the layout, or a camera height with no floor is the error.
pub fn metres_per_unit(views: &[ViewPlanes], layout: &Layout, edit: &Edit) -> Result<f64> {
    let end_point = |e: &WallEnd| -> Result<DVec2> {
        if e.end > 1 {
            return Err(Error::Invalid(format!(
                "edit: a wall has ends 0 and 1, not {}",
                e.end
            )));
        }
        Ok(wall_in(layout, e.wall)?.ends()[e.end])
    };
    let (length, length_m, what) = match edit {
        Edit::SetKnownLength { wall, length_m } => {
            let geometry = wall_in(layout, *wall)?;
            (
                geometry.extent.1 - geometry.extent.0,
                *length_m,
                wall.describe(),
            )
        }
        Edit::SetKnownDistance { from, to, length_m } => (
            end_point(from)?.distance(end_point(to)?),
            *length_m,
            format!("{} to {}", from.describe(), to.describe()),
        ),
        Edit::SetCameraHeight { view, height_m } => {
            let camera = views.iter().find(|v| v.view == *view).ok_or_else(|| {
                Error::Invalid(format!("edit: there is no view {view} with a camera"))
            })?;
            let floor = layout.floor_y.ok_or_else(|| {
                Error::Invalid("edit: a camera's height needs a floor, and no view saw one".into())
            })?;
            let layout_from_world = layout.world_from_layout.inverse();
            (
                layout_from_world.transform_point(camera.camera_centre).y - floor,
                *height_m,
                format!("the camera of view {view} over the floor"),
            )
        }
        other => {
            return Err(Error::Invalid(format!(
                "edit: {} does not set the scale",
                other.describe()
            )));
        }
    };
    if length <= 1e-9 {
        return Err(Error::Invalid(format!(
            "edit: {what} has no length to measure ({length:.3} run units)"
        )));
    }
    Ok(length_m / length)
}
