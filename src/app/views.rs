//! The Views panel: every photo with its plane regions over it, coloured by what they
//! now are (wall cluster, floor, ceiling, unused), occlusion lines in red, hover names
//! the region, click selects its wall, zoom with the slider or Ctrl+scroll.

use eframe::egui::{
    self, Color32, ColorImage, Rect, Sense, TextureHandle, TextureOptions, pos2, vec2,
};

use super::state::AppState;
use crate::model::NetworkGeometry;
use crate::model::{RegionRef, ViewDetections};
use crate::render::style::{RegionRole, region_roles, role_rgb};

/// Cached textures of the Views panel.
#[derive(Default)]
pub struct ViewTextures {
    photos: Vec<TextureHandle>,
    photos_of: usize,
    overlays: Vec<Option<TextureHandle>>,
    labels: Vec<Vec<i32>>,
    seen: (u64, u64),
}

fn label_map(d: &ViewDetections) -> Vec<i32> {
    let mut labels = vec![-1i32; d.width as usize * d.height as usize];
    for (r, region) in d.regions.iter().enumerate() {
        for &p in &region.pixels {
            if let Some(l) = labels.get_mut(p as usize) {
                *l = r as i32;
            }
        }
    }
    labels
}

impl ViewTextures {
    fn refresh(&mut self, ctx: &egui::Context, state: &AppState) {
        let Some(loaded) = &state.loaded else {
            self.photos.clear();
            self.overlays.clear();
            return;
        };
        let room_id = std::sync::Arc::as_ptr(&loaded.room) as usize;
        if self.photos_of != room_id {
            self.photos_of = room_id;
            self.photos = loaded
                .room
                .views
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let size = [v.image.width() as usize, v.image.height() as usize];
                    ctx.load_texture(
                        format!("photo {i}"),
                        ColorImage::from_rgb(size, v.image.as_raw()),
                        TextureOptions::LINEAR,
                    )
                })
                .collect();
            self.seen = (0, 0);
        }
        if self.seen == (state.data_generation, state.style_generation) {
            return;
        }
        let data_changed = self.seen.0 != state.data_generation;
        self.seen = (state.data_generation, state.style_generation);
        let (detections, clusters, g1) = match &state.result {
            Some(r) => (
                Some(r.output.detections.as_slice()),
                Some(&r.clusters),
                Some(r.output.views.as_slice()),
            ),
            None => (
                state.partial.detections.as_deref().map(|d| d.as_slice()),
                state.partial.clusters.as_deref(),
                state.partial.views.as_deref().map(|v| v.as_slice()),
            ),
        };
        let Some(detections) = detections else {
            self.overlays = vec![None; self.photos.len()];
            self.labels.clear();
            return;
        };
        if data_changed || self.labels.len() != detections.len() {
            self.labels = detections.iter().map(label_map).collect();
        }
        let roles = clusters.map(region_roles).unwrap_or_default();
        let selected: Vec<usize> = state.selection.clusters.iter().copied().collect();
        self.overlays = detections
            .iter()
            .enumerate()
            .map(|(view, d)| {
                let labels = &self.labels[view];
                let (w, h) = (d.width as usize, d.height as usize);
                // Two wall regions whose image boundary is not where their planes meet (g1
                // found no junction between them) are separated by an occlusion line.
                let meets: Option<Vec<(usize, usize)>> = g1.and_then(|g| {
                    let v = g.iter().find(|v| v.view == view)?;
                    Some(
                        v.walls
                            .iter()
                            .flat_map(|w| {
                                w.adjacent.iter().filter_map(|(other, _)| {
                                    Some((
                                        w.fit.region.region,
                                        v.walls.get(*other)?.fit.region.region,
                                    ))
                                })
                            })
                            .collect(),
                    )
                });
                let walls: Vec<bool> = d
                    .regions
                    .iter()
                    .map(|r| r.kind == crate::model::PlaneKind::Wall)
                    .collect();
                let occluding = |a: usize, b: usize| {
                    walls[a]
                        && walls[b]
                        && meets
                            .as_ref()
                            .is_some_and(|m| !m.contains(&(a, b)) && !m.contains(&(b, a)))
                };
                let colors: Vec<[u8; 3]> = (0..d.regions.len())
                    .map(|region| {
                        let role = roles.get(&RegionRef { view, region }).copied().unwrap_or(
                            if clusters.is_some() {
                                RegionRole::Unused
                            } else {
                                RegionRole::Wall(region)
                            },
                        );
                        role_rgb(role, &selected)
                    })
                    .collect();
                let mut pixels = vec![Color32::TRANSPARENT; w * h];
                for y in 0..h {
                    for x in 0..w {
                        let i = y * w + x;
                        let l = labels[i];
                        if l < 0 {
                            continue;
                        }
                        let c = colors[l as usize];
                        let boundary =
                            [(1i64, 0i64), (0, 1), (-1, 0), (0, -1)]
                                .iter()
                                .find_map(|(dx, dy)| {
                                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                                        return None;
                                    }
                                    let j = ny as usize * w + nx as usize;
                                    (labels[j] != l && labels[j] >= 0).then_some(j)
                                });
                        pixels[i] = match boundary {
                            Some(j) if occluding(l as usize, labels[j] as usize) => {
                                Color32::from_rgb(255, 30, 30)
                            }
                            Some(_) => Color32::from_rgba_unmultiplied(c[0], c[1], c[2], 230),
                            None => Color32::from_rgba_unmultiplied(c[0], c[1], c[2], 105),
                        };
                    }
                }
                Some(ctx.load_texture(
                    format!("regions {view}"),
                    ColorImage::new([w, h], pixels),
                    TextureOptions::NEAREST,
                ))
            })
            .collect();
    }
}

