//! Cameras from points: a view's focal length from its own-frame pointmap (Weiszfeld),
//! a pinhole camera resected from world points seen at known pixels, and the mean of
//! weighted rotations.

use glam::{DMat3, DVec3};
use nalgebra::Matrix3;

use crate::Result;
use crate::geom::{Pose, Sim3, weighted_procrustes};
use crate::model::Pointmap;

fn to_dvec(p: [f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// One point for the focal estimate: its pixel's offset from the principal point, its
/// normalised camera coordinates (x/z, y/z) and its weight.
struct FocalSample {
    du: f64,
    dv: f64,
    qx: f64,
    qy: f64,
    weight: f64,
}

/// Weiszfeld focal estimate from a camera-frame pointmap (principal point at the centre):
/// the f minimising Σ w ‖(pixel − c) − f · (x/z, y/z)‖, started from the closed-form
/// least-squares value and refined by 10 reweightings; clipped like DUSt3R to
/// [0.5, 3.5] × max(W, H) / (2 tan 30°). Every third pixel of each map, weighted by
/// log(confidence).
pub fn estimate_focal(maps: &[&Pointmap]) -> Option<f64> {
    let first = maps.first()?;
    let (w, h) = (first.width as f64, first.height as f64);
    let mut samples: Vec<FocalSample> = Vec::new();
    for map in maps {
        for i in (0..map.len()).step_by(3) {
            if !map.is_valid(i) {
                continue;
            }
            let p = to_dvec(map.points[i]);
            if p.z <= 1e-9 {
                continue;
            }
            let (x, y) = (
                (i as u32 % map.width) as f64 + 0.5,
                (i as u32 / map.width) as f64 + 0.5,
            );
            samples.push(FocalSample {
                du: x - w / 2.0,
                dv: y - h / 2.0,
                qx: p.x / p.z,
                qy: p.y / p.z,
                weight: (map.confidence[i] as f64).ln(),
            });
        }
    }
    weiszfeld_focal(&samples, (w, h))
}

/// [`estimate_focal`] on sampled camera-frame pointmaps of one `size` (pixels) view: each
/// side is (points, weights) on the view's sample grid, whose pixel offsets from the
/// principal point are `offsets`; a sample of weight 0 is not confident and left out.
pub fn estimate_focal_sampled(
    size: (u32, u32),
    offsets: &[(f64, f64)],
    sides: &[(&[DVec3], &[f64])],
) -> Option<f64> {
    let samples: Vec<FocalSample> = sides
        .iter()
        .flat_map(|(points, weights)| points.iter().zip(weights.iter()).zip(offsets))
        .filter(|((p, w), _)| **w > 0.0 && p.z > 1e-9)
        .map(|((p, w), &(du, dv))| FocalSample {
            du,
            dv,
            qx: p.x / p.z,
            qy: p.y / p.z,
            weight: *w,
        })
        .collect();
    weiszfeld_focal(&samples, (size.0 as f64, size.1 as f64))
}

/// The Weiszfeld focal of `samples` of a `w × h` view, clipped (see [`estimate_focal`]).
fn weiszfeld_focal(samples: &[FocalSample], (w, h): (f64, f64)) -> Option<f64> {
    if samples.is_empty() {
        return None;
    }
    let solve = |current: Option<f64>| {
        let (mut num, mut den) = (0.0, 0.0);
        for s in samples {
            let wt = match current {
                None => s.weight,
                Some(f) => {
                    let r = ((s.du - f * s.qx).powi(2) + (s.dv - f * s.qy).powi(2)).sqrt();
                    s.weight / r.max(1e-6)
                }
            };
            num += wt * (s.du * s.qx + s.dv * s.qy);
            den += wt * (s.qx * s.qx + s.qy * s.qy);
        }
        (den > 0.0).then(|| num / den)
    };
    let mut f = solve(None)?;
    for _ in 0..10 {
        f = solve(Some(f)).unwrap_or(f);
    }
    let base = w.max(h) / (2.0 * 30f64.to_radians().tan());
    Some(f.clamp(0.5 * base, 3.5 * base))
}

/// Fits a pinhole camera of focal length `focal` (principal point at the image centre) to
/// world points seen at known pixels: the pose whose rays pass closest to `points`, each
/// point at `offsets` (pixel centre − principal point) with weight `weights`. Alternates
/// the depth along each ray (the closest point) and the pose (weighted Procrustes without
/// scale), from `start`. The focal length stays fixed: with free depths, a free focal
/// trades against the distance along the optical axis (measured: translation direction
/// errors tripled). Returns the camera and the points moved onto their rays.
pub(super) fn resect(
    points: &[DVec3],
    offsets: &[(f64, f64)],
    weights: &[f64],
    start: Pose,
    focal: f64,
) -> (Pose, Vec<DVec3>) {
    let mut pose = start;
    let mut on_rays = points.to_vec();
    for _ in 0..RESECTION_ITERATIONS {
        let cam_from_world = pose.inverse();
        let local: Vec<DVec3> = points
            .iter()
            .map(|&p| cam_from_world.transform_point(p))
            .collect();
        // Depths along the rays, then the pose that maps the ray points onto the targets.
        let camera_points: Vec<DVec3> = local
            .iter()
            .zip(offsets)
            .map(|(q, &(du, dv))| {
                let ray = DVec3::new(du / focal, dv / focal, 1.0);
                ray * (ray.dot(*q) / ray.length_squared()).max(1e-6)
            })
            .collect();
        match weighted_procrustes(&camera_points, points, weights, false) {
            Ok(sim) => pose = Pose::new(sim.rotation, sim.translation),
            Err(_) => break,
        }
        on_rays = camera_points
            .iter()
            .map(|&p| pose.transform_point(p))
            .collect();
    }
    (pose, on_rays)
}

/// Inner iterations of [`resect`] per alternation round.
const RESECTION_ITERATIONS: usize = 4;

/// The chordal L2 mean of weighted rotations (SVD projection of their weighted sum).
pub(super) fn mean_rotation(rotations: &[(DMat3, f64)]) -> DMat3 {
    let mut sum = Matrix3::<f64>::zeros();
    for (r, w) in rotations {
        let c = r.to_cols_array();
        sum += Matrix3::from_column_slice(&c) * *w;
    }
    let svd = sum.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let mut d = Matrix3::<f64>::identity();
            if (u * v_t).determinant() < 0.0 {
                d[(2, 2)] = -1.0;
            }
            let r = u * d * v_t;
            DMat3::from_cols_slice(r.as_slice())
        }
        _ => rotations
            .first()
            .map(|(r, _)| *r)
            .unwrap_or(DMat3::IDENTITY),
    }
}

