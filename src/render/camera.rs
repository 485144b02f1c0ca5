//! The orbit camera of the 3D views: it circles a target point around the scene's up
//! direction. World frame, scene units; angles in radians.

use glam::{Mat4, Vec3};

/// An orbiting perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at (world).
    pub target: Vec3,
    /// Eye-to-target distance (scene units).
    pub distance: f32,
    /// Angle around `up` (radians).
    pub yaw_rad: f32,
    /// Elevation above the horizontal plane (radians, within ±89°).
    pub pitch_rad: f32,
    /// The scene's up direction (world, unit).
    pub up: Vec3,
    /// Vertical field of view (radians).
    pub fov_y_rad: f32,
    /// The pose `fit` chose, for `reset`.
    home: Option<(Vec3, f32, f32, f32)>,
}

const MAX_PITCH_RAD: f32 = 89.0 * std::f32::consts::PI / 180.0;

impl Default for OrbitCamera {
    fn default() -> Self {
        OrbitCamera {
            target: Vec3::ZERO,
            distance: 5.0,
            yaw_rad: 0.6,
            pitch_rad: 0.5,
            up: Vec3::Y,
            fov_y_rad: 50f32.to_radians(),
            home: None,
        }
    }
}

impl OrbitCamera {
    /// Two horizontal axes perpendicular to `up`.
    fn basis(&self) -> (Vec3, Vec3) {
        let helper = if self.up.x.abs() < 0.9 {
            Vec3::X
        } else {
            Vec3::Z
        };
        let a = (helper - self.up * helper.dot(self.up)).normalize_or(Vec3::X);
        let b = self.up.cross(a);
        (a, b)
    }

    /// The eye position (world).
    pub fn eye(&self) -> Vec3 {
        let (a, b) = self.basis();
        let horizontal = a * self.yaw_rad.cos() + b * self.yaw_rad.sin();
        self.target
            + (horizontal * self.pitch_rad.cos() + self.up * self.pitch_rad.sin()) * self.distance
    }

    /// Clip from world for a viewport of `aspect` = width / height (wgpu depth 0..1).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).max(1e-4);
        let far = self.distance * 100.0 + 1.0;
        Mat4::perspective_rh(self.fov_y_rad, aspect.max(1e-3), near, far)
            * Mat4::look_at_rh(self.eye(), self.target, self.up)
    }

    /// Rotates by a drag of (`dx`, `dy`) pixels in a viewport `height_px` tall.
    pub fn orbit(&mut self, dx: f32, dy: f32, height_px: f32) {
        let per_px = std::f32::consts::PI / height_px.max(1.0);
        self.yaw_rad -= dx * per_px;
        self.pitch_rad = (self.pitch_rad + dy * per_px).clamp(-MAX_PITCH_RAD, MAX_PITCH_RAD);
    }

    /// Moves the target with a drag of (`dx`, `dy`) pixels (the scene follows the pointer).
    pub fn pan(&mut self, dx: f32, dy: f32, height_px: f32) {
        let forward = (self.target - self.eye()).normalize_or(Vec3::Z);
        let right = forward.cross(self.up).normalize_or(Vec3::X);
        let camera_up = right.cross(forward);
        let per_px = 2.0 * self.distance * (self.fov_y_rad / 2.0).tan() / height_px.max(1.0);
        self.target += (-right * dx + camera_up * dy) * per_px;
    }

    /// Multiplies the distance by `factor` (< 1 zooms in).
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(1e-3, 1e5);
    }

    /// Frames the box [`min`, `max`] from a three-quarter view above, and remembers that
    /// pose for [`reset`](Self::reset).
    pub fn fit(&mut self, min: Vec3, max: Vec3, up: Vec3) {
        self.up = up.normalize_or(Vec3::Y);
        self.target = (min + max) / 2.0;
        let radius = ((max - min).length() / 2.0).max(1e-3);
        self.distance = radius / (self.fov_y_rad / 2.0).sin() * 1.05;
        self.yaw_rad = 0.6;
        self.pitch_rad = 0.6;
        self.home = Some((self.target, self.distance, self.yaw_rad, self.pitch_rad));
    }

    /// Back to the pose of the last [`fit`](Self::fit).
    pub fn reset(&mut self) {
        if let Some((target, distance, yaw, pitch)) = self.home {
            self.target = target;
            self.distance = distance;
            self.yaw_rad = yaw;
            self.pitch_rad = pitch;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_puts_the_box_centre_at_the_image_centre_and_inside_the_frustum() {
        let mut camera = OrbitCamera::default();
        let (min, max) = (Vec3::new(-2.0, -1.0, 0.0), Vec3::new(4.0, 1.5, 5.0));
        camera.fit(min, max, Vec3::NEG_Y);
        let m = camera.clip_from_world(1.5);
        let centre = m.project_point3((min + max) / 2.0);
        assert!(centre.x.abs() < 1e-5 && centre.y.abs() < 1e-5);
        for corner in 0..8 {
            let p = Vec3::new(
                if corner & 1 == 0 { min.x } else { max.x },
                if corner & 2 == 0 { min.y } else { max.y },
                if corner & 4 == 0 { min.z } else { max.z },
            );
            let ndc = m.project_point3(p);
            assert!(
                ndc.y.abs() <= 1.0 && ndc.z > 0.0 && ndc.z < 1.0,
                "{p} -> {ndc}"
            );
        }
        // Orbiting keeps the distance; reset restores the fitted pose.
        let fitted = camera;
        camera.orbit(100.0, 40.0, 600.0);
        assert!((camera.eye().distance(camera.target) - camera.distance).abs() < 1e-4);
        camera.pan(10.0, 0.0, 600.0);
        camera.reset();
        assert_eq!(camera, fitted);
    }
}
