//! Cameras and fused pointmaps from pairwise pointmaps.
//!
//! [`fuse_with_known_poses`] is the "GT pose" path: the cameras are given, and only each
//! pair's unknown scale is solved, as one linear least-squares problem. [`global::align`]
//! finds the cameras too.

pub mod camera;
pub mod global;
mod pose_graph;
mod refine;
pub mod sampled;

use glam::DVec3;
use nalgebra::{DMatrix, DVector};

use crate::geom::{Intrinsics, Pose, Sim3};
use crate::model::{AlignedScene, MIN_CONFIDENCE, PairPrediction, Pointmap, Scale};
use crate::{Error, Result};

/// Pixel stride (in both directions) of the correspondences used to solve pair scales.
const SCALE_SAMPLE_STRIDE: usize = 4;

/// One prediction of a view's pixels: which pair, and which camera's frame it is in.
struct ViewPrediction<'a> {
    pair: usize,
    frame_view: usize,
    points: &'a Pointmap,
}

fn predictions_of(pairs: &[PairPrediction], view: usize) -> Vec<ViewPrediction<'_>> {
    let mut out = Vec::new();
    for (e, pair) in pairs.iter().enumerate() {
        if pair.first == view {
            out.push(ViewPrediction {
                pair: e,
                frame_view: pair.first,
                points: &pair.points_first,
            });
        }
        if pair.second == view {
            out.push(ViewPrediction {
                pair: e,
                frame_view: pair.first,
                points: &pair.points_second,
            });
        }
    }
    out
}

fn to_dvec(p: [f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Checks the pairs against the views: indices in range, shapes equal to each view's
/// intrinsics, finite values, at least one confident pixel, every view in some pair.
pub fn check_pairs(pairs: &[PairPrediction], intrinsics: &[Intrinsics]) -> Result<()> {
    let sizes = check_pair_shapes(pairs, intrinsics.len())?;
    for (view, (size, k)) in sizes.iter().zip(intrinsics).enumerate() {
        if *size != (k.width, k.height) {
            return Err(Error::Invalid(format!(
                "view {view}: its pointmaps are {}×{} but its intrinsics are for {}×{}",
                size.0, size.1, k.width, k.height
            )));
        }
    }
    Ok(())
}

/// Checks the pairs of `view_count` views and returns each view's pointmap size: indices
/// in range, one size per view across all pairs, finite values, at least one confident
/// pixel per pointmap, no view paired with itself, every view in some pair.
pub fn check_pair_shapes(pairs: &[PairPrediction], view_count: usize) -> Result<Vec<(u32, u32)>> {
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "alignment needs at least 2 views, got {view_count}"
        )));
    }
    let mut sizes: Vec<Option<(u32, u32)>> = vec![None; view_count];
    for (e, pair) in pairs.iter().enumerate() {
        check_pair(e, pair, &mut sizes)?;
    }
    sizes
        .into_iter()
        .enumerate()
        .map(|(view, s)| s.ok_or_else(|| Error::Invalid(format!("view {view} is in no pair"))))
        .collect()
}

/// Checks pair `e` against the view sizes seen so far (`sizes`, one slot per view, filled
/// as pairs are checked): views in range and not equal, one size per view, finite
/// values, a confident pixel on each side.
pub fn check_pair(e: usize, pair: &PairPrediction, sizes: &mut [Option<(u32, u32)>]) -> Result<()> {
    if pair.first == pair.second {
        return Err(Error::Invalid(format!(
            "pair {e} pairs view {} with itself",
            pair.first
        )));
    }
    let view_count = sizes.len();
    for (view, points, role) in [
        (pair.first, &pair.points_first, "first"),
        (pair.second, &pair.points_second, "second"),
    ] {
        let size = sizes.get_mut(view).ok_or_else(|| {
            Error::Invalid(format!(
                "pair {e} ({}, {}): view {view} does not exist ({view_count} views)",
                pair.first, pair.second
            ))
        })?;
        let this = (points.width, points.height);
        match size {
            Some(s) if *s != this => {
                return Err(Error::Invalid(format!(
                    "pair {e} ({}, {}): the {role} pointmap is {}×{} but view {view}'s other pointmaps are {}×{}",
                    pair.first, pair.second, this.0, this.1, s.0, s.1
                )));
            }
            _ => *size = Some(this),
        }
        points.check_finite(&format!(
            "pair {e} ({}, {}) {role} pointmap",
            pair.first, pair.second
        ))?;
        if !(0..points.len()).any(|i| points.is_valid(i)) {
            return Err(Error::Invalid(format!(
                "pair {e} ({}, {}): the {role} pointmap has no pixel with confidence above {MIN_CONFIDENCE}",
                pair.first, pair.second
            )));
        }
    }
    Ok(())
}

