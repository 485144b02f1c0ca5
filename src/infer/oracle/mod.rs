//! The oracle backend: a Structured3D-format room's ground truth turned into what f1 and
//! f2 would output, like the paper's "GT" ablations.
//!
//! Per view, the occlusion-free plane depth is re-rendered at the network resolution
//! (1280×720 → 512×288): every network pixel takes the ground-truth plane label found at
//! its centre in the photo and the exact depth of that plane along its own ray. f1
//! returns one region per labelled plane with at least [`MIN_REGION_PIXELS`] pixels.
//! f2 returns, for the ordered pair `(i, j)`, X^{i,i} and X^{j,i} in camera i's frame,
//! multiplied by a per-pair scale drawn log-uniformly from [0.5, 2] (an arbitrary scale,
//! also at noise 0).
//!
//! ## Errors
//! What the oracle gets wrong is its [`ErrorModel`]: named components (bending, boundary
//! bleeding, per-pair re-prediction of X^{i,i}, implied focal error, per-pair rigid error
//! of X^{j,i}, wild pixels, per-pixel noise; and NonCuboid-like detector errors), from a
//! [`NoiseProfile`] scaled by the noise level, with single components overridden. Every
//! pixel gets a point (pixels without a layout plane take the nearest plane along their
//! ray). The confidence is computed from the perturbed points alone
//! ([`pointmap::raw_confidence`]): the labels are no input to it.
//!
//! Everything random is drawn from generators seeded by `(seed, view)` or
//! `(seed, first, second)`, so results do not depend on call order or threads.

mod detector;
pub mod errors;
pub mod pointmap;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

pub use errors::ErrorModel;

use super::{PlaneDetector, PointmapNetwork};
use crate::geom::{Intrinsics, Pose, plane_depth_at};
use crate::model::{
    NO_PLANE, OracleOptions, PairPrediction, PlaneKind, Pointmap, RoomInput, ViewDetections,
};
use crate::{Error, Result};

/// Regions smaller than this (network pixels) are not reported by the oracle detector,
/// and ground-truth planes smaller than this in every view do not count as visible.
pub const MIN_REGION_PIXELS: usize = 16;

/// One view at the network resolution.
#[derive(Clone, Debug)]
pub struct OracleView {
    /// Network-resolution intrinsics.
    pub intrinsics: Intrinsics,
    /// Ground-truth camera to world.
    pub world_from_cam: Pose,
    /// Plane label per pixel (index into the view's ground-truth planes) or [`NO_PLANE`].
    pub labels: Vec<u16>,
    /// Exact points of every pixel (camera frame, metres): a labelled pixel's is its
    /// plane's occlusion-free point; unlabelled pixels take the nearest labelled pixel's
    /// plane along their ray, as a network answers everywhere.
    pub filled_cam: Vec<DVec3>,
    /// Per pixel, the distance to the nearest label boundary (pixels, capped at 255):
    /// where boundary bleeding mixes depths.
    pub boundary_distance_px: Vec<u8>,
    /// The view's own depth-bending field (factor per pixel), the same in every pair.
    pub bend: Vec<f64>,
    /// The kind of each of the view's ground-truth planes.
    pub kinds: Vec<PlaneKind>,
    /// The room plane id of each of the view's ground-truth planes.
    pub plane_ids: Vec<Option<u32>>,
}

/// The oracle backend for one room (implements both [`PlaneDetector`] and [`PointmapNetwork`]).
#[derive(Clone, Debug)]
pub struct Oracle {
    /// The error model's settings (noise level and profile, overrides, seed).
    pub options: OracleOptions,
    /// The error model the settings give.
    pub errors: ErrorModel,
    /// Per view, the re-rendered ground truth at the network resolution.
    pub views: Vec<OracleView>,
}

fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut x =
        seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    x = (x ^ (x >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^ (x >> 29)
}

fn gaussian(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Oracle {
    /// Re-renders every view of `room`; fails if a view has no ground truth, no intrinsics
    /// or no labelled pixel, or if the options are invalid.
    pub fn new(room: &RoomInput, options: OracleOptions) -> Result<Oracle> {
        Self::new_cancellable(room, options, &std::sync::atomic::AtomicBool::new(false))
    }

    /// [`Oracle::new`], stopping with [`Error::Cancelled`] within a row of rendering once
    /// `cancel` is set.
    pub fn new_cancellable(
        room: &RoomInput,
        options: OracleOptions,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> Result<Oracle> {
        let errors = ErrorModel::for_options(&options)?;
        // The photos' network geometry (their intrinsics are at the photos' size).
        let geometries = room.network_geometries()?;
        let views = room
            .views
            .par_iter()
            .enumerate()
            .map(|(index, view)| {
                let (Some(gt), Some(photo_k)) = (&view.ground_truth, &view.intrinsics) else {
                    return Err(Error::Invalid(format!(
                        "room {} view {}: the oracle backend needs ground truth (a Structured3D-format \
                         room with annotations); photos without them need the ONNX networks \
                         (roomlayout run PHOTOS --backend onnx --pointmap-model FILE.onnx), or open a pairs.npz",
                        room.name, view.name
                    )));
                };
                let geometry = geometries[index];
                let k = geometry.intrinsics(photo_k);
                let (w, h) = (k.width as usize, k.height as usize);
                let mut labels = vec![NO_PLANE; w * h];
                let mut points_cam = vec![DVec3::ZERO; w * h];
                for row in 0..k.height {
                    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                        return Err(Error::Cancelled);
                    }
                    for column in 0..k.width {
                        let (u, v) = geometry.to_photo(column as f64 + 0.5, row as f64 + 0.5);
                        let Some(label) = gt.labels.get(u as u32, v as u32) else {
                            continue;
                        };
                        let plane = &gt.planes[label as usize].plane_cam;
                        let (uc, vc) = (column as f64 + 0.5, row as f64 + 0.5);
                        if let Some(z) = plane_depth_at(&k, plane, uc, vc) {
                            let i = (row * k.width + column) as usize;
                            labels[i] = label;
                            points_cam[i] = k.ray(uc, vc) * z;
                        }
                    }
                }
                let planes: Vec<_> = gt.planes.iter().map(|p| p.plane_cam).collect();
                let filled_cam = pointmap::fill_unlabelled(&k, &labels, &points_cam, &planes)
                    .ok_or_else(|| {
                        Error::Invalid(format!(
                            "room {} view {}: no pixel shows a layout plane; the oracle has nothing to predict",
                            room.name, view.name
                        ))
                    })?;
                drop(points_cam);
                let mut oracle_view = OracleView {
                    intrinsics: k,
                    world_from_cam: gt.world_from_cam,
                    boundary_distance_px: pointmap::boundary_distance(&labels, w, h, u8::MAX),
                    labels,
                    filled_cam,
                    bend: Vec::new(),
                    kinds: gt.planes.iter().map(|p| p.kind).collect(),
                    plane_ids: gt.planes.iter().map(|p| p.id).collect(),
                };
                let mut rng =
                    ChaCha8Rng::seed_from_u64(mix(options.seed, index as u64 + 1, 0xBE4D));
                oracle_view.bend = if errors.bend_frac > 0.0 {
                    pointmap::bend_field(w, h, errors.bend_frac, &mut rng)
                } else {
                    vec![1.0; w * h]
                };
                Ok(oracle_view)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Oracle {
            options,
            errors,
            views,
        })
    }

    fn view(&self, view: usize) -> Result<&OracleView> {
        self.views.get(view).ok_or_else(|| {
            Error::Invalid(format!(
                "oracle: view {view} does not exist (the room has {} views)",
                self.views.len()
            ))
        })
    }

    /// One prediction of `view_index`, moved by `cam_from_view` and scaled by `scale`.
    fn pointmap(
        &self,
        view_index: usize,
        cam_from_view: &Pose,
        scale: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<Pointmap> {
        let view = self.view(view_index)?;
        let (own, confidence) = pointmap::predict_view(view, &self.errors, rng);
        let points = own
            .iter()
            .map(|&p| {
                let q = cam_from_view.transform_point(p) * scale;
                [q.x as f32, q.y as f32, q.z as f32]
            })
            .collect();
        Pointmap::new(
            view.intrinsics.width,
            view.intrinsics.height,
            points,
            confidence,
        )
    }
}

impl PointmapNetwork for Oracle {
    fn predict(&self, _room: &RoomInput, first: usize, second: usize) -> Result<PairPrediction> {
        let (a, b) = (self.view(first)?, self.view(second)?);
        if first == second {
            return Err(Error::Invalid(format!(
                "oracle: pair ({first}, {second}) pairs a view with itself"
            )));
        }
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix(self.options.seed, first as u64 + 1, second as u64 + 1));
        let scale = rng.random_range(0.5f64.ln()..2.0f64.ln()).exp();
        let first_from_second = a.world_from_cam.inverse().compose(&b.world_from_cam);
        // The pair's rigid error of X^{second,first}, about camera `first`.
        let axis = DVec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng))
            .normalize_or(DVec3::Y);
        let angle = (self.errors.pair_rotation_deg * gaussian(&mut rng)).to_radians();
        let mut depths: Vec<f64> = b
            .filled_cam
            .iter()
            .zip(&b.labels)
            .filter(|&(p, &label)| label != NO_PLANE && p.z > 0.0)
            .map(|(p, _)| p.z)
            .collect();
        depths.sort_by(f64::total_cmp);
        let median_depth = depths.get(depths.len() / 2).copied().unwrap_or(1.0);
        let shift = DVec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng))
            * (self.errors.pair_shift_frac * median_depth);
        let perturbation = Pose::new(glam::DMat3::from_axis_angle(axis, angle), shift);
        let points_first = self.pointmap(first, &Pose::IDENTITY, scale, &mut rng)?;
        let points_second = self.pointmap(
            second,
            &perturbation.compose(&first_from_second),
            scale,
            &mut rng,
        )?;
        Ok(PairPrediction {
            first,
            second,
            points_first,
            points_second,
        })
    }
}

