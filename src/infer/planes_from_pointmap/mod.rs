//! f1 without a detector network: plane regions found in a view's plane pointmap alone
//! (for users who have the pointmap network but no NonCuboid detector).
//!
//! Normals come from central differences of the camera-frame pointmap (a stencil of
//! [`STENCIL`] pixels), oriented towards the camera. Pixels whose stencil straddles a
//! crease get blended normals; they can form small extra regions along plane boundaries,
//! which the robust per-region fits of g1 reduce to one of the two planes. Regions grow breadth-first from the
//! most confident unvisited pixels over 4-neighbours whose normal is within
//! [`GROW_ANGLE_DEG`] of the region's mean normal and whose point lies within
//! [`DISTANCE_TOLERANCE`] of its depth of the region's plane. Regions smaller than
//! [`MIN_REGION_PIXELS`](super::oracle::MIN_REGION_PIXELS), or with fewer pixels than that
//! whose whole stencil window is theirs (strips along a crease, where the stencil blends
//! two planes), are dropped; regions that touch
//! across the thin unassigned strips at plane boundaries (within 4 pixels) and whose planes
//! agree (5°, 2 % of depth) are merged. Kind by gravity, taken as the camera's up (−y,
//! photos are upright): a normal within 20° of up is a floor if the plane is below the
//! camera, within 20° of down a ceiling if above, within 20° of horizontal a wall; anything
//! else (a slanted surface) is left out. Noisy pointmaps take windowed plane fits for their
//! normals and tolerances scaled by the measured noise ([`planes_from_pointmap`]); on an
//! exact map, so do the pixels whose small window is rough (quantised depth on a wall seen
//! at a grazing angle).

use glam::DVec3;

use crate::model::{PlaneKind, PlaneRegion, Pointmap, ViewDetections};
use crate::{Error, Result};

/// Half-width of the finite-difference stencil, pixels.
pub const STENCIL: usize = 2;
/// Largest angle between a pixel's normal and its region's mean normal, degrees.
pub const GROW_ANGLE_DEG: f64 = 10.0;
/// Largest distance of a pixel's point from its region's plane, as a fraction of the
/// point's distance from the camera.
pub const DISTANCE_TOLERANCE: f64 = 0.01;
/// Angle from gravity (or from horizontal, for walls) within which a kind is assigned.
pub const KIND_TOLERANCE_DEG: f64 = 20.0;

