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

mod alternation;
mod finish;

use glam::DVec3;
use rayon::prelude::*;

use super::camera::{estimate_focal, estimate_focal_sampled};
use super::pose_graph;
use super::sampled::{self, SampledPair, SampledPairs};
use super::{check_pair_shapes, refine};
use crate::geom::{Intrinsics, Sim3, weighted_procrustes};
use crate::model::{AlignedScene, FocalPriorKind, FocalSource, PairPrediction, Pointmap, Scale};
use crate::{Error, Result};
use alternation::Problem;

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
    check_sampled_pairs(sampled_pairs, full)?;
    let view_count = sampled_pairs.view_count;
    let pairs = &sampled_pairs.pairs;
    let edges = pairs_by_confidence(pairs);
    let tree = maximum_spanning_tree(pairs, &edges, view_count)?;
    let problem = Problem::new(sampled_pairs, options.scale == Scale::Arbitrary)?;
    // The gauge: the first view of the most confident pair is the world frame.
    let root = pairs[edges[0].1].first;
    // Initial world points on the sample grid: from the pose graph solved over all pairs
    // (`pose_graph`), else propagated from the root along the tree.
    let views_of_pairs: Vec<pose_graph::PairView> = pairs
        .iter()
        .zip(&problem.sampled)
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
    let solved = pose_graph::initial_world_points(&views_of_pairs, view_count, problem.free_scale);
    drop(views_of_pairs);
    let world = match solved {
        Some(world) => world,
        None => propagate_along_tree(&problem, &edges, &tree),
    };
    let focal = FocalStart::estimate(&problem, full, options);
    let alternated = alternation::alternate(&problem, world, &focal.initial_px, options, cancel)?;
    let mut world_from_cam = finish::cameras_from_led_pairs(&problem, &alternated);
    let (mut focal_px, focal_sources) = finish::focal_lengths(&focal, options)?;
    let (mut sims, mut loss) = (alternated.sims, alternated.loss);
    // DUSt3R's parametrisation: cameras, focal lengths and pair similarities refined
    // together on the sampled predictions ([`refine`]).
    if options.refine_iterations > 0 {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let (refined, refined_loss) = finish::refine_cameras(
            &problem,
            refine::Cameras {
                world_from_cam,
                focal_px: focal_px.clone(),
                world_from_pair: sims,
            },
            options,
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
    let aligned = finish::regauge(&mut world_from_cam, &sims, root);
    let intrinsics: Vec<Intrinsics> = sampled_pairs
        .sizes
        .iter()
        .zip(&focal_px)
        .map(|(&(w, h), &f)| Intrinsics::centred(w, h, f, f))
        .collect::<Result<_>>()?;
    let points_world = finish::full_resolution_pointmaps(
        &sampled_pairs.sizes,
        full,
        &aligned,
        &world_from_cam,
        &focal_px,
        options.points_on_rays,
    )?;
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
        iterations: alternated.rounds,
    })
}

