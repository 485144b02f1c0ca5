//! Global alignment on pair pointmaps from synthetic rooms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use roomlayout::align::global::{AlignOptions, align};
use roomlayout::eval::{pose_accuracy, pose_errors};
use roomlayout::infer::PointmapNetwork;
use roomlayout::infer::oracle::Oracle;
use roomlayout::model::PairGraph;
use roomlayout::model::{NoiseProfile, OracleOptions};
use roomlayout::model::{PairPrediction, RoomInput};
use roomlayout::synth::{SynthOptions, generate_scene};

fn small_room(seed: u64, index: usize, views: std::ops::RangeInclusive<usize>) -> RoomInput {
    let options = SynthOptions {
        views,
        width: 640,
        height: 360,
        focal_px: 381.0,
        ..SynthOptions::default()
    };
    generate_scene(seed, index, &options)
        .unwrap()
        .to_room_input()
        .unwrap()
}

fn predict(room: &RoomInput, noise: f64, graph: PairGraph) -> (Oracle, Vec<PairPrediction>) {
    let oracle = Oracle::new(room, OracleOptions::with(NoiseProfile::Easy, noise, 5)).unwrap();
    let pairs = graph
        .pairs(room.views.len())
        .unwrap()
        .into_iter()
        .map(|(i, j)| oracle.predict(room, i, j).unwrap())
        .collect();
    (oracle, pairs)
}

/// Every relative pose within 0.1° (rotation) and 0.5° (translation direction) and every
/// focal length within 0.5 % of the oracle's cameras.
fn assert_exact_cameras(
    alignment: &roomlayout::align::global::Alignment,
    oracle: &Oracle,
    what: &str,
) {
    let truth: Vec<_> = oracle.views.iter().map(|v| v.world_from_cam).collect();
    for error in pose_errors(&alignment.scene.world_from_cam, &truth) {
        assert!(error.rotation_deg < 0.1, "{what}: {error:?}");
        assert!(error.translation_deg < 0.5, "{what}: {error:?}");
    }
    for (f, view) in alignment.focal_px.iter().zip(&oracle.views) {
        assert!(
            (f / view.intrinsics.fx - 1.0).abs() < 0.005,
            "{what}: focal {f} vs {}",
            view.intrinsics.fx
        );
    }
}

#[test]
fn exact_pairs_give_exact_relative_poses_and_focal() {
    for index in 0..4 {
        let room = small_room(31, index, 3..=5);
        let (oracle, pairs) = predict(&room, 0.0, PairGraph::Complete);
        let alignment = align(&pairs, room.views.len(), &AlignOptions::default()).unwrap();
        assert_exact_cameras(&alignment, &oracle, &format!("room {index}"));
        // The root camera is the world frame; the pair scales are normalised.
        let root = alignment
            .scene
            .world_from_cam
            .iter()
            .filter(|p| p.translation.length() < 1e-9)
            .count();
        assert!(root >= 1);
        let log_mean = alignment.pair_scales.iter().map(|s| s.ln()).sum::<f64>()
            / alignment.pair_scales.len() as f64;
        assert!(log_mean.abs() < 1e-9);
        assert!(alignment.final_loss < 1e-4, "loss {}", alignment.final_loss);
    }
}

#[test]
fn the_refinement_keeps_exact_pairs_exact_and_puts_every_point_on_its_ray() {
    let room = small_room(31, 1, 4..=4);
    let (oracle, pairs) = predict(&room, 0.0, PairGraph::Complete);
    let options = AlignOptions {
        refine_iterations: 60,
        points_on_rays: true,
        ..AlignOptions::default()
    };
    let alignment = align(&pairs, room.views.len(), &options).unwrap();
    assert_exact_cameras(&alignment, &oracle, "refined");
    // The refinement's loss smooths each distance by 1e-4 of the median depth (about 0.5 mm
    // here), so a perfect fit still reads about that much.
    assert!(alignment.final_loss < 3e-3, "loss {}", alignment.final_loss);
    // Each confident world point projects back onto its own pixel through its camera (to
    // 0.3 px at the corners, 300 px from the centre: the rays are the network's own
    // directions, which the refined focal length reproduces to about 0.1 %).
    let scene = &alignment.scene;
    for v in 0..room.views.len() {
        let (map, k) = (&scene.points_world[v], &scene.intrinsics[v]);
        let cam_from_world = scene.world_from_cam[v].inverse();
        let mut checked = 0;
        for i in (0..map.len()).step_by(97) {
            if !map.is_valid(i) {
                continue;
            }
            let p = map.points[i];
            let q = cam_from_world.transform_point(glam::DVec3::new(
                p[0] as f64,
                p[1] as f64,
                p[2] as f64,
            ));
            let (u, w) = (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy);
            let (x, y) = (
                (i as u32 % map.width) as f64 + 0.5,
                (i as u32 / map.width) as f64 + 0.5,
            );
            assert!(
                (u - x).abs() < 0.3 && (w - y).abs() < 0.3,
                "view {v} pixel {i}: ({u}, {w}) for ({x}, {y})"
            );
            checked += 1;
        }
        assert!(checked > 100, "view {v}: {checked} points checked");
    }
}

