//! Layout export: `layout.json` (documented field by field in docs/formats.md), `layout.obj`
//! (faces and lines, a group per plane), `layout.glb`, `cloud.ply` (binary points with
//! colour, view and confidence), the floor plan, `floorplan.svg` and `floorplan.dxf`
//! ([`super::floorplan`]), and the cameras and points as a COLMAP model ([`super::colmap`])
//! and as nerfstudio's `transforms.json` ([`super::nerfstudio`]). Everything geometric is in the world frame; matrices are row-major
//! nested arrays. Files are written atomically.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geom::{Intrinsics, Pose};
use crate::model::{
    AlignedScene, Edit, Layout, PlaneKind, RegionRef, RoomInput, Scale, WallGeometry,
};
use crate::{Error, Result};

/// The `format` value of a `layout.json`.
pub const LAYOUT_FORMAT: &str = "roomlayout.layout";
/// The `version` value written: 2 since openings (`openings`); version 1 files (which
/// have none) are still read.
pub const LAYOUT_VERSION: u32 = 2;

/// The versions [`parse_layout_file`] reads.
pub const LAYOUT_VERSIONS_READ: [u32; 2] = [1, 2];

/// An opening as exported: the opening as placed (its wall, kind, sides along the wall
/// from its end 0 and heights over the floor, in the layout's unit; a door's swing),
/// the index of its wall in `planes`, and its corners (world).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpeningRecord {
    /// The opening as the edit placed it.
    #[serde(flatten)]
    pub opening: crate::model::Opening,
    /// Index in `planes` of the wall it is in.
    pub wall_plane: usize,
    /// Width along the wall and height, metres when the layout has a scale, else the
    /// run's unit.
    pub width: f64,
    /// Height, in the same unit as `width`.
    pub height: f64,
    /// Corners (world): bottom at its side 0, bottom at side 1, top at side 1, top at
    /// side 0.
    pub corners: [[f64; 3]; 4],
}

/// A camera as exported (photo resolution).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraRecord {
    /// View name.
    pub name: String,
    /// Photo-resolution intrinsics, written as `width`, `height`, `fx`, `fy`, `cx`, `cy`.
    #[serde(flatten)]
    pub intrinsics: Intrinsics,
    /// Camera (OpenCV axes) to world, row-major 4×4.
    pub world_from_cam: Pose,
    /// Where the focal length came from: `"estimated"`, `"given"`, or `{"prior": {"kind":
    /// "exif35mm" | "exif_focal_plane" | "given", "estimate_over_prior": r}}` where the
    /// photo's prior was taken, `{"estimated_against_prior": {…}}` where it was not
    /// (absent in files written before priors).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focal_source: Option<crate::model::FocalSource>,
    /// The focal length the photo's EXIF gives (photo pixels), whether used or not
    /// (absent without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exif_focal_px: Option<f64>,
}

/// A plane as exported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneRecord {
    /// Index in `planes`.
    pub id: usize,
    /// `wall`, `floor` or `ceiling`.
    pub kind: PlaneKind,
    /// Unit normal into the room (world).
    pub normal: [f64; 3],
    /// `d` of `n·x + d = 0` (world unit).
    pub offset: f64,
    /// Boundary polygon (world).
    pub polygon: Vec<[f64; 3]>,
    /// View regions merged into it.
    pub members: Vec<RegionRef>,
    /// `detected` (from the photos) or `drawn` (by hand, [`Edit::AddWall`]).
    #[serde(default)]
    pub source: PlaneSource,
    /// For walls: the rectangle in the layout frame.
    pub wall: Option<WallGeometry>,
}

/// Where a plane of the layout came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaneSource {
    /// Detected in the photos (possibly moved, turned or cut by hand).
    #[default]
    Detected,
    /// Drawn by hand.
    Drawn,
}

/// A 3D line as exported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineRecord {
    /// The two planes meeting there.
    pub planes: [usize; 2],
    /// Segment ends (world).
    pub endpoints: [[f64; 3]; 2],
}

/// A junction as exported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JunctionRecord {
    /// Position (world).
    pub point: [f64; 3],
    /// Planes meeting there.
    pub planes: Vec<usize>,
    /// Lines ending there.
    pub lines: Vec<usize>,
}

