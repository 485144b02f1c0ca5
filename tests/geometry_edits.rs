#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Geometry edits on a real run of the demo room: moving, turning, shortening, drawing
//! and deleting walls, setting the floor and ceiling heights and giving a known length
//! change the assembled layout as they say; impossible ones are refused with the reason
//! and change nothing; sessions keep them.

mod common;

use common::demo_run;
use roomlayout::edit::{History, edited_layout};
use roomlayout::io::session::{SessionFile, SessionInput, parse_session, write_session};
use roomlayout::model::{
    DoorSwing, Edit, Layout, LayoutPlane, Opening, OpeningKind, PlaneKind, RegionKind, RunOptions,
    Surface, WallEnd, WallRef,
};
use roomlayout::pipeline::RunOutput;
use roomlayout::pipeline::edited_run;

fn layout(out: &RunOutput, edits: &[Edit]) -> roomlayout::Result<Layout> {
    edited_layout(
        &out.views,
        &out.clusters,
        out.scene.scale,
        &out.thresholds,
        edits,
    )
    .map(|(_, l)| l)
}

/// The reason `edits` are refused.
fn refused(out: &RunOutput, edits: &[Edit]) -> String {
    layout(out, edits).unwrap_err().to_string()
}

fn walls(layout: &Layout) -> Vec<&LayoutPlane> {
    layout
        .planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .collect()
}

fn wall_ref(plane: &LayoutPlane) -> WallRef {
    match plane.wall.unwrap().drawn {
        Some(id) => WallRef::Drawn(id),
        None => WallRef::Region(plane.members[0]),
    }
}

/// The wall holding `wall`'s first member (or the drawn wall) in `layout`.
fn find(layout: &Layout, wall: WallRef) -> &LayoutPlane {
    walls(layout)
        .into_iter()
        .find(|p| match wall {
            WallRef::Region(r) => p.members.contains(&r),
            WallRef::Drawn(id) => p.wall.unwrap().drawn == Some(id),
        })
        .unwrap()
}

fn length(plane: &LayoutPlane) -> f64 {
    let g = plane.wall.unwrap();
    g.extent.1 - g.extent.0
}

#[test]
fn moving_a_wall_moves_it_and_its_corners_follow() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let target = walls(&base)[0];
    let wall = wall_ref(target);
    let before = target.wall.unwrap();
    let moved = layout(&out, &[Edit::MoveWall { wall, offset: 0.25 }]).unwrap();
    let after = find(&moved, wall).wall.unwrap();
    assert!((after.position - (before.position + 0.25)).abs() < 1e-9);
    assert_eq!(after.direction, before.direction);
    // Every corner line of the moved wall lies on its new line.
    let plane = find(&moved, wall).id;
    let on_line = moved
        .lines
        .iter()
        .filter(|l| l.planes.contains(&plane))
        .flat_map(|l| l.endpoints)
        .all(|p| find(&moved, wall).plane.signed_distance(p).abs() < 1e-6);
    assert!(on_line);
    // The neighbours at its corners changed length by the move (the demo room is
    // Manhattan: they are perpendicular to it).
    let neighbours: Vec<usize> = moved
        .lines
        .iter()
        .filter(|l| l.planes.contains(&plane))
        .map(|l| {
            if l.planes[0] == plane {
                l.planes[1]
            } else {
                l.planes[0]
            }
        })
        .filter(|&p| moved.planes[p].kind == PlaneKind::Wall)
        .collect();
    assert!(!neighbours.is_empty());
    for n in neighbours {
        let r = wall_ref(&moved.planes[n]);
        let change = length(find(&moved, r)) - length(find(&base, r));
        assert!((change.abs() - 0.25).abs() < 1e-6, "{change}");
    }
    // Moving back is the original layout.
    let back = layout(
        &out,
        &[
            Edit::MoveWall { wall, offset: 0.25 },
            Edit::MoveWall {
                wall,
                offset: -0.25,
            },
        ],
    )
    .unwrap();
    assert!((find(&back, wall).wall.unwrap().position - before.position).abs() < 1e-9);
}

