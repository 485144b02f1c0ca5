//! From the parsed files of a room to a [`RoomInput`] in the project's conventions.

use std::path::{Path, PathBuf};

use glam::{DVec2, DVec3};
use image::{ImageBuffer, Luma, RgbImage};
use rayon::prelude::*;

use super::files::{
    Annotation3d, CameraPose, LayoutJson, parse_kind, parse_view_layout, s3d_cam_to_opencv,
};
use super::topology::{openings, wall_ends};
use super::{CAMERA_POSE_FILE, DEPTH_FILE, LAYOUT_FILE, RGB_FILES};
use crate::geom::{Intrinsics, Plane, fill_polygon, plane_depth_at};
use crate::model::{
    DepthMap, NO_PLANE, PlaneLabels, RoomGroundTruth, RoomInput, RoomPlane, TruthRoom, View,
    ViewGroundTruth, ViewPlane,
};
use crate::{Error, Result};

/// A uint16 depth image in millimetres (0 = no reading).
pub type DepthMillimetres = ImageBuffer<Luma<u16>, Vec<u16>>;

/// The files of one view folder, parsed but not yet interpreted.
#[derive(Clone, Debug)]
pub struct ViewFiles {
    /// The view folder (`perspective/full/<position>`), used in error messages.
    pub dir: PathBuf,
    /// The position folder's name.
    pub name: String,
    /// `camera_pose.txt`.
    pub camera_pose: CameraPose,
    /// `layout.json`.
    pub layout: LayoutJson,
    /// The photo.
    pub rgb: RgbImage,
    /// The photo's file name (`rgb_rawlight.png` unless only another lighting exists).
    pub rgb_name: String,
    /// `depth.png`.
    pub depth_mm: DepthMillimetres,
}

impl ViewFiles {
    /// Reads and parses every file of a view folder.
    pub fn read(dir: &Path) -> Result<ViewFiles> {
        let camera_pose = read_camera_pose(dir)?;
        let layout_path = dir.join(LAYOUT_FILE);
        let layout = parse_view_layout(&layout_path, &super::super::read_file(&layout_path)?)?;
        let rgb_name = photo_name(dir)?.to_string();
        let rgb_path = dir.join(&rgb_name);
        let rgb = super::super::read_image(&rgb_path)?.into_rgb8();
        let depth_path = dir.join(DEPTH_FILE);
        let depth_mm = match super::super::read_image(&depth_path)? {
            image::DynamicImage::ImageLuma16(depth) => depth,
            other => {
                return Err(Error::format(
                    &depth_path,
                    format!(
                        "expected a 16-bit grayscale PNG of millimetres, found {:?}",
                        other.color()
                    ),
                ));
            }
        };
        Ok(ViewFiles {
            dir: dir.to_path_buf(),
            name: super::file_name(dir),
            camera_pose,
            layout,
            rgb,
            rgb_name,
            depth_mm,
        })
    }
}

/// Reads and parses a view folder's `camera_pose.txt`.
pub(crate) fn read_camera_pose(dir: &Path) -> Result<CameraPose> {
    let path = dir.join(CAMERA_POSE_FILE);
    super::files::parse_camera_pose(&path, &super::super::read_file(&path)?)
}

/// The view folder's photo file name: the first of [`RGB_FILES`] that exists.
pub(crate) fn photo_name(dir: &Path) -> Result<&'static str> {
    RGB_FILES
        .iter()
        .copied()
        .find(|name| dir.join(name).is_file())
        .ok_or_else(|| {
            Error::format(
                dir,
                format!("no photo: expected one of {}", RGB_FILES.join(", ")),
            )
        })
}

