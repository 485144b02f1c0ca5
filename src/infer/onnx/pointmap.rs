//! (onnx) The pointmap network (DUSt3R / Plane-DUSt3R) as an ONNX model, in either of the
//! two forms public exporters write:
//!
//! - one graph: inputs `img1`, `img2` float32 (B, 3, H, W) and optionally `true_shape1`,
//!   `true_shape2` int32/int64 (B, 2) = (H, W); outputs `pts3d1`, `pts3d2` float32
//!   (B, H, W, 3), both in the first camera's frame, and `conf1`, `conf2` float32 (B, H, W),
//!   DUSt3R's confidence 1 + exp(raw);
//! - split: an encoder (input `img`, optionally `true_shape`; any outputs, say `feat` and
//!   `pos`) run once per photo, and a decoder-and-heads graph whose inputs are the
//!   encoder's outputs with `1` and `2` appended (`feat1`, `feat2`, `pos1`, `pos2`) and whose
//!   outputs are the four above. Encoding each photo once and reusing it across its pairs
//!   more than halves a room's time (REFERENCE.md).
//!
//! Preprocessing is DUSt3R's: the long edge resized to 512 (Lanczos), a centre crop to
//! multiples of 16 ([`NetworkGeometry`]), values (x/255 − 0.5)/0.5, channels first. Pairs
//! run in batches of the model's fixed batch size, or of `batch` when it is dynamic.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use ort::session::{Session, SessionInputValue};
use ort::value::{Tensor, TensorElementType};

use super::{Found, OnnxOptions, PointmapModelFiles, Port, Runtime, check_ports, runtime};
use crate::infer::PointmapNetwork;
use crate::model::NetworkGeometry;
use crate::model::{PairPrediction, Pointmap, RoomInput};
use crate::{Error, Result};

const HINT: &str =
    "Export DUSt3R or Plane-DUSt3R with tools/export_pointmap_onnx.py (see docs/onnx.md)";

/// One photo as the network sees it.
#[derive(Clone, Debug)]
pub struct NetworkImage {
    /// Its geometry (size, crop).
    pub geometry: NetworkGeometry,
    /// (3, H, W) values (x/255 − 0.5)/0.5.
    pub chw: Vec<f32>,
}

/// DUSt3R's preprocessing of one photo: resized and cropped by `geometry` (its room's,
/// [`RoomInput::network_geometries`]), values as the network was trained on.
pub fn preprocess(photo: &image::RgbImage, geometry: NetworkGeometry) -> Result<NetworkImage> {
    if photo.width() == 0 || photo.height() == 0 {
        return Err(Error::Invalid("an empty photo".into()));
    }
    let resized_w = (photo.width() as f64 * geometry.scale).round() as u32;
    let resized_h = (photo.height() as f64 * geometry.scale).round() as u32;
    let resized = image::imageops::resize(
        photo,
        resized_w,
        resized_h,
        image::imageops::FilterType::Lanczos3,
    );
    let (w, h) = (geometry.width as usize, geometry.height as usize);
    let (x0, y0) = (geometry.crop_x as u32, geometry.crop_y as u32);
    let mut chw = vec![0f32; 3 * w * h];
    for y in 0..h {
        for x in 0..w {
            let p = resized.get_pixel(x0 + x as u32, y0 + y as u32).0;
            for c in 0..3 {
                chw[c * w * h + y * w + x] = (p[c] as f32 / 255.0 - 0.5) / 0.5;
            }
        }
    }
    Ok(NetworkImage { geometry, chw })
}

/// A split graph's encoder outputs of some photos, by view
/// ([`OnnxPointmapNetwork::encode_and_describe`]).
pub struct EncodedViews(BTreeMap<usize, Vec<Blob>>);

