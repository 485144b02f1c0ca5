//! Photos and images read and decoded: size limits before decoding, EXIF orientation and
//! focal length, HEIC through [`super::heic`].

use std::path::Path;

use super::{exif, heic, limits, read_file_at_most};
use crate::{Error, Result};

/// Reads and decodes an image file (PNG or JPEG), naming it in the error; sizes beyond
/// [`limits`] are refused before decoding.
pub fn read_image(path: &Path) -> Result<image::DynamicImage> {
    let bytes = read_file_at_most(path, limits::MAX_IMAGE_FILE_BYTES)?;
    decode_image(path, &bytes)
}

/// Decodes the PNG or JPEG `bytes` of the file at `path` (named in errors) the way it is
/// meant to be seen: turned and mirrored as its EXIF orientation says (a phone's portrait
/// photo is stored sideways with orientation 6), so the pixels, their size and everything
/// computed from them (the networks' input, the views, the layout's projections) are
/// upright. The size in its header is checked against [`limits::MAX_IMAGE_SIDE_PX`] and
/// the decoder's allocations against [`limits::MAX_IMAGE_DECODE_BYTES`] before any pixel is
/// decoded.
pub fn decode_image(path: &Path, bytes: &[u8]) -> Result<image::DynamicImage> {
    decode_photo(path, bytes).map(|(image, _)| image)
}

/// Reads a photo file as [`read_image`] does, with the focal length its EXIF gives
/// ([`exif::focal_from_exif`]; `None` without one, or when the block does not parse).
pub fn read_photo(path: &Path) -> Result<(image::RgbImage, Option<crate::model::FocalPrior>)> {
    let bytes = read_file_at_most(path, limits::MAX_IMAGE_FILE_BYTES)?;
    decode_photo(path, &bytes).map(|(image, focal)| (image.into_rgb8(), focal))
}

/// [`decode_image`], with the focal length the photo's EXIF gives.
pub fn decode_photo(
    path: &Path,
    bytes: &[u8],
) -> Result<(image::DynamicImage, Option<crate::model::FocalPrior>)> {
    let failed = |cause| Error::Image {
        path: path.to_path_buf(),
        cause,
    };
    if bytes.is_empty() {
        return Err(Error::format(
            path,
            "the file is empty (0 bytes); expected a PNG or JPEG image",
        ));
    }
    if heic::is_heic(path) || heic::looks_like_heif(bytes) {
        let (image, focal) = heic::decode_heic(path, bytes)?;
        return Ok((image::DynamicImage::ImageRgb8(image), focal));
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?;
    let mut image_limits = image::Limits::default();
    image_limits.max_image_width = Some(limits::MAX_IMAGE_SIDE_PX);
    image_limits.max_image_height = Some(limits::MAX_IMAGE_SIDE_PX);
    image_limits.max_alloc = Some(limits::MAX_IMAGE_DECODE_BYTES);
    reader.limits(image_limits.clone());
    let mut decoder = reader.into_decoder().map_err(failed)?;
    // As `ImageReader::decode` does: the whole decoded size is checked against the
    // limits before any pixel is decoded.
    image_limits
        .reserve(image::ImageDecoder::total_bytes(&decoder))
        .map_err(failed)?;
    // An EXIF block that cannot be read leaves the image as stored: the photo is still
    // usable, only maybe sideways, which the user sees in the Views panel.
    let orientation = image::ImageDecoder::orientation(&mut decoder)
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let (stored_width, stored_height) = image::ImageDecoder::dimensions(&decoder);
    let focal = image::ImageDecoder::exif_metadata(&mut decoder)
        .ok()
        .flatten()
        .and_then(|raw| {
            exif::focal_from_exif(&raw, stored_width, stored_height)
                .ok()
                .flatten()
        });
    let mut image = image::DynamicImage::from_decoder(decoder).map_err(failed)?;
    image.apply_orientation(orientation);
    Ok((image, focal))
}
