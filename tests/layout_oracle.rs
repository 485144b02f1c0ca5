//! The whole pipeline with the oracle backend on synthetic rooms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::sync::atomic::AtomicBool;

use roomlayout::eval::{PlaneThreshold, evaluate_room};
use roomlayout::model::MergeMethod;
use roomlayout::model::{NoiseProfile, OracleOptions};
use roomlayout::model::{PoseSource, RunOptions};
use roomlayout::pipeline::run;
use roomlayout::synth::{SynthOptions, generate_scene};

#[test]
fn exact_oracle_with_gt_poses_recovers_the_planes() {
    let options = SynthOptions::default();
    for merge in [MergeMethod::Greedy, MergeMethod::Global] {
        let (mut tp, mut pred, mut gt) = (0, 0, 0);
        let mut ious = Vec::new();
        for index in 0..6 {
            let room = generate_scene(11, index, &options)
                .unwrap()
                .to_room_input()
                .unwrap();
            let run_options = RunOptions {
                oracle: OracleOptions::exact(1),
                poses: PoseSource::GroundTruth,
                merge,
                ..RunOptions::default()
            };
            let output = run(&room, &run_options, &|_, _| {}, &AtomicBool::new(false)).unwrap();
            // One room is never split into several (layout::rooms).
            assert!(
                output.other_rooms.is_empty(),
                "{}: split into {:?}",
                room.name,
                output
                    .rooms()
                    .iter()
                    .map(|r| r.0.to_vec())
                    .collect::<Vec<_>>()
            );
            let metrics = evaluate_room(&room, &output, true).unwrap();
            eprintln!(
                "{merge:?} {}: gt {} pred {} tp {:?} views {:?}",
                room.name,
                metrics.gt_planes,
                metrics.predicted_planes,
                metrics.true_positives,
                metrics.views
            );
            tp += metrics.true_positives.at(PlaneThreshold::HEADLINE);
            pred += metrics.predicted_planes;
            gt += metrics.gt_planes;
            ious.extend(metrics.views.iter().map(|v| v.re_iou));
        }
        let precision = tp as f64 / pred as f64;
        let recall = tp as f64 / gt as f64;
        let iou = ious.iter().sum::<f64>() / ious.len() as f64;
        eprintln!("{merge:?}: precision {precision:.3} recall {recall:.3} re-IoU {iou:.4}");
        assert!(
            precision >= 0.99 && recall >= 0.99,
            "{merge:?}: precision {precision} recall {recall}"
        );
        assert!(iou >= 0.98, "{merge:?}: re-IoU {iou}");
    }
}

#[test]
fn planes_from_the_pointmap_alone_find_the_visible_planes() {
    use roomlayout::model::DetectorSource;
    let options = SynthOptions {
        width: 640,
        height: 360,
        focal_px: 381.0,
        ..SynthOptions::default()
    };
    let (mut found, mut visible) = (0, 0);
    for index in 0..20 {
        let room = generate_scene(12, index, &options)
            .unwrap()
            .to_room_input()
            .unwrap();
        let run_options = RunOptions {
            oracle: OracleOptions::exact(1),
            detector: DetectorSource::PlanesFromPointmap,
            poses: PoseSource::GroundTruth,
            merge: MergeMethod::Greedy,
            ..RunOptions::default()
        };
        let output = run(&room, &run_options, &|_, _| {}, &AtomicBool::new(false)).unwrap();
        // One room is never split into several (layout::rooms).
        assert!(
            output.other_rooms.is_empty(),
            "{}: split into {:?}",
            room.name,
            output
                .rooms()
                .iter()
                .map(|r| r.0.to_vec())
                .collect::<Vec<_>>()
        );
        let metrics = evaluate_room(&room, &output, true).unwrap();
        found += metrics.true_positives.at(PlaneThreshold::HEADLINE);
        visible += metrics.gt_planes;
    }
    let recall = found as f64 / visible as f64;
    eprintln!("planes from pointmap: {found} of {visible} visible planes ({recall:.3})");
    assert!(recall >= 0.95, "recall {recall}");
}

