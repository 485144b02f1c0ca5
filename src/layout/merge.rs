//! g2: floor and ceiling fused over views, and the multi-view wall merge.
//!
//! Walls are projected onto the floor plane (layout x-z, y up), rotated so the dominant
//! wall direction is the x axis (the angle is the circular mean of 4θ, which treats ±45°
//! and the four axis directions alike, instead of the reference's median of folded
//! angles), classified as along x, along z, or — for a wall more than the Manhattan
//! tolerance from both axes — into an *oblique* class of its own direction (oblique walls
//! within the tolerance of each other share a class), then snapped to their class
//! direction. Clustering follows the paper's Algorithm 1 ([`MergeMethod::Greedy`]) or
//! solves the same constraints globally by recursive minimum cuts
//! ([`MergeMethod::Global`]).
//!
//! Two segments of one class are *compatible* when their lines are closer than the merge
//! proximity and either their extents overlap or touch (within the intersection margin),
//! or no segment of another class crosses the line between their inner ends (within the
//! margin): a wall crossing there means the two are separate walls on one line (the arms
//! of a U-shaped room). Segments of the same view are compatible only when they touch —
//! a detection split in two — which keeps the paper's same-image exclusion for walls that
//! really are apart. Overlap-or-touch replaces the reference's "overlap ≥ 20 % of the
//! segment": a sliver of a wall seen at a corner overlaps its wall by less than that and
//! would fail the crossing test against the wall meeting it there.

use glam::{DMat3, DVec2, DVec3};

use super::Thresholds;
use super::gaps::{GapProbe, GapVerdict};
use super::min_cut::{components, minimum_cut};
use crate::geom::{Plane, Pose};
use crate::model::{
    Clusters, FittedPlane, MergeMethod, Orientation, Pointmap, RegionRef, SegmentSteps, UnseenWall,
    ViewPlanes,
};
use crate::{Error, Result};

/// Fuses plane fits of one kind: weighted mean normal ([`FittedPlane::weight`]) (signs aligned with
/// `reference`), then the weighted mean offset of the members' centroids.
fn fuse(fits: &[&FittedPlane], reference: DVec3) -> Option<Plane> {
    let normal: DVec3 = fits
        .iter()
        .map(|f| f.plane.normal * f.plane.normal.dot(reference).signum() * f.weight)
        .sum();
    let normal = normal.try_normalize()?;
    let total: f64 = fits.iter().map(|f| f.weight).sum();
    let offset = fits
        .iter()
        .map(|f| -normal.dot(f.centroid) * f.weight)
        .sum::<f64>()
        / total;
    Some(Plane { normal, offset })
}

fn angle_of(v: DVec2) -> f64 {
    v.y.atan2(v.x)
}

/// Folds a line angle into (−π/2, π/2].
fn fold_line(a: f64) -> f64 {
    let mut a = a % std::f64::consts::PI;
    if a <= -std::f64::consts::FRAC_PI_2 {
        a += std::f64::consts::PI;
    } else if a > std::f64::consts::FRAC_PI_2 {
        a -= std::f64::consts::PI;
    }
    a
}

/// Weighted circular mean of `k·θ`, divided by k (k = 4: Manhattan axes, k = 2: lines).
fn circular_mean(angles: &[(f64, f64)], k: f64) -> Option<f64> {
    let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), (a, w)| {
        (s + w * (k * a).sin(), c + w * (k * a).cos())
    });
    (s.abs() + c.abs() > 1e-12).then(|| s.atan2(c) / k)
}

/// Intersection of the line `{x : m·x = p}` (direction u) with segment t (snapped, with
/// margin): the coordinate along u of the crossing, if t crosses within its extent.
fn crossing(u: DVec2, position: f64, t: &SegmentSteps, margin: f64) -> Option<f64> {
    let m = DVec2::new(-u.y, u.x);
    let denominator = m.dot(t.direction);
    if denominator.abs() < 1e-9 {
        return None;
    }
    // Point on t: a + s·d_t with a = the snapped start's base; solve m·(a + s d) = p.
    let start = t.snapped[0];
    let s = (position - m.dot(start)) / denominator;
    let x = start + t.direction * s;
    let along_t = x.dot(t.direction);
    (along_t >= t.extent.0 - margin && along_t <= t.extent.1 + margin).then_some(x.dot(u))
}

