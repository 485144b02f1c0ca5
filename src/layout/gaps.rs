//! What the photos show in the gap between two pieces of wall on one line: the wall going
//! on, or something else.
//!
//! Two wall segments on one line with a gap between them are one wall cut in two (by an
//! occluder, by the image's edge, by a band of low confidence) or two walls that happen to
//! lie on one plane (the end walls of a U's arms, the walls either side of a recess). The
//! pointmaps tell which: where a photo looks at the gap near the top of the wall, above the
//! furniture, its points lie on the wall's plane when the wall goes on, and off it when it
//! does not: behind it (down the recess between the two walls) or in front. In front is
//! either the room's own wall closing a notch (the wall between a U's arms), with nothing
//! of the room between it and the line, or an occluder with the room going on behind it
//! (an L's inner corner hiding part of the far wall): floor seen between the line and the
//! occluder tells the second from the first. A gap no photo sees says nothing, and the
//! merge's other rules decide.

use std::sync::OnceLock;

use rustc_hash::{FxHashMap, FxHashSet};

use glam::{DVec2, DVec3};

use crate::geom::Pose;
use crate::model::{Pointmap, ViewPlanes};

/// The heights, as fractions from the floor to the ceiling, at which a gap is looked at:
/// near the top of the wall, above furniture and door heads.
pub const GAP_HEIGHTS: [f64; 3] = [0.84, 0.90, 0.96];
/// At least this many confident points must look at a gap for a verdict.
pub const MIN_GAP_POINTS: usize = 6;
/// A photo whose line of sight meets the wall's plane at a cosine below this (grazing)
/// says nothing about it.
const MIN_INCIDENCE_COS: f64 = 0.1;
/// At most this many samples along a gap.
const MAX_SAMPLES_ALONG: usize = 24;

/// What the photos show in a gap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GapVerdict {
    /// Most points looking at the gap lie on the wall's plane, or a quarter of them (at
    /// least half of [`MIN_GAP_POINTS`]: the photos that do not see it there had it hidden):
    /// one wall.
    Continues,
    /// Most lie off it, in front or behind: two walls on one plane.
    Interrupted,
    /// Too few points look at it.
    Unseen,
}

/// Looks at gaps along wall lines in the views' fused pointmaps (world frame).
pub struct GapProbe<'a> {
    /// The views that have a pointmap.
    views: Vec<&'a ViewPlanes>,
    /// Per view of `views`, its fused world pointmap.
    points: Vec<&'a Pointmap>,
    /// Per view of `views`, its camera's inverse.
    cam_from_world: Vec<Pose>,
    world_from_layout: Pose,
    /// Floor and ceiling heights (layout y).
    floor_y: f64,
    ceiling_y: f64,
    /// A point within this of the wall's plane is on it (world units).
    tolerance: f64,
    /// The gap is sampled every this along the wall (world units).
    step: f64,
    /// Floor cells (layout x–z, of side `step`) holding at least
    /// [`MIN_POINTS_PER_FLOOR_CELL`] confident points at the floor's height; counted
    /// when first asked for ([`GapProbe::floor_cells`]).
    floor_cells: OnceLock<FxHashSet<(i64, i64)>>,
}

/// A floor cell counts as seen with at least this many confident points in it.
const MIN_POINTS_PER_FLOOR_CELL: usize = 3;
/// The room goes on behind an occluder when at least this many floor cells were seen
/// between the wall's line and it.
const MIN_FLOOR_CELLS_BEHIND_OCCLUDER: usize = 2;