/// The whole `layout.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayoutFile {
    /// Always [`LAYOUT_FORMAT`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// `metric` or `arbitrary`: the run's scale.
    pub scale: Scale,
    /// Metres per world unit: 1 for a metric run, the factor a known length gave
    /// (`set_known_length`), absent when lengths have no unit.
    #[serde(default)]
    pub metres_per_unit: Option<f64>,
    /// Layout frame (y up, walls axis-aligned) to world, row-major 4×4.
    pub world_from_layout: Pose,
    /// Floor height in the layout frame.
    pub floor_y: Option<f64>,
    /// Ceiling height in the layout frame.
    pub ceiling_y: Option<f64>,
    /// Cameras in view order.
    pub cameras: Vec<CameraRecord>,
    /// Planes: floor, ceiling, walls in order around the room.
    pub planes: Vec<PlaneRecord>,
    /// Lines where planes meet.
    pub lines: Vec<LineRecord>,
    /// Points where three planes meet.
    pub junctions: Vec<JunctionRecord>,
    /// Planes × planes, 1 where two planes share a line.
    pub plane_adjacency: Vec<Vec<u8>>,
    /// Lines × lines, 1 where two lines share a junction.
    pub line_adjacency: Vec<Vec<u8>>,
    /// Wall plane ids in order around the room.
    pub wall_order: Vec<usize>,
    /// The hand edits applied, in order: to the wall clusters (`op`: `merge`, `split`,
    /// `move`, `not_wall`, with the view regions they name) and to the geometry
    /// (`move_wall`, `rotate_wall`, `move_wall_end`, `add_wall`, `delete_wall`,
    /// `set_height`, `set_known_length`; docs/formats.md).
    pub edits: Vec<Edit>,
    /// Every room, when the photos show several (a flat), in the run's order, each with
    /// the cameras it was reconstructed from; room `room` is the layout above (the same
    /// planes, lines and junctions, as edited). Absent for one room.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rooms: Vec<RoomRecord>,
    /// Which of `rooms` the file's own layout is (0, and absent, for one room).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub room: usize,
    /// Doors, windows and plain openings in the walls (absent in version 1 files).
    #[serde(default)]
    pub openings: Vec<OpeningRecord>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// One room of a capture of several, in `layout.json`'s `rooms`: the same fields as the
/// file's own layout, for this room, and the names of its cameras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoomRecord {
    /// Names of the cameras (in `cameras`) of the photos taken in this room.
    pub cameras: Vec<String>,
    /// Its layout frame (y up, walls axis-aligned) to world.
    pub world_from_layout: Pose,
    /// Floor height in its layout frame.
    pub floor_y: Option<f64>,
    /// Ceiling height in its layout frame.
    pub ceiling_y: Option<f64>,
    /// Its planes: floor, ceiling, walls in order around the room.
    pub planes: Vec<PlaneRecord>,
    /// Its lines.
    pub lines: Vec<LineRecord>,
    /// Its junctions.
    pub junctions: Vec<JunctionRecord>,
    /// Its planes × planes, 1 where two planes share a line.
    pub plane_adjacency: Vec<Vec<u8>>,
    /// Its lines × lines, 1 where two lines share a junction.
    pub line_adjacency: Vec<Vec<u8>>,
    /// Its wall plane ids in order around the room.
    pub wall_order: Vec<usize>,
}

fn array(p: DVec3) -> [f64; 3] {
    p.to_array()
}

fn opening_records(layout: &Layout) -> Vec<OpeningRecord> {
    let factor = layout.metres_per_unit.unwrap_or(1.0);
    layout
        .openings
        .iter()
        .map(|o| OpeningRecord {
            opening: o.opening,
            wall_plane: o.plane,
            width: o.opening.width() * factor,
            height: o.opening.height() * factor,
            corners: o.corners.map(array),
        })
        .collect()
}

fn plane_records(layout: &Layout) -> Vec<PlaneRecord> {
    layout
        .planes
        .iter()
        .map(|p| PlaneRecord {
            id: p.id,
            kind: p.kind,
            normal: array(p.plane.normal),
            offset: p.plane.offset,
            polygon: p.polygon.iter().map(|v| array(*v)).collect(),
            members: p.members.clone(),
            source: if p.wall.is_some_and(|w| w.drawn.is_some()) {
                PlaneSource::Drawn
            } else {
                PlaneSource::Detected
            },
            wall: p.wall,
        })
        .collect()
}