struct Compatibility<'a> {
    segments: &'a [SegmentSteps],
    thresholds: &'a Thresholds,
    /// What the pointmaps show in gaps along wall lines, when the merge has them.
    gaps: Option<&'a GapProbe<'a>>,
}

impl Compatibility<'_> {
    /// Overlap of two intervals (negative: the gap).
    fn overlap(a: (f64, f64), b: (f64, f64)) -> f64 {
        a.1.min(b.1) - a.0.max(b.0)
    }

    /// Whether a segment of another class crosses the line at `position` between the
    /// inner ends of the two extents.
    fn crossed(
        &self,
        class: Orientation,
        u: DVec2,
        position: f64,
        a: (f64, f64),
        b: (f64, f64),
    ) -> bool {
        // The first extent along the line, then the second.
        let (first, second) = if a.0 <= b.0 { (a, b) } else { (b, a) };
        let (g0, g1) = (first.1.min(second.0), first.1.max(second.0));
        let margin = self.thresholds.intersection_margin;
        // Beyond a piece's inner end by at most the margin and less than half the piece:
        // a wall meeting a short piece at its far end is that piece's corner, not a wall
        // between the pieces.
        let before = margin.min(0.5 * (first.1 - first.0).max(0.0));
        let after = margin.min(0.5 * (second.1 - second.0).max(0.0));
        self.segments
            .iter()
            .filter(|t| t.orientation != class)
            .filter_map(|t| crossing(u, position, t, margin))
            .any(|x| x >= g0 - before && x <= g1 + after)
    }

    /// Whether a segment (or cluster) with `(position, extent)` may join another: their
    /// lines are close and they overlap or touch (within the margin), or the gap between
    /// them is not crossed by a wall of another class.
    fn compatible(
        &self,
        class: Orientation,
        u: DVec2,
        a: (f64, (f64, f64)),
        b: (f64, (f64, f64)),
    ) -> bool {
        let t = self.thresholds;
        if (a.0 - b.0).abs() >= t.merge_proximity {
            return false;
        }
        Self::touching(a.1, b.1, t.intersection_margin)
            || (!self.crossed(class, u, (a.0 + b.0) / 2.0, a.1, b.1)
                && !self.interrupted(u, (a.0 + b.0) / 2.0, a.1, b.1))
    }

    /// Whether the photos show something other than the wall in the gap between the
    /// extents `a` and `b` on the line at `position` ([`GapVerdict::Interrupted`]): two
    /// walls on one plane.
    fn interrupted(&self, u: DVec2, position: f64, a: (f64, f64), b: (f64, f64)) -> bool {
        let Some(gaps) = self.gaps else {
            return false;
        };
        let (from, to) = (a.1.min(b.1), a.0.max(b.0));
        let margin = self.thresholds.intersection_margin;
        to - from > 2.0 * margin
            && gaps.verdict(u, position, (from + margin, to - margin)) == GapVerdict::Interrupted
    }

    /// Whether two extents overlap or their gap is within `margin`.
    fn touching(a: (f64, f64), b: (f64, f64), margin: f64) -> bool {
        Self::overlap(a, b) >= -margin
    }

    /// Two segments of one view may only be one wall when they touch (a detection split
    /// in two), or when they lie on one line (within half the merge proximity) and no
    /// wall of another class crosses the gap between them (one wall seen as two regions,
    /// with an occluder or a band of low confidence between); otherwise the same-image
    /// exclusion holds.
    fn same_view_allowed(&self, a: &SegmentSteps, b: &SegmentSteps) -> bool {
        if a.region.view != b.region.view
            || Self::touching(a.extent, b.extent, self.thresholds.intersection_margin)
        {
            return true;
        }
        let position = (a.position + b.position) / 2.0;
        a.orientation == b.orientation
            && (a.position - b.position).abs() < 0.5 * self.thresholds.merge_proximity
            && !self.crossed(a.orientation, a.direction, position, a.extent, b.extent)
            && !self.interrupted(a.direction, position, a.extent, b.extent)
    }
}

