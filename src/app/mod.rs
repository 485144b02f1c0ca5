//! (gui) The desktop viewer and editor (eframe, wgpu renderer).
//!
//! [`RoomLayoutApp`] owns an [`AppState`](state::AppState) (all data and actions, no UI)
//! and a [`Worker`](worker::Worker) thread that opens inputs and runs the pipeline; the
//! UI code here only draws and turns clicks and shortcuts into state actions.

pub mod birdseye;
pub mod headless;
pub mod panels;
pub mod scene3d;
pub mod state;
pub mod views;
pub mod worker;

use std::path::{Path, PathBuf};
use std::time::Instant;

use eframe::egui::{self, Color32, Key, KeyboardShortcut, Modifiers, RichText};

use crate::infer::oracle::NoiseProfile;
use crate::io::session::SessionInput;
use crate::model::MergeMethod;
use crate::pipeline::{DetectorSource, PoseSource, Stage};
use birdseye::Step;
use panels::Panels;
use scene3d::SceneSettings;
use state::AppState;
use worker::{Event, Job, Worker};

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
        }
    }
}

/// How the app starts.
#[derive(Clone, Debug)]
pub struct AppConfig {
    /// What to open (`None`: the demo room).
    pub input: Option<PathBuf>,
    /// How to run (the command line's pipeline options; a reopened session brings its own).
    pub options: crate::pipeline::RunOptions,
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
            options: crate::pipeline::RunOptions::default(),
            session_path: state_dir.join("autosave.roomlayout.json"),
            export_dir: PathBuf::from("roomlayout-export"),
            use_storage: true,
        }
    }
}

/// Progress of the run in flight, per stage.
#[derive(Default)]
struct RunProgress {
    started: Option<Instant>,
    stages: Vec<(Stage, f64, Instant)>,
}

impl RunProgress {
    fn update(&mut self, stage: Stage, fraction: f64) {
        match self.stages.iter_mut().find(|s| s.0 == stage) {
            Some(s) => s.1 = s.1.max(fraction),
            None => self.stages.push((stage, fraction, Instant::now())),
        }
    }
}

/// Every action, with its shortcut (shown in tooltips, menus and the F1 overlay).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Action {
    Open,
    Run,
    Cancel,
    Merge,
    Split,
    NotWall,
    Undo,
    Redo,
    Export,
    SaveSession,
    Help,
    ResetCamera,
    NextTab,
    Move,
    OpenDemo,
    ToggleGrid,
}

/// Every action with its shortcut. This is also the order shortcuts are consumed in:
/// egui matches Ctrl+Z on Ctrl+Shift+Z too, so redo comes before undo.
const ACTIONS: [(Action, Modifiers, Key, &str); 16] = [
    (
        Action::Open,
        Modifiers::COMMAND,
        Key::O,
        "open the path typed in the side bar, or pick a folder",
    ),
    (
        Action::OpenDemo,
        Modifiers::COMMAND,
        Key::D,
        "open the built-in demo room",
    ),
    (Action::Run, Modifiers::COMMAND, Key::R, "run the pipeline"),
    (
        Action::Cancel,
        Modifiers::NONE,
        Key::Escape,
        "cancel the run / close overlays",
    ),
    (
        Action::Merge,
        Modifiers::NONE,
        Key::M,
        "merge the selected wall clusters",
    ),
    (
        Action::Split,
        Modifiers::NONE,
        Key::S,
        "split the selected segment into its own cluster",
    ),
    (
        Action::Move,
        Modifiers::NONE,
        Key::V,
        "move the selected segment into the cluster chosen under move to…",
    ),
    (
        Action::NotWall,
        Modifiers::NONE,
        Key::Delete,
        "mark the selected segment as not a wall",
    ),
    (
        Action::Redo,
        Modifiers::COMMAND.plus(Modifiers::SHIFT),
        Key::Z,
        "redo",
    ),
    (Action::Undo, Modifiers::COMMAND, Key::Z, "undo"),
    (
        Action::Export,
        Modifiers::COMMAND,
        Key::E,
        "export layout.json, .obj, .glb and cloud.ply",
    ),
    (
        Action::SaveSession,
        Modifiers::COMMAND,
        Key::S,
        "save the session",
    ),
    (Action::Help, Modifiers::NONE, Key::F1, "this help"),
    (
        Action::ResetCamera,
        Modifiers::NONE,
        Key::Home,
        "reset the 3D cameras",
    ),
    (Action::NextTab, Modifiers::COMMAND, Key::Tab, "next panel"),
    (
        Action::ToggleGrid,
        Modifiers::NONE,
        Key::G,
        "tabs or all four panels in a grid",
    ),
];

