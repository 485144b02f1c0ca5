//! Hand-built rooms and cameras through the whole pipeline (oracle, noise 0, GT poses).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::collections::BTreeSet;
use std::sync::atomic::AtomicBool;

use glam::{DVec2, DVec3};
use roomlayout::eval::{PlaneThreshold, RoomMetrics, evaluate_room};
use roomlayout::geom::{Intrinsics, Pose};
use roomlayout::model::OracleOptions;
use roomlayout::model::{MergeMethod, Orientation, PlaneKind, RoomInput};
use roomlayout::model::{PoseSource, RunOptions};
use roomlayout::pipeline::{RunOutput, run};
use roomlayout::synth::{RoomGeometry, SceneParts, Shape, build_scene, camera_looking_at};

/// A camera: (eye, target), footprint frame, metres.
type Camera = ((f64, f64, f64), (f64, f64, f64));

fn room(footprint: &[(f64, f64)], height: f64, cameras: &[Camera]) -> RoomInput {
    let mut geometry = RoomGeometry::new(
        footprint.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        height,
    );
    geometry.lights.push(DVec3::new(
        footprint[0].0 + 1.0,
        footprint[0].1 + 1.0,
        height - 0.3,
    ));
    let local_from_cams = cameras
        .iter()
        .map(|&(e, t)| camera_looking_at(DVec3::new(e.0, e.1, e.2), DVec3::new(t.0, t.1, t.2), 0.0))
        .collect();
    build_scene(SceneParts {
        scene_name: "scene_90000".into(),
        room_id: 1,
        room_type: "test room".into(),
        shape: Shape::Rectangle,
        geometry,
        world_from_local: Pose::new(
            glam::DMat3::from_rotation_z(0.3),
            DVec3::new(0.5, -1.0, 0.0),
        ),
        local_from_cams,
        intrinsics: Intrinsics::centred(640, 360, 381.0, 381.0).unwrap(),
        image_seed: 1,
    })
    .unwrap()
    .to_room_input()
    .unwrap()
}

