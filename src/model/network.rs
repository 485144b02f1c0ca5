//! The network image geometry: how a photo is resized and cropped for the networks, and
//! the photo size of the authors' cached outputs.

use crate::geom::Intrinsics;
use crate::{Error, Result};

/// The photo size the reference cache's boxes are in (Structured3D's perspective views).
pub const REFERENCE_PHOTO_SIZE: (u32, u32) = (1280, 720);

/// The network input geometry of an image (as DUSt3R's loader): resize so the long edge
/// is 512, then centre-crop each side down to a multiple of 16.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkGeometry {
    /// Resize factor from the photo to the network image.
    pub scale: f64,
    /// Network image width (multiple of 16).
    pub width: u32,
    /// Network image height (multiple of 16).
    pub height: u32,
    /// Pixels cropped on the left, after resizing.
    pub crop_x: f64,
    /// Pixels cropped at the top, after resizing.
    pub crop_y: f64,
}

/// Long edge of the network input.
pub const NETWORK_LONG_EDGE: u32 = 512;

impl NetworkGeometry {
    /// The geometry for a `width × height` photo (1280×720 → 512×288).
    pub fn for_image(width: u32, height: u32) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::Invalid(format!(
                "cannot resize an empty {width}×{height} image"
            )));
        }
        let scale = NETWORK_LONG_EDGE as f64 / width.max(height) as f64;
        let resized_w = (width as f64 * scale).round();
        let resized_h = (height as f64 * scale).round();
        let out_w = (resized_w as u32 / 16) * 16;
        let out_h = (resized_h as u32 / 16) * 16;
        if out_w == 0 || out_h == 0 {
            return Err(Error::Invalid(format!(
                "{width}×{height} is too elongated for the network (a side below 16 px after resizing)"
            )));
        }
        Ok(NetworkGeometry {
            scale,
            width: out_w,
            height: out_h,
            crop_x: ((resized_w - out_w as f64) / 2.0).floor(),
            crop_y: ((resized_h - out_h as f64) / 2.0).floor(),
        })
    }

    /// Intrinsics of the network image from the photo's.
    pub fn intrinsics(&self, photo: &Intrinsics) -> Intrinsics {
        Intrinsics {
            width: self.width,
            height: self.height,
            fx: photo.fx * self.scale,
            fy: photo.fy * self.scale,
            cx: photo.cx * self.scale - self.crop_x,
            cy: photo.cy * self.scale - self.crop_y,
        }
    }

    /// Intrinsics of the photo (`photo_width × photo_height`) from the network image's
    /// `network`: the inverse of [`Self::intrinsics`].
    pub fn photo_intrinsics(
        &self,
        photo_width: u32,
        photo_height: u32,
        network: &Intrinsics,
    ) -> Intrinsics {
        Intrinsics {
            width: photo_width,
            height: photo_height,
            fx: network.fx / self.scale,
            fy: network.fy / self.scale,
            cx: (network.cx + self.crop_x) / self.scale,
            cy: (network.cy + self.crop_y) / self.scale,
        }
    }

    /// Continuous photo coordinates of a continuous network-image coordinate.
    pub fn to_photo(&self, u: f64, v: f64) -> (f64, f64) {
        (
            (u + self.crop_x) / self.scale,
            (v + self.crop_y) / self.scale,
        )
    }

    /// The photo's colour under the centre of network pixel (`column`, `row`) (nearest
    /// photo pixel, clamped to the photo). `photo` must be non-empty.
    pub fn photo_color(&self, photo: &image::RgbImage, column: u32, row: u32) -> [u8; 3] {
        let (u, v) = self.to_photo(column as f64 + 0.5, row as f64 + 0.5);
        let clamp = |x: f64, size: u32| (x.max(0.0) as u32).min(size.saturating_sub(1));
        photo
            .get_pixel(clamp(u, photo.width()), clamp(v, photo.height()))
            .0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured3d_size_maps_to_512_by_288() {
        let g = NetworkGeometry::for_image(1280, 720).unwrap();
        assert_eq!((g.width, g.height), (512, 288));
        assert_eq!((g.crop_x, g.crop_y), (0.0, 0.0));
        let k = g.intrinsics(&Intrinsics::centred(1280, 720, 762.0, 762.0).unwrap());
        assert!((k.fx - 304.8).abs() < 1e-9 && (k.cx - 256.0).abs() < 1e-9);
        // 640×480 → 512×384; 1000×700 → 512×358.4 → 512×352 with a 3 px crop.
        let g = NetworkGeometry::for_image(1000, 700).unwrap();
        assert_eq!((g.width, g.height, g.crop_y), (512, 352, 3.0));
        assert!(NetworkGeometry::for_image(10000, 10).is_err());
    }
}
