use super::*;

/// A TIFF-format EXIF block (what a JPEG's APP1 segment holds after "Exif\0\0")
/// with one entry: the orientation tag 0x0112, a SHORT, `orientation`.
fn exif_with_orientation(orientation: u16) -> Vec<u8> {
    let mut exif = b"II*\0".to_vec(); // little-endian TIFF
    exif.extend(8u32.to_le_bytes()); // the first IFD right after the header
    exif.extend(1u16.to_le_bytes()); // one entry
    exif.extend(0x0112u16.to_le_bytes()); // Orientation
    exif.extend(3u16.to_le_bytes()); // SHORT
    exif.extend(1u32.to_le_bytes()); // one value
    exif.extend(orientation.to_le_bytes());
    exif.extend([0, 0]); // the value's field is 4 bytes
    exif.extend(0u32.to_le_bytes()); // no next IFD
    exif
}

/// A 64×32 JPEG, stored as a camera stores it: its first row's left end red, its
/// right end green, the rest blue; EXIF orientation `orientation`.
fn stored_jpeg(orientation: u16) -> Vec<u8> {
    use image::ImageEncoder;
    let stored = image::RgbImage::from_fn(64, 32, |x, y| match (x, y) {
        (0..16, 0..16) => image::Rgb([255, 0, 0]),
        (48..64, 0..16) => image::Rgb([0, 255, 0]),
        _ => image::Rgb([0, 0, 255]),
    });
    let mut bytes = Vec::new();
    let mut encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95);
    encoder
        .set_exif_metadata(exif_with_orientation(orientation))
        .expect("JPEG takes EXIF");
    encoder
        .write_image(stored.as_raw(), 64, 32, image::ExtendedColorType::Rgb8)
        .expect("encoded");
    bytes
}

/// Which corner of `image` (as seen: TL, TR, BL, BR) is mostly `channel` (0 red, 1
/// green), judged on the 8×8 pixels at that corner.
fn corner_of(image: &image::RgbImage, channel: usize) -> &'static str {
    let (w, h) = image.dimensions();
    let corners = [
        ("TL", 0, 0),
        ("TR", w - 8, 0),
        ("BL", 0, h - 8),
        ("BR", w - 8, h - 8),
    ];
    let strength = |x0: u32, y0: u32| -> u32 {
        (0..8)
            .flat_map(|dy| (0..8).map(move |dx| (dx, dy)))
            .map(|(dx, dy)| image.get_pixel(x0 + dx, y0 + dy)[channel] as u32)
            .sum()
    };
    corners
        .iter()
        .max_by_key(|(_, x, y)| strength(*x, *y))
        .map(|(name, _, _)| *name)
        .unwrap_or("none")
}

/// Each of EXIF's 8 orientations is applied on load: the stored first row's left and
/// right ends land where the EXIF specification puts them (orientation 1: row 0 at the
/// top, column 0 at the left; 2: top, right; 3: bottom, right; 4: bottom, left; 5:
/// left, top; 6: right, top; 7: right, bottom; 8: left, bottom), and 5–8 turn the
/// 64×32 stored photo into a 32×64 portrait.
#[test]
fn photos_load_upright_in_each_exif_orientation() {
    let expected = [
        (1, (64, 32), "TL", "TR"),
        (2, (64, 32), "TR", "TL"),
        (3, (64, 32), "BR", "BL"),
        (4, (64, 32), "BL", "BR"),
        (5, (32, 64), "TL", "BL"),
        (6, (32, 64), "TR", "BR"),
        (7, (32, 64), "BR", "TR"),
        (8, (32, 64), "BL", "TL"),
    ];
    let dir = tempfile::tempdir().expect("a scratch folder");
    for (orientation, size, red, green) in expected {
        let path = dir.path().join(format!("photo-{orientation}.jpg"));
        std::fs::write(&path, stored_jpeg(orientation)).expect("written");
        let seen = read_image(&path).expect("decoded").into_rgb8();
        assert_eq!(seen.dimensions(), size, "orientation {orientation}");
        assert_eq!(
            (corner_of(&seen, 0), corner_of(&seen, 1)),
            (red, green),
            "orientation {orientation}"
        );
    }
}

/// A phone's portrait photo (stored landscape, orientation 6) opens as a portrait
/// view in a photo folder, the form every front end (window, `run`, the networks)
/// loads photos through.
#[test]
fn a_portrait_phone_photo_is_a_portrait_view() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    for name in ["a.jpg", "b.jpg"] {
        std::fs::write(dir.path().join(name), stored_jpeg(6)).expect("written");
    }
    let room = input::read_photo_folder(dir.path()).expect("read");
    for view in &room.views {
        assert_eq!(view.image.dimensions(), (32, 64), "{}", view.name);
    }
}

