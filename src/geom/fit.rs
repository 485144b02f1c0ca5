use glam::DVec3;
use nalgebra::{Matrix3, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::Plane;
use crate::{Error, Result};

/// Weighted centroid and scatter matrix (second moments about the centroid, divided by
/// `total`, the sum of the usable weights); non-positive or non-finite weights are skipped.
fn weighted_scatter(points: &[DVec3], weights: &[f64], total: f64) -> (DVec3, Matrix3<f64>) {
    let usable = |w: f64| w.is_finite() && w > 0.0;
    let mut centroid = DVec3::ZERO;
    for (p, &w) in points.iter().zip(weights) {
        if usable(w) {
            centroid += *p * w;
        }
    }
    centroid /= total;
    // Second moments about the centroid, accumulated as scalars.
    let (mut xx, mut xy, mut xz, mut yy, mut yz, mut zz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, &w) in points.iter().zip(weights) {
        if usable(w) {
            let d = *p - centroid;
            xx += w * d.x * d.x;
            xy += w * d.x * d.y;
            xz += w * d.x * d.z;
            yy += w * d.y * d.y;
            yz += w * d.y * d.z;
            zz += w * d.z * d.z;
        }
    }
    (
        centroid,
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) / total,
    )
}

/// Standard deviation of `points` along their narrower in-plane axis: the square root of
/// the middle eigenvalue of their scatter (0 for fewer than 3 points).
pub fn in_plane_spread(points: &[DVec3]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    let (_, scatter) = weighted_scatter(points, &vec![1.0; points.len()], points.len() as f64);
    let mut eigen: Vec<f64> = SymmetricEigen::new(scatter)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eigen.sort_by(f64::total_cmp);
    eigen[1].max(0.0).sqrt()
}

fn check_fit_input(points: &[DVec3], weights: &[f64]) -> Result<()> {
    if points.len() != weights.len() {
        return Err(Error::Invalid(format!(
            "plane fit: {} points but {} weights",
            points.len(),
            weights.len()
        )));
    }
    if points.len() < 3 {
        return Err(Error::Degenerate(format!(
            "plane fit needs at least 3 points, got {}",
            points.len()
        )));
    }
    Ok(())
}

/// Weighted least-squares plane through `points` (total least squares: the normal is the
/// eigenvector of the weighted scatter matrix with the smallest eigenvalue). Returns the
/// plane (normal sign arbitrary; orient it with [`Plane::oriented_towards`]) and the
/// weighted RMS point-to-plane residual, in the points' unit.
pub fn fit_plane_weighted(points: &[DVec3], weights: &[f64]) -> Result<(Plane, f64)> {
    check_fit_input(points, weights)?;
    let total: f64 = weights.iter().filter(|w| w.is_finite() && **w > 0.0).sum();
    if total <= 0.0 || !total.is_finite() {
        return Err(Error::Degenerate(
            "plane fit: all weights are zero, negative or not finite".into(),
        ));
    }
    let (centroid, scatter) = weighted_scatter(points, weights, total);
    if scatter.iter().any(|v| !v.is_finite()) {
        return Err(Error::Degenerate(
            "plane fit: a point is NaN or infinite".into(),
        ));
    }
    let eigen = SymmetricEigen::new(scatter);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let (smallest, middle) = (order[0], order[1]);
    if eigen.eigenvalues[middle] <= 1e-18 {
        return Err(Error::Degenerate(
            "plane fit: the points are (nearly) collinear or identical".into(),
        ));
    }
    let column = eigen.eigenvectors.column(smallest);
    let plane = Plane::from_point_normal(centroid, DVec3::new(column[0], column[1], column[2]))?;
    Ok((plane, eigen.eigenvalues[smallest].max(0.0).sqrt()))
}

/// At most this many points (a fixed-stride subsample) enter each IRLS step.
const IRLS_MAX_POINTS: usize = 8_000;

/// Settings of [`fit_plane_robust`].
#[derive(Clone, Copy, Debug)]
pub struct RobustPlaneOptions {
    /// A point is an inlier when its distance to the plane is below this (points' unit).
    pub inlier_threshold: f64,
    /// RANSAC hypotheses tried before refinement.
    pub ransac_iterations: usize,
    /// At most this many points (a fixed-stride subsample) score each hypothesis.
    pub ransac_max_points: usize,
    /// Iteratively reweighted least-squares steps (Tukey biweight) after RANSAC.
    pub irls_iterations: usize,
    /// Seed of the hypothesis sampler (results are deterministic per seed).
    pub seed: u64,
}

