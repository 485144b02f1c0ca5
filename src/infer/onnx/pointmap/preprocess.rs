//! DUSt3R's preprocessing of a photo for the pointmap network.

use super::*;

/// One photo as the network sees it.
#[derive(Clone, Debug)]
pub struct NetworkImage {
    /// Its geometry (size, crop).
    pub geometry: NetworkGeometry,
    /// (3, H, W) values (x/255 − 0.5)/0.5.
    pub chw: Vec<f32>,
}

/// DUSt3R's preprocessing of one photo: resized and cropped by `geometry` (its room's,
/// [`RoomInput::network_geometries`]), values as the network was trained on.
pub fn preprocess(photo: &image::RgbImage, geometry: NetworkGeometry) -> Result<NetworkImage> {
    if photo.width() == 0 || photo.height() == 0 {
        return Err(Error::Invalid("an empty photo".into()));
    }
    let resized_w = (photo.width() as f64 * geometry.scale).round() as u32;
    let resized_h = (photo.height() as f64 * geometry.scale).round() as u32;
    let resized = image::imageops::resize(
        photo,
        resized_w,
        resized_h,
        image::imageops::FilterType::Lanczos3,
    );
    let (w, h) = (geometry.width as usize, geometry.height as usize);
    let (x0, y0) = (geometry.crop_x as u32, geometry.crop_y as u32);
    let mut chw = vec![0f32; 3 * w * h];
    for y in 0..h {
        for x in 0..w {
            let p = resized.get_pixel(x0 + x as u32, y0 + y as u32).0;
            for c in 0..3 {
                chw[c * w * h + y * w + x] = (p[c] as f32 / 255.0 - 0.5) / 0.5;
            }
        }
    }
    Ok(NetworkImage { geometry, chw })
}
