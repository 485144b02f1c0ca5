//! Bad Structured3D input gives an error that names the file and the problem; nothing panics.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

mod common;

use std::path::{Path, PathBuf};

use roomlayout::io::structured3d::{find_rooms, inspect, read_room, read_single_room};

/// A writable copy of the fixture scene; returns (tempdir, room folder, view 0 folder).
fn broken_copy() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene_40000");
    common::copy_tree(&common::fixtures().join("structured3d/scene_40000"), &scene);
    let room = scene.join("2D_rendering/4000");
    let view = room.join("perspective/full/0");
    (dir, room, view)
}

fn read_error(room: &Path) -> String {
    let rooms = find_rooms(room).unwrap();
    read_room(&rooms[0]).unwrap_err().to_string()
}

fn edit_json(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut value: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    edit(&mut value);
    std::fs::write(path, serde_json::to_vec(&value).unwrap()).unwrap();
}

#[test]
fn missing_file_is_named() {
    let (_dir, room, view) = broken_copy();
    std::fs::remove_file(view.join("camera_pose.txt")).unwrap();
    let error = read_error(&room);
    assert!(error.contains("0/camera_pose.txt"), "{error}");
    assert!(error.to_lowercase().contains("no such file"), "{error}");
    // The operating system's text once, also where a report prints the source chain.
    let report = format!(
        "{:#}",
        anyhow::Error::from(read_room(&find_rooms(&room).unwrap()[0]).unwrap_err())
    );
    assert_eq!(report.matches("(os error 2)").count(), 1, "{report}");
}

#[test]
fn a_room_without_its_scene_says_where_it_looked_and_why() {
    let (dir, room, _view) = broken_copy();
    // The room folder alone, as a user copies it out of its scene.
    let alone = dir.path().join("copied/4000");
    common::copy_tree(&room, &alone);
    let error = read_error(&alone);
    // Two folders above copied/4000, as for scene_XXXXX/2D_rendering/ROOM.
    let expected = dir.path().join("annotation_3d.json");
    assert!(
        error.starts_with(&format!("{}: not found", expected.display())),
        "{error}"
    );
    assert!(
        error.contains("the ground truth the oracle backend"),
        "{error}"
    );
    assert!(error.contains("--backend onnx"), "{error}");
}

#[test]
fn malformed_camera_pose() {
    let (_dir, room, view) = broken_copy();
    std::fs::write(view.join("camera_pose.txt"), "2340 999 1286 -0.9 -0.3\n").unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("camera_pose.txt") && error.contains("expected 12 numbers"),
        "{error}"
    );
    std::fs::write(
        view.join("camera_pose.txt"),
        "2340 999 1286 -0.9 -0.3 0 0 0 1 0.7 zero 1\n",
    )
    .unwrap();
    let error = read_error(&room);
    assert!(error.contains("`zero` is not a number"), "{error}");
}

#[test]
fn malformed_layout_json() {
    let (_dir, room, view) = broken_copy();
    std::fs::write(view.join("layout.json"), "{\"junctions\": [").unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("0/layout.json") && error.contains("malformed JSON"),
        "{error}"
    );
    std::fs::write(
        view.join("layout.json"),
        "{\"junctions\": [], \"planes\": [{\"ID\": 0}]}",
    )
    .unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("layout.json") && error.contains("missing field"),
        "{error}"
    );
}

#[test]
fn layout_plane_with_unknown_type_or_zero_normal() {
    let (_dir, room, view) = broken_copy();
    let layout = view.join("layout.json");
    edit_json(&layout, |v| v["planes"][1]["type"] = "door".into());
    let error = read_error(&room);
    assert!(
        error.contains("layout.json") && error.contains("plane 1") && error.contains("`door`"),
        "{error}"
    );
    edit_json(&layout, |v| {
        v["planes"][1]["type"] = "ceiling".into();
        v["planes"][2]["normal"] = serde_json::json!([0.0, 0.0, 0.0]);
    });
    let error = read_error(&room);
    assert!(
        error.contains("plane 2") && error.contains("zero"),
        "{error}"
    );
}