impl<'a> GapProbe<'a> {
    /// A probe over `views` whose fused world pointmaps are `points_world` (indexed by
    /// view), in the layout frame `world_from_layout` with the floor and ceiling at layout
    /// heights `floor_y`, `ceiling_y`; points within `tolerance` of a plane are on it, and
    /// gaps are sampled every `step`. Views without a pointmap are left out.
    pub fn new(
        views: &'a [ViewPlanes],
        points_world: &'a [Pointmap],
        world_from_layout: Pose,
        (floor_y, ceiling_y): (f64, f64),
        tolerance: f64,
        step: f64,
    ) -> Self {
        let (views, points): (Vec<&ViewPlanes>, Vec<&Pointmap>) = views
            .iter()
            .filter_map(|view| Some((view, points_world.get(view.view)?)))
            .unzip();
        let cam_from_world = views
            .iter()
            .map(|view| view.world_from_cam.inverse())
            .collect();
        GapProbe {
            views,
            points,
            cam_from_world,
            world_from_layout,
            floor_y,
            ceiling_y,
            tolerance,
            step: step.max(1e-9),
            floor_cells: OnceLock::new(),
        }
    }

    /// The floor cells seen, counted on first use: only a gap mostly hidden by something
    /// in front of it asks, and the count scans every point of every view (most of g2's
    /// time at 50 views when it is done up front, on each kind edit).
    fn floor_cells(&self) -> &FxHashSet<(i64, i64)> {
        self.floor_cells.get_or_init(|| {
            count_floor_cells(
                &self.points,
                self.world_from_layout,
                self.floor_y,
                self.tolerance,
                self.step,
            )
        })
    }

    /// What the photos show between `from` and `to` (coordinates along the unit direction
    /// `u` of the layout's x–z plane) on the wall line at `position` (its coordinate along
    /// the line's normal `(−u.y, u.x)`).
    pub fn verdict(&self, u: DVec2, position: f64, (from, to): (f64, f64)) -> GapVerdict {
        if to.partial_cmp(&from) != Some(std::cmp::Ordering::Greater)
            || self.ceiling_y.partial_cmp(&self.floor_y) != Some(std::cmp::Ordering::Greater)
        {
            return GapVerdict::Unseen;
        }
        let m = DVec2::new(-u.y, u.x);
        let normal_layout = DVec3::new(m.x, 0.0, m.y);
        let normal_world = self.world_from_layout.transform_vector(normal_layout);
        let along = ((to - from) / self.step)
            .ceil()
            .clamp(1.0, MAX_SAMPLES_ALONG as f64) as usize;
        let (mut on, mut behind) = (0usize, 0usize);
        // In front: how far in front of the line, per sample, and on which side of it (the
        // looking camera's, along `m`: +1 or −1).
        let mut in_front: Vec<(f64, f64)> = Vec::new();
        for i in 0..along {
            let s = from + (to - from) * (i as f64 + 0.5) / along as f64;
            let plan = u * s + m * position;
            for fraction in GAP_HEIGHTS {
                let y = self.floor_y + fraction * (self.ceiling_y - self.floor_y);
                let sample = self
                    .world_from_layout
                    .transform_point(DVec3::new(plan.x, y, plan.y));
                for (k, cam_from_world) in self.cam_from_world.iter().enumerate() {
                    match self.look(k, cam_from_world, sample, normal_world) {
                        Some((d, _)) if d.abs() <= self.tolerance => on += 1,
                        Some((d, side)) if d > 0.0 => in_front.push((d, side)),
                        Some(_) => behind += 1,
                        None => {}
                    }
                }
            }
        }
        let off = behind + in_front.len();
        if on + off < MIN_GAP_POINTS {
            return GapVerdict::Unseen;
        }
        // Where some photos see the wall go on, others only had it hidden.
        if on >= off || (2 * on >= MIN_GAP_POINTS && 4 * on >= on + off) {
            return GapVerdict::Continues;
        }
        if behind >= in_front.len() {
            return GapVerdict::Interrupted;
        }
        // Mostly in front: the room's own wall closing a notch, or an occluder with the
        // room going on behind it, where some photo saw its floor.
        let mut depths: Vec<f64> = in_front.iter().map(|&(d, _)| d).collect();
        depths.sort_by(f64::total_cmp);
        let depth = depths[depths.len() / 2];
        // A surface farther in front than the gap is wide is taken for an occluder
        // casting its shadow on the wall, which says nothing about the wall. A notch that
        // deep usually shows its side walls, which the merge's crossing rule sees; one
        // whose sides were not detected is merged across (docs/evaluation.md).
        if depth > to - from {
            return GapVerdict::Unseen;
        }
        let side = if in_front.iter().map(|&(_, side)| side).sum::<f64>() >= 0.0 {
            1.0
        } else {
            -1.0
        };
        match self.floor_between(u, m * side, position * side, (from, to), depth) {
            Some(false) => GapVerdict::Interrupted,
            // The room goes on behind the occluder, or the strip is too small to tell.
            Some(true) | None => GapVerdict::Unseen,
        }
    }

