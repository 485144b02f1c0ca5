//! A view's `layout.json` computed exactly from the room's geometry: every layout face
//! clipped to the near plane, projected, clipped to the image (`amodal_mask`), minus the
//! parts of nearer faces in front of it (`visible_mask`). Coordinates are written with
//! full precision, so rasterising the masks reproduces the ray-cast labels exactly up to
//! pixels whose centres lie on a boundary.

use std::collections::HashMap;

use geo::{Area, BooleanOps, Coord, InteriorPoint, LineString, MultiPolygon, Polygon};
use glam::{DVec2, DVec3};

use super::scene::RoomGeometry;
use crate::geom::{Intrinsics, Plane, Pose, plane_depth_at};
use crate::io::structured3d::{LayoutJson, LayoutJunction, LayoutPlane};

/// Camera-frame z below which geometry is clipped away (metres).
const NEAR_M: f64 = 0.01;
/// Polygons smaller than this many square pixels are numerical slivers and dropped.
const SLIVER_PX2: f64 = 1e-3;

/// Sutherland–Hodgman clip of a polygon to the half-space `keep(p) ≥ 0`, given as a
/// signed function that is linear along edges.
fn clip<
    T: Copy + std::ops::Sub<Output = T> + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
>(
    polygon: &[T],
    side: impl Fn(T) -> f64,
) -> Vec<T> {
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (sa, sb) = (side(a), side(b));
        if sa >= 0.0 {
            out.push(a);
        }
        if (sa >= 0.0) != (sb >= 0.0) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    out
}

fn to_geo(ring: &[DVec2]) -> Polygon<f64> {
    Polygon::new(
        LineString::from(ring.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>()),
        vec![],
    )
}

fn image_rect(k: &Intrinsics) -> MultiPolygon<f64> {
    let (w, h) = (k.width as f64, k.height as f64);
    MultiPolygon::new(vec![to_geo(&[
        DVec2::ZERO,
        DVec2::new(w, 0.0),
        DVec2::new(w, h),
        DVec2::new(0.0, h),
    ])])
}

fn drop_slivers(polygons: MultiPolygon<f64>) -> MultiPolygon<f64> {
    MultiPolygon::new(
        polygons
            .0
            .into_iter()
            .filter(|p| p.unsigned_area() > SLIVER_PX2)
            .collect(),
    )
}

/// The face's projection clipped to the image, as a polygon set in pixels.
fn amodal_region(polygon_cam: &[DVec3], k: &Intrinsics) -> MultiPolygon<f64> {
    let in_front = clip(polygon_cam, |p: DVec3| p.z - NEAR_M);
    if in_front.len() < 3 {
        return MultiPolygon::new(vec![]);
    }
    let projected: Vec<DVec2> = in_front
        .iter()
        .map(|p| DVec2::new(k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy))
        .collect();
    let (w, h) = (k.width as f64, k.height as f64);
    let mut ring = projected;
    for side in [
        &(|p: DVec2| p.x) as &dyn Fn(DVec2) -> f64,
        &|p: DVec2| w - p.x,
        &|p: DVec2| p.y,
        &|p: DVec2| h - p.y,
    ] {
        ring = clip(&ring, side);
        if ring.len() < 3 {
            return MultiPolygon::new(vec![]);
        }
    }
    drop_slivers(MultiPolygon::new(vec![to_geo(&ring)]).intersection(&image_rect(k)))
}

/// Splits polygons with holes by vertical cuts until none has a hole (the dataset's
/// masks are lists of simple polygons).
fn without_holes(polygons: MultiPolygon<f64>, k: &Intrinsics, depth: usize) -> Vec<Polygon<f64>> {
    let mut out = Vec::new();
    for polygon in polygons.0 {
        let Some(hole) = polygon.interiors().first() else {
            out.push(polygon);
            continue;
        };
        let Some(cut) = Polygon::new(hole.clone(), vec![]).interior_point() else {
            out.push(polygon);
            continue;
        };
        if depth > 16 {
            out.push(polygon);
            continue;
        }
        let (h, w) = (k.height as f64 + 1.0, k.width as f64 + 1.0);
        let x = cut.x();
        for (x0, x1) in [(-1.0, x), (x, w)] {
            let half = MultiPolygon::new(vec![to_geo(&[
                DVec2::new(x0, -1.0),
                DVec2::new(x1, -1.0),
                DVec2::new(x1, h),
                DVec2::new(x0, h),
            ])]);
            let piece = drop_slivers(MultiPolygon::new(vec![polygon.clone()]).intersection(&half));
            out.extend(without_holes(piece, k, depth + 1));
        }
    }
    out
}

/// Visible and amodal regions of every layout face of `room` in a view.
pub struct FaceRegions {
    /// Per face: visible polygons (pixels), without holes.
    pub visible: Vec<Vec<Polygon<f64>>>,
    /// Per face: amodal polygons (pixels).
    pub amodal: Vec<Vec<Polygon<f64>>>,
    /// Per face: the plane in the camera frame.
    pub planes_cam: Vec<Plane>,
}