/// An end at a corner, shortened along its wall (the L's inner corner, as the window
/// drags it): the wall sharing the corner follows, the corner stays shared, and the
/// layout keeps its lines and junctions; freed of the corner, the other wall stays.
#[test]
fn an_end_moved_at_a_corner_takes_the_other_wall_with_it() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let shared = |a: &LayoutPlane, e: usize| {
        let at = a.wall.unwrap().ends()[e];
        walls(&base)
            .into_iter()
            .find(|b| b.id != a.id && b.wall.unwrap().ends().iter().any(|x| x.distance(at) < 1e-9))
    };
    let mut tried = 0;
    for a in walls(&base) {
        for end in 0..2 {
            let Some(b) = shared(a, end) else { continue };
            let g = a.wall.unwrap();
            let along = if end == 0 {
                g.extent.0 + 0.15 * g.length()
            } else {
                g.extent.1 - 0.15 * g.length()
            };
            let edit = |with| Edit::MoveWallEnd {
                wall: wall_ref(a),
                end,
                along,
                with,
            };
            // Some corners cannot move this far (the other wall would cross a third):
            // refused with the reason, as the window shows it.
            let Ok(moved) = layout(&out, &[edit(Some(wall_ref(b)))]) else {
                continue;
            };
            tried += 1;
            let ga = find(&moved, wall_ref(a)).wall.unwrap();
            let gb = find(&moved, wall_ref(b)).wall.unwrap();
            let corner =
                g.direction * along + glam::DVec2::new(-g.direction.y, g.direction.x) * g.position;
            assert!(
                ga.ends().iter().any(|x| x.distance(corner) < 1e-9),
                "the end is where it was put: {:?} vs {corner}",
                ga.ends()
            );
            assert!(
                gb.ends().iter().any(|x| x.distance(corner) < 1e-9),
                "the other wall's end follows to {corner}: {:?}",
                gb.ends()
            );
            assert_eq!(moved.lines.len(), base.lines.len());
            assert_eq!(moved.junctions.len(), base.junctions.len());
            assert_eq!(
                moved.measurements().open_gaps,
                base.measurements().open_gaps
            );
            // Free of its corner, the other wall keeps its place.
            let freed = layout(&out, &[edit(None)]).unwrap();
            let gb_freed = find(&freed, wall_ref(b)).wall.unwrap();
            assert!(
                (gb_freed.position - b.wall.unwrap().position).abs() < 1e-9,
                "{gb_freed:?}"
            );
        }
    }
    assert!(tried >= 2, "corners moved: {tried}");
}

#[test]
fn turning_shortening_drawing_and_deleting_walls() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let n = walls(&base).len();
    let wall = wall_ref(walls(&base)[1]);
    let before = find(&base, wall).wall.unwrap();

    let turned = layout(
        &out,
        &[Edit::RotateWall {
            wall,
            angle_rad: 0.05,
        }],
    )
    .unwrap();
    let direction = find(&turned, wall).wall.unwrap().direction;
    assert!((direction.angle_to(before.direction).abs() - 0.05).abs() < 1e-9);

    let along = before.extent.1 - 0.4;
    let shortened = layout(
        &out,
        &[Edit::MoveWallEnd {
            wall,
            end: 1,
            along,
            with: None,
        }],
    )
    .unwrap();
    let g = find(&shortened, wall).wall.unwrap();
    assert!((g.extent.1 - along).abs() < 1e-9, "{:?}", g.extent);

    let deleted = layout(&out, &[Edit::DeleteWall { wall }]).unwrap();
    assert_eq!(walls(&deleted).len(), n - 1);
    assert!(
        walls(&deleted)
            .iter()
            .all(|p| !p.members.contains(&before_member(&base, wall)))
    );

    // Draw the deleted wall back by hand, end to end.
    let (a, b) = (
        before.direction * before.extent.0 + normal(before.direction) * before.position,
        before.direction * before.extent.1 + normal(before.direction) * before.position,
    );
    let redrawn = layout(
        &out,
        &[
            Edit::DeleteWall { wall },
            Edit::AddWall {
                id: 0,
                from: [a.x, a.y],
                to: [b.x, b.y],
            },
        ],
    )
    .unwrap();
    assert_eq!(walls(&redrawn).len(), n);
    let drawn = find(&redrawn, WallRef::Drawn(0));
    assert!(drawn.members.is_empty());
    assert!((drawn.wall.unwrap().position.abs() - before.position.abs()).abs() < 1e-6);
    // Its normal faces the room, as the detected wall's did.
    assert!(drawn.plane.normal.dot(find(&base, wall).plane.normal) > 0.99);
}

