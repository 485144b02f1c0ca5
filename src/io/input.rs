//! What a path given to `view` (or dropped on the window) holds, and the photo-folder
//! reader.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::heic::{self, HEIC_ADVICE, is_heic};
use super::session::is_session_path;
use crate::model::{RoomInput, View};
use crate::{Error, Result};

/// The kinds of input the viewer opens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A `*.roomlayout.json` session.
    Session,
    /// DUSt3R's pairwise output.
    PairsNpz,
    /// The reference implementation's cached outputs (`dust3r_output.npz` or
    /// `plane_detection.json`, or a folder holding them).
    ReferenceCache,
    /// A Structured3D dataset root, scene or room.
    Structured3d,
    /// A folder of photos.
    PhotoFolder,
}

const PHOTO_ENDINGS: [&str; 3] = ["jpg", "jpeg", "png"];

/// Whether `path` names a photo by its ending (`*.jpg`, `*.jpeg`, `*.png`, any case; and
/// `*.heic`, `*.heif` where this build decodes them, [`heic::DECODES_HEIC`]).
pub fn is_photo(path: &Path) -> bool {
    let known = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| PHOTO_ENDINGS.contains(&e.to_ascii_lowercase().as_str()));
    known || (heic::DECODES_HEIC && is_heic(path))
}

fn has_child(dir: &Path, name: &str) -> bool {
    dir.join(name).exists()
}

/// Tells what `path` holds from its name and, for folders, its content.
pub fn classify(path: &Path) -> Result<InputKind> {
    let metadata = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if metadata.is_file() {
        if is_session_path(path) {
            return Ok(InputKind::Session);
        }
        if name == "dust3r_output.npz" || name == "plane_detection.json" {
            return Ok(InputKind::ReferenceCache);
        }
        if name.ends_with(".npz") {
            return Ok(InputKind::PairsNpz);
        }
        return Err(Error::format(
            path,
            "not an input the viewer opens: expected a folder (photos or Structured3D), a \
             pairs .npz, a reference cache or a *.roomlayout.json session",
        ));
    }
    let reference = has_child(path, "dust3r_output.npz") || has_child(path, "plane_detection.json");
    let pairs = has_child(path, "pairs.npz");
    let others = folder_kind(path)?;
    let found: Vec<InputKind> = [
        reference.then_some(InputKind::ReferenceCache),
        pairs.then_some(InputKind::PairsNpz),
        others,
    ]
    .into_iter()
    .flatten()
    .collect();
    match found.as_slice() {
        [] => Ok(InputKind::PhotoFolder),
        [one] => Ok(*one),
        several => Err(Error::format(
            path,
            format!(
                "is ambiguous: it holds {}; say which to read: the file itself (DIR/pairs.npz, \
                 DIR/dust3r_output.npz), or `run --input-as {}` for the folder",
                several
                    .iter()
                    .map(|k| k.describe())
                    .collect::<Vec<_>>()
                    .join(" and "),
                several
                    .iter()
                    .map(|k| k.flag_name())
                    .collect::<Vec<_>>()
                    .join("|"),
            ),
        )),
    }
}

impl InputKind {
    /// What the kind is, in words.
    pub fn describe(self) -> &'static str {
        match self {
            InputKind::Session => "a session",
            InputKind::PairsNpz => "a pairs.npz",
            InputKind::ReferenceCache => "a reference cache",
            InputKind::Structured3d => "a Structured3D room",
            InputKind::PhotoFolder => "photos",
        }
    }

    /// The kind's name for `--input-as`.
    pub fn flag_name(self) -> &'static str {
        match self {
            InputKind::Session => "session",
            InputKind::PairsNpz => "pairs",
            InputKind::ReferenceCache => "reference",
            InputKind::Structured3d => "structured3d",
            InputKind::PhotoFolder => "photos",
        }
    }
}

/// A folder's Structured3D content or photos, if any.
fn folder_kind(path: &Path) -> Result<Option<InputKind>> {
    let is_structured3d = has_child(path, "2D_rendering")
        || has_child(path, "perspective")
        || has_child(path, "annotation_3d.json")
        || std::fs::read_dir(path)
            .map_err(|e| Error::io(path, e))?
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with("scene_"));
    if is_structured3d {
        return Ok(Some(InputKind::Structured3d));
    }
    let has_photos = std::fs::read_dir(path)
        .map_err(|e| Error::io(path, e))?
        .filter_map(|e| e.ok())
        .any(|e| is_photo(&e.path()));
    Ok(has_photos.then_some(InputKind::PhotoFolder))
}

/// Reads a folder of photos (`*.jpg|*.jpeg|*.png`, sorted by name; at least two) as a
/// room without intrinsics or ground truth.
pub fn read_photo_folder(dir: &Path) -> Result<RoomInput> {
    read_photo_folder_cancellable(dir, &AtomicBool::new(false))
}

