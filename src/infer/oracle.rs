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
//! ## Noise model (`level` L ≥ 0; 0 = exact, 1 = the default)
//! - depth: every point is scaled along its ray by `1 + ε`, ε ~ N(0, (0.01 L)²);
//! - per pair: X^{j,i} is rotated about camera i by an angle ~ N(0, (0.5° L)²) about a
//!   random axis and shifted by N(0, (0.01 L · median depth)²) per axis;
//! - confidence `1 + exp(raw)`: raw = 2.5 inside planes, 0.3 on pixels next to a label
//!   boundary (masked, as DUSt3R is unsure there), minus up to 0.3 L at random; unlabelled
//!   pixels get confidence 1 and point (0, 0, 0);
//! - masks: each boundary pixel takes its neighbour's label with probability
//!   min(0.25 L, 0.9);
//! - missed detections: a region is dropped with probability min(0.04 L, 0.5), or
//!   min(0.16 L, 0.9) when smaller than 300 pixels;
//! - split detections: a wall region is cut at a random column (35–65 % of its width)
//!   into two regions with probability min(0.08 L, 0.5);
//! - scores: 1 − 0.1 L · U(0, 1).
//!
//! Everything random is drawn from generators seeded by `(seed, view)` or
//! `(seed, first, second)`, so results do not depend on call order or threads.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{NetworkGeometry, PlaneDetector, PointmapNetwork};
use crate::geom::{Intrinsics, Pose};
use crate::io::structured3d::plane_depth_at;
use crate::model::{
    NO_PLANE, PairPrediction, PlaneKind, PlaneRegion, Pointmap, RoomInput, ViewDetections,
};
use crate::{Error, Result};

/// Regions smaller than this (network pixels) are not reported by the oracle detector,
/// and ground-truth planes smaller than this in every view do not count as visible.
pub const MIN_REGION_PIXELS: usize = 16;

/// Settings of the oracle.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct OracleOptions {
    /// Noise level (0 = exact; 1 = default; see the module docs).
    pub noise: f64,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for OracleOptions {
    fn default() -> Self {
        OracleOptions {
            noise: 1.0,
            seed: 0,
        }
    }
}

/// One view at the network resolution.
#[derive(Clone, Debug)]
pub struct OracleView {
    /// Network-resolution intrinsics.
    pub intrinsics: Intrinsics,
    /// Ground-truth camera to world.
    pub world_from_cam: Pose,
    /// Plane label per pixel (index into the view's ground-truth planes) or [`NO_PLANE`].
    pub labels: Vec<u16>,
    /// Exact occlusion-free plane points, camera frame (OpenCV, metres); zero where unlabelled.
    pub points_cam: Vec<DVec3>,
    /// The kind of each of the view's ground-truth planes.
    pub kinds: Vec<PlaneKind>,
    /// The room plane id of each of the view's ground-truth planes.
    pub plane_ids: Vec<Option<u32>>,
}