fn normal(d: glam::DVec2) -> glam::DVec2 {
    glam::DVec2::new(-d.y, d.x)
}

fn before_member(layout: &Layout, wall: WallRef) -> roomlayout::model::RegionRef {
    find(layout, wall).members[0]
}

#[test]
fn heights_and_a_known_length() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let (floor, ceiling) = (base.floor_y.unwrap(), base.ceiling_y.unwrap());
    let raised = layout(
        &out,
        &[Edit::SetHeight {
            surface: Surface::Ceiling,
            y: ceiling + 0.3,
        }],
    )
    .unwrap();
    assert!((raised.ceiling_y.unwrap() - (ceiling + 0.3)).abs() < 1e-12);
    assert_eq!(raised.floor_y, base.floor_y);
    for w in walls(&raised) {
        assert!((w.wall.unwrap().height.1 - (ceiling + 0.3)).abs() < 1e-12);
    }
    let err = refused(
        &out,
        &[Edit::SetHeight {
            surface: Surface::Ceiling,
            y: floor - 0.1,
        }],
    );
    assert!(err.contains("ceiling") && err.contains("floor"), "{err}");

    let wall = wall_ref(walls(&base)[0]);
    let measured = layout(
        &out,
        &[Edit::SetKnownLength {
            wall,
            length_m: 3.2,
        }],
    )
    .unwrap();
    let factor = measured.metres_per_unit.unwrap();
    assert!((length(find(&measured, wall)) * factor - 3.2).abs() < 1e-9);
    // The scale stays what the known length made it when the measured wall is deleted
    // afterwards (it was measured with the edits of its moment).
    let deleted = layout(
        &out,
        &[
            Edit::SetKnownLength {
                wall,
                length_m: 3.2,
            },
            Edit::DeleteWall { wall },
        ],
    )
    .unwrap();
    assert_eq!(walls(&deleted).len() + 1, walls(&measured).len());
    assert_eq!(deleted.metres_per_unit, Some(factor));
    for bad in [0.0, -1.0, f64::NAN] {
        let err = refused(
            &out,
            &[Edit::SetKnownLength {
                wall,
                length_m: bad,
            }],
        );
        assert!(err.contains("positive number of metres"), "{err}");
    }
}

#[test]
fn impossible_geometry_is_refused_with_the_reason() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let wall = wall_ref(walls(&base)[0]);
    let g = find(&base, wall).wall.unwrap();
    // An end past the other end: no length.
    let err = refused(
        &out,
        &[Edit::MoveWallEnd {
            wall,
            end: 1,
            along: g.extent.0,
            with: None,
        }],
    );
    assert!(err.contains("no length"), "{err}");
    // A wall drawn straight through the room crosses the walls it passes.
    let centre: glam::DVec2 = walls(&base)
        .iter()
        .map(|p| {
            let w = p.wall.unwrap();
            w.direction * (w.extent.0 + w.extent.1) / 2.0 + normal(w.direction) * w.position
        })
        .sum::<glam::DVec2>()
        / walls(&base).len() as f64;
    let far = 100.0 * g.direction;
    let err = refused(
        &out,
        &[Edit::AddWall {
            id: 3,
            from: [(centre - far).x, (centre - far).y],
            to: [(centre + far).x, (centre + far).y],
        }],
    );
    assert!(err.contains("drawn wall 3 would cross"), "{err}");
    // A wall that is not there, a drawn id used twice, two equal ends.
    let err = refused(
        &out,
        &[Edit::DeleteWall {
            wall: WallRef::Drawn(7),
        }],
    );
    assert!(err.contains("drawn wall 7 is not in the layout"), "{err}");
    let add = Edit::AddWall {
        id: 1,
        from: [0.0, 0.0],
        to: [0.0, 0.0],
    };
    let err = refused(&out, &[add]);
    assert!(err.contains("two different ends"), "{err}");
}

