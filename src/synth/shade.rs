//! Renders a view of a synthetic room: shaded, textured RGB, depth with furniture, and the
//! exact occlusion-free layout depth and face of every pixel.

use glam::{DVec2, DVec3};
use image::RgbImage;
use rayon::prelude::*;

use super::footprint::distance_to_boundary;
use super::scene::{DecalKind, RoomGeometry, Surface};
use crate::geom::{Intrinsics, Pose};
use crate::io::structured3d::DepthMillimetres;
use crate::{Error, Result};

/// One rendered view.
#[derive(Clone, Debug)]
pub struct RenderedView {
    /// The photo.
    pub rgb: RgbImage,
    /// Z-depth with furniture, uint16 millimetres; doors and windows seen in their
    /// reveals ([`DOOR_RECESS_M`], [`WINDOW_RECESS_M`]).
    pub depth_mm: DepthMillimetres,
    /// Exact z-depth of the nearest layout face (furniture ignored), metres, row-major.
    pub layout_depth_m: Vec<f32>,
    /// The nearest layout face per pixel: 0 floor, 1 ceiling, 2 + i wall i.
    pub layout_face: Vec<u16>,
}

fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// A deterministic hash of integers to `[0, 1)`.
fn hash01(a: i64, b: i64, seed: u64) -> f64 {
    let h =
        splitmix(seed ^ splitmix((a as u64).wrapping_mul(0x1000_0000_01B3) ^ splitmix(b as u64)));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise in `[0, 1)` on a unit lattice.
fn noise(x: f64, y: f64, seed: u64) -> f64 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let (xi, yi) = (xi as i64, yi as i64);
    let v00 = hash01(xi, yi, seed);
    let v10 = hash01(xi + 1, yi, seed);
    let v01 = hash01(xi, yi + 1, seed);
    let v11 = hash01(xi + 1, yi + 1, seed);
    let top = v00 + (v10 - v00) * sx;
    let bottom = v01 + (v11 - v01) * sx;
    top + (bottom - top) * sy
}

/// Two octaves of noise.
fn fractal(x: f64, y: f64, seed: u64) -> f64 {
    0.65 * noise(x, y, seed) + 0.35 * noise(2.1 * x + 5.3, 2.1 * y + 1.7, seed ^ 0xABCD)
}

struct Material {
    albedo: DVec3,
    emissive: DVec3,
}

fn floor_material(room: &RoomGeometry, p: DVec3, seed: u64) -> Material {
    const PLANK_WIDTH: f64 = 0.16;
    const PLANK_LENGTH: f64 = 1.4;
    let row = (p.y / PLANK_WIDTH).floor();
    let shift = hash01(row as i64, 7, seed) * PLANK_LENGTH;
    let along = (p.x + shift) / PLANK_LENGTH;
    let plank = along.floor();
    let tone = 0.72 + 0.5 * hash01(row as i64, plank as i64, seed);
    let grain = 1.0 + 0.1 * (p.x * 31.0 + 7.0 * fractal(p.x * 1.5, p.y * 14.0, seed)).sin();
    let seam = (p.y / PLANK_WIDTH).fract() < 0.035 || along.fract() < 0.006;
    let albedo = room.floor_colour * tone * grain * if seam { 0.5 } else { 1.0 };
    Material {
        albedo,
        emissive: DVec3::ZERO,
    }
}

/// How far behind its wall's face a door's leaf (0.12 m, hung in its frame's reveal) and
/// a window's glass (0.20 m, in the reveal of a wall's thickness) lie, metres: the
/// sensor depth (`depth.png`) sees them there, while the layout depth and the photo's
/// painting stay on the wall's plane.
pub const DOOR_RECESS_M: f64 = 0.12;
/// See [`DOOR_RECESS_M`].
pub const WINDOW_RECESS_M: f64 = 0.20;

/// The depth behind wall `wall`'s face of what a ray meeting it at `p` (room frame) sees:
/// a door's or window's recess inside one, else 0.
fn recess_behind_wall_m(room: &RoomGeometry, wall: usize, p: DVec3) -> f64 {
    let w = &room.walls[wall];
    let along = (DVec2::new(p.x, p.y) - w.a).dot((w.b - w.a).normalize());
    room.decals
        .iter()
        .filter(|d| d.wall == wall)
        .filter(|d| {
            (d.along_m.0..=d.along_m.1).contains(&along)
                && (d.height_m.0..=d.height_m.1).contains(&p.z)
        })
        .find_map(|d| match d.kind {
            DecalKind::Door => Some(DOOR_RECESS_M),
            DecalKind::Window => Some(WINDOW_RECESS_M),
            DecalKind::Picture => None,
        })
        .unwrap_or(0.0)
}

