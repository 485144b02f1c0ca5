//! The Structured3D dataset format (REFERENCE.md): a dataset root holding `scene_*`
//! folders, a scene (`annotation_3d.json`, `2D_rendering/<roomID>/`), or one room with
//! views under `perspective/full/<position>/` (`rgb_rawlight.png`, `depth.png`,
//! `camera_pose.txt`, `layout.json`).
//!
//! Reading converts everything to the project's conventions: metres, OpenCV camera axes,
//! `world_from_cam`, planes with normals into the room; layout polygons are rasterised to
//! per-pixel plane labels and the occlusion-free plane depth is re-rendered from them.

mod build;
mod files;
mod inspect;
mod topology;
mod write;

use std::path::{Path, PathBuf};

pub use build::{
    DepthMillimetres, ViewFiles, build_flat, build_room, render_plane_labels_and_depth,
    room_planes, view_planes,
};
pub use files::{
    Annotation3d, AnnotationPlane, CameraPose, Junction3d, LayoutJson, LayoutJunction, LayoutPlane,
    Line3dRecord, Semantic, parse_annotation, parse_camera_pose, parse_view_layout,
    s3d_cam_to_opencv,
};
pub use inspect::{DatasetSummary, RoomSummary, ViewSummary, inspect};
pub use write::write_room;

use crate::model::RoomInput;
use crate::{Error, Result};

/// File names inside a view folder.
pub const CAMERA_POSE_FILE: &str = "camera_pose.txt";
/// The per-view layout annotation.
pub const LAYOUT_FILE: &str = "layout.json";
/// The per-view depth image (uint16 mm).
pub const DEPTH_FILE: &str = "depth.png";
/// The scene's 3D annotation.
pub const ANNOTATION_FILE: &str = "annotation_3d.json";
/// Photo names tried in this order.
pub const RGB_FILES: [&str; 3] = ["rgb_rawlight.png", "rgb_coldlight.png", "rgb_warmlight.png"];

/// Where one room of a Structured3D tree lives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RoomLocation {
    /// The `scene_XXXXX` folder.
    pub scene_dir: PathBuf,
    /// The scene folder's name.
    pub scene_name: String,
    /// The room id (the folder name under `2D_rendering`).
    pub room_id: String,
    /// `scene_XXXXX/2D_rendering/<roomID>`.
    pub room_dir: PathBuf,
    /// The view folders `perspective/full/<position>`, sorted by position.
    pub view_dirs: Vec<PathBuf>,
}

impl RoomLocation {
    /// `scene_XXXXX/<roomID>`, the room's name in reports.
    pub fn name(&self) -> String {
        format!("{}/{}", self.scene_name, self.room_id)
    }

    /// The scene's `annotation_3d.json`.
    pub fn annotation_path(&self) -> PathBuf {
        self.scene_dir.join(ANNOTATION_FILE)
    }
}

/// A room that a multi-view command skips, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkippedRoom {
    /// Where it lives (its name is `location.name()`; its ground truth can still be read
    /// and counted).
    pub location: RoomLocation,
    /// Why it was skipped.
    pub reason: String,
}

fn sorted_subdirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut dirs = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let path = entry.path();
        if path.is_dir() {
            dirs.push(path);
        }
    }
    // Numeric names in numeric order (2 before 10), others after, by name.
    dirs.sort_by_key(|p| {
        let name = file_name(p);
        (name.parse::<u64>().map_or((1, 0), |n| (0, n)), name)
    });
    Ok(dirs)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn room_location(scene_dir: &Path, room_dir: &Path) -> Result<RoomLocation> {
    let full = room_dir.join("perspective").join("full");
    let view_dirs = if full.is_dir() {
        sorted_subdirs(&full)?
    } else {
        Vec::new()
    };
    Ok(RoomLocation {
        scene_dir: scene_dir.to_path_buf(),
        scene_name: file_name(scene_dir),
        room_id: file_name(room_dir),
        room_dir: room_dir.to_path_buf(),
        view_dirs,
    })
}

fn scene_rooms(scene_dir: &Path) -> Result<Vec<RoomLocation>> {
    sorted_subdirs(&scene_dir.join("2D_rendering"))?
        .iter()
        .map(|room_dir| room_location(scene_dir, room_dir))
        .collect()
}

/// Finds the rooms under `path`: a dataset root (folders `scene_*`), one scene
/// (`2D_rendering/`), or one room (`perspective/full/`). Rooms are sorted by scene, then
/// room id; rooms without views are listed too (with no `view_dirs`), for the caller to
/// report.
pub fn find_rooms(path: &Path) -> Result<Vec<RoomLocation>> {
    if !path.exists() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or folder"),
        ));
    }
    if path.join("perspective").is_dir() {
        let scene_dir = path.parent().and_then(Path::parent).ok_or_else(|| {
            Error::format(
                path,
                "a room folder must sit at scene_XXXXX/2D_rendering/<roomID>",
            )
        })?;
        return Ok(vec![room_location(scene_dir, path)?]);
    }
    if path.join("2D_rendering").is_dir() {
        return scene_rooms(path);
    }
    if path.is_dir() {
        let scenes: Vec<PathBuf> = sorted_subdirs(path)?
            .into_iter()
            .filter(|p| file_name(p).starts_with("scene_") && p.join("2D_rendering").is_dir())
            .collect();
        if !scenes.is_empty() {
            let mut rooms = Vec::new();
            for scene in &scenes {
                rooms.extend(scene_rooms(scene)?);
            }
            return Ok(rooms);
        }
    }
    Err(Error::format(
        path,
        "not a Structured3D dataset root, scene or room: expected scene_*/2D_rendering/ folders, a 2D_rendering/ folder, or a perspective/full/ folder",
    ))
}