#[test]
fn every_edit_kind_round_trips_through_a_session_and_replays_in_the_history() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let wall = wall_ref(walls(&base)[0]);
    let other = wall_ref(walls(&base)[2]);
    let edits = vec![
        Edit::MoveWall { wall, offset: 0.1 },
        Edit::RotateWall {
            wall: other,
            angle_rad: 0.02,
        },
        Edit::SetHeight {
            surface: Surface::Floor,
            y: base.floor_y.unwrap() - 0.05,
        },
        Edit::SetKnownLength {
            wall,
            length_m: 4.0,
        },
    ];
    let edited = layout(&out, &edits).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("geometry.roomlayout.json");
    let mut session = SessionFile::new(SessionInput::Demo, RunOptions::default());
    session.edits = edits.clone();
    session.undone = vec![
        Edit::DeleteWall { wall: other },
        Edit::AddWall {
            id: 0,
            from: [0.0, 0.0],
            to: [1.0, 0.0],
        },
        Edit::MoveWallEnd {
            wall,
            end: 0,
            along: 0.5,
            with: None,
        },
        Edit::SetKnownDistance {
            from: WallEnd { wall, end: 0 },
            to: WallEnd {
                wall: other,
                end: 1,
            },
            length_m: 2.5,
        },
        Edit::SetCameraHeight {
            view: 1,
            height_m: 1.5,
        },
        Edit::SetKind {
            region: walls(&base)[1].members[0],
            kind: RegionKind::NotPlane,
        },
    ];
    write_session(&path, &session).unwrap();
    let back = parse_session(&path, &std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(back, session);
    assert_eq!(layout(&out, &back.edits).unwrap(), edited);
    // Undo all, redo all: the same layouts.
    let mut history = History::new(edits.clone(), Vec::new());
    while history.undo().is_some() {}
    assert_eq!(layout(&out, history.applied()).unwrap(), base);
    while history.redo().is_some() {}
    assert_eq!(layout(&out, history.applied()).unwrap(), edited);
}

/// A session written before geometry edits existed (cluster edits only) still opens.
#[test]
fn a_session_from_before_geometry_edits_opens() {
    let options = serde_json::to_string(&RunOptions::default()).unwrap();
    let text = format!(
        r#"{{
  "format": "roomlayout.session",
  "version": 1,
  "input": {{"kind": "demo"}},
  "options": {options},
  "edits": [{{"op": "merge", "regions": [{{"view": 0, "region": 1}}, {{"view": 1, "region": 2}}]}}],
  "undone": [{{"op": "not_wall", "region": {{"view": 2, "region": 0}}}}]
}}"#
    );
    let session = parse_session(std::path::Path::new("old.roomlayout.json"), text.as_bytes());
    let session = session.unwrap();
    assert_eq!(session.edits.len(), 1);
    assert_eq!(session.undone.len(), 1);
}

