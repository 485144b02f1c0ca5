//! Re-running only what hand edits need: kind edits redo g1 and g2 for the views they
//! touch; cluster, geometry and scale edits replay on g2's clusters ([`crate::edit`]).

use super::*;
use crate::edit::{detections_with_kinds, edited_layout, kind_edits};

/// g1's views and g2's clusters again with the region kinds of hand edits
/// ([`Edit::SetKind`]): what the other edits of a history apply to when it holds kind edits.
#[derive(Clone, Debug)]
pub struct KindEditedRun {
    /// The kinds as edited, per region (the last edit of a region counts).
    pub kinds: BTreeMap<RegionRef, RegionKind>,
    /// g1 with those kinds (only the views holding an edited region are fitted again).
    pub views: Vec<ViewPlanes>,
    /// g2 over those views, with the run's merge method.
    pub clusters: Clusters,
}

/// Runs g1 (for the views holding an edited region, with gravity as the run found it)
/// and g2 again with the region kinds `kinds`. A region not in f1's detections, or given
/// a plane kind its plane cannot have (a vertical "floor"), is the error, with the reason.
pub fn rerun_with_kinds(
    output: &RunOutput,
    kinds: &BTreeMap<RegionRef, RegionKind>,
) -> Result<KindEditedRun> {
    // The edited room's views only: g2 merges one room.
    let mut views: Vec<ViewPlanes> = output
        .views
        .iter()
        .filter(|v| output.room_views.binary_search(&v.view).is_ok())
        .cloned()
        .collect();
    let touched: BTreeSet<usize> = kinds.keys().map(|r| r.view).collect();
    for &view in &touched {
        if view < output.detections.len() && output.room_views.binary_search(&view).is_err() {
            return Err(Error::Invalid(format!(
                "edit: view {view} is not a view of the room being edited (its views are {:?})",
                output.room_views
            )));
        }
        let Some(detections) = output.detections.get(view) else {
            return Err(Error::Invalid(format!(
                "edit: there is no view {view} (the run has {})",
                output.detections.len()
            )));
        };
        let (detections, fixed) = detections_with_kinds(detections, view, kinds)?;
        let fits = fit_regions(&output.scene, view, &detections, &output.thresholds)?;
        let planes = single_view_with_kinds(
            &output.scene,
            view,
            &detections,
            fits,
            output.up,
            &output.thresholds,
            &fixed,
        );
        for region in &fixed {
            if let Some(r) = planes.rejected.iter().find(|r| r.region.region == *region) {
                let kind = kinds[&RegionRef {
                    view,
                    region: *region,
                }];
                return Err(Error::Invalid(format!(
                    "edit: view {view} region {region} cannot be a {}: {}",
                    kind.name(),
                    r.reason
                )));
            }
        }
        match views.iter_mut().find(|v| v.view == view) {
            Some(slot) => *slot = planes,
            None => views.push(planes),
        }
    }
    let mut clusters = merge(
        &views,
        output.up,
        output.clusters.method,
        &output.thresholds,
        Some(&output.scene.points_world),
    )?;
    // The clusters that stay keep their ids (and colours in the window).
    clusters.renumber_like(&output.clusters);
    Ok(KindEditedRun {
        kinds: kinds.clone(),
        views,
        clusters,
    })
}

/// The clusters and layout of `output` with `edits` applied: kind edits first (g1 and g2
/// again, [`rerun_with_kinds`]; `cache` keeps the last such result and is reused while the kinds
/// stay the same, and is emptied when `edits` hold none), then the cluster and geometry
/// edits ([`edited_layout`]).
pub fn edited_run(
    output: &RunOutput,
    edits: &[Edit],
    cache: &mut Option<KindEditedRun>,
) -> Result<(Clusters, Layout)> {
    let kinds = kind_edits(edits);
    if kinds.is_empty() {
        *cache = None;
        return edited_layout(
            &output.views,
            &output.clusters,
            output.scene.scale,
            &output.thresholds,
            edits,
        );
    }
    let base = match cache.take() {
        Some(c) if c.kinds == kinds => c,
        _ => rerun_with_kinds(output, &kinds)?,
    };
    let result = edited_layout(
        &base.views,
        &base.clusters,
        output.scene.scale,
        &output.thresholds,
        edits,
    );
    *cache = Some(base);
    result
}
