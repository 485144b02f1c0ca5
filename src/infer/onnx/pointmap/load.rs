//! Loading the pointmap network: its form (one graph or encoder + decoder), ports and
//! fixed dimensions checked.

use super::*;

pub(super) enum Form {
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
                    kept_encodings: Mutex::new(None),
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
                    kept_encodings: Mutex::new(None),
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

    pub(super) fn check_size(&self, view: usize, image: &NetworkImage) -> Result<()> {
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
}
