//! The ONNX front: pair pointmaps from the pointmap network, regions from the detector's
//! boxes (or the pointmaps alone), then the shared path.

use super::*;

/// [`run_observed`] with the ONNX networks: pair pointmaps from the pointmap model (on the
/// pairs of `options.pairs`), regions from the detector's boxes on each view's own
/// pointmap (or from the pointmaps alone without a detector), cameras from global alignment.
#[cfg(feature = "onnx")]
pub(super) fn run_onnx(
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
                let regions = crate::infer::reference::regions_from_boxes(
                    own,
                    &boxes,
                    &geometries[v],
                    options.unboxed_planes,
                )?;
                progress(Stage::Detect, (v + 1) as f64 / room.views.len() as f64);
                Ok(regions)
            })
            .collect::<Result<Vec<_>>>()?,
    };
    progress(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    // Photos have no true cameras: `--poses gt` aligns here.
    let cameras = cameras_for(room, options, None)?;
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
pub(super) fn run_onnx(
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
