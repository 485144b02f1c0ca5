//! f1 (plane regions per view) and f2 (pair pointmaps) behind two traits, so a run can
//! mix backends. Backends: [`oracle`] (ground truth turned into network-like outputs);
//! [`planes_from_pointmap`] (f1 from a pointmap alone); [`reference`] (the authors' cached
//! f1/f2 outputs).

pub mod descriptor;
#[cfg(feature = "onnx")]
pub mod onnx;
pub mod oracle;
pub mod planes_from_pointmap;
pub mod reference;

use crate::Result;
use crate::model::{PairPrediction, RoomInput, ViewDetections};

/// f1: plane regions of every view, at the network resolution.
pub trait PlaneDetector {
    /// Detects the plane regions of view `view` of `room`.
    fn detect(&self, room: &RoomInput, view: usize) -> Result<ViewDetections>;
}

/// f2: pointmaps of ordered view pairs, each pair in its own frame and scale.
pub trait PointmapNetwork {
    /// Predicts the pair `(first, second)`.
    fn predict(&self, room: &RoomInput, first: usize, second: usize) -> Result<PairPrediction>;
}
