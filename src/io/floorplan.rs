//! Floor-plan export of a layout seen from above: `floorplan.svg` (walls, their lengths,
//! a scale bar) and `floorplan.dxf` (walls as lines, detected and hand-drawn ones on
//! layers of their own), written with the `svg` and `dxf` crates.
//!
//! Coordinates are the layout frame's floor plane, `(x, z)` (y up, walls axis-aligned),
//! multiplied by [`Layout::metres_per_unit`]: metres when the run is metric or a known
//! length was given, the run's unit otherwise (the SVG says which). In the SVG, `z` grows
//! downwards, as seen from above with layout x to the right; the DXF keeps `(x, z)` as
//! its `(X, Y)`, so its plan is the SVG's mirrored top to bottom.

use glam::DVec2;

use crate::model::{Layout, PlaneKind, WallGeometry};
use crate::{Error, Result};

/// DXF layer of detected walls.
pub const DXF_LAYER_WALLS: &str = "walls";
/// DXF layer of walls drawn by hand.
pub const DXF_LAYER_DRAWN_WALLS: &str = "walls_drawn";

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

/// `floorplan.svg`: the walls (drawn ones dashed), each wall's length at its middle, a
/// scale bar and the unit, 1 unit = 100 SVG user units, with a margin.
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
    let height = size.y + 2.0 * margin + 40.0;
    let mut document = svg::Document::new()
        .set("xmlns", "http://www.w3.org/2000/svg")
        .set("width", size.x + 2.0 * margin)
        .set("height", height)
        .set("viewBox", (0.0, 0.0, size.x + 2.0 * margin, height))
        .add(Title::new(format!(
            "roomlayout floor plan: {} walls, lengths in {unit}",
            walls.len()
        )));
    for (i, wall) in walls.iter().enumerate() {
        let (a, b) = (to_svg(wall.from), to_svg(wall.to));
        let mut line = Line::new()
            .set("id", format!("wall-{i}"))
            .set("x1", a.x)
            .set("y1", a.y)
            .set("x2", b.x)
            .set("y2", b.y)
            .set("stroke", if wall.drawn { "#1f6fd1" } else { "#202020" })
            .set("stroke-width", 6)
            .set("stroke-linecap", "round");
        if wall.drawn {
            line = line.set("stroke-dasharray", "14 8");
        }
        let middle = (a + b) / 2.0;
        document = document.add(line).add(
            Text::new(format!("{:.2} {unit}", wall.length()))
                .set("x", middle.x)
                .set("y", middle.y - 10.0)
                .set("text-anchor", "middle")
                .set("font-family", "sans-serif")
                .set("font-size", 18),
        );
    }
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

/// `floorplan.dxf` (ASCII DXF, AutoCAD 2000 format): each wall a LINE from end to end, on the layer
/// [`DXF_LAYER_WALLS`] or [`DXF_LAYER_DRAWN_WALLS`], the drawing's units metres when
/// the layout has a scale (else unitless).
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
    for name in [DXF_LAYER_WALLS, DXF_LAYER_DRAWN_WALLS] {
        drawing.add_layer(Layer {
            name: name.into(),
            ..Default::default()
        });
    }
    for wall in &walls {
        let mut entity = Entity::new(EntityType::Line(Line::new(
            dxf::Point::new(wall.from.x, wall.from.y, 0.0),
            dxf::Point::new(wall.to.x, wall.to.y, 0.0),
        )));
        entity.common.layer = if wall.drawn {
            DXF_LAYER_DRAWN_WALLS
        } else {
            DXF_LAYER_WALLS
        }
        .into();
        drawing.add_entity(entity);
    }
    let mut bytes = Vec::new();
    drawing
        .save(&mut bytes)
        .map_err(|e| Error::Invalid(format!("writing floorplan.dxf: {e}")))?;
    Ok(bytes)
}
