//! From the alternation's end to the alignment: the cameras read off each view's led
//! pairs, the focal lengths, the optional refinement in DUSt3R's parametrisation, the
//! gauge (the root camera as the world frame) and the full-resolution world pointmaps.

use glam::DVec3;
use rayon::prelude::*;

use super::super::camera::{mean_rotation, pinhole_pointmap};
use super::super::{fuse_view, refine};
use super::alternation::{Alternated, Problem};
use super::{AlignOptions, FocalStart, own_full};
use crate::geom::{Pose, Sim3, weighted_procrustes};
use crate::model::{FocalSource, PairPrediction, Pointmap};
use crate::{Error, Result};

/// Each view's camera (camera → world): the pinhole step's, else fitted from the view's
/// own-frame predictions (X^{v,v} of the pairs it leads, which are in camera v's frame by
/// construction) to its consensus world points, rotations by the chordal mean and centres
/// by the mean, weighted by each pair's mean confidence. A pair's rigid error of X^{j,v}
/// then biases neither camera, whereas the pair's similarity is a compromise between both
/// of its views.
pub(super) fn cameras_from_led_pairs(problem: &Problem, alternated: &Alternated) -> Vec<Pose> {
    let view_count = problem.sizes.len();
    let mut world_from_cam = Vec::with_capacity(view_count);
    for v in 0..view_count {
        if let Some(pose) = alternated.cameras[v] {
            world_from_cam.push(pose);
            continue;
        }
        let led: Vec<(usize, f64)> = problem
            .pairs
            .iter()
            .enumerate()
            .filter(|(_, p)| p.first == v)
            .map(|(e, p)| (e, p.mean_confidence[0]))
            .collect();
        let fits: Vec<(Sim3, f64)> = led
            .iter()
            .map(|&(e, w)| {
                let (points, base) = &problem.sampled[e][0];
                let weights: Vec<f64> = base
                    .iter()
                    .zip(&alternated.irls[e][0])
                    .map(|(b, r)| b * r)
                    .collect();
                let own =
                    weighted_procrustes(points, &alternated.world[v], &weights, problem.free_scale)
                        .unwrap_or(alternated.sims[e]);
                (own, w)
            })
            .collect();
        let rotation = mean_rotation(
            &fits
                .iter()
                .map(|(s, w)| (s.rotation, *w))
                .collect::<Vec<_>>(),
        );
        let total: f64 = fits.iter().map(|(_, w)| w).sum();
        let centre = fits.iter().map(|(s, w)| s.translation * *w).sum::<DVec3>() / total;
        world_from_cam.push(Pose::new(rotation, centre));
    }
    world_from_cam
}

/// Each view's focal length (pixels of the pointmap) and where it came from: the pinhole
/// step's, or with free world points the estimate, or the prior where they agree; an
/// error naming the view without a confident point to estimate it from.
pub(super) fn focal_lengths(
    focal: &FocalStart,
    options: &AlignOptions,
) -> Result<(Vec<f64>, Vec<FocalSource>)> {
    if options.pinhole {
        return Ok((focal.initial_px.clone(), focal.initial_sources.clone()));
    }
    let estimated = focal
        .estimated_px
        .iter()
        .enumerate()
        .map(|(v, f)| {
            f.ok_or_else(|| {
                Error::Degenerate(format!(
                    "view {v}: no confident point to estimate the focal length from"
                ))
            })
        })
        .collect::<Result<Vec<f64>>>()?;
    Ok(estimated
        .iter()
        .enumerate()
        .map(|(v, &f)| FocalSource::choose(f, super::focal_prior(options, v)))
        .unzip())
}

/// Cameras, focal lengths and pair similarities refined together on the sampled
/// predictions ([`refine`]), from `start`; returns them and the final loss.
pub(super) fn refine_cameras(
    problem: &Problem,
    start: refine::Cameras,
    options: &AlignOptions,
) -> (refine::Cameras, f64) {
    let sides: Vec<refine::Side> = problem
        .pairs
        .iter()
        .enumerate()
        .flat_map(|(e, p)| {
            let [
                (first_points, first_weights),
                (second_points, second_weights),
            ] = &problem.sampled[e];
            [
                refine::Side {
                    pair: e,
                    view: p.first,
                    points: first_points,
                    weights: first_weights,
                },
                refine::Side {
                    pair: e,
                    view: p.second,
                    points: second_points,
                    weights: second_weights,
                },
            ]
        })
        .collect();
    refine::refine(
        &problem.offsets,
        &sides,
        start,
        refine::RefineSettings {
            iterations: options.refine_iterations,
            free_scale: problem.free_scale,
        },
    )
}

/// Moves the world frame onto camera `root`: rewrites `world_from_cam` and returns the
/// pair similarities `sims` in the new frame.
pub(super) fn regauge(world_from_cam: &mut [Pose], sims: &[Sim3], root: usize) -> Vec<Sim3> {
    let world_from_root = world_from_cam[root];
    let root_from_world = world_from_root.inverse();
    for pose in world_from_cam.iter_mut() {
        *pose = root_from_world.compose(pose);
    }
    sims.iter()
        .map(|s| Sim3 {
            scale: s.scale,
            rotation: root_from_world.rotation * s.rotation,
            translation: root_from_world.transform_point(s.translation),
        })
        .collect()
}

/// The full-resolution world pointmaps: the predictions of the pairs kept at full
/// resolution under their similarities `aligned`, by their confidence-weighted mean, or
/// with `on_rays` on the cameras' rays (DUSt3R's depth maps: a pair's rigid error of
/// X^{v,j} then moves the view's points along the rays only).
pub(super) fn full_resolution_pointmaps(
    sizes: &[(u32, u32)],
    full: &[(usize, &PairPrediction)],
    aligned: &[Sim3],
    world_from_cam: &[Pose],
    focal_px: &[f64],
    on_rays: bool,
) -> Result<Vec<Pointmap>> {
    (0..sizes.len())
        .into_par_iter()
        .map(|v| {
            let with_similarity: Vec<(&Pointmap, Sim3)> = full
                .iter()
                .flat_map(|&(e, p)| {
                    let first = (p.first == v).then_some((&p.points_first, aligned[e]));
                    let second = (p.second == v).then_some((&p.points_second, aligned[e]));
                    first.into_iter().chain(second)
                })
                .collect();
            if on_rays {
                pinhole_pointmap(
                    sizes[v].0,
                    sizes[v].1,
                    &world_from_cam[v],
                    focal_px[v],
                    &own_full(full, v),
                    &with_similarity,
                )
            } else {
                fuse_view(sizes[v].0, sizes[v].1, &with_similarity)
            }
        })
        .collect()
}
