//! Kind edits ([`Edit::SetKind`]): a region of f1's detections made a wall, the floor, the
//! ceiling, or not a plane. They act on one view's detections; g1 and g2 then run again
//! for the views they touch ([`crate::pipeline::rerun_with_kinds`]).

use std::collections::{BTreeMap, BTreeSet};

use crate::model::{Edit, PlaneKind, RegionKind, RegionRef, ViewDetections};
use crate::{Error, Result};

/// The last kind given to each region by the [`Edit::SetKind`]s of `edits`.
pub fn kind_edits(edits: &[Edit]) -> BTreeMap<RegionRef, RegionKind> {
    edits
        .iter()
        .filter_map(|e| match e {
            Edit::SetKind { region, kind } => Some((*region, *kind)),
            _ => None,
        })
        .collect()
}

/// View `view`'s detections with the kinds of `kinds` that name its regions: a region
/// made "not a plane" is removed, the others take their plane kind. Returns them with the
/// ids of the regions whose kind was set (g1 keeps those kinds instead of guessing). A
/// region the view does not have is the error.
pub fn detections_with_kinds(
    detections: &ViewDetections,
    view: usize,
    kinds: &BTreeMap<RegionRef, RegionKind>,
) -> Result<(ViewDetections, BTreeSet<usize>)> {
    let mut detections = detections.clone();
    let mut fixed = BTreeSet::new();
    for (region, kind) in kinds.range(
        RegionRef { view, region: 0 }..=RegionRef {
            view,
            region: usize::MAX,
        },
    ) {
        let Some(index) = detections
            .regions
            .iter()
            .position(|r| r.id == region.region)
        else {
            return Err(Error::Invalid(format!(
                "edit: view {view} has no region {}",
                region.region
            )));
        };
        let plane_kind = match kind {
            RegionKind::NotPlane => {
                detections.regions.remove(index);
                continue;
            }
            RegionKind::Wall => PlaneKind::Wall,
            RegionKind::Floor => PlaneKind::Floor,
            RegionKind::Ceiling => PlaneKind::Ceiling,
        };
        detections.regions[index].kind = plane_kind;
        fixed.insert(region.region);
    }
    Ok((detections, fixed))
}
