//! What a click or a drag on the plan does with each tool: select segments, drag a
//! wall's handles, draw a wall, pick two ends to measure.

use super::*;
use crate::model::Clusters;

/// The pointer on the plan this frame, as the tools read it.
pub(super) struct PlanInput<'a> {
    /// The plot's response.
    pub(super) response: &'a egui::Response,
    /// The plot's transform as drawn this frame.
    pub(super) transform: &'a PlotTransform,
    /// The pointer's plot position (layout x-z), if over the plot.
    pub(super) pointer: Option<PlotPoint>,
    /// The snapping distance (layout units), `None` with Alt held.
    pub(super) snap: Option<f64>,
    /// Shift held.
    pub(super) shift: bool,
    /// Ctrl (Cmd) held.
    pub(super) command: bool,
}

/// The select tool: click the nearest segment (at g2's step `step`), Shift+drag a box.
pub(super) fn select_tool(
    ui: &egui::Ui,
    input: &PlanInput,
    clusters: &Clusters,
    step: Step,
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let (r, pointer) = (input.response, input.pointer);
    if input.shift && r.drag_started() {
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
                let [a, b] = segment_ends(step, s);
                let m = (a + b) / 2.0;
                (x0..=x1).contains(&m.x) && (y0..=y1).contains(&m.y)
            })
            .map(|s| s.region)
            .collect();
        return Some(PlanAction::Boxed(inside));
    }
    if r.clicked()
        && let Some(p) = r.interact_pointer_pos()
    {
        let nearest = clusters
            .segments
            .iter()
            .map(|s| {
                let [a, b] = segment_ends(step, s);
                (
                    s.region,
                    distance_to_segment(
                        p,
                        to_screen(input.transform, a),
                        to_screen(input.transform, b),
                    ),
                )
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|(_, d)| *d < 10.0)
            .map(|(r, _)| r);
        return Some(PlanAction::Click(
            nearest,
            ui.input(|i| i.modifiers.command || i.modifiers.shift),
        ));
    }
    None
}

/// The edit-walls tool: a drag on a handle previews its edit every frame and gives it on
/// release (or the reason it is refused); a double-click on an empty place starts a wall;
/// a click selects the wall under the pointer.
pub(super) fn edit_walls_tool(
    ui: &egui::Ui,
    input: &PlanInput,
    state: &AppState,
    walls: &[(WallRef, WallGeometry)],
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let (r, transform, pointer) = (input.response, input.transform, input.pointer);
    let press = ui.input(|i| i.pointer.press_origin());
    if r.drag_started()
        && panel.drag.is_none()
        && let Some(p) = press
        && let Some(hit) = hit_test(walls, state.selection.wall, transform, p)
    {
        let drag = match hit {
            Hit::End(i, end) => {
                let start = transform.value_from_position(p);
                let moved = pointer.map(|now| DVec2::new(now.x - start.x, now.y - start.y));
                let (wall, end) = corner_end_to_drag(walls, walls[i].0, end, moved);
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
            return Some(PlanAction::Wall(Some(drag.wall())));
        }
    }
    if let Some(drag) = panel.drag {
        if let Some(now) = pointer {
            let now = DVec2::new(now.x, now.y);
            match drag_edit(walls, &drag, now, input.snap, input.shift, input.command) {
                Some(edit) => panel.preview_edit(state, edit),
                None => panel.preview = None,
            }
        }
        if r.drag_stopped() || !ui.input(|i| i.pointer.any_down()) {
            panel.drag = None;
            return panel.release_preview();
        }
        return None;
    }
    if r.double_clicked()
        && let Some(p) = pointer
        && hit_test(
            walls,
            None,
            transform,
            to_screen(transform, DVec2::new(p.x, p.y)),
        )
        .is_none()
    {
        panel.drawing = Some(snap_point(walls, DVec2::new(p.x, p.y), input.snap));
        panel.tool = Tool::DrawWall;
        return None;
    }
    if r.clicked()
        && let Some(p) = r.interact_pointer_pos()
    {
        let wall = match hit_test(walls, state.selection.wall, transform, p) {
            Some(Hit::End(i, _) | Hit::Turn(i) | Hit::Line(i, _)) => Some(walls[i].0),
            None => None,
        };
        return Some(PlanAction::Wall(wall));
    }
    None
}

/// The draw-wall tool: the first click (snapped) starts the wall, the second at another
/// place gives it.
pub(super) fn draw_wall_tool(
    input: &PlanInput,
    state: &AppState,
    walls: &[(WallRef, WallGeometry)],
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let r = input.response;
    if (r.clicked() || r.double_clicked())
        && let Some(p) = input.pointer
    {
        let p = snap_point(walls, DVec2::new(p.x, p.y), input.snap);
        match panel.drawing.take() {
            None => panel.drawing = Some(p),
            Some(start) if start.distance(p) <= 1e-9 => panel.drawing = Some(start),
            Some(start) => {
                return Some(PlanAction::Edit(Edit::AddWall {
                    id: state.next_drawn_id(),
                    from: [start.x, start.y],
                    to: [p.x, p.y],
                }));
            }
        }
    }
    None
}

/// The measure tool: a click picks the nearest wall end (a third click starts again);
/// a click away from every end is refused with the reason.
pub(super) fn measure_tool(
    input: &PlanInput,
    walls: &[(WallRef, WallGeometry)],
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let r = input.response;
    if r.clicked()
        && let Some(p) = r.interact_pointer_pos()
    {
        match nearest_end(walls, input.transform, p) {
            Some(end) => {
                if panel.measure.len() >= 2 {
                    panel.measure.clear();
                }
                if panel.measure.first() != Some(&end) {
                    panel.measure.push(end);
                }
            }
            None => {
                return Some(PlanAction::Refused(
                    "measure: click on a wall end (a corner)".into(),
                ));
            }
        }
    }
    None
}
