//! The reference pipeline's cached outputs ([`io::reference_cache`](crate::io::reference_cache))
//! as a room's f1 and f2 results, so rooms already run through the authors' code open here.
//!
//! f2: the cached world pointmaps and camera-to-world poses are the aligned scene as they
//! are; each view's focal length (not in the cache) is estimated from its pointmap in its
//! own camera frame (Weiszfeld, principal point at the centre, as DUSt3R does). The scale
//! is taken as arbitrary: DUSt3R's alignment fixes none.
//!
//! f1: the detector gives boxes, g1 needs regions. Each box becomes the confident pixels
//! inside it that lie on the box's dominant plane: a robust plane fit over the box's points
//! (inliers within [`BOX_PLANE_TOLERANCE`] of their depth, or [`NOISE_TOLERANCE_FACTOR`]
//! times the pointmap's measured noise when that is more), then every pixel goes to the
//! box whose plane it lies closest to (relative to its depth), among the boxes that hold it
//! and within the tolerance. So a wall box's floor pixels go to the floor box, and the
//! overlap of two wall boxes is split where the walls meet. Regions under
//! [`MIN_REGION_PIXELS`] pixels are dropped. `commons` and `line` are not used: g1 finds
//! wall adjacency from the regions.

use glam::DVec3;

use super::PlaneDetector;
use super::oracle::MIN_REGION_PIXELS;
use super::planes_from_pointmap::{STENCIL, interior_mask, relative_noise};
use crate::align::camera::estimate_focal;
use crate::geom::{Intrinsics, RobustPlaneOptions, fit_plane_robust};
use crate::model::{
    AlignedScene, DETECTIONS_FILE, DetectionBox, NetworkGeometry, PlaneKind, PlaneRegion, Pointmap,
    REFERENCE_PHOTO_SIZE, ReferenceCache, Scale, ViewDetections,
};
use crate::{Error, Result};

/// Largest distance of a pixel's point from its box's plane, as a fraction of the point's
/// distance from the camera.
pub const BOX_PLANE_TOLERANCE: f64 = 0.01;
/// On a noisy pointmap the tolerance is at least this many times its measured noise
/// ([`relative_noise`]).
pub const NOISE_TOLERANCE_FACTOR: f64 = 3.0;

