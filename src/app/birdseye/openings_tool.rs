//! The openings tool on the plan: two clicks along a wall draw a door, window or plain
//! opening (the toolbar's kind), a click on an opening selects it, a drag on one of its
//! sides moves that side and a drag on its middle slides it along its wall; every drag
//! is previewed and becomes one [`Edit::MoveOpening`] on release.

use super::*;
use crate::edit::opening_draw::{along_wall, opening_from_plan};
use crate::model::{LayoutOpening, Opening};

/// An opening's side or middle being dragged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OpeningDrag {
    /// One side (0 or 1) of opening `id` follows the pointer along its wall.
    Side {
        /// The opening's id.
        id: usize,
        /// Which side.
        side: usize,
    },
    /// The whole opening slides along its wall, its width kept.
    Middle {
        /// The opening's id.
        id: usize,
        /// Where along the wall it was grabbed (run units from the wall's end 0).
        grab_along: f64,
    },
}

/// A layout point (x-z) `along` run units from the wall's end 0.
pub(super) fn point_along(wall: &WallGeometry, along: f64) -> DVec2 {
    wall.direction * (wall.extent.0 + along) + normal_of(wall) * wall.position
}

/// The layout's openings with their walls' geometry.
pub(super) fn openings_with_walls<'a>(
    layout: &'a Layout,
    walls: &'a [(WallRef, WallGeometry)],
) -> impl Iterator<Item = (&'a LayoutOpening, &'a WallGeometry)> + 'a {
    layout.openings.iter().filter_map(move |o| {
        let wall = walls.iter().find(|(r, _)| *r == o.opening.wall)?;
        Some((o, &wall.1))
    })
}

/// The opening part under screen point `pointer`: a side within the handle's reach
/// first, then the span between its sides.
pub(super) fn opening_hit(
    layout: &Layout,
    walls: &[(WallRef, WallGeometry)],
    t: &PlotTransform,
    pointer: egui::Pos2,
) -> Option<OpeningDrag> {
    let mut best: Option<(f32, OpeningDrag)> = None;
    for (o, wall) in openings_with_walls(layout, walls) {
        let id = o.opening.id;
        let sides = o.opening.along.map(|a| to_screen(t, point_along(wall, a)));
        for (side, p) in sides.iter().enumerate() {
            let d = p.distance(pointer);
            if d < HANDLE_PX && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, OpeningDrag::Side { id, side }));
            }
        }
    }
    if best.is_some() {
        return best.map(|(_, h)| h);
    }
    for (o, wall) in openings_with_walls(layout, walls) {
        let [a, b] = o.opening.along.map(|a| to_screen(t, point_along(wall, a)));
        let d = distance_to_segment(pointer, a, b);
        if d < HANDLE_PX && best.is_none_or(|(b, _)| d < b) {
            let p = t.value_from_position(pointer);
            let grab_along = along_wall(wall, DVec2::new(p.x, p.y));
            best = Some((
                d,
                OpeningDrag::Middle {
                    id: o.opening.id,
                    grab_along,
                },
            ));
        }
    }
    best.map(|(_, h)| h)
}

fn drag_id(drag: &OpeningDrag) -> usize {
    match drag {
        OpeningDrag::Side { id, .. } | OpeningDrag::Middle { id, .. } => *id,
    }
}

/// The sides a drag gives with the pointer at `now` (layout x-z): a side follows it
/// along the wall, the middle slides the opening, kept inside the wall.
fn dragged_sides(
    opening: &Opening,
    wall: &WallGeometry,
    drag: &OpeningDrag,
    now: DVec2,
) -> [f64; 2] {
    let at = along_wall(wall, now);
    match *drag {
        OpeningDrag::Side { side, .. } => {
            let mut along = opening.along;
            along[side] = at;
            [along[0].min(along[1]), along[0].max(along[1])]
        }
        OpeningDrag::Middle { grab_along, .. } => {
            let width = opening.width();
            let start =
                (opening.along[0] + at - grab_along).clamp(0.0, (wall.length() - width).max(0.0));
            [start, start + width]
        }
    }
}

/// The openings tool: see the module's doc.
pub(super) fn openings_tool(
    ui: &egui::Ui,
    input: &PlanInput,
    state: &AppState,
    walls: &[(WallRef, WallGeometry)],
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let (r, transform, pointer) = (input.response, input.transform, input.pointer);
    let layout = &state.result.as_ref()?.layout;
    let press = ui.input(|i| i.pointer.press_origin());
    if r.drag_started()
        && panel.opening_drag.is_none()
        && let Some(p) = press
        && let Some(hit) = opening_hit(layout, walls, transform, p)
    {
        panel.opening_drag = Some(hit);
        panel.opening_start = None;
        if state.selection.opening != Some(drag_id(&hit)) {
            return Some(PlanAction::Opening(Some(drag_id(&hit))));
        }
    }
    if let Some(drag) = panel.opening_drag {
        let dragged =
            openings_with_walls(layout, walls).find(|(o, _)| o.opening.id == drag_id(&drag));
        if let (Some(now), Some((o, wall))) = (pointer, dragged) {
            let along = dragged_sides(&o.opening, wall, &drag, DVec2::new(now.x, now.y));
            let edit = Edit::MoveOpening {
                id: o.opening.id,
                along,
            };
            panel.preview_edit(state, edit);
        }
        if r.drag_stopped() || !ui.input(|i| i.pointer.any_down()) {
            panel.opening_drag = None;
            // A drag that left the opening where it was is no edit.
            if let Some((Edit::MoveOpening { along, .. }, _)) = &panel.preview
                && dragged.is_some_and(|(o, _)| o.opening.along == *along)
            {
                panel.preview = None;
            }
            return panel.release_preview();
        }
        return None;
    }
    if !r.clicked() {
        return None;
    }
    let p = r.interact_pointer_pos()?;
    if panel.opening_start.is_none()
        && let Some(hit) = opening_hit(layout, walls, transform, p)
    {
        return Some(PlanAction::Opening(Some(drag_id(&hit))));
    }
    let at = transform.value_from_position(p);
    let at = DVec2::new(at.x, at.y);
    if let Some((wall_ref, start)) = panel.opening_start.take() {
        let Some((_, wall)) = walls.iter().find(|(w, _)| *w == wall_ref) else {
            return Some(PlanAction::Refused(format!(
                "{} is no longer in the layout",
                wall_ref.describe()
            )));
        };
        return Some(
            match opening_from_plan(
                state.next_opening_id(),
                panel.opening_kind,
                (wall_ref, wall),
                [start, at],
                layout.metres_per_unit,
            ) {
                Ok(opening) => PlanAction::Edit(Edit::AddOpening { opening }),
                Err(e) => PlanAction::Refused(e.to_string()),
            },
        );
    }
    match hit_test(walls, None, transform, p) {
        Some(Hit::End(i, _) | Hit::Line(i, _) | Hit::Turn(i)) => {
            let (wall_ref, wall) = walls[i];
            let on_line = point_along(&wall, along_wall(&wall, at));
            panel.opening_start = Some((wall_ref, on_line));
            Some(PlanAction::Opening(None))
        }
        None => Some(PlanAction::Refused(format!(
            "click on a wall's line to start a {}",
            panel.opening_kind.name()
        ))),
    }
}
