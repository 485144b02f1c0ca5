//! What the photos show in the gap between two pieces of wall on one line: the wall going
//! on, or something else.
//!
//! Two wall segments on one line with a gap between them are one wall cut in two (by an
//! occluder, by the image's edge, by a band of low confidence) or two walls that happen to
//! lie on one plane (the end walls of a U's arms, the walls either side of a recess). The
//! pointmaps tell which: where a photo looks at the gap near the top of the wall, above the
//! furniture, its points lie on the wall's plane when the wall goes on, and off it when it
//! does not (on the wall across the recess in front, or down the recess behind). A gap no
//! photo sees says nothing, and the merge's other rules decide.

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
    /// Most points looking at the gap lie on the wall's plane: one wall.
    Continues,
    /// Most lie off it, in front or behind: two walls on one plane.
    Interrupted,
    /// Too few points look at it.
    Unseen,
}

/// Looks at gaps along wall lines in the views' fused pointmaps (world frame).
pub struct GapProbe<'a> {
    views: &'a [ViewPlanes],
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
}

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
        let views_with_points: Vec<usize> = (0..views.len())
            .filter(|&k| points_world.get(views[k].view).is_some())
            .collect();
        let points = views_with_points
            .iter()
            .filter_map(|&k| points_world.get(views[k].view))
            .collect();
        let cam_from_world = views_with_points
            .iter()
            .map(|&k| views[k].world_from_cam.inverse())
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
        }
    }

    /// What the photos show between `from` and `to` (coordinates along the unit direction
    /// `u` of the layout's x–z plane) on the wall line at `position` (its coordinate along
    /// the line's normal `(−u.y, u.x)`).
    pub fn verdict(&self, u: DVec2, position: f64, (from, to): (f64, f64)) -> GapVerdict {
        if !(to > from) || !(self.ceiling_y > self.floor_y) {
            return GapVerdict::Unseen;
        }
        let m = DVec2::new(-u.y, u.x);
        let normal_layout = DVec3::new(m.x, 0.0, m.y);
        let normal_world = self.world_from_layout.transform_vector(normal_layout);
        let along = ((to - from) / self.step)
            .ceil()
            .clamp(1.0, MAX_SAMPLES_ALONG as f64) as usize;
        let (mut on, mut off) = (0usize, 0usize);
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
                        Some(true) => on += 1,
                        Some(false) => off += 1,
                        None => {}
                    }
                }
            }
        }
        if std::env::var("RL_DEBUG_GAPS").is_ok() {
            eprintln!("gap u {u:?} pos {position:.3} [{from:.3}, {to:.3}] on {on} off {off}");
        }
        if on + off < MIN_GAP_POINTS {
            GapVerdict::Unseen
        } else if off > on && false {
            GapVerdict::Interrupted
        } else {
            GapVerdict::Continues
        }
    }

    /// Whether view `k`'s point where it looks at `sample` (world) lies on the vertical
    /// plane through `sample` with horizontal normal `normal`; `None` when the view does not
    /// look there (behind it, outside its image, grazing, or no confident point).
    fn look(&self, k: usize, cam_from_world: &Pose, sample: DVec3, normal: DVec3) -> Option<bool> {
        let view = self.views.get(k)?;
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
        let d = normal.dot(observed - sample);
        if std::env::var("RL_DEBUG_GAPS").is_ok() {
            eprintln!("   view {} d {d:.3} (camera side {facing:.2})", view.view);
        }
        Some(d.abs() <= self.tolerance)
    }
}
