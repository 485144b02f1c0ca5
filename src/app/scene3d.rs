//! The two 3D panels (pointmap and wireframe): CPU-side vertex data kept in versioned
//! buffers (rebuilt only when the data changes, so the GPU uploads once per change),
//! orbit/pan/zoom input, and picking a wall by clicking it.

use std::sync::Arc;

use eframe::egui::{self, Color32, Pos2, Rect, Sense};
use eframe::egui_wgpu;
use geo::{Contains, Coord, LineString, Point, Polygon};
use glam::{Mat4, Vec3};

use super::state::AppState;
use crate::model::{AlignedScene, Layout, PlaneKind, ViewDetections};
use crate::render::callback::ViewCallback;
use crate::render::camera::OrbitCamera;
use crate::render::gpu::{ColorMode, FrameParams, LineVertex, Palette, PointVertex, Versioned};
use crate::render::style::{
    Slots, bounds, frustum_lines, layout_lines, opening_lines, other_room_lines, region_roles,
};

/// Layer keys of the renderer's buffers.
const POINTS: u64 = 1;
const FRUSTA: u64 = 2;
const WIREFRAME: u64 = 3;

/// Settings of the 3D panels (persisted).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SceneSettings {
    /// Point colouring.
    pub color_mode: ColorMode,
    /// Splat diameter, points.
    pub point_size: f32,
    /// Points below this confidence are hidden.
    pub min_confidence: f32,
    /// Show camera frusta.
    pub show_frusta: bool,
    /// Show the pointmap under the wireframe.
    pub wireframe_over_points: bool,
}

impl Default for SceneSettings {
    fn default() -> Self {
        SceneSettings {
            color_mode: ColorMode::Plane,
            point_size: 2.5,
            min_confidence: crate::model::MIN_CONFIDENCE,
            show_frusta: true,
            wireframe_over_points: true,
        }
    }
}

/// The fused cloud built on its own thread: its slots, points, bounds and frusta.
type BuiltPoints = (
    Slots,
    Vec<PointVertex>,
    Option<(Vec3, Vec3)>,
    Vec<LineVertex>,
);

/// What a point-cloud rebuild reads (shared, so the thread needs no copy).
enum PointsInput {
    /// A finished run's scene and detections.
    Output(Arc<crate::pipeline::RunOutput>),
    /// A run in flight's scene, with its detections when they are in.
    Partial(Arc<AlignedScene>, Option<Arc<Vec<ViewDetections>>>),
}

/// Builds the cloud of `input` over `room` (slow for big scenes: 10 M points take
/// seconds), off the UI thread.
fn build_points(room: &crate::model::RoomInput, input: &PointsInput) -> BuiltPoints {
    let (scene, detections): (&AlignedScene, &[ViewDetections]) = match input {
        PointsInput::Output(output) => (&output.scene, &output.detections),
        PointsInput::Partial(scene, detections) => (
            scene,
            detections.as_deref().map(|d| d.as_slice()).unwrap_or(&[]),
        ),
    };
    let slots = Slots::new(detections);
    let points = crate::render::style::scene_points(room, scene, detections, &slots);
    let bounds = bounds(&points, crate::model::MIN_CONFIDENCE);
    let depth = bounds
        .map(|(lo, hi)| (hi - lo).length() as f64 * 0.05)
        .unwrap_or(0.3);
    let frusta = frustum_lines(scene, depth);
    (slots, points, bounds, frusta)
}

/// What the point cloud is built from now: the finished run's, else the run in flight's.
fn points_input(state: &AppState) -> Option<PointsInput> {
    match (&state.result, &state.partial.scene) {
        (Some(r), _) => Some(PointsInput::Output(r.output.clone())),
        (None, Some(scene)) => Some(PointsInput::Partial(
            scene.clone(),
            state.partial.detections.clone(),
        )),
        (None, None) => None,
    }
}

/// A rebuild in flight: the source it is for and where its result comes.
struct PendingPoints {
    source: usize,
    receiver: std::sync::mpsc::Receiver<BuiltPoints>,
}

/// The vertex data of the 3D panels and the generations they were built from.
#[derive(Default)]
pub struct SceneData {
    points: Option<Versioned<Vec<PointVertex>>>,
    points_source: usize,
    pending_points: Option<PendingPoints>,
    frusta: Option<Versioned<Vec<LineVertex>>>,
    wireframe: Option<Versioned<Vec<LineVertex>>>,
    palette: Option<Versioned<Palette>>,
    slots: Slots,
    seen: (u64, u64),
    next_generation: u64,
    /// Bounds of the confident points (or the layout), for framing.
    pub bounds: Option<(Vec3, Vec3)>,
    /// Scene up (world), from gravity.
    pub up: Vec3,
    /// The two panels' cameras (pointmap, wireframe).
    pub cameras: [OrbitCamera; 2],
    fitted_source: usize,
}

impl SceneData {
    fn generation(&mut self) -> u64 {
        self.next_generation += 1;
        self.next_generation
    }

