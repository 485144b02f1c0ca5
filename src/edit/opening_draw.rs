//! Openings drawn by hand: two points on a wall's line in the bird's-eye plan, or a
//! rectangle on a photo cast onto a wall's plane, turned into the [`Opening`] that an
//! [`Edit::AddOpening`] places (pure functions; the window's tools call them).
//!
//! Heights a plan drawing cannot give come from [`default_heights`]: a door 2.05 m high,
//! a window from 0.9 m to 2.1 m over the floor once the layout is metric, else the same
//! shares of the wall's height (a door to 0.8 of it, a window from 0.35 to 0.8); always
//! within the wall.

use glam::{DVec2, DVec3};

use crate::model::{DoorSwing, Edit, Layout, Opening, OpeningKind, WallGeometry, WallRef};
use crate::{Error, Result};

/// A new door's head over the floor, metres.
pub const DOOR_HEAD_M: f64 = 2.05;
/// A new window's sill over the floor, metres.
pub const WINDOW_SILL_M: f64 = 0.9;
/// A new window's head over the floor, metres.
pub const WINDOW_HEAD_M: f64 = 2.1;

/// The narrowest opening a drawing gives, as a share of its wall's height (a click pair
/// nearer than that is taken for a slip, not an opening).
const MIN_WIDTH_SHARE: f64 = 0.02;

/// The sill and head (run units over the floor) a new opening of `kind` gets in a wall
/// `wall_height` high: metric heights when `metres_per_unit` is known, else shares of
/// the wall's height; both within the wall and the head above the sill.
pub fn default_heights(
    kind: OpeningKind,
    wall_height: f64,
    metres_per_unit: Option<f64>,
) -> (f64, f64) {
    let (sill, head) = match (kind, metres_per_unit) {
        (OpeningKind::Window, Some(m)) => (WINDOW_SILL_M / m, WINDOW_HEAD_M / m),
        (OpeningKind::Window, None) => (0.35 * wall_height, 0.8 * wall_height),
        (_, Some(m)) => (0.0, DOOR_HEAD_M / m),
        (_, None) => (0.0, 0.8 * wall_height),
    };
    let head = head.min(0.95 * wall_height);
    (sill.min(0.5 * head), head)
}

/// The distance of a layout point `(x, z)` from the wall's end 0 along its direction
/// (run units), clamped to the wall.
pub fn along_wall(wall: &WallGeometry, point_xz: DVec2) -> f64 {
    (wall.direction.dot(point_xz) - wall.extent.0).clamp(0.0, wall.length())
}

/// The opening two plan points (layout x-z, each cast onto the wall's line) give in
/// `wall`: its sides at the two points, its heights from [`default_heights`]; the error
/// when the points are too near for an opening.
pub fn opening_from_plan(
    id: usize,
    kind: OpeningKind,
    (wall_ref, wall): (WallRef, &WallGeometry),
    points_xz: [DVec2; 2],
    metres_per_unit: Option<f64>,
) -> Result<Opening> {
    let height = wall.height.1 - wall.height.0;
    let (sill, head) = default_heights(kind, height, metres_per_unit);
    let [a, b] = points_xz.map(|p| along_wall(wall, p));
    opening_with(
        id,
        kind,
        wall_ref,
        [a.min(b), a.max(b)],
        (sill, head),
        height,
    )
}

fn opening_with(
    id: usize,
    kind: OpeningKind,
    wall: WallRef,
    along: [f64; 2],
    (sill, head): (f64, f64),
    wall_height: f64,
) -> Result<Opening> {
    if along[1] - along[0] < MIN_WIDTH_SHARE * wall_height {
        return Err(Error::Invalid(format!(
            "a {} needs a width: the two sides are {:.3} apart on {}",
            kind.name(),
            along[1] - along[0],
            wall.describe()
        )));
    }
    if head - sill < MIN_WIDTH_SHARE * wall_height {
        return Err(Error::Invalid(format!(
            "a {} needs a height: its top and bottom are {:.3} apart",
            kind.name(),
            head - sill
        )));
    }
    Ok(Opening {
        id,
        wall,
        kind,
        along,
        sill,
        head,
        swing: (kind == OpeningKind::Door).then_some(DoorSwing::DEFAULT),
    })
}

/// Where a ray (world frame of the run) meets a wall of the layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallHit {
    /// The wall.
    pub wall: WallRef,
    /// Distance from its end 0 along it (run units; outside `0..length` off its ends).
    pub along: f64,
    /// Height over its floor (run units; outside `0..height` below or above it).
    pub height: f64,
    /// The ray's parameter at the hit (distance in units of the ray's direction).
    pub ray_t: f64,
}

