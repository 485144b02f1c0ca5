//! Between a COLMAP model and a run: the model's cameras as the photos' known cameras
//! (`run --poses colmap:DIR`), and a run's aligned cameras and fused points as a model
//! (`colmap/` beside `layout.json`).

use std::path::Path;

use glam::DVec2;

use super::{
    ColmapCamera, ColmapImage, ColmapModel, ColmapObservation, ColmapPoint, EXPORT_MAX_POINTS,
};
use crate::model::{AlignedScene, KnownCamera, RoomInput};
use crate::{Error, Result};

/// Whether COLMAP image `name` (a path relative to its image folder) names the photo of
/// view `view_name` (a photo's file stem, or a dataset's view name): the same name, or
/// the same file stem.
fn names_photo(name: &str, view_name: &str) -> bool {
    name == view_name
        || Path::new(name)
            .file_stem()
            .is_some_and(|stem| stem.to_string_lossy() == view_name)
}

/// Sets every view's [`known_camera`](crate::model::View::known_camera) from `model` (read
/// from `model_dir`, which errors name): the image whose name is the photo's file name or
/// stem, its pose inverted to `world_from_cam`, its camera as pinhole intrinsics, scaled
/// to the photo when COLMAP ran on a resized copy of the same aspect ratio. A photo with
/// no image, or with two, an image whose camera is missing or not a pinhole, and a camera
/// of another aspect ratio are errors naming the photo. Images of the model that match
/// no photo are left out; the count of those used is returned.
pub fn attach_known_cameras(
    room: &mut RoomInput,
    model: &ColmapModel,
    model_dir: &Path,
) -> Result<usize> {
    for view in &mut room.views {
        let mut matches = model
            .images
            .iter()
            .filter(|i| names_photo(&i.name, &view.name));
        let image = matches.next().ok_or_else(|| {
            let some: Vec<&str> = model
                .images
                .iter()
                .take(4)
                .map(|i| i.name.as_str())
                .collect();
            Error::format(
                model_dir,
                format!(
                    "no image for photo `{}` among the model's {} images (such as {some:?}): \
                     images are matched to photos by file name",
                    view.name,
                    model.images.len()
                ),
            )
        })?;
        if let Some(other) = matches.next() {
            return Err(Error::format(
                model_dir,
                format!(
                    "photo `{}` matches two images, `{}` and `{}`: expected one",
                    view.name, image.name, other.name
                ),
            ));
        }
        let camera = model
            .cameras
            .iter()
            .find(|c| c.id == image.camera_id)
            .ok_or_else(|| {
                Error::format(
                    model_dir,
                    format!(
                        "image `{}` names camera {}, which the model's cameras do not hold",
                        image.name, image.camera_id
                    ),
                )
            })?;
        let k = camera
            .intrinsics()
            .map_err(|e| Error::format(model_dir, format!("image `{}`: {e}", image.name)))?;
        let (width, height) = view.image.dimensions();
        let aspect = |w: u32, h: u32| w as f64 / h as f64;
        let intrinsics = if (k.width, k.height) == (width, height) {
            k
        } else if (aspect(k.width, k.height) / aspect(width, height) - 1.0).abs() < 2e-3 {
            k.resized(width, height)
        } else {
            return Err(Error::format(
                model_dir,
                format!(
                    "image `{}`: camera {} is {}×{} pixels, photo `{}` is {width}×{height}: \
                     expected the same photo or a resized copy of the same aspect ratio",
                    image.name, camera.id, k.width, k.height, view.name
                ),
            ));
        };
        view.known_camera = Some(KnownCamera {
            world_from_cam: image.cam_from_world.inverse(),
            intrinsics,
        });
    }
    Ok(room.views.len())
}

/// The file name each view's photo is written under in an exported model: the photo's own
/// file name where it was read from a file named after the view (`IMG_0001.jpg` for photo
/// `IMG_0001`), else the view's name with `.png` (a Structured3D view `0`, whose photo is
/// `0/rgb_rawlight.png`, is `0.png`).
pub fn photo_file_names(room: &RoomInput) -> Vec<String> {
    room.views
        .iter()
        .map(|view| {
            let own = view.file.as_deref().filter(|f| {
                f.file_stem()
                    .is_some_and(|stem| stem.to_string_lossy() == view.name)
            });
            own.and_then(|f| f.file_name())
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("{}.png", view.name))
        })
        .collect()
}

/// A COLMAP model of a run: one `PINHOLE` camera per photo (its intrinsics at the photo's
/// resolution), one image per photo named by `names` (ids from 1 in view order) with its
/// aligned `cam_from_world`, and the confident fused points (every k-th, at most
/// [`EXPORT_MAX_POINTS`]), each seen in the view whose pixel it came from: its photo pixel
/// is the image's 2D point, its colour the photo's there, its error the pixel distance
/// between that point and the 3D point projected into the camera.
pub fn model_from_run(
    room: &RoomInput,
    scene: &AlignedScene,
    names: &[String],
) -> Result<ColmapModel> {
    let views = scene.world_from_cam.len();
    if room.views.len() != views || scene.intrinsics.len() != views || names.len() != views {
        return Err(Error::Invalid(format!(
            "COLMAP export: {} photos, {views} cameras, {} intrinsics and {} names; expected one each",
            room.views.len(),
            scene.intrinsics.len(),
            names.len()
        )));
    }
    let confident: usize = scene
        .points_world
        .iter()
        .map(|points| (0..points.len()).filter(|&i| points.is_valid(i)).count())
        .sum();
    let stride = confident.div_ceil(EXPORT_MAX_POINTS).max(1);
    let mut model = ColmapModel::default();
    let mut taken = 0usize;
    let geometries = room.network_geometries()?;
    for (v, name) in names.iter().enumerate() {
        let (photo, k_network, g) = (&room.views[v].image, &scene.intrinsics[v], geometries[v]);
        let k_photo = g.photo_intrinsics(photo.width(), photo.height(), k_network);
        let id = v as u32 + 1;
        model.cameras.push(ColmapCamera::pinhole(id, &k_photo));
        let cam_from_world = scene.world_from_cam[v].inverse();
        let mut observations = Vec::new();
        if let Some(points) = scene.points_world.get(v) {
            for i in 0..points.len() {
                if !points.is_valid(i) {
                    continue;
                }
                taken += 1;
                if !taken.is_multiple_of(stride) {
                    continue;
                }
                let (column, row) = (i as u32 % k_network.width, i as u32 / k_network.width);
                let (u, v_photo) = g.to_photo(column as f64 + 0.5, row as f64 + 0.5);
                let pixel = DVec2::new(u, v_photo);
                let position = glam::DVec3::from_array(points.points[i].map(f64::from));
                let error = k_photo
                    .project(cam_from_world.transform_point(position))
                    .map_or(-1.0, |p| p.distance(pixel));
                let point_id = model.points.len() as u64 + 1;
                model.points.push(ColmapPoint {
                    id: point_id,
                    position,
                    rgb: g.photo_color(photo, column, row),
                    error,
                    track: vec![(id, observations.len() as u32)],
                });
                observations.push(ColmapObservation {
                    pixel,
                    point_id: Some(point_id),
                });
            }
        }
        model.images.push(ColmapImage {
            id,
            cam_from_world,
            camera_id: id,
            name: name.clone(),
            observations,
        });
    }
    Ok(model)
}
