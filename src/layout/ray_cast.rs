//! A CPU ray cast of a layout into a camera, for the metrics (not the wgpu `render`): the nearest layout plane and its z-depth per pixel.
//! Walls are their rectangles; floor and ceiling are unbounded planes (a closed room
//! bounds them by its walls).

use glam::{DVec2, DVec3};

use crate::geom::{Intrinsics, Pose};
use crate::model::{Layout, NO_PLANE};

/// Per pixel: index into `layout.planes` (or [`NO_PLANE`]) and z-depth (0 where none),
/// in the layout's length unit.
pub fn ray_cast_layout(
    layout: &Layout,
    world_from_cam: &Pose,
    intrinsics: &Intrinsics,
) -> (Vec<u16>, Vec<f32>) {
    let layout_from_cam = layout.world_from_layout.inverse().compose(world_from_cam);
    let origin = layout_from_cam.translation;
    let n = (intrinsics.width * intrinsics.height) as usize;
    let mut labels = vec![NO_PLANE; n];
    let mut depth = vec![0.0f32; n];
    let floor = layout
        .planes
        .iter()
        .position(|p| p.kind == crate::model::PlaneKind::Floor);
    let ceiling = layout
        .planes
        .iter()
        .position(|p| p.kind == crate::model::PlaneKind::Ceiling);
    for row in 0..intrinsics.height {
        for column in 0..intrinsics.width {
            let d: DVec3 = layout_from_cam.transform_vector(intrinsics.pixel_ray(column, row));
            let mut best = (f64::INFINITY, NO_PLANE);
            if let (Some(f), Some(y)) = (floor, layout.floor_y)
                && d.y < 0.0
            {
                let t = (y - origin.y) / d.y;
                if t > 0.0 && t < best.0 {
                    best = (t, f as u16);
                }
            }
            if let (Some(c), Some(y)) = (ceiling, layout.ceiling_y)
                && d.y > 0.0
            {
                let t = (y - origin.y) / d.y;
                if t > 0.0 && t < best.0 {
                    best = (t, c as u16);
                }
            }
            for (i, plane) in layout.planes.iter().enumerate() {
                let Some(wall) = &plane.wall else {
                    continue;
                };
                let m = DVec2::new(-wall.direction.y, wall.direction.x);
                let denominator = m.x * d.x + m.y * d.z;
                if denominator.abs() < 1e-12 {
                    continue;
                }
                let t = (wall.position - (m.x * origin.x + m.y * origin.z)) / denominator;
                if !(t > 0.0 && t < best.0) {
                    continue;
                }
                let p = origin + d * t;
                let along = wall.direction.x * p.x + wall.direction.y * p.z;
                if along >= wall.extent.0
                    && along <= wall.extent.1
                    && p.y >= wall.height.0.min(wall.height.1)
                    && p.y <= wall.height.1.max(wall.height.0)
                {
                    best = (t, i as u16);
                }
            }
            if best.1 != NO_PLANE {
                let i = (row * intrinsics.width + column) as usize;
                labels[i] = best.1;
                depth[i] = best.0 as f32;
            }
        }
    }
    (labels, depth)
}
