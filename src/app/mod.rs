//! (gui) The desktop viewer and editor (eframe, wgpu renderer).
//!
//! [`RoomLayoutApp`] owns an [`AppState`](state::AppState) (all data and actions, no UI)
//! and a [`Worker`](worker::Worker) thread that opens inputs and runs the pipeline; the
//! UI code here only draws and turns clicks and shortcuts into state actions.

mod backend;
mod background;
pub mod birdseye;
pub mod headless;
mod jobs;
mod menu;
pub mod panels;
pub mod scene3d;
mod side_bar;
pub mod state;
mod status_bar;
pub mod views;
pub mod worker;
pub mod writer;

use std::path::PathBuf;

use eframe::egui;

use birdseye::Step;
use jobs::RunProgress;
use panels::Panels;
use scene3d::SceneSettings;
use state::AppState;
use worker::Worker;
use writer::Writer;

/// The panels of the central area.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Tab {
    /// Photos with regions.
    #[default]
    Views,
    /// The fused pointmap.
    Pointmap,
    /// The wall merge from above.
    Birdseye,
    /// The layout in 3D.
    Wireframe,
}

impl Tab {
    pub(crate) const ALL: [Tab; 4] = [Tab::Views, Tab::Pointmap, Tab::Birdseye, Tab::Wireframe];
    pub(crate) fn name(self) -> &'static str {
        match self {
            Tab::Views => "Views",
            Tab::Pointmap => "Pointmap",
            Tab::Birdseye => "Bird's-eye",
            Tab::Wireframe => "Wireframe",
        }
    }
}

/// Window settings kept between runs (eframe storage).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Recently opened paths, newest first.
    pub recent: Vec<PathBuf>,
    /// Tabs (false) or a 2×2 grid (true).
    pub grid: bool,
    /// The tab shown.
    pub tab: Tab,
    /// 3D panel settings.
    pub scene: SceneSettings,
    /// Bird's-eye step.
    pub step: Step,
    /// Views zoom.
    pub views_zoom: f32,
    /// Wall lengths on the bird's-eye plan.
    pub show_lengths: bool,
    /// The backend chosen in the side bar's Settings.
    pub backend: backend::BackendSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            recent: Vec::new(),
            grid: false,
            tab: Tab::Views,
            scene: SceneSettings::default(),
            step: Step::Clustered,
            views_zoom: 0.6,
            show_lengths: true,
            backend: backend::BackendSettings::default(),
        }
    }
}

/// How the app starts.
#[derive(Clone, Debug)]
pub struct AppConfig {
    /// What to open (`None`: the demo room).
    pub input: Option<PathBuf>,
    /// How to run (the command line's pipeline options; a reopened session brings its own).
    pub options: crate::model::RunOptions,
    /// Where the session is autosaved.
    pub session_path: PathBuf,
    /// Where exports go.
    pub export_dir: PathBuf,
    /// Read and write eframe's stored settings.
    pub use_storage: bool,
}