impl Default for RobustPlaneOptions {
    fn default() -> Self {
        RobustPlaneOptions {
            inlier_threshold: 0.05,
            ransac_iterations: 200,
            ransac_max_points: 2000,
            irls_iterations: 10,
            seed: 0,
        }
    }
}

/// Outcome of [`fit_plane_robust`].
#[derive(Clone, Debug)]
pub struct RobustPlaneFit {
    /// The refined plane (normal sign arbitrary).
    pub plane: Plane,
    /// Per input point: within `inlier_threshold` of the final plane.
    pub inliers: Vec<bool>,
    /// Number of `true` entries in `inliers`.
    pub inlier_count: usize,
    /// RMS distance of the inliers to the plane.
    pub inlier_rms: f64,
}

/// Robust confidence-weighted plane fit: RANSAC over 3-point hypotheses scored by the
/// summed weight of their inliers (stopping adaptively once an all-inlier draw is 99.9 %
/// likely), then IRLS with Tukey's biweight (cut-off at 2× the inlier threshold) on up to
/// 8 000 points; inliers are then classified over all points. `weights` are per-point confidences (≥ 0).
pub fn fit_plane_robust(
    points: &[DVec3],
    weights: &[f64],
    options: &RobustPlaneOptions,
) -> Result<RobustPlaneFit> {
    check_fit_input(points, weights)?;
    if options.inlier_threshold.is_nan() || options.inlier_threshold <= 0.0 {
        return Err(Error::Invalid(format!(
            "plane fit: inlier threshold must be positive, got {}",
            options.inlier_threshold
        )));
    }
    let threshold = options.inlier_threshold;
    let stride = (points.len() / options.ransac_max_points.max(1)).max(1);
    let score = |plane: &Plane| -> f64 {
        points
            .iter()
            .zip(weights)
            .step_by(stride)
            .filter(|(p, _)| plane.signed_distance(**p).abs() < threshold)
            .map(|(_, w)| w.max(0.0))
            .sum()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut best: Option<(f64, Plane)> = None;
    let total_weight: f64 = weights.iter().step_by(stride).map(|w| w.max(0.0)).sum();
    let mut needed = options.ransac_iterations;
    let mut iteration = 0;
    while iteration < needed.min(options.ransac_iterations) {
        iteration += 1;
        let a = points[rng.random_range(0..points.len())];
        let b = points[rng.random_range(0..points.len())];
        let c = points[rng.random_range(0..points.len())];
        let normal = (b - a).cross(c - a);
        if normal.length_squared() < 1e-18 {
            continue;
        }
        let Ok(plane) = Plane::from_point_normal(a, normal) else {
            continue;
        };
        let s = score(&plane);
        if best.is_none_or(|(b, _)| s > b) {
            best = Some((s, plane));
            // Adaptive stop: enough hypotheses to draw an all-inlier triple with
            // probability 0.999 at the best inlier fraction so far (at least 16).
            let fraction = (s / total_weight.max(1e-300)).clamp(1e-6, 1.0 - 1e-12);
            let n = ((1.0f64 - 0.999).ln() / (1.0 - fraction.powi(3)).ln()).ceil();
            needed = (n as usize).max(16);
        }
    }
    let mut plane = match best {
        Some((_, plane)) => plane,
        None => fit_plane_weighted(points, weights)?.0,
    };
    let cutoff = 2.0 * threshold;
    // IRLS on a fixed-stride subsample of at most IRLS_MAX_POINTS points.
    let irls_stride = (points.len() / IRLS_MAX_POINTS).max(1);
    let sample: Vec<DVec3> = points.iter().step_by(irls_stride).copied().collect();
    let sample_weights: Vec<f64> = weights.iter().step_by(irls_stride).copied().collect();
    let mut irls_weights = vec![0.0; sample.len()];
    for _ in 0..options.irls_iterations {
        for ((w_out, p), &w) in irls_weights.iter_mut().zip(&sample).zip(&sample_weights) {
            let r = plane.signed_distance(*p) / cutoff;
            *w_out = if r.abs() < 1.0 {
                w.max(0.0) * (1.0 - r * r).powi(2)
            } else {
                0.0
            };
        }
        let Ok((refined, _)) = fit_plane_weighted(&sample, &irls_weights) else {
            break;
        };
        let refined = if refined.normal.dot(plane.normal) < 0.0 {
            refined.flipped()
        } else {
            refined
        };
        let change =
            (refined.normal - plane.normal).length() + (refined.offset - plane.offset).abs();
        plane = refined;
        if change < 1e-8 {
            break;
        }
    }
    let inliers: Vec<bool> = points
        .iter()
        .map(|p| plane.signed_distance(*p).abs() < threshold)
        .collect();
    let inlier_count = inliers.iter().filter(|&&i| i).count();
    let sum_sq: f64 = points
        .iter()
        .zip(&inliers)
        .filter(|(_, i)| **i)
        .map(|(p, _)| plane.signed_distance(*p).powi(2))
        .sum();
    let inlier_rms = if inlier_count > 0 {
        (sum_sq / inlier_count as f64).sqrt()
    } else {
        f64::INFINITY
    };
    Ok(RobustPlaneFit {
        plane,
        inliers,
        inlier_count,
        inlier_rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy_wall(n: usize, outliers: usize) -> Vec<DVec3> {
        // Plane x = 2 with ±1 cm noise, plus gross outliers.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut points: Vec<DVec3> = (0..n)
            .map(|_| {
                DVec3::new(
                    2.0 + rng.random_range(-0.01..0.01),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.5..3.0),
                )
            })
            .collect();
        for _ in 0..outliers {
            points.push(DVec3::new(
                rng.random_range(-1.0..1.5),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.5..3.0),
            ));
        }
        points
    }

    #[test]
    fn weighted_fit_recovers_plane() {
        let points = noisy_wall(500, 0);
        let (plane, rms) = fit_plane_weighted(&points, &vec![1.0; points.len()]).unwrap();
        let plane = plane.oriented_towards(DVec3::ZERO);
        assert!((plane.normal - DVec3::NEG_X).length() < 0.01);
        assert!((plane.offset - 2.0).abs() < 0.01);
        assert!(rms < 0.01);
    }

    #[test]
    #[ignore = "known shortfall: counting inliers keeps the plane across the strip; MSAC \
                scoring fixes it but lost planes on the peer rooms (docs/evaluation.md)"]
    fn a_strip_narrower_than_the_threshold_keeps_its_own_plane() {
        // A far wall (z = 7) seen as a tall strip 0.34 wide, narrower than the 0.24
        // threshold either side of a plane across it, with 4 % of points from a nearer
        // parallel wall (z = 4.35) along its left edge, as a mask bleeding over an
        // occlusion edge gives: counting inliers prefers the plane across the strip,
        // which holds every point; the wall's own plane must win.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut points: Vec<DVec3> = (0..9600)
            .map(|_| {
                let (u, v) = (rng.random_range(0.063..0.111), rng.random_range(-0.3..0.3));
                DVec3::new(u * 7.0, v * 7.0, 7.0)
            })
            .collect();
        points.extend((0..400).map(|_| {
            let (u, v) = (
                rng.random_range(0.0575..0.0605),
                rng.random_range(-0.3..0.3),
            );
            DVec3::new(u * 4.35, v * 4.35, 4.35)
        }));
        let weights = vec![1.0; points.len()];
        let options = RobustPlaneOptions {
            inlier_threshold: 0.24,
            ..RobustPlaneOptions::default()
        };
        let fit = fit_plane_robust(&points, &weights, &options).unwrap();
        let plane = fit.plane.oriented_towards(DVec3::ZERO);
        assert!((plane.normal - DVec3::NEG_Z).length() < 1e-6, "{plane:?}");
        assert!((plane.offset - 7.0).abs() < 1e-6, "{plane:?}");
        assert_eq!(fit.inlier_count, 9600);
    }

    #[test]
    fn robust_fit_ignores_outliers() {
        let points = noisy_wall(800, 400);
        let weights = vec![1.0; points.len()];
        let fit = fit_plane_robust(&points, &weights, &RobustPlaneOptions::default()).unwrap();
        let plane = fit.plane.oriented_towards(DVec3::ZERO);
        assert!(plane.normal.dot(DVec3::NEG_X) > 0.9999, "{plane:?}");
        assert!((plane.offset - 2.0).abs() < 0.005);
        assert!(fit.inlier_count >= 800);
        // The plain least-squares fit is pulled off by the same outliers.
        let (ls, _) = fit_plane_weighted(&points, &weights).unwrap();
        assert!((ls.oriented_towards(DVec3::ZERO).offset - 2.0).abs() > 0.05);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let line: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        assert!(fit_plane_weighted(&line, &[1.0; 10]).is_err());
        assert!(fit_plane_weighted(&line[..2], &[1.0; 2]).is_err());
        assert!(fit_plane_weighted(&line, &[0.0; 10]).is_err());
        assert!(fit_plane_weighted(&line, &[1.0; 3]).is_err());
    }
}
