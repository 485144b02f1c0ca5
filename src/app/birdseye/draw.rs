//! The plan's drawing: walls (or the preview's while a drag is on), segments, handles, the
//! wall being drawn, the measured distance and the selection box, with their labels.

use super::*;
use crate::model::{Clusters, SegmentSteps};

/// What one frame of the plan draws, gathered before the plot is shown.
pub(super) struct PlanScene<'a> {
    /// The app's state (selection, result).
    pub(super) state: &'a AppState,
    /// The layout drawn: the preview's while a drag is on and its edit applies.
    pub(super) shown_layout: Option<&'a Layout>,
    /// g2's clusters, whose segments are drawn.
    pub(super) clusters: &'a Clusters,
    /// The step of g2 whose segment ends are drawn.
    pub(super) step: Step,
    /// The layout's walls.
    pub(super) walls: &'a [(WallRef, WallGeometry)],
    /// The walls drawn: the preview's while a drag is on and its edit applies.
    pub(super) shown_walls: &'a [(WallRef, WallGeometry)],
    /// The wall a handle drag moves.
    pub(super) dragged: Option<WallRef>,
    /// Whether the layout's walls are drawn (the clustered step, or any tool but select).
    pub(super) show_walls: bool,
    /// Every wall's length on the plan (else only the dragged one's).
    pub(super) show_lengths: bool,
    /// A tool other than select is in use.
    pub(super) editing: bool,
    /// Ends and lines snap (Alt held turns it off).
    pub(super) snapping: bool,
    /// Metres per layout unit, once the scale is known.
    pub(super) metres_per_unit: Option<f64>,
}

/// A segment's two ends (layout x-z) at g2's step `step`.
pub(super) fn segment_ends(step: Step, segment: &SegmentSteps) -> [DVec2; 2] {
    match step {
        Step::Projected => segment.projected,
        Step::Rotated => segment.rotated,
        Step::AxisAligned | Step::Clustered => segment.snapped,
    }
}