    /// Installs a finished point-cloud rebuild; whether one arrived.
    fn take_built_points(&mut self) -> bool {
        let Some(pending) = &self.pending_points else {
            return false;
        };
        let built = match pending.receiver.try_recv() {
            Ok(built) => built,
            Err(std::sync::mpsc::TryRecvError::Empty) => return false,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.pending_points = None;
                return false;
            }
        };
        let current = pending.source == self.points_source;
        self.pending_points = None;
        if current {
            self.install(built);
        }
        current
    }

    /// Puts a built cloud on screen; the replaced one (hundreds of MB at 50 views) is
    /// dropped off the UI thread.
    fn install(&mut self, (slots, points, bounds, frusta): BuiltPoints) {
        self.bounds = bounds;
        let generation = self.generation();
        super::background::drop_off_ui_thread((
            std::mem::replace(&mut self.slots, slots),
            self.frusta.replace(Versioned::new(generation, frusta)),
            self.points.replace(Versioned::new(generation, points)),
        ));
    }

    /// Whether a point-cloud rebuild is running.
    pub fn points_pending(&self) -> bool {
        self.pending_points.is_some()
    }

    /// [`Self::refresh`], then waits for the point cloud (headless rendering).
    pub fn refresh_and_wait(&mut self, state: &AppState) {
        self.refresh(state);
        if let Some(pending) = self.pending_points.take()
            && let Ok(built) = pending.receiver.recv()
        {
            self.install(built);
            // The palette follows the new slots.
            self.seen = (u64::MAX, u64::MAX);
            self.refresh(state);
        }
    }

    /// Rebuilds what changed since the last call; the point cloud is rebuilt on its own
    /// thread (the old one stays on screen until the new one is in).
    pub fn refresh(&mut self, state: &AppState) {
        let arrived = self.take_built_points();
        if !arrived && self.seen == (state.data_generation, state.style_generation) {
            return;
        }
        let data_changed = self.seen.0 != state.data_generation;
        self.seen = (state.data_generation, state.style_generation);
        // Points depend on the scene and detections only: identify them by address.
        let source = match (&state.result, &state.partial.scene) {
            (Some(r), _) => Arc::as_ptr(&r.output) as usize,
            (None, Some(s)) => Arc::as_ptr(s) as usize,
            (None, None) => 0,
        };
        if data_changed && source != self.points_source {
            self.points_source = source;
            match (points_input(state), &state.loaded) {
                (Some(input), Some(loaded)) => {
                    let room = loaded.room.clone();
                    match super::background::spawn("roomlayout-points", move || {
                        build_points(&room, &input)
                    }) {
                        Some(receiver) => {
                            self.pending_points = Some(PendingPoints { source, receiver })
                        }
                        // No thread to be had: build here rather than show nothing.
                        None => {
                            if let Some(input) = points_input(state) {
                                self.install(build_points(&loaded.room, &input));
                            }
                        }
                    }
                }
                _ => {
                    self.pending_points = None;
                    self.points = None;
                    self.frusta = None;
                    self.bounds = None;
                    self.slots = Slots::default();
                }
            }
        }
        let selected: Vec<usize> = state.selection.clusters.iter().copied().collect();
        let generation = self.generation();
        let views = state
            .loaded
            .as_ref()
            .map(|l| l.room.views.len())
            .unwrap_or(0);
        let (palette, wireframe, up) = match &state.result {
            Some(r) => {
                let cross = self
                    .bounds
                    .map(|(lo, hi)| (hi - lo).length() as f64 * 0.01)
                    .unwrap_or(0.05);
                (
                    self.slots
                        .palette(&region_roles(&r.clusters), &selected, views),
                    {
                        // The capture's other rooms, greyed, around the edited one.
                        let mut lines = layout_lines(&r.layout, &selected, cross);
                        lines.extend(opening_lines(&r.layout, &r.truth_openings));
                        for other in &r.output.other_rooms {
                            lines.extend(other_room_lines(&other.layout));
                        }
                        lines
                    },
                    r.output.up,
                )
            }
            None => match &state.partial.clusters {
                Some(c) => (
                    self.slots.palette(&region_roles(c), &selected, views),
                    Vec::new(),
                    c.world_from_layout.rotation.y_axis,
                ),
                None => (
                    self.slots.palette(&Default::default(), &selected, views),
                    Vec::new(),
                    glam::DVec3::NEG_Y,
                ),
            },
        };
        self.palette = Some(Versioned::new(generation, palette));
        self.wireframe = Some(Versioned::new(generation, wireframe));
        self.up = up.as_vec3();
        if let Some((lo, hi)) = self.bounds
            && self.fitted_source != self.points_source
        {
            self.fitted_source = self.points_source;
            for c in &mut self.cameras {
                c.fit(lo, hi, self.up);
            }
        }
    }

    /// Whether there is anything to draw.
    pub fn has_points(&self) -> bool {
        self.points.as_ref().is_some_and(|p| !p.data.is_empty())
    }

    /// How many points are loaded.
    pub fn point_count(&self) -> usize {
        self.points.as_ref().map(|p| p.data.len()).unwrap_or(0)
    }
}