/// Splits rooms into those with at least two views and those a multi-view command must
/// skip (each with its reason), keeping the order.
pub fn split_multiview(rooms: Vec<RoomLocation>) -> (Vec<RoomLocation>, Vec<SkippedRoom>) {
    let mut usable = Vec::new();
    let mut skipped = Vec::new();
    for room in rooms {
        if room.view_dirs.len() < 2 {
            skipped.push(SkippedRoom {
                reason: format!(
                    "{} perspective view(s) under {}; multi-view reconstruction needs at least 2",
                    room.view_dirs.len(),
                    room.room_dir.join("perspective/full").display()
                ),
                location: room,
            });
        } else {
            usable.push(room);
        }
    }
    (usable, skipped)
}

/// Reads one room completely: annotation, every view's photo, depth, pose and layout,
/// with labels and plane depth re-rendered.
pub fn read_room(location: &RoomLocation) -> Result<RoomInput> {
    read_room_cancellable(location, &std::sync::atomic::AtomicBool::new(false))
}

/// [`read_room`], stopping with [`Error::Cancelled`] between views once `cancel` is set.
pub fn read_room_cancellable(
    location: &RoomLocation,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<RoomInput> {
    if location.view_dirs.is_empty() {
        return Err(Error::format(
            location.room_dir.join("perspective/full"),
            "the room has no views (expected folders perspective/full/<position>/)",
        ));
    }
    let annotation_path = location.annotation_path();
    if !annotation_path.exists() {
        return Err(Error::format(
            &annotation_path,
            format!(
                "not found: the room {} is read with its scene's {ANNOTATION_FILE}, two folders above the room folder (scene_XXXXX/{ANNOTATION_FILE} beside 2D_rendering/), which holds the room's planes: the ground truth the oracle backend and the scores need. Open the room inside its scene folder, or open its photos as a photo folder with --backend onnx",
                location.room_dir.display()
            ),
        ));
    }
    let annotation = parse_annotation(&annotation_path, &super::read_file(&annotation_path)?)?;
    let views = read_views(location, cancel)?;
    let mut room = build_room(
        &location.name(),
        &annotation,
        &location.annotation_path(),
        &location.room_id,
        views,
    )?;
    room.source = Some(location.room_dir.clone());
    Ok(room)
}

fn read_views(
    location: &RoomLocation,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Vec<ViewFiles>> {
    location
        .view_dirs
        .iter()
        .map(|dir| {
            if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            ViewFiles::read(dir)
        })
        .collect()
}

/// Reads every room of one scene with views as one capture (a flat): its views are all
/// the rooms' views, named `ROOMID/VIEW`, and its ground truth holds every room's planes,
/// each view naming its room ([`crate::model::TruthRoom`]). Rooms without views are left
/// out; `rooms` must all be of one scene.
pub fn read_flat_cancellable(
    rooms: &[RoomLocation],
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<RoomInput> {
    let with_views: Vec<&RoomLocation> = rooms.iter().filter(|r| !r.view_dirs.is_empty()).collect();
    let Some(first) = with_views.first() else {
        return Err(Error::Invalid(
            "a flat needs at least one room with views (perspective/full/<position>/)".into(),
        ));
    };
    if let Some(other) = with_views.iter().find(|r| r.scene_dir != first.scene_dir) {
        return Err(Error::format(
            &other.room_dir,
            format!(
                "is in another scene than {}; a flat is one scene's rooms",
                first.room_dir.display()
            ),
        ));
    }
    if with_views.len() == 1 {
        return read_room_cancellable(first, cancel);
    }
    let annotation_path = first.annotation_path();
    let annotation = parse_annotation(&annotation_path, &super::read_file(&annotation_path)?)?;
    let parts = with_views
        .iter()
        .map(|room| Ok((room.room_id.clone(), read_views(room, cancel)?)))
        .collect::<Result<Vec<_>>>()?;
    let mut flat = build_flat(&first.scene_name, &annotation, &annotation_path, parts)?;
    flat.source = Some(first.scene_dir.clone());
    Ok(flat)
}

/// Reads the one room at `path` (a room folder, or a scene/root holding exactly one room),
/// or the rooms of the one scene at `path` as a flat ([`read_flat_cancellable`]).
pub fn read_single_room(path: &Path) -> Result<RoomInput> {
    read_single_room_cancellable(path, &std::sync::atomic::AtomicBool::new(false))
}

/// [`read_single_room`], stopping with [`Error::Cancelled`] between views once `cancel` is
/// set.
pub fn read_single_room_cancellable(
    path: &Path,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<RoomInput> {
    let rooms = find_rooms(path)?;
    match rooms.as_slice() {
        [room] => read_room_cancellable(room, cancel),
        [first, ..] if rooms.iter().all(|r| r.scene_dir == first.scene_dir) => {
            read_flat_cancellable(&rooms, cancel)
        }
        _ => Err(Error::format(
            path,
            format!(
                "expected one room or one scene's rooms (a flat), found {} rooms of several scenes (give a scene folder scene_XXXXX or a room folder scene_XXXXX/2D_rendering/<roomID>)",
                rooms.len()
            ),
        )),
    }
}
