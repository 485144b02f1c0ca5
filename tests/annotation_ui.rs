#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The annotation tools driven through the real window with egui_kittest (wgpu; lavapipe
//! in CI), on a demo run: change a region's kind from its context menu, drag a wall, drag
//! an end, turn a wall with Shift snapping, double-click and click to add a wall, delete
//! it, set the ceiling in the height strip, give a known length; the layout is checked
//! after each, then every edit is undone back to the run's layout and redone.
#![cfg(feature = "gui")]

mod common;

use common::settle;
use common::ui::*;

use eframe::egui::{self, Event, Key, Modifiers, PointerButton};
use egui_kittest::kittest::Queryable;
use glam::DVec2;
use roomlayout::app::birdseye::Tool;
use roomlayout::model::{Edit, RegionKind, WallGeometry, WallRef};

#[test]
fn every_annotation_edit_through_the_window_then_undo_and_redo() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    no_error(&h);
    let start = layout(&h);

    // 1. A region's kind, from its context menu in the views panel: a wall region of a
    //    cluster with other members is not a plane.
    let result = h.state().state().result.as_ref().unwrap();
    let region = result
        .clusters
        .segments
        .iter()
        .find(|s| {
            s.region.view == 0
                && result
                    .clusters
                    .segments
                    .iter()
                    .filter(|t| t.cluster == s.cluster)
                    .count()
                    >= 2
        })
        .map(|s| s.region)
        .expect("view 0 has a wall region sharing its cluster");
    h.run_steps(2);
    let pos = h.state().view_textures().region_screen_pos(region).unwrap();
    click_at(&mut h, pos, PointerButton::Secondary, Modifiers::NONE);
    h.get_by_label("not a plane").click();
    h.run_steps(3);
    no_error(&h);
    assert_eq!(
        last_edit(&h),
        Edit::SetKind {
            region,
            kind: RegionKind::NotPlane
        }
    );
    assert_eq!(
        h.state().state().region_kind(region),
        Some(RegionKind::NotPlane)
    );
    let clusters = &h.state().state().result.as_ref().unwrap().clusters;
    assert!(
        !clusters.segments.iter().any(|s| s.region == region),
        "the region left the walls"
    );

    // The bird's-eye with the edit walls tool (E).
    h.get_by_label("Bird's-eye").click();
    h.run_steps(2);
    h.key_press(Key::E);
    h.run_steps(3);
    assert_eq!(h.state().birdseye().tool, Tool::EditWalls);
    let upp = units_per_point(&h);

    // 2. Drag a wall's line along its normal (Alt: no snapping).
    let (moved, before) = walls(&h)[0];
    let [a, b] = before.ends();
    let normal = DVec2::new(-before.direction.y, before.direction.x);
    let grab = a + (b - a) * 0.4;
    let offset = 40.0 * upp;
    drag_plan(&mut h, grab, grab + normal * offset, Modifiers::ALT);
    no_error(&h);
    let Edit::MoveWall {
        wall: w,
        offset: got,
    } = last_edit(&h)
    else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(w, moved);
    assert!((got - offset).abs() < 2.0 * upp, "{got} vs {offset}");
    let after = wall(&h, moved);
    assert!((after.position - before.position - got).abs() < 1e-9);

    // 3. Drag an end inwards along its wall: that end is put where it was dropped.
    let (_, target) = walls(&h)[1];
    let [end_point, other] = target.ends();
    let inwards = (other - end_point).normalize();
    drag_plan(
        &mut h,
        end_point,
        end_point + inwards * 30.0 * upp,
        Modifiers::ALT,
    );
    no_error(&h);
    let Edit::MoveWallEnd {
        wall: w,
        end,
        along,
        ..
    } = last_edit(&h)
    else {
        panic!("{:?}", last_edit(&h))
    };
    let g = wall(&h, w);
    let put = if end == 0 { g.extent.0 } else { g.extent.1 };
    assert!((put - along).abs() < 1e-9, "{put} vs {along}");

    // 4. Turn the selected wall by its handle with Shift: 15° steps. The handle sits on
    // the wall's normal side: a wall whose handle points into the room keeps it on screen.
    let walls_now = walls(&h);
    let room_centre = walls_now
        .iter()
        .map(|(_, g)| {
            let [a, b] = g.ends();
            (a + b) / 2.0
        })
        .sum::<DVec2>()
        / walls_now.len() as f64;
    let inward = |g: &WallGeometry| {
        let [a, b] = g.ends();
        let mid = (a + b) / 2.0;
        let normal = DVec2::new(-g.direction.y, g.direction.x);
        (mid + normal * 28.0 * upp).distance(room_centre) - mid.distance(room_centre)
    };
    let turned_wall = walls_now
        .iter()
        .min_by(|a, b| inward(&a.1).total_cmp(&inward(&b.1)))
        .map(|(r, _)| *r)
        .unwrap();
    h.state_mut().state_mut().select_wall(Some(turned_wall));
    h.run_steps(2);
    let g = wall(&h, turned_wall);
    let [a, b] = g.ends();
    let centre = (a + b) / 2.0;
    let normal = DVec2::new(-g.direction.y, g.direction.x);
    let handle = centre + normal * 28.0 * upp;
    let turned = DVec2::from_angle(20f64.to_radians()).rotate(handle - centre) + centre;
    drag_plan(&mut h, handle, turned, Modifiers::SHIFT);
    no_error(&h);
    let Edit::RotateWall { wall: w, angle_rad } = last_edit(&h) else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(w, turned_wall);
    assert!(
        (angle_rad.to_degrees().abs() - 15.0).abs() < 1e-6,
        "Shift snaps the turn to 15°: {}°",
        angle_rad.to_degrees()
    );
    let g2 = wall(&h, turned_wall);
    let turned_by = g.direction.angle_to(g2.direction).to_degrees();
    assert!((turned_by.abs() - 15.0).abs() < 1e-6, "{turned_by}");

    // 5. Double-click an empty place, then click: a wall drawn by hand.
    let count = walls(&h).len();
    let centre = walls(&h)
        .iter()
        .map(|(_, g)| {
            let [a, b] = g.ends();
            (a + b) / 2.0
        })
        .sum::<DVec2>()
        / count as f64;
    let from = centre - DVec2::new(30.0 * upp, 0.0);
    let to = centre + DVec2::new(30.0 * upp, 0.0);
    let p = screen(&h, from);
    h.event(Event::ModifiersChanged(Modifiers::ALT));
    h.event(Event::PointerMoved(p));
    h.step();
    // A double-click: the harness steps 1/60 s per event (its default, 1/4 s, is longer
    // than egui's double-click delay).
    for pressed in [true, false, true, false] {
        h.event(Event::PointerButton {
            pos: p,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::ALT,
        });
    }
    h.step();
    assert_eq!(h.state().birdseye().tool, Tool::DrawWall);
    assert!(
        h.state().birdseye().drawing.is_some(),
        "the double-click starts a wall"
    );
    {
        let p = screen(&h, to);
        click_at(&mut h, p, PointerButton::Primary, Modifiers::ALT);
    }
    no_error(&h);
    let Edit::AddWall { id, .. } = last_edit(&h) else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(walls(&h).len(), count + 1);
    let drawn = wall(&h, WallRef::Drawn(id));
    assert!(
        (drawn.length() - 60.0 * upp).abs() < 2.0 * upp,
        "{}",
        drawn.length()
    );
    assert_eq!(drawn.drawn, Some(id));

    // 6. Select it (edit walls, click its line) and Delete.
    h.key_press(Key::E);
    h.run_steps(2);
    {
        let p = screen(&h, centre + DVec2::new(10.0 * upp, 0.0));
        click_at(&mut h, p, PointerButton::Primary, Modifiers::NONE);
    }
    assert_eq!(h.state().state().selection.wall, Some(WallRef::Drawn(id)));
    h.key_press(Key::Delete);
    h.run_steps(3);
    no_error(&h);
    assert_eq!(
        last_edit(&h),
        Edit::DeleteWall {
            wall: WallRef::Drawn(id)
        }
    );
    assert_eq!(walls(&h).len(), count);

    // 7. The ceiling, dragged up in the height strip.
    let (floor, ceiling) = (layout(&h).floor_y.unwrap(), layout(&h).ceiling_y.unwrap());
    let strip = h.state().birdseye().strip.unwrap();
    let per_point = (strip.2 - strip.1) / strip.0.height() as f64;
    let raise = 0.1 * (ceiling - floor);
    let from = h.state().birdseye().level_screen_pos(ceiling).unwrap();
    let to = h
        .state()
        .birdseye()
        .level_screen_pos(ceiling + raise)
        .unwrap();
    drag(&mut h, from, to, Modifiers::NONE);
    no_error(&h);
    let now = layout(&h).ceiling_y.unwrap();
    assert!(
        (now - (ceiling + raise)).abs() < 2.0 * per_point,
        "ceiling {now} vs {}",
        ceiling + raise
    );
    assert!(matches!(last_edit(&h), Edit::SetHeight { .. }));

    // 8. A known length: select a wall, type 3.20 m, Set length.
    h.state_mut().state_mut().select_wall(Some(moved));
    h.run_steps(2);
    let field = h.get_by_role_and_label(egui::Role::TextInput, "known length");
    field.focus();
    field.type_text("3.20 m");
    h.run_steps(2);
    h.get_by_label("Set length").click();
    h.run_steps(3);
    no_error(&h);
    let metric = layout(&h);
    let length = wall(&h, moved).length();
    let k = metric.metres_per_unit.unwrap();
    assert!((k * length - 3.2).abs() < 1e-9, "{}", k * length);
    assert!(metric.measurements().metric);
    let m = metric.measurements();
    assert!((m.ceiling_height.unwrap() - (now - floor) * k).abs() < 1e-9);

    // Undo everything back to the run's layout, then redo it all.
    let done = h.state().state().history.applied().len();
    assert_eq!(done, 8);
    for _ in 0..done {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.step();
    }
    h.run_steps(2);
    no_error(&h);
    assert!(h.state().state().history.applied().is_empty());
    assert_eq!(
        layout(&h),
        start,
        "undoing every edit gives the run's layout back"
    );
    for _ in 0..done {
        h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        h.step();
    }
    h.run_steps(2);
    no_error(&h);
    assert_eq!(h.state().state().history.applied().len(), done);
    assert_eq!(
        layout(&h),
        metric,
        "redoing every edit gives the edited layout back"
    );
    // The autosave holds them all.
    settle(&mut h);
    let session =
        roomlayout::io::session::read_session(&dir.path().join("autosave.roomlayout.json"))
            .unwrap();
    assert_eq!(session.edits.len(), done);
}
