//! Openings in walls: doors, windows and plain openings, as a wall's own data.
//!
//! An opening belongs to one wall of the layout ([`WallRef`]) and is placed along it from
//! the wall's end 0 (the low end of its extent along its direction, as in `layout.json`)
//! in the run's unit, with its sill and head heights over the floor. Hand edits add,
//! move, re-kind, flip and delete them ([`crate::model::Edit::AddOpening`] and the rest);
//! the assembled layout lists them resolved to its wall planes ([`LayoutOpening`]).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::wall_ref::WallRef;

/// What an opening is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OpeningKind {
    /// A door: from the floor (sill 0), with a leaf that swings.
    #[default]
    Door,
    /// A window: a sill above the floor and a head under the ceiling.
    Window,
    /// A plain opening (an archway, a pass-through) with no leaf and no glass.
    Opening,
}

impl OpeningKind {
    /// All kinds, in menu order.
    pub const ALL: [OpeningKind; 3] =
        [OpeningKind::Door, OpeningKind::Window, OpeningKind::Opening];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            OpeningKind::Door => "door",
            OpeningKind::Window => "window",
            OpeningKind::Opening => "opening",
        }
    }
}

/// Which way a door's leaf swings: the end of the opening its hinge is at and the side
/// of the wall it opens to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct DoorSwing {
    /// The hinge is at the opening's end 0 (nearer the wall's end 0) when false, at its
    /// end 1 when true.
    pub hinge_at_end_1: bool,
    /// The leaf opens into the room (the side the wall's normal faces) when true.
    pub into_room: bool,
}

impl DoorSwing {
    /// The default swing of a new door: hinged at its end 0, opening into the room.
    pub const DEFAULT: DoorSwing = DoorSwing {
        hinge_at_end_1: false,
        into_room: true,
    };

    /// The next swing in the order a "flip" key cycles through: hinge side, then the
    /// side of the wall, then both (four swings in all).
    pub fn flipped(self) -> DoorSwing {
        match (self.hinge_at_end_1, self.into_room) {
            (false, true) => DoorSwing {
                hinge_at_end_1: true,
                into_room: true,
            },
            (true, true) => DoorSwing {
                hinge_at_end_1: true,
                into_room: false,
            },
            (true, false) => DoorSwing {
                hinge_at_end_1: false,
                into_room: false,
            },
            (false, false) => DoorSwing::DEFAULT,
        }
    }
}

/// One opening as a hand edit places it (and as `layout.json` and sessions store it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Its id, unique among the layout's openings.
    pub id: usize,
    /// The wall it is in.
    pub wall: WallRef,
    /// Door, window or plain opening.
    pub kind: OpeningKind,
    /// Its two sides' distances from the wall's end 0 along the wall (run units),
    /// `along[0] < along[1]`.
    pub along: [f64; 2],
    /// Height of its bottom over the floor (run units; 0 for a door).
    pub sill: f64,
    /// Height of its top over the floor (run units), above `sill`.
    pub head: f64,
    /// A door's swing; `None` for windows and plain openings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swing: Option<DoorSwing>,
}

impl Opening {
    /// Its width along the wall (run units).
    pub fn width(&self) -> f64 {
        self.along[1] - self.along[0]
    }

    /// Its height (run units).
    pub fn height(&self) -> f64 {
        self.head - self.sill
    }

    /// A short name for messages: `door 2`.
    pub fn describe(&self) -> String {
        format!("{} {}", self.kind.name(), self.id)
    }
}

/// An opening of the assembled layout: the opening as placed, resolved to its wall plane,
/// with its corners in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutOpening {
    /// The opening as placed (its wall reference, kind, extent and heights).
    pub opening: Opening,
    /// Index in `Layout::planes` of the wall it is in.
    pub plane: usize,
    /// Its corners, world frame: bottom at `along[0]`, bottom at `along[1]`, top at
    /// `along[1]`, top at `along[0]`.
    pub corners: [DVec3; 4],
}

/// An opening of a room's annotation (Structured3D `semantics` of type `door` or
/// `window`), world frame, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthOpening {
    /// The semantic entry's id.
    pub id: u32,
    /// Door or window.
    pub kind: OpeningKind,
    /// The id of the wall plane it is in (the room's wall its planes lie closest to).
    pub wall: u32,
    /// Its two sides on the floor's level, along the host wall (world, metres).
    pub ends: [DVec3; 2],
    /// Height of its bottom over the floor (metres).
    pub sill_m: f64,
    /// Height of its top over the floor (metres).
    pub head_m: f64,
}

impl TruthOpening {
    /// Its width (metres).
    pub fn width_m(&self) -> f64 {
        self.ends[0].distance(self.ends[1])
    }
}
