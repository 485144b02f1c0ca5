//! The floor plans seen from above, their labels, and their doors and windows.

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
