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

mod openings;
#[cfg(test)]
mod tests;

pub use openings::{PlanOpening, plan_openings, plan_openings_scaled, window_lines};
use openings::{WINDOW_HALF_DEPTH_MAX, svg_openings, wall_pieces};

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

/// `floorplan.svg`: on a white page, the walls (drawn ones dashed), each wall's length
/// beside its middle (clear of every wall and of the other lengths), the doors and
/// windows, a scale bar and the unit, 1 unit = 100 SVG user units, with a margin.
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
        )))
        // On paper's white in every viewer (a dark page would hide the black walls).
        .add(
            svg::node::element::Rectangle::new()
                .set("id", "paper")
                .set("x", view_min.x)
                .set("y", view_min.y)
                .set("width", view.x)
                .set("height", view.y)
                .set("fill", "#ffffff"),
        );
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
