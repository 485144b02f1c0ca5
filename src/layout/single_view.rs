//! g1: planes of one view from its fused world pointmap and its plane regions.
//!
//! Every region gets a robust confidence-weighted plane fit over all its confident points
//! (RANSAC, then IRLS with Tukey weights; the reference takes one normal at the box
//! centre instead). Gravity comes from the floor and ceiling fits of all views
//! ([`estimate_up`]); floor and ceiling regions whose normal is off gravity by more than
//! the tolerance, and wall regions that are not vertical within it, are rejected with a
//! reason; a region whose plane is clearly of another kind (a "floor" that is vertical)
//! takes its plane's kind, as detectors get kinds wrong. Walls become segments: their inliers' extent along the wall, with an end moved
//! to the corner where the view shows the wall meeting another one (their shared image
//! boundary lies on the two planes' intersection line).

use std::collections::BTreeSet;

use glam::DVec3;

use super::Thresholds;
use crate::geom::{Plane, RobustPlaneOptions, fit_plane_robust, in_plane_spread};
use crate::model::{
    AlignedScene, FittedPlane, PlaneKind, RegionRef, RejectedRegion, ViewDetections, ViewPlanes,
    WallSegment,
};
use crate::{Error, Result};

/// A region's fit (before the gravity check), or why there is none.
#[derive(Clone, Debug)]
pub enum RegionFit {
    /// The plane and its inlier pixels.
    Fitted(FittedPlane, Vec<u32>),
    /// Why the region could not be fitted.
    Rejected(RejectedRegion),
}

