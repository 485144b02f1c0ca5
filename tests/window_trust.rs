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
    let mut h = harness(dir.path());
    settle(&mut h);
    h.get_by_label("Bird's-eye").click();
    h.run_steps(2);
    h.key_press(egui::Key::E);
    h.run_steps(3);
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
