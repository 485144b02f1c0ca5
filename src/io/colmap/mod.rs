//! COLMAP sparse models: `cameras`, `images` and `points3D`, as text (`.txt`) or binary
//! (`.bin`), the files COLMAP, pycolmap, nerfstudio's `ns-process-data` and 3D Gaussian
//! splatting read and write. Read as known cameras (`run --poses colmap:DIR`, matched to
//! the photos by file name); written from a run's aligned cameras and fused points
//! (`colmap/` beside `layout.json`).
//!
//! COLMAP's conventions are this project's: camera axes x right, y down, z forward
//! (OpenCV), pixel centres at +0.5 (the top-left pixel's centre is (0.5, 0.5)). An image's
//! pose is `cam_from_world`, a unit quaternion `qw qx qy qz` and a translation. Models
//! written by COLMAP 3.12 and later also hold `rigs` and `frames`; each image still carries
//! its own pose, which is what is read (docs/formats.md, "COLMAP").

use std::path::{Path, PathBuf};

mod binary;
mod cameras;
mod text;

pub use cameras::{attach_known_cameras, model_from_run, photo_file_names};

use glam::{DMat3, DQuat, DVec2, DVec3};

use crate::geom::{Intrinsics, Pose};
use crate::{Error, Result};

/// Most cameras, images or points of one COLMAP model read: a file claiming more is refused
/// before anything is allocated.
pub const MAX_COLMAP_ITEMS: u64 = 50_000_000;

/// Most fused points written into an exported model's `points3D` (the confident points of
/// every view, every k-th one taken so that at most this many go).
pub const EXPORT_MAX_POINTS: usize = 200_000;

/// A COLMAP camera model: its id in the binary files, its name in the text files and its
/// number of parameters (COLMAP's `src/colmap/sensor/models.h`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CameraModel {
    /// The binary `model_id`.
    pub id: i32,
    /// The text name (`PINHOLE`).
    pub name: &'static str,
    /// How many parameters follow.
    pub parameter_count: usize,
}

impl CameraModel {
    /// The model of binary `model_id` `id`, if COLMAP defines one.
    pub fn by_id(id: i32) -> Option<CameraModel> {
        CAMERA_MODELS.iter().find(|m| m.id == id).copied()
    }

    /// The model of text name `name` (`PINHOLE`), if COLMAP defines one.
    pub fn by_name(name: &str) -> Option<CameraModel> {
        CAMERA_MODELS.iter().find(|m| m.name == name).copied()
    }
}

/// Every camera model COLMAP defines, by id.
pub const CAMERA_MODELS: [CameraModel; 12] = [
    model(0, "SIMPLE_PINHOLE", 3),
    model(1, "PINHOLE", 4),
    model(2, "SIMPLE_RADIAL", 4),
    model(3, "RADIAL", 5),
    model(4, "OPENCV", 8),
    model(5, "OPENCV_FISHEYE", 8),
    model(6, "FULL_OPENCV", 12),
    model(7, "FOV", 5),
    model(8, "SIMPLE_RADIAL_FISHEYE", 4),
    model(9, "RADIAL_FISHEYE", 5),
    model(10, "THIN_PRISM_FISHEYE", 12),
    model(11, "RAD_TAN_THIN_PRISM_FISHEYE", 16),
];

const fn model(id: i32, name: &'static str, parameter_count: usize) -> CameraModel {
    CameraModel {
        id,
        name,
        parameter_count,
    }
}

/// COLMAP's pinhole model (`fx fy cx cy`), the one this project writes.
pub const PINHOLE: CameraModel = CAMERA_MODELS[1];

/// One camera (intrinsics shared by the images that name it).
#[derive(Clone, Debug, PartialEq)]
pub struct ColmapCamera {
    /// `CAMERA_ID`.
    pub id: u32,
    /// The model.
    pub model: CameraModel,
    /// Image width in pixels.
    pub width: u64,
    /// Image height in pixels.
    pub height: u64,
    /// The model's parameters (pixels; distortion coefficients unitless).
    pub params: Vec<f64>,
}

impl ColmapCamera {
    /// A `PINHOLE` camera of intrinsics `k`.
    pub fn pinhole(id: u32, k: &Intrinsics) -> Self {
        ColmapCamera {
            id,
            model: PINHOLE,
            width: k.width as u64,
            height: k.height as u64,
            params: vec![k.fx, k.fy, k.cx, k.cy],
        }
    }

