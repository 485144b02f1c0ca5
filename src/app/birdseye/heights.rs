//! The height strip beside the plan: the floor's and ceiling's levels, dragged or typed.

use super::*;

/// The height strip beside the plan: the floor and ceiling levels (layout y), each
/// draggable, with fields to type them. Returns a [`Edit::SetHeight`] when one is set.
pub fn height_strip_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    panel: &mut BirdseyeState,
) -> Option<PlanAction> {
    let layout = &state.result.as_ref()?.layout;
    let (floor, ceiling) = (layout.floor_y?, layout.ceiling_y?);
    let unit = layout.metres_per_unit;
    let mut picked = None;
    ui.label(RichText::new("heights").strong());
    if let Some(p) = height_field(ui, Surface::Ceiling, ceiling, unit) {
        picked = Some(p);
    }
    // The strip: the two levels over a scale from a little under the floor to a little
    // over the ceiling; drag a level.
    let height = (ui.available_height() - 60.0).clamp(80.0, 400.0);
    let (rect, response) = ui.allocate_exact_size(egui::vec2(64.0, height), Sense::drag());
    let margin = (ceiling - floor).abs().max(1e-6) * 0.25;
    let (lo, hi) = (floor - margin, ceiling + margin);
    let y_of = |v: f64| rect.bottom() - ((v - lo) / (hi - lo)) as f32 * rect.height();
    let v_of = |y: f32| lo + ((rect.bottom() - y) / rect.height()) as f64 * (hi - lo);
    panel.strip = Some((rect, lo, hi));
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(30));
    let (mut floor_shown, mut ceiling_shown) = (floor, ceiling);
    if let Some((surface, v)) = panel.level_drag {
        match surface {
            Surface::Floor => floor_shown = v,
            Surface::Ceiling => ceiling_shown = v,
        }
    }
    for (v, name, c) in [
        (ceiling_shown, "ceiling", Color32::from_rgb(120, 170, 255)),
        (floor_shown, "floor", Color32::from_rgb(200, 160, 100)),
    ] {
        let y = y_of(v);
        painter.line_segment(
            [
                egui::pos2(rect.left() + 4.0, y),
                egui::pos2(rect.right() - 4.0, y),
            ],
            Stroke::new(3.0, c),
        );
        painter.text(
            egui::pos2(rect.left() + 6.0, y - 2.0),
            egui::Align2::LEFT_BOTTOM,
            name,
            egui::FontId::proportional(11.0),
            c,
        );
    }
    let gap = format_length(ceiling_shown - floor_shown, unit);
    painter.text(
        rect.center(),
        egui::Align2::CENTER_CENTER,
        gap,
        egui::FontId::proportional(11.0),
        Color32::WHITE,
    );
    if response.drag_started()
        && let Some(p) = ui.input(|i| i.pointer.press_origin())
    {
        let surface = if (p.y - y_of(ceiling)).abs() < (p.y - y_of(floor)).abs() {
            Surface::Ceiling
        } else {
            Surface::Floor
        };
        panel.level_drag = Some((surface, v_of(p.y)));
    }
    if let Some((surface, _)) = panel.level_drag {
        if let Some(p) = response.interact_pointer_pos() {
            panel.level_drag = Some((surface, v_of(p.y)));
        }
        if response.drag_stopped() {
            let (surface, y) = panel.level_drag.take()?;
            picked = Some(PlanAction::Edit(Edit::SetHeight { surface, y }));
        }
    }
    if let Some(p) = height_field(ui, Surface::Floor, floor, unit) {
        picked = Some(p);
    }
    picked
}

/// A field for a level: shows `value` (layout y) in metres when `unit` (metres per run
/// unit) is known, else in run units, takes a typed or dragged one, and gives the edit
/// (in layout y) once the drag ends or Enter is pressed.
pub(super) fn height_field(
    ui: &mut egui::Ui,
    surface: Surface,
    value: f64,
    unit: Option<f64>,
) -> Option<PlanAction> {
    let name = match surface {
        Surface::Floor => "floor",
        Surface::Ceiling => "ceiling",
    };
    let id = ui.scope_id().with(("height field", name));
    // Shown (and typed) in the unit every other length is shown in: metres once the
    // scale is known, else run units.
    let (factor, suffix) = match unit {
        Some(m) => (m, " m"),
        None => (1.0, " u"),
    };
    let mut shown = ui.data(|d| d.get_temp::<f64>(id)).unwrap_or(value * factor);
    ui.label(name);
    let response = ui
        .add(
            egui::DragValue::new(&mut shown)
                .speed(0.01)
                .max_decimals(3)
                .suffix(suffix),
        )
        .on_hover_text(format!(
            "{name} height, layout y, in {}; drag or type, Enter sets it",
            if unit.is_some() {
                "metres"
            } else {
                "run units (no scale given yet)"
            }
        ));
    let committed = response.drag_stopped()
        || response.lost_focus()
        || (response.has_focus() && ui.input(|i| i.key_pressed(Key::Enter)));
    if committed {
        ui.data_mut(|d| d.remove::<f64>(id));
        let y = shown / factor;
        return ((y - value).abs() > 1e-9)
            .then_some(PlanAction::Edit(Edit::SetHeight { surface, y }));
    }
    if response.dragged() || response.has_focus() {
        ui.data_mut(|d| d.insert_temp(id, shown));
    } else {
        ui.data_mut(|d| d.remove::<f64>(id));
    }
    None
}
