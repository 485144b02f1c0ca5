#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Screenshot tests of the whole window (egui_kittest on wgpu; lavapipe in CI): every panel
//! of the demo room, the room after a merge edit, and an error in the status bar. The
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