    /// The camera as pinhole intrinsics. A model with distortion is accepted only when
    /// every distortion coefficient is 0; otherwise the message says to undistort the
    /// photos first (this project's networks and geometry assume a pinhole).
    pub fn intrinsics(&self) -> std::result::Result<Intrinsics, String> {
        let p = &self.params;
        let (fx, fy, cx, cy, distortion) = match self.model.name {
            "SIMPLE_PINHOLE" => (p[0], p[0], p[1], p[2], &p[3..]),
            "PINHOLE" => (p[0], p[1], p[2], p[3], &p[4..]),
            "SIMPLE_RADIAL" | "RADIAL" => (p[0], p[0], p[1], p[2], &p[3..]),
            "OPENCV" | "FULL_OPENCV" => (p[0], p[1], p[2], p[3], &p[4..]),
            other => {
                return Err(format!(
                    "camera {} is a {other} camera (a fisheye or FOV model): expected a pinhole; \
                     undistort the photos first (`colmap image_undistorter`) and give that model",
                    self.id
                ));
            }
        };
        if distortion.iter().any(|&c| c != 0.0) {
            return Err(format!(
                "camera {} ({}) has distortion {distortion:?}: expected a pinhole; undistort the \
                 photos first (`colmap image_undistorter`) and give that model",
                self.id, self.model.name
            ));
        }
        let (width, height) = (u32::try_from(self.width), u32::try_from(self.height));
        let (Ok(width), Ok(height)) = (width, height) else {
            return Err(format!(
                "camera {}: {}×{} pixels is too large",
                self.id, self.width, self.height
            ));
        };
        let k = Intrinsics {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
        };
        k.validate()
            .map_err(|e| format!("camera {}: {e}", self.id))?;
        Ok(k)
    }
}

/// One observation of an image: a pixel and the 3D point seen there, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColmapObservation {
    /// Pixel coordinates (photo, pixel centres at +0.5).
    pub pixel: DVec2,
    /// The `POINT3D_ID` seen there (`-1` in the files when none).
    pub point_id: Option<u64>,
}

/// One registered image.
#[derive(Clone, Debug, PartialEq)]
pub struct ColmapImage {
    /// `IMAGE_ID`.
    pub id: u32,
    /// World to camera (the files' quaternion and translation).
    pub cam_from_world: Pose,
    /// The camera it was taken with.
    pub camera_id: u32,
    /// The photo's file name, relative to the model's image folder.
    pub name: String,
    /// Its 2D points.
    pub observations: Vec<ColmapObservation>,
}

/// One 3D point.
#[derive(Clone, Debug, PartialEq)]
pub struct ColmapPoint {
    /// `POINT3D_ID`.
    pub id: u64,
    /// Position (world).
    pub position: DVec3,
    /// Colour, 8-bit sRGB.
    pub rgb: [u8; 3],
    /// Mean reprojection error in pixels (`-1` when unknown).
    pub error: f64,
    /// Where it is seen: (`IMAGE_ID`, index into that image's observations).
    pub track: Vec<(u32, u32)>,
}

/// A sparse model: its cameras, images and points, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColmapModel {
    /// `cameras`.
    pub cameras: Vec<ColmapCamera>,
    /// `images`.
    pub images: Vec<ColmapImage>,
    /// `points3D`.
    pub points: Vec<ColmapPoint>,
}

/// Which of COLMAP's two encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColmapEncoding {
    /// `cameras.txt`, `images.txt`, `points3D.txt`.
    Text,
    /// `cameras.bin`, `images.bin`, `points3D.bin`.
    Binary,
}

impl ColmapEncoding {
    fn extension(self) -> &'static str {
        match self {
            ColmapEncoding::Text => "txt",
            ColmapEncoding::Binary => "bin",
        }
    }
}

/// The three files of a model in `dir`, in `encoding`.
pub fn model_paths(dir: &Path, encoding: ColmapEncoding) -> [PathBuf; 3] {
    let e = encoding.extension();
    ["cameras", "images", "points3D"].map(|n| dir.join(format!("{n}.{e}")))
}

/// Reads the model in `dir` (a folder such as COLMAP's `sparse/0`): the binary files where
/// `cameras.bin` is there, as COLMAP does, else the text files. A folder with neither, a
/// missing one of the three, and a file that does not parse are errors naming the file.
pub fn read_model(dir: &Path) -> Result<ColmapModel> {
    let binary = model_paths(dir, ColmapEncoding::Binary);
    let text = model_paths(dir, ColmapEncoding::Text);
    let (encoding, paths) = if binary[0].is_file() {
        (ColmapEncoding::Binary, binary)
    } else if text[0].is_file() {
        (ColmapEncoding::Text, text)
    } else {
        return Err(Error::format(
            dir,
            "expected a COLMAP model: cameras.bin, images.bin, points3D.bin (or the .txt files), \
             as in COLMAP's sparse/0",
        ));
    };
    let files = paths
        .iter()
        .map(|p| super::read_file_at_most(p, 4 << 30))
        .collect::<Result<Vec<_>>>()?;
    parse_model(encoding, &paths, [&files[0], &files[1], &files[2]])
}

