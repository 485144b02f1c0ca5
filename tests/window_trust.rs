#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The window a person can trust, driven through egui_kittest on wgpu (lavapipe in CI):
//! the plan drawn the right way round, and every message answered (a new one replaces an
//! error, and all stay in the log).
#![cfg(feature = "gui")]

mod common;

use common::settle;
use common::ui::*;

use eframe::egui;
use egui_kittest::kittest::Queryable;
use glam::DVec2;

/// The bird's-eye plan is seen from above in the right-handed, y-up layout frame: x to
/// the right, z down the screen; every wall runs the same way on screen as in
/// `floorplan.svg` (whose y is layout z).
#[test]
fn the_plan_is_seen_from_above_as_the_svg_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    h.get_by_label("Bird's-eye").click();
    h.run_steps(3);
    let (origin, x, z) = (
        screen(&h, DVec2::ZERO),
        screen(&h, DVec2::X),
        screen(&h, DVec2::Y),
    );
    assert!(
        x.x > origin.x && (x.y - origin.y).abs() < 1e-3,
        "{origin:?} {x:?}"
    );
    assert!(
        z.y > origin.y && (z.x - origin.x).abs() < 1e-3,
        "layout z points down: {origin:?} {z:?}"
    );
    let layout = layout(&h);
    let svg = roomlayout::io::floorplan::floorplan_svg(&layout);
    let (plan, _) = roomlayout::io::floorplan::plan_walls(&layout);
    assert!(plan.len() >= 4);
    for (i, w) in plan.iter().enumerate() {
        let (a, b) = (screen(&h, w.from), screen(&h, w.to));
        let element = svg
            .split("<line")
            .find(|e| e.contains(&format!("id=\"wall-{i}\"")))
            .unwrap();
        let attribute = |name: &str| -> f64 {
            let key = format!(" {name}=\"");
            let start = element.find(&key).unwrap() + key.len();
            let end = start + element[start..].find('"').unwrap();
            element[start..end].parse().unwrap()
        };
        let svg_dx = attribute("x2") - attribute("x1");
        let svg_dy = attribute("y2") - attribute("y1");
        let (dx, dy) = ((b.x - a.x) as f64, (b.y - a.y) as f64);
        if svg_dx.abs() > 10.0 {
            assert_eq!(svg_dx.signum(), dx.signum(), "wall {i}: {svg_dx} vs {dx}");
        }
        if svg_dy.abs() > 10.0 {
            assert_eq!(svg_dy.signum(), dy.signum(), "wall {i}: {svg_dy} vs {dy}");
        }
    }
}

/// An error is replaced by the next message (here an export's), not kept until ×; both
/// stay in the log, which the status bar's "log" button opens.
#[test]
fn a_later_message_replaces_an_error_and_both_stay_in_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    let field = h.get_by_role_and_label(egui::Role::TextInput, "at");
    field.focus();
    field.type_text("three metres");
    h.run_steps(2);
    h.get_by_label("Set height").click();
    h.run_steps(2);
    let error = h.state().state().error.clone().expect("an error is shown");
    assert!(error.contains("is not a length"), "{error}");
    h.get_by_label_contains("error: \"three metres\"");
    // Export: its status line replaces the error.
    h.get_by_label("Export").click();
    h.run_steps(2);
    settle(&mut h);
    assert_eq!(h.state().state().error, None);
    let status = h.state().state().status.clone().unwrap();
    assert!(status.contains("export"), "{status}");
    assert!(
        h.query_by_label_contains("error: \"three metres\"")
            .is_none(),
        "the error no longer shows"
    );
    let log: Vec<_> = h.state().state().message_log().cloned().collect();
    let error_at = log.iter().position(|m| m.error && m.text == error).unwrap();
    let status_at = log
        .iter()
        .position(|m| !m.error && m.text == status)
        .unwrap();
    assert!(error_at < status_at, "{log:?}");
    // The log's window lists them.
    h.get_by_label_contains("log (").click();
    h.run_steps(2);
    h.get_by_label_contains("is not a length");
    assert_eq!(
        h.query_all_by_label_contains(&status).count(),
        2,
        "the status bar and the log show the export's line"
    );
}