fn shortcut_text(ctx: &egui::Context, action: Action) -> String {
    ACTIONS
        .iter()
        .find(|a| a.0 == action)
        .map(|(_, m, k, _)| ctx.format_shortcut(&KeyboardShortcut::new(*m, *k)))
        .unwrap_or_default()
}

/// The application.
pub struct RoomLayoutApp {
    state: AppState,
    worker: Worker,
    settings: Settings,
    use_storage: bool,
    open_job: Option<u64>,
    run_job: Option<u64>,
    run_after_open: bool,
    progress: RunProgress,
    open_text: String,
    export_text: String,
    move_target: Option<usize>,
    show_help: bool,
    has_gpu: bool,
    panels: Panels,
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
        let worker = Worker::start(std::sync::Arc::new(move || ctx.request_repaint()))?;
        let mut app = RoomLayoutApp {
            state: AppState::new(config.session_path, config.export_dir.clone()),
            worker,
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
            move_target: None,
            show_help: false,
            has_gpu,
            panels: Panels::default(),
        };
        app.state.options = config.options;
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

    /// The state, mutable, for tests and tools (for example to fix a status message that
    /// holds a run time before a snapshot).
    pub fn state_mut(&mut self) -> &mut AppState {
        &mut self.state
    }

    /// Whether a job (open or run) is in flight.
    pub fn is_busy(&self) -> bool {
        self.open_job.is_some() || self.run_job.is_some()
    }

    fn submit(&mut self, job: Job) -> Option<u64> {
        match self.worker.submit(job) {
            Ok(n) => Some(n),
            Err(e) => {
                self.state.error = Some(e);
                None
            }
        }
    }

    /// Opens a path in the background; the current room stays until it has opened.
    pub fn open(&mut self, path: PathBuf) {
        self.open_text = path.display().to_string();
        self.run_job = None;
        self.open_job = self.submit(Job::Open(path));
        self.run_after_open = true;
    }

    /// Opens the demo room.
    pub fn open_demo(&mut self) {
        self.run_job = None;
        self.open_job = self.submit(Job::Demo);
        self.run_after_open = true;
    }

    /// Runs the pipeline on the open input.
    pub fn start_run(&mut self) {
        let Some(loaded) = self.state.loaded.clone() else {
            self.state.error = Some("nothing to run: open an input first".into());
            return;
        };
        self.progress = RunProgress {
            started: Some(Instant::now()),
            stages: Vec::new(),
        };
        self.state.partial = Default::default();
        self.run_job = self.submit(Job::Run {
            loaded,
            options: self.state.options.clone(),
        });
    }

    fn cancel(&mut self) {
        if self.run_job.take().is_some() || self.open_job.take().is_some() {
            self.worker.cancel();
            self.state.status = Some("cancelled".into());
        }
    }

    fn remember(&mut self, path: &Path) {
        self.settings.recent.retain(|p| p != path);
        self.settings.recent.insert(0, path.to_path_buf());
        self.settings.recent.truncate(10);
    }

    fn handle_events(&mut self) {
        while let Some(event) = self.worker.poll() {
            match event {
                Event::Opened {
                    job,
                    loaded,
                    session,
                } if Some(job) == self.open_job => {
                    self.open_job = None;
                    if let SessionInput::Path { path } = &loaded.input {
                        let path = path.clone();
                        self.remember(&path);
                    }
                    let reopened = session.is_some();
                    self.state.set_loaded(loaded, session.map(|s| *s));
                    if reopened {
                        self.state.status = Some("session reopened".into());
                    }
                    if self.run_after_open {
                        self.start_run();
                    }
                }
                Event::Progress {
                    job,
                    stage,
                    fraction,
                } if Some(job) == self.run_job => {
                    self.progress.update(stage, fraction);
                }
                Event::Partial { job, partial } if Some(job) == self.run_job => {
                    self.state.take_partial(partial);
                }
                Event::Finished { job, output } if Some(job) == self.run_job => {
                    self.run_job = None;
                    let seconds = self
                        .progress
                        .started
                        .map(|s| s.elapsed().as_secs_f64())
                        .unwrap_or(0.0);
                    self.state.set_output(*output);
                    if self.state.error.is_none() {
                        self.state.status = Some(format!("reconstructed in {seconds:.1} s"));
                    }
                }
                Event::Failed { job, message }
                    if Some(job) == self.open_job || Some(job) == self.run_job =>
                {
                    if Some(job) == self.open_job {
                        self.open_job = None;
                    } else {
                        self.run_job = None;
                    }
                    self.state.error = Some(message);
                }
                _ => {} // Events of cancelled or replaced jobs.
            }
        }
    }

