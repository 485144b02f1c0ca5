//! Reprojection metrics of one view (re-IoU, re-PE, re-EE, re-RMSE): the layout drawn
//! with the run's camera against the ground-truth labels and depths (see the module
//! comment of [`crate::eval`]).

use super::ViewMetrics;
use crate::geom::{Intrinsics, Pose};
use crate::infer::oracle::OracleView;
use crate::layout::ray_cast::ray_cast_layout;
use crate::model::{Layout, NO_PLANE};

/// Exact squared Euclidean distance transform (Felzenszwalb–Huttenlocher) of a binary
/// image: squared distance of every pixel to the nearest `true` pixel.
pub(super) fn distance_transform(features: &[bool], width: usize, height: usize) -> Vec<f64> {
    // "Infinity" small enough that squared pixel indices still add exactly to it.
    let big = 1e12;
    let mut grid: Vec<f64> = features
        .iter()
        .map(|&f| if f { 0.0 } else { big })
        .collect();
    let transform_1d = |values: &mut [f64]| {
        let n = values.len();
        if n == 0 {
            return;
        }
        let f: Vec<f64> = values.to_vec();
        let mut v = vec![0usize; n];
        let mut z = vec![0.0f64; n + 1];
        let intersect = |q: usize, p: usize| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
        };
        let mut k = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        for q in 1..n {
            let mut s = intersect(q, v[k]);
            while s <= z[k] {
                k -= 1;
                s = intersect(q, v[k]);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for (q, out) in values.iter_mut().enumerate() {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            let d = q as f64 - v[k] as f64;
            *out = d * d + f[v[k]];
        }
    };
    let mut column = vec![0.0; height];
    for x in 0..width {
        for y in 0..height {
            column[y] = grid[y * width + x];
        }
        transform_1d(&mut column);
        for y in 0..height {
            grid[y * width + x] = column[y];
        }
    }
    for y in 0..height {
        transform_1d(&mut grid[y * width..(y + 1) * width]);
    }
    grid
}

fn edges(labels: &[u16], width: usize, height: usize) -> Vec<bool> {
    let mut e = vec![false; labels.len()];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if (x + 1 < width && labels[i + 1] != labels[i])
                || (y + 1 < height && labels[i + width] != labels[i])
            {
                e[i] = true;
            }
        }
    }
    e
}

