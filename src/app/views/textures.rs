//! The Views panel's textures: the photos and each view's region overlay, built on a
//! worker thread and uploaded a few a frame; an overlay is rebuilt only for a view whose
//! region colours or occlusion lines changed.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError};

use eframe::egui::{self, Color32, ColorImage, Rect, TextureHandle, TextureOptions, vec2};

use super::super::state::AppState;
use crate::model::{PlaneKind, RegionRef, RoomInput, ViewDetections};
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
    pub(super) labels: Arc<Vec<Vec<i32>>>,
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
    pub(super) photos: Vec<TextureHandle>,
    photos_of: usize,
    pub(super) pending_photos: Option<(usize, Receiver<Vec<ColorImage>>)>,
    pub(super) overlays: Vec<Option<TextureHandle>>,
    /// The style each overlay texture was drawn with.
    styles: Vec<Option<OverlayStyle>>,
    /// The detections the overlays and labels are of.
    overlays_of: usize,
    pending_overlays: Option<Receiver<BuiltOverlays>>,
    pub(super) labels: Arc<Vec<Vec<i32>>>,
    seen: (u64, u64),
    /// The views whose overlay the last build drew (for tests: a selection change redraws
    /// only the views it recolours).
    last_rebuilt: Vec<usize>,
    /// Where each view's region overlay was last drawn (screen points), per view index.
    pub(super) overlay_rects: Vec<(usize, Rect)>,
    /// Overlays built and not yet handed to the GPU: a few a frame
    /// ([`OVERLAY_PIXELS_PER_FRAME`]), so that 50 views' overlays do not make one long frame.
    uploading: std::collections::VecDeque<(usize, OverlayStyle, ColorImage)>,
    /// The openings tool's rectangle being dragged on a photo: its view and where it
    /// started (screen points).
    pub(super) opening_rect: Option<(usize, egui::Pos2)>,
}

/// How many overlay pixels are handed to the GPU in one frame (at least one overlay): at
/// 50 views all of them in one frame made a 79–123 ms frame (`cargo bench --bench
/// ui_frames`, lavapipe).
const OVERLAY_PIXELS_PER_FRAME: usize = 1_000_000;

impl ViewTextures {
    /// The screen point (as last drawn) of continuous pixel `(u, v)` of view `view`'s
    /// pointmap (the network's resolution), for tests and tools that point at a place a
    /// view sees.
    pub fn pixel_screen_pos(&self, view: usize, pixel: [f64; 2]) -> Option<egui::Pos2> {
        let rect = self.overlay_rects.iter().find(|(v, _)| *v == view)?.1;
        let size = self.overlays.get(view)?.as_ref()?.size();
        Some(
            rect.min
                + vec2(
                    pixel[0] as f32 / size[0] as f32 * rect.width(),
                    pixel[1] as f32 / size[1] as f32 * rect.height(),
                ),
        )
    }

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
            match crate::app::background::spawn("roomlayout-photos", move || photo_images(&room)) {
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
        match crate::app::background::spawn("roomlayout-overlays", move || on_thread.build()) {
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
