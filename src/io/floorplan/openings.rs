//! The floor plans' doors, windows and plain openings: where they are on the plan, the
//! walls' pieces between them, and their SVG symbols (the DXF's are drawn with the walls,
//! in [`super::floorplan_dxf`]).

use glam::DVec2;

use crate::model::{Layout, PlaneKind};

/// Distance of a window's two lines from the wall's line, as a share of the window's
/// width, at most [`WINDOW_HALF_DEPTH_MAX`] (plan unit).
const WINDOW_HALF_DEPTH: f64 = 0.05;
/// The most a window's lines lie from the wall's line (plan unit).
pub(super) const WINDOW_HALF_DEPTH_MAX: f64 = 0.06;

/// An opening of the plan, seen from above (layout x-z, scaled as the plan).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOpening {
    /// Its id.
    pub id: usize,
    /// Door, window or plain opening.
    pub kind: crate::model::OpeningKind,
    /// Its index in [`plan_walls`]' list (the wall it is in).
    pub wall: usize,
    /// Its side nearer the wall's end 0.
    pub from: DVec2,
    /// Its other side.
    pub to: DVec2,
    /// Unit normal of the wall into the room.
    pub inward: DVec2,
    /// A door's hinge (one of `from`, `to`) and the end of its open leaf.
    pub leaf: Option<(DVec2, DVec2)>,
}

/// The openings of `layout` on the walls of [`super::plan_walls`], scaled the same way.
pub fn plan_openings(layout: &Layout) -> Vec<PlanOpening> {
    plan_openings_scaled(layout, layout.metres_per_unit.unwrap_or(1.0))
}

/// The openings of `layout` with plan coordinates `factor` times the layout's x-z (1: the
/// layout's own unit, as the window's bird's-eye plan draws it).
pub fn plan_openings_scaled(layout: &Layout, factor: f64) -> Vec<PlanOpening> {
    let layout_from_world = layout.world_from_layout.inverse();
    let wall_planes: Vec<usize> = layout
        .wall_order
        .iter()
        .copied()
        .filter(|&i| {
            layout
                .planes
                .get(i)
                .is_some_and(|p| p.kind == PlaneKind::Wall && p.wall.is_some())
        })
        .collect();
    layout
        .openings
        .iter()
        .filter_map(|o| {
            let wall = wall_planes.iter().position(|&i| i == o.plane)?;
            let plane = layout.planes.get(o.plane)?;
            let g = plane.wall?;
            let normal = DVec2::new(-g.direction.y, g.direction.x);
            let at =
                |along: f64| (g.direction * (g.extent.0 + along) + normal * g.position) * factor;
            let (from, to) = (at(o.opening.along[0]), at(o.opening.along[1]));
            let n = layout_from_world.transform_vector(plane.plane.normal);
            let inward = DVec2::new(n.x, n.z).try_normalize().unwrap_or(normal);
            let leaf = o.opening.swing.map(|swing| {
                let hinge = if swing.hinge_at_end_1 { to } else { from };
                let side = if swing.into_room { inward } else { -inward };
                (hinge, hinge + side * from.distance(to))
            });
            Some(PlanOpening {
                id: o.opening.id,
                kind: o.opening.kind,
                wall,
                from,
                to,
                inward,
                leaf,
            })
        })
        .collect()
}

/// The pieces of the wall `from`–`to` left between `openings` (those on it), in order.
pub(super) fn wall_pieces(
    from: DVec2,
    to: DVec2,
    openings: &[&PlanOpening],
) -> Vec<(DVec2, DVec2)> {
    let length = from.distance(to);
    let Some(direction) = (to - from).try_normalize() else {
        return vec![(from, to)];
    };
    let mut cuts: Vec<(f64, f64)> = openings
        .iter()
        .map(|o| {
            let (a, b) = ((o.from - from).dot(direction), (o.to - from).dot(direction));
            (a.min(b).clamp(0.0, length), a.max(b).clamp(0.0, length))
        })
        .collect();
    cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pieces = Vec::new();
    let mut start = 0.0;
    for (a, b) in cuts {
        if a > start + 1e-9 {
            pieces.push((from + direction * start, from + direction * a));
        }
        start = start.max(b);
    }
    if length > start + 1e-9 {
        pieces.push((from + direction * start, to));
    }
    pieces
}

/// A window's two lines across its gap, either side of the wall's line (plan unit).
pub fn window_lines(o: &PlanOpening) -> [(DVec2, DVec2); 2] {
    let half = (WINDOW_HALF_DEPTH * o.from.distance(o.to)).min(WINDOW_HALF_DEPTH_MAX);
    let offset = o.inward * half;
    [
        (o.from + offset, o.to + offset),
        (o.from - offset, o.to - offset),
    ]
}

/// The SVG group `openings`: per door a group `door-ID` (class `door`) with its leaf
/// (`line`, class `leaf`) and its swing (`path`, class `swing`, the quarter arc); per
/// window a group `window-ID` (class `window`) with its two lines; per plain opening a
/// group `opening-ID` (class `opening`) with its two jambs.
pub(super) fn svg_openings(
    openings: &[PlanOpening],
    to_svg: &dyn Fn(DVec2) -> DVec2,
) -> svg::node::element::Group {
    use crate::model::OpeningKind;
    use svg::node::element::{Group, Line, Path};
    let line = |a: DVec2, b: DVec2, class: &str, width: f64| {
        let (a, b) = (to_svg(a), to_svg(b));
        Line::new()
            .set("class", class)
            .set("x1", a.x)
            .set("y1", a.y)
            .set("x2", b.x)
            .set("y2", b.y)
            .set("stroke", "#202020")
            .set("stroke-width", width)
    };
    let mut group = Group::new().set("id", "openings");
    for o in openings {
        let mut g = Group::new()
            .set("id", format!("{}-{}", o.kind.name(), o.id))
            .set("class", o.kind.name());
        match o.kind {
            OpeningKind::Door => {
                if let Some((hinge, leaf_end)) = o.leaf {
                    let closed = if hinge == o.from { o.to } else { o.from };
                    let (h, e, c) = (to_svg(hinge), to_svg(leaf_end), to_svg(closed));
                    let radius = h.distance(e);
                    // SVG's sweep flag 1 turns by positive angles (x towards y).
                    let sweep = u8::from((e - h).perp_dot(c - h) > 0.0);
                    g = g.add(line(hinge, leaf_end, "leaf", 3.0)).add(
                        Path::new()
                            .set("class", "swing")
                            .set(
                                "d",
                                format!(
                                    "M {} {} A {radius} {radius} 0 0 {sweep} {} {}",
                                    e.x, e.y, c.x, c.y
                                ),
                            )
                            .set("fill", "none")
                            .set("stroke", "#202020")
                            .set("stroke-width", 1.5),
                    );
                }
            }
            OpeningKind::Window => {
                for (a, b) in window_lines(o) {
                    g = g.add(line(a, b, "glass", 2.0));
                }
            }
            OpeningKind::Opening => {
                let jamb = o.inward * WINDOW_HALF_DEPTH_MAX;
                for p in [o.from, o.to] {
                    g = g.add(line(p - jamb, p + jamb, "jamb", 2.0));
                }
            }
        }
        group = group.add(g);
    }
    group
}
