//! Refinement of a global alignment in DUSt3R's parametrisation.
//!
//! Each view `v` is a pinhole camera — `world_from_cam_v`, one focal length `f_v` (pixels,
//! principal point at the image centre) and one depth per sampled pixel — and each ordered
//! pair `e` a similarity `world_from_pair_e`. The loss is DUSt3R's: over every pair, both
//! of its predicted pointmaps and every sampled pixel, the weight `log(conf)` times the
//! unsquared distance between the view's back-projected point and the pair's prediction
//! mapped into the world,
//!
//! `L = Σ_e Σ_{v ∈ e} Σ_p w · ‖world_from_cam_v(d_p · (u_p/f_v, v_p/f_v, 1)) − world_from_pair_e(X^{v,e}_p)‖`.
//!
//! The depths are solved in closed form every iteration (for fixed cameras and
//! similarities each depth is a one-dimensional weighted least-squares problem along its
//! ray, reweighted by the previous residuals so that it minimises the unsquared distance),
//! so the optimiser only moves the 7 parameters of each camera (rotation, centre, log focal)
//! and of each pair (rotation, translation, log scale), by Adam with analytic gradients
//! and a cosine learning-rate schedule. With arbitrary scale the pair scales keep a
//! geometric mean of one, as in [`super::global::align`].

use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

use crate::geom::{Pose, Sim3};

/// One predicted pointmap of a pair on a view's sample grid.
pub(super) struct Side<'a> {
    /// Index of the pair in the pair list.
    pub pair: usize,
    /// The view it predicts.
    pub view: usize,
    /// The predicted points (pair frame), one per sample of `view`.
    pub points: &'a [DVec3],
    /// Base weight `log(conf)` per sample (0 where the pixel is not confident).
    pub weights: &'a [f64],
}

/// The state the refinement starts from and returns.
#[derive(Clone, Debug)]
pub(super) struct Cameras {
    /// Camera poses (world from camera), world unit.
    pub world_from_cam: Vec<Pose>,
    /// Focal length per view, pixels of the pointmap.
    pub focal_px: Vec<f64>,
    /// Pair similarities (world from pair).
    pub world_from_pair: Vec<Sim3>,
}

/// Settings of [`refine`].
#[derive(Clone, Copy, Debug)]
pub(super) struct RefineSettings {
    /// Adam iterations.
    pub iterations: usize,
    /// Whether the pair scales are free (arbitrary scale) or fixed to 1 (metric).
    pub free_scale: bool,
}

/// Learning rates at the start of the cosine schedule: radians for rotations, log units
/// for focal lengths and scales, and a fraction of the scene's median depth for
/// translations.
const LR_ROTATION_RAD: f64 = 1e-3;
const LR_TRANSLATION: f64 = 1e-3;
const LR_LOG_FOCAL: f64 = 2e-3;
const LR_LOG_SCALE: f64 = 1e-3;
/// Distance (world unit, relative to the median depth) below which a residual counts as
/// this small in the reweighting and the smoothed norm.
const EPS_RELATIVE: f64 = 1e-4;

/// Adam moments of one block of parameters.
#[derive(Clone)]
struct Adam {
    first: Vec<f64>,
    second: Vec<f64>,
}

impl Adam {
    fn new(len: usize) -> Adam {
        Adam {
            first: vec![0.0; len],
            second: vec![0.0; len],
        }
    }

    /// The step for gradient `grad` at iteration `t` (1-based) and rate `lr`.
    fn step(&mut self, grad: &[f64], t: usize, lr: f64) -> Vec<f64> {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        let c1 = 1.0 - B1.powi(t as i32);
        let c2 = 1.0 - B2.powi(t as i32);
        grad.iter()
            .enumerate()
            .map(|(i, &g)| {
                self.first[i] = B1 * self.first[i] + (1.0 - B1) * g;
                self.second[i] = B2 * self.second[i] + (1.0 - B2) * g * g;
                lr * (self.first[i] / c1) / ((self.second[i] / c2).sqrt() + 1e-12)
            })
            .collect()
    }
}

