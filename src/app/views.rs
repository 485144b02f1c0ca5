//! The Views panel: every photo with its plane regions over it, coloured by what they
//! now are (wall cluster, floor, ceiling, unused), occlusion lines in red, hover names
//! the region, click selects its wall, zoom with the slider or Ctrl+scroll.
//!
//! The photos' and overlays' pixels are built on a worker thread (50 photos of 1280 × 720
//! take a good part of a second); the UI thread only uploads what changed: an overlay is
//! rebuilt only for a view whose region colours or occlusion lines changed.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError};

use eframe::egui::{
    self, Color32, ColorImage, Rect, RichText, Sense, TextureHandle, TextureOptions, pos2, vec2,
};

use super::state::AppState;
use crate::model::{PlaneKind, RegionKind, RegionRef, RoomInput, ViewDetections};
use crate::pipeline::RunOutput;
use crate::render::style::{RegionRole, region_roles, role_rgb};

/// What a view's overlay is drawn from besides its label map: each region's colour,
/// whether it is a wall, and the wall pairs g1 found a junction between (`None` before
/// g1). A view whose style is unchanged keeps its texture.
#[derive(Clone, Debug, Default, PartialEq)]
struct OverlayStyle {
    colors: Vec<[u8; 3]>,
    walls: Vec<bool>,
    meets: Option<Vec<(usize, usize)>>,
}

/// The detections the overlays show, shared with the builder thread.
#[derive(Clone)]
enum DetectionsSource {
    Finished(Arc<RunOutput>),
    Partial(Arc<Vec<ViewDetections>>),
}

impl DetectionsSource {
    fn of(state: &AppState) -> Option<Self> {
        match (&state.result, &state.partial.detections) {
            (Some(r), _) => Some(Self::Finished(r.output.clone())),
            (None, Some(d)) => Some(Self::Partial(d.clone())),
            (None, None) => None,
        }
    }

    fn detections(&self) -> &[ViewDetections] {
        match self {
            Self::Finished(output) => &output.detections,
            Self::Partial(d) => d,
        }
    }

    /// Identifies the detections (by address: a new run or stage gives new ones).
    fn id(&self) -> usize {
        self.detections().as_ptr() as usize
    }
}

/// Overlays built on the worker thread for one set of detections.
struct BuiltOverlays {
    detections_id: usize,
    labels: Arc<Vec<Vec<i32>>>,
    /// The views rebuilt, with their style and pixels.
    images: Vec<(usize, OverlayStyle, ColorImage)>,
}

/// An overlay build: the detections, their label maps if already made, and the views to
/// draw with their new style.
#[derive(Clone)]
struct OverlayJob {
    detections_id: usize,
    source: DetectionsSource,
    labels: Option<Arc<Vec<Vec<i32>>>>,
    changed: Vec<(usize, OverlayStyle)>,
}

impl OverlayJob {
    fn build(self) -> BuiltOverlays {
        let detections = self.source.detections();
        let labels = self
            .labels
            .unwrap_or_else(|| Arc::new(detections.iter().map(label_map).collect()));
        let images = self
            .changed
            .into_iter()
            .filter_map(|(view, style)| {
                let d = detections.get(view)?;
                let image = overlay_pixels(
                    labels.get(view)?,
                    d.width as usize,
                    d.height as usize,
                    &style,
                );
                Some((view, style, image))
            })
            .collect();
        BuiltOverlays {
            detections_id: self.detections_id,
            labels,
            images,
        }
    }
}

