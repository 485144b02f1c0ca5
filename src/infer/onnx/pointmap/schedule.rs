//! Running the pointmap network on a room's pairs: photos preprocessed, encoded once
//! (split form), pairs in batches, the encoder beside the decoder on request.

use super::*;

impl OnnxPointmapNetwork {
    /// A split graph's encoder run once on every photo of `room`, with a global descriptor
    /// of each photo from its tokens (the first floating-point encoder output: `N × C`
    /// tokens averaged over N, or a `C × H × W` map over H × W, made a unit vector): what the `similar-K` pair graph
    /// compares before any pair is decoded. The encodings are kept for
    /// [`Self::predict_pairs_into`], so no photo is encoded twice. `None` for a one-graph
    /// model, which has no encoder of its own (the pixels' descriptor is used then).
    /// `progress(fraction of the photos)` after each photo.
    pub fn encode_and_describe(
        &self,
        room: &RoomInput,
        progress: &dyn Fn(f64),
        cancel: &AtomicBool,
    ) -> Result<Option<(EncodedViews, Vec<crate::infer::descriptor::PhotoDescriptor>)>> {
        let Form::Split {
            encoder,
            shape_type,
            features,
            ..
        } = &self.form
        else {
            return Ok(None);
        };
        let every: Vec<(usize, usize)> = (0..room.views.len()).map(|v| (v, v)).collect();
        let (images, _) = self.preprocess_views(room, &every)?;
        let mut session = encoder
            .lock()
            .map_err(|_| Error::Invalid("pointmap encoder: a previous run panicked".into()))?;
        let mut encoded = BTreeMap::new();
        let mut descriptors = Vec::with_capacity(room.views.len());
        for v in 0..room.views.len() {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let blobs = self.encode_one(
                &mut session,
                v,
                image_of(&images, v)?,
                *shape_type,
                features,
            )?;
            descriptors.push(token_descriptor(&blobs).ok_or_else(|| {
                Error::Invalid(format!(
                    "pointmap encoder: view {v}: no floating-point output of tokens [1, N, C] or a feature map [1, C, H, W] to describe the photo by"
                ))
            })?);
            encoded.insert(v, blobs);
            progress((v + 1) as f64 / room.views.len().max(1) as f64);
        }
        Ok(Some((EncodedViews(encoded), descriptors)))
    }

    /// Predicts `pairs` of `room`'s views (results in the order of `pairs`), in batches;
    /// `progress(fraction)` after each network run (an encoding or a batch of pairs);
    /// `cancel` is checked before each run.
    ///
    /// The split form encodes each photo once, in the order the pairs first need them, and
    /// decodes each pair once its two photos are encoded. With `overlap_encoder` the encoder
    /// runs on a thread of its own, so the encoding of the next photo overlaps the decoding
    /// of the last pairs; without it, every photo is encoded first.
    pub fn predict_pairs(
        &self,
        room: &RoomInput,
        pairs: &[(usize, usize)],
        progress: &dyn Fn(f64),
        cancel: &AtomicBool,
    ) -> Result<Vec<PairPrediction>> {
        let mut slots: Vec<Option<PairPrediction>> = (0..pairs.len()).map(|_| None).collect();
        self.predict_pairs_into(room, pairs, None, progress, cancel, &mut |k, prediction| {
            if let Some(slot) = slots.get_mut(k) {
                *slot = Some(prediction);
            }
            Ok(())
        })?;
        slots
            .into_iter()
            .map(|p| p.ok_or_else(|| Error::Invalid("pointmap model: a pair was not run".into())))
            .collect()
    }

