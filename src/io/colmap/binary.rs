//! COLMAP's binary encoding (`cameras.bin`, `images.bin`, `points3D.bin`): little-endian,
//! a `u64` count before each list, as COLMAP's `ReadBinaryLittleEndian` and pycolmap.

use std::path::Path;

use glam::{DVec2, DVec3};

use super::{
    CameraModel, ColmapCamera, ColmapImage, ColmapModel, ColmapObservation, ColmapPoint,
    MAX_COLMAP_ITEMS, pose_of, quaternion_of,
};
use crate::{Error, Result};

/// A little-endian reader over a file's bytes whose errors name the file and the offset.
struct Bytes<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn new(path: &'a Path, bytes: &'a [u8]) -> Self {
        Bytes { path, bytes, at: 0 }
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let end = self.at.checked_add(N).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(Error::format(
                self.path,
                format!(
                    "ends at byte {} where {what} ({N} bytes) was expected",
                    self.bytes.len()
                ),
            ));
        };
        let mut out = [0u8; N];
        out.copy_from_slice(&self.bytes[self.at..end]);
        self.at = end;
        Ok(out)
    }

    fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }
    fn i64(&mut self, what: &str) -> Result<i64> {
        Ok(i64::from_le_bytes(self.take(what)?))
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }
    fn i32(&mut self, what: &str) -> Result<i32> {
        Ok(i32::from_le_bytes(self.take(what)?))
    }
    fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(what)?))
    }

    /// A count of items of `item_bytes` bytes at least each, checked against the bytes
    /// left and [`MAX_COLMAP_ITEMS`] before anything is allocated for them.
    fn count(&mut self, what: &str, item_bytes: u64) -> Result<usize> {
        let count = self.u64(what)?;
        let left = (self.bytes.len() - self.at) as u64;
        if count > MAX_COLMAP_ITEMS || count.saturating_mul(item_bytes) > left {
            return Err(Error::format(
                self.path,
                format!(
                    "byte {}: {what} says {count}, more than the {left} bytes left can hold (or than {MAX_COLMAP_ITEMS})",
                    self.at - 8
                ),
            ));
        }
        Ok(count as usize)
    }

    fn name(&mut self) -> Result<String> {
        let rest = &self.bytes[self.at..];
        let end = rest.iter().position(|&b| b == 0).ok_or_else(|| {
            Error::format(
                self.path,
                format!("byte {}: an image name with no terminating 0 byte", self.at),
            )
        })?;
        let name = std::str::from_utf8(&rest[..end])
            .map_err(|_| {
                Error::format(
                    self.path,
                    format!("byte {}: an image name that is not UTF-8", self.at),
                )
            })?
            .to_owned();
        self.at += end + 1;
        Ok(name)
    }

    fn finish(&self) -> Result<()> {
        if self.at != self.bytes.len() {
            return Err(Error::format(
                self.path,
                format!(
                    "{} bytes left over after the last item (byte {})",
                    self.bytes.len() - self.at,
                    self.at
                ),
            ));
        }
        Ok(())
    }
}

pub(super) fn parse_cameras_binary(path: &Path, bytes: &[u8]) -> Result<Vec<ColmapCamera>> {
    let mut r = Bytes::new(path, bytes);
    let count = r.count("the camera count", 24)?;
    let mut cameras = Vec::with_capacity(count);
    for _ in 0..count {
        let id = r.u32("a CAMERA_ID")?;
        let model_id = r.i32("a model id")?;
        let model = CameraModel::by_id(model_id).ok_or_else(|| {
            Error::format(
                path,
                format!("camera {id}: unknown camera model id {model_id}"),
            )
        })?;
        let width = r.u64("a width")?;
        let height = r.u64("a height")?;
        let params = (0..model.parameter_count)
            .map(|_| r.f64("a camera parameter"))
            .collect::<Result<Vec<_>>>()?;
        cameras.push(ColmapCamera {
            id,
            model,
            width,
            height,
            params,
        });
    }
    r.finish()?;
    Ok(cameras)
}