/// Draws `scene` into `plot` with the tool's handles and what `panel` holds (the wall
/// being drawn, picked ends, a selection box); returns the pointer's plot position and
/// the labels' names and boxes on screen.
pub(super) fn draw_plan(
    plot: &mut egui_plot::PlotUi<'_>,
    scene: &PlanScene,
    panel: &BirdseyeState,
) -> (Option<PlotPoint>, Vec<(String, egui::Rect)>) {
    let t = *plot.transform();
    let upp = units_per_px(&t);
    let (walls, shown_walls, dragged) = (scene.walls, scene.shown_walls, scene.dragged);
    let selection = &scene.state.selection;
    // Labels beside their lines, never over a line or another label: every line drawn is
    // known first (walls, the wall being drawn, the measurement).
    let new_wall = match (panel.drawing, plot.pointer_coordinate()) {
        (Some(start), Some(now)) => {
            let snap = scene.snapping.then_some(SNAP_PX * upp);
            Some((start, snap_point(walls, DVec2::new(now.x, now.y), snap)))
        }
        _ => None,
    };
    let picked: Vec<DVec2> = panel
        .measure
        .iter()
        .filter_map(|e| end_position(walls, *e))
        .collect();
    let measured = match picked[..] {
        [a, b] => Some((a, b)),
        _ => None,
    };
    // The opening being drawn: from its first side to the pointer, on its wall's line.
    let new_opening = match (panel.opening_start, plot.pointer_coordinate()) {
        (Some((wall_ref, start)), Some(now)) => {
            walls.iter().find(|(r, _)| *r == wall_ref).map(|(_, w)| {
                let along = crate::edit::opening_draw::along_wall(w, DVec2::new(now.x, now.y));
                (start, super::openings_tool::point_along(w, along))
            })
        }
        _ => None,
    };
    let mut labels = PlanLabels::new(
        plot.ctx(),
        t,
        scene
            .show_walls
            .then_some(shown_walls.iter())
            .into_iter()
            .flatten()
            .map(|(r, w)| {
                let [a, b] = w.ends();
                (a, b, if Some(*r) == dragged { 3.0 } else { 4.5 })
            })
            .chain(new_wall.map(|(a, b)| (a, b, 1.5)))
            .chain(new_opening.map(|(a, b)| (a, b, 1.5)))
            .chain(measured.map(|(a, b)| (a, b, 1.0))),
    );
    if scene.show_walls {
        for (r, w) in shown_walls {
            let c = if Some(*r) == selection.wall || selection.clusters.contains(&w.cluster) {
                SELECTED_RGB
            } else {
                cluster_rgb(w.cluster)
            };
            let [a, b] = w.ends();
            let mut line = Line::new(
                match r {
                    WallRef::Drawn(id) => format!("drawn wall {id}"),
                    WallRef::Region(_) => format!("wall {}", w.cluster),
                },
                PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]),
            )
            .color(color(c).gamma_multiply(if scene.editing { 0.9 } else { 0.6 }))
            .width(if Some(*r) == dragged { 6.0 } else { 9.0 });
            if w.drawn.is_some() {
                line = line.style(LineStyle::dashed_loose());
            }
            plot.line(line);
            if scene.show_lengths || Some(*r) == dragged {
                labels.add(
                    plot,
                    format!("length {}", w.cluster),
                    (mid(w), normal_of(w)),
                    format_length(w.length(), scene.metres_per_unit),
                    Color32::WHITE,
                );
            }
        }
    }
    if scene.show_walls
        && let Some(layout) = scene.shown_layout
    {
        draw_openings(plot, layout, selection.opening);
        if let Some(result) = &scene.state.result {
            draw_truth_openings(plot, layout, &result.truth_openings);
        }
        draw_suggestions(plot, shown_walls, &scene.state.suggestions.offered);
        if panel.tool == Tool::Openings {
            opening_handles(plot, &mut labels, layout, shown_walls, scene);
        }
    }
    if let Some((start, end)) = new_opening {
        let style = (
            Color32::from_rgb(255, 200, 90),
            LineStyle::dashed_dense(),
            4.0,
        );
        span(
            plot,
            &mut labels,
            &format!("new {}", panel.opening_kind.name()),
            (start, end),
            style,
            scene.metres_per_unit,
        );
    }
    if panel.tool == Tool::Select || !scene.show_walls {
        draw_segments(plot, scene);
    }
    if panel.tool == Tool::EditWalls {
        draw_handles(plot, scene, upp);
    }
    if let Some((start, end)) = new_wall {
        let style = (Color32::WHITE, LineStyle::dashed_loose(), 3.0);
        span(
            plot,
            &mut labels,
            "new wall",
            (start, end),
            style,
            scene.metres_per_unit,
        );
    }
    if !picked.is_empty() {
        plot.points(
            Points::new(
                "measured",
                PlotPoints::from(picked.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>()),
            )
            .radius(7.0)
            .shape(MarkerShape::Diamond)
            .color(Color32::YELLOW),
        );
    }
    if let Some(ends) = measured {
        let style = (Color32::YELLOW, LineStyle::dashed_dense(), 2.0);
        span(
            plot,
            &mut labels,
            "measured",
            ends,
            style,
            scene.metres_per_unit,
        );
    }
    if let (Some(start), Some(now)) = (panel.box_start, plot.pointer_coordinate()) {
        plot.polygon(
            Polygon::new(
                "selection",
                PlotPoints::from(vec![
                    [start.x, start.y],
                    [now.x, start.y],
                    [now.x, now.y],
                    [start.x, now.y],
                ]),
            )
            .stroke(Stroke::new(1.0, Color32::WHITE))
            .fill_color(Color32::from_white_alpha(20)),
        );
    }
    (plot.pointer_coordinate(), labels.into_boxes())
}

