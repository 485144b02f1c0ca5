//! The room's geometry in its footprint frame (metres, z up) and the ray caster.

use glam::{DVec2, DVec3};

use crate::geom::Plane;

/// A wall: the footprint edge from `a` to `b` (counter-clockwise, so the room is on its
/// left), from the floor (z = 0) to the ceiling.
#[derive(Clone, Copy, Debug)]
pub struct Wall {
    /// Start of the edge.
    pub a: DVec2,
    /// End of the edge.
    pub b: DVec2,
    /// Horizontal unit normal into the room.
    pub inward: DVec2,
    /// The wall's plane (normal into the room).
    pub plane: Plane,
}

/// A flat rectangle painted on a wall: a door, a window or a picture.
#[derive(Clone, Copy, Debug)]
pub struct Decal {
    /// Which wall (index into the walls).
    pub wall: usize,
    /// Extent along the wall from `a`, metres.
    pub along_m: (f64, f64),
    /// Extent in height, metres.
    pub height_m: (f64, f64),
    /// What it is.
    pub kind: DecalKind,
    /// Base colour (linear RGB).
    pub colour: DVec3,
}

/// What a decal depicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecalKind {
    /// A wooden door with a frame.
    Door,
    /// A bright window with a frame and a cross bar.
    Window,
    /// A framed picture.
    Picture,
}

/// An axis-aligned box of furniture standing on the floor.
#[derive(Clone, Copy, Debug)]
pub struct Furniture {
    /// Lower corner (z = 0).
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
    /// Base colour (linear RGB).
    pub colour: DVec3,
}

/// What a ray hits first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// A layout face: 0 floor, 1 ceiling, 2 + i wall i.
    Face(u16),
    /// Furniture box `i`, with the outward normal of the face hit.
    Furniture(u16, DVec3),
}

/// The result of casting one ray.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter of the nearest layout face (furniture ignored).
    pub layout_t: f64,
    /// That face: 0 floor, 1 ceiling, 2 + i wall i.
    pub layout_face: u16,
    /// Ray parameter of the nearest surface, furniture included.
    pub t: f64,
    /// That surface.
    pub surface: Surface,
}

/// A closed room: footprint, height, walls, furniture and decoration.
#[derive(Clone, Debug)]
pub struct RoomGeometry {
    /// Counter-clockwise rectilinear footprint, metres.
    pub footprint: Vec<DVec2>,
    /// Floor-to-ceiling height, metres.
    pub height_m: f64,
    /// One wall per footprint edge, in order.
    pub walls: Vec<Wall>,
    /// Furniture boxes.
    pub furniture: Vec<Furniture>,
    /// Doors, windows, pictures.
    pub decals: Vec<Decal>,
    /// Point lights (footprint frame).
    pub lights: Vec<DVec3>,
    /// Wall paint (linear RGB).
    pub wall_colour: DVec3,
    /// Floor wood tone (linear RGB).
    pub floor_colour: DVec3,
}

impl RoomGeometry {
    /// Walls from a footprint; no furniture, decals or lights yet.
    pub fn new(footprint: Vec<DVec2>, height_m: f64) -> Self {
        let walls = (0..footprint.len())
            .map(|i| {
                let a = footprint[i];
                let b = footprint[(i + 1) % footprint.len()];
                let along = (b - a).normalize();
                let inward = DVec2::new(-along.y, along.x);
                let normal = DVec3::new(inward.x, inward.y, 0.0);
                Wall {
                    a,
                    b,
                    inward,
                    plane: Plane {
                        normal,
                        offset: -normal.dot(DVec3::new(a.x, a.y, 0.0)),
                    },
                }
            })
            .collect();
        RoomGeometry {
            footprint,
            height_m,
            walls,
            furniture: Vec::new(),
            decals: Vec::new(),
            lights: Vec::new(),
            wall_colour: DVec3::splat(0.7),
            floor_colour: DVec3::new(0.45, 0.28, 0.15),
        }
    }

    /// Number of layout faces (floor, ceiling, walls).
    pub fn face_count(&self) -> usize {
        2 + self.walls.len()
    }

    /// The plane of layout face `face` (0 floor, 1 ceiling, 2 + i wall i), normal into
    /// the room, footprint frame.
    pub fn face_plane(&self, face: usize) -> Plane {
        match face {
            0 => Plane {
                normal: DVec3::Z,
                offset: 0.0,
            },
            1 => Plane {
                normal: DVec3::NEG_Z,
                offset: self.height_m,
            },
            _ => self.walls[face - 2].plane,
        }
    }