#[test]
fn default_noise_keeps_every_pair_within_15_degrees_over_20_rooms() {
    let mut errors = Vec::new();
    for index in 0..20 {
        let room = small_room(32, index, 2..=4);
        let (oracle, pairs) = predict(&room, 1.0, PairGraph::Complete);
        let alignment = align(&pairs, room.views.len(), &AlignOptions::default()).unwrap();
        let truth: Vec<_> = oracle.views.iter().map(|v| v.world_from_cam).collect();
        errors.extend(pose_errors(&alignment.scene.world_from_cam, &truth));
    }
    let (rra, rta, maa) = pose_accuracy(&errors);
    assert_eq!((rra, rta), (1.0, 1.0), "{errors:?}");
    assert!(maa > 0.9, "mAA@30 {maa}");
}

#[test]
fn sparse_graphs_align_too() {
    let room = small_room(33, 0, 5..=5);
    for graph in [
        PairGraph::SlidingWindow(1),
        PairGraph::SlidingWindow(2),
        PairGraph::OneReference(2),
    ] {
        let (oracle, pairs) = predict(&room, 0.0, graph);
        let alignment = align(&pairs, room.views.len(), &AlignOptions::default()).unwrap();
        let truth: Vec<_> = oracle.views.iter().map(|v| v.world_from_cam).collect();
        for error in pose_errors(&alignment.scene.world_from_cam, &truth) {
            assert!(
                error.rotation_deg < 0.1 && error.translation_deg < 0.5,
                "{graph:?}: {error:?}"
            );
        }
    }
    assert_eq!(
        PairGraph::parse("swin-2").unwrap().pairs(5).unwrap().len(),
        20
    );
    assert_eq!(
        PairGraph::parse("oneref").unwrap().pairs(5).unwrap().len(),
        8
    );
    assert_eq!(
        PairGraph::parse("complete")
            .unwrap()
            .pairs(4)
            .unwrap()
            .len(),
        12
    );
    assert!(PairGraph::parse("swin-0").is_err());
    assert!(
        PairGraph::parse("ring")
            .unwrap_err()
            .contains("expected auto, complete")
    );
    assert!(PairGraph::OneReference(9).pairs(3).is_err());
}

