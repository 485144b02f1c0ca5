use glam::{DMat3, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::Plane;
use crate::{Error, Result};

/// Pinhole intrinsics of an image of `width × height` pixels: focal lengths and
/// principal point in pixels, OpenCV axes (x right, y down, z forward), pixel centres at
/// `+0.5` (the centre of the top-left pixel is `(0.5, 0.5)`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Horizontal focal length in pixels.
    pub fx: f64,
    /// Vertical focal length in pixels.
    pub fy: f64,
    /// Principal point, horizontal, in pixels.
    pub cx: f64,
    /// Principal point, vertical, in pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// Intrinsics with the principal point at the image centre.
    pub fn centred(width: u32, height: u32, fx: f64, fy: f64) -> Result<Self> {
        let k = Intrinsics {
            width,
            height,
            fx,
            fy,
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
        };
        k.validate()?;
        Ok(k)
    }

    /// Checks that sizes are non-zero and focal lengths positive and finite.
    pub fn validate(&self) -> Result<()> {
        let finite = [self.fx, self.fy, self.cx, self.cy]
            .iter()
            .all(|v| v.is_finite());
        if self.width == 0 || self.height == 0 || !finite || self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(Error::Invalid(format!(
                "invalid intrinsics: expected a non-empty image and positive finite focal lengths, found {self:?}"
            )));
        }
        Ok(())
    }

    /// The 3×3 calibration matrix K.
    pub fn matrix(&self) -> DMat3 {
        DMat3::from_cols(
            DVec3::new(self.fx, 0.0, 0.0),
            DVec3::new(0.0, self.fy, 0.0),
            DVec3::new(self.cx, self.cy, 1.0),
        )
    }

    /// The camera-frame ray `K⁻¹ [u, v, 1]` (z = 1) through continuous pixel
    /// coordinates `(u, v)`; a point at z-depth `z` on it is `z · ray`.
    pub fn ray(&self, u: f64, v: f64) -> DVec3 {
        DVec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// The ray through the centre of pixel `(column, row)`.
    pub fn pixel_ray(&self, column: u32, row: u32) -> DVec3 {
        self.ray(column as f64 + 0.5, row as f64 + 0.5)
    }

    /// Projects a camera-frame point to continuous pixel coordinates, `None` if it is
    /// not in front of the camera (z ≤ 1e-9).
    pub fn project(&self, point_cam: DVec3) -> Option<DVec2> {
        (point_cam.z > 1e-9).then(|| {
            DVec2::new(
                self.fx * point_cam.x / point_cam.z + self.cx,
                self.fy * point_cam.y / point_cam.z + self.cy,
            )
        })
    }

    /// Whether continuous pixel coordinates fall inside the image.
    pub fn contains(&self, pixel: DVec2) -> bool {
        pixel.x >= 0.0
            && pixel.y >= 0.0
            && pixel.x < self.width as f64
            && pixel.y < self.height as f64
    }

    /// The same camera for the image resized to `width × height` (scales f and c).
    pub fn resized(&self, width: u32, height: u32) -> Intrinsics {
        let sx = width as f64 / self.width as f64;
        let sy = height as f64 / self.height as f64;
        Intrinsics {
            width,
            height,
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: self.cx * sx,
            cy: self.cy * sy,
        }
    }

    /// Horizontal field of view in degrees.
    pub fn horizontal_fov_deg(&self) -> f64 {
        2.0 * (self.width as f64 / 2.0 / self.fx).atan().to_degrees()
    }
}

/// Z-depth in the plane's unit at which the ray through continuous pixel `(u, v)` meets
/// `plane_cam` (camera frame), if it meets it in front of the camera.
pub fn plane_depth_at(intrinsics: &Intrinsics, plane_cam: &Plane, u: f64, v: f64) -> Option<f64> {
    // Inverse depth = −(n/d) · K⁻¹[u, v, 1].
    let ray = intrinsics.ray(u, v);
    let depth = -plane_cam.offset / plane_cam.normal.dot(ray);
    (depth.is_finite() && depth > 0.0).then_some(depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_and_ray_are_inverse() {
        let k = Intrinsics::centred(1280, 720, 762.0, 762.0).unwrap();
        let p = DVec3::new(0.4, -0.3, 2.5);
        let pixel = k.project(p).unwrap();
        let back = k.ray(pixel.x, pixel.y) * p.z;
        assert!((back - p).length() < 1e-12);
        // The top-left pixel's centre ray, by hand: ((0.5 − 640)/762, (0.5 − 360)/762, 1).
        let r = k.pixel_ray(0, 0);
        assert!((r.x - (0.5 - 640.0) / 762.0).abs() < 1e-15);
        assert!((r.y - (0.5 - 360.0) / 762.0).abs() < 1e-15);
        assert!(k.project(DVec3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn resize_to_network_resolution() {
        let k = Intrinsics::centred(1280, 720, 762.0, 762.0).unwrap();
        let small = k.resized(512, 288);
        assert!((small.fx - 304.8).abs() < 1e-12);
        assert!((small.cx - 256.0).abs() < 1e-12);
        assert!((small.cy - 144.0).abs() < 1e-12);
        assert!(Intrinsics::centred(0, 720, 1.0, 1.0).is_err());
        assert!(Intrinsics::centred(10, 10, -1.0, 1.0).is_err());
    }
}
