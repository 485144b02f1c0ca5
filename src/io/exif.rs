//! A photo's focal length from its EXIF block, in pixels, as a prior for the alignment
//! (docs/formats.md, "Photos"). Two ways, the first that the block allows:
//!
//! - `FocalLengthIn35mmFilm` (mm): the focal length a 36 × 24 mm frame would need for the
//!   same field of view along the diagonal, so `f_px = f35 · diagonal_px / 43.27`
//!   (43.27 mm is that frame's diagonal);
//! - `FocalLength` (mm) with the sensor's `FocalPlaneXResolution` (pixels per
//!   `FocalPlaneResolutionUnit`: inch by default, cm, mm or µm): `f_px = f_mm · px_per_mm`,
//!   scaled by `stored width / PixelXDimension` where the photo was resized after capture.
//!
//! Both are read on the stored (not yet turned upright) photo; a focal length in pixels
//! does not change when the photo is turned by a multiple of 90°.

use exif::{In, Tag, Value};

use crate::model::{FocalPrior, FocalPriorKind};

/// The diagonal of a 36 × 24 mm frame, mm.
const FULL_FRAME_DIAGONAL_MM: f64 = 43.266_615_305_567_87;

/// The focal length that `raw` (a photo's EXIF block: TIFF data, with or without JPEG's
/// `Exif\0\0` prefix) gives for the stored `width × height` photo; `Ok(None)` when it has
/// neither way to tell. A block that does not parse is the error (the caller says so and
/// goes on without a prior).
pub fn focal_from_exif(
    raw: &[u8],
    width: u32,
    height: u32,
) -> std::result::Result<Option<FocalPrior>, String> {
    let tiff = raw.strip_prefix(b"Exif\0\0").unwrap_or(raw);
    let exif = exif::Reader::new()
        .read_raw(tiff.to_vec())
        .map_err(|e| format!("its EXIF block does not parse ({e})"))?;
    let number = |tag: Tag| -> Option<f64> {
        let field = exif.get_field(tag, In::PRIMARY)?;
        match &field.value {
            Value::Rational(r) => r.first().filter(|r| r.denom != 0).map(|r| r.to_f64()),
            Value::Short(_) | Value::Long(_) => field.value.get_uint(0).map(f64::from),
            _ => None,
        }
    };
    let usable = |f: f64| f.is_finite() && f > 0.0;
    if let Some(f35) = number(Tag::FocalLengthIn35mmFilm).filter(|&f| usable(f)) {
        let diagonal_px = (width as f64).hypot(height as f64);
        return Ok(Some(FocalPrior {
            focal_px: f35 * diagonal_px / FULL_FRAME_DIAGONAL_MM,
            kind: FocalPriorKind::Exif35mm,
        }));
    }
    let (Some(focal_mm), Some(x_resolution)) = (
        number(Tag::FocalLength).filter(|&f| usable(f)),
        number(Tag::FocalPlaneXResolution).filter(|&f| usable(f)),
    ) else {
        return Ok(None);
    };
    // FocalPlaneResolutionUnit: 2 inch (the default), 3 cm, 4 mm, 5 µm.
    let unit_mm = match number(Tag::FocalPlaneResolutionUnit).map(|u| u as u32) {
        None | Some(2) => 25.4,
        Some(3) => 10.0,
        Some(4) => 1.0,
        Some(5) => 0.001,
        Some(other) => {
            return Err(format!(
                "FocalPlaneResolutionUnit {other} is not one EXIF defines"
            ));
        }
    };
    let mut focal_px = focal_mm * x_resolution / unit_mm;
    if let Some(captured_width) = number(Tag::PixelXDimension).filter(|&w| usable(w))
        && (captured_width - width as f64).abs() > 0.5
        && (captured_width - height as f64).abs() > 0.5
    {
        focal_px *= width as f64 / captured_width;
    }
    Ok(Some(FocalPrior {
        focal_px,
        kind: FocalPriorKind::ExifFocalPlane,
    }))
}