/// Where the ray `origin + t · direction` (world frame, `t > 0`) meets the plane of
/// `wall`, in the wall's own terms; `None` when it runs parallel to it or meets it
/// behind the origin.
pub fn cast_on_wall(
    layout: &Layout,
    (wall_ref, wall): (WallRef, &WallGeometry),
    origin_world: DVec3,
    direction_world: DVec3,
) -> Option<WallHit> {
    let layout_from_world = layout.world_from_layout.inverse();
    let o = layout_from_world.transform_point(origin_world);
    let d = layout_from_world.transform_vector(direction_world);
    let normal = DVec2::new(-wall.direction.y, wall.direction.x);
    let (o_xz, d_xz) = (DVec2::new(o.x, o.z), DVec2::new(d.x, d.z));
    let towards = normal.dot(d_xz);
    if towards.abs() < 1e-12 {
        return None;
    }
    let t = (wall.position - normal.dot(o_xz)) / towards;
    if t <= 1e-9 {
        return None;
    }
    let hit = o + d * t;
    Some(WallHit {
        wall: wall_ref,
        along: wall.direction.dot(DVec2::new(hit.x, hit.z)) - wall.extent.0,
        height: hit.y - wall.height.0,
        ray_t: t,
    })
}

/// The nearest wall of `walls` the ray meets within its extent and between its floor
/// and ceiling: the wall a photo's pixel shows, as the layout has it.
pub fn first_wall_hit(
    layout: &Layout,
    walls: &[(WallRef, WallGeometry)],
    origin_world: DVec3,
    direction_world: DVec3,
) -> Option<WallHit> {
    walls
        .iter()
        .filter_map(|(r, w)| {
            let hit = cast_on_wall(layout, (*r, w), origin_world, direction_world)?;
            let inside = (0.0..=w.length()).contains(&hit.along)
                && (0.0..=w.height.1 - w.height.0).contains(&hit.height);
            inside.then_some(hit)
        })
        .min_by(|a, b| a.ray_t.total_cmp(&b.ray_t))
}

/// The opening a rectangle on a photo gives: the first corner's ray picks the wall
/// ([`first_wall_hit`]), both corners' rays are cast onto that wall's plane, and their
/// spans along it and up it, cut at the wall's ends, floor and ceiling, give the sides
/// and heights. A door stands on the floor: its sill is 0 whatever the rectangle says.
/// The error names what is missing: no wall under the first corner, a corner whose
/// ray misses the wall's plane, a rectangle with no width or height.
pub fn opening_from_rectangle(
    id: usize,
    kind: OpeningKind,
    layout: &Layout,
    walls: &[(WallRef, WallGeometry)],
    corner_rays_world: [(DVec3, DVec3); 2],
) -> Result<Opening> {
    let [(o0, d0), (o1, d1)] = corner_rays_world;
    let first = first_wall_hit(layout, walls, o0, d0).ok_or_else(|| {
        Error::Invalid(format!(
            "start the {} on a wall of the layout: no wall is under that corner",
            kind.name()
        ))
    })?;
    let Some((_, wall)) = walls.iter().find(|(r, _)| *r == first.wall) else {
        return Err(Error::Invalid(format!(
            "{} is not in the layout",
            first.wall.describe()
        )));
    };
    let second = cast_on_wall(layout, (first.wall, wall), o1, d1).ok_or_else(|| {
        Error::Invalid(format!(
            "the {}'s other corner is not on {}'s plane (it looks past it)",
            kind.name(),
            first.wall.describe()
        ))
    })?;
    let (length, height) = (wall.length(), wall.height.1 - wall.height.0);
    let side = |a: f64| a.clamp(0.0, length);
    let level = |h: f64| h.clamp(0.0, height);
    let along = [
        side(first.along.min(second.along)),
        side(first.along.max(second.along)),
    ];
    let mut heights = (
        level(first.height.min(second.height)),
        level(first.height.max(second.height)),
    );
    if kind == OpeningKind::Door {
        heights.0 = 0.0;
    }
    opening_with(id, kind, first.wall, along, heights, height)
}

