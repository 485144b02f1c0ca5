use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::Pose;
use crate::{Error, Result};

/// An oriented plane `normal · x + offset = 0` with `|normal| = 1`. By the project's
/// convention the normal points into the room (towards the cameras), so points inside the
/// room have a positive [`signed_distance`](Plane::signed_distance). `offset` is in the
/// unit of the frame it lives in (metres unless a name says otherwise).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: DVec3,
    /// Offset `d` of `n·x + d = 0`.
    pub offset: f64,
}

/// An infinite 3D line: `point + t · direction`, `|direction| = 1`, `point` the line's
/// point closest to the origin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line3 {
    /// The line's point closest to the frame's origin.
    pub point: DVec3,
    /// Unit direction.
    pub direction: DVec3,
}

impl Plane {
    /// A plane from any non-zero normal and an offset, normalised so that `|n| = 1`.
    pub fn new(normal: DVec3, offset: f64) -> Result<Self> {
        let length = normal.length();
        if !(length.is_finite() && length > 1e-12 && offset.is_finite()) {
            return Err(Error::Degenerate(format!(
                "plane normal {normal:?} / offset {offset} is zero or not finite"
            )));
        }
        Ok(Plane {
            normal: normal / length,
            offset: offset / length,
        })
    }

    /// The plane through `point` with the given (non-zero) normal.
    pub fn from_point_normal(point: DVec3, normal: DVec3) -> Result<Self> {
        let n = Plane::new(normal, 0.0)?.normal;
        Ok(Plane {
            normal: n,
            offset: -n.dot(point),
        })
    }

    /// Signed distance of `point` from the plane, positive on the side the normal points to.
    pub fn signed_distance(&self, point: DVec3) -> f64 {
        self.normal.dot(point) + self.offset
    }

    /// The same plane with the opposite orientation.
    pub fn flipped(&self) -> Plane {
        Plane {
            normal: -self.normal,
            offset: -self.offset,
        }
    }

    /// This plane oriented so that `point` lies on its positive side.
    pub fn oriented_towards(&self, point: DVec3) -> Plane {
        if self.signed_distance(point) < 0.0 {
            self.flipped()
        } else {
            *self
        }
    }

    /// The plane expressed in another frame: if this plane lives in frame `src`,
    /// `dst_from_src` maps `src` points to `dst` points, and the result lives in `dst`.
    pub fn transformed(&self, dst_from_src: &Pose) -> Plane {
        let normal = dst_from_src.transform_vector(self.normal);
        Plane {
            normal,
            offset: self.offset - normal.dot(dst_from_src.translation),
        }
    }

    /// The plane after scaling space by `scale` about the origin (`x' = scale · x`).
    pub fn scaled(&self, scale: f64) -> Plane {
        Plane {
            normal: self.normal,
            offset: self.offset * scale,
        }
    }

    /// Orthogonal projection of `point` onto the plane.
    pub fn project_point(&self, point: DVec3) -> DVec3 {
        point - self.normal * self.signed_distance(point)
    }

    /// Ray parameter `t > 0` where `origin + t · direction` meets the plane, if it does
    /// (not parallel, in front of the origin). `t` is in units of `|direction|`.
    pub fn ray_hit(&self, origin: DVec3, direction: DVec3) -> Option<f64> {
        let denominator = self.normal.dot(direction);
        if denominator.abs() < 1e-12 {
            return None;
        }
        let t = -self.signed_distance(origin) / denominator;
        (t > 0.0 && t.is_finite()).then_some(t)
    }

    /// Angle between the two normals in degrees, 0..180 (orientation matters).
    pub fn angle_deg_to(&self, other: &Plane) -> f64 {
        self.normal
            .dot(other.normal)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    /// Angle between the two planes as unoriented surfaces, 0..90 degrees.
    pub fn unoriented_angle_deg_to(&self, other: &Plane) -> f64 {
        let angle = self.angle_deg_to(other);
        angle.min(180.0 - angle)
    }

    /// The line where two planes meet, or `None` when they are (nearly) parallel.
    pub fn intersect(&self, other: &Plane) -> Option<Line3> {
        let direction = self.normal.cross(other.normal);
        let sin2 = direction.length_squared();
        if sin2 < 1e-12 {
            return None;
        }
        // Point closest to the origin on both planes: solve in span(n1, n2, n1×n2).
        let point = -(other.normal.cross(direction) * self.offset
            + direction.cross(self.normal) * other.offset)
            / sin2;
        Some(Line3 {
            point,
            direction: direction / sin2.sqrt(),
        })
    }
}

impl Line3 {
    /// Distance of `point` from the line.
    pub fn distance_to(&self, point: DVec3) -> f64 {
        (point - self.point).cross(self.direction).length()
    }