/// A photo's descriptor from its encoder outputs: the first floating-point one, either
/// tokens `[1, N, C]` (DUSt3R's `feat`) averaged over its N tokens, or a feature map
/// `[1, C, H, W]` averaged over its H × W positions, as a unit vector.
fn token_descriptor(blobs: &[Blob]) -> Option<crate::infer::descriptor::PhotoDescriptor> {
    blobs.iter().find_map(|blob| {
        let Blob::F32(shape, data) = blob else {
            return None;
        };
        let size = |d: i64| usize::try_from(d).ok().filter(|&d| d > 0);
        // (positions, channels, whether channels come last).
        let (positions, channels, channels_last) = match shape.as_slice() {
            [1, n, c] | [n, c] => (size(*n)?, size(*c)?, true),
            [1, c, h, w] => (size(*h)? * size(*w)?, size(*c)?, false),
            _ => return None,
        };
        if data.len() != positions * channels {
            return None;
        }
        let mut mean = vec![0f32; channels];
        if channels_last {
            for token in data.chunks_exact(channels) {
                for (m, x) in mean.iter_mut().zip(token) {
                    *m += x / positions as f32;
                }
            }
        } else {
            for (m, plane) in mean.iter_mut().zip(data.chunks_exact(positions)) {
                *m = plane.iter().sum::<f32>() / positions as f32;
            }
        }
        let norm = mean.iter().map(|x| x * x).sum::<f32>().sqrt();
        if !norm.is_finite() {
            return None;
        }
        if norm > 0.0 {
            for x in &mut mean {
                *x /= norm;
            }
        }
        Some(crate::infer::descriptor::PhotoDescriptor(mean))
    })
}

/// A tensor taken out of a run, kept to feed another model.
#[derive(Clone, Debug)]
enum Blob {
    F32(Vec<i64>, Vec<f32>),
    I32(Vec<i64>, Vec<i32>),
    I64(Vec<i64>, Vec<i64>),
}

impl Blob {
    /// Concatenates batch-1 blobs (one per photo) along the batch axis; they must agree in
    /// type and in every other dimension.
    fn stack(parts: &[&Blob]) -> Result<Blob> {
        fn join<T: Clone>(parts: Vec<(&Vec<i64>, &Vec<T>)>) -> Result<(Vec<i64>, Vec<T>)> {
            let (first, _) = parts
                .first()
                .ok_or_else(|| Error::Invalid("pointmap encoder: nothing to stack".into()))?;
            if parts
                .iter()
                .any(|(s, _)| s.len() != first.len() || s[1..] != first[1..])
            {
                return Err(Error::Invalid(
                    "pointmap encoder: outputs of different sizes per photo".into(),
                ));
            }
            let mut shape = (*first).clone();
            shape[0] = parts.len() as i64;
            Ok((
                shape,
                parts
                    .into_iter()
                    .flat_map(|(_, d)| d.iter().cloned())
                    .collect(),
            ))
        }
        let mismatch =
            || Error::Invalid("pointmap encoder: outputs of different types per photo".into());
        // Each arm collects the parts of the first part's type.
        macro_rules! stack_as {
            ($variant:ident) => {{
                let typed = parts
                    .iter()
                    .map(|p| match p {
                        Blob::$variant(s, d) => Ok((s, d)),
                        _ => Err(mismatch()),
                    })
                    .collect::<Result<Vec<_>>>()?;
                let (s, d) = join(typed)?;
                Ok(Blob::$variant(s, d))
            }};
        }
        match parts.first() {
            Some(Blob::F32(..)) => stack_as!(F32),
            Some(Blob::I32(..)) => stack_as!(I32),
            Some(Blob::I64(..)) => stack_as!(I64),
            None => Err(Error::Invalid("pointmap encoder: nothing to stack".into())),
        }
    }

