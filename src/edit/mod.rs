//! Every kind of hand edit ([`Edit`]) and the undo/redo history, in one place.
//!
//! - [`clusters`]: merge, split, move a segment between clusters, "not a wall": on g2's
//!   clusters.
//! - [`kinds`]: a region's kind (wall, floor, ceiling, not a plane): on f1's detections,
//!   before g1 and g2 run again for the views it touches ([`crate::pipeline::edited_run`]
//!   re-runs them).
//! - [`geometry`]: walls moved, turned, ends put in place, drawn, deleted; floor and
//!   ceiling heights: on the walls made from the clusters, before the corners are found.
//! - [`openings`]: doors, windows and plain openings: put in the finished walls;
//!   [`opening_draw`]: a plan click pair or a photo rectangle turned into one;
//!   [`suggest_openings`]: ones a view's sensor depth suggests, for the user to accept.
//! - [`scale`]: a known length, distance or camera height: measured on the finished layout.
//! - [`history`]: the ordered list and its undo cursor.
//!
//! [`edited_layout`] replays a list on g2's result: cluster edits, then the layout's first
//! phase ([`crate::layout::assemble::draft`]), the geometry edits, the second phase
//! ([`crate::layout::assemble::assemble_draft`]), the openings, and the scale. Replaying is cheap (a few
//! microseconds per edit for a room), so undo and redo replay from the start.

pub mod clusters;
pub mod geometry;
pub mod history;
pub mod kinds;
pub mod opening_draw;
pub mod openings;
pub mod scale;
pub mod suggest_openings;

pub use clusters::{apply, apply_all};
pub use history::History;
pub use kinds::{detections_with_kinds, kind_edits};

use crate::Result;
use crate::layout::Thresholds;
use crate::layout::assemble::{assemble_draft, draft};
use crate::model::{Clusters, Edit, Layout, Scale, ViewPlanes};

/// g2's clusters with `edits` replayed and the layout assembled from them with the
/// geometry and scale edits applied: what the viewer shows and exports. An edit that does
/// not apply, or that would make the layout impossible, is the error (naming the edit).
pub fn edited_layout(
    views: &[ViewPlanes],
    base: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
    edits: &[Edit],
) -> Result<(Clusters, Layout)> {
    let clusters = apply_all(base, edits)?;
    let layout = layout_with_edits(views, &clusters, scale, thresholds, edits)?;
    Ok((clusters, layout))
}

/// The layout of `clusters` (cluster edits applied already) with the geometry and scale
/// edits of `edits`.
fn layout_with_edits(
    views: &[ViewPlanes],
    clusters: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
    edits: &[Edit],
) -> Result<Layout> {
    let mut walls = draft(views, clusters)?;
    geometry::apply_geometry_edits(&mut walls, clusters, edits)?;
    let mut layout = assemble_draft(views, clusters, scale, thresholds, walls)?;
    openings::place_openings(&mut layout, edits)?;
    // The scale is what the last scale edit made it when it was given: the edits after it
    // (a floor moved, a wall lengthened) keep it, and their lengths change instead.
    if let Some(k) = edits.iter().rposition(Edit::sets_scale) {
        layout.metres_per_unit = if k + 1 < edits.len() {
            layout_with_edits(views, clusters, scale, thresholds, &edits[..=k])?.metres_per_unit
        } else {
            Some(scale::metres_per_unit(views, &layout, &edits[k])?)
        };
    }
    Ok(layout)
}
