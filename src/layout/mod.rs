//! f3: per-view planes (g1, [`single_view`]), the multi-view wall merge (g2, [`merge`]) and
//! the final layout ([`assemble`]); [`ray_cast`] casts a layout into a camera (for the metrics).

pub mod assemble;
pub mod gaps;
pub mod merge;
mod min_cut;
pub mod ray_cast;
pub mod rooms;
pub mod single_view;

use crate::model::Scale;

/// Distance thresholds of f3, in the run's length unit.
///
/// Metric runs use the reference implementation's metric values. Arbitrary-scale runs
/// scale those by `median depth / 2.5 m` (the median camera-to-point distance of the
/// scene over that of a typical room photo), so they mean the same physical tolerance
/// whatever the scale is; the reference instead hard-codes values for DUSt3R's own
/// normalisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Robust plane fit: inlier distance (metric 0.1 m; the IRLS cut-off is twice this).
    pub plane_inlier: f64,
    /// Two walls of a view meet when their shared boundary lies within this of their
    /// intersection line (metric 0.1 m).
    pub adjacency: f64,
    /// Two segments can be one wall when their lines are closer than this (metric 0.2 m).
    pub merge_proximity: f64,
    /// Slack of the crossing test between two segments (metric 0.1 m).
    pub intersection_margin: f64,
    /// A segment within this angle of a layout axis is a Manhattan wall (degrees).
    pub manhattan_tolerance_deg: f64,
    /// A floor/ceiling normal within this angle of gravity is accepted (degrees).
    pub gravity_tolerance_deg: f64,
}

/// Median camera-to-point distance of a typical room photo, metres.
pub const TYPICAL_DEPTH_M: f64 = 2.5;

impl Thresholds {
    /// The thresholds for metric runs.
    pub fn metric() -> Self {
        Thresholds {
            plane_inlier: 0.1,
            adjacency: 0.1,
            merge_proximity: 0.2,
            intersection_margin: 0.1,
            manhattan_tolerance_deg: 10.0,
            gravity_tolerance_deg: 18.2,
        }
    }

    /// The thresholds for a run of the given scale whose median camera-to-point distance
    /// is `median_depth` (in the run's unit; ignored for metric runs).
    pub fn for_scene(scale: Scale, median_depth: f64) -> Self {
        let metric = Self::metric();
        match scale {
            Scale::Metric => metric,
            Scale::Arbitrary => {
                let f = if median_depth.is_finite() && median_depth > 0.0 {
                    median_depth / TYPICAL_DEPTH_M
                } else {
                    1.0
                };
                Thresholds {
                    plane_inlier: metric.plane_inlier * f,
                    adjacency: metric.adjacency * f,
                    merge_proximity: metric.merge_proximity * f,
                    intersection_margin: metric.intersection_margin * f,
                    ..metric
                }
            }
        }
    }
}
