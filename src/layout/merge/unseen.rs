//! The walls the photos do not see: clusters left out when the photos that look at
//! their place did not see them.

use super::*;

/// A wall cluster is left out when at least [`UNSEEN_MIN_LOOKERS`] photos look at its
/// place and fewer than this fraction of them saw it.
pub const UNSEEN_FRACTION: f64 = 0.1;
/// Photos that must look at a wall's place before its support is judged: below it, a wall
/// one photo saw stays (a small capture cannot tell).
pub const UNSEEN_MIN_LOOKERS: usize = 10;
/// Share of the image's width and height left out at each border when asking whether a
/// photo looks at a point.
pub(super) const LOOK_BORDER: f64 = 0.05;

/// The wall clusters of `segments` (their clusters assigned) that the photos looking at
/// their place do not see: a photo *looks at* a cluster when a member segment's midpoint
/// (world frame) projects inside its image, in front of it, with no segment of a cluster
/// seen by more photos crossing the line of sight on the floor plan (layout x-z, the
/// frame of `world_from_layout`). A wall the detector invented over furniture, or a
/// mislabelled region, is seen by one photo of the many that look there; a real wall by
/// most of them. A cluster seen by fewer than [`UNSEEN_FRACTION`] of the photos that see
/// the best-seen wall, whose every photo sees its place through a wall of better support
/// (a fit of points behind a wall, or a region mislabelled across surfaces), is left out
/// too. Clusters are judged from the best seen down, so only walls of better support
/// occlude.
pub(super) fn unseen_walls(
    views: &[ViewPlanes],
    segments: &[SegmentSteps],
    world_from_layout: &Pose,
) -> Vec<UnseenWall> {
    let layout_from_world = world_from_layout.inverse();
    let on_plan = |p: DVec3| {
        let q = layout_from_world.transform_point(p);
        DVec2::new(q.x, q.z)
    };
    let view_of = |v: usize| views.iter().find(|planes| planes.view == v);
    // Each view's camera inverted once: every cluster asks every view about its points.
    let cam_from_world: Vec<Pose> = views.iter().map(|v| v.world_from_cam.inverse()).collect();
    let mut clusters: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, s) in segments.iter().enumerate() {
        match clusters.iter_mut().find(|(c, _)| *c == s.cluster) {
            Some((_, members)) => members.push(i),
            None => clusters.push((s.cluster, vec![i])),
        }
    }
    let support = |members: &[usize]| {
        let mut seen: Vec<usize> = members.iter().map(|&i| segments[i].region.view).collect();
        seen.sort_unstable();
        seen.dedup();
        seen
    };
    let mut judged: Vec<(Vec<usize>, Vec<usize>)> = clusters
        .into_iter()
        .map(|(_, members)| (support(&members), members))
        .collect();
    judged.sort_by_key(|(seen, _)| std::cmp::Reverse(seen.len()));
    let best_support = judged.first().map_or(0, |(seen, _)| seen.len());
    let mut occluders: Vec<[DVec2; 2]> = Vec::new();
    let mut unseen = Vec::new();
    let mut k = 0;
    while k < judged.len() {
        // Clusters of one support are judged together, against better-seen walls only.
        let level = judged[k].0.len();
        let end = judged[k..]
            .iter()
            .position(|(seen, _)| seen.len() != level)
            .map_or(judged.len(), |n| k + n);
        let mut kept_segments = Vec::new();
        for (seen, members) in &judged[k..end] {
            // Each member's midpoint (world frame) and the camera that saw it.
            let sightings: Vec<(DVec3, DVec3)> = members
                .iter()
                .filter_map(|&i| {
                    let s = &segments[i];
                    let view = view_of(s.region.view)?;
                    let wall = view.walls.get(s.wall)?;
                    Some(((wall.ends[0] + wall.ends[1]) / 2.0, view.camera_centre))
                })
                .collect();
            let occluded = |camera: DVec3, p: DVec3| {
                let (a, b) = (on_plan(camera), on_plan(p));
                occluders.iter().any(|o| crosses(a, b, o[0], o[1]))
            };
            let behind_walls = (seen.len() as f64) < UNSEEN_FRACTION * best_support as f64
                && !sightings.is_empty()
                && sightings.iter().all(|&(p, camera)| occluded(camera, p));
            let looked_at_by = views
                .iter()
                .zip(&cam_from_world)
                .filter(|(v, cam_from_world)| {
                    seen.binary_search(&v.view).is_ok()
                        || sightings.iter().any(|&(p, _)| {
                            looks_at(v, cam_from_world, p) && !occluded(v.camera_centre, p)
                        })
                })
                .count();
            let rarely_seen = looked_at_by >= UNSEEN_MIN_LOOKERS
                && (seen.len() as f64) < UNSEEN_FRACTION * looked_at_by as f64;
            if rarely_seen || behind_walls {
                unseen.push(UnseenWall {
                    regions: members.iter().map(|&i| segments[i].region).collect(),
                    seen_by: seen.len(),
                    looked_at_by,
                    behind_walls,
                });
            } else {
                kept_segments.extend(members.iter().map(|&i| segments[i].snapped));
            }
        }
        occluders.extend(kept_segments);
        k = end;
    }
    unseen
}

/// Whether world point `p` is in front of view `v`'s camera (`cam_from_world`, the inverse
/// of its `world_from_cam`) and inside its image, less a border of [`LOOK_BORDER`].
pub(super) fn looks_at(v: &ViewPlanes, cam_from_world: &Pose, p: DVec3) -> bool {
    let q = cam_from_world.transform_point(p);
    if q.z <= 1e-9 {
        return false;
    }
    let k = &v.intrinsics;
    let (u, w) = (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy);
    let (width, height) = (k.width as f64, k.height as f64);
    u >= LOOK_BORDER * width
        && u <= (1.0 - LOOK_BORDER) * width
        && w >= LOOK_BORDER * height
        && w <= (1.0 - LOOK_BORDER) * height
}

/// Whether segment `a`–`b` crosses segment `c`–`d` strictly inside both (2D), away from
/// the sight line's ends (the camera and the wall's own midpoint).
pub(super) fn crosses(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let r = b - a;
    let s = d - c;
    let denominator = r.perp_dot(s);
    if denominator.abs() < 1e-12 {
        return false;
    }
    let t = (c - a).perp_dot(s) / denominator;
    let u = (c - a).perp_dot(r) / denominator;
    (0.02..=0.98).contains(&t) && (0.0..=1.0).contains(&u)
}
