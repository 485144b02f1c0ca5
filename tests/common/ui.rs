//! Helpers of the window tests (egui_kittest on wgpu): a harness on the demo room, the
//! bird's-eye plan's screen positions, drags and clicks.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use eframe::egui::{self, Event, Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec2;
use roomlayout::app::state::layout_walls;
use roomlayout::app::{AppConfig, RoomLayoutApp};
use roomlayout::model::{Edit, Layout, WallGeometry, WallRef};

pub type App = Harness<'static, RoomLayoutApp>;

pub fn harness(dir: &Path) -> App {
    let config = AppConfig {
        input: None,
        session_path: dir.join("autosave.roomlayout.json"),
        export_dir: dir.join("export"),
        use_storage: false,
        options: Default::default(),
    };
    Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .with_pixels_per_point(1.0)
        .with_step_dt(1.0 / 60.0)
        .wgpu()
        .build_eframe(move |cc| RoomLayoutApp::new(cc, config).unwrap())
}

pub fn layout(h: &App) -> Layout {
    h.state().state().result.as_ref().unwrap().layout.clone()
}

pub fn walls(h: &App) -> Vec<(WallRef, WallGeometry)> {
    layout_walls(&layout(h))
}

pub fn wall(h: &App, r: WallRef) -> WallGeometry {
    walls(h)
        .into_iter()
        .find(|(w, _)| *w == r)
        .unwrap_or_else(|| panic!("{r:?} is not in the layout"))
        .1
}

pub fn screen(h: &App, p: DVec2) -> Pos2 {
    h.state().birdseye().screen_pos([p.x, p.y]).unwrap()
}

/// Layout units per screen point of the bird's-eye plot.
pub fn units_per_point(h: &App) -> f64 {
    let a = screen(h, DVec2::ZERO);
    let b = screen(h, DVec2::X);
    1.0 / (b.x - a.x).abs() as f64
}

pub fn last_edit(h: &App) -> Edit {
    h.state().state().history.applied().last().unwrap().clone()
}

pub fn no_error(h: &App) {
    assert!(
        h.state().state().error.is_none(),
        "{:?}",
        h.state().state().error
    );
}

/// The demo room run, the bird's-eye tab shown and the tool of `key` (Q, E, W, D) taken.
pub fn plan_with_tool(dir: &Path, key: egui::Key) -> App {
    let mut h = harness(dir);
    crate::common::settle(&mut h);
    h.get_by_label("Bird's-eye").click();
    h.run_steps(3);
    h.key_press(key);
    h.run_steps(3);
    h
}

/// Presses at `from` and moves to `to` in `steps`, holding `modifiers`; the button stays
/// down (the drag is in progress).
pub fn press_and_move(h: &mut App, from: Pos2, to: Pos2, modifiers: Modifiers, steps: usize) {
    h.event(Event::ModifiersChanged(modifiers));
    h.event(Event::PointerMoved(from));
    h.step();
    h.event(Event::PointerButton {
        pos: from,
        button: PointerButton::Primary,
        pressed: true,
        modifiers,
    });
    h.step();
    for k in 1..=steps {
        h.event(Event::PointerMoved(
            from + (to - from) * (k as f32 / steps as f32),
        ));
        h.step();
    }
}

/// Presses at `from`, moves to `to` in steps and releases, holding `modifiers`.
pub fn drag(h: &mut App, from: Pos2, to: Pos2, modifiers: Modifiers) {
    press_and_move(h, from, to, modifiers, 6);
    h.event(Event::PointerButton {
        pos: to,
        button: PointerButton::Primary,
        pressed: false,
        modifiers,
    });
    h.step();
    h.event(Event::ModifiersChanged(Modifiers::NONE));
    h.run_steps(3);
}

/// [`drag`] between two layout points of the bird's-eye plot.
pub fn drag_plan(h: &mut App, from: DVec2, to: DVec2, modifiers: Modifiers) {
    let (a, b) = (screen(h, from), screen(h, to));
    drag(h, a, b, modifiers);
}

pub fn click_at(h: &mut App, pos: Pos2, button: PointerButton, modifiers: Modifiers) {
    h.event(Event::ModifiersChanged(modifiers));
    h.event(Event::PointerMoved(pos));
    h.step();
    for pressed in [true, false] {
        h.event(Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers,
        });
    }
    h.step();
    h.event(Event::ModifiersChanged(Modifiers::NONE));
    h.run_steps(2);
}