    fn into_input(self) -> Result<SessionInputValue<'static>> {
        let bad = |e: ort::Error| Error::Invalid(format!("building a model input: {e}"));
        Ok(match self {
            Blob::F32(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
            Blob::I32(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
            Blob::I64(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
        })
    }
}

/// `true_shape` of `count` images of `h × w`, in the model's integer type.
fn true_shape(ty: TensorElementType, count: usize, h: u32, w: u32) -> Blob {
    let shape = vec![count as i64, 2];
    match ty {
        TensorElementType::Int32 => Blob::I32(shape, [h as i32, w as i32].repeat(count)),
        _ => Blob::I64(shape, [h as i64, w as i64].repeat(count)),
    }
}

enum Form {
    Pair {
        session: Mutex<Session>,
        /// The types of `true_shape1` and `true_shape2`, where the model takes them
        /// (exporters drop unused inputs, so either may be missing).
        shape_types: [Option<TensorElementType>; 2],
    },
    Split {
        encoder: Mutex<Session>,
        decoder: Mutex<Session>,
        shape_type: Option<TensorElementType>,
        /// The encoder's output names (the decoder takes NAME1 and NAME2).
        features: Vec<String>,
    },
}

/// The pointmap network, loaded.
pub struct OnnxPointmapNetwork {
    form: Form,
    /// Fixed batch size of the model, if any.
    fixed_batch: Option<usize>,
    /// Fixed (H, W) of the model, if any.
    fixed_size: Option<(u32, u32)>,
    batch: usize,
    /// Split form: the encoder runs on a thread of its own, beside the decoder.
    overlap_encoder: bool,
    /// The runtime the models run on.
    pub runtime: &'static Runtime,
    path: PathBuf,
}

fn image_ports(first: &str, second: Option<&str>) -> Vec<Port> {
    let mut ports = vec![Port::float(first, 4)];
    if let Some(s) = second {
        ports.push(Port::float(s, 4));
    }
    ports
}

fn output_ports() -> Vec<Port> {
    vec![
        Port::float("pts3d1", 4),
        Port::float("conf1", 3),
        Port::float("pts3d2", 4),
        Port::float("conf2", 3),
    ]
}

/// A model's fixed batch size and fixed (H, W), where it has them.
type FixedDims = (Option<usize>, Option<(u32, u32)>);

/// The fixed dims of an image input, checking its channel count.
fn fixed_dims(path: &Path, name: &str, found: &Found) -> Result<FixedDims> {
    let dims = &found.1;
    if dims[1] != -1 && dims[1] != 3 {
        return Err(Error::format(
            path,
            format!(
                "pointmap model: input `{name}` has {} channels; expected 3 (RGB), shape (B, 3, H, W)",
                dims[1]
            ),
        ));
    }
    let batch = (dims[0] > 0).then_some(dims[0] as usize);
    let size = (dims[2] > 0 && dims[3] > 0).then_some((dims[2] as u32, dims[3] as u32));
    Ok((batch, size))
}

impl OnnxPointmapNetwork {
    /// Loads and checks the model(s).
    pub fn load(files: &PointmapModelFiles, options: &OnnxOptions) -> Result<Self> {
        let runtime = runtime(options.runtime)?;
        let batch = options.batch.max(1);
        match files {
            PointmapModelFiles::Pair { model } => {
                let session = runtime.load(model, "pointmap model", options.provider, None)?;
                let mut inputs = image_ports("img1", Some("img2"));
                inputs.push(Port::shape("true_shape1"));
                inputs.push(Port::shape("true_shape2"));
                let found = check_ports(
                    model,
                    "pointmap model",
                    "input",
                    session.inputs(),
                    &inputs,
                    HINT,
                )?;
                check_ports(
                    model,
                    "pointmap model",
                    "output",
                    session.outputs(),
                    &output_ports(),
                    HINT,
                )?;
                let (fixed_batch, fixed_size) = fixed_dims(model, "img1", &found["img1"])?;
                Ok(OnnxPointmapNetwork {
                    form: Form::Pair {
                        session: Mutex::new(session),
                        shape_types: [
                            found.get("true_shape1").map(|f| f.0),
                            found.get("true_shape2").map(|f| f.0),
                        ],
                    },
                    fixed_batch,
                    fixed_size,
                    batch,
                    overlap_encoder: false,
                    runtime,
                    path: model.clone(),
                })
            }
            PointmapModelFiles::Split { encoder, decoder } => {
                // Overlapped, the encoder and the decoder each get half the cores.
                let threads = options.overlap_encoder.then(|| {
                    std::thread::available_parallelism().map_or(1, |n| (n.get() / 2).max(1))
                });
                let enc = runtime.load(encoder, "pointmap encoder", options.provider, threads)?;
                let mut inputs = image_ports("img", None);
                inputs.push(Port::shape("true_shape"));
                let found = check_ports(
                    encoder,
                    "pointmap encoder",
                    "input",
                    enc.inputs(),
                    &inputs,
                    HINT,
                )?;
                let (encoder_batch, fixed_size) = fixed_dims(encoder, "img", &found["img"])?;
                if let Some(b) = encoder_batch.filter(|&b| b != 1) {
                    return Err(Error::format(
                        encoder,
                        format!(
                            "pointmap encoder: fixed batch size {b}; photos are encoded one at a time, so export it with batch 1 or a dynamic batch. {HINT}"
                        ),
                    ));
                }
                let features: Vec<String> =
                    enc.outputs().iter().map(|o| o.name().to_string()).collect();
                let dec = runtime.load(decoder, "pointmap decoder", options.provider, threads)?;
                let expected: Vec<String> = features
                    .iter()
                    .flat_map(|f| [format!("{f}1"), format!("{f}2")])
                    .collect();
                let names: Vec<&str> = dec.inputs().iter().map(|i| i.name()).collect();
                if names.len() != expected.len()
                    || expected.iter().any(|e| !names.contains(&e.as_str()))
                {
                    return Err(Error::format(
                        decoder,
                        format!(
                            "pointmap decoder: inputs {names:?}; expected the encoder's outputs with 1 and 2 appended: {expected:?}. {HINT}"
                        ),
                    ));
                }
                check_ports(
                    decoder,
                    "pointmap decoder",
                    "output",
                    dec.outputs(),
                    &output_ports(),
                    HINT,
                )?;
                // Photos are encoded one at a time; pairs run through the decoder in
                // batches of its fixed batch size, if it has one.
                let decoder_batch = dec
                    .inputs()
                    .first()
                    .and_then(|i| i.dtype().tensor_shape())
                    .and_then(|s| s.first().copied())
                    .filter(|&b| b > 0)
                    .map(|b| b as usize);
                Ok(OnnxPointmapNetwork {
                    form: Form::Split {
                        encoder: Mutex::new(enc),
                        decoder: Mutex::new(dec),
                        shape_type: found.get("true_shape").map(|f| f.0),
                        features,
                    },
                    fixed_batch: decoder_batch,
                    fixed_size,
                    batch,
                    overlap_encoder: options.overlap_encoder,
                    runtime,
                    path: decoder.clone(),
                })
            }
        }
    }

    /// One line for reports: form, batch and size.
    pub fn describe(&self) -> String {
        let form = match &self.form {
            Form::Pair { shape_types, .. } => format!(
                "one graph{}",
                match shape_types {
                    [Some(_), Some(_)] => " with true_shape",
                    [None, None] => "",
                    _ => " with one true_shape",
                }
            ),
            Form::Split { features, .. } => {
                format!("encoder + decoder (features {})", features.join(", "))
            }
        };
        let batch = match self.fixed_batch {
            Some(b) => format!("batch {b}"),
            None => format!("dynamic batch (runs {} pairs at a time)", self.batch),
        };
        let size = match self.fixed_size {
            Some((h, w)) => format!("fixed {w}×{h}"),
            None => "dynamic size".into(),
        };
        format!(
            "{form}, {batch}, {size}, on {}",
            self.runtime.active.describe()
        )
    }

    /// Pairs per run of the model (its fixed batch, else the chosen one).
    pub(crate) fn batch_size(&self) -> usize {
        self.fixed_batch.unwrap_or(self.batch)
    }

    fn check_size(&self, view: usize, image: &NetworkImage) -> Result<()> {
        if let Some((h, w)) = self.fixed_size
            && (h, w) != (image.geometry.height, image.geometry.width)
        {
            return Err(Error::format(
                &self.path,
                format!(
                    "pointmap model: fixed input size {w}×{h}, but view {view} becomes {}×{} (long edge 512, cropped to multiples of 16); export the model with dynamic H and W or use photos of that aspect",
                    image.geometry.width, image.geometry.height
                ),
            ));
        }
        Ok(())
    }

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
}
