//! The fuzz targets: every reader of roomlayout, fed bytes as if they were the file's
//! content. A target returns the reader's error message (a bad input is expected to give
//! one); a panic, an abort, a hang or an out-of-memory is the bug the fuzzer looks for.
//!
//! Shared by the AFL++ harness (`fuzz/src/main.rs`) and the regression test that replays
//! the minimised crashers (`tests/fuzz_regressions.rs`, which includes this file).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use roomlayout::io;
use roomlayout::io::structured3d;
#[cfg(feature = "onnx")]
use roomlayout::model::{OnnxOptions, PointmapModelFiles, RuntimeChoice};

/// A target: reads `bytes` as its file; `Err` is the reader's message.
pub type Target = fn(&[u8]) -> Result<(), String>;

/// Every target: its name (the `fuzz/corpus/<name>/` and `fuzz/regressions/<name>/`
/// folder), the function, and the file name its errors must mention.
pub const TARGETS: &[(&str, Target, &str)] = &[
    ("camera_pose", camera_pose, "camera_pose.txt"),
    ("view_layout", view_layout, "layout.json"),
    ("annotation", annotation, "annotation_3d.json"),
    ("room", room, "roomlayout-fuzz"),
    ("pairs_npz", pairs_npz, "pairs.npz"),
    ("dust3r_output", dust3r_output, "dust3r_output.npz"),
    ("plane_detection", plane_detection, "plane_detection.json"),
    ("session", session, "fuzz.roomlayout.json"),
    ("layout_file", layout_file, "layout.json"),
    ("models_json", models_json, "models.json"),
    ("image", image, "photo.png"),
    ("colmap_binary", colmap_binary, "sparse/"),
    ("colmap_text", colmap_text, "sparse/"),
    ("realestate10k", realestate10k, "clip.txt"),
    #[cfg(feature = "onnx")]
    ("onnx_model", onnx_model, "model.onnx"),
];

/// The target called `name`.
pub fn target(name: &str) -> Option<Target> {
    TARGETS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, t, _)| *t)
}

fn text(error: roomlayout::Error) -> String {
    error.to_string()
}

/// A COLMAP model's three files framed in one input: the lengths of `cameras` and
/// `images` as two little-endian u32, then the three files' bytes (what
/// `make_corpus` writes; [`colmap_input`] frames them).
fn colmap_model(bytes: &[u8], encoding: io::colmap::ColmapEncoding) -> Result<(), String> {
    let paths = io::colmap::model_paths(Path::new("sparse"), encoding);
    let length = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let (Some(cameras), Some(images)) = (length(0), length(4)) else {
        return Err(format!(
            "{}: the input is shorter than its framing",
            paths[0].display()
        ));
    };
    let rest = &bytes[8..];
    let (Some(first), Some(second)) = (
        rest.get(..cameras),
        rest.get(cameras..cameras.saturating_add(images)),
    ) else {
        return Err(format!(
            "{}: the framing's lengths run past the input",
            paths[0].display()
        ));
    };
    let third = &rest[cameras + images..];
    io::colmap::parse_model(encoding, &paths, [first, second, third]).map_err(text)?;
    Ok(())
}

/// Frames a model's three files as one input of [`colmap_binary`] or [`colmap_text`].
pub fn colmap_input(files: &[Vec<u8>; 3]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&(files[0].len() as u32).to_le_bytes());
    out.extend_from_slice(&(files[1].len() as u32).to_le_bytes());
    for file in files {
        out.extend_from_slice(file);
    }
    out
}

/// A binary COLMAP model (`cameras.bin`, `images.bin`, `points3D.bin`), framed.
pub fn colmap_binary(bytes: &[u8]) -> Result<(), String> {
    colmap_model(bytes, io::colmap::ColmapEncoding::Binary)
}

/// A text COLMAP model (`cameras.txt`, `images.txt`, `points3D.txt`), framed.
pub fn colmap_text(bytes: &[u8]) -> Result<(), String> {
    colmap_model(bytes, io::colmap::ColmapEncoding::Text)
}

/// A RealEstate10K camera file.
pub fn realestate10k(bytes: &[u8]) -> Result<(), String> {
    let path = Path::new("clip.txt");
    let content = std::str::from_utf8(bytes)
        .map_err(|e| format!("{}: not UTF-8 text ({e})", path.display()))?;
    io::realestate10k::parse_cameras(path, content).map_err(text)?;
    Ok(())
}