fn wall_material(room: &RoomGeometry, wall: usize, p: DVec3, seed: u64) -> Material {
    let w = &room.walls[wall];
    let along = (DVec2::new(p.x, p.y) - w.a).dot((w.b - w.a).normalize());
    let z = p.z;
    for decal in room.decals.iter().filter(|d| d.wall == wall) {
        let (s0, s1) = decal.along_m;
        let (z0, z1) = decal.height_m;
        if along < s0 || along > s1 || z < z0 || z > z1 {
            continue;
        }
        let edge = (along - s0).min(s1 - along).min(z - z0).min(z1 - z);
        return match decal.kind {
            DecalKind::Door => {
                let handle = (along - (s1 - 0.1)).hypot(z - 1.0) < 0.035;
                let panel = 0.9 + 0.1 * fractal(along * 3.0, z * 20.0, seed ^ 11);
                let albedo = if edge < 0.06 || handle {
                    decal.colour * 0.45
                } else {
                    decal.colour * panel
                };
                Material {
                    albedo,
                    emissive: DVec3::ZERO,
                }
            }
            DecalKind::Window => {
                let mid_s = (s0 + s1) / 2.0;
                let mid_z = (z0 + z1) / 2.0;
                let bar = (along - mid_s).abs() < 0.025 || (z - mid_z).abs() < 0.025;
                if edge < 0.06 || bar {
                    Material {
                        albedo: DVec3::splat(0.9),
                        emissive: DVec3::ZERO,
                    }
                } else {
                    let sky = 0.35 + 0.5 * (z - z0) / (z1 - z0);
                    let cloud = fractal(along * 2.0, z * 3.0, seed ^ 99);
                    Material {
                        albedo: DVec3::ZERO,
                        emissive: DVec3::new(0.55 + 0.3 * cloud, 0.7 + 0.2 * cloud, 0.95)
                            * (0.9 + sky),
                    }
                }
            }
            DecalKind::Picture => {
                let albedo = if edge < 0.04 {
                    DVec3::splat(0.08)
                } else {
                    let a = fractal(along * 3.0, z * 3.0, seed ^ 5);
                    let b = fractal(along * 5.0 + 3.0, z * 5.0, seed ^ 6);
                    decal.colour * (0.35 + 0.9 * a) + DVec3::new(0.2, 0.15, 0.05) * b
                };
                Material {
                    albedo,
                    emissive: DVec3::ZERO,
                }
            }
        };
    }
    let albedo = if z < 0.1 {
        DVec3::new(0.85, 0.84, 0.8)
    } else if z < 0.115 {
        DVec3::new(0.6, 0.6, 0.58)
    } else {
        room.wall_colour * (0.93 + 0.1 * fractal(along * 2.5, z * 2.5, seed ^ wall as u64))
    };
    Material {
        albedo,
        emissive: DVec3::ZERO,
    }
}

fn shade(
    room: &RoomGeometry,
    lamps: &[(DVec3, Vec<usize>)],
    p: DVec3,
    surface: Surface,
    seed: u64,
) -> DVec3 {
    let (material, normal, ao) = match surface {
        Surface::Face(0) => {
            let d = distance_to_boundary(&room.footprint, DVec2::new(p.x, p.y));
            (
                floor_material(room, p, seed),
                DVec3::Z,
                1.0 - 0.35 * (-d / 0.25).exp(),
            )
        }
        Surface::Face(1) => {
            let d = distance_to_boundary(&room.footprint, DVec2::new(p.x, p.y));
            (
                Material {
                    albedo: DVec3::splat(0.82)
                        * (0.97 + 0.05 * fractal(p.x * 4.0, p.y * 4.0, seed ^ 3)),
                    emissive: DVec3::ZERO,
                },
                DVec3::NEG_Z,
                1.0 - 0.3 * (-d / 0.3).exp(),
            )
        }
        Surface::Face(face) => {
            let wall = face as usize - 2;
            let m = p.z.min(room.height_m - p.z);
            (
                wall_material(room, wall, p, seed),
                room.walls[wall].plane.normal,
                1.0 - 0.3 * (-m / 0.2).exp(),
            )
        }
        Surface::Furniture(i, normal) => {
            let b = &room.furniture[i as usize];
            let tex = fractal(
                p.x * 6.0 + p.z * 3.0,
                p.y * 6.0 + p.z * 2.0,
                seed ^ (100 + i as u64),
            );
            let top = if normal.z > 0.5 { 1.12 } else { 1.0 };
            let ao = 1.0 - 0.35 * (-p.z / 0.12).exp();
            (
                Material {
                    albedo: b.colour * (0.85 + 0.25 * tex) * top,
                    emissive: DVec3::ZERO,
                },
                normal,
                ao,
            )
        }
    };
    let mut light = DVec3::splat(0.16 + 0.04 * normal.z);
    for (lamp, blockers) in lamps {
        let to_lamp = *lamp - p;
        let distance = to_lamp.length();
        let cos = normal.dot(to_lamp / distance);
        if cos <= 0.0 || room.occluded(p + normal * 1e-4, *lamp, blockers) {
            continue;
        }
        light += DVec3::new(1.0, 0.95, 0.86) * (1.3 * cos / (1.0 + 0.15 * distance * distance));
    }
    material.albedo * light * ao + material.emissive
}

