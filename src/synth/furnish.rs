//! Furniture, wall decals (doors, windows, pictures) and ceiling lamps of a synthetic room.

use glam::{DVec2, DVec3};
use rand::Rng;

use super::scene::{Decal, DecalKind, Furniture, RoomGeometry};
use super::{footprint, pick};

const FURNITURE_COLOURS: [[f64; 3]; 8] = [
    [0.35, 0.2, 0.1],
    [0.15, 0.2, 0.35],
    [0.6, 0.55, 0.45],
    [0.25, 0.35, 0.2],
    [0.5, 0.12, 0.1],
    [0.12, 0.12, 0.12],
    [0.7, 0.7, 0.65],
    [0.45, 0.3, 0.2],
];

/// Places furniture against walls (and sometimes a free-standing table), never
/// overlapping each other or leaving the footprint.
pub(super) fn furnish(room: &mut RoomGeometry, rng: &mut impl Rng) {
    let wanted = rng.random_range(2..=6);
    let fits = |room: &RoomGeometry, min: DVec2, max: DVec2| {
        let corners = [min, DVec2::new(max.x, min.y), max, DVec2::new(min.x, max.y)];
        corners
            .iter()
            .all(|c| footprint::contains(&room.footprint, *c))
            && footprint::contains(&room.footprint, (min + max) / 2.0)
            && !room
                .footprint
                .iter()
                .any(|v| v.x > min.x && v.x < max.x && v.y > min.y && v.y < max.y)
            && room.furniture.iter().all(|b| {
                max.x < b.min.x - 0.1
                    || min.x > b.max.x + 0.1
                    || max.y < b.min.y - 0.1
                    || min.y > b.max.y + 0.1
            })
    };
    for _ in 0..60 {
        if room.furniture.len() >= wanted {
            break;
        }
        let wall = room.walls[rng.random_range(0..room.walls.len())];
        let length = wall.a.distance(wall.b);
        if length < 1.2 {
            continue;
        }
        let width = rng.random_range(0.5..(length - 0.3).min(2.2));
        let depth = rng.random_range(0.35..1.0);
        let height = rng.random_range(0.4..2.1f64).min(room.height_m - 0.5);
        let start = rng.random_range(0.15..(length - width - 0.15).max(0.16));
        let along = (wall.b - wall.a) / length;
        let gap = 0.02;
        let p0 = wall.a + along * start + wall.inward * gap;
        let p1 = p0 + along * width + wall.inward * depth;
        let (min, max) = (p0.min(p1), p0.max(p1));
        if fits(room, min, max) {
            room.furniture.push(Furniture {
                min: DVec3::new(min.x, min.y, 0.0),
                max: DVec3::new(max.x, max.y, height),
                colour: DVec3::from_array(pick(rng, &FURNITURE_COLOURS)),
            });
        }
    }
    if rng.random_bool(0.5) {
        let (lo, hi) = bounds(&room.footprint);
        for _ in 0..20 {
            let centre = DVec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
            let half = DVec2::new(rng.random_range(0.3..0.7), rng.random_range(0.3..0.5));
            if footprint::distance_to_boundary(&room.footprint, centre) > 1.2
                && fits(room, centre - half, centre + half)
            {
                room.furniture.push(Furniture {
                    min: DVec3::new(centre.x - half.x, centre.y - half.y, 0.0),
                    max: DVec3::new(
                        centre.x + half.x,
                        centre.y + half.y,
                        rng.random_range(0.45..0.8),
                    ),
                    colour: DVec3::from_array(pick(rng, &FURNITURE_COLOURS)),
                });
                break;
            }
        }
    }
}

fn bounds(points: &[DVec2]) -> (DVec2, DVec2) {
    points.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Doors, windows and pictures on walls, clear of each other.
pub(super) fn decorate(room: &mut RoomGeometry, rng: &mut impl Rng) {
    let mut wanted = vec![DecalKind::Door, DecalKind::Window];
    for _ in 0..rng.random_range(1..=3) {
        wanted.push(DecalKind::Picture);
    }
    for kind in wanted {
        for _ in 0..20 {
            let wall = rng.random_range(0..room.walls.len());
            let length = room.walls[wall].a.distance(room.walls[wall].b);
            let (width, z0, z1) = match kind {
                DecalKind::Door => (0.9, 0.0, 2.05),
                DecalKind::Window => (
                    rng.random_range(0.9..1.6),
                    0.9,
                    (room.height_m - 0.4).min(2.1),
                ),
                DecalKind::Picture => {
                    let size = rng.random_range(0.4..0.9);
                    let z0 = rng.random_range(1.2..1.5);
                    (size * rng.random_range(1.0..1.5), z0, z0 + size)
                }
            };
            if length < width + 0.4 {
                continue;
            }
            let s0 = rng.random_range(0.2..length - width - 0.2);
            let s1 = s0 + width;
            let free = room
                .decals
                .iter()
                .all(|d| d.wall != wall || s1 < d.along_m.0 - 0.15 || s0 > d.along_m.1 + 0.15);
            if free {
                let colour = match kind {
                    DecalKind::Door => DVec3::new(0.42, 0.26, 0.14),
                    DecalKind::Window => DVec3::ONE,
                    DecalKind::Picture => DVec3::new(
                        rng.random_range(0.2..0.9),
                        rng.random_range(0.2..0.9),
                        rng.random_range(0.2..0.9),
                    ),
                };
                room.decals.push(Decal {
                    wall,
                    along_m: (s0, s1),
                    height_m: (z0, z1),
                    kind,
                    colour,
                });
                break;
            }
        }
    }
}

/// Ceiling lamps: one per 12 m² of footprint bounding box, at random interior points.
pub(super) fn light(room: &mut RoomGeometry, rng: &mut impl Rng) {
    let (lo, hi) = bounds(&room.footprint);
    let area = (hi - lo).x * (hi - lo).y;
    let count = ((area / 12.0).ceil() as usize).clamp(1, 3);
    for _ in 0..200 {
        if room.lights.len() >= count {
            break;
        }
        let p = DVec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
        if footprint::contains(&room.footprint, p)
            && footprint::distance_to_boundary(&room.footprint, p) > 0.6
        {
            room.lights.push(DVec3::new(p.x, p.y, room.height_m - 0.25));
        }
    }
}