/// `camera_pose.txt`, then the intrinsics and pose it gives.
pub fn camera_pose(bytes: &[u8]) -> Result<(), String> {
    let pose =
        structured3d::parse_camera_pose(Path::new("camera_pose.txt"), bytes).map_err(text)?;
    let _ = pose.world_from_cam();
    pose.intrinsics(1280, 720).map_err(text)?;
    Ok(())
}

/// A view's `layout.json`, then its planes and the plane labels and depth rendered from it
/// at 128 × 72 pixels with a fixed camera (polygons past the image are clipped).
pub fn view_layout(bytes: &[u8]) -> Result<(), String> {
    let path = Path::new("layout.json");
    let layout = structured3d::parse_view_layout(path, bytes).map_err(text)?;
    let planes = structured3d::view_planes(&layout, path).map_err(text)?;
    let intrinsics = roomlayout::geom::Intrinsics::centred(128, 72, 76.0, 76.0).map_err(text)?;
    let _ = structured3d::render_plane_labels_and_depth(&intrinsics, &planes);
    Ok(())
}

/// `annotation_3d.json`, then the planes of every room it lists.
pub fn annotation(bytes: &[u8]) -> Result<(), String> {
    let path = Path::new("annotation_3d.json");
    let annotation = structured3d::parse_annotation(path, bytes).map_err(text)?;
    let mut first_error = None;
    for semantic in &annotation.semantics {
        if let Err(e) = structured3d::room_planes(&annotation, path, &semantic.id.to_string()) {
            first_error.get_or_insert(e.to_string());
        }
    }
    first_error.map_or(Ok(()), Err)
}

/// A small synthetic Structured3D room on disk, written once per process: its folder, the
/// room folder inside, and its files (relative to the scene) with their bytes.
struct TemplateRoom {
    _dir: tempfile::TempDir,
    scene: PathBuf,
    room: PathBuf,
    files: Vec<(PathBuf, Vec<u8>)>,
}

fn scratch_dir() -> Result<tempfile::TempDir, String> {
    let shm = Path::new("/dev/shm");
    let builder = tempfile::Builder::new()
        .prefix("roomlayout-fuzz")
        .tempdir_in(if shm.is_dir() {
            shm.to_path_buf()
        } else {
            std::env::temp_dir()
        });
    builder.map_err(|e| format!("a scratch folder: {e}"))
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for entry in entries {
        if entry.is_dir() {
            files_under(&entry, out)?;
        } else {
            out.push(entry);
        }
    }
    Ok(())
}

/// The synthetic room all room inputs start from: 2 views of 64 × 36 pixels, unfurnished.
pub fn small_scene() -> Result<roomlayout::synth::SynthScene, String> {
    let options = roomlayout::synth::SynthOptions {
        views: 2..=2,
        width: 64,
        height: 36,
        focal_px: 38.0,
        furniture: false,
        ..Default::default()
    };
    roomlayout::synth::generate_scene(7, 0, &options).map_err(text)
}