/// Fuses a view's predictions, each with its similarity to the world, into one world
/// pointmap: per pixel the confidence-weighted mean of the predictions with confidence
/// above [`MIN_CONFIDENCE`], with their mean confidence (1 and the origin where none is).
pub fn fuse_view(width: u32, height: u32, predictions: &[(&Pointmap, Sim3)]) -> Result<Pointmap> {
    let n = width as usize * height as usize;
    let mut points = vec![[0.0f32; 3]; n];
    let mut confidence = vec![1.0f32; n];
    for i in 0..n {
        let (mut sum, mut total, mut count) = (DVec3::ZERO, 0.0, 0usize);
        for (map, world_from_pair) in predictions {
            if !map.is_valid(i) {
                continue;
            }
            let c = map.confidence[i] as f64;
            sum += world_from_pair.transform_point(to_dvec(map.points[i])) * c;
            total += c;
            count += 1;
        }
        if count > 0 {
            let x = sum / total;
            points[i] = [x.x as f32, x.y as f32, x.z as f32];
            confidence[i] = (total / count as f64) as f32;
        }
    }
    Pointmap::new(width, height, points, confidence)
}

/// With known cameras (`world_from_cam`, world in metres): solves every pair's scale so
/// that all predictions of the same pixel agree in the world (weighted by `log(conf)`),
/// then fuses each view's predictions into one world pointmap (confidence-weighted mean
/// of the predictions with confidence above 3; confidence = their mean).
pub fn fuse_with_known_poses(
    pairs: &[PairPrediction],
    world_from_cam: &[Pose],
    intrinsics: &[Intrinsics],
) -> Result<(AlignedScene, Vec<f64>)> {
    if world_from_cam.len() != intrinsics.len() {
        return Err(Error::Invalid(format!(
            "{} poses for {} views",
            world_from_cam.len(),
            intrinsics.len()
        )));
    }
    check_pairs(pairs, intrinsics)?;
    let n_pairs = pairs.len();
    let mut normal = DMatrix::<f64>::zeros(n_pairs, n_pairs);
    let mut rhs = DVector::<f64>::zeros(n_pairs);
    let mut rhs_energy = 0.0;
    for (view, k) in intrinsics.iter().enumerate() {
        let predictions = predictions_of(pairs, view);
        for a in 0..predictions.len() {
            for b in a + 1..predictions.len() {
                let (pa, pb) = (&predictions[a], &predictions[b]);
                let (ra, ta) = (
                    world_from_cam[pa.frame_view].rotation,
                    world_from_cam[pa.frame_view].translation,
                );
                let (rb, tb) = (
                    world_from_cam[pb.frame_view].rotation,
                    world_from_cam[pb.frame_view].translation,
                );
                for row in (0..k.height as usize).step_by(SCALE_SAMPLE_STRIDE) {
                    for column in (0..k.width as usize).step_by(SCALE_SAMPLE_STRIDE) {
                        let i = row * k.width as usize + column;
                        if !(pa.points.is_valid(i) && pb.points.is_valid(i)) {
                            continue;
                        }
                        let w = (pa.points.confidence[i].ln() as f64)
                            .min(pb.points.confidence[i].ln() as f64);
                        let xa = ra * to_dvec(pa.points.points[i]);
                        let xb = rb * to_dvec(pb.points.points[i]);
                        let d = tb - ta;
                        // σ_a xa − σ_b xb = tb − ta, per axis.
                        for axis in 0..3 {
                            let (ca, cb) = (xa[axis], -xb[axis]);
                            normal[(pa.pair, pa.pair)] += w * ca * ca;
                            normal[(pb.pair, pb.pair)] += w * cb * cb;
                            normal[(pa.pair, pb.pair)] += w * ca * cb;
                            normal[(pb.pair, pa.pair)] += w * ca * cb;
                            rhs[pa.pair] += w * ca * d[axis];
                            rhs[pb.pair] += w * cb * d[axis];
                            rhs_energy += w * d[axis] * d[axis];
                        }
                    }
                }
            }
        }
    }
    if rhs_energy <= 1e-12 {
        return Err(Error::Degenerate(
            "pair scales cannot be found from the given poses: the cameras share one centre (no baseline) or no pixel is predicted by two pairs"
                .into(),
        ));
    }
    let scales = normal
        .clone()
        .cholesky()
        .map(|c| c.solve(&rhs))
        .or_else(|| normal.svd(true, true).solve(&rhs, 1e-12).ok())
        .ok_or_else(|| {
            Error::Degenerate("pair scales: the least-squares system is singular".into())
        })?;
    if let Some(e) = (0..n_pairs).find(|&e| !(scales[e].is_finite() && scales[e] > 0.0)) {
        return Err(Error::Degenerate(format!(
            "pair {e} ({}, {}): solved scale {} is not positive; the pair contradicts the given poses",
            pairs[e].first, pairs[e].second, scales[e]
        )));
    }
    let points_world = (0..intrinsics.len())
        .map(|view| {
            let predictions: Vec<(&Pointmap, Sim3)> = predictions_of(pairs, view)
                .into_iter()
                .map(|p| {
                    let pose = world_from_cam[p.frame_view];
                    (
                        p.points,
                        Sim3 {
                            scale: scales[p.pair],
                            rotation: pose.rotation,
                            translation: pose.translation,
                        },
                    )
                })
                .collect();
            fuse_view(
                intrinsics[view].width,
                intrinsics[view].height,
                &predictions,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((
        AlignedScene {
            scale: Scale::Metric,
            world_from_cam: world_from_cam.to_vec(),
            intrinsics: intrinsics.to_vec(),
            focal_sources: vec![crate::model::FocalSource::Given; intrinsics.len()],
            points_world,
        },
        scales.iter().copied().collect(),
    ))
}
