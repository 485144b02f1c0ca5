//! The fronts of inputs that start past f2: a `pairs.npz` (pairs only, planes from the
//! pointmap), the authors' cache, and the helpers every front shares (known cameras, a
//! view's own pointmap, planes from the pointmaps).

use super::*;

/// Every view's [`View::known_camera`](crate::model::View::known_camera) with its
/// intrinsics at the pointmaps' resolution, for a [`PoseSource::Known`] run; a view
/// without one is the error, naming it.
pub(super) fn known_cameras(
    room: &RoomInput,
) -> Result<Vec<(crate::geom::Pose, crate::geom::Intrinsics)>> {
    let geometries = room.network_geometries()?;
    room.views
        .iter()
        .zip(&geometries)
        .map(|(view, g)| {
            let known = view.known_camera.ok_or_else(|| {
                Error::Invalid(format!(
                    "room {}: no known camera for photo `{}` (the cameras given with --poses \
                     must include every photo)",
                    room.name, view.name
                ))
            })?;
            Ok((known.world_from_cam, g.intrinsics(&known.intrinsics)))
        })
        .collect()
}

/// View `view`'s pointmap in its own camera frame: from the first pair it leads.
pub(super) fn own_pointmap(
    pairs: &[PairPrediction],
    view: usize,
) -> Result<&crate::model::Pointmap> {
    pairs
        .iter()
        .find(|p| p.first == view)
        .map(|p| &p.points_first)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "view {view} leads no pair; its own pointmap is unknown"
            ))
        })
}

/// Plane regions of every view from its own pointmap (the first pair it leads).
pub(super) fn detect_in_pointmaps(
    pairs: &[PairPrediction],
    view_count: usize,
) -> Result<Vec<ViewDetections>> {
    (0..view_count)
        .map(|v| {
            crate::infer::planes_from_pointmap::planes_from_pointmap(own_pointmap(pairs, v)?)
                .map_err(|e| Error::Invalid(format!("view {v}: {e}")))
        })
        .collect()
}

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
    (observer.progress)(Stage::Pointmaps, 1.0);
    (observer.progress)(Stage::Detect, 0.0);
    let detections = detect_in_pointmaps(&pairs, view_count)?;
    (observer.progress)(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    finish(
        AlignInput::All(pairs),
        detections,
        Cameras::Align(Vec::new()),
        view_count,
        options,
        observer,
        cancel,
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
    (observer.progress)(Stage::Pointmaps, 1.0);
    (observer.progress)(Stage::Detect, 0.0);
    let detections = detect_in_pointmaps(&file.pairs, file.view_count)?;
    (observer.progress)(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    finish(
        AlignInput::All(file.pairs.clone()),
        detections,
        Cameras::Given(poses.iter().copied().zip(intrinsics).collect()),
        file.view_count,
        options,
        observer,
        cancel,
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
    let view_count = cache.points_world.len();
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "{}: {view_count} view(s); reconstruction needs at least 2",
            cache.dir.display()
        )));
    }
    (observer.progress)(Stage::Pointmaps, 1.0);
    (observer.progress)(Stage::Detect, 0.0);
    let detections = crate::infer::reference::detections_from_boxes(cache, options.unboxed_planes)?;
    (observer.progress)(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    (observer.progress)(Stage::Align, 0.0);
    let scene = crate::infer::reference::scene_from_cache(cache)?;
    (observer.progress)(Stage::Align, 1.0);
    observer.emit(|| Partial::Scene(Box::new(scene.clone())));
    check_cancel(cancel)?;
    from_scene(
        Vec::new(),
        scene,
        Vec::new(),
        detections,
        options,
        observer,
        cancel,
    )
}
