//! The status bar at the bottom of the window.

use eframe::egui::{self, Color32};

use super::RoomLayoutApp;

/// The colour of a warning: an edit that removed a wall or opened the outline.
const WARNING: Color32 = Color32::from_rgb(240, 180, 60);

impl RoomLayoutApp {
    /// The bottom bar: the message log's button, a spinner while a write or a dialog is
    /// pending, then the latest message (an error dismissable).
    pub(super) fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let pending = self
                    .writer
                    .pending()
                    .map(|kind| kind.pending_text())
                    .or(self.dialog.as_ref().map(|_| "waiting for the file dialog…"))
                    .or(self
                        .panels
                        .scene
                        .points_pending()
                        .then_some("building the point cloud…"))
                    .or(self
                        .panels
                        .textures
                        .pending()
                        .then_some("preparing the photos' overlays…"));
                if let Some(text) = pending {
                    ui.spinner();
                    ui.label(text);
                    ui.separator();
                }
                let logged = self.state.message_log().count();
                if ui
                    .selectable_label(self.show_log, format!("log ({logged})"))
                    .on_hover_text("every message shown, newest first")
                    .clicked()
                {
                    self.show_log = !self.show_log;
                }
                // The dismiss button first, so that a long message cannot push it off
                // the bar; the message is cut to the bar, whole on hover and in the log.
                if let Some(error) = self.state.error.clone() {
                    if ui.small_button("×").on_hover_text("dismiss").clicked() {
                        self.state.error = None;
                    }
                    ui.add(
                        egui::Label::new(
                            egui::RichText::new(format!("error: {error}"))
                                .color(Color32::from_rgb(255, 110, 110)),
                        )
                        .truncate(),
                    )
                    .on_hover_text(&error);
                } else if let Some(status) = self.state.status.clone() {
                    let text = if self.state.status_warns {
                        egui::RichText::new(format!("warning: {status}")).color(WARNING)
                    } else {
                        egui::RichText::new(&status)
                    };
                    ui.add(egui::Label::new(text).truncate())
                        .on_hover_text(&status);
                }
            });
        });
    }
}

impl RoomLayoutApp {
    /// The message log's window (opened from the status bar): newest first.
    pub(super) fn message_log_ui(&mut self, ctx: &egui::Context) {
        let mut open = self.show_log;
        egui::Window::new("Messages")
            .open(&mut open)
            .default_width(520.0)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical()
                    .max_height(320.0)
                    .show(ui, |ui| {
                        for m in self.state.message_log().rev() {
                            let text = format!("{}  {}", m.at, m.text);
                            if m.error {
                                ui.colored_label(Color32::from_rgb(255, 110, 110), text);
                            } else if m.warning {
                                ui.colored_label(WARNING, format!("warning: {text}"));
                            } else {
                                ui.label(text);
                            }
                        }
                    });
            });
        self.show_log = open;
    }
}
