//! Floor-plan export of a layout seen from above: `floorplan.svg` (walls, their lengths,
//! a scale bar, doors and windows) and `floorplan.dxf` (walls as lines, detected and
//! hand-drawn ones on layers of their own, doors, windows and plain openings on theirs),
//! written with the `svg` and `dxf` crates.
//!
//! Openings are drawn the way architectural plans draw them: the wall is broken across
//! each one; a door is its leaf, open at right angles from its hinge to the side it
//! swings to, and the quarter arc its edge sweeps; a window is the wall's double line
//! across the gap; a plain opening is the gap alone.
//!
//! Coordinates are the layout frame's floor plane, `(x, z)` (y up, walls axis-aligned),
//! multiplied by [`Layout::metres_per_unit`]: metres when the run is metric or a known
//! length was given, the run's unit otherwise (the SVG says which).
//!
//! Every plan is the one view from above in the right-handed, y-up layout frame: looking
//! down −y with layout x to the right, layout z points down the page. The SVG's y (which
//! grows downwards) is layout z; the DXF's Y (which grows upwards) is −z; the window's
//! bird's-eye plan inverts its vertical axis to the same end.

use glam::DVec2;

use crate::model::{Layout, PlaneKind, WallGeometry};
use crate::{Error, Result};

/// DXF layer of detected walls.
pub const DXF_LAYER_WALLS: &str = "walls";
/// DXF layer of walls drawn by hand.
pub const DXF_LAYER_DRAWN_WALLS: &str = "walls_drawn";
/// DXF layer of doors (leaf lines and swing arcs).
pub const DXF_LAYER_DOORS: &str = "doors";
/// DXF layer of windows (the double line across the gap).
pub const DXF_LAYER_WINDOWS: &str = "windows";
/// DXF layer of plain openings (their jambs).
pub const DXF_LAYER_OPENINGS: &str = "openings";

/// Distance of a window's two lines from the wall's line, as a share of the window's
/// width, at most [`WINDOW_HALF_DEPTH_MAX`] (plan unit).
const WINDOW_HALF_DEPTH: f64 = 0.05;
/// The most a window's lines lie from the wall's line (plan unit).
const WINDOW_HALF_DEPTH_MAX: f64 = 0.06;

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

/// The openings of `layout` on the walls of [`plan_walls`], scaled the same way.
pub fn plan_openings(layout: &Layout) -> Vec<PlanOpening> {
    let factor = layout.metres_per_unit.unwrap_or(1.0);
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
fn wall_pieces(from: DVec2, to: DVec2, openings: &[&PlanOpening]) -> Vec<(DVec2, DVec2)> {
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

/// A window's two lines across its gap, either side of the wall's line.
fn window_lines(o: &PlanOpening) -> [(DVec2, DVec2); 2] {
    let half = (WINDOW_HALF_DEPTH * o.from.distance(o.to)).min(WINDOW_HALF_DEPTH_MAX);
    let offset = o.inward * half;
    [
        (o.from + offset, o.to + offset),
        (o.from - offset, o.to - offset),
    ]
}

/// A wall of the plan: its ends (layout x-z, scaled) and whether it was drawn by hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanWall {
    /// One end.
    pub from: DVec2,
    /// The other end.
    pub to: DVec2,
    /// Drawn by hand (not detected).
    pub drawn: bool,
}

impl PlanWall {
    /// Its length (metres or the run's unit, as the plan).
    pub fn length(&self) -> f64 {
        self.from.distance(self.to)
    }
}

/// The walls of `layout` in order around the room, scaled to metres when it has a
/// scale, and the unit's name (`m` or `units`).
pub fn plan_walls(layout: &Layout) -> (Vec<PlanWall>, &'static str) {
    let factor = layout.metres_per_unit.unwrap_or(1.0);
    let unit = if layout.metres_per_unit.is_some() {
        "m"
    } else {
        "units"
    };
    let wall = |g: &WallGeometry| {
        let normal = DVec2::new(-g.direction.y, g.direction.x);
        let at = |along: f64| (g.direction * along + normal * g.position) * factor;
        PlanWall {
            from: at(g.extent.0),
            to: at(g.extent.1),
            drawn: g.drawn.is_some(),
        }
    };
    let walls = layout
        .wall_order
        .iter()
        .filter_map(|&i| layout.planes.get(i))
        .filter(|p| p.kind == PlaneKind::Wall)
        .filter_map(|p| p.wall.as_ref().map(wall))
        .collect();
    (walls, unit)
}

/// A round length near a fifth of `span` (1, 2 or 5 times a power of ten).
fn scale_bar_length(span: f64) -> f64 {
    let target = (span / 5.0).max(1e-9);
    let power = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&l| l <= target)
        .unwrap_or(power)
}