/// g2: fuses floors and ceilings and clusters the walls of all views. With the views'
/// fused world pointmaps (`points_world`, indexed by view), two pieces of wall on one line
/// stay apart where the photos show something else in the gap between them
/// ([`GapProbe`]).
pub fn merge(
    views: &[ViewPlanes],
    up: DVec3,
    method: MergeMethod,
    thresholds: &Thresholds,
    points_world: Option<&[Pointmap]>,
) -> Result<Clusters> {
    if views.is_empty() {
        return Err(Error::Invalid("g2: no views to merge".into()));
    }
    let floors: Vec<&FittedPlane> = views.iter().flat_map(|v| &v.floors).collect();
    let ceilings: Vec<&FittedPlane> = views.iter().flat_map(|v| &v.ceilings).collect();
    let floor = fuse(&floors, up);
    let ceiling = fuse(&ceilings, -up);
    // Gravity from the fused floor and ceiling when there are any.
    let up = match (floor, ceiling) {
        (Some(f), Some(c)) => (f.normal - c.normal).try_normalize().unwrap_or(up),
        (Some(f), None) => f.normal,
        (None, Some(c)) => -c.normal,
        (None, None) => up,
    };
    // Layout axes before the Manhattan rotation: x from the first camera's x axis.
    let origin = match floor {
        Some(f) => f.project_point(views[0].camera_centre),
        None => views[0].camera_centre,
    };
    let seed_x = [DVec3::X, DVec3::Y, DVec3::Z]
        .into_iter()
        .map(|a| a - up * a.dot(up))
        .fold(DVec3::ZERO, |best, a| {
            if a.length() > best.length() { a } else { best }
        })
        .normalize();
    let x0 = seed_x;
    let z0 = x0.cross(up);
    // A right-handed layout frame has z = x × y.
    let to_2d = |p: DVec3, x: DVec3, z: DVec3| DVec2::new((p - origin).dot(x), (p - origin).dot(z));
    let walls: Vec<(RegionRef, usize, [DVec2; 2], f64)> = views
        .iter()
        .flat_map(|v| {
            v.walls.iter().enumerate().map(move |(i, w)| {
                let projected = [to_2d(w.ends[0], x0, z0), to_2d(w.ends[1], x0, z0)];
                (w.fit.region, i, projected, w.fit.weight)
            })
        })
        .collect();
    // The Manhattan rotation: circular mean of 4θ, refined on near-axis walls.
    let angles: Vec<(f64, f64)> = walls
        .iter()
        .map(|(_, _, p, w)| (angle_of(p[1] - p[0]), *w * (p[1] - p[0]).length()))
        .collect();
    let tolerance = thresholds.manhattan_tolerance_deg.to_radians();
    let mut alpha = circular_mean(&angles, 4.0).unwrap_or(0.0);
    for _ in 0..2 {
        let near: Vec<(f64, f64)> = angles
            .iter()
            .copied()
            .filter(|(a, _)| {
                let phi = fold_line(a - alpha);
                phi.abs() <= tolerance || (std::f64::consts::FRAC_PI_2 - phi.abs()) <= tolerance
            })
            .collect();
        if let Some(refined) = circular_mean(&near, 4.0) {
            alpha = refined;
        }
    }
    let x = x0 * alpha.cos() + z0 * alpha.sin();
    let world_from_layout = Pose::new(DMat3::from_cols(x, up, x.cross(up)), origin);
    // Orientation classes.
    let mut oblique: Vec<(f64, f64)> = Vec::new(); // (angle, total weight)
    let mut classes = Vec::with_capacity(walls.len());
    // Oblique classes come from segments long enough to fix a direction; a short
    // segment's direction is unreliable, so it takes the nearest axis instead.
    let mut order: Vec<usize> = (0..walls.len()).collect();
    order.sort_by(|&a, &b| {
        let len = |i: usize| (walls[i].2[1] - walls[i].2[0]).length();
        len(b).total_cmp(&len(a)).then(a.cmp(&b))
    });
    let mut assigned = vec![Orientation::AlongX; walls.len()];
    for &i in &order {
        let (angle, weight) = angles[i];
        let short = (walls[i].2[1] - walls[i].2[0]).length() < thresholds.merge_proximity;
        let phi = fold_line(angle - alpha);
        let class = if phi.abs() <= tolerance || (short && phi.abs() <= std::f64::consts::FRAC_PI_4)
        {
            Orientation::AlongX
        } else if std::f64::consts::FRAC_PI_2 - phi.abs() <= tolerance || short {
            Orientation::AlongZ
        } else {
            let found = oblique
                .iter()
                .position(|(a, _)| fold_line(phi - a).abs() <= tolerance);
            let k = match found {
                Some(k) => {
                    let (a, w) = oblique[k];
                    let wi = weight.max(1e-9);
                    let mean = circular_mean(&[(a, w), (phi, wi)], 2.0).unwrap_or(a);
                    oblique[k] = (mean, w + wi);
                    k
                }
                None => {
                    oblique.push((phi, weight.max(1e-9)));
                    oblique.len() - 1
                }
            };
            Orientation::Oblique(k)
        };
        assigned[i] = class;
    }
    classes.extend(assigned);
    let oblique_directions: Vec<DVec2> = oblique
        .iter()
        .map(|(a, _)| DVec2::new(a.cos(), a.sin()))
        .collect();
    let direction_of = |class: Orientation| match class {
        Orientation::AlongX => DVec2::X,
        Orientation::AlongZ => DVec2::Y,
        Orientation::Oblique(k) => oblique_directions[k],
    };
    let mut segments: Vec<SegmentSteps> = walls
        .iter()
        .zip(&classes)
        .map(|((region, wall, projected, _), &class)| {
            let rotate = |p: &DVec2| {
                DVec2::new(
                    p.x * alpha.cos() + p.y * alpha.sin(),
                    -p.x * alpha.sin() + p.y * alpha.cos(),
                )
            };
            let rotated = [rotate(&projected[0]), rotate(&projected[1])];
            let u = direction_of(class);
            let m = DVec2::new(-u.y, u.x);
            let position = (m.dot(rotated[0]) + m.dot(rotated[1])) / 2.0;
            let (a, b) = (u.dot(rotated[0]), u.dot(rotated[1]));
            let extent = (a.min(b), a.max(b));
            SegmentSteps {
                region: *region,
                wall: *wall,
                projected: *projected,
                rotated,
                orientation: class,
                direction: u,
                position,
                extent,
                snapped: [u * extent.0 + m * position, u * extent.1 + m * position],
                cluster: usize::MAX,
            }
        })
        .collect();
    let heights = layout_heights(views, floor, ceiling, &world_from_layout);
    let probe = points_world.map(|points| {
        GapProbe::new(
            views,
            points,
            world_from_layout,
            heights,
            thresholds.merge_proximity,
            thresholds.merge_proximity / 2.0,
        )
    });
    let assignment = {
        let check = Compatibility {
            segments: &segments,
            thresholds,
            gaps: probe.as_ref(),
        };
        match method {
            MergeMethod::Greedy => greedy(&check),
            MergeMethod::Global => global(&check),
        }
    };
    for (s, c) in segments.iter_mut().zip(assignment) {
        s.cluster = c;
    }
    join_opposite_faces(&mut segments, views, &world_from_layout, thresholds);
    let unseen = unseen_walls(views, &segments, &world_from_layout);
    segments.retain(|s| !unseen.iter().any(|u| u.regions.contains(&s.region)));
    Ok(Clusters {
        world_from_layout,
        manhattan_angle_rad: alpha,
        floor,
        floor_members: floors.iter().map(|f| f.region).collect(),
        ceiling,
        ceiling_members: ceilings.iter().map(|f| f.region).collect(),
        oblique_directions,
        segments,
        method,
        unseen,
    })
}