    /// [`Self::predict_pairs`], handing each pair to `sink` (with its index in `pairs`) as
    /// soon as the network gives it, so a caller can sample it and let it go
    /// ([`crate::align::sampled::PairStore`]) instead of holding every pair at full size.
    /// Pairs come in the order they run, not in the order of `pairs`. `encoded` are photos
    /// the split graph's encoder already ran on ([`Self::encode_and_describe`]).
    pub fn predict_pairs_into(
        &self,
        room: &RoomInput,
        pairs: &[(usize, usize)],
        encoded: Option<EncodedViews>,
        progress: &dyn Fn(f64),
        cancel: &AtomicBool,
        sink: &mut dyn FnMut(usize, PairPrediction) -> Result<()>,
    ) -> Result<()> {
        let (images, (w, h)) = self.preprocess_views(room, pairs)?;
        match &self.form {
            Form::Pair {
                session,
                shape_types,
            } => {
                let mut done = 0usize;
                for chunk in pairs.chunks(self.batch_size()) {
                    if cancel.load(Ordering::Relaxed) {
                        return Err(Error::Cancelled);
                    }
                    let mut inputs: Vec<(Cow<'static, str>, SessionInputValue<'static>)> =
                        Vec::new();
                    for (k, name) in ["img1", "img2"].into_iter().enumerate() {
                        let mut data = Vec::with_capacity(chunk.len() * 3 * (w * h) as usize);
                        for &(i, j) in chunk {
                            data.extend_from_slice(
                                &image_of(&images, if k == 0 { i } else { j })?.chw,
                            );
                        }
                        let blob = Blob::F32(vec![chunk.len() as i64, 3, h as i64, w as i64], data);
                        inputs.push((name.into(), blob.into_input()?));
                    }
                    for (name, ty) in ["true_shape1", "true_shape2"].into_iter().zip(shape_types) {
                        if let Some(ty) = ty {
                            inputs.push((
                                name.into(),
                                true_shape(*ty, chunk.len(), h, w).into_input()?,
                            ));
                        }
                    }
                    for prediction in self.run_batch(session, inputs, chunk, (w, h))? {
                        sink(done, prediction)?;
                        done += 1;
                    }
                    progress(done as f64 / pairs.len().max(1) as f64);
                }
                Ok(())
            }
            Form::Split {
                encoder,
                decoder,
                shape_type,
                features,
            } => self.predict_split(
                (w, h),
                &images,
                pairs,
                (encoder, decoder),
                (*shape_type, features),
                encoded.map(|e| e.0).unwrap_or_default(),
                progress,
                cancel,
                sink,
            ),
        }
    }

