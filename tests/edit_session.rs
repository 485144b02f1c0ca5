#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Edits on a real run of the demo room: merge, split, move and not-a-wall change the
//! assembled layout as they should; undo/redo replays exactly; sessions round-trip;
//! bad sessions and impossible edits give errors that say why.

mod common;

use common::demo_run;

use std::sync::atomic::AtomicBool;

use roomlayout::edit::{History, apply, apply_all};
use roomlayout::io::input::{InputKind, classify, read_photo_folder};
use roomlayout::io::session::{SessionFile, SessionInput, read_session, write_session};
use roomlayout::layout::assemble::assemble;
use roomlayout::model::RunOptions;
use roomlayout::model::{Edit, PlaneKind};
use roomlayout::pipeline::run;

#[test]
fn edits_change_the_layout_and_replay_exactly() {
    let out = demo_run();
    let base = &out.clusters;
    let walls = |c: &roomlayout::model::Clusters| {
        assemble(&out.views, c, out.scene.scale, &out.thresholds)
            .unwrap()
            .counts()
            .0
    };
    let n = walls(base);
    assert_eq!(n, base.cluster_ids().len());
    let ids = base.cluster_ids();
    let first = |cluster: usize| {
        base.segments
            .iter()
            .find(|s| s.cluster == cluster)
            .unwrap()
            .region
    };
    // Merge two clusters: one wall fewer.
    let merge = Edit::Merge {
        regions: vec![first(ids[0]), first(ids[1])],
    };
    let merged = apply(base, &merge).unwrap();
    assert_eq!(merged.cluster_ids().len(), ids.len() - 1);
    assert_eq!(walls(&merged), n - 1);
    // Split the segment back out: the wall count returns.
    let split = Edit::Split {
        region: first(ids[1]),
    };
    let split_back = apply(&merged, &split).unwrap();
    assert_eq!(walls(&split_back), n);
    // Splitting a segment that is alone is refused.
    let alone = split_back
        .segments
        .iter()
        .find(|s| {
            split_back
                .segments
                .iter()
                .filter(|x| x.cluster == s.cluster)
                .count()
                == 1
        })
        .unwrap()
        .region;
    let err = apply(&split_back, &Edit::Split { region: alone })
        .unwrap_err()
        .to_string();
    assert!(err.contains("alone"), "{err}");
    // Move a segment into another cluster, and not-a-wall removes it.
    let moved = apply(
        base,
        &Edit::Move {
            region: first(ids[0]),
            to: first(ids[2]),
        },
    )
    .unwrap();
    let seg = moved
        .segments
        .iter()
        .find(|s| s.region == first(ids[0]))
        .unwrap();
    assert_eq!(seg.cluster, ids[2]);
    let dropped = apply(
        base,
        &Edit::NotWall {
            region: first(ids[0]),
        },
    )
    .unwrap();
    assert_eq!(dropped.segments.len(), base.segments.len() - 1);
    let err = apply(
        &dropped,
        &Edit::NotWall {
            region: first(ids[0]),
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("not a wall segment"), "{err}");
    // A merge naming one cluster twice is refused.
    let err = apply(
        base,
        &Edit::Merge {
            regions: vec![first(ids[0]), first(ids[0])],
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("at least two clusters"), "{err}");
    // History: undo/redo replay from the base exactly.
    let mut history = History::default();
    history.push(merge.clone());
    history.push(split.clone());
    assert_eq!(apply_all(base, history.applied()).unwrap(), split_back);
    history.undo();
    assert_eq!(apply_all(base, history.applied()).unwrap(), merged);
    history.undo();
    assert!(!history.can_undo());
    assert_eq!(apply_all(base, history.applied()).unwrap(), *base);
    history.redo();
    assert_eq!(apply_all(base, history.applied()).unwrap(), merged);
    // A new edit drops the redo tail.
    history.push(Edit::NotWall {
        region: first(ids[3]),
    });
    assert!(!history.can_redo());
    assert_eq!(history.applied().len(), 2);
    // Walls merged into one plane carry the members of both.
    let layout = assemble(&out.views, &merged, out.scene.scale, &out.thresholds).unwrap();
    let plane = layout
        .planes
        .iter()
        .find(|p| p.kind == PlaneKind::Wall && p.members.contains(&first(ids[1])))
        .unwrap();
    assert!(plane.members.contains(&first(ids[0])));
}

#[test]
fn sessions_round_trip_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room.roomlayout.json");
    let mut session = SessionFile::new(SessionInput::Demo, RunOptions::default());
    session.edits = vec![Edit::Split {
        region: roomlayout::model::RegionRef { view: 1, region: 2 },
    }];
    session.undone = vec![Edit::NotWall {
        region: roomlayout::model::RegionRef { view: 0, region: 0 },
    }];
    write_session(&path, &session).unwrap();
    assert_eq!(read_session(&path).unwrap(), session);
    assert_eq!(classify(&path).unwrap(), InputKind::Session);
    // The edit list is plain JSON a person can read.
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"op\": \"split\""), "{text}");
    // Wrong format name, wrong version, broken JSON.
    let other = text.replace("roomlayout.session", "something.else");
    std::fs::write(&path, other).unwrap();
    let err = read_session(&path).unwrap_err().to_string();
    assert!(
        err.contains("room.roomlayout.json") && err.contains("roomlayout.session"),
        "{err}"
    );
    std::fs::write(&path, "{").unwrap();
    let err = read_session(&path).unwrap_err().to_string();
    assert!(err.contains("room.roomlayout.json"), "{err}");
}

