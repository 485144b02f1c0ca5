//! The global alignment's starting point for many photos: every view's similarity to the
//! world from the pairs' relative similarities, solved over the whole pair graph at once
//! (rotation averaging, then the log-scales and the camera centres by sparse least
//! squares), instead of being chained along a spanning tree.
//!
//! Chaining along DUSt3R's maximum spanning tree adds the errors of every pair on the way
//! from the root; on a sparse graph of 200 photos that path is tens of pairs long, and the
//! alternation, which moves information one pair per round, needs hundreds of rounds to
//! undo it (3.2° of mean relative rotation error after its 40 rounds, 2.0° after 200, on
//! the realistic oracle's pairs of 200 photos). Here each view's start is a weighted
//! average over all its pairs, solved to convergence in milliseconds.
//!
//! Frames: a view's *node frame* is the pair frame of its reference pair (the most
//! confident pair it leads), in which X^{v,v} is its own-frame pointmap. For a pair
//! e = (i, j), `A_e` maps e's frame to i's node frame (X^{i,e} onto X^{i,i}, same pixels)
//! and `B_e` maps it to j's node frame (X^{j,e} onto X^{j,j}), so `M_e = A_e ∘ B_e⁻¹` maps
//! j's node frame into i's. The unknowns are `world_from_node_v = (σ_v, R_v, c_v)` with
//! `T_j = T_i ∘ M_e` for every pair.

use std::collections::VecDeque;

use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

use crate::geom::{Sim3, weighted_procrustes};

/// Sweeps of the rotation averaging at most; it stops earlier once no rotation moves by
/// more than [`ROTATION_TOLERANCE_RAD`].
const ROTATION_SWEEPS: usize = 2000;
/// Rotation change (radians) below which the averaging has converged.
const ROTATION_TOLERANCE_RAD: f64 = 1e-9;
/// Conjugate-gradient iterations at most per linear solve (scales, each centre axis).
const CG_ITERATIONS: usize = 2000;

/// One pair's relative similarity between its views' node frames.
struct Relative {
    first: usize,
    second: usize,
    /// Maps the second view's node frame into the first's.
    first_from_second: Sim3,
    weight: f64,
}

fn inverse(s: &Sim3) -> Sim3 {
    let rotation = s.rotation.transpose();
    Sim3 {
        scale: 1.0 / s.scale,
        rotation,
        translation: -(rotation * s.translation) / s.scale,
    }
}

fn compose(a: &Sim3, b: &Sim3) -> Sim3 {
    Sim3 {
        scale: a.scale * b.scale,
        rotation: a.rotation * b.rotation,
        translation: a.rotation * b.translation * a.scale + a.translation,
    }
}

/// A pair of the sampled alignment as this module sees it: its views, its score, and per
/// side the sampled points (pair frame) with their weights.
pub(super) struct PairView<'a> {
    pub first: usize,
    pub second: usize,
    pub score: f64,
    pub sides: [(&'a [DVec3], &'a [f64]); 2],
}

