//! The shared path after every front: alignment (or known cameras), then g1, the rooms,
//! g2 and assemble.

use super::*;

/// The pairs a run aligns: all at full resolution (a pairs file, the ONNX path), or
/// streamed into a [`PairStore`] that sampled every pair and kept some at full resolution.
pub(super) enum AlignInput {
    All(Vec<PairPrediction>),
    Stored(StoredPairs),
}

/// What a run knows of the cameras before its alignment.
pub(super) enum Cameras {
    /// Nothing but each view's focal prior (pixels of the pointmap), if any: aligned.
    Align(Vec<Option<(f64, crate::model::FocalPriorKind)>>),
    /// Every view's pose and intrinsics (pointmap resolution): the pairs are fused with them.
    Given(Vec<(crate::geom::Pose, crate::geom::Intrinsics)>),
}

/// The cameras a front's run uses: the known ones (`--poses colmap:`/`realestate10k:`),
/// the true ones for `--poses gt` where the front has them (`truth`, network pixels), else
/// the alignment's, with the views' focal priors.
pub(super) fn cameras_for(
    room: &RoomInput,
    options: &RunOptions,
    truth: Option<Vec<(crate::geom::Pose, crate::geom::Intrinsics)>>,
) -> Result<Cameras> {
    Ok(match (options.poses, truth) {
        (PoseSource::Known, _) => Cameras::Given(known_cameras(room)?),
        (PoseSource::GroundTruth, Some(truth)) => Cameras::Given(truth),
        _ => Cameras::Align(focal_priors(room, options)?),
    })
}

/// Each view's [`View::focal_prior`](crate::model::View::focal_prior) in pixels of its
/// pointmap ([`crate::model::NetworkGeometry`]); EXIF priors only with
/// [`RunOptions::exif_focal`].
fn focal_priors(
    room: &RoomInput,
    options: &RunOptions,
) -> Result<Vec<Option<(f64, crate::model::FocalPriorKind)>>> {
    let geometries = room.network_geometries()?;
    room.views
        .iter()
        .zip(&geometries)
        .map(|(view, g)| {
            let Some(prior) = view.focal_prior else {
                return Ok(None);
            };
            if prior.kind != crate::model::FocalPriorKind::Given && !options.exif_focal {
                return Ok(None);
            }
            Ok(Some((prior.focal_px * g.scale, prior.kind)))
        })
        .collect()
}

/// Align (or fuse with known cameras), g1, g2 and assemble.
pub(super) fn finish(
    input: AlignInput,
    detections: Vec<ViewDetections>,
    cameras: Cameras,
    view_count: usize,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let progress = observer.progress;
    progress(Stage::Align, 0.0);
    let (pairs, sampled) = match input {
        AlignInput::All(pairs) => (pairs, None),
        AlignInput::Stored(stored) => (stored.full, Some((stored.sampled, stored.full_index))),
    };
    let (scene, pair_scales) = match cameras {
        Cameras::Given(known) => {
            let (poses, intrinsics): (Vec<_>, Vec<_>) = known.into_iter().unzip();
            let (mut scene, scales) = fuse_with_known_poses(&pairs, &poses, &intrinsics)?;
            // Another tool's cameras (COLMAP's) are in its own unit, not known to be metres.
            if options.poses == PoseSource::Known {
                scene.scale = crate::model::Scale::Arbitrary;
            }
            (scene, scales)
        }
        Cameras::Align(focal_priors) => {
            let align_options = AlignOptions {
                refine_iterations: options.refine_iterations,
                points_on_rays: options.points_on_rays,
                focal_priors,
                ..AlignOptions::default()
            };
            match &sampled {
                None => {
                    let alignment = crate::align::global::align_cancellable(
                        &pairs,
                        view_count,
                        &align_options,
                        cancel,
                    )?;
                    let scales = alignment.pair_scales.clone();
                    (alignment.scene, scales)
                }
                Some((sampled, indices)) => {
                    let full: Vec<(usize, &PairPrediction)> =
                        indices.iter().copied().zip(&pairs).collect();
                    let alignment = crate::align::global::align_sampled(
                        sampled,
                        &full,
                        &align_options,
                        cancel,
                    )?;
                    // The kept pairs' scales, in the order of the kept pairs.
                    let scales = indices.iter().map(|&e| alignment.pair_scales[e]).collect();
                    (alignment.scene, scales)
                }
            }
        }
    };
    progress(Stage::Align, 1.0);
    observer.emit(|| Partial::Scene(Box::new(scene.clone())));
    check_cancel(cancel)?;
    from_scene(
        pairs,
        scene,
        pair_scales,
        detections,
        options,
        observer,
        cancel,
    )
}

