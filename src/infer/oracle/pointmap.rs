//! The oracle's f2 errors on one view's pointmap, and its confidence: a function of the
//! perturbed points alone, never of the labels.

use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::errors::ErrorModel;
use super::{OracleView, gaussian};
use crate::model::NO_PLANE;

/// Raw confidence (DUSt3R's confidence is 1 + exp(raw)) of an ideal pixel at the image centre.
const RAW_CONFIDENCE_CENTRE: f64 = 3.0;
/// How much a surface kink or step lowers the raw confidence, at most.
const RAW_CONFIDENCE_EDGE_DROP: f64 = 2.5;
/// The relative inverse-depth second difference at which the edge drop is complete.
const EDGE_SCALE: f64 = 0.03;
/// How much the raw confidence falls from the centre to the image corners.
const RAW_CONFIDENCE_CORNER_DROP: f64 = 1.0;
/// Wild pixels keep this share of their raw confidence.
const WILD_CONFIDENCE_SHARE: f64 = 0.6;

/// Every pixel's exact occlusion-free point (camera frame), pixels without a layout plane
/// included: those take the plane of the nearest labelled pixel along their own ray (its
/// depth where that plane is behind the camera or more than 3× farther). `None` when
/// no pixel is labelled.
pub(super) fn fill_unlabelled(
    k: &crate::geom::Intrinsics,
    labels: &[u16],
    points_cam: &[DVec3],
    planes: &[crate::geom::Plane],
) -> Option<Vec<DVec3>> {
    let (w, h) = (k.width as usize, k.height as usize);
    let mut nearest: Vec<u32> = vec![u32::MAX; w * h];
    let mut queue = std::collections::VecDeque::new();
    for (i, &l) in labels.iter().enumerate() {
        if l != NO_PLANE {
            nearest[i] = i as u32;
            queue.push_back(i);
        }
    }
    if queue.is_empty() {
        return None;
    }
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % w, i / w);
        let mut visit = |j: usize| {
            if nearest[j] == u32::MAX {
                nearest[j] = nearest[i];
                queue.push_back(j);
            }
        };
        if x > 0 {
            visit(i - 1);
        }
        if x + 1 < w {
            visit(i + 1);
        }
        if y > 0 {
            visit(i - w);
        }
        if y + 1 < h {
            visit(i + w);
        }
    }
    let points = (0..w * h)
        .map(|i| {
            if labels[i] != NO_PLANE {
                return points_cam[i];
            }
            let source = nearest[i] as usize;
            let source_depth = points_cam[source].z;
            let (u, v) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let plane = &planes[labels[source] as usize];
            let z = crate::geom::plane_depth_at(k, plane, u, v)
                .filter(|&z| z < 3.0 * source_depth)
                .unwrap_or(source_depth);
            k.ray(u, v) * z
        })
        .collect();
    Some(points)
}

/// Per pixel, the distance in pixels (4-neighbourhood steps) to the nearest pixel whose
/// label differs from a neighbour's, capped at `cap`.
pub(super) fn boundary_distance(labels: &[u16], width: usize, height: usize, cap: u8) -> Vec<u8> {
    let mut distance = vec![cap; labels.len()];
    let mut queue = std::collections::VecDeque::new();
    for i in 0..labels.len() {
        let (x, y) = (i % width, i / width);
        let differs = (x > 0 && labels[i - 1] != labels[i])
            || (x + 1 < width && labels[i + 1] != labels[i])
            || (y > 0 && labels[i - width] != labels[i])
            || (y + 1 < height && labels[i + width] != labels[i]);
        if differs {
            distance[i] = 0;
            queue.push_back(i);
        }
    }
    while let Some(i) = queue.pop_front() {
        let next = distance[i].saturating_add(1);
        if next >= cap {
            continue;
        }
        let (x, y) = (i % width, i / width);
        for (ok, j) in [
            (x > 0, i.wrapping_sub(1)),
            (x + 1 < width, i + 1),
            (y > 0, i.wrapping_sub(width)),
            (y + 1 < height, i + width),
        ] {
            if ok && distance[j] > next {
                distance[j] = next;
                queue.push_back(j);
            }
        }
    }
    distance
}

