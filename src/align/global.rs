//! Global alignment without known cameras: every view's world pointmap, camera and focal
//! length, and every pair's similarity, from the pairs' pointmaps alone.
//!
//! The objective is DUSt3R's: Σ over pairs e = (i, j) and both views v of e, over pixels,
//! `log(conf) · ‖W_v(p) − S_e(X^{v,e}(p))‖` — the confidence-weighted distance between
//! each view's world points and each pair's prediction under the pair's similarity S_e,
//! with the pair scales normalised (geometric mean 1) in arbitrary-scale mode and fixed
//! to 1 in metric mode. Instead of 300 Adam steps on per-pixel log-depths, it alternates
//! the two exact block minimisers of the squared objective — each pair's similarity given
//! the world points is a weighted Procrustes problem, each world point given the
//! similarities is a weighted mean — with IRLS weights `1 / ‖residual‖` that turn squared
//! distances into DUSt3R's unsquared ones (generalised Procrustes analysis). The world
//! points are a reduced parameterisation: one free 3D point per pixel of a grid with
//! stride [`AlignOptions::sample_stride`]; the final pointmaps at full resolution are the
//! confidence-weighted means of the aligned predictions. Cameras follow from the pair
//! similarities whose first view they are (a pair's first camera is the origin of its
//! frame): rotation by the chordal mean, centre by the weighted mean. Initialisation
//! solves the pose graph of all pairs at once ([`super::pose_graph`]: rotation averaging,
//! then log-scales and centres by least squares); DUSt3R's maximum spanning tree (edge
//! score mean(conf_i)·mean(conf_j), poses propagated by weighted Procrustes with scale) is
//! the fallback where that cannot be fitted, and its root fixes the world frame. Focal
//! lengths come from Weiszfeld's algorithm on each view's own-frame pointmaps.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use super::camera::{
    estimate_focal, estimate_focal_sampled, mean_rotation, pinhole_pointmap, resect,
};
use super::pose_graph;
use super::sampled::{self, SampledPairs};
use super::{check_pair_shapes, fuse_view, refine};
use crate::geom::{Intrinsics, Pose, Sim3, weighted_procrustes};
use crate::model::{AlignedScene, FocalPriorKind, FocalSource, PairPrediction, Pointmap, Scale};
use crate::{Error, Result};

/// The alternation stops when the loss changes by less than this fraction in a round.
const CONVERGED_RELATIVE_CHANGE: f64 = 1e-4;

/// Settings of [`align`].
#[derive(Clone, Debug, PartialEq)]
pub struct AlignOptions {
    /// Maximum alternation rounds (each is one pass over all pairs).
    pub iterations: usize,
    /// Arbitrary (pair scales normalised) or metric (pair scales fixed to 1).
    pub scale: Scale,
    /// Pixel stride of the optimised grid of world points, in both directions, for up to
    /// [`sampled::MAX_SAMPLES_PER_ROUND`] samples a round; it doubles until the pairs fit.
    pub sample_stride: usize,
    /// DUSt3R's parametrisation: every round, each view's world points are projected onto
    /// a pinhole camera (pose, focal, one depth per pixel) fitted to them, so a view's
    /// points lie on its camera's rays and its camera is read off them. Without it the
    /// world points stay free and cameras are fitted to them at the end.
    pub pinhole: bool,
    /// Adam iterations of the refinement in DUSt3R's parametrisation after the
    /// alternation (cameras, focal lengths and pair similarities on the sampled pixels,
    /// depths in closed form; see `align::refine`); 0 (the default) skips it. On the
    /// realistic oracle's pairs it moved the cameras by less than their error and did not
    /// improve the layouts (docs/pipeline.md#global-alignment).
    pub refine_iterations: usize,
    /// The full-resolution pointmaps on the cameras' rays, as DUSt3R's depth maps (each
    /// pixel's depth fitted to all its predictions), instead of the predictions' mean. Off
    /// by default: the pinhole step assumes pixel centres at u + 0.5 − W/2, DUSt3R's
    /// networks put them at u − W/2, and on such pointmaps the rays bend the planes by
    /// tenths of a degree (docs/pipeline.md#global-alignment).
    pub points_on_rays: bool,
    /// Each view's focal length known before the alignment (EXIF, `--focal`), pixels of
    /// the pointmap, and where it came from; empty or `None` for none. A prior is taken
    /// where the pointmaps' own estimate agrees with it ([`FocalSource::choose`]).
    pub focal_priors: Vec<Option<(f64, FocalPriorKind)>>,
}