fn vec3(p: [f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// View `view`'s pointmap in its own camera frame (the cache's world points moved by its
/// `cam_from_world`).
pub fn camera_frame(cache: &ReferenceCache, view: usize) -> Pointmap {
    let map = &cache.points_world[view];
    let cam_from_world = cache.world_from_cam[view].inverse();
    Pointmap {
        points: map
            .points
            .iter()
            .map(|&p| cam_from_world.transform_point(vec3(p)).as_vec3().to_array())
            .collect(),
        ..map.clone()
    }
}

/// The cache's aligned scene: its poses and pointmaps, with focal lengths estimated.
pub fn scene_from_cache(cache: &ReferenceCache) -> Result<AlignedScene> {
    let mut intrinsics = Vec::with_capacity(cache.points_world.len());
    for view in 0..cache.points_world.len() {
        let cam = camera_frame(cache, view);
        let focal = estimate_focal(&[&cam]).ok_or_else(|| {
            Error::Invalid(format!(
                "{}: view {view} has no confident points in front of its camera to estimate its focal length from",
                cache.dir.display()
            ))
        })?;
        intrinsics.push(Intrinsics::centred(cam.width, cam.height, focal, focal)?);
    }
    Ok(AlignedScene {
        scale: Scale::Arbitrary,
        world_from_cam: cache.world_from_cam.clone(),
        focal_sources: vec![crate::model::FocalSource::Estimated; intrinsics.len()],
        intrinsics,
        points_world: cache.points_world.clone(),
    })
}

/// The cache's boxes (`plane_detection.json`) as f1: turned into regions on each view's
/// own pointmap ([`regions_from_boxes`]), as the authors' f3 uses them.
#[derive(Clone, Copy, Debug)]
pub struct CachedBoxes<'a> {
    /// The cache whose boxes are taken.
    pub cache: &'a ReferenceCache,
    /// Also the planes the pointmap shows where no box took them (`--unboxed-planes`).
    pub unboxed_planes: bool,
}

impl PlaneDetector for CachedBoxes<'_> {
    fn detect(&self, view: usize, own_pointmap: &Pointmap) -> Result<ViewDetections> {
        let cache = self.cache;
        let geometry = NetworkGeometry::for_image(REFERENCE_PHOTO_SIZE.0, REFERENCE_PHOTO_SIZE.1)?;
        let map = own_pointmap;
        if (map.width, map.height) != (geometry.width, geometry.height) {
            return Err(Error::format(
                cache.dir.join(DETECTIONS_FILE),
                format!(
                    "view {view}: the pointmap is {}×{}, but the boxes are in {}×{} photos, whose pointmaps are {}×{}",
                    map.width,
                    map.height,
                    REFERENCE_PHOTO_SIZE.0,
                    REFERENCE_PHOTO_SIZE.1,
                    geometry.width,
                    geometry.height
                ),
            ));
        }
        let boxes = &cache
            .detections
            .get(view)
            .ok_or_else(|| {
                Error::format(
                    cache.dir.join(DETECTIONS_FILE),
                    format!("view {view}: no detections for it"),
                )
            })?
            .boxes;
        regions_from_boxes(map, boxes, &geometry, self.unboxed_planes)
            .map_err(|e| Error::Invalid(format!("{}: view {view}: {e}", cache.dir.display())))
    }
}

/// The oracle's NonCuboid-like boxes as f1 ([`Oracle::detect_boxes`]), turned into regions
/// on each view's own pointmap by the real detector's code
/// ([`regions_from_boxes`]): the default oracle detector.
#[derive(Clone, Copy, Debug)]
pub struct OracleBoxes<'a> {
    /// The oracle of `room`.
    pub oracle: &'a super::oracle::Oracle,
    /// The room whose photos the boxes are in.
    pub room: &'a crate::model::RoomInput,
    /// Also the planes the pointmap shows where no box took them (`--unboxed-planes`).
    pub unboxed_planes: bool,
}

impl PlaneDetector for OracleBoxes<'_> {
    fn detect(&self, view: usize, own_pointmap: &Pointmap) -> Result<ViewDetections> {
        let boxes = self.oracle.detect_boxes(self.room, view)?;
        regions_from_boxes(
            own_pointmap,
            &boxes,
            &self.room.network_geometry(view)?,
            self.unboxed_planes,
        )
    }
}

/// `pixels` (sorted indices into a `width × height` image) without their 4-connected
/// pieces that are strips: no pixel whose [`STENCIL`] window is the piece's own. Where a
/// box's plane cuts another surface inside the box (a wall's plane through the floor or a
/// side wall at their crease), that surface's points within the tolerance form such a
/// strip, and it would stretch the wall's extent to where the wall is not.
fn without_strips(pixels: &[u32], width: usize, height: usize) -> Vec<u32> {
    let interior = interior_mask(pixels, width, height, STENCIL);
    let mut inside = vec![false; width * height];
    for &p in pixels {
        if let Some(m) = inside.get_mut(p as usize) {
            *m = true;
        }
    }
    let mut taken = vec![false; width * height];
    let mut kept = Vec::new();
    for &start in pixels {
        let start = start as usize;
        if start >= inside.len() || taken[start] {
            continue;
        }
        // The 4-connected piece from `start`, breadth first.
        let mut piece = vec![start as u32];
        taken[start] = true;
        let mut next = 0;
        while let Some(&p) = piece.get(next) {
            next += 1;
            let (x, y) = (p as usize % width, p as usize / width);
            let neighbours = [
                (x > 0).then(|| p as usize - 1),
                (x + 1 < width).then(|| p as usize + 1),
                (y > 0).then(|| p as usize - width),
                (y + 1 < height).then(|| p as usize + width),
            ];
            for q in neighbours.into_iter().flatten() {
                if inside[q] && !taken[q] {
                    taken[q] = true;
                    piece.push(q as u32);
                }
            }
        }
        if piece.iter().any(|&p| interior[p as usize]) {
            kept.extend(piece);
        }
    }
    kept.sort_unstable();
    kept
}

