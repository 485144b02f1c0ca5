#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The real app driven through its UI with egui_kittest on wgpu (lavapipe in CI): open the
//! demo → run → select two wall clusters → merge → undo → redo → export, and a bad path
//! typed into the UI shows an error and changes nothing.
#![cfg(feature = "gui")]

mod common;

use common::settle;

use std::path::{Path, PathBuf};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use roomlayout::app::{AppConfig, RoomLayoutApp};
use roomlayout::io::export::read_layout_file;
use roomlayout::model::Edit;

fn harness(dir: &Path, input: Option<PathBuf>) -> Harness<'static, RoomLayoutApp> {
    let config = AppConfig {
        input,
        session_path: dir.join("autosave.roomlayout.json"),
        export_dir: dir.join("export"),
        use_storage: false,
        options: Default::default(),
    };
    Harness::builder()
        .with_size(eframe::egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| RoomLayoutApp::new(cc, config).unwrap())
}

fn wall_clusters(h: &Harness<'static, RoomLayoutApp>) -> Vec<usize> {
    h.state()
        .state()
        .result
        .as_ref()
        .unwrap()
        .clusters
        .cluster_ids()
}

#[test]
fn demo_run_merge_undo_redo_export() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path(), None);
    settle(&mut h); // opens the demo and runs it
    assert!(
        h.state().state().error.is_none(),
        "{:?}",
        h.state().state().error
    );
    // Run again through the button.
    h.get_by_label("Run").click();
    h.step();
    assert!(h.state().is_busy());
    settle(&mut h);
    let before = wall_clusters(&h);
    let walls_before = h.state().state().result.as_ref().unwrap().layout.counts().0;
    assert!(before.len() >= 4, "{before:?}");
    let (a, b) = (before[0], before[1]);
    // Select two clusters in the side bar: click, then Ctrl+click.
    h.get_by_label_contains(&format!("wall cluster {a} ·"))
        .click();
    h.step();
    h.get_by_label_contains(&format!("wall cluster {b} ·"))
        .click_modifiers(eframe::egui::Modifiers::COMMAND);
    h.step();
    assert_eq!(h.state().state().selection.clusters.len(), 2);
    h.get_by_label("Merge").click();
    h.run_steps(2);
    let merged = wall_clusters(&h);
    assert_eq!(merged.len(), before.len() - 1);
    assert!(!merged.contains(&b.max(a)));
    let merged_layout = h.state().state().result.as_ref().unwrap().layout.clone();
    assert_eq!(merged_layout.counts().0, walls_before - 1);
    // The autosaved session holds the edit (written by the writer thread).
    settle(&mut h);
    let session =
        roomlayout::io::session::read_session(&dir.path().join("autosave.roomlayout.json"))
            .unwrap();
    assert!(matches!(session.edits.as_slice(), [Edit::Merge { .. }]));
    // Undo (Ctrl+Z) restores the clusters; redo (Ctrl+Shift+Z) merges again.
    h.key_press_modifiers(eframe::egui::Modifiers::COMMAND, eframe::egui::Key::Z);
    h.run_steps(2);
    assert_eq!(wall_clusters(&h), before);
    h.key_press_modifiers(
        eframe::egui::Modifiers::COMMAND | eframe::egui::Modifiers::SHIFT,
        eframe::egui::Key::Z,
    );
    h.run_steps(2);
    assert_eq!(wall_clusters(&h), merged);
    assert_eq!(
        h.state().state().result.as_ref().unwrap().layout,
        merged_layout
    );
    // Export (the button; Ctrl+E does the same).
    h.get_by_label("Export").click();
    h.run_steps(2);
    settle(&mut h);
    assert!(
        h.state().state().error.is_none(),
        "{:?}",
        h.state().state().error
    );
    let out = dir.path().join("export");
    let file = read_layout_file(&out.join("layout.json")).unwrap();
    assert_eq!(file.edits.len(), 1);
    let walls = file
        .planes
        .iter()
        .filter(|p| p.kind == roomlayout::model::PlaneKind::Wall)
        .count();
    assert_eq!(walls, walls_before - 1);
    for name in ["layout.obj", "layout.glb", "cloud.ply"] {
        assert!(
            std::fs::metadata(out.join(name)).unwrap().len() > 100,
            "{name}"
        );
    }
    let glb = std::fs::read(out.join("layout.glb")).unwrap();
    assert_eq!(&glb[..4], b"glTF");
    assert_eq!(
        u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
        glb.len()
    );
}

