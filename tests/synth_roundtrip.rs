//! Synthetic rooms written in the Structured3D format and read back.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

mod common;

use roomlayout::io::structured3d::{find_rooms, inspect, read_room};
use roomlayout::model::PlaneKind;
use roomlayout::synth::{Shape, SynthOptions, demo_room, generate_scene};

/// The plane depth the reader re-renders from `layout.json` equals the generator's own
/// ray-cast plane depth within 1 mm on more than 99.9 % of the pixels.
#[test]
fn plane_depth_from_layout_json_matches_ray_cast_depth() {
    let dir = tempfile::tempdir().unwrap();
    let options = SynthOptions::default();
    let scenes: Vec<_> = (0..3)
        .map(|i| generate_scene(1, i, &options).unwrap())
        .collect();
    for scene in &scenes {
        scene.write(dir.path()).unwrap();
    }
    let rooms = find_rooms(dir.path()).unwrap();
    assert_eq!(rooms.len(), 3);
    for (location, scene) in rooms.iter().zip(&scenes) {
        let room = read_room(location).unwrap();
        assert_eq!(room.views.len(), scene.views.len());
        for (view, truth) in room.views.iter().zip(&scene.truth) {
            let gt = view.ground_truth.as_ref().unwrap();
            let pixels = truth.layout_depth.depth_m.len();
            let mut within_1mm = 0usize;
            let mut same_plane = 0usize;
            for i in 0..pixels {
                let read = gt.plane_depth.depth_m[i];
                let cast = truth.layout_depth.depth_m[i];
                if read > 0.0 && (read - cast).abs() < 1e-3 {
                    within_1mm += 1;
                }
                let label = gt.labels.labels[i];
                if gt.planes.get(label as usize).and_then(|p| p.id)
                    == Some(truth.layout_plane_id[i])
                {
                    same_plane += 1;
                }
            }
            let fraction = within_1mm as f64 / pixels as f64;
            assert!(
                fraction > 0.999,
                "{} view {}: only {:.4} % of pixels within 1 mm",
                room.name,
                view.name,
                100.0 * fraction
            );
            assert!(
                same_plane as f64 > 0.999 * pixels as f64,
                "{} view {}",
                room.name,
                view.name
            );
            // The sensor depth is never behind the layout but in a door's or window's
            // reveal (a part of the photo, a window's 0.20 m behind its wall's face).
            let depth = view.sensor_depth.as_ref().unwrap();
            let behind: Vec<f32> = (0..pixels)
                .step_by(97)
                .map(|i| depth.depth_m[i] - truth.layout_depth.depth_m[i])
                .filter(|&excess| excess > 0.0006)
                .collect();
            assert!(
                behind.len() * 97 < pixels / 3,
                "{} sampled pixels behind",
                behind.len()
            );
            assert!(behind.iter().all(|&e| e < 1.0), "{behind:?}");
        }
        // Every view sees several planes, and its pose puts the camera inside the room.
        let room_gt = room.ground_truth.as_ref().unwrap();
        for view in &room.views {
            let gt = view.ground_truth.as_ref().unwrap();
            let seen = gt
                .labels
                .counts(gt.planes.len())
                .iter()
                .filter(|&&c| c > 9000)
                .count();
            assert!(
                seen >= 3,
                "{} view {} sees {seen} planes",
                room.name,
                view.name
            );
            let eye = gt.world_from_cam.translation;
            let floor = room_gt
                .planes
                .iter()
                .find(|p| p.kind == PlaneKind::Floor)
                .unwrap();
            let eye_height = floor.plane.signed_distance(eye);
            assert!((1.1..1.8).contains(&eye_height), "eye height {eye_height}");
        }
    }
    let summary = inspect(dir.path()).unwrap();
    assert_eq!(summary.rooms.len(), 3);
    assert_eq!(summary.failed().count(), 0);
}

#[test]
fn layout_planes_match_the_annotation_after_the_pose() {
    let options = SynthOptions {
        views: 2..=2,
        shapes: vec![Shape::U],
        ..SynthOptions::default()
    };
    let room = generate_scene(5, 0, &options)
        .unwrap()
        .to_room_input()
        .unwrap();
    let room_gt = room.ground_truth.as_ref().unwrap();
    assert_eq!(room_gt.planes.len(), 10);
    for view in &room.views {
        let gt = view.ground_truth.as_ref().unwrap();
        for plane in &gt.planes {
            let world = plane.plane_cam.transformed(&gt.world_from_cam);
            let truth = room_gt
                .planes
                .iter()
                .find(|p| Some(p.id) == plane.id)
                .unwrap();
            assert!(world.angle_deg_to(&truth.plane) < 1e-6);
            assert!((world.offset - truth.plane.offset).abs() < 1e-9);
        }
    }
}

