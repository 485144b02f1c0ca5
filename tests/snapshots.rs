#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Screenshot tests of the whole window (egui_kittest on wgpu; lavapipe in CI): every panel
//! of the demo room, the room after a merge edit, an error in the status bar, the
//! bird's-eye with wall lengths and handles, a wall drag in progress, and the Settings with
//! the ONNX backend chosen. The
//! pictures are compared with `tests/snapshots/*.png`; `UPDATE_SNAPSHOTS=1 cargo test
//! --test snapshots` rewrites the ones that differ (see the README).
//!
//! Thresholds: panels drawn by egui alone (photos, bird's-eye plot, side bar) must match to
//! kittest's default per-pixel distance with no pixel off; pictures holding a 3D panel allow
//! a little rasteriser noise (splat edges of the software rasteriser vary by a few values).
#![cfg(feature = "gui")]

mod common;

use common::settle;

use std::path::PathBuf;

use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions, SnapshotResults};
use roomlayout::app::{AppConfig, RoomLayoutApp};

/// Window size of every snapshot, points (1 px per point).
const WINDOW: egui::Vec2 = egui::vec2(1200.0, 760.0);

/// Pictures drawn by egui only: kittest's default (per-pixel 0.6, no pixel may fail).
fn ui_only() -> SnapshotOptions {
    SnapshotOptions::new().threshold(0.6).max_failed_pixels(0)
}

/// Pictures with a 3D panel: a larger per-pixel distance and up to 0.05 % of the window's
/// pixels past it.
fn with_3d() -> SnapshotOptions {
    SnapshotOptions::new().threshold(2.0).max_failed_pixels(450)
}

/// The app on the demo room. Session and export paths are relative so that the side bar,
/// which shows them, reads the same on every machine.
fn harness(name: &str) -> Harness<'static, RoomLayoutApp> {
    let work = PathBuf::from("target/snapshot-work").join(name);
    let config = AppConfig {
        input: None,
        session_path: work.join("autosave.roomlayout.json"),
        export_dir: work.join("export"),
        use_storage: false,
        options: Default::default(),
    };
    let mut h = Harness::builder()
        .with_size(WINDOW)
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(move |cc| RoomLayoutApp::new(cc, config).unwrap());
    settle(&mut h);
    assert!(
        h.state().state().error.is_none(),
        "{:?}",
        h.state().state().error
    );
    // The status holds the run time, which varies: replace it with a fixed text.
    h.state_mut().state_mut().status = Some("reconstructed".into());
    h.run_steps(2);
    h
}

/// Clicks a widget by its label, waits for what it started (an autosave, the overlays'
/// rebuild), then takes the pointer off the window so no hover highlight or tooltip is in
/// the picture.
fn click(h: &mut Harness<'static, RoomLayoutApp>, label: &str) {
    h.get_by_label(label).click();
    h.run_steps(2);
    settle(h);
    h.remove_cursor();
    h.run_steps(3);
}

#[test]
fn every_panel_of_the_demo_room() {
    let mut h = harness("panels");
    let mut results = SnapshotResults::new();
    results.add(h.try_snapshot_options("demo_views", &ui_only()));
    click(&mut h, "Pointmap");
    results.add(h.try_snapshot_options("demo_pointmap", &with_3d()));
    click(&mut h, "Bird's-eye");
    results.add(h.try_snapshot_options("demo_birdseye", &ui_only()));
    click(&mut h, "Wireframe");
    results.add(h.try_snapshot_options("demo_wireframe", &with_3d()));
    click(&mut h, "grid");
    results.add(h.try_snapshot_options("demo_grid", &with_3d()));
}

#[test]
fn after_merging_two_walls() {
    let mut h = harness("merge");
    let clusters = h
        .state()
        .state()
        .result
        .as_ref()
        .unwrap()
        .clusters
        .cluster_ids();
    let (a, b) = (clusters[0], clusters[1]);
    h.get_by_label_contains(&format!("wall cluster {a} ·"))
        .click();
    h.step();
    h.get_by_label_contains(&format!("wall cluster {b} ·"))
        .click_modifiers(egui::Modifiers::COMMAND);
    h.step();
    click(&mut h, "Merge");
    assert_eq!(
        h.state()
            .state()
            .result
            .as_ref()
            .unwrap()
            .clusters
            .cluster_ids()
            .len(),
        clusters.len() - 1
    );
    let mut results = SnapshotResults::new();
    click(&mut h, "Bird's-eye");
    results.add(h.try_snapshot_options("merged_birdseye", &ui_only()));
    click(&mut h, "grid");
    results.add(h.try_snapshot_options("merged_grid", &with_3d()));
}