/// [`read_photo_folder`], stopping with [`Error::Cancelled`] between photos once `cancel`
/// is set.
pub fn read_photo_folder_cancellable(dir: &Path, cancel: &AtomicBool) -> Result<RoomInput> {
    let paths = photo_paths(dir)?;
    if paths.len() < 2 {
        return Err(Error::format(
            dir,
            format!(
                "expected at least two photos (*.jpg, *.jpeg, *.png), found {}",
                paths.len()
            ),
        ));
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string());
    photos_as_room(name, dir, &paths, cancel)
}

/// The photo files ([`is_photo`]: `*.jpg|*.jpeg|*.png`, and `*.heic|*.heif` where this build
/// decodes them) of a folder, sorted by name. Where it does not, a folder that also holds
/// HEIC photos is refused with the command that converts them, rather than read without
/// them.
pub fn photo_paths(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .map(|e| e.map(|e| e.path()).map_err(|e| Error::io(dir, e)))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .filter(|p| p.is_file())
        .collect();
    let heic = paths.iter().filter(|p| is_heic(p)).count();
    if heic > 0 && !heic::DECODES_HEIC {
        return Err(Error::format(
            dir,
            format!("holds {heic} HEIC photo(s), which this build does not decode: {HEIC_ADVICE}"),
        ));
    }
    paths.retain(|p| is_photo(p));
    paths.sort();
    Ok(paths)
}

/// Reads the photos at `paths` (each a `*.jpg|*.jpeg|*.png` file; at least two), in the
/// order given, as one room without intrinsics or ground truth: what `roomlayout run
/// a.jpg b.jpg c.jpg` (or a shell's glob) gives. The room is named after the first
/// photo's folder. A path that is not a photo file, and a photo given twice, are errors
/// naming it.
pub fn read_photo_files(paths: &[PathBuf], cancel: &AtomicBool) -> Result<RoomInput> {
    for (k, path) in paths.iter().enumerate() {
        if is_heic(path) && !heic::DECODES_HEIC {
            return Err(Error::format(
                path,
                format!("is a HEIC photo, which this build does not decode: {HEIC_ADVICE}"),
            ));
        }
        if !path.is_file() || !is_photo(path) {
            return Err(Error::format(
                path,
                "expected a photo file (*.jpg, *.jpeg, *.png): several inputs are read as the photos of one room",
            ));
        }
        if paths[..k].contains(path) {
            return Err(Error::format(path, "given twice; each photo is one view"));
        }
    }
    let Some(first) = paths.first() else {
        return Err(Error::Invalid(
            "no photos given: expected at least two photo files".into(),
        ));
    };
    if paths.len() < 2 {
        return Err(Error::format(
            first,
            "is one photo: expected at least two photos of the room",
        ));
    }
    let folder = first.parent().unwrap_or(Path::new("."));
    let name = std::fs::canonicalize(folder)
        .ok()
        .and_then(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "photos".into());
    photos_as_room(name, folder, paths, cancel)
}

