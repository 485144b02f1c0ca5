//! Colours shared by every view (2D and 3D), so a wall cluster has one colour everywhere,
//! and the CPU-side vertex data of the 3D views.

use std::collections::BTreeMap;

use glam::{DVec3, Vec3};

use super::gpu::{LineVertex, Palette, PointVertex};
use crate::model::{
    AlignedScene, Clusters, Layout, PlaneKind, RegionRef, RoomInput, ViewDetections,
};

/// sRGB colour of the floor.
pub const FLOOR_RGB: [u8; 3] = [176, 122, 74];
/// sRGB colour of the ceiling.
pub const CEILING_RGB: [u8; 3] = [120, 170, 230];
/// sRGB colour of a region not used as a plane (rejected, not a wall, unlabelled).
pub const UNUSED_RGB: [u8; 3] = [110, 110, 110];
/// sRGB colour of selected walls.
pub const SELECTED_RGB: [u8; 3] = [255, 255, 255];

/// The colour of wall cluster `id` (golden-ratio hues, fully saturated, bright).
pub fn cluster_rgb(id: usize) -> [u8; 3] {
    let hue = (id as f64 * 0.618_033_988_75 + 0.08).fract();
    hsv_rgb(hue, 0.75, 0.95)
}

/// The colour of view `index`.
pub fn view_rgb(index: usize) -> [u8; 3] {
    let hue = (index as f64 * 0.381_966 + 0.55).fract();
    hsv_rgb(hue, 0.6, 0.9)
}

fn hsv_rgb(h: f64, s: f64, v: f64) -> [u8; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match i as i32 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [r, g, b].map(|c| (c * 255.0).round() as u8)
}

/// What a view region currently is, after g1, g2 and the edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RegionRole {
    /// Part of the fused floor.
    Floor,
    /// Part of the fused ceiling.
    Ceiling,
    /// A wall segment of this cluster.
    Wall(usize),
    /// Not used (rejected by g1, marked not a wall, or never fitted).
    Unused,
}

/// Every region's role, from the clusters.
pub fn region_roles(clusters: &Clusters) -> BTreeMap<RegionRef, RegionRole> {
    let mut roles = BTreeMap::new();
    for r in &clusters.floor_members {
        roles.insert(*r, RegionRole::Floor);
    }
    for r in &clusters.ceiling_members {
        roles.insert(*r, RegionRole::Ceiling);
    }
    for s in &clusters.segments {
        roles.insert(s.region, RegionRole::Wall(s.cluster));
    }
    roles
}

/// The colour of a region with `role`; `selected` clusters are drawn in
/// [`SELECTED_RGB`].
pub fn role_rgb(role: RegionRole, selected: &[usize]) -> [u8; 3] {
    match role {
        RegionRole::Floor => FLOOR_RGB,
        RegionRole::Ceiling => CEILING_RGB,
        RegionRole::Wall(c) if selected.contains(&c) => SELECTED_RGB,
        RegionRole::Wall(c) => cluster_rgb(c),
        RegionRole::Unused => UNUSED_RGB,
    }
}

/// Plane slots: every detected region of every view gets one index into the palette;
/// slot 0 is "no region".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Slots {
    /// Regions in slot order (slot = index + 1), sorted.
    pub regions: Vec<RegionRef>,
}

impl Slots {
    /// The slots of these detections (view-major, region order).
    pub fn new(detections: &[ViewDetections]) -> Self {
        Slots {
            regions: detections
                .iter()
                .enumerate()
                .flat_map(|(view, d)| {
                    (0..d.regions.len()).map(move |region| RegionRef { view, region })
                })
                .collect(),
        }
    }

    /// The slot of `region` (0 when it has none; the last slot past `u16::MAX`).
    pub fn slot(&self, region: RegionRef) -> u16 {
        self.regions
            .binary_search(&region)
            .map(|i| u16::try_from(i + 1).unwrap_or(u16::MAX))
            .unwrap_or(0)
    }