/// A run that would drop edits asks first, says how many and which, and loses nothing:
/// "Keep the current run" keeps every edit; "Take the new run" keeps those that still
/// apply, saves the replaced session beside the autosave, and "Back to the previous run"
/// brings the replaced run back with every edit.
#[test]
fn a_run_that_would_drop_edits_asks_first_and_nothing_is_lost() {
    use roomlayout::model::{DetectorSource, Edit};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    // Every wall segment of the realistic run but one, taken out as "not a wall", one
    // edit each.
    let regions: Vec<_> = {
        let clusters = &h.state().state().result.as_ref().unwrap().clusters;
        clusters.segments.iter().map(|s| s.region).collect()
    };
    for region in &regions[..regions.len() - 1] {
        h.state_mut()
            .state_mut()
            .edit(Edit::NotWall { region: *region })
            .unwrap();
    }
    let edits = h.state().state().history.applied().to_vec();
    let edited = layout(&h);
    // The same room with planes found in the pointmaps: its regions are others.
    h.state_mut().state_mut().options.oracle.noise = 0.0;
    h.state_mut().state_mut().options.detector = DetectorSource::PlanesFromPointmap;
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    settle(&mut h);
    let dropped = {
        let pending = h
            .state()
            .state()
            .pending_run
            .as_ref()
            .expect("the run asks");
        assert!(!pending.dropped.is_empty());
        assert_eq!(pending.kept.len() + pending.dropped.len(), edits.len());
        pending.dropped.len()
    };
    h.get_by_label_contains(&format!(
        "{dropped} of your {} edit(s) no longer apply",
        edits.len()
    ));
    // Nothing has changed yet.
    assert_eq!(h.state().state().history.applied(), edits.as_slice());
    assert_eq!(layout(&h), edited);
    h.get_by_label("Keep the current run").click();
    h.run_steps(2);
    assert!(h.state().state().pending_run.is_none());
    assert_eq!(h.state().state().history.applied(), edits.as_slice());
    assert_eq!(layout(&h), edited);
    // Again, and take it this time.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    settle(&mut h);
    h.get_by_label(&format!("Take the new run ({dropped} dropped)"))
        .click();
    h.run_steps(2);
    settle(&mut h);
    let kept = h.state().state().history.applied().len();
    assert_eq!(kept, edits.len() - dropped);
    let error = h
        .state()
        .state()
        .error
        .clone()
        .expect("the dropped edits are listed");
    assert!(error.contains(&format!("dropped {dropped}")), "{error}");
    // The replaced session is kept beside the autosave; the autosave holds the new one.
    let before = roomlayout::io::session::read_session(
        &dir.path().join("autosave.before-run.roomlayout.json"),
    )
    .unwrap();
    assert_eq!(before.edits, edits);
    let autosave =
        roomlayout::io::session::read_session(&dir.path().join("autosave.roomlayout.json"))
            .unwrap();
    assert_eq!(autosave.edits.len(), kept);
    // Back to the previous run: every edit and the edited layout return.
    h.get_by_label("Back to the previous run").click();
    h.run_steps(2);
    assert_eq!(h.state().state().history.applied(), edits.as_slice());
    assert_eq!(layout(&h), edited);
}