/// The planes of room `room_id` (through `semantics[].planeID`), world frame, metres.
pub fn room_planes(
    annotation: &Annotation3d,
    annotation_path: &Path,
    room_id: &str,
) -> Result<Vec<RoomPlane>> {
    let id: i64 = room_id.parse().map_err(|_| {
        Error::format(
            annotation_path,
            format!("room folder name `{room_id}` is not a numeric room ID"),
        )
    })?;
    let semantic = annotation
        .semantics
        .iter()
        .find(|s| s.id == id)
        .ok_or_else(|| {
            Error::format(
                annotation_path,
                format!("no semantics entry with ID {id} (the room folder's name)"),
            )
        })?;
    semantic
        .plane_ids
        .iter()
        .map(|&plane_id| {
            let record = annotation
                .planes
                .iter()
                .find(|p| p.id == plane_id)
                .ok_or_else(|| {
                    Error::format(
                        annotation_path,
                        format!("room {id} lists plane {plane_id}, which is not in planes[]"),
                    )
                })?;
            let what = format!("plane {plane_id}");
            let kind = parse_kind(&record.kind, annotation_path, &what)?;
            let plane = Plane::new(DVec3::from_array(record.normal), record.offset / 1000.0)
                .map_err(|e| Error::format(annotation_path, format!("{what}: {e}")))?;
            Ok(RoomPlane {
                id: plane_id,
                kind,
                plane,
            })
        })
        .collect()
}

/// Builds a room from its parsed files: the room's world planes from the annotation,
/// and per view the intrinsics, `world_from_cam`, planes, labels, plane depth and depth.
pub fn build_room(
    name: &str,
    annotation: &Annotation3d,
    annotation_path: &Path,
    room_id: &str,
    views: Vec<ViewFiles>,
) -> Result<RoomInput> {
    if views.is_empty() {
        return Err(Error::Invalid(format!("room {name}: no views")));
    }
    build_flat(
        name,
        annotation,
        annotation_path,
        vec![(room_id.to_string(), views)],
    )
}

/// Builds a capture of several rooms of one scene (a flat) from its parsed files: the
/// planes of every room, and every room's views in order. With more than one room, views
/// are named `ROOMID/VIEW`; each view's truth names its room.
pub fn build_flat(
    name: &str,
    annotation: &Annotation3d,
    annotation_path: &Path,
    rooms: Vec<(String, Vec<ViewFiles>)>,
) -> Result<RoomInput> {
    let several = rooms.len() > 1;
    let mut planes: Vec<RoomPlane> = Vec::new();
    let mut truth_rooms = Vec::with_capacity(rooms.len());
    let mut all_views = Vec::new();
    for (room_id, views) in rooms {
        if views.is_empty() {
            return Err(Error::Invalid(format!(
                "room {name}{}: no views",
                if several {
                    format!(" {room_id}")
                } else {
                    String::new()
                }
            )));
        }
        let room_planes = room_planes(annotation, annotation_path, &room_id)?;
        truth_rooms.push(TruthRoom {
            id: room_id.clone(),
            plane_ids: room_planes.iter().map(|p| p.id).collect(),
        });
        planes.extend(room_planes);
        for files in views {
            let mut view = build_view(files, &room_id)?;
            if several {
                view.name = format!("{room_id}/{}", view.name);
            }
            all_views.push(view);
        }
    }
    Ok(RoomInput {
        name: name.to_string(),
        source: None,
        views: all_views,
        ground_truth: Some(RoomGroundTruth {
            openings: openings(annotation, &planes, &wall_ends(annotation, &planes)),
            wall_ends: wall_ends(annotation, &planes),
            planes,
            world_up: DVec3::Z,
            rooms: truth_rooms,
        }),
    })
}