fn line_records(layout: &Layout) -> Vec<LineRecord> {
    layout
        .lines
        .iter()
        .map(|l| LineRecord {
            planes: l.planes,
            endpoints: [array(l.endpoints[0]), array(l.endpoints[1])],
        })
        .collect()
}

fn junction_records(layout: &Layout) -> Vec<JunctionRecord> {
    layout
        .junctions
        .iter()
        .map(|j| JunctionRecord {
            point: array(j.point),
            planes: j.planes.clone(),
            lines: j.lines.clone(),
        })
        .collect()
}

/// The layouts of a capture's rooms with their views (indices into the room input's
/// views), in the run's order, and which of them is the file's own layout.
pub type RoomLayouts<'a> = Option<(&'a [(&'a [usize], &'a Layout)], usize)>;

/// Builds the `layout.json` content of a run: `layout` (with the `edits` it carries),
/// and, for a capture of several rooms, every room's layout in `rooms`.
pub fn layout_file(
    layout: &Layout,
    room: &RoomInput,
    scene: &AlignedScene,
    edits: &[Edit],
    rooms: RoomLayouts,
) -> Result<LayoutFile> {
    let cameras = room
        .views
        .iter()
        .zip(
            scene
                .world_from_cam
                .iter()
                .zip(photo_intrinsics(room, scene)?),
        )
        .enumerate()
        .map(|(v, (view, (pose, intrinsics)))| CameraRecord {
            name: view.name.clone(),
            intrinsics,
            world_from_cam: *pose,
            focal_source: scene.focal_sources.get(v).copied(),
            exif_focal_px: view
                .focal_prior
                .filter(|p| p.kind != crate::model::FocalPriorKind::Given)
                .map(|p| p.focal_px),
        })
        .collect::<Vec<_>>();
    let (listed, shown) = rooms.unwrap_or((&[], 0));
    let rooms = listed
        .iter()
        .map(|&(views, room_layout)| {
            let cameras = views
                .iter()
                .map(|&v| {
                    room.views
                        .get(v)
                        .map(|view| view.name.clone())
                        .ok_or_else(|| {
                            Error::Invalid(format!(
                                "export: a room lists view {v}, but the input has {} views",
                                room.views.len()
                            ))
                        })
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(RoomRecord {
                cameras,
                world_from_layout: room_layout.world_from_layout,
                floor_y: room_layout.floor_y,
                ceiling_y: room_layout.ceiling_y,
                planes: plane_records(room_layout),
                lines: line_records(room_layout),
                junctions: junction_records(room_layout),
                plane_adjacency: room_layout.plane_adjacency.clone(),
                line_adjacency: room_layout.line_adjacency.clone(),
                wall_order: room_layout.wall_order.clone(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(LayoutFile {
        format: LAYOUT_FORMAT.into(),
        version: LAYOUT_VERSION,
        scale: layout.scale,
        metres_per_unit: layout.metres_per_unit,
        world_from_layout: layout.world_from_layout,
        floor_y: layout.floor_y,
        ceiling_y: layout.ceiling_y,
        cameras,
        planes: plane_records(layout),
        lines: line_records(layout),
        junctions: junction_records(layout),
        plane_adjacency: layout.plane_adjacency.clone(),
        line_adjacency: layout.line_adjacency.clone(),
        wall_order: layout.wall_order.clone(),
        edits: edits.to_vec(),
        rooms,
        room: shown,
        openings: opening_records(layout),
    })
}

/// Each view's camera intrinsics at its photo's resolution, from `scene`'s at the
/// network's (the pointmaps', [`RoomInput::network_geometries`]), in view order.
pub fn photo_intrinsics(room: &RoomInput, scene: &AlignedScene) -> Result<Vec<Intrinsics>> {
    let geometries = room.network_geometries()?;
    Ok(room
        .views
        .iter()
        .zip(&scene.intrinsics)
        .zip(&geometries)
        .map(|((view, k), g)| {
            let (width, height) = view.image.dimensions();
            g.photo_intrinsics(width, height, k)
        })
        .collect())
}

/// Reads a `layout.json`, checking its format name and version.
pub fn read_layout_file(path: &Path) -> Result<LayoutFile> {
    parse_layout_file(path, &super::read_file(path)?)
}

/// Parses the bytes of a `layout.json` (the content of the file at `path`, which names it
/// in errors), as [`read_layout_file`] does.
pub fn parse_layout_file(path: &Path, bytes: &[u8]) -> Result<LayoutFile> {
    use super::limits::{MAX_EDITS, MAX_PLANES, MAX_VIEWS, check_count};
    let file: LayoutFile = super::parse_json(path, bytes)?;
    check_count(path, "planes", file.planes.len(), MAX_PLANES)?;
    check_count(path, "cameras", file.cameras.len(), MAX_VIEWS)?;
    check_count(path, "edits", file.edits.len(), MAX_EDITS)?;
    check_count(path, "openings", file.openings.len(), MAX_PLANES)?;
    if file.format != LAYOUT_FORMAT || !LAYOUT_VERSIONS_READ.contains(&file.version) {
        return Err(Error::format(
            path,
            format!(
                "expected format `{LAYOUT_FORMAT}` version 1 or {LAYOUT_VERSION}, found `{}` version {}",
                file.format, file.version
            ),
        ));
    }
    Ok(file)
}

/// The Wavefront OBJ text: a group per plane with its face's vertices and its triangles
/// as faces (doors and windows cut out of the walls, [`super::gltf::plane_face`]), then the 3D lines as `l` elements (metres or the run's unit).
pub fn layout_obj(layout: &Layout) -> String {
    let mut out = String::from("# roomlayout layout (world frame)\n");
    let mut next = 1;
    for p in &layout.planes {
        if p.polygon.len() < 3 {
            continue;
        }
        let (vertices, triangles) = super::gltf::plane_face(layout, p);
        if triangles.is_empty() {
            continue;
        }
        let _ = writeln!(out, "g plane_{}_{}", p.id, p.kind.name());
        for v in &vertices {
            let _ = writeln!(out, "v {} {} {}", v.x, v.y, v.z);
        }
        // Triangles (an L-shaped floor is not convex: one face of its outline would be
        // filled wrongly by readers that fan it), wound as the polygon is.
        for t in triangles {
            let [a, b, c] = t.map(|i| next + i as usize);
            let _ = writeln!(out, "f {a} {b} {c}");
        }
        next += vertices.len();
    }
    if !layout.lines.is_empty() {
        out.push_str("g lines\n");
        for l in &layout.lines {
            for v in l.endpoints {
                let _ = writeln!(out, "v {} {} {}", v.x, v.y, v.z);
            }
            let _ = writeln!(out, "l {} {}", next, next + 1);
            next += 2;
        }
    }
    out
}

/// Binary little-endian PLY of the confident fused points: `x y z` (float), `red green
/// blue` (uchar, from the photo), `view` (ushort), `confidence` (float).
pub fn cloud_ply(room: &RoomInput, scene: &AlignedScene) -> Result<Vec<u8>> {
    // One buffer of the exact size (200 photos' clouds are hundreds of MB: a growing
    // buffer and a copy behind the header would hold them two or three times over).
    let count: usize = scene
        .points_world
        .iter()
        .map(|points| (0..points.len()).filter(|&i| points.is_valid(i)).count())
        .sum();
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment roomlayout fused plane pointmap (world frame)\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty ushort view\nproperty float confidence\nend_header\n"
    );
    const VERTEX_BYTES: usize = 3 * 4 + 3 + 2 + 4;
    let mut out = Vec::with_capacity(header.len() + count * VERTEX_BYTES);
    out.extend_from_slice(header.as_bytes());
    let geometries = room.network_geometries()?;
    for (view, (points, k)) in scene.points_world.iter().zip(&scene.intrinsics).enumerate() {
        let image = &room
            .views
            .get(view)
            .ok_or_else(|| Error::Invalid(format!("export: view {view} has no photo")))?
            .image;
        let g = geometries[view];
        for i in 0..points.len() {
            if !points.is_valid(i) {
                continue;
            }
            let color = g.photo_color(image, i as u32 % k.width, i as u32 / k.width);
            for c in points.points[i] {
                out.extend_from_slice(&c.to_le_bytes());
            }
            out.extend_from_slice(&color);
            out.extend_from_slice(&(view as u16).to_le_bytes());
            out.extend_from_slice(&points.confidence[i].to_le_bytes());
        }
    }
    Ok(out)
}

/// Writes `layout.json`, `layout.obj`, `layout.glb`, `cloud.ply`, `floorplan.svg`,
/// `floorplan.dxf`, the cameras and points as a binary COLMAP model (`colmap/`,
/// [`super::colmap::model_from_run`]) and nerfstudio's `transforms.json`
/// ([`super::nerfstudio`]) into `dir`, all or none ([`write_atomic_all`](super::write_atomic_all)): on an error (a full disk) the
/// previous export is left as it was. `edits` are the hand edits the layout carries
/// (recorded in the JSON). The other files hold `layout`; `layout.json` also lists
/// every room of `rooms` (a capture of several; empty for one room).
pub fn write_layout(
    dir: &Path,
    layout: &Layout,
    room: &RoomInput,
    scene: &AlignedScene,
    edits: &[Edit],
    rooms: RoomLayouts,
) -> Result<()> {
    write_layout_with(
        dir,
        layout,
        room,
        scene,
        edits,
        rooms,
        &ExportOptions::default(),
    )
}

/// What an export holds beyond the layout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExportOptions {
    /// `layout.glb` also holds the fused points (the COLMAP model's, at most
    /// [`super::colmap::EXPORT_MAX_POINTS`]) as a `POINTS` primitive.
    pub glb_points: bool,
}

/// [`write_layout`] with `options`.
pub fn write_layout_with(
    dir: &Path,
    layout: &Layout,
    room: &RoomInput,
    scene: &AlignedScene,
    edits: &[Edit],
    rooms: RoomLayouts,
    options: &ExportOptions,
) -> Result<()> {
    let file = layout_file(layout, room, scene, edits, rooms)?;
    let json_path = dir.join("layout.json");
    let json = serde_json::to_vec_pretty(&file).map_err(|cause| Error::Json {
        path: json_path.clone(),
        cause,
    })?;
    let obj = layout_obj(layout);
    let colmap =
        super::colmap::model_from_run(room, scene, &super::colmap::photo_file_names(room))?;
    let cameras: Vec<super::gltf::GlbCamera> = file
        .cameras
        .iter()
        .map(|c| (c.name.as_str(), c.intrinsics, c.world_from_cam))
        .collect();
    let points: Vec<(DVec3, [u8; 3])> = if options.glb_points {
        colmap.points.iter().map(|p| (p.position, p.rgb)).collect()
    } else {
        Vec::new()
    };
    let glb = super::gltf::layout_glb_with(layout, &cameras, &points)?;
    let ply = cloud_ply(room, scene)?;
    let svg = super::floorplan::floorplan_svg(layout);
    let dxf = super::floorplan::floorplan_dxf(layout)?;
    let colmap_paths =
        super::colmap::model_paths(&dir.join("colmap"), super::colmap::ColmapEncoding::Binary);
    let colmap_bytes = super::colmap::encode_model(&colmap, super::colmap::ColmapEncoding::Binary)?;
    let transforms_path = dir.join("transforms.json");
    let transforms = serde_json::to_vec_pretty(&super::nerfstudio::transforms(room, scene)?)
        .map_err(|cause| Error::Json {
            path: transforms_path.clone(),
            cause,
        })?;
    let (obj_path, glb_path, ply_path) = (
        dir.join("layout.obj"),
        dir.join("layout.glb"),
        dir.join("cloud.ply"),
    );
    let (svg_path, dxf_path) = (dir.join("floorplan.svg"), dir.join("floorplan.dxf"));
    super::write_atomic_all(&[
        (&json_path, &json),
        (&obj_path, obj.as_bytes()),
        (&glb_path, &glb),
        (&ply_path, &ply),
        (&svg_path, svg.as_bytes()),
        (&dxf_path, &dxf),
        (&colmap_paths[0], &colmap_bytes[0]),
        (&colmap_paths[1], &colmap_bytes[1]),
        (&colmap_paths[2], &colmap_bytes[2]),
        (&transforms_path, &transforms),
    ])
}