/// Computes every face's amodal and visible region in the view `cam_from_local`.
pub fn face_regions(room: &RoomGeometry, cam_from_local: &Pose, k: &Intrinsics) -> FaceRegions {
    let faces = room.face_count();
    let planes_cam: Vec<Plane> = (0..faces)
        .map(|f| room.face_plane(f).transformed(cam_from_local))
        .collect();
    let amodal: Vec<MultiPolygon<f64>> = (0..faces)
        .map(|f| {
            let polygon: Vec<DVec3> = room
                .face_polygon(f)
                .iter()
                .map(|p| cam_from_local.transform_point(*p))
                .collect();
            amodal_region(&polygon, k)
        })
        .collect();
    // A face seen from behind (camera on its negative side) is never visible.
    let front_facing: Vec<bool> = planes_cam.iter().map(|p| p.offset > 0.0).collect();
    let depth_at = |face: usize, pixel: DVec2| {
        plane_depth_at(k, &planes_cam[face], pixel.x, pixel.y).unwrap_or(f64::INFINITY)
    };
    let mut visible = Vec::with_capacity(faces);
    for f in 0..faces {
        if !front_facing[f] || amodal[f].0.is_empty() {
            visible.push(Vec::new());
            continue;
        }
        let mut region = amodal[f].clone();
        for g in (0..faces).filter(|&g| g != f && front_facing[g] && !amodal[g].0.is_empty()) {
            let overlap = drop_slivers(region.intersection(&amodal[g]));
            for component in overlap.0 {
                let Some(point) = component.interior_point() else {
                    continue;
                };
                let pixel = DVec2::new(point.x(), point.y());
                if depth_at(g, pixel) < depth_at(f, pixel) {
                    region = drop_slivers(region.difference(&MultiPolygon::new(vec![component])));
                }
            }
        }
        visible.push(without_holes(region, k, 0));
    }
    FaceRegions {
        visible,
        amodal: amodal.into_iter().map(|m| m.0).collect(),
        planes_cam,
    }
}

/// Builds the view's `layout.json`: every face of the room as a plane (ID = its 3D plane
/// id), camera frame of Structured3D (y up), offset in mm; masks as junction-index
/// polygons. `corners_cam` are the room's 3D junctions in this camera's frame with their
/// ids: a 2D junction at the projection of one gets its id, the others `null`.
pub fn layout_json(
    room: &RoomGeometry,
    regions: &FaceRegions,
    plane_ids: &[u32],
    corners_cam: &[(i64, DVec3)],
    k: &Intrinsics,
) -> LayoutJson {
    let projected_corners: Vec<(i64, DVec2)> = corners_cam
        .iter()
        .filter_map(|(id, p)| k.project(*p).map(|px| (*id, px)))
        .collect();
    let mut junctions: Vec<LayoutJunction> = Vec::new();
    let mut index_of: HashMap<(u64, u64), usize> = HashMap::new();
    let mut ring_indices = |polygon: &Polygon<f64>| -> Vec<usize> {
        let coords: &[Coord<f64>] = &polygon.exterior().0;
        let open = if coords.len() > 1 && coords[0] == coords[coords.len() - 1] {
            &coords[..coords.len() - 1]
        } else {
            coords
        };
        open.iter()
            .map(|c| {
                *index_of
                    .entry((c.x.to_bits(), c.y.to_bits()))
                    .or_insert_with(|| {
                        let pixel = DVec2::new(c.x, c.y);
                        let id = projected_corners
                            .iter()
                            .find(|(_, p)| p.distance(pixel) < 1e-4)
                            .map(|(id, _)| *id);
                        junctions.push(LayoutJunction {
                            id,
                            coordinate: [c.x, c.y],
                            isvisible: true,
                        });
                        junctions.len() - 1
                    })
            })
            .collect()
    };
    let mut planes = Vec::with_capacity(room.face_count());
    for face in 0..room.face_count() {
        let visible_mask: Vec<Vec<usize>> = regions.visible[face]
            .iter()
            .map(&mut ring_indices)
            .collect();
        let amodal_mask: Vec<Vec<usize>> =
            regions.amodal[face].iter().map(&mut ring_indices).collect();
        let plane = regions.planes_cam[face];
        let kind = match face {
            0 => "floor",
            1 => "ceiling",
            _ => "wall",
        };
        planes.push(LayoutPlane {
            id: plane_ids.get(face).copied(),
            visible_mask,
            amodal_mask,
            // OpenCV (y down) to Structured3D camera axes (y up); metres to mm.
            normal: [plane.normal.x, -plane.normal.y, plane.normal.z],
            offset: plane.offset * 1000.0,
            kind: kind.to_string(),
        });
    }
    LayoutJson { junctions, planes }
}
