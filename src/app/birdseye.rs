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

fn distance_to_segment(p: egui::Pos2, a: egui::Pos2, b: egui::Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-9)).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

fn normal_of(w: &WallGeometry) -> DVec2 {
    DVec2::new(-w.direction.y, w.direction.x)
}

fn mid(w: &WallGeometry) -> DVec2 {
    let [a, b] = w.ends();
    (a + b) / 2.0
}

/// A length with its unit: metres when the layout is metric, else run units.
pub fn format_length(length: f64, metres_per_unit: Option<f64>) -> String {
    match metres_per_unit {
        Some(m) => format!("{:.2} m", length * m),
        None => format!("{length:.2} u"),
    }
}

/// Where the turn handle of a wall sits: off its midpoint along the normal, `reach`
/// layout units away.
fn turn_handle(w: &WallGeometry, reach: f64) -> DVec2 {
    mid(w) + normal_of(w) * reach
}

/// What the pointer is over.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hit {
    End(usize, usize),
    Turn(usize),
    Line(usize, DVec2),
}

/// Pixels within which the pointer is on a handle, and the turn handle's distance.
const HANDLE_PX: f32 = 9.0;
/// Zoom per point of wheel scroll on the plan: the view scales by `exp(points × this)`
/// (a notch of some 50 points zooms by a tenth).
const WHEEL_ZOOM: f32 = 0.002;
const TURN_HANDLE_PX: f64 = 28.0;
/// Pixels within which an end or line snaps.
const SNAP_PX: f64 = 10.0;

fn units_per_px(t: &PlotTransform) -> f64 {
    t.dvalue_dpos()[0].abs()
}

fn to_screen(t: &PlotTransform, p: DVec2) -> egui::Pos2 {
    t.position_from_point(&PlotPoint::new(p.x, p.y))
}

/// The handle under `pointer`: ends and the selected wall's turn handle first, then lines.
fn hit_test(
    walls: &[(WallRef, WallGeometry)],
    selected: Option<WallRef>,
    t: &PlotTransform,
    pointer: egui::Pos2,
) -> Option<Hit> {
    let reach = TURN_HANDLE_PX * units_per_px(t);
    for (i, (r, w)) in walls.iter().enumerate() {
        if Some(*r) == selected && to_screen(t, turn_handle(w, reach)).distance(pointer) < HANDLE_PX
        {
            return Some(Hit::Turn(i));
        }
    }
    let mut best: Option<(f32, Hit)> = None;
    for (i, (_, w)) in walls.iter().enumerate() {
        for (e, p) in w.ends().into_iter().enumerate() {
            let d = to_screen(t, p).distance(pointer);
            if d < HANDLE_PX && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, Hit::End(i, e)));
            }
        }
    }
    if best.is_some() {
        return best.map(|(_, h)| h);
    }
    for (i, (_, w)) in walls.iter().enumerate() {
        let [a, b] = w.ends();
        let d = distance_to_segment(pointer, to_screen(t, a), to_screen(t, b));
        if d < HANDLE_PX - 2.0 && best.is_none_or(|(b, _)| d < b) {
            let p = t.value_from_position(pointer);
            best = Some((d, Hit::Line(i, DVec2::new(p.x, p.y))));
        }
    }
    best.map(|(_, h)| h)
}

/// The value among `candidates` nearest to `value` within `snap`, else `value`.
fn snap_to(value: f64, candidates: impl IntoIterator<Item = f64>, snap: Option<f64>) -> f64 {
    let Some(snap) = snap else { return value };
    candidates
        .into_iter()
        .filter(|c| (c - value).abs() <= snap)
        .min_by(|a, b| (a - value).abs().total_cmp(&(b - value).abs()))
        .unwrap_or(value)
}

/// Where the wall lines `a` and `b` meet, when they are not near parallel.
fn lines_meet(a: &WallGeometry, b: &WallGeometry) -> Option<DVec2> {
    let (na, nb) = (normal_of(a), normal_of(b));
    let det = na.perp_dot(nb);
    if det.abs() < 0.05 {
        return None;
    }
    Some(DVec2::new(
        (a.position * nb.y - na.y * b.position) / det,
        (na.x * b.position - a.position * nb.x) / det,
    ))
}