/// Photo files given one by one are one room, in the order given, named after their
/// folder; a file that is not a photo, a photo given twice and a lone photo are
/// refused, naming the file.
#[test]
fn photo_files_given_one_by_one_are_one_room() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let folder = dir.path().join("kitchen");
    std::fs::create_dir(&folder).expect("made");
    let photos: Vec<std::path::PathBuf> = ["c.jpg", "a.jpg", "b.JPG"]
        .iter()
        .map(|name| {
            let path = folder.join(name);
            std::fs::write(&path, stored_jpeg(1)).expect("written");
            path
        })
        .collect();
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let room = input::read_photo_files(&photos, &cancel).expect("read");
    assert_eq!(room.name, "kitchen");
    let names: Vec<&str> = room.views.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["c", "a", "b"]);

    let notes = folder.join("notes.txt");
    std::fs::write(&notes, "not a photo").expect("written");
    let refusals = [
        (
            vec![photos[0].clone(), notes.clone()],
            "notes.txt: expected a photo file",
        ),
        (
            vec![photos[0].clone(), photos[0].clone()],
            "c.jpg: given twice",
        ),
        (vec![photos[1].clone()], "a.jpg: is one photo"),
        (
            vec![photos[0].clone(), folder.join("gone.jpg")],
            "gone.jpg: expected a photo file",
        ),
    ];
    for (paths, said) in refusals {
        let error = input::read_photo_files(&paths, &cancel)
            .expect_err("refused")
            .to_string();
        assert!(error.contains(said), "{error}");
    }
}

/// Photos as phones, cameras and image tools write them load as the RGB the networks
/// take: a CMYK JPEG, 8-bit greyscale JPEG and PNG, 16-bit greyscale and RGB PNGs
/// (tests/photo_formats, written by Pillow and OpenCV): the colour ones red on the left
/// and blue on the right, the grey ones grey, brighter on the left.
#[test]
fn photos_give_their_exif_focal_length_in_pixels() {
    use crate::model::FocalPriorKind;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/photo_formats");
    // 28 mm full-frame equivalent on a 64×48 photo stored sideways (orientation 6):
    // 28 · 80 px / 43.27 mm, and the photo upright.
    let (image, focal) = read_photo(&dir.join("focal_35mm.jpg")).unwrap();
    assert_eq!(image.dimensions(), (48, 64));
    let focal = focal.unwrap();
    assert_eq!(focal.kind, FocalPriorKind::Exif35mm);
    assert!(
        (focal.focal_px - 28.0 * 80.0 / 43.266_615).abs() < 1e-3,
        "{focal:?}"
    );
    // A 4.25 mm lens on a sensor of 40 000 px per 5.6 cm, captured 4000 px wide and
    // resized to 80: 4.25 · 714.29 / 10 · 80 / 4000 px.
    let (_, focal) = read_photo(&dir.join("focal_plane.jpg")).unwrap();
    let focal = focal.unwrap();
    assert_eq!(focal.kind, FocalPriorKind::ExifFocalPlane);
    let expected = 4.25 * (40_000.0 / 56.0) / 10.0 * 80.0 / 4000.0;
    assert!(
        (focal.focal_px - expected).abs() < 1e-9,
        "{focal:?} vs {expected}"
    );
    // No EXIF, no prior.
    assert!(read_photo(&dir.join("grey.jpg")).unwrap().1.is_none());
    // A block that does not parse is the error of focal_from_exif (read_photo then
    // gives no prior).
    assert!(exif::focal_from_exif(b"Exif\0\0not tiff", 10, 10).is_err());
}

#[test]
fn photos_in_every_common_pixel_format_load_as_rgb() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/photo_formats");
    let near = |a: u8, b: u8| (a as i32 - b as i32).abs() <= 40;
    for name in ["cmyk.jpg", "rgb16.png"] {
        let image = read_image(&dir.join(name)).expect("decoded").into_rgb8();
        assert_eq!(image.dimensions(), (32, 24), "{name}");
        let (left, right) = (image.get_pixel(4, 12).0, image.get_pixel(28, 12).0);
        assert!(
            near(left[0], 220) && near(left[1], 30) && near(left[2], 30),
            "{name}: {left:?}"
        );
        assert!(
            near(right[0], 30) && near(right[1], 30) && near(right[2], 220),
            "{name}: {right:?}"
        );
    }
    for name in ["grey.jpg", "grey.png", "grey16.png"] {
        let image = read_image(&dir.join(name)).expect("decoded").into_rgb8();
        assert_eq!(image.dimensions(), (32, 24), "{name}");
        let (left, right) = (image.get_pixel(4, 12).0, image.get_pixel(28, 12).0);
        assert!(left[0] == left[1] && left[1] == left[2], "{name}: {left:?}");
        assert!(left[0] > right[0] + 20, "{name}: {left:?} {right:?}");
    }
}

