//! The side bar's measurements (floor area, perimeter, ceiling height) and the scale:
//! a known wall length, a distance between two wall ends, or a camera's height.

use eframe::egui::{self, Key, RichText};

use crate::app::RoomLayoutApp;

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
    /// Floor area, perimeter and ceiling height, and the scale: a known wall length, a
    /// distance between two picked wall ends, or a camera's height.
    pub(super) fn measure_ui(&mut self, ui: &mut egui::Ui) {
        use crate::app::birdseye::{end_position, format_length};
        use crate::app::state::layout_walls;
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
            let camera_label = ui.label("camera");
            egui::ComboBox::from_id_salt("camera height view")
                .selected_text(format!("view {}", self.camera_view))
                .width(70.0)
                .show_ui(ui, |ui| {
                    for v in 0..views {
                        ui.selectable_value(&mut self.camera_view, v, format!("view {v}"));
                    }
                })
                .response
                .labelled_by(camera_label.id);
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
