//! The side bar: what is open, how to run it, the run's progress, the selection and its
//! edits, and export.

use eframe::egui::{self, Color32, Key, RichText};

use super::RoomLayoutApp;
use super::menu::{Action, shortcut_text};
use super::state::layout_walls;
use crate::model::{DetectorSource, MergeMethod, NoiseProfile, PairGraph, PoseSource, WallRef};
use crate::pipeline::Stage;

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

    /// The edit controls for the selection, and undo/redo.
    fn edit_bar_ui(&mut self, ui: &mut egui::Ui) {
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
        // The list is the layout's walls as they stand: a wall deleted by an edit leaves
        // it (its segments stay in their cluster, for undo), a drawn wall joins it.
        let mut sizes = std::collections::BTreeMap::<usize, usize>::new();
        for s in &result.clusters.segments {
            *sizes.entry(s.cluster).or_default() += 1;
        }
        let segments_of = |c: usize| sizes.get(&c).copied().unwrap_or(0);
        let own_cluster = self.state.selection.segment.and_then(|r| {
            result
                .clusters
                .segments
                .iter()
                .find(|s| s.region == r)
                .map(|s| s.cluster)
        });
        let listed: Vec<(WallRef, usize, f64)> = layout_walls(&result.layout)
            .into_iter()
            .map(|(r, g)| (r, g.cluster, g.length()))
            .collect();
        let unit = result.layout.metres_per_unit;
        let ids: Vec<usize> = listed
            .iter()
            .filter(|(r, _, _)| matches!(r, WallRef::Region(_)))
            .map(|(_, c, _)| *c)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut clicked = None;
        let mut clicked_drawn = None;
        egui::ScrollArea::vertical()
            .max_height(180.0)
            .id_salt("clusters")
            .show(ui, |ui| {
                for (wall, c, length) in &listed {
                    let rgb = crate::render::style::cluster_rgb(*c);
                    let length = super::birdseye::format_length(*length, unit);
                    ui.horizontal(|ui| {
                        let (swatch, _) =
                            ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                        ui.painter().rect_filled(
                            swatch,
                            2.0,
                            Color32::from_rgb(rgb[0], rgb[1], rgb[2]),
                        );
                        match wall {
                            WallRef::Region(_) => {
                                let selected = self.state.selection.clusters.contains(c);
                                let n = segments_of(*c);
                                if ui
                                    .selectable_label(
                                        selected,
                                        format!("wall cluster {c} · {n} segment(s) · {length}"),
                                    )
                                    .on_hover_text(
                                        "click selects, Ctrl+click adds to the selection",
                                    )
                                    .clicked()
                                {
                                    clicked = Some((
                                        *c,
                                        ui.input(|i| i.modifiers.command || i.modifiers.shift),
                                    ));
                                }
                            }
                            WallRef::Drawn(id) => {
                                let selected = self.state.selection.wall == Some(*wall);
                                if ui
                                    .selectable_label(
                                        selected,
                                        format!("drawn wall {id} · {length}"),
                                    )
                                    .on_hover_text("a wall drawn by hand: click selects it")
                                    .clicked()
                                {
                                    clicked_drawn = Some(*wall);
                                }
                            }
                        }
                    });
                }
            });
        if let Some((c, toggle)) = clicked {
            self.state.select_cluster(Some(c), toggle);
        }
        if let Some(wall) = clicked_drawn {
            self.state.select_wall(Some(wall));
        }
        // A move target that no longer has a wall is forgotten.
        if self.move_target.is_some_and(|t| !ids.contains(&t)) {
            self.move_target = None;
        }
        let segment = self.state.selection.segment;
        ui.label(match segment {
            Some(s) => format!("segment: view {} region {}", s.view, s.region),
            None => "segment: none (click one)".into(),
        });
        ui.horizontal_wrapped(|ui| {
            let two = self.state.selection.clusters.len() >= 2;
            self.button_ui(
                ui,
                "Merge",
                Action::Merge,
                two,
                "merge the selected clusters",
            );
            let alone = own_cluster.is_none_or(|c| sizes.get(&c).is_none_or(|n| *n < 2));
            self.button_ui(
                ui,
                "Split",
                Action::Split,
                !alone,
                if alone {
                    "the selected segment is alone in its cluster: nothing to split"
                } else {
                    "split the selected segment out"
                },
            );
            match self.state.selection.wall {
                Some(wall) => self.button_ui(
                    ui,
                    "Delete wall",
                    Action::NotWall,
                    true,
                    &format!("delete {}", wall.describe()),
                ),
                None => self.button_ui(
                    ui,
                    "Not a wall",
                    Action::NotWall,
                    segment.is_some(),
                    "drop the selected segment",
                ),
            }
        });
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("move target")
                .selected_text(match self.move_target {
                    Some(c) => format!("cluster {c}"),
                    None => "move to…".into(),
                })
                .show_ui(ui, |ui| {
                    for c in ids.iter().filter(|c| Some(**c) != own_cluster) {
                        ui.selectable_value(
                            &mut self.move_target,
                            Some(*c),
                            format!("cluster {c}"),
                        );
                    }
                });
            let can_move = segment.is_some() && self.move_target.is_some();
            self.button_ui(
                ui,
                "Move",
                Action::Move,
                can_move,
                "move the selected segment into the chosen cluster",
            );
        });
        ui.horizontal(|ui| {
            let (u, r) = (self.state.history.can_undo(), self.state.history.can_redo());
            self.button_ui(ui, "Undo", Action::Undo, u, "undo");
            self.button_ui(ui, "Redo", Action::Redo, r, "redo");
            ui.label(format!("{} edit(s)", self.state.history.applied().len()));
        });
    }
}