/// A full disk at the write layer: the error names the temporary file and the cause,
/// the previous file is intact and no temporary file is left.
#[test]
fn a_failed_write_keeps_the_previous_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let path = dir.path().join("layout.json");
    write_atomic(&path, b"{\"before\": true}").expect("the first write");
    let error = write_atomic_with(&path, |file| {
        std::io::Write::write_all(file, b"{\"after\"")?;
        Err(std::io::Error::from_raw_os_error(28))
    })
    .expect_err("the disk is full")
    .to_string();
    assert!(error.contains(".layout.json.tmp"), "{error}");
    assert!(error.contains("No space left on device"), "{error}");
    assert_eq!(
        std::fs::read(&path).expect("still there"),
        b"{\"before\": true}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("listed")
        .map(|e| e.expect("an entry").file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("layout.json")]);
}

/// Several files: when one cannot be written, none is replaced and no temporary stays.
#[test]
fn all_or_none_leaves_every_file_when_one_fails() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let first = dir.path().join("layout.json");
    write_atomic(&first, b"old").expect("the first write");
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, b"").expect("written");
    let impossible = blocker.join("cloud.ply");
    let error = write_atomic_all(&[(&first, b"new"), (&impossible, b"points")])
        .expect_err("under a file")
        .to_string();
    assert!(error.contains("a-file"), "{error}");
    assert_eq!(std::fs::read(&first).expect("still there"), b"old");
    let mut left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("listed")
        .map(|e| e.expect("an entry").file_name())
        .collect();
    left.sort();
    assert_eq!(left, vec!["a-file", "layout.json"]);
    write_atomic_all(&[(&first, b"new")]).expect("written");
    assert_eq!(std::fs::read(&first).expect("there"), b"new");
}

/// Temporaries of a writer that is gone are removed by the next write of the file;
/// others' are left alone.
#[test]
fn temporaries_of_dead_writers_are_removed() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let dead = dir.path().join(".a.json.tmp4000000000-0");
    let other_file = dir.path().join(".b.json.tmp4000000000-0");
    std::fs::write(&dead, b"half").expect("written");
    std::fs::write(&other_file, b"half").expect("written");
    write_atomic(&dir.path().join("a.json"), b"{}").expect("written");
    assert!(!dead.exists());
    assert!(other_file.exists());
}

/// A PNG whose header claims 100 000 × 100 000 pixels is refused from its header.
#[test]
fn a_png_claiming_ten_gigapixels_is_refused_before_decoding() {
    let png: [u8; 68] = [
        137, 80, 78, 71, 13, 10, 26, 10, 0, 0, 0, 13, 73, 72, 68, 82, 0, 1, 134, 160, 0, 1, 134,
        160, 8, 2, 0, 0, 0, 39, 48, 156, 159, 0, 0, 0, 11, 73, 68, 65, 84, 120, 156, 99, 96, 128,
        1, 0, 0, 10, 0, 1, 127, 128, 116, 94, 0, 0, 0, 0, 73, 69, 78, 68, 174, 66, 96, 130,
    ];
    let error = decode_image(Path::new("huge.png"), &png)
        .expect_err("refused")
        .to_string();
    assert!(
        error.starts_with("huge.png: cannot read or write image"),
        "{error}"
    );
    assert!(error.to_lowercase().contains("limit"), "{error}");
}

#[test]
fn oversized_and_empty_files_are_refused_before_reading() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let path = dir.path().join("big.json");
    std::fs::write(&path, b"[1, 2, 3]").expect("written");
    let error = read_file_at_most(&path, 4)
        .expect_err("too big")
        .to_string();
    assert!(
        error.contains("big.json: 9 bytes: larger than the 4"),
        "{error}"
    );
    let empty = dir.path().join("photo.png");
    std::fs::write(&empty, b"").expect("written");
    let error = read_image(&empty).expect_err("empty").to_string();
    assert!(error.contains("photo.png: the file is empty"), "{error}");
}