fn template_room() -> Result<&'static TemplateRoom, String> {
    static ROOM: OnceLock<Result<TemplateRoom, String>> = OnceLock::new();
    ROOM.get_or_init(|| {
        let dir = scratch_dir()?;
        small_scene()?.write(dir.path()).map_err(text)?;
        let rooms = structured3d::find_rooms(dir.path()).map_err(text)?;
        let [location] = rooms.as_slice() else {
            return Err(format!(
                "expected one synthetic room, found {}",
                rooms.len()
            ));
        };
        let scene = location
            .annotation_path()
            .parent()
            .map(Path::to_path_buf)
            .ok_or("the annotation has no folder")?;
        let mut paths = Vec::new();
        files_under(&scene, &mut paths)?;
        let files = paths
            .into_iter()
            .map(|p| {
                let bytes = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
                Ok((p, bytes))
            })
            .collect::<Result<_, String>>()?;
        Ok(TemplateRoom {
            room: location.room_dir.clone(),
            scene,
            _dir: dir,
            files,
        })
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// The number of files of the template room (the first byte of a `room` input picks one).
pub fn room_file_count() -> Result<usize, String> {
    Ok(template_room()?.files.len())
}

/// The template room's file `index` (relative to its scene) and its bytes.
pub fn room_file(index: usize) -> Result<(PathBuf, Vec<u8>), String> {
    let room = template_room()?;
    let (path, bytes) = &room.files[index % room.files.len()];
    let relative = path.strip_prefix(&room.scene).unwrap_or(path).to_path_buf();
    Ok((relative, bytes.clone()))
}

/// A whole Structured3D room: the first byte picks one of the template room's files, the
/// rest replaces its content; the room is read as `roomlayout run` reads it, and the file
/// is put back.
pub fn room(bytes: &[u8]) -> Result<(), String> {
    let Some((&pick, content)) = bytes.split_first() else {
        return Ok(());
    };
    let room = template_room()?;
    let (path, original) = &room.files[pick as usize % room.files.len()];
    std::fs::write(path, content).map_err(|e| format!("{}: {e}", path.display()))?;
    let result = structured3d::read_single_room(&room.room)
        .map(drop)
        .map_err(text);
    std::fs::write(path, original).map_err(|e| format!("{}: {e}", path.display()))?;
    result
}

/// `pairs.npz`.
pub fn pairs_npz(bytes: &[u8]) -> Result<(), String> {
    io::pairs_npz::parse_pairs_npz(Path::new("pairs.npz"), bytes)
        .map(drop)
        .map_err(text)
}

/// The reference cache's `dust3r_output.npz`.
pub fn dust3r_output(bytes: &[u8]) -> Result<(), String> {
    io::reference_cache::parse_pointmaps(Path::new("dust3r_output.npz"), bytes)
        .map(drop)
        .map_err(text)
}

/// The reference cache's `plane_detection.json`.
pub fn plane_detection(bytes: &[u8]) -> Result<(), String> {
    io::reference_cache::parse_detections(Path::new("plane_detection.json"), bytes)
        .map(drop)
        .map_err(text)
}

/// A session file (format, version, input and edit lists checked).
pub fn session(bytes: &[u8]) -> Result<(), String> {
    io::session::parse_session(Path::new("fuzz.roomlayout.json"), bytes)
        .map(drop)
        .map_err(text)
}

/// An exported `layout.json`.
pub fn layout_file(bytes: &[u8]) -> Result<(), String> {
    io::export::parse_layout_file(Path::new("layout.json"), bytes)
        .map(drop)
        .map_err(text)
}

/// `models.json`.
pub fn models_json(bytes: &[u8]) -> Result<(), String> {
    io::parse_model_config(Path::new("models.json"), bytes)
        .map(drop)
        .map_err(text)
}

/// An image file (PNG or JPEG), decoded under the limits.
pub fn image(bytes: &[u8]) -> Result<(), String> {
    io::decode_image(Path::new("photo.png"), bytes)
        .map(drop)
        .map_err(text)
}

#[cfg(feature = "onnx")]
/// An ONNX model file, loaded on tract and checked against the signature it is loaded
/// as: the first byte picks the detector or the one-graph pointmap network, the rest is
/// the file.
pub fn onnx_model(bytes: &[u8]) -> Result<(), String> {
    let Some((&pick, content)) = bytes.split_first() else {
        return Ok(());
    };
    static DIR: OnceLock<Result<tempfile::TempDir, String>> = OnceLock::new();
    let dir = DIR
        .get_or_init(scratch_dir)
        .as_ref()
        .map_err(Clone::clone)?;
    let path = dir.path().join("model.onnx");
    // One scratch file for the process: calls from several threads (the regression tests
    // run in parallel) take turns, or one would load the file another is writing.
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _turn = TURN
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    std::fs::write(&path, content).map_err(|e| format!("{}: {e}", path.display()))?;
    let options = OnnxOptions {
        runtime: RuntimeChoice::Tract,
        ..Default::default()
    };
    if pick % 2 == 0 {
        roomlayout::infer::onnx::detector::OnnxDetector::load(&path, &options)
            .map(drop)
            .map_err(text)
    } else {
        let files = PointmapModelFiles::Pair { model: path };
        roomlayout::infer::onnx::pointmap::OnnxPointmapNetwork::load(&files, &options)
            .map(drop)
            .map_err(text)
    }
}
