//! nerfstudio's `transforms.json` (written beside `layout.json`): a run's cameras as
//! nerfstudio's data parser, splatfacto and instant-ngp-style tools read them.
//!
//! nerfstudio's camera axes are OpenGL's (x right, y up, z backwards: the camera looks
//! along −z), so each frame's `transform_matrix` is this project's `world_from_cam` with
//! its y and z columns negated: `world_from_cam · diag(1, −1, −1, 1)`. The world frame is
//! the run's, unchanged (no `applied_transform`). Intrinsics are per frame (`fl_x`, `fl_y`,
//! `cx`, `cy`, `w`, `h`, at the photo's resolution; `camera_model` `OPENCV` with no
//! distortion). `ply_file_path` names the fused points (`cloud.ply`, the same world).

use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geom::Pose;
use crate::model::{AlignedScene, RoomInput};
use crate::{Error, Result};

/// One frame of a `transforms.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NerfstudioFrame {
    /// The photo: its absolute path where it was read from a file, else `images/NAME.png`.
    pub file_path: String,
    /// Camera (OpenGL axes) to world, row-major 4×4.
    pub transform_matrix: [[f64; 4]; 4],
    /// Horizontal focal length, photo pixels.
    pub fl_x: f64,
    /// Vertical focal length, photo pixels.
    pub fl_y: f64,
    /// Principal point, photo pixels from the left edge.
    pub cx: f64,
    /// Principal point, photo pixels from the top edge.
    pub cy: f64,
    /// Photo width, pixels.
    pub w: u32,
    /// Photo height, pixels.
    pub h: u32,
}

/// The whole `transforms.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NerfstudioTransforms {
    /// Always `OPENCV` (a pinhole: the distortion terms are absent, read as 0).
    pub camera_model: String,
    /// One per photo, in view order.
    pub frames: Vec<NerfstudioFrame>,
    /// The point cloud beside it, for splatfacto's initialisation.
    pub ply_file_path: String,
}

/// `diag(1, −1, −1)`: OpenCV camera axes to OpenGL's (and back).
fn flip_y_and_z(world_from_cam: &Pose) -> Pose {
    let r = world_from_cam.rotation;
    Pose::new(
        glam::DMat3::from_cols(r.x_axis, -r.y_axis, -r.z_axis),
        world_from_cam.translation,
    )
}

/// A nerfstudio `transform_matrix` (OpenGL camera to world) of an OpenCV `world_from_cam`.
pub fn transform_matrix(world_from_cam: &Pose) -> [[f64; 4]; 4] {
    flip_y_and_z(world_from_cam).to_rows()
}

/// The OpenCV `world_from_cam` of a nerfstudio `transform_matrix`; a matrix whose rotation
/// is not one is the error.
pub fn world_from_cam(transform_matrix: &[[f64; 4]; 4]) -> Result<Pose> {
    Ok(flip_y_and_z(&Pose::from_rows(transform_matrix)?))
}

/// The `transforms.json` of a run: each photo's aligned camera and photo-resolution
/// intrinsics (the same as `layout.json`'s `cameras`).
pub fn transforms(room: &RoomInput, scene: &AlignedScene) -> Result<NerfstudioTransforms> {
    if room.views.len() != scene.world_from_cam.len() || scene.intrinsics.len() != room.views.len()
    {
        return Err(Error::Invalid(format!(
            "transforms.json: {} photos, {} cameras, {} intrinsics; expected one each",
            room.views.len(),
            scene.world_from_cam.len(),
            scene.intrinsics.len()
        )));
    }
    let geometries = room.network_geometries()?;
    let frames = room
        .views
        .iter()
        .zip(scene.world_from_cam.iter().zip(&scene.intrinsics))
        .zip(&geometries)
        .map(|((view, (pose, k_network)), g)| {
            let (width, height) = view.image.dimensions();
            let k = g.photo_intrinsics(width, height, k_network);
            let file_path = match &view.file {
                Some(file) => std::fs::canonicalize(file)
                    .unwrap_or_else(|_| file.clone())
                    .to_string_lossy()
                    .into_owned(),
                None => format!("images/{}.png", view.name),
            };
            Ok(NerfstudioFrame {
                file_path,
                transform_matrix: transform_matrix(pose),
                fl_x: k.fx,
                fl_y: k.fy,
                cx: k.cx,
                cy: k.cy,
                w: width,
                h: height,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(NerfstudioTransforms {
        camera_model: "OPENCV".into(),
        frames,
        ply_file_path: "cloud.ply".into(),
    })
}

/// Reads a `transforms.json` as this module writes it (per-frame intrinsics), naming the
/// file in errors.
pub fn read_transforms(path: &Path) -> Result<NerfstudioTransforms> {
    let file: NerfstudioTransforms = super::parse_json(path, &super::read_file(path)?)?;
    super::limits::check_count(path, "frames", file.frames.len(), super::limits::MAX_VIEWS)?;
    Ok(file)
}

/// The viewing direction (world) of a nerfstudio frame: its camera's −z axis.
pub fn viewing_direction(frame: &NerfstudioFrame) -> DVec3 {
    let m = frame.transform_matrix;
    -DVec3::new(m[0][2], m[1][2], m[2][2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;

    #[test]
    fn a_camera_looking_along_world_x_has_the_hand_computed_matrix() {
        // An OpenCV camera at (1, 2, 3) looking along world +x, its image's down along
        // world −z (y down = −z), its right along world −y: columns x=(0,−1,0), y=(0,0,−1),
        // z=(1,0,0).
        let world_from_cam = Pose::new(
            DMat3::from_cols(
                DVec3::new(0.0, -1.0, 0.0),
                DVec3::new(0.0, 0.0, -1.0),
                DVec3::new(1.0, 0.0, 0.0),
            ),
            DVec3::new(1.0, 2.0, 3.0),
        );
        // OpenGL: x right = (0,−1,0), y up = (0,0,1), z back = (−1,0,0).
        let expected = [
            [0.0, 0.0, -1.0, 1.0],
            [-1.0, 0.0, 0.0, 2.0],
            [0.0, 1.0, 0.0, 3.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let m = transform_matrix(&world_from_cam);
        assert_eq!(m, expected);
        let frame = NerfstudioFrame {
            file_path: "a.png".into(),
            transform_matrix: m,
            fl_x: 1.0,
            fl_y: 1.0,
            cx: 0.5,
            cy: 0.5,
            w: 1,
            h: 1,
        };
        assert_eq!(viewing_direction(&frame), DVec3::X);
        assert_eq!(super::world_from_cam(&m).unwrap(), world_from_cam);
    }

    #[test]
    fn a_matrix_that_is_not_a_rotation_is_refused() {
        let mut m = Pose::IDENTITY.to_rows();
        m[0][0] = 2.0;
        assert!(super::world_from_cam(&m).is_err());
    }
}