/// A point put by hand, snapped (within `snap`) to the nearest wall end, else onto the
/// nearest wall line.
pub fn snap_point(walls: &[(WallRef, WallGeometry)], p: DVec2, snap: Option<f64>) -> DVec2 {
    let Some(snap) = snap else { return p };
    let end = walls
        .iter()
        .flat_map(|(_, w)| w.ends())
        .map(|e| (e.distance(p), e))
        .filter(|(d, _)| *d <= snap)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((_, e)) = end {
        return e;
    }
    walls
        .iter()
        .map(|(_, w)| {
            let n = normal_of(w);
            let along = p.dot(w.direction).clamp(w.extent.0, w.extent.1);
            let on = w.direction * along + n * w.position;
            (on.distance(p), on)
        })
        .filter(|(d, _)| *d <= snap)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(p, |(_, on)| on)
}

/// The wall other than `wall` that has an end where `wall`'s end `end` is (their shared
/// corner), if any.
pub fn corner_partner(
    walls: &[(WallRef, WallGeometry)],
    wall: WallRef,
    end: usize,
) -> Option<WallRef> {
    let (_, w) = walls.iter().find(|(r, _)| *r == wall)?;
    let at = w.ends()[end];
    let tolerance = 1e-6 * (1.0 + at.length());
    walls
        .iter()
        .filter(|(r, g)| *r != wall && g.direction.perp_dot(w.direction).abs() > 0.34)
        .find(|(_, g)| g.ends().iter().any(|e| e.distance(at) < tolerance))
        .map(|(r, _)| *r)
}

/// Which of the two walls meeting at a corner an end drag takes: the one whose line the
/// pointer moved along (`moved`, layout x-z) from `wall`'s end `end`, as `(wall, end)`.
/// An end at no corner is `wall`'s own.
pub fn corner_end_to_drag(
    walls: &[(WallRef, WallGeometry)],
    wall: WallRef,
    end: usize,
    moved: Option<DVec2>,
) -> (WallRef, usize) {
    let geometry = |r: WallRef| walls.iter().find(|(x, _)| *x == r).map(|(_, g)| *g);
    let (Some(partner), Some(moved), Some(own)) =
        (corner_partner(walls, wall, end), moved, geometry(wall))
    else {
        return (wall, end);
    };
    let Some(other) = geometry(partner) else {
        return (wall, end);
    };
    if other.direction.dot(moved).abs() <= own.direction.dot(moved).abs() {
        return (wall, end);
    }
    let at = own.ends()[end];
    let [a, b] = other.ends();
    (partner, usize::from(b.distance(at) < a.distance(at)))
}

/// The edit a drag makes with the pointer at `now` (layout x-z): snapped within `snap`
/// layout units to the other walls' ends and lines (`None`: no snapping), and a turn
/// with `shift` snapped to 15° steps of the layout axes (the room's axes are 0° and 90°).
/// An end at a corner moves the corner (the other wall follows) unless `free`.
/// `None` when the drag would change nothing.
pub fn drag_edit(
    walls: &[(WallRef, WallGeometry)],
    drag: &Drag,
    now: DVec2,
    snap: Option<f64>,
    shift: bool,
    free: bool,
) -> Option<Edit> {
    let (wall, w) = walls.iter().find(|(r, _)| *r == drag.wall())?;
    let others = || walls.iter().filter(move |(r, _)| r != wall).map(|(_, g)| g);
    let n = normal_of(w);
    let edit = match *drag {
        Drag::Line { grab, .. } => {
            let raw = w.position + (now - grab).dot(n);
            let candidates = others().flat_map(|o| {
                let parallel = (o.direction.dot(w.direction).abs() > 0.9998)
                    .then(|| normal_of(o).dot(n) * o.position);
                o.ends().into_iter().map(|e| e.dot(n)).chain(parallel)
            });
            let position = snap_to(raw, candidates, snap);
            Edit::MoveWall {
                wall: *wall,
                offset: position - w.position,
            }
        }
        Drag::End { end, .. } => {
            let raw = now.dot(w.direction);
            let candidates = others().flat_map(|o| {
                let meet = lines_meet(w, o).map(|x| x.dot(w.direction));
                o.ends().into_iter().map(|e| e.dot(w.direction)).chain(meet)
            });
            let with = corner_partner(walls, *wall, end).filter(|_| !free);
            let others_now = || {
                walls
                    .iter()
                    .filter(move |(r, _)| r != wall && Some(*r) != with)
                    .map(|(_, g)| g)
            };
            // A corner moving along the wall snaps to the other walls, not to the wall
            // that follows it.
            let candidates: Vec<f64> = if with.is_some() {
                others_now()
                    .flat_map(|o| {
                        let meet = lines_meet(w, o).map(|x| x.dot(w.direction));
                        o.ends().into_iter().map(|e| e.dot(w.direction)).chain(meet)
                    })
                    .collect()
            } else {
                candidates.collect()
            };
            Edit::MoveWallEnd {
                wall: *wall,
                end,
                along: snap_to(raw, candidates, snap),
                with,
            }
        }
        Drag::Turn { .. } => {
            let towards = now - mid(w);
            if towards.length() < 1e-9 {
                return None;
            }
            // The handle sits on the normal: the wall's direction is a quarter turn back.
            let mut target = towards.y.atan2(towards.x) - std::f64::consts::FRAC_PI_2;
            if shift {
                let step = 15f64.to_radians();
                target = (target / step).round() * step;
            }
            let current = w.direction.y.atan2(w.direction.x);
            let mut delta = target - current;
            // A wall is a line: a half turn is no turn.
            let pi = std::f64::consts::PI;
            delta = (delta + pi).rem_euclid(2.0 * pi) - pi;
            if delta > pi / 2.0 {
                delta -= pi;
            } else if delta < -pi / 2.0 {
                delta += pi;
            }
            Edit::RotateWall {
                wall: *wall,
                angle_rad: delta,
            }
        }
    };
    let nothing = match &edit {
        Edit::MoveWall { offset, .. } => offset.abs() < 1e-9,
        Edit::MoveWallEnd { end, along, .. } => {
            let current = if *end == 0 { w.extent.0 } else { w.extent.1 };
            (along - current).abs() < 1e-9
        }
        Edit::RotateWall { angle_rad, .. } => angle_rad.abs() < 1e-9,
        _ => false,
    };
    (!nothing).then_some(edit)
}