impl AppConfig {
    /// Defaults: autosave under `$XDG_STATE_HOME/roomlayout` (or `~/.local/state`),
    /// export into `./roomlayout-export`.
    pub fn new(input: Option<PathBuf>) -> Self {
        let state_dir = std::env::var_os("XDG_STATE_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))
            .unwrap_or_else(std::env::temp_dir)
            .join("roomlayout");
        AppConfig {
            input,
            options: crate::model::RunOptions::default(),
            session_path: state_dir.join("autosave.roomlayout.json"),
            export_dir: PathBuf::from("roomlayout-export"),
            use_storage: true,
        }
    }
}

/// The application.
pub struct RoomLayoutApp {
    state: AppState,
    worker: Worker,
    writer: Writer,
    dialog: Option<jobs::PendingDialog>,
    settings: Settings,
    use_storage: bool,
    open_job: Option<u64>,
    run_job: Option<u64>,
    run_after_open: bool,
    progress: RunProgress,
    open_text: String,
    export_text: String,
    /// The path field to give the keyboard to on the next frame (a dialog that could not
    /// be shown: the path is typed instead).
    focus_path: Option<jobs::DialogPurpose>,
    move_target: Option<usize>,
    show_help: bool,
    /// The message log's window is open.
    show_log: bool,
    has_gpu: bool,
    panels: Panels,
    model_check: Option<backend::ModelCheckState>,
    /// The side bar's known length, distance and camera height fields (metres, as typed).
    scale_text: String,
    camera_view: usize,
    camera_text: String,
    /// The selected opening's sill and head fields (as typed) and the opening they were
    /// filled from.
    opening_text: (String, String, Option<usize>),
}

impl RoomLayoutApp {
    /// Creates the app: installs the 3D renderer, restores settings, starts the worker
    /// and opens `config.input` (or the demo room) and runs it.
    pub fn new(cc: &eframe::CreationContext<'_>, config: AppConfig) -> anyhow::Result<Self> {
        let has_gpu = match &cc.wgpu_render_state {
            Some(rs) => {
                crate::render::callback::install(rs);
                true
            }
            None => false,
        };
        let settings: Settings = if config.use_storage {
            cc.storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                .unwrap_or_default()
        } else {
            Settings::default()
        };
        let ctx = cc.egui_ctx.clone();
        let wake: worker::Wake = std::sync::Arc::new(move || ctx.request_repaint());
        background::start_background_pool();
        let worker = Worker::start(wake.clone())?;
        let writer = Writer::start(wake)?;
        let mut app = RoomLayoutApp {
            state: AppState::new(config.session_path, config.export_dir.clone()),
            worker,
            writer,
            dialog: None,
            settings,
            use_storage: config.use_storage,
            open_job: None,
            run_job: None,
            run_after_open: true,
            progress: RunProgress::default(),
            open_text: config
                .input
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            export_text: config.export_dir.display().to_string(),
            focus_path: None,
            move_target: None,
            show_help: false,
            show_log: false,
            has_gpu,
            panels: Panels::default(),
            model_check: None,
            scale_text: String::new(),
            camera_view: 0,
            camera_text: String::new(),
            opening_text: Default::default(),
        };
        app.state.options = config.options;
        // The command line's backend wins; else the one chosen in the window last time.
        if app.state.options.backend != crate::model::Backend::Oracle {
            app.settings.backend =
                backend::BackendSettings::from_backend(&app.state.options.backend);
        } else if app.settings.backend.onnx {
            app.backend_changed();
        }
        match config.input {
            Some(path) => app.open(path),
            None => app.open_demo(),
        }
        Ok(app)
    }

    /// The state, for tests and tools.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// The panel shown (in tabs mode), for tests and tools.
    pub fn tab(&self) -> Tab {
        self.settings.tab
    }

    /// The bird's-eye panel's tool, drag and transform, for tests and tools (to click a
    /// layout point).
    pub fn birdseye(&self) -> &birdseye::BirdseyeState {
        &self.panels.birdseye
    }

    /// The views panel's textures and where it drew them, for tests and tools (to click
    /// a region).
    pub fn view_textures(&self) -> &views::ViewTextures {
        &self.panels.textures
    }

    /// The state, mutable, for tests and tools (for example to fix a status message that
    /// holds a run time before a snapshot).
    pub fn state_mut(&mut self) -> &mut AppState {
        &mut self.state
    }