/// A click on a region: the region and whether Ctrl/Shift was held.
pub type RegionClick = (Option<RegionRef>, bool);

/// Draws the panel; returns a click on a region.
pub fn views_ui(
    ui: &mut egui::Ui,
    textures: &mut ViewTextures,
    state: &AppState,
    zoom: &mut f32,
) -> Option<RegionClick> {
    textures.refresh(ui.ctx(), state);
    let Some(loaded) = &state.loaded else {
        ui.label("Open an input (Ctrl+O) or the demo room.");
        return None;
    };
    ui.horizontal_wrapped(|ui| {
        ui.label("zoom");
        ui.add(egui::Slider::new(zoom, 0.1..=3.0).logarithmic(true))
            .on_hover_text("Ctrl+scroll over a photo also zooms");
        ui.label(egui::RichText::new("red: occlusion lines").color(Color32::from_rgb(255, 80, 80)));
    });
    let mut clicked = None;
    let roles = state
        .result
        .as_ref()
        .map(|r| region_roles(&r.clusters))
        .unwrap_or_default();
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
            for row in photos.chunks(per_row) {
                ui.horizontal(|ui| {
                    for (view, texture) in row.iter().cloned() {
                        if let Some(click) = ui
                            .vertical(|ui| {
                                photo_ui(ui, view, &texture, textures, state, &roles, zoom)
                            })
                            .inner
                        {
                            clicked = Some(click);
                        }
                    }
                });
            }
        });
    clicked
}

/// One photo with its label and region overlay; returns a click on it.
fn photo_ui(
    ui: &mut egui::Ui,
    view: usize,
    photo: &TextureHandle,
    textures: &ViewTextures,
    state: &AppState,
    roles: &std::collections::BTreeMap<RegionRef, RegionRole>,
    zoom: &mut f32,
) -> Option<RegionClick> {
    let loaded = state.loaded.as_ref()?;
    let image = &loaded.room.views[view].image;
    let size = vec2(image.width() as f32, image.height() as f32) * *zoom * 0.5;
    let name = &loaded.room.views[view].name;
    ui.label(if *name == view.to_string() {
        format!("view {view}")
    } else {
        format!("view {view}: {name}")
    });
    let (rect, response) = ui.allocate_exact_size(size, Sense::click());
    let painter = ui.painter_at(rect);
    let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
    painter.image(photo.id(), rect, uv, Color32::WHITE);
    let Ok(g) = NetworkGeometry::for_image(image.width(), image.height()) else {
        return None;
    };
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
        let kind = detections
            .and_then(|d| d.get(view)?.regions.get(region.region))
            .map(|r| r.kind.name())
            .unwrap_or("?");
        let role = match roles.get(&region) {
            Some(RegionRole::Wall(c)) => format!("wall cluster {c}"),
            Some(RegionRole::Floor) => "the floor".into(),
            Some(RegionRole::Ceiling) => "the ceiling".into(),
            _ => "not used".into(),
        };
        response.clone().on_hover_text(format!(
            "view {view} ({}) · region {} · class {kind} · {role}",
            loaded.room.views[view].name, region.region
        ));
    }
    response.clicked().then(|| {
        (
            hovered_region,
            ui.input(|i| i.modifiers.command || i.modifiers.shift),
        )
    })
}