/// Each view's starting world points on its sample grid (its reference pair's own-frame
/// points moved by the solved `world_from_node`), or `None` when some view leads no pair
/// or a relative similarity cannot be fitted (the caller then chains along its tree).
/// `with_scale`: arbitrary-scale pairs (similarities) rather than metric ones (rigid).
pub(super) fn initial_world_points(
    pairs: &[PairView],
    view_count: usize,
    with_scale: bool,
) -> Option<Vec<Vec<DVec3>>> {
    // Reference pair of each view: the most confident pair it leads.
    let mut reference: Vec<Option<usize>> = vec![None; view_count];
    for (e, p) in pairs.iter().enumerate() {
        let slot = &mut reference[p.first];
        if slot.is_none_or(|r| p.score > pairs[r].score) {
            *slot = Some(e);
        }
    }
    let reference: Vec<usize> = reference.into_iter().collect::<Option<_>>()?;
    // `side` of pair `e` onto view `v`'s own-frame points (same pixels).
    let to_node = |e: usize, side: usize, v: usize| -> Option<Sim3> {
        let (src, src_w) = pairs[e].sides[side];
        let (dst, dst_w) = pairs[reference[v]].sides[0];
        if src.len() != dst.len() {
            return None;
        }
        let weights: Vec<f64> = src_w.iter().zip(dst_w).map(|(a, b)| a.min(*b)).collect();
        weighted_procrustes(src, dst, &weights, with_scale).ok()
    };
    let relatives: Vec<Relative> = pairs
        .par_iter()
        .enumerate()
        .map(|(e, p)| {
            let a = to_node(e, 0, p.first)?;
            let b = to_node(e, 1, p.second)?;
            Some(Relative {
                first: p.first,
                second: p.second,
                first_from_second: compose(&a, &inverse(&b)),
                weight: p.score.max(1e-9),
            })
        })
        .collect::<Option<_>>()?;
    let rotations = average_rotations(&relatives, view_count)?;
    let log_scales = if with_scale {
        // log σ_j − log σ_i = log σ_e.
        let rows: Vec<(usize, usize, f64, f64)> = relatives
            .iter()
            .map(|r| {
                (
                    r.first,
                    r.second,
                    r.weight,
                    r.first_from_second.scale.max(1e-12).ln(),
                )
            })
            .collect();
        solve_differences(&rows, view_count)
    } else {
        vec![0.0; view_count]
    };
    // c_j − c_i = σ_i R_i t_e, one axis at a time.
    let mut centres = vec![DVec3::ZERO; view_count];
    for axis in 0..3 {
        let rows: Vec<(usize, usize, f64, f64)> = relatives
            .iter()
            .map(|r| {
                let step = rotations[r.first]
                    * r.first_from_second.translation
                    * log_scales[r.first].exp();
                (r.first, r.second, r.weight, step[axis])
            })
            .collect();
        for (c, x) in centres.iter_mut().zip(solve_differences(&rows, view_count)) {
            c[axis] = x;
        }
    }
    Some(
        (0..view_count)
            .map(|v| {
                let (scale, rotation, centre) = (log_scales[v].exp(), rotations[v], centres[v]);
                pairs[reference[v]].sides[0]
                    .0
                    .iter()
                    .map(|&x| rotation * x * scale + centre)
                    .collect()
            })
            .collect(),
    )
}

/// Rotations `R_v` (node frame to world) with `R_j ≈ R_i R_e` for every pair, up to one
/// global rotation (the best-connected view's is the identity): started along a
/// breadth-first tree from that view, then weighted quaternion means swept until no
/// rotation moves.
fn average_rotations(relatives: &[Relative], view_count: usize) -> Option<Vec<DMat3>> {
    // Per view: (neighbour, rotation mapping the neighbour's R to this view's, weight).
    let mut links: Vec<Vec<(usize, DQuat, f64)>> = vec![Vec::new(); view_count];
    for r in relatives {
        let q = DQuat::from_mat3(&r.first_from_second.rotation).normalize();
        // R_second = R_first · q  and  R_first = R_second · q⁻¹.
        links[r.second].push((r.first, q, r.weight));
        links[r.first].push((r.second, q.conjugate(), r.weight));
    }
    let strength = |v: usize| links[v].iter().map(|l| l.2).sum::<f64>();
    let root = (0..view_count).max_by(|&a, &b| strength(a).total_cmp(&strength(b)))?;
    let mut rotation: Vec<Option<DQuat>> = vec![None; view_count];
    rotation[root] = Some(DQuat::IDENTITY);
    let mut queue = VecDeque::from([root]);
    while let Some(v) = queue.pop_front() {
        let Some(qv) = rotation[v] else { continue };
        // Neighbours hung from v by its strongest link to them.
        let mut best: Vec<(usize, DQuat, f64)> = Vec::new();
        for &(n, _, _) in &links[v] {
            if rotation[n].is_some() || best.iter().any(|b| b.0 == n) {
                continue;
            }
            if let Some(&(_, q, w)) = links[n]
                .iter()
                .filter(|l| l.0 == v)
                .max_by(|a, b| a.2.total_cmp(&b.2))
            {
                best.push((n, q, w));
            }
        }
        for (n, q, _) in best {
            rotation[n] = Some((qv * q).normalize());
            queue.push_back(n);
        }
    }
    let mut rotation: Vec<DQuat> = rotation.into_iter().collect::<Option<_>>()?;
    for _ in 0..ROTATION_SWEEPS {
        let mut moved: f64 = 0.0;
        for v in 0..view_count {
            if v == root {
                continue;
            }
            let current = rotation[v];
            let mut sum = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
            for &(n, q, w) in &links[v] {
                let mut estimate = rotation[n] * q;
                if estimate.dot(current) < 0.0 {
                    estimate = -estimate;
                }
                sum += estimate * w;
            }
            if sum.length_squared() > 0.0 {
                let next = sum.normalize();
                moved = moved.max(next.angle_between(current));
                rotation[v] = next;
            }
        }
        if moved < ROTATION_TOLERANCE_RAD {
            break;
        }
    }
    Some(rotation.into_iter().map(DMat3::from_quat).collect())
}