impl Default for AlignOptions {
    fn default() -> Self {
        AlignOptions {
            iterations: 40,
            scale: Scale::Arbitrary,
            sample_stride: 4,
            pinhole: true,
            refine_iterations: 0,
            points_on_rays: false,
            focal_priors: Vec::new(),
        }
    }
}

/// The alignment's result.
#[derive(Clone, Debug)]
pub struct Alignment {
    /// Cameras, intrinsics (estimated focal, centred principal point) and fused pointmaps.
    pub scene: AlignedScene,
    /// Estimated focal length per view, pixels of the pointmap.
    pub focal_px: Vec<f64>,
    /// Each pair's similarity scale (pair unit → world unit).
    pub pair_scales: Vec<f64>,
    /// Final mean confidence-weighted distance per prediction pixel (world unit).
    pub final_loss: f64,
    /// Alternation rounds run.
    pub iterations: usize,
}

fn to_dvec(p: [f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Aligns the pair predictions of `view_count` views (their pointmap sizes are taken
/// from the pairs). Every view must be the first view of some pair (a symmetrised graph),
/// so that its camera can be read off; the pair graph must be connected.
pub fn align(
    pairs: &[PairPrediction],
    view_count: usize,
    options: &AlignOptions,
) -> Result<Alignment> {
    align_cancellable(
        pairs,
        view_count,
        options,
        &std::sync::atomic::AtomicBool::new(false),
    )
}

/// [`align`], checking `cancel` before every round ([`Error::Cancelled`] when set).
pub fn align_cancellable(
    pairs: &[PairPrediction],
    view_count: usize,
    options: &AlignOptions,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Alignment> {
    let sizes = check_pair_shapes(pairs, view_count)?;
    let (w, h) = sizes.first().copied().unwrap_or((0, 0));
    let stride = sampled::stride_for(pairs.len(), w, h, options.sample_stride);
    let sampled = SampledPairs {
        view_count,
        sizes,
        stride,
        pairs: pairs
            .par_iter()
            .map(|p| sampled::sample_pair(p, stride))
            .collect(),
    };
    let full: Vec<(usize, &PairPrediction)> = pairs.iter().enumerate().collect();
    align_sampled(&sampled, &full, options, cancel)
}

/// The alignment of sampled pairs ([`SampledPairs`], from a [`sampled::PairStore`] or
/// [`align_cancellable`]); `full` holds the pairs kept at full resolution with their index
/// in `sampled.pairs` (at least one led by each view): the focal lengths are estimated on
/// them and the full-resolution world pointmaps fused from them. Checks `cancel` before
/// every round.
pub fn align_sampled(
    sampled_pairs: &SampledPairs,
    full: &[(usize, &PairPrediction)],
    options: &AlignOptions,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Alignment> {
    let view_count = sampled_pairs.view_count;
    let pairs = &sampled_pairs.pairs;
    let sizes = &sampled_pairs.sizes;
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "alignment needs at least 2 views, got {view_count}"
        )));
    }
    if sizes.len() != view_count {
        return Err(Error::Invalid(format!(
            "alignment: {} view sizes for {view_count} views",
            sizes.len()
        )));
    }
    if let Some((e, _)) = full.iter().find(|(e, p)| {
        pairs
            .get(*e)
            .is_none_or(|s| (s.first, s.second) != (p.first, p.second))
    }) {
        return Err(Error::Invalid(format!(
            "alignment: full-resolution pair {e} is not pair {e} of the sampled pairs"
        )));
    }
    for v in 0..view_count {
        if !pairs.iter().any(|p| p.first == v) {
            return Err(Error::Invalid(format!(
                "view {v} is never the first view of a pair, so its camera cannot be recovered; use a symmetrised pair graph (both orders of each pair)"
            )));
        }
    }
    let stride = sampled_pairs.stride.max(1);
    let samples: Vec<Vec<usize>> = sizes
        .iter()
        .map(|&(w, h)| sampled::sample_grid(w, h, stride))
        .collect();
    // Each view's predictions: (pair, side), side 0 the pair's first view.
    let predictions: Vec<Vec<(usize, usize)>> = (0..view_count)
        .map(|v| {
            pairs
                .iter()
                .enumerate()
                .flat_map(|(e, p)| {
                    let mut out = Vec::new();
                    if p.first == v {
                        out.push((e, 0));
                    }
                    if p.second == v {
                        out.push((e, 1));
                    }
                    out
                })
                .collect()
        })
        .collect();
    // Maximum spanning tree over unordered view pairs (Kruskal with union-find).
    let mut edges: Vec<(f64, usize)> = pairs
        .iter()
        .enumerate()
        .map(|(e, p)| (p.mean_confidence[0] * p.mean_confidence[1], e))
        .collect();
    edges.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut parent: Vec<usize> = (0..view_count).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut tree: Vec<usize> = Vec::new();
    for &(_, e) in &edges {
        let (a, b) = (
            find(&mut parent, pairs[e].first),
            find(&mut parent, pairs[e].second),
        );
        if a != b {
            parent[a] = b;
            tree.push(e);
        }
    }
    if tree.len() + 1 != view_count {
        return Err(Error::Invalid(format!(
            "the pair graph is not connected: {} of {view_count} views can be linked",
            tree.len() + 1
        )));
    }
    // The sampled predictions and their base weights log(conf) (0 where not confident),
    // per pair and per side (0: first view, 1: second view).
    let weight = |c: f32| if c > 0.0 { (c as f64).ln() } else { 0.0 };
    let sampled: Vec<[(Vec<DVec3>, Vec<f64>); 2]> = pairs
        .par_iter()
        .map(|p| {
            p.sides.each_ref().map(|side| {
                (
                    side.points.iter().map(|&x| to_dvec(x)).collect(),
                    side.confidence.iter().map(|&c| weight(c)).collect(),
                )
            })
        })
        .collect();
    if let Some((e, k)) = pairs.iter().enumerate().find_map(|(e, p)| {
        (0..2)
            .find(|&k| sampled[e][k].0.len() != samples[[p.first, p.second][k]].len())
            .map(|k| (e, k))
    }) {
        return Err(Error::Invalid(format!(
            "alignment: pair {e} side {k} has {} samples, its view's grid {}",
            sampled[e][k].0.len(),
            samples[[pairs[e].first, pairs[e].second][k]].len()
        )));
    }
    // The gauge: the first view of the most confident pair is the world frame.
    let root = pairs[edges[0].1].first;
    // Initial world points on the sample grid: from the pose graph solved over all pairs
    // (`pose_graph`), else propagated from the root along the tree.
    let views_of_pairs: Vec<pose_graph::PairView> = pairs
        .iter()
        .zip(&sampled)
        .map(|(p, [a, b])| pose_graph::PairView {
            first: p.first,
            second: p.second,
            score: p.mean_confidence[0] * p.mean_confidence[1],
            sides: [
                (a.0.as_slice(), a.1.as_slice()),
                (b.0.as_slice(), b.1.as_slice()),
            ],
        })
        .collect();
    let solved = pose_graph::initial_world_points(
        &views_of_pairs,
        view_count,
        options.scale == Scale::Arbitrary,
    );
    drop(views_of_pairs);
    let mut world = match solved {
        Some(world) => world,
        None => propagate_along_tree(pairs, &sampled, &edges, &tree, view_count, options),
    };
    // Alternation.
    let n_pairs = pairs.len();
    let mut sims = vec![
        Sim3 {
            scale: 1.0,
            rotation: DMat3::IDENTITY,
            translation: DVec3::ZERO,
        };
        n_pairs
    ];
    let mut irls: Vec<[Vec<f64>; 2]> = pairs
        .iter()
        .map(|p| {
            [
                vec![1.0; samples[p.first].len()],
                vec![1.0; samples[p.second].len()],
            ]
        })
        .collect();
    // For the pinhole step: each sample's pixel offset from the image centre, the focal
    // range (DUSt3R's clip) and a first focal per view (Weiszfeld on its own pointmaps).
    let offsets: Vec<Vec<(f64, f64)>> = samples
        .iter()
        .zip(sizes)
        .map(|(list, &(w, h))| {
            list.iter()
                .map(|&i| {
                    let (x, y) = ((i % w as usize) as f64 + 0.5, (i / w as usize) as f64 + 0.5);
                    (x - w as f64 / 2.0, y - h as f64 / 2.0)
                })
                .collect()
        })
        .collect();
    let focal_range: Vec<(f64, f64)> = sizes
        .iter()
        .map(|&(w, h)| {
            let base = w.max(h) as f64 / (2.0 * 30f64.to_radians().tan());
            (0.5 * base, 3.5 * base)
        })
        .collect();
    // Each view's own-frame full-resolution pointmaps (X^{v,v} of the kept pairs it leads).
    let own_full = |v: usize| -> Vec<&Pointmap> {
        full.iter()
            .filter(|(_, p)| p.first == v)
            .map(|(_, p)| &p.points_first)
            .collect()
    };
    // Each view's focal from its own-frame pointmaps X^{v,e} of every pair e it leads: at
    // full resolution when all of them are kept so, else on their samples (a view that
    // keeps one led pair of ten would otherwise carry that pair's focal error alone).
    let view_focal = |v: usize| -> Option<f64> {
        let own_full = own_full(v);
        let led: Vec<(&[DVec3], &[f64])> = pairs
            .iter()
            .zip(&sampled)
            .filter(|(p, _)| p.first == v)
            .map(|(_, [first, _])| (first.0.as_slice(), first.1.as_slice()))
            .collect();
        if own_full.len() == led.len() {
            estimate_focal(&own_full)
        } else {
            estimate_focal_sampled(sizes[v], &offsets[v], &led)
        }
    };
    let prior = |v: usize| options.focal_priors.get(v).copied().flatten();
    // A view's focal: its prior where its estimate agrees (FocalSource::choose). Without
    // a confident point the pinhole step starts from twice the range's lower end.
    let estimated_focal: Vec<Option<f64>> = (0..view_count).map(view_focal).collect();
    let (initial_focal, initial_sources): (Vec<f64>, Vec<FocalSource>) = estimated_focal
        .iter()
        .enumerate()
        .map(|(v, estimated)| {
            FocalSource::choose(estimated.unwrap_or(focal_range[v].0 * 2.0), prior(v))
        })
        .unzip();
    let mut cameras: Vec<Option<Pose>> = vec![None; view_count];
    let mut loss = f64::INFINITY;
    let mut rounds = 0;
    for round in 0..options.iterations.max(1) {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        rounds = round + 1;
        // Pair similarities given the world points.
        sims = (0..n_pairs)
            .into_par_iter()
            .map(|e| {
                let p = &pairs[e];
                let mut src = Vec::new();
                let mut dst = Vec::new();
                let mut w = Vec::new();
                for (k, view) in [p.first, p.second].into_iter().enumerate() {
                    let (points, base) = &sampled[e][k];
                    for s in 0..points.len() {
                        let wt = base[s] * irls[e][k][s];
                        if wt > 0.0 {
                            src.push(points[s]);
                            dst.push(world[view][s]);
                            w.push(wt);
                        }
                    }
                }
                weighted_procrustes(&src, &dst, &w, options.scale == Scale::Arbitrary).map_err(
                    |err| Error::Degenerate(format!("pair {e} ({}, {}): {err}", p.first, p.second)),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        if options.scale == Scale::Arbitrary {
            let log_mean = sims.iter().map(|s| s.scale.ln()).sum::<f64>() / n_pairs as f64;
            let g = log_mean.exp();
            for s in &mut sims {
                s.scale /= g;
                s.translation /= g;
            }
        }
        // World points given the similarities, and the residuals for IRLS.
        let updated: Vec<Vec<DVec3>> = (0..view_count)
            .into_par_iter()
            .map(|v| {
                (0..samples[v].len())
                    .map(|s| {
                        let (mut sum, mut total) = (DVec3::ZERO, 0.0);
                        for &(e, k) in &predictions[v] {
                            let (points, base) = &sampled[e][k];
                            let wt = base[s] * irls[e][k][s];
                            if wt > 0.0 {
                                sum += sims[e].transform_point(points[s]) * wt;
                                total += wt;
                            }
                        }
                        if total > 0.0 {
                            sum / total
                        } else {
                            world[v][s]
                        }
                    })
                    .collect()
            })
            .collect();
        world = updated;
        if options.pinhole {
            let projected: Vec<(Pose, Vec<DVec3>)> = (0..view_count)
                .into_par_iter()
                .map(|v| {
                    let weights: Vec<f64> = (0..samples[v].len())
                        .map(|s| {
                            predictions[v]
                                .iter()
                                .map(|&(e, k)| sampled[e][k].1[s] * irls[e][k][s])
                                .sum()
                        })
                        .collect();
                    let start = cameras[v].unwrap_or_else(|| {
                        // The first led pair's own-frame points fitted to the world points.
                        let led = pairs.iter().position(|p| p.first == v).unwrap_or(0);
                        let (points, base) = &sampled[led][0];
                        let sim =
                            weighted_procrustes(points, &world[v], base, true).unwrap_or(sims[led]);
                        Pose::new(sim.rotation, sim.translation)
                    });
                    resect(&world[v], &offsets[v], &weights, start, initial_focal[v])
                })
                .collect();
            for (v, (pose, points)) in projected.into_iter().enumerate() {
                cameras[v] = Some(pose);
                world[v] = points;
            }
        }
        // Residuals, and IRLS weights 1/r that turn the squared problem into DUSt3R's
        // unsquared distances, per pair in parallel. (A Cauchy fall-off beyond 4, 10 or 25
        // times the median residual made the cameras worse on the realistic oracle's pairs:
        // 1.12°, 1.01° and 0.99° against 0.97°.)
        let partial: Vec<(f64, usize)> = irls
            .par_iter_mut()
            .enumerate()
            .map(|(e, pair_irls)| {
                let p = &pairs[e];
                let (mut weighted, mut count) = (0.0, 0usize);
                for (k, view) in [p.first, p.second].into_iter().enumerate() {
                    let (points, base) = &sampled[e][k];
                    for s in 0..points.len() {
                        let r = world[view][s].distance(sims[e].transform_point(points[s]));
                        if base[s] > 0.0 {
                            weighted += base[s] * r;
                            count += 1;
                        }
                        pair_irls[k][s] = 1.0 / r.max(1e-6);
                    }
                }
                (weighted, count)
            })
            .collect();
        let (weighted, count) = partial
            .iter()
            .fold((0.0, 0usize), |(w, c), &(pw, pc)| (w + pw, c + pc));
        let new_loss = weighted / count.max(1) as f64;
        let converged = (loss - new_loss).abs() <= CONVERGED_RELATIVE_CHANGE * new_loss.max(1e-12);
        loss = new_loss;
        if converged {
            break;
        }
    }
    // Cameras from each view's own-frame predictions (X^{v,v} of the pairs it leads, which
    // are in camera v's frame by construction) fitted to the view's consensus world
    // points: a pair's rigid error of X^{j,v} then biases neither camera, whereas the
    // pair's similarity is a compromise between both of its views.
    let mut world_from_cam = Vec::with_capacity(view_count);
    for v in 0..view_count {
        if let Some(pose) = cameras[v] {
            world_from_cam.push(pose);
            continue;
        }
        let led: Vec<(usize, f64)> = pairs
            .iter()
            .enumerate()
            .filter(|(_, p)| p.first == v)
            .map(|(e, p)| (e, p.mean_confidence[0]))
            .collect();
        let fits: Vec<(Sim3, f64)> = led
            .iter()
            .map(|&(e, w)| {
                let (points, base) = &sampled[e][0];
                let weights: Vec<f64> = base.iter().zip(&irls[e][0]).map(|(b, r)| b * r).collect();
                let own = weighted_procrustes(
                    points,
                    &world[v],
                    &weights,
                    options.scale == Scale::Arbitrary,
                )
                .unwrap_or(sims[e]);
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
    // Focal lengths.
    let (mut focal_px, focal_sources) = if options.pinhole {
        (initial_focal, initial_sources)
    } else {
        let estimated = estimated_focal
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
        estimated
            .iter()
            .enumerate()
            .map(|(v, &f)| FocalSource::choose(f, prior(v)))
            .unzip()
    };
    // DUSt3R's parametrisation: cameras, focal lengths and pair similarities refined
    // together on the sampled predictions ([`refine`]).
    if options.refine_iterations > 0 {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let sides: Vec<refine::Side> = pairs
            .iter()
            .enumerate()
            .flat_map(|(e, p)| {
                let [
                    (first_points, first_weights),
                    (second_points, second_weights),
                ] = &sampled[e];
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
        let (refined, refined_loss) = refine::refine(
            &offsets,
            &sides,
            refine::Cameras {
                world_from_cam,
                focal_px: focal_px.clone(),
                world_from_pair: sims,
            },
            refine::RefineSettings {
                iterations: options.refine_iterations,
                free_scale: options.scale == Scale::Arbitrary,
            },
        );
        world_from_cam = refined.world_from_cam;
        // A prior that was taken stays: the refinement started from it.
        for (v, refined_focal) in refined.focal_px.into_iter().enumerate() {
            if !matches!(focal_sources[v], FocalSource::Prior { .. }) {
                focal_px[v] = refined_focal;
            }
        }
        sims = refined.world_from_pair;
        loss = refined_loss;
    }
    // Gauge: the root camera is the world frame.
    let world_from_root = world_from_cam[root];
    let root_from_world = world_from_root.inverse();
    for pose in &mut world_from_cam {
        *pose = root_from_world.compose(pose);
    }
    let aligned: Vec<Sim3> = sims
        .iter()
        .map(|s| Sim3 {
            scale: s.scale,
            rotation: root_from_world.rotation * s.rotation,
            translation: root_from_world.transform_point(s.translation),
        })
        .collect();
    let intrinsics: Vec<Intrinsics> = sizes
        .iter()
        .zip(&focal_px)
        .map(|(&(w, h), &f)| Intrinsics::centred(w, h, f, f))
        .collect::<Result<_>>()?;
    // The full-resolution pointmaps: the predictions' confidence-weighted mean, or on the
    // cameras' rays (DUSt3R's depth maps: a pair's rigid error of X^{v,j} then moves the
    // view's points along the rays only).
    let points_world = (0..view_count)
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
            if options.points_on_rays {
                pinhole_pointmap(
                    sizes[v].0,
                    sizes[v].1,
                    &world_from_cam[v],
                    focal_px[v],
                    &own_full(v),
                    &with_similarity,
                )
            } else {
                fuse_view(sizes[v].0, sizes[v].1, &with_similarity)
            }
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Alignment {
        scene: AlignedScene {
            scale: options.scale,
            world_from_cam,
            intrinsics,
            points_world,
            focal_sources,
        },
        focal_px,
        pair_scales: aligned.iter().map(|s| s.scale).collect(),
        final_loss: loss,
        iterations: rounds,
    })
}

/// Initial world points on the sample grid, propagated from the most confident pair's
/// first view along the spanning tree `tree` (DUSt3R's initialisation).
fn propagate_along_tree(
    pairs: &[sampled::SampledPair],
    sampled: &[[(Vec<DVec3>, Vec<f64>); 2]],
    edges: &[(f64, usize)],
    tree: &[usize],
    view_count: usize,
    options: &AlignOptions,
) -> Vec<Vec<DVec3>> {
    let root_pair = edges[0].1;
    let root = pairs[root_pair].first;
    let mut world: Vec<Option<Vec<DVec3>>> = vec![None; view_count];
    world[root] = Some(sampled[root_pair][0].0.clone());
    let mut pending = tree.to_vec();
    while !pending.is_empty() {
        let before = pending.len();
        pending.retain(|&e| {
            let p = &pairs[e];
            let (known, new) = match (world[p.first].is_some(), world[p.second].is_some()) {
                (true, false) => (0, 1),
                (false, true) => (1, 0),
                _ => return world[p.first].is_none() || world[p.second].is_none(),
            };
            let views = [p.first, p.second];
            let target = world[views[known]].as_deref().unwrap_or(&[]);
            let (src, weights) = &sampled[e][known];
            let sim = weighted_procrustes(src, target, weights, options.scale == Scale::Arbitrary)
                .unwrap_or(Sim3 {
                    scale: 1.0,
                    rotation: DMat3::IDENTITY,
                    translation: DVec3::ZERO,
                });
            world[views[new]] = Some(
                sampled[e][new]
                    .0
                    .iter()
                    .map(|&x| sim.transform_point(x))
                    .collect(),
            );
            false
        });
        if pending.len() == before {
            break;
        }
    }
    world.into_iter().map(|w| w.unwrap_or_default()).collect()
}