/// The pairs streamed into a store one at a time, as a run streams them: with everything
/// kept it is the same alignment as on the list; with one full-resolution pair per view
/// (a small budget) the cameras stay exact and the fused pointmaps come from the kept pairs.
#[test]
fn streamed_pairs_align_like_the_list_and_within_a_small_budget() {
    use roomlayout::align::global::align_sampled;
    use roomlayout::align::sampled::PairStore;
    let room = small_room(33, 1, 5..=5);
    let (oracle, pairs) = predict(&room, 0.0, PairGraph::Complete);
    let n = room.views.len();
    let size = (pairs[0].points_first.width, pairs[0].points_first.height);
    let stream = |budget: usize| {
        let mut store = PairStore::with_budget(n, pairs.len(), size, 4, budget);
        // In reverse, as parallel workers may deliver them.
        for (e, p) in pairs.iter().enumerate().rev() {
            store.add(e, p.clone()).unwrap();
        }
        store.into_stored().unwrap()
    };
    let listed = align(&pairs, n, &AlignOptions::default()).unwrap();
    let everything = stream(usize::MAX);
    assert_eq!(everything.full.len(), pairs.len());
    let full: Vec<_> = everything
        .full_index
        .iter()
        .copied()
        .zip(&everything.full)
        .collect();
    let streamed = align_sampled(
        &everything.sampled,
        &full,
        &AlignOptions::default(),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(streamed.scene.world_from_cam, listed.scene.world_from_cam);
    assert_eq!(streamed.scene.points_world, listed.scene.points_world);
    assert_eq!(streamed.pair_scales, listed.pair_scales);
    let pair_bytes = 2 * size.0 as usize * size.1 as usize * 16;
    let small = stream(n * pair_bytes);
    assert_eq!(small.full.len(), n, "one led pair per view");
    assert!((0..n).all(|v| small.full.iter().any(|p| p.first == v)));
    let full: Vec<_> = small.full_index.iter().copied().zip(&small.full).collect();
    let budgeted = align_sampled(
        &small.sampled,
        &full,
        &AlignOptions::default(),
        &Default::default(),
    )
    .unwrap();
    assert_exact_cameras(&budgeted, &oracle, "one full-resolution pair per view");
    assert_eq!(budgeted.pair_scales.len(), pairs.len());
}

/// A view that keeps one of its led pairs at full resolution takes its focal length from
/// all of them (on their samples): the kept pair alone, 10 % off, would give a focal 10 %
/// off; the other three are exact.
#[test]
fn the_focal_of_a_budgeted_view_comes_from_all_its_pairs() {
    use roomlayout::align::global::align_sampled;
    use roomlayout::align::sampled::PairStore;
    let room = small_room(35, 0, 5..=5);
    let (oracle, mut pairs) = predict(&room, 0.0, PairGraph::Complete);
    let n = room.views.len();
    let size = (pairs[0].points_first.width, pairs[0].points_first.height);
    // Each view's first led pair: the most confident (so the one kept), its own-frame
    // points pulled towards the optical axis as a 10 % longer focal length would.
    for v in 0..n {
        let e = pairs.iter().position(|p| p.first == v).unwrap();
        let own = &mut pairs[e].points_first;
        for (p, c) in own.points.iter_mut().zip(own.confidence.iter_mut()) {
            p[0] /= 1.1;
            p[1] /= 1.1;
            *c *= 1.5;
        }
    }
    let pair_bytes = 2 * size.0 as usize * size.1 as usize * 16;
    let mut store = PairStore::with_budget(n, pairs.len(), size, 4, n * pair_bytes);
    for (e, p) in pairs.iter().enumerate() {
        store.add(e, p.clone()).unwrap();
    }
    let stored = store.into_stored().unwrap();
    assert_eq!(stored.full.len(), n, "one led pair per view");
    for v in 0..n {
        let kept = stored.full.iter().find(|p| p.first == v).unwrap();
        assert_eq!(
            kept.points_first,
            pairs[pairs.iter().position(|p| p.first == v).unwrap()].points_first
        );
    }
    let full: Vec<_> = stored
        .full_index
        .iter()
        .copied()
        .zip(&stored.full)
        .collect();
    let options = AlignOptions {
        refine_iterations: 0,
        ..AlignOptions::default()
    };
    let alignment = align_sampled(&stored.sampled, &full, &options, &Default::default()).unwrap();
    for (v, (f, view)) in alignment.focal_px.iter().zip(&oracle.views).enumerate() {
        let error = f / view.intrinsics.fx - 1.0;
        assert!(
            error.abs() < 0.04,
            "view {v}: focal {f} vs {} ({:+.1} %)",
            view.intrinsics.fx,
            100.0 * error
        );
    }
}

#[test]
fn bad_input_is_explained() {
    let room = small_room(34, 0, 4..=4);
    let (_, pairs) = predict(&room, 0.0, PairGraph::Complete);
    let options = AlignOptions::default();
    let message =
        |pairs: &[PairPrediction], n: usize| align(pairs, n, &options).unwrap_err().to_string();
    // Mismatched shapes.
    let mut bad = pairs.clone();
    bad[3].points_second.width = 10;
    bad[3].points_second.height = bad[3].points_second.points.len() as u32 / 10;
    assert!(
        message(&bad, 4).contains("but view"),
        "{}",
        message(&bad, 4)
    );
    // A disconnected graph: {0, 1} and {2, 3}.
    let split: Vec<_> = pairs
        .iter()
        .filter(|p| (p.first < 2) == (p.second < 2))
        .cloned()
        .collect();
    assert!(
        message(&split, 4).contains("not connected"),
        "{}",
        message(&split, 4)
    );
    // A view in no pair.
    let without_3: Vec<_> = pairs
        .iter()
        .filter(|p| p.first != 3 && p.second != 3)
        .cloned()
        .collect();
    assert!(message(&without_3, 4).contains("view 3 is in no pair"));
    // A view that is never first.
    let never_first: Vec<_> = pairs.iter().filter(|p| p.first != 2).cloned().collect();
    assert!(message(&never_first, 4).contains("never the first view"));
    // NaN or infinite values.
    let mut nan = pairs.clone();
    nan[0].points_first.points[100][1] = f32::INFINITY;
    assert!(message(&nan, 4).contains("NaN or infinite"));
    // All-zero (DUSt3R: 1 = none) confidence.
    let mut unsure = pairs.clone();
    unsure[2]
        .points_second
        .confidence
        .iter_mut()
        .for_each(|c| *c = 0.0);
    assert!(message(&unsure, 4).contains("no pixel with confidence above 3"));
    // Too few views.
    assert!(message(&pairs[..1], 1).contains("at least 2 views"));
}