#[test]
fn settings_turn_on_the_planes_no_box_took() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path(), None);
    settle(&mut h);
    assert!(!h.state().state().options.unboxed_planes);
    h.get_by_label("Settings").click();
    h.run();
    h.get_by_label("and planes no box took").click();
    h.run();
    assert!(h.state().state().options.unboxed_planes);
}

/// A door put in a wall through the window's state is drawn in the plan (frames run with
/// it), said in the status bar, undone with its edit, and deleting its wall says the door
/// goes with it.
#[test]
fn a_door_in_a_wall_is_shown_said_and_undone() {
    use roomlayout::model::{Opening, OpeningKind, WallRef};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path(), None);
    settle(&mut h);
    let layout = &h.state().state().result.as_ref().unwrap().layout;
    let wall = layout
        .planes
        .iter()
        .find(|p| p.wall.is_some_and(|g| g.extent.1 - g.extent.0 > 1.5))
        .map(|p| WallRef::Region(p.members[0]))
        .unwrap();
    let door = Edit::AddOpening {
        opening: Opening {
            id: 1,
            wall,
            kind: OpeningKind::Door,
            along: [0.2, 1.1],
            sill: 0.0,
            head: 2.0,
            swing: None,
        },
    };
    h.state_mut().state_mut().edit(door).unwrap();
    h.run();
    let state = h.state().state();
    assert_eq!(state.result.as_ref().unwrap().layout.openings.len(), 1);
    let status = state.status.clone().unwrap_or_default();
    assert!(status.contains("put door 1"), "{status}");
    h.state_mut()
        .state_mut()
        .edit(Edit::DeleteWall { wall })
        .unwrap();
    h.run();
    let state = h.state().state();
    assert!(state.result.as_ref().unwrap().layout.openings.is_empty());
    let status = state.status.clone().unwrap_or_default();
    assert!(status.contains("removes door 1 with its wall"), "{status}");
    assert!(state.status_warns);
    h.state_mut().state_mut().undo().unwrap();
    h.run();
    assert_eq!(
        h.state()
            .state()
            .result
            .as_ref()
            .unwrap()
            .layout
            .openings
            .len(),
        1
    );
}

#[test]
fn a_bad_path_shows_an_error_and_keeps_the_room() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path(), None);
    settle(&mut h);
    let clusters = wall_clusters(&h);
    let name = h.state().state().loaded.as_ref().unwrap().room.name.clone();
    // A file that is no input: type its path and open it.
    let bad = dir.path().join("notes.txt");
    std::fs::write(&bad, "not a room").unwrap();
    let field = h.get_by_role_and_label(eframe::egui::Role::TextInput, "path");
    field.focus();
    field.type_text(&bad.display().to_string());
    h.step();
    h.get_by_label("Open").click();
    h.step();
    settle(&mut h);
    let error = h.state().state().error.clone().expect("an error is shown");
    assert!(error.contains("notes.txt"), "{error}");
    h.get_by_label_contains("error:"); // the status bar shows it
    assert_eq!(h.state().state().loaded.as_ref().unwrap().room.name, name);
    assert_eq!(wall_clusters(&h), clusters);
    // A broken session file likewise.
    let broken = dir.path().join("broken.roomlayout.json");
    std::fs::write(&broken, "{\"format\": \"roomlayout.session\"").unwrap();
    h.state_mut().open(broken);
    settle(&mut h);
    let error = h.state().state().error.clone().expect("an error is shown");
    assert!(error.contains("broken.roomlayout.json"), "{error}");
    assert_eq!(wall_clusters(&h), clusters);
}

