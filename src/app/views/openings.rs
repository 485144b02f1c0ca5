//! Openings on the photos: the layout's doors, windows and plain openings outlined where
//! each view sees them, the annotated ones dashed, and the openings tool's rectangle:
//! dragged over a wall, its corners cast onto the wall's plane give the opening's sides
//! and both heights at once ([`crate::edit::opening_draw::opening_from_rectangle`]).

use eframe::egui::{self, Color32, Pos2, Rect, Stroke};
use glam::{DVec2, DVec3};

use super::super::state::{AppState, layout_walls};
use super::ViewsAction;
use crate::geom::Intrinsics;
use crate::model::{Edit, OpeningKind, ViewPlanes};
use crate::render::style::SELECTED_RGB;

/// The screen point of continuous pointmap pixel `pixel` in a photo whose pointmap
/// (at `intrinsics`' resolution) is drawn over `overlay_rect`.
fn pixel_to_screen(overlay_rect: Rect, intrinsics: &crate::geom::Intrinsics, pixel: DVec2) -> Pos2 {
    overlay_rect.min
        + egui::vec2(
            (pixel.x / intrinsics.width as f64) as f32 * overlay_rect.width(),
            (pixel.y / intrinsics.height as f64) as f32 * overlay_rect.height(),
        )
}

/// The continuous pointmap pixel under screen point `pos`.
fn screen_to_pixel(overlay_rect: Rect, intrinsics: &Intrinsics, pos: Pos2) -> DVec2 {
    let local = (pos - overlay_rect.min) / overlay_rect.size();
    DVec2::new(
        local.x as f64 * intrinsics.width as f64,
        local.y as f64 * intrinsics.height as f64,
    )
}

/// The world-frame ray (origin, direction) of view `planes` through screen point `pos`.
fn ray_through(planes: &ViewPlanes, overlay_rect: Rect, pos: Pos2) -> (DVec3, DVec3) {
    let pixel = screen_to_pixel(overlay_rect, &planes.intrinsics, pos);
    let cam = planes.intrinsics.ray(pixel.x, pixel.y);
    (
        planes.world_from_cam.translation,
        planes.world_from_cam.transform_vector(cam),
    )
}

/// Screen points of world corners as view `planes` sees them; `None` when one is behind
/// its camera.
fn corners_on_screen(
    planes: &ViewPlanes,
    overlay_rect: Rect,
    corners: &[DVec3; 4],
) -> Option<Vec<Pos2>> {
    let cam_from_world = planes.world_from_cam.inverse();
    corners
        .iter()
        .map(|c| {
            let pixel = planes
                .intrinsics
                .project(cam_from_world.transform_point(*c))?;
            Some(pixel_to_screen(overlay_rect, &planes.intrinsics, pixel))
        })
        .collect()
}

/// Outlines the layout's openings (the selected one in the selection colour) and the
/// annotated ones (`truth`, world frame of the run, dashed) on the photo of `planes`.
pub(super) fn draw_openings(
    painter: &egui::Painter,
    overlay_rect: Rect,
    planes: &ViewPlanes,
    state: &AppState,
    truth: &[(OpeningKind, [DVec3; 4])],
) {
    let Some(result) = &state.result else { return };
    for o in &result.layout.openings {
        let Some(points) = corners_on_screen(planes, overlay_rect, &o.corners) else {
            continue;
        };
        let colour = if state.selection.opening == Some(o.opening.id) {
            Color32::from_rgb(SELECTED_RGB[0], SELECTED_RGB[1], SELECTED_RGB[2])
        } else {
            Color32::from_rgb(255, 200, 90)
        };
        painter.add(egui::Shape::closed_line(points, Stroke::new(2.5, colour)));
    }
    for (_, corners) in truth {
        let Some(mut points) = corners_on_screen(planes, overlay_rect, corners) else {
            continue;
        };
        points.push(points[0]);
        painter.extend(egui::Shape::dashed_line(
            &points,
            Stroke::new(1.5, Color32::from_rgb(120, 255, 160)),
            6.0,
            4.0,
        ));
    }
}

/// The openings tool's rectangle on the photo of view `view`: started by a drag on it,
/// drawn while the button is down, turned into an [`Edit::AddOpening`] of `kind` on
/// release (or the reason it cannot be).
pub(super) fn rectangle_tool(
    ui: &egui::Ui,
    response: &egui::Response,
    (view, overlay_rect): (usize, Rect),
    kind: OpeningKind,
    state: &AppState,
    started: &mut Option<(usize, Pos2)>,
) -> Option<ViewsAction> {
    let result = state.result.as_ref()?;
    if response.drag_started()
        && let Some(p) = ui.input(|i| i.pointer.press_origin())
    {
        *started = Some((view, p));
    }
    let (from_view, from) = (*started)?;
    if from_view != view {
        return None;
    }
    let now = response
        .interact_pointer_pos()
        .or(ui.input(|i| i.pointer.hover_pos()))?;
    ui.painter_at(overlay_rect).rect_stroke(
        Rect::from_two_pos(from, now),
        0.0,
        Stroke::new(2.0, Color32::from_rgb(255, 200, 90)),
        egui::StrokeKind::Middle,
    );
    if !response.drag_stopped() && ui.input(|i| i.pointer.any_down()) {
        return None;
    }
    *started = None;
    let Some(planes) = result.views().iter().find(|p| p.view == view) else {
        return Some(ViewsAction::Refused(format!(
            "view {view} has no camera in this run: draw the {} in the plan",
            kind.name()
        )));
    };
    let walls = layout_walls(&result.layout);
    let rays = [from, now].map(|p| ray_through(planes, overlay_rect, p));
    Some(
        match crate::edit::opening_draw::opening_from_rectangle(
            state.next_opening_id(),
            kind,
            &result.layout,
            &walls,
            rays,
        ) {
            Ok(opening) => ViewsAction::Edit(Edit::AddOpening { opening }),
            Err(e) => ViewsAction::Refused(format!("view {view}: {e}")),
        },
    )
}