/// The side bar lists the layout's walls as they stand: a deleted wall's cluster leaves
/// the list, a drawn wall joins it, "move to" offers only clusters that still have a
/// wall (never the segment's own), and Split is disabled on a segment alone in its
/// cluster.
#[test]
fn the_side_list_follows_every_edit() {
    use egui_kittest::kittest::NodeT;
    use roomlayout::model::{Edit, WallRef};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    let (deleted, cluster) = walls(&h)
        .into_iter()
        .find(|(r, _)| matches!(r, WallRef::Region(_)))
        .map(|(r, g)| (r, g.cluster))
        .unwrap();
    h.get_by_label_contains(&format!("wall cluster {cluster} ·"));
    h.state_mut()
        .state_mut()
        .edit(Edit::DeleteWall { wall: deleted })
        .unwrap();
    h.run_steps(2);
    assert!(
        h.query_by_label_contains(&format!("wall cluster {cluster} ·"))
            .is_none(),
        "the deleted wall's cluster is not listed"
    );
    let id = h.state().state().next_drawn_id();
    h.state_mut()
        .state_mut()
        .edit(Edit::AddWall {
            id,
            from: [0.0, 0.0],
            to: [1.0, 0.0],
        })
        .unwrap();
    h.run_steps(2);
    h.get_by_label_contains(&format!("drawn wall {id} ·"))
        .click();
    h.run_steps(2);
    assert_eq!(
        h.state().state().selection.wall,
        Some(WallRef::Drawn(id)),
        "clicking a drawn wall in the list selects it"
    );
    // A segment alone in its cluster: Split is disabled, and "move to" does not offer
    // its own cluster nor the deleted wall's.
    let (region, own) = {
        let clusters = &h.state().state().result.as_ref().unwrap().clusters;
        clusters
            .segments
            .iter()
            .find(|s| {
                s.cluster != cluster
                    && clusters
                        .segments
                        .iter()
                        .filter(|t| t.cluster == s.cluster)
                        .count()
                        == 1
            })
            .map(|s| (s.region, s.cluster))
            .expect("a segment alone in its cluster")
    };
    h.state_mut().state_mut().select_segment(region, false);
    h.run_steps(2);
    assert!(h.get_by_label("Split").accesskit_node().is_disabled());
    h.get_by_value("move to…").click();
    h.run_steps(2);
    assert!(h.query_by_label(&format!("cluster {own}")).is_none());
    assert!(h.query_by_label(&format!("cluster {cluster}")).is_none());
    let other = walls(&h)
        .into_iter()
        .find(|(r, g)| matches!(r, WallRef::Region(_)) && g.cluster != own)
        .map(|(_, g)| g.cluster)
        .unwrap();
    h.get_by_label(&format!("cluster {other}"));
}

/// Dragging a wall's end at a corner moves the corner: the wall sharing it follows, and
/// the outline keeps its lines and junctions (it used to open: the other wall jumped back
/// and left a gap).
#[test]
fn an_end_dragged_at_a_corner_moves_the_corner() {
    use roomlayout::app::birdseye::{Tool, corner_partner};
    use roomlayout::model::Edit;
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), egui::Key::E);
    assert_eq!(h.state().birdseye().tool, Tool::EditWalls);
    let before = layout(&h);
    let upp = units_per_point(&h);
    let all = walls(&h);
    // The longest wall with an end at a corner, shortened by 25 points at that end.
    let (dragged, end, partner, g) = all
        .iter()
        .flat_map(|(r, g)| (0..2).map(move |e| (*r, e, *g)))
        .filter_map(|(r, e, g)| corner_partner(&all, r, e).map(|p| (r, e, p, g)))
        .max_by(|a, b| a.3.length().total_cmp(&b.3.length()))
        .expect("a wall end at a corner");
    let at = g.ends()[end];
    let inwards = (g.ends()[1 - end] - at).normalize();
    drag_plan(&mut h, at, at + inwards * 25.0 * upp, egui::Modifiers::ALT);
    no_error(&h);
    let Edit::MoveWallEnd { with, .. } = last_edit(&h) else {
        panic!("{:?}", last_edit(&h))
    };
    assert_eq!(
        with,
        Some(partner),
        "{:?} dragging {dragged:?} end {end}",
        last_edit(&h)
    );
    let after = layout(&h);
    assert_eq!(after.lines.len(), before.lines.len());
    assert_eq!(after.junctions.len(), before.junctions.len());
    let moved_end = wall(&h, dragged).ends()[end];
    assert!(moved_end.distance(at) > 10.0 * upp, "the end moved");
    assert!(
        wall(&h, partner)
            .ends()
            .iter()
            .any(|e| e.distance(moved_end) < 1e-9),
        "the corner is still shared"
    );
    let status = h.state().state().status.clone().unwrap();
    assert!(status.contains("following"), "{status}");
}

