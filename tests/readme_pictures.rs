#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The README's floor-plan picture (`docs/images/floorplan.svg`) is the exporter's own
//! output on the demo room: its run with exact inputs with the annotated door and window placed (as `eval
//! --openings-from-annotation` places them) and its scale from the annotation, so that
//! lengths are metres. `UPDATE_SNAPSHOTS=1 cargo test --test readme_pictures` rewrites it
//! after a change to the plans; otherwise a picture that differs fails, naming the command.

mod common;

use roomlayout::edit::edited_layout;
use roomlayout::model::{Edit, OpeningKind, wall_ref_of};

#[test]
fn the_readme_floor_plan_is_the_exporters_own_on_the_demo_room() {
    let room = roomlayout::synth::demo_room().unwrap();
    // The exact oracle: the picture shows the exporter's drawing, not the noise.
    let mut options = roomlayout::model::RunOptions::default();
    options.oracle.noise = 0.0;
    let out = roomlayout::pipeline::run(
        &room,
        &options,
        &|_, _| {},
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    let openings = roomlayout::eval::openings::annotated_opening_edits(&room, &out, false).unwrap();
    // The photos show its window; its door no photo sees is drawn by hand, as a user
    // would, on another wall: 0.9 m wide, 0.4 m from that wall's end 0.
    let window_wall = openings.iter().find_map(|e| match e {
        Edit::AddOpening { opening } if opening.kind == OpeningKind::Window => Some(opening.wall),
        _ => None,
    });
    assert!(
        window_wall.is_some(),
        "the demo room's photos show its window"
    );
    // The scale the annotation gives: the longest wall at its length in metres.
    let truth: Vec<_> = out
        .ground_truth
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| v.world_from_cam)
        .collect();
    let (_, scale) =
        roomlayout::eval::gt_from_prediction(&out.scene.world_from_cam, &truth, false).unwrap();
    let longest = out
        .layout
        .planes
        .iter()
        .filter(|p| p.wall.is_some())
        .max_by(|a, b| {
            let length = |p: &&roomlayout::model::LayoutPlane| p.wall.unwrap().length();
            length(a).total_cmp(&length(b))
        })
        .unwrap();
    let mut edits = vec![Edit::SetKnownLength {
        wall: wall_ref_of(longest).unwrap(),
        length_m: longest.wall.unwrap().length() * scale,
    }];
    edits.extend(openings);
    let door_wall = out
        .layout
        .planes
        .iter()
        .filter(|p| p.wall.is_some_and(|w| w.length() * scale > 2.0))
        .find(|p| wall_ref_of(p) != window_wall)
        .unwrap();
    let at = |metres: f64| metres / scale;
    edits.push(Edit::AddOpening {
        opening: roomlayout::model::Opening {
            id: 100,
            wall: wall_ref_of(door_wall).unwrap(),
            kind: OpeningKind::Door,
            along: [at(0.4), at(1.3)],
            sill: 0.0,
            head: at(2.05),
            swing: Some(roomlayout::model::DoorSwing::DEFAULT),
        },
    });
    let (_, layout) = edited_layout(
        &out.views,
        &out.clusters,
        out.scene.scale,
        &out.thresholds,
        &edits,
    )
    .unwrap();
    assert_eq!(layout.openings.len(), 2, "both openings fit their walls");
    let svg = roomlayout::io::floorplan::floorplan_svg(&layout);
    assert!(svg.contains("door-") && svg.contains("window-"));
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images/floorplan.svg");
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&path, &svg).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == svg,
        "{} is not the exporter's output on the demo room: run \
         `UPDATE_SNAPSHOTS=1 cargo test --test readme_pictures` and commit it",
        path.display()
    );
}