/// A cluster as [`join_opposite_faces`] compares them: its id, class, length-weighted
/// position, extent along its class direction, and the summed side (±1 each) of its
/// members' cameras along the line's normal.
type ClusterSummary = (usize, Orientation, f64, (f64, f64), f64);

/// Joins clusters that are one plane seen from its two sides: one class, lines within the
/// merge proximity, extents overlapping by more than the intersection margin, and the
/// cameras of one on the other side of the line from the other's. One room's photos
/// cannot see a wall's two faces (a partition between rooms is merged room by room), so
/// the two are one wall whose orientation a view got the wrong way round, and one plane
/// never appears twice with opposite normals.
fn join_opposite_faces(
    segments: &mut [SegmentSteps],
    views: &[ViewPlanes],
    world_from_layout: &Pose,
    thresholds: &Thresholds,
) {
    let layout_from_world = world_from_layout.inverse();
    let camera_on_plan = |view: usize| {
        views.iter().find(|v| v.view == view).map(|v| {
            let q = layout_from_world.transform_point(v.camera_centre);
            DVec2::new(q.x, q.z)
        })
    };
    loop {
        // Per cluster: class, direction, length-weighted position, extent, and the mean
        // side of its cameras along the line's normal.
        let mut ids: Vec<usize> = segments.iter().map(|s| s.cluster).collect();
        ids.sort_unstable();
        ids.dedup();
        let summary: Vec<ClusterSummary> = ids
            .iter()
            .filter_map(|&id| {
                let members: Vec<&SegmentSteps> =
                    segments.iter().filter(|s| s.cluster == id).collect();
                let first = members.first()?;
                let m = DVec2::new(-first.direction.y, first.direction.x);
                let length: f64 = members.iter().map(|s| s.length().max(1e-9)).sum();
                let position = members
                    .iter()
                    .map(|s| s.position * s.length().max(1e-9))
                    .sum::<f64>()
                    / length;
                let extent = members
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |e, s| {
                        (e.0.min(s.extent.0), e.1.max(s.extent.1))
                    });
                let side: f64 = members
                    .iter()
                    .filter_map(|s| camera_on_plan(s.region.view))
                    .map(|c| (m.dot(c) - position).signum())
                    .sum();
                Some((id, first.orientation, position, extent, side))
            })
            .collect();
        let pair = summary.iter().enumerate().find_map(|(i, a)| {
            summary[i + 1..].iter().find_map(|b| {
                let overlap = a.3.1.min(b.3.1) - a.3.0.max(b.3.0);
                (a.1 == b.1
                    && (a.2 - b.2).abs() < thresholds.merge_proximity
                    && overlap > thresholds.intersection_margin
                    && a.4 * b.4 < 0.0)
                    .then_some((a.0, b.0))
            })
        });
        let Some((keep, gone)) = pair else {
            break;
        };
        for s in segments.iter_mut().filter(|s| s.cluster == gone) {
            s.cluster = keep;
        }
    }
}

