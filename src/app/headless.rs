//! (gui) Pictures of the app's panels with no window and no display (`roomlayout render`):
//! an input is opened and run as the window would, then the same panel code draws into an
//! offscreen egui frame on any wgpu adapter, lavapipe included.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use eframe::egui;
use image::RgbaImage;

use super::panels::{self, Panels};
use super::state::AppState;
use super::worker;
use super::{Settings, Tab};
use crate::model::RunOptions;
use crate::pipeline::{Observer, Stage};
use crate::render::headless::Headless;

/// What to draw: one panel, or all four in the app's 2×2 grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picture {
    /// One panel, filling the picture.
    Panel(Tab),
    /// The four panels.
    Grid,
}

impl Picture {
    /// Every picture, in the order `--view all` writes them.
    pub const ALL: [Picture; 5] = [
        Picture::Panel(Tab::Views),
        Picture::Panel(Tab::Pointmap),
        Picture::Panel(Tab::Birdseye),
        Picture::Panel(Tab::Wireframe),
        Picture::Grid,
    ];

    /// The command-line name: views, pointmap, birdseye, wireframe or grid.
    pub fn name(self) -> &'static str {
        match self {
            Picture::Panel(Tab::Views) => "views",
            Picture::Panel(Tab::Pointmap) => "pointmap",
            Picture::Panel(Tab::Birdseye) => "birdseye",
            Picture::Panel(Tab::Wireframe) => "wireframe",
            Picture::Grid => "grid",
        }
    }
}

/// The 3D panels' camera: angles around the scene's up direction (degrees) and a zoom that
/// multiplies the distance the automatic framing chose (< 1 is closer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// Angle around up, degrees (the framing's default is about 34°).
    pub yaw_deg: f32,
    /// Elevation above the horizontal, degrees, within ±89 (90 is clamped: from above).
    pub pitch_deg: f32,
    /// Distance factor.
    pub zoom: f32,
}

impl CameraView {
    /// Parses `YAW,PITCH[,ZOOM]` (degrees, degrees, factor).
    pub fn parse(text: &str) -> Result<CameraView, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let number = |s: &str| {
            s.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("camera {text:?}: {s:?} is not a number (expected YAW,PITCH[,ZOOM] in degrees)"))
        };
        let (yaw_deg, pitch_deg, zoom) = match parts.as_slice() {
            [y, p] => (number(y)?, number(p)?, 1.0),
            [y, p, z] => (number(y)?, number(p)?, number(z)?),
            _ => {
                return Err(format!(
                    "camera {text:?}: expected YAW,PITCH[,ZOOM], for example 30,40 or 0,89,0.8"
                ));
            }
        };
        if zoom <= 0.0 {
            return Err(format!("camera {text:?}: the zoom must be above 0"));
        }
        Ok(CameraView {
            yaw_deg,
            pitch_deg,
            zoom,
        })
    }
}

/// How the pictures are drawn.
#[derive(Clone, Debug)]
pub struct PictureOptions {
    /// Size in points (= pixels at scale 1).
    pub size_pt: [f32; 2],
    /// Pixels per point.
    pub scale: f32,
    /// The 3D camera (`None`: the automatic framing, as the window opens with).
    pub camera: Option<CameraView>,
    /// Panel settings (colour mode, bird's-eye step, zoom…), as the window keeps them.
    pub settings: Settings,
}

/// Opens `input` (a room, pairs.npz, photo folder or session; `None`: the demo room) and
/// runs the pipeline to the end on this thread, as the window's worker does, edits of a
/// session replayed. `options` is used unless the session brings its own. Session edits
/// that no longer apply are left out (there is no one to ask), and `state.error` lists
/// them, as the window's status bar would.
pub fn open_and_run(
    input: Option<&Path>,
    options: &RunOptions,
    progress: &(dyn Fn(Stage, f64) + Sync),
) -> Result<AppState, String> {
    let never = std::sync::atomic::AtomicBool::new(false);
    let (loaded, session) = match input {
        Some(path) => worker::open(path, &never)?,
        None => (worker::demo(&never)?, None),
    };
    let mut state = AppState::new(
        std::env::temp_dir().join("roomlayout-render.roomlayout.json"),
        std::env::temp_dir(),
    );
    state.options = options.clone();
    state.set_loaded(loaded.clone(), session);
    let observer = Observer {
        progress,
        partial: None,
        notice: None,
    };
    let output = worker::run(&loaded, &state.options, &observer, &AtomicBool::new(false))?;
    state.set_output(output);
    if state.pending_run.is_some() {
        state.take_pending_run()?;
    }
    Ok(state)
}

/// Draws each of `pictures` of `state` offscreen.
pub fn render_pictures(
    state: &mut AppState,
    pictures: &[Picture],
    options: &PictureOptions,
) -> crate::Result<Vec<RgbaImage>> {
    let mut gpu = Headless::new()?;
    let ctx = egui::Context::default();
    let mut panels = Panels::default();
    panels.scene.refresh_and_wait(state);
    panels.textures.refresh_and_wait(&ctx, state);
    if let Some(view) = options.camera {
        for camera in &mut panels.scene.cameras {
            camera.yaw_rad = view.yaw_deg.to_radians();
            camera.pitch_rad = view.pitch_deg.clamp(-89.0, 89.0).to_radians();
            camera.distance *= view.zoom;
        }
    }
    let mut settings = options.settings.clone();
    let mut images = Vec::with_capacity(pictures.len());
    for &picture in pictures {
        let image = gpu.render_ui(&ctx, options.size_pt, options.scale, 3, |ui| {
            egui::CentralPanel::default_margins().show(ui, |ui| match picture {
                Picture::Panel(tab) => {
                    panels::panel_ui(ui, tab, &mut panels, state, &mut settings, true)
                }
                Picture::Grid => panels::grid_ui(ui, &mut panels, state, &mut settings, true),
            });
        })?;
        images.push(image);
    }
    Ok(images)
}