    /// The views `pairs` use, preprocessed once each and checked against the model's size,
    /// and the one network (W, H) they all have.
    fn preprocess_views(
        &self,
        room: &RoomInput,
        pairs: &[(usize, usize)],
    ) -> Result<(BTreeMap<usize, NetworkImage>, (u32, u32))> {
        let mut images = BTreeMap::new();
        // One network size for all: a photo of another aspect ratio is cropped to it.
        let geometries = room.network_geometries()?;
        for v in pairs.iter().flat_map(|&(i, j)| [i, j]) {
            if images.contains_key(&v) {
                continue;
            }
            let view = room.views.get(v).ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: a pair names view {v}, but the room has {} views",
                    room.name,
                    room.views.len()
                ))
            })?;
            let image = preprocess(&view.image, geometries[v]).map_err(|e| {
                Error::Invalid(format!("{}: view {v} ({}): {e}", room.name, view.name))
            })?;
            self.check_size(v, &image)?;
            images.insert(v, image);
        }
        let size = images.values().next().map_or((0, 0), |image| {
            (image.geometry.width, image.geometry.height)
        });
        Ok((images, size))
    }

    /// [`Self::predict_pairs`] for the split form: an encoder thread and the decoder here.
    #[allow(clippy::too_many_arguments)]
    fn predict_split(
        &self,
        (w, h): (u32, u32),
        images: &BTreeMap<usize, NetworkImage>,
        pairs: &[(usize, usize)],
        (encoder, decoder): (&Mutex<Session>, &Mutex<Session>),
        (shape_type, names): (Option<TensorElementType>, &[String]),
        mut encoded: BTreeMap<usize, Vec<Blob>>,
        progress: &dyn Fn(f64),
        cancel: &AtomicBool,
        sink: &mut dyn FnMut(usize, PairPrediction) -> Result<()>,
    ) -> Result<()> {
        if pairs.is_empty() {
            return Ok(());
        }
        // Photos in the order the pairs first need them; pairs in the order their later
        // photo is encoded (stable, so ties keep the caller's order).
        let mut order: Vec<usize> = Vec::with_capacity(images.len());
        for v in pairs.iter().flat_map(|&(i, j)| [i, j]) {
            if !order.contains(&v) {
                order.push(v);
            }
        }
        let rank = |v: usize| order.iter().position(|&o| o == v).unwrap_or(order.len());
        let mut schedule: Vec<usize> = (0..pairs.len()).collect();
        schedule.sort_by_key(|&k| rank(pairs[k].0).max(rank(pairs[k].1)));
        let runs_total = (order.len() + pairs.len().div_ceil(self.batch_size())) as f64;
        // Photos encoded beforehand count as runs done.
        encoded.retain(|v, _| order.contains(v));
        let mut runs = encoded.len();
        if !self.overlap_encoder {
            let mut session = encoder
                .lock()
                .map_err(|_| Error::Invalid("pointmap encoder: a previous run panicked".into()))?;
            let missing: Vec<usize> = order
                .iter()
                .copied()
                .filter(|v| !encoded.contains_key(v))
                .collect();
            for v in missing {
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::Cancelled);
                }
                let blobs =
                    self.encode_one(&mut session, v, image_of(images, v)?, shape_type, names)?;
                encoded.insert(v, blobs);
                runs += 1;
                progress(runs as f64 / runs_total);
            }
        }
        // The encoder thread's work: the photos not encoded yet (none without overlap).
        let to_encode: Vec<usize> = order
            .iter()
            .copied()
            .filter(|v| !encoded.contains_key(v))
            .collect();
        let stop = &AtomicBool::new(false);
        let to_encode = &to_encode;
        let (send, receive) = std::sync::mpsc::channel::<(usize, Result<Vec<Blob>>)>();
        std::thread::scope(|scope| {
            // `send` moves into the thread, so the channel closes when the thread ends for
            // any reason (done, cancelled, failed) and a waiting `recv` returns.
            scope.spawn(move || {
                if to_encode.is_empty() {
                    return;
                }
                let Ok(mut session) = encoder.lock() else {
                    let _ = send.send((
                        to_encode[0],
                        Err(Error::Invalid(
                            "pointmap encoder: a previous run panicked".into(),
                        )),
                    ));
                    return;
                };
                for &v in to_encode {
                    if stop.load(Ordering::Relaxed) || cancel.load(Ordering::Relaxed) {
                        return;
                    }
                    let encoded = match image_of(images, v) {
                        Ok(image) => self.encode_one(&mut session, v, image, shape_type, names),
                        Err(e) => Err(e),
                    };
                    let failed = encoded.is_err();
                    // The receiver is gone only when the decoder side has returned.
                    if send.send((v, encoded)).is_err() || failed {
                        return;
                    }
                }
            });
            let result = (|| {
                for chunk_indices in schedule.chunks(self.batch_size()) {
                    let chunk: Vec<(usize, usize)> =
                        chunk_indices.iter().map(|&k| pairs[k]).collect();
                    while let Some(v) = chunk
                        .iter()
                        .flat_map(|&(i, j)| [i, j])
                        .find(|v| !encoded.contains_key(v))
                    {
                        if cancel.load(Ordering::Relaxed) {
                            return Err(Error::Cancelled);
                        }
                        let (got, blobs) = receive.recv().map_err(|_| {
                            if cancel.load(Ordering::Relaxed) {
                                Error::Cancelled
                            } else {
                                Error::Invalid(format!("pointmap encoder: stopped before view {v}"))
                            }
                        })?;
                        encoded.insert(got, blobs?);
                        runs += 1;
                        progress(runs as f64 / runs_total);
                    }
                    if cancel.load(Ordering::Relaxed) {
                        return Err(Error::Cancelled);
                    }
                    let mut inputs: Vec<(Cow<'static, str>, SessionInputValue<'static>)> =
                        Vec::new();
                    for (f, name) in names.iter().enumerate() {
                        for (k, suffix) in ["1", "2"].into_iter().enumerate() {
                            let parts = chunk
                                .iter()
                                .map(|&(i, j)| {
                                    let v = if k == 0 { i } else { j };
                                    encoded.get(&v).and_then(|e| e.get(f)).ok_or_else(|| {
                                        Error::Invalid(format!(
                                            "pointmap encoder: no `{name}` for view {v}"
                                        ))
                                    })
                                })
                                .collect::<Result<Vec<&Blob>>>()?;
                            inputs.push((
                                format!("{name}{suffix}").into(),
                                Blob::stack(&parts)?.into_input()?,
                            ));
                        }
                    }
                    let predictions = self.run_batch(decoder, inputs, &chunk, (w, h))?;
                    for (&k, prediction) in chunk_indices.iter().zip(predictions) {
                        sink(k, prediction)?;
                    }
                    runs += 1;
                    progress(runs as f64 / runs_total);
                }
                Ok(())
            })();
            // Tells the encoder thread to stop after its current photo when this side ended
            // early; the scope then waits for it.
            stop.store(true, Ordering::Relaxed);
            drop(receive);
            result
        })
    }

    /// Runs one batch of pairs through `session` (the one graph or the decoder) and takes
    /// the four outputs apart per pair.
    fn run_batch(
        &self,
        session: &Mutex<Session>,
        inputs: Vec<(Cow<'static, str>, SessionInputValue<'static>)>,
        chunk: &[(usize, usize)],
        (w, h): (u32, u32),
    ) -> Result<Vec<PairPrediction>> {
        let mut session = session
            .lock()
            .map_err(|_| Error::Invalid("pointmap model: a previous run panicked".into()))?;
        let outputs = session.run(inputs).map_err(|e| {
            Error::format(
                &self.path,
                format!("pointmap model: running pairs {chunk:?}: {e}"),
            )
        })?;
        let take = |name: &str, channels: usize| -> Result<Vec<f32>> {
            let value = outputs.get(name).ok_or_else(|| {
                Error::format(&self.path, format!("pointmap model: no output `{name}`"))
            })?;
            let (shape, data) = value.try_extract_tensor::<f32>().map_err(|e| {
                Error::format(&self.path, format!("pointmap model: output `{name}`: {e}"))
            })?;
            let mut expected = vec![chunk.len() as i64, h as i64, w as i64];
            if channels > 1 {
                expected.push(channels as i64);
            }
            if shape.iter().copied().collect::<Vec<i64>>() != expected {
                return Err(Error::format(
                    &self.path,
                    format!(
                        "pointmap model: output `{name}` has shape {:?}; expected {expected:?}",
                        shape.iter().collect::<Vec<_>>()
                    ),
                ));
            }
            Ok(data.to_vec())
        };
        let (pts1, conf1, pts2, conf2) = (
            take("pts3d1", 3)?,
            take("conf1", 1)?,
            take("pts3d2", 3)?,
            take("conf2", 1)?,
        );
        drop(outputs);
        let n = (w * h) as usize;
        chunk
            .iter()
            .enumerate()
            .map(|(b, &(i, j))| {
                let map = |pts: &[f32], conf: &[f32], which: &str| -> Result<Pointmap> {
                    let points = pts[b * n * 3..(b + 1) * n * 3]
                        .chunks_exact(3)
                        .map(|p| [p[0], p[1], p[2]])
                        .collect();
                    let map = Pointmap::new(w, h, points, conf[b * n..(b + 1) * n].to_vec())?;
                    map.check_finite(&format!(
                        "{}: pointmap model, pair ({i}, {j}), {which}",
                        self.path.display()
                    ))?;
                    Ok(map)
                };
                Ok(PairPrediction {
                    first: i,
                    second: j,
                    points_first: map(&pts1, &conf1, "pts3d1")?,
                    points_second: map(&pts2, &conf2, "pts3d2")?,
                })
            })
            .collect()
    }

    /// Runs the encoder on one photo (batch 1): its outputs in order.
    fn encode_one(
        &self,
        session: &mut Session,
        v: usize,
        image: &NetworkImage,
        shape_type: Option<TensorElementType>,
        names: &[String],
    ) -> Result<Vec<Blob>> {
        let (w, h) = (image.geometry.width, image.geometry.height);
        let mut inputs: Vec<(Cow<'static, str>, SessionInputValue<'static>)> = vec![(
            "img".into(),
            Blob::F32(vec![1, 3, h as i64, w as i64], image.chw.clone()).into_input()?,
        )];
        if let Some(ty) = shape_type {
            inputs.push(("true_shape".into(), true_shape(ty, 1, h, w).into_input()?));
        }
        let outputs = session
            .run(inputs)
            .map_err(|e| Error::format(&self.path, format!("pointmap encoder: view {v}: {e}")))?;
        names
            .iter()
            .map(|name| {
                let value = outputs.get(name.as_str()).ok_or_else(|| {
                    Error::Invalid(format!("pointmap encoder: no output `{name}`"))
                })?;
                let bad = |e: ort::Error| {
                    Error::Invalid(format!("pointmap encoder: output `{name}`: {e}"))
                };
                if let Ok((s, d)) = value.try_extract_tensor::<f32>() {
                    Ok(Blob::F32(s.iter().copied().collect(), d.to_vec()))
                } else if let Ok((s, d)) = value.try_extract_tensor::<i32>() {
                    Ok(Blob::I32(s.iter().copied().collect(), d.to_vec()))
                } else {
                    let (s, d) = value.try_extract_tensor::<i64>().map_err(bad)?;
                    Ok(Blob::I64(s.iter().copied().collect(), d.to_vec()))
                }
            })
            .collect()
    }
}