/// The photos at `paths` as the views of one room named `name`, read from `source`,
/// stopping with [`Error::Cancelled`] between photos once `cancel` is set.
fn photos_as_room(
    name: String,
    source: &Path,
    paths: &[PathBuf],
    cancel: &AtomicBool,
) -> Result<RoomInput> {
    let views = paths
        .iter()
        .map(|p| {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let (image, focal_prior) = super::read_photo(p)?;
            Ok(View {
                name: p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                image,
                file: Some(p.clone()),
                intrinsics: None,
                ground_truth: None,
                focal_prior,
                known_camera: None,
                sensor_depth: None,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RoomInput {
        name,
        source: Some(source.to_path_buf()),
        views,
        ground_truth: None,
    })
}

/// What an opened input runs on.
#[derive(Clone, Debug)]
pub enum InputSource {
    /// Photos (a photo folder or a Structured3D room): f1 and f2 run on them.
    Photos,
    /// DUSt3R pair predictions (`pairs.npz`): regions from the pointmaps, cameras aligned.
    Pairs(super::pairs_npz::PairsFile),
    /// The reference pipeline's cached f1/f2 outputs: only f3 runs.
    Reference(crate::model::ReferenceCache),
}

/// An input read from disk, ready to run.
#[derive(Clone, Debug)]
pub struct OpenedInput {
    /// What the path held.
    pub kind: InputKind,
    /// The photos (grey placeholders where the input has none) and any ground truth.
    pub room: RoomInput,
    /// What the run starts from.
    pub source: InputSource,
}

/// A room of `count` grey placeholder photos of `width × height` for inputs without photos.
fn placeholder_room(path: &Path, count: usize, width: u32, height: u32) -> RoomInput {
    RoomInput {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string()),
        source: Some(path.to_path_buf()),
        views: (0..count)
            .map(|v| View {
                name: format!("view {v}"),
                image: image::RgbImage::from_pixel(width, height, image::Rgb([150, 150, 150])),
                file: None,
                intrinsics: None,
                ground_truth: None,
                focal_prior: None,
                known_camera: None,
                sensor_depth: None,
            })
            .collect(),
        ground_truth: None,
    }
}

/// A reference cache's own photos, in the authors' layouts: a photo named by each view's
/// image id (`0.png`, `1.jpg`, …) in the cache folder or in its `images/`, or else an
/// `images/` folder holding one photo per view (in name order). Each is scaled to the
/// reference's 1280×720 pixels, the frame its boxes are in. `None` when the folder has
/// none (the viewer shows grey placeholders); an `images/` with another count of photos,
/// or a photo that does not read, is the error.
fn reference_cache_photos(
    dir: &Path,
    views: usize,
    cancel: &AtomicBool,
) -> Result<Option<Vec<View>>> {
    let by_id = |folder: &Path, v: usize| {
        PHOTO_ENDINGS
            .iter()
            .map(|e| folder.join(format!("{v}.{e}")))
            .find(|p| p.is_file())
    };
    let images = dir.join("images");
    let paths: Vec<PathBuf> = match (0..views)
        .map(|v| by_id(dir, v).or_else(|| by_id(&images, v)))
        .collect::<Option<Vec<_>>>()
    {
        Some(paths) => paths,
        None if images.is_dir() => {
            let mut found: Vec<PathBuf> = std::fs::read_dir(&images)
                .map_err(|e| Error::io(&images, e))?
                .map(|e| e.map(|e| e.path()).map_err(|e| Error::io(&images, e)))
                .collect::<Result<Vec<_>>>()?
                .into_iter()
                .filter(|p| p.is_file() && is_photo(p))
                .collect();
            found.sort();
            if found.len() != views {
                return Err(Error::format(
                    &images,
                    format!(
                        "holds {} photo(s) but the reference cache has {views} view(s): expected one photo per view (or {{id}}.png per image id)",
                        found.len()
                    ),
                ));
            }
            found
        }
        None => return Ok(None),
    };
    let (width, height) = crate::model::REFERENCE_PHOTO_SIZE;
    paths
        .iter()
        .enumerate()
        .map(|(v, p)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let mut image = super::read_image(p)?.into_rgb8();
            if image.dimensions() != (width, height) {
                image = image::imageops::resize(
                    &image,
                    width,
                    height,
                    image::imageops::FilterType::Triangle,
                );
            }
            Ok(View {
                name: p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| v.to_string()),
                image,
                file: Some(p.to_path_buf()),
                intrinsics: None,
                ground_truth: None,
                focal_prior: None,
                known_camera: None,
                sensor_depth: None,
            })
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// Opens `path` as an input: a photo folder, a Structured3D room (or a scene or root with
/// one room), a `pairs.npz` (or a folder holding one) or a reference cache. A session is
/// refused here: it names its input, which is opened with this (the viewer does so).
pub fn open_input(path: &Path) -> Result<OpenedInput> {
    open_as(path, classify(path)?)
}

/// [`open_input`] for a path already classified as `kind`.
pub fn open_as(path: &Path, kind: InputKind) -> Result<OpenedInput> {
    open_as_cancellable(path, kind, &AtomicBool::new(false))
}

/// [`open_as`], stopping with [`Error::Cancelled`] between files (photos, views, the
/// cache's two files) once `cancel` is set.
pub fn open_as_cancellable(
    path: &Path,
    kind: InputKind,
    cancel: &AtomicBool,
) -> Result<OpenedInput> {
    let (room, source) = match kind {
        InputKind::Session => {
            return Err(Error::format(
                path,
                "is a session: open it with `roomlayout view` or `roomlayout render`, which replay its edits",
            ));
        }
        InputKind::PairsNpz => {
            let file = if path.is_dir() {
                path.join("pairs.npz")
            } else {
                path.to_path_buf()
            };
            let pairs = super::pairs_npz::read_pairs_npz(&file)?;
            let (width, height) = pairs
                .pairs
                .first()
                .map(|p| (p.points_first.width, p.points_first.height))
                .unwrap_or((512, 288));
            (
                placeholder_room(&file, pairs.view_count, width, height),
                InputSource::Pairs(pairs),
            )
        }
        InputKind::ReferenceCache => {
            let cache = super::reference_cache::read_reference_cache(path)?;
            let (width, height) = crate::model::REFERENCE_PHOTO_SIZE;
            let views = cache.points_world.len();
            let mut room = placeholder_room(&cache.dir, views, width, height);
            if let Some(photos) = reference_cache_photos(&cache.dir, views, cancel)? {
                room.views = photos;
            }
            (room, InputSource::Reference(cache))
        }
        InputKind::Structured3d => (
            super::structured3d::read_single_room_cancellable(path, cancel)?,
            InputSource::Photos,
        ),
        InputKind::PhotoFolder => (
            read_photo_folder_cancellable(path, cancel)?,
            InputSource::Photos,
        ),
    };
    Ok(OpenedInput { kind, room, source })
}