/// A length typed by a person, in metres: `3.2`, `3,20`, `3.20 m`, `320 cm`, `3200 mm`.
pub fn parse_metres(text: &str) -> Result<f64, String> {
    let t = text.trim().replace(',', ".");
    let (number, factor) = if let Some(n) = t.strip_suffix("mm") {
        (n, 0.001)
    } else if let Some(n) = t.strip_suffix("cm") {
        (n, 0.01)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 1.0)
    } else {
        (t.as_str(), 1.0)
    };
    let value: f64 = number.trim().parse().map_err(|_| {
        format!(
            "\"{}\" is not a length: type metres, like 3.20 or 320 cm",
            text.trim()
        )
    })?;
    Ok(value * factor)
}

impl RoomLayoutApp {
    /// Gives `field` the keyboard when a dialog for `purpose` could not be shown (the
    /// path is typed there instead).
    fn take_focus_if_asked(&mut self, field: &egui::Response, purpose: super::jobs::DialogPurpose) {
        if self.focus_path == Some(purpose) {
            field.request_focus();
            self.focus_path = None;
        }
    }

    /// Floor area, perimeter and ceiling height, and the scale: a known wall length, a
    /// distance between two picked wall ends, or a camera's height.
    fn measure_ui(&mut self, ui: &mut egui::Ui) {
        use super::birdseye::{end_position, format_length};
        use super::state::layout_walls;
        use crate::model::Edit;
        ui.label(RichText::new("Measure and scale").strong());
        let Some(result) = &self.state.result else {
            ui.label("run the pipeline to measure");
            return;
        };
        let layout = &result.layout;
        let m = layout.measurements();
        let (len_unit, area_unit) = if m.metric { ("m", "m²") } else { ("u", "u²") };
        let show = |v: Option<f64>, unit: &str| match v {
            Some(v) => format!("{v:.2} {unit}"),
            None => "–".into(),
        };
        egui::Grid::new("measurements")
            .num_columns(2)
            .show(ui, |ui| {
                ui.label("floor area");
                let area = ui.label(show(m.floor_area, area_unit));
                if m.crosses_itself {
                    area.on_hover_text("the walls' outline crosses itself: no area");
                }
                ui.end_row();
                ui.label("perimeter");
                ui.label(show(m.perimeter, len_unit));
                ui.end_row();
                ui.label("of it walls");
                ui.label(format!("{:.2} {len_unit}", m.walls_length));
                ui.end_row();
                if m.open_gaps > 0 {
                    ui.label("of it open");
                    ui.colored_label(
                        egui::Color32::from_rgb(240, 170, 60),
                        format!(
                            "{:.2} {len_unit} across {} gap(s) between walls that do not meet",
                            m.open_length, m.open_gaps
                        ),
                    )
                    .on_hover_text(
                        "the outline (and the floor's area) closes straight across each gap",
                    );
                    ui.end_row();
                }
                ui.label("ceiling height");
                ui.label(show(m.ceiling_height, len_unit));
                ui.end_row();
            });
        let scale_edit = self.state.history.applied().iter().rev().find(|e| {
            matches!(
                e,
                Edit::SetKnownLength { .. }
                    | Edit::SetKnownDistance { .. }
                    | Edit::SetCameraHeight { .. }
            )
        });
        ui.label(
            RichText::new(match (layout.metres_per_unit, scale_edit) {
                (Some(k), Some(e)) => {
                    format!("scale: {k:.4} m per unit, from \"{}\"", e.describe())
                }
                (Some(_), None) => "scale: metric (the run's)".into(),
                (None, _) => "scale: arbitrary (u) — give one known length below".into(),
            })
            .small(),
        );
        let walls = layout_walls(layout);
        let unit = layout.metres_per_unit;
        let picked: Vec<_> = self.panels.birdseye.measure.clone();
        let mut edit = None;
        // What a typed length would measure: two picked ends, else the selected wall.
        let target = match (&picked[..], self.state.selection.wall) {
            ([a, b], _) => end_position(&walls, *a)
                .zip(end_position(&walls, *b))
                .map(|(p, q)| {
                    (
                        format!(
                            "distance of the picked ends: {}",
                            format_length(p.distance(q), unit)
                        ),
                        Edit::SetKnownDistance {
                            from: *a,
                            to: *b,
                            length_m: 0.0,
                        },
                    )
                }),
            (_, Some(wall)) => walls.iter().find(|(r, _)| *r == wall).map(|(_, g)| {
                (
                    format!("selected wall: {}", format_length(g.length(), unit)),
                    Edit::SetKnownLength {
                        wall,
                        length_m: 0.0,
                    },
                )
            }),
            _ => None,
        };
        match &target {
            Some((what, _)) => {
                ui.label(what);
            }
            None => {
                ui.label(
                    RichText::new("select a wall (edit walls tool, E) or pick two ends (measure tool, D) to give a known length")
                        .small(),
                );
            }
        }
        ui.horizontal(|ui| {
            let label = ui.label("known length");
            let field = ui
                .add_enabled(
                    target.is_some(),
                    egui::TextEdit::singleline(&mut self.scale_text)
                        .hint_text("3.20 m")
                        .desired_width(70.0)
                        .id_salt("known length"),
                )
                .labelled_by(label.id);
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
            if (ui
                .add_enabled(target.is_some(), egui::Button::new("Set length"))
                .on_hover_text("make the layout metric from this length")
                .clicked()
                || enter)
                && let Some((_, template)) = &target
            {
                edit = Some(parse_metres(&self.scale_text).map(|metres| {
                    let mut e = template.clone();
                    if let Edit::SetKnownDistance { length_m, .. }
                    | Edit::SetKnownLength { length_m, .. } = &mut e
                    {
                        *length_m = metres;
                    }
                    e
                }));
            }
        });
        let views = result.output.scene.world_from_cam.len();
        ui.horizontal(|ui| {
            ui.label("camera");
            egui::ComboBox::from_id_salt("camera height view")
                .selected_text(format!("view {}", self.camera_view))
                .width(70.0)
                .show_ui(ui, |ui| {
                    for v in 0..views {
                        ui.selectable_value(&mut self.camera_view, v, format!("view {v}"));
                    }
                });
            let label = ui.label("at");
            let field = ui
                .add(
                    egui::TextEdit::singleline(&mut self.camera_text)
                        .hint_text("1.50 m")
                        .desired_width(60.0)
                        .id_salt("camera height"),
                )
                .labelled_by(label.id);
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
            if ui
                .button("Set height")
                .on_hover_text("the camera's height over the floor makes the layout metric")
                .clicked()
                || enter
            {
                edit =
                    Some(
                        parse_metres(&self.camera_text).map(|height_m| Edit::SetCameraHeight {
                            view: self.camera_view,
                            height_m,
                        }),
                    );
            }
        });
        match edit {
            Some(Ok(edit)) => self.after_edit(|s| s.edit(edit)),
            Some(Err(e)) => self.state.report_error(e),
            None => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::parse_metres;

    #[test]
    fn lengths_are_read_in_metres_centimetres_and_millimetres() {
        assert_eq!(parse_metres("3.20").unwrap(), 3.2);
        assert_eq!(parse_metres(" 3,20 m ").unwrap(), 3.2);
        assert!((parse_metres("320 cm").unwrap() - 3.2).abs() < 1e-12);
        assert!((parse_metres("3200mm").unwrap() - 3.2).abs() < 1e-12);
        assert_eq!(
            parse_metres("-1").unwrap(),
            -1.0,
            "the sign is the core's to refuse"
        );
        let e = parse_metres("three").unwrap_err();
        assert!(e.contains("\"three\" is not a length"), "{e}");
    }
}