/// "Not a plane" on a wall's only region says, as it happens, that it removes that wall
/// and opens the outline (a warning in the status bar), and every other cluster keeps its
/// id and so its colour; a wall drawn far outside the room is said to meet no other.
#[test]
fn an_edit_that_removes_a_wall_says_so_and_colours_stay() {
    use roomlayout::model::{Edit, WallRef};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    let clusters = h.state().state().result.as_ref().unwrap().clusters.clone();
    let lone = clusters
        .segments
        .iter()
        .find(|s| {
            clusters
                .segments
                .iter()
                .filter(|t| t.cluster == s.cluster)
                .count()
                == 1
        })
        .map(|s| s.region)
        .expect("a wall seen by one region only");
    h.run_steps(2);
    let pos = h.state().view_textures().region_screen_pos(lone).unwrap();
    click_at(
        &mut h,
        pos,
        egui::PointerButton::Secondary,
        egui::Modifiers::NONE,
    );
    h.get_by_label("not a plane").click();
    h.run_steps(3);
    no_error(&h);
    let state = h.state().state();
    let status = state.status.clone().unwrap();
    assert!(
        status.contains(&format!(
            "removes the wall of view {} region {}",
            lone.view, lone.region
        )),
        "{status}"
    );
    assert!(status.contains("the outline now has "), "{status}");
    assert!(state.status_warns);
    assert!(state.message_log().last().unwrap().warning);
    let after = &state.result.as_ref().unwrap().clusters;
    for s in &after.segments {
        let was = clusters
            .segments
            .iter()
            .find(|t| t.region == s.region)
            .unwrap();
        assert_eq!(
            s.cluster, was.cluster,
            "{:?} kept its cluster's colour",
            s.region
        );
    }
    // The status bar shows it as a warning.
    h.get_by_label_contains("warning: view");
    // A wall drawn far from every other.
    let id = h.state().state().next_drawn_id();
    h.state_mut()
        .state_mut()
        .edit(Edit::AddWall {
            id,
            from: [40.0, 40.0],
            to: [41.0, 40.0],
        })
        .unwrap();
    h.run_steps(2);
    let status = h.state().state().status.clone().unwrap();
    assert!(
        status.contains(&format!(
            "drawn wall {id} meets no other wall: the outline closes across to it"
        )),
        "{status}"
    );
    assert!(h.state().state().status_warns);
    // Undone, the wall comes back and the undo says what it changed back; a plain status
    // again (nothing lost).
    h.state_mut().state_mut().undo().unwrap();
    h.state_mut().state_mut().undo().unwrap();
    h.run_steps(2);
    let status = h.state().state().status.clone().unwrap();
    assert!(status.starts_with("undid: view"), "{status}");
    assert!(status.contains("the outline now has "), "{status}");
    assert!(!h.state().state().status_warns);
    assert!(walls(&h).iter().any(|(w, _)| *w == WallRef::Region(lone)));
}

/// Every wall end of the layout lies inside the plan's frame.
fn plan_shows_every_wall(h: &App) -> bool {
    let frame = *h.state().birdseye().transform.unwrap().frame();
    walls(h)
        .iter()
        .flat_map(|(_, g)| g.ends())
        .all(|p| frame.contains(screen(h, p)))
}

fn wheel(h: &mut App, at: egui::Pos2, points: f32) {
    h.event(egui::Event::PointerMoved(at));
    for _ in 0..10 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, points / 10.0),
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Wheel,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    h.run_steps(30);
}

/// The wheel zooms the plan about the pointer; a room opened again is fitted once its
/// layout is there (it used to keep the previous zoom and lie off screen), and so is the
/// plan on Home and on its Fit button, in the edit walls tool too (which otherwise holds
/// the plan still).
#[test]
fn a_room_opened_is_fitted_and_home_refits_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), egui::Key::E);
    assert!(plan_shows_every_wall(&h), "fitted on the first run");
    let before = units_per_point(&h);
    let corner = walls(&h)[0].1.ends()[0];
    let at = screen(&h, corner);
    wheel(&mut h, at, 1500.0);
    let zoomed = units_per_point(&h);
    assert!(
        zoomed < before / 3.0,
        "the wheel zooms in: {before} → {zoomed}"
    );
    assert!(
        (screen(&h, corner) - at).length() < 10.0,
        "about the pointer: {:?} vs {at:?}",
        screen(&h, corner)
    );
    assert!(!plan_shows_every_wall(&h));
    // Home fits the plan again.
    h.key_press(egui::Key::Home);
    h.run_steps(3);
    assert!(plan_shows_every_wall(&h), "Home refits the plan");
    assert_eq!(
        h.state().state().status.as_deref(),
        Some("every panel fitted to the room")
    );
    // So does the Fit button.
    wheel(&mut h, at, 1500.0);
    assert!(!plan_shows_every_wall(&h));
    h.get_by_label("Fit").click();
    h.run_steps(3);
    assert!(plan_shows_every_wall(&h), "Fit refits the plan");
    // Zoomed in, then the demo room opened again: fitted once its run is in.
    wheel(&mut h, at, 1500.0);
    assert!(!plan_shows_every_wall(&h));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::D);
    h.run_steps(2);
    settle(&mut h);
    h.run_steps(3);
    assert!(plan_shows_every_wall(&h), "a room opened is fitted");
}

