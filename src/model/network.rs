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

    /// The geometry that fills exactly `out_width × out_height` network pixels with a
    /// `width × height` photo: resized to cover it, then centre-cropped (the crop along the
    /// photo's longer side, relative to that size).
    pub fn for_image_cropped_to(
        width: u32,
        height: u32,
        out_width: u32,
        out_height: u32,
    ) -> Result<Self> {
        if width == 0 || height == 0 || out_width == 0 || out_height == 0 {
            return Err(Error::Invalid(format!(
                "cannot fit a {width}×{height} image into {out_width}×{out_height}"
            )));
        }
        let scale = (out_width as f64 / width as f64).max(out_height as f64 / height as f64);
        let resized_w = (width as f64 * scale).round().max(out_width as f64);
        let resized_h = (height as f64 * scale).round().max(out_height as f64);
        Ok(NetworkGeometry {
            scale,
            width: out_width,
            height: out_height,
            crop_x: ((resized_w - out_width as f64) / 2.0).floor(),
            crop_y: ((resized_h - out_height as f64) / 2.0).floor(),
        })
    }

    /// The geometry of each photo of a set run together (`sizes` in pixels, in view
    /// order). Photos that come out at one network size keep [`Self::for_image`]'s. Of a
    /// set of several aspect ratios (landscape and portrait photos, say), a pair needs
    /// one size: every photo is resized to cover one common network size and
    /// centre-cropped to it. That size is the [`Self::for_image`] size of one of the
    /// photos, or 512×512, whichever keeps the most of the photos' area in all.
    pub fn for_photo_set(sizes: &[(u32, u32)]) -> Result<Vec<Self>> {
        let own: Vec<NetworkGeometry> = sizes
            .iter()
            .map(|&(w, h)| Self::for_image(w, h))
            .collect::<Result<_>>()?;
        let Some(first) = own.first() else {
            return Ok(own);
        };
        if own
            .iter()
            .all(|g| (g.width, g.height) == (first.width, first.height))
        {
            return Ok(own);
        }
        // In view order, then the square: on a tie the earlier one stays.
        let mut candidates: Vec<(u32, u32)> = Vec::new();
        let square = (NETWORK_LONG_EDGE, NETWORK_LONG_EDGE);
        for size in own.iter().map(|g| (g.width, g.height)).chain([square]) {
            if !candidates.contains(&size) {
                candidates.push(size);
            }
        }
        // The fraction of a photo's area a crop to `target`'s aspect keeps.
        let kept = |&(w, h): &(u32, u32), &(tw, th): &(u32, u32)| {
            let (photo, target) = (w as f64 / h as f64, tw as f64 / th as f64);
            (photo / target).min(target / photo)
        };
        let total = |target: &(u32, u32)| sizes.iter().map(|s| kept(s, target)).sum::<f64>();
        let mut best = candidates[0];
        for candidate in &candidates[1..] {
            if total(candidate) > total(&best) + 1e-12 {
                best = *candidate;
            }
        }
        sizes
            .iter()
            .map(|&(w, h)| Self::for_image_cropped_to(w, h, best.0, best.1))
            .collect()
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

    #[test]
    fn a_set_of_one_aspect_keeps_each_photos_own_geometry() {
        let set = NetworkGeometry::for_photo_set(&[(1280, 720), (1920, 1080), (640, 360)]).unwrap();
        for (g, (w, h)) in set.iter().zip([(1280, 720), (1920, 1080), (640, 360)]) {
            assert_eq!(*g, NetworkGeometry::for_image(w, h).unwrap());
        }
        assert!(NetworkGeometry::for_photo_set(&[]).unwrap().is_empty());
        assert!(NetworkGeometry::for_photo_set(&[(1280, 720), (10000, 10)]).is_err());
    }

    #[test]
    fn a_portrait_photo_among_landscapes_is_cropped_to_their_size() {
        // Three 16:9 landscapes and one 9:16 portrait: all come out 512×288, the portrait
        // resized to 512 wide (720 × 1280 → 512 × 910) and its middle 288 rows kept.
        let set =
            NetworkGeometry::for_photo_set(&[(1280, 720), (1280, 720), (720, 1280), (1280, 720)])
                .unwrap();
        assert!(set.iter().all(|g| (g.width, g.height) == (512, 288)));
        assert_eq!(set[0], NetworkGeometry::for_image(1280, 720).unwrap());
        let portrait = set[2];
        assert!((portrait.scale - 512.0 / 720.0).abs() < 1e-12);
        assert_eq!((portrait.crop_x, portrait.crop_y), (0.0, 311.0));
        // The crop is in the geometry: the network image's centre is the photo's centre
        // (within the rounding of the resize), and its intrinsics map back to the photo's.
        let (u, v) = portrait.to_photo(256.0, 144.0);
        assert!(
            (u - 360.0).abs() < 1e-9 && (v - 640.0).abs() < 1.0,
            "{u} {v}"
        );
        let k = Intrinsics::centred(720, 1280, 1000.0, 1000.0).unwrap();
        let network = portrait.intrinsics(&k);
        assert_eq!((network.width, network.height), (512, 288));
        let back = portrait.photo_intrinsics(720, 1280, &network);
        assert!((back.cx - k.cx).abs() < 1e-9 && (back.cy - k.cy).abs() < 1e-9);
        assert!((back.fx - k.fx).abs() < 1e-9);
    }

    #[test]
    fn mixed_aspects_take_the_size_that_keeps_most_first_photo_first() {
        // 4:3 and 3:4: either's size keeps 100 % + 56 %, a square 75 % + 75 %: the first
        // photo's size wins the tie with the second's.
        let set = NetworkGeometry::for_photo_set(&[(640, 480), (480, 640)]).unwrap();
        let sizes: Vec<(u32, u32)> = set.iter().map(|g| (g.width, g.height)).collect();
        assert_eq!(sizes, vec![(512, 384), (512, 384)]);
        // 16:9, 9:16 and 1:1: a square keeps the most.
        let set =
            NetworkGeometry::for_photo_set(&[(1600, 900), (900, 1600), (1000, 1000)]).unwrap();
        assert!(
            set.iter().all(|g| (g.width, g.height) == (512, 512)),
            "{set:?}"
        );
    }
}
