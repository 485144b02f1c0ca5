//! f1 (plane regions per view) and f2 (pair pointmaps) behind two traits that drive a run,
//! so a run can mix backends ([`crate::pipeline::run_with`]). Backends: [`oracle`] (ground
//! truth turned into network-like outputs: masks or NonCuboid-like boxes, and pairs);
//! [`onnx`] (the real networks); [`planes_from_pointmap`] (f1 from a pointmap alone);
//! [`reference`] (the authors' cached f1/f2 outputs).

pub mod descriptor;
#[cfg(feature = "onnx")]
pub mod onnx;
pub mod oracle;
pub mod planes_from_pointmap;
pub mod reference;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::model::{PairPrediction, Pointmap, RoomInput, ViewDetections};
use crate::{Error, Result};

/// f1 as a run drives it: the plane regions of one view at a time, at the network
/// resolution.
pub trait PlaneDetector: Sync {
    /// The plane regions of view `view`. `own_pointmap` is the view's pointmap in its own
    /// camera frame (the first pair it leads, or a cache's map moved into its camera), on
    /// which a detector that gives boxes makes its regions; a detector of masks ignores it.
    fn detect(&self, view: usize, own_pointmap: &Pointmap) -> Result<ViewDetections>;
}

/// Where f2 hands each pair as it is predicted: its index in the pair list, and the pair.
pub type PairSink<'a> = dyn FnMut(usize, PairPrediction) -> Result<()> + Send + 'a;

/// f2 as a run drives it: pointmaps of ordered view pairs, each pair in its own frame and
/// scale.
pub trait PointmapNetwork: Sync {
    /// Predicts the pair `(first, second)` of `room`.
    fn predict(&self, room: &RoomInput, first: usize, second: usize) -> Result<PairPrediction>;

    /// The photos' descriptors for the `similar-K` pair graph (`neighbours` = K) where the
    /// network has its own (a split model's encoder tokens; the encodings are then kept
    /// for the next [`Self::predict_into`] on the same room, so no photo is encoded
    /// twice); `None` (the default) lets the photos' pixels describe them.
    /// `progress(fraction of the pointmap stage)`.
    fn describe_photos(
        &self,
        _room: &RoomInput,
        _neighbours: usize,
        _progress: &(dyn Fn(f64) + Sync),
        _cancel: &AtomicBool,
    ) -> Result<Option<Vec<descriptor::PhotoDescriptor>>> {
        Ok(None)
    }

    /// Predicts every pair of `pairs` of `room`, handing each to `sink` with its index as
    /// it comes; `progress(fraction of the pointmap stage)` as pairs finish; checks
    /// `cancel` ([`Error::Cancelled`]). The default predicts them in parallel, pair by
    /// pair, with [`Self::predict`].
    fn predict_into(
        &self,
        room: &RoomInput,
        pairs: &[(usize, usize)],
        progress: &(dyn Fn(f64) + Sync),
        cancel: &AtomicBool,
        sink: &mut PairSink,
    ) -> Result<()> {
        let sink = std::sync::Mutex::new(sink);
        let done = AtomicUsize::new(0);
        pairs.par_iter().enumerate().try_for_each(|(e, &(i, j))| {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let pair = self.predict(room, i, j)?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n as f64 / pairs.len() as f64);
            let mut sink = sink
                .lock()
                .map_err(|_| Error::Invalid("the pair sink's lock was poisoned".into()))?;
            (*sink)(e, pair)
        })
    }
}

/// f1 from each view's pointmap alone ([`planes_from_pointmap::planes_from_pointmap`]):
/// the detector of a run without a detector model.
#[derive(Clone, Copy, Debug, Default)]
pub struct PointmapPlanes;

impl PlaneDetector for PointmapPlanes {
    fn detect(&self, view: usize, own_pointmap: &Pointmap) -> Result<ViewDetections> {
        planes_from_pointmap::planes_from_pointmap(own_pointmap)
            .map_err(|e| Error::Invalid(format!("view {view}: {e}")))
    }
}
