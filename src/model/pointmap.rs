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
    /// Found in the pointmap where the detector gave no box
    /// ([`regions_from_boxes`](crate::infer::reference)); such a region weighs
    /// [`OUTSIDE_BOXES_WEIGHT`](crate::layout::single_view::OUTSIDE_BOXES_WEIGHT) of its
    /// inliers in the merge.
    #[serde(default)]
    pub outside_boxes: bool,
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
    /// Where each view's focal length came from.
    pub focal_sources: Vec<FocalSource>,
}

/// Where a camera's focal length came from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FocalSource {
    /// Estimated from the pointmaps by the alignment; the photo had no prior.
    Estimated,
    /// The photo's prior: given by the user, or from its EXIF and agreed with by the
    /// pointmaps' estimate (their ratio `estimate_over_prior` within
    /// [`FOCAL_PRIOR_TOLERANCE`]).
    Prior {
        /// Where the prior came from.
        kind: super::FocalPriorKind,
        /// The estimate divided by the prior.
        estimate_over_prior: f64,
    },
    /// Estimated from the pointmaps: the photo's prior disagreed by more than
    /// [`FOCAL_PRIOR_TOLERANCE`] (a cropped photo, a digital zoom, a wrong `--focal`).
    EstimatedAgainstPrior {
        /// Where the prior came from.
        kind: super::FocalPriorKind,
        /// The estimate divided by the prior.
        estimate_over_prior: f64,
    },
    /// Given with the cameras (ground truth, a COLMAP model, a pairs file's focal_px).
    Given,
}

/// The most a focal prior and the pointmaps' estimate may differ by, as a factor, for the
/// prior to be taken: 1.25 (a quarter either way; the realistic oracle's estimates err by
/// a few per cent, a photo cropped to half its width by 2×).
pub const FOCAL_PRIOR_TOLERANCE: f64 = 1.25;

impl FocalSource {
    /// The focal length a view takes, and where from: `prior` (pixels of the pointmap)
    /// where it agrees with `estimated` within [`FOCAL_PRIOR_TOLERANCE`] or the user gave
    /// it (`--focal`, always taken), else `estimated`.
    pub fn choose(
        estimated: f64,
        prior: Option<(f64, super::FocalPriorKind)>,
    ) -> (f64, FocalSource) {
        let Some((prior_px, kind)) = prior else {
            return (estimated, FocalSource::Estimated);
        };
        let estimate_over_prior = estimated / prior_px;
        let agrees =
            (1.0 / FOCAL_PRIOR_TOLERANCE..=FOCAL_PRIOR_TOLERANCE).contains(&estimate_over_prior);
        if agrees || kind == super::FocalPriorKind::Given {
            (
                prior_px,
                FocalSource::Prior {
                    kind,
                    estimate_over_prior,
                },
            )
        } else {
            (
                estimated,
                FocalSource::EstimatedAgainstPrior {
                    kind,
                    estimate_over_prior,
                },
            )
        }
    }

    /// How the run's output says it.
    pub fn describe(&self) -> String {
        match self {
            FocalSource::Estimated => "estimated from the pointmaps".into(),
            FocalSource::Prior {
                kind,
                estimate_over_prior,
            } => format!(
                "{} (the pointmaps' estimate is {:.2}× it)",
                kind.describe(),
                estimate_over_prior
            ),
            FocalSource::EstimatedAgainstPrior {
                kind,
                estimate_over_prior,
            } => format!(
                "estimated from the pointmaps: the {} is {:.2}× it, beyond the {:.0} % tolerance",
                kind.describe(),
                1.0 / estimate_over_prior,
                100.0 * (FOCAL_PRIOR_TOLERANCE - 1.0)
            ),
            FocalSource::Given => "given with the cameras".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::FocalPriorKind;

    #[test]
    fn a_focal_prior_is_taken_where_the_estimate_agrees_or_the_user_gave_it() {
        let exif = Some((500.0, FocalPriorKind::Exif35mm));
        // Within 1.25× either way: the prior.
        let (f, source) = FocalSource::choose(560.0, exif);
        assert_eq!(f, 500.0);
        assert!(
            matches!(source, FocalSource::Prior { estimate_over_prior, .. } if (estimate_over_prior - 1.12).abs() < 1e-12)
        );
        assert_eq!(FocalSource::choose(401.0, exif).0, 500.0);
        // Beyond: the estimate, and the prior's ratio recorded.
        let (f, source) = FocalSource::choose(1000.0, exif);
        assert_eq!(f, 1000.0);
        assert!(
            matches!(source, FocalSource::EstimatedAgainstPrior { estimate_over_prior, .. } if estimate_over_prior == 2.0)
        );
        assert!(source.describe().contains("0.50×"), "{}", source.describe());
        // --focal is taken whatever the estimate says; no prior, the estimate.
        assert_eq!(
            FocalSource::choose(1000.0, Some((500.0, FocalPriorKind::Given))).0,
            500.0
        );
        assert_eq!(
            FocalSource::choose(1000.0, None),
            (1000.0, FocalSource::Estimated)
        );
    }
}
