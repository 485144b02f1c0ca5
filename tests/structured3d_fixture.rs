//! The Structured3D reader on the independent fixture room (../shared/fixtures).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

mod common;

use glam::DVec3;
use roomlayout::io::structured3d::{find_rooms, inspect, read_room, split_multiview};
use roomlayout::model::PlaneKind;

#[test]
fn fixture_room_reads_with_three_views_and_six_planes() {
    for path in [
        common::fixtures().join("structured3d"),
        common::fixtures().join("structured3d/scene_40000"),
        common::fixture_room(),
    ] {
        let rooms = find_rooms(&path).unwrap();
        assert_eq!(rooms.len(), 1, "{}", path.display());
        assert_eq!(rooms[0].room_id, "4000");
        assert_eq!(rooms[0].scene_name, "scene_40000");
        assert_eq!(rooms[0].view_dirs.len(), 3);
    }
    let rooms = find_rooms(&common::fixture_room()).unwrap();
    let room = read_room(&rooms[0]).unwrap();
    assert_eq!(room.name, "scene_40000/4000");
    assert_eq!(room.views.len(), 3);
    let gt = room.ground_truth.as_ref().unwrap();
    assert_eq!(gt.planes.len(), 6);
    let walls = gt
        .planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .count();
    assert_eq!(walls, 4);
    for view in &room.views {
        assert_eq!(view.image.dimensions(), (1280, 720));
        let k = view.intrinsics.unwrap();
        assert!(
            (k.fx - 762.0).abs() < 0.5 && (k.fy - 762.0).abs() < 0.5,
            "{k:?}"
        );
    }
    assert_eq!(room.visible_plane_ids().len(), 6);
}

#[test]
fn layout_planes_equal_annotation_planes_after_the_pose() {
    let rooms = find_rooms(&common::fixture_room()).unwrap();
    let room = read_room(&rooms[0]).unwrap();
    let gt = room.ground_truth.as_ref().unwrap();
    for view in &room.views {
        let view_gt = view.ground_truth.as_ref().unwrap();
        for plane in &view_gt.planes {
            let world = plane.plane_cam.transformed(&view_gt.world_from_cam);
            let annotated = gt.planes.iter().find(|p| Some(p.id) == plane.id).unwrap();
            assert_eq!(annotated.kind, plane.kind);
            assert!(
                world.angle_deg_to(&annotated.plane) < 0.01,
                "view {} plane {:?}",
                view.name,
                plane.id
            );
            assert!(
                (world.offset - annotated.plane.offset).abs() < 1e-3,
                "{world:?} vs {:?}",
                annotated.plane
            );
        }
        // The camera is inside the room: positive distance to every plane.
        let eye = view_gt.world_from_cam.translation;
        assert!(gt.planes.iter().all(|p| p.plane.signed_distance(eye) > 0.0));
    }
    // Floor normal is +z in Structured3D's world.
    let floor = gt
        .planes
        .iter()
        .find(|p| p.kind == PlaneKind::Floor)
        .unwrap();
    assert!((floor.plane.normal - DVec3::Z).length() < 1e-9);
}

#[test]
fn plane_depth_matches_depth_png_where_no_furniture_and_lands_on_the_plane() {
    let rooms = find_rooms(&common::fixture_room()).unwrap();
    let room = read_room(&rooms[0]).unwrap();
    let gt = room.ground_truth.as_ref().unwrap();
    for view in &room.views {
        let view_gt = view.ground_truth.as_ref().unwrap();
        let k = view.intrinsics.unwrap();
        let depth = view.sensor_depth.as_ref().unwrap();
        let labelled = view_gt.plane_depth.valid_count();
        assert!(
            labelled as f64 > 0.99 * (k.width * k.height) as f64,
            "view {}: {labelled}",
            view.name
        );
        let (mut agree, mut total) = (0usize, 0usize);
        for row in (0..k.height).step_by(7) {
            for column in (0..k.width).step_by(7) {
                let (Some(plane_z), Some(z)) =
                    (view_gt.plane_depth.get(column, row), depth.get(column, row))
                else {
                    continue;
                };
                total += 1;
                // Furniture is only ever in front of the layout.
                assert!(
                    z <= plane_z + 0.002,
                    "view {} ({column},{row}): {z} behind {plane_z}",
                    view.name
                );
                if (z - plane_z).abs() < 0.002 {
                    agree += 1;
                }
                // The 3D point of this pixel lies on its labelled plane (world frame).
                let label = view_gt.labels.get(column, row).unwrap() as usize;
                let point_cam = k.pixel_ray(column, row) * plane_z as f64;
                let point_world = view_gt.world_from_cam.transform_point(point_cam);
                let id = view_gt.planes[label].id.unwrap();
                let plane = gt.planes.iter().find(|p| p.id == id).unwrap().plane;
                assert!(plane.signed_distance(point_world).abs() < 1e-3 * plane_z as f64);
            }
        }
        assert!(
            agree as f64 > 0.3 * total as f64,
            "view {}: {agree}/{total}",
            view.name
        );
    }
}

