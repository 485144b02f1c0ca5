//! A quick look at what a Structured3D path holds (`roomlayout info`): reads the JSON
//! files and image headers only, never decodes pixels.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::files::{parse_annotation, parse_kind, parse_view_layout};
use super::{DEPTH_FILE, LAYOUT_FILE, RoomLocation, find_rooms};
use crate::model::PlaneKind;
use crate::{Error, Result};

/// Counts of planes by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KindCounts {
    /// Wall planes.
    pub walls: usize,
    /// Floor planes.
    pub floors: usize,
    /// Ceiling planes.
    pub ceilings: usize,
}

impl KindCounts {
    fn add(&mut self, kind: PlaneKind) {
        match kind {
            PlaneKind::Wall => self.walls += 1,
            PlaneKind::Floor => self.floors += 1,
            PlaneKind::Ceiling => self.ceilings += 1,
        }
    }
}

impl std::fmt::Display for KindCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} wall(s), {} floor, {} ceiling",
            self.walls, self.floors, self.ceilings
        )
    }
}

/// One view, as far as `info` reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewSummary {
    /// Position folder name.
    pub name: String,
    /// Photo width in pixels.
    pub width: u32,
    /// Photo height in pixels.
    pub height: u32,
    /// Horizontal focal length from `camera_pose.txt`, pixels.
    pub fx: f64,
    /// Layout planes with a non-empty visible mask, by kind.
    pub visible_planes: KindCounts,
}

/// One room: its views and planes, or why it could not be read.
#[derive(Clone, Debug, PartialEq)]
pub struct RoomSummary {
    /// Where it is.
    pub location: RoomLocation,
    /// The room's planes in `annotation_3d.json`, by kind (empty on error).
    pub planes: KindCounts,
    /// Its views (empty on error).
    pub views: Vec<ViewSummary>,
    /// The first problem found, if any.
    pub error: Option<String>,
}

/// What a path holds.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetSummary {
    /// The path inspected.
    pub path: PathBuf,
    /// Every room found, sorted.
    pub rooms: Vec<RoomSummary>,
}

fn summarize_view(dir: &Path) -> Result<ViewSummary> {
    let pose = super::build::read_camera_pose(dir)?;
    let rgb_path = dir.join(super::build::photo_name(dir)?);
    let dimensions = |path: &Path| {
        image::image_dimensions(path).map_err(|cause| Error::Image {
            path: path.to_path_buf(),
            cause,
        })
    };
    let (width, height) = dimensions(&rgb_path)?;
    let depth_path = dir.join(DEPTH_FILE);
    let depth_size = dimensions(&depth_path)?;
    if depth_size != (width, height) {
        return Err(Error::format(
            &depth_path,
            format!(
                "is {}×{} but the photo is {width}×{height}; they must match",
                depth_size.0, depth_size.1
            ),
        ));
    }
    let layout_path = dir.join(LAYOUT_FILE);
    let layout = parse_view_layout(&layout_path, &super::super::read_file(&layout_path)?)?;
    // Validates types, normals and polygon indices.
    let planes = super::build::view_planes(&layout, &layout_path)?;
    let mut visible_planes = KindCounts::default();
    for plane in planes.iter().filter(|p| !p.visible_polygons_px.is_empty()) {
        visible_planes.add(plane.kind);
    }
    let fx = pose.intrinsics(width, height)?.fx;
    Ok(ViewSummary {
        name: super::file_name(dir),
        width,
        height,
        fx,
        visible_planes,
    })
}

fn summarize_room(location: &RoomLocation) -> Result<(KindCounts, Vec<ViewSummary>)> {
    let annotation_path = location.annotation_path();
    let annotation = parse_annotation(
        &annotation_path,
        &super::super::read_file(&annotation_path)?,
    )?;
    let mut planes = KindCounts::default();
    for plane in super::room_planes(&annotation, &annotation_path, &location.room_id)? {
        planes.add(plane.kind);
    }
    for record in &annotation.planes {
        parse_kind(
            &record.kind,
            &annotation_path,
            &format!("plane {}", record.id),
        )?;
    }
    let views = location
        .view_dirs
        .iter()
        .map(|dir| summarize_view(dir))
        .collect::<Result<Vec<_>>>()?;
    Ok((planes, views))
}

