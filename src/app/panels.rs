//! (gui) The four panels of the central area, drawn the same way in the window and offscreen
//! (`roomlayout render`, snapshot tests): photos with regions, the pointmap, the bird's-eye
//! merge and the wireframe, each alone or all four in a 2×2 grid.

use eframe::egui::{self, RichText};

use super::scene3d::{self, Scene3d, SceneData};
use super::state::AppState;
use super::views::{self, ViewTextures};
use super::{Settings, Tab, birdseye};
use crate::model::Edit;

/// What the panels keep between frames: uploaded photos, the 3D vertex data and cameras,
/// and a box selection in progress.
#[derive(Default)]
pub struct Panels {
    /// The 3D panels' data and cameras.
    pub scene: SceneData,
    /// The photos and region overlays of the views panel.
    pub textures: ViewTextures,
    /// The bird's-eye's tool, drag, wall being drawn and picked ends.
    pub birdseye: birdseye::BirdseyeState,
}

/// Draws all four panels in a 2×2 grid, each with its name; returns an edit made in one
/// (see [`panel_ui`]).
pub fn grid_ui(
    ui: &mut egui::Ui,
    panels: &mut Panels,
    state: &mut AppState,
    settings: &mut Settings,
    has_gpu: bool,
) -> Option<Edit> {
    let mut edit = None;
    let full = ui.available_rect_before_wrap();
    let half = full.size() / 2.0;
    for (i, t) in Tab::ALL.into_iter().enumerate() {
        let min = full.min + egui::vec2((i % 2) as f32 * half.x, (i / 2) as f32 * half.y);
        let rect = egui::Rect::from_min_size(min, half).shrink(3.0);
        let mut child = ui.new_child(
            egui::UiBuilder::new()
                .max_rect(rect)
                .id_salt(t.name())
                .layout(egui::Layout::top_down(egui::Align::Min)),
        );
        child.set_clip_rect(rect);
        child.label(RichText::new(t.name()).strong());
        if let Some(e) = panel_ui(&mut child, t, panels, state, settings, has_gpu) {
            edit = Some(e);
        }
    }
    ui.allocate_rect(full, egui::Sense::hover());
    edit
}

/// Draws one panel of the central area and applies a selection made in it to `state`;
/// returns an edit made in it (a region's kind, a wall dragged or drawn, a level), which
/// the caller applies (the window also autosaves it). A refused edit's reason goes to
/// `state.error`.
pub fn panel_ui(
    ui: &mut egui::Ui,
    tab: Tab,
    panels: &mut Panels,
    state: &mut AppState,
    settings: &mut Settings,
    has_gpu: bool,
) -> Option<Edit> {
    match tab {
        Tab::Views => {
            let drawing = (panels.birdseye.tool == birdseye::Tool::Openings)
                .then_some(panels.birdseye.opening_kind);
            match views::views_ui(
                ui,
                &mut panels.textures,
                state,
                &mut settings.views_zoom,
                drawing,
            ) {
                Some(views::ViewsAction::Click(Some(r), toggle)) => state.select_segment(r, toggle),
                Some(views::ViewsAction::Click(None, toggle)) => state.select_cluster(None, toggle),
                Some(views::ViewsAction::SetKind(region, kind)) => {
                    return Some(Edit::SetKind { region, kind });
                }
                Some(views::ViewsAction::Edit(edit)) => return Some(edit),
                Some(views::ViewsAction::Refused(reason)) => state.report_error(reason),
                None => {}
            }
            None
        }
        Tab::Birdseye => {
            let full = ui.available_rect_before_wrap();
            let strip_width = 84.0;
            let plan_rect = egui::Rect::from_min_max(
                full.min,
                egui::pos2((full.max.x - strip_width).max(full.min.x), full.max.y),
            );
            let strip_rect =
                egui::Rect::from_min_max(egui::pos2(plan_rect.max.x + 4.0, full.min.y), full.max);
            let mut plan = ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(plan_rect)
                    .id_salt("bird's-eye plan")
                    .layout(egui::Layout::top_down(egui::Align::Min)),
            );
            let picked = birdseye::birdseye_ui(
                &mut plan,
                state,
                &mut settings.step,
                &mut settings.show_lengths,
                &mut panels.birdseye,
            );
            let mut strip = ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(strip_rect)
                    .id_salt("bird's-eye heights")
                    .layout(egui::Layout::top_down(egui::Align::Min)),
            );
            let level = birdseye::height_strip_ui(&mut strip, state, &mut panels.birdseye);
            ui.allocate_rect(full, egui::Sense::hover());
            match picked.or(level) {
                Some(birdseye::PlanAction::Click(Some(r), toggle)) => {
                    state.select_segment(r, toggle)
                }
                Some(birdseye::PlanAction::Click(None, toggle)) => {
                    state.select_cluster(None, toggle)
                }
                Some(birdseye::PlanAction::Boxed(regions)) => {
                    state.select_segments(&regions, false)
                }
                Some(birdseye::PlanAction::Wall(wall)) => state.select_wall(wall),
                Some(birdseye::PlanAction::Opening(id)) => state.select_opening(id),
                Some(birdseye::PlanAction::Edit(edit)) => return Some(edit),
                Some(birdseye::PlanAction::Refused(reason)) => state.report_error(reason),
                None => {}
            }
            None
        }
        Tab::Pointmap | Tab::Wireframe => {
            let which = if tab == Tab::Pointmap {
                Scene3d::Pointmap
            } else {
                Scene3d::Wireframe
            };
            let s = &mut settings.scene;
            ui.horizontal_wrapped(|ui| {
                if which == Scene3d::Pointmap {
                    egui::ComboBox::from_id_salt("colour by")
                        .selected_text(format!("colour: {:?}", s.color_mode).to_lowercase())
                        .show_ui(ui, |ui| {
                            use crate::render::gpu::ColorMode;
                            for (m, n) in [(ColorMode::Photo, "photo"), (ColorMode::View, "view"), (ColorMode::Plane, "plane"), (ColorMode::Confidence, "confidence")] {
                                ui.selectable_value(&mut s.color_mode, m, n);
                            }
                        });
                    // Each label its own widget, so that a narrow panel wraps it whole.
                    ui.label("min confidence");
                    ui.add(egui::Slider::new(&mut s.min_confidence, 1.0..=30.0));
                } else {
                    ui.checkbox(&mut s.wireframe_over_points, "over the pointmap");
                }
                ui.label("point size");
                ui.add(egui::Slider::new(&mut s.point_size, 1.0..=8.0));
                ui.checkbox(&mut s.show_frusta, "cameras");
                ui.label(format!("{} points", panels.scene.point_count()))
                    .on_hover_text("drag: orbit · Shift/right drag: pan · scroll: zoom · double-click or Home: reset · click: select a wall");
            });
            let settings = settings.scene.clone();
            if let Some((cluster, toggle)) =
                scene3d::scene_ui(ui, which, &mut panels.scene, &settings, state, has_gpu)
            {
                state.select_cluster(cluster, toggle);
                if let (Some(c), Some(r)) = (cluster, &state.result) {
                    state.selection.segment = r
                        .clusters
                        .segments
                        .iter()
                        .find(|s| s.cluster == c)
                        .map(|s| s.region);
                }
            }
            None
        }
    }
}