#[test]
fn generation_is_deterministic_per_seed_and_differs_across_seeds() {
    let options = SynthOptions {
        views: 2..=3,
        width: 320,
        height: 180,
        focal_px: 190.5,
        ..SynthOptions::default()
    };
    let a = generate_scene(9, 2, &options).unwrap();
    let b = generate_scene(9, 2, &options).unwrap();
    let c = generate_scene(10, 2, &options).unwrap();
    assert_eq!(a.room_id, b.room_id);
    assert_eq!(a.views.len(), b.views.len());
    for (x, y) in a.views.iter().zip(&b.views) {
        assert_eq!(x.rgb, y.rgb);
        assert_eq!(x.depth_mm, y.depth_mm);
        assert_eq!(x.camera_pose, y.camera_pose);
    }
    assert_ne!(a.views[0].rgb, c.views[0].rgb);
}

#[test]
fn every_shape_generates_with_the_expected_walls() {
    let small = SynthOptions {
        views: 2..=2,
        width: 256,
        height: 144,
        focal_px: 152.4,
        ..SynthOptions::default()
    };
    for shape in Shape::ALL {
        let options = SynthOptions {
            shapes: vec![shape],
            ..small.clone()
        };
        let scene = generate_scene(3, 0, &options).unwrap();
        assert_eq!(scene.shape, shape);
        let room = scene.to_room_input().unwrap();
        let gt = room.ground_truth.unwrap();
        let wall_count = gt
            .planes
            .iter()
            .filter(|p| p.kind == PlaneKind::Wall)
            .count();
        assert_eq!(wall_count, shape.wall_count(), "{shape:?}");
        // Heights 2.4–3.4 m.
        // Floor z = 0 (n = +z, d = 0), ceiling z = h (n = −z, d = h).
        let floor = gt
            .planes
            .iter()
            .find(|p| p.kind == PlaneKind::Floor)
            .unwrap();
        let ceiling = gt
            .planes
            .iter()
            .find(|p| p.kind == PlaneKind::Ceiling)
            .unwrap();
        let height = ceiling.plane.offset + floor.plane.offset;
        assert!((2.4..3.4).contains(&height), "{shape:?}: height {height}");
    }
}

#[test]
fn demo_room_is_in_memory_and_complete() {
    let room = demo_room().unwrap();
    assert_eq!(room.views.len(), 3);
    assert!(room.source.is_none());
    let planes = &room.ground_truth.as_ref().unwrap().planes;
    assert_eq!(planes.len(), 8, "{planes:?}");
    assert!(room.visible_plane_ids().len() >= 5);
}

#[test]
fn bad_options_are_errors() {
    let bad = SynthOptions {
        views: 0..=2,
        ..SynthOptions::default()
    };
    assert!(
        generate_scene(0, 0, &bad)
            .unwrap_err()
            .to_string()
            .contains("views")
    );
    let none = SynthOptions {
        shapes: vec![],
        ..SynthOptions::default()
    };
    assert!(generate_scene(0, 0, &none).is_err());
}

/// The synth rooms' doors and windows (painted in the photos) are written as Structured3D
/// `semantics`, read back as the room's openings on their walls, and score 1.000 when
/// given as the annotation; moved along the wall by more than half their width they do
/// not match. The demo room has one door and one window.
#[test]
fn doors_and_windows_are_written_read_back_and_scored() {
    use roomlayout::model::OpeningKind;
    let demo = demo_room().unwrap();
    let demo_openings = &demo.ground_truth.as_ref().unwrap().openings;
    let kinds: Vec<OpeningKind> = demo_openings.iter().map(|o| o.kind).collect();
    assert!(
        kinds.contains(&OpeningKind::Door) && kinds.contains(&OpeningKind::Window),
        "{demo_openings:?}"
    );
    for (seed, shape) in [(3, Shape::Rectangle), (5, Shape::U), (7, Shape::L)] {
        let options = SynthOptions {
            views: 4..=4,
            shapes: vec![shape],
            ..SynthOptions::default()
        };
        let scene = generate_scene(seed, 0, &options).unwrap();
        let decals: Vec<_> = scene
            .geometry
            .decals
            .iter()
            .filter(|d| matches!(format!("{:?}", d.kind).as_str(), "Door" | "Window"))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        scene.write(dir.path()).unwrap();
        let rooms = find_rooms(dir.path()).unwrap();
        let room = read_room(&rooms[0]).unwrap();
        let truth = room.ground_truth.as_ref().unwrap();
        assert_eq!(truth.openings.len(), decals.len(), "{:?}", truth.openings);
        for (opening, decal) in truth.openings.iter().zip(&decals) {
            let wall = truth.planes.iter().find(|p| p.id == opening.wall).unwrap();
            assert_eq!(wall.kind, PlaneKind::Wall);
            for end in opening.ends {
                assert!(wall.plane.signed_distance(end).abs() < 1e-6, "{opening:?}");
            }
            let width = decal.along_m.1 - decal.along_m.0;
            assert!(
                (opening.width_m() - width).abs() < 1e-6,
                "{opening:?} {width}"
            );
            assert!((opening.sill_m - decal.height_m.0).abs() < 1e-6);
            assert!((opening.head_m - decal.height_m.1).abs() < 1e-6);
        }
        // The annotated openings given back as a layout's: all matched, no width error.
        let corners = |o: &roomlayout::model::TruthOpening, shift: f64| {
            let along = (o.ends[1] - o.ends[0]).normalize();
            let up = glam::DVec3::Z;
            let (a, b) = (o.ends[0] + along * shift, o.ends[1] + along * shift);
            [
                a + up * o.sill_m,
                b + up * o.sill_m,
                b + up * o.head_m,
                a + up * o.head_m,
            ]
        };
        // Only the openings a photo shows count (the views may miss a wall's).
        let truth_views = roomlayout::infer::oracle::Oracle::new(
            &room,
            roomlayout::model::OracleOptions::exact(0),
        )
        .unwrap()
        .views;
        let visible = roomlayout::eval::openings::visible_openings(&truth_views, &truth.openings);
        assert!(!visible.is_empty());
        let given: Vec<_> = visible.iter().map(|o| (o.kind, corners(o, 0.0))).collect();
        let poses: Vec<_> = room
            .views
            .iter()
            .map(|v| v.ground_truth.as_ref().unwrap().world_from_cam)
            .collect();
        let planes: Vec<_> = truth.planes.iter().map(|p| p.plane).collect();
        let score = roomlayout::eval::score_planes(&room, &planes, &given, &poses, true).unwrap();
        assert_eq!(score.openings.gt_openings, visible.len());
        assert_eq!(score.openings.matched, visible.len());
        assert_eq!(
            (score.openings.precision(), score.openings.recall()),
            (1.0, 1.0)
        );
        assert!(score.openings.mean_width_error_m.unwrap() < 1e-9);
        // Moved by their own width along the wall: no overlap, nothing matched.
        let moved: Vec<_> = visible
            .iter()
            .map(|o| (o.kind, corners(o, o.width_m())))
            .collect();
        let score = roomlayout::eval::score_planes(&room, &planes, &moved, &poses, true).unwrap();
        assert_eq!(score.openings.matched, 0);
        // A door given as a window does not match it.
        let rekinded: Vec<_> = given
            .iter()
            .map(|&(kind, c)| {
                let other = if kind == OpeningKind::Door {
                    OpeningKind::Window
                } else {
                    OpeningKind::Door
                };
                (other, c)
            })
            .collect();
        let score =
            roomlayout::eval::score_planes(&room, &planes, &rekinded, &poses, true).unwrap();
        assert_eq!(score.openings.matched, 0);
    }
}