/// A smooth quadratic depth-factor field over the image (1 + b(x, y), x and y in [−1, 1]),
/// whose largest |b| at the corners and edge midpoints is `amplitude` × U(0.5, 1.5).
pub(super) fn bend_field(
    width: usize,
    height: usize,
    amplitude: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let c: [f64; 5] = std::array::from_fn(|_| gaussian(rng));
    let b = |x: f64, y: f64| c[0] * x + c[1] * y + c[2] * x * x + c[3] * y * y + c[4] * x * y;
    let mut peak = 0.0f64;
    for x in [-1.0, 0.0, 1.0] {
        for y in [-1.0, 0.0, 1.0] {
            peak = peak.max(b(x, y).abs());
        }
    }
    let gain = amplitude * rng.random_range(0.5..1.5) / peak.max(1e-9);
    let mut field = Vec::with_capacity(width * height);
    for row in 0..height {
        let y = 2.0 * (row as f64 + 0.5) / height as f64 - 1.0;
        for column in 0..width {
            let x = 2.0 * (column as f64 + 0.5) / width as f64 - 1.0;
            field.push(1.0 + gain * b(x, y));
        }
    }
    field
}

/// Mean of `values` over the (2r+1)² window around each pixel (clamped to the image).
fn box_mean(values: &[f64], width: usize, height: usize, r: usize) -> Vec<f64> {
    let mut integral = vec![0.0; (width + 1) * (height + 1)];
    for y in 0..height {
        let mut row = 0.0;
        for x in 0..width {
            row += values[y * width + x];
            integral[(y + 1) * (width + 1) + x + 1] = integral[y * (width + 1) + x + 1] + row;
        }
    }
    let mut out = Vec::with_capacity(values.len());
    for y in 0..height {
        let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(height));
        for x in 0..width {
            let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(width));
            let sum = integral[y1 * (width + 1) + x1]
                - integral[y0 * (width + 1) + x1]
                - integral[y1 * (width + 1) + x0]
                + integral[y0 * (width + 1) + x0];
            out.push(sum / ((y1 - y0) * (x1 - x0)) as f64);
        }
    }
    out
}

/// Raw confidence of every pixel from the points alone (camera frame of their own view):
/// lower where the surface kinks or steps (the relative second difference of inverse
/// depth at a 3-pixel stride, after a 3×3 mean) and towards the image corners, plus
/// `jitter` × N(0, 1). Labels are not an input.
pub fn raw_confidence(
    points_cam: &[DVec3],
    width: usize,
    height: usize,
    jitter: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let inverse: Vec<f64> = points_cam
        .iter()
        .map(|p| if p.z > 1e-9 { 1.0 / p.z } else { 0.0 })
        .collect();
    let smooth = box_mean(&inverse, width, height, 1);
    let stride = 3usize;
    let half_diagonal = ((width * width + height * height) as f64).sqrt() / 2.0;
    let mut raw = Vec::with_capacity(points_cam.len());
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let here = smooth[i];
            let second = |a: usize, b: usize| (smooth[a] + smooth[b] - 2.0 * here).abs();
            let ex = second(
                y * width + x.saturating_sub(stride),
                y * width + (x + stride).min(width - 1),
            );
            let ey = second(
                y.saturating_sub(stride) * width + x,
                (y + stride).min(height - 1) * width + x,
            );
            let edge = if here > 1e-12 {
                (ex.max(ey) / here / EDGE_SCALE).min(1.0)
            } else {
                1.0
            };
            let (dx, dy) = (
                x as f64 + 0.5 - width as f64 / 2.0,
                y as f64 + 0.5 - height as f64 / 2.0,
            );
            let rho2 = (dx * dx + dy * dy) / (half_diagonal * half_diagonal);
            let mut value = RAW_CONFIDENCE_CENTRE
                - RAW_CONFIDENCE_EDGE_DROP * edge
                - RAW_CONFIDENCE_CORNER_DROP * rho2;
            if jitter > 0.0 {
                value += jitter * gaussian(rng);
            }
            raw.push(value);
        }
    }
    raw
}