/// The regions of one view from its boxes (photo pixels of the photo `geometry` describes)
/// on its pointmap in its own camera frame: see the module comment. After them the
/// planes the pointmap shows where no box is ([`planes_no_box_took`]): with
/// `unboxed_planes` all of them, else only floors and ceilings.
pub(crate) fn regions_from_boxes(
    map: &Pointmap,
    boxes: &[DetectionBox],
    geometry: &NetworkGeometry,
    unboxed_planes: bool,
) -> Result<ViewDetections> {
    let (w, h) = (map.width as usize, map.height as usize);
    // A box's plane takes the pixels within the tolerance of it, widened to three times a
    // noisy pointmap's own noise (a network's points scatter about their planes).
    let tolerance = BOX_PLANE_TOLERANCE.max(NOISE_TOLERANCE_FACTOR * relative_noise(map));
    // Per pixel: (relative distance to the closest box plane, that box).
    let mut best: Vec<Option<(f64, usize)>> = vec![None; w * h];
    for (b, detection) in boxes.iter().enumerate() {
        let [x1, y1, x2, y2] = detection.rect_px;
        let to_column = |x: f64| (x * geometry.scale - geometry.crop_x).clamp(0.0, w as f64);
        let to_row = |y: f64| (y * geometry.scale - geometry.crop_y).clamp(0.0, h as f64);
        let (c0, c1) = (
            to_column(x1).floor() as usize,
            to_column(x2).ceil() as usize,
        );
        let (r0, r1) = (to_row(y1).floor() as usize, to_row(y2).ceil() as usize);
        let inside: Vec<usize> = (r0..r1)
            .flat_map(|r| (c0..c1).map(move |c| r * w + c))
            .filter(|&i| map.is_valid(i))
            .collect();
        if inside.len() < MIN_REGION_PIXELS {
            continue;
        }
        let points: Vec<DVec3> = inside.iter().map(|&i| vec3(map.points[i])).collect();
        let mut depths: Vec<f64> = points.iter().map(|p| p.length()).collect();
        depths.sort_by(f64::total_cmp);
        let median_depth = depths[depths.len() / 2];
        let options = RobustPlaneOptions {
            inlier_threshold: tolerance * median_depth,
            seed: b as u64,
            ..RobustPlaneOptions::default()
        };
        let fit = fit_plane_robust(&points, &vec![1.0; points.len()], &options)?;
        for (&i, p) in inside.iter().zip(&points) {
            let relative = fit.plane.signed_distance(*p).abs() / p.length().max(1e-12);
            if relative < tolerance && best[i].is_none_or(|(d, _)| relative < d) {
                best[i] = Some((relative, b));
            }
        }
    }
    let mut pixels: Vec<Vec<u32>> = vec![Vec::new(); boxes.len()];
    for (i, assigned) in best.iter().enumerate() {
        if let Some((_, b)) = assigned {
            pixels[*b].push(i as u32);
        }
    }
    let pixels: Vec<Vec<u32>> = pixels
        .into_iter()
        .map(|p| without_strips(&p, w, h))
        .collect();
    let mut regions: Vec<PlaneRegion> = boxes
        .iter()
        .zip(pixels)
        .filter(|(_, p)| p.len() >= MIN_REGION_PIXELS)
        .enumerate()
        .map(|(id, (detection, pixels))| PlaneRegion {
            id,
            kind: detection.kind,
            score: detection.score as f32,
            pixels,
            outside_boxes: false,
        })
        .collect();
    // Without `unboxed_planes` only a floor or ceiling no box took is offered: g2 uses it
    // where no box of the room's photos gave one (a room has exactly one of each, so it
    // cannot double a plane; `layout::merge`).
    let mut unboxed = planes_no_box_took(map, &regions, tolerance)?;
    if !unboxed_planes {
        unboxed.retain(|r| matches!(r.kind, PlaneKind::Floor | PlaneKind::Ceiling));
        for (i, region) in unboxed.iter_mut().enumerate() {
            region.id = regions.len() + i;
        }
    }
    regions.extend(unboxed);
    Ok(ViewDetections {
        width: map.width,
        height: map.height,
        regions,
    })
}

