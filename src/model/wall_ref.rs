//! How edits, openings and messages name a wall of the layout: by a view region it holds
//! or by the id of a wall drawn by hand, never by cluster number or screen position, so a
//! name means the same wall whenever an edit list is replayed on the same g2 result.

use serde::{Deserialize, Serialize};

use super::RegionRef;

/// A wall of the layout: the one whose cluster holds a view region's segment, or a wall
/// drawn by hand ([`Edit::AddWall`]'s id).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallRef {
    /// The wall holding this region's segment.
    Region(RegionRef),
    /// The wall drawn by hand with this id.
    Drawn(usize),
}

impl WallRef {
    /// A short name for messages: `the wall of view 0 region 3`, `drawn wall 2`.
    pub fn describe(&self) -> String {
        match self {
            WallRef::Region(r) => format!("the wall of view {} region {}", r.view, r.region),
            WallRef::Drawn(id) => format!("drawn wall {id}"),
        }
    }
}

/// One end of a wall of the layout, for [`Edit::SetKnownDistance`]: end 0 is the low end of
/// the wall's extent along its direction (as in `layout.json`), end 1 the high one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct WallEnd {
    /// The wall.
    pub wall: WallRef,
    /// 0 or 1.
    pub end: usize,
}

impl WallEnd {
    /// A short name for messages: `end 1 of drawn wall 2`.
    pub fn describe(&self) -> String {
        format!("end {} of {}", self.end, self.wall.describe())
    }
}