fn build_view(files: ViewFiles, room_id: &str) -> Result<View> {
    let (width, height) = files.rgb.dimensions();
    let rgb_path = files.dir.join(&files.rgb_name);
    if width == 0 || height == 0 {
        return Err(Error::format(&rgb_path, "the photo is empty"));
    }
    if files.depth_mm.dimensions() != (width, height) {
        let (dw, dh) = files.depth_mm.dimensions();
        return Err(Error::format(
            files.dir.join(DEPTH_FILE),
            format!(
                "is {dw}×{dh} but {} is {width}×{height}; they must match",
                files.rgb_name
            ),
        ));
    }
    let pose_path = files.dir.join(CAMERA_POSE_FILE);
    let intrinsics = files
        .camera_pose
        .intrinsics(width, height)
        .map_err(|e| Error::format(&pose_path, e.to_string()))?;
    let world_from_cam = files.camera_pose.world_from_cam();
    let layout_path = files.dir.join(LAYOUT_FILE);
    let planes = view_planes(&files.layout, &layout_path)?;
    let (labels, plane_depth) = render_plane_labels_and_depth(&intrinsics, &planes);
    let depth = DepthMap::new(
        width,
        height,
        files
            .depth_mm
            .as_raw()
            .iter()
            .map(|&mm| mm as f32 / 1000.0)
            .collect(),
    )?;
    Ok(View {
        name: files.name,
        image: files.rgb,
        file: Some(rgb_path),
        intrinsics: Some(intrinsics),
        ground_truth: Some(ViewGroundTruth {
            world_from_cam,
            planes,
            labels,
            plane_depth,
            room_id: room_id.to_string(),
        }),
        focal_prior: None,
        known_camera: None,
        sensor_depth: Some(depth),
    })
}

/// The planes of a `layout.json`, converted to OpenCV axes and metres, with their
/// polygons as pixel coordinates. Fails on an unknown type, a zero normal or a polygon
/// index out of range, naming the file and the plane.
pub fn view_planes(layout: &LayoutJson, layout_path: &Path) -> Result<Vec<ViewPlane>> {
    for (i, junction) in layout.junctions.iter().enumerate() {
        if !(junction.coordinate[0].is_finite() && junction.coordinate[1].is_finite()) {
            return Err(Error::format(
                layout_path,
                format!("junction {i} has a non-finite coordinate"),
            ));
        }
    }
    layout
        .planes
        .iter()
        .enumerate()
        .map(|(index, record)| {
            let what = format!(
                "plane {index} (ID {})",
                record.id.map_or("null".into(), |id| id.to_string())
            );
            let kind = parse_kind(&record.kind, layout_path, &what)?;
            let plane_cam = Plane::new(
                s3d_cam_to_opencv(DVec3::from_array(record.normal)),
                record.offset / 1000.0,
            )
            .map_err(|e| Error::format(layout_path, format!("{what}: {e}")))?;
            let polygons = |mask: &[Vec<usize>], mask_name: &str| -> Result<Vec<Vec<DVec2>>> {
                mask.iter()
                    .enumerate()
                    .map(|(p, polygon)| {
                        polygon
                            .iter()
                            .map(|&j| {
                                layout
                                    .junctions
                                    .get(j)
                                    .map(|junction| DVec2::from_array(junction.coordinate))
                                    .ok_or_else(|| {
                                        Error::format(
                                            layout_path,
                                            format!(
                                                "{what}: {mask_name} polygon {p} refers to junction {j}, but there are only {} junctions",
                                                layout.junctions.len()
                                            ),
                                        )
                                    })
                            })
                            .collect()
                    })
                    .collect()
            };
            Ok(ViewPlane {
                id: record.id,
                kind,
                plane_cam,
                visible_polygons_px: polygons(&record.visible_mask, "visible_mask")?,
                amodal_polygons_px: polygons(&record.amodal_mask, "amodal_mask")?,
            })
        })
        .collect()
}

