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

mod load;
mod preprocess;
mod schedule;
mod tensors;

use load::Form;
pub use preprocess::{NetworkImage, preprocess};
pub use tensors::EncodedViews;
use tensors::{Blob, token_descriptor, true_shape};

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
    /// The encodings [`PointmapNetwork::describe_photos`] made, with the room's name, for
    /// the next [`PointmapNetwork::predict_into`] on that room.
    kept_encodings: Mutex<Option<(String, EncodedViews)>>,
}
