#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Doors and windows drawn through the real window with egui_kittest (wgpu; lavapipe in
//! CI) on a demo run: a door by two clicks along a wall in the bird's-eye plan, its swing
//! flipped (F), a side dragged, its kind cycled (K) and undone; a window by a rectangle
//! dragged over a wall on a photo in the Views panel; both exported and read back from
//! `layout.json`, `floorplan.svg` and `floorplan.dxf`; Delete removes the selected one.
#![cfg(feature = "gui")]

mod common;

use common::settle;
use common::ui::*;

use eframe::egui::{Event, Key, Modifiers, PointerButton};
use egui_kittest::kittest::Queryable;
use glam::{DVec2, DVec3};
use roomlayout::app::birdseye::Tool;
use roomlayout::edit::opening_draw::first_wall_hit;
use roomlayout::io::export::read_layout_file;
use roomlayout::model::{DoorSwing, Edit, OpeningKind, WallGeometry};

fn point_along(w: &WallGeometry, along: f64) -> DVec2 {
    let n = DVec2::new(-w.direction.y, w.direction.x);
    w.direction * (w.extent.0 + along) + n * w.position
}

/// Ctrl+Z.
fn undo(h: &mut App) {
    h.event(Event::Key {
        key: Key::Z,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: Modifiers::COMMAND,
    });
    h.run_steps(3);
}

fn export(h: &mut App, dir: &std::path::Path) -> std::path::PathBuf {
    h.get_by_label("Export").click();
    h.run_steps(2);
    settle(h);
    no_error(h);
    dir.join("export")
}

#[test]
fn a_door_drawn_in_the_plan_is_flipped_moved_rekinded_and_exported() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), Key::O);
    assert_eq!(h.state().birdseye().tool, Tool::Openings);
    let (wall_ref, wall) = walls(&h)
        .into_iter()
        .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
        .unwrap();
    let length = wall.length();
    // Two clicks along the wall's line (the second a little off it: cast onto it).
    let normal = DVec2::new(-wall.direction.y, wall.direction.x);
    let upp = units_per_point(&h);
    let (a, b) = (0.2 * length, 0.45 * length);
    {
        let p = screen(&h, point_along(&wall, a));
        click_at(&mut h, p, PointerButton::Primary, Modifiers::NONE);
    }
    assert!(
        h.state().birdseye().opening_start.is_some(),
        "the first click starts it"
    );
    {
        let p = screen(&h, point_along(&wall, b) + normal * 3.0 * upp);
        click_at(&mut h, p, PointerButton::Primary, Modifiers::NONE);
    }
    no_error(&h);
    let Edit::AddOpening { opening } = last_edit(&h) else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(opening.kind, OpeningKind::Door);
    assert_eq!(opening.wall, wall_ref);
    assert!(
        (opening.along[0] - a).abs() < 2.0 * upp,
        "{:?}",
        opening.along
    );
    assert!(
        (opening.along[1] - b).abs() < 2.0 * upp,
        "{:?}",
        opening.along
    );
    assert_eq!(opening.sill, 0.0);
    let state = h.state().state();
    assert_eq!(
        state.selection.opening,
        Some(opening.id),
        "the new door is selected"
    );
    let status = state.status.clone().unwrap_or_default();
    assert!(
        status.contains("wide") && status.contains("high"),
        "{status}"
    );
    assert_eq!(layout(&h).openings.len(), 1);

    // F flips its swing.
    h.key_press(Key::F);
    h.run_steps(3);
    no_error(&h);
    assert_eq!(
        layout(&h).openings[0].opening.swing,
        Some(DoorSwing::DEFAULT.flipped())
    );

    // Drag its side 1 further along the wall.
    let c = 0.6 * length;
    drag_plan(
        &mut h,
        point_along(&wall, b),
        point_along(&wall, c),
        Modifiers::NONE,
    );
    no_error(&h);
    assert!(
        matches!(last_edit(&h), Edit::MoveOpening { .. }),
        "{:?}",
        last_edit(&h)
    );
    let moved = layout(&h).openings[0].opening;
    assert!((moved.along[1] - c).abs() < 2.0 * upp, "{:?}", moved.along);
    assert!((moved.along[0] - a).abs() < 2.0 * upp, "{:?}", moved.along);

    // K makes it a window; undo makes it a door again, with its swing.
    h.key_press(Key::K);
    h.run_steps(3);
    assert_eq!(layout(&h).openings[0].opening.kind, OpeningKind::Window);
    assert_eq!(layout(&h).openings[0].opening.swing, None);
    undo(&mut h);
    let door = layout(&h).openings[0].opening;
    assert_eq!(door.kind, OpeningKind::Door);
    assert_eq!(door.swing, Some(DoorSwing::DEFAULT.flipped()));

    // Exported: layout.json lists it, the plans draw it on their door layer and group.
    let out = export(&mut h, dir.path());
    let file = read_layout_file(&out.join("layout.json")).unwrap();
    assert_eq!(file.openings.len(), 1);
    assert_eq!(file.openings[0].opening.kind, OpeningKind::Door);
    assert_eq!(file.openings[0].opening.along, door.along);
    let svg = std::fs::read_to_string(out.join("floorplan.svg")).unwrap();
    assert!(svg.contains(&format!("id=\"door-{}\"", door.id)), "{svg}");
    let dxf = std::fs::read_to_string(out.join("floorplan.dxf")).unwrap();
    assert!(
        dxf.contains("ARC") && dxf.contains("doors"),
        "no door arc in the DXF"
    );

    // Delete removes the selected door.
    h.key_press(Key::Delete);
    h.run_steps(3);
    no_error(&h);
    assert!(layout(&h).openings.is_empty());
    assert_eq!(last_edit(&h), Edit::DeleteOpening { id: door.id });
}

