//! The bird's-eye panel: wall segments on the layout's x-z plane at one of the paper's
//! steps (projected, rotated, axis-aligned, clustered), coloured by cluster, and the
//! layout's walls with handles to correct them.
//!
//! Tools (keys in brackets): select [Q] (click the nearest segment, Ctrl+click adds,
//! Shift+drag boxes), edit walls [E] (drag a wall's line to move it along its normal,
//! an end to lengthen or shorten it, the round handle to turn it, Shift snapping the
//! turn to 15° and the room's axes; double-click an empty place to start a wall),
//! draw a wall [W] (two clicks), openings [O] (two clicks along a wall draw a door, window
//! or plain opening of the toolbar's kind; click one to select it, drag a side or its
//! middle to move it; F flips a door, K changes the kind, Delete removes it; a rectangle
//! dragged on a photo in the Views panel draws one too) and measure [D] (click two wall
//! ends). Ends and lines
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
use crate::model::{Edit, Layout, OpeningKind, RegionRef, Surface, WallEnd, WallGeometry, WallRef};
use crate::render::style::{SELECTED_RGB, cluster_rgb};

mod draw;
mod heights;
mod labels;
mod openings_tool;
mod plan;
#[cfg(test)]
mod tests;
mod tools;

use draw::{PlanScene, draw_plan, segment_ends};
pub use heights::height_strip_ui;
use labels::*;
use openings_tool::{OpeningDrag, opening_hit, openings_tool};
use plan::*;
pub use plan::{
    corner_end_to_drag, corner_partner, drag_edit, end_position, format_length, snap_point,
};
use tools::{PlanInput, draw_wall_tool, edit_walls_tool, measure_tool, select_tool};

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
    /// Draw doors, windows and plain openings (two clicks along a wall), select, move,
    /// re-kind, flip and delete them.
    Openings,
    /// Pick two wall ends to measure their distance (and give it in metres).
    Measure,
}

impl Tool {
    /// All tools, in toolbar order.
    pub const ALL: [Tool; 5] = [
        Tool::Select,
        Tool::EditWalls,
        Tool::DrawWall,
        Tool::Openings,
        Tool::Measure,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Tool::Select => "select",
            Tool::EditWalls => "edit walls",
            Tool::DrawWall => "draw wall",
            Tool::Openings => "openings",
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
    /// The kind the openings tool draws (in the plan and on the photos).
    pub opening_kind: OpeningKind,
    /// The first side of an opening being drawn: its wall and the point on its line
    /// (layout x-z).
    pub opening_start: Option<(WallRef, DVec2)>,
    /// An opening's side or middle being dragged.
    pub opening_drag: Option<OpeningDrag>,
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
        self.opening_start = None;
        self.opening_drag = None;
    }

    /// Previews `edit` (the layout it would give, or why it is refused) unless it is the
    /// edit previewed already: a drag that has not moved costs nothing.
    fn preview_edit(&mut self, state: &AppState, edit: Edit) {
        if self.preview.as_ref().is_none_or(|(e, _)| *e != edit) {
            let result = state.preview(&edit);
            self.preview = Some((edit, result));
        }
    }

    /// On release, the previewed edit given (or why it is refused).
    fn release_preview(&mut self) -> Option<PlanAction> {
        match self.preview.take() {
            Some((edit, Ok(_))) => Some(PlanAction::Edit(edit)),
            Some((_, Err(reason))) => Some(PlanAction::Refused(reason)),
            None => None,
        }
    }

