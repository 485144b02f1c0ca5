use glam::{DMat3, DVec3};
use nalgebra::Matrix3;

use super::Sim3;
use crate::{Error, Result};

/// Weighted Procrustes (Umeyama): the similarity (or, with `with_scale = false`, the
/// rigid transform) minimising `Σ wᵢ ‖dstᵢ − (s R srcᵢ + t)‖²`. Needs at least three
/// non-collinear points with positive weight.
pub fn weighted_procrustes(
    src: &[DVec3],
    dst: &[DVec3],
    weights: &[f64],
    with_scale: bool,
) -> Result<Sim3> {
    if src.len() != dst.len() || src.len() != weights.len() {
        return Err(Error::Invalid(format!(
            "Procrustes: {} source points, {} target points and {} weights must match",
            src.len(),
            dst.len(),
            weights.len()
        )));
    }
    let valid = |i: usize| {
        weights[i].is_finite() && weights[i] > 0.0 && src[i].is_finite() && dst[i].is_finite()
    };
    let total: f64 = (0..src.len())
        .filter(|&i| valid(i))
        .map(|i| weights[i])
        .sum();
    if total <= 0.0 {
        return Err(Error::Degenerate(
            "Procrustes: no point with a positive finite weight".into(),
        ));
    }
    let (mut mean_src, mut mean_dst) = (DVec3::ZERO, DVec3::ZERO);
    for i in (0..src.len()).filter(|&i| valid(i)) {
        mean_src += src[i] * weights[i];
        mean_dst += dst[i] * weights[i];
    }
    mean_src /= total;
    mean_dst /= total;
    let mut covariance = Matrix3::<f64>::zeros();
    let mut variance_src = 0.0;
    for i in (0..src.len()).filter(|&i| valid(i)) {
        let a = src[i] - mean_src;
        let b = dst[i] - mean_dst;
        covariance += nalgebra::Vector3::new(b.x, b.y, b.z)
            * nalgebra::Vector3::new(a.x, a.y, a.z).transpose()
            * weights[i];
        variance_src += a.length_squared() * weights[i];
    }
    covariance /= total;
    variance_src /= total;
    if variance_src <= 1e-18 {
        return Err(Error::Degenerate(
            "Procrustes: the source points are all the same".into(),
        ));
    }
    let svd = covariance.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(Error::Degenerate("Procrustes: SVD did not converge".into()));
    };
    let mut singular = svd.singular_values;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| singular[b].total_cmp(&singular[a]));
    if singular[order[1]] <= 1e-12 * singular[order[0]].max(1e-300) {
        return Err(Error::Degenerate(
            "Procrustes: the points are collinear; rotation is not determined".into(),
        ));
    }
    let mut correction = Matrix3::<f64>::identity();
    if (u * v_t).determinant() < 0.0 {
        // Flip the axis of the smallest singular value to get a proper rotation.
        correction[(order[2], order[2])] = -1.0;
        singular[order[2]] = -singular[order[2]];
    }
    let rotation = u * correction * v_t;
    let scale = if with_scale {
        singular.sum() / variance_src
    } else {
        1.0
    };
    let rotation = DMat3::from_cols_array(&[
        rotation[(0, 0)],
        rotation[(1, 0)],
        rotation[(2, 0)],
        rotation[(0, 1)],
        rotation[(1, 1)],
        rotation[(2, 1)],
        rotation[(0, 2)],
        rotation[(1, 2)],
        rotation[(2, 2)],
    ]);
    let translation = mean_dst - rotation * mean_src * scale;
    Ok(Sim3 {
        scale,
        rotation,
        translation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_similarity() {
        let truth = Sim3 {
            scale: 2.5,
            rotation: DMat3::from_rotation_y(0.7) * DMat3::from_rotation_x(-0.2),
            translation: DVec3::new(1.0, 2.0, -3.0),
        };
        let src: Vec<DVec3> = (0..20)
            .map(|i| {
                let f = i as f64;
                DVec3::new(f.sin(), (f * 0.7).cos(), f * 0.1)
            })
            .collect();
        let dst: Vec<DVec3> = src.iter().map(|p| truth.transform_point(*p)).collect();
        let fit = weighted_procrustes(&src, &dst, &vec![1.0; src.len()], true).unwrap();
        assert!((fit.scale - 2.5).abs() < 1e-9);
        assert!((fit.translation - truth.translation).length() < 1e-9);
        let rigid = weighted_procrustes(&src, &dst, &vec![1.0; src.len()], false).unwrap();
        assert_eq!(rigid.scale, 1.0);
        assert!(rigid.rotation.determinant() > 0.999);
        // A point with zero weight does not count, even if it is wrong.
        let mut bad_dst = dst.clone();
        bad_dst[0] = DVec3::splat(100.0);
        let mut weights = vec![1.0; src.len()];
        weights[0] = 0.0;
        let fit = weighted_procrustes(&src, &bad_dst, &weights, true).unwrap();
        assert!((fit.scale - 2.5).abs() < 1e-9);
    }

    #[test]
    fn reflection_is_never_returned() {
        let src = vec![DVec3::X, DVec3::Y, DVec3::Z, DVec3::ZERO];
        let dst: Vec<DVec3> = src.iter().map(|p| DVec3::new(-p.x, p.y, p.z)).collect();
        let fit = weighted_procrustes(&src, &dst, &[1.0; 4], true).unwrap();
        assert!(fit.rotation.determinant() > 0.999);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let same = vec![DVec3::ONE; 5];
        assert!(weighted_procrustes(&same, &same, &[1.0; 5], true).is_err());
        let line: Vec<DVec3> = (0..5).map(|i| DVec3::X * i as f64).collect();
        assert!(weighted_procrustes(&line, &line, &[1.0; 5], true).is_err());
        assert!(weighted_procrustes(&line, &line[..4], &[1.0; 5], true).is_err());
    }
}