/// One rendered row: RGB bytes, depth (mm), layout depth (m), layout face.
type RowBuffers = (Vec<u8>, Vec<u16>, Vec<f32>, Vec<u16>);

/// Entries of the tone curve table over `[0, 1]`.
const TONE_STEPS: usize = 4096;

/// Tone map `x / (1 + 0.12 x)` then gamma 1/2.2, tabulated over the mapped value.
fn tone_table() -> Vec<f64> {
    (0..=TONE_STEPS)
        .map(|i| (i as f64 / TONE_STEPS as f64).powf(1.0 / 2.2) * 255.0)
        .collect()
}

fn to_srgb(table: &[f64], linear: f64, dither: f64) -> u8 {
    let mapped = (linear / (1.0 + 0.12 * linear)).clamp(0.0, 1.0);
    let v = table[(mapped * TONE_STEPS as f64) as usize] + dither;
    v.round().clamp(0.0, 255.0) as u8
}

/// Renders one view. `local_from_cam` maps OpenCV camera coordinates to the room's
/// footprint frame; rays go through pixel centres.
pub fn render_view(
    room: &RoomGeometry,
    local_from_cam: &Pose,
    intrinsics: &Intrinsics,
    seed: u64,
) -> Result<RenderedView> {
    let (width, height) = (intrinsics.width, intrinsics.height);
    let origin = local_from_cam.translation;
    let lamps: Vec<(DVec3, Vec<usize>)> = room
        .lights
        .iter()
        .map(|&lamp| (lamp, room.walls_facing_away_from(lamp)))
        .collect();
    let table = tone_table();
    let rows: Vec<RowBuffers> = (0..height)
        .into_par_iter()
        .map(|row| {
            let mut rgb = Vec::with_capacity(width as usize * 3);
            let mut depth = Vec::with_capacity(width as usize);
            let mut layout_depth = Vec::with_capacity(width as usize);
            let mut layout_face = Vec::with_capacity(width as usize);
            for column in 0..width {
                // z-component 1 in the camera, so t is the z-depth.
                let direction = local_from_cam.transform_vector(intrinsics.pixel_ray(column, row));
                let hit = room.cast(origin, direction);
                let colour = shade(room, &lamps, origin + direction * hit.t, hit.surface, seed);
                let dither = hash01(column as i64, row as i64, seed ^ 0x5EED) * 2.0 - 1.0;
                rgb.extend([colour.x, colour.y, colour.z].map(|c| to_srgb(&table, c, dither)));
                // A door or window: the sensor sees its leaf or glass in the reveal,
                // `recess` behind the wall's face along its normal.
                let seen_t = match hit.surface {
                    Surface::Face(face) if face >= 2 => {
                        let wall = (face - 2) as usize;
                        let recess = recess_behind_wall_m(room, wall, origin + direction * hit.t);
                        let inward = room.walls[wall].inward;
                        let across = direction.x * inward.x + direction.y * inward.y;
                        if recess > 0.0 && across.abs() > 1e-9 {
                            hit.t + recess / across.abs()
                        } else {
                            hit.t
                        }
                    }
                    _ => hit.t,
                };
                depth.push((seen_t * 1000.0).round().clamp(1.0, 65535.0) as u16);
                layout_depth.push(hit.layout_t as f32);
                layout_face.push(hit.layout_face);
            }
            (rgb, depth, layout_depth, layout_face)
        })
        .collect();
    let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
    let mut depth = Vec::with_capacity(width as usize * height as usize);
    let mut layout_depth_m = Vec::with_capacity(width as usize * height as usize);
    let mut layout_face = Vec::with_capacity(width as usize * height as usize);
    for (a, b, c, d) in rows {
        rgb.extend(a);
        depth.extend(b);
        layout_depth_m.extend(c);
        layout_face.extend(d);
    }
    let size_error = || Error::Invalid(format!("render: buffers do not match {width}×{height}"));
    Ok(RenderedView {
        rgb: RgbImage::from_raw(width, height, rgb).ok_or_else(size_error)?,
        depth_mm: DepthMillimetres::from_raw(width, height, depth).ok_or_else(size_error)?,
        layout_depth_m,
        layout_face,
    })
}