    /// Whether floor was seen between the line at `position` (along its normal `m`,
    /// which points to the cameras' side) and `depth` in front of it, over the gap
    /// `from`–`to` along `u`, over its middle half (in front of the pieces' ends, which
    /// may stop short of the corners, lies the floor before them) and a cell from the
    /// line and from the occluder; `None` when that strip is less than two cells across
    /// either way (too small to tell).
    fn floor_between(
        &self,
        u: DVec2,
        m: DVec2,
        position: f64,
        (from, to): (f64, f64),
        depth: f64,
    ) -> Option<bool> {
        let mut seen: FxHashSet<(i64, i64)> = FxHashSet::default();
        let floor_cells = self.floor_cells();
        let inset = (0.25 * (to - from)).max(2.0 * self.step);
        let (along, across) = (to - from - 2.0 * inset, depth - 2.0 * self.step);
        if along < 2.0 * self.step || across < 2.0 * self.step {
            return None;
        }
        let mut s = from + inset;
        while s <= to - inset {
            let mut t = self.step;
            while t <= depth - self.step {
                let p = u * s + m * (position + t);
                let cell = (
                    (p.x / self.step).floor() as i64,
                    (p.y / self.step).floor() as i64,
                );
                if floor_cells.contains(&cell) {
                    seen.insert(cell);
                }
                t += self.step / 2.0;
            }
            s += self.step / 2.0;
        }
        Some(seen.len() >= MIN_FLOOR_CELLS_BEHIND_OCCLUDER)
    }

    /// How far in front of the vertical plane through `sample` (world; horizontal normal
    /// `normal`) view `k`'s point lies where it looks at `sample`, towards the view's
    /// camera (negative: behind the plane), and the camera's side of the plane along
    /// `normal` (±1); `None` when the view does not look there
    /// (behind it, outside its image, grazing, or no confident point).
    fn look(
        &self,
        k: usize,
        cam_from_world: &Pose,
        sample: DVec3,
        normal: DVec3,
    ) -> Option<(f64, f64)> {
        let view = *self.views.get(k)?;
        let points = self.points.get(k)?;
        let camera = view.camera_centre;
        let facing = normal.dot(camera - sample);
        if facing.abs() <= self.tolerance {
            return None;
        }
        let sight = (sample - camera).normalize_or_zero();
        if normal.dot(sight).abs() < MIN_INCIDENCE_COS {
            return None;
        }
        let pixel = view
            .intrinsics
            .project(cam_from_world.transform_point(sample))?;
        if !view.intrinsics.contains(pixel) {
            return None;
        }
        let (column, row) = (pixel.x as usize, pixel.y as usize);
        let (width, height) = (points.width as usize, points.height as usize);
        if column >= width || row >= height {
            return None;
        }
        let i = row * width + column;
        if !points.is_valid(i) {
            return None;
        }
        let p = points.points[i];
        let observed = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        Some((
            normal.dot(observed - sample) * facing.signum(),
            facing.signum(),
        ))
    }
}