/// On noisy pointmaps (the oracle's default noise: 1 % depth noise per pixel, pair
/// rotations and shifts), the windowed plane fits keep planes_from_pointmap usable.
#[test]
fn planes_from_noisy_pointmaps_are_mostly_right() {
    use roomlayout::model::DetectorSource;
    let options = SynthOptions {
        width: 640,
        height: 360,
        focal_px: 381.0,
        ..SynthOptions::default()
    };
    let (mut found, mut visible, mut predicted) = (0, 0, 0);
    for index in 0..8 {
        let room = generate_scene(14, index, &options)
            .unwrap()
            .to_room_input()
            .unwrap();
        let run_options = RunOptions {
            oracle: OracleOptions::with(NoiseProfile::Easy, 1.0, 1),
            detector: DetectorSource::PlanesFromPointmap,
            poses: PoseSource::GroundTruth,
            ..RunOptions::default()
        };
        let output = run(&room, &run_options, &|_, _| {}, &AtomicBool::new(false)).unwrap();
        // One room is never split into several (layout::rooms).
        assert!(
            output.other_rooms.is_empty(),
            "{}: split into {:?}",
            room.name,
            output
                .rooms()
                .iter()
                .map(|r| r.0.to_vec())
                .collect::<Vec<_>>()
        );
        let metrics = evaluate_room(&room, &output, true).unwrap();
        found += metrics.true_positives.at(PlaneThreshold::HEADLINE);
        visible += metrics.gt_planes;
        predicted += metrics.predicted_planes;
    }
    let (precision, recall) = (
        found as f64 / predicted as f64,
        found as f64 / visible as f64,
    );
    eprintln!("noisy pointmaps: precision {precision:.3}, recall {recall:.3}");
    assert!(
        precision >= 0.7 && recall >= 0.8,
        "precision {precision}, recall {recall}"
    );
}