/// The sensor depth (`depth.png`, doors and windows seen in their reveals) suggests the
/// demo room's window its photos show, at its place (matched by the openings' score), and
/// nothing else; with a depth that lies on the walls' planes everywhere it suggests none.
#[test]
fn the_sensor_depth_suggests_the_window_the_photos_show_and_nothing_without_recesses() {
    use roomlayout::edit::suggest_openings::{suggest_openings, view_depths};
    let mut room = demo_room().unwrap();
    let mut options = roomlayout::model::RunOptions::default();
    options.oracle.noise = 0.0;
    let run = |room: &roomlayout::model::RoomInput| {
        roomlayout::pipeline::run(
            room,
            &options,
            &|_, _| {},
            &std::sync::atomic::AtomicBool::new(false),
        )
        .unwrap()
    };
    let out = run(&room);
    let suggested = suggest_openings(&out.layout, &out.views, &view_depths(&room).unwrap());
    let truth = roomlayout::eval::truth_openings_in_run(&room, &out, false).unwrap();
    assert_eq!(truth.len(), 1, "the photos show the window only");
    assert_eq!(suggested.len(), 1, "{suggested:?}");
    let predicted: Vec<_> = suggested
        .iter()
        .map(|s| {
            let mut layout = out.layout.clone();
            roomlayout::edit::openings::place_openings(
                &mut layout,
                &[roomlayout::model::Edit::AddOpening { opening: s.opening }],
            )
            .unwrap();
            (s.opening.kind, layout.openings[0].corners)
        })
        .collect();
    let gt = room.ground_truth.as_ref().unwrap();
    let truth_views: Vec<_> = out.ground_truth.as_ref().unwrap().to_vec();
    let (visible, unshown) =
        roomlayout::eval::openings::shown_and_unshown(&truth_views, &gt.openings);
    let poses: Vec<_> = truth_views.iter().map(|v| v.world_from_cam).collect();
    let (gt_from_pred, scale) =
        roomlayout::eval::gt_from_prediction(&out.scene.world_from_cam, &poses, false).unwrap();
    let score = roomlayout::eval::score_openings(
        &gt.planes,
        &visible,
        &unshown,
        &predicted,
        &gt_from_pred,
        scale,
    );
    assert_eq!(
        (score.matched, score.predicted_openings, score.gt_openings),
        (1, 1, 1)
    );
    assert!(score.mean_width_error_m.unwrap() < 0.1, "{score:?}");
    // Depth on the walls' planes (the occlusion-free layout depth): nothing to suggest.
    for view in &mut room.views {
        let truth = view.ground_truth.as_ref().unwrap();
        view.sensor_depth = Some(truth.plane_depth.clone());
    }
    let suggested = suggest_openings(&out.layout, &out.views, &view_depths(&room).unwrap());
    assert!(suggested.is_empty(), "{suggested:?}");
}
