//! The Views panel: every photo with its plane regions over it, coloured by what they
//! now are (wall cluster, floor, ceiling, unused), occlusion lines in red, hover names
//! the region, click selects its wall, zoom with the slider or Ctrl+scroll. The layout's
//! openings are outlined on the photos; with the plan's openings tool a rectangle dragged
//! over a wall draws one ([`openings`]).
//!
//! The photos' and overlays' pixels are built on a worker thread (50 photos of 1280 × 720
//! take a good part of a second); the UI thread only uploads what changed: an overlay is
//! rebuilt only for a view whose region colours or occlusion lines changed.

use eframe::egui::{self, Color32, Rect, RichText, Sense, TextureHandle, pos2, vec2};

use super::state::AppState;
use crate::model::{Edit, OpeningKind, RegionKind, RegionRef};
use crate::render::style::{RegionRole, region_roles};

mod openings;
mod textures;
pub use textures::ViewTextures;

/// What the user did in the views panel.
pub enum ViewsAction {
    /// Clicked a region (or a photo outside every region), with Ctrl/Shift toggling.
    Click(Option<RegionRef>, bool),
    /// Chose another kind for a region in its context menu (right click).
    SetKind(RegionRef, RegionKind),
    /// Drew an opening with the openings tool's rectangle.
    Edit(Edit),
    /// Tried something that cannot be done, with the reason.
    Refused(String),
}

/// Draws the panel; returns a click on a region, a kind chosen, or the opening a
/// rectangle drew while `drawing` (the plan's openings tool and its kind) is on.
pub fn views_ui(
    ui: &mut egui::Ui,
    textures: &mut ViewTextures,
    state: &AppState,
    zoom: &mut f32,
    drawing: Option<OpeningKind>,
) -> Option<ViewsAction> {
    let Some(loaded) = &state.loaded else {
        ui.label("Open an input (Ctrl+O) or the demo room.");
        return None;
    };
    if textures.pending_photos.is_some() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(format!("preparing {} photos", loaded.room.views.len()));
        });
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("zoom");
        ui.add(egui::Slider::new(zoom, 0.1..=3.0).logarithmic(true))
            .on_hover_text("Ctrl+scroll over a photo also zooms");
        ui.label(egui::RichText::new("red: occlusion lines").color(Color32::from_rgb(255, 80, 80)));
        if state.result.as_ref().is_some_and(|r| !r.truth_openings.is_empty()) {
            ui.label(
                egui::RichText::new("green dashes: annotated doors and windows")
                    .color(Color32::from_rgb(120, 255, 160)),
            );
        }
        if let Some(kind) = drawing {
            ui.label(
                egui::RichText::new(format!(
                    "openings tool: drag a rectangle over a wall to draw a {} (O in the plan, Q ends it)",
                    kind.name()
                ))
                .color(Color32::from_rgb(255, 200, 90)),
            );
        }
    });
    let mut clicked = None;
    let roles = state
        .result
        .as_ref()
        .map(|r| region_roles(&r.clusters))
        .unwrap_or_default();
    let mut rects = Vec::new();
    let mut opening_rect = textures.opening_rect;
    // Vertical only, so that the photos wrap into rows at the panel's width.
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            // Rows of as many photos as fit the panel's width (at least one).
            let widest = loaded
                .room
                .views
                .iter()
                .map(|v| v.image.width() as f32 * *zoom * 0.5)
                .fold(1.0f32, f32::max);
            let spacing = ui.spacing().item_spacing.x;
            let per_row =
                (((ui.available_width() + spacing) / (widest + spacing)).floor() as usize).max(1);
            let photos: Vec<_> = textures.photos.iter().cloned().enumerate().collect();
            // How each photo became the network's input, once a frame for all of them.
            let geometries = loaded.room.network_geometries().ok();
            for row in photos.chunks(per_row) {
                ui.horizontal(|ui| {
                    for (view, texture) in row.iter().cloned() {
                        if let Some(click) = ui
                            .vertical(|ui| {
                                let geometry =
                                    geometries.as_ref().and_then(|g| g.get(view)).copied();
                                let drawn = PhotoDrawing {
                                    rects: &mut rects,
                                    opening: drawing,
                                    opening_rect: &mut opening_rect,
                                };
                                photo_ui(
                                    ui, view, &texture, geometry, textures, state, &roles, zoom,
                                    drawn,
                                )
                            })
                            .inner
                        {
                            clicked = Some(click);
                        }
                    }
                });
            }
        });
    textures.overlay_rects = rects;
    textures.opening_rect = opening_rect;
    clicked
}

/// What a photo's drawing gives back and the openings tool's state: the overlay
/// rectangles drawn, the kind the tool draws (when it is on) and its rectangle's start.
struct PhotoDrawing<'a> {
    rects: &'a mut Vec<(usize, Rect)>,
    opening: Option<OpeningKind>,
    opening_rect: &'a mut Option<(usize, egui::Pos2)>,
}