/// Cached textures of the Views panel.
#[derive(Default)]
pub struct ViewTextures {
    photos: Vec<TextureHandle>,
    photos_of: usize,
    pending_photos: Option<(usize, Receiver<Vec<ColorImage>>)>,
    overlays: Vec<Option<TextureHandle>>,
    /// The style each overlay texture was drawn with.
    styles: Vec<Option<OverlayStyle>>,
    /// The detections the overlays and labels are of.
    overlays_of: usize,
    pending_overlays: Option<Receiver<BuiltOverlays>>,
    labels: Arc<Vec<Vec<i32>>>,
    seen: (u64, u64),
    /// The views whose overlay the last build drew (for tests: a selection change redraws
    /// only the views it recolours).
    last_rebuilt: Vec<usize>,
    /// Where each view's region overlay was last drawn (screen points), per view index.
    overlay_rects: Vec<(usize, Rect)>,
    /// Overlays built and not yet handed to the GPU: a few a frame
    /// ([`OVERLAY_PIXELS_PER_FRAME`]), so that 50 views' overlays do not make one long frame.
    uploading: std::collections::VecDeque<(usize, OverlayStyle, ColorImage)>,
}

/// How many overlay pixels are handed to the GPU in one frame (at least one overlay): at
/// 50 views all of them in one frame made a 79–123 ms frame (`cargo bench --bench
/// ui_frames`, lavapipe).
const OVERLAY_PIXELS_PER_FRAME: usize = 1_000_000;

impl ViewTextures {
    /// A screen point (as last drawn) inside region `region` of its view, for tests and
    /// tools that click a region: its middle pixel in row-major order.
    pub fn region_screen_pos(&self, region: RegionRef) -> Option<egui::Pos2> {
        let rect = self
            .overlay_rects
            .iter()
            .find(|(v, _)| *v == region.view)?
            .1;
        let labels = self.labels.get(region.view)?;
        let size = self.overlays.get(region.view)?.as_ref()?.size();
        let inside: Vec<usize> = labels
            .iter()
            .enumerate()
            .filter(|(_, l)| **l == region.region as i32)
            .map(|(i, _)| i)
            .collect();
        let pixel = *inside.get(inside.len() / 2)?;
        let (x, y) = (
            (pixel % size[0]) as f32 + 0.5,
            (pixel / size[0]) as f32 + 0.5,
        );
        Some(
            rect.min
                + vec2(
                    x / size[0] as f32 * rect.width(),
                    y / size[1] as f32 * rect.height(),
                ),
        )
    }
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

/// Each view's overlay style under the state's clusters, selection and g1 junctions.
fn overlay_styles(state: &AppState, detections: &[ViewDetections]) -> Vec<OverlayStyle> {
    let (clusters, g1) = match &state.result {
        Some(r) => (Some(&r.clusters), Some(r.views())),
        None => (
            state.partial.clusters.as_deref(),
            state.partial.views.as_deref().map(|v| v.as_slice()),
        ),
    };
    let roles = clusters.map(region_roles).unwrap_or_default();
    let selected: Vec<usize> = state.selection.clusters.iter().copied().collect();
    detections
        .iter()
        .enumerate()
        .map(|(view, d)| {
            let meets = g1.and_then(|g| {
                let v = g.iter().find(|v| v.view == view)?;
                Some(
                    v.walls
                        .iter()
                        .flat_map(|w| {
                            w.adjacent.iter().filter_map(|(other, _)| {
                                Some((w.fit.region.region, v.walls.get(*other)?.fit.region.region))
                            })
                        })
                        .collect(),
                )
            });
            let colors = (0..d.regions.len())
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
            OverlayStyle {
                colors,
                walls: d
                    .regions
                    .iter()
                    .map(|r| r.kind == PlaneKind::Wall)
                    .collect(),
                meets,
            }
        })
        .collect()
}

/// A view's overlay pixels: each region tinted with its colour, its boundary drawn
/// stronger, and the boundary between two walls g1 found no junction between (an
/// occlusion line) in red.
fn overlay_pixels(labels: &[i32], width: usize, height: usize, style: &OverlayStyle) -> ColorImage {
    let occluding = |a: usize, b: usize| {
        style.walls.get(a).copied().unwrap_or(false)
            && style.walls.get(b).copied().unwrap_or(false)
            && style
                .meets
                .as_ref()
                .is_some_and(|m| !m.contains(&(a, b)) && !m.contains(&(b, a)))
    };
    let mut pixels = vec![Color32::TRANSPARENT; width * height];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let Some(&l) = labels.get(i) else { continue };
            let Some(c) = usize::try_from(l).ok().and_then(|l| style.colors.get(l)) else {
                continue;
            };
            let boundary = [(1i64, 0i64), (0, 1), (-1, 0), (0, -1)]
                .iter()
                .find_map(|(dx, dy)| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                        return None;
                    }
                    let j = ny as usize * width + nx as usize;
                    let other = *labels.get(j)?;
                    (other != l && other >= 0).then_some(other as usize)
                });
            pixels[i] = match boundary {
                Some(other) if occluding(l as usize, other) => Color32::from_rgb(255, 30, 30),
                Some(_) => Color32::from_rgba_unmultiplied(c[0], c[1], c[2], 230),
                None => Color32::from_rgba_unmultiplied(c[0], c[1], c[2], 105),
            };
        }
    }
    ColorImage::new([width, height], pixels)
}

