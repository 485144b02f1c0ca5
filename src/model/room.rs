use std::path::PathBuf;

use glam::{DVec2, DVec3};
use image::RgbImage;
use serde::{Deserialize, Serialize};

use super::{DepthMap, PlaneLabels};
use crate::geom::{Intrinsics, Plane, Pose};

/// What a layout plane is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlaneKind {
    /// A vertical wall.
    Wall,
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
}

impl PlaneKind {
    /// The lower-case name used in files (`wall`, `floor`, `ceiling`).
    pub fn name(self) -> &'static str {
        match self {
            PlaneKind::Wall => "wall",
            PlaneKind::Floor => "floor",
            PlaneKind::Ceiling => "ceiling",
        }
    }

    /// Parses a file's plane type; `None` for anything else.
    pub fn parse(name: &str) -> Option<PlaneKind> {
        match name {
            "wall" => Some(PlaneKind::Wall),
            "floor" => Some(PlaneKind::Floor),
            "ceiling" => Some(PlaneKind::Ceiling),
            _ => None,
        }
    }
}

/// Whether a run's lengths are metres or an unknown common scale (as from a
/// scale-free pointmap network). Thresholds that depend on it say so.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Lengths are metres.
    Metric,
    /// Lengths share one unknown scale.
    Arbitrary,
}

/// The input of a reconstruction: a room's photos, and whatever is known about them.
#[derive(Clone, Debug)]
pub struct RoomInput {
    /// A human-readable name (`scene_00001/485142` for a Structured3D room).
    pub name: String,
    /// Where it was read from, if from disk.
    pub source: Option<PathBuf>,
    /// The views, in a fixed order (the order of the files).
    pub views: Vec<View>,
    /// The room's annotated layout, when the dataset has one.
    pub ground_truth: Option<RoomGroundTruth>,
}

/// One photo of a room.
#[derive(Clone, Debug)]
pub struct View {
    /// The view's name within the room (Structured3D: the position folder, e.g. `0`).
    pub name: String,
    /// The photo, 8-bit RGB.
    pub image: RgbImage,
    /// The photo file it was read from, if any (exports name the photo by it).
    pub file: Option<PathBuf>,
    /// Known intrinsics at the photo's resolution, if any.
    pub intrinsics: Option<Intrinsics>,
    /// Ground truth for this view, when the dataset has it.
    pub ground_truth: Option<ViewGroundTruth>,
    /// What the photo's file says of its focal length (EXIF) or what the user gave
    /// (`--focal`), a prior for the alignment.
    pub focal_prior: Option<FocalPrior>,
    /// A camera another tool gave for this photo (a COLMAP model), used by
    /// [`PoseSource::Known`](super::PoseSource::Known) runs.
    pub known_camera: Option<KnownCamera>,
    /// The sensor's or renderer's depth at the photo's resolution (Structured3D
    /// `depth.png`: z-depth, metres, furniture included), when the input has one: a
    /// measurement, not an annotation; openings are suggested from it
    /// ([`crate::layout::depth_openings`]).
    pub sensor_depth: Option<DepthMap>,
}

/// A focal length known before the alignment, in pixels of the photo (upright, at its
/// resolution).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FocalPrior {
    /// Focal length, photo pixels.
    pub focal_px: f64,
    /// Where it came from.
    pub kind: FocalPriorKind,
}

/// Where a [`FocalPrior`] came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FocalPriorKind {
    /// EXIF `FocalLengthIn35mmFilm`, over the photo's diagonal.
    Exif35mm,
    /// EXIF `FocalLength` with the sensor's `FocalPlaneXResolution`.
    ExifFocalPlane,
    /// Given by the user (`--focal`).
    Given,
}

impl FocalPriorKind {
    /// How the run's output names it.
    pub fn describe(self) -> &'static str {
        match self {
            FocalPriorKind::Exif35mm => "EXIF 35 mm equivalent",
            FocalPriorKind::ExifFocalPlane => "EXIF focal length and sensor resolution",
            FocalPriorKind::Given => "--focal",
        }
    }
}

/// A photo's camera as another tool estimated it: its pose in that tool's world frame
/// (whatever its unit) and its pinhole intrinsics at the photo's resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnownCamera {
    /// Camera (OpenCV axes) to the tool's world.
    pub world_from_cam: Pose,
    /// Pinhole intrinsics at the photo's resolution.
    pub intrinsics: Intrinsics,
}

/// A view's annotated truth, in metres and OpenCV camera axes.
#[derive(Clone, Debug)]
pub struct ViewGroundTruth {
    /// Camera to world (the dataset's world frame, metres).
    pub world_from_cam: Pose,
    /// The layout planes listed for this view, with their masks (camera frame).
    pub planes: Vec<ViewPlane>,
    /// Per pixel: index into `planes` of the visible layout plane (furniture ignored).
    pub labels: PlaneLabels,
    /// Occlusion-free layout depth re-rendered from `planes` and `labels`
    /// (z-depth, metres; furniture ignored), as the paper's training labels.
    pub plane_depth: DepthMap,
    /// The room the view was taken in (Structured3D: its `2D_rendering/<roomID>` folder),
    /// one of [`RoomGroundTruth::rooms`].
    pub room_id: String,
}