/// One photo with its label and region overlay (its rectangle pushed on `rects`); returns
/// a click on it.
#[allow(clippy::too_many_arguments)]
fn photo_ui(
    ui: &mut egui::Ui,
    view: usize,
    photo: &TextureHandle,
    geometry: Option<crate::model::NetworkGeometry>,
    textures: &ViewTextures,
    state: &AppState,
    roles: &std::collections::BTreeMap<RegionRef, RegionRole>,
    zoom: &mut f32,
    drawn: PhotoDrawing,
) -> Option<ViewsAction> {
    let loaded = state.loaded.as_ref()?;
    let image = &loaded.room.views[view].image;
    let size = vec2(image.width() as f32, image.height() as f32) * *zoom * 0.5;
    let name = &loaded.room.views[view].name;
    ui.label(if *name == view.to_string() {
        format!("view {view}")
    } else {
        format!("view {view}: {name}")
    });
    let sense = if drawn.opening.is_some() {
        Sense::click_and_drag()
    } else {
        Sense::click()
    };
    let (rect, response) = ui.allocate_exact_size(size, sense);
    let painter = ui.painter_at(rect);
    let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
    painter.image(photo.id(), rect, uv, Color32::WHITE);
    let g = geometry?;
    let scale = rect.width() / image.width() as f32;
    let Some(Some(overlay)) = textures.overlays.get(view) else {
        return None;
    };
    let [w, h] = overlay.size();
    let (u0, v0) = g.to_photo(0.0, 0.0);
    let (u1, v1) = g.to_photo(w as f64, h as f64);
    let overlay_rect = Rect::from_min_max(
        rect.min + vec2(u0 as f32, v0 as f32) * scale,
        rect.min + vec2(u1 as f32, v1 as f32) * scale,
    );
    painter.image(overlay.id(), overlay_rect, uv, Color32::WHITE);
    drawn.rects.push((view, overlay_rect));
    if let Some(planes) = state
        .result
        .as_ref()
        .and_then(|r| r.views().iter().find(|p| p.view == view))
    {
        let truth = state
            .result
            .as_ref()
            .map(|r| r.truth_openings.as_slice())
            .unwrap_or(&[]);
        openings::draw_openings(&painter, overlay_rect, planes, state, truth);
    }
    if let Some(kind) = drawn.opening {
        if let Some(action) = openings::rectangle_tool(
            ui,
            &response,
            (view, overlay_rect),
            kind,
            state,
            drawn.opening_rect,
        ) {
            return Some(action);
        }
        if drawn.opening_rect.is_some() {
            return None;
        }
    }
    if response.hovered() && ui.input(|i| i.modifiers.command) {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            *zoom = (*zoom * (scroll * 0.003).exp()).clamp(0.1, 3.0);
        }
    }
    let hovered_region = response.hover_pos().and_then(|p| {
        let local = (p - overlay_rect.min) / overlay_rect.size();
        if !(0.0..1.0).contains(&local.x) || !(0.0..1.0).contains(&local.y) {
            return None;
        }
        let (x, y) = ((local.x * w as f32) as usize, (local.y * h as f32) as usize);
        let l = *textures.labels.get(view)?.get(y * w + x)?;
        (l >= 0).then_some(RegionRef {
            view,
            region: l as usize,
        })
    });
    if let Some(region) = hovered_region {
        let detections = state
            .result
            .as_ref()
            .map(|r| &r.output.detections)
            .or(state.partial.detections.as_deref());
        let detected = detections
            .and_then(|d| d.get(view)?.regions.get(region.region))
            .map(|r| r.kind.name())
            .unwrap_or("?");
        let kind = match state.region_kind(region) {
            Some(k) if k.name() != detected => format!("{} (f1 said {detected})", k.name()),
            _ => detected.to_string(),
        };
        let role = match roles.get(&region) {
            Some(RegionRole::Wall(c)) => format!("wall cluster {c}"),
            Some(RegionRole::Floor) => "the floor".into(),
            Some(RegionRole::Ceiling) => "the ceiling".into(),
            _ => "not used".into(),
        };
        response.clone().on_hover_text(format!(
            "view {view} ({}) · region {} · class {kind} · {role} · right-click: kind",
            loaded.room.views[view].name, region.region
        ));
    }
    // Right click: the region's kind. The region is kept while the menu is open.
    let menu_id = ui.scope_id().with(("kind menu", view));
    if response.secondary_clicked() {
        ui.data_mut(|d| match hovered_region {
            Some(r) => {
                d.insert_temp(menu_id, r);
            }
            None => d.remove::<RegionRef>(menu_id),
        });
    }
    let mut chosen = None;
    response.context_menu(|ui| {
        let Some(region) = ui.data(|d| d.get_temp::<RegionRef>(menu_id)) else {
            ui.label("right-click a region to change its kind");
            return;
        };
        let current = state.region_kind(region);
        ui.label(RichText::new(format!("view {view} region {}", region.region)).strong());
        for kind in RegionKind::ALL {
            if ui
                .radio(current == Some(kind), kind.name())
                .on_hover_text("g1 and g2 run again with this kind; undo with Ctrl+Z")
                .clicked()
            {
                chosen = Some(ViewsAction::SetKind(region, kind));
                ui.close();
            }
        }
    });
    if chosen.is_some() {
        return chosen;
    }
    response.clicked().then(|| {
        ViewsAction::Click(
            hovered_region,
            ui.input(|i| i.modifiers.command || i.modifiers.shift),
        )
    })
}