fn photo_images(room: &RoomInput) -> Vec<ColorImage> {
    room.views
        .iter()
        .map(|v| {
            let size = [v.image.width() as usize, v.image.height() as usize];
            ColorImage::from_rgb(size, v.image.as_raw())
        })
        .collect()
}

impl ViewTextures {
    /// Whether photos or overlays are being built.
    pub fn pending(&self) -> bool {
        self.pending_photos.is_some()
            || self.pending_overlays.is_some()
            || !self.uploading.is_empty()
    }

    fn install_photos(&mut self, ctx: &egui::Context, images: Vec<ColorImage>) {
        self.photos = images
            .into_iter()
            .enumerate()
            .map(|(i, image)| ctx.load_texture(format!("photo {i}"), image, TextureOptions::LINEAR))
            .collect();
    }

    fn install_overlays(&mut self, ctx: &egui::Context, built: BuiltOverlays) {
        if built.detections_id != self.overlays_of {
            return; // Overlays of detections no longer shown.
        }
        self.labels = built.labels;
        self.last_rebuilt = built.images.iter().map(|(view, _, _)| *view).collect();
        // A view built again replaces its overlay still waiting.
        self.uploading
            .retain(|(view, _, _)| !self.last_rebuilt.contains(view));
        self.uploading.extend(built.images);
        self.upload_some(ctx);
    }

    /// Hands the GPU the next waiting overlays, as many as fit in
    /// [`OVERLAY_PIXELS_PER_FRAME`] pixels (at least one: a 1280×720 overlay goes alone).
    fn upload_some(&mut self, ctx: &egui::Context) {
        let mut pixels = 0;
        while let Some((_, _, next)) = self.uploading.front() {
            if pixels > 0 && pixels + next.pixels.len() > OVERLAY_PIXELS_PER_FRAME {
                return;
            }
            let Some((view, style, image)) = self.uploading.pop_front() else {
                return;
            };
            pixels += image.pixels.len();
            if view >= self.overlays.len() {
                continue;
            }
            match &mut self.overlays[view] {
                Some(texture) if texture.size() == image.size => {
                    texture.set(image, TextureOptions::NEAREST);
                }
                slot => {
                    *slot = Some(ctx.load_texture(
                        format!("regions {view}"),
                        image,
                        TextureOptions::NEAREST,
                    ));
                }
            }
            self.styles[view] = Some(style);
        }
    }