#[test]
fn polygon_index_out_of_range() {
    let (_dir, room, view) = broken_copy();
    edit_json(&view.join("layout.json"), |v| {
        v["planes"][0]["visible_mask"][0][2] = 999.into()
    });
    let error = read_error(&room);
    assert!(
        error.contains("layout.json")
            && error.contains("refers to junction 999")
            && error.contains("18 junctions"),
        "{error}"
    );
}

#[test]
fn malformed_annotation_3d_json() {
    let (_dir, room, _view) = broken_copy();
    let annotation = room.join("../../annotation_3d.json");
    edit_json(&annotation, |v| v["planes"] = 5.into());
    let error = read_error(&room);
    assert!(
        error.contains("annotation_3d.json") && error.contains("malformed JSON"),
        "{error}"
    );
    std::fs::write(&annotation, "not json").unwrap();
    assert!(read_error(&room).contains("annotation_3d.json"));
}

#[test]
fn annotation_without_the_room_or_its_plane() {
    let (_dir, room, _view) = broken_copy();
    let annotation = room.join("../../annotation_3d.json");
    edit_json(&annotation, |v| v["semantics"][0]["ID"] = 17.into());
    let error = read_error(&room);
    assert!(error.contains("no semantics entry with ID 4000"), "{error}");
    edit_json(&annotation, |v| {
        v["semantics"][0]["ID"] = 4000.into();
        v["semantics"][0]["planeID"] = serde_json::json!([0, 1, 42]);
    });
    let error = read_error(&room);
    assert!(error.contains("plane 42"), "{error}");
}

#[test]
fn unreadable_image() {
    let (_dir, room, view) = broken_copy();
    std::fs::write(view.join("rgb_rawlight.png"), b"this is not a png").unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("0/rgb_rawlight.png") && error.contains("cannot read"),
        "{error}"
    );
}

#[test]
fn differently_sized_or_typed_depth() {
    let (_dir, room, view) = broken_copy();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(640, 360)
        .save(view.join("depth.png"))
        .unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("depth.png") && error.contains("640×360") && error.contains("1280×720"),
        "{error}"
    );
    image::GrayImage::new(1280, 720)
        .save(view.join("depth.png"))
        .unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("depth.png") && error.contains("16-bit"),
        "{error}"
    );
}

#[test]
fn missing_photo() {
    let (_dir, room, view) = broken_copy();
    std::fs::remove_file(view.join("rgb_rawlight.png")).unwrap();
    let error = read_error(&room);
    assert!(
        error.contains("no photo") && error.contains("rgb_rawlight.png"),
        "{error}"
    );
}

#[test]
fn room_with_no_views() {
    let (_dir, room, _view) = broken_copy();
    for position in ["0", "1", "2"] {
        std::fs::remove_dir_all(room.join("perspective/full").join(position)).unwrap();
    }
    let rooms = find_rooms(&room).unwrap();
    assert!(rooms[0].view_dirs.is_empty());
    let error = read_room(&rooms[0]).unwrap_err().to_string();
    assert!(error.contains("no views"), "{error}");
    let (usable, skipped) = roomlayout::io::structured3d::split_multiview(rooms);
    assert!(usable.is_empty());
    assert!(skipped[0].reason.contains("at least 2"), "{:?}", skipped);
}

#[test]
fn not_a_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let error = find_rooms(dir.path()).unwrap_err().to_string();
    assert!(
        error.contains("not a Structured3D dataset root, scene or room"),
        "{error}"
    );
    let error = find_rooms(&dir.path().join("missing"))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("missing") && error.contains("no such"),
        "{error}"
    );
    let error = read_single_room(dir.path()).unwrap_err().to_string();
    assert!(error.contains("not a Structured3D"), "{error}");
}

#[test]
fn info_lists_a_broken_room_with_its_error_and_goes_on() {
    let (dir, _room, view) = broken_copy();
    std::fs::write(view.join("camera_pose.txt"), "garbage").unwrap();
    let summary = inspect(dir.path()).unwrap();
    assert_eq!(summary.rooms.len(), 1);
    let error = summary.rooms[0].error.as_deref().unwrap();
    assert!(error.contains("camera_pose.txt"), "{error}");
    assert!(summary.report().contains("ERROR"), "{}", summary.report());
}
