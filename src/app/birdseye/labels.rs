//! The plan's text labels, placed clear of its lines and of each other.

use super::*;

/// The plan's text labels, each placed on screen beside its line, clear of every line
/// drawn and of the labels before it ([`crate::geom::LabelPlacer`] in screen points).
pub(super) struct PlanLabels {
    placer: crate::geom::LabelPlacer,
    transform: PlotTransform,
    font: egui::FontId,
    ctx: egui::Context,
    names: Vec<String>,
}

impl PlanLabels {
    /// Labels for a plan drawn with `transform` whose lines are `lines` (layout x-z ends,
    /// half the stroke width in points).
    pub(super) fn new(
        ctx: &egui::Context,
        transform: PlotTransform,
        lines: impl Iterator<Item = (DVec2, DVec2, f64)>,
    ) -> Self {
        let screen = |p: DVec2| {
            let s = transform.position_from_point(&PlotPoint::new(p.x, p.y));
            DVec2::new(s.x as f64, s.y as f64)
        };
        Self {
            placer: crate::geom::LabelPlacer::new(
                lines.map(|(a, b, half)| (screen(a), screen(b), half)),
            ),
            transform,
            font: egui::TextStyle::Body.resolve(&ctx.global_style()),
            ctx: ctx.clone(),
            names: Vec::new(),
        }
    }

    /// Draws `text` beside the line through `at` (layout x-z) with normal `normal`.
    pub(super) fn add(
        &mut self,
        plot: &mut egui_plot::PlotUi<'_>,
        name: String,
        (at, normal): (DVec2, DVec2),
        text: String,
        colour: Color32,
    ) {
        let t = &self.transform;
        let screen = |p: DVec2| t.position_from_point(&PlotPoint::new(p.x, p.y));
        let (s0, s1) = (screen(at), screen(at + normal));
        let size = self.ctx.fonts_mut(|f| {
            f.layout_no_wrap(text.clone(), self.font.clone(), colour)
                .size()
        }) + egui::vec2(LABEL_PAD_PX, LABEL_PAD_PX);
        let centre = self.placer.place(
            DVec2::new(s0.x as f64, s0.y as f64),
            DVec2::new((s1.x - s0.x) as f64, (s1.y - s0.y) as f64),
            DVec2::new(size.x as f64, size.y as f64),
            2.0,
        );
        let value = t.value_from_position(egui::pos2(centre.x as f32, centre.y as f32));
        plot.text(
            Text::new(
                name.clone(),
                value,
                RichText::new(text)
                    .color(colour)
                    .background_color(Color32::from_black_alpha(160)),
            )
            .anchor(egui::Align2::CENTER_CENTER),
        );
        self.names.push(name);
    }

    /// The labels' names with their screen boxes, in the order drawn.
    pub(super) fn into_boxes(self) -> Vec<(String, egui::Rect)> {
        self.names
            .into_iter()
            .zip(self.placer.placed())
            .map(|(name, b)| {
                let rect = egui::Rect::from_min_max(
                    egui::pos2(b.min.x as f32, b.min.y as f32),
                    egui::pos2(b.max.x as f32, b.max.y as f32),
                );
                (name, rect)
            })
            .collect()
    }
}

/// The plan's y axis is at least this wide (points): its label and the ticks' numbers
/// side by side.
pub(super) const AXIS_MIN_WIDTH_PX: f32 = 46.0;

/// Room around a label's text for its dark background, in points (both axes together).
pub(super) const LABEL_PAD_PX: f32 = 4.0;