/// The layout's doors, windows and plain openings over its walls (layout x-z), placed as
/// the floor plans place them ([`crate::io::floorplan::plan_openings_scaled`]): the wall's
/// gap in the plot's background colour, a door's leaf and swing, a window's two lines.
fn draw_openings(plot: &mut egui_plot::PlotUi<'_>, layout: &Layout, selected: Option<usize>) {
    use crate::io::floorplan::{plan_openings_scaled, window_lines};
    use crate::model::OpeningKind;
    let background = plot.ctx().global_style().visuals.extreme_bg_color;
    let points = |p: &[DVec2]| PlotPoints::from(p.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>());
    for o in plan_openings_scaled(layout, 1.0) {
        let name = format!("{} {}", o.kind.name(), o.id);
        let ink = if selected == Some(o.id) {
            color(SELECTED_RGB)
        } else {
            Color32::from_rgb(230, 230, 230)
        };
        plot.line(
            Line::new(format!("{name} gap"), points(&[o.from, o.to]))
                .color(background)
                .width(10.0),
        );
        if selected == Some(o.id) {
            plot.line(
                Line::new(format!("{name} selected"), points(&[o.from, o.to]))
                    .color(ink.gamma_multiply(0.5))
                    .width(4.0),
            );
        }
        match o.kind {
            OpeningKind::Door => {
                let Some((hinge, open)) = o.leaf else {
                    continue;
                };
                let closed = if hinge == o.from { o.to } else { o.from };
                let width = hinge.distance(open).max(1e-12);
                plot.line(
                    Line::new(format!("{name} leaf"), points(&[hinge, open]))
                        .color(ink)
                        .width(2.5),
                );
                // The quarter arc from the open leaf's end to the closed side.
                let (u, v) = ((open - hinge) / width, (closed - hinge) / width);
                let arc: Vec<DVec2> = (0..=16)
                    .map(|k| {
                        let t = k as f64 / 16.0 * std::f64::consts::FRAC_PI_2;
                        hinge + (u * t.cos() + v * t.sin()) * width
                    })
                    .collect();
                plot.line(
                    Line::new(format!("{name} swing"), points(&arc))
                        .color(ink)
                        .width(1.0),
                );
            }
            OpeningKind::Window => {
                for (a, b) in window_lines(&o) {
                    let glass = if selected == Some(o.id) {
                        ink
                    } else {
                        Color32::from_rgb(150, 200, 255)
                    };
                    plot.line(
                        Line::new(name.clone(), points(&[a, b]))
                            .color(glass)
                            .width(1.5),
                    );
                }
            }
            OpeningKind::Opening => {}
        }
    }
}

/// The annotated doors and windows (world frame of the run) as dashed green spans on
/// the plan, beside the layout's own.
fn draw_truth_openings(
    plot: &mut egui_plot::PlotUi<'_>,
    layout: &Layout,
    truth: &[crate::eval::PredictedOpening],
) {
    let layout_from_world = layout.world_from_layout.inverse();
    for (k, (kind, corners)) in truth.iter().enumerate() {
        let [a, b] = [corners[0], corners[1]].map(|c| layout_from_world.transform_point(c));
        plot.line(
            Line::new(
                format!("annotated {} {k}", kind.name()),
                PlotPoints::from(vec![[a.x, a.z], [b.x, b.z]]),
            )
            .color(Color32::from_rgb(120, 255, 160))
            .style(LineStyle::dashed_dense())
            .width(2.0),
        );
    }
}

/// The openings the sensor depth suggests, not yet accepted: dotted orange spans.
fn draw_suggestions(
    plot: &mut egui_plot::PlotUi<'_>,
    walls: &[(WallRef, WallGeometry)],
    offered: &[crate::edit::suggest_openings::SuggestedOpening],
) {
    use super::openings_tool::point_along;
    for (k, s) in offered.iter().enumerate() {
        let Some((_, wall)) = walls.iter().find(|(r, _)| *r == s.opening.wall) else {
            continue;
        };
        let [a, b] = s.opening.along.map(|t| point_along(wall, t));
        plot.line(
            Line::new(
                format!("suggested {} {k}", s.opening.kind.name()),
                PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]),
            )
            .color(Color32::from_rgb(255, 160, 40))
            .style(LineStyle::dotted_dense())
            .width(4.0),
        );
    }
}

