//! The whole pipeline with the oracle backend on synthetic rooms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::sync::atomic::AtomicBool;

use roomlayout::eval::evaluate_room;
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
            let metrics = evaluate_room(&room, &output, true).unwrap();
            eprintln!(
                "{merge:?} {}: gt {} pred {} tp {:?} views {:?}",
                room.name,
                metrics.gt_planes,
                metrics.predicted_planes,
                metrics.true_positives,
                metrics.views
            );
            tp += metrics.true_positives[1];
            pred += metrics.predicted_planes;
            gt += metrics.gt_planes;
            ious.extend(metrics.views.iter().map(|v| v[0]));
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
        let metrics = evaluate_room(&room, &output, true).unwrap();
        found += metrics.true_positives[1];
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
        let metrics = evaluate_room(&room, &output, true).unwrap();
        found += metrics.true_positives[1];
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