/// A flat of three rooms, photographed room by room and run as one capture: the photos are
/// grouped into the three rooms they were taken in, each room gets its own layout, and
/// each layout scores against its own room's ground truth (the target: P/R at
/// 10°/0.15 m ≥ 0.95 with the oracle at its default noise). The flat is written in the
/// Structured3D format, read back whole from its scene folder, and its `layout.json` lists
/// the three rooms.
#[test]
fn a_three_room_flat_gives_three_layouts_each_right_against_its_own_room() {
    use roomlayout::eval::evaluate_rooms;
    use roomlayout::synth::{Shape, generate_flat};
    let options = SynthOptions {
        views: 6..=8,
        width: 640,
        height: 360,
        focal_px: 381.0,
        shapes: vec![Shape::Rectangle],
        ..SynthOptions::default()
    };
    let flat = generate_flat(0, 0, &options, 3).unwrap();
    let dir = tempfile::tempdir().unwrap();
    flat.write(dir.path()).unwrap();
    let room =
        roomlayout::io::structured3d::read_single_room(&dir.path().join("scene_00000")).unwrap();
    let truth = room.ground_truth.as_ref().unwrap();
    assert_eq!(truth.rooms.len(), 3);
    let expected_views: usize = flat.rooms.iter().map(|r| r.views.len()).sum();
    assert_eq!(room.views.len(), expected_views);
    let output = run(
        &room,
        &RunOptions::default(),
        &|_, _| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    // The grouping is the ground truth's, room by room.
    let room_of_view = room.truth_room_of_views();
    let rooms = output.rooms();
    assert_eq!(
        rooms.len(),
        3,
        "rooms found: {:?}",
        rooms.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    for (views, _, layout) in &rooms {
        let first = room_of_view[views[0]];
        assert!(
            views.iter().all(|&v| room_of_view[v] == first),
            "{views:?} mixes rooms"
        );
        let taken_there = room_of_view.iter().filter(|&&r| r == first).count();
        assert_eq!(
            views.len(),
            taken_there,
            "{views:?} misses photos of its room"
        );
        assert_eq!(layout.counts().1, 1, "one floor per room");
    }
    for score in evaluate_rooms(&room, &output, false).unwrap() {
        let tp = score.score.true_positives.at(PlaneThreshold::HEADLINE) as f64;
        let precision = tp / score.score.predicted_planes.max(1) as f64;
        let recall = tp / score.score.gt_planes.max(1) as f64;
        eprintln!(
            "room {}: {:?}, P {precision:.3} R {recall:.3}",
            score.truth_room, score.score
        );
        assert!(
            score.run_room.is_some(),
            "room {} not found",
            score.truth_room
        );
        assert!(
            precision >= 0.95 && recall >= 0.95,
            "room {}: P {precision} R {recall}",
            score.truth_room
        );
    }
    // layout.json lists every room with its cameras.
    let out = tempfile::tempdir().unwrap();
    let listed: Vec<(&[usize], &roomlayout::model::Layout)> =
        rooms.iter().map(|(v, _, l)| (*v, *l)).collect();
    roomlayout::io::export::write_layout(
        out.path(),
        &output.layout,
        &room,
        &output.scene,
        &[],
        Some((&listed, 0)),
    )
    .unwrap();
    let file = roomlayout::io::export::read_layout_file(&out.path().join("layout.json")).unwrap();
    assert_eq!(file.rooms.len(), 3);
    for (record, (views, _, layout)) in file.rooms.iter().zip(&rooms) {
        let names: Vec<&str> = views.iter().map(|&v| room.views[v].name.as_str()).collect();
        assert_eq!(record.cameras, names);
        assert_eq!(record.planes.len(), layout.planes.len());
    }
    assert_eq!(
        file.rooms[0].planes, file.planes,
        "room 1 is the file's own layout"
    );
}

/// Sixty photos of one room at the oracle's default noise with its mask detector: the
/// detector's invented and mislabelled regions, which so many photos have many of, make
/// walls that one photo of the many looking at their place saw; the merge leaves them out
/// and says so, and the room's walls all come back. (The box detector's invented boxes
/// mostly find no plane of their own on the pointmap, so they rarely make such walls.)
#[test]
fn walls_few_of_many_photos_saw_are_left_out() {
    use roomlayout::synth::Shape;
    let options = SynthOptions {
        views: 60..=60,
        width: 320,
        height: 180,
        focal_px: 190.0,
        shapes: vec![Shape::Rectangle, Shape::L],
        ..SynthOptions::default()
    };
    let room = generate_scene(2, 0, &options)
        .unwrap()
        .to_room_input()
        .unwrap();
    let options = RunOptions {
        detector: roomlayout::model::DetectorSource::OracleMasks,
        ..RunOptions::default()
    };
    let output = run(&room, &options, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let unseen = &output.clusters.unseen;
    assert!(!unseen.is_empty(), "no wall was left out");
    for wall in unseen {
        assert!(
            wall.behind_walls || (wall.seen_by as f64) < 0.1 * wall.looked_at_by as f64,
            "{wall:?}"
        );
        assert!(
            wall.regions
                .iter()
                .all(|r| output.clusters.segments.iter().all(|s| s.region != *r)),
            "{wall:?} is still in the clusters"
        );
    }
    let metrics = evaluate_room(&room, &output, false).unwrap();
    let precision = metrics.true_positives.at(PlaneThreshold::HEADLINE) as f64
        / metrics.predicted_planes as f64;
    let recall =
        metrics.true_positives.at(PlaneThreshold::HEADLINE) as f64 / metrics.gt_planes as f64;
    eprintln!("left out {unseen:?}; precision {precision:.3} recall {recall:.3}");
    assert!(
        precision >= 0.95 && recall >= 0.95,
        "precision {precision} recall {recall}"
    );
}