/// The export holds the edited walls: `layout.json` marks the drawn wall and the scale,
/// `floorplan.dxf` read back with the `dxf` crate has one line per wall, on its layer,
/// of the wall's length in metres, and `floorplan.svg` names every length.
#[test]
fn the_export_and_the_floor_plan_hold_the_edited_walls() {
    let room = roomlayout::synth::demo_room().unwrap();
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let deleted = wall_ref(walls(&base)[0]);
    let g = find(&base, deleted).wall.unwrap();
    let at = |along: f64| g.direction * along + normal(g.direction) * g.position;
    let (a, b) = (at(g.extent.0), at(g.extent.1));
    let measured = wall_ref(walls(&base)[1]);
    let edits = vec![
        Edit::DeleteWall { wall: deleted },
        Edit::AddWall {
            id: 0,
            from: [a.x, a.y],
            to: [b.x, b.y],
        },
        Edit::SetKnownLength {
            wall: measured,
            length_m: 3.2,
        },
    ];
    let edited = layout(&out, &edits).unwrap();
    let factor = edited.metres_per_unit.unwrap();
    let dir = tempfile::tempdir().unwrap();
    roomlayout::io::export::write_layout(dir.path(), &edited, &room, &out.scene, &edits, None)
        .unwrap();

    let file = roomlayout::io::export::read_layout_file(&dir.path().join("layout.json")).unwrap();
    assert_eq!(file.metres_per_unit, Some(factor));
    assert_eq!(file.edits, edits);
    let drawn: Vec<_> = file
        .planes
        .iter()
        .filter(|p| p.source == roomlayout::io::export::PlaneSource::Drawn)
        .collect();
    assert_eq!(drawn.len(), 1);
    assert_eq!(drawn[0].wall.unwrap().drawn, Some(0));
    assert!(drawn[0].members.is_empty());

    let drawing = dxf::Drawing::load_file(dir.path().join("floorplan.dxf")).unwrap();
    assert_eq!(
        drawing.header.default_drawing_units,
        dxf::enums::Units::Meters
    );
    let mut lines: Vec<(String, f64)> = drawing
        .entities()
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::Line(l) => Some((
                e.common.layer.clone(),
                ((l.p2.x - l.p1.x).powi(2) + (l.p2.y - l.p1.y).powi(2)).sqrt(),
            )),
            _ => None,
        })
        .collect();
    let mut expected: Vec<(String, f64)> = walls(&edited)
        .iter()
        .map(|p| {
            let layer = if p.wall.unwrap().drawn.is_some() {
                "walls_drawn"
            } else {
                "walls"
            };
            (layer.to_string(), length(p) * factor)
        })
        .collect();
    let by_length = |x: &(String, f64), y: &(String, f64)| x.1.total_cmp(&y.1);
    lines.sort_by(by_length);
    expected.sort_by(by_length);
    assert_eq!(lines.len(), expected.len());
    for (line, want) in lines.iter().zip(&expected) {
        assert_eq!(line.0, want.0);
        assert!((line.1 - want.1).abs() < 1e-6, "{line:?} vs {want:?}");
    }
    // The measured wall is 3.20 m on the plan.
    assert!(lines.iter().any(|l| (l.1 - 3.2).abs() < 1e-6));

    let svg = std::fs::read_to_string(dir.path().join("floorplan.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    assert_eq!(svg.matches("id=\"wall-").count(), expected.len());
    assert!(svg.contains("3.20 m"), "{svg}");
    assert!(svg.contains("stroke-dasharray"), "the drawn wall is dashed");
    assert!(svg.contains("id=\"scale-bar\""));
}

