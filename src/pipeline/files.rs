//! The fronts of inputs that start past f2: a `pairs.npz` (pairs only, planes from the
//! pointmap) and the authors' cache.

use super::*;

/// Runs the pipeline on DUSt3R pair predictions read from a file (`pairs.npz`): the
/// plane regions come from each view's own pointmap, the cameras from global alignment.
pub fn run_on_pairs(
    pairs: Vec<PairPrediction>,
    view_count: usize,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "{view_count} view(s); reconstruction needs at least 2"
        )));
    }
    let ctx = RunContext::new(observer, cancel);
    ctx.progress(Stage::Pointmaps, 1.0);
    run_front(
        Front {
            pointmaps: Pointmaps::Pairs {
                input: AlignInput::All(pairs),
                cameras: Cameras::Align(Vec::new()),
            },
            view_count,
            pair_graph: None,
        },
        &PointmapPlanes,
        options,
        &ctx,
    )
}

/// [`run_on_pairs`] with the file's own `gt_world_from_cam` and `focal_px` as the cameras
/// (`--poses gt`); a file without them is refused, never silently aligned.
pub(super) fn run_on_pairs_with_known_poses(
    file: &crate::io::pairs_npz::PairsFile,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let (Some(poses), Some(focal)) = (&file.gt_world_from_cam, &file.focal_px) else {
        return Err(Error::Invalid(
            "--poses gt on a pairs.npz needs its gt_world_from_cam (N,4,4) and focal_px arrays, \
             which this file does not have; use --poses align"
                .into(),
        ));
    };
    let intrinsics = (0..file.view_count)
        .map(|v| {
            let map = file
                .pairs
                .iter()
                .find_map(|p| {
                    if p.first == v {
                        Some(&p.points_first)
                    } else if p.second == v {
                        Some(&p.points_second)
                    } else {
                        None
                    }
                })
                .ok_or_else(|| Error::Invalid(format!("pairs.npz: view {v} is in no pair")))?;
            crate::geom::Intrinsics::centred(map.width, map.height, focal[v], focal[v])
        })
        .collect::<Result<Vec<_>>>()?;
    let ctx = RunContext::new(observer, cancel);
    ctx.progress(Stage::Pointmaps, 1.0);
    run_front(
        Front {
            pointmaps: Pointmaps::Pairs {
                input: AlignInput::All(file.pairs.clone()),
                cameras: Cameras::Given(poses.iter().copied().zip(intrinsics).collect()),
            },
            view_count: file.view_count,
            pair_graph: None,
        },
        &PointmapPlanes,
        options,
        &ctx,
    )
}

/// Runs f3 on a room the reference pipeline has cached (`dust3r_output.npz` and
/// `plane_detection.json`): its aligned scene and its detector's boxes turned into regions
/// ([`crate::infer::reference`]), then g1, g2 and assemble.
pub fn run_on_reference(
    cache: &crate::model::ReferenceCache,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let boxes = crate::infer::reference::CachedBoxes {
        cache,
        unboxed_planes: options.unboxed_planes,
    };
    run_on_reference_with(cache, &boxes, options, observer, cancel)
}

/// [`run_on_reference`] with `detector` as f1 on each view's pointmap moved into its
/// camera (the cache's boxes, or [`crate::infer::PointmapPlanes`]: the cache's pointmaps
/// alone).
pub fn run_on_reference_with(
    cache: &crate::model::ReferenceCache,
    detector: &dyn PlaneDetector,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let view_count = cache.points_world.len();
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "{}: {view_count} view(s); reconstruction needs at least 2",
            cache.dir.display()
        )));
    }
    let ctx = RunContext::new(observer, cancel);
    ctx.progress(Stage::Pointmaps, 1.0);
    run_front(
        Front {
            pointmaps: Pointmaps::Cache(cache),
            view_count,
            pair_graph: None,
        },
        detector,
        options,
        &ctx,
    )
}
