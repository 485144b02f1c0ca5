//! The front of photos: f2 on the pair graph chosen over them, then the shared path with
//! f1. The backends are the oracle (the room's ground truth under its error model,
//! [`crate::infer::oracle`]) and the ONNX networks; [`run_with`] takes any pair of them.

use super::*;
use crate::infer::PointmapPlanes;
use crate::infer::reference::OracleBoxes;

/// [`run`], also handing each stage's output to `observer` as it finishes: f2 and f1 from
/// the backend of `options` (the oracle's pairs and its detector, or the ONNX networks).
pub fn run_observed(
    room: &RoomInput,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    check_view_count(room)?;
    if let Backend::Onnx(models) = &options.backend {
        return run_onnx(room, models, options, observer, cancel);
    }
    let oracle = Oracle::new_cancellable(room, options.oracle.clone(), cancel)?;
    check_cancel(cancel)?;
    let truth = oracle
        .views
        .iter()
        .map(|v| (v.world_from_cam, v.intrinsics))
        .collect();
    let boxes = OracleBoxes {
        oracle: &oracle,
        room,
        unboxed_planes: options.unboxed_planes,
    };
    let detector: &dyn PlaneDetector = match options.detector {
        DetectorSource::OracleMasks => &oracle,
        // NonCuboid's boxes, turned into regions on each view's own pointmap as the real
        // detector's are.
        DetectorSource::Boxes => &boxes,
        DetectorSource::PlanesFromPointmap => &PointmapPlanes,
    };
    let mut output = run_with(
        room,
        &oracle,
        detector,
        Some(truth),
        options,
        observer,
        cancel,
    )?;
    output.ground_truth = Some(oracle.views);
    Ok(output)
}

/// Runs the pipeline on the photos of `room` with `network` as f2 and `detector` as f1,
/// of any backends (the oracle's pairs with the ONNX detector, the ONNX pointmaps with the
/// oracle's boxes, ...): the pair graph of `options.pairs` chosen over the photos (with the
/// network's own descriptors where it has them), its pairs predicted into the pair store,
/// then the shared path. `truth` holds the true cameras (pose, intrinsics at the network
/// resolution) where the backends know them, for `--poses gt`.
pub fn run_with(
    room: &RoomInput,
    network: &dyn PointmapNetwork,
    detector: &dyn PlaneDetector,
    truth: Option<Vec<(crate::geom::Pose, crate::geom::Intrinsics)>>,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    check_view_count(room)?;
    let ctx = RunContext::new(observer, cancel);
    let view_count = room.views.len();
    let stage_progress = |fraction| ctx.progress(Stage::Pointmaps, fraction);
    let descriptors = match options.pairs.resolve_for_photos(view_count) {
        PairGraph::Similar(neighbours) => {
            network.describe_photos(room, neighbours, &stage_progress, cancel)?
        }
        _ => None,
    };
    let graph = choose_pair_graph_with(room, options.pairs, descriptors.as_deref())?;
    observer.tell(|| graph.to_string());
    // Each pair is sampled as it comes; only as many as the budget allows stay at full
    // resolution (every pair, for rooms of a few photos).
    let geometries = room.network_geometries()?;
    let size = geometries.first().map_or((0, 0), |g| (g.width, g.height));
    let mut store = PairStore::new(
        view_count,
        graph.pairs.len(),
        size,
        AlignOptions::default().sample_stride,
    );
    network.predict_into(
        room,
        &graph.pairs,
        &stage_progress,
        cancel,
        &mut |k, prediction| store.add(k, prediction),
    )?;
    let stored = store.into_stored()?;
    ctx.check_cancel()?;
    let cameras = cameras_for(room, options, truth)?;
    run_front(
        Front {
            pointmaps: Pointmaps::Pairs {
                input: AlignInput::Stored(stored),
                cameras,
            },
            view_count,
            pair_graph: Some(graph),
        },
        detector,
        options,
        &ctx,
    )
}

/// A room of fewer than two photos is refused, naming it.
fn check_view_count(room: &RoomInput) -> Result<()> {
    if room.views.len() < 2 {
        return Err(Error::Invalid(format!(
            "room {}: {} view(s); reconstruction needs at least 2",
            room.name,
            room.views.len()
        )));
    }
    Ok(())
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
    (observer.progress)(Stage::Pointmaps, 0.0);
    let network =
        crate::infer::onnx::pointmap::OnnxPointmapNetwork::load(&models.pointmap, &models.options)?;
    let detector = models
        .detector
        .as_ref()
        .map(|path| crate::infer::onnx::detector::OnnxDetector::load(path, &models.options))
        .transpose()?;
    let boxes = detector
        .as_ref()
        .map(|detector| crate::infer::onnx::detector::DetectorBoxes {
            detector,
            room,
            unboxed_planes: options.unboxed_planes,
        });
    let detector: &dyn PlaneDetector = match &boxes {
        Some(boxes) => boxes,
        None => &PointmapPlanes,
    };
    // Photos have no true cameras: `--poses gt` is refused above.
    run_with(room, &network, detector, None, options, observer, cancel)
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
