#![allow(clippy::unwrap_used, clippy::panic)]
use super::*;

fn wall(direction: DVec2, position: f64, extent: (f64, f64), id: usize) -> (WallRef, WallGeometry) {
    (
        WallRef::Drawn(id),
        WallGeometry {
            direction,
            position,
            extent,
            height: (0.0, 2.5),
            cluster: id,
            drawn: Some(id),
        },
    )
}

/// A 4 × 3 box: bottom (z = 0), right (x = 4), top (z = 3), left (x = 0).
fn square() -> Vec<(WallRef, WallGeometry)> {
    vec![
        wall(DVec2::X, 0.0, (0.0, 4.0), 0),
        wall(DVec2::Y, -4.0, (0.0, 3.0), 1),
        wall(DVec2::X, 3.0, (0.0, 4.0), 2),
        wall(DVec2::Y, 0.0, (0.0, 3.0), 3),
    ]
}

#[test]
fn a_line_drag_moves_along_the_normal_and_snaps_to_corners_and_parallel_lines() {
    let walls = square();
    let drag = Drag::Line {
        wall: WallRef::Drawn(0),
        grab: DVec2::new(2.0, 0.0),
    };
    // No snapping: the offset is the pointer's move along the normal (0, 1).
    let e = drag_edit(&walls, &drag, DVec2::new(2.7, 1.23), None, false, false).unwrap();
    assert_eq!(
        e,
        Edit::MoveWall {
            wall: WallRef::Drawn(0),
            offset: 1.23
        }
    );
    // Within the snap distance of the parallel top wall's line (z = 3): onto it.
    let e = drag_edit(
        &walls,
        &drag,
        DVec2::new(2.0, 2.95),
        Some(0.1),
        false,
        false,
    )
    .unwrap();
    assert_eq!(
        e,
        Edit::MoveWall {
            wall: WallRef::Drawn(0),
            offset: 3.0
        }
    );
    // Back where it was: no edit.
    assert!(
        drag_edit(
            &walls,
            &drag,
            DVec2::new(1.0, 0.02),
            Some(0.1),
            false,
            false
        )
        .is_none()
    );
}

#[test]
fn an_end_drag_snaps_to_where_another_wall_line_meets_it() {
    let mut walls = square();
    walls.push(wall(DVec2::Y, -2.5, (1.0, 2.0), 4)); // a short wall at x = 2.5
    let drag = Drag::End {
        wall: WallRef::Drawn(0),
        end: 1,
    };
    let e = drag_edit(
        &walls,
        &drag,
        DVec2::new(2.55, 0.3),
        Some(0.1),
        false,
        false,
    )
    .unwrap();
    assert_eq!(
        e,
        Edit::MoveWallEnd {
            wall: WallRef::Drawn(0),
            end: 1,
            along: 2.5,
            with: Some(WallRef::Drawn(1)),
        },
        "the end at the corner (4, 0) moves the right wall with it"
    );
    // With Ctrl the end comes free of the corner.
    let e = drag_edit(&walls, &drag, DVec2::new(2.55, 0.3), Some(0.1), false, true).unwrap();
    assert!(matches!(e, Edit::MoveWallEnd { with: None, .. }), "{e:?}");
    // An end at no corner has no partner.
    let free_end = wall(DVec2::X, 1.5, (1.0, 2.0), 5);
    let mut alone = walls.clone();
    alone.push(free_end);
    assert_eq!(corner_partner(&alone, WallRef::Drawn(5), 0), None);
    assert_eq!(
        corner_partner(&alone, WallRef::Drawn(0), 0),
        Some(WallRef::Drawn(3))
    );
    // At the corner (4, 0) of the bottom and right walls, a drag along x takes the
    // bottom wall's end 1, a drag along z the right wall's end 0.
    let bottom = (WallRef::Drawn(0), 1);
    let right = (WallRef::Drawn(1), 0);
    for start in [bottom, right] {
        let take = |m: DVec2| corner_end_to_drag(&walls, start.0, start.1, Some(m));
        assert_eq!(take(DVec2::new(-0.3, 0.02)), bottom);
        assert_eq!(take(DVec2::new(0.02, 0.3)), right);
    }
    let e = drag_edit(&walls, &drag, DVec2::new(2.55, 0.3), None, false, false).unwrap();
    let Edit::MoveWallEnd { along, .. } = e else {
        panic!("{e:?}")
    };
    assert!((along - 2.55).abs() < 1e-12);
}

#[test]
fn a_turn_with_shift_snaps_to_15_degrees_and_a_half_turn_is_none() {
    let walls = square();
    let drag = Drag::Turn {
        wall: WallRef::Drawn(0),
    };
    // The handle is on the normal (0, 1) over the middle (2, 0); the pointer at 20°
    // past the normal turns the wall by 20°, or by 15° with Shift.
    let at = |deg: f64| DVec2::new(2.0, 0.0) + DVec2::from_angle((90.0 + deg).to_radians());
    let angle = |e: Edit| match e {
        Edit::RotateWall { angle_rad, .. } => angle_rad.to_degrees(),
        other => panic!("{other:?}"),
    };
    assert!(
        (angle(drag_edit(&walls, &drag, at(20.0), None, false, false).unwrap()) - 20.0).abs()
            < 1e-9
    );
    assert!(
        (angle(drag_edit(&walls, &drag, at(20.0), None, true, false).unwrap()) - 15.0).abs() < 1e-9
    );
    assert!(
        (angle(drag_edit(&walls, &drag, at(-100.0), None, false, false).unwrap()) - 80.0).abs()
            < 1e-9
    );
    assert!(drag_edit(&walls, &drag, at(180.0), None, true, false).is_none());
}

#[test]
fn a_drawn_point_snaps_to_an_end_first_then_onto_a_line() {
    let walls = square();
    assert_eq!(
        snap_point(&walls, DVec2::new(3.95, 0.04), Some(0.1)),
        DVec2::new(4.0, 0.0)
    );
    assert_eq!(
        snap_point(&walls, DVec2::new(2.0, 0.07), Some(0.1)),
        DVec2::new(2.0, 0.0)
    );
    let free = DVec2::new(2.0, 1.5);
    assert_eq!(snap_point(&walls, free, Some(0.1)), free);
    assert_eq!(
        snap_point(&walls, DVec2::new(2.0, 0.07), None),
        DVec2::new(2.0, 0.07)
    );
}

#[test]
fn lengths_read_in_metres_when_the_scale_is_known() {
    assert_eq!(format_length(2.0, Some(1.6)), "3.20 m");
    assert_eq!(format_length(2.0, None), "2.00 u");
}