/// The floor cells (layout x–z, of side `step_world`) holding at least
/// [`MIN_POINTS_PER_FLOOR_CELL`] confident points of `points` (world frame) within
/// `tolerance / 2` of the layout height `floor_y`, in the layout frame `world_from_layout`.
fn count_floor_cells(
    points: &[&Pointmap],
    world_from_layout: Pose,
    floor_y: f64,
    tolerance: f64,
    step_world: f64,
) -> FxHashSet<(i64, i64)> {
    let layout_from_world = world_from_layout.inverse();
    // One view per task. A point's layout height is checked first, alone, with a margin;
    // the cell's test is the whole transform's.
    type Counts = FxHashMap<(i64, i64), usize>;
    let height_row = layout_from_world.rotation.row(1);
    let height_offset = layout_from_world.translation.y;
    let count_view = |map: &&Pointmap| -> Counts {
        let mut counts = Counts::default();
        for (i, p) in map.points.iter().enumerate() {
            if !map.is_valid(i) {
                continue;
            }
            let p = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            if (height_row.dot(p) + height_offset - floor_y).abs() > tolerance / 2.0 + 1e-9 {
                continue;
            }
            let q = layout_from_world.transform_point(p);
            if (q.y - floor_y).abs() <= tolerance / 2.0 {
                *counts
                    .entry((
                        (q.x / step_world).floor() as i64,
                        (q.z / step_world).floor() as i64,
                    ))
                    .or_default() += 1;
            }
        }
        counts
    };
    use rayon::prelude::*;
    points
        .par_iter()
        .map(count_view)
        .reduce(Counts::default, |mut all, one| {
            for (cell, n) in one {
                *all.entry(cell).or_default() += n;
            }
            all
        })
        .into_iter()
        .filter(|&(_, n)| n >= MIN_POINTS_PER_FLOOR_CELL)
        .map(|(c, _)| c)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Intrinsics;

    /// One camera at the origin looking along +z (world = layout), whose every pixel sees
    /// the plane z = `depth_m`.
    fn view_of_plane_at(depth_m: f64) -> (ViewPlanes, Pointmap) {
        let intrinsics = Intrinsics::centred(64, 48, 40.0, 40.0).expect("valid intrinsics");
        let mut points = Vec::new();
        for row in 0..48 {
            for column in 0..64 {
                let ray = DVec3::new(
                    (column as f64 + 0.5 - intrinsics.cx) / intrinsics.fx,
                    (row as f64 + 0.5 - intrinsics.cy) / intrinsics.fy,
                    1.0,
                );
                let p = ray * depth_m;
                points.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        let pointmap = Pointmap::new(64, 48, points, vec![10.0; 64 * 48]).expect("a pointmap");
        let view = ViewPlanes {
            view: 0,
            camera_centre: DVec3::ZERO,
            world_from_cam: Pose::IDENTITY,
            intrinsics,
            floors: Vec::new(),
            ceilings: Vec::new(),
            walls: Vec::new(),
            rejected: Vec::new(),
        };
        (view, pointmap)
    }

    /// The gap x ∈ (−0.5, 0.5) on the wall line z = 5, floor at y = −1, ceiling at y = 1.
    fn verdict_and_whether_floor_was_counted(seen_depth_m: f64) -> (GapVerdict, bool) {
        let (view, pointmap) = view_of_plane_at(seen_depth_m);
        let views = [view];
        let points = [pointmap];
        let probe = GapProbe::new(&views, &points, Pose::IDENTITY, (-1.0, 1.0), 0.1, 0.05);
        let verdict = probe.verdict(DVec2::X, 5.0, (-0.5, 0.5));
        (verdict, probe.floor_cells.get().is_some())
    }

    /// The wall seen going on through the gap: one wall, and the floor (a scan of every
    /// point) is never counted; a surface 0.4 in front with no floor seen before it (the
    /// wall closing a notch): two walls, and the floor was counted to tell.
    #[test]
    fn the_floor_is_counted_only_for_a_gap_hidden_in_front() {
        assert_eq!(
            verdict_and_whether_floor_was_counted(5.0),
            (GapVerdict::Continues, false)
        );
        assert_eq!(
            verdict_and_whether_floor_was_counted(4.6),
            (GapVerdict::Interrupted, true)
        );
        // Behind the line (down a recess): two walls, no floor needed.
        assert_eq!(
            verdict_and_whether_floor_was_counted(5.6),
            (GapVerdict::Interrupted, false)
        );
    }
}