    /// The line's point at parameter `t` (metres along `direction` from `point`).
    pub fn at(&self, t: f64) -> DVec3 {
        self.point + self.direction * t
    }
}

/// The single point where three planes meet, or `None` when two of them are parallel or
/// all three share a line.
pub fn intersect_three_planes(a: &Plane, b: &Plane, c: &Plane) -> Option<DVec3> {
    let det = a.normal.dot(b.normal.cross(c.normal));
    if det.abs() < 1e-9 {
        return None;
    }
    Some(
        -(b.normal.cross(c.normal) * a.offset
            + c.normal.cross(a.normal) * b.offset
            + a.normal.cross(b.normal) * c.offset)
            / det,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;

    #[test]
    fn new_normalises_and_rejects_zero() {
        let p = Plane::new(DVec3::new(0.0, 0.0, 2.0), -4.0).unwrap();
        assert_eq!(p.normal, DVec3::Z);
        assert_eq!(p.offset, -2.0);
        assert!(Plane::new(DVec3::ZERO, 1.0).is_err());
        assert!(Plane::new(DVec3::X, f64::NAN).is_err());
    }

    #[test]
    fn ray_hits_floor_at_hand_computed_point() {
        // Floor z = 0 with normal up; eye 1.5 m above, ray 45° down along +x.
        let floor = Plane::new(DVec3::Z, 0.0).unwrap();
        let t = floor
            .ray_hit(DVec3::new(0.0, 0.0, 1.5), DVec3::new(1.0, 0.0, -1.0))
            .unwrap();
        assert!((t - 1.5).abs() < 1e-12);
        // Pointing away: no hit.
        assert!(
            floor
                .ray_hit(DVec3::new(0.0, 0.0, 1.5), DVec3::new(1.0, 0.0, 1.0))
                .is_none()
        );
    }

    #[test]
    fn two_walls_meet_in_vertical_line() {
        // x = 2 (normal −x, into a room at x < 2) and y = 3 (normal −y).
        let a = Plane::new(DVec3::NEG_X, 2.0).unwrap();
        let b = Plane::new(DVec3::NEG_Y, 3.0).unwrap();
        let line = a.intersect(&b).unwrap();
        assert!((line.point - DVec3::new(2.0, 3.0, 0.0)).length() < 1e-12);
        assert!((line.direction.abs() - DVec3::Z).length() < 1e-12);
        assert!(a.intersect(&a.flipped()).is_none());
        let floor = Plane::new(DVec3::Z, 0.0).unwrap();
        let corner = intersect_three_planes(&a, &b, &floor).unwrap();
        assert!((corner - DVec3::new(2.0, 3.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn transform_keeps_points_on_plane() {
        let plane = Plane::new(DVec3::new(1.0, 2.0, -0.5), 0.7).unwrap();
        let dst_from_src = Pose::new(
            DMat3::from_rotation_y(0.4) * DMat3::from_rotation_x(-1.1),
            DVec3::new(0.3, -2.0, 5.0),
        );
        let on_plane = plane.project_point(DVec3::new(0.2, 0.9, 3.0));
        let moved = plane.transformed(&dst_from_src);
        assert!(
            moved
                .signed_distance(dst_from_src.transform_point(on_plane))
                .abs()
                < 1e-12
        );
        let off = DVec3::new(1.0, 1.0, 1.0);
        assert!(
            (moved.signed_distance(dst_from_src.transform_point(off)) - plane.signed_distance(off))
                .abs()
                < 1e-12
        );
        assert!(
            (plane.scaled(2.0).signed_distance(off * 2.0) - 2.0 * plane.signed_distance(off)).abs()
                < 1e-12
        );
    }

    #[test]
    fn unoriented_angle_folds() {
        let a = Plane::new(DVec3::X, 0.0).unwrap();
        let b = Plane::new(DVec3::new(-1.0, 0.1, 0.0), 0.0).unwrap();
        assert!(a.angle_deg_to(&b) > 170.0);
        assert!(a.unoriented_angle_deg_to(&b) < 6.0);
    }
}
