//! The side bar's edit bar: the selection's edits (merge, split, kinds, walls), undo and
//! redo.

use eframe::egui::{self, Color32, RichText};

use crate::app::RoomLayoutApp;
use crate::app::menu::Action;
use crate::app::state::layout_walls;
use crate::model::WallRef;

impl RoomLayoutApp {
    /// The edit controls for the selection, and undo/redo.
    pub(super) fn edit_bar_ui(&mut self, ui: &mut egui::Ui) {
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
                    let length = crate::app::birdseye::format_length(*length, unit);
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
            let move_target = egui::ComboBox::from_id_salt("move target")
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
                })
                .response;
            // Named for screen readers (and the accessibility check) with no visible label.
            move_target.widget_info(|| {
                egui::WidgetInfo::labeled(egui::Role::ComboBox, true, "move the segment into")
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
