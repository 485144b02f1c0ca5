#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The reference pipeline's cached outputs: the independent fixture (`dust3r_output.npz`,
//! `plane_detection.json`) read and run to its expected planes; a cache written by this
//! test from a synthetic room (exact plane pointmaps, ground-truth cameras, boxes around
//! the true masks) opened through input classification and run; bad caches refused with
//! the file and the reason.

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use glam::DVec3;
use npyz::WriterBuilder;
use roomlayout::infer::oracle::Oracle;
use roomlayout::io::input::{InputKind, classify};
use roomlayout::io::reference_cache::{CONFIDENT, read_reference_cache};
use roomlayout::model::OracleOptions;
use roomlayout::model::RunOptions;
use roomlayout::model::{NO_PLANE, PlaneKind};
use roomlayout::pipeline::{Observer, RunOutput, run_on_reference};

fn run(dir: &Path) -> RunOutput {
    let cache = read_reference_cache(dir).unwrap();
    run_on_reference(
        &cache,
        &RunOptions::default(),
        &Observer {
            progress: &|_, _| {},
            partial: None,
            notice: None,
        },
        &AtomicBool::new(false),
    )
    .unwrap()
}

#[derive(serde::Deserialize)]
struct Expected {
    visible_planes: Vec<ExpectedPlane>,
}
#[derive(serde::Deserialize)]
struct ExpectedPlane {
    kind: String,
    normal: [f64; 3],
    offset: f64,
}

#[test]
fn the_fixture_cache_gives_its_six_planes() {
    let dir = common::fixtures().join("reference-cache");
    assert_eq!(classify(&dir).unwrap(), InputKind::ReferenceCache);
    let cache = read_reference_cache(&dir.join("plane_detection.json")).unwrap();
    assert_eq!(cache.points_world.len(), 3);
    assert_eq!(
        (cache.points_world[0].width, cache.points_world[0].height),
        (512, 288)
    );
    assert_eq!(cache.detections[1].boxes.len(), 5); // 3 walls, floor, ceiling
    assert!(cache.detections.iter().all(|d| d.lines.is_empty()));
    let scene = roomlayout::infer::reference::scene_from_cache(&cache).unwrap();
    // Focal lengths come back from the pointmaps (762 px at 1280 → 304.8 px at 512).
    for k in &scene.intrinsics {
        assert!((k.fx - 304.8).abs() < 3.0, "focal {}", k.fx);
    }
    let output = run(&dir);
    let expected: Expected =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected_planes.json")).unwrap())
            .unwrap();
    let (walls, floors, ceilings) = output.layout.counts();
    assert_eq!(
        (walls, floors, ceilings),
        (4, 1, 1),
        "{:?}",
        output.layout.counts()
    );
    for e in &expected.visible_planes {
        let normal = DVec3::from_array(e.normal);
        let found = output.layout.planes.iter().any(|p| {
            p.kind.name() == e.kind
                && p.plane.normal.angle_between(normal).to_degrees() < 3.0
                && (p.plane.offset - e.offset).abs() < 0.1
        });
        assert!(
            found,
            "{} n={:?} d={}: not found among {:?}",
            e.kind,
            e.normal,
            e.offset,
            output
                .layout
                .planes
                .iter()
                .map(|p| (p.kind, p.plane.normal, p.plane.offset))
                .collect::<Vec<_>>()
        );
    }
}