/// The window is opened with the icon of `assets/icon.png`: 256×256 RGBA, transparent
/// outside its rounded corners, opaque inside.
#[test]
fn the_window_carries_the_icon() {
    let options = roomlayout::app::native_options().unwrap();
    let icon = options.viewport.icon.expect("the viewport has an icon");
    assert_eq!((icon.width, icon.height), (256, 256));
    assert_eq!(icon.rgba.len(), 256 * 256 * 4);
    let alpha = |x: usize, y: usize| icon.rgba[(y * 256 + x) * 4 + 3];
    assert_eq!(alpha(0, 0), 0, "the corner is outside the rounded square");
    assert_eq!(alpha(128, 128), 255);
}

/// An export or a session save that cannot be written (its folder lies under a file) runs
/// on the writer thread and shows its error, naming the folder, in the status bar; the
/// window stays usable.
#[test]
fn a_failed_export_and_session_save_show_their_error_in_the_status_bar() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let config = AppConfig {
        input: None,
        session_path: dir.path().join("autosave.roomlayout.json"),
        export_dir: blocker.join("export"),
        use_storage: false,
        options: Default::default(),
    };
    let mut h = Harness::builder()
        .with_size(eframe::egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| RoomLayoutApp::new(cc, config).unwrap());
    settle(&mut h);
    for button in ["Export", "Save session"] {
        h.state_mut().state_mut().error = None;
        h.get_by_label(button).click();
        h.run_steps(2);
        settle(&mut h);
        let error = h.state().state().error.clone().expect("an error is shown");
        assert!(error.contains("a-file/export"), "{button}: {error}");
        assert!(error.contains("Not a directory"), "{button}: {error}");
        h.get_by_label_contains("error:");
    }
    assert!(h.state().state().result.is_some());
}

/// A file dropped on the window, as winit hands it over: its path.
#[derive(Debug)]
struct DroppedPath(PathBuf);

impl eframe::egui::DroppedFile for DroppedPath {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// Several photos dropped on the window open as one room, in name order, and stay one
/// input (a session would reopen the same list); a drop that mixes in another file opens
/// nothing and says which file is not a photo.
#[test]
fn photos_dropped_together_open_as_one_room() {
    let dir = tempfile::tempdir().unwrap();
    let photos = dir.path().join("photos");
    std::fs::create_dir_all(&photos).unwrap();
    let mut paths = Vec::new();
    for name in ["c.png", "a.jpg", "b.png"] {
        let path = photos.join(name);
        image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 3, y as u8 * 5, 90]))
            .save(&path)
            .unwrap();
        paths.push(path);
    }
    let mut h = harness(dir.path(), None);
    settle(&mut h);
    let drop = |h: &mut Harness<'static, RoomLayoutApp>, files: &[PathBuf]| {
        for path in files {
            h.input_mut()
                .dropped_files
                .push(std::sync::Arc::new(DroppedPath(path.clone())));
        }
        h.step();
        settle(h);
    };
    drop(&mut h, &paths);
    let loaded = h.state().state().loaded.clone().unwrap();
    let names: Vec<&str> = loaded.room.views.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["a", "b", "c"]);
    match &loaded.input {
        roomlayout::io::session::SessionInput::Photos { paths } => assert_eq!(paths.len(), 3),
        other => panic!("{other:?}"),
    }
    // The oracle cannot run on photos alone: the run's error says so, the room stays.
    assert!(h.state().state().error.is_some());
    // A text file among the photos: nothing opens, the error names it.
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "not a photo").unwrap();
    drop(&mut h, &[paths[0].clone(), notes]);
    let error = h.state().state().error.clone().unwrap();
    assert!(
        error.contains("notes.txt") && error.contains("not a photo"),
        "{error}"
    );
    assert_eq!(
        h.state().state().loaded.as_ref().unwrap().room.views.len(),
        3
    );
}
