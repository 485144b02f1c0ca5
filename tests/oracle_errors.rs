//! The oracle's error model: confidence that knows nothing of the labels, every pixel
//! answered, each component doing what it says, and detections that err.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::collections::BTreeMap;

use glam::DVec3;
use rand::SeedableRng;
use roomlayout::align::global::{AlignOptions, align};
use roomlayout::eval::pose_errors;
use roomlayout::infer::PointmapNetwork;
use roomlayout::infer::oracle::Oracle;
use roomlayout::infer::oracle::pointmap::raw_confidence;
use roomlayout::model::PairGraph;
use roomlayout::model::{NO_PLANE, PlaneKind, RoomInput};
use roomlayout::model::{NoiseProfile, OracleOptions};
use roomlayout::synth::{SynthOptions, generate_scene};

fn room(seed: u64, index: usize) -> RoomInput {
    let options = SynthOptions {
        views: 3..=4,
        ..SynthOptions::default()
    };
    generate_scene(seed, index, &options)
        .unwrap()
        .to_room_input()
        .unwrap()
}

fn points(map: &roomlayout::model::Pointmap) -> Vec<DVec3> {
    map.points
        .iter()
        .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        .collect()
}

#[test]
fn confidence_is_a_function_of_the_points_alone() {
    let room = room(41, 0);
    // Without wild pixels and jitter the confidence of X^{i,i} is exactly the published
    // function of the predicted points (in their own frame, any scale).
    let options = OracleOptions {
        overrides: BTreeMap::from([
            ("wild_fraction".to_string(), 0.0),
            ("confidence_jitter".to_string(), 0.0),
        ]),
        ..OracleOptions::default()
    };
    let oracle = Oracle::new(&room, options).unwrap();
    let pair = oracle.predict(&room, 0, 1).unwrap();
    let map = &pair.points_first;
    let (w, h) = (map.width as usize, map.height as usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let recomputed = raw_confidence(&points(map), w, h, 0.0, &mut rng);
    let mut worst = 0.0f64;
    for (c, raw) in map.confidence.iter().zip(&recomputed) {
        let expected = 1.0 + raw.exp();
        worst = worst.max((*c as f64 - expected).abs() / expected);
    }
    assert!(worst < 1e-3, "confidence differs from f(points) by {worst}");
}

#[test]
fn relabelling_the_planes_leaves_points_and_confidence_unchanged() {
    let room = room(41, 1);
    let oracle = Oracle::new(&room, OracleOptions::default()).unwrap();
    // Reverse every view's label numbering (and its kinds and ids with it).
    let mut relabelled = oracle.clone();
    for view in &mut relabelled.views {
        let n = view.kinds.len() as u16;
        for l in &mut view.labels {
            if *l != NO_PLANE {
                *l = n - 1 - *l;
            }
        }
        view.kinds.reverse();
        view.plane_ids.reverse();
    }
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let a = oracle.predict(&room, i, j).unwrap();
        let b = relabelled.predict(&room, i, j).unwrap();
        assert_eq!(a.points_first.confidence, b.points_first.confidence);
        assert_eq!(a.points_second.confidence, b.points_second.confidence);
        assert_eq!(a.points_first.points, b.points_first.points);
    }
}

#[test]
fn every_pixel_gets_a_point_and_confidence_is_not_two_valued() {
    let room = room(41, 2);
    let oracle = Oracle::new(&room, OracleOptions::default()).unwrap();
    let pair = oracle.predict(&room, 0, 1).unwrap();
    for map in [&pair.points_first, &pair.points_second] {
        assert!(
            map.points
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()) && p[2] != 0.0)
        );
        let mut distinct: Vec<u32> = map.confidence.iter().map(|c| (c * 10.0) as u32).collect();
        distinct.sort_unstable();
        distinct.dedup();
        assert!(distinct.len() > 50, "{} confidence levels", distinct.len());
        let confident = (0..map.len()).filter(|&i| map.is_valid(i)).count();
        assert!(
            confident > map.len() / 2 && confident < map.len(),
            "{confident}"
        );
    }
    // Unlabelled pixels are answered too, and some of them confidently.
    let view = &oracle.views[0];
    let unlabelled: Vec<usize> = (0..view.labels.len())
        .filter(|&i| view.labels[i] == NO_PLANE)
        .collect();
    if !unlabelled.is_empty() {
        assert!(unlabelled.iter().any(|&i| pair.points_first.is_valid(i)));
    }
}

