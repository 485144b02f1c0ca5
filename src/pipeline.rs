//! Runs the stages in order with progress reports and cancellation:
//! f1 detect → f2 pair pointmaps → align → g1 → g2 → assemble.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use crate::align::fuse_with_known_poses;
use crate::align::global::AlignOptions;
use crate::align::sampled::{PairStore, StoredPairs};
use crate::edit::edited_layout;
use crate::infer::oracle::Oracle;
use crate::infer::{PlaneDetector, PointmapNetwork};
use crate::layout::single_view::{estimate_up, fit_regions, single_view, single_view_with_kinds};
use crate::layout::{Thresholds, assemble::assemble, merge::merge};
use crate::model::{
    AlignedScene, Backend, Clusters, DetectorSource, Edit, GraphChoice, Layout, PairGraph,
    PairPrediction, PlaneKind, PoseSource, RegionKind, RegionRef, RoomInput, RunOptions,
    ViewDetections, ViewPlanes,
};
use crate::{Error, Result};

/// A stage of the pipeline, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// f1: plane regions.
    Detect,
    /// f2: pair pointmaps.
    Pointmaps,
    /// Cameras and fused pointmaps.
    Align,
    /// g1: per-view planes.
    Planes,
    /// g2: wall merge.
    Merge,
    /// The final layout.
    Assemble,
}

impl Stage {
    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Detect => "detect planes",
            Stage::Pointmaps => "pair pointmaps",
            Stage::Align => "align",
            Stage::Planes => "per-view planes",
            Stage::Merge => "merge walls",
            Stage::Assemble => "assemble",
        }
    }
}

/// Every stage's output, kept so each can be shown and an edit re-runs only `assemble`.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// f1 per view.
    pub detections: Vec<ViewDetections>,
    /// f2 per ordered pair kept at full resolution: every pair of the graph, unless they
    /// exceed the pair store's budget ([`PairStore`]: then each photo's most confident led
    /// pairs; [`Self::pair_graph`] lists them all).
    pub pairs: Vec<PairPrediction>,
    /// The pair graph the network ran on; `None` for given pairs (a pairs file, the
    /// authors' cache).
    pub pair_graph: Option<GraphChoice>,
    /// Cameras and fused pointmaps.
    pub scene: AlignedScene,
    /// The solved scale (pair unit → world unit) of each pair in [`Self::pairs`].
    pub pair_scales: Vec<f64>,
    /// Gravity's up (world frame).
    pub up: DVec3,
    /// The thresholds used.
    pub thresholds: Thresholds,
    /// g1 per view.
    pub views: Vec<ViewPlanes>,
    /// g2, over the views of [`Self::room_views`].
    pub clusters: Clusters,
    /// The layout of the room of [`Self::room_views`].
    pub layout: Layout,
    /// The views of the room that `clusters` and `layout` are of, ascending: every view
    /// when the photos show one room, else the first room's ([`crate::layout::rooms`]).
    pub room_views: Vec<usize>,
    /// The capture's other rooms, when its photos show several (a flat), in the order of
    /// their first views; empty for one room.
    pub other_rooms: Vec<RoomPart>,
    /// Why the photos were grouped into those rooms: the links, joins and partitions
    /// ([`crate::layout::rooms::RoomGrouping`]).
    pub room_grouping: crate::layout::rooms::RoomGrouping,
    /// The room's ground truth re-rendered at the network resolution (noise-free; the
    /// oracle's own views), for evaluation without rendering it again.
    pub ground_truth: Option<Vec<crate::infer::oracle::OracleView>>,
}

/// One room of a capture of several: its views, its own wall merge and its layout.
#[derive(Clone, Debug)]
pub struct RoomPart {
    /// Its views, ascending.
    pub views: Vec<usize>,
    /// g2 over those views.
    pub clusters: Clusters,
    /// Its layout.
    pub layout: Layout,
}

impl RunOutput {
    /// Every room of the run: the first (`clusters`, `layout`, as edited by whoever holds
    /// this output) then the others; one entry for one room.
    pub fn rooms(&self) -> Vec<(&[usize], &Clusters, &Layout)> {
        std::iter::once((self.room_views.as_slice(), &self.clusters, &self.layout))
            .chain(
                self.other_rooms
                    .iter()
                    .map(|r| (r.views.as_slice(), &r.clusters, &r.layout)),
            )
            .collect()
    }

    /// Number of rooms the photos show (1 for one room).
    pub fn room_count(&self) -> usize {
        1 + self.other_rooms.len()
    }