    /// The palette colouring each slot by its region's role.
    pub fn palette(
        &self,
        roles: &BTreeMap<RegionRef, RegionRole>,
        selected: &[usize],
        views: usize,
    ) -> Palette {
        let linear = |c: [u8; 3]| {
            [
                c[0] as f32 / 255.0,
                c[1] as f32 / 255.0,
                c[2] as f32 / 255.0,
                1.0,
            ]
        };
        let mut slot_colors = vec![linear(UNUSED_RGB)];
        slot_colors.extend(self.regions.iter().map(|r| {
            linear(role_rgb(
                roles.get(r).copied().unwrap_or(RegionRole::Unused),
                selected,
            ))
        }));
        Palette {
            view_colors: (0..views).map(|v| linear(view_rgb(v))).collect(),
            slot_colors,
        }
    }
}

/// The fused pointmap as splats: every finite point of every view (the confidence
/// threshold is applied on the GPU), coloured from its photo, with its view and the
/// [`Slots`] slot of the region its pixel lies in.
pub fn scene_points(
    room: &RoomInput,
    scene: &AlignedScene,
    detections: &[ViewDetections],
    slots: &Slots,
) -> Vec<PointVertex> {
    let mut out = Vec::new();
    let geometries = room.network_geometries().ok();
    for (view, points) in scene.points_world.iter().enumerate() {
        let mut slot_of = vec![0u16; points.len()];
        if let Some(d) = detections.get(view)
            && d.width == points.width
            && d.height == points.height
        {
            for (region, r) in d.regions.iter().enumerate() {
                let slot = slots.slot(RegionRef { view, region });
                for &p in &r.pixels {
                    if let Some(s) = slot_of.get_mut(p as usize) {
                        *s = slot;
                    }
                }
            }
        }
        let photo = room.views.get(view).map(|v| &v.image);
        let geometry = geometries.as_ref().and_then(|g| g.get(view).copied());
        for (i, p) in points.points.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                continue;
            }
            let [r, g, b] = match (photo, &geometry) {
                (Some(photo), Some(geometry)) => {
                    geometry.photo_color(photo, i as u32 % points.width, i as u32 / points.width)
                }
                _ => [200, 200, 200],
            };
            out.push(PointVertex {
                position: *p,
                color: [r, g, b, 255],
                view_slot: [u16::try_from(view).unwrap_or(u16::MAX), slot_of[i]],
                confidence: points.confidence[i],
            });
        }
    }
    out
}

fn vertex(p: DVec3, rgb: [u8; 3]) -> LineVertex {
    LineVertex {
        position: p.as_vec3().to_array(),
        color: [rgb[0], rgb[1], rgb[2], 255],
    }
}

/// Camera frusta (a pyramid per view, `depth` scene units deep), in each view's colour.
pub fn frustum_lines(scene: &AlignedScene, depth: f64) -> Vec<LineVertex> {
    let mut out = Vec::new();
    for (view, (pose, k)) in scene
        .world_from_cam
        .iter()
        .zip(&scene.intrinsics)
        .enumerate()
    {
        let rgb = view_rgb(view);
        let corners = [
            (0.0, 0.0),
            (k.width as f64, 0.0),
            (k.width as f64, k.height as f64),
            (0.0, k.height as f64),
        ]
        .map(|(u, v)| pose.transform_point(k.ray(u, v) / k.ray(u, v).z * depth));
        let centre = pose.translation;
        for i in 0..4 {
            out.push(vertex(centre, rgb));
            out.push(vertex(corners[i], rgb));
            out.push(vertex(corners[i], rgb));
            out.push(vertex(corners[(i + 1) % 4], rgb));
        }
    }
    out
}