    /// Whether a drag, a wall or opening being drawn or picked ends are in progress
    /// (what Escape cancels before it cancels a run).
    pub fn busy(&self) -> bool {
        self.drag.is_some()
            || self.drawing.is_some()
            || !self.measure.is_empty()
            || self.opening_start.is_some()
            || self.opening_drag.is_some()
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
pub enum PlanAction {
    /// Clicked a segment (or empty space), with Ctrl/Shift toggling.
    Click(Option<RegionRef>, bool),
    /// Box-selected these segments.
    Boxed(Vec<RegionRef>),
    /// Selected a wall of the layout (or none).
    Wall(Option<WallRef>),
    /// Selected an opening by its id (or none).
    Opening(Option<usize>),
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
) -> Option<PlanAction> {
    toolbar_ui(ui, step, show_lengths, panel);
    if state
        .result
        .as_ref()
        .is_some_and(|r| !r.truth_openings.is_empty())
    {
        ui.label(
            RichText::new("green dashes: annotated doors and windows")
                .small()
                .color(Color32::from_rgb(120, 255, 160)),
        );
    }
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
    let editing = panel.tool != Tool::Select;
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
    let over_opening = match (panel.tool, panel.transform, hover, &state.result) {
        (Tool::Openings, Some(t), Some(p), Some(r)) if t.frame().contains(p) => {
            opening_hit(&r.layout, &walls, &t, p).is_some()
        }
        _ => false,
    };
    if panel.drag.is_some() || panel.opening_drag.is_some() {
        ui.ctx().set_cursor_icon(CursorIcon::Grabbing);
    } else if over.is_some() || over_opening {
        ui.ctx().set_cursor_icon(CursorIcon::Grab);
    } else if matches!(panel.tool, Tool::DrawWall | Tool::Measure | Tool::Openings) {
        ui.ctx().set_cursor_icon(CursorIcon::Crosshair);
    }
    // The walls drawn: the preview's while a drag is on and the edit applies.
    let preview_walls = match &panel.preview {
        Some((_, Ok(layout))) => Some(layout_walls(layout)),
        _ => None,
    };
    let refused = match &panel.preview {
        Some((_, Err(reason))) => Some(reason.clone()),
        _ => None,
    };
    let shown_layout = match &panel.preview {
        Some((_, Ok(layout))) => Some(layout),
        _ => state.result.as_ref().map(|r| &r.layout),
    };
    let scene = PlanScene {
        state,
        shown_layout,
        clusters,
        step: *step,
        walls: &walls,
        shown_walls: preview_walls.as_deref().unwrap_or(&walls),
        dragged: panel.drag.map(|d| d.wall()),
        show_walls: *step == Step::Clustered || editing,
        show_lengths: *show_lengths,
        editing,
        snapping: !alt,
        metres_per_unit: state.result.as_ref().and_then(|r| r.layout.metres_per_unit),
    };
    let fit = state.result.is_some() && panel.fitted_room != Some(state.room_generation);
    if fit {
        panel.fitted_room = Some(state.room_generation);
    }
    let wheel = ui.input(|i| i.smooth_scroll_delta.y);
    let response = Plot::new("birdseye")
        .data_aspect(1.0)
        .allow_drag(
            !shift
                && over.is_none()
                && !over_opening
                && panel.drag.is_none()
                && panel.opening_drag.is_none(),
        )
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
            draw_plan(plot, &scene, panel)
        });
    let transform = response.transform;
    panel.transform = Some(transform);
    let (pointer, label_boxes) = response.inner;
    panel.labels = label_boxes;
    if let Some(reason) = &refused {
        refusal_overlay(ui, *transform.frame(), reason);
    }
    let input = PlanInput {
        response: &response.response,
        transform: &transform,
        pointer,
        snap: (!alt).then_some(SNAP_PX * units_per_px(&transform)),
        shift,
        command,
    };
    match panel.tool {
        Tool::Select => select_tool(ui, &input, clusters, *step, panel),
        Tool::EditWalls => edit_walls_tool(ui, &input, state, &walls, panel),
        Tool::DrawWall => draw_wall_tool(&input, state, &walls, panel),
        Tool::Openings => openings_tool(ui, &input, state, &walls, panel),
        Tool::Measure => measure_tool(&input, &walls, panel),
    }
}

/// The panel's toolbar (the step, the tools with their keys, lengths, Fit) and the
/// tool's one-line help.
fn toolbar_ui(
    ui: &mut egui::Ui,
    step: &mut Step,
    show_lengths: &mut bool,
    panel: &mut BirdseyeState,
) {
    ui.horizontal_wrapped(|ui| {
        ui.label("step");
        for s in Step::ALL {
            ui.selectable_value(step, s, s.name());
        }
        ui.separator();
        for (t, key) in Tool::ALL.into_iter().zip(["Q", "E", "W", "O", "D"]) {
            if ui
                .selectable_label(panel.tool == t, t.name())
                .on_hover_text(format!("{} tool ({key})", t.name()))
                .clicked()
            {
                panel.tool = t;
                panel.cancel();
            }
        }
        if panel.tool == Tool::Openings {
            for kind in OpeningKind::ALL {
                if ui
                    .radio(panel.opening_kind == kind, kind.name())
                    .on_hover_text(format!(
                        "the openings tool draws a {} (K changes the selected one's kind)",
                        kind.name()
                    ))
                    .clicked()
                {
                    panel.opening_kind = kind;
                    panel.opening_start = None;
                }
            }
            ui.separator();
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
            Tool::Openings => {
                "click two places on a wall: its sides (Esc cancels) · or drag a rectangle on a wall in a photo (Views) · click an opening to select it, drag a side or its middle · F flips a door · K: next kind · Delete removes"
            }
            Tool::Measure => "click two wall ends; give their distance in the side bar",
        })
        .small(),
    );
}