#[test]
fn an_error_in_the_status_bar() {
    let mut h = harness("error");
    let field = h.get_by_role_and_label(egui::Role::TextInput, "path");
    field.focus();
    field.type_text("no/such/room");
    h.step();
    click(&mut h, "Open");
    settle(&mut h);
    let error = h.state().state().error.clone().expect("an error is shown");
    assert!(error.contains("no/such/room"), "{error}");
    h.run_steps(3);
    h.try_snapshot_options("error_status", &ui_only()).unwrap();
}

#[test]
fn annotation_tools_and_the_onnx_settings() {
    let mut h = harness("annotation");
    click(&mut h, "Bird's-eye");
    h.key_press(egui::Key::E);
    h.run_steps(3);
    let walls =
        roomlayout::app::state::layout_walls(&h.state().state().result.as_ref().unwrap().layout);
    let (wall, g) = walls[0];
    h.state_mut().state_mut().select_wall(Some(wall));
    h.run_steps(3);
    settle(&mut h);
    h.remove_cursor();
    h.run_steps(3);
    let mut results = SnapshotResults::new();
    // Lengths on (the default), the edit tool's handles on the selected wall.
    results.add(h.try_snapshot_options("birdseye_lengths", &ui_only()));
    // A drag in progress: the wall's preview where the pointer is, before the release.
    let [a, b] = g.ends();
    let grab = a + (b - a) * 0.4;
    let normal = glam::DVec2::new(-g.direction.y, g.direction.x);
    let screen = |h: &Harness<'static, RoomLayoutApp>, p: glam::DVec2| {
        h.state().birdseye().screen_pos([p.x, p.y]).unwrap()
    };
    let (from, to) = (screen(&h, grab), screen(&h, grab + normal * 0.4));
    h.event(egui::Event::PointerMoved(from));
    h.step();
    h.event(egui::Event::PointerButton {
        pos: from,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    for k in 1..=4 {
        h.event(egui::Event::PointerMoved(
            from + (to - from) * (k as f32 / 4.0),
        ));
        h.step();
    }
    h.run_steps(2);
    assert!(h.state().birdseye().drag.is_some(), "the drag is on");
    results.add(h.try_snapshot_options("birdseye_drag", &ui_only()));
    h.event(egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(2);
    settle(&mut h);
    assert!(matches!(
        h.state().state().history.applied().last(),
        Some(roomlayout::model::Edit::MoveWall { .. })
    ));
    // The measure tool between a wall's two ends: its label beside the wall's length,
    // never on it.
    h.key_press(egui::Key::D);
    h.run_steps(2);
    let walls =
        roomlayout::app::state::layout_walls(&h.state().state().result.as_ref().unwrap().layout);
    for end in walls[1].1.ends() {
        let at = screen(&h, end);
        h.event(egui::Event::PointerMoved(at));
        h.step();
        for pressed in [true, false] {
            h.event(egui::Event::PointerButton {
                pos: at,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::NONE,
            });
        }
        h.run_steps(2);
    }
    assert_eq!(h.state().birdseye().measure.len(), 2);
    h.remove_cursor();
    h.run_steps(3);
    results.add(h.try_snapshot_options("birdseye_measure", &ui_only()));
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    // The Settings with the ONNX backend: a model typed in, tract chosen, checked.
    click(&mut h, "Views");
    click(&mut h, "Settings");
    click(&mut h, "ONNX");
    // tract first: a process holds one runtime, and `auto` would take the native one.
    h.get_by_label("runtime").click();
    h.run_steps(2);
    click(&mut h, "tract");
    let field = h.get_by_role_and_label(egui::Role::TextInput, "pointmap");
    field.focus();
    field.type_text("tests/models/pointmap_pair.onnx");
    h.step();
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    settle(&mut h);
    h.remove_cursor();
    h.run_steps(3);
    let options = &h.state().state().options;
    assert!(
        matches!(&options.backend, roomlayout::model::Backend::Onnx(m) if m.options.runtime == roomlayout::model::RuntimeChoice::Tract),
        "{:?}",
        options.backend
    );
    h.get_by_label_contains("pointmap model: ok");
    results.add(h.try_snapshot_options("settings_onnx", &ui_only()));
}