/// Rotation `exp([omega]×)` of the axis-angle vector `omega` (radians).
fn exp_rotation(omega: DVec3) -> DMat3 {
    DMat3::from_quat(DQuat::from_scaled_axis(omega))
}

/// Gradients of one iteration, per camera (rotation, centre, log focal) and per pair
/// (rotation, translation, log scale).
#[derive(Clone, Copy, Default)]
struct Gradient7 {
    rotation: DVec3,
    translation: DVec3,
    log: f64,
}

impl std::ops::AddAssign for Gradient7 {
    fn add_assign(&mut self, o: Gradient7) {
        self.rotation += o.rotation;
        self.translation += o.translation;
        self.log += o.log;
    }
}

/// Closed-form depths of view `view` along its rays given the cameras and similarities:
/// per sample, `Σ w q·(Z − c) / Σ w |q|²` over the sides predicting it (weights times
/// `reweight`); samples no side sees keep `previous`.
fn solve_depths(
    view: usize,
    offsets: &[(f64, f64)],
    sides: &[&Side],
    targets: &[&Vec<DVec3>],
    reweight: &[&Vec<f64>],
    state: &Cameras,
    previous: &[f64],
) -> Vec<f64> {
    let pose = state.world_from_cam[view];
    let f = state.focal_px[view];
    (0..offsets.len())
        .map(|s| {
            let (du, dv) = offsets[s];
            let q = pose.rotation * DVec3::new(du / f, dv / f, 1.0);
            let (mut num, mut den) = (0.0, 0.0);
            for (k, side) in sides.iter().enumerate() {
                let w = side.weights[s] * reweight[k][s];
                if w > 0.0 {
                    num += w * q.dot(targets[k][s] - pose.translation);
                    den += w * q.length_squared();
                }
            }
            if den > 0.0 {
                (num / den).max(1e-6)
            } else {
                previous[s]
            }
        })
        .collect()
}

/// Every side's points mapped into the world by its pair's similarity.
fn mapped_targets(sides: &[Side], state: &Cameras) -> Vec<Vec<DVec3>> {
    sides
        .par_iter()
        .map(|side| {
            let sim = state.world_from_pair[side.pair];
            side.points
                .iter()
                .map(|&x| sim.transform_point(x))
                .collect()
        })
        .collect()
}

/// The loss and its gradients at fixed depths.
struct Evaluation {
    /// Σ w ρ over all sides (not normalised).
    loss: f64,
    /// Gradient per camera.
    camera: Vec<Gradient7>,
    /// Gradient per pair.
    pair: Vec<Gradient7>,
    /// Per side and sample, `1 / ρ` for the next depth solve.
    reweight: Vec<Vec<f64>>,
}

/// DUSt3R's loss `Σ w ρ` with `ρ = sqrt(‖Y − Z‖² + eps²)` at the given depths (`targets`
/// are the sides' points mapped by their pairs' similarities), and its gradients with
/// respect to each camera's left rotation increment, centre and log focal and each pair's
/// left rotation increment, translation and log scale.
fn evaluate(
    offsets: &[Vec<(f64, f64)>],
    sides: &[Side],
    state: &Cameras,
    targets: &[Vec<DVec3>],
    depths: &[Vec<f64>],
    eps: f64,
) -> Evaluation {
    let per_side: Vec<(f64, Gradient7, Gradient7, Vec<f64>)> = sides
        .par_iter()
        .enumerate()
        .map(|(k, side)| {
            let v = side.view;
            let pose = state.world_from_cam[v];
            let f = state.focal_px[v];
            let sim = state.world_from_pair[side.pair];
            let (mut camera, mut pair) = (Gradient7::default(), Gradient7::default());
            let mut side_loss = 0.0;
            let mut next = vec![1.0; side.points.len()];
            for s in 0..side.points.len() {
                let w = side.weights[s];
                if w <= 0.0 {
                    continue;
                }
                let (du, dv) = offsets[v][s];
                let d = depths[v][s];
                let lateral = pose.rotation * DVec3::new(du / f, dv / f, 0.0);
                let ray_point = pose.rotation * DVec3::new(d * du / f, d * dv / f, d);
                let y = pose.translation + ray_point;
                let z = targets[k][s];
                let r = y - z;
                let rho = (r.length_squared() + eps * eps).sqrt();
                side_loss += w * rho;
                next[s] = 1.0 / rho;
                let g = r * (w / rho);
                camera.translation += g;
                camera.rotation += ray_point.cross(g);
                camera.log -= d * g.dot(lateral);
                let mapped = z - sim.translation;
                pair.translation -= g;
                pair.rotation -= mapped.cross(g);
                pair.log -= g.dot(mapped);
            }
            (side_loss, camera, pair, next)
        })
        .collect();
    let mut out = Evaluation {
        loss: 0.0,
        camera: vec![Gradient7::default(); state.world_from_cam.len()],
        pair: vec![Gradient7::default(); state.world_from_pair.len()],
        reweight: Vec::with_capacity(sides.len()),
    };
    for (k, (l, c, p, next)) in per_side.into_iter().enumerate() {
        out.loss += l;
        out.camera[sides[k].view] += c;
        out.pair[sides[k].pair] += p;
        out.reweight.push(next);
    }
    out
}