#[test]
fn a_window_drawn_as_a_rectangle_on_a_photo_is_cast_onto_its_wall_and_exported() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), Key::O);
    h.get_by_label("window").click();
    h.run_steps(2);
    assert_eq!(h.state().birdseye().opening_kind, OpeningKind::Window);
    h.get_by_label("Views").click();
    h.run_steps(4);
    // A wall a photo sees whole across a window-sized rectangle: both corners inside the
    // photo, both rays meeting that wall first.
    let result = h.state().state().result.as_ref().unwrap();
    let lay = &result.layout;
    let all_walls = walls(&h);
    let mut found = None;
    'search: for planes in result.views() {
        let cam_from_world = planes.world_from_cam.inverse();
        for (wall_ref, w) in &all_walls {
            let height = w.height.1 - w.height.0;
            let n = DVec2::new(-w.direction.y, w.direction.x);
            let world = |along: f64, up: f64| {
                let p = w.direction * (w.extent.0 + along) + n * w.position;
                lay.world_from_layout
                    .transform_point(DVec3::new(p.x, w.height.0 + up, p.y))
            };
            let corners = [
                (0.4 * w.length(), 0.7 * height),
                (0.6 * w.length(), 0.35 * height),
            ];
            let pixels: Option<Vec<DVec2>> = corners
                .iter()
                .map(|&(a, u)| {
                    let point = world(a, u);
                    let pixel = planes
                        .intrinsics
                        .project(cam_from_world.transform_point(point))?;
                    let inside = pixel.x > 2.0
                        && pixel.y > 2.0
                        && pixel.x < planes.intrinsics.width as f64 - 2.0
                        && pixel.y < planes.intrinsics.height as f64 - 2.0;
                    let origin = planes.world_from_cam.translation;
                    let hit = first_wall_hit(lay, &all_walls, origin, point - origin)?;
                    (inside && hit.wall == *wall_ref).then_some(pixel)
                })
                .collect();
            if let Some(pixels) = pixels {
                found = Some((planes.view, *wall_ref, *w, corners, pixels));
                break 'search;
            }
        }
    }
    let (view, wall_ref, wall, corners, pixels) = found.expect("a photo sees a wall whole");
    let [from, to] = [0, 1].map(|k| {
        h.state()
            .view_textures()
            .pixel_screen_pos(view, [pixels[k].x, pixels[k].y])
            .unwrap()
    });
    drag(&mut h, from, to, Modifiers::NONE);
    no_error(&h);
    let Edit::AddOpening { opening } = last_edit(&h) else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(opening.kind, OpeningKind::Window);
    assert_eq!(opening.wall, wall_ref);
    // A screen point is a pixel or so of the pointmap: a few per cent of the span.
    let tolerance = 0.03 * wall.length();
    assert!(
        (opening.along[0] - corners[0].0).abs() < tolerance,
        "{:?}",
        opening.along
    );
    assert!(
        (opening.along[1] - corners[1].0).abs() < tolerance,
        "{:?}",
        opening.along
    );
    let height = wall.height.1 - wall.height.0;
    assert!(
        (opening.sill - corners[1].1).abs() < 0.03 * height,
        "{}",
        opening.sill
    );
    assert!(
        (opening.head - corners[0].1).abs() < 0.03 * height,
        "{}",
        opening.head
    );
    assert_eq!(h.state().state().selection.opening, Some(opening.id));

    let out = export(&mut h, dir.path());
    let file = read_layout_file(&out.join("layout.json")).unwrap();
    assert_eq!(file.openings.len(), 1);
    assert_eq!(file.openings[0].opening.kind, OpeningKind::Window);
    let svg = std::fs::read_to_string(out.join("floorplan.svg")).unwrap();
    assert!(
        svg.contains(&format!("id=\"window-{}\"", opening.id)),
        "{svg}"
    );
    let dxf = std::fs::read_to_string(out.join("floorplan.dxf")).unwrap();
    assert!(dxf.contains("windows"), "no window layer in the DXF");
}