/// Reprojection metrics of one view (re-EE in photo pixels, re-RMSE in metres).
pub(super) fn view_metrics(
    truth: &OracleView,
    layout: &Layout,
    world_from_cam: &Pose,
    intrinsics: &Intrinsics,
    depth_scale: f64,
    photo_scale: f64,
) -> ViewMetrics {
    let (width, height) = (intrinsics.width as usize, intrinsics.height as usize);
    let (predicted, depth) = ray_cast_layout(layout, world_from_cam, intrinsics);
    let gt_labels = &truth.labels;
    let n_gt = truth.kinds.len();
    let n_pred = layout.planes.len();
    let mut intersection = vec![vec![0usize; n_pred]; n_gt];
    let mut gt_area = vec![0usize; n_gt];
    let mut pred_area = vec![0usize; n_pred];
    for i in 0..gt_labels.len() {
        let (g, p) = (gt_labels[i], predicted[i]);
        if g != NO_PLANE {
            gt_area[g as usize] += 1;
        }
        if p != NO_PLANE {
            pred_area[p as usize] += 1;
        }
        if g != NO_PLANE && p != NO_PLANE {
            intersection[g as usize][p as usize] += 1;
        }
    }
    let mut pairs = Vec::new();
    for g in 0..n_gt {
        for p in 0..n_pred {
            let i = intersection[g][p];
            if i > 0 {
                let iou = i as f64 / (gt_area[g] + pred_area[p] - i) as f64;
                if iou >= 0.3 {
                    pairs.push((iou, g, p));
                }
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut gt_match, mut pred_match) = (vec![None; n_gt], vec![None; n_pred]);
    for (_, g, p) in pairs {
        if gt_match[g].is_none() && pred_match[p].is_none() {
            gt_match[g] = Some(p);
            pred_match[p] = Some(g);
        }
    }
    let (mut inter_sum, mut union_sum) = (0usize, 0usize);
    for g in 0..n_gt {
        match gt_match[g] {
            Some(p) => {
                inter_sum += intersection[g][p];
                union_sum += gt_area[g] + pred_area[p] - intersection[g][p];
            }
            None => union_sum += gt_area[g],
        }
    }
    union_sum += (0..n_pred)
        .filter(|&p| pred_match[p].is_none())
        .map(|p| pred_area[p])
        .sum::<usize>();
    let iou = if union_sum > 0 {
        inter_sum as f64 / union_sum as f64
    } else {
        1.0
    };
    let labelled = gt_area.iter().sum::<usize>();
    let correct = (0..gt_labels.len())
        .filter(|&i| {
            gt_labels[i] != NO_PLANE
                && predicted[i] != NO_PLANE
                && gt_match[gt_labels[i] as usize] == Some(predicted[i] as usize)
        })
        .count();
    let pe = if labelled > 0 {
        1.0 - correct as f64 / labelled as f64
    } else {
        0.0
    };
    // Edge error.
    let border = (10.0 * photo_scale).round() as usize;
    let inside = |i: usize| {
        let (x, y) = (i % width, i / width);
        x >= border && y >= border && x + border < width && y + border < height
    };
    let (ge, pe_edges) = (
        edges(gt_labels, width, height),
        edges(&predicted, width, height),
    );
    let (ge, pe_edges): (Vec<bool>, Vec<bool>) = (
        ge.iter()
            .enumerate()
            .map(|(i, &e)| e && inside(i))
            .collect(),
        pe_edges
            .iter()
            .enumerate()
            .map(|(i, &e)| e && inside(i))
            .collect(),
    );
    let diagonal = ((width * width + height * height) as f64).sqrt();
    let mean_distance = |from: &[bool], to: &[bool]| -> Option<f64> {
        let count = from.iter().filter(|&&e| e).count();
        if count == 0 {
            return None;
        }
        if !to.iter().any(|&e| e) {
            return Some(diagonal);
        }
        let dt = distance_transform(to, width, height);
        Some(
            from.iter()
                .zip(&dt)
                .filter(|(e, _)| **e)
                .map(|(_, d)| d.sqrt())
                .sum::<f64>()
                / count as f64,
        )
    };
    let ee = match (mean_distance(&pe_edges, &ge), mean_distance(&ge, &pe_edges)) {
        (None, None) => 0.0,
        (a, b) => 0.5 * (a.unwrap_or(diagonal) + b.unwrap_or(diagonal)),
    } / photo_scale;
    let (mut sq, mut count) = (0.0, 0usize);
    for i in 0..gt_labels.len() {
        let g = truth.filled_cam[i].z;
        let p = depth[i] as f64 * depth_scale;
        if gt_labels[i] != NO_PLANE && g > 0.0 && p > 0.0 {
            sq += (p.min(50.0) - g.min(50.0)).powi(2);
            count += 1;
        }
    }
    let rmse = if count > 0 {
        (sq / count as f64).sqrt()
    } else {
        f64::NAN
    };
    ViewMetrics {
        re_iou: iou,
        re_pe: pe,
        re_ee_px: ee,
        re_rmse_m: rmse,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_is_exact_on_a_small_grid() {
        let (w, h) = (7, 5);
        let mut f = vec![false; w * h];
        f[2 * w + 3] = true;
        let dt = distance_transform(&f, w, h);
        for y in 0..h {
            for x in 0..w {
                let expected = (x as f64 - 3.0).powi(2) + (y as f64 - 2.0).powi(2);
                assert_eq!(dt[y * w + x], expected, "({x},{y})");
            }
        }
    }
}