/// Refines `start` on the sampled predictions; `offsets[v]` are view `v`'s samples' pixel
/// offsets from the principal point. Returns the refined state and its final loss (mean
/// weighted distance per weighted sample).
pub(super) fn refine(
    offsets: &[Vec<(f64, f64)>],
    sides: &[Side],
    start: Cameras,
    settings: RefineSettings,
) -> (Cameras, f64) {
    let views = offsets.len();
    let pairs = start.world_from_pair.len();
    let mut state = start;
    let by_view: Vec<Vec<usize>> = (0..views)
        .map(|v| (0..sides.len()).filter(|&k| sides[k].view == v).collect())
        .collect();
    let mut reweight: Vec<Vec<f64>> = sides.iter().map(|s| vec![1.0; s.points.len()]).collect();
    // Initial depths: the targets' mean depth along each ray with unit reweighting.
    let targets_of = |state: &Cameras| mapped_targets(sides, state);
    let depths_of = |state: &Cameras,
                     targets: &[Vec<DVec3>],
                     reweight: &[Vec<f64>],
                     previous: &[Vec<f64>]|
     -> Vec<Vec<f64>> {
        (0..views)
            .into_par_iter()
            .map(|v| {
                let own: Vec<&Side> = by_view[v].iter().map(|&k| &sides[k]).collect();
                let t: Vec<&Vec<DVec3>> = by_view[v].iter().map(|&k| &targets[k]).collect();
                let r: Vec<&Vec<f64>> = by_view[v].iter().map(|&k| &reweight[k]).collect();
                solve_depths(v, &offsets[v], &own, &t, &r, state, &previous[v])
            })
            .collect()
    };
    let ones: Vec<Vec<f64>> = offsets.iter().map(|o| vec![1.0; o.len()]).collect();
    let mut depths = depths_of(&state, &targets_of(&state), &reweight, &ones);
    let scene_depth = {
        let mut all: Vec<f64> = depths.iter().flatten().copied().collect();
        all.sort_by(f64::total_cmp);
        all.get(all.len() / 2).copied().unwrap_or(1.0).max(1e-9)
    };
    let eps = EPS_RELATIVE * scene_depth;
    let total_weight: f64 = sides
        .iter()
        .map(|s| s.weights.iter().filter(|w| **w > 0.0).count() as f64)
        .sum::<f64>()
        .max(1.0);
    let mut adam_cameras = Adam::new(7 * views);
    let mut adam_pairs = Adam::new(7 * pairs);
    let mut loss = f64::INFINITY;
    let iterations = settings.iterations;
    for t in 1..=iterations {
        let targets = targets_of(&state);
        depths = depths_of(&state, &targets, &reweight, &depths);
        let evaluated = evaluate(offsets, sides, &state, &targets, &depths, eps);
        let (camera_grads, pair_grads) = (evaluated.camera, evaluated.pair);
        reweight = evaluated.reweight;
        let new_loss = evaluated.loss;
        loss = new_loss / total_weight;
        if t == iterations {
            break;
        }
        let schedule = 0.5 * (1.0 + (std::f64::consts::PI * t as f64 / iterations as f64).cos());
        let flatten = |grads: &[Gradient7]| -> Vec<f64> {
            grads
                .iter()
                .flat_map(|g| {
                    [
                        g.rotation.x,
                        g.rotation.y,
                        g.rotation.z,
                        g.translation.x * scene_depth,
                        g.translation.y * scene_depth,
                        g.translation.z * scene_depth,
                        g.log,
                    ]
                })
                .map(|x| x / total_weight)
                .collect()
        };
        let camera_step = adam_cameras.step(&flatten(&camera_grads), t, schedule);
        let pair_step = adam_pairs.step(&flatten(&pair_grads), t, schedule);
        // One block of 7 Adam steps: the left rotation increment and the translation (the
        // log factor is applied by the caller).
        let rigid_step = |s: &[f64], rotation: &mut DMat3, translation: &mut DVec3| {
            *rotation = exp_rotation(-LR_ROTATION_RAD * DVec3::new(s[0], s[1], s[2])) * *rotation;
            *translation -= LR_TRANSLATION * scene_depth * DVec3::new(s[3], s[4], s[5]);
        };
        for v in 0..views {
            let s = &camera_step[7 * v..7 * v + 7];
            let pose = &mut state.world_from_cam[v];
            rigid_step(s, &mut pose.rotation, &mut pose.translation);
            state.focal_px[v] *= (-LR_LOG_FOCAL * s[6]).exp();
        }
        for e in 0..pairs {
            let s = &pair_step[7 * e..7 * e + 7];
            let sim = &mut state.world_from_pair[e];
            rigid_step(s, &mut sim.rotation, &mut sim.translation);
            if settings.free_scale {
                sim.scale *= (-LR_LOG_SCALE * s[6]).exp();
            }
        }
        if settings.free_scale {
            let log_mean = state
                .world_from_pair
                .iter()
                .map(|s| s.scale.ln())
                .sum::<f64>()
                / pairs.max(1) as f64;
            let g = log_mean.exp();
            for s in &mut state.world_from_pair {
                s.scale /= g;
                s.translation /= g;
            }
            for pose in &mut state.world_from_cam {
                pose.translation /= g;
            }
            for d in depths.iter_mut().flatten() {
                *d /= g;
            }
        }
    }
    (state, loss)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn random_vec(rng: &mut StdRng, scale: f64) -> DVec3 {
        DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * scale
    }

    /// Loss of `state` at fixed `depths` (targets recomputed from the similarities).
    fn loss_at(
        offsets: &[Vec<(f64, f64)>],
        sides: &[Side],
        state: &Cameras,
        depths: &[Vec<f64>],
    ) -> f64 {
        evaluate(
            offsets,
            sides,
            state,
            &mapped_targets(sides, state),
            depths,
            1e-3,
        )
        .loss
    }

    #[test]
    fn analytic_gradients_match_central_differences() {
        let mut rng = StdRng::seed_from_u64(7);
        let samples = 40;
        let offsets: Vec<Vec<(f64, f64)>> = (0..2)
            .map(|_| {
                (0..samples)
                    .map(|_| {
                        (
                            rng.random_range(-200.0..200.0),
                            rng.random_range(-120.0..120.0),
                        )
                    })
                    .collect()
            })
            .collect();
        let depths: Vec<Vec<f64>> = (0..2)
            .map(|_| (0..samples).map(|_| rng.random_range(2.0..5.0)).collect())
            .collect();
        let points: Vec<Vec<DVec3>> = (0..4)
            .map(|_| {
                (0..samples)
                    .map(|_| random_vec(&mut rng, 3.0) + DVec3::Z * 4.0)
                    .collect()
            })
            .collect();
        let weights: Vec<Vec<f64>> = (0..4)
            .map(|_| {
                (0..samples)
                    .map(|s| {
                        if s % 7 == 0 {
                            0.0
                        } else {
                            rng.random_range(0.1..2.0)
                        }
                    })
                    .collect()
            })
            .collect();
        let sides: Vec<Side> = [(0, 0), (0, 1), (1, 1), (1, 0)]
            .iter()
            .enumerate()
            .map(|(k, &(pair, view))| Side {
                pair,
                view,
                points: &points[k],
                weights: &weights[k],
            })
            .collect();
        let state = Cameras {
            world_from_cam: (0..2)
                .map(|_| {
                    Pose::new(
                        exp_rotation(random_vec(&mut rng, 0.5)),
                        random_vec(&mut rng, 1.0),
                    )
                })
                .collect(),
            focal_px: vec![310.0, 280.0],
            world_from_pair: (0..2)
                .map(|_| Sim3 {
                    scale: rng.random_range(0.7..1.4),
                    rotation: exp_rotation(random_vec(&mut rng, 0.5)),
                    translation: random_vec(&mut rng, 1.0),
                })
                .collect(),
        };
        let targets = mapped_targets(&sides, &state);
        let analytic = evaluate(&offsets, &sides, &state, &targets, &depths, 1e-3);
        let h = 1e-6;
        let check = |numeric: f64, exact: f64, what: &str| {
            let tolerance = 1e-5 * (1.0 + exact.abs());
            assert!(
                (numeric - exact).abs() < tolerance,
                "{what}: numeric {numeric}, analytic {exact}"
            );
        };
        // Each of the 7 parameters of each camera (is_pair false) and pair, moved by ±h.
        let apply = |s: &mut Cameras, is_pair: bool, index: usize, step: [f64; 7]| {
            let turn = exp_rotation(DVec3::new(step[0], step[1], step[2]));
            let shift = DVec3::new(step[3], step[4], step[5]);
            if is_pair {
                let sim = &mut s.world_from_pair[index];
                sim.rotation = turn * sim.rotation;
                sim.translation += shift;
                sim.scale *= step[6].exp();
            } else {
                let pose = &mut s.world_from_cam[index];
                pose.rotation = turn * pose.rotation;
                pose.translation += shift;
                s.focal_px[index] *= step[6].exp();
            }
        };
        for (is_pair, grads) in [(false, &analytic.camera), (true, &analytic.pair)] {
            for (index, g) in grads.iter().enumerate() {
                let exact = [
                    g.rotation.x,
                    g.rotation.y,
                    g.rotation.z,
                    g.translation.x,
                    g.translation.y,
                    g.translation.z,
                    g.log,
                ];
                for axis in 0..7 {
                    let moved = |sign: f64| {
                        let mut s = state.clone();
                        let mut step = [0.0; 7];
                        step[axis] = sign * h;
                        apply(&mut s, is_pair, index, step);
                        loss_at(&offsets, &sides, &s, &depths)
                    };
                    let numeric = (moved(1.0) - moved(-1.0)) / (2.0 * h);
                    let what = if is_pair { "pair" } else { "camera" };
                    check(
                        numeric,
                        exact[axis],
                        &format!("{what} {index} parameter {axis}"),
                    );
                }
            }
        }
    }

    #[test]
    fn the_depth_solve_puts_points_on_the_rays_nearest_their_targets() {
        // One view at the origin looking down +z, one side whose targets lie on the rays
        // at known depths: the solve returns exactly those depths.
        let offsets = [vec![(0.0, 0.0), (100.0, -50.0), (-30.0, 80.0)]];
        let truth = [2.0, 3.5, 5.0];
        let focal = 200.0;
        let points: Vec<DVec3> = offsets[0]
            .iter()
            .zip(truth)
            .map(|(&(du, dv), d)| DVec3::new(du / focal, dv / focal, 1.0) * d)
            .collect();
        let weights = vec![1.0; 3];
        let side = Side {
            pair: 0,
            view: 0,
            points: &points,
            weights: &weights,
        };
        let state = Cameras {
            world_from_cam: vec![Pose::new(DMat3::IDENTITY, DVec3::ZERO)],
            focal_px: vec![focal],
            world_from_pair: vec![Sim3::IDENTITY],
        };
        let reweight = vec![1.0; 3];
        let depths = solve_depths(
            0,
            &offsets[0],
            &[&side],
            &[&points],
            &[&reweight],
            &state,
            &[1.0; 3],
        );
        for (d, t) in depths.iter().zip(truth) {
            assert!((d - t).abs() < 1e-12, "{d} against {t}");
        }
    }
}