    /// This output with room `k` of [`Self::rooms`] first (its clusters and layout in
    /// `clusters`, `layout` and `room_views`, the ones edits apply to) and the first in its
    /// place: the same rooms, with rooms 0 and `k` swapped.
    pub fn with_first_room(&self, k: usize) -> Result<RunOutput> {
        if k == 0 {
            return Ok(self.clone());
        }
        self.swapped_room(k)
    }

    /// As [`Self::with_first_room`] on a shared output: room 0 first is the output itself,
    /// shared (no copy of its pairs and pointmaps).
    pub fn shared_with_first_room(
        self: &std::sync::Arc<Self>,
        k: usize,
    ) -> Result<std::sync::Arc<RunOutput>> {
        if k == 0 {
            return Ok(std::sync::Arc::clone(self));
        }
        self.swapped_room(k).map(std::sync::Arc::new)
    }

    /// A copy with room `k` (≥ 1) and room 0 swapped.
    fn swapped_room(&self, k: usize) -> Result<RunOutput> {
        if k == 0 || k > self.other_rooms.len() {
            return Err(Error::Invalid(format!(
                "there is no room {} (the run has {})",
                k + 1,
                self.room_count()
            )));
        }
        let mut out = self.clone();
        let other = &mut out.other_rooms[k - 1];
        std::mem::swap(&mut out.room_views, &mut other.views);
        std::mem::swap(&mut out.clusters, &mut other.clusters);
        std::mem::swap(&mut out.layout, &mut other.layout);
        Ok(out)
    }
}

fn check_cancel(cancel: &AtomicBool) -> Result<()> {
    if cancel.load(Ordering::Relaxed) {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// A stage's output as soon as it is known, for viewers that show stages as they finish.
#[derive(Clone, Debug)]
pub enum Partial {
    /// f1's regions per view.
    Detections(Vec<ViewDetections>),
    /// The cameras and fused pointmaps.
    Scene(Box<AlignedScene>),
    /// g1's planes per view.
    Views(Vec<ViewPlanes>),
    /// g2's clusters.
    Clusters(Box<Clusters>),
}

/// Who hears about a run: `progress(stage, fraction)` as stages advance (from worker
/// threads too), `partial` once per finished stage. Stage outputs are copied for
/// `partial` only when it is there, so runs nobody watches pay nothing for it.
pub struct Observer<'a> {
    /// Progress reports.
    pub progress: &'a (dyn Fn(Stage, f64) + Sync),
    /// Stage outputs.
    pub partial: Option<&'a (dyn Fn(Partial) + Sync)>,
    /// Lines a person should read while the run goes on: the pair graph before the
    /// network runs on it, with the photos that resemble no other.
    pub notice: Option<&'a (dyn Fn(String) + Sync)>,
}

impl Observer<'_> {
    /// Hands `make()` to `partial`, when there is one.
    fn emit(&self, make: impl FnOnce() -> Partial) {
        if let Some(partial) = self.partial {
            partial(make());
        }
    }

    fn tell(&self, line: impl FnOnce() -> String) {
        if let Some(notice) = self.notice {
            notice(line());
        }
    }
}

/// Runs the whole pipeline on `room`. `progress(stage, fraction)` is called as stages
/// advance (from worker threads too); setting `cancel` stops the run with
/// [`Error::Cancelled`] at the next check (between and inside the long stages).
pub fn run(
    room: &RoomInput,
    options: &RunOptions,
    progress: &(dyn Fn(Stage, f64) + Sync),
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    run_observed(
        room,
        options,
        &Observer {
            progress,
            partial: None,
            notice: None,
        },
        cancel,
    )
}