/// Parses a model from the bytes of its three files (`cameras`, `images`, `points3D`, in
/// that order and `encoding`; `paths` name them in errors): [`read_model`] once the files
/// are read.
pub fn parse_model(
    encoding: ColmapEncoding,
    paths: &[PathBuf; 3],
    files: [&[u8]; 3],
) -> Result<ColmapModel> {
    match encoding {
        ColmapEncoding::Binary => Ok(ColmapModel {
            cameras: binary::parse_cameras_binary(&paths[0], files[0])?,
            images: binary::parse_images_binary(&paths[1], files[1])?,
            points: binary::parse_points_binary(&paths[2], files[2])?,
        }),
        ColmapEncoding::Text => Ok(ColmapModel {
            cameras: text::parse_cameras_text(&paths[0], text_of(&paths[0], files[0])?)?,
            images: text::parse_images_text(&paths[1], text_of(&paths[1], files[1])?)?,
            points: text::parse_points_text(&paths[2], text_of(&paths[2], files[2])?)?,
        }),
    }
}

pub(super) fn check_items(path: &Path, count: u64) -> Result<()> {
    if count > MAX_COLMAP_ITEMS {
        return Err(Error::format(
            path,
            format!("more than the {MAX_COLMAP_ITEMS} items this program reads"),
        ));
    }
    Ok(())
}

fn text_of<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str> {
    std::str::from_utf8(bytes).map_err(|e| Error::format(path, format!("not UTF-8 text: {e}")))
}

/// The three files' contents of `model` in `encoding`, in the order of [`model_paths`].
/// The text encoding cannot hold an image name with white space (COLMAP's own reader
/// splits lines on spaces): such a name is an error that says to use the binary files.
pub fn encode_model(model: &ColmapModel, encoding: ColmapEncoding) -> Result<[Vec<u8>; 3]> {
    match encoding {
        ColmapEncoding::Binary => Ok(binary::encode_binary(model)),
        ColmapEncoding::Text => text::encode_text(model),
    }
}

/// Writes `model` into `dir` in `encoding`, the three files all or none.
pub fn write_model(dir: &Path, model: &ColmapModel, encoding: ColmapEncoding) -> Result<()> {
    let paths = model_paths(dir, encoding);
    let bytes = encode_model(model, encoding)?;
    super::write_atomic_all(&[
        (&paths[0], &bytes[0]),
        (&paths[1], &bytes[1]),
        (&paths[2], &bytes[2]),
    ])
}

// ---------------------------------------------------------------------------------------
// Poses.

/// `cam_from_world` of a COLMAP quaternion (`qw qx qy qz`, normalised here) and translation.
pub(super) fn pose_of(q: [f64; 4], t: [f64; 3]) -> std::result::Result<Pose, String> {
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !norm.is_finite() || norm < 1e-9 || t.iter().any(|c| !c.is_finite()) {
        return Err(format!(
            "expected a non-zero quaternion and a finite translation, found q = {q:?}, t = {t:?}"
        ));
    }
    let quat = DQuat::from_xyzw(q[1] / norm, q[2] / norm, q[3] / norm, q[0] / norm);
    Ok(Pose::new(DMat3::from_quat(quat), DVec3::from_array(t)))
}