/// Where no file dialog can appear (no desktop portal on a session bus, no zenity: CI, a
/// bare X server), Open with an empty path says so with the fix and hands the keyboard to
/// the path field, instead of doing nothing. Elsewhere a real dialog would open, so the
/// test only runs where none can (the decision itself is unit-tested in app::jobs).
#[test]
fn open_with_no_dialog_available_says_so_and_takes_a_typed_path() {
    let has_bus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some()
        || std::env::var_os("XDG_RUNTIME_DIR")
            .is_some_and(|d| std::path::Path::new(&d).join("bus").exists());
    let has_zenity = std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join("zenity").is_file()));
    if has_bus || has_zenity {
        eprintln!(
            "a file dialog could open here (session bus {has_bus}, zenity {has_zenity}): skipped"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    h.get_by_label("Open").click();
    for _ in 0..200 {
        h.step();
        if h.state().state().error.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    h.run_steps(3);
    let error = h
        .state()
        .state()
        .error
        .clone()
        .expect("the window says why");
    assert!(error.contains("no file dialog could be shown"), "{error}");
    assert!(error.contains("type the path in the field"), "{error}");
    let field = h.get_by_role_and_label(egui::Role::TextInput, "path");
    assert!(field.is_focused(), "the path field takes the keyboard");
}

/// A drag that would be refused (an end dragged free across another wall) says why over
/// the plan while the pointer is still down, inside the plan where it can be read (it
/// used to sit under the plan, clipped away).
#[test]
fn a_refusal_during_a_drag_is_shown_over_the_plan() {
    use roomlayout::model::Edit;
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), egui::Key::E);
    // An end that, dragged free along its wall, would make the wall cross another.
    let upp = units_per_point(&h);
    let (from, to) = walls(&h)
        .into_iter()
        .flat_map(|(r, g)| (0..2).map(move |e| (r, e, g)))
        .find_map(|(wall, end, g)| {
            let sign = if end == 1 { 1.0 } else { -1.0 };
            (4..60).find_map(|k| {
                let by = sign * k as f64 * 5.0 * upp;
                let along = if end == 1 { g.extent.1 } else { g.extent.0 } + by;
                let edit = Edit::MoveWallEnd {
                    wall,
                    end,
                    along,
                    with: None,
                };
                let err = h.state().state().preview(&edit).err()?;
                err.contains("would cross").then(|| {
                    let at = g.ends()[end];
                    (at, at + g.direction * by)
                })
            })
        })
        .expect("an end that would cross a wall when dragged free");
    let modifiers = egui::Modifiers::COMMAND | egui::Modifiers::ALT;
    let (a, b) = (screen(&h, from), screen(&h, to));
    press_and_move(&mut h, a, b, modifiers, 8);
    h.run_steps(2);
    let plan = *h.state().birdseye().transform.unwrap().frame();
    let label = h.get_by_label_contains("refused:");
    assert!(
        plan.contains_rect(label.rect()),
        "the reason lies inside the plan: {:?} in {plan:?}",
        label.rect()
    );
    h.event(egui::Event::PointerButton {
        pos: b,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers,
    });
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.run_steps(3);
    let error = h
        .state()
        .state()
        .error
        .clone()
        .expect("the refusal stays said");
    assert!(error.contains("would cross"), "{error}");
    assert!(h.query_by_label_contains("refused:").is_none());
}

