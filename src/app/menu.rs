//! The actions with their shortcuts, what each does, the top menu bar and the F1 overlay.

use std::path::PathBuf;

use eframe::egui::{self, Key, KeyboardShortcut, Modifiers, RichText};

use super::state::AppState;
use super::writer::WriteKind;
use super::{RoomLayoutApp, Settings, Tab};

/// Every action, with its shortcut (shown in tooltips, menus and the F1 overlay).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Action {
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
    OpenFiles,
    ToggleGrid,
    ToolSelect,
    ToolEditWalls,
    ToolDrawWall,
    ToolOpenings,
    ToolMeasure,
    ToggleLengths,
    FlipSwing,
    NextOpeningKind,
}

/// Every action with its shortcut. This is also the order shortcuts are consumed in:
/// egui matches Ctrl+Z on Ctrl+Shift+Z too, so redo comes before undo.
pub(super) const ACTIONS: [(Action, Modifiers, Key, &str); 25] = [
    (
        Action::OpenFiles,
        Modifiers::COMMAND.plus(Modifiers::SHIFT),
        Key::O,
        "pick files to open: photos (several are one room), a pairs.npz, a cache's npz or a session",
    ),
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
        "delete the selected opening, else the selected wall (edit walls tool), else mark the selected segment as not a wall",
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
        "export layout.json, .obj, .glb, cloud.ply and the floor plan (.svg, .dxf)",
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
        "fit every panel to the room: the 3D cameras and the plan; the photos back to their first zoom",
    ),
    (Action::NextTab, Modifiers::COMMAND, Key::Tab, "next panel"),
    (
        Action::ToggleGrid,
        Modifiers::NONE,
        Key::G,
        "tabs or all four panels in a grid",
    ),
    (
        Action::ToolSelect,
        Modifiers::NONE,
        Key::Q,
        "bird's-eye: the select tool",
    ),
    (
        Action::ToolEditWalls,
        Modifiers::NONE,
        Key::E,
        "bird's-eye: edit walls (drag a line, an end or the turn handle)",
    ),
    (
        Action::ToolDrawWall,
        Modifiers::NONE,
        Key::W,
        "bird's-eye: draw a wall (two clicks)",
    ),
    (
        Action::ToolOpenings,
        Modifiers::NONE,
        Key::O,
        "bird's-eye: openings (two clicks along a wall, or a rectangle on a photo, draw a door, window or opening; click one to select it, drag its sides)",
    ),
    (
        Action::FlipSwing,
        Modifiers::NONE,
        Key::F,
        "flip the selected door's swing (hinge side, then the side it opens to)",
    ),
    (
        Action::NextOpeningKind,
        Modifiers::NONE,
        Key::K,
        "the selected opening's next kind (door, window, plain opening)",
    ),
    (
        Action::ToolMeasure,
        Modifiers::NONE,
        Key::D,
        "bird's-eye: measure between two wall ends",
    ),
    (
        Action::ToggleLengths,
        Modifiers::NONE,
        Key::L,
        "bird's-eye: wall lengths on or off",
    ),
];

pub(super) fn shortcut_text(ctx: &egui::Context, action: Action) -> String {
    ACTIONS
        .iter()
        .find(|a| a.0 == action)
        .map(|(_, m, k, _)| ctx.format_shortcut(&KeyboardShortcut::new(*m, *k)))
        .unwrap_or_default()
}