/// The weighted least-squares solution of `x_j − x_i = d` over rows `(i, j, weight, d)`,
/// with the mean of `x` at zero (the graph Laplacian's null space), by conjugate gradients.
fn solve_differences(rows: &[(usize, usize, f64, f64)], n: usize) -> Vec<f64> {
    // Normal equations L x = b, L the weighted Laplacian.
    let mut b = vec![0.0; n];
    for &(i, j, w, d) in rows {
        b[j] += w * d;
        b[i] -= w * d;
    }
    let laplacian = |x: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; n];
        for &(i, j, w, _) in rows {
            let r = w * (x[j] - x[i]);
            out[j] += r;
            out[i] -= r;
        }
        out
    };
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
    let mut x = vec![0.0; n];
    let mut r = b.clone();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    let tolerance = 1e-24 * dot(&b, &b).max(1e-300);
    for _ in 0..CG_ITERATIONS {
        if rr <= tolerance {
            break;
        }
        let lp = laplacian(&p);
        let denominator = dot(&p, &lp);
        if denominator <= 0.0 {
            break;
        }
        let alpha = rr / denominator;
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * lp[k];
        }
        let next = dot(&r, &r);
        let beta = next / rr;
        rr = next;
        for k in 0..n {
            p[k] = r[k] + beta * p[k];
        }
    }
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    x.iter().map(|v| v - mean).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_on_a_chain_and_a_cycle_are_solved_exactly() {
        // x = [0, 1, 3, 6] up to a constant, from consistent differences with a loop.
        let rows = [
            (0, 1, 1.0, 1.0),
            (1, 2, 2.0, 2.0),
            (2, 3, 1.0, 3.0),
            (0, 3, 0.5, 6.0),
        ];
        let x = solve_differences(&rows, 4);
        for (i, expected) in [0.0, 1.0, 3.0, 6.0].into_iter().enumerate() {
            assert!((x[i] - x[0] - expected).abs() < 1e-9, "{x:?}");
        }
        assert!(x.iter().sum::<f64>().abs() < 1e-9);
    }

    #[test]
    fn rotations_from_consistent_relatives_come_back_up_to_one_rotation() {
        let truth: Vec<DMat3> = (0..6)
            .map(|k| {
                DMat3::from_axis_angle(DVec3::new(1.0, 2.0, k as f64).normalize(), 0.3 * k as f64)
            })
            .collect();
        let mut relatives = Vec::new();
        for (i, j) in [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 0), (1, 4)] {
            relatives.push(Relative {
                first: i,
                second: j,
                first_from_second: Sim3 {
                    scale: 1.0,
                    rotation: truth[i].transpose() * truth[j],
                    translation: DVec3::ZERO,
                },
                weight: 1.0,
            });
        }
        let solved = average_rotations(&relatives, 6).unwrap();
        // R_v = G · truth_v for one G.
        let g = solved[0] * truth[0].transpose();
        for v in 0..6 {
            let difference = (g * truth[v]).transpose() * solved[v];
            let angle = DQuat::from_mat3(&difference).angle_between(DQuat::IDENTITY);
            assert!(angle < 1e-6, "view {v}: {angle}");
        }
    }
}