/// One prediction of a view's pointmap in its own camera frame, with its confidence
/// (1 + exp(raw)): the exact points bent (the view's own field times this prediction's),
/// bled across plane boundaries, scaled by an implied focal error, noisy per pixel and
/// sprinkled with wild patches; the confidence is computed from those points.
pub(super) fn predict_view(
    view: &OracleView,
    model: &ErrorModel,
    rng: &mut ChaCha8Rng,
) -> (Vec<DVec3>, Vec<f32>) {
    let (w, h) = (
        view.intrinsics.width as usize,
        view.intrinsics.height as usize,
    );
    let n = w * h;
    let mut depth: Vec<f64> = view.filled_cam.iter().map(|p| p.z).collect();
    if model.bend_frac > 0.0 {
        for (z, b) in depth.iter_mut().zip(&view.bend) {
            *z *= b;
        }
    }
    if model.repredict_bend_frac > 0.0 {
        let field = bend_field(w, h, model.repredict_bend_frac, rng);
        for (z, b) in depth.iter_mut().zip(&field) {
            *z *= b;
        }
    }
    let bleed = model.bleed_px.round() as usize;
    if bleed > 0 {
        let blurred = box_mean(&depth, w, h, bleed);
        for i in 0..n {
            let d = view.boundary_distance_px[i] as f64;
            if d <= bleed as f64 {
                let mix = 1.0 - d / (bleed as f64 + 1.0);
                depth[i] = (1.0 - mix) * depth[i] + mix * blurred[i];
            }
        }
    }
    let focal_factor = 1.0 / (1.0 + model.focal_frac * gaussian(rng)).max(0.5);
    let mut points: Vec<DVec3> = (0..n)
        .map(|i| {
            let exact = view.filled_cam[i];
            let mut z = depth[i];
            if model.depth_noise_frac > 0.0 {
                z *= 1.0 + model.depth_noise_frac * gaussian(rng);
            }
            let along_ray = exact * (z / exact.z);
            DVec3::new(
                along_ray.x * focal_factor,
                along_ray.y * focal_factor,
                along_ray.z,
            )
        })
        .collect();
    // Wild patches first: the confidence is computed from the points as the network
    // output them, wild ones included (their edges are kinks it sees); a wild pixel then
    // keeps only part of its confidence (a network is loosely less sure where it errs).
    let mut wild = Vec::new();
    if model.wild_fraction > 0.0 {
        let patches = (model.wild_fraction * n as f64 / 20.0).round() as usize;
        for _ in 0..patches {
            let (cx, cy) = (rng.random_range(0..w) as i64, rng.random_range(0..h) as i64);
            let radius = rng.random_range(1..=4i64);
            let off = rng.random_range(0.15..0.4) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            for y in (cy - radius).max(0)..=(cy + radius).min(h as i64 - 1) {
                for x in (cx - radius).max(0)..=(cx + radius).min(w as i64 - 1) {
                    if (x - cx).pow(2) + (y - cy).pow(2) <= radius * radius {
                        let i = y as usize * w + x as usize;
                        points[i] *= 1.0 + off;
                        wild.push(i);
                    }
                }
            }
        }
    }
    let mut raw = raw_confidence(&points, w, h, model.confidence_jitter, rng);
    wild.sort_unstable();
    wild.dedup();
    for i in wild {
        raw[i] *= WILD_CONFIDENCE_SHARE;
    }
    let confidence = raw.iter().map(|r| (1.0 + r.exp()) as f32).collect();
    (points, confidence)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn bend_field_peaks_within_its_amplitude() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let field = bend_field(64, 36, 0.03, &mut rng);
        let peak = field.iter().map(|b| (b - 1.0).abs()).fold(0.0, f64::max);
        assert!(peak > 0.01 && peak <= 0.045 + 1e-9, "{peak}");
    }

    #[test]
    fn confidence_drops_at_a_kink_and_towards_the_corners() {
        // Two planes meeting in a crease in front of the camera (inverse depth linear in
        // the pixel on either side: 1/z = 0.5 − 0.004 |x − 32|).
        let (w, h) = (64, 36);
        let k = crate::geom::Intrinsics::centred(w as u32, h as u32, 40.0, 40.0).unwrap();
        let points: Vec<DVec3> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                k.ray(x, y) / (0.5 - 0.004 * (x - 32.0).abs())
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let raw = raw_confidence(&points, w, h, 0.0, &mut rng);
        let at = |x: usize, y: usize| raw[y * w + x];
        assert!(
            at(32, 18) < at(20, 18) - 1.0,
            "{} {}",
            at(32, 18),
            at(20, 18)
        );
        assert!(at(2, 2) < at(20, 18));
    }

    #[test]
    fn boundary_distance_counts_steps() {
        let labels = [0u16, 0, 0, 1, 1, 1, 1];
        assert_eq!(
            boundary_distance(&labels, 7, 1, 9),
            vec![2, 1, 0, 0, 1, 2, 3]
        );
    }
}