pub(super) fn parse_images_binary(path: &Path, bytes: &[u8]) -> Result<Vec<ColmapImage>> {
    let mut r = Bytes::new(path, bytes);
    let count = r.count("the image count", 4 + 56 + 4 + 1 + 8)?;
    let mut images = Vec::with_capacity(count);
    for _ in 0..count {
        let id = r.u32("an IMAGE_ID")?;
        let mut q = [0.0; 4];
        for c in &mut q {
            *c = r.f64("a quaternion component")?;
        }
        let mut t = [0.0; 3];
        for c in &mut t {
            *c = r.f64("a translation component")?;
        }
        let camera_id = r.u32("a CAMERA_ID")?;
        let name = r.name()?;
        let cam_from_world =
            pose_of(q, t).map_err(|e| Error::format(path, format!("image {id}: {e}")))?;
        let observation_count = r.count("a 2D point count", 24)?;
        let observations = (0..observation_count)
            .map(|_| {
                let x = r.f64("a 2D point's X")?;
                let y = r.f64("a 2D point's Y")?;
                let point = r.i64("a POINT3D_ID")?;
                Ok(ColmapObservation {
                    pixel: DVec2::new(x, y),
                    point_id: u64::try_from(point).ok(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        images.push(ColmapImage {
            id,
            cam_from_world,
            camera_id,
            name,
            observations,
        });
    }
    r.finish()?;
    Ok(images)
}

pub(super) fn parse_points_binary(path: &Path, bytes: &[u8]) -> Result<Vec<ColmapPoint>> {
    let mut r = Bytes::new(path, bytes);
    let count = r.count("the point count", 8 + 24 + 3 + 8 + 8)?;
    let mut points = Vec::with_capacity(count);
    for _ in 0..count {
        let id = r.u64("a POINT3D_ID")?;
        let mut position = [0.0; 3];
        for c in &mut position {
            *c = r.f64("a point coordinate")?;
        }
        let rgb = r.take::<3>("a colour")?;
        let error = r.f64("an error")?;
        let track_length = r.count("a track length", 8)?;
        let track = (0..track_length)
            .map(|_| Ok((r.u32("an IMAGE_ID")?, r.u32("a POINT2D_IDX")?)))
            .collect::<Result<Vec<_>>>()?;
        points.push(ColmapPoint {
            id,
            position: DVec3::from_array(position),
            rgb,
            error,
            track,
        });
    }
    r.finish()?;
    Ok(points)
}

pub(super) fn encode_binary(model: &ColmapModel) -> [Vec<u8>; 3] {
    let mut cameras = Vec::new();
    cameras.extend_from_slice(&(model.cameras.len() as u64).to_le_bytes());
    for c in &model.cameras {
        cameras.extend_from_slice(&c.id.to_le_bytes());
        cameras.extend_from_slice(&c.model.id.to_le_bytes());
        cameras.extend_from_slice(&c.width.to_le_bytes());
        cameras.extend_from_slice(&c.height.to_le_bytes());
        for p in &c.params {
            cameras.extend_from_slice(&p.to_le_bytes());
        }
    }
    let mut images = Vec::new();
    images.extend_from_slice(&(model.images.len() as u64).to_le_bytes());
    for image in &model.images {
        let (q, t) = quaternion_of(&image.cam_from_world);
        images.extend_from_slice(&image.id.to_le_bytes());
        for c in q.iter().chain(&t) {
            images.extend_from_slice(&c.to_le_bytes());
        }
        images.extend_from_slice(&image.camera_id.to_le_bytes());
        images.extend_from_slice(image.name.as_bytes());
        images.push(0);
        images.extend_from_slice(&(image.observations.len() as u64).to_le_bytes());
        for o in &image.observations {
            images.extend_from_slice(&o.pixel.x.to_le_bytes());
            images.extend_from_slice(&o.pixel.y.to_le_bytes());
            let id = o.point_id.map_or(-1, |p| p as i64);
            images.extend_from_slice(&id.to_le_bytes());
        }
    }
    let mut points = Vec::new();
    points.extend_from_slice(&(model.points.len() as u64).to_le_bytes());
    for p in &model.points {
        points.extend_from_slice(&p.id.to_le_bytes());
        for c in p.position.to_array() {
            points.extend_from_slice(&c.to_le_bytes());
        }
        points.extend_from_slice(&p.rgb);
        points.extend_from_slice(&p.error.to_le_bytes());
        points.extend_from_slice(&(p.track.len() as u64).to_le_bytes());
        for (image, index) in &p.track {
            points.extend_from_slice(&image.to_le_bytes());
            points.extend_from_slice(&index.to_le_bytes());
        }
    }
    [cameras, images, points]
}