/// The id the next opening drawn gets: one past every opening id in `edits`.
pub fn next_opening_id(edits: &[Edit]) -> usize {
    edits
        .iter()
        .filter_map(|e| match e {
            Edit::AddOpening { opening } => Some(opening.id + 1),
            _ => None,
        })
        .max()
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Pose;
    use crate::model::RegionRef;

    fn wall() -> WallGeometry {
        // Along +x at z = 2 (normal (0, 1)... position along (-dir.y, dir.x) = (0, 1)).
        WallGeometry {
            direction: DVec2::X,
            position: 2.0,
            extent: (-1.0, 3.0),
            height: (0.0, 2.5),
            cluster: 0,
            drawn: None,
        }
    }

    fn layout_of(world_from_layout: Pose) -> Layout {
        let corners =
            [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)].map(|(x, z)| DVec2::new(x, z));
        let walls: Vec<[DVec2; 2]> = (0..4).map(|i| [corners[i], corners[(i + 1) % 4]]).collect();
        let mut layout = crate::model::test_rooms::walls_layout(&walls, None);
        layout.world_from_layout = world_from_layout;
        layout
    }

    const WALL: WallRef = WallRef::Region(RegionRef { view: 0, region: 1 });

    #[test]
    fn two_plan_points_give_the_span_between_them_with_default_heights() {
        let w = wall();
        // Points off the line are cast on it; their order does not matter.
        let o = opening_from_plan(
            4,
            OpeningKind::Door,
            (WALL, &w),
            [DVec2::new(1.2, 2.3), DVec2::new(0.3, 1.9)],
            Some(1.0),
        )
        .unwrap();
        assert!((o.along[0] - 1.3).abs() < 1e-12 && (o.along[1] - 2.2).abs() < 1e-12);
        assert_eq!((o.sill, o.head), (0.0, DOOR_HEAD_M));
        assert_eq!(o.swing, Some(DoorSwing::DEFAULT));
        // Past the wall's end: cut at it.
        let o = opening_from_plan(
            5,
            OpeningKind::Window,
            (WALL, &w),
            [DVec2::new(2.0, 2.0), DVec2::new(9.0, 2.0)],
            None,
        )
        .unwrap();
        assert_eq!(o.along, [3.0, 4.0]);
        assert!((o.sill - 0.875).abs() < 1e-12 && (o.head - 2.0).abs() < 1e-12);
        assert_eq!(o.swing, None);
        // One point twice: refused.
        let err = opening_from_plan(
            6,
            OpeningKind::Door,
            (WALL, &w),
            [DVec2::new(1.0, 2.0); 2],
            None,
        )
        .unwrap_err();
        assert!(err.to_string().contains("needs a width"), "{err}");
    }

    #[test]
    fn heights_stay_inside_a_low_wall() {
        // A 1.5 m wall: the door's head under the ceiling, the window's sill under its head.
        let (sill, head) = default_heights(OpeningKind::Door, 1.5, Some(1.0));
        assert_eq!(sill, 0.0);
        assert!((head - 1.425).abs() < 1e-12);
        let (sill, head) = default_heights(OpeningKind::Window, 1.5, Some(1.0));
        assert!(sill < head && head <= 1.5, "{sill} {head}");
    }

    #[test]
    fn a_photo_rectangle_is_cast_onto_the_wall_it_starts_on() {
        // The layout frame turned and moved in the world: the casts must undo it.
        let world_from_layout = Pose::new(
            glam::DMat3::from_rotation_y(0.4),
            DVec3::new(0.5, -1.0, 2.0),
        );
        let layout = layout_of(world_from_layout);
        let walls: Vec<(WallRef, WallGeometry)> = layout
            .planes
            .iter()
            .filter_map(|p| Some((crate::model::wall_ref_of(p)?, p.wall?)))
            .collect();
        // A camera in the room's middle, 1.2 up, looking at the first wall's points.
        let (target_ref, target) = walls[0];
        let n = DVec2::new(-target.direction.y, target.direction.x);
        let point = |along: f64, height: f64| {
            let p = target.direction * (target.extent.0 + along) + n * target.position;
            world_from_layout.transform_point(DVec3::new(p.x, target.height.0 + height, p.y))
        };
        let centre = world_from_layout.transform_point(DVec3::new(2.0, 1.2, 1.5));
        let ray = |p: DVec3| (centre, (p - centre) * 0.37);
        let o = opening_from_rectangle(
            2,
            OpeningKind::Window,
            &layout,
            &walls,
            [ray(point(1.1, 1.6)), ray(point(0.4, 0.8))],
        )
        .unwrap();
        assert_eq!(o.wall, target_ref);
        assert!((o.along[0] - 0.4).abs() < 1e-9 && (o.along[1] - 1.1).abs() < 1e-9);
        assert!((o.sill - 0.8).abs() < 1e-9 && (o.head - 1.6).abs() < 1e-9);
        // A door's sill is the floor.
        let door = opening_from_rectangle(
            3,
            OpeningKind::Door,
            &layout,
            &walls,
            [ray(point(0.4, 0.5)), ray(point(1.3, 1.9))],
        )
        .unwrap();
        assert_eq!(door.sill, 0.0);
        // A corner looking straight up meets no wall between floor and ceiling.
        let up = (centre, world_from_layout.transform_vector(DVec3::Y));
        let err =
            opening_from_rectangle(4, OpeningKind::Window, &layout, &walls, [up, up]).unwrap_err();
        assert!(err.to_string().contains("no wall is under"), "{err}");
    }

    #[test]
    fn the_next_id_is_past_every_opening() {
        let wall = WALL;
        let add = |id| Edit::AddOpening {
            opening: Opening {
                id,
                wall,
                kind: OpeningKind::Window,
                along: [0.0, 1.0],
                sill: 0.5,
                head: 1.5,
                swing: None,
            },
        };
        assert_eq!(next_opening_id(&[]), 1);
        assert_eq!(
            next_opening_id(&[add(3), Edit::DeleteOpening { id: 3 }, add(1)]),
            4
        );
    }
}
