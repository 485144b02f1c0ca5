//! HEIC/HEIF photos: told apart by their name or their first bytes, and decoded by libheif
//! where this build has the `heic` feature ([`super::libheif`]), else refused with how to
//! convert them.

use std::path::Path;

use crate::Result;
use crate::model::FocalPrior;

/// What to do with a HEIC photo that cannot be decoded here.
pub const HEIC_ADVICE: &str = "convert them to JPEG first \
     (`heif-convert IMG.heic IMG.jpg` from Debian's libheif-examples, or \
     `for f in *.heic; do heif-convert \"$f\" \"${f%.heic}.jpg\"; done`)";

/// Whether this build decodes HEIC photos (the `heic` feature; libheif is then loaded
/// when the first one is read).
pub const DECODES_HEIC: bool = cfg!(feature = "heic");

/// Whether `path` names a HEIC/HEIF photo (by its ending, any case).
pub fn is_heic(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "heic" | "heif"))
}

/// Whether `bytes` start like a HEIF file: an ISO BMFF `ftyp` box of a HEIF brand.
pub fn looks_like_heif(bytes: &[u8]) -> bool {
    const BRANDS: [&[u8; 4]; 8] = [
        b"heic", b"heix", b"heim", b"heis", b"hevc", b"hevx", b"mif1", b"msf1",
    ];
    bytes.get(4..8) == Some(b"ftyp")
        && bytes
            .get(8..12)
            .is_some_and(|b| BRANDS.iter().any(|x| b == *x))
}

/// Whether HEIC photos can be decoded here: `Err` says why not (no `heic` feature in this
/// build, or libheif not loadable: what was tried).
pub fn heic_decoder() -> std::result::Result<(), String> {
    #[cfg(feature = "heic")]
    {
        super::libheif::libheif_available()
    }
    #[cfg(not(feature = "heic"))]
    {
        Err("this build has no `heic` feature".into())
    }
}

/// Decodes the HEIC photo `bytes` (of `path`, named in errors) to upright 8-bit RGB with
/// the focal length its EXIF gives; without the `heic` feature, the refusal.
pub fn decode_heic(path: &Path, bytes: &[u8]) -> Result<(image::RgbImage, Option<FocalPrior>)> {
    #[cfg(feature = "heic")]
    {
        super::libheif::decode_heic(path, bytes)
    }
    #[cfg(not(feature = "heic"))]
    {
        let _ = bytes;
        Err(crate::Error::format(
            path,
            format!(
                "is a HEIC photo, which this build does not decode (rebuilt with the `heic` \
                 feature it does, with libheif): {HEIC_ADVICE}"
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heif_files_are_told_by_name_and_by_their_first_bytes() {
        assert!(is_heic(Path::new("IMG_0001.HEIC")) && is_heic(Path::new("a/b.heif")));
        assert!(!is_heic(Path::new("a.jpg")) && !is_heic(Path::new("heic")));
        let heic = std::fs::read(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/photo_formats/halves.heic"),
        )
        .unwrap();
        assert!(looks_like_heif(&heic));
        assert!(!looks_like_heif(b"\xff\xd8\xff\xe0JFIF"));
        assert!(!looks_like_heif(b"\0\0\0\x18ftypisom"));
        assert!(!looks_like_heif(b""));
    }

    #[cfg(feature = "heic")]
    #[test]
    fn a_heic_photo_decodes_upright_with_its_exif_focal_length() {
        // Written by libheif's heif-enc from a Pillow JPEG: 64×48, left half red, right
        // half blue, EXIF FocalLengthIn35mmFilm 28 (tests/photo_formats/README.md).
        if let Err(why) = heic_decoder() {
            // .ci/run installs libheif1; elsewhere this is said, not hidden.
            assert!(
                std::env::var_os("ROOMLAYOUT_REQUIRE_LIBHEIF").is_none(),
                "libheif is required here: {why}"
            );
            eprintln!("skipped: libheif cannot be loaded ({why})");
            return;
        }
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/photo_formats/halves.heic");
        let bytes = std::fs::read(&path).unwrap();
        let (image, focal) = decode_heic(&path, &bytes).unwrap();
        assert_eq!(image.dimensions(), (64, 48));
        let near = |p: [u8; 3], q: [u8; 3]| p.iter().zip(q).all(|(a, b)| a.abs_diff(b) <= 24);
        assert!(
            near(image.get_pixel(8, 24).0, [220, 30, 30]),
            "{:?}",
            image.get_pixel(8, 24)
        );
        assert!(
            near(image.get_pixel(56, 24).0, [30, 30, 220]),
            "{:?}",
            image.get_pixel(56, 24)
        );
        // 28 mm of a 43.27 mm diagonal, over this photo's 80 px diagonal.
        let focal = focal.unwrap();
        assert!(
            (focal.focal_px - 28.0 * 80.0 / 43.266_615_305_567_87).abs() < 1e-6,
            "{focal:?}"
        );
        // Read as every photo is: the same pixels and focal length.
        let (read, read_focal) = crate::io::read_photo(&path).unwrap();
        assert_eq!(read, image);
        assert_eq!(read_focal, Some(focal));
        // Not a HEIC file: refused with the file named.
        let error = decode_heic(&path, b"\0\0\0\x18ftypheicnot really")
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("halves.heic") && error.contains("not a readable HEIC photo"),
            "{error}"
        );
    }
}
