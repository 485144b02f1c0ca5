//! The status bar at the bottom of the window.

use eframe::egui::{self, Color32};

use super::RoomLayoutApp;

impl RoomLayoutApp {
    /// The bottom bar: a spinner while a write or a dialog is pending, then the last
    /// error (dismissable) or status.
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
    }
}