fn point(scene: &AlignedScene, view: usize, pixel: u32) -> DVec3 {
    let p = scene.points_world[view].points[pixel as usize];
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Fits a plane to every region of view `view` (phase 1 of g1).
pub fn fit_regions(
    scene: &AlignedScene,
    view: usize,
    detections: &ViewDetections,
    thresholds: &Thresholds,
) -> Result<Vec<RegionFit>> {
    let points = scene
        .points_world
        .get(view)
        .ok_or_else(|| Error::Invalid(format!("g1: view {view} has no pointmap")))?;
    if (points.width, points.height) != (detections.width, detections.height) {
        return Err(Error::Invalid(format!(
            "g1: view {view}: regions are {}×{} but the pointmap is {}×{}",
            detections.width, detections.height, points.width, points.height
        )));
    }
    points.check_finite(&format!("g1: view {view} world pointmap"))?;
    let camera = scene.world_from_cam[view].translation;
    Ok(detections
        .regions
        .iter()
        .map(|region| {
            let reference = RegionRef {
                view,
                region: region.id,
            };
            let reject = |reason: String| {
                RegionFit::Rejected(RejectedRegion {
                    region: reference,
                    reason,
                })
            };
            if let Some(&bad) = region.pixels.iter().find(|&&p| p as usize >= points.len()) {
                return reject(format!(
                    "pixel index {bad} is outside the {}×{} pointmap",
                    points.width, points.height
                ));
            }
            let mut pixels: Vec<u32> = region
                .pixels
                .iter()
                .copied()
                .filter(|&p| points.is_valid(p as usize))
                .collect();
            let valid_count = pixels.len();
            if pixels.len() > MAX_FIT_POINTS {
                // A fixed-stride subsample keeps the fit, the extents and heights.
                let stride = pixels.len().div_ceil(MAX_FIT_POINTS);
                pixels = pixels.into_iter().step_by(stride).collect();
            }
            if pixels.len() < 3 {
                return reject(format!(
                    "{} of its {} pixels have a confident point; a plane needs at least 3",
                    valid_count,
                    region.pixels.len()
                ));
            }
            let xyz: Vec<DVec3> = pixels.iter().map(|&p| point(scene, view, p)).collect();
            let weights: Vec<f64> = pixels
                .iter()
                .map(|&p| (points.confidence[p as usize] as f64).ln())
                .collect();
            let options = RobustPlaneOptions {
                inlier_threshold: thresholds.plane_inlier,
                seed: (view as u64) << 32 | region.id as u64,
                ..RobustPlaneOptions::default()
            };
            match fit_plane_robust(&xyz, &weights, &options) {
                Ok(fit) if fit.inlier_count >= 3 => {
                    let plane = fit.plane.oriented_towards(camera);
                    let inliers: Vec<u32> = pixels
                        .iter()
                        .zip(&fit.inliers)
                        .filter(|(_, i)| **i)
                        .map(|(p, _)| *p)
                        .collect();
                    let inlier_points: Vec<DVec3> = inliers.iter().map(|&p| point(scene, view, p)).collect();
                    let centroid = inlier_points.iter().sum::<DVec3>() / inlier_points.len() as f64;
                    // A thin region (a sliver) fixes its plane's orientation poorly: with
                    // residual r, in-plane spread s and n inliers the normal is uncertain
                    // by about atan(r / (s √n)).
                    let spread = in_plane_spread(&inlier_points);
                    let uncertainty_deg = fit
                        .inlier_rms
                        .atan2(spread * (inlier_points.len() as f64).sqrt())
                        .to_degrees();
                    if uncertainty_deg > MAX_ORIENTATION_UNCERTAINTY_DEG {
                        return reject(format!(
                            "too thin to orient its plane: residual {:.3} over in-plane spread {:.3} leaves the normal uncertain by {uncertainty_deg:.1}°",
                            fit.inlier_rms, spread
                        ));
                    }
                    // A plane through (nearly) its own camera is seen edge-on: no surface a
                    // photo shows is, but a fit across a crease (points of two planes along
                    // their edge, all close to the plane through the edge and the camera) is.
                    let edge_on = plane.signed_distance(camera).abs()
                        / centroid.distance(camera).max(1e-12);
                    if edge_on < MIN_FACING {
                        return reject(format!(
                            "its plane passes {:.1} % of its distance from the camera: seen edge-on (a fit across a crease)",
                            100.0 * edge_on
                        ));
                    }
                    RegionFit::Fitted(
                        FittedPlane {
                            region: reference,
                            kind: region.kind,
                            plane,
                            inliers: fit.inlier_count,
                            weight: fit.inlier_count as f64
                                * if region.outside_boxes {
                                    OUTSIDE_BOXES_WEIGHT
                                } else {
                                    1.0
                                },
                            centroid,
                            rms: fit.inlier_rms,
                            outside_boxes: region.outside_boxes,
                        },
                        inliers,
                    )
                }
                Ok(fit) => reject(format!(
                    "only {} inliers after the robust fit",
                    fit.inlier_count
                )),
                Err(e) => reject(format!("plane fit failed: {e}")),
            }
        })
        .collect())
}

/// At most this many confident pixels of a region (a fixed-stride subsample) are fitted.
pub const MAX_FIT_POINTS: usize = 12_000;

/// A region's plane must pass at least this fraction of the region's distance from its
/// camera (sin 1.7°): a plane closer to the camera is seen edge-on.
pub const MIN_FACING: f64 = 0.03;

/// The weight, per inlier, of a region the pointmap alone gave where the detector gave no
/// box ([`PlaneRegion::outside_boxes`](crate::model::PlaneRegion)), against 1 for a
/// detector's region: such a region recovers a plane the detector missed, but where boxes
/// of the same wall exist in other photos it should not pull their fused plane (on the 20
/// synth rooms, at weight 1 one room's wall moved off its place; docs/evaluation.md).
pub const OUTSIDE_BOXES_WEIGHT: f64 = 0.25;

/// Largest orientation uncertainty (degrees) of a usable region fit.
pub const MAX_ORIENTATION_UNCERTAINTY_DEG: f64 = 4.0;

/// Gravity's "up" (unit, world frame) from the floor and ceiling fits of all views:
/// the inlier-weighted mean of floor normals and negated ceiling normals, after dropping
/// those more than the tolerance away from the first estimate. Without floor or ceiling
/// it falls back to the cameras' mean "up" (−y of OpenCV), since photos are taken upright.
pub fn estimate_up(
    fits: &[Vec<RegionFit>],
    scene: &AlignedScene,
    thresholds: &Thresholds,
) -> DVec3 {
    let candidates: Vec<(DVec3, f64)> = fits
        .iter()
        .flatten()
        .filter_map(|fit| match fit {
            RegionFit::Fitted(f, _) if f.kind == PlaneKind::Floor => {
                Some((f.plane.normal, f.weight))
            }
            RegionFit::Fitted(f, _) if f.kind == PlaneKind::Ceiling => {
                Some((-f.plane.normal, f.weight))
            }
            _ => None,
        })
        .collect();
    let camera_up = -scene
        .world_from_cam
        .iter()
        .map(|p| p.rotation.y_axis)
        .sum::<DVec3>()
        .normalize_or(DVec3::NEG_Y);
    if candidates.is_empty() {
        return camera_up;
    }
    // Start from the candidates that agree with the cameras, then from all if none do.
    let cos_tol = thresholds.gravity_tolerance_deg.to_radians().cos();
    let mean = |reference: DVec3, cos_limit: f64| -> Option<DVec3> {
        let sum: DVec3 = candidates
            .iter()
            .filter(|(n, _)| n.dot(reference) >= cos_limit)
            .map(|(n, w)| *n * *w)
            .sum();
        (sum.length() > 0.0).then(|| sum.normalize())
    };
    let first = mean(camera_up, 0.5)
        .or_else(|| mean(candidates[0].0, -1.0))
        .unwrap_or(camera_up);
    mean(first, cos_tol).unwrap_or(first)
}

/// Phase 2 of g1: gravity checks, wall segments and adjacency for view `view`.
pub fn single_view(
    scene: &AlignedScene,
    view: usize,
    detections: &ViewDetections,
    fits: Vec<RegionFit>,
    up: DVec3,
    thresholds: &Thresholds,
) -> ViewPlanes {
    single_view_with_kinds(
        scene,
        view,
        detections,
        fits,
        up,
        thresholds,
        &BTreeSet::new(),
    )
}

/// [`single_view`], where the regions with an id in `fixed_kinds` keep the kind their
/// detection gives (a person said so: no kind from the plane's orientation for them).
pub fn single_view_with_kinds(
    scene: &AlignedScene,
    view: usize,
    detections: &ViewDetections,
    fits: Vec<RegionFit>,
    up: DVec3,
    thresholds: &Thresholds,
    fixed_kinds: &BTreeSet<usize>,
) -> ViewPlanes {
    let camera_centre = scene.world_from_cam[view].translation;
    let cos_tol = thresholds.gravity_tolerance_deg.to_radians().cos();
    let sin_tol = thresholds.gravity_tolerance_deg.to_radians().sin();
    let mut out = ViewPlanes {
        view,
        camera_centre,
        world_from_cam: scene.world_from_cam[view],
        intrinsics: scene.intrinsics[view],
        floors: Vec::new(),
        ceilings: Vec::new(),
        walls: Vec::new(),
        rejected: Vec::new(),
    };
    let mut wall_inliers: Vec<Vec<u32>> = Vec::new();
    for fit in fits {
        let (fitted, inliers) = match fit {
            RegionFit::Fitted(f, inliers) => (f, inliers),
            RegionFit::Rejected(r) => {
                out.rejected.push(r);
                continue;
            }
        };
        let mut fitted = fitted;
        let along_up = fitted.plane.normal.dot(up);
        // A detector gets kinds wrong (a wall called floor): a region whose plane is
        // clearly of another kind takes the kind of its plane (horizontal facing up:
        // floor; facing down: ceiling; vertical: wall).
        let geometric = if along_up >= cos_tol {
            Some(PlaneKind::Floor)
        } else if -along_up >= cos_tol {
            Some(PlaneKind::Ceiling)
        } else if along_up.abs() <= sin_tol {
            Some(PlaneKind::Wall)
        } else {
            None
        };
        // A plane no box took has the pointmap's kind already, from its orientation.
        if let Some(kind) = geometric
            && !fixed_kinds.contains(&fitted.region.region)
            && !fitted.outside_boxes
        {
            fitted.kind = kind;
        }
        let off_deg = |c: f64| c.clamp(-1.0, 1.0).acos().to_degrees();
        match fitted.kind {
            PlaneKind::Floor if along_up >= cos_tol => out.floors.push(fitted),
            PlaneKind::Ceiling if -along_up >= cos_tol => out.ceilings.push(fitted),
            PlaneKind::Floor | PlaneKind::Ceiling => out.rejected.push(RejectedRegion {
                region: fitted.region,
                reason: format!(
                    "{} normal is {:.1}° from gravity (tolerance {:.1}°)",
                    fitted.kind.name(),
                    off_deg(if fitted.kind == PlaneKind::Floor {
                        along_up
                    } else {
                        -along_up
                    }),
                    thresholds.gravity_tolerance_deg
                ),
            }),
            PlaneKind::Wall if along_up.abs() <= sin_tol => {
                let direction = up.cross(fitted.plane.normal).normalize();
                let mut along: Vec<f64> = inliers
                    .iter()
                    .map(|&p| point(scene, view, p).dot(direction))
                    .collect();
                // The 0.2 % and 99.8 % quantiles (robust ends), by selection.
                let mut pick = |q: f64| {
                    let k = ((along.len() - 1) as f64 * q).round() as usize;
                    *along.select_nth_unstable_by(k, f64::total_cmp).1
                };
                let (lo, hi) = (pick(0.002), pick(0.998));
                let heights: Vec<f64> = inliers
                    .iter()
                    .map(|&p| point(scene, view, p).dot(up))
                    .collect();
                let height_range = heights
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
                        (a.min(*h), b.max(*h))
                    });
                let base = fitted.plane.project_point(fitted.centroid);
                let base = base - direction * base.dot(direction);
                out.walls.push(WallSegment {
                    ends: [base + direction * lo, base + direction * hi],
                    height_range,
                    adjacent: Vec::new(),
                    fit: fitted,
                });
                wall_inliers.push(inliers);
            }
            PlaneKind::Wall => out.rejected.push(RejectedRegion {
                region: fitted.region,
                reason: format!(
                    "wall is {:.1}° from vertical (tolerance {:.1}°)",
                    along_up.abs().clamp(0.0, 1.0).asin().to_degrees(),
                    thresholds.gravity_tolerance_deg
                ),
            }),
        }
    }
    add_adjacency(scene, view, detections, &mut out.walls, up, thresholds);
    out
}

