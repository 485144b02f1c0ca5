//! The bird's-eye panel: wall segments on the layout's x-z plane at one of the paper's
//! steps (projected, rotated, axis-aligned, clustered), coloured by cluster, and the
//! layout's walls with handles to correct them.
//!
//! Tools (keys in brackets): select [Q] (click the nearest segment, Ctrl+click adds,
//! Shift+drag boxes), edit walls [E] (drag a wall's line to move it along its normal,
//! an end to lengthen or shorten it, the round handle to turn it, Shift snapping the
//! turn to 15° and the room's axes; double-click an empty place to start a wall),
//! draw a wall [W] (two clicks) and measure [D] (click two wall ends). Ends and lines
//! snap to the other walls' corners and lines within 10 pixels; Alt turns snapping off.
//! While a handle is dragged the panel shows the layout the edit would give; on release
//! it becomes one [`Edit`], so one drag is one undo step. A side strip shows the floor
//! and ceiling heights: drag a level or type it.

use eframe::egui::{self, Color32, CursorIcon, Key, RichText, Sense, Stroke};
use egui_plot::{
    Line, LineStyle, MarkerShape, Plot, PlotPoint, PlotPoints, PlotTransform, Points, Polygon, Text,
};
use glam::DVec2;

use super::state::{AppState, layout_walls};
use crate::model::{Edit, Layout, RegionRef, Surface, WallEnd, WallGeometry, WallRef};
use crate::render::style::{SELECTED_RGB, cluster_rgb};

mod heights;
mod labels;
mod plan;
#[cfg(test)]
mod tests;

pub use heights::height_strip_ui;
use labels::*;
use plan::*;
pub use plan::{
    corner_end_to_drag, corner_partner, drag_edit, end_position, format_length, snap_point,
};

/// Which step of g2 is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Step {
    /// Segments projected on the floor plane.
    Projected,
    /// After the Manhattan rotation.
    Rotated,
    /// Snapped to their axis.
    AxisAligned,
    /// The clustered walls, over their members.
    #[default]
    Clustered,
}

impl Step {
    /// All steps in order.
    pub const ALL: [Step; 4] = [
        Step::Projected,
        Step::Rotated,
        Step::AxisAligned,
        Step::Clustered,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Step::Projected => "projected",
            Step::Rotated => "rotated",
            Step::AxisAligned => "axis-aligned",
            Step::Clustered => "clustered",
        }
    }
}

/// What a click or drag in the panel does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tool {
    /// Select segments (click, Ctrl+click, Shift+drag a box).
    #[default]
    Select,
    /// Move, turn, lengthen or shorten walls by their handles.
    EditWalls,
    /// Draw a wall the detector missed: two clicks.
    DrawWall,
    /// Pick two wall ends to measure their distance (and give it in metres).
    Measure,
}

impl Tool {
    /// All tools, in toolbar order.
    pub const ALL: [Tool; 4] = [Tool::Select, Tool::EditWalls, Tool::DrawWall, Tool::Measure];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Tool::Select => "select",
            Tool::EditWalls => "edit walls",
            Tool::DrawWall => "draw wall",
            Tool::Measure => "measure",
        }
    }
}

/// A handle drag in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drag {
    /// The wall's line, grabbed at a point (layout x-z): moves along the normal.
    Line {
        /// The wall.
        wall: WallRef,
        /// Where it was grabbed.
        grab: DVec2,
    },
    /// One end: moves along the wall's direction.
    End {
        /// The wall.
        wall: WallRef,
        /// 0 or 1.
        end: usize,
    },
    /// The turn handle: turns the wall about its midpoint.
    Turn {
        /// The wall.
        wall: WallRef,
    },
}

impl Drag {
    fn wall(&self) -> WallRef {
        match self {
            Drag::Line { wall, .. } | Drag::End { wall, .. } | Drag::Turn { wall } => *wall,
        }
    }
}