fn point(map: &Pointmap, i: usize) -> DVec3 {
    let p = map.points[i];
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Half-width of the window of the plane fits that give normals on noisy pointmaps.
pub const NOISY_WINDOW: usize = 5;
/// Smallest region on a noisy map, as a fraction of the map's pixels.
pub const NOISY_MIN_REGION_FRACTION: f64 = 0.015;
/// Relative noise (RMS distance to the local plane over the distance from the camera,
/// median over the map) above which the map counts as noisy. Exact depth quantised to
/// millimetres and resized (a depth image upsampled to the network's size) measures up to
/// 0.001 on rooms of 3–6 m; the realistic oracle measures 0.005 and the peer pair model
/// (`../shared/tools/peer_pairs.py`, level 1) 0.0018–0.0032 (30 views of 8 peer rooms).
pub const NOISY_ABOVE: f64 = 0.0015;
/// Relative residual of a pixel's small-window plane fit above which, on a map that is not
/// noisy, the pixel's normal comes from the wide window ([`NOISY_WINDOW`]): the stairs of
/// quantised depth on a wall seen at a grazing angle.
pub const ROUGH_PIXEL_ABOVE: f64 = 0.0005;

/// Per pixel, the normal of the least-squares plane of the valid points in the
/// (2 `radius` + 1)² window around it (towards the camera; zero where fewer than half the
/// window is valid) and that plane's RMS residual over the point's distance from the camera.
/// Window sums come from integral images, so the cost does not grow with the radius.
fn window_planes(map: &Pointmap, radius: usize) -> (Vec<DVec3>, Vec<f64>) {
    let (w, h) = (map.width as usize, map.height as usize);
    let stride = w + 1;
    // Integral images of 1, x, y, z, xx, xy, xz, yy, yz, zz.
    let mut sums = vec![[0f64; 10]; stride * (h + 1)];
    for y in 0..h {
        let mut row = [0f64; 10];
        for x in 0..w {
            let i = y * w + x;
            if map.is_valid(i) {
                let p = point(map, i);
                let v = [
                    1.0,
                    p.x,
                    p.y,
                    p.z,
                    p.x * p.x,
                    p.x * p.y,
                    p.x * p.z,
                    p.y * p.y,
                    p.y * p.z,
                    p.z * p.z,
                ];
                for k in 0..10 {
                    row[k] += v[k];
                }
            }
            let above = sums[y * stride + x + 1];
            let cell = &mut sums[(y + 1) * stride + x + 1];
            for k in 0..10 {
                cell[k] = above[k] + row[k];
            }
        }
    }
    let mut normals = vec![DVec3::ZERO; w * h];
    let mut residuals = vec![f64::NAN; w * h];
    let min_count = ((2 * radius + 1) * (2 * radius + 1)) as f64 / 2.0;
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !map.is_valid(i) {
                continue;
            }
            let (x0, x1) = (x.saturating_sub(radius), (x + radius + 1).min(w));
            let (y0, y1) = (y.saturating_sub(radius), (y + radius + 1).min(h));
            let mut s = [0f64; 10];
            for k in 0..10 {
                s[k] = sums[y1 * stride + x1][k]
                    - sums[y0 * stride + x1][k]
                    - sums[y1 * stride + x0][k]
                    + sums[y0 * stride + x0][k];
            }
            let n = s[0];
            if n < min_count {
                continue;
            }
            let m = DVec3::new(s[1], s[2], s[3]) / n;
            let c = nalgebra::Matrix3::new(
                s[4] / n - m.x * m.x,
                s[5] / n - m.x * m.y,
                s[6] / n - m.x * m.z,
                s[5] / n - m.x * m.y,
                s[7] / n - m.y * m.y,
                s[8] / n - m.y * m.z,
                s[6] / n - m.x * m.z,
                s[8] / n - m.y * m.z,
                s[9] / n - m.z * m.z,
            );
            let eigen = c.symmetric_eigen();
            let k = eigen.eigenvalues.imin();
            let v = eigen.eigenvectors.column(k);
            let Some(normal) = DVec3::new(v[0], v[1], v[2]).try_normalize() else {
                continue;
            };
            let p = point(map, i);
            normals[i] = if normal.dot(p) > 0.0 { -normal } else { normal };
            residuals[i] = eigen.eigenvalues[k].max(0.0).sqrt() / p.length().max(1e-12);
        }
    }
    (normals, residuals)
}