/// Half-width in pixels of the band around a shared boundary used by the corner test.
const BAND: i64 = 3;

/// Finds walls of the view that meet, and moves each one's nearer end to the corner.
fn add_adjacency(
    scene: &AlignedScene,
    view: usize,
    detections: &ViewDetections,
    walls: &mut [WallSegment],
    up: DVec3,
    thresholds: &Thresholds,
) {
    let (width, height) = (detections.width as usize, detections.height as usize);
    // Region label image: which wall segment each pixel belongs to.
    let mut owner = vec![usize::MAX; width * height];
    for (w, wall) in walls.iter().enumerate() {
        if let Some(region) = detections
            .regions
            .iter()
            .find(|r| r.id == wall.fit.region.region)
        {
            for &p in &region.pixels {
                if let Some(o) = owner.get_mut(p as usize) {
                    *o = w;
                }
            }
        }
    }
    let points = &scene.points_world[view];
    let n = walls.len();
    let mut contacts: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); n]; n];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let a = owner[i];
            if a == usize::MAX {
                continue;
            }
            for j in [
                (x + 1 < width).then(|| i + 1),
                (y + 1 < height).then(|| i + width),
            ]
            .into_iter()
            .flatten()
            {
                let b = owner[j];
                if b != usize::MAX && b != a {
                    let (lo, hi) = (a.min(b), a.max(b));
                    contacts[lo][hi].push(i);
                    contacts[lo][hi].push(j);
                }
            }
        }
    }
    for a in 0..n {
        for b in a + 1..n {
            let pixels = &contacts[a][b];
            if pixels.len() < 6 {
                continue;
            }
            let Some(line) = walls[a].fit.plane.intersect(&walls[b].fit.plane) else {
                continue;
            };
            // The boundary itself is often unconfident: use the confident pixels of either
            // wall within a band of BAND pixels around it.
            let mut band: Vec<usize> = Vec::new();
            for &p in pixels.iter().step_by(2) {
                let (x, y) = ((p % width) as i64, (p / width) as i64);
                for dy in -BAND..=BAND {
                    for dx in -BAND..=BAND {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                            continue;
                        }
                        let q = ny as usize * width + nx as usize;
                        if (owner[q] == a || owner[q] == b) && points.is_valid(q) {
                            band.push(q);
                        }
                    }
                }
            }
            band.sort_unstable();
            band.dedup();
            let mut distances: Vec<f64> = band
                .iter()
                .map(|&p| line.distance_to(point(scene, view, p as u32)))
                .collect();
            if distances.len() < 3 {
                continue;
            }
            distances.sort_by(f64::total_cmp);
            if distances[distances.len() / 2] > thresholds.adjacency {
                continue; // An occlusion boundary, not a corner.
            }
            // The corner at the walls' mean height.
            let height = (walls[a].fit.centroid.dot(up) + walls[b].fit.centroid.dot(up)) / 2.0;
            let t = if line.direction.dot(up).abs() > 1e-9 {
                (height - line.point.dot(up)) / line.direction.dot(up)
            } else {
                0.0
            };
            let corner = line.at(t);
            walls[a].adjacent.push((b, corner));
            walls[b].adjacent.push((a, corner));
            for w in [a, b] {
                snap_nearer_end(&mut walls[w], corner, up);
            }
        }
    }
}

fn snap_nearer_end(wall: &mut WallSegment, corner: DVec3, up: DVec3) {
    let horizontal = |p: DVec3| p - up * p.dot(up);
    let (d0, d1) = (
        horizontal(wall.ends[0] - corner).length(),
        horizontal(wall.ends[1] - corner).length(),
    );
    let end = if d0 <= d1 { 0 } else { 1 };
    let on_plane: Plane = wall.fit.plane;
    let height = wall.ends[end].dot(up);
    let c = on_plane.project_point(corner);
    wall.ends[end] = c + up * (height - c.dot(up));
}
