//! Hand edits of the wall clusters and of the layout's geometry, as plain data so sessions
//! and exports can store them without knowing how they are applied ([`crate::edit`] and
//! [`crate::layout::assemble`] apply them).
//!
//! Every edit names wall segments by the view region they came from ([`RegionRef`]) and
//! walls by a region they hold or by the id of a wall drawn by hand ([`WallRef`]), never
//! by cluster number or screen position, so an edit list means the same thing whenever it
//! is replayed on the same g2 result.
//!
//! Geometry is in the layout frame (y up, walls axis-aligned; [`crate::model::Clusters::
//! world_from_layout`]): points on the floor are layout `(x, z)`, heights layout `y`, in
//! the run's unit (metres when the scale is metric; see [`Edit::SetKnownLength`]).

use serde::{Deserialize, Serialize};

use super::RegionRef;
use super::opening::{Opening, OpeningKind};
pub use super::wall_ref::{WallEnd, WallRef};

/// What a view region is, for [`Edit::SetKind`]: a plane kind, or no plane of the layout
/// (furniture, a window, a person).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegionKind {
    /// A wall.
    Wall,
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
    /// Not a plane of the layout: the region is left out.
    NotPlane,
}

impl RegionKind {
    /// All kinds, in menu order.
    pub const ALL: [RegionKind; 4] = [
        RegionKind::Wall,
        RegionKind::Floor,
        RegionKind::Ceiling,
        RegionKind::NotPlane,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            RegionKind::Wall => "wall",
            RegionKind::Floor => "floor",
            RegionKind::Ceiling => "ceiling",
            RegionKind::NotPlane => "not a plane",
        }
    }
}

/// Floor or ceiling, for [`Edit::SetHeight`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Surface {
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
}

/// One hand edit: of a region's kind ([`Edit::SetKind`], which re-runs g1 and g2 with the
/// kinds as edited), of the wall clusters (merge, split, move, not a wall), applied to
/// g2's clusters, or of the geometry (the rest), applied when the layout is assembled
/// from them. Kind edits act first, then cluster edits are replayed in order, then
/// geometry edits in order, so a geometry edit always refers to walls by what they hold
/// in the final clusters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Edit {
    /// Merge the clusters holding these segments into one (the lowest cluster number).
    Merge {
        /// One segment of each cluster to merge (at least two clusters).
        regions: Vec<RegionRef>,
    },
    /// Take a segment out of its cluster into a new cluster of its own.
    Split {
        /// The segment.
        region: RegionRef,
    },
    /// Move a segment into the cluster that holds another one.
    Move {
        /// The segment to move.
        region: RegionRef,
        /// A segment of the target cluster.
        to: RegionRef,
    },
    /// The region is not a wall: drop its segment from the clusters.
    NotWall {
        /// The segment.
        region: RegionRef,
    },
    /// Move a wall along its normal `(-d.z, d.x)` (`d` its direction) by `offset`; the
    /// corners with its neighbours follow.
    MoveWall {
        /// The wall.
        wall: WallRef,
        /// Distance along the normal, run units.
        offset: f64,
    },
    /// Turn a wall about its midpoint in the floor plane by `angle_rad` (from layout x
    /// towards layout z); the corners with its neighbours follow.
    RotateWall {
        /// The wall.
        wall: WallRef,
        /// Angle, radians.
        angle_rad: f64,
    },
    /// Put one end of a wall at `along` (position along its direction, run units):
    /// lengthens or shortens it. With `with`, the wall sharing that end's corner moves
    /// with it (parallel to itself, its end to the new place), so that the corner stays
    /// shared; without, the end comes free of any corner and stays where it is put.
    MoveWallEnd {
        /// The wall.
        wall: WallRef,
        /// Which end: 0 the low end of its extent, 1 the high one.
        end: usize,
        /// The end's new position along the wall's direction.
        along: f64,
        /// The wall whose corner that end is, moved with it (sessions written before it
        /// existed have none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        with: Option<WallRef>,
    },
    /// A wall the detector missed, drawn from `from` to `to` (layout x-z); floor to ceiling.
    AddWall {
        /// Its id ([`WallRef::Drawn`]); unique among drawn walls.
        id: usize,
        /// One end, layout `(x, z)`.
        from: [f64; 2],
        /// The other end, layout `(x, z)`.
        to: [f64; 2],
    },
    /// Remove a wall from the layout (its segments stay in the clusters).
    DeleteWall {
        /// The wall.
        wall: WallRef,
    },
    /// Put the floor or the ceiling at layout height `y`.
    SetHeight {
        /// The floor or the ceiling.
        surface: Surface,
        /// Layout y, run units.
        y: f64,
    },
    /// One known length makes the layout metric: the wall's length (after the other
    /// geometry edits) is `length_m` metres. The last such edit counts.
    SetKnownLength {
        /// The wall measured.
        wall: WallRef,
        /// Its true length, metres (> 0).
        length_m: f64,
    },
    /// One known distance between two wall ends (corners, once walls meet) makes the
    /// layout metric, like [`Edit::SetKnownLength`]. The last scale edit counts.
    SetKnownDistance {
        /// One end.
        from: WallEnd,
        /// The other.
        to: WallEnd,
        /// Their true distance, metres (> 0).
        length_m: f64,
    },
    /// The known height of a camera over the floor makes the layout metric (a phone held
    /// at 1.5 m). The last scale edit counts.
    SetCameraHeight {
        /// The view whose camera it is.
        view: usize,
        /// Its height over the floor, metres (> 0).
        height_m: f64,
    },
    /// A view region is of another kind than f1 said, or no plane of the layout at all;
    /// g1 takes the kind as given (no kind from the plane's orientation for it) and g2
    /// runs again. The last such edit of a region counts.
    SetKind {
        /// The region.
        region: RegionRef,
        /// What it is.
        kind: RegionKind,
    },
    /// Put a door, a window or a plain opening in a wall.
    AddOpening {
        /// The opening (its id unique among the openings).
        opening: Opening,
    },
    /// Put an opening's two sides at new distances from its wall's end 0 (run units):
    /// moves or widens it along the wall.
    MoveOpening {
        /// The opening's id.
        id: usize,
        /// Its sides' new distances from the wall's end 0, `along[0] < along[1]`.
        along: [f64; 2],
    },
    /// Put an opening's sill and head at new heights over the floor (run units).
    SetOpeningHeights {
        /// The opening's id.
        id: usize,
        /// Height of its bottom over the floor.
        sill: f64,
        /// Height of its top over the floor.
        head: f64,
    },
    /// Make an opening a door, a window or a plain opening (a door gets the default
    /// swing; the others have none).
    SetOpeningKind {
        /// The opening's id.
        id: usize,
        /// What it is.
        kind: OpeningKind,
    },
    /// Turn a door's swing to the next of its four ([`super::DoorSwing::flipped`]).
    FlipSwing {
        /// The door's id.
        id: usize,
    },
    /// Take an opening out of its wall.
    DeleteOpening {
        /// The opening's id.
        id: usize,
    },
}