#[test]
fn inputs_are_told_apart_and_photo_folders_read() {
    let dir = tempfile::tempdir().unwrap();
    let photos = dir.path().join("photos");
    std::fs::create_dir(&photos).unwrap();
    let err = read_photo_folder(&photos).unwrap_err().to_string();
    assert!(err.contains("at least two photos"), "{err}");
    for name in ["b.png", "a.jpg"] {
        image::RgbImage::from_pixel(64, 48, image::Rgb([10, 20, 30]))
            .save(photos.join(name))
            .unwrap();
    }
    assert_eq!(classify(&photos).unwrap(), InputKind::PhotoFolder);
    let room = read_photo_folder(&photos).unwrap();
    assert_eq!(
        room.views
            .iter()
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>(),
        ["a", "b"]
    );
    // A photo folder has no ground truth: the oracle run refuses it and says why.
    let err = run(
        &room,
        &RunOptions::default(),
        &|_, _| {},
        &AtomicBool::new(false),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("ONNX") && err.contains("pairs.npz"), "{err}");
    let pairs = dir.path().join("pairs.npz");
    std::fs::write(&pairs, b"PK").unwrap();
    assert_eq!(classify(&pairs).unwrap(), InputKind::PairsNpz);
    let text = dir.path().join("notes.txt");
    std::fs::write(&text, "x").unwrap();
    let err = classify(&text).unwrap_err().to_string();
    assert!(err.contains("notes.txt"), "{err}");
    let err = classify(&dir.path().join("missing"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing"), "{err}");
    assert_eq!(
        classify(&common::fixture_room()).unwrap(),
        InputKind::Structured3d
    );
    assert_eq!(
        classify(&common::fixtures().join("structured3d")).unwrap(),
        InputKind::Structured3d
    );
}

#[test]
fn a_pairs_file_runs_with_regions_from_its_pointmaps() {
    let file =
        roomlayout::io::pairs_npz::read_pairs_npz(&common::fixtures().join("pairs/two_views.npz"))
            .unwrap();
    let stages = std::sync::Mutex::new(Vec::new());
    let observer = roomlayout::pipeline::Observer {
        progress: &|_, _| {},
        partial: Some(&|p| {
            stages.lock().unwrap().push(match p {
                roomlayout::pipeline::Partial::Detections(_) => "detections",
                roomlayout::pipeline::Partial::Scene(_) => "scene",
                roomlayout::pipeline::Partial::Views(_) => "views",
                roomlayout::pipeline::Partial::Clusters(_) => "clusters",
            })
        }),
        notice: None,
    };
    let out = roomlayout::pipeline::run_on_pairs(
        file.pairs.clone(),
        file.view_count,
        &RunOptions::default(),
        &observer,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(
        *stages.lock().unwrap(),
        ["detections", "scene", "views", "clusters"]
    );
    assert_eq!(out.scene.world_from_cam.len(), file.view_count);
    assert!(out.detections.iter().all(|d| !d.regions.is_empty()));
}