/// Inspects every room under `path` (in parallel). A room that cannot be read is listed
/// with its error; only a path that holds no Structured3D tree at all is an error.
pub fn inspect(path: &Path) -> Result<DatasetSummary> {
    let rooms = find_rooms(path)?;
    let rooms = rooms
        .into_par_iter()
        .map(|location| match summarize_room(&location) {
            Ok((planes, views)) => RoomSummary {
                location,
                planes,
                views,
                error: None,
            },
            Err(e) => RoomSummary {
                location,
                planes: KindCounts::default(),
                views: Vec::new(),
                error: Some(e.to_string()),
            },
        })
        .collect();
    Ok(DatasetSummary {
        path: path.to_path_buf(),
        rooms,
    })
}

impl DatasetSummary {
    /// The summary as JSON (`info --json`): the path, the totals, and per room its scene,
    /// id, folder, planes by kind, views (name, size in pixels, `fx` in pixels, visible
    /// planes by kind) and error (`null` when it was read).
    pub fn to_json(&self) -> serde_json::Value {
        let counts = |k: &KindCounts| serde_json::json!({"walls": k.walls, "floors": k.floors, "ceilings": k.ceilings});
        let rooms: Vec<serde_json::Value> = self
            .rooms
            .iter()
            .map(|room| {
                let views: Vec<serde_json::Value> = room
                    .views
                    .iter()
                    .map(|v| {
                        serde_json::json!({
                            "name": v.name,
                            "width": v.width,
                            "height": v.height,
                            "fx_px": v.fx,
                            "visible_planes": counts(&v.visible_planes),
                        })
                    })
                    .collect();
                serde_json::json!({
                    "scene": room.location.scene_name,
                    "room": room.location.room_id,
                    "folder": room.location.room_dir,
                    "planes": counts(&room.planes),
                    "views": views,
                    "error": room.error,
                })
            })
            .collect();
        serde_json::json!({
            "path": self.path,
            "format": "structured3d",
            "scenes": self.scene_count(),
            "rooms_unreadable": self.failed().count(),
            "rooms": rooms,
        })
    }

    /// How many scenes the rooms come from (the rooms are sorted, a scene's together).
    fn scene_count(&self) -> usize {
        let mut scenes: Vec<&str> = self
            .rooms
            .iter()
            .map(|r| r.location.scene_name.as_str())
            .collect();
        scenes.dedup();
        scenes.len()
    }

    /// Rooms that could not be read.
    pub fn failed(&self) -> impl Iterator<Item = &RoomSummary> {
        self.rooms.iter().filter(|r| r.error.is_some())
    }

    /// A human-readable report: totals, then one block per room.
    pub fn report(&self) -> String {
        let views: usize = self.rooms.iter().map(|r| r.views.len()).sum();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{}: Structured3D, {} scene(s), {} room(s), {} view(s), {} room(s) unreadable",
            self.path.display(),
            self.scene_count(),
            self.rooms.len(),
            views,
            self.failed().count()
        );
        for room in &self.rooms {
            let _ = write!(out, "  {}", room.location.name());
            if let Some(error) = &room.error {
                let _ = writeln!(out, ": ERROR {error}");
                continue;
            }
            let _ = writeln!(
                out,
                ": {} view(s); planes: {}",
                room.views.len(),
                room.planes
            );
            if room.views.len() < 2 {
                let _ = writeln!(out, "    (fewer than 2 views: run and eval skip this room)");
            }
            for view in &room.views {
                let _ = writeln!(
                    out,
                    "    view {:>3}: {}×{}, fx {:.1} px; visible: {}",
                    view.name, view.width, view.height, view.fx, view.visible_planes
                );
            }
        }
        out
    }
}
