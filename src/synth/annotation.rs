//! A synthetic room's `annotation_3d.json`: its junctions, lines and planes (floor,
//! ceiling, walls) in Structured3D's form with their incidence matrices, one `semantics`
//! entry for the room, and one for each door and window with the face it is.

use glam::DVec3;
use serde_json::json;

use super::FirstIds;
use super::scene::{DecalKind, RoomGeometry};
use crate::geom::Pose;
use crate::io::structured3d::{Annotation3d, AnnotationPlane, Junction3d, Line3dRecord, Semantic};

/// The first plane, junction and line id of a room's doors and windows in its annotation
/// (past every room's own ids).
const OPENING_ID_BASE: u32 = 1_000_000;
/// The first `semantics` id of a room's doors and windows.
const OPENING_SEMANTIC_BASE: u32 = 2_000_000;

/// The annotation of `room` (placed by `world_from_local`), its ids from `first`, and its
/// corners' junction ids with their local positions.
pub(super) fn annotation(
    room: &RoomGeometry,
    world_from_local: &Pose,
    room_id: i64,
    room_type: &str,
    first: FirstIds,
) -> (Annotation3d, Vec<(i64, DVec3)>) {
    let n = room.footprint.len();
    let mm = |p: DVec3| (world_from_local.transform_point(p) * 1000.0).to_array();
    let corner = |i: usize, top: bool| {
        let p = room.footprint[i % n];
        DVec3::new(p.x, p.y, if top { room.height_m } else { 0.0 })
    };
    let mut junctions = Vec::with_capacity(2 * n);
    let mut corners_local = Vec::with_capacity(2 * n);
    for i in 0..n {
        for top in [false, true] {
            let id = first.junction + (2 * i + top as usize) as u32;
            junctions.push(Junction3d {
                id,
                coordinate: mm(corner(i, top)),
            });
            corners_local.push((id as i64, corner(i, top)));
        }
    }
    // Lines: per corner i, the floor edge i→i+1, the ceiling edge i→i+1, the vertical at i.
    let mut lines = Vec::with_capacity(3 * n);
    let mut line_junctions = Vec::with_capacity(3 * n);
    let mut line_planes: Vec<[usize; 2]> = Vec::with_capacity(3 * n);
    for i in 0..n {
        let edge = (corner(i + 1, false) - corner(i, false)).normalize();
        let direction = world_from_local.transform_vector(edge).to_array();
        lines.push(Line3dRecord {
            id: first.line + (3 * i) as u32,
            point: mm(corner(i, false)),
            direction,
        });
        line_junctions.push([2 * i, 2 * ((i + 1) % n)]);
        line_planes.push([0, 2 + i]);
        lines.push(Line3dRecord {
            id: first.line + (3 * i + 1) as u32,
            point: mm(corner(i, true)),
            direction,
        });
        line_junctions.push([2 * i + 1, 2 * ((i + 1) % n) + 1]);
        line_planes.push([1, 2 + i]);
        lines.push(Line3dRecord {
            id: first.line + (3 * i + 2) as u32,
            point: mm(corner(i, false)),
            direction: world_from_local.transform_vector(DVec3::Z).to_array(),
        });
        line_junctions.push([2 * i, 2 * i + 1]);
        line_planes.push([2 + (i + n - 1) % n, 2 + i]);
    }
    let planes: Vec<AnnotationPlane> = (0..room.face_count())
        .map(|face| {
            let plane = room.face_plane(face).transformed(world_from_local);
            AnnotationPlane {
                id: first.plane + face as u32,
                kind: match face {
                    0 => "floor",
                    1 => "ceiling",
                    _ => "wall",
                }
                .into(),
                normal: plane.normal.to_array(),
                offset: plane.offset * 1000.0,
            }
        })
        .collect();
    let plane_ids: Vec<u32> = planes.iter().map(|p| p.id).collect();
    // Doors and windows: each one face in its wall's plane (a rectangle of 4 junctions and
    // 4 lines) and a `semantics` entry naming it, as Structured3D lists openings. Their
    // ids sit apart from the rooms' (a flat's rooms number theirs one after another).
    let mut planes = planes;
    let mut opening_semantics = Vec::new();
    let walls_face = 2;
    for (k, decal) in room
        .decals
        .iter()
        .filter(|d| matches!(d.kind, DecalKind::Door | DecalKind::Window))
        .enumerate()
    {
        let face = walls_face + decal.wall;
        let base = OPENING_ID_BASE + 64 * first.plane + 4 * k as u32;
        let plane_index = planes.len();
        let plane = room.face_plane(face).transformed(world_from_local);
        planes.push(AnnotationPlane {
            id: OPENING_ID_BASE + 16 * first.plane + k as u32,
            kind: "wall".into(),
            normal: plane.normal.to_array(),
            offset: plane.offset * 1000.0,
        });
        let wall = room.walls[decal.wall];
        let along = (wall.b - wall.a).normalize();
        let at = |s: f64, z: f64| {
            let p = wall.a + along * s;
            DVec3::new(p.x, p.y, z)
        };
        let corners = [
            at(decal.along_m.0, decal.height_m.0),
            at(decal.along_m.1, decal.height_m.0),
            at(decal.along_m.1, decal.height_m.1),
            at(decal.along_m.0, decal.height_m.1),
        ];
        let first_junction = junctions.len();
        for (c, corner) in corners.iter().enumerate() {
            junctions.push(Junction3d {
                id: base + c as u32,
                coordinate: mm(*corner),
            });
        }
        for e in 0..4 {
            let (a, b) = (corners[e], corners[(e + 1) % 4]);
            lines.push(Line3dRecord {
                id: base + e as u32,
                point: mm(a),
                direction: world_from_local
                    .transform_vector((b - a).normalize())
                    .to_array(),
            });
            line_junctions.push([first_junction + e, first_junction + (e + 1) % 4]);
            // Its own plane only: the opening's lines are not the room's.
            line_planes.push([plane_index, plane_index]);
        }
        opening_semantics.push(Semantic {
            id: i64::from(OPENING_SEMANTIC_BASE + 16 * first.plane + k as u32),
            kind: match decal.kind {
                DecalKind::Door => "door",
                _ => "window",
            }
            .into(),
            plane_ids: vec![OPENING_ID_BASE + 16 * first.plane + k as u32],
        });
    }
    let plane_line: Vec<Vec<u8>> = (0..planes.len())
        .map(|p| line_planes.iter().map(|lp| lp.contains(&p) as u8).collect())
        .collect();
    let line_junction: Vec<Vec<u8>> = line_junctions
        .iter()
        .map(|lj| {
            (0..junctions.len())
                .map(|j| lj.contains(&j) as u8)
                .collect()
        })
        .collect();
    let annotation = Annotation3d {
        junctions,
        lines,
        planes,
        semantics: std::iter::once(Semantic {
            id: room_id,
            kind: room_type.into(),
            plane_ids: plane_ids.clone(),
        })
        .chain(opening_semantics)
        .collect(),
        plane_line_matrix: json!(plane_line),
        line_junction_matrix: json!(line_junction),
        cuboids: json!([]),
        manhattan: json!([{ "ID": 0, "planeID": plane_ids }]),
    };
    (annotation, corners_local)
}