#[test]
fn info_summarises_the_fixture() {
    let summary = inspect(&common::fixtures().join("structured3d")).unwrap();
    assert_eq!(summary.rooms.len(), 1);
    let room = &summary.rooms[0];
    assert!(room.error.is_none(), "{:?}", room.error);
    assert_eq!(room.views.len(), 3);
    assert_eq!(
        (room.planes.walls, room.planes.floors, room.planes.ceilings),
        (4, 1, 1)
    );
    let report = summary.report();
    assert!(
        report.contains("1 scene(s), 1 room(s), 3 view(s)"),
        "{report}"
    );
    let (usable, skipped) = split_multiview(find_rooms(&common::fixture_room()).unwrap());
    assert_eq!((usable.len(), skipped.len()), (1, 0));
}

#[test]
fn the_pipeline_recovers_the_fixture_room_exactly_and_exports_it() {
    use roomlayout::model::OracleOptions;
    use roomlayout::model::{PoseSource, RunOptions};
    use roomlayout::pipeline::run;
    let rooms = find_rooms(&common::fixture_room()).unwrap();
    let room = read_room(&rooms[0]).unwrap();
    let options = RunOptions {
        oracle: OracleOptions::exact(0),
        poses: PoseSource::GroundTruth,
        ..RunOptions::default()
    };
    let output = run(
        &room,
        &options,
        &|_, _| {},
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(output.layout.counts(), (4, 1, 1));
    let metrics = roomlayout::eval::evaluate_room(&room, &output, true).unwrap();
    assert_eq!(metrics.gt_planes, 6);
    assert_eq!(metrics.true_positives.0, [6, 6, 6, 6]);
    assert!(
        metrics.views.iter().all(|v| v.re_iou > 0.98),
        "{:?}",
        metrics.views
    );
    // Export and read back: cameras at the photo resolution, row-major poses.
    let dir = tempfile::tempdir().unwrap();
    roomlayout::io::export::write_layout(
        dir.path(),
        &output.layout,
        &room,
        &output.scene,
        &[],
        None,
    )
    .unwrap();
    let file = roomlayout::io::export::read_layout_file(&dir.path().join("layout.json")).unwrap();
    let text = std::fs::read_to_string(dir.path().join("layout.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let truth = room.views[1].ground_truth.as_ref().unwrap().world_from_cam;
    assert_eq!(
        json["cameras"][1]["world_from_cam"][0][3].as_f64().unwrap(),
        truth.translation.x
    );
    assert_eq!(
        json["cameras"][1]["world_from_cam"][3],
        serde_json::json!([0.0, 0.0, 0.0, 1.0])
    );
    assert!((file.cameras[1].intrinsics.fx - room.views[1].intrinsics.unwrap().fx).abs() < 1e-9);
    for (plane, record) in output.layout.planes.iter().zip(&file.planes) {
        assert_eq!(plane.kind, record.kind);
        assert_eq!(plane.plane.offset, record.offset);
    }
    assert_eq!(file.wall_order.len(), 4);
    // Another format in the same file name is refused with the reason.
    std::fs::write(
        dir.path().join("layout.json"),
        text.replace("roomlayout.layout", "other"),
    )
    .unwrap();
    let error =
        roomlayout::io::export::read_layout_file(&dir.path().join("layout.json")).unwrap_err();
    assert!(
        error
            .to_string()
            .contains("expected format `roomlayout.layout`"),
        "{error}"
    );
}