#[test]
fn suggestions_from_the_sensor_depth_are_offered_then_accepted_or_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    assert!(
        h.state().state().can_suggest_openings(),
        "the demo room has depth.png"
    );
    h.get_by_label("Suggest from depth").click();
    for _ in 0..600 {
        h.step();
        if !h.state().state().suggestions.pending() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(3);
    no_error(&h);
    let offered = h.state().state().suggestions.offered.clone();
    // Nothing is added by itself.
    assert!(layout(&h).openings.is_empty());
    // The demo room's photos show its window: it is offered.
    let truth = h
        .state()
        .state()
        .result
        .as_ref()
        .unwrap()
        .truth_openings
        .clone();
    assert!(
        offered
            .iter()
            .any(|s| s.opening.kind == OpeningKind::Window),
        "{offered:?} (annotated: {truth:?})"
    );
    let status = h.state().state().status.clone().unwrap_or_default();
    assert!(status.contains("suggests"), "{status}");
    let window = offered
        .iter()
        .position(|s| s.opening.kind == OpeningKind::Window)
        .unwrap();
    h.get_all_by_label("Accept").nth(window).unwrap().click();
    h.run_steps(3);
    no_error(&h);
    let placed = layout(&h).openings;
    assert_eq!(placed.len(), 1);
    assert_eq!(placed[0].opening.kind, OpeningKind::Window);
    assert_eq!(placed[0].opening.along, offered[window].opening.along);
    // The accepted one lies near its annotated counterpart (the realistic oracle's walls
    // are off by some centimetres): within a quarter of its width.
    let (_, corners) = truth
        .iter()
        .find(|(k, _)| *k == OpeningKind::Window)
        .unwrap();
    let off = placed[0].corners[0]
        .distance(corners[0])
        .min(placed[0].corners[0].distance(corners[1]));
    let width = corners[0].distance(corners[1]);
    assert!(off < 0.25 * width, "{off} of {width}");
    // The others are rejected one by one; undo takes the accepted one back.
    while !h.state().state().suggestions.offered.is_empty() {
        h.get_all_by_label("Reject").next().unwrap().click();
        h.run_steps(2);
    }
    assert_eq!(layout(&h).openings.len(), 1);
    undo(&mut h);
    assert!(layout(&h).openings.is_empty());
}