/// The plan's labels (every wall's length, a measurement between a wall's two ends) sit
/// beside their lines: no label box is crossed by a wall and none overlaps another (the
/// measurement's used to sit on the wall's length: "7.47.42 u").
#[test]
fn the_plans_labels_sit_beside_their_lines_and_never_overlap() {
    use roomlayout::geom::{LabelBox, segment_hits_box};
    let dir = tempfile::tempdir().unwrap();
    let mut h = plan_with_tool(dir.path(), egui::Key::D);
    let all = walls(&h);
    // The longest wall, measured end to end: its two labels would coincide.
    let (_, g) = all
        .iter()
        .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
        .unwrap();
    for end in g.ends() {
        let at = screen(&h, end);
        click_at(
            &mut h,
            at,
            egui::PointerButton::Primary,
            egui::Modifiers::NONE,
        );
    }
    assert_eq!(h.state().birdseye().measure.len(), 2);
    h.run_steps(3);
    let labels = h.state().birdseye().labels.clone();
    assert_eq!(
        labels
            .iter()
            .filter(|(n, _)| n.starts_with("length "))
            .count(),
        all.len(),
        "{labels:?}"
    );
    assert!(
        labels.iter().any(|(n, _)| n == "measured length"),
        "{labels:?}"
    );
    let as_box = |r: &egui::Rect| LabelBox {
        min: DVec2::new(r.min.x as f64, r.min.y as f64),
        max: DVec2::new(r.max.x as f64, r.max.y as f64),
    };
    for (i, (name, rect)) in labels.iter().enumerate() {
        let area = as_box(rect);
        for (w, g) in &all {
            let [a, b] = g.ends().map(|p| {
                let s = screen(&h, p);
                DVec2::new(s.x as f64, s.y as f64)
            });
            assert!(
                !segment_hits_box(a, b, &area.grown(4.5)),
                "{name} at {rect:?} lies on {w:?}"
            );
        }
        for (other, r) in &labels[..i] {
            assert!(!area.overlaps(&as_box(r)), "{name} overlaps {other}");
        }
    }
}

/// Once a camera's height gives the scale, the level fields show metres (as every other
/// length), and a floor level typed in metres moves the floor by that many metres while
/// the ceiling stays where it was in metres (it used to rescale the room).
#[test]
fn the_level_fields_show_metres_and_keep_the_scale() {
    use roomlayout::model::{Edit, Surface};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    settle(&mut h);
    h.get_by_label("Bird's-eye").click();
    h.run_steps(3);
    h.get_by_value("0.00 u");
    let field = h.get_by_role_and_label(egui::Role::TextInput, "at");
    field.focus();
    field.type_text("1.5");
    h.run_steps(2);
    h.get_by_label("Set height").click();
    h.run_steps(3);
    no_error(&h);
    let before = layout(&h);
    let k = before
        .metres_per_unit
        .expect("the camera height gives the scale");
    let ceiling_m = (before.ceiling_y.unwrap() - before.floor_y.unwrap()) * k;
    assert!(
        h.query_by_value("0.00 u").is_none(),
        "the floor's field is in metres now"
    );
    // The ceiling's field (to its 3 decimals) in metres.
    let ceiling_shown = format!("{:.3} m", before.ceiling_y.unwrap() * k);
    h.get_by_value(&ceiling_shown);
    // The floor set to 0.2 m (as the field gives it: metres over the scale).
    h.state_mut()
        .state_mut()
        .edit(Edit::SetHeight {
            surface: Surface::Floor,
            y: 0.2 / k,
        })
        .unwrap();
    h.run_steps(3);
    no_error(&h);
    // The ceiling stays where it was, in metres.
    h.get_by_value(&ceiling_shown);
    h.get_by_value("0.20 m");
    let after = layout(&h);
    assert!(
        (after.metres_per_unit.unwrap() - k).abs() < 1e-12,
        "the scale stays"
    );
    assert!(
        ((after.ceiling_y.unwrap() - after.floor_y.unwrap()) * k - (ceiling_m - 0.2)).abs() < 1e-6,
        "the ceiling stays where it was"
    );
}