    /// The 3D polygon of layout face `face`, footprint frame.
    pub fn face_polygon(&self, face: usize) -> Vec<DVec3> {
        match face {
            0 => self
                .footprint
                .iter()
                .map(|p| DVec3::new(p.x, p.y, 0.0))
                .collect(),
            1 => self
                .footprint
                .iter()
                .map(|p| DVec3::new(p.x, p.y, self.height_m))
                .collect(),
            _ => {
                let wall = &self.walls[face - 2];
                vec![
                    DVec3::new(wall.a.x, wall.a.y, 0.0),
                    DVec3::new(wall.b.x, wall.b.y, 0.0),
                    DVec3::new(wall.b.x, wall.b.y, self.height_m),
                    DVec3::new(wall.a.x, wall.a.y, self.height_m),
                ]
            }
        }
    }

    /// Nearest layout face hit by `origin + t · direction` (the room is closed, so a ray
    /// from inside always hits one): `(t, face)`.
    pub fn cast_layout(&self, origin: DVec3, direction: DVec3) -> (f64, u16) {
        let mut best = (f64::INFINITY, u16::MAX);
        if direction.z < 0.0 {
            best = (-origin.z / direction.z, 0);
        } else if direction.z > 0.0 {
            best = ((self.height_m - origin.z) / direction.z, 1);
        }
        for (i, wall) in self.walls.iter().enumerate() {
            if let Some(t) = self.wall_hit(wall, origin, direction)
                && t < best.0
            {
                best = (t, 2 + i as u16);
            }
        }
        best
    }

    fn wall_hit(&self, wall: &Wall, origin: DVec3, direction: DVec3) -> Option<f64> {
        let denominator = wall.plane.normal.dot(direction);
        if denominator >= -1e-15 {
            return None; // Parallel, or seen from behind.
        }
        let t = -wall.plane.signed_distance(origin) / denominator;
        if t <= 0.0 {
            return None;
        }
        let p = origin + direction * t;
        let edge = wall.b - wall.a;
        let s = (DVec2::new(p.x, p.y) - wall.a).dot(edge) / edge.length_squared();
        ((0.0..=1.0).contains(&s) && p.z >= 0.0 && p.z <= self.height_m).then_some(t)
    }

    /// Nearest furniture hit: `(t, box, outward normal)`.
    pub fn cast_furniture(&self, origin: DVec3, direction: DVec3) -> Option<(f64, u16, DVec3)> {
        let mut best: Option<(f64, u16, DVec3)> = None;
        let inverse = direction.recip();
        for (i, b) in self.furniture.iter().enumerate() {
            if let Some((t, normal)) = box_hit(b.min, b.max, origin, inverse)
                && best.is_none_or(|(bt, _, _)| t < bt)
            {
                best = Some((t, i as u16, normal));
            }
        }
        best
    }

    /// Casts one ray against layout and furniture.
    pub fn cast(&self, origin: DVec3, direction: DVec3) -> Hit {
        let (layout_t, layout_face) = self.cast_layout(origin, direction);
        let mut hit = Hit {
            layout_t,
            layout_face,
            t: layout_t,
            surface: Surface::Face(layout_face),
        };
        if let Some((t, i, normal)) = self.cast_furniture(origin, direction)
            && t < layout_t
        {
            hit.t = t;
            hit.surface = Surface::Furniture(i, normal);
        }
        hit
    }

    /// Walls that can block a segment from a point inside the room to `point`: those with
    /// `point` behind their plane (a wall blocks a segment only by being crossed from its
    /// front to its back). For [`occluded`](Self::occluded).
    pub fn walls_facing_away_from(&self, point: DVec3) -> Vec<usize> {
        (0..self.walls.len())
            .filter(|&i| self.walls[i].plane.signed_distance(point) < 0.0)
            .collect()
    }

    /// Whether the segment from `from` (inside the room) to `to` is blocked by a wall or
    /// furniture. `candidate_walls` must include every wall with `to` behind it
    /// ([`walls_facing_away_from`](Self::walls_facing_away_from)).
    pub fn occluded(&self, from: DVec3, to: DVec3, candidate_walls: &[usize]) -> bool {
        let direction = to - from;
        let limit = 1.0 - 1e-6;
        candidate_walls.iter().any(|&w| {
            self.wall_hit(&self.walls[w], from, direction)
                .is_some_and(|t| t > 1e-6 && t < limit)
        }) || {
            let inverse = direction.recip();
            self.furniture.iter().any(|b| {
                box_hit(b.min, b.max, from, inverse).is_some_and(|(t, _)| t > 1e-6 && t < limit)
            })
        }
    }
}