/// A camera's height or a distance between two wall ends makes the layout metric; kind
/// edits run g1 and g2 again (a wall region that is no plane leaves its cluster; one
/// called a floor while its plane is vertical is refused with the reason); the floor
/// area and perimeter are the outline's, in metres once the scale is known.
#[test]
fn scale_from_a_camera_or_two_corners_kinds_and_measurements() {
    let out = demo_run();
    let mut cache = None;
    let (_, base) = edited_run(&out, &[], &mut cache).unwrap();
    // A camera 1.5 m over the floor.
    let camera_y = base
        .world_from_layout
        .inverse()
        .transform_point(out.views[1].camera_centre)
        .y;
    let height = camera_y - base.floor_y.unwrap();
    assert!(height > 0.0);
    let (_, metric) = edited_run(
        &out,
        &[Edit::SetCameraHeight {
            view: 1,
            height_m: 1.5,
        }],
        &mut cache,
    )
    .unwrap();
    let k = metric.metres_per_unit.unwrap();
    assert!((k * height - 1.5).abs() < 1e-9, "{}", k * height);
    // Moving the floor afterwards keeps the scale the camera gave: the ceiling height
    // changes by what the floor moved, the area not at all.
    let lowered = base.floor_y.unwrap() - 0.2;
    let (_, moved) = edited_run(
        &out,
        &[
            Edit::SetCameraHeight {
                view: 1,
                height_m: 1.5,
            },
            Edit::SetHeight {
                surface: Surface::Floor,
                y: lowered,
            },
        ],
        &mut cache,
    )
    .unwrap();
    assert!((moved.metres_per_unit.unwrap() - k).abs() < 1e-12);
    let (before, after) = (metric.measurements(), moved.measurements());
    assert!(
        (after.ceiling_height.unwrap() - before.ceiling_height.unwrap() - 0.2 * k).abs() < 1e-9,
        "{before:?} {after:?}"
    );
    assert!((after.floor_area.unwrap() - before.floor_area.unwrap()).abs() < 1e-9);
    // Two wall ends 4 m apart.
    let (a, b) = (wall_ref(walls(&base)[0]), wall_ref(walls(&base)[2]));
    let ends = (WallEnd { wall: a, end: 0 }, WallEnd { wall: b, end: 1 });
    let point = |l: &Layout, e: WallEnd| find(l, e.wall).wall.unwrap().ends()[e.end];
    let distance = point(&base, ends.0).distance(point(&base, ends.1));
    let (_, metric) = edited_run(
        &out,
        &[Edit::SetKnownDistance {
            from: ends.0,
            to: ends.1,
            length_m: 4.0,
        }],
        &mut cache,
    )
    .unwrap();
    assert!((metric.metres_per_unit.unwrap() * distance - 4.0).abs() < 1e-9);
    // Measurements scale with it: lengths by k, the area by k².
    let (m0, m1) = (base.measurements(), metric.measurements());
    let k = metric.metres_per_unit.unwrap();
    assert!(m1.metric);
    assert!((m1.perimeter.unwrap() - m0.perimeter.unwrap() * k).abs() < 1e-9);
    assert!((m1.floor_area.unwrap() - m0.floor_area.unwrap() * k * k).abs() < 1e-9);
    assert!(
        (m1.ceiling_height.unwrap() - (base.ceiling_y.unwrap() - base.floor_y.unwrap()) * k).abs()
            < 1e-9
    );
    // The outline is the walls' loop: its perimeter is at least the walls' total length
    // where they meet at corners, and the area is positive.
    assert!(m0.floor_area.unwrap() > 0.0);
    for bad in [
        Edit::SetCameraHeight {
            view: 1,
            height_m: 0.0,
        },
        Edit::SetCameraHeight {
            view: 99,
            height_m: 1.5,
        },
        Edit::SetKnownDistance {
            from: ends.0,
            to: ends.0,
            length_m: 2.0,
        },
    ] {
        let e = edited_run(&out, std::slice::from_ref(&bad), &mut cache)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("positive") || e.contains("no view 99") || e.contains("two different"),
            "{bad:?}: {e}"
        );
    }
    // Kinds: a wall region of a cluster with other members is no plane.
    let segments = &out.clusters.segments;
    let region = segments
        .iter()
        .find(|s| segments.iter().filter(|t| t.cluster == s.cluster).count() >= 2)
        .unwrap()
        .region;
    let edits = [Edit::SetKind {
        region,
        kind: RegionKind::NotPlane,
    }];
    let (clusters, kind_edited) = edited_run(&out, &edits, &mut cache).unwrap();
    assert!(!clusters.segments.iter().any(|s| s.region == region));
    assert_eq!(clusters.segments.len(), segments.len() - 1);
    assert_eq!(
        kind_edited.counts().0,
        base.counts().0,
        "its wall stays, from its other members"
    );
    // Every other region keeps its cluster's id, and so its colour in the window.
    let id_before = |r: roomlayout::model::RegionRef| {
        segments.iter().find(|s| s.region == r).map(|s| s.cluster)
    };
    for s in &clusters.segments {
        assert_eq!(Some(s.cluster), id_before(s.region), "{:?}", s.region);
    }
    // A wall's only region made no plane: that wall goes, every other cluster keeps its id.
    if let Some(lone) = segments
        .iter()
        .find(|s| segments.iter().filter(|t| t.cluster == s.cluster).count() == 1)
    {
        let (clusters, _) = edited_run(
            &out,
            &[Edit::SetKind {
                region: lone.region,
                kind: RegionKind::NotPlane,
            }],
            &mut None,
        )
        .unwrap();
        assert!(!clusters.cluster_ids().contains(&lone.cluster));
        for s in &clusters.segments {
            assert_eq!(Some(s.cluster), id_before(s.region), "{:?}", s.region);
        }
    }
    assert!(
        cache.as_ref().is_some_and(|c| c.kinds.len() == 1),
        "the re-run is kept"
    );
    // The same region called a floor: its plane is vertical, so it is refused.
    let e = edited_run(
        &out,
        &[Edit::SetKind {
            region,
            kind: RegionKind::Floor,
        }],
        &mut cache,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(&format!(
            "view {} region {} cannot be a floor",
            region.view, region.region
        )),
        "{e}"
    );
    // Given back its own kind, the layout is the run's.
    let (_, same) = edited_run(
        &out,
        &[Edit::SetKind {
            region,
            kind: RegionKind::Wall,
        }],
        &mut cache,
    )
    .unwrap();
    assert_eq!(same.counts(), base.counts());
    let e = edited_run(
        &out,
        &[Edit::SetKind {
            region: roomlayout::model::RegionRef {
                view: 0,
                region: 999,
            },
            kind: RegionKind::Wall,
        }],
        &mut cache,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("view 0 has no region 999"), "{e}");
}