fn reconstruct(room: &RoomInput, merge: MergeMethod) -> (RunOutput, RoomMetrics) {
    let options = RunOptions {
        oracle: OracleOptions::exact(0),
        poses: PoseSource::GroundTruth,
        merge,
        ..RunOptions::default()
    };
    let output = run(room, &options, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let metrics = evaluate_room(room, &output, true).unwrap();
    (output, metrics)
}

fn assert_exact(metrics: &RoomMetrics) {
    assert_eq!(
        metrics.true_positives.at(PlaneThreshold::Deg5M010),
        metrics.gt_planes,
        "{metrics:?}"
    );
    assert_eq!(metrics.predicted_planes, metrics.gt_planes, "{metrics:?}");
}

const BOTH: [MergeMethod; 2] = [MergeMethod::Greedy, MergeMethod::Global];

#[test]
fn rectangular_room_from_two_views_has_four_walls() {
    let room = room(
        &[(0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)],
        2.8,
        &[
            ((1.0, 1.0, 1.5), (4.5, 3.5, 1.2)),
            ((4.0, 3.0, 1.5), (0.5, 0.5, 1.2)),
        ],
    );
    for merge in BOTH {
        let (output, metrics) = reconstruct(&room, merge);
        assert_eq!(output.layout.counts(), (4, 1, 1), "{merge:?}");
        assert_exact(&metrics);
        // A closed loop: 4 corners, each joining two walls, so 4 vertical lines + 8 edges.
        assert_eq!(output.layout.lines.len(), 12, "{merge:?}");
        assert_eq!(output.layout.junctions.len(), 8);
        assert!(output.layout.junctions.iter().all(|j| j.planes.len() == 3));
    }
}

#[test]
fn l_shaped_room_has_six_walls() {
    let room = room(
        &[
            (0.0, 0.0),
            (6.0, 0.0),
            (6.0, 3.0),
            (3.0, 3.0),
            (3.0, 5.5),
            (0.0, 5.5),
        ],
        2.7,
        &[
            ((1.0, 0.8, 1.5), (5.8, 2.8, 1.3)),
            ((5.2, 2.2, 1.5), (0.3, 0.3, 1.2)),
            ((1.5, 4.8, 1.5), (2.0, 0.2, 1.2)),
            ((2.2, 1.2, 1.6), (1.0, 5.4, 1.4)),
        ],
    );
    for merge in BOTH {
        let (output, metrics) = reconstruct(&room, merge);
        assert_eq!(metrics.gt_planes, 8, "the cameras see every wall");
        assert_eq!(output.layout.counts(), (6, 1, 1), "{merge:?}");
        assert_exact(&metrics);
        // The walls form one closed loop around the room.
        let polygon = &output.layout.planes[0].polygon;
        assert_eq!(polygon.len(), 6, "floor outline {polygon:?}");
    }
}

#[test]
fn parallel_walls_at_different_depths_stay_apart() {
    // The far side steps back by 0.35 m halfway: two parallel walls 0.35 m apart.
    let room = room(
        &[
            (0.0, 0.0),
            (5.0, 0.0),
            (5.0, 3.0),
            (2.5, 3.0),
            (2.5, 3.35),
            (0.0, 3.35),
        ],
        2.6,
        &[
            ((2.5, 0.6, 1.5), (2.5, 3.2, 1.3)),
            ((4.2, 0.5, 1.5), (0.5, 3.0, 1.2)),
        ],
    );
    for merge in BOTH {
        let (output, metrics) = reconstruct(&room, merge);
        assert_exact(&metrics);
        let gt = room.ground_truth.as_ref().unwrap();
        let far: Vec<f64> = output
            .layout
            .planes
            .iter()
            .filter(|p| p.kind == PlaneKind::Wall)
            .filter(|p| {
                // Walls whose normal is that of the far side (world frame).
                let far_normal = gt.planes.iter().find(|g| g.id == 4).unwrap().plane.normal;
                p.plane.normal.dot(far_normal) > 0.99
            })
            .map(|p| p.plane.offset)
            .collect();
        assert_eq!(far.len(), 2, "{merge:?}: {far:?}");
        assert!((far[0] - far[1]).abs() > 0.3, "{far:?}");
    }
}

#[test]
fn a_wall_seen_in_three_views_is_one_cluster() {
    let room = room(
        &[(0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)],
        2.8,
        &[
            ((1.0, 1.0, 1.5), (2.0, 4.0, 1.4)),
            ((3.0, 0.8, 1.5), (3.0, 4.0, 1.4)),
            ((5.0, 1.0, 1.5), (4.0, 4.0, 1.4)),
        ],
    );
    let gt_far = room
        .ground_truth
        .as_ref()
        .unwrap()
        .planes
        .iter()
        .find(|p| p.id == 4)
        .unwrap()
        .plane;
    for merge in BOTH {
        let (output, metrics) = reconstruct(&room, merge);
        assert_exact(&metrics);
        let wall = output
            .layout
            .planes
            .iter()
            .find(|p| p.kind == PlaneKind::Wall && p.plane.normal.dot(gt_far.normal) > 0.999)
            .unwrap();
        let views: BTreeSet<usize> = wall.members.iter().map(|m| m.view).collect();
        assert_eq!(views, BTreeSet::from([0, 1, 2]), "{merge:?}");
        assert!((wall.plane.offset - gt_far.offset).abs() < 1e-3);
    }
}

#[test]
fn views_without_floor() {
    let footprint = [(0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)];
    // Pitched up by ~34°: the 25° half field of view leaves the floor out.
    let up_a = ((1.0, 1.0, 1.2), (4.0, 3.0, 3.6));
    let up_b = ((4.0, 3.0, 1.2), (1.0, 1.0, 3.6));
    let level = ((4.0, 3.0, 1.5), (0.5, 0.5, 1.2));
    // One view without floor: the other view's floor is used.
    let mixed = room(&footprint, 2.8, &[up_a, level]);
    let (output, metrics) = reconstruct(&mixed, MergeMethod::Greedy);
    assert!(
        output.detections[0]
            .regions
            .iter()
            .all(|r| r.kind != PlaneKind::Floor)
    );
    assert_eq!(output.layout.counts().1, 1);
    assert_exact(&metrics);
    // No view sees the floor: no floor plane; walls reach down to their lowest points.
    let none = room(&footprint, 2.8, &[up_a, up_b]);
    let (output, metrics) = reconstruct(&none, MergeMethod::Greedy);
    assert!(output.clusters.floor.is_none());
    let (walls, floors, ceilings) = output.layout.counts();
    assert_eq!((floors, ceilings), (0, 1));
    assert!(walls >= 2);
    assert_exact(&metrics);
    let floor_y = output.layout.floor_y.unwrap();
    assert!(
        floor_y > 0.0 && floor_y < 1.5,
        "lowest wall point {floor_y}"
    );
}

#[test]
fn a_non_manhattan_wall_keeps_its_own_orientation() {
    // A rectangle with one corner cut at about 37°.
    let room = room(
        &[(0.0, 0.0), (5.0, 0.0), (5.0, 2.5), (3.0, 4.0), (0.0, 4.0)],
        2.7,
        &[
            ((1.0, 1.0, 1.5), (4.6, 3.4, 1.3)),
            ((3.5, 2.8, 1.5), (0.4, 0.4, 1.2)),
            ((2.5, 0.7, 1.5), (4.5, 3.6, 1.3)),
        ],
    );
    for merge in BOTH {
        let (output, metrics) = reconstruct(&room, merge);
        assert_eq!(metrics.gt_planes, 7);
        assert_exact(&metrics);
        assert_eq!(output.layout.counts(), (5, 1, 1), "{merge:?}");
        let oblique = output
            .clusters
            .segments
            .iter()
            .filter(|s| matches!(s.orientation, Orientation::Oblique(_)))
            .count();
        assert!(
            oblique >= 1,
            "{merge:?}: the diagonal wall is in an oblique class"
        );
        assert_eq!(output.clusters.oblique_directions.len(), 1);
        let d = output.clusters.oblique_directions[0];
        let angle = d.y.atan2(d.x).to_degrees().rem_euclid(180.0);
        let folded = angle.rem_euclid(90.0);
        assert!(folded > 20.0 && folded < 70.0, "oblique direction {angle}°");
    }
}