/// A layout plane as one view sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewPlane {
    /// The room-level plane id (Structured3D `planes[].ID`), if given.
    pub id: Option<u32>,
    /// Wall, floor or ceiling.
    pub kind: PlaneKind,
    /// The plane in this camera's frame (OpenCV axes, metres), normal into the room.
    pub plane_cam: Plane,
    /// Visible region as polygons of continuous pixel coordinates.
    pub visible_polygons_px: Vec<Vec<DVec2>>,
    /// Region ignoring occlusion, as polygons of continuous pixel coordinates.
    pub amodal_polygons_px: Vec<Vec<DVec2>>,
}

/// A room's annotated layout in its world frame (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct RoomGroundTruth {
    /// The room's planes.
    pub planes: Vec<RoomPlane>,
    /// Unit vector against gravity in the world frame (Structured3D: +z).
    pub world_up: DVec3,
    /// Each wall's two floor corners (world, metres), where the annotation's junctions
    /// give them: the extreme junctions along the wall that lie on the wall and the floor.
    pub wall_ends: Vec<WallEnds>,
    /// The rooms these planes belong to: one for a room, several for a flat (a scene read
    /// whole), each with its plane ids.
    pub rooms: Vec<TruthRoom>,
    /// The doors and windows in these planes' walls (Structured3D `semantics` of type
    /// `door` and `window`).
    pub openings: Vec<super::TruthOpening>,
}

/// One annotated room of a capture: its id and its planes' ids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TruthRoom {
    /// The room id (Structured3D: the `2D_rendering/<roomID>` folder name).
    pub id: String,
    /// Its planes' ids in [`RoomGroundTruth::planes`].
    pub plane_ids: Vec<u32>,
}

impl RoomInput {
    /// The views taken in ground-truth room `room_id`, with that room's planes only: one
    /// room of a flat as it would be read alone. `None` when no view was taken there or
    /// the input has no ground truth.
    pub fn truth_room(&self, room_id: &str) -> Option<RoomInput> {
        let truth = self.ground_truth.as_ref()?;
        let room = truth.rooms.iter().find(|r| r.id == room_id)?;
        let views: Vec<View> = self
            .views
            .iter()
            .filter(|v| {
                v.ground_truth
                    .as_ref()
                    .is_some_and(|g| g.room_id == room_id)
            })
            .cloned()
            .collect();
        if views.is_empty() {
            return None;
        }
        let keep = |id: u32| room.plane_ids.contains(&id);
        Some(RoomInput {
            name: format!("{}/{}", self.name, room_id),
            source: self.source.clone(),
            views,
            ground_truth: Some(RoomGroundTruth {
                planes: truth
                    .planes
                    .iter()
                    .filter(|p| keep(p.id))
                    .copied()
                    .collect(),
                world_up: truth.world_up,
                wall_ends: truth
                    .wall_ends
                    .iter()
                    .filter(|w| keep(w.id))
                    .copied()
                    .collect(),
                rooms: vec![room.clone()],
                openings: truth
                    .openings
                    .iter()
                    .filter(|o| keep(o.wall))
                    .copied()
                    .collect(),
            }),
        })
    }

    /// Ground-truth room of each view (`None` without ground truth).
    pub fn truth_room_of_views(&self) -> Vec<Option<&str>> {
        self.views
            .iter()
            .map(|v| v.ground_truth.as_ref().map(|g| g.room_id.as_str()))
            .collect()
    }
}

/// The annotated floor corners of one wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallEnds {
    /// The wall's plane id in the annotation.
    pub id: u32,
    /// Its two ends on the floor, world frame, metres.
    pub ends: [DVec3; 2],
}

/// One plane of a room's annotated layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoomPlane {
    /// The plane id in the annotation.
    pub id: u32,
    /// Wall, floor or ceiling.
    pub kind: PlaneKind,
    /// The plane, world frame, metres, normal into the room.
    pub plane: Plane,
}

impl RoomInput {
    /// How each view's photo becomes the networks' input (resize and crop), in view order:
    /// one network size for all ([`super::NetworkGeometry::for_photo_set`]).
    pub fn network_geometries(&self) -> crate::Result<Vec<super::NetworkGeometry>> {
        let sizes: Vec<(u32, u32)> = self.views.iter().map(|v| v.image.dimensions()).collect();
        super::NetworkGeometry::for_photo_set(&sizes)
            .map_err(|e| crate::Error::Invalid(format!("room {}: {e}", self.name)))
    }

    /// View `view`'s entry of [`Self::network_geometries`]; an error naming the room when
    /// it has no such view.
    pub fn network_geometry(&self, view: usize) -> crate::Result<super::NetworkGeometry> {
        self.network_geometries()?
            .get(view)
            .copied()
            .ok_or_else(|| {
                crate::Error::Invalid(format!(
                    "room {}: no view {view} (it has {})",
                    self.name,
                    self.views.len()
                ))
            })
    }

    /// Ground-truth planes seen (with at least one labelled pixel) in at least one view,
    /// as room plane ids, sorted. Empty without ground truth.
    pub fn visible_plane_ids(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = self
            .views
            .iter()
            .filter_map(|v| v.ground_truth.as_ref())
            .flat_map(|gt| {
                let counts = gt.labels.counts(gt.planes.len());
                gt.planes
                    .iter()
                    .zip(counts)
                    .filter(|(_, c)| *c > 0)
                    .filter_map(|(p, _)| p.id)
                    .collect::<Vec<_>>()
            })
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}