/// The walls' stroke width in `floorplan.svg` (SVG user units).
const SVG_WALL_STROKE: f64 = 6.0;
/// The lengths' font size in `floorplan.svg` (SVG user units).
const SVG_FONT_SIZE: f64 = 18.0;
/// A sans-serif digit's advance, in font sizes (a generous one: DejaVu Sans's is 0.64,
/// Helvetica's 0.56).
const SVG_ADVANCE: f64 = 0.64;
/// The baseline lies this many font sizes below the middle of a line of digits.
const SVG_BASELINE_BELOW_CENTRE: f64 = 0.35;

/// The box a length label takes in `floorplan.svg`: its advance times its characters by
/// a font size (digits' cap height plus the descender room).
fn svg_text_size(text: &str) -> DVec2 {
    DVec2::new(
        text.chars().count() as f64 * SVG_ADVANCE * SVG_FONT_SIZE,
        SVG_FONT_SIZE,
    )
}

/// `floorplan.svg`: the walls (drawn ones dashed), each wall's length beside its middle
/// (clear of every wall and of the other lengths), a scale bar and the unit, 1 unit = 100
/// SVG user units, with a margin.
pub fn floorplan_svg(layout: &Layout) -> String {
    use svg::node::element::{Line, Text, Title};
    let (walls, unit) = plan_walls(layout);
    let points: Vec<DVec2> = walls.iter().flat_map(|w| [w.from, w.to]).collect();
    let (min, max) = points.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let (min, max) = if points.is_empty() {
        (DVec2::ZERO, DVec2::ONE)
    } else {
        (min, max)
    };
    let px = 100.0;
    let margin = 60.0;
    let size = (max - min) * px;
    let to_svg = |p: DVec2| ((p - min) * px) + DVec2::splat(margin);
    let bar = scale_bar_length((max - min).max_element());
    // Every length sits beside its wall, clear of every wall and of the other lengths.
    let mut labels = crate::geom::LabelPlacer::new(
        walls
            .iter()
            .map(|w| (to_svg(w.from), to_svg(w.to), SVG_WALL_STROKE / 2.0)),
    );
    let lengths: Vec<(String, DVec2)> = walls
        .iter()
        .map(|wall| {
            let (a, b) = (to_svg(wall.from), to_svg(wall.to));
            let text = format!("{:.2} {unit}", wall.length());
            let centre = labels.place((a + b) / 2.0, (b - a).perp(), svg_text_size(&text), 4.0);
            (text, centre)
        })
        .collect();
    // The drawing holds the walls with their margin, the scale bar, and every label
    // (one beside a narrow room's outer wall may reach past the margin).
    let (mut view_min, mut view_max) = (
        DVec2::ZERO,
        DVec2::new(size.x + 2.0 * margin, size.y + 2.0 * margin + 40.0),
    );
    for area in labels.placed() {
        view_min = view_min.min(area.min - DVec2::splat(4.0));
        view_max = view_max.max(area.max + DVec2::splat(4.0));
    }
    let view = view_max - view_min;
    let mut document = svg::Document::new()
        .set("xmlns", "http://www.w3.org/2000/svg")
        .set("width", view.x)
        .set("height", view.y)
        .set("viewBox", (view_min.x, view_min.y, view.x, view.y))
        .add(Title::new(format!(
            "roomlayout floor plan: {} walls, lengths in {unit}",
            walls.len()
        )));
    let openings = plan_openings(layout);
    for (i, (wall, (text, centre))) in walls.iter().zip(lengths).enumerate() {
        let on_wall: Vec<&PlanOpening> = openings.iter().filter(|o| o.wall == i).collect();
        let pieces = wall_pieces(wall.from, wall.to, &on_wall);
        for (k, (from, to)) in pieces.iter().enumerate() {
            let (a, b) = (to_svg(*from), to_svg(*to));
            // A wall broken by openings is drawn as its pieces.
            let id = if on_wall.is_empty() {
                format!("wall-{i}")
            } else {
                format!("wall-{i}-piece-{k}")
            };
            let mut line = Line::new()
                .set("id", id)
                .set("x1", a.x)
                .set("y1", a.y)
                .set("x2", b.x)
                .set("y2", b.y)
                .set("stroke", if wall.drawn { "#1f6fd1" } else { "#202020" })
                .set("stroke-width", SVG_WALL_STROKE)
                .set(
                    "stroke-linecap",
                    if on_wall.is_empty() { "round" } else { "butt" },
                );
            if wall.drawn {
                line = line.set("stroke-dasharray", "14 8");
            }
            document = document.add(line);
        }
        document = document.add(
            Text::new(text)
                .set("id", format!("length-{i}"))
                .set("x", centre.x)
                .set("y", centre.y + SVG_BASELINE_BELOW_CENTRE * SVG_FONT_SIZE)
                .set("text-anchor", "middle")
                .set("font-family", "sans-serif")
                .set("font-size", SVG_FONT_SIZE),
        );
    }
    document = document.add(svg_openings(&openings, &to_svg));
    let y = size.y + 2.0 * margin;
    document = document
        .add(
            Line::new()
                .set("id", "scale-bar")
                .set("x1", margin)
                .set("y1", y)
                .set("x2", margin + bar * px)
                .set("y2", y)
                .set("stroke", "#000000")
                .set("stroke-width", 4),
        )
        .add(
            Text::new(format!("{bar} {unit}"))
                .set("x", margin + bar * px + 10.0)
                .set("y", y + 6.0)
                .set("font-family", "sans-serif")
                .set("font-size", 18),
        );
    document.to_string()
}

