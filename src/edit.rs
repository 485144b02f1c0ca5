//! Applying hand edits ([`Edit`]) to g2's clusters, and the undo/redo history.
//!
//! The history keeps the ordered list of edits and a cursor; the edited clusters are
//! always g2's result with the first `cursor` edits replayed on it ([`apply_all`]), so
//! undo and redo are exact and unlimited, and a session file only needs the list.
//! Replaying is cheap (a few microseconds per edit for a room).

use crate::layout::Thresholds;
use crate::layout::assemble::assemble_edited;
use crate::model::{Clusters, Edit, Layout, RegionRef, Scale, ViewPlanes};
use crate::{Error, Result};

fn segment_index(clusters: &Clusters, region: RegionRef) -> Result<usize> {
    clusters
        .segments
        .iter()
        .position(|s| s.region == region)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "edit: view {} region {} is not a wall segment (any more)",
                region.view, region.region
            ))
        })
}

fn cluster_of(clusters: &Clusters, region: RegionRef) -> Result<usize> {
    Ok(clusters.segments[segment_index(clusters, region)?].cluster)
}

fn next_cluster_id(clusters: &Clusters) -> usize {
    clusters
        .segments
        .iter()
        .map(|s| s.cluster + 1)
        .max()
        .unwrap_or(0)
}

/// Applies one edit, returning the edited clusters. An edit that would change nothing
/// (merging one cluster with itself, splitting a segment that is alone already, moving
/// a segment where it is) or that names a region that is not a wall segment is an error,
/// so the history never holds an edit without effect.
pub fn apply(clusters: &Clusters, edit: &Edit) -> Result<Clusters> {
    let mut out = clusters.clone();
    match edit {
        Edit::Merge { regions } => {
            let mut ids = regions
                .iter()
                .map(|&r| cluster_of(clusters, r))
                .collect::<Result<Vec<_>>>()?;
            ids.sort_unstable();
            ids.dedup();
            if ids.len() < 2 {
                return Err(Error::Invalid(format!(
                    "edit: merge needs segments of at least two clusters, found {} cluster(s)",
                    ids.len()
                )));
            }
            let target = ids[0];
            for s in &mut out.segments {
                if ids.binary_search(&s.cluster).is_ok() {
                    s.cluster = target;
                }
            }
        }
        Edit::Split { region } => {
            let index = segment_index(clusters, *region)?;
            let cluster = clusters.segments[index].cluster;
            let size = clusters
                .segments
                .iter()
                .filter(|s| s.cluster == cluster)
                .count();
            if size < 2 {
                return Err(Error::Invalid(format!(
                    "edit: view {} region {} is alone in its cluster already; nothing to split",
                    region.view, region.region
                )));
            }
            out.segments[index].cluster = next_cluster_id(clusters);
        }
        Edit::Move { region, to } => {
            let index = segment_index(clusters, *region)?;
            let target = cluster_of(clusters, *to)?;
            if clusters.segments[index].cluster == target {
                return Err(Error::Invalid(format!(
                    "edit: view {} region {} is in that cluster already",
                    region.view, region.region
                )));
            }
            out.segments[index].cluster = target;
        }
        Edit::NotWall { region } => {
            let index = segment_index(clusters, *region)?;
            out.segments.remove(index);
        }
        // Geometry edits change the assembled layout, not the clusters.
        _ => {}
    }
    Ok(out)
}

/// Replays the cluster edits of `edits` in order on `base` (geometry edits are left to
/// [`edited_layout`]).
pub fn apply_all(base: &Clusters, edits: &[Edit]) -> Result<Clusters> {
    edits
        .iter()
        .enumerate()
        .try_fold(base.clone(), |c, (i, e)| {
            apply(&c, e)
                .map_err(|err| Error::Invalid(format!("edit {} ({}): {err}", i + 1, e.describe())))
        })
}

/// g2's clusters with `edits` replayed and the layout assembled from them with the
/// geometry edits applied: what the viewer shows and exports. An edit that does not
/// apply, or that would make the layout impossible, is the error (naming the edit).
pub fn edited_layout(
    views: &[ViewPlanes],
    base: &Clusters,
    scale: Scale,
    thresholds: &Thresholds,
    edits: &[Edit],
) -> Result<(Clusters, Layout)> {
    let clusters = apply_all(base, edits)?;
    let layout = assemble_edited(views, &clusters, scale, thresholds, edits)?;
    Ok((clusters, layout))
}

/// The ordered edit list with an undo cursor: `edits[..cursor]` are applied, the rest
/// can be redone until a new edit replaces them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    edits: Vec<Edit>,
    cursor: usize,
}

impl History {
    /// A history holding `applied` followed by `undone` (redo-able) edits.
    pub fn new(applied: Vec<Edit>, undone: Vec<Edit>) -> Self {
        let cursor = applied.len();
        let mut edits = applied;
        edits.extend(undone);
        History { edits, cursor }
    }

    /// The edits in effect, in order.
    pub fn applied(&self) -> &[Edit] {
        &self.edits[..self.cursor]
    }

    /// The edits undone and not yet replaced (next to redo first).
    pub fn undone(&self) -> &[Edit] {
        &self.edits[self.cursor..]
    }

    /// Records a new edit after the applied ones; the undone ones are dropped.
    pub fn push(&mut self, edit: Edit) {
        self.edits.truncate(self.cursor);
        self.edits.push(edit);
        self.cursor += 1;
    }

    /// Undoes the last applied edit; returns it, or `None` when there is none.
    pub fn undo(&mut self) -> Option<&Edit> {
        if self.cursor == 0 {
            return None;
        }
        self.cursor -= 1;
        self.edits.get(self.cursor)
    }

    /// Redoes the next undone edit; returns it, or `None` when there is none.
    pub fn redo(&mut self) -> Option<&Edit> {
        if self.cursor == self.edits.len() {
            return None;
        }
        self.cursor += 1;
        self.edits.get(self.cursor - 1)
    }

    /// Whether anything can be undone.
    pub fn can_undo(&self) -> bool {
        self.cursor > 0
    }

    /// Whether anything can be redone.
    pub fn can_redo(&self) -> bool {
        self.cursor < self.edits.len()
    }
}