/// The floor's and the ceiling's heights in the layout frame (its y): from the fused
/// planes where the views saw them, else the lowest and highest wall inliers.
fn layout_heights(
    views: &[ViewPlanes],
    floor: Option<Plane>,
    ceiling: Option<Plane>,
    world_from_layout: &Pose,
) -> (f64, f64) {
    let origin = world_from_layout.translation;
    let up = world_from_layout.transform_vector(DVec3::Y);
    // The height above `origin` along `up` where `plane` crosses the vertical through it.
    let height_of = |plane: Plane| {
        let along = plane.normal.dot(up);
        (along.abs() > 1e-9).then(|| -plane.signed_distance(origin) / along)
    };
    let walls = views.iter().flat_map(|v| v.walls.iter());
    let origin_height = origin.dot(up);
    let lowest = walls
        .clone()
        .map(|w| w.height_range.0 - origin_height)
        .fold(f64::INFINITY, f64::min);
    let highest = walls
        .map(|w| w.height_range.1 - origin_height)
        .fold(f64::NEG_INFINITY, f64::max);
    (
        floor.and_then(height_of).unwrap_or(lowest),
        ceiling.and_then(height_of).unwrap_or(highest),
    )
}

/// A wall cluster is left out when at least [`UNSEEN_MIN_LOOKERS`] photos look at its
/// place and fewer than this fraction of them saw it.
pub const UNSEEN_FRACTION: f64 = 0.1;
/// Photos that must look at a wall's place before its support is judged: below it, a wall
/// one photo saw stays (a small capture cannot tell).
pub const UNSEEN_MIN_LOOKERS: usize = 10;
/// Share of the image's width and height left out at each border when asking whether a
/// photo looks at a point.
const LOOK_BORDER: f64 = 0.05;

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
fn unseen_walls(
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
fn looks_at(v: &ViewPlanes, cam_from_world: &Pose, p: DVec3) -> bool {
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
fn crosses(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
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

fn class_order(segments: &[SegmentSteps]) -> Vec<Orientation> {
    let mut classes: Vec<Orientation> = segments.iter().map(|s| s.orientation).collect();
    classes.sort();
    classes.dedup();
    classes
}

/// Algorithm 1: per class, segments sorted by position join the nearest compatible
/// cluster that holds no segment of their view (unless the two touch: a split
/// detection); a cluster's extent is the union of its members' extents and its position
/// their length-weighted mean.
fn greedy(check: &Compatibility) -> Vec<usize> {
    let segments = check.segments;
    let mut assignment = vec![usize::MAX; segments.len()];
    let mut next = 0;
    for class in class_order(segments) {
        let mut order: Vec<usize> = (0..segments.len())
            .filter(|&i| segments[i].orientation == class)
            .collect();
        order.sort_by(|&a, &b| {
            segments[a]
                .position
                .total_cmp(&segments[b].position)
                .then(a.cmp(&b))
        });
        struct State {
            id: usize,
            members: Vec<usize>,
            position: f64,
            length: f64,
            extent: (f64, f64),
        }
        let mut clusters: Vec<State> = Vec::new();
        for &s in &order {
            let seg = &segments[s];
            let u = seg.direction;
            let best = clusters
                .iter_mut()
                .filter(|c| {
                    c.members
                        .iter()
                        .all(|&m| check.same_view_allowed(&segments[m], seg))
                })
                .filter(|c| {
                    check.compatible(class, u, (c.position, c.extent), (seg.position, seg.extent))
                })
                .min_by(|a, b| {
                    (a.position - seg.position)
                        .abs()
                        .total_cmp(&(b.position - seg.position).abs())
                });
            match best {
                Some(c) => {
                    let w = seg.length().max(1e-9);
                    c.position = (c.position * c.length + seg.position * w) / (c.length + w);
                    c.length += w;
                    c.extent = (c.extent.0.min(seg.extent.0), c.extent.1.max(seg.extent.1));
                    c.members.push(s);
                    assignment[s] = c.id;
                }
                None => {
                    clusters.push(State {
                        id: next,
                        members: vec![s],
                        position: seg.position,
                        length: seg.length().max(1e-9),
                        extent: seg.extent,
                    });
                    assignment[s] = next;
                    next += 1;
                }
            }
        }
    }
    assignment
}

/// The global method: per class, the graph of compatible segment pairs, weighted by how
/// close and how overlapping they are; a connected part that still holds an incompatible
/// pair (two segments of one view, or a crossed gap) is split along its minimum cut,
/// recursively, until every part is consistent.
fn global(check: &Compatibility) -> Vec<usize> {
    let (segments, thresholds) = (check.segments, check.thresholds);
    let mut assignment = vec![usize::MAX; segments.len()];
    let mut next = 0;
    for class in class_order(segments) {
        let nodes: Vec<usize> = (0..segments.len())
            .filter(|&i| segments[i].orientation == class)
            .collect();
        let n = nodes.len();
        let mut weight = vec![vec![0.0; n]; n];
        let mut conflict = vec![vec![false; n]; n];
        for a in 0..n {
            for b in a + 1..n {
                let (sa, sb) = (&segments[nodes[a]], &segments[nodes[b]]);
                let ok = check.same_view_allowed(sa, sb)
                    && check.compatible(
                        class,
                        sa.direction,
                        (sa.position, sa.extent),
                        (sb.position, sb.extent),
                    );
                if ok {
                    let closeness =
                        1.0 - (sa.position - sb.position).abs() / thresholds.merge_proximity;
                    let shorter = sa.length().min(sb.length()).max(1e-9);
                    let overlap = Compatibility::overlap(sa.extent, sb.extent).max(0.0) / shorter;
                    weight[a][b] = closeness.max(1e-3) * (1.0 + overlap);
                    weight[b][a] = weight[a][b];
                } else {
                    conflict[a][b] = true;
                    conflict[b][a] = true;
                }
            }
        }
        let mut stack: Vec<Vec<usize>> = components(&(0..n).collect::<Vec<_>>(), &weight);
        while let Some(part) = stack.pop() {
            let consistent = part.iter().all(|&a| part.iter().all(|&b| !conflict[a][b]));
            if consistent || part.len() < 2 {
                for &a in &part {
                    assignment[nodes[a]] = next;
                }
                next += 1;
                continue;
            }
            let sub: Vec<Vec<f64>> = part
                .iter()
                .map(|&a| part.iter().map(|&b| weight[a][b]).collect())
                .collect();
            let side = minimum_cut(&sub);
            let (left, right): (Vec<usize>, Vec<usize>) =
                (0..part.len()).partition(|i| side.contains(i));
            for half in [left, right] {
                let half: Vec<usize> = half.into_iter().map(|i| part[i]).collect();
                stack.extend(components(&half, &weight));
            }
        }
    }
    assignment
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(view: usize, region: usize, extent: (f64, f64)) -> SegmentSteps {
        let ends = [DVec2::new(extent.0, 2.0), DVec2::new(extent.1, 2.0)];
        SegmentSteps {
            region: RegionRef { view, region },
            wall: region,
            projected: ends,
            rotated: ends,
            orientation: Orientation::AlongX,
            direction: DVec2::X,
            position: 2.0,
            extent,
            snapped: ends,
            cluster: usize::MAX,
        }
    }

    /// A wall of the other class (along z) at `x`, over `z` from `z.0` to `z.1`.
    fn across(view: usize, x: f64, z: (f64, f64)) -> SegmentSteps {
        let mut wall = segment(view, 0, z);
        wall.orientation = Orientation::AlongZ;
        wall.direction = DVec2::Y;
        wall.snapped = [DVec2::new(x, z.0), DVec2::new(x, z.1)];
        wall.position = x;
        wall
    }

    #[test]
    fn global_cut_beats_greedy_order_on_a_conflict() {
        // A and C: one view, 1 m apart on one line, with a wall of the other class
        // crossing between them (two walls). B, another view, touches A by 5 cm and
        // overlaps C by 50 cm: it belongs with C.
        let crossing_wall = across(2, 1.5, (1.0, 3.0));
        let segments = vec![
            segment(0, 0, (0.0, 1.0)),
            segment(1, 0, (0.95, 2.5)),
            segment(0, 1, (2.0, 3.0)),
            crossing_wall,
        ];
        let t = Thresholds::metric();
        let check = Compatibility {
            segments: &segments,
            thresholds: &t,
            gaps: None,
        };
        let greedy = greedy(&check);
        let global = global(&check);
        // Greedy (by position, ties by index): B joins A first, C is left alone.
        assert_eq!(greedy[0], greedy[1]);
        assert_ne!(greedy[1], greedy[2]);
        // The minimum cut separates A, the weaker link.
        assert_ne!(global[0], global[1]);
        assert_eq!(global[1], global[2]);
        // Same view, not touching, the gap crossed: never together.
        assert_ne!(global[0], global[2]);
    }

    #[test]
    fn one_view_seeing_one_wall_as_two_regions_gives_one_wall() {
        // One view, two regions 1 m apart on one line, nothing crossing between them.
        let segments = vec![segment(0, 0, (0.0, 1.0)), segment(0, 1, (2.0, 3.0))];
        let t = Thresholds::metric();
        let check = |segments: &[SegmentSteps]| {
            let check = Compatibility {
                segments,
                thresholds: &t,
                gaps: None,
            };
            [greedy(&check), global(&check)]
        };
        for clusters in check(&segments) {
            assert_eq!(clusters[0], clusters[1]);
        }
        // 15 cm apart across the line (a niche, a pillar): still two.
        let mut apart = segments.clone();
        apart[1].position = 2.15;
        for clusters in check(&apart) {
            assert_ne!(clusters[0], clusters[1]);
        }
    }

    #[test]
    fn a_wall_at_a_short_pieces_far_end_is_its_corner_not_a_wall_between() {
        // A (view 0) and a short piece B (view 1, 6 cm long) on one line, 1 m apart; a
        // wall of the other class meets the line at B's far end (the room's corner).
        let mut segments = vec![
            segment(0, 0, (0.0, 1.0)),
            segment(1, 0, (2.0, 2.06)),
            across(2, 2.06, (2.0, 4.0)),
        ];
        let t = Thresholds::metric();
        let clusters = |segments: &[SegmentSteps]| {
            let check = Compatibility {
                segments,
                thresholds: &t,
                gaps: None,
            };
            greedy(&check)
        };
        let together = clusters(&segments);
        assert_eq!(together[0], together[1]);
        // The same wall meeting the line inside the gap stands between them.
        segments[2] = across(2, 1.9, (2.0, 4.0));
        let apart = clusters(&segments);
        assert_ne!(apart[0], apart[1]);
    }

    #[test]
    fn angle_folding() {
        assert!(
            (fold_line(std::f64::consts::PI * 0.75) + std::f64::consts::PI * 0.25).abs() < 1e-12
        );
        let mean = circular_mean(
            &[(44f64.to_radians(), 1.0), ((-44f64).to_radians(), 1.0)],
            4.0,
        )
        .unwrap();
        // 44° and −44° are 2° either side of the 45° diagonal in 4θ space.
        assert!(
            (mean.abs() - 45f64.to_radians()).abs() < 1e-9,
            "{}",
            mean.to_degrees()
        );
    }
}