/// What the panel keeps between frames.
#[derive(Default)]
pub struct BirdseyeState {
    /// The tool in use.
    pub tool: Tool,
    /// Where a Shift+drag box selection started.
    pub box_start: Option<PlotPoint>,
    /// The handle being dragged.
    pub drag: Option<Drag>,
    /// The edit the drag would make now and what it gives (or why it is refused).
    pub preview: Option<(Edit, Result<Layout, String>)>,
    /// The first end of a wall being drawn (layout x-z).
    pub drawing: Option<DVec2>,
    /// Wall ends picked with the measure tool (at most two).
    pub measure: Vec<WallEnd>,
    /// The plot's last screen transform (for hit tests before the plot is drawn, and for
    /// tests that click a layout point).
    pub transform: Option<PlotTransform>,
    /// A level being dragged in the height strip, with its value now (layout y).
    pub level_drag: Option<(Surface, f64)>,
    /// The height strip as last drawn: its rectangle and the layout heights of its
    /// bottom and top.
    pub strip: Option<(egui::Rect, f64, f64)>,
    /// The [`AppState::room_generation`] the plan was last fitted to; `None` fits it on
    /// the next frame (Home, the Fit button).
    pub fitted_room: Option<u64>,
    /// The text labels as last drawn: each one's name (`length 3`, `measured length`)
    /// and its box on screen.
    pub labels: Vec<(String, egui::Rect)>,
}

impl BirdseyeState {
    /// Fits the plan to the room's walls on the next frame.
    pub fn request_fit(&mut self) {
        self.fitted_room = None;
    }

    /// Drops the drag, the wall being drawn and the picked ends (Escape, a new run).
    pub fn cancel(&mut self) {
        self.drag = None;
        self.preview = None;
        self.drawing = None;
        self.measure.clear();
        self.box_start = None;
        self.level_drag = None;
    }

    /// The screen position of layout height `y` on the height strip, as last drawn.
    pub fn level_screen_pos(&self, y: f64) -> Option<egui::Pos2> {
        let (rect, lo, hi) = self.strip?;
        Some(egui::pos2(
            rect.center().x,
            rect.bottom() - ((y - lo) / (hi - lo)) as f32 * rect.height(),
        ))
    }

    /// The screen position of a layout point `(x, z)`, as the panel last drew it.
    pub fn screen_pos(&self, layout_xz: [f64; 2]) -> Option<egui::Pos2> {
        self.transform
            .map(|t| t.position_from_point(&PlotPoint::new(layout_xz[0], layout_xz[1])))
    }
}

/// Why the edit being dragged would be refused, drawn over the plan's top-left corner
/// (wrapped to the plan's width) so that it is read while the pointer is still down.
fn refusal_overlay(ui: &mut egui::Ui, plan: egui::Rect, reason: &str) {
    let area = egui::Rect::from_min_max(
        plan.left_top() + egui::vec2(8.0, 8.0),
        egui::pos2(plan.right() - 8.0, plan.bottom() - 8.0),
    );
    // Drawn after the plot, in its place: on top of it.
    ui.scope_builder(egui::UiBuilder::new().max_rect(area), |ui| {
        egui::Frame::popup(ui.style()).show(ui, |ui| {
            ui.add(
                egui::Label::new(
                    RichText::new(format!("refused: {reason}"))
                        .color(Color32::from_rgb(255, 110, 90)),
                )
                .wrap(),
            );
        });
    });
}

/// What the user did in the panel.
pub enum Picked {
    /// Clicked a segment (or empty space), with Ctrl/Shift toggling.
    Click(Option<RegionRef>, bool),
    /// Box-selected these segments.
    Boxed(Vec<RegionRef>),
    /// Selected a wall of the layout (or none).
    Wall(Option<WallRef>),
    /// Made an edit (a drag released, a wall drawn, a level set).
    Edit(Edit),
    /// Tried something that cannot be done, with the reason.
    Refused(String),
}