/// Writes a synthetic room as the reference caches it.
fn write_cache(dir: &Path, seed: u64) -> roomlayout::model::RoomInput {
    let room = roomlayout::synth::generate_scene(
        seed,
        0,
        &roomlayout::synth::SynthOptions {
            views: 3..=3,
            ..Default::default()
        },
    )
    .unwrap()
    .to_room_input()
    .unwrap();
    let oracle = Oracle::new(&room, OracleOptions::exact(0)).unwrap();
    let (w, h) = (
        oracle.views[0].intrinsics.width,
        oracle.views[0].intrinsics.height,
    );
    let n = oracle.views.len();
    let mut points = Vec::new();
    let mut confidence = Vec::new();
    let mut poses = Vec::new();
    let mut images = serde_json::Map::new();
    for (v, view) in oracle.views.iter().enumerate() {
        for (i, p) in view.filled_cam.iter().enumerate() {
            // Unlabelled pixels: the camera centre, not confident (as the exact points were).
            let p = if view.labels[i] != NO_PLANE {
                *p
            } else {
                glam::DVec3::ZERO
            };
            let world = view.world_from_cam.transform_point(p);
            points.extend([world.x as f32, world.y as f32, world.z as f32]);
            confidence.push(view.labels[i] != NO_PLANE);
        }
        for row in view.world_from_cam.to_rows() {
            poses.extend(row.map(|x| x as f32));
        }
        // Boxes around the true masks, in 1280×720 photo pixels (2.5 per network pixel).
        let detections = oracle.detect_masks(v).unwrap();
        let mut lists = serde_json::Map::new();
        for (name, kind, class) in [
            ("plane", PlaneKind::Wall, 0.0),
            ("floor", PlaneKind::Floor, 1.0),
            ("ceiling", PlaneKind::Ceiling, 2.0),
        ] {
            let boxes: Vec<serde_json::Value> = detections
                .regions
                .iter()
                .filter(|r| r.kind == kind)
                .map(|r| {
                    let xs = r.pixels.iter().map(|&i| i % w);
                    let ys = r.pixels.iter().map(|&i| i / w);
                    let (x1, x2) = (xs.clone().min().unwrap(), xs.max().unwrap() + 1);
                    let (y1, y2) = (ys.clone().min().unwrap(), ys.max().unwrap() + 1);
                    serde_json::json!([
                        x1 as f64 * 2.5,
                        y1 as f64 * 2.5,
                        x2 as f64 * 2.5,
                        y2 as f64 * 2.5,
                        0.9,
                        class
                    ])
                })
                .collect();
            lists.insert(name.into(), boxes.into());
        }
        lists.insert("commons".into(), serde_json::json!([]));
        lists.insert("line".into(), serde_json::json!([]));
        images.insert(v.to_string(), lists.into());
    }
    std::fs::create_dir_all(dir).unwrap();
    let mut npz = npyz::npz::NpzWriter::create(dir.join("dust3r_output.npz")).unwrap();
    let mut a = npz
        .array::<f32>("pts3d", Default::default())
        .unwrap()
        .default_dtype()
        .shape(&[n as u64, h as u64, w as u64, 3])
        .begin_nd()
        .unwrap();
    a.extend(points).unwrap();
    a.finish().unwrap();
    let mut a = npz
        .array::<f32>("poses", Default::default())
        .unwrap()
        .default_dtype()
        .shape(&[n as u64, 4, 4])
        .begin_nd()
        .unwrap();
    a.extend(poses).unwrap();
    a.finish().unwrap();
    let mut a = npz
        .array::<bool>("confidence", Default::default())
        .unwrap()
        .default_dtype()
        .shape(&[n as u64, h as u64, w as u64])
        .begin_nd()
        .unwrap();
    a.extend(confidence).unwrap();
    a.finish().unwrap();
    drop(npz);
    std::fs::write(
        dir.join("plane_detection.json"),
        serde_json::to_string(&serde_json::Value::Object(images)).unwrap(),
    )
    .unwrap();
    room
}

#[test]
fn a_cache_written_from_a_synthetic_room_opens_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let cache_dir = dir.path().join("room_0");
    let room = write_cache(&cache_dir, 3);
    assert_eq!(classify(&cache_dir).unwrap(), InputKind::ReferenceCache);
    let cache = read_reference_cache(&cache_dir).unwrap();
    assert!(cache.points_world[0].confidence.contains(&CONFIDENT));
    let output = run(&cache_dir);
    // Every visible ground-truth plane is in the layout (the cameras are exact).
    let truth = room.ground_truth.as_ref().unwrap();
    let visible = room.visible_plane_ids();
    let mut missed = Vec::new();
    for id in &visible {
        let plane = truth.planes.iter().find(|p| p.id == *id).unwrap();
        // The cache's world is the room's world (ground-truth poses were written).
        let found = output.layout.planes.iter().any(|p| {
            p.kind == plane.kind
                && p.plane.angle_deg_to(&plane.plane) < 2.0
                && (p.plane.offset - plane.plane.offset).abs() < 0.05
        });
        if !found {
            missed.push((plane.id, plane.kind));
        }
    }
    assert!(missed.is_empty(), "missed {missed:?} of {visible:?}");
}