/// g1, g2 and assemble on an aligned scene.
pub(super) fn from_scene(
    pairs: Vec<PairPrediction>,
    scene: AlignedScene,
    pair_scales: Vec<f64>,
    detections: Vec<ViewDetections>,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let progress = observer.progress;
    let view_count = scene.points_world.len();
    let thresholds = Thresholds::for_scene(scene.scale, median_depth(&scene));
    progress(Stage::Planes, 0.0);
    let fits = (0..view_count)
        .into_par_iter()
        .map(|v| fit_regions(&scene, v, &detections[v], &thresholds))
        .collect::<Result<Vec<_>>>()?;
    let up = estimate_up(&fits, &scene, &thresholds);
    let views: Vec<ViewPlanes> = fits
        .into_iter()
        .enumerate()
        .map(|(v, f)| single_view(&scene, v, &detections[v], f, up, &thresholds))
        .collect();
    progress(Stage::Planes, 1.0);
    observer.emit(|| Partial::Views(views.clone()));
    check_cancel(cancel)?;
    // The rooms the photos show, each merged and assembled on its own.
    let room_grouping =
        crate::layout::rooms::group_views(&scene, &detections, &views, up, &thresholds);
    let groups = room_grouping.rooms.clone();
    let room_count = groups.len();
    progress(Stage::Merge, 0.0);
    let mut rooms = Vec::with_capacity(room_count);
    for (k, group) in groups.into_iter().enumerate() {
        let room_planes: Vec<ViewPlanes> = if room_count == 1 {
            views.clone()
        } else {
            views
                .iter()
                .filter(|v| group.binary_search(&v.view).is_ok())
                .cloned()
                .collect()
        };
        let clusters = merge(
            &room_planes,
            up,
            options.merge,
            &thresholds,
            Some(&scene.points_world),
        )?;
        progress(Stage::Merge, (k + 1) as f64 / room_count as f64);
        if k == 0 {
            observer.emit(|| Partial::Clusters(Box::new(clusters.clone())));
        }
        progress(Stage::Assemble, k as f64 / room_count as f64);
        let layout = assemble(&room_planes, &clusters, scene.scale, &thresholds).map_err(|e| {
            if room_count == 1 {
                e
            } else {
                Error::Degenerate(format!(
                    "room {} of {room_count} (views {group:?}): {e}",
                    k + 1
                ))
            }
        })?;
        rooms.push(RoomPart {
            views: group,
            clusters,
            layout,
        });
    }
    progress(Stage::Assemble, 1.0);
    let mut rooms = rooms.into_iter();
    let Some(first) = rooms.next() else {
        return Err(Error::Invalid("g2: no views to merge".into()));
    };
    let (room_views, clusters, layout) = (first.views, first.clusters, first.layout);
    let other_rooms: Vec<RoomPart> = rooms.collect();
    Ok(RunOutput {
        detections,
        pairs,
        pair_graph: None,
        scene,
        pair_scales,
        up,
        thresholds,
        views,
        clusters,
        layout,
        room_views,
        other_rooms,
        room_grouping,
        ground_truth: None,
    })
}

/// Median distance from each camera to its confident points (sampled).
pub fn median_depth(scene: &AlignedScene) -> f64 {
    let mut distances: Vec<f64> = scene
        .points_world
        .iter()
        .zip(&scene.world_from_cam)
        .flat_map(|(points, pose)| {
            (0..points.len())
                .step_by(97)
                .filter(|&i| points.is_valid(i))
                .map(move |i| {
                    let p = points.points[i];
                    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64).distance(pose.translation)
                })
        })
        .collect();
    if distances.is_empty() {
        return f64::NAN;
    }
    distances.sort_by(f64::total_cmp);
    distances[distances.len() / 2]
}
