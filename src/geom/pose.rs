use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// A rigid transform `y = rotation · x + translation`, named for what it maps
/// (`world_from_cam` takes camera points to world points). Serialised as a row-major
/// 4×4 nested array `[[r00, r01, r02, tx], …, [0, 0, 0, 1]]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "[[f64; 4]; 4]", try_from = "[[f64; 4]; 4]")]
pub struct Pose {
    /// Rotation (orthonormal, determinant +1).
    pub rotation: DMat3,
    /// Translation, in the destination frame's unit.
    pub translation: DVec3,
}

/// A similarity `y = scale · rotation · x + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sim3 {
    /// Uniform scale factor (> 0).
    pub scale: f64,
    /// Rotation (orthonormal, determinant +1).
    pub rotation: DMat3,
    /// Translation, in the destination frame's unit.
    pub translation: DVec3,
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: DMat3::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// A pose from a rotation and a translation.
    pub fn new(rotation: DMat3, translation: DVec3) -> Self {
        Pose {
            rotation,
            translation,
        }
    }

    /// Maps a point.
    pub fn transform_point(&self, point: DVec3) -> DVec3 {
        self.rotation * point + self.translation
    }

    /// Maps a direction (rotation only).
    pub fn transform_vector(&self, vector: DVec3) -> DVec3 {
        self.rotation * vector
    }

    /// The inverse transform (`cam_from_world` from `world_from_cam`).
    pub fn inverse(&self) -> Pose {
        let rotation = self.rotation.transpose();
        Pose {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// Composition: `(a_from_b).then_from(b_from_c)` is `a_from_c`.
    pub fn compose(&self, b_from_c: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * b_from_c.rotation,
            translation: self.rotation * b_from_c.translation + self.translation,
        }
    }

    /// Row-major 4×4 matrix.
    pub fn to_rows(&self) -> [[f64; 4]; 4] {
        let r = self.rotation;
        let t = self.translation;
        [
            [r.x_axis.x, r.y_axis.x, r.z_axis.x, t.x],
            [r.x_axis.y, r.y_axis.y, r.z_axis.y, t.y],
            [r.x_axis.z, r.y_axis.z, r.z_axis.z, t.z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    /// From a row-major 4×4 matrix; fails unless it is a rigid transform (orthonormal
    /// rotation with determinant +1 to 1e-4, last row `0 0 0 1`, all finite).
    pub fn from_rows(rows: &[[f64; 4]; 4]) -> Result<Pose> {
        if rows.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!(
                "pose matrix has a NaN or infinite entry: {rows:?}"
            )));
        }
        let rotation = DMat3::from_cols(
            DVec3::new(rows[0][0], rows[1][0], rows[2][0]),
            DVec3::new(rows[0][1], rows[1][1], rows[2][1]),
            DVec3::new(rows[0][2], rows[1][2], rows[2][2]),
        );
        let orthonormality = (rotation.transpose() * rotation - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if orthonormality > 1e-4 || (rotation.determinant() - 1.0).abs() > 1e-4 {
            return Err(Error::Invalid(format!(
                "pose matrix is not a rotation plus translation (RᵀR deviates from I by {orthonormality:.2e}, det R = {:.6}): {rows:?}",
                rotation.determinant()
            )));
        }
        let last = rows[3];
        if last[0].abs() > 1e-9
            || last[1].abs() > 1e-9
            || last[2].abs() > 1e-9
            || (last[3] - 1.0).abs() > 1e-9
        {
            return Err(Error::Invalid(format!(
                "pose matrix's last row must be [0, 0, 0, 1], found {last:?}"
            )));
        }
        Ok(Pose {
            rotation,
            translation: DVec3::new(rows[0][3], rows[1][3], rows[2][3]),
        })
    }

    /// Angle of the rotation `self⁻¹ · other` in degrees (0..180).
    pub fn rotation_angle_deg_to(&self, other: &Pose) -> f64 {
        let relative = self.rotation.transpose() * other.rotation;
        let cos = ((relative.x_axis.x + relative.y_axis.y + relative.z_axis.z - 1.0) / 2.0)
            .clamp(-1.0, 1.0);
        cos.acos().to_degrees()
    }
}

impl From<Pose> for [[f64; 4]; 4] {
    fn from(pose: Pose) -> Self {
        pose.to_rows()
    }
}

impl TryFrom<[[f64; 4]; 4]> for Pose {
    type Error = Error;
    fn try_from(rows: [[f64; 4]; 4]) -> Result<Pose> {
        Pose::from_rows(&rows)
    }
}

impl Sim3 {
    /// The identity similarity (scale 1, no rotation, no translation).
    pub const IDENTITY: Sim3 = Sim3 {
        scale: 1.0,
        rotation: DMat3::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// Maps a point.
    pub fn transform_point(&self, point: DVec3) -> DVec3 {
        self.rotation * point * self.scale + self.translation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_pose() -> Pose {
        Pose::new(
            DMat3::from_rotation_z(0.3) * DMat3::from_rotation_x(1.2),
            DVec3::new(1.0, -2.0, 0.5),
        )
    }

    #[test]
    fn inverse_and_compose() {
        let p = sample_pose();
        let x = DVec3::new(0.1, 0.2, 0.3);
        assert!((p.inverse().transform_point(p.transform_point(x)) - x).length() < 1e-12);
        let id = p.compose(&p.inverse());
        assert!(id.translation.length() < 1e-12);
        assert!(id.rotation_angle_deg_to(&Pose::IDENTITY) < 1e-6);
    }

    #[test]
    fn rows_round_trip_and_json_is_row_major() {
        let p = sample_pose();
        let back = Pose::from_rows(&p.to_rows()).unwrap();
        assert!((back.translation - p.translation).length() < 1e-15);
        let json = serde_json::to_value(p).unwrap();
        assert_eq!(json[0][3], serde_json::json!(1.0));
        assert_eq!(json[1][3], serde_json::json!(-2.0));
        assert_eq!(json[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
        let parsed: Pose = serde_json::from_value(json).unwrap();
        assert!((parsed.translation - p.translation).length() < 1e-15);
    }

    #[test]
    fn rejects_non_rigid_matrices() {
        let mut rows = sample_pose().to_rows();
        rows[0][0] *= 2.0;
        assert!(Pose::from_rows(&rows).is_err());
        let mut rows = sample_pose().to_rows();
        rows[3][3] = 2.0;
        assert!(Pose::from_rows(&rows).is_err());
        let mut rows = sample_pose().to_rows();
        rows[1][2] = f64::NAN;
        assert!(Pose::from_rows(&rows).is_err());
    }
}
