//! Writes a room in the Structured3D layout (used by `synth`).

use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{DynamicImage, ImageEncoder};

use super::files::Annotation3d;
use super::{ANNOTATION_FILE, CAMERA_POSE_FILE, DEPTH_FILE, LAYOUT_FILE, ViewFiles};
use crate::io::write_atomic;
use crate::{Error, Result};

/// Encodes an image as PNG (fast compression), naming `path` in the error.
pub fn encode_png(image: &DynamicImage, path: &Path) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let encoder =
        PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Adaptive);
    encoder
        .write_image(
            image.as_bytes(),
            image.width(),
            image.height(),
            image.color().into(),
        )
        .map_err(|cause| Error::Image {
            path: path.to_path_buf(),
            cause,
        })?;
    Ok(bytes)
}

fn json_bytes<T: serde::Serialize>(value: &T, path: &Path) -> Result<Vec<u8>> {
    serde_json::to_vec(value).map_err(|cause| Error::Json {
        path: path.to_path_buf(),
        cause,
    })
}

/// Writes `scene_dir/annotation_3d.json` and, for each view,
/// `scene_dir/2D_rendering/<room_id>/perspective/full/<view name>/` with
/// `camera_pose.txt`, `layout.json`, the photo and `depth.png`. Every file is written
/// atomically.
pub fn write_room(
    scene_dir: &Path,
    annotation: &Annotation3d,
    room_id: &str,
    views: &[ViewFiles],
) -> Result<()> {
    let annotation_path = scene_dir.join(ANNOTATION_FILE);
    write_atomic(&annotation_path, &json_bytes(annotation, &annotation_path)?)?;
    for view in views {
        let dir = scene_dir
            .join("2D_rendering")
            .join(room_id)
            .join("perspective")
            .join("full")
            .join(&view.name);
        write_atomic(
            &dir.join(CAMERA_POSE_FILE),
            view.camera_pose.to_line().as_bytes(),
        )?;
        let layout_path = dir.join(LAYOUT_FILE);
        write_atomic(&layout_path, &json_bytes(&view.layout, &layout_path)?)?;
        let rgb_path = dir.join(&view.rgb_name);
        let rgb = DynamicImage::ImageRgb8(view.rgb.clone());
        write_atomic(&rgb_path, &encode_png(&rgb, &rgb_path)?)?;
        let depth_path = dir.join(DEPTH_FILE);
        let depth = DynamicImage::ImageLuma16(view.depth_mm.clone());
        write_atomic(&depth_path, &encode_png(&depth, &depth_path)?)?;
    }
    Ok(())
}