impl Edit {
    /// Whether it gives the layout its scale (a known length, distance or camera height).
    pub fn sets_scale(&self) -> bool {
        matches!(
            self,
            Edit::SetKnownLength { .. }
                | Edit::SetKnownDistance { .. }
                | Edit::SetCameraHeight { .. }
        )
    }

    /// A one-line description, for menus, the history list and undo tooltips.
    pub fn describe(&self) -> String {
        let r = |r: &RegionRef| format!("view {} region {}", r.view, r.region);
        match self {
            Edit::Merge { regions } => format!(
                "merge {} clusters ({})",
                regions.len(),
                regions.iter().map(r).collect::<Vec<_>>().join(", ")
            ),
            Edit::Split { region } => format!("split {} out", r(region)),
            Edit::Move { region, to } => format!("move {} to the wall of {}", r(region), r(to)),
            Edit::NotWall { region } => format!("{} is not a wall", r(region)),
            Edit::MoveWall { wall, offset } => {
                format!("move {} by {offset:.3} along its normal", wall.describe())
            }
            Edit::RotateWall { wall, angle_rad } => {
                format!("turn {} by {:.1}°", wall.describe(), angle_rad.to_degrees())
            }
            Edit::MoveWallEnd {
                wall,
                end,
                along,
                with,
            } => match with {
                Some(other) => format!(
                    "put end {end} of {} at {along:.3}, its corner with {} following",
                    wall.describe(),
                    other.describe()
                ),
                None => format!(
                    "put end {end} of {} at {along:.3}, free of any corner",
                    wall.describe()
                ),
            },
            Edit::AddWall { id, from, to } => format!(
                "draw wall {id} from ({:.2}, {:.2}) to ({:.2}, {:.2})",
                from[0], from[1], to[0], to[1]
            ),
            Edit::DeleteWall { wall } => format!("delete {}", wall.describe()),
            Edit::SetHeight { surface, y } => format!(
                "put the {} at height {y:.3}",
                match surface {
                    Surface::Floor => "floor",
                    Surface::Ceiling => "ceiling",
                }
            ),
            Edit::SetKnownLength { wall, length_m } => {
                format!("{} is {length_m:.2} m long", wall.describe())
            }
            Edit::SetKnownDistance { from, to, length_m } => format!(
                "{} is {length_m:.2} m from {}",
                from.describe(),
                to.describe()
            ),
            Edit::SetCameraHeight { view, height_m } => {
                format!("camera of view {view} is {height_m:.2} m over the floor")
            }
            Edit::SetKind { region, kind } => format!("{} is {}", r(region), kind.name()),
            Edit::AddOpening { opening } => format!(
                "put {} in {}, {:.2} to {:.2} along it, {:.2} to {:.2} high",
                opening.describe(),
                opening.wall.describe(),
                opening.along[0],
                opening.along[1],
                opening.sill,
                opening.head
            ),
            Edit::MoveOpening { id, along } => format!(
                "put opening {id} at {:.2} to {:.2} along its wall",
                along[0], along[1]
            ),
            Edit::SetOpeningHeights { id, sill, head } => {
                format!("make opening {id} {sill:.2} to {head:.2} high")
            }
            Edit::SetOpeningKind { id, kind } => format!("make opening {id} a {}", kind.name()),
            Edit::FlipSwing { id } => format!("flip the swing of door {id}"),
            Edit::DeleteOpening { id } => format!("delete opening {id}"),
        }
    }

    /// Whether it places, changes or removes an opening (applied to the assembled walls).
    pub fn is_opening(&self) -> bool {
        matches!(
            self,
            Edit::AddOpening { .. }
                | Edit::MoveOpening { .. }
                | Edit::SetOpeningHeights { .. }
                | Edit::SetOpeningKind { .. }
                | Edit::FlipSwing { .. }
                | Edit::DeleteOpening { .. }
        )
    }

    /// Whether the edit changes the geometry (applied at assembly) rather than the
    /// clusters.
    pub fn is_geometry(&self) -> bool {
        !matches!(
            self,
            Edit::Merge { .. }
                | Edit::Split { .. }
                | Edit::Move { .. }
                | Edit::NotWall { .. }
                | Edit::SetKind { .. }
        )
    }
}