impl Oracle {
    /// NonCuboid's output for view `view_index`: boxes with a class and a score, in the
    /// photo's pixels (as the real detector's), under the error model
    /// ([`detector::detect_boxes`]); the pipeline turns them into regions on the view's
    /// pointmap with the real detector's code.
    pub fn detect_boxes(
        &self,
        room: &RoomInput,
        view_index: usize,
    ) -> Result<Vec<crate::model::DetectionBox>> {
        let view = self.view(view_index)?;
        let geometry = room.network_geometry(view_index)?;
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix(self.options.seed, view_index as u64 + 1, 0xB0C5E5));
        Ok(detector::detect_boxes(view, &self.errors, &mut rng)
            .into_iter()
            .map(|(rect, kind, score)| crate::model::DetectionBox {
                rect_px: [
                    (rect[0] + geometry.crop_x) / geometry.scale,
                    (rect[1] + geometry.crop_y) / geometry.scale,
                    (rect[2] + geometry.crop_x) / geometry.scale,
                    (rect[3] + geometry.crop_y) / geometry.scale,
                ],
                score: score as f64,
                kind,
            })
            .collect())
    }
}

impl Oracle {
    /// The regions of view `view_index` made from the ground truth's label masks under
    /// the error model ([`detector::detect`]): the mask oracle (`--detector oracle-masks`).
    pub fn detect_masks(&self, view_index: usize) -> Result<ViewDetections> {
        let view = self.view(view_index)?;
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix(self.options.seed, view_index as u64 + 1, 0xDE7EC7));
        Ok(detector::detect(view, &self.errors, &mut rng))
    }
}

/// The mask oracle as f1 ([`Oracle::detect_masks`]; the pointmap is not needed).
impl PlaneDetector for Oracle {
    fn detect(&self, view: usize, _own_pointmap: &Pointmap) -> Result<ViewDetections> {
        self.detect_masks(view)
    }
}
