//! The alternation at the heart of [`super::align_sampled`]: each pair's similarity given
//! the world points (weighted Procrustes), the world points given the similarities
//! (weighted means), DUSt3R's pinhole step, and the IRLS weights `1 / ‖residual‖`.

use glam::DVec3;
use rayon::prelude::*;

use super::super::camera::resect;
use super::super::sampled::{self, SampledPair, SampledPairs};
use super::{AlignOptions, CONVERGED_RELATIVE_CHANGE, to_dvec};
use crate::geom::{Pose, Sim3, weighted_procrustes};
use crate::{Error, Result};

/// What the alternation works on, fixed for the whole alignment.
pub(super) struct Problem<'a> {
    /// The sampled pairs.
    pub(super) pairs: &'a [SampledPair],
    /// Each view's pointmap size (width, height), pixels.
    pub(super) sizes: &'a [(u32, u32)],
    /// Each view's sample grid: row-major pixel indices.
    pub(super) samples: Vec<Vec<usize>>,
    /// Each view's predictions: (pair, side), side 0 the pair's first view.
    pub(super) predictions: Vec<Vec<(usize, usize)>>,
    /// The sampled predictions (pair unit, pair frame) and their base weights log(conf)
    /// (0 where not confident), per pair and per side (0: first view, 1: second view).
    pub(super) sampled: Vec<[(Vec<DVec3>, Vec<f64>); 2]>,
    /// Each sample's pixel offset from its image's centre, per view, pixels.
    pub(super) offsets: Vec<Vec<(f64, f64)>>,
    /// Arbitrary scale: the pair scales are free (geometric mean 1), not fixed to 1.
    pub(super) free_scale: bool,
}