/// The SVG group `openings`: per door a group `door-ID` (class `door`) with its leaf
/// (`line`, class `leaf`) and its swing (`path`, class `swing`, the quarter arc); per
/// window a group `window-ID` (class `window`) with its two lines; per plain opening a
/// group `opening-ID` (class `opening`) with its two jambs.
fn svg_openings(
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

/// `floorplan.dxf` (ASCII DXF, AutoCAD 2000 format): each wall a LINE from end to end
/// (X = layout x, Y = −layout z, so that it reads as seen from above), broken across its
/// openings, on the layer [`DXF_LAYER_WALLS`] or [`DXF_LAYER_DRAWN_WALLS`]; each door's
/// leaf (LINE) and swing (ARC) on [`DXF_LAYER_DOORS`], each window's two lines on
/// [`DXF_LAYER_WINDOWS`], each plain opening's jambs on [`DXF_LAYER_OPENINGS`]; the
/// drawing's units metres when the layout has a scale (else unitless).
pub fn floorplan_dxf(layout: &Layout) -> Result<Vec<u8>> {
    use dxf::entities::{Entity, EntityType, Line};
    use dxf::tables::Layer;
    let (walls, _) = plan_walls(layout);
    let mut drawing = dxf::Drawing::new();
    // $INSUNITS is written from AutoCAD 2000's format on.
    drawing.header.version = dxf::enums::AcadVersion::R2000;
    drawing.header.default_drawing_units = if layout.metres_per_unit.is_some() {
        dxf::enums::Units::Meters
    } else {
        dxf::enums::Units::Unitless
    };
    for name in [
        DXF_LAYER_WALLS,
        DXF_LAYER_DRAWN_WALLS,
        DXF_LAYER_DOORS,
        DXF_LAYER_WINDOWS,
        DXF_LAYER_OPENINGS,
    ] {
        drawing.add_layer(Layer {
            name: name.into(),
            ..Default::default()
        });
    }
    let point = |p: DVec2| dxf::Point::new(p.x, -p.y, 0.0);
    let line = |a: DVec2, b: DVec2, layer: &str| {
        let mut entity = Entity::new(EntityType::Line(Line::new(point(a), point(b))));
        entity.common.layer = layer.into();
        entity
    };
    let openings = plan_openings(layout);
    for (i, wall) in walls.iter().enumerate() {
        let on_wall: Vec<&PlanOpening> = openings.iter().filter(|o| o.wall == i).collect();
        let layer = if wall.drawn {
            DXF_LAYER_DRAWN_WALLS
        } else {
            DXF_LAYER_WALLS
        };
        for (a, b) in wall_pieces(wall.from, wall.to, &on_wall) {
            drawing.add_entity(line(a, b, layer));
        }
    }
    for o in &openings {
        match o.kind {
            crate::model::OpeningKind::Door => {
                let Some((hinge, leaf_end)) = o.leaf else {
                    continue;
                };
                let closed = if hinge == o.from { o.to } else { o.from };
                drawing.add_entity(line(hinge, leaf_end, DXF_LAYER_DOORS));
                // DXF angles are counter-clockwise in its (X, Y = −z) plane.
                let angle = |p: DVec2| (-(p.y - hinge.y)).atan2(p.x - hinge.x).to_degrees();
                let (open, shut) = (angle(leaf_end), angle(closed));
                let ccw = (shut - open).rem_euclid(360.0);
                let (start, end) = if ccw <= 180.0 {
                    (open, shut)
                } else {
                    (shut, open)
                };
                let mut arc = Entity::new(EntityType::Arc(dxf::entities::Arc::new(
                    point(hinge),
                    hinge.distance(leaf_end),
                    start.rem_euclid(360.0),
                    end.rem_euclid(360.0),
                )));
                arc.common.layer = DXF_LAYER_DOORS.into();
                drawing.add_entity(arc);
            }
            crate::model::OpeningKind::Window => {
                for (a, b) in window_lines(o) {
                    drawing.add_entity(line(a, b, DXF_LAYER_WINDOWS));
                }
            }
            crate::model::OpeningKind::Opening => {
                let jamb = o.inward * WINDOW_HALF_DEPTH_MAX;
                for p in [o.from, o.to] {
                    drawing.add_entity(line(p - jamb, p + jamb, DXF_LAYER_OPENINGS));
                }
            }
        }
    }
    let mut bytes = Vec::new();
    drawing
        .save(&mut bytes)
        .map_err(|e| Error::Invalid(format!("writing floorplan.dxf: {e}")))?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_rooms::{l_walls, walls_layout};

    /// The number in attribute `name` of an SVG element's text (from after its tag name).
    fn svg_number(element: &str, name: &str) -> f64 {
        let key = format!(" {name}=\"");
        let start = element.find(&key).unwrap() + key.len();
        let end = start + element[start..].find('"').unwrap();
        element[start..end].parse::<f64>().unwrap()
    }

    /// The `(x1, y1, x2, y2)` of every `<line id="wall-…">` of an SVG.
    fn svg_wall_lines(svg: &str) -> Vec<[f64; 4]> {
        svg.split("<line")
            .skip(1)
            .filter(|element| element.contains("id=\"wall-"))
            .map(|element| ["x1", "y1", "x2", "y2"].map(|name| svg_number(element, name)))
            .collect()
    }

    /// Whether a horizontal line at `y` spans `x` from `lo` to `hi` among `lines`.
    fn has_horizontal(lines: &[[f64; 4]], y: f64, lo: f64, hi: f64) -> bool {
        lines.iter().any(|l| {
            (l[1] - y).abs() < 1e-6
                && (l[3] - y).abs() < 1e-6
                && (l[0].min(l[2]) - lo).abs() < 1e-6
                && (l[0].max(l[2]) - hi).abs() < 1e-6
        })
    }

    #[test]
    fn doors_and_windows_are_drawn_as_plans_draw_them() {
        use crate::model::{DoorSwing, LayoutOpening, Opening, OpeningKind, WallRef};
        let mut layout = walls_layout(&l_walls(), Some(1.0));
        let wall_of = |i: usize| WallRef::Region(layout.planes[i].members[0]);
        let opening = |id, plane: usize, kind, along, swing| LayoutOpening {
            opening: Opening {
                id,
                wall: wall_of(plane),
                kind,
                along,
                sill: if kind == OpeningKind::Door { 0.0 } else { 0.9 },
                head: 2.0,
                swing,
            },
            plane,
            corners: [glam::DVec3::ZERO; 4],
        };
        layout.openings = vec![
            opening(
                0,
                0,
                OpeningKind::Door,
                [1.0, 1.9],
                Some(DoorSwing::DEFAULT),
            ),
            opening(1, 0, OpeningKind::Window, [2.5, 3.7], None),
        ];
        let svg = floorplan_svg(&layout);
        // The first wall (4 long) is drawn as its three pieces around the two openings.
        for k in 0..3 {
            assert!(svg.contains(&format!("id=\"wall-0-piece-{k}\"")), "{svg}");
        }
        assert!(!svg.contains("id=\"wall-0\""), "{svg}");
        assert!(svg.contains("id=\"door-0\"") && svg.contains("class=\"swing\""));
        assert!(svg.contains("id=\"window-1\"") && svg.contains("class=\"glass\""));

        let bytes = floorplan_dxf(&layout).unwrap();
        let drawing = dxf::Drawing::load(&mut bytes.as_slice()).unwrap();
        let mut arcs = Vec::new();
        let mut lines: Vec<(String, f64)> = Vec::new();
        for e in drawing.entities() {
            match &e.specific {
                dxf::entities::EntityType::Arc(a) => arcs.push((e.common.layer.clone(), a.clone())),
                dxf::entities::EntityType::Line(l) => lines.push((
                    e.common.layer.clone(),
                    ((l.p2.x - l.p1.x).powi(2) + (l.p2.y - l.p1.y).powi(2)).sqrt(),
                )),
                _ => {}
            }
        }
        assert_eq!(arcs.len(), 1);
        let (layer, arc) = &arcs[0];
        assert_eq!(layer, DXF_LAYER_DOORS);
        assert!((arc.radius - 0.9).abs() < 1e-9);
        let sweep = (arc.end_angle - arc.start_angle).rem_euclid(360.0);
        assert!((sweep - 90.0).abs() < 1e-6, "{arc:?}");
        // The arc runs from the leaf's end (the hinge at x 1, the leaf 0.9 across the
        // wall) to the closed side (x 1.9 on the wall).
        let end_at = |degrees: f64| {
            let r = degrees.to_radians();
            (
                arc.center.x + arc.radius * r.cos(),
                arc.center.y + arc.radius * r.sin(),
            )
        };
        let mut ends = [end_at(arc.start_angle), end_at(arc.end_angle)];
        ends.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!((ends[0].0 - 1.0).abs() < 1e-9 && (ends[0].1.abs() - 0.9).abs() < 1e-9);
        assert!(
            (ends[1].0 - 1.9).abs() < 1e-9 && ends[1].1.abs() < 1e-9,
            "{ends:?}"
        );
        let leaf: Vec<_> = lines.iter().filter(|(l, _)| l == DXF_LAYER_DOORS).collect();
        assert_eq!(leaf.len(), 1);
        assert!((leaf[0].1 - 0.9).abs() < 1e-9);
        let glass: Vec<_> = lines
            .iter()
            .filter(|(l, _)| l == DXF_LAYER_WINDOWS)
            .collect();
        assert_eq!(glass.len(), 2);
        assert!(glass.iter().all(|(_, length)| (length - 1.2).abs() < 1e-9));
        // The walls' lines add up to the walls' lengths less the two openings.
        let walls: f64 = lines
            .iter()
            .filter(|(l, _)| l == DXF_LAYER_WALLS)
            .map(|(_, d)| d)
            .sum();
        let total: f64 = l_walls().iter().map(|[a, b]| a.distance(*b)).sum();
        assert!(
            (walls - (total - 0.9 - 1.2)).abs() < 1e-9,
            "{walls} {total}"
        );
    }

    /// Every length of the SVG sits beside its wall: its box (from the text's size) is
    /// crossed by no wall and overlaps no other length, on the L and on a narrow room whose
    /// short walls are shorter than their labels.
    #[test]
    fn the_svgs_lengths_cross_no_wall_and_no_other_length() {
        let narrow: Vec<[DVec2; 2]> = vec![
            [DVec2::new(0.0, 0.0), DVec2::new(0.3, 0.0)],
            [DVec2::new(0.3, 0.0), DVec2::new(0.3, 5.0)],
            [DVec2::new(0.3, 5.0), DVec2::new(0.0, 5.0)],
            [DVec2::new(0.0, 5.0), DVec2::new(0.0, 0.0)],
        ];
        for (name, walls) in [("L", l_walls()), ("narrow", narrow)] {
            let svg = floorplan_svg(&walls_layout(&walls, Some(1.0)));
            let lines = svg_wall_lines(&svg);
            let boxes: Vec<crate::geom::LabelBox> = svg
                .split("<text")
                .skip(1)
                .filter(|e| e.contains("id=\"length-"))
                .map(|element| {
                    let attribute = |name: &str| svg_number(element, name);
                    // The svg crate writes the text on its own line; SVG collapses that.
                    let text =
                        element[element.find('>').unwrap() + 1..element.find('<').unwrap()].trim();
                    let size = svg_text_size(text);
                    let centre = DVec2::new(
                        attribute("x"),
                        attribute("y") - SVG_BASELINE_BELOW_CENTRE * SVG_FONT_SIZE,
                    );
                    crate::geom::LabelBox::centred(centre, size)
                })
                .collect();
            assert_eq!(boxes.len(), walls.len(), "{name}");
            for (i, area) in boxes.iter().enumerate() {
                for l in &lines {
                    let (a, b) = (DVec2::new(l[0], l[1]), DVec2::new(l[2], l[3]));
                    assert!(
                        !crate::geom::segment_hits_box(a, b, &area.grown(SVG_WALL_STROKE / 2.0)),
                        "{name}: length {i} {area:?} on wall {l:?}"
                    );
                }
                for (j, other) in boxes.iter().enumerate().take(i) {
                    assert!(!area.overlaps(other), "{name}: lengths {i} and {j}");
                }
            }
        }
    }

    /// The L's cut-out quadrant (large x, large z) is at the bottom right of the plan
    /// seen from above, in the SVG (y down) and in the DXF (Y up) alike.
    #[test]
    fn the_svg_and_the_dxf_show_the_l_from_above_the_same_way_round() {
        let layout = walls_layout(&l_walls(), None);
        let svg = floorplan_svg(&layout);
        let lines = svg_wall_lines(&svg);
        assert_eq!(lines.len(), 6);
        // 100 SVG units a unit, margin 60: layout (x, z) → SVG (60 + 100 x, 60 + 100 z).
        // The bottom edge (z = 4) spans only the left half; the notch's top (z = 2) the
        // right half; the top edge (z = 0) all of it.
        assert!(has_horizontal(&lines, 460.0, 60.0, 260.0), "{lines:?}");
        assert!(has_horizontal(&lines, 260.0, 260.0, 460.0), "{lines:?}");
        assert!(has_horizontal(&lines, 60.0, 60.0, 460.0), "{lines:?}");

        let bytes = floorplan_dxf(&layout).unwrap();
        let drawing = dxf::Drawing::load(&mut bytes.as_slice()).unwrap();
        let dxf_lines: Vec<[f64; 4]> = drawing
            .entities()
            .filter_map(|e| match &e.specific {
                dxf::entities::EntityType::Line(l) => Some([l.p1.x, l.p1.y, l.p2.x, l.p2.y]),
                _ => None,
            })
            .collect();
        assert_eq!(dxf_lines.len(), 6);
        // DXF Y = −z: the bottom of the drawing (Y = −4) spans the left half, the notch's
        // top (Y = −2) the right half, the top (Y = 0) all of it.
        assert!(has_horizontal(&dxf_lines, -4.0, 0.0, 2.0), "{dxf_lines:?}");
        assert!(has_horizontal(&dxf_lines, -2.0, 2.0, 4.0), "{dxf_lines:?}");
        assert!(has_horizontal(&dxf_lines, 0.0, 0.0, 4.0), "{dxf_lines:?}");
    }
}
