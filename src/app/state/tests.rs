#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use super::*;

/// A two-room flat run once: the state shows room 1, switches to room 2 with its own
/// edit list, keeps both rooms' edits in the session and in a reopened one, and exports
/// both rooms with room 2 as the file's own layout.
#[test]
fn a_flat_is_inspected_and_edited_room_by_room() {
    use crate::synth::{Shape, SynthOptions, generate_flat};
    let options = SynthOptions {
        views: 4..=4,
        width: 640,
        height: 360,
        focal_px: 381.0,
        shapes: vec![Shape::Rectangle],
        ..SynthOptions::default()
    };
    let room = generate_flat(3, 0, &options, 2)
        .unwrap()
        .to_room_input()
        .unwrap();
    let output = crate::pipeline::run(
        &room,
        &RunOptions::default(),
        &|_, _| {},
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(
        output.room_count(),
        2,
        "{:?}",
        output
            .rooms()
            .iter()
            .map(|r| r.0.to_vec())
            .collect::<Vec<_>>()
    );
    let dir = tempfile::tempdir().unwrap();
    let mut state = AppState::new(dir.path().join("s.roomlayout.json"), dir.path().join("out"));
    let loaded = Loaded {
        input: SessionInput::Path {
            path: dir.path().join("flat"),
        },
        room: Arc::new(room),
        source: Arc::new(InputSource::Photos),
    };
    state.set_loaded(loaded.clone(), None);
    state.set_output(output.clone());
    let rooms = state.rooms();
    assert_eq!(rooms.len(), 2);
    assert_eq!(state.active_room, 0);
    let shown = |s: &AppState| s.result.as_ref().unwrap().output.room_views.clone();
    assert_eq!(shown(&state), rooms[0]);
    // An edit on room 1: a wall marked as not a wall.
    let first_wall = |s: &AppState| s.result.as_ref().unwrap().clusters.segments[0].region;
    let walls = |s: &AppState| s.result.as_ref().unwrap().layout.counts().0;
    let room1_walls = walls(&state);
    let region1 = first_wall(&state);
    state.edit(Edit::NotWall { region: region1 }).unwrap();
    assert_eq!(state.history.applied().len(), 1);
    // Room 2: its own views and clusters, no edits yet; an edit of room 1's views is refused.
    state.select_room(1).unwrap();
    assert_eq!(state.active_room, 1);
    assert_eq!(shown(&state), rooms[1]);
    assert!(state.history.applied().is_empty());
    let region2 = first_wall(&state);
    assert!(rooms[1].contains(&region2.view));
    state.edit(Edit::NotWall { region: region2 }).unwrap();
    assert!(state.edit(Edit::Split { region: region1 }).is_err());
    // The session holds both rooms' edits.
    let session = state.session().unwrap();
    assert_eq!(session.room, 1);
    assert_eq!(session.edits, vec![Edit::NotWall { region: region2 }]);
    assert_eq!(session.other_rooms.len(), 1);
    assert_eq!(session.other_rooms[0].room, 0);
    assert_eq!(
        session.other_rooms[0].edits,
        vec![Edit::NotWall { region: region1 }]
    );
    // Export: both rooms, each as edited; the file's own layout is room 2's.
    let exported = state.export().unwrap();
    let file = crate::io::export::read_layout_file(&exported.join("layout.json")).unwrap();
    assert_eq!(file.rooms.len(), 2);
    assert_eq!(file.room, 1);
    assert_eq!(file.rooms[1].planes, file.planes);
    assert_eq!(file.edits, vec![Edit::NotWall { region: region2 }]);
    let room1_exported = file.rooms[0]
        .planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .count();
    // Back to room 1: its edit is there again.
    state.select_room(0).unwrap();
    assert_eq!(
        state.history.applied(),
        &[Edit::NotWall { region: region1 }]
    );
    assert_eq!(walls(&state), room1_exported);
    // A reopened session puts every room's edits back after the run.
    let mut reopened = AppState::new(
        dir.path().join("t.roomlayout.json"),
        dir.path().join("out2"),
    );
    reopened.set_loaded(loaded, Some(session));
    reopened.set_output(output);
    assert_eq!(reopened.active_room, 1);
    assert_eq!(
        reopened.history.applied(),
        &[Edit::NotWall { region: region2 }]
    );
    reopened.select_room(0).unwrap();
    assert_eq!(
        reopened.history.applied(),
        &[Edit::NotWall { region: region1 }]
    );
    assert!(room1_walls >= walls(&reopened));
    assert!(reopened.select_room(2).is_err());
}
