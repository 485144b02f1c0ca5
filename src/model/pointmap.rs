use serde::{Deserialize, Serialize};

use super::PlaneKind;
use crate::{Error, Result};

/// A dense map of 3D points with confidences, row-major, `width × height`. Which frame
/// the points are in is said by whoever holds it (`points_cam`, `points_world`, …).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pointmap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// One point per pixel.
    pub points: Vec<[f32; 3]>,
    /// DUSt3R-style confidence per pixel (`1 + exp(raw)`, so ≥ 1; ≤ 3 is "not confident").
    pub confidence: Vec<f32>,
}

/// Confidence at or below which a pointmap pixel is ignored (DUSt3R's fusion threshold).
pub const MIN_CONFIDENCE: f32 = 3.0;

impl Pointmap {
    /// A pointmap from its parts; fails when lengths disagree with the size.
    pub fn new(
        width: u32,
        height: u32,
        points: Vec<[f32; 3]>,
        confidence: Vec<f32>,
    ) -> Result<Self> {
        let n = width as usize * height as usize;
        if points.len() != n || confidence.len() != n {
            return Err(Error::Invalid(format!(
                "pointmap {width}×{height} needs {n} points and confidences, found {} and {}",
                points.len(),
                confidence.len()
            )));
        }
        Ok(Pointmap {
            width,
            height,
            points,
            confidence,
        })
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the map has no pixels.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Whether pixel `i` is usable: finite and confident.
    pub fn is_valid(&self, i: usize) -> bool {
        self.confidence[i] > MIN_CONFIDENCE && self.points[i].iter().all(|v| v.is_finite())
    }

    /// Fails, naming `what`, if any point or confidence is NaN or infinite.
    pub fn check_finite(&self, what: &str) -> Result<()> {
        if let Some(i) = self
            .points
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::Invalid(format!(
                "{what}: point at pixel ({}, {}) is NaN or infinite",
                i % self.width as usize,
                i / self.width as usize
            )));
        }
        if let Some(i) = self.confidence.iter().position(|c| !c.is_finite()) {
            return Err(Error::Invalid(format!(
                "{what}: confidence at pixel ({}, {}) is NaN or infinite",
                i % self.width as usize,
                i / self.width as usize
            )));
        }
        Ok(())
    }
}

/// The pointmap network's output for the ordered pair `(first, second)`: both views'
/// points in the frame of camera `first` (OpenCV axes), in the pair's own scale.
#[derive(Clone, Debug, PartialEq)]
pub struct PairPrediction {
    /// View index of the first image (its camera is the frame).
    pub first: usize,
    /// View index of the second image.
    pub second: usize,
    /// X^{first,first}: the first view's pixels, first camera's frame.
    pub points_first: Pointmap,
    /// X^{second,first}: the second view's pixels, first camera's frame.
    pub points_second: Pointmap,
}

/// One detected plane region in one view, at the network resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneRegion {
    /// Index of the region within its view.
    pub id: usize,
    /// Wall, floor or ceiling.
    pub kind: PlaneKind,
    /// Detection score in `[0, 1]`.
    pub score: f32,
    /// Row-major pixel indices of the mask, sorted.
    pub pixels: Vec<u32>,
}

/// A view's plane regions (f1's output).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewDetections {
    /// Mask width (the network resolution).
    pub width: u32,
    /// Mask height.
    pub height: u32,
    /// The regions.
    pub regions: Vec<PlaneRegion>,
}

/// f2 after alignment: every view's camera and its fused pointmap in one world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct AlignedScene {
    /// Whether world lengths are metres.
    pub scale: super::Scale,
    /// Camera to world, per view.
    pub world_from_cam: Vec<crate::geom::Pose>,
    /// Intrinsics at the pointmap resolution, per view.
    pub intrinsics: Vec<crate::geom::Intrinsics>,
    /// Fused world points per view (pixel grid of that view), with confidences.
    pub points_world: Vec<Pointmap>,
}