/// The wall end nearest to `pointer` within 12 pixels.
fn nearest_end(
    walls: &[(WallRef, WallGeometry)],
    t: &PlotTransform,
    pointer: egui::Pos2,
) -> Option<WallEnd> {
    walls
        .iter()
        .flat_map(|(r, w)| {
            w.ends()
                .into_iter()
                .enumerate()
                .map(move |(e, p)| (WallEnd { wall: *r, end: e }, p))
        })
        .map(|(we, p)| (to_screen(t, p).distance(pointer), we))
        .filter(|(d, _)| *d < 12.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, we)| we)
}

/// The position of a wall end in a layout.
pub fn end_position(walls: &[(WallRef, WallGeometry)], end: WallEnd) -> Option<DVec2> {
    let (_, w) = walls.iter().find(|(r, _)| *r == end.wall)?;
    w.ends().get(end.end).copied()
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

/// The plan's text labels, each placed on screen beside its line, clear of every line
/// drawn and of the labels before it ([`crate::geom::LabelPlacer`] in screen points).
struct PlanLabels {
    placer: crate::geom::LabelPlacer,
    transform: PlotTransform,
    font: egui::FontId,
    ctx: egui::Context,
    names: Vec<String>,
}

impl PlanLabels {
    /// Labels for a plan drawn with `transform` whose lines are `lines` (layout x-z ends,
    /// half the stroke width in points).
    fn new(
        ctx: &egui::Context,
        transform: PlotTransform,
        lines: impl Iterator<Item = (DVec2, DVec2, f64)>,
    ) -> Self {
        let screen = |p: DVec2| {
            let s = transform.position_from_point(&PlotPoint::new(p.x, p.y));
            DVec2::new(s.x as f64, s.y as f64)
        };
        Self {
            placer: crate::geom::LabelPlacer::new(
                lines.map(|(a, b, half)| (screen(a), screen(b), half)),
            ),
            transform,
            font: egui::TextStyle::Body.resolve(&ctx.global_style()),
            ctx: ctx.clone(),
            names: Vec::new(),
        }
    }

    /// Draws `text` beside the line through `at` (layout x-z) with normal `normal`.
    fn add(
        &mut self,
        plot: &mut egui_plot::PlotUi<'_>,
        name: String,
        (at, normal): (DVec2, DVec2),
        text: String,
        colour: Color32,
    ) {
        let t = &self.transform;
        let screen = |p: DVec2| t.position_from_point(&PlotPoint::new(p.x, p.y));
        let (s0, s1) = (screen(at), screen(at + normal));
        let size = self.ctx.fonts_mut(|f| {
            f.layout_no_wrap(text.clone(), self.font.clone(), colour)
                .size()
        }) + egui::vec2(LABEL_PAD_PX, LABEL_PAD_PX);
        let centre = self.placer.place(
            DVec2::new(s0.x as f64, s0.y as f64),
            DVec2::new((s1.x - s0.x) as f64, (s1.y - s0.y) as f64),
            DVec2::new(size.x as f64, size.y as f64),
            2.0,
        );
        let value = t.value_from_position(egui::pos2(centre.x as f32, centre.y as f32));
        plot.text(
            Text::new(
                name.clone(),
                value,
                RichText::new(text)
                    .color(colour)
                    .background_color(Color32::from_black_alpha(160)),
            )
            .anchor(egui::Align2::CENTER_CENTER),
        );
        self.names.push(name);
    }

    /// The labels' names with their screen boxes, in the order drawn.
    fn into_boxes(self) -> Vec<(String, egui::Rect)> {
        self.names
            .into_iter()
            .zip(self.placer.placed())
            .map(|(name, b)| {
                let rect = egui::Rect::from_min_max(
                    egui::pos2(b.min.x as f32, b.min.y as f32),
                    egui::pos2(b.max.x as f32, b.max.y as f32),
                );
                (name, rect)
            })
            .collect()
    }
}

/// The plan's y axis is at least this wide (points): its label and the ticks' numbers
/// side by side.
const AXIS_MIN_WIDTH_PX: f32 = 46.0;

/// Room around a label's text for its dark background, in points (both axes together).
const LABEL_PAD_PX: f32 = 4.0;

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

/// The height strip beside the plan: the floor and ceiling levels (layout y), each
/// draggable, with fields to type them. Returns a [`Edit::SetHeight`] when one is set.
pub fn height_strip_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    panel: &mut BirdseyeState,
) -> Option<Picked> {
    let layout = &state.result.as_ref()?.layout;
    let (floor, ceiling) = (layout.floor_y?, layout.ceiling_y?);
    let unit = layout.metres_per_unit;
    let mut picked = None;
    ui.label(RichText::new("heights").strong());
    if let Some(p) = height_field(ui, Surface::Ceiling, ceiling, unit) {
        picked = Some(p);
    }
    // The strip: the two levels over a scale from a little under the floor to a little
    // over the ceiling; drag a level.
    let height = (ui.available_height() - 60.0).clamp(80.0, 400.0);
    let (rect, response) = ui.allocate_exact_size(egui::vec2(64.0, height), Sense::drag());
    let margin = (ceiling - floor).abs().max(1e-6) * 0.25;
    let (lo, hi) = (floor - margin, ceiling + margin);
    let y_of = |v: f64| rect.bottom() - ((v - lo) / (hi - lo)) as f32 * rect.height();
    let v_of = |y: f32| lo + ((rect.bottom() - y) / rect.height()) as f64 * (hi - lo);
    panel.strip = Some((rect, lo, hi));
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(30));
    let (mut floor_shown, mut ceiling_shown) = (floor, ceiling);
    if let Some((surface, v)) = panel.level_drag {
        match surface {
            Surface::Floor => floor_shown = v,
            Surface::Ceiling => ceiling_shown = v,
        }
    }
    for (v, name, c) in [
        (ceiling_shown, "ceiling", Color32::from_rgb(120, 170, 255)),
        (floor_shown, "floor", Color32::from_rgb(200, 160, 100)),
    ] {
        let y = y_of(v);
        painter.line_segment(
            [
                egui::pos2(rect.left() + 4.0, y),
                egui::pos2(rect.right() - 4.0, y),
            ],
            Stroke::new(3.0, c),
        );
        painter.text(
            egui::pos2(rect.left() + 6.0, y - 2.0),
            egui::Align2::LEFT_BOTTOM,
            name,
            egui::FontId::proportional(11.0),
            c,
        );
    }
    let gap = format_length(ceiling_shown - floor_shown, unit);
    painter.text(
        rect.center(),
        egui::Align2::CENTER_CENTER,
        gap,
        egui::FontId::proportional(11.0),
        Color32::WHITE,
    );
    if response.drag_started()
        && let Some(p) = ui.input(|i| i.pointer.press_origin())
    {
        let surface = if (p.y - y_of(ceiling)).abs() < (p.y - y_of(floor)).abs() {
            Surface::Ceiling
        } else {
            Surface::Floor
        };
        panel.level_drag = Some((surface, v_of(p.y)));
    }
    if let Some((surface, _)) = panel.level_drag {
        if let Some(p) = response.interact_pointer_pos() {
            panel.level_drag = Some((surface, v_of(p.y)));
        }
        if response.drag_stopped() {
            let (surface, y) = panel.level_drag.take()?;
            picked = Some(Picked::Edit(Edit::SetHeight { surface, y }));
        }
    }
    if let Some(p) = height_field(ui, Surface::Floor, floor, unit) {
        picked = Some(p);
    }
    picked
}