/// A view's full-resolution world pointmap on its camera's rays: per pixel, the depth
/// along the pixel's ray that best agrees with the pair predictions of the pixel mapped
/// into the world (confidence-weighted least squares, then one reweighting by the inverse
/// distance), as DUSt3R's depth maps are. The ray is the network's own: the
/// confidence-weighted mean direction of the view's own-frame predictions `own` (X^{v,v}
/// of the pairs the view leads, camera frame), turned into the world by
/// `world_from_cam`, so that neither a focal error nor the network's pixel-centre
/// convention (DUSt3R puts pixel u at u − W/2, not u + 0.5 − W/2) moves the points; where
/// no own prediction is confident, the ray through the pixel centre with `focal_px`.
/// Confidence is the predictions' mean, as in `fuse_view`; pixels no prediction
/// makes confident get the point at the origin and confidence 1 (below the floor).
pub(super) fn pinhole_pointmap(
    width: u32,
    height: u32,
    world_from_cam: &Pose,
    focal_px: f64,
    own: &[&Pointmap],
    predictions: &[(&Pointmap, Sim3)],
) -> Result<Pointmap> {
    let n = width as usize * height as usize;
    let mut points = vec![[0.0f32; 3]; n];
    let mut confidence = vec![1.0f32; n];
    let mut targets: Vec<(DVec3, f64)> = Vec::with_capacity(predictions.len());
    for i in 0..n {
        targets.clear();
        for (map, world_from_pair) in predictions {
            if map.is_valid(i) {
                targets.push((
                    world_from_pair.transform_point(to_dvec(map.points[i])),
                    map.confidence[i] as f64,
                ));
            }
        }
        if targets.is_empty() {
            continue;
        }
        let mut direction = DVec3::ZERO;
        for map in own {
            let x = to_dvec(map.points[i]);
            if map.is_valid(i) && x.z > 0.0 {
                direction += x.normalize() * map.confidence[i] as f64;
            }
        }
        let direction = if direction.length_squared() > 0.0 {
            direction / direction.z
        } else {
            let (x, y) = (
                (i % width as usize) as f64 + 0.5,
                (i / width as usize) as f64 + 0.5,
            );
            DVec3::new(
                (x - width as f64 / 2.0) / focal_px,
                (y - height as f64 / 2.0) / focal_px,
                1.0,
            )
        };
        let q = world_from_cam.rotation * direction;
        let c = world_from_cam.translation;
        let solve = |weight: &dyn Fn(DVec3, f64) -> f64| {
            let (mut num, mut den) = (0.0, 0.0);
            for &(z, conf) in &targets {
                let w = weight(z, conf);
                num += w * q.dot(z - c);
                den += w * q.length_squared();
            }
            (num / den).max(1e-6)
        };
        let first = solve(&|_, conf| conf);
        let first_point = c + q * first;
        let depth = solve(&|z, conf| conf / first_point.distance(z).max(1e-6 * first));
        let point = c + q * depth;
        points[i] = [point.x as f32, point.y as f32, point.z as f32];
        confidence[i] =
            (targets.iter().map(|(_, conf)| conf).sum::<f64>() / targets.len() as f64) as f32;
    }
    Pointmap::new(width, height, points, confidence)
}
