//! The limits every reader checks a size it read against before it allocates from it (a
//! header that claims 10¹² elements, a PNG that claims 100 000 × 100 000 pixels, a JSON with
//! a million planes): a clear error naming the file, never an abort. They are listed in
//! docs/formats.md ("Limits"); raise one here if a real file needs more.

/// Largest JSON or text file read whole (`layout.json`, `annotation_3d.json`, sessions,
/// `plane_detection.json`, `models.json`, `camera_pose.txt`): 256 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 256 << 20;

/// Largest image file read whole: 512 MiB.
pub const MAX_IMAGE_FILE_BYTES: u64 = 512 << 20;

/// Widest or tallest image decoded, in pixels.
pub const MAX_IMAGE_SIDE_PX: u32 = 16_384;

/// Most bytes an image decoder may allocate (a 16 384 × 16 384 RGBA16 image is 2 GiB).
pub const MAX_IMAGE_DECODE_BYTES: u64 = 2 << 30;

/// Most elements of one array of an `.npz` archive: 2³⁰ (8 GiB once read as f64; 380 pairs
/// of 512 × 288 pointmaps are 3.4 × 10⁸).
pub const MAX_NPZ_ARRAY_ELEMENTS: u64 = 1 << 30;

/// Most views (photos) of one room or one input file.
pub const MAX_VIEWS: usize = 4_096;

/// Most pairs of a `pairs.npz`.
pub const MAX_PAIRS: usize = 100_000;

/// Most planes of one room's `annotation_3d.json` or one view's `layout.json`.
pub const MAX_PLANES: usize = 10_000;

/// Most detection boxes, junctions or lines of one image of `plane_detection.json`.
pub const MAX_DETECTIONS_PER_IMAGE: usize = 10_000;

/// Most edits of a session or a `layout.json`.
pub const MAX_EDITS: usize = 1_000_000;

/// Checks `count` items of `what` against `limit`: the error names the limit.
pub(crate) fn check_count(
    path: &std::path::Path,
    what: &str,
    count: usize,
    limit: usize,
) -> crate::Result<()> {
    if count > limit {
        return Err(crate::Error::format(
            path,
            format!(
                "{count} {what}: more than the {limit} this program reads (roomlayout::io::limits)"
            ),
        ));
    }
    Ok(())
}