/// Smallest part of a view, as a fraction of its valid pixels, that a plane of the
/// pointmap no box took must cover to become a region of its own.
pub const UNBOXED_MIN_FRACTION: f64 = 0.03;
/// Smallest fraction of such a plane's pixels that no box region holds.
pub const UNBOXED_MIN_FREE: f64 = 0.8;
/// Largest angle between such a plane and a box region's plane of the same view for the
/// two to be one plane (then the box already has it), degrees.
pub const UNBOXED_SAME_PLANE_DEG: f64 = 5.0;

/// The least-squares plane of some pixels' points, oriented towards the camera.
fn plane_of_pixels(map: &Pointmap, pixels: &[u32]) -> Result<crate::geom::Plane> {
    let points: Vec<DVec3> = pixels
        .iter()
        .map(|&p| vec3(map.points[p as usize]))
        .collect();
    let (plane, _) = crate::geom::fit_plane_weighted(&points, &vec![1.0; points.len()])?;
    Ok(plane.oriented_towards(DVec3::ZERO))
}

/// The planes the pointmap shows that no box took, as regions numbered after `taken`'s:
/// [`planes_from_pointmap`] regions with at least [`UNBOXED_MIN_FREE`] of their pixels
/// outside every box region, those pixels covering [`UNBOXED_MIN_FRACTION`] of the view,
/// and on no box region's plane (within [`UNBOXED_SAME_PLANE_DEG`] and `tolerance` of the
/// depth: the part of a wall its box left out is not a second wall). Their kind is the
/// pointmap's (by gravity), their score 0. A detector misses boxes (NonCuboid's recall
/// is not 1), and a wall that one photo alone sees is lost with its box.
///
/// [`planes_from_pointmap`]: super::planes_from_pointmap::planes_from_pointmap
fn planes_no_box_took(
    map: &Pointmap,
    taken: &[PlaneRegion],
    tolerance: f64,
) -> Result<Vec<PlaneRegion>> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut free = vec![true; w * h];
    for region in taken {
        for &p in &region.pixels {
            if let Some(f) = free.get_mut(p as usize) {
                *f = false;
            }
        }
    }
    let valid = (0..w * h).filter(|&i| map.is_valid(i)).count();
    let min_pixels = (UNBOXED_MIN_FRACTION * valid as f64).ceil() as usize;
    let candidates: Vec<PlaneRegion> = super::planes_from_pointmap::planes_from_pointmap(map)?
        .regions
        .into_iter()
        .filter_map(|region| {
            let untaken: Vec<u32> = region
                .pixels
                .iter()
                .copied()
                .filter(|&p| free[p as usize])
                .collect();
            let enough = untaken.len() >= min_pixels
                && untaken.len() as f64 >= UNBOXED_MIN_FREE * region.pixels.len() as f64;
            let pixels = if enough {
                without_strips(&untaken, w, h)
            } else {
                Vec::new()
            };
            (pixels.len() >= min_pixels).then_some(PlaneRegion { pixels, ..region })
        })
        .collect();
    if candidates.is_empty() {
        return Ok(Vec::new());
    }
    let box_planes: Vec<(crate::geom::Plane, f64)> = taken
        .iter()
        .map(|r| {
            let depth = r
                .pixels
                .iter()
                .map(|&p| vec3(map.points[p as usize]).length())
                .sum::<f64>()
                / r.pixels.len().max(1) as f64;
            plane_of_pixels(map, &r.pixels).map(|plane| (plane, depth))
        })
        .collect::<Result<_>>()?;
    let cos_same = UNBOXED_SAME_PLANE_DEG.to_radians().cos();
    let mut out = Vec::new();
    for candidate in candidates {
        let plane = plane_of_pixels(map, &candidate.pixels)?;
        let centroid = candidate
            .pixels
            .iter()
            .map(|&p| vec3(map.points[p as usize]))
            .sum::<DVec3>()
            / candidate.pixels.len() as f64;
        let on_a_box_plane = box_planes.iter().any(|(other, depth)| {
            plane.normal.dot(other.normal) >= cos_same
                && other.signed_distance(centroid).abs()
                    <= 2.0 * tolerance * depth.max(centroid.length())
        });
        if !on_a_box_plane {
            out.push(PlaneRegion {
                id: taken.len() + out.len(),
                score: 0.0,
                outside_boxes: true,
                ..candidate
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 512×288 view (OpenCV camera frame, focal 256 px, centred) whose ray `r` (z = 1)
    /// meets a surface at `r · depth(r)`.
    fn view_of(depth: impl Fn(DVec3) -> f64) -> Pointmap {
        let (w, h) = (512usize, 288usize);
        let f = w as f64 / 2.0;
        let points: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let ray = DVec3::new(
                    ((i % w) as f64 + 0.5 - w as f64 / 2.0) / f,
                    ((i / w) as f64 + 0.5 - h as f64 / 2.0) / f,
                    1.0,
                );
                let p = ray * depth(ray);
                [p.x as f32, p.y as f32, p.z as f32]
            })
            .collect();
        Pointmap::new(w as u32, h as u32, points, vec![10.0; w * h]).unwrap()
    }

    /// Depth along a ray (z = 1) whose `component` along a plane's normal axis is given, to
    /// that plane `distance` away on the positive side; infinite where the ray points away.
    fn depth_to(component: f64, distance: f64) -> f64 {
        if component > 0.0 {
            distance / component
        } else {
            f64::INFINITY
        }
    }

    /// A view of a corner: a wall 3 m ahead, and a side wall 1.2 m to the right where it
    /// is nearer; with the column where the two meet.
    fn corner() -> (Pointmap, usize) {
        let map = view_of(|ray| 3.0f64.min(depth_to(ray.x, 1.2)));
        // The side wall starts where ray.x = 1.2 / 3.
        (map, (256.0 + 0.4 * 256.0) as usize)
    }

    #[test]
    fn a_plane_no_box_took_is_a_region_only_when_asked_for() {
        let (map, crease) = corner();
        let geometry = NetworkGeometry::for_image(512, 288).unwrap();
        // The detector saw the wall ahead and missed the side wall.
        let boxes = [DetectionBox {
            rect_px: [0.0, 0.0, crease as f64, 288.0],
            score: 0.9,
            kind: PlaneKind::Wall,
        }];
        let plain = regions_from_boxes(&map, &boxes, &geometry, false).unwrap();
        assert_eq!(plain.regions.len(), 1);
        assert!(!plain.regions[0].outside_boxes);
        let filled = regions_from_boxes(&map, &boxes, &geometry, true).unwrap();
        assert_eq!(
            filled.regions.len(),
            2,
            "{:?}",
            filled
                .regions
                .iter()
                .map(|r| r.pixels.len())
                .collect::<Vec<_>>()
        );
        let side = &filled.regions[1];
        assert!(side.outside_boxes);
        assert_eq!(side.kind, PlaneKind::Wall);
        assert_eq!(side.id, 1);
        let side_pixels = (512 - crease) * 288;
        assert!(
            side.pixels.len() as f64 > 0.8 * side_pixels as f64,
            "{} of the side wall's {side_pixels} pixels",
            side.pixels.len()
        );
        assert!(side.pixels.iter().all(|&p| p as usize % 512 >= crease - 2));
        // The wall the box took is not found again.
        let boxed_both = [
            boxes[0],
            DetectionBox {
                rect_px: [crease as f64, 0.0, 512.0, 288.0],
                ..boxes[0]
            },
        ];
        let both = regions_from_boxes(&map, &boxed_both, &geometry, true).unwrap();
        assert_eq!(both.regions.len(), 2);
        assert!(both.regions.iter().all(|r| !r.outside_boxes));
    }

    /// The floor merged into the wall's box (NonCuboid merges neighbouring planes): the
    /// floor the pointmap shows is offered as a region no box took even without
    /// `unboxed_planes`, since g2 uses it only where no box gave a floor.
    #[test]
    fn a_floor_merged_into_a_walls_box_is_offered_as_a_plane_no_box_took() {
        let (w, h) = (512usize, 288usize);
        let f = w as f64 / 2.0;
        // A wall 4 m ahead, the floor 1.2 m below the camera (y down).
        let map = view_of(|ray| 4.0f64.min(depth_to(ray.y, 1.2)));
        let geometry = NetworkGeometry::for_image(512, 288).unwrap();
        let boxes = [DetectionBox {
            rect_px: [0.0, 0.0, 512.0, 288.0],
            score: 0.9,
            kind: PlaneKind::Wall,
        }];
        let regions = regions_from_boxes(&map, &boxes, &geometry, false)
            .unwrap()
            .regions;
        assert_eq!(regions.len(), 2, "{regions:?}");
        assert!(!regions[0].outside_boxes);
        let floor = &regions[1];
        assert!(floor.outside_boxes);
        assert_eq!((floor.kind, floor.id), (PlaneKind::Floor, 1));
        // The floor's rows are those below 1.2 / 4 of the focal length under the centre.
        let first_floor_row = (h as f64 / 2.0 + 0.3 * f).ceil() as usize;
        let floor_pixels = (h - first_floor_row) * w;
        assert!(
            floor.pixels.len() as f64 > 0.8 * floor_pixels as f64,
            "{} of the floor's {floor_pixels} pixels",
            floor.pixels.len()
        );
        assert!(
            floor
                .pixels
                .iter()
                .all(|&p| p as usize / w + 2 >= first_floor_row)
        );
    }

    /// A 20×12 image: a solid 8×8 block of a box's plane, and a 2-pixel-wide strip of
    /// another surface lying near that plane (a crease), not touching the block.
    #[test]
    fn a_box_keeps_its_solid_piece_and_drops_a_strip_along_a_crease() {
        let (w, h) = (20usize, 12usize);
        let block: Vec<u32> = (2..10)
            .flat_map(|y| (1..9).map(move |x| (y * w + x) as u32))
            .collect();
        let strip: Vec<u32> = (0..h)
            .flat_map(|y| (15..17).map(move |x| (y * w + x) as u32))
            .collect();
        let mut pixels: Vec<u32> = block.iter().chain(&strip).copied().collect();
        pixels.sort_unstable();
        assert_eq!(without_strips(&pixels, w, h), block);
        // A strip touching the block is part of its piece and stays.
        let touching: Vec<u32> = (2..10).map(|y| (y * w + 9) as u32).collect();
        let mut joined: Vec<u32> = block.iter().chain(&touching).copied().collect();
        joined.sort_unstable();
        assert_eq!(without_strips(&joined, w, h), joined);
        // Nothing but strips: nothing left.
        assert!(without_strips(&strip, w, h).is_empty());
    }
}