/// Plane regions of one view from its pointmap in its own camera frame (OpenCV axes).
///
/// On a noisy pointmap (median relative residual of 5×5 plane fits above [`NOISY_ABOVE`]),
/// normals come from plane fits over (2 [`NOISY_WINDOW`] + 1)² windows instead of central
/// differences, and the distance tolerances of growing and merging widen to 3 and 4 times
/// the measured noise.
pub fn planes_from_pointmap(map: &Pointmap) -> Result<ViewDetections> {
    map.check_finite("planes from pointmap")?;
    let (w, h) = (map.width as usize, map.height as usize);
    if w <= 2 * STENCIL || h <= 2 * STENCIL {
        return Err(Error::Invalid(format!(
            "planes from pointmap: a {w}×{h} pointmap is too small; the normals need at least {min}×{min} pixels (DUSt3R's are 512×288)",
            min = 2 * STENCIL + 1
        )));
    }
    let n = w * h;
    // Normals (zero where unknown).
    let mut normals = vec![DVec3::ZERO; n];
    for y in STENCIL..h - STENCIL {
        for x in STENCIL..w - STENCIL {
            let i = y * w + x;
            let (l, r, u, d) = (i - STENCIL, i + STENCIL, i - STENCIL * w, i + STENCIL * w);
            if ![i, l, r, u, d].iter().all(|&k| map.is_valid(k)) {
                continue;
            }
            let (pl, pr, pu, pd) = (point(map, l), point(map, r), point(map, u), point(map, d));
            let normal = (pr - pl).cross(pd - pu);
            if let Some(normal) = normal.try_normalize() {
                // Towards the camera (the origin).
                normals[i] = if normal.dot(point(map, i)) > 0.0 {
                    -normal
                } else {
                    normal
                };
            }
        }
    }
    let (_, small_residuals) = window_planes(map, STENCIL);
    let noise = median_finite(&small_residuals);
    let noisy = noise > NOISY_ABOVE;
    // On a noisy map the blended normals along plane boundaries form bands of their own;
    // bands are thin, planes are not.
    let min_pixels = if noisy {
        (NOISY_MIN_REGION_FRACTION * n as f64).ceil() as usize
    } else {
        super::oracle::MIN_REGION_PIXELS
    };
    // Pixels whose normal comes from the wide window on an exact map (below).
    let mut wide_normal = vec![false; n];
    let (grow_tolerance, merge_tolerance) = if noisy {
        let (window_normals, _) = window_planes(map, NOISY_WINDOW);
        normals = window_normals;
        (
            DISTANCE_TOLERANCE.max(3.0 * noise),
            0.02f64.max(4.0 * noise),
        )
    } else {
        // An exact map can still be rough in places: depth quantised and resized (a
        // depth image's millimetre steps, nearest-neighbour upsampled) puts the points of
        // a wall seen at a grazing angle on stairs whose central differences swing by tens
        // of degrees, so the wall shatters into strips and is lost. Where the small
        // window's plane fit leaves a residual above the noisy threshold, the pixel's
        // normal comes from the wide window's fit instead; elsewhere (most of an exact
        // map, every plane's interior) the stencil's sharper normal stays.
        let (window_normals, _) = window_planes(map, NOISY_WINDOW);
        for (i, residual) in small_residuals.iter().enumerate() {
            if *residual > ROUGH_PIXEL_ABOVE && window_normals[i] != DVec3::ZERO {
                normals[i] = window_normals[i];
                wide_normal[i] = true;
            }
        }
        (DISTANCE_TOLERANCE, 0.02)
    };
    let cos_grow = GROW_ANGLE_DEG.to_radians().cos();
    let mut label = vec![usize::MAX; n];
    let mut regions: Vec<Vec<u32>> = Vec::new();
    let mut seeds: Vec<usize> = (0..n).filter(|&i| normals[i] != DVec3::ZERO).collect();
    seeds.sort_by(|&a, &b| {
        map.confidence[b]
            .total_cmp(&map.confidence[a])
            .then(a.cmp(&b))
    });
    let mut queue = std::collections::VecDeque::new();
    for seed in seeds {
        if label[seed] != usize::MAX {
            continue;
        }
        let id = regions.len();
        let mut pixels = vec![seed as u32];
        label[seed] = id;
        let mut normal_sum = normals[seed];
        let mut centroid_sum = point(map, seed);
        queue.clear();
        queue.push_back(seed);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % w, i / w);
            let mean_normal = normal_sum.normalize_or_zero();
            let centroid = centroid_sum / pixels.len() as f64;
            for j in [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ]
            .into_iter()
            .flatten()
            {
                if label[j] != usize::MAX || normals[j] == DVec3::ZERO {
                    continue;
                }
                let p = point(map, j);
                let tolerance =
                    (grow_tolerance * p.length()).max(1e-3 * centroid.length().max(1e-9));
                if normals[j].dot(mean_normal) >= cos_grow
                    && (p - centroid).dot(mean_normal).abs() <= tolerance
                {
                    label[j] = id;
                    pixels.push(j as u32);
                    normal_sum += normals[j];
                    centroid_sum += p;
                    queue.push_back(j);
                }
            }
        }
        regions.push(pixels);
    }
    // Plane of each region: mean normal, centroid.
    // Mean normal and centroid of a set of pixels.
    let plane_of = |pixels: &[u32]| {
        let normal = pixels
            .iter()
            .map(|&p| normals[p as usize])
            .sum::<DVec3>()
            .normalize_or_zero();
        let centroid = pixels
            .iter()
            .map(|&p| point(map, p as usize))
            .sum::<DVec3>()
            / pixels.len() as f64;
        (normal, centroid)
    };
    let planes: Vec<(DVec3, DVec3, usize)> = regions
        .iter()
        .map(|pixels| {
            let (normal, centroid) = plane_of(pixels);
            (normal, centroid, pixels.len())
        })
        .collect();
    // Merge touching regions with agreeing planes (union-find).
    let mut parent: Vec<usize> = (0..regions.len()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let cos_merge = 5f64.to_radians().cos();
    for y in 0..h {
        for x in 0..w {
            let a = label[y * w + x];
            if a == usize::MAX || planes[a].2 < 4 {
                continue;
            }
            for step in 1..=4 {
                for j in [
                    (x + step < w).then(|| y * w + x + step),
                    (y + step < h).then(|| (y + step) * w + x),
                ]
                .into_iter()
                .flatten()
                {
                    let b = label[j];
                    if b == usize::MAX || b == a || planes[b].2 < 4 {
                        continue;
                    }
                    let (na, ca, _) = planes[a];
                    let (nb, cb, _) = planes[b];
                    let depth = ca.length().max(cb.length());
                    if na.dot(nb) >= cos_merge
                        && (cb - ca).dot(na).abs() <= merge_tolerance * depth
                        && (ca - cb).dot(nb).abs() <= merge_tolerance * depth
                    {
                        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                        if ra != rb {
                            parent[ra] = rb;
                        }
                    }
                }
            }
        }
    }
    let mut merged: std::collections::BTreeMap<usize, Vec<u32>> = std::collections::BTreeMap::new();
    for (r, pixels) in regions.into_iter().enumerate() {
        let top = root(&mut parent, r);
        merged.entry(top).or_default().extend(pixels);
    }
    let up = DVec3::NEG_Y; // OpenCV: y down; photos are upright.
    let cos_kind = KIND_TOLERANCE_DEG.to_radians().cos();
    let sin_kind = KIND_TOLERANCE_DEG.to_radians().sin();
    let mut out = Vec::new();
    for (_, mut pixels) in merged {
        if pixels.len() < min_pixels {
            continue;
        }
        pixels.sort_unstable();
        // A strip along a crease, where the stencil straddles two planes, or along the
        // image's edge, has (almost) no pixel whose whole stencil window is its own: it is
        // no plane of its own, and its points cannot orient one. A pixel whose normal
        // came from the wide window needs that whole window to be its region's (a crease
        // blends the wide window's normals over a wider band).
        let (width, height) = (map.width as usize, map.height as usize);
        let stencil_inside = interior_mask(&pixels, width, height, STENCIL);
        let wide_inside = if pixels.iter().any(|&p| wide_normal[p as usize]) {
            interior_mask(&pixels, width, height, NOISY_WINDOW)
        } else {
            Vec::new()
        };
        let interior = pixels
            .iter()
            .filter(|&&p| {
                let p = p as usize;
                if wide_normal[p] {
                    wide_inside[p]
                } else {
                    stencil_inside[p]
                }
            })
            .count();
        if interior < super::oracle::MIN_REGION_PIXELS {
            continue;
        }
        let (normal, centroid) = plane_of(&pixels);
        let along_up = normal.dot(up);
        let height = centroid.dot(up); // above the camera when positive
        let kind = if along_up >= cos_kind && height < 0.0 {
            PlaneKind::Floor
        } else if -along_up >= cos_kind && height > 0.0 {
            PlaneKind::Ceiling
        } else if along_up.abs() <= sin_kind {
            PlaneKind::Wall
        } else {
            continue;
        };
        out.push(PlaneRegion {
            id: out.len(),
            kind,
            score: 1.0,
            pixels,
            outside_boxes: false,
        });
    }
    Ok(ViewDetections {
        width: map.width,
        height: map.height,
        regions: out,
    })
}

