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

mod cluster;
#[cfg(test)]
mod tests;
mod unseen;

use cluster::*;
use unseen::*;
pub use unseen::{UNSEEN_FRACTION, UNSEEN_MIN_LOOKERS};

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

/// The floor (or ceiling) fits of a room to fuse: those of the detector's boxes, or,
/// where no box of any photo gave one, the planes of the pointmaps no box took. A room has
/// one floor and one ceiling, so a plane no box took fills a miss (a box merged into its
/// neighbour's in the one photo that shows it) and never doubles a plane.
fn boxed_first(fits: Vec<&FittedPlane>) -> Vec<&FittedPlane> {
    if fits.iter().any(|f| !f.outside_boxes) {
        fits.into_iter().filter(|f| !f.outside_boxes).collect()
    } else {
        fits
    }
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
    let floors = boxed_first(views.iter().flat_map(|v| &v.floors).collect());
    let ceilings = boxed_first(views.iter().flat_map(|v| &v.ceilings).collect());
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
