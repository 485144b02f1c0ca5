//! The actions with their shortcuts, what each does, the top menu bar and the F1 overlay.

use std::path::PathBuf;

use eframe::egui::{self, Key, KeyboardShortcut, Modifiers, RichText};

use super::state::AppState;
use super::{RoomLayoutApp, Tab};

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
    ToggleGrid,
    ToolSelect,
    ToolEditWalls,
    ToolDrawWall,
    ToolMeasure,
    ToggleLengths,
}

/// Every action with its shortcut. This is also the order shortcuts are consumed in:
/// egui matches Ctrl+Z on Ctrl+Shift+Z too, so redo comes before undo.
pub(super) const ACTIONS: [(Action, Modifiers, Key, &str); 21] = [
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
        "delete the selected wall (edit walls tool), else mark the selected segment as not a wall",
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
        "reset the 3D cameras",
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
            Action::Run => self.start_run(),
            Action::Cancel => {
                if self.show_help {
                    self.show_help = false;
                } else if self.panels.birdseye.drag.is_some()
                    || self.panels.birdseye.drawing.is_some()
                    || !self.panels.birdseye.measure.is_empty()
                {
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
            Action::ToolSelect
            | Action::ToolEditWalls
            | Action::ToolDrawWall
            | Action::ToolMeasure => {
                use super::birdseye::Tool;
                self.panels.birdseye.cancel();
                self.panels.birdseye.tool = match action {
                    Action::ToolSelect => Tool::Select,
                    Action::ToolEditWalls => Tool::EditWalls,
                    Action::ToolDrawWall => Tool::DrawWall,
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
        if let Some(path) = dropped.into_iter().next() {
            self.open(path);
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