    fn report<T>(&mut self, result: Result<T, String>) -> Option<T> {
        match result {
            Ok(v) => Some(v),
            Err(e) => {
                self.state.error = Some(e);
                None
            }
        }
    }

    /// Runs an edit (or undo/redo) on the state, shows its error, and autosaves after it.
    fn after_edit(&mut self, edit: impl FnOnce(&mut AppState) -> Result<(), String>) {
        let result = edit(&mut self.state);
        if self.report(result).is_some()
            && let Err(e) = self.state.autosave()
        {
            self.state.error = Some(format!("autosave: {e}"));
        }
    }

    fn act(&mut self, ctx: &egui::Context, action: Action) {
        match action {
            Action::Open => {
                let typed = self.open_text.trim().to_string();
                if !typed.is_empty() {
                    self.open(PathBuf::from(typed));
                } else if let Some(path) = rfd::FileDialog::new()
                    .set_title("Open a photo folder, Structured3D room, pairs.npz or session")
                    .pick_folder()
                {
                    self.open(path);
                }
            }
            Action::Run => self.start_run(),
            Action::Cancel => {
                if self.show_help {
                    self.show_help = false;
                } else {
                    self.cancel();
                }
            }
            Action::Merge => self.after_edit(AppState::merge_selected),
            Action::Split => self.after_edit(AppState::split_selected),
            Action::NotWall => self.after_edit(AppState::not_wall_selected),
            Action::Undo => self.after_edit(AppState::undo),
            Action::Redo => self.after_edit(AppState::redo),
            Action::Move => match self.move_target {
                Some(to) => self.after_edit(|s| s.move_selected_to(to)),
                None => self.state.error = Some("choose a cluster under move to… first".into()),
            },
            Action::OpenDemo => self.open_demo(),
            Action::ToggleGrid => self.settings.grid = !self.settings.grid,
            Action::Export => {
                self.state.export_dir = PathBuf::from(self.export_text.trim());
                if let Some(dir) = self.report(self.state.export()) {
                    self.state.status = Some(format!("exported to {}", dir.display()));
                }
            }
            Action::SaveSession => {
                let path = self.state.export_dir.join(format!(
                    "{}{}",
                    self.state
                        .loaded
                        .as_ref()
                        .map(|l| sanitize(&l.room.name))
                        .unwrap_or_else(|| "room".into()),
                    crate::io::session::SESSION_SUFFIX
                ));
                if self.report(self.state.save_session(&path)).is_some() {
                    self.state.status = Some(format!("session saved to {}", path.display()));
                }
            }
            Action::Help => self.show_help = !self.show_help,
            Action::ResetCamera => {
                for c in &mut self.panels.scene.cameras {
                    c.reset();
                }
            }
            Action::NextTab => {
                let i = Tab::ALL
                    .iter()
                    .position(|t| *t == self.settings.tab)
                    .unwrap_or(0);
                self.settings.tab = Tab::ALL[(i + 1) % Tab::ALL.len()];
            }
        }
        ctx.request_repaint();
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let typing = ctx.egui_wants_keyboard_input();
        let mut fired = Vec::new();
        ctx.input_mut(|i| {
            for (action, m, k, _) in &ACTIONS {
                let plain = *m == Modifiers::NONE && *k != Key::Escape && *k != Key::F1;
                if typing && plain {
                    continue;
                }
                if i.consume_shortcut(&KeyboardShortcut::new(*m, *k)) {
                    fired.push(*action);
                }
            }
        });
        for action in fired {
            self.act(ctx, action);
        }
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(path) = dropped.into_iter().next() {
            self.open(path);
        }
    }

