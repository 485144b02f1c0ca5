//! The shared path after every front: f1 on each view's own pointmap, the alignment (or
//! the known cameras), then g1, the rooms, g2 and assemble.

use super::*;

/// The pairs a run aligns: all at full resolution (a pairs file, the ONNX path), or
/// streamed into a [`PairStore`] that sampled every pair and kept some at full resolution.
pub(super) enum AlignInput {
    /// Every pair, at full resolution.
    All(Vec<PairPrediction>),
    /// Every pair sampled, some kept at full resolution.
    Stored(StoredPairs),
}

impl AlignInput {
    /// The pairs at full resolution.
    fn full_pairs(&self) -> &[PairPrediction] {
        match self {
            AlignInput::All(pairs) => pairs,
            AlignInput::Stored(stored) => &stored.full,
        }
    }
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

/// Every view's [`View::known_camera`](crate::model::View::known_camera) with its
/// intrinsics at the pointmaps' resolution, for a [`PoseSource::Known`] run; a view
/// without one is the error, naming it.
fn known_cameras(room: &RoomInput) -> Result<Vec<(crate::geom::Pose, crate::geom::Intrinsics)>> {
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
fn own_pointmap(pairs: &[PairPrediction], view: usize) -> Result<&crate::model::Pointmap> {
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

/// What a front hands the shared path: f2's pointmaps, the number of views, and the pair
/// graph the network ran on (`None` for given pairs).
pub(super) struct Front<'a> {
    /// The pairs to align, or a scene aligned already.
    pub(super) pointmaps: Pointmaps<'a>,
    /// Number of views.
    pub(super) view_count: usize,
    /// The pair graph the network ran on.
    pub(super) pair_graph: Option<GraphChoice>,
}

/// f2's output as a front gives it.
pub(super) enum Pointmaps<'a> {
    /// Pair pointmaps, aligned (or fused with the cameras) on the shared path.
    Pairs {
        /// The pairs.
        input: AlignInput,
        /// What is known of the cameras.
        cameras: Cameras,
    },
    /// The authors' cache: its world pointmaps and cameras are the aligned scene.
    Cache(&'a crate::model::ReferenceCache),
}

impl Pointmaps<'_> {
    /// View `view`'s pointmap in its own camera frame, for f1: from the first pair it
    /// leads, or the cache's world points moved into its camera.
    fn own_pointmap(&self, view: usize) -> Result<std::borrow::Cow<'_, crate::model::Pointmap>> {
        match self {
            Pointmaps::Pairs { input, .. } => {
                own_pointmap(input.full_pairs(), view).map(std::borrow::Cow::Borrowed)
            }
            Pointmaps::Cache(cache) => {
                if view >= cache.points_world.len() {
                    return Err(Error::Invalid(format!(
                        "{}: there is no view {view}",
                        cache.dir.display()
                    )));
                }
                Ok(std::borrow::Cow::Owned(
                    crate::infer::reference::camera_frame(cache, view),
                ))
            }
        }
    }
}

/// The shared path after every front: f1 with `detector` on each view's own pointmap, the
/// alignment (or the known cameras, or the cache's scene), then g1, the rooms, g2 and
/// assemble.
pub(super) fn run_front(
    front: Front,
    detector: &dyn PlaneDetector,
    options: &RunOptions,
    ctx: &RunContext,
) -> Result<RunOutput> {
    let view_count = front.view_count;
    let detections = ctx.stage(
        Stage::Detect,
        || {
            (0..view_count)
                .map(|v| {
                    let own = front.pointmaps.own_pointmap(v)?;
                    let detections = detector.detect(v, &own)?;
                    ctx.progress(Stage::Detect, (v + 1) as f64 / view_count as f64);
                    Ok(detections)
                })
                .collect::<Result<Vec<_>>>()
        },
        |detections| Partial::Detections(detections.clone()),
    )?;
    let (pairs, scene, pair_scales) = match front.pointmaps {
        Pointmaps::Pairs { input, cameras } => {
            align_pairs(input, cameras, view_count, options, ctx)?
        }
        Pointmaps::Cache(cache) => {
            let scene = ctx.stage(
                Stage::Align,
                || crate::infer::reference::scene_from_cache(cache),
                |scene| Partial::Scene(Box::new(scene.clone())),
            )?;
            (Vec::new(), scene, Vec::new())
        }
    };
    let mut output = layout_from_scene(pairs, scene, pair_scales, detections, options, ctx)?;
    output.pair_graph = front.pair_graph;
    Ok(output)
}

/// f2's pairs aligned (or fused with the known cameras): the pairs kept at full
/// resolution, the aligned scene and each kept pair's scale; the scene handed to the
/// observer.
fn align_pairs(
    input: AlignInput,
    cameras: Cameras,
    view_count: usize,
    options: &RunOptions,
    ctx: &RunContext,
) -> Result<(Vec<PairPrediction>, AlignedScene, Vec<f64>)> {
    let (pairs, sampled) = match input {
        AlignInput::All(pairs) => (pairs, None),
        AlignInput::Stored(stored) => (stored.full, Some((stored.sampled, stored.full_index))),
    };
    let (scene, pair_scales) = ctx.stage(
        Stage::Align,
        || match cameras {
            Cameras::Given(known) => {
                let (poses, intrinsics): (Vec<_>, Vec<_>) = known.into_iter().unzip();
                let (mut scene, scales) = fuse_with_known_poses(&pairs, &poses, &intrinsics)?;
                // Another tool's cameras (COLMAP's) are in its own unit, not known to be
                // metres.
                if options.poses == PoseSource::Known {
                    scene.scale = crate::model::Scale::Arbitrary;
                }
                Ok((scene, scales))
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
                            ctx.cancel,
                        )?;
                        let scales = alignment.pair_scales.clone();
                        Ok((alignment.scene, scales))
                    }
                    Some((sampled, indices)) => {
                        let full: Vec<(usize, &PairPrediction)> =
                            indices.iter().copied().zip(&pairs).collect();
                        let alignment = crate::align::global::align_sampled(
                            sampled,
                            &full,
                            &align_options,
                            ctx.cancel,
                        )?;
                        // The kept pairs' scales, in the order of the kept pairs.
                        let scales = indices.iter().map(|&e| alignment.pair_scales[e]).collect();
                        Ok((alignment.scene, scales))
                    }
                }
            }
        },
        |(scene, _)| Partial::Scene(Box::new(scene.clone())),
    )?;
    Ok((pairs, scene, pair_scales))
}

/// g1 per view, the rooms, g2 and assemble on an aligned scene.
fn layout_from_scene(
    pairs: Vec<PairPrediction>,
    scene: AlignedScene,
    pair_scales: Vec<f64>,
    detections: Vec<ViewDetections>,
    options: &RunOptions,
    ctx: &RunContext,
) -> Result<RunOutput> {
    let progress = |stage, fraction| ctx.progress(stage, fraction);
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
    ctx.observer.emit(|| Partial::Views(views.clone()));
    ctx.check_cancel()?;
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
            ctx.observer
                .emit(|| Partial::Clusters(Box::new(clusters.clone())));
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