impl<'a> Problem<'a> {
    /// The problem of `sampled_pairs`; an error when a pair's side does not hold one
    /// sample per pixel of its view's grid.
    pub(super) fn new(sampled_pairs: &'a SampledPairs, free_scale: bool) -> Result<Problem<'a>> {
        let view_count = sampled_pairs.view_count;
        let pairs = &sampled_pairs.pairs;
        let sizes = &sampled_pairs.sizes;
        let stride = sampled_pairs.stride.max(1);
        let samples: Vec<Vec<usize>> = sizes
            .iter()
            .map(|&(w, h)| sampled::sample_grid(w, h, stride))
            .collect();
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
        Ok(Problem {
            pairs,
            sizes,
            samples,
            predictions,
            sampled,
            offsets,
            free_scale,
        })
    }

    fn view_count(&self) -> usize {
        self.sizes.len()
    }
}

/// Where the alternation ended.
pub(super) struct Alternated {
    /// Each view's world points on its sample grid (world unit).
    pub(super) world: Vec<Vec<DVec3>>,
    /// Each pair's similarity, pair frame → world.
    pub(super) sims: Vec<Sim3>,
    /// The IRLS weights per pair, side and sample.
    pub(super) irls: Vec<[Vec<f64>; 2]>,
    /// Each view's camera from the pinhole step (`None` without it).
    pub(super) cameras: Vec<Option<Pose>>,
    /// The mean confidence-weighted distance per prediction sample (world unit).
    pub(super) loss: f64,
    /// Rounds run.
    pub(super) rounds: usize,
}

/// Alternates from the world points `world` until the loss changes by less than
/// [`CONVERGED_RELATIVE_CHANGE`] or `options.iterations` rounds are run; `initial_focal`
/// (pixels) is each view's focal in the pinhole step. Checks `cancel` before every round.
pub(super) fn alternate(
    problem: &Problem,
    world: Vec<Vec<DVec3>>,
    initial_focal: &[f64],
    options: &AlignOptions,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Alternated> {
    let mut state = Alternated {
        world,
        sims: vec![Sim3::IDENTITY; problem.pairs.len()],
        irls: problem
            .pairs
            .iter()
            .map(|p| {
                [
                    vec![1.0; problem.samples[p.first].len()],
                    vec![1.0; problem.samples[p.second].len()],
                ]
            })
            .collect(),
        cameras: vec![None; problem.view_count()],
        loss: f64::INFINITY,
        rounds: 0,
    };
    for round in 0..options.iterations.max(1) {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        state.rounds = round + 1;
        state.sims = pair_similarities(problem, &state.world, &state.irls)?;
        state.world = world_given_similarities(problem, &state.sims, &state.irls, &state.world);
        if options.pinhole {
            pinhole_step(problem, &mut state, initial_focal);
        }
        let new_loss = reweight(problem, &state.world, &state.sims, &mut state.irls);
        let converged =
            (state.loss - new_loss).abs() <= CONVERGED_RELATIVE_CHANGE * new_loss.max(1e-12);
        state.loss = new_loss;
        if converged {
            break;
        }
    }
    Ok(state)
}

/// Each pair's similarity given the world points (weighted Procrustes over both sides),
/// normalised to a geometric mean scale of 1 where the scale is free.
fn pair_similarities(
    problem: &Problem,
    world: &[Vec<DVec3>],
    irls: &[[Vec<f64>; 2]],
) -> Result<Vec<Sim3>> {
    let mut sims = (0..problem.pairs.len())
        .into_par_iter()
        .map(|e| {
            let p = &problem.pairs[e];
            let mut src = Vec::new();
            let mut dst = Vec::new();
            let mut w = Vec::new();
            for (k, view) in [p.first, p.second].into_iter().enumerate() {
                let (points, base) = &problem.sampled[e][k];
                for s in 0..points.len() {
                    let wt = base[s] * irls[e][k][s];
                    if wt > 0.0 {
                        src.push(points[s]);
                        dst.push(world[view][s]);
                        w.push(wt);
                    }
                }
            }
            weighted_procrustes(&src, &dst, &w, problem.free_scale).map_err(|err| {
                Error::Degenerate(format!("pair {e} ({}, {}): {err}", p.first, p.second))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if problem.free_scale {
        let log_mean = sims.iter().map(|s| s.scale.ln()).sum::<f64>() / sims.len() as f64;
        let g = log_mean.exp();
        for s in &mut sims {
            s.scale /= g;
            s.translation /= g;
        }
    }
    Ok(sims)
}

/// Each view's world points given the similarities: the weighted mean of its predictions
/// mapped to the world (a sample no prediction weighs keeps its point from `world`).
fn world_given_similarities(
    problem: &Problem,
    sims: &[Sim3],
    irls: &[[Vec<f64>; 2]],
    world: &[Vec<DVec3>],
) -> Vec<Vec<DVec3>> {
    (0..problem.view_count())
        .into_par_iter()
        .map(|v| {
            (0..problem.samples[v].len())
                .map(|s| {
                    let (mut sum, mut total) = (DVec3::ZERO, 0.0);
                    for &(e, k) in &problem.predictions[v] {
                        let (points, base) = &problem.sampled[e][k];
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
        .collect()
}

/// DUSt3R's parametrisation: each view's world points projected onto a pinhole camera
/// (pose, `initial_focal`, one depth per sample) fitted to them; the camera is kept.
fn pinhole_step(problem: &Problem, state: &mut Alternated, initial_focal: &[f64]) {
    let projected: Vec<(Pose, Vec<DVec3>)> = (0..problem.view_count())
        .into_par_iter()
        .map(|v| {
            let weights: Vec<f64> = (0..problem.samples[v].len())
                .map(|s| {
                    problem.predictions[v]
                        .iter()
                        .map(|&(e, k)| problem.sampled[e][k].1[s] * state.irls[e][k][s])
                        .sum()
                })
                .collect();
            let start = state.cameras[v].unwrap_or_else(|| {
                // The first led pair's own-frame points fitted to the world points.
                let led = problem.pairs.iter().position(|p| p.first == v).unwrap_or(0);
                let (points, base) = &problem.sampled[led][0];
                let sim = weighted_procrustes(points, &state.world[v], base, true)
                    .unwrap_or(state.sims[led]);
                Pose::new(sim.rotation, sim.translation)
            });
            resect(
                &state.world[v],
                &problem.offsets[v],
                &weights,
                start,
                initial_focal[v],
            )
        })
        .collect();
    for (v, (pose, points)) in projected.into_iter().enumerate() {
        state.cameras[v] = Some(pose);
        state.world[v] = points;
    }
}

/// The residuals, and IRLS weights 1/r that turn the squared problem into DUSt3R's
/// unsquared distances, per pair in parallel; returns the mean confidence-weighted
/// residual. (A Cauchy fall-off beyond 4, 10 or 25 times the median residual made the
/// cameras worse on the realistic oracle's pairs: 1.12°, 1.01° and 0.99° against 0.97°.)
fn reweight(
    problem: &Problem,
    world: &[Vec<DVec3>],
    sims: &[Sim3],
    irls: &mut [[Vec<f64>; 2]],
) -> f64 {
    let partial: Vec<(f64, usize)> = irls
        .par_iter_mut()
        .enumerate()
        .map(|(e, pair_irls)| {
            let p = &problem.pairs[e];
            let (mut weighted, mut count) = (0.0, 0usize);
            for (k, view) in [p.first, p.second].into_iter().enumerate() {
                let (points, base) = &problem.sampled[e][k];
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
    weighted / count.max(1) as f64
}
