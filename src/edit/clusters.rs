//! Cluster edits on g2's wall clusters: merge, split, move a segment, "not a wall".

use crate::model::{Clusters, Edit, RegionRef};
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

/// Replays the cluster edits of `edits` in order on `base` (geometry and scale edits are
/// left to [`super::edited_layout`]); the error names the edit by its number.
pub fn apply_all(base: &Clusters, edits: &[Edit]) -> Result<Clusters> {
    edits
        .iter()
        .enumerate()
        .try_fold(base.clone(), |c, (i, e)| {
            apply(&c, e)
                .map_err(|err| Error::Invalid(format!("edit {} ({}): {err}", i + 1, e.describe())))
        })
}
