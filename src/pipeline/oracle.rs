//! The oracle's front: pair pointmaps and detections from the room's ground truth under
//! the oracle's error model ([`crate::infer::oracle`]), then the shared path.

use super::*;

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
                        options.unboxed_planes,
                    )
                })
                .collect::<Result<Vec<_>>>()?
        }
        DetectorSource::PlanesFromPointmap => detect_in_pointmaps(&stored.full, room.views.len())?,
    };
    progress(Stage::Detect, 1.0);
    observer.emit(|| Partial::Detections(detections.clone()));
    check_cancel(cancel)?;
    let truth = oracle
        .views
        .iter()
        .map(|v| (v.world_from_cam, v.intrinsics))
        .collect();
    let cameras = cameras_for(room, options, Some(truth))?;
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