    /// Takes in what the builder threads finished and starts the builds the state now
    /// needs; called every frame. Nothing here is heavier than comparing region colours.
    pub fn refresh(&mut self, ctx: &egui::Context, state: &AppState) {
        let Some(loaded) = &state.loaded else {
            *self = Self::default();
            return;
        };
        // Photos: converted on a thread when another room is opened.
        let room_id = Arc::as_ptr(&loaded.room) as usize;
        if let Some((of, receiver)) = &self.pending_photos {
            let of = *of;
            match receiver.try_recv() {
                Ok(images) => {
                    self.pending_photos = None;
                    if of == room_id {
                        self.install_photos(ctx, images);
                    }
                }
                Err(TryRecvError::Empty) => {}
                Err(TryRecvError::Disconnected) => self.pending_photos = None,
            }
        }
        if self.photos_of != room_id {
            self.photos_of = room_id;
            self.photos.clear();
            let room = loaded.room.clone();
            match super::spawn("roomlayout-photos", move || photo_images(&room)) {
                Some(receiver) => self.pending_photos = Some((room_id, receiver)),
                None => {
                    let images = photo_images(&loaded.room);
                    self.install_photos(ctx, images);
                }
            }
        }
        if !self.uploading.is_empty() {
            self.upload_some(ctx);
            ctx.request_repaint();
        }
        // Overlays: one build at a time; a change seen meanwhile is taken up after it.
        if let Some(receiver) = &self.pending_overlays {
            match receiver.try_recv() {
                Ok(built) => {
                    self.pending_overlays = None;
                    self.install_overlays(ctx, built);
                }
                Err(TryRecvError::Empty) => return,
                Err(TryRecvError::Disconnected) => {
                    self.pending_overlays = None;
                    self.seen = (0, 0);
                }
            }
        }
        if self.seen == (state.data_generation, state.style_generation) {
            return;
        }
        self.seen = (state.data_generation, state.style_generation);
        let Some(source) = DetectionsSource::of(state) else {
            self.overlays.clear();
            self.styles.clear();
            self.labels = Arc::default();
            self.overlays_of = 0;
            return;
        };
        let views = source.detections().len();
        let fresh = source.id() != self.overlays_of || self.overlays.len() != views;
        if fresh {
            self.overlays_of = source.id();
            self.uploading.clear();
            self.overlays = vec![None; views];
            self.styles = vec![None; views];
            self.labels = Arc::default();
        }
        let styles = overlay_styles(state, source.detections());
        let changed: Vec<(usize, OverlayStyle)> = styles
            .into_iter()
            .enumerate()
            .filter(|(view, style)| self.styles[*view].as_ref() != Some(style))
            .collect();
        if changed.is_empty() {
            return;
        }
        let job = OverlayJob {
            detections_id: source.id(),
            labels: (!fresh).then(|| self.labels.clone()),
            source,
            changed,
        };
        let on_thread = job.clone();
        match super::spawn("roomlayout-overlays", move || on_thread.build()) {
            Some(receiver) => self.pending_overlays = Some(receiver),
            // No thread to be had: build here rather than show nothing.
            None => {
                let built = job.build();
                self.install_overlays(ctx, built);
            }
        }
    }

    /// [`Self::refresh`] until nothing is pending (headless rendering and tests).
    pub fn refresh_and_wait(&mut self, ctx: &egui::Context, state: &AppState) {
        self.refresh(ctx, state);
        while self.pending() {
            if let Some((of, receiver)) = self.pending_photos.take()
                && let Ok(images) = receiver.recv()
                && of == self.photos_of
            {
                self.install_photos(ctx, images);
            }
            if let Some(receiver) = self.pending_overlays.take() {
                match receiver.recv() {
                    Ok(built) => self.install_overlays(ctx, built),
                    Err(_) => self.seen = (0, 0),
                }
            }
            self.refresh(ctx, state);
        }
    }
}

/// A click on a region: the region and whether Ctrl/Shift was held.
/// What the user did in the views panel.
pub enum ViewsAction {
    /// Clicked a region (or a photo outside every region), with Ctrl/Shift toggling.
    Click(Option<RegionRef>, bool),
    /// Chose another kind for a region in its context menu (right click).
    SetKind(RegionRef, RegionKind),
}