/// [`run`], also handing each stage's output to `observer` as it finishes.
pub fn run_observed(
    room: &RoomInput,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    let progress = observer.progress;
    if room.views.len() < 2 {
        return Err(Error::Invalid(format!(
            "room {}: {} view(s); reconstruction needs at least 2",
            room.name,
            room.views.len()
        )));
    }
    if let Backend::Onnx(models) = &options.backend {
        return run_onnx(room, models, options, observer, cancel);
    }
    let graph = choose_pair_graph(room, options.pairs)?;
    observer.tell(|| graph.to_string());
    let oracle = Oracle::new_cancellable(room, options.oracle.clone(), cancel)?;
    check_cancel(cancel)?;
    let pair_list = &graph.pairs;
    // Each pair is sampled as it comes; only as many as the budget allows stay at full
    // resolution (every pair, for rooms of a few photos).
    let size = oracle
        .views
        .first()
        .map_or((0, 0), |v| (v.intrinsics.width, v.intrinsics.height));
    let store = std::sync::Mutex::new(PairStore::new(
        room.views.len(),
        pair_list.len(),
        size,
        AlignOptions::default().sample_stride,
    ));
    let done = std::sync::atomic::AtomicUsize::new(0);
    pair_list
        .par_iter()
        .enumerate()
        .try_for_each(|(e, &(i, j))| {
            check_cancel(cancel)?;
            let p = oracle.predict(room, i, j)?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Stage::Pointmaps, n as f64 / pair_list.len() as f64);
            store
                .lock()
                .map_err(|_| Error::Invalid("the pair store's lock was poisoned".into()))?
                .add(e, p)
        })?;
    let stored = store
        .into_inner()
        .map_err(|_| Error::Invalid("the pair store's lock was poisoned".into()))?
        .finish()?;
    check_cancel(cancel)?;
    progress(Stage::Detect, 0.0);
    let detections = match options.detector {
        DetectorSource::OracleMasks => (0..room.views.len())
            .map(|v| oracle.detect(room, v))
            .collect::<Result<Vec<_>>>()?,
        // NonCuboid's boxes, turned into regions on each view's own pointmap as the real
        // detector's are.
        DetectorSource::Boxes => {
            let geometries = room.network_geometries()?;
            (0..room.views.len())
                .map(|v| {
                    let boxes = oracle.detect_boxes(room, v)?;
                    crate::infer::reference::regions_from_boxes(
                        own_pointmap(&stored.full, v)?,
                        &boxes,
                        &geometries[v],
                    )
                })
                .collect::<Result<Vec<_>>>()?
        }
        DetectorSource::PlanesFromPointmap => detect_in_pointmaps(&stored.full, room.views.len())?,
    };
    progress(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    let cameras = match options.poses {
        PoseSource::GroundTruth => Cameras::Given(
            oracle
                .views
                .iter()
                .map(|v| (v.world_from_cam, v.intrinsics))
                .collect(),
        ),
        PoseSource::Known => Cameras::Given(known_cameras(room)?),
        PoseSource::Align => Cameras::Align(focal_priors(room, options)?),
    };
    let mut output = finish(
        AlignInput::Stored(stored),
        detections,
        cameras,
        room.views.len(),
        options,
        observer,
        cancel,
    )?;
    output.ground_truth = Some(oracle.views);
    output.pair_graph = Some(graph);
    Ok(output)
}

/// The pair graph `graph` stands for over the room's photos, checked to be connected;
/// [`PairGraph::Similar`] (and [`PairGraph::Auto`] above
/// [`crate::model::AUTO_COMPLETE_MAX_VIEWS`] photos) compares the photos' descriptors.
pub fn choose_pair_graph(room: &RoomInput, graph: PairGraph) -> Result<GraphChoice> {
    choose_pair_graph_with(room, graph, None)
}

/// [`choose_pair_graph`] comparing `descriptors` (one per photo: the pointmap encoder's
/// tokens, [`crate::infer::onnx::pointmap::OnnxPointmapNetwork::encode_and_describe`])
/// instead of the photos' pixels, when given.
pub fn choose_pair_graph_with(
    room: &RoomInput,
    graph: PairGraph,
    descriptors: Option<&[crate::infer::descriptor::PhotoDescriptor]>,
) -> Result<GraphChoice> {
    let n = room.views.len();
    let similarity = match (graph.resolve_for_photos(n), descriptors) {
        (PairGraph::Similar(_), Some(given)) => {
            if given.len() != n {
                return Err(Error::Invalid(format!(
                    "room {}: {} photo descriptors for {n} photos",
                    room.name,
                    given.len()
                )));
            }
            Some(crate::infer::descriptor::similarities(given)?)
        }
        (PairGraph::Similar(_), None) => {
            let descriptors: Vec<_> = room
                .views
                .par_iter()
                .map(|v| crate::infer::descriptor::describe_photo(&v.image))
                .collect();
            Some(crate::infer::descriptor::similarities(&descriptors)?)
        }
        _ => None,
    };
    graph
        .choose(n, similarity.as_deref())
        .map_err(|e| Error::Invalid(format!("room {}: {e}", room.name)))
}

