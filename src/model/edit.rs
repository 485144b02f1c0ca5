//! Hand edits of the wall clusters, as plain data so sessions and exports can store them
//! without knowing how they are applied ([`crate::edit`] applies them).
//!
//! Every edit names wall segments by the view region they came from ([`RegionRef`]),
//! never by cluster number, so an edit list means the same thing whenever it is replayed
//! on the same g2 result.

use serde::{Deserialize, Serialize};

use super::RegionRef;

/// One hand edit of the wall clusters.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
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
}

impl Edit {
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
        }
    }
}