/// Slab test: entry parameter and outward normal of the entered face, for a ray starting
/// outside the box. `inverse_direction` is `1 / direction` per component (±∞ for 0).
fn box_hit(
    min: DVec3,
    max: DVec3,
    origin: DVec3,
    inverse_direction: DVec3,
) -> Option<(f64, DVec3)> {
    let t0 = (min - origin) * inverse_direction;
    let t1 = (max - origin) * inverse_direction;
    let near = t0.min(t1);
    let far = t0.max(t1);
    // NaN (0 · ∞ for a ray on a slab plane) counts as "inside that slab".
    let t_enter = near.x.max(near.y).max(near.z);
    let t_exit = far.x.min(far.y).min(far.z);
    if !(t_enter <= t_exit && t_enter > 0.0) {
        return None;
    }
    let axis = if t_enter == near.x {
        0
    } else if t_enter == near.y {
        1
    } else {
        2
    };
    let mut normal = DVec3::ZERO;
    normal[axis] = -inverse_direction[axis].signum();
    Some((t_enter, normal))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_room() -> RoomGeometry {
        RoomGeometry::new(
            vec![
                DVec2::ZERO,
                DVec2::new(4.0, 0.0),
                DVec2::new(4.0, 3.0),
                DVec2::new(0.0, 3.0),
            ],
            2.5,
        )
    }

    #[test]
    fn rays_hit_the_faces_a_hand_calculation_predicts() {
        let room = square_room();
        let eye = DVec3::new(1.0, 1.0, 1.5);
        // Straight down: floor at t = 1.5.
        assert_eq!(room.cast_layout(eye, DVec3::NEG_Z), (1.5, 0));
        // Along +x: wall 1 (x = 4) at t = 3.
        let (t, face) = room.cast_layout(eye, DVec3::X);
        assert_eq!(face, 3);
        assert!((t - 3.0).abs() < 1e-12);
        // Wall planes have inward normals: the eye is on their positive side.
        for face in 0..room.face_count() {
            assert!(
                room.face_plane(face).signed_distance(eye) > 0.0,
                "face {face}"
            );
        }
    }

    #[test]
    fn a_protruding_corner_shadows() {
        // L-shaped room: the corner at (2, 2) blocks the view from (3.5, 1) to (1, 3.5).
        let room = RoomGeometry::new(
            vec![
                DVec2::ZERO,
                DVec2::new(4.0, 0.0),
                DVec2::new(4.0, 2.0),
                DVec2::new(2.0, 2.0),
                DVec2::new(2.0, 4.0),
                DVec2::new(0.0, 4.0),
            ],
            2.5,
        );
        let (a, b) = (DVec3::new(3.5, 1.0, 1.0), DVec3::new(1.0, 3.5, 1.0));
        let candidates = room.walls_facing_away_from(b);
        assert!(!candidates.is_empty() && candidates.len() < room.walls.len());
        assert!(room.occluded(a, b, &candidates));
        assert!(!room.occluded(
            a,
            DVec3::new(1.0, 1.0, 1.0),
            &room.walls_facing_away_from(DVec3::new(1.0, 1.0, 1.0))
        ));
    }

    #[test]
    fn furniture_occludes() {
        let mut room = square_room();
        room.furniture.push(Furniture {
            min: DVec3::new(2.0, 0.5, 0.0),
            max: DVec3::new(3.0, 1.5, 1.0),
            colour: DVec3::ONE,
        });
        let hit = room.cast(DVec3::new(1.0, 1.0, 0.5), DVec3::X);
        assert!((hit.t - 1.0).abs() < 1e-12);
        assert!((hit.layout_t - 3.0).abs() < 1e-12);
        assert_eq!(hit.surface, Surface::Furniture(0, DVec3::NEG_X));
        let all: Vec<usize> = (0..room.walls.len()).collect();
        assert!(room.occluded(DVec3::new(1.0, 1.0, 0.5), DVec3::new(3.5, 1.0, 0.5), &all));
        assert!(!room.occluded(DVec3::new(1.0, 1.0, 2.0), DVec3::new(3.5, 1.0, 2.0), &all));
        // Inside a convex room no wall faces away from an interior point.
        assert!(
            room.walls_facing_away_from(DVec3::new(3.5, 1.0, 2.0))
                .is_empty()
        );
    }
}