/// A pointmap's noise: the median RMS residual of plane fits over 5×5 windows, relative to
/// the depth (0 for exact planes; 0.005 for the realistic oracle's per-pixel noise).
pub fn relative_noise(map: &Pointmap) -> f64 {
    let (_, small_residuals) = window_planes(map, STENCIL);
    median_finite(&small_residuals)
}

/// The median of the finite values (0 when there are none).
fn median_finite(values: &[f64]) -> f64 {
    let mut finite: Vec<f64> = values.iter().copied().filter(|r| r.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    finite.get(finite.len() / 2).copied().unwrap_or(0.0)
}

/// Per pixel of the `width × height` image: whether its square window of half-width
/// `radius` lies inside the image and inside `pixels` (indices). A window is 4-connected,
/// so an interior pixel's window lies inside one connected piece of `pixels`.
pub(crate) fn interior_mask(
    pixels: &[u32],
    width: usize,
    height: usize,
    radius: usize,
) -> Vec<bool> {
    let mut mask = vec![false; width * height];
    for &p in pixels {
        if let Some(m) = mask.get_mut(p as usize) {
            *m = true;
        }
    }
    // Rows first: a pixel is inside horizontally when its row window is all in.
    let run = |mask: &[bool], index: &dyn Fn(usize) -> usize, len: usize| -> Vec<bool> {
        let mut out = vec![false; len];
        let mut streak = 0usize;
        for k in 0..len {
            streak = if mask[index(k)] { streak + 1 } else { 0 };
            if streak > 2 * radius {
                out[k - radius] = true;
            }
        }
        out
    };
    let mut horizontal = vec![false; width * height];
    for y in 0..height {
        let row = run(&mask, &|x| y * width + x, width);
        horizontal[y * width..(y + 1) * width].copy_from_slice(&row);
    }
    let mut interior = vec![false; width * height];
    for x in 0..width {
        let column = run(&horizontal, &|y| y * width + x, height);
        for (y, inside) in column.into_iter().enumerate() {
            interior[y * width + x] = inside;
        }
    }
    interior
}

#[cfg(test)]
mod tests;