/// The quaternion (`qw qx qy qz`, `qw ≥ 0`) and translation of `cam_from_world`.
pub(super) fn quaternion_of(cam_from_world: &Pose) -> ([f64; 4], [f64; 3]) {
    let q = DQuat::from_mat3(&cam_from_world.rotation).normalize();
    let q = if q.w < 0.0 { -q } else { q };
    ([q.w, q.x, q.y, q.z], cam_from_world.translation.to_array())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{RoomInput, View};

    fn pose(angle: f64, t: [f64; 3]) -> Pose {
        Pose::new(
            DMat3::from_axis_angle(DVec3::new(0.3, 1.0, -0.2).normalize(), angle),
            DVec3::from_array(t),
        )
    }

    fn two_image_model() -> ColmapModel {
        let k = Intrinsics::centred(640, 360, 400.0, 410.0).unwrap();
        ColmapModel {
            cameras: vec![
                ColmapCamera::pinhole(1, &k),
                ColmapCamera {
                    id: 7,
                    model: CAMERA_MODELS[0],
                    width: 320,
                    height: 180,
                    params: vec![200.0, 160.0, 90.0],
                },
            ],
            images: vec![
                ColmapImage {
                    id: 1,
                    cam_from_world: pose(0.4, [0.1, -0.2, 1.5]),
                    camera_id: 1,
                    name: "images/a.jpg".into(),
                    observations: vec![
                        ColmapObservation {
                            pixel: DVec2::new(10.5, 20.25),
                            point_id: Some(1),
                        },
                        ColmapObservation {
                            pixel: DVec2::new(3.0, 4.0),
                            point_id: None,
                        },
                    ],
                },
                ColmapImage {
                    id: 2,
                    cam_from_world: pose(-2.9, [2.0, 0.0, -1.0]),
                    camera_id: 7,
                    name: "b.png".into(),
                    observations: Vec::new(),
                },
            ],
            points: vec![ColmapPoint {
                id: 1,
                position: DVec3::new(0.5, -0.25, 3.0),
                rgb: [200, 10, 0],
                error: 0.75,
                track: vec![(1, 0)],
            }],
        }
    }

    fn assert_same(a: &ColmapModel, b: &ColmapModel) {
        assert_eq!(a.cameras, b.cameras);
        assert_eq!(a.points, b.points);
        assert_eq!(a.images.len(), b.images.len());
        for (x, y) in a.images.iter().zip(&b.images) {
            assert_eq!((x.id, x.camera_id, &x.name), (y.id, y.camera_id, &y.name));
            assert_eq!(x.observations, y.observations);
            let (r, s) = (x.cam_from_world, y.cam_from_world);
            let (a, b) = (r.rotation.to_cols_array(), s.rotation.to_cols_array());
            assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12));
            assert!(r.translation.distance(s.translation) < 1e-12);
        }
    }

    #[test]
    fn a_model_round_trips_through_both_encodings() {
        let model = two_image_model();
        for encoding in [ColmapEncoding::Text, ColmapEncoding::Binary] {
            let dir = tempfile::tempdir().unwrap();
            write_model(dir.path(), &model, encoding).unwrap();
            assert_same(&read_model(dir.path()).unwrap(), &model);
        }
        // A rotation by nearly π (the quaternion's w near 0) survives too (the angle's
        // acos is good to ~1e-6° near 0).
        let back = read_model_of(&model, ColmapEncoding::Binary);
        assert!(
            back.images[1]
                .cam_from_world
                .rotation_angle_deg_to(&model.images[1].cam_from_world)
                < 1e-5
        );
    }

    fn read_model_of(model: &ColmapModel, encoding: ColmapEncoding) -> ColmapModel {
        let dir = tempfile::tempdir().unwrap();
        write_model(dir.path(), model, encoding).unwrap();
        read_model(dir.path()).unwrap()
    }

    #[test]
    fn the_binary_files_are_laid_out_as_colmap_reads_them() {
        // cameras.bin of one PINHOLE 640×360 camera, by hand: u64 count, u32 id, i32
        // model, u64 width, u64 height, 4 f64.
        let k = Intrinsics::centred(640, 360, 400.0, 410.0).unwrap();
        let model = ColmapModel {
            cameras: vec![ColmapCamera::pinhole(3, &k)],
            ..ColmapModel::default()
        };
        let [cameras, images, points] = encode_model(&model, ColmapEncoding::Binary).unwrap();
        let mut expected = 1u64.to_le_bytes().to_vec();
        expected.extend(3u32.to_le_bytes());
        expected.extend(1i32.to_le_bytes());
        expected.extend(640u64.to_le_bytes());
        expected.extend(360u64.to_le_bytes());
        for p in [400.0f64, 410.0, 320.0, 180.0] {
            expected.extend(p.to_le_bytes());
        }
        assert_eq!(cameras, expected);
        assert_eq!(images, 0u64.to_le_bytes());
        assert_eq!(points, 0u64.to_le_bytes());
    }

    #[test]
    fn broken_files_are_refused_naming_the_file_and_the_place() {
        let dir = tempfile::tempdir().unwrap();
        write_model(dir.path(), &two_image_model(), ColmapEncoding::Binary).unwrap();
        let images = dir.path().join("images.bin");
        let bytes = std::fs::read(&images).unwrap();
        // Cut short.
        std::fs::write(&images, &bytes[..bytes.len() - 5]).unwrap();
        let e = read_model(dir.path()).unwrap_err().to_string();
        assert!(e.contains("images.bin") && e.contains("expected"), "{e}");
        // A count no file can hold is refused before it is allocated.
        let mut huge = bytes.clone();
        huge[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        std::fs::write(&images, &huge).unwrap();
        let e = read_model(dir.path()).unwrap_err().to_string();
        assert!(e.contains("the image count says"), "{e}");
        // An unknown text model, and a pose line cut short.
        let text = tempfile::tempdir().unwrap();
        write_model(text.path(), &two_image_model(), ColmapEncoding::Text).unwrap();
        let cameras = text.path().join("cameras.txt");
        std::fs::write(&cameras, "1 PINHOLE_ISH 640 360 1 2 3 4\n").unwrap();
        let e = read_model(text.path()).unwrap_err().to_string();
        assert!(
            e.contains("cameras.txt") && e.contains("line 1") && e.contains("PINHOLE_ISH"),
            "{e}"
        );
        std::fs::write(&cameras, "# c\n1 PINHOLE 640 360 400 410 320\n").unwrap();
        let e = read_model(text.path()).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("4 parameters, found 3"),
            "{e}"
        );
        // No model at all.
        let empty = tempfile::tempdir().unwrap();
        let e = read_model(empty.path()).unwrap_err().to_string();
        assert!(e.contains("expected a COLMAP model"), "{e}");
        // Text cannot hold a name with a space.
        let mut spaced = two_image_model();
        spaced.images[1].name = "IMG 0001.jpg".into();
        let e = encode_model(&spaced, ColmapEncoding::Text)
            .unwrap_err()
            .to_string();
        assert!(e.contains("IMG 0001.jpg") && e.contains("binary"), "{e}");
        assert!(encode_model(&spaced, ColmapEncoding::Binary).is_ok());
    }

    #[test]
    fn a_distorted_camera_is_refused_with_the_fix() {
        let mut camera = ColmapCamera {
            id: 4,
            model: CAMERA_MODELS[4],
            width: 640,
            height: 480,
            params: vec![500.0, 500.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0],
        };
        // OPENCV with zero distortion is a pinhole.
        let k = camera.intrinsics().unwrap();
        assert_eq!((k.fx, k.cy, k.width), (500.0, 240.0, 640));
        camera.params[4] = -0.1;
        let e = camera.intrinsics().unwrap_err();
        assert!(
            e.contains("camera 4") && e.contains("image_undistorter"),
            "{e}"
        );
        camera.model = CAMERA_MODELS[5];
        assert!(camera.intrinsics().unwrap_err().contains("OPENCV_FISHEYE"));
    }

    fn photos(names: &[&str], width: u32, height: u32) -> RoomInput {
        RoomInput {
            name: "photos".into(),
            source: None,
            views: names
                .iter()
                .map(|n| View {
                    name: (*n).into(),
                    image: image::RgbImage::new(width, height),
                    file: None,
                    intrinsics: None,
                    ground_truth: None,
                    focal_prior: None,
                    known_camera: None,
                    sensor_depth: None,
                })
                .collect(),
            ground_truth: None,
        }
    }

    #[test]
    fn photos_take_the_cameras_of_the_images_named_after_them() {
        let model = two_image_model();
        // Photos of 1280×720: image a's camera (640×360) is of a resized copy.
        // b's camera 7 is 320×180: the same aspect, scaled by 4.
        let dir = Path::new("sparse/0");
        let mut room = photos(&["b", "a"], 1280, 720);
        assert_eq!(attach_known_cameras(&mut room, &model, dir).unwrap(), 2);
        let a = room.views[1].known_camera.unwrap();
        assert_eq!(
            (a.intrinsics.fx, a.intrinsics.fy, a.intrinsics.cx),
            (800.0, 820.0, 640.0)
        );
        let expected = model.images[0].cam_from_world.inverse();
        assert!(a.world_from_cam.translation.distance(expected.translation) < 1e-12);
        let b = room.views[0].known_camera.unwrap();
        assert_eq!(
            (b.intrinsics.fx, b.intrinsics.cx, b.intrinsics.cy),
            (800.0, 640.0, 360.0)
        );
        // A photo the model does not hold, and one of another shape.
        let mut room = photos(&["a", "c"], 1280, 720);
        let e = attach_known_cameras(&mut room, &model, dir)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sparse/0") && e.contains("photo `c`") && e.contains("images/a.jpg"),
            "{e}"
        );
        let mut room = photos(&["a"], 1000, 1000);
        let e = attach_known_cameras(&mut room, &model, dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains("640×360") && e.contains("1000×1000"), "{e}");
    }
}