    /// Whether a job (open or run), a write (export, session, autosave), a point-cloud
    /// rebuild or the Views panel's textures are in flight.
    pub fn is_busy(&self) -> bool {
        self.open_job.is_some()
            || self.run_job.is_some()
            || self.writer.pending().is_some()
            || self.panels.scene.points_pending()
            || self.panels.textures.pending()
            || self.model_check_pending()
    }
}

impl eframe::App for RoomLayoutApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.handle_events();
        self.handle_writes();
        if self.state.poll_suggestions() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        self.handle_dialog();
        self.poll_model_check();
        self.handle_shortcuts(&ctx);
        self.panels.scene.refresh(&self.state);
        self.panels.textures.refresh(&ctx, &self.state);
        self.menu_bar_ui(ui);
        self.status_bar_ui(ui);
        egui::Panel::left("side")
            .resizable(true)
            .default_size(270.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_bar_ui(ui));
            });
        let edit = egui::CentralPanel::default_margins()
            .show(ui, |ui| {
                if self.settings.grid {
                    panels::grid_ui(
                        ui,
                        &mut self.panels,
                        &mut self.state,
                        &mut self.settings,
                        self.has_gpu,
                    )
                } else {
                    let tab = self.settings.tab;
                    panels::panel_ui(
                        ui,
                        tab,
                        &mut self.panels,
                        &mut self.state,
                        &mut self.settings,
                        self.has_gpu,
                    )
                }
            })
            .inner;
        if let Some(edit) = edit {
            self.after_edit(|s| s.edit(edit));
        }
        if self.show_help {
            self.help_window(&ctx);
        }
        if self.show_log {
            self.message_log_ui(&ctx);
        }
        self.pending_run_ui(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.use_storage {
            eframe::set_value(storage, eframe::APP_KEY, &self.settings);
        }
    }

    fn on_exit(&mut self) {
        // The autosave of the last edit may still be on its way to the disk.
        for done in self.writer.flush(std::time::Duration::from_secs(10)) {
            if let Err(e) = done.result {
                eprintln!("roomlayout: {e}");
            }
        }
    }
}

/// The window icon (`assets/icon.png`, compiled in), as RGBA.
pub fn window_icon() -> crate::Result<egui::IconData> {
    let image = image::load_from_memory_with_format(
        include_bytes!("../../assets/icon.png"),
        image::ImageFormat::Png,
    )
    .map_err(|e| crate::Error::Invalid(format!("assets/icon.png (compiled in): {e}")))?
    .into_rgba8();
    Ok(egui::IconData {
        width: image.width(),
        height: image.height(),
        rgba: image.into_raw(),
    })
}

/// The window's settings: title, size, file drops, icon, the wgpu renderer.
pub fn native_options() -> anyhow::Result<eframe::NativeOptions> {
    Ok(eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("roomlayout")
            .with_inner_size([1400.0, 900.0])
            .with_drag_and_drop(true)
            .with_icon(window_icon()?),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    })
}

/// Why the window cannot open here, if it cannot: on Linux and the BSDs, neither an X
/// display (`DISPLAY`) nor a Wayland one (`WAYLAND_DISPLAY`) is set. The message names the
/// commands that need none.
pub fn no_display(
    x_display: Option<&std::ffi::OsStr>,
    wayland_display: Option<&std::ffi::OsStr>,
) -> Option<String> {
    let unix_desktop = cfg!(any(
        target_os = "linux",
        target_os = "freebsd",
        target_os = "openbsd",
        target_os = "netbsd"
    ));
    let set = |v: Option<&std::ffi::OsStr>| v.is_some_and(|v| !v.is_empty());
    (unix_desktop && !set(x_display) && !set(wayland_display)).then(|| {
        "no display: neither DISPLAY nor WAYLAND_DISPLAY is set, so the window cannot open. \
         Without a display, `roomlayout run INPUT` reconstructs and exports and \
         `roomlayout render INPUT --view all` draws the panels to PNG; for the window, run \
         it in a desktop session, over `ssh -X`, or under `xvfb-run roomlayout`"
            .to_string()
    })
}

/// Opens the window (`roomlayout view [PATH]`) running with `run_options`.
pub fn run_viewer(
    input: Option<PathBuf>,
    run_options: crate::model::RunOptions,
) -> anyhow::Result<()> {
    if let Some(reason) = no_display(
        std::env::var_os("DISPLAY").as_deref(),
        std::env::var_os("WAYLAND_DISPLAY").as_deref(),
    ) {
        anyhow::bail!("{reason}");
    }
    let options = native_options()?;
    let config = AppConfig {
        options: run_options,
        ..AppConfig::new(input)
    };
    eframe::run_native(
        "roomlayout",
        options,
        Box::new(move |cc| {
            let app = RoomLayoutApp::new(cc, config)
                .map_err(|e| -> Box<dyn std::error::Error + Send + Sync> { e.into() })?;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window failed: {e}"))
}