impl RoomLayoutApp {
    pub(super) fn act(&mut self, ctx: &egui::Context, action: Action) {
        match action {
            Action::Open => self.open_typed_or_picked(),
            Action::OpenFiles => self.pick_input_files(),
            Action::Run => self.start_run(),
            Action::Cancel => {
                if self.show_help {
                    self.show_help = false;
                } else if self.panels.birdseye.busy() {
                    self.panels.birdseye.cancel();
                } else {
                    self.cancel();
                }
            }
            Action::Merge => self.after_edit(AppState::merge_selected),
            Action::Split => self.after_edit(AppState::split_selected),
            Action::NotWall => self.after_edit(AppState::delete_selected),
            Action::Undo => self.after_edit(AppState::undo),
            Action::Redo => self.after_edit(AppState::redo),
            Action::Move => match self.move_target {
                Some(to) => self.after_edit(|s| s.move_selected_to(to)),
                None => self
                    .state
                    .report_error("choose a cluster under move to… first"),
            },
            Action::OpenDemo => self.open_demo(),
            Action::FlipSwing => self.after_edit(AppState::flip_selected_swing),
            Action::NextOpeningKind => self.after_edit(AppState::next_kind_of_selected_opening),
            Action::ToolSelect
            | Action::ToolEditWalls
            | Action::ToolDrawWall
            | Action::ToolOpenings
            | Action::ToolMeasure => {
                use super::birdseye::Tool;
                self.panels.birdseye.cancel();
                self.panels.birdseye.tool = match action {
                    Action::ToolSelect => Tool::Select,
                    Action::ToolEditWalls => Tool::EditWalls,
                    Action::ToolDrawWall => Tool::DrawWall,
                    Action::ToolOpenings => Tool::Openings,
                    _ => Tool::Measure,
                };
                if self.panels.birdseye.tool != Tool::Select && !self.settings.grid {
                    self.settings.tab = Tab::Birdseye;
                }
            }
            Action::ToggleLengths => self.settings.show_lengths = !self.settings.show_lengths,
            Action::ToggleGrid => self.settings.grid = !self.settings.grid,
            Action::Export => self.export(),
            Action::SaveSession => self.save_session(),
            Action::Help => self.show_help = !self.show_help,
            Action::ResetCamera => {
                for c in &mut self.panels.scene.cameras {
                    c.reset();
                }
                self.panels.birdseye.request_fit();
                self.settings.views_zoom = Settings::default().views_zoom;
                self.state.report_status("every panel fitted to the room");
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

    /// Fires the actions whose shortcuts were pressed (plain keys not while typing) and
    /// opens a file dropped on the window.
    pub(super) fn handle_shortcuts(&mut self, ctx: &egui::Context) {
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
        if !dropped.is_empty() {
            self.open_dropped(dropped);
        }
    }

    /// The top bar: tabs (or the grid switch) and help.
    pub(super) fn menu_bar_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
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
                if self.state.has_previous_run()
                    && ui
                        .button("Back to the previous run")
                        .on_hover_text(
                            "the run a newer one replaced, with all its edits (the newer one can be brought back the same way)",
                        )
                        .clicked()
                {
                    self.after_edit(AppState::restore_previous_run);
                }
            });
        });
    }

    /// The F1 overlay listing every shortcut.
    pub(super) fn help_window(&mut self, ctx: &egui::Context) {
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
                    ui.label(RichText::new("Shift (turning)").monospace());
                    ui.label("snap a wall's turn to 15° and the room's axes");
                    ui.end_row();
                    ui.label(RichText::new("Alt (dragging)").monospace());
                    ui.label("no snapping to the other walls' ends and lines");
                    ui.end_row();
                    ui.label(RichText::new("double-click").monospace());
                    ui.label("start a wall (edit walls tool)");
                    ui.end_row();
                    ui.label(RichText::new("right click").monospace());
                    ui.label("a region's kind (views panel)");
                    ui.end_row();
                });
            });
        self.show_help = open;
    }
}

/// Where the session a taken run replaced is kept: beside `session_path` (the autosave),
/// `NAME.before-run.roomlayout.json`.
pub fn before_run_path(session_path: &std::path::Path) -> PathBuf {
    use crate::io::session::SESSION_SUFFIX;
    let name = session_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name.strip_suffix(SESSION_SUFFIX).unwrap_or(&name);
    session_path.with_file_name(format!("{stem}.before-run{SESSION_SUFFIX}"))
}

impl RoomLayoutApp {
    /// The question a finished run that would drop edits asks: take it (the edits that
    /// still apply are kept, the current session is saved first and can be brought back)
    /// or keep the current run and every edit.
    pub(super) fn pending_run_ui(&mut self, ctx: &egui::Context) {
        let Some(pending) = &self.state.pending_run else {
            return;
        };
        let (kept, dropped) = (pending.kept.len(), pending.dropped.clone());
        let before = before_run_path(&self.state.session_path);
        let mut choice = None;
        egui::Modal::new(egui::Id::unique("roomlayout pending run")).show(ctx, |ui| {
            ui.set_max_width(560.0);
            ui.heading("The new run would drop edits");
            ui.label(format!(
                "{} of your {} edit(s) no longer apply to the new run:",
                dropped.len(),
                kept + dropped.len()
            ));
            egui::ScrollArea::vertical()
                .max_height(220.0)
                .show(ui, |ui| {
                    for (edit, why) in &dropped {
                        ui.label(format!("• {} — {why}", edit.describe()));
                    }
                });
            ui.label(format!(
                "The other {kept} edit(s) still apply and are kept. Taking the new run saves \
                 the current session to {} first, and \"Back to the previous run\" (top bar) \
                 brings the current run back with every edit.",
                before.display()
            ));
            ui.horizontal(|ui| {
                if ui
                    .button(format!("Take the new run ({} dropped)", dropped.len()))
                    .clicked()
                {
                    choice = Some(true);
                }
                if ui.button("Keep the current run").clicked() {
                    choice = Some(false);
                }
            });
        });
        match choice {
            Some(true) => self.take_pending_run(),
            Some(false) => self.state.keep_current_run(),
            None => {}
        }
    }

    /// Takes the held run after saving the session it replaces beside the autosave.
    fn take_pending_run(&mut self) {
        if let Some(session) = self.state.session() {
            let path = before_run_path(&self.state.session_path);
            let queued = self.writer.submit(WriteKind::Session, move || {
                crate::io::session::write_session(&path, &session)
                    .map(|()| String::new())
                    .map_err(|e| format!("keeping the replaced session: {e}"))
            });
            self.report(queued);
        }
        self.after_edit(AppState::take_pending_run);
    }
}