/// Refuses sampled pairs an alignment cannot work on: fewer than two views, sizes that do
/// not match the views, full-resolution pairs that are not the sampled ones, or a view
/// that leads no pair.
fn check_sampled_pairs(
    sampled_pairs: &SampledPairs,
    full: &[(usize, &PairPrediction)],
) -> Result<()> {
    let view_count = sampled_pairs.view_count;
    let pairs = &sampled_pairs.pairs;
    if view_count < 2 {
        return Err(Error::Invalid(format!(
            "alignment needs at least 2 views, got {view_count}"
        )));
    }
    if sampled_pairs.sizes.len() != view_count {
        return Err(Error::Invalid(format!(
            "alignment: {} view sizes for {view_count} views",
            sampled_pairs.sizes.len()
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
    Ok(())
}

/// Every pair's edge score mean(conf_first)·mean(conf_second) with its index, most
/// confident first (ties by index).
fn pairs_by_confidence(pairs: &[SampledPair]) -> Vec<(f64, usize)> {
    let mut edges: Vec<(f64, usize)> = pairs
        .iter()
        .enumerate()
        .map(|(e, p)| (p.mean_confidence[0] * p.mean_confidence[1], e))
        .collect();
    edges.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    edges
}

/// The maximum spanning tree over unordered view pairs (Kruskal with union-find on
/// `edges`, most confident first): the indices of its pairs; an error when the pair graph
/// does not link all `view_count` views.
fn maximum_spanning_tree(
    pairs: &[SampledPair],
    edges: &[(f64, usize)],
    view_count: usize,
) -> Result<Vec<usize>> {
    let mut parent: Vec<usize> = (0..view_count).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut tree: Vec<usize> = Vec::new();
    for &(_, e) in edges {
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
    Ok(tree)
}

/// Each view's own-frame full-resolution pointmaps (X^{v,v} of the kept pairs it leads).
fn own_full<'a>(full: &[(usize, &'a PairPrediction)], view: usize) -> Vec<&'a Pointmap> {
    full.iter()
        .filter(|(_, p)| p.first == view)
        .map(|(_, p)| &p.points_first)
        .collect()
}

/// Each view's focal length before the alternation, pixels of the pointmap: the
/// estimate from its own-frame pointmaps, and the focal it starts from with its source.
struct FocalStart {
    /// Weiszfeld's estimate, `None` without a confident point.
    estimated_px: Vec<Option<f64>>,
    /// The estimate or the prior where they agree ([`FocalSource::choose`]); without a
    /// confident point, twice the lower end of DUSt3R's focal range.
    initial_px: Vec<f64>,
    /// Where each initial focal came from.
    initial_sources: Vec<FocalSource>,
}

impl FocalStart {
    /// Each view's focal from its own-frame pointmaps X^{v,e} of every pair e it leads:
    /// at full resolution when all of them are kept so, else on their samples (a view
    /// that keeps one led pair of ten would otherwise carry that pair's focal error alone).
    fn estimate(
        problem: &Problem,
        full: &[(usize, &PairPrediction)],
        options: &AlignOptions,
    ) -> FocalStart {
        let view_focal = |v: usize| -> Option<f64> {
            let own_full = own_full(full, v);
            let led: Vec<(&[DVec3], &[f64])> = problem
                .pairs
                .iter()
                .zip(&problem.sampled)
                .filter(|(p, _)| p.first == v)
                .map(|(_, [first, _])| (first.0.as_slice(), first.1.as_slice()))
                .collect();
            if own_full.len() == led.len() {
                estimate_focal(&own_full)
            } else {
                estimate_focal_sampled(problem.sizes[v], &problem.offsets[v], &led)
            }
        };
        let view_count = problem.sizes.len();
        let estimated_px: Vec<Option<f64>> = (0..view_count).map(view_focal).collect();
        let (initial_px, initial_sources) = estimated_px
            .iter()
            .enumerate()
            .map(|(v, estimated)| {
                let (w, h) = problem.sizes[v];
                // DUSt3R's focal range starts at half the focal of a 60° field of view.
                let range_low = 0.5 * (w.max(h) as f64 / (2.0 * 30f64.to_radians().tan()));
                FocalSource::choose(
                    estimated.unwrap_or(range_low * 2.0),
                    focal_prior(options, v),
                )
            })
            .unzip();
        FocalStart {
            estimated_px,
            initial_px,
            initial_sources,
        }
    }
}

/// View `view`'s focal prior (pixels of the pointmap) in `options`, if any.
fn focal_prior(options: &AlignOptions, view: usize) -> Option<(f64, FocalPriorKind)> {
    options.focal_priors.get(view).copied().flatten()
}

/// Initial world points on the sample grid, propagated from the most confident pair's
/// first view along the spanning tree `tree` (DUSt3R's initialisation).
fn propagate_along_tree(
    problem: &Problem,
    edges: &[(f64, usize)],
    tree: &[usize],
) -> Vec<Vec<DVec3>> {
    let (pairs, sampled) = (problem.pairs, &problem.sampled);
    let root_pair = edges[0].1;
    let root = pairs[root_pair].first;
    let mut world: Vec<Option<Vec<DVec3>>> = vec![None; problem.sizes.len()];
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
            let sim = weighted_procrustes(src, target, weights, problem.free_scale)
                .unwrap_or(Sim3::IDENTITY);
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