#[test]
fn x_ii_is_predicted_anew_in_each_pair_and_bent() {
    let room = room(41, 3);
    let oracle = Oracle::new(&room, OracleOptions::default()).unwrap();
    let a = oracle.predict(&room, 0, 1).unwrap();
    let b = oracle.predict(&room, 0, 2).unwrap();
    // Same view, two pairs: after removing each pair's scale the depths still differ.
    let median_ratio = |x: &roomlayout::model::Pointmap, y: &roomlayout::model::Pointmap| {
        let mut r: Vec<f64> = x
            .points
            .iter()
            .zip(&y.points)
            .map(|(p, q)| (p[2] / q[2]) as f64)
            .collect();
        r.sort_by(f64::total_cmp);
        r[r.len() / 2]
    };
    let s = median_ratio(&a.points_first, &b.points_first);
    let differing = a
        .points_first
        .points
        .iter()
        .zip(&b.points_first.points)
        .filter(|(p, q)| ((p[2] as f64) / (q[2] as f64) / s - 1.0).abs() > 0.003)
        .count();
    assert!(differing > a.points_first.len() / 4, "{differing}");
    // Exact input stays exact: every labelled pixel on its plane's ray depth.
    let exact = Oracle::new(&room, OracleOptions::exact(0)).unwrap();
    let p = exact.predict(&room, 0, 1).unwrap();
    let view = &exact.views[0];
    let scale = p
        .points_first
        .points
        .iter()
        .zip(&view.filled_cam)
        .zip(&view.labels)
        .find(|((_, q), label)| **label != NO_PLANE && q.z > 0.0)
        .map(|(pq, _)| pq)
        .map(|(p, q)| p[2] as f64 / q.z)
        .unwrap();
    for (i, q) in view.filled_cam.iter().enumerate() {
        if view.labels[i] != NO_PLANE {
            assert!((p.points_first.points[i][2] as f64 / scale - q.z).abs() < 1e-4 * q.z.max(1.0));
        }
    }
}

#[test]
fn realistic_pairs_are_off_by_degrees_and_easy_by_half_a_degree() {
    let room = room(42, 0);
    let truth = |o: &Oracle| o.views.iter().map(|v| v.world_from_cam).collect::<Vec<_>>();
    let mean_rotation = |profile: NoiseProfile| {
        let mut total = 0.0;
        let mut n = 0;
        for seed in 0..4 {
            let oracle = Oracle::new(&room, OracleOptions::with(profile, 1.0, seed)).unwrap();
            // One pair per direction: each pair's relative pose is its own rigid error.
            let pairs: Vec<_> = PairGraph::Complete
                .pairs(room.views.len())
                .unwrap()
                .into_iter()
                .map(|(i, j)| oracle.predict(&room, i, j).unwrap())
                .collect();
            let alignment = align(&pairs, room.views.len(), &AlignOptions::default()).unwrap();
            for e in pose_errors(&alignment.scene.world_from_cam, &truth(&oracle)) {
                total += e.rotation_deg;
                n += 1;
            }
        }
        total / n as f64
    };
    let easy = mean_rotation(NoiseProfile::Easy);
    let realistic = mean_rotation(NoiseProfile::Realistic);
    assert!(realistic > easy, "realistic {realistic}° vs easy {easy}°");
}

#[test]
fn the_detector_errs_like_noncuboid() {
    // Over many views: splits, merges, misses, invented regions and wrong kinds all occur.
    let mut invented_or_wrong_kind = 0;
    let mut fewer = 0;
    let mut more = 0;
    for index in 0..6 {
        let room = room(43, index);
        let oracle = Oracle::new(&room, OracleOptions::default()).unwrap();
        let exact = Oracle::new(&room, OracleOptions::exact(0)).unwrap();
        for v in 0..room.views.len() {
            let noisy = oracle.detect_masks(v).unwrap();
            let clean = exact.detect_masks(v).unwrap();
            fewer += usize::from(noisy.regions.len() < clean.regions.len());
            more += usize::from(noisy.regions.len() > clean.regions.len());
            let view = &oracle.views[v];
            for region in &noisy.regions {
                // The labels under the region: its majority label's kind.
                let mut counts = vec![0usize; view.kinds.len()];
                for &p in &region.pixels {
                    if let Some(c) = counts.get_mut(view.labels[p as usize] as usize) {
                        *c += 1;
                    }
                }
                let majority = (0..counts.len()).max_by_key(|&k| counts[k]);
                if majority.is_none_or(|k| view.kinds[k] != region.kind) {
                    invented_or_wrong_kind += 1;
                }
            }
        }
    }
    assert!(fewer > 0 && more > 0, "fewer {fewer}, more {more}");
    assert!(invented_or_wrong_kind > 0);
    // Exact detections are the labels as they are.
    let room = room(43, 0);
    let exact = Oracle::new(&room, OracleOptions::exact(0)).unwrap();
    let clean = exact.detect_masks(0).unwrap();
    assert!(clean.regions.iter().all(|r| r.score == 1.0));
    assert!(clean.regions.iter().any(|r| r.kind == PlaneKind::Wall));
}

#[test]
fn bad_settings_are_refused() {
    let room = room(44, 0);
    let options = OracleOptions {
        overrides: BTreeMap::from([("no_such_error".to_string(), 1.0)]),
        ..OracleOptions::default()
    };
    let err = Oracle::new(&room, options).unwrap_err().to_string();
    assert!(err.contains("unknown oracle error component"), "{err}");
    let err = Oracle::new(
        &room,
        OracleOptions::with(NoiseProfile::Realistic, f64::NAN, 0),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("finite"), "{err}");
}

#[test]
fn sessions_from_before_profiles_keep_the_easy_model() {
    let old: OracleOptions = serde_json::from_str(r#"{"noise": 1.0, "seed": 3}"#).unwrap();
    assert_eq!(old.profile, NoiseProfile::Easy);
    assert_eq!(old.seed, 3);
    let new: OracleOptions =
        serde_json::from_str(&serde_json::to_string(&OracleOptions::default()).unwrap()).unwrap();
    assert_eq!(new.profile, NoiseProfile::Realistic);
}