fn color(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

/// Draws the panel; `panel` keeps the tool, a drag and a box selection between frames.
pub fn birdseye_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    step: &mut Step,
    show_lengths: &mut bool,
    panel: &mut BirdseyeState,
) -> Option<Picked> {
    ui.horizontal_wrapped(|ui| {
        ui.label("step");
        for s in Step::ALL {
            ui.selectable_value(step, s, s.name());
        }
        ui.separator();
        for (t, key) in Tool::ALL.into_iter().zip(["Q", "E", "W", "D"]) {
            if ui
                .selectable_label(panel.tool == t, t.name())
                .on_hover_text(format!("{} tool ({key})", t.name()))
                .clicked()
            {
                panel.tool = t;
                panel.cancel();
            }
        }
        ui.checkbox(show_lengths, "lengths")
            .on_hover_text("wall lengths on the plan (L)");
        if ui
            .button("Fit")
            .on_hover_text("fit the plan to the room (Home fits every panel)")
            .clicked()
        {
            panel.request_fit();
        }
    });
    ui.label(
        RichText::new(match panel.tool {
            Tool::Select => "click selects, Ctrl+click adds, Shift+drag boxes",
            Tool::EditWalls => {
                "drag a wall to move it, an end to lengthen it (a corner moves with its other wall; Ctrl: the end comes free), the round handle to turn it (Shift: 15°) · double-click: new wall · Delete removes · Alt: no snapping"
            }
            Tool::DrawWall => "click the wall's two ends (Esc cancels) · Alt: no snapping",
            Tool::Measure => "click two wall ends; give their distance in the side bar",
        })
        .small(),
    );
    let clusters = state
        .result
        .as_ref()
        .map(|r| &r.clusters)
        .or(state.partial.clusters.as_deref());
    let Some(clusters) = clusters else {
        ui.label("no walls yet: run the pipeline (Ctrl+R)");
        return None;
    };
    let (shift, alt, command, escape) = ui.input(|i| {
        (
            i.modifiers.shift,
            i.modifiers.alt,
            i.modifiers.command,
            i.key_pressed(Key::Escape),
        )
    });
    if escape {
        panel.cancel();
    }
    let walls = state
        .result
        .as_ref()
        .map(|r| layout_walls(&r.layout))
        .unwrap_or_default();
    let metres_per_unit = state.result.as_ref().and_then(|r| r.layout.metres_per_unit);
    let editing = panel.tool != Tool::Select;
    let show_walls = *step == Step::Clustered || editing;
    // What the pointer is over, from the last frame's transform (the plot must know
    // before it is drawn whether a drag pans it or moves a handle): where the button went
    // down while it is down, so a quick drag off a thin line still moves the line.
    let hover = ui.input(|i| i.pointer.press_origin().or(i.pointer.hover_pos()));
    let over = match (panel.tool, panel.transform, hover) {
        (Tool::EditWalls, Some(t), Some(p)) if t.frame().contains(p) => {
            hit_test(&walls, state.selection.wall, &t, p)
        }
        _ => None,
    };
    if panel.drag.is_some() {
        ui.ctx().set_cursor_icon(CursorIcon::Grabbing);
    } else if over.is_some() {
        ui.ctx().set_cursor_icon(CursorIcon::Grab);
    } else if matches!(panel.tool, Tool::DrawWall | Tool::Measure) {
        ui.ctx().set_cursor_icon(CursorIcon::Crosshair);
    }
    let selected = &state.selection.clusters;
    let step_now = *step;
    let ends = |s: &crate::model::SegmentSteps| match step_now {
        Step::Projected => s.projected,
        Step::Rotated => s.rotated,
        Step::AxisAligned | Step::Clustered => s.snapped,
    };
    // The walls drawn: the preview's while a drag is on and the edit applies.
    let preview_walls = match &panel.preview {
        Some((_, Ok(layout))) => Some(layout_walls(layout)),
        _ => None,
    };
    let shown_walls = preview_walls.as_ref().unwrap_or(&walls);
    let refused = match &panel.preview {
        Some((_, Err(reason))) => Some(reason.clone()),
        _ => None,
    };
    let dragged = panel.drag.map(|d| d.wall());
    let fit = state.result.is_some() && panel.fitted_room != Some(state.room_generation);
    if fit {
        panel.fitted_room = Some(state.room_generation);
    }
    let wheel = ui.input(|i| i.smooth_scroll_delta.y);
    let (drawing, measure) = (panel.drawing, panel.measure.clone());
    let response = Plot::new("birdseye")
        .data_aspect(1.0)
        .allow_drag(!shift && over.is_none() && panel.drag.is_none())
        .allow_boxed_zoom(false)
        .allow_double_click_reset(!editing)
        // The wheel zooms (below), as in the 3D panels; dragging pans.
        .allow_scroll(false)
        .x_axis_label("layout x")
        .y_axis_label("layout z (down)")
        // Room for the ticks' numbers beside the axis label in a narrow (grid) panel.
        .y_axis_min_width(AXIS_MIN_WIDTH_PX)
        // Seen from above in the right-handed, y-up layout frame, with x to the right,
        // z points down the screen (docs/formats.md, "Floor plan").
        .invert_y(true)
        .show(ui, |plot| {
            // Fitted to a room newly shown or on request; else, while editing, the plan
            // holds still: no refitting to walls being moved.
            if fit {
                plot.set_auto_bounds(true);
            } else if editing {
                plot.set_auto_bounds(false);
            }
            if wheel != 0.0 && plot.response().contains_pointer() {
                plot.zoom_bounds_around_hovered(egui::Vec2::splat((wheel * WHEEL_ZOOM).exp()));
            }
            let t = *plot.transform();
            let upp = units_per_px(&t);
            // Labels beside their lines, never over a line or another label: every line
            // drawn is known first (walls, the wall being drawn, the measurement).
            let new_wall = match (drawing, plot.pointer_coordinate()) {
                (Some(start), Some(now)) => {
                    let snap = (!alt).then_some(SNAP_PX * upp);
                    Some((start, snap_point(&walls, DVec2::new(now.x, now.y), snap)))
                }
                _ => None,
            };
            let picked: Vec<DVec2> = measure
                .iter()
                .filter_map(|e| end_position(&walls, *e))
                .collect();
            let measured = match picked[..] {
                [a, b] => Some((a, b)),
                _ => None,
            };
            let mut labels = PlanLabels::new(
                plot.ctx(),
                t,
                show_walls
                    .then_some(shown_walls.iter())
                    .into_iter()
                    .flatten()
                    .map(|(r, w)| {
                        let [a, b] = w.ends();
                        (a, b, if Some(*r) == dragged { 3.0 } else { 4.5 })
                    })
                    .chain(new_wall.map(|(a, b)| (a, b, 1.5)))
                    .chain(measured.map(|(a, b)| (a, b, 1.0))),
            );
            if show_walls {
                for (r, w) in shown_walls {
                    let c = if Some(*r) == state.selection.wall || selected.contains(&w.cluster) {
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
                    .color(color(c).gamma_multiply(if editing { 0.9 } else { 0.6 }))
                    .width(if Some(*r) == dragged { 6.0 } else { 9.0 });
                    if w.drawn.is_some() {
                        line = line.style(LineStyle::dashed_loose());
                    }
                    plot.line(line);
                    if *show_lengths || Some(*r) == dragged {
                        labels.add(
                            plot,
                            format!("length {}", w.cluster),
                            (mid(w), normal_of(w)),
                            format_length(w.length(), metres_per_unit),
                            Color32::WHITE,
                        );
                    }
                }
            }
            if panel.tool == Tool::Select || !show_walls {
                for s in &clusters.segments {
                    let [a, b] = ends(s);
                    let c = if selected.contains(&s.cluster) {
                        SELECTED_RGB
                    } else {
                        cluster_rgb(s.cluster)
                    };
                    let width = if state.selection.segment == Some(s.region) {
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
            if panel.tool == Tool::EditWalls {
                // Handles: every end, and the selected wall's turn handle.
                let handle_ends: Vec<[f64; 2]> = shown_walls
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
                let target = panel.drag.map(|d| d.wall()).or(state.selection.wall);
                if let Some((_, w)) = shown_walls.iter().find(|(r, _)| Some(*r) == target) {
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
            if let Some((start, end)) = new_wall {
                let style = (Color32::WHITE, LineStyle::dashed_loose(), 3.0);
                span(
                    plot,
                    &mut labels,
                    "new wall",
                    (start, end),
                    style,
                    metres_per_unit,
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
                span(plot, &mut labels, "measured", ends, style, metres_per_unit);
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
        });
    let transform = response.transform;
    panel.transform = Some(transform);
    let (pointer, label_boxes) = response.inner;
    panel.labels = label_boxes;
    if let Some(reason) = &refused {
        refusal_overlay(ui, *transform.frame(), reason);
    }
    let r = &response.response;
    let snap = (!alt).then_some(SNAP_PX * units_per_px(&transform));
    match panel.tool {
        Tool::Select => select_tool(ui, r, &transform, pointer, clusters, ends, panel, shift),
        Tool::EditWalls => {
            let press = ui.input(|i| i.pointer.press_origin());
            if r.drag_started()
                && panel.drag.is_none()
                && let Some(p) = press
                && let Some(hit) = hit_test(&walls, state.selection.wall, &transform, p)
            {
                let drag = match hit {
                    Hit::End(i, end) => {
                        let start = transform.value_from_position(p);
                        let moved = pointer.map(|now| DVec2::new(now.x - start.x, now.y - start.y));
                        let (wall, end) = corner_end_to_drag(&walls, walls[i].0, end, moved);
                        Drag::End { wall, end }
                    }
                    Hit::Turn(i) => Drag::Turn { wall: walls[i].0 },
                    Hit::Line(i, grab) => Drag::Line {
                        wall: walls[i].0,
                        grab,
                    },
                };
                panel.drag = Some(drag);
                if state.selection.wall != Some(drag.wall()) {
                    return Some(Picked::Wall(Some(drag.wall())));
                }
            }
            if let Some(drag) = panel.drag {
                if let Some(now) = pointer {
                    let now = DVec2::new(now.x, now.y);
                    match drag_edit(&walls, &drag, now, snap, shift, command) {
                        Some(edit) => {
                            let same = panel.preview.as_ref().is_some_and(|(e, _)| *e == edit);
                            if !same {
                                let result = state.preview(&edit);
                                panel.preview = Some((edit, result));
                            }
                        }
                        None => panel.preview = None,
                    }
                }
                if r.drag_stopped() || !ui.input(|i| i.pointer.any_down()) {
                    panel.drag = None;
                    return match panel.preview.take() {
                        Some((edit, Ok(_))) => Some(Picked::Edit(edit)),
                        Some((_, Err(reason))) => Some(Picked::Refused(reason)),
                        None => None,
                    };
                }
                return None;
            }
            if r.double_clicked()
                && let Some(p) = pointer
                && hit_test(
                    &walls,
                    None,
                    &transform,
                    to_screen(&transform, DVec2::new(p.x, p.y)),
                )
                .is_none()
            {
                panel.drawing = Some(snap_point(&walls, DVec2::new(p.x, p.y), snap));
                panel.tool = Tool::DrawWall;
                return None;
            }
            if r.clicked()
                && let Some(p) = r.interact_pointer_pos()
            {
                let wall = match hit_test(&walls, state.selection.wall, &transform, p) {
                    Some(Hit::End(i, _) | Hit::Turn(i) | Hit::Line(i, _)) => Some(walls[i].0),
                    None => None,
                };
                return Some(Picked::Wall(wall));
            }
            None
        }
        Tool::DrawWall => {
            if (r.clicked() || r.double_clicked())
                && let Some(p) = pointer
            {
                let p = snap_point(&walls, DVec2::new(p.x, p.y), snap);
                match panel.drawing.take() {
                    None => panel.drawing = Some(p),
                    Some(start) if start.distance(p) <= 1e-9 => panel.drawing = Some(start),
                    Some(start) => {
                        return Some(Picked::Edit(Edit::AddWall {
                            id: state.next_drawn_id(),
                            from: [start.x, start.y],
                            to: [p.x, p.y],
                        }));
                    }
                }
            }
            None
        }
        Tool::Measure => {
            if r.clicked()
                && let Some(p) = r.interact_pointer_pos()
            {
                match nearest_end(&walls, &transform, p) {
                    Some(end) => {
                        if panel.measure.len() >= 2 {
                            panel.measure.clear();
                        }
                        if panel.measure.first() != Some(&end) {
                            panel.measure.push(end);
                        }
                    }
                    None => {
                        return Some(Picked::Refused(
                            "measure: click on a wall end (a corner)".into(),
                        ));
                    }
                }
            }
            None
        }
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

/// The select tool: click the nearest segment, Shift+drag a box.
#[allow(clippy::too_many_arguments)]
fn select_tool(
    ui: &egui::Ui,
    r: &egui::Response,
    transform: &PlotTransform,
    pointer: Option<PlotPoint>,
    clusters: &crate::model::Clusters,
    ends: impl Fn(&crate::model::SegmentSteps) -> [DVec2; 2],
    panel: &mut BirdseyeState,
    shift: bool,
) -> Option<Picked> {
    if shift && r.drag_started() {
        panel.box_start = pointer;
    }
    if let Some(start) = panel.box_start
        && r.drag_stopped()
    {
        panel.box_start = None;
        let end = pointer.unwrap_or(start);
        let (x0, x1) = (start.x.min(end.x), start.x.max(end.x));
        let (y0, y1) = (start.y.min(end.y), start.y.max(end.y));
        let inside: Vec<RegionRef> = clusters
            .segments
            .iter()
            .filter(|s| {
                let [a, b] = ends(s);
                let m = (a + b) / 2.0;
                (x0..=x1).contains(&m.x) && (y0..=y1).contains(&m.y)
            })
            .map(|s| s.region)
            .collect();
        return Some(Picked::Boxed(inside));
    }
    if r.clicked()
        && let Some(p) = r.interact_pointer_pos()
    {
        let nearest = clusters
            .segments
            .iter()
            .map(|s| {
                let [a, b] = ends(s);
                (
                    s.region,
                    distance_to_segment(p, to_screen(transform, a), to_screen(transform, b)),
                )
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|(_, d)| *d < 10.0)
            .map(|(r, _)| r);
        return Some(Picked::Click(
            nearest,
            ui.input(|i| i.modifiers.command || i.modifiers.shift),
        ));
    }
    None
}