/// Draws the panel; returns a click on a region.
pub fn views_ui(
    ui: &mut egui::Ui,
    textures: &mut ViewTextures,
    state: &AppState,
    zoom: &mut f32,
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
    });
    let mut clicked = None;
    let roles = state
        .result
        .as_ref()
        .map(|r| region_roles(&r.clusters))
        .unwrap_or_default();
    let mut rects = Vec::new();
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
                                photo_ui(
                                    ui, view, &texture, geometry, textures, state, &roles, zoom,
                                    &mut rects,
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
    clicked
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
    rects: &mut Vec<(usize, Rect)>,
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
    let (rect, response) = ui.allocate_exact_size(size, Sense::click());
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
    rects.push((view, overlay_rect));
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::render::style::RegionRole;

    /// Overlays waiting for the GPU go as many a frame as fit in
    /// [`OVERLAY_PIXELS_PER_FRAME`], and one alone when it is bigger: three 1280×720
    /// overlays take three frames (two went in one frame before, 1.8 M pixels), eleven of
    /// 300×300 go in one.
    #[test]
    fn a_frame_uploads_at_most_its_pixel_budget_of_overlays() {
        let ctx = egui::Context::default();
        let mut textures = ViewTextures {
            overlays: vec![None; 20],
            styles: vec![None; 20],
            ..Default::default()
        };
        let queue = |textures: &mut ViewTextures, count: usize, [w, h]: [usize; 2]| {
            for view in 0..count {
                let image = ColorImage::filled([w, h], egui::Color32::RED);
                textures
                    .uploading
                    .push_back((view, OverlayStyle::default(), image));
            }
        };
        queue(&mut textures, 3, [1280, 720]);
        for left in [2, 1, 0] {
            textures.upload_some(&ctx);
            assert_eq!(textures.uploading.len(), left);
        }
        queue(&mut textures, 12, [300, 300]);
        textures.upload_some(&ctx);
        assert_eq!(textures.uploading.len(), 1);
        assert!(textures.overlays[..11].iter().all(Option::is_some));
    }

    /// The demo room's overlays are built off the UI thread, all views at first; selecting
    /// a wall cluster then redraws exactly the views where that cluster has a region.
    #[test]
    fn a_selection_redraws_only_the_views_it_recolours() {
        let mut state =
            crate::app::headless::open_and_run(None, &Default::default(), &|_, _| {}).unwrap();
        let ctx = egui::Context::default();
        let mut textures = ViewTextures::default();
        textures.refresh_and_wait(&ctx, &state);
        let views = state.loaded.as_ref().unwrap().room.views.len();
        assert_eq!(textures.photos.len(), views);
        assert_eq!(textures.last_rebuilt, (0..views).collect::<Vec<_>>());
        assert!(textures.overlays.iter().all(Option::is_some));
        assert_eq!(textures.labels.len(), views);

        let result = state.result.as_ref().unwrap();
        let roles = region_roles(&result.clusters);
        // A cluster seen in fewer views than all, if there is one, else any.
        let cluster_views = |c: usize| -> Vec<usize> {
            let mut v: Vec<usize> = roles
                .iter()
                .filter(|(_, role)| **role == RegionRole::Wall(c))
                .map(|(r, _)| r.view)
                .collect();
            v.dedup();
            v
        };
        let ids = result.clusters.cluster_ids();
        let cluster = ids
            .iter()
            .copied()
            .min_by_key(|c| cluster_views(*c).len())
            .unwrap();
        let expected = cluster_views(cluster);
        state.selection.clusters.insert(cluster);
        state.style_generation += 1;
        textures.refresh_and_wait(&ctx, &state);
        assert_eq!(textures.last_rebuilt, expected);

        // A change that recolours nothing starts no build.
        state.style_generation += 1;
        textures.refresh(&ctx, &state);
        assert!(!textures.pending());
    }
}
