//! The bird's-eye panel: wall segments on the layout's x-z plane at one of the paper's
//! steps (projected, rotated, axis-aligned, clustered), coloured by cluster; click
//! selects the nearest segment, Shift+drag selects every segment in a box.

use eframe::egui::{self, Color32, Stroke};
use egui_plot::{Line, Plot, PlotPoint, PlotPoints, Polygon};

use super::state::AppState;
use crate::model::{PlaneKind, RegionRef};
use crate::render::style::{SELECTED_RGB, cluster_rgb};

/// Which step of g2 is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Step {
    /// Segments projected on the floor plane.
    Projected,
    /// After the Manhattan rotation.
    Rotated,
    /// Snapped to their axis.
    AxisAligned,
    /// The clustered walls, over their members.
    #[default]
    Clustered,
}

impl Step {
    /// All steps in order.
    pub const ALL: [Step; 4] = [
        Step::Projected,
        Step::Rotated,
        Step::AxisAligned,
        Step::Clustered,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Step::Projected => "projected",
            Step::Rotated => "rotated",
            Step::AxisAligned => "axis-aligned",
            Step::Clustered => "clustered",
        }
    }
}

/// What the user did in the panel.
pub enum Picked {
    /// Clicked a segment (or empty space), with Ctrl/Shift toggling.
    Click(Option<RegionRef>, bool),
    /// Box-selected these segments.
    Boxed(Vec<RegionRef>),
}

fn color(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

fn distance_to_segment(p: egui::Pos2, a: egui::Pos2, b: egui::Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-9)).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

/// Draws the panel; `box_start` keeps a Shift+drag between frames.
pub fn birdseye_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    step: &mut Step,
    box_start: &mut Option<PlotPoint>,
) -> Option<Picked> {
    ui.horizontal_wrapped(|ui| {
        ui.label("step");
        for s in Step::ALL {
            ui.selectable_value(step, s, s.name());
        }
        ui.label("· click selects, Ctrl+click adds, Shift+drag boxes");
    });
    let clusters = state
        .result
        .as_ref()
        .map(|r| &r.clusters)
        .or(state.partial.clusters.as_deref());
    let Some(clusters) = clusters else {
        ui.label("no walls yet: run the pipeline (Ctrl+R)");
        return None;
    };
    let selected = &state.selection.clusters;
    let shift = ui.input(|i| i.modifiers.shift);
    let step = *step;
    let ends = |s: &crate::model::SegmentSteps| match step {
        Step::Projected => s.projected,
        Step::Rotated => s.rotated,
        Step::AxisAligned | Step::Clustered => s.snapped,
    };
    let response = Plot::new("birdseye")
        .data_aspect(1.0)
        .allow_drag(!shift)
        .allow_boxed_zoom(false)
        .x_axis_label("layout x")
        .y_axis_label("layout z")
        .show(ui, |plot| {
            if step == Step::Clustered
                && let Some(result) = &state.result
            {
                for plane in result
                    .layout
                    .planes
                    .iter()
                    .filter(|p| p.kind == PlaneKind::Wall)
                {
                    let Some(w) = plane.wall else { continue };
                    let normal = glam::DVec2::new(-w.direction.y, w.direction.x);
                    let a = w.direction * w.extent.0 + normal * w.position;
                    let b = w.direction * w.extent.1 + normal * w.position;
                    let c = if selected.contains(&w.cluster) {
                        SELECTED_RGB
                    } else {
                        cluster_rgb(w.cluster)
                    };
                    plot.line(
                        Line::new(
                            format!("wall {}", w.cluster),
                            PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]),
                        )
                        .color(color(c).gamma_multiply(0.6))
                        .width(9.0),
                    );
                }
            }
            for s in &clusters.segments {
                let [a, b] = ends(s);
                let c = if selected.contains(&s.cluster) {
                    SELECTED_RGB
                } else {
                    cluster_rgb(s.cluster)
                };
                let width = if state.selection.segment == Some(s.region) {
                    5.0
                } else {
                    2.5
                };
                plot.line(
                    Line::new(
                        format!("cluster {}", s.cluster),
                        PlotPoints::from(vec![[a.x, a.y], [b.x, b.y]]),
                    )
                    .color(color(c))
                    .width(width),
                );
            }
            if let (Some(start), Some(now)) = (*box_start, plot.pointer_coordinate()) {
                plot.polygon(
                    Polygon::new(
                        "selection",
                        PlotPoints::from(vec![
                            [start.x, start.y],
                            [now.x, start.y],
                            [now.x, now.y],
                            [start.x, now.y],
                        ]),
                    )
                    .stroke(Stroke::new(1.0, Color32::WHITE))
                    .fill_color(Color32::from_white_alpha(20)),
                );
            }
            plot.pointer_coordinate()
        });
    let transform = response.transform;
    let pointer = response.inner;
    let r = &response.response;
    if shift && r.drag_started() {
        *box_start = pointer;
    }
    if let Some(start) = *box_start
        && r.drag_stopped()
    {
        *box_start = None;
        let end = pointer.unwrap_or(start);
        let (x0, x1) = (start.x.min(end.x), start.x.max(end.x));
        let (y0, y1) = (start.y.min(end.y), start.y.max(end.y));
        let inside: Vec<RegionRef> = clusters
            .segments
            .iter()
            .filter(|s| {
                let [a, b] = ends(s);
                let m = (a + b) / 2.0;
                (x0..=x1).contains(&m.x) && (y0..=y1).contains(&m.y)
            })
            .map(|s| s.region)
            .collect();
        return Some(Picked::Boxed(inside));
    }
    if r.clicked()
        && let Some(p) = r.interact_pointer_pos()
    {
        let nearest = clusters
            .segments
            .iter()
            .map(|s| {
                let [a, b] = ends(s);
                let (a, b) = (
                    transform.position_from_point(&PlotPoint::new(a.x, a.y)),
                    transform.position_from_point(&PlotPoint::new(b.x, b.y)),
                );
                (s.region, distance_to_segment(p, a, b))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|(_, d)| *d < 10.0)
            .map(|(r, _)| r);
        return Some(Picked::Click(
            nearest,
            ui.input(|i| i.modifiers.command || i.modifiers.shift),
        ));
    }
    None
}