/// Rasterises the visible polygons into per-pixel labels (where polygons overlap, the
/// nearer plane wins) and re-renders the occlusion-free plane depth of every labelled
/// pixel (metres, 0 where unlabelled).
pub fn render_plane_labels_and_depth(
    intrinsics: &Intrinsics,
    planes: &[ViewPlane],
) -> (PlaneLabels, DepthMap) {
    let (width, height) = (intrinsics.width, intrinsics.height);
    let mut labels = PlaneLabels::empty(width, height);
    let mut depth = vec![f32::INFINITY; width as usize * height as usize];
    for (index, plane) in planes.iter().enumerate() {
        if index >= NO_PLANE as usize {
            break;
        }
        for polygon in &plane.visible_polygons_px {
            fill_polygon(width, height, polygon, |column, row| {
                let Some(z) = plane_depth_at(
                    intrinsics,
                    &plane.plane_cam,
                    column as f64 + 0.5,
                    row as f64 + 0.5,
                ) else {
                    return;
                };
                let i = row as usize * width as usize + column as usize;
                if (z as f32) < depth[i] {
                    depth[i] = z as f32;
                    labels.labels[i] = index as u16;
                }
            });
        }
    }
    depth
        .par_iter_mut()
        .for_each(|d| *d = if d.is_finite() { *d } else { 0.0 });
    (
        labels,
        DepthMap {
            width,
            height,
            depth_m: depth,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::structured3d::{LayoutJunction, LayoutPlane};
    use crate::model::PlaneKind;

    /// A level camera 1.5 m above the floor: the floor in Structured3D's camera frame
    /// (y up) is `n = (0, 1, 0)`, offset 1500 mm; a whole-image polygon labels it.
    fn floor_layout() -> LayoutJson {
        let corner = |u: f64, v: f64| LayoutJunction {
            id: None,
            coordinate: [u, v],
            isvisible: true,
        };
        LayoutJson {
            junctions: vec![
                corner(0.0, 0.0),
                corner(1280.0, 0.0),
                corner(1280.0, 720.0),
                corner(0.0, 720.0),
            ],
            planes: vec![LayoutPlane {
                id: Some(0),
                visible_mask: vec![vec![0, 1, 2, 3]],
                amodal_mask: vec![],
                normal: [0.0, 1.0, 0.0],
                offset: 1500.0,
                kind: "floor".into(),
            }],
        }
    }

    #[test]
    fn pixel_plane_depth_gives_the_hand_computed_point() {
        let k = Intrinsics::centred(1280, 720, 762.0, 762.0).unwrap();
        let planes = view_planes(&floor_layout(), Path::new("layout.json")).unwrap();
        assert_eq!(planes[0].kind, PlaneKind::Floor);
        // OpenCV axes: y down, so the floor is y = +1.5 with its normal (0, −1, 0) up.
        assert_eq!(planes[0].plane_cam.normal, DVec3::new(0.0, -1.0, 0.0));
        assert_eq!(planes[0].plane_cam.offset, 1.5);
        let (labels, depth) = render_plane_labels_and_depth(&k, &planes);
        assert_eq!(labels.get(0, 719), Some(0));
        // Pixel (639, 700): centre (639.5, 700.5), ray y = 340.5 / 762, so z = 1.5 / that.
        let expected_z = 1.5 / (340.5 / 762.0);
        let z = depth.get(639, 700).unwrap() as f64;
        assert!((z - expected_z).abs() < 1e-5, "{z} vs {expected_z}");
        let point = k.pixel_ray(639, 700) * z;
        assert!((point.y - 1.5).abs() < 1e-5);
        assert!((point.x - (-0.5 / 762.0) * expected_z).abs() < 1e-6);
        // Above the horizon the floor is never hit: no label, no depth there.
        assert_eq!(labels.get(0, 100), None);
        assert_eq!(depth.get(0, 100), None);
    }

    #[test]
    fn overlapping_polygons_resolve_to_the_nearer_plane() {
        let k = Intrinsics::centred(1280, 720, 762.0, 762.0).unwrap();
        let mut layout = floor_layout();
        // A wall 2 m ahead (camera frame z = 2, normal −z), claiming the same pixels.
        layout.planes.push(LayoutPlane {
            id: Some(1),
            visible_mask: vec![vec![0, 1, 2, 3]],
            amodal_mask: vec![],
            normal: [0.0, 0.0, -1.0],
            offset: 2000.0,
            kind: "wall".into(),
        });
        let planes = view_planes(&layout, Path::new("layout.json")).unwrap();
        let (labels, depth) = render_plane_labels_and_depth(&k, &planes);
        // Bottom row: floor at z ≈ 1.5·762/359.5 ≈ 3.18 m is behind the wall at 2 m.
        assert_eq!(labels.get(640, 719), Some(1));
        assert_eq!(depth.get(640, 719), Some(2.0));
    }
}