/// The layout as lines: every plane's outline in its colour (selected walls white), the
/// 3D lines where planes meet in black-on-white, and a small cross at each junction.
pub fn layout_lines(layout: &Layout, selected: &[usize], cross: f64) -> Vec<LineVertex> {
    let mut out = Vec::new();
    for plane in &layout.planes {
        let rgb = match (plane.kind, plane.wall) {
            (PlaneKind::Floor, _) => FLOOR_RGB,
            (PlaneKind::Ceiling, _) => CEILING_RGB,
            (PlaneKind::Wall, Some(w)) => role_rgb(RegionRole::Wall(w.cluster), selected),
            (PlaneKind::Wall, None) => UNUSED_RGB,
        };
        let n = plane.polygon.len();
        // Walls' outlines shrink a little towards their centre so neighbours stay apart.
        let centre = plane.polygon.iter().copied().sum::<DVec3>() / n.max(1) as f64;
        for i in 0..n {
            let a = plane.polygon[i];
            let b = plane.polygon[(i + 1) % n];
            out.push(vertex(a + (centre - a) * 0.01, rgb));
            out.push(vertex(b + (centre - b) * 0.01, rgb));
        }
    }
    for line in &layout.lines {
        out.push(vertex(line.endpoints[0], [250, 250, 250]));
        out.push(vertex(line.endpoints[1], [250, 250, 250]));
    }
    for j in &layout.junctions {
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            out.push(vertex(j.point - axis * cross, [255, 60, 60]));
            out.push(vertex(j.point + axis * cross, [255, 60, 60]));
        }
    }
    out
}

/// Colour of the layout's doors, windows and plain openings in the 3D wireframe.
pub const OPENING_RGB: [u8; 3] = [255, 200, 90];
/// Colour of the annotated (ground-truth) openings in every panel.
pub const TRUTH_OPENING_RGB: [u8; 3] = [120, 255, 160];

/// The layout's openings as the outlines of their four corners (world frame) in
/// [`OPENING_RGB`], and the annotated ones `truth` (world frame of the run) in
/// [`TRUTH_OPENING_RGB`].
pub fn opening_lines(
    layout: &Layout,
    truth: &[(crate::model::OpeningKind, [DVec3; 4])],
) -> Vec<LineVertex> {
    let mut out = Vec::new();
    let outlines = layout
        .openings
        .iter()
        .map(|o| (o.corners, OPENING_RGB))
        .chain(truth.iter().map(|(_, c)| (*c, TRUTH_OPENING_RGB)));
    for (corners, rgb) in outlines {
        for i in 0..4 {
            out.push(vertex(corners[i], rgb));
            out.push(vertex(corners[(i + 1) % 4], rgb));
        }
    }
    out
}

/// Colour of the layouts of a capture's rooms other than the one being edited.
pub const OTHER_ROOM_RGB: [u8; 3] = [140, 140, 150];

/// The wireframe of a room other than the one being edited (a capture of several rooms):
/// its planes' outlines and its lines, in [`OTHER_ROOM_RGB`].
pub fn other_room_lines(layout: &Layout) -> Vec<LineVertex> {
    let mut out = Vec::new();
    for plane in &layout.planes {
        let n = plane.polygon.len();
        for i in 0..n {
            out.push(vertex(plane.polygon[i], OTHER_ROOM_RGB));
            out.push(vertex(plane.polygon[(i + 1) % n], OTHER_ROOM_RGB));
        }
    }
    for line in &layout.lines {
        out.push(vertex(line.endpoints[0], OTHER_ROOM_RGB));
        out.push(vertex(line.endpoints[1], OTHER_ROOM_RGB));
    }
    out
}

/// The box holding the confident points (min, max), or `None` when there are none.
pub fn bounds(points: &[PointVertex], min_confidence: f32) -> Option<(Vec3, Vec3)> {
    let mut iter = points
        .iter()
        .filter(|p| p.confidence >= min_confidence)
        .map(|p| Vec3::from_array(p.position));
    let first = iter.next()?;
    Some(iter.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}
