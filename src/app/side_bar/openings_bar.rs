//! The side bar's openings: the layout's doors, windows and plain openings listed with
//! their sizes (click selects), and the selected one's kind, heights, swing and delete.
//! Shown once the layout has an opening or the openings tool is in use.

use eframe::egui::{self, Key, RichText};

use super::measure::parse_metres;
use crate::app::RoomLayoutApp;
use crate::app::birdseye::{Tool, format_length};
use crate::app::menu::Action;
use crate::model::{Edit, OpeningKind};

impl RoomLayoutApp {
    /// The button that asks the sensor depth for doors and windows, and each suggestion
    /// with Accept and Reject.
    fn suggestions_ui(&mut self, ui: &mut egui::Ui) {
        let pending = self.state.suggestions.pending();
        ui.horizontal(|ui| {
            if ui
                .add_enabled(!pending, egui::Button::new("Suggest from depth"))
                .on_hover_text(
                    "doors and windows where the photos' sensor depth runs beyond a wall: offered, never added until you accept",
                )
                .clicked()
            {
                let started = self.state.start_suggesting_openings();
                self.report(started);
            }
            if pending {
                ui.spinner();
            }
        });
        let unit = self
            .state
            .result
            .as_ref()
            .and_then(|r| r.layout.metres_per_unit);
        let mut chosen: Option<(usize, bool)> = None;
        for (k, s) in self.state.suggestions.offered.iter().enumerate() {
            let o = s.opening;
            ui.horizontal_wrapped(|ui| {
                ui.label(format!(
                    "suggested {} · {} × {} · {} · seen in view(s) {:?}",
                    o.kind.name(),
                    format_length(o.width(), unit),
                    format_length(o.height(), unit),
                    o.wall.describe(),
                    s.views
                ));
                if ui
                    .button("Accept")
                    .on_hover_text("put it in its wall (undo with Ctrl+Z)")
                    .clicked()
                {
                    chosen = Some((k, true));
                }
                if ui
                    .button("Reject")
                    .on_hover_text("drop this suggestion")
                    .clicked()
                {
                    chosen = Some((k, false));
                }
            });
        }
        match chosen {
            Some((k, true)) => self.after_edit(|s| s.accept_suggestion(k)),
            Some((k, false)) => {
                let rejected = self.state.reject_suggestion(k);
                self.report(rejected);
            }
            None => {}
        }
    }

    /// The openings list and the selected opening's controls.
    pub(super) fn openings_bar_ui(&mut self, ui: &mut egui::Ui) {
        let Some(result) = &self.state.result else {
            return;
        };
        let layout = &result.layout;
        let can_suggest = self.state.can_suggest_openings();
        if layout.openings.is_empty() && self.panels.birdseye.tool != Tool::Openings && !can_suggest
        {
            return;
        }
        ui.label(RichText::new("Openings").strong());
        if can_suggest {
            self.suggestions_ui(ui);
        }
        let Some(layout) = self.state.result.as_ref().map(|r| &r.layout) else {
            return;
        };
        if layout.openings.is_empty() {
            ui.label("none yet: the openings tool (O) draws one on the plan or on a photo");
            return;
        }
        let unit = layout.metres_per_unit;
        let mut clicked = None;
        for o in &layout.openings {
            let o = o.opening;
            let text = format!(
                "{} · {} × {} · {}",
                o.describe(),
                format_length(o.width(), unit),
                format_length(o.height(), unit),
                o.wall.describe()
            );
            if ui
                .selectable_label(self.state.selection.opening == Some(o.id), text)
                .on_hover_text("click selects it (the openings tool drags its sides)")
                .clicked()
            {
                clicked = Some(o.id);
            }
        }
        if let Some(id) = clicked {
            self.state.select_opening(Some(id));
        }
        let Ok(selected) = self.state.selected_opening() else {
            return;
        };
        let mut edit = None;
        ui.horizontal_wrapped(|ui| {
            for kind in OpeningKind::ALL {
                if ui
                    .radio(selected.kind == kind, kind.name())
                    .on_hover_text("its kind (K: the next kind)")
                    .clicked()
                    && kind != selected.kind
                {
                    edit = Some(Ok(Edit::SetOpeningKind {
                        id: selected.id,
                        kind,
                    }));
                }
            }
        });
        // The height fields hold what was typed until another opening is selected or
        // its heights change.
        let shown = |v: f64| match unit {
            Some(m) => format!("{:.2}", v * m),
            None => format!("{v:.3}"),
        };
        if self.opening_text.2 != Some(selected.id) {
            self.opening_text = (
                shown(selected.sill),
                shown(selected.head),
                Some(selected.id),
            );
        }
        ui.horizontal(|ui| {
            let unit_name = if unit.is_some() { "m" } else { "u" };
            let label = ui.label(format!("sill ({unit_name})"));
            let sill = ui
                .add(
                    egui::TextEdit::singleline(&mut self.opening_text.0)
                        .desired_width(48.0)
                        .id_salt("opening sill"),
                )
                .labelled_by(label.id);
            let label = ui.label("head");
            let head = ui
                .add(
                    egui::TextEdit::singleline(&mut self.opening_text.1)
                        .desired_width(48.0)
                        .id_salt("opening head"),
                )
                .labelled_by(label.id);
            let enter =
                (sill.lost_focus() || head.lost_focus()) && ui.input(|i| i.key_pressed(Key::Enter));
            if ui
                .button("Set heights")
                .on_hover_text("its bottom and top over the floor")
                .clicked()
                || enter
            {
                let parse = |t: &str| match unit {
                    Some(m) => parse_metres(t).map(|v| v / m),
                    None => t
                        .trim()
                        .parse::<f64>()
                        .map_err(|_| format!("\"{}\" is not a number of run units", t.trim())),
                };
                edit = Some(parse(&self.opening_text.0).and_then(|sill| {
                    parse(&self.opening_text.1).map(|head| Edit::SetOpeningHeights {
                        id: selected.id,
                        sill,
                        head,
                    })
                }));
                self.opening_text.2 = None;
            }
        });
        ui.horizontal(|ui| {
            self.button_ui(
                ui,
                "Flip swing",
                Action::FlipSwing,
                selected.swing.is_some(),
                "turn the door's swing to the next of its four",
            );
            self.button_ui(
                ui,
                "Delete opening",
                Action::NotWall,
                true,
                &format!("delete {}", selected.describe()),
            );
        });
        match edit {
            Some(Ok(edit)) => self.after_edit(|s| s.edit(edit)),
            Some(Err(reason)) => self.state.report_error(reason),
            None => {}
        }
    }
}