/// The oracle backend for one room (implements both [`PlaneDetector`] and [`PointmapNetwork`]).
#[derive(Clone, Debug)]
pub struct Oracle {
    /// Settings.
    pub options: OracleOptions,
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
    /// Re-renders every view of `room`; fails if a view has no ground truth or intrinsics.
    pub fn new(room: &RoomInput, options: OracleOptions) -> Result<Oracle> {
        if !(options.noise.is_finite() && options.noise >= 0.0) {
            return Err(Error::Invalid(format!(
                "oracle noise level must be a finite number ≥ 0, got {}",
                options.noise
            )));
        }
        let views = room
            .views
            .par_iter()
            .map(|view| {
                let (Some(gt), Some(photo_k)) = (&view.ground_truth, &view.intrinsics) else {
                    return Err(Error::Invalid(format!(
                        "room {} view {}: the oracle backend needs ground truth (a Structured3D-format \
                         room with annotations); photos without them need the ONNX networks \
                         (roomlayout run PHOTOS --backend onnx --pointmap-model FILE.onnx), or open a pairs.npz",
                        room.name, view.name
                    )));
                };
                let geometry = NetworkGeometry::for_image(photo_k.width, photo_k.height)?;
                let k = geometry.intrinsics(photo_k);
                let n = (k.width * k.height) as usize;
                let mut labels = vec![NO_PLANE; n];
                let mut points_cam = vec![DVec3::ZERO; n];
                for row in 0..k.height {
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
                Ok(OracleView {
                    intrinsics: k,
                    world_from_cam: gt.world_from_cam,
                    labels,
                    points_cam,
                    kinds: gt.planes.iter().map(|p| p.kind).collect(),
                    plane_ids: gt.planes.iter().map(|p| p.id).collect(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Oracle { options, views })
    }

    fn view(&self, view: usize) -> Result<&OracleView> {
        self.views.get(view).ok_or_else(|| {
            Error::Invalid(format!(
                "oracle: view {view} does not exist (the room has {} views)",
                self.views.len()
            ))
        })
    }

    /// Whether pixel `i` of `view` touches a pixel of another label (4-neighbourhood).
    fn on_boundary(view: &OracleView, i: usize) -> Option<u16> {
        let (w, h) = (
            view.intrinsics.width as usize,
            view.intrinsics.height as usize,
        );
        let (x, y) = (i % w, i / w);
        let here = view.labels[i];
        let mut neighbours = [None; 4];
        if x > 0 {
            neighbours[0] = Some(i - 1);
        }
        if x + 1 < w {
            neighbours[1] = Some(i + 1);
        }
        if y > 0 {
            neighbours[2] = Some(i - w);
        }
        if y + 1 < h {
            neighbours[3] = Some(i + w);
        }
        neighbours
            .into_iter()
            .flatten()
            .map(|j| view.labels[j])
            .find(|&l| l != here)
    }

    fn pointmap(
        &self,
        view_index: usize,
        cam_from_view: &Pose,
        scale: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<Pointmap> {
        let view = self.view(view_index)?;
        let level = self.options.noise;
        let n = view.labels.len();
        let mut points = Vec::with_capacity(n);
        let mut confidence = Vec::with_capacity(n);
        for i in 0..n {
            if view.labels[i] == NO_PLANE {
                points.push([0.0; 3]);
                confidence.push(1.0);
                continue;
            }
            let depth_factor = 1.0 + 0.01 * level * gaussian(rng);
            let p = cam_from_view.transform_point(view.points_cam[i] * depth_factor) * scale;
            points.push([p.x as f32, p.y as f32, p.z as f32]);
            let mut raw = if Self::on_boundary(view, i).is_some() {
                0.3
            } else {
                2.5
            };
            raw -= 0.3 * level * rng.random::<f64>();
            confidence.push((1.0 + raw.exp()) as f32);
        }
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
        let level = self.options.noise;
        let first_from_second = a.world_from_cam.inverse().compose(&b.world_from_cam);
        // The pair's perturbation of X^{second,first}.
        let axis = DVec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng))
            .normalize_or(DVec3::Y);
        let angle = (0.5 * level * gaussian(&mut rng)).to_radians();
        let mut depths: Vec<f64> = b
            .points_cam
            .iter()
            .filter(|p| p.z > 0.0)
            .map(|p| p.z)
            .collect();
        depths.sort_by(f64::total_cmp);
        let median_depth = depths.get(depths.len() / 2).copied().unwrap_or(1.0);
        let shift = DVec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng))
            * (0.01 * level * median_depth);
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

impl PlaneDetector for Oracle {
    fn detect(&self, _room: &RoomInput, view_index: usize) -> Result<ViewDetections> {
        let view = self.view(view_index)?;
        let level = self.options.noise;
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix(self.options.seed, view_index as u64 + 1, 0xDE7EC7));
        let mut labels = view.labels.clone();
        if level > 0.0 {
            let flip = (0.25 * level).min(0.9);
            for (i, label) in labels.iter_mut().enumerate() {
                if view.labels[i] == NO_PLANE {
                    continue;
                }
                if let Some(other) = Self::on_boundary(view, i)
                    && other != NO_PLANE
                    && rng.random_bool(flip)
                {
                    *label = other;
                }
            }
        }
        let width = view.intrinsics.width;
        let mut by_label: Vec<Vec<u32>> = vec![Vec::new(); view.kinds.len()];
        for (i, &l) in labels.iter().enumerate() {
            if let Some(pixels) = by_label.get_mut(l as usize) {
                pixels.push(i as u32);
            }
        }
        let mut regions = Vec::new();
        for (label, pixels) in by_label.into_iter().enumerate() {
            if pixels.len() < MIN_REGION_PIXELS {
                continue;
            }
            let kind = view.kinds[label];
            let miss = if pixels.len() < 300 { 0.16 } else { 0.04 };
            if level > 0.0
                && rng.random_bool((miss * level).min(if pixels.len() < 300 { 0.9 } else { 0.5 }))
            {
                continue;
            }
            let score = (1.0 - 0.1 * level * rng.random::<f64>()) as f32;
            let split =
                kind == PlaneKind::Wall && level > 0.0 && rng.random_bool((0.08 * level).min(0.5));
            if split {
                let (lo, hi) = pixels.iter().fold((u32::MAX, 0), |(lo, hi), &p| {
                    let x = p % width;
                    (lo.min(x), hi.max(x))
                });
                let cut = lo + ((hi - lo) as f64 * rng.random_range(0.35..0.65)) as u32;
                let (left, right): (Vec<u32>, Vec<u32>) =
                    pixels.iter().partition(|&&p| p % width < cut);
                for part in [left, right] {
                    if part.len() >= MIN_REGION_PIXELS {
                        regions.push(PlaneRegion {
                            id: regions.len(),
                            kind,
                            score,
                            pixels: part,
                        });
                    }
                }
            } else {
                regions.push(PlaneRegion {
                    id: regions.len(),
                    kind,
                    score,
                    pixels,
                });
            }
        }
        Ok(ViewDetections {
            width,
            height: view.intrinsics.height,
            regions,
        })
    }
}