/// The openings tool's handles: a square at each side of every opening, and the selected
/// one's width as a measurement beside it (metres once the scale is known).
fn opening_handles(
    plot: &mut egui_plot::PlotUi<'_>,
    labels: &mut PlanLabels,
    layout: &Layout,
    walls: &[(WallRef, WallGeometry)],
    scene: &PlanScene,
) {
    use super::openings_tool::{openings_with_walls, point_along};
    let mut sides = Vec::new();
    for (o, wall) in openings_with_walls(layout, walls) {
        let [a, b] = o.opening.along.map(|t| point_along(wall, t));
        sides.extend([[a.x, a.y], [b.x, b.y]]);
        if scene.state.selection.opening == Some(o.opening.id) {
            labels.add(
                plot,
                format!("width {}", o.opening.id),
                ((a + b) / 2.0, normal_of(wall)),
                format!(
                    "{} {} · {} high",
                    o.opening.kind.name(),
                    format_length(o.opening.width(), scene.metres_per_unit),
                    format_length(o.opening.height(), scene.metres_per_unit)
                ),
                color(SELECTED_RGB),
            );
        }
    }
    if !sides.is_empty() {
        plot.points(
            Points::new("opening sides", PlotPoints::from(sides))
                .radius(4.0)
                .shape(MarkerShape::Square)
                .color(Color32::from_rgb(255, 200, 90)),
        );
    }
}

/// g2's wall segments at the scene's step, coloured by cluster (the selected ones
/// highlighted, the selected segment wider).
fn draw_segments(plot: &mut egui_plot::PlotUi<'_>, scene: &PlanScene) {
    let selection = &scene.state.selection;
    for s in &scene.clusters.segments {
        let [a, b] = segment_ends(scene.step, s);
        let c = if selection.clusters.contains(&s.cluster) {
            SELECTED_RGB
        } else {
            cluster_rgb(s.cluster)
        };
        let width = if selection.segment == Some(s.region) {
            5.0
        } else {
            2.5
        };
        plot.line(
            Line::new(
                format!("cluster {}", s.cluster),
                PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]),
            )
            .color(color(c))
            .width(width),
        );
    }
}

/// The edit tool's handles: every wall end, and the turn handle of the wall being
/// dragged (else the selected one); `upp` is layout units per screen point.
fn draw_handles(plot: &mut egui_plot::PlotUi<'_>, scene: &PlanScene, upp: f64) {
    let handle_ends: Vec<[f64; 2]> = scene
        .shown_walls
        .iter()
        .flat_map(|(_, w)| w.ends())
        .map(|p| [p.x, p.y])
        .collect();
    plot.points(
        Points::new("ends", PlotPoints::from(handle_ends))
            .radius(4.0)
            .shape(MarkerShape::Square)
            .color(Color32::WHITE),
    );
    let target = scene.dragged.or(scene.state.selection.wall);
    if let Some((_, w)) = scene.shown_walls.iter().find(|(r, _)| Some(*r) == target) {
        let (m, h) = (mid(w), turn_handle(w, TURN_HANDLE_PX * upp));
        plot.line(
            Line::new("turn", PlotPoints::from(vec![[m.x, m.y], [h.x, h.y]]))
                .color(Color32::WHITE)
                .width(1.0),
        );
        plot.points(
            Points::new("turn handle", PlotPoints::from(vec![[h.x, h.y]]))
                .radius(6.0)
                .shape(MarkerShape::Circle)
                .filled(false)
                .color(Color32::WHITE),
        );
    }
}

/// A dashed line from `a` to `b` (layout x-z) with its length at its middle: the wall
/// being drawn, or the measured distance. `style`: colour, dashes, width in points.
fn span(
    plot: &mut egui_plot::PlotUi<'_>,
    labels: &mut PlanLabels,
    name: &str,
    (a, b): (DVec2, DVec2),
    style: (Color32, LineStyle, f32),
    metres_per_unit: Option<f64>,
) {
    let (colour, dashes, width) = style;
    plot.line(
        Line::new(name, PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]))
            .color(colour)
            .style(dashes)
            .width(width),
    );
    let normal = (b - a).perp();
    labels.add(
        plot,
        format!("{name} length"),
        ((a + b) / 2.0, normal),
        format_length(a.distance(b), metres_per_unit),
        colour,
    );
}