fn door(id: usize, wall: WallRef, along: [f64; 2]) -> Edit {
    Edit::AddOpening {
        opening: Opening {
            id,
            wall,
            kind: OpeningKind::Door,
            along,
            sill: 0.0,
            head: 2.0,
            swing: None,
        },
    }
}

#[test]
fn openings_are_placed_checked_kept_in_sessions_and_go_with_their_wall() {
    let out = demo_run();
    let base = layout(&out, &[]).unwrap();
    let plane = walls(&base)[0];
    let wall = wall_ref(plane);
    let geometry = plane.wall.unwrap();
    let length = geometry.extent.1 - geometry.extent.0;
    let height = geometry.height.1 - geometry.height.0;
    assert!(length > 2.0 && height > 2.2, "{length} {height}");

    // A door: on the wall's plane, from the floor, with the default swing.
    let with_door = layout(&out, &[door(1, wall, [0.5, 1.4])]).unwrap();
    assert_eq!(with_door.openings.len(), 1);
    let placed = with_door.openings[0];
    assert_eq!(placed.opening.swing, Some(DoorSwing::DEFAULT));
    let host = &with_door.planes[placed.plane];
    assert_eq!(wall_ref(host), wall);
    for corner in placed.corners {
        assert!(
            host.plane.signed_distance(corner).abs() < 1e-9,
            "{corner:?}"
        );
    }
    let world_from_layout = with_door.world_from_layout;
    let layout_from_world = world_from_layout.inverse();
    let bottom = layout_from_world.transform_point(placed.corners[0]);
    let top = layout_from_world.transform_point(placed.corners[2]);
    assert!((bottom.y - with_door.floor_y.unwrap()).abs() < 1e-9);
    assert!((top.y - bottom.y - 2.0).abs() < 1e-9);
    assert!((placed.corners[0].distance(placed.corners[1]) - 0.9).abs() < 1e-9);
    // The rest of the layout is unchanged by it.
    assert_eq!(with_door.planes, base.planes);

    // Flip, re-kind, move, heights; a window has no swing to flip.
    let edits = [
        door(1, wall, [0.5, 1.4]),
        Edit::FlipSwing { id: 1 },
        Edit::MoveOpening {
            id: 1,
            along: [0.6, 1.6],
        },
    ];
    let moved = layout(&out, &edits).unwrap();
    let swing = moved.openings[0].opening.swing.unwrap();
    assert!(swing.hinge_at_end_1 && swing.into_room);
    assert_eq!(moved.openings[0].opening.along, [0.6, 1.6]);
    let window = [
        door(1, wall, [0.5, 1.4]),
        Edit::SetOpeningKind {
            id: 1,
            kind: OpeningKind::Window,
        },
        Edit::SetOpeningHeights {
            id: 1,
            sill: 0.9,
            head: 2.1,
        },
    ];
    let as_window = layout(&out, &window).unwrap();
    assert_eq!(as_window.openings[0].opening.swing, None);
    assert_eq!(as_window.openings[0].opening.kind, OpeningKind::Window);
    let mut flipped = window.to_vec();
    flipped.push(Edit::FlipSwing { id: 1 });
    let err = refused(&out, &flipped);
    assert!(err.contains("window 1 has no swing"), "{err}");

    // Bad openings are refused with the reason.
    let err = refused(&out, &[door(1, wall, [-0.5, 0.4])]);
    assert!(err.contains("does not fit"), "{err}");
    let err = refused(&out, &[door(1, wall, [0.0, length + 0.5])]);
    assert!(err.contains("does not fit"), "{err}");
    let err = refused(&out, &[door(1, wall, [1.0, 1.0])]);
    assert!(err.contains("no width"), "{err}");
    let err = refused(
        &out,
        &[
            door(1, wall, [0.5, 1.4]),
            Edit::SetOpeningHeights {
                id: 1,
                sill: 0.5,
                head: height + 0.5,
            },
        ],
    );
    assert!(err.contains("between the floor and the ceiling"), "{err}");
    let err = refused(
        &out,
        &[door(1, wall, [0.5, 1.4]), door(2, wall, [1.2, 2.0])],
    );
    assert!(err.contains("door 2 would overlap door 1"), "{err}");
    let err = refused(
        &out,
        &[door(1, wall, [0.5, 1.4]), door(1, wall, [1.6, 2.0])],
    );
    assert!(err.contains("id 1 exists already"), "{err}");
    let err = refused(&out, &[Edit::DeleteOpening { id: 4 }]);
    assert!(err.contains("no opening 4"), "{err}");
    // A wall shortened under its opening is refused: nothing is lost.
    let err = refused(
        &out,
        &[
            door(1, wall, [length - 1.0, length - 0.1]),
            Edit::MoveWallEnd {
                wall,
                end: 1,
                along: geometry.extent.1 - 0.5,
                with: None,
            },
        ],
    );
    assert!(err.contains("does not fit"), "{err}");

    // Deleting the wall takes its door out of the layout, and says so; undo brings both.
    let deleted_edits = vec![door(1, wall, [0.5, 1.4]), Edit::DeleteWall { wall }];
    let deleted = layout(&out, &deleted_edits).unwrap();
    assert!(deleted.openings.is_empty());
    let change = roomlayout::model::describe_change(&with_door, &deleted);
    assert!(change.warns, "{change:?}");
    assert!(
        change
            .said
            .iter()
            .any(|s| s == "removes door 1 with its wall"),
        "{change:?}"
    );
    let mut history = History::new(deleted_edits.clone(), Vec::new());
    history.undo();
    assert_eq!(layout(&out, history.applied()).unwrap(), with_door);

    // layout.json lists them (version 2); a version 1 file, from before openings, is read.
    let room = roomlayout::synth::demo_room().unwrap();
    let dir = tempfile::tempdir().unwrap();
    roomlayout::io::export::write_layout(dir.path(), &moved, &room, &out.scene, &edits, None)
        .unwrap();
    let json_path = dir.path().join("layout.json");
    let file = roomlayout::io::export::read_layout_file(&json_path).unwrap();
    assert_eq!(file.version, 2);
    assert_eq!(file.openings.len(), 1);
    let record = &file.openings[0];
    assert_eq!(record.opening, moved.openings[0].opening);
    assert_eq!(record.wall_plane, moved.openings[0].plane);
    assert!((record.width - 1.0).abs() < 1e-9 && (record.height - 2.0).abs() < 1e-9);
    assert_eq!(
        record.corners,
        moved.openings[0].corners.map(|c| c.to_array())
    );
    let mut old: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json_path).unwrap()).unwrap();
    old["version"] = 1.into();
    old.as_object_mut().unwrap().remove("openings");
    let old_path = dir.path().join("old.json");
    std::fs::write(&old_path, serde_json::to_vec(&old).unwrap()).unwrap();
    let read = roomlayout::io::export::read_layout_file(&old_path).unwrap();
    assert!(read.openings.is_empty() && read.version == 1);
    old["version"] = 3.into();
    std::fs::write(&old_path, serde_json::to_vec(&old).unwrap()).unwrap();
    let err = roomlayout::io::export::read_layout_file(&old_path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("version 1 or 2, found") && err.contains("old.json"),
        "{err}"
    );

    // Sessions keep every opening edit.
    let path = dir.path().join("openings.roomlayout.json");
    let mut session = SessionFile::new(SessionInput::Demo, RunOptions::default());
    session.edits = edits.to_vec();
    session.undone = vec![
        Edit::SetOpeningKind {
            id: 1,
            kind: OpeningKind::Opening,
        },
        Edit::SetOpeningHeights {
            id: 1,
            sill: 0.0,
            head: 2.1,
        },
        Edit::DeleteOpening { id: 1 },
    ];
    write_session(&path, &session).unwrap();
    let back = parse_session(&path, &std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(back, session);
    assert_eq!(layout(&out, &back.edits).unwrap(), moved);
}
