//! The side bar: what is open, how to run it, the run's progress, the selection and its
//! edits, and export.

use eframe::egui::{self, Key, RichText};

use super::RoomLayoutApp;
use super::menu::{Action, shortcut_text};
use crate::model::{DetectorSource, MergeMethod, NoiseProfile, PairGraph, PoseSource};
use crate::pipeline::Stage;

mod edit_bar;
mod measure;
mod openings_bar;

impl RoomLayoutApp {
    /// A button that fires `action`, its tooltip naming the shortcut.
    fn button_ui(
        &mut self,
        ui: &mut egui::Ui,
        label: &str,
        action: Action,
        enabled: bool,
        tip: &str,
    ) {
        let text = format!("{tip} ({})", shortcut_text(ui.ctx(), action));
        if ui
            .add_enabled(enabled, egui::Button::new(label))
            .on_hover_text(text)
            .clicked()
        {
            self.act(ui.ctx(), action);
        }
    }

    /// The side bar: input, run settings, progress, selection and edits, export.
    pub(super) fn side_bar_ui(&mut self, ui: &mut egui::Ui) {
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
            self.take_focus_if_asked(&field, super::jobs::DialogPurpose::Open);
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
            if ui
                .button("Files…")
                .on_hover_text(format!(
                    "pick files: photos (several are one room, in name order), a pairs.npz, a cache's npz or a session ({})",
                    shortcut_text(ui.ctx(), Action::OpenFiles)
                ))
                .clicked()
            {
                self.act(ui.ctx(), Action::OpenFiles);
            }
        });
        ui.horizontal(|ui| {
            self.button_ui(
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
            self.backend_ui(ui);
            let o = &mut self.state.options;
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
                    PoseSource::Known => "known cameras (COLMAP)",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.poses, PoseSource::Align, "global alignment");
                    ui.selectable_value(&mut o.poses, PoseSource::GroundTruth, "ground truth");
                });
            egui::ComboBox::from_label("regions")
                .selected_text(match o.detector {
                    DetectorSource::Boxes => "detector boxes",
                    DetectorSource::OracleMasks => "oracle masks",
                    DetectorSource::PlanesFromPointmap => "from the pointmap",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.detector, DetectorSource::Boxes, "detector boxes")
                        .on_hover_text("boxes with a class and a score, as NonCuboid gives them, turned into regions on the pointmaps");
                    ui.selectable_value(&mut o.detector, DetectorSource::OracleMasks, "oracle masks")
                        .on_hover_text("the oracle's masks: the dataset's labels with mask errors");
                    ui.selectable_value(
                        &mut o.detector,
                        DetectorSource::PlanesFromPointmap,
                        "from the pointmap",
                    );
                });
            ui.add_enabled(
                o.detector == DetectorSource::Boxes,
                egui::Checkbox::new(&mut o.unboxed_planes, "and planes no box took"),
            )
            .on_hover_text(
                "with detector boxes, also the planes the pointmap shows where no box is (walls the detector missed; run --unboxed-planes)",
            )
            .on_disabled_hover_text("only with detector boxes: masks and the pointmap find every plane already");
            egui::ComboBox::from_label("pairs")
                .selected_text(o.pairs.to_string())
                .show_ui(ui, |ui| {
                    for graph in [
                        PairGraph::Auto,
                        PairGraph::Complete,
                        PairGraph::SlidingWindow(1),
                        PairGraph::SlidingWindow(2),
                        PairGraph::SlidingWindow(3),
                        PairGraph::Similar(8),
                        PairGraph::OneReference(0),
                    ] {
                        ui.selectable_value(&mut o.pairs, graph, graph.to_string());
                    }
                })
                .response
                .on_hover_text(
                    "which photo pairs the pointmap network runs on: auto is complete up to 8 photos, else each photo with its 12 most similar photos (similar-12, joined by a spanning set)",
                );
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
            self.button_ui(
                ui,
                "Run",
                Action::Run,
                has_input && !busy,
                "run the pipeline",
            );
            self.button_ui(ui, "Cancel", Action::Cancel, self.is_busy(), "cancel");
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
        self.room_selector_ui(ui);
        self.edit_bar_ui(ui);
        self.openings_bar_ui(ui);
        ui.separator();
        self.measure_ui(ui);
        ui.separator();
        ui.horizontal(|ui| {
            let label = ui.label("export to");
            let field = ui
                .add(
                    egui::TextEdit::singleline(&mut self.export_text)
                        .desired_width(150.0)
                        .id_salt("export dir"),
                )
                .labelled_by(label.id);
            self.take_focus_if_asked(&field, super::jobs::DialogPurpose::ExportFolder);
            if ui.button("…").on_hover_text("pick a folder").clicked() {
                self.pick_folder(super::jobs::DialogPurpose::ExportFolder, "Export into");
            }
        });
        ui.horizontal(|ui| {
            let can_export = self.state.result.is_some();
            self.button_ui(
                ui,
                "Export",
                Action::Export,
                can_export,
                "export the corrected layout",
            );
            self.button_ui(
                ui,
                "Save session",
                Action::SaveSession,
                self.state.loaded.is_some(),
                "save the session into the export folder",
            );
        });
        ui.label(RichText::new(format!("autosave: {}", self.state.session_path.display())).small());
    }

    /// For a capture of several rooms: which room the panels show and the edits apply to.
    fn room_selector_ui(&mut self, ui: &mut egui::Ui) {
        self.room_grouping_ui(ui);
        let rooms = self.state.rooms();
        if rooms.len() < 2 {
            return;
        }
        let names: Vec<String> = match &self.state.loaded {
            Some(l) => rooms
                .iter()
                .enumerate()
                .map(|(k, views)| {
                    let first = views
                        .first()
                        .and_then(|&v| l.room.views.get(v))
                        .map(|v| v.name.as_str())
                        .unwrap_or("?");
                    format!("room {} ({} photos, from {first})", k + 1, views.len())
                })
                .collect(),
            None => return,
        };
        let mut chosen = self.state.active_room;
        egui::ComboBox::from_label("room")
            .selected_text(names.get(chosen).cloned().unwrap_or_default())
            .show_ui(ui, |ui| {
                for (k, name) in names.iter().enumerate() {
                    ui.selectable_value(&mut chosen, k, name);
                }
            })
            .response
            .on_hover_text(format!(
                "the photos show {} rooms: the panels show this one and edits apply to it (each room keeps its own edits; the others are drawn grey in 3D)",
                rooms.len()
            ));
        if chosen != self.state.active_room {
            // The session records the room and keeps every room's edits: autosaved.
            self.after_edit(|state| state.select_room(chosen));
        }
        ui.separator();
    }

    /// Why the photos were grouped into the rooms the run found: which photos share a
    /// floor or a wall face, which groups were joined, and what keeps rooms apart.
    fn room_grouping_ui(&mut self, ui: &mut egui::Ui) {
        let (Some(grouping), Some(loaded)) = (self.state.room_grouping(), &self.state.loaded)
        else {
            return;
        };
        if loaded.room.views.len() < 2 {
            return;
        }
        let name = |v: usize| {
            loaded
                .room
                .views
                .get(v)
                .map_or_else(|| v.to_string(), |view| view.name.clone())
        };
        let lines = grouping.explain(&name);
        let rooms = grouping.rooms.len();
        egui::CollapsingHeader::new(format!(
            "Photos grouped into {rooms} room{}",
            if rooms == 1 { "" } else { "s" }
        ))
        .id_salt("room grouping")
        .show(ui, |ui| {
            for line in &lines {
                ui.label(RichText::new(line).small());
            }
        })
        .header_response
        .on_hover_text(
            "why the photos are one room or several: photos that see the same floor or wall face are one room; groups of them are joined unless a wall seen from both sides, or closing both rooms in, stands between them",
        );
    }

    /// Gives `field` the keyboard when a dialog for `purpose` could not be shown (the
    /// path is typed there instead).
    fn take_focus_if_asked(&mut self, field: &egui::Response, purpose: super::jobs::DialogPurpose) {
        if self.focus_path == Some(purpose) {
            field.request_focus();
            self.focus_path = None;
        }
    }
}