/// View `v`'s preprocessed photo.
fn image_of(images: &BTreeMap<usize, NetworkImage>, v: usize) -> Result<&NetworkImage> {
    images
        .get(&v)
        .ok_or_else(|| Error::Invalid(format!("pointmap model: view {v} not preprocessed")))
}

impl PointmapNetwork for OnnxPointmapNetwork {
    fn predict(&self, room: &RoomInput, first: usize, second: usize) -> Result<PairPrediction> {
        let mut pairs =
            self.predict_pairs(room, &[(first, second)], &|_| {}, &AtomicBool::new(false))?;
        pairs
            .pop()
            .ok_or_else(|| Error::Invalid("pointmap model: no prediction".into()))
    }

    /// A split model's encoder tokens ([`Self::encode_and_describe`]), its share of the
    /// stage's progress that of the photos' encodings among the at most 2·n·K pairs'
    /// batches that follow; `None` for a one-graph model.
    fn describe_photos(
        &self,
        room: &RoomInput,
        neighbours: usize,
        progress: &(dyn Fn(f64) + Sync),
        cancel: &AtomicBool,
    ) -> Result<Option<Vec<crate::infer::descriptor::PhotoDescriptor>>> {
        let n = room.views.len();
        let batches = (2 * n * neighbours).div_ceil(self.batch_size().max(1));
        let share = n as f64 / (n + batches) as f64;
        let Some((encoded, descriptors)) =
            self.encode_and_describe(room, &|f| progress(share * f), cancel)?
        else {
            return Ok(None);
        };
        *self.kept_encodings.lock().map_err(|_| {
            Error::Invalid("pointmap model: a previous run panicked while keeping encodings".into())
        })? = Some((room.name.clone(), encoded));
        Ok(Some(descriptors))
    }

    /// [`Self::predict_pairs_into`], with the encodings [`Self::describe_photos`] kept for
    /// this room.
    fn predict_into(
        &self,
        room: &RoomInput,
        pairs: &[(usize, usize)],
        progress: &(dyn Fn(f64) + Sync),
        cancel: &AtomicBool,
        sink: &mut crate::infer::PairSink,
    ) -> Result<()> {
        let kept = self
            .kept_encodings
            .lock()
            .map_err(|_| {
                Error::Invalid(
                    "pointmap model: a previous run panicked while keeping encodings".into(),
                )
            })?
            .take();
        let encoded = kept
            .filter(|(name, _)| *name == room.name)
            .map(|(_, encoded)| encoded);
        self.predict_pairs_into(room, pairs, encoded, progress, cancel, sink)
    }
}
