//! Binary glTF 2.0 (`layout.glb`) of a layout, for viewers that take glTF (Blender,
//! three.js, model-viewer): one node per plane holding its triangulated polygon with its
//! doors and windows cut out ([`plane_face`]; a material per kind, double-sided), and one node with the 3D lines as a `LINES`
//! primitive; one node per photo's camera (a glTF perspective camera, named after the
//! photo); and, when asked, the fused points as a `POINTS` primitive with their colours.
//! Vertices are in the world frame (metres or the run's unit); the root node's matrix is
//! `layout_from_world`, so the scene shows with y up as glTF expects. glTF cameras look
//! along their −z with +y up (OpenGL axes): a camera node's matrix is `world_from_cam ·
//! diag(1, −1, −1, 1)`. A layout with nothing to draw is a valid file with an empty scene.

use geo::{BooleanOps, Coord, LineString, MultiPolygon, Polygon, TriangulateEarcut};
use glam::DVec3;
use serde_json::{Value, json};

use crate::geom::{Intrinsics, Pose};
use crate::model::{Layout, LayoutPlane, PlaneKind};
use crate::{Error, Result};

const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Two unit vectors spanning the plane of unit normal `normal`, with it a right-handed
/// frame (`u × v = normal`).
fn plane_basis(normal: DVec3) -> (DVec3, DVec3) {
    let helper = if normal.x.abs() < 0.9 {
        DVec3::X
    } else {
        DVec3::Y
    };
    let u = normal.cross(helper).normalize();
    (u, normal.cross(u))
}

/// Triangles of a planar polygon (indices into `polygon`), by ear cutting in the plane's
/// own 2D basis, each wound counter-clockwise seen from where `normal` points.
pub fn triangulate_planar(polygon: &[DVec3], normal: DVec3) -> Vec<[u32; 3]> {
    if polygon.len() < 3 {
        return Vec::new();
    }
    let (u, v) = plane_basis(normal);
    let ring: Vec<Coord<f64>> = polygon
        .iter()
        .map(|p| Coord {
            x: p.dot(u),
            y: p.dot(v),
        })
        .collect();
    let raw = Polygon::new(LineString::new(ring), Vec::new()).earcut_triangles_raw();
    // The ring earcut sees is closed: its last vertex repeats the first.
    let n = polygon.len();
    raw.triangle_indices
        .chunks_exact(3)
        .filter(|t| t.iter().all(|&i| i <= n))
        .map(|t| [t[0] % n, t[1] % n, t[2] % n].map(|i| i as u32))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .map(|[a, b, c]| {
            // Wound counter-clockwise seen from the side `normal` points to.
            let [pa, pb, pc] = [a, b, c].map(|i| polygon[i as usize]);
            if (pb - pa).cross(pc - pa).dot(normal) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect()
}

/// A plane's face as the mesh exports give it: its polygon with the layout's openings in
/// it (doors, windows, plain openings) cut out, as world vertices and triangles wound
/// counter-clockwise seen from where the plane's normal points. A plane with no opening
/// is its polygon's own vertices and [`triangulate_planar`]'s triangles.
pub fn plane_face(layout: &Layout, plane: &LayoutPlane) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let openings: Vec<&[DVec3; 4]> = layout
        .openings
        .iter()
        .filter(|o| o.plane == plane.id)
        .map(|o| &o.corners)
        .collect();
    let normal = plane.plane.normal;
    if openings.is_empty() || plane.polygon.len() < 3 {
        return (
            plane.polygon.clone(),
            triangulate_planar(&plane.polygon, normal),
        );
    }
    let (u, v) = plane_basis(normal);
    let level = plane.polygon[0].dot(normal);
    let flat = |points: &[DVec3]| -> Polygon<f64> {
        let ring: Vec<Coord<f64>> = points
            .iter()
            .map(|p| Coord {
                x: p.dot(u),
                y: p.dot(v),
            })
            .collect();
        Polygon::new(LineString::new(ring), Vec::new())
    };
    let holes = MultiPolygon::new(openings.iter().map(|c| flat(&c[..])).collect());
    let face = flat(&plane.polygon).difference(&holes);
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for part in &face {
        let raw = part.earcut_triangles_raw();
        let base = vertices.len() as u32;
        vertices.extend(
            raw.vertices
                .chunks_exact(2)
                .map(|xy| u * xy[0] + v * xy[1] + normal * level),
        );
        for t in raw.triangle_indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| base + i as u32);
            let [pa, pb, pc] = [a, b, c].map(|i| vertices[i as usize]);
            let twice_area = (pb - pa).cross(pc - pa);
            if twice_area.length() <= 1e-12 {
                continue;
            }
            triangles.push(if twice_area.dot(normal) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            });
        }
    }
    (vertices, triangles)
}

struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn align(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// Adds positions; returns the accessor index.
    fn positions(&mut self, points: &[DVec3]) -> usize {
        self.align();
        let offset = self.bin.len();
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for p in points {
            let a = p.as_vec3().to_array();
            for k in 0..3 {
                min[k] = min[k].min(a[k]);
                max[k] = max[k].max(a[k]);
                self.bin.extend_from_slice(&a[k].to_le_bytes());
            }
        }
        self.views.push(json!({"buffer": 0, "byteOffset": offset,
            "byteLength": points.len() * 12, "target": ARRAY_BUFFER}));
        self.accessors.push(
            json!({"bufferView": self.views.len() - 1, "componentType": FLOAT,
            "count": points.len(), "type": "VEC3", "min": min, "max": max}),
        );
        self.accessors.len() - 1
    }

    /// Adds vertex indices; returns the accessor index.
    fn indices(&mut self, indices: &[u32]) -> usize {
        self.align();
        let offset = self.bin.len();
        for i in indices {
            self.bin.extend_from_slice(&i.to_le_bytes());
        }
        self.views.push(json!({"buffer": 0, "byteOffset": offset,
            "byteLength": indices.len() * 4, "target": ELEMENT_ARRAY_BUFFER}));
        self.accessors
            .push(json!({"bufferView": self.views.len() - 1,
            "componentType": UNSIGNED_INT, "count": indices.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

fn material_index(kind: PlaneKind) -> usize {
    match kind {
        PlaneKind::Floor => 0,
        PlaneKind::Ceiling => 1,
        PlaneKind::Wall => 2,
    }
}

/// A photo's camera as `layout.glb` holds it: its name, its photo-resolution
/// intrinsics and `world_from_cam` (OpenCV axes).
pub type GlbCamera<'a> = (&'a str, Intrinsics, Pose);

/// The `.glb` bytes of `layout` alone.
pub fn layout_glb(layout: &Layout) -> Result<Vec<u8>> {
    layout_glb_with(layout, &[], &[])
}

/// The `.glb` bytes of `layout`, with `cameras` as glTF cameras and `points` (world
/// positions and colours) as one `POINTS` primitive (none when empty).
pub fn layout_glb_with(
    layout: &Layout,
    cameras: &[GlbCamera],
    points: &[(DVec3, [u8; 3])],
) -> Result<Vec<u8>> {
    let mut b = Builder {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    for plane in &layout.planes {
        let (vertices, triangles) = plane_face(layout, plane);
        if triangles.is_empty() {
            continue;
        }
        let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
        let position = b.positions(&vertices);
        let normals = vec![plane.plane.normal; vertices.len()];
        let normal = b.positions(&normals);
        let indices = b.indices(&flat);
        meshes.push(
            json!({"name": format!("plane_{}_{}", plane.id, plane.kind.name()),
            "primitives": [{"attributes": {"POSITION": position, "NORMAL": normal},
                "indices": indices, "material": material_index(plane.kind), "mode": 4}]}),
        );
        nodes.push(
            json!({"name": format!("plane_{}_{}", plane.id, plane.kind.name()),
            "mesh": meshes.len() - 1}),
        );
    }
    if !layout.lines.is_empty() {
        let ends: Vec<DVec3> = layout.lines.iter().flat_map(|l| l.endpoints).collect();
        let position = b.positions(&ends);
        meshes.push(json!({"name": "lines",
            "primitives": [{"attributes": {"POSITION": position}, "material": 3, "mode": 1}]}));
        nodes.push(json!({"name": "lines", "mesh": meshes.len() - 1}));
    }
    if !points.is_empty() {
        let positions: Vec<DVec3> = points.iter().map(|(p, _)| *p).collect();
        let position = b.positions(&positions);
        let colours: Vec<DVec3> = points
            .iter()
            .map(|(_, c)| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) / 255.0)
            .collect();
        let colour = b.positions(&colours);
        meshes.push(json!({"name": "fused points",
            "primitives": [{"attributes": {"POSITION": position, "COLOR_0": colour},
                "material": 4, "mode": 0}]}));
        nodes.push(json!({"name": "fused points", "mesh": meshes.len() - 1}));
    }
    let mut glb_cameras = Vec::new();
    for (name, k, world_from_cam) in cameras {
        let r = world_from_cam.rotation;
        let gl = Pose::new(
            glam::DMat3::from_cols(r.x_axis, -r.y_axis, -r.z_axis),
            world_from_cam.translation,
        );
        glb_cameras.push(json!({"name": name, "type": "perspective", "perspective": {
            "yfov": 2.0 * (k.height as f64 / 2.0 / k.fy).atan(),
            "aspectRatio": k.width as f64 / k.height as f64, "znear": 0.01}}));
        nodes.push(
            json!({"name": format!("camera {name}"), "camera": glb_cameras.len() - 1,
            "matrix": column_major(&gl)}),
        );
    }
    b.align();
    let children: Vec<usize> = (1..=nodes.len()).collect();
    let mut root = json!({"name": "layout (world frame, root maps world to the y-up layout frame)",
        "matrix": column_major(&layout.world_from_layout.inverse())});
    if !children.is_empty() {
        root["children"] = json!(children);
    }
    let mut all_nodes = vec![root];
    all_nodes.extend(nodes);
    let material = |name: &str, rgba: [f64; 4]| {
        json!({"name": name, "doubleSided": true,
            "pbrMetallicRoughness": {"baseColorFactor": rgba, "metallicFactor": 0.0, "roughnessFactor": 0.9}})
    };
    let mut document = json!({
        "asset": {"version": "2.0", "generator": concat!("roomlayout ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": all_nodes,
    });
    // glTF forbids empty arrays and empty buffers: each is written only when it has items.
    if !meshes.is_empty() {
        document["meshes"] = json!(meshes);
        document["materials"] = json!([
            material("floor", [0.55, 0.45, 0.35, 1.0]),
            material("ceiling", [0.9, 0.9, 0.85, 1.0]),
            material("wall", [0.75, 0.8, 0.9, 1.0]),
            material("line", [0.1, 0.1, 0.1, 1.0]),
            material("point", [1.0, 1.0, 1.0, 1.0]),
        ]);
    }
    if !glb_cameras.is_empty() {
        document["cameras"] = json!(glb_cameras);
    }
    if !b.bin.is_empty() {
        document["buffers"] = json!([{"byteLength": b.bin.len()}]);
        document["bufferViews"] = json!(b.views);
        document["accessors"] = json!(b.accessors);
    }
    let mut json_bytes =
        serde_json::to_vec(&document).map_err(|e| Error::Invalid(format!("glTF export: {e}")))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let bin_chunk = if b.bin.is_empty() { 0 } else { 8 + b.bin.len() };
    let total = 12 + 8 + json_bytes.len() + bin_chunk;
    let total = u32::try_from(total)
        .map_err(|_| Error::Invalid("glTF export: the layout exceeds 4 GiB".into()))?;
    let mut out = Vec::with_capacity(total as usize);
    for word in [GLB_MAGIC, 2, total, json_bytes.len() as u32, CHUNK_JSON] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(&json_bytes);
    if !b.bin.is_empty() {
        for word in [b.bin.len() as u32, CHUNK_BIN] {
            out.extend_from_slice(&word.to_le_bytes());
        }
        out.extend_from_slice(&b.bin);
    }
    Ok(out)
}

/// A transform as glTF's column-major 16 numbers.
fn column_major(pose: &Pose) -> Vec<f64> {
    let rows = pose.to_rows();
    (0..16).map(|i| rows[i % 4][i / 4]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shaped_floor_triangulates_into_its_area() {
        // An L of area 3 in the plane y = 0.
        let l = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .map(|(x, z)| DVec3::new(x, 0.0, z));
        let triangles = triangulate_planar(&l, DVec3::Y);
        assert_eq!(triangles.len(), 4);
        let area: f64 = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| l[i as usize]);
                (b - a).cross(c - a).length() / 2.0
            })
            .sum();
        assert!((area - 3.0).abs() < 1e-12, "area {area}");
    }

    /// A 4 × 2.5 wall with a door from the floor (0.9 × 2.0) and a window (1.0 × 1.2):
    /// its face is the wall's area less theirs, none of its triangles inside either, in
    /// the OBJ and the GLB alike; the floor is untouched.
    #[test]
    fn doors_and_windows_are_cut_out_of_their_wall_face() {
        use crate::model::{LayoutOpening, Opening, OpeningKind, RegionRef, WallRef};
        let walls = [[glam::DVec2::new(0.0, 0.0), glam::DVec2::new(4.0, 0.0)]];
        let mut layout = crate::model::test_rooms::walls_layout(&walls, Some(1.0));
        let at = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        layout.planes[0].polygon = vec![at(0.0, 0.0), at(4.0, 0.0), at(4.0, 2.5), at(0.0, 2.5)];
        let wall = WallRef::Region(RegionRef { view: 0, region: 0 });
        let opening = |id, kind, (x0, x1): (f64, f64), (y0, y1): (f64, f64)| LayoutOpening {
            opening: Opening {
                id,
                wall,
                kind,
                along: [x0, x1],
                sill: y0,
                head: y1,
                swing: None,
            },
            plane: 0,
            corners: [at(x0, y0), at(x1, y0), at(x1, y1), at(x0, y1)],
        };
        layout.openings = vec![
            opening(1, OpeningKind::Door, (0.5, 1.4), (0.0, 2.0)),
            opening(2, OpeningKind::Window, (2.2, 3.2), (0.9, 2.1)),
        ];
        let (vertices, triangles) = plane_face(&layout, &layout.planes[0]);
        let area_of = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            (b - a).cross(c - a).length() / 2.0
        };
        let area: f64 = triangles.iter().map(area_of).sum();
        assert!((area - (10.0 - 1.8 - 1.2)).abs() < 1e-9, "area {area}");
        for t in &triangles {
            let centre = t.map(|i| vertices[i as usize]).iter().sum::<DVec3>() / 3.0;
            let inside = |(x0, x1): (f64, f64), (y0, y1): (f64, f64)| {
                centre.x > x0 && centre.x < x1 && centre.y > y0 && centre.y < y1
            };
            assert!(!inside((0.5, 1.4), (0.0, 2.0)) && !inside((2.2, 3.2), (0.9, 2.1)));
            // Wound as the plane's normal faces.
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            assert!((b - a).cross(c - a).dot(layout.planes[0].plane.normal) > 0.0);
        }
        // The OBJ writes those triangles.
        let obj = crate::io::export::layout_obj(&layout);
        assert_eq!(
            obj.lines().filter(|l| l.starts_with("f ")).count(),
            triangles.len()
        );
        assert_eq!(
            obj.lines().filter(|l| l.starts_with("v ")).count(),
            vertices.len()
        );
        // The GLB's one mesh indexes as many triangles.
        let glb = layout_glb(&layout).unwrap();
        let json_length = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let document: Value = serde_json::from_slice(&glb[20..20 + json_length]).unwrap();
        let indices = document["meshes"][0]["primitives"][0]["indices"]
            .as_u64()
            .unwrap();
        let count = document["accessors"][indices as usize]["count"]
            .as_u64()
            .unwrap();
        assert_eq!(count as usize, 3 * triangles.len());
    }
}