    fn button(&mut self, ui: &mut egui::Ui, label: &str, action: Action, enabled: bool, tip: &str) {
        let text = format!("{tip} ({})", shortcut_text(ui.ctx(), action));
        if ui
            .add_enabled(enabled, egui::Button::new(label))
            .on_hover_text(text)
            .clicked()
        {
            self.act(ui.ctx(), action);
        }
    }

    fn side_bar(&mut self, ui: &mut egui::Ui) {
        ui.heading("roomlayout");
        let name = self.state.loaded.as_ref().map(|l| l.room.name.clone());
        ui.label(match &name {
            Some(n) => format!("input: {n}"),
            None => "no input".into(),
        });
        ui.horizontal(|ui| {
            let label = ui.label("path");
            let field = ui
                .add(
                    egui::TextEdit::singleline(&mut self.open_text)
                        .hint_text("folder, pairs.npz or session")
                        .desired_width(150.0)
                        .id_salt("open path"),
                )
                .labelled_by(label.id);
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
            if ui
                .button("Open")
                .on_hover_text(format!(
                    "open the typed path, or pick a folder when empty ({}); files can also be dropped on the window",
                    shortcut_text(ui.ctx(), Action::Open)
                ))
                .clicked()
                || enter
            {
                self.act(ui.ctx(), Action::Open);
            }
        });
        ui.horizontal(|ui| {
            self.button(
                ui,
                "Demo room",
                Action::OpenDemo,
                true,
                "open the built-in synthetic room",
            );
            let recent = self.settings.recent.clone();
            ui.menu_button("Recent", |ui| {
                if recent.is_empty() {
                    ui.label("nothing yet");
                }
                for p in recent {
                    if ui.button(p.display().to_string()).clicked() {
                        self.open(p);
                        ui.close();
                    }
                }
            });
        });
        ui.separator();
        ui.collapsing("Settings", |ui| {
            let o = &mut self.state.options;
            ui.label(match &o.backend {
                crate::pipeline::Backend::Oracle => {
                    "backend: oracle (from the command line: view --backend onnx …)".to_string()
                }
                crate::pipeline::Backend::Onnx(m) => format!(
                    "backend: onnx ({}{})",
                    match &m.pointmap {
                        crate::infer::models::PointmapModelFiles::Pair { model } =>
                            model.display().to_string(),
                        crate::infer::models::PointmapModelFiles::Split { encoder, .. } =>
                            encoder.display().to_string(),
                    },
                    if m.detector.is_some() {
                        " + detector"
                    } else {
                        ""
                    }
                ),
            });
            egui::ComboBox::from_label("oracle errors")
                .selected_text(match o.oracle.profile {
                    NoiseProfile::Realistic => "realistic",
                    NoiseProfile::Easy => "easy",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(
                        &mut o.oracle.profile,
                        NoiseProfile::Realistic,
                        "realistic",
                    )
                    .on_hover_text("errs like the real networks (the default)");
                    ui.selectable_value(&mut o.oracle.profile, NoiseProfile::Easy, "easy")
                        .on_hover_text("the earlier mild model: 1 % depth noise, 0.5° per pair");
                });
            ui.add(egui::Slider::new(&mut o.oracle.noise, 0.0..=3.0).text("oracle noise"));
            ui.add(egui::DragValue::new(&mut o.oracle.seed).prefix("seed "));
            egui::ComboBox::from_label("cameras")
                .selected_text(match o.poses {
                    PoseSource::Align => "global alignment",
                    PoseSource::GroundTruth => "ground truth",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.poses, PoseSource::Align, "global alignment");
                    ui.selectable_value(&mut o.poses, PoseSource::GroundTruth, "ground truth");
                });
            egui::ComboBox::from_label("regions")
                .selected_text(match o.detector {
                    DetectorSource::Oracle => "oracle",
                    DetectorSource::PlanesFromPointmap => "from the pointmap",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.detector, DetectorSource::Oracle, "oracle");
                    ui.selectable_value(
                        &mut o.detector,
                        DetectorSource::PlanesFromPointmap,
                        "from the pointmap",
                    );
                });
            egui::ComboBox::from_label("wall merge")
                .selected_text(match o.merge {
                    MergeMethod::Greedy => "greedy",
                    MergeMethod::Global => "global",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.merge, MergeMethod::Greedy, "greedy");
                    ui.selectable_value(&mut o.merge, MergeMethod::Global, "global");
                });
        });
        ui.horizontal(|ui| {
            let busy = self.run_job.is_some();
            let has_input = self.state.loaded.is_some();
            self.button(
                ui,
                "Run",
                Action::Run,
                has_input && !busy,
                "run the pipeline",
            );
            self.button(ui, "Cancel", Action::Cancel, self.is_busy(), "cancel");
        });
        if self.open_job.is_some() {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("opening…");
            });
        }
        if self.run_job.is_some() {
            let order = [
                Stage::Pointmaps,
                Stage::Detect,
                Stage::Align,
                Stage::Planes,
                Stage::Merge,
                Stage::Assemble,
            ];
            for stage in order {
                let (fraction, started) = self
                    .progress
                    .stages
                    .iter()
                    .find(|s| s.0 == stage)
                    .map(|s| (s.1, Some(s.2)))
                    .unwrap_or((0.0, None));
                let eta = match started {
                    Some(t) if fraction > 0.02 && fraction < 1.0 => {
                        let e = t.elapsed().as_secs_f64();
                        format!(" · {:.1} s left", e * (1.0 - fraction) / fraction)
                    }
                    Some(_) if fraction >= 1.0 => " · done".into(),
                    _ => String::new(),
                };
                ui.add(
                    egui::ProgressBar::new(fraction as f32)
                        .text(format!("{}{eta}", stage.name()))
                        .desired_width(230.0),
                );
            }
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        ui.separator();
        self.edit_bar(ui);
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("export to");
            ui.add(
                egui::TextEdit::singleline(&mut self.export_text)
                    .desired_width(150.0)
                    .id_salt("export dir"),
            );
            if ui.button("…").on_hover_text("pick a folder").clicked()
                && let Some(dir) = rfd::FileDialog::new().pick_folder()
            {
                self.export_text = dir.display().to_string();
            }
        });
        ui.horizontal(|ui| {
            let can_export = self.state.result.is_some();
            self.button(
                ui,
                "Export",
                Action::Export,
                can_export,
                "export the corrected layout",
            );
            self.button(
                ui,
                "Save session",
                Action::SaveSession,
                self.state.loaded.is_some(),
                "save the session into the export folder",
            );
        });
        ui.label(RichText::new(format!("autosave: {}", self.state.session_path.display())).small());
    }

    fn edit_bar(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("Walls").strong());
        let Some(result) = &self.state.result else {
            ui.label("run the pipeline to edit walls");
            return;
        };
        let (walls, floors, ceilings) = result.layout.counts();
        ui.label(format!(
            "{walls} walls, {floors} floor, {ceilings} ceiling; {} lines, {} junctions",
            result.layout.lines.len(),
            result.layout.junctions.len()
        ));
        let ids = result.clusters.cluster_ids();
        let counts: Vec<(usize, usize)> = ids
            .iter()
            .map(|c| {
                (
                    *c,
                    result
                        .clusters
                        .segments
                        .iter()
                        .filter(|s| s.cluster == *c)
                        .count(),
                )
            })
            .collect();
        let mut clicked = None;
        egui::ScrollArea::vertical()
            .max_height(180.0)
            .id_salt("clusters")
            .show(ui, |ui| {
                for (c, n) in &counts {
                    let rgb = crate::render::style::cluster_rgb(*c);
                    let selected = self.state.selection.clusters.contains(c);
                    ui.horizontal(|ui| {
                        let (swatch, _) =
                            ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                        ui.painter().rect_filled(
                            swatch,
                            2.0,
                            Color32::from_rgb(rgb[0], rgb[1], rgb[2]),
                        );
                        if ui
                            .selectable_label(
                                selected,
                                format!("wall cluster {c} · {n} segment(s)"),
                            )
                            .on_hover_text("click selects, Ctrl+click adds to the selection")
                            .clicked()
                        {
                            clicked =
                                Some((*c, ui.input(|i| i.modifiers.command || i.modifiers.shift)));
                        }
                    });
                }
            });
        if let Some((c, toggle)) = clicked {
            self.state.select_cluster(Some(c), toggle);
        }
        let segment = self.state.selection.segment;
        ui.label(match segment {
            Some(s) => format!("segment: view {} region {}", s.view, s.region),
            None => "segment: none (click one)".into(),
        });
        ui.horizontal_wrapped(|ui| {
            let two = self.state.selection.clusters.len() >= 2;
            self.button(
                ui,
                "Merge",
                Action::Merge,
                two,
                "merge the selected clusters",
            );
            self.button(
                ui,
                "Split",
                Action::Split,
                segment.is_some(),
                "split the selected segment out",
            );
            self.button(
                ui,
                "Not a wall",
                Action::NotWall,
                segment.is_some(),
                "drop the selected segment",
            );
        });
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("move target")
                .selected_text(match self.move_target {
                    Some(c) => format!("cluster {c}"),
                    None => "move to…".into(),
                })
                .show_ui(ui, |ui| {
                    for c in &ids {
                        ui.selectable_value(
                            &mut self.move_target,
                            Some(*c),
                            format!("cluster {c}"),
                        );
                    }
                });
            let can_move = segment.is_some() && self.move_target.is_some();
            self.button(
                ui,
                "Move",
                Action::Move,
                can_move,
                "move the selected segment into the chosen cluster",
            );
        });
        ui.horizontal(|ui| {
            let (u, r) = (self.state.history.can_undo(), self.state.history.can_redo());
            self.button(ui, "Undo", Action::Undo, u, "undo");
            self.button(ui, "Redo", Action::Redo, r, "redo");
            ui.label(format!("{} edit(s)", self.state.history.applied().len()));
        });
    }

    fn help(&mut self, ctx: &egui::Context) {
        let mut open = self.show_help;
        egui::Window::new("Keyboard shortcuts (F1)")
            .open(&mut open)
            .collapsible(false)
            .show(ctx, |ui| {
                egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                    for (action, _, _, what) in ACTIONS {
                        ui.label(RichText::new(shortcut_text(ctx, action)).monospace());
                        ui.label(what);
                        ui.end_row();
                    }
                    ui.label(RichText::new("Ctrl+click").monospace());
                    ui.label("add a wall to the selection (any panel)");
                    ui.end_row();
                    ui.label(RichText::new("Shift+drag").monospace());
                    ui.label("box-select walls (bird's-eye) / pan (3D)");
                    ui.end_row();
                });
            });
        self.show_help = open;
    }
}

fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl eframe::App for RoomLayoutApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.handle_events();
        self.shortcuts(&ctx);
        self.panels.scene.refresh(&self.state);
        egui::Panel::top("menu").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(RichText::new("roomlayout").strong());
                ui.separator();
                ui.checkbox(&mut self.settings.grid, "grid")
                    .on_hover_text("all four panels at once");
                if !self.settings.grid {
                    for t in Tab::ALL {
                        ui.selectable_value(&mut self.settings.tab, t, t.name())
                            .on_hover_text(format!(
                                "next panel: {}",
                                shortcut_text(&ctx, Action::NextTab)
                            ));
                    }
                }
                ui.separator();
                if ui
                    .button("Help")
                    .on_hover_text("keyboard shortcuts (F1)")
                    .clicked()
                {
                    self.show_help = !self.show_help;
                }
            });
        });
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if let Some(error) = self.state.error.clone() {
                    ui.colored_label(Color32::from_rgb(255, 110, 110), format!("error: {error}"));
                    if ui.small_button("×").on_hover_text("dismiss").clicked() {
                        self.state.error = None;
                    }
                } else if let Some(status) = &self.state.status {
                    ui.label(status);
                }
            });
        });
        egui::Panel::left("side")
            .resizable(true)
            .default_size(270.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_bar(ui));
            });
        egui::CentralPanel::default_margins().show(ui, |ui| {
            if self.settings.grid {
                panels::grid(
                    ui,
                    &mut self.panels,
                    &mut self.state,
                    &mut self.settings,
                    self.has_gpu,
                );
            } else {
                let tab = self.settings.tab;
                panels::panel(
                    ui,
                    tab,
                    &mut self.panels,
                    &mut self.state,
                    &mut self.settings,
                    self.has_gpu,
                );
            }
        });
        if self.show_help {
            self.help(&ctx);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.use_storage {
            eframe::set_value(storage, eframe::APP_KEY, &self.settings);
        }
    }
}

/// Opens the window (`roomlayout view [PATH]`) running with `run_options`.
pub fn run_viewer(
    input: Option<PathBuf>,
    run_options: crate::pipeline::RunOptions,
) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("roomlayout")
            .with_inner_size([1400.0, 900.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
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