#[test]
fn bad_caches_are_refused_with_the_file_and_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good");
    write_cache(&good, 4);
    let detections = std::fs::read_to_string(good.join("plane_detection.json")).unwrap();
    let case = |name: &str, json: &str| {
        let d = dir.path().join(name);
        common::copy_tree(&good, &d);
        std::fs::write(d.join("plane_detection.json"), json).unwrap();
        read_reference_cache(&d).unwrap_err().to_string()
    };
    // One image too few.
    let mut value: serde_json::Value = serde_json::from_str(&detections).unwrap();
    value.as_object_mut().unwrap().remove("2");
    let e = case("fewer", &value.to_string());
    assert!(
        e.contains("plane_detection.json") && e.contains("2 image(s), but dust3r_output.npz has 3"),
        "{e}"
    );
    // A wall box with a floor class.
    let mut value: serde_json::Value = serde_json::from_str(&detections).unwrap();
    value["0"]["plane"] = serde_json::json!([[10.0, 10.0, 50.0, 20.0, 0.9, 1.0]]);
    let e = case("class", &value.to_string());
    assert!(
        e.contains("image 0, plane[0]: class 1 (floor) in the wall list"),
        "{e}"
    );
    // An empty box.
    let mut value: serde_json::Value = serde_json::from_str(&detections).unwrap();
    value["1"]["floor"] = serde_json::json!([[10.0, 10.0, 5.0, 20.0, 0.9, 1.0]]);
    let e = case("empty", &value.to_string());
    assert!(
        e.contains("image 1, floor[0]") && e.contains("is empty"),
        "{e}"
    );
    // A box of five numbers.
    let mut value: serde_json::Value = serde_json::from_str(&detections).unwrap();
    value["1"]["ceiling"] = serde_json::json!([[10.0, 10.0, 50.0, 20.0, 0.9]]);
    let e = case("short", &value.to_string());
    assert!(e.contains("expected 6 numbers, found 5"), "{e}");
    // The pointmaps missing.
    let d = dir.path().join("no-npz");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("plane_detection.json"), &detections).unwrap();
    let e = read_reference_cache(&d).unwrap_err().to_string();
    assert!(
        e.contains("dust3r_output.npz") && e.contains("needs both"),
        "{e}"
    );
}

/// A cache folder's own photos are shown (named by image id, or one per view in
/// `images/`), scaled to the reference's 1280×720; without any, grey placeholders; an
/// `images/` with the wrong count is refused by name.
#[test]
fn a_cache_shows_its_own_photos_when_it_has_them() {
    use roomlayout::io::input::open_input;
    let fixture = common::fixtures().join("reference-cache");
    let grey = image::Rgb([150u8, 150, 150]);
    let photo = |v: u8| {
        image::RgbImage::from_fn(640, 360, |x, _| image::Rgb([v * 60, (x % 256) as u8, 40]))
    };
    // None: placeholders.
    let dir = tempfile::tempdir().unwrap();
    common::copy_tree(&fixture, dir.path());
    let opened = open_input(dir.path()).unwrap();
    assert_eq!(opened.room.views.len(), 3);
    assert!(
        opened
            .room
            .views
            .iter()
            .all(|v| v.image.pixels().all(|p| *p == grey))
    );
    // images/ with one photo per view, in name order.
    std::fs::create_dir(dir.path().join("images")).unwrap();
    for v in 0..3u8 {
        photo(v)
            .save(dir.path().join(format!("images/frame_{v:02}.png")))
            .unwrap();
    }
    let opened = open_input(dir.path()).unwrap();
    for (v, view) in opened.room.views.iter().enumerate() {
        assert_eq!(
            view.image.dimensions(),
            (1280, 720),
            "scaled to the boxes' frame"
        );
        assert_eq!(view.name, format!("frame_{v:02}.png"));
        assert_eq!(view.image.get_pixel(640, 360)[0], v as u8 * 60);
    }
    // A photo per image id beside the cache wins over images/ (the folder is then
    // ambiguous, photos or a cache: opened by its cache file).
    photo(3).save(dir.path().join("0.png")).unwrap();
    photo(3).save(dir.path().join("1.jpg")).unwrap();
    photo(3).save(dir.path().join("2.png")).unwrap();
    let opened = open_input(&dir.path().join("dust3r_output.npz")).unwrap();
    assert_eq!(opened.room.views[1].name, "1.jpg");
    assert!(opened.room.views[0].image.get_pixel(640, 360)[0] == 180);
    // Wrong count in images/ (and no per-id photos): refused, naming the folder.
    for v in 0..3 {
        for e in ["png", "jpg"] {
            let _ = std::fs::remove_file(dir.path().join(format!("{v}.{e}")));
        }
    }
    std::fs::remove_file(dir.path().join("images/frame_02.png")).unwrap();
    let e = open_input(dir.path()).unwrap_err().to_string();
    assert!(
        e.contains("images")
            && e.contains("holds 2 photo(s) but the reference cache has 3 view(s)"),
        "{e}"
    );
    // A photo that does not read is named.
    std::fs::write(dir.path().join("images/frame_02.png"), b"not a png").unwrap();
    let e = open_input(dir.path()).unwrap_err().to_string();
    assert!(e.contains("frame_02.png"), "{e}");
}
