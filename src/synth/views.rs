//! Photographer-like viewpoints: standing in the room, eye height, looking across it,
//! each view seeing several planes and overlapping an earlier one.

use glam::{DMat3, DVec2, DVec3};
use rand::Rng;

use super::footprint::{contains, distance_to_boundary};
use super::scene::RoomGeometry;
use crate::geom::{Intrinsics, Pose};

/// Low-resolution probe of one candidate view.
struct Probe {
    local_from_cam: Pose,
    /// Layout points seen (footprint frame).
    points: Vec<DVec3>,
    /// Pixels per layout face.
    face_pixels: Vec<usize>,
    /// Pixels showing furniture.
    furniture_pixels: usize,
}

/// OpenCV camera orientation looking along `forward` with z up, rolled by `roll_rad`.
pub fn look_rotation(forward: DVec3, roll_rad: f64) -> DMat3 {
    let forward = forward.normalize();
    let right = forward.cross(DVec3::Z).normalize();
    let down = forward.cross(right);
    let roll = DMat3::from_axis_angle(forward, roll_rad);
    DMat3::from_cols(roll * right, roll * down, forward)
}

fn probe(room: &RoomGeometry, local_from_cam: Pose, k: &Intrinsics) -> Probe {
    let mut face_pixels = vec![0; room.face_count()];
    let mut points = Vec::with_capacity((k.width * k.height) as usize);
    let mut furniture_pixels = 0;
    for row in 0..k.height {
        for column in 0..k.width {
            let direction = local_from_cam.transform_vector(k.pixel_ray(column, row));
            let hit = room.cast(local_from_cam.translation, direction);
            if let Some(count) = face_pixels.get_mut(hit.layout_face as usize) {
                *count += 1;
            }
            if hit.t < hit.layout_t {
                furniture_pixels += 1;
            }
            points.push(local_from_cam.translation + direction * hit.layout_t);
        }
    }
    Probe {
        local_from_cam,
        points,
        face_pixels,
        furniture_pixels,
    }
}

/// Fraction of `a`'s layout points that `b` also sees (in its image, not occluded).
fn overlap(room: &RoomGeometry, a: &Probe, b: &Probe, k: &Intrinsics) -> f64 {
    let cam_from_local = b.local_from_cam.inverse();
    let seen = a
        .points
        .iter()
        .filter(|p| {
            let cam = cam_from_local.transform_point(**p);
            let Some(pixel) = k.project(cam) else {
                return false;
            };
            if !k.contains(pixel) {
                return false;
            }
            let direction = b.local_from_cam.transform_vector(k.ray(pixel.x, pixel.y));
            let (t, _) = room.cast_layout(b.local_from_cam.translation, direction);
            (t - cam.z).abs() < 0.01 * cam.z
        })
        .count();
    seen as f64 / a.points.len().max(1) as f64
}

/// Draws `count` viewpoints (`local_from_cam`, OpenCV axes) or `None` if the room does
/// not allow them within the attempt budget. Each view sees at least three layout planes
/// (two of them walls) with at least 3 % of its pixels each, has under 45 % furniture, is
/// not a near-duplicate of an earlier view, and shares at least 25 % of its layout points
/// with an earlier view, so the views form one connected overlap graph.
pub fn sample_views(
    room: &RoomGeometry,
    intrinsics: &Intrinsics,
    count: usize,
    rng: &mut impl Rng,
) -> Option<Vec<Pose>> {
    let probe_k = intrinsics.resized(64, 36);
    let (min, max) = room.footprint.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut accepted: Vec<Probe> = Vec::new();
    // 600 candidates are plenty for a few views; a walk-through of a hundred or more
    // needs more of them (the room's free spots and directions thin out).
    for _ in 0..600.max(40 * count) {
        if accepted.len() == count {
            break;
        }
        let eye_xy = DVec2::new(
            rng.random_range(min.x..max.x),
            rng.random_range(min.y..max.y),
        );
        if !contains(&room.footprint, eye_xy) || distance_to_boundary(&room.footprint, eye_xy) < 0.5
        {
            continue;
        }
        let clear_of_furniture = room.furniture.iter().all(|b| {
            eye_xy.x < b.min.x - 0.4
                || eye_xy.x > b.max.x + 0.4
                || eye_xy.y < b.min.y - 0.4
                || eye_xy.y > b.max.y + 0.4
        });
        if !clear_of_furniture {
            continue;
        }
        let eye = DVec3::new(
            eye_xy.x,
            eye_xy.y,
            rng.random_range(1.2..1.75f64).min(room.height_m - 0.4),
        );
        let target_xy = DVec2::new(
            rng.random_range(min.x..max.x),
            rng.random_range(min.y..max.y),
        );
        if !contains(&room.footprint, target_xy) || target_xy.distance(eye_xy) < 1.8 {
            continue;
        }
        let horizontal = (target_xy - eye_xy).normalize();
        let pitch = rng.random_range(-0.22..0.1f64);
        let forward = DVec3::new(
            horizontal.x * pitch.cos(),
            horizontal.y * pitch.cos(),
            pitch.sin(),
        );
        let roll = rng.random_range(-0.03..0.03);
        let candidate = probe(room, Pose::new(look_rotation(forward, roll), eye), &probe_k);
        let pixels = (probe_k.width * probe_k.height) as usize;
        let big = |n: &usize| *n * 100 >= pixels * 3;
        let planes_seen = candidate.face_pixels.iter().filter(|n| big(n)).count();
        let walls_seen = candidate.face_pixels[2..].iter().filter(|n| big(n)).count();
        if planes_seen < 3 || walls_seen < 2 || candidate.furniture_pixels * 100 > pixels * 45 {
            continue;
        }
        let duplicate = accepted.iter().any(|a| {
            a.local_from_cam.translation.distance(eye) < 0.6
                && a.local_from_cam
                    .rotation_angle_deg_to(&candidate.local_from_cam)
                    < 25.0
        });
        if duplicate {
            continue;
        }
        if !accepted.is_empty()
            && !accepted
                .iter()
                .any(|a| overlap(room, &candidate, a, &probe_k) >= 0.25)
        {
            continue;
        }
        accepted.push(candidate);
    }
    (accepted.len() == count).then(|| accepted.into_iter().map(|p| p.local_from_cam).collect())
}