/// A field for a level: shows `value` (layout y) in metres when `unit` (metres per run
/// unit) is known, else in run units, takes a typed or dragged one, and gives the edit
/// (in layout y) once the drag ends or Enter is pressed.
fn height_field(
    ui: &mut egui::Ui,
    surface: Surface,
    value: f64,
    unit: Option<f64>,
) -> Option<Picked> {
    let name = match surface {
        Surface::Floor => "floor",
        Surface::Ceiling => "ceiling",
    };
    let id = ui.scope_id().with(("height field", name));
    // Shown (and typed) in the unit every other length is shown in: metres once the
    // scale is known, else run units.
    let (factor, suffix) = match unit {
        Some(m) => (m, " m"),
        None => (1.0, " u"),
    };
    let mut shown = ui.data(|d| d.get_temp::<f64>(id)).unwrap_or(value * factor);
    ui.label(name);
    let response = ui
        .add(
            egui::DragValue::new(&mut shown)
                .speed(0.01)
                .max_decimals(3)
                .suffix(suffix),
        )
        .on_hover_text(format!(
            "{name} height, layout y, in {}; drag or type, Enter sets it",
            if unit.is_some() {
                "metres"
            } else {
                "run units (no scale given yet)"
            }
        ));
    let committed = response.drag_stopped()
        || response.lost_focus()
        || (response.has_focus() && ui.input(|i| i.key_pressed(Key::Enter)));
    if committed {
        ui.data_mut(|d| d.remove::<f64>(id));
        let y = shown / factor;
        return ((y - value).abs() > 1e-9).then_some(Picked::Edit(Edit::SetHeight { surface, y }));
    }
    if response.dragged() || response.has_focus() {
        ui.data_mut(|d| d.insert_temp(id, shown));
    } else {
        ui.data_mut(|d| d.remove::<f64>(id));
    }
    None
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]
    use super::*;

    fn wall(
        direction: DVec2,
        position: f64,
        extent: (f64, f64),
        id: usize,
    ) -> (WallRef, WallGeometry) {
        (
            WallRef::Drawn(id),
            WallGeometry {
                direction,
                position,
                extent,
                height: (0.0, 2.5),
                cluster: id,
                drawn: Some(id),
            },
        )
    }

    /// A 4 × 3 box: bottom (z = 0), right (x = 4), top (z = 3), left (x = 0).
    fn square() -> Vec<(WallRef, WallGeometry)> {
        vec![
            wall(DVec2::X, 0.0, (0.0, 4.0), 0),
            wall(DVec2::Y, -4.0, (0.0, 3.0), 1),
            wall(DVec2::X, 3.0, (0.0, 4.0), 2),
            wall(DVec2::Y, 0.0, (0.0, 3.0), 3),
        ]
    }

    #[test]
    fn a_line_drag_moves_along_the_normal_and_snaps_to_corners_and_parallel_lines() {
        let walls = square();
        let drag = Drag::Line {
            wall: WallRef::Drawn(0),
            grab: DVec2::new(2.0, 0.0),
        };
        // No snapping: the offset is the pointer's move along the normal (0, 1).
        let e = drag_edit(&walls, &drag, DVec2::new(2.7, 1.23), None, false, false).unwrap();
        assert_eq!(
            e,
            Edit::MoveWall {
                wall: WallRef::Drawn(0),
                offset: 1.23
            }
        );
        // Within the snap distance of the parallel top wall's line (z = 3): onto it.
        let e = drag_edit(
            &walls,
            &drag,
            DVec2::new(2.0, 2.95),
            Some(0.1),
            false,
            false,
        )
        .unwrap();
        assert_eq!(
            e,
            Edit::MoveWall {
                wall: WallRef::Drawn(0),
                offset: 3.0
            }
        );
        // Back where it was: no edit.
        assert!(
            drag_edit(
                &walls,
                &drag,
                DVec2::new(1.0, 0.02),
                Some(0.1),
                false,
                false
            )
            .is_none()
        );
    }

    #[test]
    fn an_end_drag_snaps_to_where_another_wall_line_meets_it() {
        let mut walls = square();
        walls.push(wall(DVec2::Y, -2.5, (1.0, 2.0), 4)); // a short wall at x = 2.5
        let drag = Drag::End {
            wall: WallRef::Drawn(0),
            end: 1,
        };
        let e = drag_edit(
            &walls,
            &drag,
            DVec2::new(2.55, 0.3),
            Some(0.1),
            false,
            false,
        )
        .unwrap();
        assert_eq!(
            e,
            Edit::MoveWallEnd {
                wall: WallRef::Drawn(0),
                end: 1,
                along: 2.5,
                with: Some(WallRef::Drawn(1)),
            },
            "the end at the corner (4, 0) moves the right wall with it"
        );
        // With Ctrl the end comes free of the corner.
        let e = drag_edit(&walls, &drag, DVec2::new(2.55, 0.3), Some(0.1), false, true).unwrap();
        assert!(matches!(e, Edit::MoveWallEnd { with: None, .. }), "{e:?}");
        // An end at no corner has no partner.
        let free_end = wall(DVec2::X, 1.5, (1.0, 2.0), 5);
        let mut alone = walls.clone();
        alone.push(free_end);
        assert_eq!(corner_partner(&alone, WallRef::Drawn(5), 0), None);
        assert_eq!(
            corner_partner(&alone, WallRef::Drawn(0), 0),
            Some(WallRef::Drawn(3))
        );
        // At the corner (4, 0) of the bottom and right walls, a drag along x takes the
        // bottom wall's end 1, a drag along z the right wall's end 0.
        let bottom = (WallRef::Drawn(0), 1);
        let right = (WallRef::Drawn(1), 0);
        for start in [bottom, right] {
            let take = |m: DVec2| corner_end_to_drag(&walls, start.0, start.1, Some(m));
            assert_eq!(take(DVec2::new(-0.3, 0.02)), bottom);
            assert_eq!(take(DVec2::new(0.02, 0.3)), right);
        }
        let e = drag_edit(&walls, &drag, DVec2::new(2.55, 0.3), None, false, false).unwrap();
        let Edit::MoveWallEnd { along, .. } = e else {
            panic!("{e:?}")
        };
        assert!((along - 2.55).abs() < 1e-12);
    }

    #[test]
    fn a_turn_with_shift_snaps_to_15_degrees_and_a_half_turn_is_none() {
        let walls = square();
        let drag = Drag::Turn {
            wall: WallRef::Drawn(0),
        };
        // The handle is on the normal (0, 1) over the middle (2, 0); the pointer at 20°
        // past the normal turns the wall by 20°, or by 15° with Shift.
        let at = |deg: f64| DVec2::new(2.0, 0.0) + DVec2::from_angle((90.0 + deg).to_radians());
        let angle = |e: Edit| match e {
            Edit::RotateWall { angle_rad, .. } => angle_rad.to_degrees(),
            other => panic!("{other:?}"),
        };
        assert!(
            (angle(drag_edit(&walls, &drag, at(20.0), None, false, false).unwrap()) - 20.0).abs()
                < 1e-9
        );
        assert!(
            (angle(drag_edit(&walls, &drag, at(20.0), None, true, false).unwrap()) - 15.0).abs()
                < 1e-9
        );
        assert!(
            (angle(drag_edit(&walls, &drag, at(-100.0), None, false, false).unwrap()) - 80.0).abs()
                < 1e-9
        );
        assert!(drag_edit(&walls, &drag, at(180.0), None, true, false).is_none());
    }

    #[test]
    fn a_drawn_point_snaps_to_an_end_first_then_onto_a_line() {
        let walls = square();
        assert_eq!(
            snap_point(&walls, DVec2::new(3.95, 0.04), Some(0.1)),
            DVec2::new(4.0, 0.0)
        );
        assert_eq!(
            snap_point(&walls, DVec2::new(2.0, 0.07), Some(0.1)),
            DVec2::new(2.0, 0.0)
        );
        let free = DVec2::new(2.0, 1.5);
        assert_eq!(snap_point(&walls, free, Some(0.1)), free);
        assert_eq!(
            snap_point(&walls, DVec2::new(2.0, 0.07), None),
            DVec2::new(2.0, 0.07)
        );
    }

    #[test]
    fn lengths_read_in_metres_when_the_scale_is_known() {
        assert_eq!(format_length(2.0, Some(1.6)), "3.20 m");
        assert_eq!(format_length(2.0, None), "2.00 u");
    }
}