/// Which 3D panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scene3d {
    /// The fused pointmap.
    Pointmap,
    /// The layout's wireframe.
    Wireframe,
}

/// Screen-space picking: the wall whose projected polygon contains `pointer`, nearest
/// first; returns its cluster.
pub fn pick_wall(
    layout: &Layout,
    clip_from_world: Mat4,
    rect: Rect,
    pointer: Pos2,
) -> Option<usize> {
    let to_screen = |p: glam::DVec3| -> Option<(Coord<f64>, f32)> {
        let clip = clip_from_world * p.as_vec3().extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some((
            Coord {
                x: (rect.left() + (ndc.x + 1.0) / 2.0 * rect.width()) as f64,
                y: (rect.top() + (1.0 - ndc.y) / 2.0 * rect.height()) as f64,
            },
            ndc.z,
        ))
    };
    let point = Point::new(pointer.x as f64, pointer.y as f64);
    layout
        .planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .filter_map(|p| {
            let projected: Option<Vec<(Coord<f64>, f32)>> =
                p.polygon.iter().map(|v| to_screen(*v)).collect();
            let projected = projected?;
            let depth =
                projected.iter().map(|(_, z)| *z).sum::<f32>() / projected.len().max(1) as f32;
            let ring: Vec<Coord<f64>> = projected.into_iter().map(|(c, _)| c).collect();
            Polygon::new(LineString::new(ring), Vec::new())
                .contains(&point)
                .then_some((p.wall.map(|w| w.cluster)?, depth))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(cluster, _)| cluster)
}

/// Draws one 3D panel; returns a clicked wall cluster (with whether Ctrl/Shift was held).
pub fn scene_ui(
    ui: &mut egui::Ui,
    which: Scene3d,
    data: &mut SceneData,
    settings: &SceneSettings,
    state: &AppState,
    has_gpu: bool,
) -> Option<(Option<usize>, bool)> {
    let index = match which {
        Scene3d::Pointmap => 0,
        Scene3d::Wireframe => 1,
    };
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let camera = &mut data.cameras[index];
    let height_px = rect.height();
    if response.dragged_by(egui::PointerButton::Primary) && !ui.input(|i| i.modifiers.shift) {
        let d = response.drag_delta();
        camera.orbit(d.x, d.y, height_px);
    } else if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
        || (response.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift))
    {
        let d = response.drag_delta();
        camera.pan(d.x, d.y, height_px);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            camera.zoom((-scroll * 0.002).exp());
        }
    }
    if response.double_clicked() {
        camera.reset();
    }
    let clip_from_world = camera.clip_from_world(rect.width() / rect.height().max(1.0));
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_rgb(24, 26, 30));
    let mut clicked = None;
    if response.clicked()
        && let (Some(result), Some(pointer)) = (&state.result, response.interact_pointer_pos())
    {
        let toggle = ui.input(|i| i.modifiers.command || i.modifiers.shift);
        clicked = Some((
            pick_wall(&result.layout, clip_from_world, rect, pointer),
            toggle,
        ));
    }
    let show_points = which == Scene3d::Pointmap || settings.wireframe_over_points;
    let Some(palette) = data.palette.clone() else {
        return clicked;
    };
    if !has_gpu {
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "3D views need the wgpu renderer",
            egui::FontId::proportional(16.0),
            Color32::LIGHT_GRAY,
        );
        return clicked;
    }
    let mut lines = Vec::new();
    if settings.show_frusta
        && let Some(f) = &data.frusta
    {
        lines.push((FRUSTA, f.clone()));
    }
    if which == Scene3d::Wireframe
        && let Some(w) = &data.wireframe
    {
        lines.push((WIREFRAME, w.clone()));
    }
    let ppp = ui.ctx().pixels_per_point();
    let callback = ViewCallback {
        target_id: index as u64 + 1,
        size_px: [
            (rect.width() * ppp).round() as u32,
            (rect.height() * ppp).round() as u32,
        ],
        frame: FrameParams {
            clip_from_world,
            point_size_px: settings.point_size * ppp,
            min_confidence: settings.min_confidence,
            max_confidence: 30.0,
            color_mode: if which == Scene3d::Wireframe {
                ColorMode::Photo
            } else {
                settings.color_mode
            },
            background: [24.0 / 255.0, 26.0 / 255.0, 30.0 / 255.0, 1.0],
        },
        points: if show_points {
            data.points.clone().map(|p| (POINTS, p))
        } else {
            None
        },
        lines,
        palette,
    };
    painter.add(egui_wgpu::Callback::new_paint_callback(rect, callback));
    if !data.has_points() {
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "no pointmap yet: open an input and run (Ctrl+R)",
            egui::FontId::proportional(15.0),
            Color32::LIGHT_GRAY,
        );
    }
    clicked
}