/// [`run_observed`] with the ONNX networks: pair pointmaps from the pointmap model (on the
/// pairs of `options.pairs`), regions from the detector's boxes on each view's own
/// pointmap (or from the pointmaps alone without a detector), cameras from global alignment.
#[cfg(feature = "onnx")]
fn run_onnx(
    room: &RoomInput,
    models: &crate::model::OnnxModels,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    if options.poses == PoseSource::GroundTruth {
        return Err(Error::Invalid(
            "--poses gt needs the oracle backend (the ONNX networks give no ground-truth cameras); use --poses align".into(),
        ));
    }
    let progress = observer.progress;
    progress(Stage::Pointmaps, 0.0);
    let network =
        crate::infer::onnx::pointmap::OnnxPointmapNetwork::load(&models.pointmap, &models.options)?;
    let detector = models
        .detector
        .as_ref()
        .map(|path| crate::infer::onnx::detector::OnnxDetector::load(path, &models.options))
        .transpose()?;
    // A split graph's encoder describes the photos for `similar-K` (its tokens, averaged),
    // encoding each photo once for the decoder as well; the pixels describe them otherwise.
    let (encoded, graph) = match options.pairs.resolve_for_photos(room.views.len()) {
        PairGraph::Similar(k) => {
            // The encoder's share of the stage: at most 2·n·K ordered pairs follow.
            let n = room.views.len();
            let batches = (2 * n * k).div_ceil(network.batch_size().max(1));
            let share = n as f64 / (n + batches) as f64;
            match network.encode_and_describe(
                room,
                &|f| progress(Stage::Pointmaps, share * f),
                cancel,
            )? {
                Some((encoded, descriptors)) => (
                    Some(encoded),
                    choose_pair_graph_with(room, options.pairs, Some(&descriptors))?,
                ),
                None => (None, choose_pair_graph(room, options.pairs)?),
            }
        }
        _ => (None, choose_pair_graph(room, options.pairs)?),
    };
    observer.tell(|| graph.to_string());
    // As with the oracle, each pair is sampled as the network gives it and only as many as
    // the budget allows stay at full resolution (the network's size is the photos').
    let geometries = room.network_geometries()?;
    let size = geometries.first().map_or((0, 0), |g| (g.width, g.height));
    let mut store = PairStore::new(
        room.views.len(),
        graph.pairs.len(),
        size,
        AlignOptions::default().sample_stride,
    );
    network.predict_pairs_into(
        room,
        &graph.pairs,
        encoded,
        &|f| progress(Stage::Pointmaps, f),
        cancel,
        &mut |k, prediction| store.add(k, prediction),
    )?;
    let stored = store.finish()?;
    let pairs = &stored.full;
    check_cancel(cancel)?;
    progress(Stage::Detect, 0.0);
    let detections = match &detector {
        None => detect_in_pointmaps(pairs, room.views.len())?,
        Some(detector) => (0..room.views.len())
            .map(|v| {
                let photo = &room.views[v].image;
                let boxes = detector.detect_boxes(photo)?;
                let own = own_pointmap(pairs, v)?;
                let regions =
                    crate::infer::reference::regions_from_boxes(own, &boxes, &geometries[v])?;
                progress(Stage::Detect, (v + 1) as f64 / room.views.len() as f64);
                Ok(regions)
            })
            .collect::<Result<Vec<_>>>()?,
    };
    progress(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    let cameras = match options.poses {
        PoseSource::Known => Cameras::Given(known_cameras(room)?),
        PoseSource::Align | PoseSource::GroundTruth => Cameras::Align(focal_priors(room, options)?),
    };
    let mut output = finish(
        AlignInput::Stored(stored),
        detections,
        cameras,
        room.views.len(),
        options,
        observer,
        cancel,
    )?;
    output.pair_graph = Some(graph);
    Ok(output)
}

#[cfg(not(feature = "onnx"))]
fn run_onnx(
    _room: &RoomInput,
    _models: &crate::model::OnnxModels,
    _options: &RunOptions,
    _observer: &Observer,
    _cancel: &AtomicBool,
) -> Result<RunOutput> {
    Err(Error::Invalid(
        "this build has no ONNX backend: rebuild with the default `onnx` feature".into(),
    ))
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

/// Plane regions of every view from its own pointmap (the first pair it leads).
fn detect_in_pointmaps(pairs: &[PairPrediction], view_count: usize) -> Result<Vec<ViewDetections>> {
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

/// Runs the pipeline on an opened input ([`crate::io::input::open_input`]) from where its
/// source starts: photos through f1 and f2, pair predictions through alignment, a
/// reference cache through f3 only.
pub fn run_input(
    room: &RoomInput,
    source: &crate::io::input::InputSource,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    use crate::io::input::InputSource;
    match source {
        InputSource::Photos => run_observed(room, options, observer, cancel),
        InputSource::Pairs(_) | InputSource::Reference(_) if options.poses == PoseSource::Known => {
            Err(Error::Invalid(
                "known cameras (--poses colmap:DIR) are matched to photos by file name; a pairs \
                 file or a reference cache has no photo files: run on the photos, or use --poses align"
                    .into(),
            ))
        }
        InputSource::Pairs(file) if options.poses == PoseSource::GroundTruth => {
            run_on_pairs_with_known_poses(file, options, observer, cancel)
        }
        InputSource::Pairs(file) => run_on_pairs(
            file.pairs.clone(),
            file.view_count,
            options,
            observer,
            cancel,
        ),
        InputSource::Reference(cache) if options.poses == PoseSource::GroundTruth => {
            Err(Error::Invalid(format!(
                "{}: a reference cache carries its own aligned cameras (dust3r_output.npz poses), \
                 and no ground truth to replace them; --poses gt does not apply, use --poses align",
                cache.dir.display()
            )))
        }
        InputSource::Reference(cache) => run_on_reference(cache, options, observer, cancel),
    }
}

/// [`run_on_pairs`] with the file's own `gt_world_from_cam` and `focal_px` as the cameras
/// (`--poses gt`); a file without them is refused, never silently aligned.
fn run_on_pairs_with_known_poses(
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
    let detections = crate::infer::reference::detections_from_boxes(cache)?;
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

/// The pairs a run aligns: all at full resolution (a pairs file, the ONNX path), or
/// streamed into a [`PairStore`] that sampled every pair and kept some at full resolution.
enum AlignInput {
    All(Vec<PairPrediction>),
    Stored(StoredPairs),
}

/// What a run knows of the cameras before its alignment.
enum Cameras {
    /// Nothing but each view's focal prior (pixels of the pointmap), if any: aligned.
    Align(Vec<Option<(f64, crate::model::FocalPriorKind)>>),
    /// Every view's pose and intrinsics (pointmap resolution): the pairs are fused with them.
    Given(Vec<(crate::geom::Pose, crate::geom::Intrinsics)>),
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
fn finish(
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
fn from_scene(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The run settings' alignment defaults are the alignment's own.
    #[test]
    fn run_options_default_to_the_alignment_defaults() {
        let (run, align) = (RunOptions::default(), AlignOptions::default());
        assert_eq!(run.refine_iterations, align.refine_iterations);
        assert_eq!(run.points_on_rays, align.points_on_rays);
    }
}

/// g1's views and g2's clusters again with the region kinds of hand edits
/// ([`Edit::SetKind`]): what the other edits of a history apply to when it holds kind edits.
#[derive(Clone, Debug)]
pub struct Rekinded {
    /// The kinds as edited, per region (the last edit of a region counts).
    pub kinds: BTreeMap<RegionRef, RegionKind>,
    /// g1 with those kinds (only the views holding an edited region are fitted again).
    pub views: Vec<ViewPlanes>,
    /// g2 over those views, with the run's merge method.
    pub clusters: Clusters,
}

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

/// Runs g1 (for the views holding an edited region, with gravity as the run found it)
/// and g2 again with the region kinds `kinds`. A region not in f1's detections, or given
/// a plane kind its plane cannot have (a vertical "floor"), is the error, with the reason.
pub fn rekind(output: &RunOutput, kinds: &BTreeMap<RegionRef, RegionKind>) -> Result<Rekinded> {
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
            match kind {
                RegionKind::NotPlane => {
                    detections.regions.remove(index);
                }
                RegionKind::Wall | RegionKind::Floor | RegionKind::Ceiling => {
                    detections.regions[index].kind = match kind {
                        RegionKind::Wall => PlaneKind::Wall,
                        RegionKind::Floor => PlaneKind::Floor,
                        _ => PlaneKind::Ceiling,
                    };
                    fixed.insert(region.region);
                }
            }
        }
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
    Ok(Rekinded {
        kinds: kinds.clone(),
        views,
        clusters,
    })
}

/// The clusters and layout of `output` with `edits` applied: kind edits first (g1 and g2
/// again, [`rekind`]; `cache` keeps the last such result and is reused while the kinds
/// stay the same, and is emptied when `edits` hold none), then the cluster and geometry
/// edits ([`edited_layout`]).
pub fn edited_run(
    output: &RunOutput,
    edits: &[Edit],
    cache: &mut Option<Rekinded>,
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
        _ => rekind(output, &kinds)?,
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
